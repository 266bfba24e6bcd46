//! The scenario where the paper's tracker fails and the quaternion tracker does not: the
//! detector reports `-q` (the same rotation) for half of every `flip_period` frames. Prints,
//! per model, the rotation error and the smallest quaternion norm over 300 frames:
//!
//! ```text
//! cargo run --release -p hrc-ukf --example sign_flip
//! ```
#![allow(clippy::print_stdout, clippy::unwrap_used, clippy::indexing_slicing)]

use hrc_ukf::quat;
use hrc_ukf::scenario::{self, Corruption, TrackingScenario, rotation_error_rad};
use hrc_ukf::tracker::{
    FilterLayout, PAPER_DT_S, PaperParams, QuaternionParams, Tracker, TrackerModel,
};

/// Mean and max rotation error (degrees) and the smallest quaternion norm.
fn quality(tracker: &mut Tracker, s: &TrackingScenario) -> hrc_ukf::Result<(f64, f64, f64)> {
    let (mut sum, mut max, mut min_norm, mut n) = (0.0, 0.0f64, f64::INFINITY, 0.0);
    for (row, truth) in s.rows[1..].iter().zip(&s.truth[1..]) {
        tracker.step(PAPER_DT_S, &row.omega_radps, &row.z)?;
        for (e, t) in tracker.bodies().iter().zip(truth) {
            let err = rotation_error_rad(&e.orientation, &t.orientation).to_degrees();
            sum += err;
            max = max.max(err);
            n += 1.0;
            min_norm = min_norm.min(quat::norm(&e.orientation));
        }
    }
    Ok((sum / n, max, min_norm))
}

/// Quaternion-model noise matched to the scenario (slow, smooth motions; 1 cm / 0.6 degree
/// measurement noise), as the tight paper Q is.
const TIGHT: QuaternionParams = QuaternionParams {
    acceleration_noise_mps2: 1.0,
    angular_acceleration_noise_radps2: 0.5,
    position_noise_m: 0.005,
    orientation_noise_rad: 0.01,
    initial_velocity_std_mps: 1.0,
    initial_angular_velocity_std_radps: 3.0,
    points: hrc_ukf::SigmaPoints::PAPER,
    sqrt: hrc_ukf::SqrtConfig::PLAIN,
};

fn main() -> hrc_ukf::Result<()> {
    let clean = Corruption {
        position_noise_m: 0.005,
        orientation_noise_rad: 0.01,
        flip_period: 0,
    };
    println!("| measurements | model | Q | mean error (deg) | max error (deg) | min norm of q |");
    println!("|---|---|---|---|---|---|");
    for (label, corruption) in [
        ("clean", clean),
        (
            "sign flips",
            Corruption {
                flip_period: 10,
                ..clean
            },
        ),
    ] {
        let s = scenario::lifting(300, 3, corruption);
        for q in [100.0, 1e-3] {
            for model in [TrackerModel::Paper, TrackerModel::PaperNormalised] {
                let params = PaperParams {
                    q,
                    ..PaperParams::default()
                };
                let mut t = Tracker::paper(model, FilterLayout::Joint, &s.rows[0].z, params)?;
                let (mean, max, norm) = quality(&mut t, &s)?;
                println!("| {label} | {model:?} | {q} I | {mean:.2} | {max:.2} | {norm:.3} |");
            }
        }
        let mut t = Tracker::new(TrackerModel::Quaternion, &s.rows[0].z)?;
        let (mean, max, norm) = quality(&mut t, &s)?;
        println!(
            "| {label} | Quaternion | defaults (5 m/s^2, 20 rad/s^2) | {mean:.2} | {max:.2} | {norm:.3} |"
        );
        let mut t = Tracker::quaternion(&s.rows[0].z, TIGHT)?;
        let (mean, max, norm) = quality(&mut t, &s)?;
        println!(
            "| {label} | Quaternion | tight (1 m/s^2, 0.5 rad/s^2) | {mean:.2} | {max:.2} | {norm:.3} |"
        );
    }
    Ok(())
}
