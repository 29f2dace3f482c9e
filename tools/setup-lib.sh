# Helpers for tools/setup.sh and the per-area installers in tools/setup.d
# (sourced, not run). Each checks before it installs, so setup stays
# idempotent. `setup_area` names the caller in the log lines.
setup_area="${setup_area:-setup}"
source "$(dirname "${BASH_SOURCE[0]}")/venv.sh"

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

# venv_create : the project's virtual environment ($hint_venv, tools/venv.sh),
# made with `python3 -m venv` if it is not there yet. Debian's own python3
# needs its python3-venv package for that (a pyenv or python.org build has it).
venv_create() {
  "$hint_python" -m pip --version >/dev/null 2>&1 && return 0
  python3 -c 'import venv, ensurepip' 2>/dev/null || apt_install python3-venv
  log "python3 -m venv $hint_venv"
  rm -rf "$hint_venv"
  mkdir -p "$(dirname "$hint_venv")"
  python3 -m venv "$hint_venv"
}

# venv_install DIST VERSION SPEC : pip-install SPEC into the project's venv
# unless the distribution DIST is installed there at VERSION (VERSION empty:
# at any version). Never into the system interpreter.
venv_install() {
  venv_create
  "$hint_python" - "$1" "$2" 2>/dev/null <<'PY' && return 0
import sys
from importlib.metadata import version
sys.exit(0 if sys.argv[2] in ("", version(sys.argv[1])) else 1)
PY
  log "pip install $3 into $hint_venv"
  "$hint_python" -m pip install -q --disable-pip-version-check "$3"
}
