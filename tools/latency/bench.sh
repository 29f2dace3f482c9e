#!/usr/bin/env bash
# hint-latency's figures for BENCHMARKS.md: starts the simulated lab under
# supervisord (as tools/run-lab.sh does, in a domain of its own), times the
# lab's hops with hint-latency while the participant flies to four targets,
# then, once the participant is done: what watching costs (the service set's
# CPU for a while without hint-latency, then with it, and hint-latency's
# own); the hint hops with typed hints hint-latency says itself
# (--inject-hints, through the router and the filter like a person's); and
# the bus's floor beside the running lab (hint-bus-bench ping-pong, back to
# back and at the pose period). Prints Markdown.
#
#   bash tools/latency/bench.sh [--seconds 50] [--idle 15] [--hints 100]
#                               [--profile release|debug] [--no-build]
#                               [--conf deploy/supervisord/sim-lab.conf]
# (--no-build: the binaries of target/<profile> as they are, without waiting
# on a shared target's build lock; --conf: another supervisord file for the
# lab, e.g. a variant of sim-lab.conf to compare against.)
set -euo pipefail
cd "$(dirname "$0")/../.."
repo=$(pwd)
seconds=50
idle=15
hints=100
hint_period_ms=200
profile=release
build=1
conf=$repo/deploy/supervisord/sim-lab.conf
while [ $# -gt 0 ]; do
  case "$1" in
    --seconds) seconds=$2; shift 2 ;;
    --idle) idle=$2; shift 2 ;;
    --hints) hints=$2; shift 2 ;;
    --profile) profile=$2; shift 2 ;;
    --no-build) build=; shift ;;
    --conf) conf=$(realpath "$2"); shift 2 ;;
    *) echo "latency bench: unknown option $1" >&2; exit 2 ;;
  esac
done
# $hint_python: the project's venv, which has supervisor (tools/venv.sh).
source tools/venv.sh
flag=--release; dir=release
[ "$profile" = debug ] && { flag=; dir=debug; }
[ -z "$build" ] || cargo build $flag -p hint-sim-world -p hint-push -p hint-filter -p hint-radio \
  -p hint-attention -p hint-participant -p hint-bus -p hint-latency -p hint-bus-bench --bins >&2
target_dir=$(cargo metadata --format-version 1 --no-deps |
  "$hint_python" -c 'import json,sys; print(json.load(sys.stdin)["target_directory"])')
bin=$target_dir/$dir

run_dir=$(mktemp -d "${TMPDIR:-/tmp}/hint-latency-bench.XXXXXX")
mkdir -p "$run_dir/log" "$run_dir/state"
domain="latbench-$(basename "$run_dir" | tr -c 'A-Za-z0-9\n' '-')"
domain=${domain%-}
export HINT_RUN_DIR=$run_dir HINT_DOMAIN=$domain HINT_BIN_DIR=$bin
export HINT_TARGETS=window,desk,door,shelf HINT_SEED=1 HINT_PARTICIPANT_AUTOSTART=true
# The filter's per-hint breakdown of hint → estimate (a debug line, written
# after the estimate); every other target stays at info.
export RUST_LOG=${RUST_LOG:-info,hint_filter::live=debug}
ctl() { "$hint_python" -m supervisor.supervisorctl -c "$conf" "$@"; }
"$hint_python" -m supervisor.supervisord -n -c "$conf" >"$run_dir/log/supervisord.out" 2>&1 &
sd=$!
trap 'ctl shutdown >/dev/null 2>&1 || kill $sd 2>/dev/null; wait $sd 2>/dev/null; "$bin/hint-bus" sweep "$domain" >/dev/null 2>&1 || true; rm -rf "$run_dir"' EXIT
sleep 2

# CPU ns of every thread of a pid so far.
cpu_ns() { cat /proc/"$1"/task/*/schedstat 2>/dev/null | awk '{s += $1} END {printf "%.0f\n", s}'; }
lab_cpu_ns() { local s=0; for p in "$@"; do s=$((s + $(cpu_ns "$p"))); done; echo $s; }

# The commit, and how many files of the tree differ from it (a shared tree).
dirty=$(git status --porcelain --untracked-files=no 2>/dev/null | wc -l)
commit="$(git rev-parse --short HEAD)$([ "$dirty" = 0 ] || echo " + $dirty uncommitted files")"
echo "### hint-latency on the simulated lab, measured $(date -u '+%Y-%m-%d %H:%M UTC') ($(nproc) cores, $profile build of $commit, load $(cut -d' ' -f1-3 /proc/loadavg))"
echo
radio_pid=$(ctl pid radio)
policy=$(chrt -p "$radio_pid" 2>/dev/null | sed -n 's/.*policy: //p')
case "$policy" in
  SCHED_OTHER|SCHED_BATCH|SCHED_IDLE|"") sched="$policy, nice $(ps -o ni= -p "$radio_pid" | tr -d ' ')" ;;
  *) sched="$policy at priority $(chrt -p "$radio_pid" | sed -n 's/.*priority: //p')" ;;
esac
echo "The radio (pid $radio_pid) runs $sched."
echo
echo "The participant flies to $HINT_TARGETS (push, then voice); hint-latency watches for $seconds s:"
echo
"$bin/hint-latency" --duration "$seconds" --format table --quiet
echo
for _ in $(seq 1 240); do
  case "$(ctl status participant | awk '{print $2}')" in EXITED|FATAL|STOPPED) break ;; esac
  sleep 0.5
done
sleep 2
pids=()
for p in sim filter push radio; do pids+=("$(ctl pid $p)"); done
a=$(lab_cpu_ns "${pids[@]}"); t0=$(date +%s.%N)
sleep "$idle"
b=$(lab_cpu_ns "${pids[@]}"); t1=$(date +%s.%N)
"$bin/hint-latency" --duration "$idle" --format json --quiet >"$run_dir/idle.json"
c=$(lab_cpu_ns "${pids[@]}"); t2=$(date +%s.%N)
"$hint_python" - "$a" "$b" "$c" "$t0" "$t1" "$t2" "$run_dir/idle.json" <<'EOF'
import json, sys
a, b, c = (int(v) for v in sys.argv[1:4])
t0, t1, t2 = (float(v) for v in sys.argv[4:7])
s = json.load(open(sys.argv[7]))
o = s["overhead"]
pct = lambda ns, wall: 100.0 * ns / 1e9 / wall
print("What watching costs, the lab idle after the trials (hint-sim still at 120 Hz, the radio deciding on each pose):")
print()
print("| | wall s | CPU ms | % of one core |")
print("|---|---|---|---|")
print(f"| lab services (sim, filter, push, radio), without hint-latency | {t1 - t0:.1f} | {(b - a) / 1e6:.1f} | {pct(b - a, t1 - t0):.2f} % |")
print(f"| lab services, with hint-latency watching | {t2 - t1:.1f} | {(c - b) / 1e6:.1f} | {pct(c - b, t2 - t1):.2f} % |")
print(f"| hint-latency itself ({o['messages']} messages, {o['wakeups']} ticks) | {o['wall_s']:.1f} | {o['cpu_ms']:.1f} | {o['cpu_percent']:.2f} % |")
EOF
echo
# The hint hops: nobody speaks now, so hint-latency says typed hints itself.
inject_s=$(( (hints * hint_period_ms) / 1000 + 3 ))
echo "Typed hints said by hint-latency (--inject-hints $hints, one per $hint_period_ms ms, to blimp one with its pose), $inject_s s:"
echo
"$bin/hint-latency" --duration "$inject_s" --inject-hints "$hints" --hint-period-ms "$hint_period_ms" \
  --format table --quiet
echo
# hint → estimate part by part, from the filter's own debug line per hint
# (RUST_LOG above): the cue's publish → the filter's wake-up, → the step,
# the step, → the estimate's publish.
echo "hint → estimate inside the filter (its \`hint to estimate\` debug line per injected hint):"
echo
"$hint_python" - "$run_dir/log/filter.log" <<'EOF'
import re, sys
parts = ["wake_us", "to_step_us", "step_us", "to_estimate_us"]
names = {"wake_us": "routed cue published → the filter's wake-up (IPC)",
         "to_step_us": "wake-up → the step begins (receive, checks)",
         "step_us": "the directional step",
         "to_estimate_us": "step done → estimate published (build, publish)"}
rows = {p: [] for p in parts}
for line in open(sys.argv[1], errors="replace"):
    if "hint to estimate" not in line:
        continue
    got = dict(re.findall(r"(\w+_us)=([0-9.]+)", line))
    if all(p in got for p in parts):
        for p in parts:
            rows[p].append(float(got[p]))
def q(v, f):
    v = sorted(v)
    return v[min(len(v) - 1, int(f * len(v)))]
print("| part | n | p50 µs | p90 µs | p99 µs |")
print("|---|---|---|---|---|")
for p in parts:
    v = rows[p]
    if v:
        print(f"| {names[p]} | {len(v)} | {q(v, 0.5):.1f} | {q(v, 0.9):.1f} | {q(v, 0.99):.1f} |")
    else:
        print(f"| {names[p]} | 0 | – | – | – |")
EOF
echo
# The floor beside the running lab, in a domain of the bench's own.
echo "The bus's floor, same run, the lab still running (hint-bus-bench ping-pong, 2 processes, blocking waits):"
echo
echo '```'
"$bin/hint-bus-bench" ping-pong --iterations 5000 --warmup 500
"$bin/hint-bus-bench" ping-pong --iterations 1000 --warmup 20 --period-ms 8.3
echo '```'
