//! Writes the example skeleton sessions in `owas/examples/data/` from scripted synthetic
//! motions (deterministic: fixed seed, fixed noise), so the committed files can be re-made:
//!
//! ```text
//! cargo run -p hrc-owas --features serde --example make_sessions
//! ```
#![allow(clippy::print_stdout)]

use std::f64::consts::PI;
use std::path::Path;

use hrc_owas::session::SkeletonSession;
use hrc_owas::synth::SynthPosture;
use hrc_owas::{Keypoint, Layout};

const FPS: f64 = 30.0;
const DEG: f64 = PI / 180.0;

/// A tiny deterministic generator (SplitMix64) for joint noise and dropouts.
struct Rng(u64);

impl Rng {
    fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        (z ^ (z >> 31)) as f64 / u64::MAX as f64
    }
    /// Approximately normal, zero mean, unit variance (sum of 12 uniforms).
    fn normal(&mut self) -> f64 {
        (0..12).map(|_| self.next_f64()).sum::<f64>() - 6.0
    }
}

/// Smooth 0 -> 1 ramp over `t` in [0, 1].
fn ease(t: f64) -> f64 {
    let t = t.clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// One phase of a script: a duration and the pose at time `u` in [0, 1] within it.
type Phase<'a> = (f64, &'a dyn Fn(f64) -> SynthPosture);

fn record(
    layout: Layout,
    load_kg: Option<f64>,
    seed: u64,
    noise_m: f64,
    dropout: f64,
    phases: &[Phase<'_>],
) -> SkeletonSession {
    let mut rng = Rng(seed);
    let mut frames = Vec::new();
    for (duration_s, pose) in phases {
        let n = (duration_s * FPS).round() as usize;
        for i in 0..n {
            let keypoints = pose(i as f64 / n as f64).keypoints(layout);
            frames.push(
                keypoints
                    .into_iter()
                    .map(|k| {
                        if rng.next_f64() < dropout {
                            return Keypoint::MISSING;
                        }
                        let p = k.position_in_world_m.map(|v| v + noise_m * rng.normal());
                        let confidence = (0.75 + 0.25 * rng.next_f64()).min(1.0);
                        Keypoint::with_confidence(p, (confidence * 1000.0).round() / 1000.0)
                    })
                    .collect(),
            );
        }
    }
    SkeletonSession {
        layout,
        fps: FPS,
        load_kg,
        frames,
    }
}

/// Standing, a squat lift with a bent back held for five seconds, rising, a few steps of carry
/// and an above-shoulder placement.
fn lifting() -> SkeletonSession {
    let stand = SynthPosture::standing();
    let bend = |u: f64| {
        let e = ease(u);
        SynthPosture::standing()
            .with_trunk(55.0 * DEG * e, 0.0, 0.0)
            .with_legs(70.0 * DEG * e, 95.0 * DEG * e)
            .with_arms(60.0 * DEG * e, 60.0 * DEG * e)
    };
    let hold = move |_u: f64| bend(1.0);
    let rise = move |u: f64| bend(1.0 - u);
    let carry = |u: f64| walking_pose(u * 2.0, 0.0).with_arms(40.0 * DEG, 40.0 * DEG);
    let place = |u: f64| {
        let e = ease(u);
        let mut pose =
            SynthPosture::standing().with_arms((40.0 + 120.0 * e) * DEG, (40.0 + 120.0 * e) * DEG);
        pose.position_m = [0.0, 2.0];
        pose
    };
    record(
        Layout::Coco17,
        Some(12.0),
        7,
        0.01,
        0.01,
        &[
            (1.0, &|_| stand),
            (1.0, &bend),
            (5.0, &hold),
            (1.0, &rise),
            (2.0, &carry),
            (1.5, &place),
        ],
    )
}

/// A walking pose at time `t_s`, 1 m/s along +y, starting at `y0_m`.
fn walking_pose(t_s: f64, y0_m: f64) -> SynthPosture {
    let phase = 2.0 * PI * 0.9 * t_s; // 0.9 strides per second
    let swing = |s: f64| 25.0 * DEG * s;
    let knee = |s: f64| if s > 0.0 { 50.0 * DEG * s } else { 5.0 * DEG };
    let mut pose = SynthPosture::standing();
    pose.position_m = [0.0, y0_m + 1.0 * t_s];
    pose.left_hip_flexion_rad = swing(phase.sin());
    pose.right_hip_flexion_rad = swing(-phase.sin());
    pose.left_knee_flexion_rad = knee(phase.cos());
    pose.right_knee_flexion_rad = knee(-phase.cos());
    pose.left_arm_elevation_rad = swing(-phase.sin()).abs() * 0.5;
    pose.right_arm_elevation_rad = swing(phase.sin()).abs() * 0.5;
    pose
}

/// Walking with a light parcel, then stopping.
fn walking() -> SkeletonSession {
    let walk = |u: f64| walking_pose(u * 4.0, 0.0).with_arms(45.0 * DEG, 45.0 * DEG);
    let stop = |_u: f64| {
        let mut pose = SynthPosture::standing().with_arms(45.0 * DEG, 45.0 * DEG);
        pose.position_m = [0.0, 4.0];
        pose
    };
    record(
        Layout::Body25,
        Some(4.0),
        11,
        0.008,
        0.0,
        &[(4.0, &walk), (1.0, &stop)],
    )
}

/// Shelf work: reaching overhead with a twisted trunk, kneeling to a low shelf, and a side
/// bend, in the MediaPipe layout with frequent dropouts.
fn shelving() -> SkeletonSession {
    let reach = |u: f64| {
        let e = ease(u.min(0.5) * 2.0);
        SynthPosture::standing()
            .with_trunk(0.0, 0.0, 35.0 * DEG * e)
            .with_arms(100.0 * DEG + 70.0 * DEG * e, 30.0 * DEG + 140.0 * DEG * e)
    };
    let kneel = |_u: f64| {
        let mut pose = SynthPosture::standing()
            .with_trunk(25.0 * DEG, 0.0, 0.0)
            .with_arms(70.0 * DEG, 20.0 * DEG);
        pose.left_hip_flexion_rad = 90.0 * DEG;
        pose.left_knee_flexion_rad = 90.0 * DEG;
        pose.right_hip_flexion_rad = 0.0;
        pose.right_knee_flexion_rad = 90.0 * DEG;
        pose.pelvis_height_m = Some(0.52);
        pose
    };
    let side_bend =
        |u: f64| SynthPosture::standing().with_trunk(0.0, 30.0 * DEG * ease(u * 2.0), 0.0);
    record(
        Layout::MediaPipe33,
        Some(25.0),
        23,
        0.01,
        0.015,
        &[(3.0, &reach), (3.0, &kneel), (2.0, &side_bend)],
    )
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/data");
    std::fs::create_dir_all(&dir)?;
    for (name, session) in [
        ("lifting", lifting()),
        ("walking", walking()),
        ("shelving", shelving()),
    ] {
        let path = dir.join(format!("{name}.json"));
        std::fs::write(&path, session.to_json()? + "\n")?;
        println!("wrote {} ({} frames)", path.display(), session.frames.len());
    }
    Ok(())
}
