#!/usr/bin/env bash
# The simulated lab, end to end: sets up what the lab needs (tools/setup.sh
# --lab: not the tests' tools), builds the lab's binaries, runs every service plus hint-sim and hint-participant under
# supervisord (deploy/supervisord/sim-lab.conf) in a fresh run directory and
# a domain of its own, prints each trial's outcome, then stops everything and
# checks that nothing of the domain is left in shared memory.
#
#   bash tools/run-lab.sh [--targets window,shelf,door,desk] [--seed N] [--keep] [--three]
#   bash tools/run-lab.sh --gesture [--strategy push+point] [--targets …]
#
#   --targets   the goals the participant sends the blimp to, in turn
#               (with --three: one per blimp, default door,window,shelf)
#   --three     three blimps (deploy/supervisord/sim-multi.conf): one sent by
#               name, two by pushes, three by both; all must end at their targets
#   --gesture   the lab with hint-gesture (deploy/supervisord/sim-gesture.conf):
#               the participant points at each target through a camera FIFO
#               of hand photos (../shared/fixtures), after a push
#   --strategy  with --gesture: push+point (default), point, or one per trial
#   --seed      the participant's and the mocap noise's seed
#   --keep      keep the run directory (logs, trials.json) even on success
#
# Exit code: 0 if every trial reached its target and nothing was left behind.
set -euo pipefail
cd "$(dirname "$0")/.."
repo=$(pwd)

targets=
seed=1
keep=0
three=0
gesture=0
strategy=push+point
while [ $# -gt 0 ]; do
  case "$1" in
    --targets) targets=$2; shift 2 ;;
    --three) three=1; shift ;;
    --gesture) gesture=1; shift ;;
    --strategy) strategy=$2; shift 2 ;;
    --seed) seed=$2; shift 2 ;;
    --keep) keep=1; shift ;;
    *) echo "run-lab.sh: unknown option $1" >&2; exit 2 ;;
  esac
done

say() { echo "run-lab: $*" >&2; }

if [ "$three" -eq 1 ]; then
  targets=${targets:-door,window,shelf}
  conf_name=sim-multi.conf
elif [ "$gesture" -eq 1 ]; then
  targets=${targets:-window,shelf,door,desk}
  conf_name=sim-gesture.conf
else
  targets=${targets:-window,shelf,door,desk}
  conf_name=sim-lab.conf
fi

bash tools/setup.sh --lab
# The gesture lab also needs OpenCV and the hand models (idempotent).
[ "$gesture" -eq 0 ] || bash tools/setup.d/60-gesture.sh
# $hint_python: the project's venv, which has supervisor (tools/venv.sh).
source tools/venv.sh
say "building the lab's binaries"
# Only what the lab runs: the services, the world, the participant, hint-bus.
# In the dev profile (optimised, see Cargo.toml), the one the tests build:
# a release build would compile every dependency a second time, and the
# simulated lab runs in real time either way.
cargo build --bins -p hint-sim-world -p hint-filter -p hint-push \
  -p hint-radio -p hint-attention -p hint-participant -p hint-bus -p hint-speak
[ "$gesture" -eq 0 ] || cargo build --bins -p hint-gesture
target_dir=$(cargo metadata --format-version 1 --no-deps |
  "$hint_python" -c 'import json,sys; print(json.load(sys.stdin)["target_directory"])')
bin_dir="$target_dir/debug"

started=$(date +%s.%N)
run_dir=$(mktemp -d "${TMPDIR:-/tmp}/hint-lab.XXXXXX")
mkdir -p "$run_dir/log" "$run_dir/state"
domain="lab-$(basename "$run_dir" | tr -c 'A-Za-z0-9\n' '-')"
domain=${domain%-}

export HINT_RUN_DIR=$run_dir HINT_DOMAIN=$domain HINT_BIN_DIR=$bin_dir
export HINT_TARGETS=$targets HINT_SEED=$seed HINT_PARTICIPANT_AUTOSTART=true
export HINT_STRATEGY=$strategy
conf=$repo/deploy/supervisord/$conf_name
ctl() { "$hint_python" -m supervisor.supervisorctl -c "$conf" "$@"; }

say "run directory $run_dir, domain $domain"
"$hint_python" -m supervisor.supervisord -n -c "$conf" >"$run_dir/log/supervisord.out" 2>&1 &
supervisord_pid=$!

stopped=0
stop_lab() {
  [ "$stopped" -eq 1 ] && return 0
  stopped=1
  ctl shutdown >/dev/null 2>&1 || kill -TERM "$supervisord_pid" 2>/dev/null || true
  wait "$supervisord_pid" 2>/dev/null || true
}
trap 'stop_lab; "$bin_dir/hint-bus" sweep "$domain" >/dev/null 2>&1 || true' EXIT
trap 'say "interrupted"; exit 130' INT TERM

# The participant runs its trials and exits; print each outcome as it comes,
# and each question the blimp asked with the participant's answer.
n_targets=$(tr ',' '\n' <<<"$targets" | grep -c .)
deadline=$(( $(date +%s) + 100 * n_targets + 30 ))
printed=0
log=$run_dir/log/participant.log
print_new_outcomes() {
  [ -f "$log" ] || return 0
  local lines
  lines=$(grep -E '^(trial [0-9]+:|[0-9]+ of [0-9]+ trials|blimp [a-z0-9_-]+:|[0-9]+ blimps |  asked )' "$log" || true)
  local n
  n=$(printf '%s' "$lines" | grep -c . || true)
  if [ "$n" -gt "$printed" ]; then
    printf '%s\n' "$lines" | tail -n +"$((printed + 1))"
    printed=$n
  fi
}
while :; do
  sleep 0.5
  print_new_outcomes
  state=$(ctl status participant 2>/dev/null | awk '{print $2}' || true)
  case "$state" in
    EXITED|FATAL|STOPPED|BACKOFF) break ;;
  esac
  if [ "$(date +%s)" -gt "$deadline" ]; then
    say "the participant did not finish in time"
    break
  fi
done
print_new_outcomes

# Which services had to be restarted while the lab ran (supervisord's log).
restarts=$(grep -cE "exited: (sim|attention|filter|push|radio|gesture)(-[a-z0-9_-]+)? " "$run_dir/log/supervisord.log" || true)

stop_lab
left=$("$bin_dir/hint-bus" sweep "$domain" 2>/dev/null || true)
elapsed=$("$hint_python" -c "import time; print(f'{time.time() - $started:.1f}')")

ok=1
if [ ! -f "$run_dir/trials.json" ]; then
  say "no trial outcomes (see $run_dir/log/)"
  ok=0
else
  # One blimp: a list of trials. Several: {"trials": [...], "all_at_targets": bool},
  # and a blimp that left its target later counts as a failed trial.
  read -r reached total < <("$hint_python" -c '
import json, sys
t = json.load(open(sys.argv[1]))
trials = t if isinstance(t, list) else t["trials"]
ok = sum(1 for x in trials if x["reached"])
if isinstance(t, dict) and not t["all_at_targets"]:
    ok = min(ok, len(trials) - 1)
print(ok, len(trials))' "$run_dir/trials.json")
  [ "$reached" -eq "$total" ] && [ "$total" -eq "$n_targets" ] || ok=0
fi
[ "$restarts" -eq 0 ] || say "warning: $restarts service restart(s) during the run (see log/supervisord.log)"
if [ -n "$left" ]; then
  say "stale shared memory left for domain $domain:"
  echo "$left" >&2
  ok=0
else
  say "stopped cleanly; no shared memory left for domain $domain"
fi
say "lab ran ${elapsed} s (after the build)"
if [ "$ok" -eq 1 ] && [ "$keep" -eq 0 ]; then
  rm -rf "$run_dir"
else
  say "logs kept in $run_dir/log"
fi
[ "$ok" -eq 1 ]
