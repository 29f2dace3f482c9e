#!/usr/bin/env bash
# hint-gesture (services/gesture): what its build and its models need.
#  - clang + libclang-dev: the opencv crate generates its bindings with
#    libclang at build time.
#  - libopencv-dev: Debian 12's OpenCV 4.6 with opencv4.pc and the cmake
#    config the crate probes (the crate uses only core, imgproc, imgcodecs,
#    videoio and, with --features dnn, dnn; Debian has no smaller package
#    with the .pc file, so this pulls every module's -dev package).
#  - python3 -m venv (the model conversion's throwaway venv).
#  - the converted models and libonnxruntime.so in the per-machine cache
#    (services/gesture/models/fetch.sh: pip in a venv, sha256-checked).
# Idempotent: each step checks first. Logs to stderr.
set -euo pipefail
cd "$(dirname "$0")/../.."
setup_area="setup(gesture)"
source tools/setup-lib.sh

apt_install clang libclang-dev libopencv-dev
# Debian's own python3 needs python3-venv for `-m venv` (a pyenv one has it).
python3 -c 'import venv, ensurepip' 2>/dev/null || apt_install python3-venv

cache="$(bash services/gesture/models/fetch.sh)"
log "models and ONNX Runtime in $cache"
