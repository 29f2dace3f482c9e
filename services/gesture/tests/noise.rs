//! A dim, noisy camera: the hand photos with Gaussian sensor noise added
//! (independent per pixel and channel, σ in 8-bit levels; σ 15 is already
//! a grainy dim webcam, σ 30 a very noisy one). With the palm detector's
//! second, low-passed look the hand is found in every frame up to σ 25 (σ 30:
//! 15 of 16 frames, σ 35: none), its direction within 10° of the clean
//! photo's. The seeds here are not the ones the low-pass rule was explored on.

use crate::support;

use support::{angle_between, detector, fixture, noisy, open_hand};

/// Without the second look, none from σ 15 on.
const STRENGTHS: [f64; 5] = [5.0, 10.0, 15.0, 20.0, 25.0];

#[test]
fn hands_are_found_through_the_sensor_noise_of_a_dim_camera() {
    let mut d = detector();
    let mut failures = Vec::new();
    for name in ["handSrc.jpg", "handDst.jpg"] {
        let img = fixture(name);
        let clean = open_hand(&mut d, &img).unwrap_or_else(|e| panic!("{name}: {e}"));
        for sigma in STRENGTHS {
            for seed in 11..=13 {
                let what = format!("{name} σ={sigma} seed {seed}");
                match open_hand(&mut d, &noisy(&img, sigma, seed)) {
                    Ok(a) if angle_between(a, clean) <= 10.0 => {
                        eprintln!("{what}: {a:.1}° (clean {clean:.1}°)")
                    }
                    Ok(a) => failures.push(format!("{what}: {a:.1}° vs {clean:.1}°")),
                    Err(e) => failures.push(format!("{what}: {e}")),
                }
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}
