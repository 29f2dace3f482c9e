#!/usr/bin/env bash
# hint-record / hint-foxglove tests: readers and clients no one here wrote.
# - PyPI `mcap` (the second reader of the recorder's files), in the project's
#   venv (tools/venv.sh; the tests run it with that interpreter)
# - npm `@foxglove/ws-protocol` with `ws` (a Foxglove WebSocket client, for
#   hint-foxglove), in a per-machine cache, not the system or the repo:
#   ${HINT_RECORD_CACHE:-$HOME/.cache/hint-record}/npm
# The tests find them there (same default, same variable). Safe to run again.
set -euo pipefail

cd "$(dirname "$0")/../.."
setup_area="setup(record)"
source tools/setup-lib.sh
cache="${HINT_RECORD_CACHE:-${HOME:-/root}/.cache/hint-record}"
mkdir -p "$cache"

MCAP_PY_VERSION=1.6.0
WS_PROTOCOL_VERSION=0.8.0
WS_VERSION=8.18.3

venv_install mcap "$MCAP_PY_VERSION" "mcap==$MCAP_PY_VERSION"

# Node for the WebSocket client (Debian's, if the machine has none).
if ! { command -v node >/dev/null && command -v npm >/dev/null; }; then
  apt_install nodejs npm
fi
want="$cache/npm/node_modules/@foxglove/ws-protocol/package.json"
if ! { [ -f "$want" ] && grep -q "\"version\": \"$WS_PROTOCOL_VERSION\"" "$want" && [ -d "$cache/npm/node_modules/ws" ]; }; then
  log "npm install @foxglove/ws-protocol@$WS_PROTOCOL_VERSION ws@$WS_VERSION into $cache/npm"
  mkdir -p "$cache/npm"
  npm install --silent --no-audit --no-fund --prefix "$cache/npm" \
    "@foxglove/ws-protocol@$WS_PROTOCOL_VERSION" "ws@$WS_VERSION" >/dev/null
fi
