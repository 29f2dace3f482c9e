// @foxglove/ws-protocol's client against hint-foxglove: connect, list the
// advertised channels, subscribe to the estimate, pose and scene, decode
// JSON messages, print one JSON summary. Usage: node ws_client.js ws://HOST:PORT
// With a third argument S (the cost benchmark): subscribe to every channel,
// count messages and bytes for S seconds, print them with the newest
// /foxglove/drops message.
const { FoxgloveClient } = require("@foxglove/ws-protocol");
const WebSocket = require("ws");

// ws-protocol 0.8 names the v1 protocol "foxglove.websocket.v1"; the SDK's
// server (foxglove 0.30) accepts the same protocol only as "foxglove.sdk.v1".
const ws = new WebSocket(process.argv[2], ["foxglove.sdk.v1"]);
const client = new FoxgloveClient({ ws });
const want = ["/hint/filter/estimate", "/hint/mocap/pose", "/foxglove/scene"];
const channels = {};
const bySub = {};
const got = {};
const decoded = {};
const everySeconds = process.argv[3] ? Number(process.argv[3]) : null;
let bytes = 0;
const timer = everySeconds
  ? setTimeout(() => finish(0, "done"), everySeconds * 1000)
  : setTimeout(() => finish(1, "timed out"), 20000);

function finish(code, why) {
  clearTimeout(timer);
  console.log(JSON.stringify({ why, channels: Object.values(channels), got, decoded, bytes }));
  client.close();
  process.exit(code);
}

client.on("error", (e) => finish(1, `error: ${e}`));
client.on("advertise", (list) => {
  for (const c of list) {
    channels[c.topic] = { topic: c.topic, encoding: c.encoding, schemaName: c.schemaName };
    if (everySeconds || want.includes(c.topic)) {
      bySub[client.subscribe(c.id)] = c;
    }
  }
});
client.on("message", ({ subscriptionId, data }) => {
  const c = bySub[subscriptionId];
  if (!c) return;
  got[c.topic] = (got[c.topic] || 0) + 1;
  bytes += data.byteLength;
  // The cost benchmark checks the server's own drop counts: keep the newest.
  if (everySeconds && c.topic === "/foxglove/drops") {
    decoded[c.topic] = JSON.parse(new TextDecoder().decode(data));
  }
  if (everySeconds) return;
  if (c.encoding === "json") {
    decoded[c.topic] = JSON.parse(new TextDecoder().decode(data));
  } else {
    decoded[c.topic] = { bytes: data.byteLength };
  }
  if ((got["/hint/mocap/pose"] || 0) >= 10 && got["/hint/filter/estimate"] && got["/foxglove/scene"]) {
    finish(0, "ok");
  }
});
