//! The recorded session replayed over loopback to the running `hint-mocap`
//! (unicast): a fake Motive answers the handshake with the captured server
//! info and model definitions, then sends the 518 captured frames at their
//! recorded times. Every frame must come out on `hint/mocap/pose`, in
//! order, at the recorded rate, with the printout's pose and heading after
//! the Y-up conversion.

mod support;

use hint_bus::{Bus, BusConfig, Domain, DOMAIN_ENV};
use hint_mocap::natnet::{id, split_header};
use hint_msgs::{topics, Pose};
use std::net::UdpSocket;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use support::*;

/// Heading from a printed Y-up quaternion, converted by hand here:
/// (qx, qy, qz) Y-up → (qx, −qz, qy) z-up, then the z-y-x yaw.
fn printed_heading(v: &[f64; 7]) -> f64 {
    let (x, y, z, w) = (v[3], -v[5], v[4], v[6]);
    (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z))
}

struct FakeMotive {
    socket: UdpSocket,
    keepalives: usize,
    disconnects: usize,
}

impl FakeMotive {
    /// Answers until the client has its model definitions; returns the client's address.
    fn handshake(&mut self, server_info: &[u8], model_def: &[u8]) -> std::net::SocketAddr {
        let deadline = Instant::now() + Duration::from_secs(20);
        let mut buf = [0u8; 2048];
        let mut got_info = false;
        loop {
            assert!(
                Instant::now() < deadline,
                "hint-mocap never completed the handshake"
            );
            let Ok((n, from)) = self.socket.recv_from(&mut buf) else {
                continue;
            };
            match split_header(&buf[..n]).map(|h| h.0) {
                Ok(id::CONNECT) => {
                    self.socket.send_to(server_info, from).unwrap();
                    got_info = true;
                }
                Ok(id::REQUEST_MODELDEF) if got_info => {
                    self.socket.send_to(model_def, from).unwrap();
                    return from;
                }
                Ok(id::KEEPALIVE) => self.keepalives += 1,
                other => panic!("unexpected request {other:?}"),
            }
        }
    }

    fn drain(&mut self) {
        let mut buf = [0u8; 2048];
        while let Ok((n, _)) = self.socket.recv_from(&mut buf) {
            match split_header(&buf[..n]).map(|h| h.0) {
                Ok(id::KEEPALIVE) => self.keepalives += 1,
                Ok(id::DISCONNECT) => self.disconnects += 1,
                _ => {}
            }
        }
    }
}

#[test]
fn the_captured_session_comes_out_whole_in_order_at_its_rate_with_the_printed_pose() {
    let packets = capture();
    let from_server = |c: &&Captured| c.src.0 == [192, 168, 0, 106];
    let kind = |c: &Captured| split_header(&c.payload).unwrap().0;
    // The connect reply (the other server info answers the discovery broadcast).
    let server_info = packets
        .iter()
        .filter(from_server)
        .find(|c| kind(c) == id::SERVERINFO && c.dst.1 == 49467)
        .unwrap();
    let model_def = packets.iter().find(|c| kind(c) == id::MODELDEF).unwrap();
    let frames: Vec<&Captured> = packets
        .iter()
        .filter(|c| kind(c) == id::FRAMEOFDATA)
        .collect();
    assert_eq!(frames.len(), 518);

    let domain = Domain::new(&format!("t{}_mocap_replay", std::process::id())).unwrap();
    let bus = Bus::open(&BusConfig::with_fixed_domain("replay-check", &domain)).unwrap();
    let poses = bus.subscriber(&topics::POSE).unwrap();

    let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
    socket
        .set_read_timeout(Some(Duration::from_millis(50)))
        .unwrap();
    let port = socket.local_addr().unwrap().port();
    let mut motive = FakeMotive {
        socket,
        keepalives: 0,
        disconnects: 0,
    };
    let config =
        std::env::temp_dir().join(format!("hint-mocap-replay-{}.toml", std::process::id()));
    std::fs::write(
        &config,
        format!(
            "server_address = \"127.0.0.1\"\nlocal_address = \"127.0.0.1\"\ncommand_port = {port}\n\
             data_port = 0\nmode = \"unicast\"\nrigid_body = \"RaceQuad\"\nup_axis = \"y\"\n\
             keepalive_ms = 250\nrate_band_hz = [110.0, 130.0]\n"
        ),
    )
    .unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_hint-mocap"))
        .arg("--config")
        .arg(&config)
        .env(DOMAIN_ENV, domain.name())
        .stdin(Stdio::null())
        .spawn()
        .expect("starting hint-mocap");

    let client = motive.handshake(&server_info.payload, &model_def.payload);
    std::thread::sleep(Duration::from_millis(300));
    // Send each frame at its recorded time after the first.
    motive.socket.set_nonblocking(true).unwrap();
    let start = Instant::now();
    let t0 = frames[0].t;
    let mut received: Vec<Pose> = Vec::new();
    for f in &frames {
        let due = start + Duration::from_secs_f64(f.t - t0);
        while Instant::now() < due {
            std::thread::sleep(Duration::from_micros(200));
        }
        motive.socket.send_to(&f.payload, client).unwrap();
        motive.drain();
        while let Some(p) = poses.receive().unwrap() {
            received.push(p);
        }
    }
    let deadline = Instant::now() + Duration::from_secs(5);
    while received.iter().filter(|p| p.mocap_frame_id != 0).count() < 518
        && Instant::now() < deadline
    {
        let _ = poses.wait(Duration::from_millis(20));
        while let Some(p) = poses.receive().unwrap() {
            received.push(p);
        }
    }
    // After the stream ends, the service says the body is lost (no frame id).
    std::thread::sleep(Duration::from_millis(200));
    while let Some(p) = poses.receive().unwrap() {
        received.push(p);
    }
    // SAFETY: plain kill(2) on our own child.
    unsafe { libc::kill(child.id() as i32, libc::SIGTERM) };
    let status = child.wait().unwrap();
    std::thread::sleep(Duration::from_millis(100));
    motive.drain();
    let _ = std::fs::remove_file(&config);

    let framed: Vec<&Pose> = received.iter().filter(|p| p.mocap_frame_id != 0).collect();
    let ids: Vec<u64> = framed.iter().map(|p| p.mocap_frame_id).collect();
    assert_eq!(
        ids,
        (162_734..=163_251).collect::<Vec<u64>>(),
        "every frame, in order, once"
    );
    assert!(framed
        .iter()
        .all(|p| p.is_tracked() && p.rigid_body_id == 2));
    let tail = received.last().unwrap();
    assert!(
        !tail.is_tracked() && tail.mocap_frame_id == 0,
        "silence is published as lost: {tail:?}"
    );

    // Pose and heading: the printout's values, converted to z-up by hand.
    let printed = printout();
    let last_printed = printed.values().last().unwrap().rigid_bodies[0].3;
    for p in &framed {
        let (v, tolerance) = match printed.get(&(p.mocap_frame_id as i64)) {
            Some(f) => (f.rigid_bodies[0].3, 0.005 + 1e-9),
            // Past the printout's 251 frames: the body stays where it was.
            None => (last_printed, 0.01),
        };
        let expected = [v[0], -v[2], v[1]];
        for k in 0..3 {
            assert!(
                (p.position[k] - expected[k]).abs() <= tolerance,
                "{:?} vs {expected:?}",
                p.position
            );
        }
        // The printed quaternion's 2 decimals move the heading by < 0.03 rad.
        assert!(
            (p.heading - printed_heading(&v)).abs() < 0.03,
            "{} vs {}",
            p.heading,
            printed_heading(&v)
        );
        assert!(
            p.velocity.iter().all(|v| v.abs() < 0.05),
            "a static body: {:?}",
            p.velocity
        );
    }
    assert!(
        (framed[0].heading - -1.07).abs() < 0.01,
        "{}",
        framed[0].heading
    );

    // Motive's latency figure for the first frame: "System latency : 5.50 milliseconds".
    assert!(prints_as(
        framed[0].mocap_latency_ns as f64 / 1e6,
        printed[&162_734].system_latency_ms
    ));

    // Rate: Motive's exposure clock at 120 Hz, and arrivals at the recorded pace.
    for w in framed.windows(2) {
        let dt = (w[1].mocap_exposure_ns - w[0].mocap_exposure_ns) as f64 / 1e6;
        assert!((dt - 1000.0 / 120.0).abs() < 0.5, "exposure step {dt} ms");
    }
    let span_ms = (framed[517].mocap_exposure_ns - framed[0].mocap_exposure_ns) as f64 / 1e6;
    assert!(
        (span_ms / 517.0 - 1000.0 / 120.0).abs() < 0.01,
        "mean exposure step {} ms",
        span_ms / 517.0
    );
    let recorded = frames[517].t - frames[0].t;
    let observed =
        (framed[517].header.source_stamp_ns - framed[0].header.source_stamp_ns) as f64 / 1e9;
    assert!(
        (observed - recorded).abs() < 0.05 * recorded,
        "{observed} s vs recorded {recorded} s"
    );
    let hz = 517.0 / observed;
    assert!((hz - 120.0).abs() < 6.0, "{hz} Hz");

    assert!(
        motive.keepalives >= 3,
        "unicast keep-alives: {}",
        motive.keepalives
    );
    assert_eq!(status.code(), Some(0), "clean stop on SIGTERM");
    assert_eq!(motive.disconnects, 1, "says goodbye");
    // Leave nothing of this test's domain in shared memory.
    drop(poses);
    drop(bus);
    Bus::sweep(&domain).unwrap();
}
