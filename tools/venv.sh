# HINT's one Python environment (sourced, not run): a virtual environment in
# the per-machine cache, because Debian 12 and Ubuntu 24.04 refuse
# `pip install` into the system Python (PEP 668). tools/setup.sh creates it
# and installs what the project runs with Python into it: supervisor
# (supervisord for the labs and their tests), mcap (the recorder tests'
# second reader) and, with --bench, NumPy (the filter benchmark's baseline).
# Every script and test finds it by this one rule (tests/support/python.rs
# is the same rule in Rust):
#   $HINT_VENV, else ${XDG_CACHE_HOME:-$HOME/.cache}/hint/venv
# Defines hint_venv (the folder) and hint_python (its interpreter).
hint_venv="${HINT_VENV:-${XDG_CACHE_HOME:-${HOME:-/root}/.cache}/hint/venv}"
hint_python="$hint_venv/bin/python3"
