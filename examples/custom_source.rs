//! A frame source and a perception of one's own, through the pipeline's seams
//! (`FrameSource`, `Perception`): a 30 Hz "camera" without images and a perception that
//! reports an operator who squats with a bent, twisted back for 6 s every 12 s (OWAS
//! category 4) and stands between. The pipeline tracks, scores OWAS,
//! runs the tree and drives the simulated robot; without a parcel the tree leaves every risky
//! posture to the human, and the run has no ground truth.
//!
//! ```sh
//! cargo run -p hrc-examples --example custom_source -- 60
//! ```
#![allow(clippy::print_stdout)]

use std::sync::Arc;

use nalgebra::Isometry3;

use hrc_pipeline::config::{Config, RunMode};
use hrc_pipeline::control::Control;
use hrc_pipeline::frame::{Clock, Frame, FrameSource};
use hrc_pipeline::observation::{Observation, Perception};
use hrc_pipeline::owas::Layout;
use hrc_pipeline::owas::synth::SynthPosture;
use hrc_pipeline::robot::sim::{SimRobot, SimRobotLimits};
use hrc_pipeline::runtime::{RunSetup, run};
use hrc_pipeline::volumetric::Intrinsics;

/// Camera rate, Hz.
const RATE_HZ: f64 = 30.0;
/// The operator's cycle: stooped for the first half of it, seconds.
const CYCLE_S: f64 = 12.0;
/// Trunk flexion while bent (OWAS counts the back bent above 20 degrees).
const BEND_RAD: f64 = 0.9;
/// Trunk twist while bent (OWAS counts it twisted above 20 degrees).
const TWIST_RAD: f64 = 0.6;
/// Thigh flexion and knee flexion of the squat (both legs bent: OWAS legs code 4).
const SQUAT_HIP_RAD: f64 = 1.2;
const SQUAT_KNEE_RAD: f64 = 1.6;

/// Frames at `RATE_HZ` for `seconds`, without images.
struct Metronome {
    next: u64,
    frames: u64,
}

impl FrameSource for Metronome {
    fn name(&self) -> String {
        "metronome".into()
    }

    fn rate_hz(&self) -> f64 {
        RATE_HZ
    }

    fn next_frame(&mut self, clock: &Clock) -> hrc_pipeline::Result<Option<Frame>> {
        if self.next == self.frames {
            return Ok(None);
        }
        let index = self.next;
        self.next += 1;
        Ok(Some(Frame {
            index,
            capture_ns: clock.now_ns(),
            timestamp_s: index as f64 / RATE_HZ,
            intrinsics: Intrinsics::d435_colour_640x480(),
            world_from_camera: Isometry3::identity(),
            colour: None,
            depth: None,
        }))
    }

    fn next_timestamp_s(&self) -> Option<f64> {
        (self.next < self.frames).then(|| self.next as f64 / RATE_HZ)
    }
}

/// An operator who squats, bent and twisted, then stands, seen perfectly (confidence 1).
struct Squatter;

impl Perception for Squatter {
    fn name(&self) -> String {
        "squatter".into()
    }

    fn perceive(&mut self, frame: &Frame) -> hrc_pipeline::Result<Observation> {
        let standing = SynthPosture {
            position_m: [0.0, 1.0],
            ..SynthPosture::standing()
        };
        let posture = if frame.timestamp_s % CYCLE_S < CYCLE_S / 2.0 {
            SynthPosture {
                trunk_flexion_rad: BEND_RAD,
                trunk_twist_rad: TWIST_RAD,
                left_hip_flexion_rad: SQUAT_HIP_RAD,
                right_hip_flexion_rad: SQUAT_HIP_RAD,
                left_knee_flexion_rad: SQUAT_KNEE_RAD,
                right_knee_flexion_rad: SQUAT_KNEE_RAD,
                ..standing
            }
        } else {
            standing
        };
        Ok(Observation {
            skeleton: Some(posture.keypoints(Layout::Coco17)),
            layout: Layout::Coco17,
            parcel: None,
            hands: [None, None],
            parcels: Vec::new(),
            action: None,
        })
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let seconds: f64 = match std::env::args().nth(1) {
        Some(s) => s.parse().map_err(|e| format!("seconds '{s}': {e}"))?,
        None => 60.0,
    };
    let mut config = Config::default();
    config.run.mode = RunMode::Fast;
    config.run.out = std::env::temp_dir().join("hrc-example-custom-source");
    let limits = SimRobotLimits::default();
    let home_m = [1.5, 1.5, 1.0];
    let setup = RunSetup {
        config: config.validate()?,
        seed: None,
        layout: Layout::Coco17,
        home_m,
        container_m: [2.0, 0.0, 0.8],
        weight_limit_kg: limits.payload_kg,
    };
    let source = Metronome {
        next: 0,
        frames: (seconds * RATE_HZ).round() as u64,
    };
    let robot = SimRobot::new(home_m, limits)?;
    let outcome = run(
        source,
        Squatter,
        robot,
        None,
        setup,
        Arc::new(Control::default()),
    )?;
    let s = &outcome.summary;
    let share = s.paper.owas_class_share_pct;
    println!(
        "{} frames: OWAS classes {:.1} / {:.1} / {:.1} / {:.1} %",
        s.frames_assessed, share[0], share[1], share[2], share[3]
    );
    println!(
        "{} risky situations, {} left to the human (no parcel measured: {}), {} robot takeovers",
        s.decision.risky_situations,
        s.decision.risky_situations - s.decision.responses,
        s.decision.left_weight,
        s.decision.responses
    );
    println!("report: {}", outcome.report_dir.display());
    Ok(())
}
