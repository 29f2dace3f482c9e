#!/usr/bin/env bash
# Speaks the test clips with espeak-ng (Debian) into OUT (default
# target/voice-clips): nothing here is committed, the tests make them.
#   en/<cmd>__<voice>_<speed>.wav   "go left" ... "stop", 4 voices/speeds (20)
#   ko/<cmd>__<variant>.wav          왼쪽 ... 정지, 3 variants (15)
#   oog/*.wav                        English sentences, noise, the other language (10 each)
# Idempotent: a clip already there is kept. Usage: tools/voice/clips.sh [OUT]
set -euo pipefail
out="${1:-$(dirname "$0")/../../target/voice-clips}"
mkdir -p "$out/en" "$out/ko" "$out/oog-en" "$out/oog-ko"
command -v espeak-ng >/dev/null || { echo "clips.sh: espeak-ng missing (tools/setup.sh installs it)" >&2; exit 1; }
command -v sox >/dev/null || { echo "clips.sh: sox missing (tools/setup.sh installs it)" >&2; exit 1; }

# Each clip is written under a temporary name and renamed: tests run in
# parallel processes that all call this script, and none may read a clip
# another is still writing. Noise is seeded (sox -R): the same clip every run.
say() { # say FILE VOICE SPEED PITCH TEXT...
  local f="$1" v="$2" s="$3" p="$4"; shift 4
  [ -s "$f" ] && return 0
  espeak-ng -v "$v" -s "$s" -p "$p" -w "$f.$$.tmp" "$*" && mv -f "$f.$$.tmp" "$f"
}
noise() { # noise FILE KIND VOLUME
  [ -s "$1" ] && return 0
  sox -R -n -r 16000 -b 16 -c 1 -t wav "$1.$$.tmp" synth 1.2 "$2" vol "$3" && mv -f "$1.$$.tmp" "$1"
}

# English commands: 5 phrases x 4 voice/speed/pitch variants.
en_variants=("en-us 150 50" "en-gb 175 40" "en-us+f3 130 60" "en-gb-x-rp 190 45")
for phrase in "left:go left" "right:go right" "straight:go straight" "back:go back" "stop:stop"; do
  cmd="${phrase%%:*}"; text="${phrase#*:}"
  for var in "${en_variants[@]}"; do
    read -r v s p <<<"$var"
    say "$out/en/${cmd}__${v//+/_}_${s}.wav" "$v" "$s" "$p" "$text"
  done
done

# Korean commands: 5 words x 3 speed/pitch variants (espeak-ng has one Korean voice).
ko_variants=("ko 140 50" "ko 170 35" "ko 120 65")
for word in "left:왼쪽" "right:오른쪽" "straight:앞으로" "back:뒤로" "stop:정지"; do
  cmd="${word%%:*}"; text="${word#*:}"
  for var in "${ko_variants[@]}"; do
    read -r v s p <<<"$var"
    say "$out/ko/${cmd}__${s}_${p}.wav" "$v" "$s" "$p" "$text"
  done
done

# Out of grammar, for the English decoder: 6 English sentences, 2 Korean
# sentences, 2 noises. For the Korean decoder: 6 English sentences (other
# language), 2 Korean sentences, 2 noises.
sentences=(
  "the weather is nice today"
  "could you please open the window"
  "I think we should have lunch soon"
  "where did I leave my keys"
  "this meeting is taking a long time"
  "turn on the lights in the kitchen"
)
i=0
for s in "${sentences[@]}"; do
  i=$((i + 1))
  say "$out/oog-en/sentence$i.wav" en-us 160 50 "$s"
  say "$out/oog-ko/english$i.wav" en-gb 160 50 "$s"
done
say "$out/oog-en/korean1.wav" ko 150 50 "안녕하세요 만나서 반갑습니다"
say "$out/oog-en/korean2.wav" ko 150 50 "오늘 날씨가 좋네요"
say "$out/oog-ko/korean1.wav" ko 150 50 "안녕하세요 만나서 반갑습니다"
say "$out/oog-ko/korean2.wav" ko 150 50 "저는 학교에 갑니다"
for d in oog-en oog-ko; do
  noise "$out/$d/whitenoise.wav" whitenoise 0.3
  noise "$out/$d/brownnoise.wav" brownnoise 0.5
done
echo "$out"
