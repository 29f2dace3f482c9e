#!/usr/bin/env bash
# The README's two commands on a stock Debian 12 (bookworm), as a new lab
# would run them: builds a minimal Debian root with debootstrap (the packages
# a lab workstation has: build-essential, python3, python3-pip, python3-venv,
# git, ca-certificates, pkg-config), copies a clone of this repository's HEAD
# into it (with ../shared, the recorded fixtures, beside it) and runs
# `bash tools/run-lab.sh`, then `bash tools/test.sh` inside with chroot.
# CI's machine has a Python and tools of its own, so only this shows that
# setup installs everything else (and never pip-installs into the system
# Python, which Debian refuses). It is not part of .ci/run: a full run is a
# cold build plus the test suite (see tools/setup.d/README.md for its time).
#
#   sudo bash tools/check-fresh-debian.sh [--root DIR] [--root-only|--lab-only] [--reuse] [--keep]
#
#   --root DIR   where the Debian root goes (default /var/tmp/hint-fresh-debian;
#                it needs ~25 GB); it must not exist unless --reuse
#   --root-only  only make the root and the clone (implies --keep); run the
#                commands later with --reuse
#   --lab-only   run only the lab command (`bash tools/run-lab.sh`)
#   --reuse      use the root a previous run left (--keep): no debootstrap, no
#                new clone; the figures are then not those of a fresh machine
#   --keep       keep the root afterwards (default: removed once unmounted)
#
# Inside: root's HOME is /root with an empty CARGO_HOME (so the crates are
# really downloaded), the host's Rust toolchain read-only (~/.rustup and
# ~/.cargo/bin, bind-mounted), /proc, /sys, /dev, /dev/pts and /dev/shm
# bind-mounted. The network it needs: the Debian mirror, crates.io, PyPI and
# npm. CAs the host trusts beyond Debian's (a TLS proxy's, in
# /usr/local/share/ca-certificates) are trusted inside too, as a lab's
# IT would set up. Logs and figures: DIR.logs/ (the figures in figures.txt).
# Exit code: 0 if both commands passed.
set -euo pipefail
# All of it in one block, read whole before it runs: an edit of this file
# during a run (an hour long) cannot change what the run does.
{
repo=$(cd "$(dirname "$0")/.." && pwd)

root=/var/tmp/hint-fresh-debian
lab_only=0
root_only=0
reuse=0
keep=0
while [ $# -gt 0 ]; do
  case "$1" in
    --root) root=$2; shift 2 ;;
    --lab-only) lab_only=1; shift ;;
    --root-only) root_only=1; keep=1; shift ;;
    --reuse) reuse=1; keep=1; shift ;;
    --keep) keep=1; shift ;;
    *) echo "check-fresh-debian: unknown option $1" >&2; exit 2 ;;
  esac
done
say() { echo "check-fresh-debian: $*" >&2; }
die() { say "$*"; exit 1; }

[ "$(id -u)" -eq 0 ] || die "needs root (debootstrap, chroot, mount)"
command -v debootstrap >/dev/null || die "needs debootstrap (apt-get install debootstrap)"
rustup_home=${RUSTUP_HOME:-$HOME/.rustup}
cargo_bin=${CARGO_HOME:-$HOME/.cargo}/bin
[ -x "$cargo_bin/cargo" ] && [ -d "$rustup_home/toolchains" ] ||
  die "needs the host's Rust toolchain ($cargo_bin/cargo, $rustup_home)"
shared=$(cd "$repo/.." && pwd)/shared
[ -d "$shared/fixtures" ] || die "needs the fixtures beside the repository ($shared/fixtures)"
root=$(realpath -m "$root")
logs=$root.logs
mirror=${DEBIAN_MIRROR:-http://deb.debian.org/debian}
packages=build-essential,python3,python3-pip,python3-venv,git,ca-certificates,pkg-config

# --- Mounts: every one is undone on exit, before anything is removed. ---
mounted=()
bind() { # bind SRC DST [ro]
  if [ -d "$1" ]; then mkdir -p "$2"; else touch "$2"; fi
  mount --bind "$1" "$2"
  mounted+=("$2")
  if [ "${3:-}" = ro ]; then mount -o remount,bind,ro "$2"; fi
}
mounts_under_root() { awk -v r="$root" '$5 == r || index($5, r "/") == 1 {print $5}' /proc/self/mountinfo; }
cleanup() {
  local i
  for ((i = ${#mounted[@]} - 1; i >= 0; i--)); do
    umount "${mounted[i]}" 2>/dev/null || umount -l "${mounted[i]}" || true
  done
  mounted=()
  if [ "$keep" -eq 0 ] && [ -d "$root" ]; then
    # Never remove a tree that still has the host's /dev or toolchain in it.
    if [ -n "$(mounts_under_root)" ]; then
      say "still mounted under $root, not removing it:"; mounts_under_root >&2
    else
      rm -rf --one-file-system "$root"
    fi
  fi
}
trap cleanup EXIT
trap 'say "interrupted"; exit 130' INT TERM

now() { date +%s.%N; }
secs() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.0f", b - a }'; }
mins() { awk -v s="$1" 'BEGIN { printf "%d min %02d s", s / 60, s % 60 }'; }
mkdir -p "$logs"
figures=$logs/figures.txt
: >"$figures"
figure() { echo "$*" | tee -a "$figures" >&2; }

# --- 1. The Debian root and the clone. ---
if [ "$reuse" -eq 1 ]; then
  [ -d "$root/root/hint/main" ] || die "--reuse: no previous root at $root"
  [ -z "$(mounts_under_root)" ] || die "something is still mounted under $root"
  say "reusing $root (not a fresh machine)"
else
  [ ! -e "$root" ] || die "$root exists: remove it (nothing mounted under it) or pass --reuse"
  say "debootstrap --variant=minbase bookworm into $root ($mirror)"
  t0=$(now)
  debootstrap --variant=minbase --include="$packages" bookworm "$root" "$mirror" \
    >"$logs/debootstrap.log" 2>&1 || { tail -20 "$logs/debootstrap.log" >&2; die "debootstrap failed"; }
  figure "debootstrap (minbase + $packages): $(mins "$(secs "$t0" "$(now)")")"
  # A stock install's sources: the release, its updates and security.
  cat >"$root/etc/apt/sources.list" <<EOF
deb $mirror bookworm main
deb $mirror bookworm-updates main
deb http://deb.debian.org/debian-security bookworm-security main
EOF
  cp -L /etc/resolv.conf "$root/etc/resolv.conf"
  if compgen -G "/usr/local/share/ca-certificates/*.crt" >/dev/null; then
    cp /usr/local/share/ca-certificates/*.crt "$root/usr/local/share/ca-certificates/"
    chroot "$root" update-ca-certificates >/dev/null 2>&1
  fi
  mkdir -p "$root/root/hint"
  git clone -q "$repo" "$root/root/hint/main"
  cp -a "$shared" "$root/root/hint/shared"
fi
commit=$(git -C "$root/root/hint/main" log -1 --format='%h %cd' --date=iso)
figure "clone of $commit"
if [ "$root_only" -eq 1 ]; then
  say "root ready in $root; run the commands with --reuse"
  exit 0
fi

# The root bound onto itself first, so that / inside is a mount point as on
# a real machine: `ip netns` (the bridge's two-host test) runs
# `mount --make-rslave /`, which a plain directory refuses.
bind "$root" "$root"
bind /proc "$root/proc"
bind /sys "$root/sys"
bind /dev "$root/dev"
bind /dev/pts "$root/dev/pts"
bind /dev/shm "$root/dev/shm"
bind "$rustup_home" "$root/opt/rustup" ro
bind "$cargo_bin" "$root/opt/cargo-bin" ro
# The lab tests hold one of these slots while a lab runs (LABS_AT_ONCE in
# tests/support/supervisor.rs): the host's and the root's share them.
for slot in 0 1; do
  touch "/tmp/hint-lab-tests.$slot.lock"
  bind "/tmp/hint-lab-tests.$slot.lock" "$root/tmp/hint-lab-tests.$slot.lock"
done

# Each log line prefixed with the wall clock, to see where the time goes.
stamp() { local line; while IFS= read -r line; do printf '%(%H:%M:%S)T %s\n' -1 "$line"; done; }
# With the host's extra CAs, Node is told to trust the system's store too.
extra_ca_env=()
if compgen -G "/usr/local/share/ca-certificates/*.crt" >/dev/null; then
  extra_ca_env=(NODE_EXTRA_CA_CERTS=/etc/ssl/certs/ca-certificates.crt)
fi
# run_inside NAME COMMAND: the command in the clone, in a clean environment.
# Sets elapsed (wall s) and cpu (user + system s of everything it ran: on a
# shared machine the wall time depends on the others, the CPU time hardly).
run_inside() {
  local t0 rc c0 c1
  say "running '$2' inside (log: $logs/$1.log)"
  t0=$(now)
  children_cpu; c0=$cpu_now
  chroot "$root" /usr/bin/env -i HOME=/root USER=root LOGNAME=root LANG=C.UTF-8 TERM=dumb \
    PATH=/root/.cargo/bin:/opt/cargo-bin:/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin \
    RUSTUP_HOME=/opt/rustup CARGO_HOME=/root/.cargo RUSTUP_AUTO_INSTALL=0 "${extra_ca_env[@]}" \
    bash -c "cd /root/hint/main && $2" 2>&1 | stamp >"$logs/$1.log"
  rc=${PIPESTATUS[0]}
  children_cpu; c1=$cpu_now
  elapsed=$(secs "$t0" "$(now)")
  cpu=$(secs "$c0" "$c1")
  return "$rc"
}
# cpu_now: the CPU seconds of this shell's finished children (the second
# line of bash's `times`, which must run in this shell, not a subshell).
children_cpu() {
  times >"$logs/.times"
  cpu_now=$(awk 'NR == 2 { s = 0; for (i = 1; i <= 2; i++) { split($i, p, "m"); s += p[1] * 60 + p[2] } print s }' "$logs/.times")
}

ok=1
# --- 2. The lab command. ---
if run_inside run-lab "bash tools/run-lab.sh"; then lab="passed"; else lab="FAILED"; ok=0; fi
figure "bash tools/run-lab.sh: $lab in $(mins "$elapsed") (CPU $(mins "$cpu"))"
grep -E '^[0-9:]{8} (trial [0-9]+:|[0-9]+ of [0-9]+ trials|run-lab: lab ran)' "$logs/run-lab.log" | tee -a "$figures" >&2 || true
[ "$ok" -eq 1 ] || tail -30 "$logs/run-lab.log" >&2

# --- 3. The test command. ---
if [ "$lab_only" -eq 0 ]; then
  if run_inside test "bash tools/test.sh"; then tests="passed"; else tests="FAILED"; ok=0; fi
  figure "bash tools/test.sh: $tests in $(mins "$elapsed") (CPU $(mins "$cpu"))"
  grep -E '^[0-9:]{8} +(Summary \[|test\.sh: )' "$logs/test.log" | tee -a "$figures" >&2 || true
  grep -E '^[0-9:]{8} +(FAIL|SIGSEGV|SIGABRT|TIMEOUT) \[' "$logs/test.log" | sort -u | tee -a "$figures" >&2 || true
  [ "$tests" = passed ] || tail -30 "$logs/test.log" >&2
fi

say "figures in $figures"
[ "$ok" -eq 1 ]
exit
}
