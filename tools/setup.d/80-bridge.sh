#!/usr/bin/env bash
# hint-bridge (services/bridge): what its tests and its lab PKI need.
#  - iproute2: `ip netns` and veth pairs, the two-host test's network
#    (tests/two_hosts.rs; it falls back to loopback without them).
#  - openssl: services/bridge/pki/make-lab-pki.sh makes the lab CA and the
#    per-host certificates.
#  - supervisord: tools/setup.sh installs it already (the test runs one per host).
# Idempotent: checks first. Logs to stderr.
set -euo pipefail
cd "$(dirname "$0")/../.."
setup_area="setup(bridge)"
source tools/setup-lib.sh

command -v ip >/dev/null || apt_install iproute2
command -v openssl >/dev/null || apt_install openssl
