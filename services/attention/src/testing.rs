//! Cues the crate's unit tests and its process tests build alike.

use hint_msgs::{BlimpId, DirectionalHint, HintSource, Label};

/// A blimp id from a name the test knows is valid.
pub fn id(name: &str) -> BlimpId {
    BlimpId::new(name).expect("a valid blimp id")
}

/// A spoken "left" (the command frame's −y), named `hint_id`, addressed to
/// `to` or to nobody.
pub fn left(hint_id: u64, to: Option<&str>) -> DirectionalHint {
    let h = DirectionalHint::new(
        HintSource::Voice,
        Label::new("decoder", "test").expect("a valid label"),
        hint_id,
        [0.0, -1.0],
        [0.0, 0.0],
        0.0,
        1.0,
    );
    match to {
        Some(b) => h.addressed_to(&id(b)),
        None => h,
    }
}
