#!/usr/bin/env bash
# The one command that runs all of HINT's tests (what CI runs).
# Builds every binary first: the integration tests in tests/ start the real ones.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
cargo build --workspace --bins
cargo nextest run --workspace --no-fail-fast
