//! The filter's belief on disk: bincode 2, written atomically
//! (`hint_runtime::write_atomically`: a temporary file, fsync, rename), so a
//! kill -9 leaves either the previous checkpoint or the new one, never half
//! of one. The body is the filter's belief and the service's task count.

use crate::task::TaskState;
use anyhow::{Context, Result};
use hint_intent::FilterCheckpoint;
use std::path::{Path, PathBuf};

/// Magic + version in front of the bincode body, so a foreign file is refused at once.
const MAGIC: &[u8; 8] = b"HINTCKP2";
/// The previous layout: the belief alone (read as task 0).
const MAGIC_BELIEF_ONLY: &[u8; 8] = b"HINTCKP1";

pub struct CheckpointFile {
    path: PathBuf,
    buf: Vec<u8>,
}

impl CheckpointFile {
    pub fn new(path: PathBuf) -> Result<Self> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)
                .with_context(|| format!("creating the checkpoint folder {}", dir.display()))?;
        }
        Ok(Self {
            path,
            buf: Vec::with_capacity(64 * 1024),
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    pub fn write(&mut self, c: &FilterCheckpoint, task: &TaskState) -> Result<()> {
        self.buf.clear();
        self.buf.extend_from_slice(MAGIC);
        bincode::serde::encode_into_std_write(
            (c, task),
            &mut self.buf,
            bincode::config::standard(),
        )
        .context("encoding the checkpoint")?;
        hint_runtime::write_atomically(&self.path, &self.buf)
            .with_context(|| format!("writing {}", self.path.display()))
    }

    /// The stored checkpoint, None if there is none.
    pub fn read(&self) -> Result<Option<(FilterCheckpoint, TaskState)>> {
        let bytes = match std::fs::read(&self.path) {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(e).with_context(|| format!("reading {}", self.path.display())),
        };
        let decode = |what: &str| format!("decoding {} ({what})", self.path.display());
        let standard = bincode::config::standard();
        if let Some(body) = bytes.strip_prefix(MAGIC.as_slice()) {
            let (c, _) = bincode::serde::decode_from_slice(body, standard)
                .with_context(|| decode("belief and task"))?;
            return Ok(Some(c));
        }
        let body = bytes
            .strip_prefix(MAGIC_BELIEF_ONLY.as_slice())
            .with_context(|| format!("{} is not a HINT filter checkpoint", self.path.display()))?;
        let (c, _) = bincode::serde::decode_from_slice(body, standard)
            .with_context(|| decode("belief only"))?;
        Ok(Some((c, TaskState::default())))
    }
}
