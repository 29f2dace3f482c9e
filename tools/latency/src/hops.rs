//! Latency per hop, read off the headers alone (every stamp is
//! CLOCK_MONOTONIC of one host, so stamps of two processes subtract).
//!
//! The chains the lab's messages carry:
//! - a pose's `source_stamp_ns` is the mocap frame's arrival, its `stamp_ns` the publish;
//! - a push increment's `source_stamp_ns` is its newest sample's pose stamp;
//! - an estimate's `evidence_stamp_ns` is the publish stamp of the increment
//!   or hint it is the step of (`evidence_kind` says which), its
//!   `source_stamp_ns` that evidence's own source stamp;
//! - a setpoint's `source_stamp_ns` is the stamp of the pose it steered by,
//!   its `pose_received_ns` when the radio took that pose off the bus (so
//!   the hop splits into IPC and the radio's compute), its `estimate_seq`
//!   the `seq` of the estimate it flew; the first setpoint to carry a pose
//!   is the one that pose made (the radio decides on every pose), later ones
//!   (made on an estimate, a push state or the heartbeat) reuse it;
//! - a cue routed to a blimp keeps the decoder and hint id of the cue as
//!   said, so the router's hop is the routed publish minus the said one.

use crate::histogram::{Durations, Quantiles};
use hint_msgs::{DirectionalHint, Estimate, EvidenceKind, Header, Pose, PushIncrement, Setpoint};
use serde::Serialize;
use std::collections::HashMap;

/// One hop (or chain of hops) of the lab.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Hop {
    MocapToPose,
    PoseToIncrement,
    IncrementToEstimate,
    EstimateToSetpoint,
    MocapToSetpoint,
    PoseToRadio,
    RadioCompute,
    SetpointPoseAge,
    PushToSetpoint,
    CueToRouted,
    HintToEstimate,
    HintToSetpoint,
}

impl Hop {
    pub const ALL: [Hop; 12] = [
        Hop::MocapToPose,
        Hop::PoseToIncrement,
        Hop::IncrementToEstimate,
        Hop::EstimateToSetpoint,
        Hop::MocapToSetpoint,
        Hop::PoseToRadio,
        Hop::RadioCompute,
        Hop::SetpointPoseAge,
        Hop::PushToSetpoint,
        Hop::CueToRouted,
        Hop::HintToEstimate,
        Hop::HintToSetpoint,
    ];

    /// The name in configs, flags, JSON and CSV.
    pub fn id(self) -> &'static str {
        match self {
            Hop::MocapToPose => "mocap_to_pose",
            Hop::PoseToIncrement => "pose_to_increment",
            Hop::IncrementToEstimate => "increment_to_estimate",
            Hop::EstimateToSetpoint => "estimate_to_setpoint",
            Hop::MocapToSetpoint => "mocap_to_setpoint",
            Hop::PoseToRadio => "pose_to_radio",
            Hop::RadioCompute => "radio_compute",
            Hop::SetpointPoseAge => "setpoint_pose_age",
            Hop::PushToSetpoint => "push_to_setpoint",
            Hop::CueToRouted => "cue_to_routed",
            Hop::HintToEstimate => "hint_to_estimate",
            Hop::HintToSetpoint => "hint_to_setpoint",
        }
    }

    /// What a person reads in the table.
    pub fn label(self) -> &'static str {
        match self {
            Hop::MocapToPose => "mocap frame → pose",
            Hop::PoseToIncrement => "pose → push increment",
            Hop::IncrementToEstimate => "push increment → estimate",
            Hop::EstimateToSetpoint => "estimate → setpoint",
            Hop::MocapToSetpoint => "mocap sample → setpoint",
            Hop::PoseToRadio => "pose → radio received (IPC)",
            Hop::RadioCompute => "radio received → setpoint (compute)",
            Hop::SetpointPoseAge => "setpoint on an older pose: the pose's age",
            Hop::PushToSetpoint => "mocap → increment → estimate → setpoint",
            Hop::CueToRouted => "cue said → routed to a blimp",
            Hop::HintToEstimate => "hint → estimate",
            Hop::HintToSetpoint => "hint → estimate → setpoint",
        }
    }

    pub fn parse(id: &str) -> Option<Hop> {
        Hop::ALL.into_iter().find(|h| h.id() == id)
    }

    pub fn ids() -> String {
        Hop::ALL.map(Hop::id).join(", ")
    }
}

/// An evidence estimate waiting for the first setpoint that flies it.
#[derive(Debug, Clone, Copy)]
struct PendingEstimate {
    stamp_ns: u64,
    kind: EvidenceKind,
    evidence_stamp_ns: u64,
    source_stamp_ns: u64,
}

/// Estimates remembered for matching setpoints to: the radio flies the
/// newest, so a few seconds' worth at 10 Hz is plenty.
const PENDING_ESTIMATES: usize = 64;

/// Cues remembered until the router gives them to a blimp (it does within
/// milliseconds, or drops them: no blimp named or attended).
const PENDING_CUES: usize = 64;

/// Every hop's histogram, fed message by message.
#[derive(Debug, Default)]
pub struct HopLatencies {
    hops: HashMap<Hop, Durations>,
    /// Evidence estimates by `seq`, not yet flown.
    pending: HashMap<u64, PendingEstimate>,
    /// Cues as said, by (decoder, hint id): their publish stamps.
    said: HashMap<(String, u64), u64>,
    /// The newest pose stamp a setpoint carried, per radio (publisher id).
    newest_setpoint_pose: HashMap<u64, u64>,
}

fn cue_key(h: &DirectionalHint) -> (String, u64) {
    (h.decoder.as_str().unwrap_or("?").to_string(), h.hint_id)
}

/// `later − earlier` when both are set and in order; a clock never runs back,
/// so anything else is a message that did not come through hint-bus.
fn elapsed(earlier: u64, later: u64) -> Option<u64> {
    (earlier != 0 && later >= earlier).then(|| later - earlier)
}

impl HopLatencies {
    fn record(&mut self, hop: Hop, ns: Option<u64>) {
        if let Some(ns) = ns {
            self.hops.entry(hop).or_default().record(ns);
        }
    }

    pub fn pose(&mut self, p: &Pose) {
        let h = &p.header;
        self.record(Hop::MocapToPose, elapsed(h.source_stamp_ns, h.stamp_ns));
    }

    pub fn increment(&mut self, m: &PushIncrement) {
        let h = &m.header;
        self.record(Hop::PoseToIncrement, elapsed(h.source_stamp_ns, h.stamp_ns));
    }

    pub fn estimate(&mut self, e: &Estimate) {
        let stamp = e.header.stamp_ns;
        let kind = match e.evidence_kind() {
            Ok(k @ (EvidenceKind::Push | EvidenceKind::Hint)) => k,
            // A heartbeat or an unknown code: no evidence to time.
            _ => return,
        };
        let hop = match kind {
            EvidenceKind::Push => Hop::IncrementToEstimate,
            _ => Hop::HintToEstimate,
        };
        self.record(hop, elapsed(e.evidence_stamp_ns, stamp));
        // seq 0 is also "no estimate" in a setpoint: never matched.
        if e.header.seq == 0 {
            return;
        }
        if self.pending.len() >= PENDING_ESTIMATES {
            // Never flown (the radio yields during a push): forget the oldest.
            if let Some(oldest) = self.pending.keys().min().copied() {
                self.pending.remove(&oldest);
            }
        }
        self.pending.insert(
            e.header.seq,
            PendingEstimate {
                stamp_ns: stamp,
                kind,
                evidence_stamp_ns: e.evidence_stamp_ns,
                source_stamp_ns: e.header.source_stamp_ns,
            },
        );
    }

    pub fn setpoint(&mut self, s: &Setpoint) {
        let h = &s.header;
        // Only the first setpoint to carry a pose is that pose's hop; a
        // later one (an estimate, a push state, the heartbeat woke the
        // radio) reuses it, and its stamp minus the pose's is the pose's age
        // (up to a mocap period and more), not a latency of the hop.
        let newest = self.newest_setpoint_pose.entry(h.publisher_id).or_insert(0);
        let pose_is_new = h.source_stamp_ns > *newest;
        *newest = (*newest).max(h.source_stamp_ns);
        if pose_is_new {
            self.record(Hop::MocapToSetpoint, elapsed(h.source_stamp_ns, h.stamp_ns));
            // Split only a chain in order (a replayed session shifts the stamps, not this).
            let ipc = elapsed(h.source_stamp_ns, s.pose_received_ns);
            let compute = elapsed(s.pose_received_ns, h.stamp_ns);
            if ipc.is_some() && compute.is_some() {
                self.record(Hop::PoseToRadio, ipc);
                self.record(Hop::RadioCompute, compute);
            }
        } else {
            self.record(Hop::SetpointPoseAge, elapsed(h.source_stamp_ns, h.stamp_ns));
        }
        if s.estimate_seq == 0 {
            return;
        }
        // Only the first setpoint that flies an estimate times it; later
        // ones measure how long the estimate stayed the newest.
        let Some(e) = self.pending.remove(&s.estimate_seq) else {
            return;
        };
        self.record(Hop::EstimateToSetpoint, elapsed(e.stamp_ns, h.stamp_ns));
        match e.kind {
            EvidenceKind::Push => {
                self.record(Hop::PushToSetpoint, elapsed(e.source_stamp_ns, h.stamp_ns))
            }
            _ => self.record(
                Hop::HintToSetpoint,
                elapsed(e.evidence_stamp_ns, h.stamp_ns),
            ),
        }
    }

    /// A cue as said or pointed (`hint/cue/direction`).
    pub fn cue(&mut self, h: &DirectionalHint) {
        if self.said.len() >= PENDING_CUES {
            // Dropped by the router (nobody to give it to): forget the oldest.
            if let Some(oldest) = self
                .said
                .iter()
                .min_by_key(|(_, t)| **t)
                .map(|(k, _)| k.clone())
            {
                self.said.remove(&oldest);
            }
        }
        self.said.insert(cue_key(h), h.header.stamp_ns);
    }

    /// A cue the router gave to a blimp (`hint/<blimp>/cue/routed`).
    pub fn routed(&mut self, h: &DirectionalHint) {
        if let Some(said) = self.said.remove(&cue_key(h)) {
            self.record(Hop::CueToRouted, elapsed(said, h.header.stamp_ns));
        }
    }

    pub fn quantiles(&self, hop: Hop) -> Option<Quantiles> {
        self.hops.get(&hop).and_then(Durations::quantiles)
    }

    /// Every hop with samples, in [`Hop::ALL`] order.
    pub fn measured(&self) -> Vec<(Hop, Quantiles)> {
        Hop::ALL
            .into_iter()
            .filter_map(|h| self.quantiles(h).map(|q| (h, q)))
            .collect()
    }
}

/// A header's age on arrival here: publish → this process's receive.
pub fn delivery_ns(header: &Header, received_ns: u64) -> Option<u64> {
    elapsed(header.stamp_ns, received_ns)
}

#[cfg(test)]
mod tests {
    use super::*;
    use hint_msgs::{Intent, SetpointMode};

    const MS: u64 = 1_000_000;

    fn stamped<T: hint_msgs::Message>(mut m: T, seq: u64, stamp: u64, source: u64) -> T {
        let h = m.header_mut();
        h.seq = seq;
        h.stamp_ns = stamp;
        h.source_stamp_ns = source;
        h.publisher_id = 7;
        m
    }

    fn estimate(kind: EvidenceKind, seq: u64, stamp: u64, evidence: u64, source: u64) -> Estimate {
        let i = Intent::new(0, [1.0, 0.0], [-1.0, 0.0, 0.0, -1.0], 0.1, 1.6, 0.5);
        let e = Estimate::new(seq, i, i, 0.0, &[1.0], kind, evidence).unwrap();
        stamped(e, seq, stamp, source)
    }

    fn setpoint(estimate_seq: u64, stamp: u64, pose_stamp: u64) -> Setpoint {
        let s = Setpoint::new(SetpointMode::Streaming, [0.1, 0.0, 0.0], 0.0, estimate_seq);
        stamped(s, 0, stamp, pose_stamp)
    }

    /// A hop's sample count and p50 in µs, to 10 µs (HDR keeps three
    /// significant figures).
    fn n_and_p50(h: &HopLatencies, hop: Hop) -> Option<(u64, u64)> {
        h.quantiles(hop)
            .map(|q| (q.n, (q.p50_us / 10.0).round() as u64 * 10))
    }

    #[test]
    fn a_push_chain_is_timed_hop_by_hop_and_end_to_end() {
        let mut h = HopLatencies::default();
        let pose_stamp = 100 * MS;
        h.pose(&stamped(
            Pose::tracked([0.0; 3], [0.0; 3], 0.0),
            1,
            pose_stamp,
            pose_stamp - MS,
        ));
        // The increment is published 2 ms after its newest pose, the estimate
        // 3 ms after the increment, the first setpoint 5 ms after that.
        let inc_stamp = pose_stamp + 2 * MS;
        h.estimate(&estimate(
            EvidenceKind::Push,
            4,
            inc_stamp + 3 * MS,
            inc_stamp,
            pose_stamp,
        ));
        h.setpoint(&setpoint(4, inc_stamp + 8 * MS, pose_stamp + 6 * MS));
        // A second setpoint flying the same estimate does not time it again.
        h.setpoint(&setpoint(4, inc_stamp + 28 * MS, pose_stamp + 26 * MS));
        let us = |hop| n_and_p50(&h, hop);
        assert_eq!(us(Hop::MocapToPose), Some((1, 1000)));
        assert_eq!(us(Hop::IncrementToEstimate), Some((1, 3000)));
        assert_eq!(us(Hop::EstimateToSetpoint), Some((1, 5000)));
        assert_eq!(us(Hop::PushToSetpoint), Some((1, 10_000)));
        assert_eq!(h.quantiles(Hop::MocapToSetpoint).unwrap().n, 2);
        assert_eq!(us(Hop::HintToEstimate), None);
        assert_eq!(us(Hop::PoseToRadio), None, "no receive stamp: no split");
    }

    #[test]
    fn a_setpoint_with_its_pose_receive_time_splits_ipc_from_compute() {
        let mut h = HopLatencies::default();
        let mut s = setpoint(0, 100 * MS, 99 * MS);
        s.pose_received_ns = 99 * MS + 700_000; // 0.7 ms IPC, 0.3 ms compute
        h.setpoint(&s);
        let us = |hop| (h.quantiles(hop).unwrap().p50_us / 10.0).round() as u64 * 10;
        assert_eq!(us(Hop::MocapToSetpoint), 1000);
        assert_eq!(us(Hop::PoseToRadio), 700);
        assert_eq!(us(Hop::RadioCompute), 300);
        // Received before the pose was published: not a latency.
        s.pose_received_ns = 98 * MS;
        h.setpoint(&s);
        assert_eq!(h.quantiles(Hop::PoseToRadio).unwrap().n, 1);
    }

    #[test]
    fn a_setpoint_reusing_an_older_pose_gives_its_age_not_the_hop() {
        let mut h = HopLatencies::default();
        let mut on_pose = setpoint(0, 100 * MS + 200_000, 100 * MS);
        on_pose.pose_received_ns = 100 * MS + 150_000;
        h.setpoint(&on_pose);
        // An estimate 6 ms later steers by the same pose.
        let mut on_estimate = setpoint(3, 106 * MS, 100 * MS);
        on_estimate.pose_received_ns = on_pose.pose_received_ns;
        h.setpoint(&on_estimate);
        let q = |hop| n_and_p50(&h, hop);
        assert_eq!(q(Hop::MocapToSetpoint), Some((1, 200)));
        assert_eq!(q(Hop::PoseToRadio), Some((1, 150)));
        assert_eq!(q(Hop::RadioCompute), Some((1, 50)));
        assert_eq!(q(Hop::SetpointPoseAge), Some((1, 6000)));
        // Another radio's setpoint on a pose of the same stamp is its own hop.
        let mut other = setpoint(0, 100 * MS + 300_000, 100 * MS);
        other.header.publisher_id = 8;
        h.setpoint(&other);
        assert_eq!(h.quantiles(Hop::MocapToSetpoint).unwrap().n, 2);
    }

    #[test]
    fn a_hint_is_timed_to_its_estimate_and_to_the_first_setpoint_that_flies_it() {
        let mut h = HopLatencies::default();
        h.estimate(&estimate(EvidenceKind::Hint, 9, 50 * MS, 49 * MS, 0));
        h.setpoint(&setpoint(9, 60 * MS, 58 * MS));
        let q = |hop| (h.quantiles(hop).unwrap().p50_us / 10.0).round() as u64 * 10;
        assert_eq!(q(Hop::HintToEstimate), 1000);
        assert_eq!(q(Hop::HintToSetpoint), 11_000);
    }

    #[test]
    fn heartbeats_unset_stamps_and_stamps_out_of_order_are_not_timed() {
        let mut h = HopLatencies::default();
        h.estimate(&estimate(EvidenceKind::None, 3, 50 * MS, 0, 0));
        h.setpoint(&setpoint(3, 60 * MS, 0));
        // An estimate stamped before its evidence: not a latency.
        h.estimate(&estimate(EvidenceKind::Hint, 5, 40 * MS, 45 * MS, 0));
        assert!(h.measured().is_empty(), "{:?}", h.measured());
    }

    #[test]
    fn unflown_estimates_are_forgotten_beyond_the_pending_limit() {
        let mut h = HopLatencies::default();
        for seq in 1..=200 {
            h.estimate(&estimate(
                EvidenceKind::Push,
                seq,
                seq * MS + 1,
                seq * MS,
                0,
            ));
        }
        assert_eq!(h.pending.len(), PENDING_ESTIMATES);
        assert!(!h.pending.contains_key(&1));
        assert!(h.pending.contains_key(&200));
    }

    fn cue(decoder: &str, hint_id: u64, stamp_ns: u64) -> DirectionalHint {
        let mut h = DirectionalHint::new(
            hint_msgs::HintSource::Voice,
            hint_msgs::Label::new("decoder", decoder).unwrap(),
            hint_id,
            [1.0, 0.0],
            [0.0, 0.0],
            0.0,
            1.0,
        );
        h.header.stamp_ns = stamp_ns;
        h
    }

    #[test]
    fn the_router_hop_matches_a_routed_cue_to_the_one_said_by_decoder_and_id() {
        let mut h = HopLatencies::default();
        h.cue(&cue("vosk", 1, 10 * MS));
        h.cue(&cue("whisper", 1, 11 * MS)); // another decoder's hint 1
        h.routed(&cue("whisper", 1, 14 * MS));
        h.routed(&cue("vosk", 1, 12 * MS));
        h.routed(&cue("vosk", 1, 30 * MS)); // routed twice: timed once
        h.routed(&cue("vosk", 7, 31 * MS)); // never said here: not timed
        let q = h.quantiles(Hop::CueToRouted).unwrap();
        assert_eq!(q.n, 2);
        assert!((1_990.0..=2_010.0).contains(&q.p50_us), "{q:?}");
        assert!((2_990.0..=3_010.0).contains(&q.max_us), "{q:?}");
        // Cues never routed are forgotten oldest first, never without bound.
        for i in 0..200 {
            h.cue(&cue("vosk", 100 + i, (100 + i) * MS));
        }
        assert_eq!(h.said.len(), PENDING_CUES);
    }

    #[test]
    fn hop_ids_parse_back() {
        for hop in Hop::ALL {
            assert_eq!(Hop::parse(hop.id()), Some(hop));
        }
        assert_eq!(Hop::parse("mocap_to_moon"), None);
    }
}
