#!/usr/bin/env bash
# The simulated lab for a long session: hint-participant sends the blimp to
# targets drawn at random (never where it stands) until the time is up,
# while tools/soak.py samples every process (resident memory, CPU, open
# files), the logs, the filter's checkpoint and the domain's shared memory,
# and, with --kills, kill -9s a random service now and then as the fault
# tests do (supervisord restarts it). At the end: the summary
# (summary.json, summary.md), the plots (memory, CPU, success over time,
# SVG), and a verdict.
#
#   bash tools/soak.sh [--minutes 60] [--kills N] [--seed N] [--out DIR]
#                      [--max-rss-growth-mb MB] [--bin-dir DIR] [--no-build]
#   bash tools/soak.sh --print-bins
#
#   --minutes   how long targets are drawn (the trial under way then ends)
#   --kills     kill -9 this many times, at random moments, a random one of
#               filter, push, radio, attention (default 0)
#   --out       where the run folder goes (default a new /tmp/hint-soak.XXXXXX);
#               it is kept: trials.json, samples.csv, log/, summary, plots
#   --max-rss-growth-mb  fail if a service that was not restarted grew more
#               than this between the end of the warm-up and the end (default 2)
#   --bin-dir   the hint-* binaries (default: the dev profile's, built here)
#   --print-bins  the names of the binaries it runs, one a line (tools/test.sh
#               builds those first and starts the short soak beside the rest)
#
# Exit code 0 when no trial was lost to a stall (timed out while the person
# still had cues), no service outgrew the bound, and nothing of the domain is
# left in shared memory.
set -euo pipefail
cd "$(dirname "$0")/.."
repo=$(pwd)

minutes=60
kills=0
seed=1
out=
max_growth_mb=2
bin_dir=
build=1
# What the lab runs (deploy/supervisord/sim-lab.conf) and the sweep at the end.
lab_bins=(hint-sim hint-filter hint-push hint-radio hint-attention hint-participant hint-bus)
while [ $# -gt 0 ]; do
  case "$1" in
    --minutes) minutes=$2; shift 2 ;;
    --kills) kills=$2; shift 2 ;;
    --seed) seed=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --max-rss-growth-mb) max_growth_mb=$2; shift 2 ;;
    --bin-dir) bin_dir=$2; shift 2 ;;
    --no-build) build=0; shift ;;
    --print-bins) printf '%s\n' "${lab_bins[@]}"; exit 0 ;;
    -h|--help) sed -n '2,28p' "$0"; exit 0 ;;
    *) echo "soak.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
case "$minutes$kills" in
  *[!0-9]*) echo "soak.sh: --minutes and --kills take whole numbers" >&2; exit 2 ;;
esac

say() { echo "soak: $*" >&2; }

# $hint_python: the project's venv, which has supervisor (tools/venv.sh).
source tools/venv.sh
if [ ! -x "$hint_python" ]; then
  bash tools/setup.sh --lab
fi
if [ -z "$bin_dir" ]; then
  if [ "$build" -eq 1 ]; then
    say "building the lab's binaries (dev profile)"
    cargo build --bins -p hint-sim-world -p hint-filter -p hint-push \
      -p hint-radio -p hint-attention -p hint-participant -p hint-bus
  fi
  target_dir=$(cargo metadata --format-version 1 --no-deps |
    "$hint_python" -c 'import json,sys; print(json.load(sys.stdin)["target_directory"])')
  bin_dir="$target_dir/debug"
fi

if [ -n "$out" ]; then
  mkdir -p "$out"
  run_dir=$(cd "$out" && pwd)
else
  run_dir=$(mktemp -d "${TMPDIR:-/tmp}/hint-soak.XXXXXX")
fi
mkdir -p "$run_dir/log" "$run_dir/state" "$run_dir/bin"
# A copy of the binaries: a rebuild in the shared tree during the soak must
# not swap what supervisord restarts after a kill.
for b in "${lab_bins[@]}"; do
  cp "$bin_dir/$b" "$run_dir/bin/"
done
domain="soak-$(basename "$run_dir" | tr -c 'A-Za-z0-9\n' '-')"
domain=${domain%-}

export HINT_RUN_DIR=$run_dir HINT_DOMAIN=$domain HINT_BIN_DIR=$run_dir/bin
export HINT_TARGETS=door,window,desk,shelf HINT_SEED=$seed HINT_PARTICIPANT_AUTOSTART=true
# The participant draws targets from HINT_TARGETS until the time is up.
export HINT_PARTICIPANT_DRAW=100000 HINT_PARTICIPANT_FOR_S=$((minutes * 60))
conf=$repo/deploy/supervisord/sim-lab.conf
ctl() { "$hint_python" -m supervisor.supervisorctl -c "$conf" "$@"; }

say "run directory $run_dir, domain $domain, $minutes min, $kills kills"
"$hint_python" -m supervisor.supervisord -n -c "$conf" >"$run_dir/log/supervisord.out" 2>&1 &
supervisord_pid=$!
sampler_pid=
stopped=0
stop_lab() {
  [ "$stopped" -eq 1 ] && return 0
  stopped=1
  [ -n "$sampler_pid" ] && kill -TERM "$sampler_pid" 2>/dev/null || true
  ctl shutdown >/dev/null 2>&1 || kill -TERM "$supervisord_pid" 2>/dev/null || true
  wait "$supervisord_pid" 2>/dev/null || true
}
trap 'stop_lab; "$run_dir/bin/hint-bus" sweep "$domain" >/dev/null 2>&1 || true' EXIT
trap 'say "interrupted"; exit 130' INT TERM

"$hint_python" tools/soak.py sample --run-dir "$run_dir" --domain "$domain" \
  --conf "$conf" --kills "$kills" --minutes "$minutes" --seed "$seed" \
  >"$run_dir/log/sampler.log" 2>&1 &
sampler_pid=$!

# The participant exits after the trial under way when the time is up
# (a trial lasts at most 90 s); then the lab stops.
deadline=$(( $(date +%s) + minutes * 60 + 240 ))
while :; do
  sleep 2
  state=$(ctl status participant 2>/dev/null | awk '{print $2}' || true)
  case "$state" in
    EXITED|FATAL|STOPPED|BACKOFF) break ;;
  esac
  if [ "$(date +%s)" -gt "$deadline" ]; then
    say "the participant did not finish in time"
    break
  fi
done
kill -TERM "$sampler_pid" 2>/dev/null || true
wait "$sampler_pid" 2>/dev/null || true
sampler_pid=
grep -E '^trial [0-9]+:' "$run_dir/log/participant.log" | tail -n 5 >&2 || true

stop_lab
left=$("$run_dir/bin/hint-bus" sweep "$domain" 2>/dev/null || true)
printf '%s' "$left" >"$run_dir/shm-left.txt"
# Restarts supervisord saw (the kills, and any crash of its own).
grep -E "exited: [a-z]+ " "$run_dir/log/supervisord.log" >"$run_dir/exits.txt" || true

rc=0
"$hint_python" tools/soak.py report --run-dir "$run_dir" \
  --max-rss-growth-mb "$max_growth_mb" || rc=$?
say "kept in $run_dir (summary.md, plots, log/)"
exit "$rc"
