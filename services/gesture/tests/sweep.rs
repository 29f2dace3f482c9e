//! The hand photos as a camera could see them: turned every 15° over the
//! full circle (the corners the turn uncovers filled with the photo's
//! background, as a real frame has background there), half and one and a
//! half times the size, darker and brighter, mirrored. The hand is found in
//! every one, and its direction is the original's turned (or mirrored)
//! the same way, within 5°.

use crate::support;

use opencv::prelude::*;
use support::{angle_between, detector, fixture, lit, mirrored, open_hand, scaled, turned};

const STEP_DEG: usize = 15;
const TOLERANCE_DEG: f64 = 5.0;

#[test]
fn turned_scaled_relit_and_mirrored_photos_keep_their_direction() {
    let mut d = detector();
    let mut failures = Vec::new();
    // (error °, case) of the case furthest from its expected direction.
    let mut worst = (0.0f64, String::new());
    let mut cases_run = 0;
    let started = std::time::Instant::now();
    for name in ["handSrc.jpg", "handDst.jpg"] {
        let img = fixture(name);
        let base = open_hand(&mut d, &img).unwrap_or_else(|e| panic!("{name}: {e}"));
        let mut cases: Vec<(String, opencv::core::Mat, f64)> = (STEP_DEG..360)
            .step_by(STEP_DEG)
            .map(|deg| {
                let deg = deg as f64;
                (format!("turned {deg}°"), turned(&img, deg), base + deg)
            })
            .collect();
        cases.extend([
            ("scaled to 50%".to_string(), scaled(&img, 0.5), base),
            ("scaled to 150%".to_string(), scaled(&img, 1.5), base),
            ("darkened to 35%".to_string(), lit(&img, 0.35), base),
            ("brightened to 160%".to_string(), lit(&img, 1.6), base),
            ("mirrored".to_string(), mirrored(&img), 180.0 - base),
        ]);
        for (what, frame, expect) in cases {
            cases_run += 1;
            let case = format!("{name} {what} ({}×{})", frame.cols(), frame.rows());
            match open_hand(&mut d, &frame) {
                Ok(a) => {
                    let err = angle_between(a, expect);
                    eprintln!("{case}: {a:.1}°, expected {expect:.1}° (off by {err:.1}°)");
                    if err > worst.0 {
                        worst = (err, case.clone());
                    }
                    if err > TOLERANCE_DEG {
                        failures.push(format!("{case}: {a:.1}° vs {expect:.1}°"));
                    }
                }
                Err(e) => {
                    eprintln!("{case}: {e}");
                    failures.push(format!("{case}: {e}"));
                }
            }
        }
    }
    eprintln!(
        "{cases_run} frames in {:.1} s; worst: {} off by {:.2}°",
        started.elapsed().as_secs_f64(),
        worst.1,
        worst.0
    );
    assert_eq!(cases_run, 2 * (360 / STEP_DEG - 1 + 5));
    assert!(failures.is_empty(), "{failures:#?}");
}
