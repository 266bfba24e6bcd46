//! Classification over time: walking, smoothing, sustained risk, the session summary.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)] // tests may fail loudly

use std::f64::consts::PI;

use hrc_owas::stream::MedianTie;
use hrc_owas::synth::SynthPosture;
use hrc_owas::{
    ActionCategory, Error, FrameAssessment, Layout, Legs, Load, MedianSmoother, RiskSignal,
    Skeleton, StreamConfig, StreamingClassifier, SustainedRiskDetector,
};

const DEG: f64 = PI / 180.0;
const FPS: f64 = 30.0;

fn run(
    poses: impl Iterator<Item = SynthPosture>,
    load: Load,
) -> hrc_owas::Result<(Vec<FrameAssessment>, hrc_owas::SessionSummary)> {
    let mut stream = StreamingClassifier::new(StreamConfig::default())?;
    let mut frames = Vec::new();
    for (i, pose) in poses.enumerate() {
        let kp = pose.keypoints(Layout::Coco17);
        frames.push(stream.push(
            i as f64 / FPS,
            &Skeleton::new(Layout::Coco17, &kp)?,
            Some(load),
        )?);
    }
    Ok((frames, stream.finish()))
}

/// Walking at `speed_mps` along +y with alternating leg swing.
fn walk(t_s: f64, speed_mps: f64) -> SynthPosture {
    let phase = 2.0 * PI * 0.9 * t_s;
    let mut pose = SynthPosture::standing();
    pose.position_m = [0.0, speed_mps * t_s];
    pose.left_hip_flexion_rad = 25.0 * DEG * phase.sin();
    pose.right_hip_flexion_rad = -25.0 * DEG * phase.sin();
    pose.left_knee_flexion_rad = (40.0 * DEG * phase.cos()).max(5.0 * DEG);
    pose.right_knee_flexion_rad = (-40.0 * DEG * phase.cos()).max(5.0 * DEG);
    pose
}

#[test]
fn walking_is_detected_after_the_history_fills() -> hrc_owas::Result<()> {
    let (frames, summary) = run((0..120).map(|i| walk(i as f64 / FPS, 1.0)), Load::UpTo10Kg)?;
    // Walking needs WALKING_MIN_HISTORY_S = 0.5 s of history: frame 15 on.
    assert!(
        frames[..15]
            .iter()
            .all(|f| f.estimate.legs != Some(Legs::Walking))
    );
    assert!(
        frames[15..]
            .iter()
            .all(|f| f.estimate.legs == Some(Legs::Walking)),
        "{:?}",
        frames
            .iter()
            .map(|f| f.estimate.legs.map(|l| l.code()))
            .collect::<Vec<_>>()
    );
    assert!((summary.legs_share[6] - 105.0 / 120.0).abs() < 1e-12);
    Ok(())
}

#[test]
fn standing_still_or_swaying_is_not_walking() -> hrc_owas::Result<()> {
    // Stepping in place: the feet move, the pelvis does not.
    let (frames, _) = run((0..90).map(|i| walk(i as f64 / FPS, 0.0)), Load::UpTo10Kg)?;
    assert!(
        frames
            .iter()
            .all(|f| f.estimate.legs != Some(Legs::Walking))
    );
    // Bending to lift moves the pelvis back 0.15 m, feet planted.
    let bend = (0..90).map(|i| {
        let u = i as f64 / 90.0;
        let mut pose = SynthPosture::standing().with_trunk(60.0 * DEG * u, 0.0, 0.0);
        pose.position_m = [0.0, -0.15 * u];
        pose
    });
    let (frames, _) = run(bend, Load::UpTo10Kg)?;
    assert!(
        frames
            .iter()
            .all(|f| f.estimate.legs != Some(Legs::Walking))
    );
    Ok(())
}

#[test]
fn median_over_four_samples() -> hrc_owas::Result<()> {
    use ActionCategory::*;
    let mut upper = MedianSmoother::new(4, MedianTie::Upper)?;
    let mut lower = MedianSmoother::new(4, MedianTie::Lower)?;
    let input = [
        Some(NearFuture),
        Some(NearFuture),
        Some(Immediately),
        Some(NearFuture),
        Some(Immediately),
        Some(Immediately),
        None,
        None,
        None,
        None,
    ];
    let codes = |v: Vec<Option<ActionCategory>>| -> Vec<u8> {
        v.into_iter().map(|c| c.map_or(0, |c| c.code())).collect()
    };
    let up = codes(input.iter().map(|&c| upper.push(c)).collect());
    let lo = codes(input.iter().map(|&c| lower.push(c)).collect());
    // 0 is unknown: the window of four is all unknown at the end.
    assert_eq!(up, [2, 2, 2, 2, 4, 4, 4, 4, 4, 0]);
    assert_eq!(lo, [2, 2, 2, 2, 2, 4, 4, 4, 4, 0]);
    assert!(MedianSmoother::new(0, MedianTie::Upper).is_err());
    Ok(())
}

#[test]
fn sustained_risk_starts_after_the_minimum_duration_and_tolerates_short_gaps()
-> hrc_owas::Result<()> {
    use ActionCategory::*;
    let mut d = SustainedRiskDetector::new(AsSoonAsPossible, 2.0, 0.5)?;
    let mut signals = Vec::new();
    for i in 0..200 {
        let t = i as f64 * 0.1;
        let c = match i {
            0..10 => Some(NearFuture),
            10..20 => Some(AsSoonAsPossible),
            20..24 => None, // 0.4 s dropout: tolerated
            24..40 => Some(Immediately),
            40..50 => Some(NoAction),
            50..60 => Some(Immediately), // 1 s: too short
            _ => Some(NoAction),
        };
        if let Some(s) = d.push(t, c) {
            signals.push((i, s));
        }
    }
    assert_eq!(signals.len(), 2);
    assert_eq!(signals[0].0, 30); // 1.0 s + 2.0 s
    assert!(
        matches!(signals[0].1, RiskSignal::Started { start_s, peak: Immediately } if (start_s - 1.0).abs() < 1e-9)
    );
    match signals[1] {
        (40, RiskSignal::Ended(e)) => {
            assert!((e.start_s - 1.0).abs() < 1e-9 && (e.end_s - 3.9).abs() < 1e-9);
            assert_eq!(e.peak, Immediately);
        }
        other => panic!("unexpected {other:?}"),
    }
    // A long dropout ends the episode.
    let mut d = SustainedRiskDetector::new(AsSoonAsPossible, 1.0, 0.45)?;
    let mut ended = None;
    for i in 0..40 {
        let t = i as f64 * 0.1;
        let c = if i < 20 { Some(Immediately) } else { None };
        if let Some(RiskSignal::Ended(e)) = d.push(t, c) {
            ended = Some((i, e));
        }
    }
    assert!(matches!(ended, Some((24, e)) if (e.end_s - 1.9).abs() < 1e-9));
    Ok(())
}

#[test]
fn summary_of_a_lift_session() -> hrc_owas::Result<()> {
    // 2 s standing, 5 s in a squat lift with a bent back (2142: category 3), 1 s standing.
    let squat = SynthPosture::standing()
        .with_trunk(50.0 * DEG, 0.0, 0.0)
        .with_legs(70.0 * DEG, 95.0 * DEG);
    let poses = (0..240).map(|i| {
        if (60..210).contains(&i) {
            squat
        } else {
            SynthPosture::standing()
        }
    });
    let (frames, summary) = run(poses, Load::UpTo20Kg)?;
    assert_eq!(
        frames[100].estimate.code().map(|c| c.to_string()),
        Some("2142".to_owned())
    );
    assert_eq!(summary.frames, 240);
    assert_eq!(summary.known_frames, 240);
    assert_eq!(summary.category_frames, [90, 0, 150, 0]);
    assert_eq!(summary.category_share, [0.375, 0.0, 0.625, 0.0]);
    assert_eq!(summary.back_share, [0.375, 0.625, 0.0, 0.0]);
    assert_eq!(summary.legs_share[3], 0.625);
    assert_eq!(summary.load_share, [0.0, 1.0, 0.0]);
    // Time-based: bent 62.5 % -> 2, two bent legs 62.5 % -> 3.
    assert_eq!(summary.time_based.back[1], ActionCategory::NearFuture);
    assert_eq!(summary.time_based.legs[3], ActionCategory::AsSoonAsPossible);
    assert_eq!(summary.time_based.worst, ActionCategory::AsSoonAsPossible);
    // One sustained episode (held 5 s > 4 s). The upper median of 4 samples turns risky on
    // the second risky frame and stays risky two frames after the last.
    assert_eq!(summary.risk_events.len(), 1);
    let e = summary.risk_events[0];
    assert!((e.start_s - 61.0 / FPS).abs() < 1e-9, "{e:?}");
    assert!((e.end_s - 211.0 / FPS).abs() < 1e-9, "{e:?}");
    let started: Vec<usize> = frames
        .iter()
        .enumerate()
        .filter(|(_, f)| matches!(f.risk, Some(RiskSignal::Started { .. })))
        .map(|(i, _)| i)
        .collect();
    assert_eq!(started, [61 + 120]);
    Ok(())
}

#[test]
fn timestamps_must_increase() -> hrc_owas::Result<()> {
    let mut stream = StreamingClassifier::new(StreamConfig::default())?;
    let kp = SynthPosture::standing().keypoints(Layout::Coco17);
    let skeleton = Skeleton::new(Layout::Coco17, &kp)?;
    stream.push(1.0, &skeleton, None)?;
    assert_eq!(
        stream.push(1.0, &skeleton, None),
        Err(Error::NonMonotonicTime {
            timestamp_s: 1.0,
            previous_s: 1.0
        })
    );
    assert!(stream.push(f64::NAN, &skeleton, None).is_err());
    let summary = stream.finish();
    assert_eq!(summary.frames, 1);
    assert_eq!(summary.known_frames, 0, "no load given: category unknown");
    assert_eq!(summary.unknown_share, 1.0);
    Ok(())
}

#[test]
fn invalid_stream_config_is_rejected() {
    let bad = StreamConfig {
        smoothing_window: 0,
        ..StreamConfig::default()
    };
    assert!(StreamingClassifier::new(bad).is_err());
    let mut bad = StreamConfig::default();
    bad.walking.window_s = 0.2; // shorter than the minimum history
    assert!(StreamingClassifier::new(bad).is_err());
    let bad = StreamConfig {
        risk_min_duration_s: f64::NAN,
        ..StreamConfig::default()
    };
    assert!(StreamingClassifier::new(bad).is_err());
}

#[test]
fn walking_without_knees_is_unknown_not_walking() -> hrc_owas::Result<()> {
    let mut stream = StreamingClassifier::new(StreamConfig::default())?;
    let layout = Layout::Coco17;
    let mut legs = Vec::new();
    for i in 0..60 {
        let mut kp = walk(i as f64 / FPS, 1.0).keypoints(layout);
        for joint in [hrc_owas::Joint::LeftKnee, hrc_owas::Joint::RightKnee] {
            kp[layout.index(joint)] = hrc_owas::Keypoint::MISSING;
        }
        let f = stream.push(
            i as f64 / FPS,
            &Skeleton::new(layout, &kp)?,
            Some(Load::UpTo10Kg),
        )?;
        legs.push(f.estimate.legs);
    }
    assert!(legs.iter().all(Option::is_none), "{legs:?}");
    Ok(())
}
