#!/usr/bin/env bash
# The one command that runs all of HINT's tests (what CI runs).
# Builds every binary first: the integration tests in tests/ start the real ones.
# Prints how long each phase took (setup, build, tests), for the cold-build
# figures in tools/setup.d/README.md.
set -euo pipefail
cd "$(dirname "$0")/.."

t0=$SECONDS
phase() { echo "test.sh: $1 took $((SECONDS - t0)) s" >&2; t0=$SECONDS; }

# What the build needs first; then the build runs beside the rest of the
# setup (cargo-nextest, the voice and gesture model conversions, the
# recorder's readers: downloads and a little CPU), which the build does not
# need. On a fresh machine that hides most of the setup's minutes behind the
# build's.
bash tools/setup.sh --build
phase "setup (the build's part)"
# cargo-nextest may be the prebuilt one setup put in the venv's bin/: appended,
# so nothing the machine has of its own is shadowed.
source tools/venv.sh
export PATH="$PATH:$hint_venv/bin"
features=(--workspace --features hint-gesture/dnn)
build_t0=$SECONDS
setup_pid=
soak_pid=
# On the way out early: the setup, and the soak's whole process group (its
# lab under supervisord).
trap 'kill $setup_pid 2>/dev/null; [ -z "$soak_pid" ] || kill -- "-$soak_pid" 2>/dev/null || true' EXIT
(
  s0=$SECONDS
  bash tools/setup.sh
  echo "test.sh: setup (the rest, beside the build) took $((SECONDS - s0)) s" >&2
) &
setup_pid=$!

# First the short soak's lab and its test, so its five minutes of simulated
# lab (a few percent of a core) run beside the rest of the build instead of
# after it. `--workspace` with the same features and a test target: cargo
# resolves features exactly as for the whole build below, so nothing built
# here is built again there. The soak copies the binaries it runs.
soak_bins=()
while read -r b; do soak_bins+=(--bin "$b"); done < <(bash tools/soak.sh --print-bins)
soak_exe=$(cargo build "${features[@]}" "${soak_bins[@]}" --test soak --timings \
  --message-format json-render-diagnostics |
  "$hint_python" -c 'import json, sys
for line in sys.stdin:
    m = json.loads(line)
    if m.get("reason") == "compiler-artifact" and m["target"]["name"] == "soak" and m.get("executable"):
        print(m["executable"])')
echo "test.sh: the soak's lab built in $((SECONDS - build_t0)) s" >&2
[ -x "$soak_exe" ] || { echo "test.sh: the soak test was not built" >&2; exit 1; }
soak_log=$(mktemp "${TMPDIR:-/tmp}/hint-test-soak.XXXXXX")
soak_t0=$SECONDS
setsid "$soak_exe" --test-threads 1 >"$soak_log" 2>&1 &
soak_pid=$!

# The binaries and the test targets in one build: with --tests the
# dev-dependencies' features count (proptest turns on regex-syntax's unicode
# features, which reach tracing-subscriber, zenoh-util and every hint crate),
# so nextest below finds everything built instead of compiling the
# workspace, and most of Zenoh, a second time with other features.
# hint-gesture's `dnn` feature is on in both, so OpenCV's dnn fallback is
# tested against ONNX Runtime on the fixture photos (tests/dnn_matches_ort.rs)
# in the same run: a separate `--features dnn` step built the OpenCV crate
# a second time (10 min of a cold build). Niced, so the soak's lab keeps
# its pace. --timings: target/cargo-timings/ says which crate took how long.
build_rc=0
nice -n 10 cargo build "${features[@]}" --bins --tests --timings || build_rc=$?
echo "test.sh: build took $((SECONDS - build_t0)) s from its start" >&2
setup_rc=0
wait "$setup_pid" || setup_rc=$?
t0=$SECONDS
[ "$setup_rc" -eq 0 ] || { echo "test.sh: setup failed ($setup_rc)" >&2; exit "$setup_rc"; }
[ "$build_rc" -eq 0 ] || { echo "test.sh: build failed ($build_rc)" >&2; exit "$build_rc"; }
# Two more test slots than cores: the lab tests (.config/nextest.toml's
# `labs` group, two at a time) mostly wait on their simulated lab's clock,
# and with one slot per core they kept every other test waiting.
rc=0
cargo nextest run "${features[@]}" --no-fail-fast --test-threads $(($(nproc) + 2)) \
  -E 'not binary_id(hint-participant::soak)' || rc=$?
phase tests
soak_rc=0
wait "$soak_pid" || soak_rc=$?
soak_pid=
trap - EXIT
echo "test.sh: the short soak (begun $((soak_t0 - build_t0)) s into the build) ended with rc $soak_rc" >&2
if [ "$soak_rc" -ne 0 ]; then
  cat "$soak_log" >&2
  rc=$soak_rc
else
  grep -E '^test result' "$soak_log" >&2 || true
fi
rm -f "$soak_log"
exit "$rc"
