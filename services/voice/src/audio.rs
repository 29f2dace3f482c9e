//! Audio in: a WAV file, raw mono s16 on stdin, or (feature `mic`) a
//! microphone; every source hands out 16 kHz mono i16 chunks through the
//! same [`AudioSource`] shape, resampled by [`Resampler`].

use std::io::Read;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use thiserror::Error;

/// What every decoder here wants.
pub const DECODER_RATE: u32 = 16_000;
/// 20 ms at 16 kHz: the chunk every source hands out.
pub const CHUNK: usize = 320;

#[derive(Debug, Error)]
pub enum AudioError {
    #[error("opening WAV {path}: {source}")]
    Wav { path: PathBuf, source: hound::Error },
    #[error("WAV {path}: {why}")]
    WavFormat { path: PathBuf, why: String },
    #[error("reading stdin: {0}")]
    Stdin(std::io::Error),
    #[cfg(feature = "mic")]
    #[error("microphone: {0}")]
    Mic(String),
}

/// A source of 16 kHz mono audio, chunk by chunk; `None` at the end.
pub trait AudioSource: Send {
    fn next_chunk(&mut self) -> Result<Option<Vec<i16>>, AudioError>;
    fn describe(&self) -> String;
}

/// Band-limited resampling by a windowed sinc (Hann, 16 zero crossings),
/// streaming: chunks in, chunks out, the tail kept for the next call.
pub struct Resampler {
    step: f64,
    cutoff: f64,
    pos: f64,
    history: Vec<f32>,
}

const HALF_TAPS: usize = 16;

impl Resampler {
    pub fn new(from_hz: u32, to_hz: u32) -> Self {
        let step = from_hz as f64 / to_hz as f64;
        Self {
            step,
            cutoff: (1.0 / step).min(1.0) * 0.95,
            pos: HALF_TAPS as f64,
            history: vec![0.0; HALF_TAPS],
        }
    }

    pub fn is_identity(&self) -> bool {
        self.step == 1.0
    }

    pub fn push(&mut self, input: &[i16]) -> Vec<i16> {
        if self.is_identity() {
            return input.to_vec();
        }
        self.history.extend(input.iter().map(|&s| s as f32));
        let reach = (HALF_TAPS as f64 / self.cutoff).ceil() as usize;
        let mut out = Vec::with_capacity((input.len() as f64 / self.step) as usize + 1);
        while (self.pos as usize) + reach + 1 < self.history.len() {
            let centre = self.pos;
            let lo = (centre as usize).saturating_sub(reach);
            let hi = centre as usize + reach + 1;
            let mut acc = 0.0f64;
            let mut norm = 0.0f64;
            for (i, &s) in self.history[lo..hi].iter().enumerate() {
                let x = (lo + i) as f64 - centre;
                let t = x * self.cutoff;
                let sinc = if t.abs() < 1e-9 {
                    1.0
                } else {
                    (std::f64::consts::PI * t).sin() / (std::f64::consts::PI * t)
                };
                let w = x / (reach as f64 + 1.0);
                let hann = 0.5 + 0.5 * (std::f64::consts::PI * w).cos();
                let k = sinc * hann;
                acc += k * s as f64;
                norm += k;
            }
            out.push((acc / norm).round().clamp(i16::MIN as f64, i16::MAX as f64) as i16);
            self.pos += self.step;
        }
        // Keep what the next outputs still reach back to.
        let keep_from = (self.pos as usize).saturating_sub(reach + 1);
        self.history.drain(..keep_from);
        self.pos -= keep_from as f64;
        out
    }
}

/// Downmix interleaved frames to mono.
fn mono(samples: &[i16], channels: usize) -> Vec<i16> {
    if channels == 1 {
        return samples.to_vec();
    }
    samples
        .chunks(channels)
        .map(|f| (f.iter().map(|&s| s as i32).sum::<i32>() / channels as i32) as i16)
        .collect()
}

/// Reads a whole WAV file (any rate, mono or interleaved, 16-bit int or
/// 32-bit float) as 16 kHz mono.
pub fn read_wav(path: &Path) -> Result<Vec<i16>, AudioError> {
    let mut reader = hound::WavReader::open(path).map_err(|source| AudioError::Wav {
        path: path.into(),
        source,
    })?;
    let spec = reader.spec();
    let bad = |why: String| AudioError::WavFormat {
        path: path.into(),
        why,
    };
    let samples: Vec<i16> = match (spec.sample_format, spec.bits_per_sample) {
        (hound::SampleFormat::Int, 16) => reader
            .samples::<i16>()
            .collect::<Result<_, _>>()
            .map_err(|e| bad(e.to_string()))?,
        // Recorders write 24 and 32 bits, old tools 8: the top 16 bits.
        (hound::SampleFormat::Int, b @ (8 | 24 | 32)) => reader
            .samples::<i32>()
            .map(|s| s.map(|v| to_16_bits(v, b)))
            .collect::<Result<_, _>>()
            .map_err(|e| bad(e.to_string()))?,
        (hound::SampleFormat::Float, 32) => reader
            .samples::<f32>()
            .map(|s| s.map(|v| (v.clamp(-1.0, 1.0) * 32767.0) as i16))
            .collect::<Result<_, _>>()
            .map_err(|e| bad(e.to_string()))?,
        (f, b) => return Err(bad(format!("{b}-bit {f:?} samples are not supported"))),
    };
    let samples = mono(&samples, spec.channels as usize);
    let mut r = Resampler::new(spec.sample_rate, DECODER_RATE);
    let mut out = r.push(&samples);
    // Flush the resampler's tail with silence.
    out.extend(r.push(&vec![0; spec.sample_rate as usize / 20]));
    Ok(out)
}

/// A `bits`-bit integer sample as 16 bits (hound gives 8-bit samples
/// signed already).
fn to_16_bits(v: i32, bits: u16) -> i16 {
    if bits >= 16 {
        (v >> (bits - 16)) as i16
    } else {
        (v << (16 - bits)) as i16
    }
}

/// A WAV file, optionally paced at real time (as a microphone would give it).
pub struct WavSource {
    path: PathBuf,
    samples: Vec<i16>,
    at: usize,
    realtime: bool,
    started: Option<Instant>,
}

impl WavSource {
    pub fn open(path: &Path, realtime: bool) -> Result<Self, AudioError> {
        Ok(Self {
            path: path.into(),
            samples: read_wav(path)?,
            at: 0,
            realtime,
            started: None,
        })
    }
}

impl AudioSource for WavSource {
    fn next_chunk(&mut self) -> Result<Option<Vec<i16>>, AudioError> {
        if self.at >= self.samples.len() {
            return Ok(None);
        }
        let end = (self.at + CHUNK).min(self.samples.len());
        if self.realtime {
            let started = *self.started.get_or_insert_with(Instant::now);
            let due = started + Duration::from_secs_f64(end as f64 / DECODER_RATE as f64);
            if let Some(wait) = due.checked_duration_since(Instant::now()) {
                std::thread::sleep(wait);
            }
        }
        let chunk = self.samples[self.at..end].to_vec();
        self.at = end;
        Ok(Some(chunk))
    }

    fn describe(&self) -> String {
        format!("WAV {}", self.path.display())
    }
}

/// Raw mono s16le at `rate` Hz on stdin (e.g. `arecord -f S16_LE -r 16000 -c 1 -t raw |`).
pub struct StdinSource {
    rate: u32,
    resampler: Resampler,
    buf: Vec<u8>,
}

impl StdinSource {
    pub fn new(rate: u32) -> Self {
        Self {
            rate,
            resampler: Resampler::new(rate, DECODER_RATE),
            buf: Vec::new(),
        }
    }
}

impl AudioSource for StdinSource {
    fn next_chunk(&mut self) -> Result<Option<Vec<i16>>, AudioError> {
        let want = (CHUNK as u64 * self.rate as u64 / DECODER_RATE as u64) as usize * 2;
        let mut stdin = std::io::stdin().lock();
        loop {
            let mut tmp = vec![0u8; want.max(2)];
            let n = stdin.read(&mut tmp).map_err(AudioError::Stdin)?;
            if n == 0 {
                return Ok(None);
            }
            self.buf.extend_from_slice(&tmp[..n]);
            let whole = self.buf.len() / 2 * 2;
            if whole == 0 {
                continue;
            }
            let samples: Vec<i16> = self.buf[..whole]
                .chunks_exact(2)
                .map(|b| i16::from_le_bytes([b[0], b[1]]))
                .collect();
            self.buf.drain(..whole);
            return Ok(Some(self.resampler.push(&samples)));
        }
    }

    fn describe(&self) -> String {
        format!("raw s16le mono at {} Hz on stdin", self.rate)
    }
}

#[cfg(feature = "mic")]
pub use mic::MicSource;

#[cfg(feature = "mic")]
mod mic {
    //! The default input device through cpal (ALSA or PulseAudio).
    use super::*;
    use cpal::traits::{DeviceTrait, HostTrait, StreamTrait};
    use std::sync::mpsc::{sync_channel, Receiver};

    pub struct MicSource {
        name: String,
        rx: Receiver<Vec<i16>>,
        resampler: Resampler,
        _stream: cpal::Stream,
    }

    // cpal's Stream is !Send on some hosts; it is only kept alive here, never
    // touched from another thread after creation.
    unsafe impl Send for MicSource {}

    impl MicSource {
        pub fn open() -> Result<Self, AudioError> {
            let host = cpal::default_host();
            let device = host
                .default_input_device()
                .ok_or_else(|| AudioError::Mic("no default input device".into()))?;
            let name = device.name().unwrap_or_else(|_| "?".into());
            let config = device
                .default_input_config()
                .map_err(|e| AudioError::Mic(e.to_string()))?;
            let channels = config.channels() as usize;
            let rate = config.sample_rate().0;
            let (tx, rx) = sync_channel::<Vec<i16>>(256);
            let err = |e| tracing::warn!(error = %e, "microphone stream error");
            let stream = match config.sample_format() {
                cpal::SampleFormat::I16 => device.build_input_stream(
                    &config.into(),
                    move |data: &[i16], _: &_| {
                        let _ = tx.try_send(super::mono(data, channels));
                    },
                    err,
                    None,
                ),
                cpal::SampleFormat::F32 => device.build_input_stream(
                    &config.into(),
                    move |data: &[f32], _: &_| {
                        let s: Vec<i16> = data
                            .iter()
                            .map(|v| (v.clamp(-1.0, 1.0) * 32767.0) as i16)
                            .collect();
                        let _ = tx.try_send(super::mono(&s, channels));
                    },
                    err,
                    None,
                ),
                f => {
                    return Err(AudioError::Mic(format!(
                        "sample format {f:?} not supported"
                    )))
                }
            }
            .map_err(|e| AudioError::Mic(e.to_string()))?;
            stream.play().map_err(|e| AudioError::Mic(e.to_string()))?;
            Ok(Self {
                name: format!("{name} at {rate} Hz"),
                rx,
                resampler: Resampler::new(rate, DECODER_RATE),
                _stream: stream,
            })
        }
    }

    impl AudioSource for MicSource {
        fn next_chunk(&mut self) -> Result<Option<Vec<i16>>, AudioError> {
            match self.rx.recv() {
                Ok(c) => Ok(Some(self.resampler.push(&c))),
                Err(_) => Ok(None),
            }
        }
        fn describe(&self) -> String {
            format!("microphone {}", self.name)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tone(rate: u32, hz: f64, secs: f64) -> Vec<i16> {
        (0..(rate as f64 * secs) as usize)
            .map(|i| {
                ((2.0 * std::f64::consts::PI * hz * i as f64 / rate as f64).sin() * 10_000.0) as i16
            })
            .collect()
    }

    #[test]
    fn resampling_22050_to_16k_keeps_length_and_a_500hz_tone() {
        let input = tone(22_050, 500.0, 1.0);
        let mut r = Resampler::new(22_050, 16_000);
        let mut out = Vec::new();
        for c in input.chunks(441) {
            out.extend(r.push(c));
        }
        assert!((out.len() as i64 - 16_000).abs() < 60, "{}", out.len());
        let expected = tone(16_000, 500.0, 1.0);
        // Compare after the filter's delay-free start: amplitude kept within 5 %.
        let rms = |s: &[i16]| {
            (s.iter().map(|&v| (v as f64).powi(2)).sum::<f64>() / s.len() as f64).sqrt()
        };
        let (a, b) = (rms(&out[1000..15_000]), rms(&expected[1000..15_000]));
        assert!((a / b - 1.0).abs() < 0.05, "{a} vs {b}");
    }

    #[test]
    fn a_tone_above_the_new_nyquist_is_removed() {
        let input = tone(44_100, 12_000.0, 0.5);
        let mut r = Resampler::new(44_100, 16_000);
        let out = r.push(&input);
        let rms = (out[500..7000]
            .iter()
            .map(|&v| (v as f64).powi(2))
            .sum::<f64>()
            / 6500.0)
            .sqrt();
        assert!(rms < 300.0, "aliased energy {rms}");
    }

    #[test]
    fn a_wav_at_22050_reads_as_16k_mono() {
        let dir = std::env::temp_dir().join(format!("hint-voice-wav-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("t.wav");
        let spec = hound::WavSpec {
            channels: 2,
            sample_rate: 22_050,
            bits_per_sample: 16,
            sample_format: hound::SampleFormat::Int,
        };
        let mut w = hound::WavWriter::create(&path, spec).unwrap();
        for s in tone(22_050, 300.0, 0.5) {
            w.write_sample(s).unwrap();
            w.write_sample(s).unwrap();
        }
        w.finalize().unwrap();
        let out = read_wav(&path).unwrap();
        assert!((out.len() as i64 - 8000).abs() < 900, "{}", out.len());
        std::fs::remove_dir_all(dir).ok();
    }

    #[test]
    fn a_wav_of_8_24_or_32_bits_reads_as_its_16_bit_twin() {
        let dir = std::env::temp_dir().join(format!("hint-voice-bits-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let samples = tone(16_000, 300.0, 0.2);
        let write = |bits: u16| {
            let path = dir.join(format!("{bits}.wav"));
            let spec = hound::WavSpec {
                channels: 1,
                sample_rate: 16_000,
                bits_per_sample: bits,
                sample_format: hound::SampleFormat::Int,
            };
            let mut w = hound::WavWriter::create(&path, spec).unwrap();
            for &s in &samples {
                let v = i32::from(s);
                match bits {
                    8 => w.write_sample((v >> 8) as i8).unwrap(),
                    16 => w.write_sample(s).unwrap(),
                    _ => w.write_sample(v << (bits - 16)).unwrap(),
                }
            }
            w.finalize().unwrap();
            read_wav(&path).unwrap()
        };
        let twin = write(16);
        for bits in [24, 32] {
            assert_eq!(write(bits), twin, "{bits} bits");
        }
        // 8 bits keep the top byte: within one step of 256.
        let coarse = write(8);
        assert_eq!(coarse.len(), twin.len());
        let worst = coarse
            .iter()
            .zip(&twin)
            .map(|(a, b)| (i32::from(*a) - i32::from(*b)).abs())
            .max()
            .unwrap();
        assert!(worst <= 512, "{worst}");
        std::fs::remove_dir_all(dir).ok();
    }
}
