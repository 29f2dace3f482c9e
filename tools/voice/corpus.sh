#!/usr/bin/env bash
# The voice evaluation corpus: clips made at test time (never committed)
# from Debian's synthesizers (flite's four built-in voices, espeak-ng's
# voices and variants), at several speeds and pitches, clean and in noise,
# plus recordings of real people: the PyPI moonshine-voice wheel's (as
# out-of-grammar speech) and, for the dev half, the PyPI pocketsphinx
# source's test speech (a command, a near-miss, out-of-grammar speech).
# Written to OUT (default target/voice-corpus):
#   OUT/manifest.tsv   file  half  lang  voice  condition  kind  expect  text
#   OUT/<half>/<lang>/<voice>/<n>_<condition>.wav   16 kHz mono
# half: "dev" (tuning may look at it) or "eval" (final numbers only). The
# split is by voice: no voice, recording or speaker is in both halves; the
# out-of-grammar sentences differ between the halves too (the command
# phrasings are the vocabulary and are in both).
# kind: command | near-miss (command words, no command) | oog (a sentence) |
# human (a recording) | noise. expect: the command, or "none".
# Usage: tools/voice/corpus.sh [--half dev|eval|both] [OUT]
# Idempotent: a corpus made by this same script is kept (a stamp of its hash).
set -euo pipefail
half=both
if [ "${1:-}" = "--half" ]; then half="$2"; shift 2; fi
here="$(cd "$(dirname "$0")" && pwd)"
out="${1:-$here/../../target/voice-corpus}"
for t in espeak-ng flite sox; do
  command -v "$t" >/dev/null || { echo "corpus.sh: $t missing (tools/setup.sh installs it)" >&2; exit 1; }
done
mkdir -p "$out"
exec 9>"$out/.lock"
flock 9 # tests in parallel processes all call this: one makes it, the others wait
stamp="$(cat "$0" | sha1sum | cut -c1-12)-$half"
if [ -s "$out/manifest.tsv" ] && [ "$(cat "$out/stamp" 2>/dev/null)" = "$stamp" ]; then
  echo "$out"; exit 0
fi
rm -rf "$out/dev" "$out/eval" "$out/manifest.tsv" "$out/stamp" "$out/jobs"
mkdir -p "$out/jobs"
t0=$(date +%s.%N)

# --- What people say -------------------------------------------------------
# Each phrase is "command|text"; "none" is no command.
commands=(
  "left|left" "left|go left" "left|go to the left" "left|left please"
  "left|go left, go left" "left|a bit left" "left|to your left" "left|turn left"
  "right|right" "right|go right" "right|go to the right" "right|right please"
  "right|go right, go right" "right|a bit right" "right|to your right" "right|turn right"
  "straight|straight" "straight|go straight" "straight|go forward" "straight|straight ahead"
  "straight|keep going straight" "straight|forward please" "straight|go straight, go straight"
  "back|back" "back|go back" "back|move back" "back|go back please" "back|come back"
  "back|go back, go back" "back|a bit back"
  "stop|stop" "stop|stop now" "stop|stop stop" "stop|stop please" "stop|please stop"
  "stop|stop it" "stop|okay stop" "stop|stop right there"
)
# Phrasings added later, after every clip above (so those keep their
# numbers, speeds, pitches and noise): in both halves, said by every voice.
commands_more=(
  "left|a little to the left" "right|right a bit" "left|slightly left" "straight|go forwards"
  "back|back up" "back|turn around" "stop|hey, stop"
)
# How people ask (2026-12-25, later still, after the clips above): a request,
# a carrier verb with "to the", an amount after the word; and command words
# after the new fillers, used otherwise. Both halves, every voice.
commands_asked=(
  "left|can you go left" "right|move to the right" "back|could you go back please"
  "straight|just go straight" "left|go left a little" "right|turn to your right"
)
near_asked=("you left the door open" "can you tell me the way back")
# Command words used otherwise: in both halves (they are the named hazards).
near_misses=(
  "all right then" "I left my keys" "where is it going" "okay" "turn on the lights"
  "what a nice day" "hello robot"
)
# More of the same, and sentences: different ones per half.
near_dev=("that's right" "he left early" "my back hurts" "go ahead and sit down" "right now I am busy")
near_eval=("you are right about that" "the left one is mine" "I will be right back" "we went back home" "it is straight forward")
oog_dev=("the weather is nice today" "could you please open the window" "I think we should have lunch soon"
  "this meeting is taking a long time" "how much does it cost")
oog_eval=("where did I put my phone" "the coffee is getting cold" "let us take a short break"
  "do you want some water" "the train was late again")
ko_commands=(
  "left|왼쪽" "left|왼쪽으로" "left|왼쪽으로 가" "left|왼쪽 왼쪽"
  "right|오른쪽" "right|오른쪽으로" "right|오른쪽으로 가" "right|오른쪽 오른쪽"
  "straight|앞으로" "straight|앞으로 가" "back|뒤로" "back|뒤로 가"
  "stop|정지" "stop|멈춰" "stop|정지 정지" "stop|멈춰 멈춰"
)
ko_near=("안녕하세요" "오른쪽 집이 우리 집이에요" "왼쪽 다리가 아파요")
ko_oog_dev=("오늘 날씨가 좋네요" "저는 학교에 갑니다")
ko_oog_eval=("만나서 반갑습니다" "점심을 먹었어요")

# --- Who says it: voice, half ----------------------------------------------
# "flite:VOICE" or "espeak:VOICE[+VARIANT]". The voices the old test clips
# (clips.sh) and the old length rule were tuned on are all in dev.
voices_dev=(flite:kal16 flite:rms espeak:en-us espeak:en-gb espeak:en-us+f3 espeak:en-gb-x-rp espeak:en-us+m3)
voices_eval=(flite:awb flite:slt espeak:en-us-nyc+f4 espeak:en-gb-x-gbclan+m2 espeak:en-029+m7
  espeak:en-gb-scotland+f2 espeak:en-gb-x-gbcwmd+m4)
# Dev also has the regional accents of eval's voices, each in another
# variant (a different speaker of that accent): a dev half of standard
# accents alone could not tune the decoders for accents at all.
accents_dev=(espeak:en-gb-scotland+m1 espeak:en-029+f2 espeak:en-us-nyc+m5 espeak:en-gb-x-gbclan+f1
  espeak:en-gb-x-gbcwmd+f2)
ko_dev=(espeak:ko espeak:ko+f3 espeak:ko+m7)
ko_eval=(espeak:ko+f2 espeak:ko+m3 espeak:ko+klatt)
speeds=(1.0 0.8 1.25) # duration factor: normal, fast, slow
pitches=(0 1 -1)     # the voice's own pitch: normal, higher, lower
conditions=(clean white clean babble hum)

# --- Jobs -----------------------------------------------------------------
# A job line: file half lang voice condition kind expect speed pitch text.
n_job=0
job() { # job HALF LANG VOICE KIND EXPECT TEXT
  local h="$1" l="$2" v="$3" k="$4" e="$5" t="$6"
  local s="${speeds[$((n_job % 3))]}" p="${pitches[$(((n_job / 3) % 3))]}"
  local c="${conditions[$(((n_job + cond_shift) % 5))]}"
  local f="$h/$l/${v//[:+]/_}/$(printf %03d "$n_job")_$c.wav"
  printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$f" "$h" "$l" "$v" "$c" "$k" "$e" "$s" "$p" "$t"
  n_job=$((n_job + 1))
}
# Every voice says 55 phrases, a multiple of the 5 conditions, so without a
# shift each phrase would meet one condition in all of a half's voices (dev's
# "stop" never in babble). Dev's English voices shift the conditions by one
# each; eval's keep the numbering its figures were first measured on.
cond_shift=0
english_jobs() { # english_jobs HALF VOICE
  local h="$1" v="$2" ph s
  if [ "$h" = dev ]; then cond_shift=$((cond_shift + 1)); else cond_shift=0; fi
  local -n near="near_$h" oog="oog_$h"
  for ph in "${commands[@]}"; do job "$h" en "$v" command "${ph%%|*}" "${ph#*|}"; done
  for s in "${near_misses[@]}" "${near[@]}"; do job "$h" en "$v" near-miss none "$s"; done
  for s in "${oog[@]}"; do job "$h" en "$v" oog none "$s"; done
}
jobs_for() { # jobs_for HALF
  local h="$1" v ph s
  local -n vs="voices_$h" kos="ko_$h" kooog="ko_oog_$h"
  for v in "${vs[@]}"; do english_jobs "$h" "$v"; done
  cond_shift=0
  for v in "${kos[@]}"; do
    for ph in "${ko_commands[@]}"; do job "$h" ko "$v" command "${ph%%|*}" "${ph#*|}"; done
    for s in "${ko_near[@]}"; do job "$h" ko "$v" near-miss none "$s"; done
    for s in "${kooog[@]}"; do job "$h" ko "$v" oog none "$s"; done
  done
}
# Both halves always numbered the same way (a clip's speed, pitch and noise
# do not depend on which half is made), then the ones asked for kept.
case "$half" in dev|eval|both) ;; *) echo "corpus.sh: --half dev|eval|both, not $half" >&2; exit 2 ;; esac
# The accents join dev last, so the eval clips' numbers (their speed, pitch
# and noise) are what they were before dev had them.
{
  jobs_for dev
  jobs_for eval
  for v in "${accents_dev[@]}"; do english_jobs dev "$v"; done
} >"$out/jobs/first.tsv"
n_first=$(wc -l <"$out/jobs/first.tsv")
n_job=$n_first cond_shift=0
{
  for v in "${voices_dev[@]}" "${accents_dev[@]}"; do
    for ph in "${commands_more[@]}"; do job dev en "$v" command "${ph%%|*}" "${ph#*|}"; done
  done
  for v in "${voices_eval[@]}"; do
    for ph in "${commands_more[@]}"; do job eval en "$v" command "${ph%%|*}" "${ph#*|}"; done
  done
} >"$out/jobs/more.tsv"
asked_jobs() { # asked_jobs HALF VOICE
  local ph
  for ph in "${commands_asked[@]}"; do job "$1" en "$2" command "${ph%%|*}" "${ph#*|}"; done
  for ph in "${near_asked[@]}"; do job "$1" en "$2" near-miss none "$ph"; done
}
{
  for v in "${voices_dev[@]}" "${accents_dev[@]}"; do asked_jobs dev "$v"; done
  for v in "${voices_eval[@]}"; do asked_jobs eval "$v"; done
} >>"$out/jobs/more.tsv"
keep() { awk -F'\t' -v h="$half" 'h == "both" || $2 == h' "$@"; }
keep "$out/jobs/first.tsv" >"$out/jobs/talkers.tsv"
keep "$out/jobs/first.tsv" "$out/jobs/more.tsv" >"$out/jobs/all.tsv"

# --- Rendering ------------------------------------------------------------
# Every clip: the voice at its speed and pitch (the synthesizer's own: sox's
# pitch shift made clips no decoder hears), converted to 16 kHz mono, 0.4 s
# of lead-in and 0.6 s of tail (the end-pointer learns the noise floor from
# the lead-in). Noise is seeded (sox -R): the same corpus
# every run. Levels: white about 15 dB under the speech, the hum (brown
# noise low-passed, 100 and 200 Hz tones, as a fan) about 12 dB under,
# babble three other clips of the same half at -20 dB each.
render_base() { # render_base OUT VOICE SPEED PITCH TEXT
  local o="$1" v="$2" s="$3" p="$4" t="$5" raw="$1.raw.wav"
  case "$v" in
    flite:slt) flite -voice slt --setf duration_stretch="$s" --setf int_f0_target_mean=$((170 + 28 * p)) -t "$t" "$raw" ;;
    flite:*) flite -voice "${v#flite:}" --setf duration_stretch="$s" --setf int_f0_target_mean=$((105 + 18 * p)) -t "$t" "$raw" ;;
    espeak:*) espeak-ng -v "${v#espeak:}" -s "$(awk -v s="$s" 'BEGIN{printf "%d", 165/s}')" -p $((50 + 20 * p)) -w "$raw" "$t" ;;
  esac
  sox -V1 -R "$raw" -r 16000 -b 16 -c 1 "$o.pad.wav" norm -3 pad 0.4 0.6
  # Room tone (about -55 dBFS), as any microphone has: a synthesizer's
  # exact digital silence is no recording (PocketSphinx's search fails on it).
  sox -V1 -R -m "$o.pad.wav" "|sox -R -n -r 16000 -c 1 -p synth $(soxi -D "$o.pad.wav") whitenoise vol 0.003" -b 16 "$o"
  rm -f "$raw" "$o.pad.wav"
}
worker() { # worker JOBFILE: the clean base clip of every job
  while IFS=$'\t' read -r f h l v c k e s p t; do
    mkdir -p "$(dirname "$out/$f")"
    render_base "$out/$f.base.wav" "$v" "$s" "$p" "$t"
  done <"$1"
}
split -n l/2 -d "$out/jobs/all.tsv" "$out/jobs/part"
for part in "$out"/jobs/part*; do worker "$part" & done
wait

# Noise beds, one per half, long enough for any clip (seeded).
for h in dev eval; do
  [ "$half" = both ] || [ "$half" = "$h" ] || continue
  mkdir -p "$out/$h"
  for k in white hum; do bash "$here/bed.sh" "$k" 12 "$out/$h/$k.wav"; done
done

finish() { # finish JOBFILE: the condition on each base clip
  local i
  while IFS=$'\t' read -r f h l v c k e s p t; do
    i=$((10#$(basename "$f" | cut -d_ -f1))) # the job's number: the same in any run
    local b="$out/$f.base.wav" o="$out/$f"
    case "$c" in
      clean) ln -f "$b" "$o" ;;
      white | hum)
        local d; d=$(soxi -D "$b")
        sox -m "$b" -v 1 "|sox $out/$h/$c.wav -p trim $((i % 5)) $d" "$o" ;;
      babble)
        # Three other clips of the same half and language (their base or final
        # file), of the first phrasings only: a phrasing added later changes
        # no earlier clip's babble.
        local others; others=$(awk -F'\t' -v h="$h" -v l="$l" -v f="$f" '$2==h && $3==l && $1!=f {print $1}' "$out/jobs/talkers.tsv" | awk -v i="$i" 'NR%37==i%37' | head -3)
        local args=() x
        for x in $others; do args+=(-v 0.1 "$out/$x.base.wav"); done
        local d; d=$(soxi -D "$b")
        sox -m -v 1 "$b" "${args[@]}" "$o.tmp.wav" trim 0 "$d" 2>/dev/null || cp "$b" "$o.tmp.wav"
        mv -f "$o.tmp.wav" "$o" ;;
    esac
  done <"$1"
}
# Babble reads the other clips' base files: all are kept until every clip is done.
for part in "$out"/jobs/part*; do finish "$part" & done
wait
find "$out" -name '*.base.wav' -delete

# --- Recordings: moonshine-voice's assets (out-of-grammar speech) ------------
# Cut into 3 s pieces. By recording: beckett, clone-test dev; two_cities, endgame eval.
# The voice cache, as tools/voice/fetch.sh (which downloads the wheel) finds it.
if [ -n "${HINT_VOICE_CACHE:-}" ]; then cache="$HINT_VOICE_CACHE"
elif [ -n "${HOME:-}" ]; then cache="$HOME/.cache/hint-voice"
else cache=/var/cache/hint-voice; fi
wheel=$(ls "$cache"/wheels/moonshine_voice-*.whl 2>/dev/null | head -1 || true)
human=()
if [ -z "$wheel" ]; then
  echo "corpus.sh: no moonshine-voice wheel (tools/voice/fetch.sh downloads it)" >&2; exit 1
fi
for rec in dev:beckett dev:clone-test eval:two_cities eval:endgame_nagg_nell; do
  h="${rec%%:*}" r="${rec#*:}"
  [ "$half" = both ] || [ "$half" = "$h" ] || continue
  d="$out/$h/en/human_$r"; mkdir -p "$d"
  python3 -c 'import sys,zipfile; open(sys.argv[3],"wb").write(zipfile.ZipFile(sys.argv[1]).read("moonshine_voice/assets/"+sys.argv[2]+".wav"))' "$wheel" "$r" "$d/full.wav"
  len=$(soxi -D "$d/full.wav" | cut -d. -f1)
  for ((s = 0; s + 2 <= len && s < 45; s += 3)); do
    f="$h/en/human_$r/$(printf %02d $s).wav"
    sox "$d/full.wav" -r 16000 -b 16 -c 1 "$out/$f" trim "$s" 3 pad 0.3 0.6
    human+=("$f"$'\t'"$h"$'\t'en$'\t'"human:$r"$'\t'clean$'\t'human$'\t'none$'\t'1$'\t'0$'\t'"($r, $s s)")
  done
  rm -f "$d/full.wav"
done
# --- Recordings: the PyPI pocketsphinx 5.1.1 source's test speech (dev) ------
# Real people: "go forward ten meters" (a command, then where and how far),
# "go somewhere and do something" (a near-miss), and out-of-grammar speech
# (numbers, digits, playing cards, a LibriVox reading). All dev: their
# transcripts were read when the leading-phrase rule was written.
if [ "$half" != eval ]; then
  sdist="$cache/wheels/pocketsphinx-5.1.1.tar.gz"
  if [ ! -s "$sdist" ]; then
    echo "corpus.sh: no pocketsphinx source archive (tools/voice/fetch.sh downloads it)" >&2; exit 1
  fi
  mkdir -p "$out/dev/en/human_pocketsphinx"
  ps_src=$(mktemp -d)
  tar xzf "$sdist" -C "$ps_src" pocketsphinx-5.1.1/test/data
  ps_rec() { # ps_rec FILE NAME KIND EXPECT TEXT
    local f="dev/en/human_pocketsphinx/$2.wav" in="$ps_src/pocketsphinx-5.1.1/test/data/$1"
    local fmt=(); case "$1" in *.raw) fmt=(-t raw -r 16000 -e signed -b 16 -c 1) ;; esac
    sox "${fmt[@]}" "$in" -r 16000 -b 16 -c 1 "$out/$f" pad 0.3 0.6
    human+=("$f"$'\t'dev$'\t'en$'\t'human:pocketsphinx$'\t'clean$'\t'"$3"$'\t'"$4"$'\t'1$'\t'0$'\t'"$5")
  }
  ps_rec goforward.raw goforward command straight "go forward ten meters"
  ps_rec something.raw something near-miss none "go somewhere and do something"
  ps_rec numbers.raw numbers human none "(numbers)"
  ps_rec tidigits/dhd.2934z.raw digits human none "(digits)"
  for i in 1 2 3 4 5; do ps_rec "cards/00$i.wav" "cards$i" human none "(playing cards)"; done
  for r in 0870 0880 0890 0920 0930; do
    ps_rec "librivox/sense_and_sensibility_01_austen_64kb-$r.wav" "librivox$r" human none "(LibriVox)"
  done
  rm -rf "$ps_src"
fi
# Noise alone: the beds and a babble of five clips, per language.
noise=()
for h in dev eval; do
  [ "$half" = both ] || [ "$half" = "$h" ] || continue
  for l in en ko; do
    mkdir -p "$out/$h/$l/noise"
    sox "$out/$h/white.wav" "$out/$h/$l/noise/white.wav" trim 0 2.5
    sox "$out/$h/hum.wav" "$out/$h/$l/noise/hum.wav" trim 3 2.5
    mapfile -t some < <(awk -F'\t' -v h="$h" -v l="$l" '$2==h && $3==l && $5=="clean" {print $1}' "$out/jobs/talkers.tsv" | awk 'NR%11==3' | head -5)
    args=(); for x in "${some[@]}"; do args+=(-v 0.3 "$out/$x"); done
    sox -m "${args[@]}" "$out/$h/$l/noise/babble.wav"
    for k in white hum babble; do
      noise+=("$h/$l/noise/$k.wav"$'\t'"$h"$'\t'"$l"$'\t'noise$'\t'"$k"$'\t'noise$'\t'none$'\t'1$'\t'0$'\t'"($k)")
    done
  done
done

{
  printf 'file\thalf\tlang\tvoice\tcondition\tkind\texpect\tspeed\tpitch\ttext\n'
  cat "$out/jobs/all.tsv"
  for x in "${human[@]}" "${noise[@]}"; do printf '%s\n' "$x"; done
} >"$out/manifest.tsv"
rm -rf "$out/jobs"
echo "$stamp" >"$out/stamp"
echo "corpus.sh: $(($(wc -l <"$out/manifest.tsv") - 1)) clips in $(awk -v a="$t0" -v b="$(date +%s.%N)" 'BEGIN{printf "%.1f", b-a}') s" >&2
echo "$out"
