#!/usr/bin/env bash
# Moonshine base-en for the `moonshine` decoder, float32 (tools/voice/dequantize.py
# says why: the wheel's int8 weights were dequantized on every token):
#   $CACHE/moonshine-cpp-0.1.4/base-en-float/{encoder_model,decoder_model_merged}.onnx
# and the tokenizer beside them, made once from what tools/voice/fetch.sh
# unpacked, in a throwaway venv (ONNX Runtime to read the .ort files, onnx and
# NumPy to rewrite them), and checked by sha256: the conversion is
# deterministic. CACHE as in fetch.sh. Idempotent.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
cache="$(bash "$here/fetch.sh")"
src="$cache/moonshine-cpp-0.1.4/base-en"
dst="$cache/moonshine-cpp-0.1.4/base-en-float"
log() { echo "voice/dequantize: $*" >&2; }
declare -A SHA256=(
  [encoder_model.onnx]=193861ced6dd23484566b302fd24dcf3e1d0377b6f14458f80bfe4a980227207
  [decoder_model_merged.onnx]=1d23959e429d397182f9f222c081ace7c8569da046e079cd1038e334c043450a
)
ok() { echo "${SHA256[$1]}  $dst/$1" | sha256sum --quiet -c - >/dev/null 2>&1; }
if ok encoder_model.onnx && ok decoder_model_merged.onnx && [ -s "$dst/tokenizer.bin" ]; then
  exit 0
fi
source "$here/../venv.sh"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
log "throwaway venv in $work"
"$hint_python" -m venv "$work/venv"
pip=("$work/venv/bin/python" -m pip install -q --disable-pip-version-check --no-compile)
# The pins tf2onnx needs in services/gesture/models/fetch.sh, so pip's cache
# serves both; onnxruntime without its tools' dependencies (sympy, coloredlogs).
"${pip[@]}" onnx==1.17.0 protobuf==3.20.3 numpy==1.26.4
"${pip[@]}" --no-deps onnxruntime==1.22.1
mkdir -p "$dst"
for m in encoder_model decoder_model_merged; do
  "$work/venv/bin/python" "$here/dequantize.py" "$src/$m.ort" "$dst/$m.onnx"
  if ! ok "$m.onnx"; then
    log "$dst/$m.onnx: sha256 is not ${SHA256[$m.onnx]}; removed"
    rm -f "$dst/$m.onnx"
    exit 1
  fi
done
cp "$src/tokenizer.bin" "$dst/tokenizer.bin"
