//! Tests of the stages' logic.
#![allow(clippy::unwrap_used, clippy::indexing_slicing)]

use hrc_owas::{Keypoint, Layout};
use hrc_ukf::tracker::{BodyEstimate, BodyPose};

use super::*;
use crate::config::{FatigueConfig, FatigueRule, GraspConfig, TrackingConfig};
use crate::observation::{MeasuredPose, Observation};
use hrc_owas::synth::SynthPosture as Figure;

fn body(p: [f64; 3], v: [f64; 3]) -> Option<BodyEstimate> {
    Some(BodyEstimate {
        position_m: p,
        velocity_mps: v,
        orientation: [1.0, 0.0, 0.0, 0.0],
        angular_velocity_radps: None,
    })
}

/// A hand coming down onto a 0.4 x 0.3 x 0.2 m parcel shows the intention before it
/// touches, holds it after the dwell; a hand stopping 0.3 m above shows none.
#[test]
fn grasp_intention_from_distance_approach_and_contact() {
    let c = GraspConfig {
        default_size_m: [0.4, 0.3, 0.2],
        ..GraspConfig::default()
    };
    let parcel = body([0.0, 0.0, 0.1], [0.0; 3]);
    let run = |stop_z: f64| {
        let mut g = GraspStage::new(&c);
        let mut started = None;
        let mut held = None;
        for k in 0..90 {
            let t = k as f64 / 30.0;
            // From 0.9 m down at 0.5 m/s to stop_z, then stay.
            let z = (0.9 - 0.5 * t).max(stop_z);
            let vz = if z > stop_z { -0.5 } else { 0.0 };
            let out = g.step(t, &[parcel, body([0.0, 0.0, z], [0.0, 0.0, vz]), None], &[]);
            if out.intention_started {
                started.get_or_insert(t);
            }
            if out.holding {
                held.get_or_insert(t);
            }
        }
        (started, held)
    };
    let (started, held) = run(0.22);
    let (s, h) = (started.unwrap(), held.unwrap());
    // The surface is at 0.2 m: intention within 0.18 m while approaching (z <= 0.38).
    assert!((s - (0.9 - 0.38) / 0.5).abs() < 0.05, "{s}");
    // Contact (<= 0.12 m) from z = 0.32, held 0.2 s later.
    assert!(h > s && (h - (0.9 - 0.32) / 0.5 - 0.2).abs() < 0.05, "{h}");
    assert_eq!(run(0.5), (None, None));
}

#[test]
fn the_gap_filler_bridges_short_gaps_only() {
    let mut f = JointGapFiller::new(0.2);
    let joint = |x: f64| Keypoint::with_confidence([x, 0.0, 1.0], 0.9);
    let mut s = Some(vec![joint(1.0), joint(2.0)]);
    f.fill(0.0, &mut s, 2, 0.3);
    let mut s = Some(vec![Keypoint::MISSING, joint(2.1)]);
    f.fill(0.1, &mut s, 2, 0.3);
    assert_eq!(s.as_ref().unwrap()[0].position_in_world_m, [1.0, 0.0, 1.0]);
    let mut none = None;
    f.fill(0.2, &mut none, 2, 0.3);
    assert_eq!(
        none.as_ref().unwrap()[1].position_in_world_m,
        [2.1, 0.0, 1.0]
    );
    let mut s = Some(vec![Keypoint::MISSING, Keypoint::MISSING]);
    f.fill(0.35, &mut s, 2, 0.3);
    // Joint 0 was last seen at 0.0 s: too old; joint 1 at 0.1 s was filled, not seen.
    assert!(s.as_ref().unwrap()[0].valid_position(0.3).is_none());
    assert!(s.as_ref().unwrap()[1].valid_position(0.3).is_none());
    assert_eq!(f.filled(), 3);
}

/// The fatigue rules: the smoothed category (c - 1) / 3, held for hold_s after a risky
/// level; raw follows single frames.
#[test]
fn fatigue_levels_follow_the_rule() {
    let deg = std::f64::consts::PI / 180.0;
    let upright = Figure::standing().keypoints(Layout::Coco17);
    // Bent and twisted in a squat: 4141, category 4.
    let squat = Figure::standing()
        .with_trunk(40.0 * deg, 0.0, 35.0 * deg)
        .with_legs(70.0 * deg, 95.0 * deg)
        .keypoints(Layout::Coco17);
    let fatigue = |rule: FatigueRule, hold_s: f64| {
        let mut st = OwasStage::new(
            hrc_owas::StreamConfig::default(),
            FatigueConfig {
                rule,
                threshold: 0.6,
                hold_s,
            },
            Layout::Coco17,
            crate::frame::Clock::start(),
        )
        .unwrap();
        let mut out = Vec::new();
        for k in 0..40 {
            let sk = if (10..20).contains(&k) {
                &squat
            } else {
                &upright
            };
            out.push(st.step(k as f64 / 30.0, Some(sk), None).unwrap());
        }
        out
    };
    let smoothed = fatigue(FatigueRule::Smoothed, 0.0);
    assert_eq!(smoothed[9].fatigue_level, 0.0);
    // The median of 4 (upper on ties) turns to 4 on the second risky frame.
    assert!(!smoothed[10].risky && smoothed[11].risky && smoothed[11].risk_rising);
    assert_eq!(smoothed[15].fatigue_level, 1.0);
    assert!(smoothed[25].fatigue_level < 0.6);
    let raw = fatigue(FatigueRule::Raw, 0.0);
    assert!(raw[10].risky && raw[10].risk_rising && !raw[20].risky);
    let held = fatigue(FatigueRule::Smoothed, 10.0);
    assert!(held[39].risky && held[39].fatigue_level == 1.0);
    assert_eq!(held.iter().filter(|o| o.risk_rising).count(), 1);
    // Sustained: 10 frames are far from the 4 s a sustained episode needs.
    assert!(
        fatigue(FatigueRule::Sustained, 0.0)
            .iter()
            .all(|o| o.fatigue_level == 0.0)
    );
}

/// The tracker starts once all three bodies are seen, restarts a body that jumps, and
/// reports a body lost after lost_after_s.
#[test]
fn tracking_starts_restarts_and_loses_bodies() {
    let pose = |x: f64| {
        Some(MeasuredPose {
            pose: BodyPose {
                position_m: [x, 0.0, 1.0],
                orientation: [1.0, 0.0, 0.0, 0.0],
            },
            rate_radps: [0.0; 3],
            score: 0.9,
        })
    };
    let obs = |p: Option<MeasuredPose>, l: Option<MeasuredPose>| Observation {
        skeleton: None,
        layout: Layout::Coco17,
        parcel: p,
        hands: [l, pose(0.5)],
        parcels: Vec::new(),
        action: None,
    };
    let mut st = TrackingStage::new(&TrackingConfig::default()).unwrap();
    assert_eq!(st.step(0.0, &obs(None, pose(0.3))).unwrap(), [None; 3]);
    let b = st.step(1.0 / 30.0, &obs(pose(0.0), pose(0.3))).unwrap();
    assert!(b.iter().all(Option::is_some));
    let b = st.step(2.0 / 30.0, &obs(pose(2.0), pose(0.3))).unwrap();
    assert_eq!(st.resets(), 1);
    assert!((b[0].unwrap().position_m[0] - 2.0).abs() < 0.01);
    // The left hand disappears: still predicted for 0.5 s, then lost.
    let mut t = 2.0 / 30.0;
    let mut lost_at = None;
    for _ in 0..30 {
        t += 1.0 / 30.0;
        let b = st.step(t, &obs(pose(2.0), None)).unwrap();
        if b[1].is_none() {
            lost_at.get_or_insert(t);
        }
    }
    assert!(
        (lost_at.unwrap() - 2.0 / 30.0 - 0.5).abs() < 0.04,
        "{lost_at:?}"
    );
    assert!(st.step(t, &obs(pose(2.0), None)).is_err());
}
