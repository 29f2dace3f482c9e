# Helpers for tools/setup.sh and the per-area installers in tools/setup.d
# (sourced, not run). Each checks before it installs, so setup stays
# idempotent. `setup_area` names the caller in the log lines.
setup_area="${setup_area:-setup}"

log() { echo "$setup_area: $*" >&2; }

apt_updated=0
# apt_install PKG... : install the Debian packages that are missing.
apt_install() {
  local missing=()
  for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  if [ "$apt_updated" -eq 0 ]; then
    log "apt-get update"
    DEBIAN_FRONTEND=noninteractive apt-get update -qq
    apt_updated=1
  fi
  log "apt-get install ${missing[*]}"
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
}

# pip_install MODULE SPEC : pip-install SPEC unless python can import MODULE.
pip_install() {
  python3 -c "import $1" 2>/dev/null && return 0
  log "pip install $2"
  python3 -m pip install -q --disable-pip-version-check "$2"
}
