//! A push, as `hint-push` detects it: the window's samples in increments, and its state.

use crate::error::{finite, flag};
use crate::message::{impl_header_access, wire_enum};
use crate::{CapacityError, Header, InvalidMessage, Message};
use iceoryx2::prelude::ZeroCopySend;

/// Samples per increment. At f_m = 120 Hz and a 10 Hz filter step an
/// increment holds 12; 64 leaves room for a 500 Hz mocap or a late step.
pub const MAX_PUSH_SAMPLES: usize = 64;

/// One mocap sample of a push window, in the filter's plane (world x, y).
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[repr(C)]
#[type_name("hint.PushSample.v1")]
pub struct PushSample {
    /// `stamp_ns` of the pose this sample came from.
    pub stamp_ns: u64,
    pub position: [f64; 2],
    pub velocity: [f64; 2],
}

/// The push window's samples since the previous filter step.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[repr(C)]
#[type_name("hint.PushIncrement.v1")]
pub struct PushIncrement {
    /// `source_stamp_ns`: the newest sample's stamp.
    pub header: Header,
    /// Counts pushes since `hint-push` started; all increments of one push share it.
    pub push_id: u64,
    /// N_τ = τ·f_m: the number of samples the whole window will have, known from the start.
    pub window_len: u32,
    /// Index within the window of `samples[0]`, so a lost increment shows as a gap.
    pub first_index: u32,
    /// Samples in use in `samples`.
    pub count: u32,
    /// 1: this increment ends the push (the filter commits after it).
    pub last: u8,
    #[cfg_attr(feature = "serde", serde(skip))]
    _reserved: [u8; 3],
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_array"))]
    pub samples: [PushSample; MAX_PUSH_SAMPLES],
}
const _: () = assert!(core::mem::size_of::<PushIncrement>() == 32 + 8 + 16 + 40 * 64);

impl PushIncrement {
    /// One increment holding `samples`, refused if they do not fit (see [`Self::split`]).
    pub fn new(
        push_id: u64,
        window_len: u32,
        first_index: u32,
        samples: &[PushSample],
        last: bool,
    ) -> Result<Self, CapacityError> {
        if samples.is_empty() {
            return Err(CapacityError::Empty {
                what: "push increment",
            });
        }
        if samples.len() > MAX_PUSH_SAMPLES {
            return Err(CapacityError::TooMany {
                what: "push increment samples",
                len: samples.len(),
                capacity: MAX_PUSH_SAMPLES,
            });
        }
        let mut out = Self {
            header: Header::from_source(samples[samples.len() - 1].stamp_ns),
            push_id,
            window_len,
            first_index,
            count: samples.len() as u32,
            last: last as u8,
            _reserved: [0; 3],
            samples: [PushSample::default(); MAX_PUSH_SAMPLES],
        };
        out.samples[..samples.len()].copy_from_slice(samples);
        Ok(out)
    }

    /// As many increments as `samples` need, in order; only the final one
    /// carries `last`. Used when a step fell behind and more than
    /// [`MAX_PUSH_SAMPLES`] accumulated.
    pub fn split(
        push_id: u64,
        window_len: u32,
        first_index: u32,
        samples: &[PushSample],
        last: bool,
    ) -> Result<Vec<Self>, CapacityError> {
        if samples.is_empty() {
            return Err(CapacityError::Empty {
                what: "push increment",
            });
        }
        let chunks = samples.chunks(MAX_PUSH_SAMPLES);
        let n = chunks.len();
        chunks
            .enumerate()
            .map(|(i, chunk)| {
                let first = first_index + (i * MAX_PUSH_SAMPLES) as u32;
                Self::new(push_id, window_len, first, chunk, last && i + 1 == n)
            })
            .collect()
    }

    /// The samples in use (empty if `count` was corrupted past capacity; `validate` says so).
    pub fn samples(&self) -> &[PushSample] {
        self.samples.get(..self.count as usize).unwrap_or(&[])
    }

    pub fn is_last(&self) -> bool {
        self.last == 1
    }
}

impl Message for PushIncrement {
    impl_header_access!("PushIncrement");

    fn validate(&self) -> Result<(), InvalidMessage> {
        flag("push increment last flag", self.last)?;
        let count = self.count as usize;
        if count > MAX_PUSH_SAMPLES {
            return Err(InvalidMessage::CountOverCapacity {
                field: "push increment count",
                count,
                capacity: MAX_PUSH_SAMPLES,
            });
        }
        if count == 0 {
            return Err(InvalidMessage::Inconsistent {
                field: "push increment count",
                why: "an increment holds at least one sample",
            });
        }
        if self.first_index as u64 + count as u64 > self.window_len as u64 {
            return Err(InvalidMessage::Inconsistent {
                field: "push increment first_index",
                why: "samples run past the window length N_tau",
            });
        }
        for s in self.samples() {
            finite("push sample position", &s.position)?;
            finite("push sample velocity", &s.velocity)?;
        }
        Ok(())
    }
}

wire_enum! {
    /// Where the push detector is.
    pub enum PushPhase as "push phase" {
        /// Watching for a push.
        Idle = 0,
        /// A push window is open: the radio yields.
        InPush = 1,
        /// A push just ended: detection is held off so one shove is not two pushes.
        Cooldown = 2,
    }
}

/// `hint-push`'s state, published on every change and at a low steady rate.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[repr(C)]
#[type_name("hint.PushState.v2")]
pub struct PushState {
    pub header: Header,
    /// The current (or last) push's id; 0 before the first push.
    pub push_id: u64,
    /// N_τ of the current push; 0 when idle.
    pub window_len: u32,
    /// Samples of the current push seen so far.
    pub samples_seen: u32,
    /// Shoves seen in the velocity that stayed below the threshold (not
    /// pushes), since the detector started: what a lab tunes the threshold by.
    #[cfg_attr(feature = "serde", serde(default))]
    pub weak_shoves: u32,
    /// The newest of those shoves' peak |v − v_expected| (m/s); 0 before the first.
    #[cfg_attr(feature = "serde", serde(default))]
    pub weak_peak_m_s: f32,
    /// The detector's threshold (m/s), to read the peak against.
    #[cfg_attr(feature = "serde", serde(default))]
    pub threshold_m_s: f32,
    /// A [`PushPhase`] code.
    pub phase: u8,
    #[cfg_attr(feature = "serde", serde(skip))]
    _reserved: [u8; 3],
}
const _: () = assert!(core::mem::size_of::<PushState>() == 32 + 8 + 8 + 8 + 8);

impl PushState {
    pub fn new(phase: PushPhase, push_id: u64, window_len: u32, samples_seen: u32) -> Self {
        Self {
            header: Header::default(),
            push_id,
            window_len,
            samples_seen,
            weak_shoves: 0,
            weak_peak_m_s: 0.0,
            threshold_m_s: 0.0,
            phase: phase as u8,
            _reserved: [0; 3],
        }
    }

    /// With the detector's count of shoves below `threshold_m_s` and the newest one's peak.
    pub fn with_weak_shoves(mut self, count: u32, peak_m_s: f32, threshold_m_s: f32) -> Self {
        self.weak_shoves = count;
        self.weak_peak_m_s = peak_m_s;
        self.threshold_m_s = threshold_m_s;
        self
    }

    pub fn phase(&self) -> Result<PushPhase, InvalidMessage> {
        PushPhase::from_code(self.phase)
    }
}

impl Message for PushState {
    impl_header_access!("PushState");

    fn validate(&self) -> Result<(), InvalidMessage> {
        self.phase()?;
        if self.samples_seen > self.window_len && self.phase()? == PushPhase::InPush {
            return Err(InvalidMessage::Inconsistent {
                field: "push state samples_seen",
                why: "more samples seen than the window holds",
            });
        }
        crate::error::in_range(
            "push state weak_peak_m_s",
            self.weak_peak_m_s as f64,
            0.0,
            f64::MAX,
        )?;
        crate::error::in_range(
            "push state threshold_m_s",
            self.threshold_m_s as f64,
            0.0,
            f64::MAX,
        )?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn samples(n: usize) -> Vec<PushSample> {
        (0..n)
            .map(|i| PushSample {
                stamp_ns: 1_000 + i as u64,
                position: [i as f64, 0.0],
                velocity: [0.1, 0.0],
            })
            .collect()
    }

    #[test]
    fn sixty_five_samples_are_refused_by_new() {
        let err = PushIncrement::new(1, 100, 0, &samples(65), false).unwrap_err();
        assert_eq!(
            err,
            CapacityError::TooMany {
                what: "push increment samples",
                len: 65,
                capacity: 64
            }
        );
    }

    #[test]
    fn split_keeps_every_sample_in_order_and_marks_only_the_final_increment_last() {
        let all = samples(150);
        let parts = PushIncrement::split(3, 200, 10, &all, true).unwrap();
        assert_eq!(parts.len(), 3);
        let flat: Vec<PushSample> = parts.iter().flat_map(|p| p.samples().to_vec()).collect();
        assert_eq!(flat, all);
        assert_eq!(
            parts.iter().map(|p| p.first_index).collect::<Vec<_>>(),
            [10, 74, 138]
        );
        assert_eq!(
            parts.iter().map(|p| p.is_last()).collect::<Vec<_>>(),
            [false, false, true]
        );
        assert!(parts.iter().all(|p| p.is_valid()));
        assert_eq!(parts[2].header.source_stamp_ns, 1_149);
    }

    #[test]
    fn a_count_past_capacity_is_invalid_and_reads_as_no_samples() {
        let mut inc = PushIncrement::new(1, 100, 0, &samples(4), false).unwrap();
        inc.count = 65;
        assert!(inc.samples().is_empty());
        assert!(matches!(
            inc.validate(),
            Err(InvalidMessage::CountOverCapacity { count: 65, .. })
        ));
    }

    #[test]
    fn samples_past_the_window_are_inconsistent() {
        let inc = PushIncrement::new(1, 10, 8, &samples(4), false).unwrap();
        assert!(matches!(
            inc.validate(),
            Err(InvalidMessage::Inconsistent { .. })
        ));
    }

    #[test]
    fn a_weak_shove_peak_that_is_negative_or_not_a_number_is_invalid() {
        let s = PushState::new(PushPhase::Idle, 2, 0, 0).with_weak_shoves(3, 0.07, 0.12);
        assert!(s.is_valid());
        assert_eq!(s.weak_shoves, 3);
        assert!(!s.with_weak_shoves(3, -0.1, 0.12).is_valid());
        assert!(!s.with_weak_shoves(3, f32::NAN, 0.12).is_valid());
    }

    #[test]
    fn an_unknown_phase_code_is_invalid() {
        let mut s = PushState::new(PushPhase::Idle, 0, 0, 0);
        assert!(s.is_valid());
        s.phase = 9;
        assert!(!s.is_valid());
    }
}
