//! MCAP files: writing a recording as it happens, reading one back (also
//! one whose recorder was killed: up to the last flushed chunk).

use crate::channels::{ChannelSpec, Frame};
use mcap::read::Options;
use mcap::records::{MessageHeader, Metadata, Record};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::Path;
use std::time::{Duration, Instant};

#[derive(Debug, thiserror::Error)]
pub enum FileError {
    #[error("{path}: {source}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: {source}")]
    Mcap {
        path: String,
        #[source]
        source: mcap::McapError,
    },
}

/// Metadata records, by name: `hint.software`, `hint.scene`, `hint.lab`,
/// `hint.recording` at the start, `hint.drops` at a clean end.
pub type MetadataMap = BTreeMap<String, BTreeMap<String, String>>;

/// A recording being written. Chunks close at least every `flush_every`, so
/// a recorder killed with SIGKILL loses at most that much.
pub struct McapRecorder {
    path: String,
    writer: mcap::Writer<BufWriter<File>>,
    channel_ids: Vec<u16>,
    sequence: Vec<u32>,
    flush_every: Duration,
    last_flush: Instant,
    pub bytes_written_estimate: u64,
}

impl McapRecorder {
    pub fn create(
        path: &Path,
        channels: &[ChannelSpec],
        metadata: &MetadataMap,
        flush_every: Duration,
    ) -> Result<Self, FileError> {
        let name = path.display().to_string();
        let mcap_err = |source| FileError::Mcap {
            path: name.clone(),
            source,
        };
        let file = File::create(path).map_err(|source| FileError::Io {
            path: name.clone(),
            source,
        })?;
        let options = mcap::WriteOptions::new()
            .compression(None)
            .profile("")
            .library(concat!("hint-record ", env!("CARGO_PKG_VERSION")));
        let mut writer = options.create(BufWriter::new(file)).map_err(mcap_err)?;
        let mut channel_ids = Vec::with_capacity(channels.len());
        for c in channels {
            let schema = writer
                .add_schema(&c.schema_name, &c.schema_encoding, &c.schema_data)
                .map_err(mcap_err)?;
            let id = writer
                .add_channel(schema, &c.topic, &c.message_encoding, &BTreeMap::new())
                .map_err(mcap_err)?;
            channel_ids.push(id);
        }
        for (name, entries) in metadata {
            writer
                .write_metadata(&Metadata {
                    name: name.clone(),
                    metadata: entries.clone(),
                })
                .map_err(mcap_err)?;
        }
        writer.flush().map_err(mcap_err)?;
        Ok(Self {
            path: name,
            writer,
            sequence: vec![0; channel_ids.len()],
            channel_ids,
            flush_every,
            last_flush: Instant::now(),
            bytes_written_estimate: 0,
        })
    }

    fn err(&self) -> impl Fn(mcap::McapError) -> FileError + '_ {
        |source| FileError::Mcap {
            path: self.path.clone(),
            source,
        }
    }

    pub fn write(&mut self, frame: &Frame) -> Result<(), FileError> {
        let Some(&channel_id) = self.channel_ids.get(frame.channel) else {
            return Ok(());
        };
        let sequence = self.sequence[frame.channel];
        self.sequence[frame.channel] = sequence.wrapping_add(1);
        let header = MessageHeader {
            channel_id,
            sequence,
            log_time: frame.log_time,
            publish_time: frame.publish_time,
        };
        self.bytes_written_estimate += frame.data.len() as u64 + 31;
        let result = self.writer.write_to_known_channel(&header, &frame.data);
        result.map_err(self.err())
    }

    /// Closes the chunk and flushes to the file if `flush_every` has passed.
    pub fn maybe_flush(&mut self) -> Result<(), FileError> {
        if self.last_flush.elapsed() >= self.flush_every {
            self.last_flush = Instant::now();
            let result = self.writer.flush();
            result.map_err(self.err())?;
        }
        Ok(())
    }

    /// Writes the closing metadata, the summary and the footer.
    pub fn finish(mut self, metadata: &MetadataMap) -> Result<(), FileError> {
        for (name, entries) in metadata {
            let result = self.writer.write_metadata(&Metadata {
                name: name.clone(),
                metadata: entries.clone(),
            });
            result.map_err(self.err())?;
        }
        let result = self.writer.finish();
        result.map_err(self.err())?;
        Ok(())
    }
}

/// One message as read from a file.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordedMessage {
    pub topic: String,
    pub schema_name: String,
    pub message_encoding: String,
    pub log_time: u64,
    pub publish_time: u64,
    pub data: Vec<u8>,
}

/// A whole file, read.
#[derive(Debug, Default)]
pub struct Recording {
    pub messages: Vec<RecordedMessage>,
    pub metadata: MetadataMap,
    /// Why reading stopped early (a recorder killed mid-chunk): everything
    /// before the last complete chunk is in `messages`.
    pub truncated: Option<String>,
}

/// Reads every message and metadata record of an MCAP file, in file order.
pub fn read(path: &Path) -> Result<Recording, FileError> {
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| FileError::Io {
        path: name.clone(),
        source,
    })?;
    let mut recording = Recording::default();
    let stream = mcap::MessageStream::new_with_options(&bytes, Options::IgnoreEndMagic.into())
        .map_err(|source| FileError::Mcap {
            path: name.clone(),
            source,
        })?;
    for message in stream {
        match message {
            Ok(m) => recording.messages.push(RecordedMessage {
                topic: m.channel.topic.clone(),
                schema_name: m
                    .channel
                    .schema
                    .as_ref()
                    .map(|s| s.name.clone())
                    .unwrap_or_default(),
                message_encoding: m.channel.message_encoding.clone(),
                log_time: m.log_time,
                publish_time: m.publish_time,
                data: m.data.into_owned(),
            }),
            Err(e) => {
                recording.truncated = Some(e.to_string());
                break;
            }
        }
    }
    if let Ok(records) =
        mcap::read::LinearReader::new_with_options(&bytes, Options::IgnoreEndMagic.into())
    {
        for record in records {
            match record {
                Ok(Record::Metadata(m)) => {
                    recording.metadata.insert(m.name, m.metadata);
                }
                Ok(_) => {}
                Err(_) => break,
            }
        }
    }
    Ok(recording)
}
