#!/usr/bin/env bash
# hint-bridge (services/bridge): what its tests and its lab PKI need.
#  - iproute2: `ip netns` and veth pairs, the two-host test's network
#    (tests/two_hosts.rs; it falls back to loopback without them).
#  - openssl: services/bridge/pki/make-lab-pki.sh makes the lab CA and the
#    per-host certificates.
#  - supervisord: tools/setup.sh installs it already (the test runs one per host).
# Idempotent: checks first. Logs to stderr.
set -euo pipefail
log() { echo "setup(bridge): $*" >&2; }

missing=()
command -v ip >/dev/null || missing+=(iproute2)
command -v openssl >/dev/null || missing+=(openssl)
[ ${#missing[@]} -eq 0 ] && exit 0
log "apt-get install ${missing[*]}"
DEBIAN_FRONTEND=noninteractive apt-get update -qq
DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
