//! The command line: the runtime's common flags, the engine overrides, the
//! input and the offline modes.

use crate::config::{Engine, VoiceConfig};
use crate::input::InputFlags;
use crate::service::Role;
use anyhow::{Context, Result};
use hint_service::ServiceArgs;
use std::path::PathBuf;

#[derive(Debug, clap::Parser)]
#[command(about = "Voice commands to directional hints")]
// The bus lets $HINT_DOMAIN win over the flag (`Domain::resolve`).
#[command(mut_arg("domain", |a| a.help("iceoryx2 domain ($HINT_DOMAIN wins; else \"lab\")")))]
pub struct Args {
    /// `--config` (the voice config, deploy/lab/voice-*.toml; without it:
    /// typed, English), `--domain`, `--blimp`.
    #[command(flatten)]
    pub service: ServiceArgs,
    /// Overrides the config's engine.
    #[arg(long, value_enum)]
    pub engine: Option<Engine>,
    /// Overrides the config's decoder_id (the label on hints).
    #[arg(long)]
    pub decoder_id: Option<String>,
    /// The lab's blimps (deploy/lab/multi/blimps.toml): their spoken names
    /// join the vocabulary ("two, go left"), unless the config's
    /// `[vocabulary.blimps]` names them already.
    #[arg(long)]
    pub roster: Option<PathBuf>,
    #[command(flatten)]
    pub input: InputFlags,
    /// Start as the standby of a hot swap: hints held until the active
    /// voice process hands over.
    #[arg(long)]
    pub standby: bool,
    /// After the input ends, stay this long so subscribers take the last messages.
    #[arg(long, default_value_t = 500)]
    pub linger_ms: u64,
    /// Offline: decode these WAV files, print one JSON line per utterance, no bus.
    #[arg(long, num_args = 1..)]
    pub decode: Vec<PathBuf>,
    /// Offline: score the decoder on a corpus made by tools/voice/corpus.sh
    /// (its folder): the clips of the config's language in `--half`; a JSON
    /// summary on stdout, the table and every miss on stderr.
    #[arg(long)]
    pub corpus: Option<PathBuf>,
    /// The corpus half to score: dev (tuning may look at it) or eval.
    #[arg(long, default_value = "eval")]
    pub half: String,
    /// With `--corpus`: the clips of each noise condition laid 2 s apart
    /// into one continuous stream of that noise, as a microphone hears
    /// them, instead of each clip alone (what the end-pointer meets in a
    /// room: the noise before and between the words).
    #[arg(long, requires = "corpus")]
    pub stream: bool,
}

impl Args {
    pub fn role(&self) -> Role {
        if self.standby {
            Role::Standby
        } else {
            Role::Active
        }
    }

    /// The config file (validated), then the flags' overrides and the
    /// roster's names, validated again: all before anything opens.
    pub fn voice_config(&self) -> Result<VoiceConfig> {
        let mut cfg: VoiceConfig = self.service.config()?;
        if let Some(e) = self.engine {
            cfg.engine = e;
        }
        if let Some(id) = &self.decoder_id {
            cfg.decoder_id = Some(id.clone());
        }
        if let Some(path) = &self.roster {
            let roster = hint_runtime::Roster::load(path)?;
            cfg.vocabulary.name_blimps(
                roster
                    .blimps
                    .iter()
                    .map(|b| (b.id.as_str(), b.names.as_slice())),
            );
        }
        cfg.validate()
            .map_err(anyhow::Error::msg)
            .context("the voice config")?;
        Ok(cfg)
    }
}
