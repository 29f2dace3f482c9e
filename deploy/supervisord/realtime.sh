#!/bin/sh
# realtime.sh PRIORITY COMMAND...: run COMMAND under SCHED_FIFO at PRIORITY
# (1-99) where this user may (root, CAP_SYS_NICE, or an RLIMIT_RTPRIO of at
# least PRIORITY), else at normal priority, saying so on stderr (the
# program's log). Either way COMMAND replaces this shell, so supervisord's
# SIGTERM and pid are COMMAND's. For the radio, the safety path: a pose it
# waits for behind a build or another service is a late setpoint.
# The kernel's RT throttling (sched_rt_runtime_us, 95 % by default) keeps a
# runaway FIFO process from owning a core.
prio=$1
shift
if chrt -f "$prio" true 2>/dev/null; then
  exec chrt -f "$prio" "$@"
fi
echo "realtime.sh: SCHED_FIFO $prio refused for $(id -un) (no CAP_SYS_NICE or RLIMIT_RTPRIO); running $1 at normal priority" >&2
exec "$@"
