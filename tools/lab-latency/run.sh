#!/usr/bin/env bash
# Issue 4's latency benchmark: runs the simulated lab under supervisord (as
# tools/run-lab.sh does), times mocap → setpoint and hint → estimate in it
# with hint-lab-latency, measures the bus's ping-pong floor in the same run,
# then the CPU of the service set once the participant is done (idle: no
# evidence, sim and radio still ticking). Prints Markdown for BENCHMARKS.md.
#
#   bash tools/lab-latency/run.sh [--seconds 40] [--hints 100]
set -euo pipefail
cd "$(dirname "$0")/../.."
repo=$(pwd)
seconds=40
hints=100
while [ $# -gt 0 ]; do
  case "$1" in
    --seconds) seconds=$2; shift 2 ;;
    --hints) hints=$2; shift 2 ;;
    *) echo "lab-latency: unknown option $1" >&2; exit 2 ;;
  esac
done
bash tools/setup.sh >&2
cargo build --release -p hint-sim-world -p hint-push -p hint-filter -p hint-radio \
  -p hint-attention -p hint-participant -p hint-bus -p hint-bus-bench -p hint-lab-latency --bins >&2
target_dir=$(cargo metadata --format-version 1 --no-deps |
  python3 -c 'import json,sys; print(json.load(sys.stdin)["target_directory"])')
bin=$target_dir/release

run_dir=$(mktemp -d "${TMPDIR:-/tmp}/hint-latency.XXXXXX")
mkdir -p "$run_dir/log" "$run_dir/state"
domain="latency-$(basename "$run_dir" | tr -c 'A-Za-z0-9\n' '-')"
domain=${domain%-}
export HINT_RUN_DIR=$run_dir HINT_DOMAIN=$domain HINT_BIN_DIR=$bin
export HINT_TARGETS=window,desk HINT_SEED=1 HINT_PARTICIPANT_AUTOSTART=true
conf=$repo/deploy/supervisord/sim-lab.conf
source "$repo/tools/venv.sh"  # $hint_python: HINT's venv, which has supervisor
ctl() { "$hint_python" -m supervisor.supervisorctl -c "$conf" "$@"; }
"$hint_python" -m supervisor.supervisord -n -c "$conf" >"$run_dir/log/supervisord.out" 2>&1 &
sd=$!
trap 'ctl shutdown >/dev/null 2>&1 || kill $sd 2>/dev/null; wait $sd 2>/dev/null; "$bin/hint-bus" sweep "$domain" >/dev/null 2>&1 || true; rm -rf "$run_dir"' EXIT
sleep 2

echo "### Live lab latency, measured $(date -u +%Y-%m-%d) ($(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg))"
echo
"$bin/hint-lab-latency" measure --seconds "$seconds" --inject-hints "$hints"
echo
echo "Floor, same run (hint-bus-bench ping-pong, 2 processes, blocking waits, while the lab runs):"
echo
"$bin/hint-bus-bench" ping-pong --iterations 5000 --warmup 500 | sed 's/^/    /'
echo
echo "The same ping-pong at the lab's pace (a ping every 8.3 ms, as poses come), same run:"
echo
echo "| hop | n | p50 µs | p99 µs | max µs | what it includes |"
echo "|---|---|---|---|---|---|"
"$bin/hint-lab-latency" floor --iterations 1000 --period-ms 8.3
echo
# Idle: the participant has finished (wait for it), nothing is pushed or said.
for _ in $(seq 1 240); do
  case "$(ctl status participant | awk '{print $2}')" in EXITED|FATAL|STOPPED) break ;; esac
  sleep 0.5
done
sleep 2
procs=()
for p in sim filter push radio; do procs+=("hint-$p=$(ctl pid $p)"); done
echo "Idle CPU of the service set over 10 s (participant done; hint-sim still simulates at 120 Hz and the radio streams at 50 Hz, by design):"
echo
"$bin/hint-lab-latency" cpu --seconds 10 "${procs[@]}"
