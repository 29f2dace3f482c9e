#!/usr/bin/env bash
# A seeded noise bed (sox -R: the same file every run), 16 kHz mono s16.
#   white: white noise at about -35 dBFS RMS;
#   hum:   a fan: brown noise and 100 and 200 Hz tones, low-passed at 500 Hz.
# The corpus mixes clips into them; the fan-stream test speaks into the hum.
# Usage: tools/voice/bed.sh white|hum SECONDS OUT
set -euo pipefail
[ $# -eq 3 ] || { echo "usage: $0 white|hum SECONDS OUT" >&2; exit 2; }
kind="$1" s="$2" out="$3"
case "$kind" in
  white) sox -R -n -r 16000 -b 16 -c 1 "$out" synth "$s" whitenoise vol 0.03 ;;
  hum) sox -R -n -r 16000 -b 16 -c 1 "$out" synth "$s" brownnoise vol 0.2 \
    synth "$s" sine mix 100 synth "$s" sine mix 200 lowpass 500 vol 0.35 ;;
  *) echo "bed.sh: no bed \"$kind\" (white, hum)" >&2; exit 2 ;;
esac
