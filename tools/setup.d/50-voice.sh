#!/usr/bin/env bash
# hint-voice's tests and the `moonshine` decoder: Moonshine base-en as
# float32 ONNX (tools/voice/dequantize.sh). What the build needs of voice
# (libvosk, the Korean model) tools/setup.sh --build fetches before it.
set -euo pipefail
cd "$(dirname "$0")/../.."
bash tools/voice/dequantize.sh
