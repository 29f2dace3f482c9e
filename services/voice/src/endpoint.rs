//! Energy-based end-pointing: 10 ms frames above a level (absolute, and
//! above the running noise floor) start an utterance; a stretch of quiet
//! (the hangover) ends it. The pre-roll keeps the soft onset that crossed
//! the threshold late.

use serde::Deserialize;
use std::collections::VecDeque;

const FRAME: usize = 160; // 10 ms at 16 kHz

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EndpointConfig {
    /// A frame is speech above this RMS level (dB full scale)...
    pub threshold_dbfs: f64,
    /// ...and this far above the running noise floor.
    pub above_floor_db: f64,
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
            threshold_dbfs: -40.0,
            above_floor_db: 10.0,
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
    floor_db: f64,
    at: u64,
    start: u64,
    last_voiced_end: u64,
    /// The utterance as it will be closed if no speech comes back, made
    /// once the quiet after it is as long as the tail a closed one keeps.
    early: Option<Segment>,
}

/// The quiet a closed utterance keeps after its last voiced frame.
const TAIL_MS: u32 = 150;

fn frames(ms: u32) -> u32 {
    (ms / 10).max(1)
}

impl Endpointer {
    pub fn new(cfg: EndpointConfig) -> Self {
        Self {
            cfg,
            pending: Vec::new(),
            preroll: VecDeque::new(),
            current: None,
            voiced_run: 0,
            quiet_run: 0,
            floor_db: -90.0,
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
        let energy = frame.iter().map(|&s| (s as f64).powi(2)).sum::<f64>() / FRAME as f64;
        let db = 10.0 * (energy / (32768.0f64 * 32768.0)).max(1e-12).log10();
        let voiced = db > self.cfg.threshold_dbfs && db > self.floor_db + self.cfg.above_floor_db;
        self.at += FRAME as u64;
        if !voiced {
            // The floor follows quiet frames quickly down, slowly up.
            let rate = if db < self.floor_db { 0.2 } else { 0.01 };
            self.floor_db += rate * (db - self.floor_db);
        }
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
}
