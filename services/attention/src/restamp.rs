//! Giving a cue to a blimp: express it with that blimp's pose.
//!
//! A producer stamps a cue with the pose of the blimp it watches (`pose_of`).
//! When the router gives the cue to another blimp, the pose must be that
//! blimp's, since the filter measures bearings from it. The direction then
//! depends on what kind of cue it is (`HintSource::is_world_fixed`): "left"
//! is the addressee's own left, so a spoken direction stays as it is in the
//! command frame; a pointing arm shows a way across the room, so a gesture's
//! direction is turned from the old heading's frame into the new one's.

use hint_intent::frames::{command_to_world, world_to_command};
use hint_msgs::{BlimpId, DirectionalHint, Pose};
use nalgebra::Vector2;

/// What [`for_blimp`] did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Restamped {
    /// The cue already carried the addressee's pose, or a pose of no blimp
    /// (typed with an explicit pose): only the addressee was set.
    AsIs(DirectionalHint),
    /// The pose (and for a gesture the direction) was the addressee's.
    Moved(DirectionalHint),
    /// The cue carries another blimp's pose and the addressee has none.
    NoPose,
}

/// `hint` as evidence for `blimp`, given `blimp`'s latest tracked pose.
pub fn for_blimp(hint: &DirectionalHint, blimp: &BlimpId, pose: Option<&Pose>) -> Restamped {
    let mut out = hint.addressed_to(blimp);
    match hint.pose_of() {
        None => return Restamped::AsIs(out),
        Some(b) if &b == blimp => return Restamped::AsIs(out),
        Some(_) => {}
    }
    let Some(p) = pose.filter(|p| p.is_tracked()) else {
        return Restamped::NoPose;
    };
    let world_fixed = hint.source().map(|s| s.is_world_fixed()).unwrap_or(false);
    if world_fixed {
        let d = Vector2::new(hint.direction[0], hint.direction[1]);
        let w = command_to_world(d, hint.heading);
        let c = world_to_command(w, p.heading);
        out.direction = [c.x, c.y];
    }
    out.position = [p.position[0], p.position[1]];
    out.heading = p.heading;
    out.header.source_stamp_ns = p.header.source_stamp_ns;
    Restamped::Moved(out.with_pose_of(blimp))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::id;
    use hint_msgs::{HintSource, Label};
    use std::f64::consts::FRAC_PI_2;

    /// "Right" ((0,1) in the command frame), said or pointed while blimp one
    /// faced +x.
    fn right_from_one(source: HintSource) -> DirectionalHint {
        DirectionalHint::new(
            source,
            Label::new("d", "test").unwrap(),
            1,
            [0.0, 1.0],
            [0.0, 0.0],
            0.0,
            1.0,
        )
        .with_pose_of(&id("one"))
    }

    /// Blimp two at (3, 4) facing +y.
    fn two_facing_y() -> Pose {
        let mut p = Pose::tracked([3.0, 4.0, 1.0], [0.0; 3], FRAC_PI_2);
        p.header.source_stamp_ns = 77;
        p
    }

    /// `right_from_one(source)` given to blimp two, which must move it.
    fn right_from_one_given_to_two(source: HintSource) -> DirectionalHint {
        match for_blimp(&right_from_one(source), &id("two"), Some(&two_facing_y())) {
            Restamped::Moved(h) => h,
            other => panic!("expected a moved cue, got {other:?}"),
        }
    }

    #[test]
    fn a_spoken_right_stays_the_addressees_right_from_its_own_pose() {
        let h = right_from_one_given_to_two(HintSource::Voice);
        assert_eq!(h.direction, [0.0, 1.0]);
        assert_eq!((h.position, h.heading), ([3.0, 4.0], FRAC_PI_2));
        assert_eq!(h.pose_of(), Some(id("two")));
        assert_eq!(h.addressee(), Some(id("two")));
        assert_eq!(h.header.source_stamp_ns, 77);
    }

    #[test]
    fn a_pointed_way_stays_the_same_way_across_the_room() {
        // Pointed "right" of one (facing +x) is world −y. Two faces +y, so
        // world −y is straight behind it: command (−1, 0).
        let h = right_from_one_given_to_two(HintSource::Gesture);
        assert!(
            (h.direction[0] + 1.0).abs() < 1e-12 && h.direction[1].abs() < 1e-12,
            "{h:?}"
        );
    }

    #[test]
    fn a_cue_with_the_addressees_own_pose_or_no_blimps_pose_is_kept() {
        let h = right_from_one(HintSource::Gesture);
        assert_eq!(
            for_blimp(&h, &id("one"), None),
            Restamped::AsIs(h.addressed_to(&id("one")))
        );
        let mut typed = h;
        typed.pose_of = Default::default();
        assert!(matches!(
            for_blimp(&typed, &id("two"), None),
            Restamped::AsIs(_)
        ));
    }

    #[test]
    fn without_a_tracked_pose_of_the_addressee_the_cue_cannot_be_moved() {
        let h = right_from_one(HintSource::Voice);
        assert_eq!(for_blimp(&h, &id("two"), None), Restamped::NoPose);
        assert_eq!(
            for_blimp(&h, &id("two"), Some(&Pose::lost())),
            Restamped::NoPose
        );
    }
}
