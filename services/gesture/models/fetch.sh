#!/usr/bin/env bash
# Produces what hint-gesture loads at run time, once per machine, in a cache
# outside the repository (never committed):
#   <cache>/models/palm_detection_full.onnx, hand_landmark_full.onnx
#       MediaPipe's own palm detector and 21-point hand-landmark model (the
#       *_full.tflite files of the PyPI mediapipe 0.10.21 wheel, Apache-2.0;
#       newer wheels no longer ship them), converted with tf2onnx (opset 11,
#       input NCHW, tensors renamed to what the service asks for, generated
#       names made stable by canonical.py) in a throwaway venv; each
#       result is checked against its sha256 below.
#   <cache>/models/*.dnn.onnx
#       the same graphs with the small fixes OpenCV 4.6's dnn importer needs
#       (dnn_fixes.py), for the `dnn` fallback backend.
#   <cache>/onnxruntime/libonnxruntime.so
#       ONNX Runtime from the PyPI onnxruntime wheel, loaded by `ort`
#       (load-dynamic): nothing is downloaded at build time.
# <cache> is $HINT_GESTURE_CACHE, else ${XDG_CACHE_HOME:-$HOME/.cache}/hint/gesture:
# the service looks there (and in /var/cache/hint/gesture) by itself.
# Idempotent: with everything present and matching, it does nothing.
# Prints the cache folder on stdout; logs go to stderr.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
log() { echo "gesture-fetch: $*" >&2; }
# $hint_python: HINT's venv (tools/venv.sh; tools/setup.sh makes it first),
# whose pip downloads the onnxruntime wheel (a download installs nothing).
source "$here/../../../tools/venv.sh"

cache="${HINT_GESTURE_CACHE:-${XDG_CACHE_HOME:-${HOME:-/root}/.cache}/hint/gesture}"
models="$cache/models"
ort_dir="$cache/onnxruntime"
mkdir -p "$models" "$ort_dir"

MEDIAPIPE=mediapipe==0.10.21
ONNXRUNTIME_VERSION=1.20.1
# The converter's environment, pinned whole so the output is byte-stable
# (its sha256 is checked below). tf2onnx 1.16.1 needs protobuf 3.20.
CONVERTER_PINS=(tf2onnx==1.16.1 tensorflow-cpu==2.15.1 onnx==1.17.0 protobuf==3.20.3 numpy==1.26.4 flatbuffers==26.12.11)

# sha256 of the inputs (from the wheel) and of what the conversion produces.
declare -A SHA=(
  [palm_detection_full.tflite]=1b14e9422c6ad006cde6581a46c8b90dd573c07ab7f3934b5589e7cea3f89a54
  [hand_landmark_full.tflite]=11c272b891e1a99ab034208e23937a8008388cf11ed2a9d776ed3d01d0ba00e3
  [palm_detection_full.onnx]=4e9cea944f321084511421bd10a2681a65216c7bfea9d696d7931b77f039a8ab
  [hand_landmark_full.onnx]=be4dfd9f104e1ed2690eb9af095618500d720782fa08d312d8d41990e94c3fc6
  [palm_detection_full.dnn.onnx]=4e9cea944f321084511421bd10a2681a65216c7bfea9d696d7931b77f039a8ab
  [hand_landmark_full.dnn.onnx]=f1e29c8a79020460b21ede3c6dd68e10d1a842e5d46bbfc006bcbc29faffb473
)

matches() { [ -f "$1" ] && [ "$(sha256sum "$1" | cut -d' ' -f1)" = "${SHA[$(basename "$1")]}" ]; }
check() {
  local got
  got="$(sha256sum "$1" | cut -d' ' -f1)"
  if [ "$got" != "${SHA[$(basename "$1")]}" ]; then
    log "sha256 mismatch for $1: got $got, expected ${SHA[$(basename "$1")]}"
    exit 1
  fi
}

outputs=(palm_detection_full.onnx hand_landmark_full.onnx palm_detection_full.dnn.onnx hand_landmark_full.dnn.onnx)
need_models=0
for f in "${outputs[@]}"; do matches "$models/$f" || need_models=1; done
need_ort=0
[ -f "$ort_dir/libonnxruntime.so" ] && [ "$(cat "$ort_dir/VERSION" 2>/dev/null)" = "$ONNXRUNTIME_VERSION" ] || need_ort=1

if [ "$need_models" -eq 0 ] && [ "$need_ort" -eq 0 ]; then
  echo "$cache"
  exit 0
fi

py="$(command -v python3)"
work="$(mktemp -d "${TMPDIR:-/tmp}/hint-gesture-fetch.XXXXXX")"
trap 'rm -rf "$work"' EXIT
log "throwaway venv in $work"
"$py" -m venv "$work/venv"
# --no-compile: no bytecode for the whole of tensorflow up front (only what
# the conversion imports gets compiled); the venv is deleted afterwards.
pip=("$work/venv/bin/python" -m pip install -q --disable-pip-version-check --no-compile)

if [ "$need_ort" -eq 1 ]; then
  log "onnxruntime $ONNXRUNTIME_VERSION wheel → $ort_dir"
  "$hint_python" -m pip download -q --disable-pip-version-check --no-deps \
    --only-binary=:all: "onnxruntime==$ONNXRUNTIME_VERSION" -d "$work/wheels"
  "$work/venv/bin/python" - "$work"/wheels/onnxruntime-*.whl "$ort_dir" "$ONNXRUNTIME_VERSION" <<'EOF'
import os, sys, zipfile
wheel, dest, version = sys.argv[1:4]
with zipfile.ZipFile(wheel) as z:
    name = f"onnxruntime/capi/libonnxruntime.so.{version}"
    tmp = os.path.join(dest, "libonnxruntime.so.tmp")
    with z.open(name) as src, open(tmp, "wb") as out:
        out.write(src.read())
    os.chmod(tmp, 0o755)
    os.replace(tmp, os.path.join(dest, "libonnxruntime.so"))
with open(os.path.join(dest, "VERSION"), "w") as f:
    f.write(version + "\n")
EOF
fi

if [ "$need_models" -eq 1 ]; then
  log "pip install the converter, and $MEDIAPIPE (for its .tflite files only)"
  "${pip[@]}" "${CONVERTER_PINS[@]}"
  # Last and without its dependencies: it is only unpacked, never imported.
  "${pip[@]}" --no-deps "$MEDIAPIPE"
  mp="$("$work/venv/bin/python" -c 'import importlib.util,os; print(os.path.dirname(importlib.util.find_spec("mediapipe").origin))')/modules"
  cp "$mp/palm_detection/palm_detection_full.tflite" "$mp/hand_landmark/hand_landmark_full.tflite" "$work/"
  check "$work/palm_detection_full.tflite"
  check "$work/hand_landmark_full.tflite"
  convert() { # tflite outputs-in-order renamed-outputs
    log "tf2onnx $1 (opset 11, NCHW input)"
    # Relative names from inside $work: the graph's doc string records the
    # input path, and the sha256 must not depend on where $work is.
    (cd "$work" && venv/bin/python -m tf2onnx.convert --tflite "$1.tflite" --output "$1.raw.onnx" \
      --opset 11 --inputs input_1 --outputs "$2" --inputs-as-nchw input_1 \
      --rename-inputs image --rename-outputs "$3" >"$1.log" 2>&1) \
      || { cat "$work/$1.log" >&2; exit 1; }
    # tf2onnx's folded-constant names change from run to run: rename them
    # by position so the bytes, and so the sha256, are stable.
    "$work/venv/bin/python" "$here/canonical.py" "$work/$1.raw.onnx" "$work/$1.onnx"
    check "$work/$1.onnx"
  }
  convert palm_detection_full Identity,Identity_1 regressors,scores
  convert hand_landmark_full Identity,Identity_1,Identity_2,Identity_3 landmarks,presence,handedness,world_landmarks
  for m in palm_detection_full hand_landmark_full; do
    "$work/venv/bin/python" "$here/dnn_fixes.py" "$work/$m.onnx" "$work/$m.dnn.onnx"
    check "$work/$m.dnn.onnx"
  done
  for f in "${outputs[@]}"; do mv -f "$work/$f" "$models/$f"; done
  log "models in $models"
fi
echo "$cache"
