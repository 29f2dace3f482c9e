//! Energy-based end-pointing: 10 ms frames well above the noise floor
//! (and above an absolute level) start an utterance; a stretch of quiet
//! (the hangover) ends it. The pre-roll keeps the soft onset that crossed
//! the threshold late. Two ways to find the floor ([`Floor`]): `running`
//! (the default, what the corpus figures were measured with) and
//! `minimum`, which does not depend on the microphone's level.

use crate::highpass::HighPass;
use serde::Deserialize;
use std::collections::VecDeque;

const FRAME: usize = 160; // 10 ms at 16 kHz

/// How the end-pointer finds the noise floor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Floor {
    /// Follows the frames that are not speech, quickly down and slowly up,
    /// from -90 dBFS, over the whole band. A steady noise above
    /// `threshold_dbfs` from the start is never floor (every frame is
    /// speech): the input is then one `max_utterance_ms` cut after another,
    /// and a quiet speaker under `threshold_dbfs` is not heard.
    Running,
    /// The quietest frame of the last `floor_window_ms` (speech has pauses
    /// and closures; a fan or a crowd does not go away), measured above
    /// `highpass_hz`: the level against the room, not against full scale,
    /// so a person twice as far from the microphone (6 dB quieter) is as
    /// much a speaker. `threshold_dbfs` then only keeps a silent room's
    /// microphone hiss from being speech (-60 is the value to use).
    Minimum,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EndpointConfig {
    /// How the floor is found.
    pub floor: Floor,
    /// A frame is speech above this RMS level (dB full scale)...
    pub threshold_dbfs: f64,
    /// ...and this far above the noise floor.
    pub above_floor_db: f64,
    /// [`Floor::Minimum`]: the floor is the quietest frame of this much of
    /// the recent input.
    pub floor_window_ms: u32,
    /// [`Floor::Minimum`]: levels are measured above this corner (Hz, an
    /// eighth-order high-pass; 0: the whole band). 300 Hz is the telephone
    /// band's lower edge: speech is understood above it, mains hum and a
    /// fan's tones lie below.
    pub highpass_hz: f64,
    /// Speech frames needed to start an utterance (ms).
    pub min_speech_ms: u32,
    /// Quiet that ends it (ms).
    pub hangover_ms: u32,
    /// Audio kept before the start (ms).
    pub preroll_ms: u32,
    /// Longest utterance; longer is cut (ms).
    pub max_utterance_ms: u32,
}

impl Default for EndpointConfig {
    fn default() -> Self {
        Self {
            floor: Floor::Running,
            threshold_dbfs: -40.0,
            above_floor_db: 10.0,
            floor_window_ms: 1500,
            highpass_hz: 300.0,
            min_speech_ms: 60,
            hangover_ms: 300,
            preroll_ms: 200,
            max_utterance_ms: 5000,
        }
    }
}

impl Segment {
    pub fn speech_ms(&self) -> u64 {
        (self.speech_end - self.speech_start) / 16
    }
}

/// A finished utterance: 16 kHz samples and where in the stream it lay.
#[derive(Debug, Clone)]
pub struct Segment {
    pub samples: Vec<i16>,
    /// Stream sample index of the first speech frame and one past the last.
    pub speech_start: u64,
    pub speech_end: u64,
}

pub struct Endpointer {
    cfg: EndpointConfig,
    pending: Vec<i16>,
    preroll: VecDeque<i16>,
    current: Option<Vec<i16>>,
    voiced_run: u32,
    quiet_run: u32,
    floor: FloorState,
    at: u64,
    start: u64,
    last_voiced_end: u64,
    /// The utterance as it will be closed if no speech comes back, made
    /// once the quiet after it is as long as the tail a closed one keeps.
    early: Option<Segment>,
}

/// Under one LSB RMS: exact digital silence (a file's padding, the pause
/// between files, a muted input), not a room's level.
const NO_SIGNAL_DBFS: f64 = -90.0;

/// The quiet a closed utterance keeps after its last voiced frame.
const TAIL_MS: u32 = 150;

fn frames(ms: u32) -> u32 {
    (ms / 10).max(1)
}

/// What each [`Floor`] keeps between frames.
enum FloorState {
    /// The floor (dB), learnt from the frames that are not speech.
    Running { floor_db: f64 },
    /// The recent frames' levels (dB, the newest last) and the filter they
    /// are measured through.
    Minimum {
        recent_db: VecDeque<f64>,
        highpass: Option<HighPass>,
    },
}

impl FloorState {
    fn new(cfg: &EndpointConfig) -> Self {
        match cfg.floor {
            Floor::Running => Self::Running { floor_db: -90.0 },
            Floor::Minimum => Self::Minimum {
                recent_db: VecDeque::new(),
                highpass: (cfg.highpass_hz > 0.0).then(|| HighPass::steep(cfg.highpass_hz)),
            },
        }
    }

    /// Whether a frame is speech: above `threshold_dbfs` and `above_floor_db`
    /// over the floor; then the floor learns from it.
    fn voiced(&mut self, cfg: &EndpointConfig, frame: &[i16]) -> bool {
        // dBFS of a frame's summed squares.
        let power = |energy: f64| {
            10.0 * (energy / FRAME as f64 / (32768.0f64 * 32768.0))
                .max(1e-12)
                .log10()
        };
        let speech =
            |db: f64, floor_db: f64| db > cfg.threshold_dbfs && db > floor_db + cfg.above_floor_db;
        match self {
            Self::Running { floor_db } => {
                let db = power(frame.iter().map(|&s| f64::from(s).powi(2)).sum());
                let voiced = speech(db, *floor_db);
                if !voiced {
                    // The floor follows quiet frames quickly down, slowly up.
                    let rate = if db < *floor_db { 0.2 } else { 0.01 };
                    *floor_db += rate * (db - *floor_db);
                }
                voiced
            }
            Self::Minimum {
                recent_db,
                highpass,
            } => {
                let db = power(match highpass {
                    Some(f) => frame.iter().map(|&s| f.step(f64::from(s)).powi(2)).sum(),
                    None => frame.iter().map(|&s| f64::from(s).powi(2)).sum(),
                });
                // The floor of the frames before this one; none yet (the
                // start, or only digital silence so far): the absolute
                // level alone decides.
                let floor_db = recent_db.iter().copied().reduce(f64::min);
                let voiced = speech(db, floor_db.unwrap_or(f64::NEG_INFINITY));
                // Padding and a muted input are no room to measure the floor in.
                if db > NO_SIGNAL_DBFS {
                    recent_db.push_back(db);
                    while recent_db.len() > frames(cfg.floor_window_ms) as usize {
                        recent_db.pop_front();
                    }
                }
                voiced
            }
        }
    }
}

impl Endpointer {
    pub fn new(cfg: EndpointConfig) -> Self {
        Self {
            floor: FloorState::new(&cfg),
            cfg,
            pending: Vec::new(),
            preroll: VecDeque::new(),
            current: None,
            voiced_run: 0,
            quiet_run: 0,
            at: 0,
            start: 0,
            last_voiced_end: 0,
            early: None,
        }
    }

    /// The open utterance exactly as it will be closed unless speech comes
    /// back before the hangover ends (then [`Endpointer::push`] returns a
    /// longer one): a listener may decode it while the hangover runs. Once
    /// per stretch of quiet; `None` when the hangover is no longer than
    /// the tail (the utterance closes at once).
    pub fn take_early(&mut self) -> Option<Segment> {
        self.early.take()
    }

    /// True while inside an utterance (a swap waits for this to clear).
    pub fn in_speech(&self) -> bool {
        self.current.is_some()
    }

    /// Feed samples; returns the utterances that ended in them.
    pub fn push(&mut self, samples: &[i16]) -> Vec<Segment> {
        self.pending.extend_from_slice(samples);
        let mut done = Vec::new();
        let whole = self.pending.len() / FRAME * FRAME;
        let pending = std::mem::take(&mut self.pending);
        for frame in pending[..whole].chunks_exact(FRAME) {
            if let Some(s) = self.frame(frame) {
                done.push(s);
            }
        }
        self.pending = pending[whole..].to_vec();
        done
    }

    /// End of input: an utterance still open ends here.
    pub fn finish(&mut self) -> Option<Segment> {
        let cur = self.current.take()?;
        Some(self.close(cur))
    }

    fn close(&mut self, mut samples: Vec<i16>) -> Segment {
        // Keep a little of the quiet after the last voiced frame, not all of the hangover.
        self.early = None;
        let tail = (self.at - self.last_voiced_end).min(u64::from(frames(TAIL_MS)) * FRAME as u64);
        let drop = (self.at - self.last_voiced_end - tail) as usize;
        samples.truncate(samples.len().saturating_sub(drop));
        self.voiced_run = 0;
        self.quiet_run = 0;
        Segment {
            samples,
            speech_start: self.start,
            speech_end: self.last_voiced_end,
        }
    }

    fn frame(&mut self, frame: &[i16]) -> Option<Segment> {
        let voiced = self.floor.voiced(&self.cfg, frame);
        self.at += FRAME as u64;
        match self.current.as_mut() {
            None => {
                self.preroll.extend(frame);
                let keep = (frames(self.cfg.preroll_ms) as usize
                    + frames(self.cfg.min_speech_ms) as usize)
                    * FRAME;
                while self.preroll.len() > keep {
                    self.preroll.pop_front();
                }
                self.voiced_run = if voiced { self.voiced_run + 1 } else { 0 };
                if self.voiced_run >= frames(self.cfg.min_speech_ms) {
                    self.start = self.at - u64::from(self.voiced_run) * FRAME as u64;
                    self.last_voiced_end = self.at;
                    self.current = Some(self.preroll.drain(..).collect());
                    self.quiet_run = 0;
                }
                None
            }
            Some(cur) => {
                cur.extend_from_slice(frame);
                if voiced {
                    self.quiet_run = 0;
                    self.last_voiced_end = self.at;
                    self.early = None;
                } else {
                    self.quiet_run += 1;
                    if self.quiet_run == frames(TAIL_MS)
                        && frames(self.cfg.hangover_ms) > self.quiet_run
                    {
                        self.early = Some(Segment {
                            samples: cur.clone(),
                            speech_start: self.start,
                            speech_end: self.last_voiced_end,
                        });
                    }
                }
                let too_long = cur.len() >= frames(self.cfg.max_utterance_ms) as usize * FRAME;
                if self.quiet_run >= frames(self.cfg.hangover_ms) || too_long {
                    let cur = self.current.take().unwrap();
                    return Some(self.close(cur));
                }
                None
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn burst(ms: usize, amp: f64) -> Vec<i16> {
        (0..ms * 16)
            .map(|i| ((i as f64 * 0.3).sin() * amp) as i16)
            .collect()
    }

    /// Bursts one after another: (ms, amplitude).
    fn bursts(parts: &[(usize, f64)]) -> Vec<i16> {
        parts.iter().flat_map(|&(ms, amp)| burst(ms, amp)).collect()
    }

    #[test]
    fn two_words_with_a_pause_between_are_two_utterances() {
        let mut e = Endpointer::new(EndpointConfig::default());
        let audio = bursts(&[
            (500, 20.0),
            (400, 8000.0),
            (600, 20.0),
            (300, 8000.0),
            (600, 20.0),
        ]);
        let mut segs = Vec::new();
        for c in audio.chunks(320) {
            segs.extend(e.push(c));
        }
        assert_eq!(segs.len(), 2, "{segs:?}");
        let ms = |s: u64| s / 16;
        assert!((ms(segs[0].speech_start) as i64 - 500).abs() <= 20);
        assert!((ms(segs[0].speech_end) as i64 - 900).abs() <= 20);
        assert!((ms(segs[1].speech_start) as i64 - 1500).abs() <= 20);
        assert!(!e.in_speech());
    }

    #[test]
    fn the_early_cut_is_the_utterance_that_closes_unless_speech_comes_back() {
        let mut e = Endpointer::new(EndpointConfig::default());
        let audio = bursts(&[(500, 20.0), (400, 8000.0), (200, 20.0)]);
        let mut segs = Vec::new();
        let mut early = Vec::new();
        for c in audio.chunks(320) {
            segs.extend(e.push(c));
            early.extend(e.take_early());
        }
        // 200 ms of quiet: past the 150 ms tail, short of the 300 ms hangover.
        assert!(segs.is_empty());
        assert_eq!(early.len(), 1);
        // Speech again: the early cut is void, and the next is a longer one.
        for c in burst(300, 8000.0).chunks(320) {
            segs.extend(e.push(c));
            assert!(e.take_early().is_none());
        }
        for c in burst(600, 20.0).chunks(320) {
            segs.extend(e.push(c));
            early.extend(e.take_early());
        }
        assert_eq!(segs.len(), 1, "{segs:?}");
        assert_eq!(early.len(), 2);
        assert_eq!(early[1].samples, segs[0].samples);
        assert_eq!(early[1].speech_end, segs[0].speech_end);
        assert!(early[0].samples.len() < segs[0].samples.len());
    }

    #[test]
    fn quiet_alone_is_no_utterance_and_an_open_one_ends_at_eof() {
        let mut e = Endpointer::new(EndpointConfig::default());
        assert!(e.push(&burst(1000, 30.0)).is_empty());
        assert!(e.finish().is_none());
        assert!(e.push(&burst(200, 8000.0)).is_empty());
        assert!(e.in_speech());
        let s = e.finish().unwrap();
        assert!(s.samples.len() >= 200 * 16);
    }

    /// The minimum floor as a quiet microphone's config sets it.
    fn minimum() -> EndpointConfig {
        EndpointConfig {
            floor: Floor::Minimum,
            threshold_dbfs: -60.0,
            ..EndpointConfig::default()
        }
    }

    fn utterances(cfg: EndpointConfig, audio: &[i16]) -> Vec<(u64, u64)> {
        let mut e = Endpointer::new(cfg);
        let mut segs = Vec::new();
        for c in audio.chunks(320) {
            segs.extend(e.push(c));
        }
        segs.extend(e.finish());
        segs.iter()
            .map(|s| (s.speech_start / 16, s.speech_end / 16))
            .collect()
    }

    #[test]
    fn with_the_minimum_floor_the_same_words_30_db_quieter_are_the_same_utterances() {
        let words = |gain: f64| {
            bursts(&[
                (500, 200.0 * gain),
                (400, 8000.0 * gain),
                (600, 200.0 * gain),
                (300, 8000.0 * gain),
                (600, 200.0 * gain),
            ])
        };
        let near = utterances(minimum(), &words(1.0));
        assert_eq!(near.len(), 2, "{near:?}");
        let far = utterances(minimum(), &words(0.03));
        // The running floor with its -40 dBFS does not hear them.
        assert!(utterances(EndpointConfig::default(), &words(0.03)).is_empty());
        assert_eq!(far.len(), 2, "{far:?}");
        for (a, b) in near.iter().zip(&far) {
            assert!(
                a.0.abs_diff(b.0) <= 20 && a.1.abs_diff(b.1) <= 20,
                "{near:?} {far:?}"
            );
        }
    }

    #[test]
    fn with_the_minimum_floor_digital_silence_is_not_the_rooms_floor() {
        // A pause of zeros, then a room at -55 dBFS with a word in it: the
        // room is the floor, not the zeros before it.
        let mut audio = vec![0i16; 16_000];
        audio.extend(bursts(&[(300, 80.0), (400, 8000.0), (800, 80.0)]));
        let u = utterances(minimum(), &audio);
        assert_eq!(u.len(), 1, "{u:?}");
        assert!(
            u[0].0.abs_diff(1300) <= 20 && u[0].1.abs_diff(1700) <= 20,
            "{u:?}"
        );
    }

    #[test]
    fn with_the_minimum_floor_a_steady_noise_is_floor_and_speech_over_it_the_utterance() {
        // A fan at -21 dBFS from the first sample, a word 20 dB over it.
        let audio = bursts(&[(3000, 3000.0), (400, 30_000.0), (1000, 3000.0)]);
        let u = utterances(minimum(), &audio);
        assert_eq!(u.len(), 1, "{u:?}");
        assert!(
            u[0].0.abs_diff(3000) <= 20 && u[0].1.abs_diff(3400) <= 20,
            "{u:?}"
        );
    }
}
