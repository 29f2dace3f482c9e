//! Files a service keeps across its own restarts (the filter's checkpoint,
//! the radio's e-stop latch, the router's attention).

use std::io::Write;
use std::path::{Path, PathBuf};

/// Write `bytes` to `path` so that a crash or kill -9 at any moment leaves
/// either the old file or the new one, never half of one: the bytes go to
/// `<path>.tmp` beside it, are synced, and the temporary is renamed over
/// `path`. The folder is made if missing.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    let mut tmp = path.to_path_buf().into_os_string();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    let mut f = std::fs::File::create(&tmp)?;
    f.write_all(bytes)?;
    f.sync_data()?;
    std::fs::rename(&tmp, path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_folder_is_made_the_file_replaced_and_no_temporary_left() {
        let dir = std::env::temp_dir().join(format!("hint-state-file-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let path = dir.join("state/x.bin");
        write_atomically(&path, b"first").unwrap();
        write_atomically(&path, b"second").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"second");
        let names: Vec<_> = std::fs::read_dir(dir.join("state"))
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, ["x.bin"]);
        // A file where the folder should be: an error, nothing written.
        assert!(write_atomically(&path.join("below"), b"x").is_err());
        let _ = std::fs::remove_dir_all(dir);
    }
}
