//! What the loop says about its frames: the counts (every 10 s and at the
//! end), and hands that start to disagree (once, not on every frame).

use crate::sight::Sight;
use tracing::info;

/// Hands that point different ways give no hint: logged once when they
/// start to disagree (with their directions), not on every frame.
#[derive(Debug, Default)]
pub struct Disagreement {
    now: bool,
}

impl Disagreement {
    /// Whether this frame began a disagreement (then it was logged).
    pub fn observe(&mut self, seen: &Sight) -> bool {
        let now = !seen.disagreeing.is_empty();
        let began = now && !self.now;
        if began {
            let image_deg: Vec<String> = seen
                .disagreeing_deg()
                .iter()
                .map(|a| format!("{a:.0}"))
                .collect();
            info!(
                image_deg = image_deg.join(", "),
                "hands point different ways: no hint while they disagree"
            );
        }
        self.now = now;
        began
    }
}

/// What the 10-second and the final log line report.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct FrameCounts {
    pub frames: u64,
    pub with_hand: u64,
    pub corrupt: u64,
}

impl FrameCounts {
    /// One line: the counts, the frame rate over `elapsed_s`, the hints.
    pub fn log(&self, elapsed_s: f64, hints: u64, what: &str) {
        let fps = if elapsed_s > 0.0 {
            self.frames as f64 / elapsed_s
        } else {
            0.0
        };
        info!(
            frames = self.frames,
            with_hand = self.with_hand,
            corrupt = self.corrupt,
            fps = format!("{fps:.1}"),
            hints,
            "{what}"
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sight(disagreeing: Vec<[f64; 2]>) -> Sight {
        Sight {
            hands: Vec::new(),
            gesture: None,
            image_direction: None,
            world_direction: None,
            confidence: 0.0,
            disagreeing,
        }
    }

    #[test]
    fn a_disagreement_is_noted_when_it_begins_not_on_every_frame() {
        let mut d = Disagreement::default();
        let apart = || sight(vec![[1.0, 0.0], [0.0, -1.0]]);
        assert!(!d.observe(&sight(Vec::new())));
        assert!(d.observe(&apart()), "they begin to disagree");
        assert!(!d.observe(&apart()), "still: not again");
        assert!(!d.observe(&sight(Vec::new())), "they agree");
        assert!(d.observe(&apart()), "a new disagreement");
    }
}
