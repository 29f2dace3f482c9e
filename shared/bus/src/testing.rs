//! Canned messages, one of each type, for hint-bus's tests and fixture (and
//! for other crates' fault tests). Not for services.

use hint_msgs::*;

pub fn pose() -> Pose {
    let mut p = Pose::tracked([1.25, -0.5, 1.0], [0.1, 0.0, -0.01], 0.75);
    p.mocap_frame_id = 4242;
    p.mocap_latency_ns = 3_100_000;
    p.rigid_body_id = 2;
    p.header.source_stamp_ns = 123;
    p
}

pub fn push_increment() -> PushIncrement {
    let samples: Vec<PushSample> = (0..12)
        .map(|i| PushSample {
            stamp_ns: 1_000 + i,
            position: [i as f64 * 0.01, 0.5],
            velocity: [0.3, -0.1],
        })
        .collect();
    PushIncrement::new(7, 60, 12, &samples, false).expect("12 samples fit")
}

pub fn push_state() -> PushState {
    PushState::new(PushPhase::InPush, 7, 60, 24)
}

pub fn directional_hint() -> DirectionalHint {
    let decoder = Label::new("decoder", "pocketsphinx-en").expect("fits");
    DirectionalHint::new(
        HintSource::Voice,
        decoder,
        31,
        [0.0, -1.0],
        [1.0, 2.0],
        0.5,
        0.87,
    )
}

pub fn transcript() -> Transcript {
    let decoder = Label::new("decoder", "vosk-ko").expect("fits");
    Transcript::new(31, decoder, "왼쪽으로 가", 0.87, true).expect("fits")
}

pub fn estimate() -> Estimate {
    let committed = Intent::new(1, [2.0, 1.0], [-1.0, 0.1, 0.1, -0.5], 0.2, 1.7, 0.5);
    let provisional = Intent::new(2, [0.0, 3.0], [-0.8, 0.0, 0.0, -0.4], 0.4, 2.1, 0.6);
    Estimate::new(
        9,
        committed,
        provisional,
        12.5,
        &[0.1, 0.6, 0.3],
        EvidenceKind::Hint,
        777,
    )
    .expect("3 goals fit")
}

pub fn setpoint() -> Setpoint {
    Setpoint::new(SetpointMode::Streaming, [0.2, -0.1, 0.0], 0.05, 3)
}

pub fn estop() -> EStop {
    EStop::engage("operator", "blimp near the wall").expect("fits")
}
