//! HINT's one Python interpreter: the virtual environment tools/setup.sh
//! makes in the per-machine cache (Debian 12 and Ubuntu 24.04 refuse
//! `pip install` into the system Python). It holds supervisor, mcap and, for
//! the bench, NumPy. The same rule as tools/venv.sh:
//! `$HINT_VENV`, else `${XDG_CACHE_HOME:-$HOME/.cache}/hint/venv`.

use std::path::PathBuf;
use std::process::Command;

/// The venv's folder (it need not exist yet).
pub fn venv() -> PathBuf {
    let var = |name| std::env::var_os(name).filter(|v| !v.is_empty());
    if let Some(dir) = var("HINT_VENV") {
        return PathBuf::from(dir);
    }
    let cache = var("XDG_CACHE_HOME").map(PathBuf::from).unwrap_or_else(|| {
        PathBuf::from(var("HOME").unwrap_or_else(|| "/root".into())).join(".cache")
    });
    cache.join("hint/venv")
}

/// The venv's interpreter; panics, saying how to make it, if it is missing.
pub fn python() -> PathBuf {
    let python = venv().join("bin/python3");
    assert!(
        python.exists(),
        "{} is missing: run tools/setup.sh (it makes HINT's Python venv)",
        python.display()
    );
    python
}

/// `python3 -m <module>` in the venv (`supervisor.supervisord`, ...).
pub fn python_module(module: &str) -> Command {
    let mut c = Command::new(python());
    c.args(["-m", module]);
    c
}
