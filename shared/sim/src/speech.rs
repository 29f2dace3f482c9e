//! The four spoken directions, how a person picks one, and a recognizer model.

use nalgebra::Vector2;
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};
use std::f64::consts::FRAC_PI_4;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Word {
    Straight,
    Right,
    Left,
    Back,
}

impl Word {
    pub const ALL: [Word; 4] = [Word::Straight, Word::Right, Word::Left, Word::Back];

    /// The direction the word means in the command frame ((1,0) forward, (0,1) right).
    pub fn command_direction(self) -> Vector2<f64> {
        match self {
            Word::Straight => Vector2::new(1.0, 0.0),
            Word::Right => Vector2::new(0.0, 1.0),
            Word::Left => Vector2::new(0.0, -1.0),
            Word::Back => Vector2::new(-1.0, 0.0),
        }
    }

    /// The word nearest a bearing (radians, positive to the right): four 90° sectors.
    pub fn for_bearing(bearing_right: f64) -> Word {
        let b = hint_intent::frames::wrap_pi(bearing_right);
        if b.abs() <= FRAC_PI_4 {
            Word::Straight
        } else if b.abs() >= 3.0 * FRAC_PI_4 {
            Word::Back
        } else if b > 0.0 {
            Word::Right
        } else {
            Word::Left
        }
    }

    /// Only "left" or "right", by the side the bearing is on (to redirect around an obstacle).
    pub fn side_of(bearing_right: f64) -> Word {
        if hint_intent::frames::wrap_pi(bearing_right) >= 0.0 {
            Word::Right
        } else {
            Word::Left
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SpeechParams {
    /// Probability that the recognizer returns a different word than was said
    /// (uniformly one of the other three). A few percent for a four-word grammar.
    pub word_error_rate: f64,
    /// From the start of the utterance to the decoded word reaching the filter, s.
    pub decode_latency_s: f64,
}

impl Default for SpeechParams {
    fn default() -> Self {
        Self {
            word_error_rate: 0.05,
            decode_latency_s: 1.0,
        }
    }
}

/// The speech recognizer as the lab sees it: a word in, maybe another word out, later.
#[derive(Debug, Clone)]
pub struct Recognizer {
    params: SpeechParams,
    rng: Xoshiro256PlusPlus,
}

impl Recognizer {
    pub fn new(params: SpeechParams, seed: u64) -> Self {
        Self {
            params,
            rng: Xoshiro256PlusPlus::seed_from_u64(seed),
        }
    }

    pub fn latency(&self) -> f64 {
        self.params.decode_latency_s
    }

    /// A goal's name out of `goals` names: misheard at the word error rate,
    /// as uniformly one of the others.
    pub fn decode_name(&mut self, said: usize, goals: usize) -> usize {
        if goals < 2 || self.rng.random::<f64>() >= self.params.word_error_rate {
            return said;
        }
        let other = self.rng.random_range(0..goals - 1);
        if other >= said {
            other + 1
        } else {
            other
        }
    }

    pub fn decode(&mut self, said: Word) -> Word {
        if self.rng.random::<f64>() >= self.params.word_error_rate {
            return said;
        }
        let others: Vec<Word> = Word::ALL.into_iter().filter(|w| *w != said).collect();
        others[self.rng.random_range(0..others.len())]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hint_intent::frames::bearing_right;

    #[test]
    fn a_target_on_the_robots_right_in_the_z_up_world_gets_right() {
        // Robot at the origin facing +x; (0, −2) is clockwise from above: its right.
        let b = bearing_right(Vector2::zeros(), 0.0, Vector2::new(0.0, -2.0));
        assert_eq!(Word::for_bearing(b), Word::Right);
        let b = bearing_right(Vector2::zeros(), 0.0, Vector2::new(0.0, 2.0));
        assert_eq!(Word::for_bearing(b), Word::Left);
        // Facing +y, a target at +x is on the right.
        let b = bearing_right(
            Vector2::zeros(),
            std::f64::consts::FRAC_PI_2,
            Vector2::new(3.0, 0.5),
        );
        assert_eq!(Word::for_bearing(b), Word::Right);
        assert_eq!(Word::side_of(b), Word::Right);
        let b = bearing_right(Vector2::zeros(), 0.0, Vector2::new(3.0, 0.5));
        assert_eq!(Word::for_bearing(b), Word::Straight);
        assert_eq!(Word::side_of(b), Word::Left);
        let b = bearing_right(Vector2::zeros(), 0.0, Vector2::new(-3.0, 0.5));
        assert_eq!(Word::for_bearing(b), Word::Back);
    }

    #[test]
    fn right_means_clockwise_of_the_heading_in_the_world() {
        let w = hint_intent::frames::command_to_world(Word::Right.command_direction(), 0.0);
        assert!((w - Vector2::new(0.0, -1.0)).norm() < 1e-12);
    }

    #[test]
    fn a_goal_name_is_misheard_at_the_word_error_rate_as_another_goal() {
        let mut r = Recognizer::new(
            SpeechParams {
                word_error_rate: 0.2,
                decode_latency_s: 1.0,
            },
            4,
        );
        let heard: Vec<usize> = (0..5000).map(|_| r.decode_name(2, 8)).collect();
        let wrong = heard.iter().filter(|&&h| h != 2).count();
        assert!((wrong as f64 / 5000.0 - 0.2).abs() < 0.02, "{wrong}");
        assert!(heard.iter().all(|&h| h < 8));
        for g in [0, 1, 3, 7] {
            assert!(heard.contains(&g), "every other goal can be heard: {g}");
        }
        assert_eq!(r.decode_name(0, 1), 0);
    }

    #[test]
    fn the_recognizer_errs_at_its_word_error_rate() {
        let mut r = Recognizer::new(
            SpeechParams {
                word_error_rate: 0.2,
                decode_latency_s: 1.0,
            },
            3,
        );
        let n = 5000;
        let wrong = (0..n)
            .filter(|_| r.decode(Word::Left) != Word::Left)
            .count();
        assert!((wrong as f64 / n as f64 - 0.2).abs() < 0.02, "{wrong}");
        let mut perfect = Recognizer::new(
            SpeechParams {
                word_error_rate: 0.0,
                decode_latency_s: 1.0,
            },
            3,
        );
        assert!((0..100).all(|_| perfect.decode(Word::Back) == Word::Back));
    }
}
