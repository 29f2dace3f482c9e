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
# setup (cargo-nextest, the gesture model conversion, the recorder's readers:
# downloads and a little CPU), which the build does not need. On a fresh
# machine that hides most of the setup's minutes behind the build's.
bash tools/setup.sh --build
phase "setup (the build's part)"
# cargo-nextest may be the prebuilt one setup put in the venv's bin/: appended,
# so nothing the machine has of its own is shadowed.
source tools/venv.sh
export PATH="$PATH:$hint_venv/bin"
# The binaries and the test targets in one build: with --tests the
# dev-dependencies' features count (proptest turns on regex-syntax's unicode
# features, which reach tracing-subscriber, zenoh-util and every hint crate),
# so nextest below finds everything built instead of compiling the
# workspace, and most of Zenoh, a second time with other features.
# hint-gesture's `dnn` feature is on in both, so OpenCV's dnn fallback is
# tested against ONNX Runtime on the fixture photos (tests/dnn_matches_ort.rs)
# in the same run: a separate `--features dnn` step built the OpenCV crate
# a second time (10 min of a cold build).
# --timings: target/cargo-timings/ says which crate took how long.
features=(--workspace --features hint-gesture/dnn)
build_t0=$SECONDS
cargo build "${features[@]}" --bins --tests --timings &
build_pid=$!
trap 'kill "$build_pid" 2>/dev/null || true' EXIT
setup_rc=0
bash tools/setup.sh || setup_rc=$?
phase "setup (the rest, beside the build)"
build_rc=0
wait "$build_pid" || build_rc=$?
trap - EXIT
echo "test.sh: build took $((SECONDS - build_t0)) s from its start" >&2
t0=$SECONDS
[ "$setup_rc" -eq 0 ] || { echo "test.sh: setup failed ($setup_rc)" >&2; exit "$setup_rc"; }
[ "$build_rc" -eq 0 ] || { echo "test.sh: build failed ($build_rc)" >&2; exit "$build_rc"; }
rc=0
cargo nextest run "${features[@]}" --no-fail-fast || rc=$?
phase tests
exit "$rc"
