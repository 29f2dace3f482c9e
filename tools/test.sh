#!/usr/bin/env bash
# The one command that runs all of HINT's tests (what CI runs).
# Builds every binary first: the integration tests in tests/ start the real ones.
# Prints how long each phase took (setup, build, tests), for the cold-build
# figures in tools/setup.d/README.md.
set -euo pipefail
cd "$(dirname "$0")/.."

t0=$SECONDS
phase() { echo "test.sh: $1 took $((SECONDS - t0)) s" >&2; t0=$SECONDS; }

bash tools/setup.sh
phase setup
# The binaries and the test targets in one build: with --tests the
# dev-dependencies' features count (proptest turns on regex-syntax's unicode
# features, which reach tracing-subscriber, zenoh-util and every hint crate),
# so nextest below finds everything built instead of compiling the
# workspace, and most of Zenoh, a second time with other features.
# --timings: target/cargo-timings/ says which crate took how long.
cargo build --workspace --bins --tests --timings
phase build
rc=0
cargo nextest run --workspace --no-fail-fast || rc=$?
phase tests
# OpenCV's dnn fallback against ONNX Runtime on the fixture photos: the
# gesture crate built once more with --features dnn (about 2 CPU-min), so
# the agreement its manual states is checked, not remembered.
cargo nextest run -p hint-gesture --features dnn --test dnn_matches_ort || rc=$?
phase "dnn check"
exit "$rc"
