//! Posture classification from synthetic skeletons whose codes are known by construction, in
//! every layout; missing and low-confidence joints.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)] // tests may fail loudly

use std::f64::consts::PI;

use hrc_owas::synth::SynthPosture;
use hrc_owas::{
    Arms, Back, Joint, Keypoint, Layout, Legs, Load, PostureClassifier, PostureEstimate,
    PostureThresholds, Skeleton,
};

const DEG: f64 = PI / 180.0;

fn classify_in(layout: Layout, pose: &SynthPosture) -> PostureEstimate {
    let keypoints = pose.keypoints(layout);
    let skeleton = Skeleton::new(layout, &keypoints).expect("layout-sized skeleton");
    PostureClassifier::default().classify(&skeleton, Some(Load::UpTo10Kg))
}

/// Classifies in every layout, checks they agree, returns the (back, arms, legs) codes.
fn codes(pose: SynthPosture) -> (Option<Back>, Option<Arms>, Option<Legs>) {
    let results: Vec<_> = Layout::ALL
        .iter()
        .map(|&layout| {
            let e = classify_in(layout, &pose);
            (e.back, e.arms, e.legs)
        })
        .collect();
    assert!(
        results.windows(2).all(|w| w[0] == w[1]),
        "layouts disagree: {results:?}"
    );
    results[0]
}

#[test]
fn standing_upright_is_1_1_2() {
    let pose = SynthPosture::standing();
    assert_eq!(
        codes(pose),
        (
            Some(Back::Straight),
            Some(Arms::BothBelow),
            Some(Legs::TwoStraight)
        )
    );
    let e = classify_in(Layout::Coco17, &pose);
    assert_eq!(e.code().map(|c| c.to_string()), Some("1121".to_owned()));
    assert_eq!(e.action_category().map(|c| c.code()), Some(1));
}

#[test]
fn measured_trunk_angles_are_the_built_ones() {
    let mut pose = SynthPosture::standing().with_trunk(35.0 * DEG, 12.0 * DEG, -25.0 * DEG);
    pose.heading_rad = 1.1; // facing any direction
    pose.position_m = [3.0, -2.0];
    let m = classify_in(Layout::MediaPipe33, &pose).measures;
    let close = |got: Option<f64>, want: f64| (got.unwrap_or(f64::NAN) - want).abs() < 1e-9;
    assert!(close(m.trunk_flexion_rad, 35.0 * DEG), "{m:?}");
    assert!(close(m.lateral_bend_rad, 12.0 * DEG), "{m:?}");
    assert!(close(m.trunk_twist_rad, -25.0 * DEG), "{m:?}");
}

#[test]
fn back_flexion_side_bend_and_twist_are_separate() {
    let back = |f: f64, l: f64, t: f64| {
        codes(SynthPosture::standing().with_trunk(f * DEG, l * DEG, t * DEG)).0
    };
    assert_eq!(back(19.0, 0.0, 0.0), Some(Back::Straight));
    assert_eq!(back(21.0, 0.0, 0.0), Some(Back::Bent));
    assert_eq!(
        back(-25.0, 0.0, 0.0),
        Some(Back::Bent),
        "backward bending is bent too"
    );
    assert_eq!(back(80.0, 0.0, 0.0), Some(Back::Bent));
    // A pure side bend is "bent sideways" (3), never "bent" (2).
    assert_eq!(back(0.0, 30.0, 0.0), Some(Back::Twisted));
    assert_eq!(back(0.0, -30.0, 0.0), Some(Back::Twisted));
    assert_eq!(back(0.0, 0.0, 30.0), Some(Back::Twisted));
    assert_eq!(back(0.0, 0.0, -30.0), Some(Back::Twisted));
    assert_eq!(back(45.0, 0.0, 30.0), Some(Back::BentAndTwisted));
    assert_eq!(
        back(45.0, 25.0, 0.0),
        Some(Back::BentAndTwisted),
        "bent forward and sideways"
    );
    // Twist measured about the trunk axis stays right when deeply bent.
    assert_eq!(back(70.0, 0.0, 10.0), Some(Back::Bent));
}

#[test]
fn side_bend_can_be_ignored() {
    let t = PostureThresholds {
        lateral_bend_counts_as_twist: false,
        ..Default::default()
    };
    let classifier = PostureClassifier::new(t).expect("valid thresholds");
    let keypoints = SynthPosture::standing()
        .with_trunk(0.0, 30.0 * DEG, 0.0)
        .keypoints(Layout::Coco17);
    let skeleton = Skeleton::new(Layout::Coco17, &keypoints).expect("17 joints");
    assert_eq!(
        classifier.classify(&skeleton, None).back,
        Some(Back::Straight)
    );
}

#[test]
fn arms_at_or_above_shoulder_level() {
    let arms = |l: f64, r: f64| codes(SynthPosture::standing().with_arms(l * DEG, r * DEG)).1;
    assert_eq!(arms(0.0, 80.0), Some(Arms::BothBelow));
    assert_eq!(arms(0.0, 95.0), Some(Arms::OneAtOrAbove));
    assert_eq!(arms(170.0, 10.0), Some(Arms::OneAtOrAbove));
    assert_eq!(arms(120.0, 150.0), Some(Arms::BothAtOrAbove));
    // The wrist alone above the shoulder also counts: elbow low, forearm raised.
    let mut pose = SynthPosture::standing().with_arms(60.0 * DEG, 0.0);
    pose.left_elbow_flexion_rad = 100.0 * DEG;
    assert_eq!(codes(pose).1, Some(Arms::OneAtOrAbove));
}

#[test]
fn leg_postures() {
    let legs = |pose: SynthPosture| codes(pose).2;
    assert_eq!(
        legs(SynthPosture::standing().with_legs(5.0 * DEG, 10.0 * DEG)),
        Some(Legs::TwoStraight)
    );
    // Squat: thighs forward 70 degrees, knees 95 degrees.
    assert_eq!(
        legs(SynthPosture::standing().with_legs(70.0 * DEG, 95.0 * DEG)),
        Some(Legs::TwoBent)
    );
    // Deep squat, hips below the knees.
    assert_eq!(
        legs(SynthPosture::standing().with_legs(110.0 * DEG, 140.0 * DEG)),
        Some(Legs::TwoBent)
    );
    // One foot lifted (hip and knee of the left leg flexed), right leg straight.
    let mut one = SynthPosture::standing();
    one.left_hip_flexion_rad = 40.0 * DEG;
    one.left_knee_flexion_rad = 80.0 * DEG;
    assert_eq!(legs(one), Some(Legs::OneStraight));
    // The same with the supporting right knee bent.
    one.right_hip_flexion_rad = 35.0 * DEG;
    one.right_knee_flexion_rad = 45.0 * DEG;
    assert_eq!(legs(one), Some(Legs::OneBent));
    // Kneeling on the right knee.
    let mut kneel = SynthPosture::standing();
    kneel.left_hip_flexion_rad = 90.0 * DEG;
    kneel.left_knee_flexion_rad = 90.0 * DEG;
    kneel.right_knee_flexion_rad = 90.0 * DEG;
    kneel.pelvis_height_m = Some(0.52);
    assert_eq!(legs(kneel), Some(Legs::Kneeling));
    // Sitting on a chair: thighs horizontal, shanks vertical, pelvis 0.43 m behind the ankles.
    let mut sit = SynthPosture::standing().with_legs(90.0 * DEG, 90.0 * DEG);
    sit.pelvis_height_m = Some(0.08 + 0.43);
    assert_eq!(legs(sit), Some(Legs::Sitting));
    // A single bent knee with both feet down (a lunge) is read conservatively as two bent.
    let mut lunge = SynthPosture::standing();
    lunge.left_hip_flexion_rad = 40.0 * DEG;
    lunge.left_knee_flexion_rad = 50.0 * DEG;
    lunge.right_hip_flexion_rad = -20.0 * DEG;
    // Ankles 0.055 m apart in height: both feet down, the left knee bent 50 degrees.
    assert_eq!(legs(lunge), Some(Legs::TwoBent));
}

#[test]
fn missing_low_confidence_or_non_finite_joints_make_the_segment_unknown() {
    let layout = Layout::Coco17;
    let base = SynthPosture::standing().keypoints(layout);
    let with = |joint: Joint, k: Keypoint| {
        let mut kp = base.clone();
        kp[layout.index(joint)] = k;
        let skeleton = Skeleton::new(layout, &kp).expect("17 joints");
        PostureClassifier::default().classify(&skeleton, Some(Load::UpTo10Kg))
    };
    let p = base[layout.index(Joint::LeftHip)].position_in_world_m;
    for bad in [
        Keypoint::MISSING,
        Keypoint::with_confidence(p, 0.1),
        Keypoint::with_confidence(p, f64::NAN),
        Keypoint::new([f64::NAN, 0.0, 1.0]),
        Keypoint::new([0.0, f64::INFINITY, 1.0]),
    ] {
        let e = with(Joint::LeftHip, bad);
        assert_eq!(e.back, None);
        assert_eq!(e.legs, None);
        assert_eq!(
            e.arms,
            Some(Arms::BothBelow),
            "the arms do not need the hips"
        );
        assert_eq!(e.code(), None);
        assert_eq!(e.action_category(), None);
    }
    // A missing wrist with the elbow below the shoulder cannot be decided.
    let e = with(Joint::RightWrist, Keypoint::MISSING);
    assert_eq!(e.arms, None);
    assert_eq!(e.back, Some(Back::Straight));
    // A missing knee: legs unknown, unless the other knee shows kneeling.
    assert_eq!(with(Joint::LeftKnee, Keypoint::MISSING).legs, None);
}

#[test]
fn all_missing_is_all_unknown_not_a_panic() {
    for layout in Layout::ALL {
        let kp = vec![Keypoint::MISSING; layout.joint_count()];
        let skeleton = Skeleton::new(layout, &kp).expect("sized");
        let e = PostureClassifier::default().classify(&skeleton, None);
        assert_eq!((e.back, e.arms, e.legs, e.load), (None, None, None, None));
    }
}

#[test]
fn wrong_joint_count_and_bad_thresholds_are_errors() {
    let kp = SynthPosture::standing().keypoints(Layout::Coco17);
    let err = Skeleton::new(Layout::Body25, &kp)
        .map(|_| ())
        .map_err(|e| e.to_string());
    assert_eq!(
        err,
        Err("skeleton has 17 joints but layout body25 needs 25".to_owned())
    );
    let t = PostureThresholds {
        knee_flexion_bent_rad: -1.0,
        ..Default::default()
    };
    assert!(PostureClassifier::new(t).is_err());
    let t = PostureThresholds {
        min_joint_confidence: 1.5,
        ..Default::default()
    };
    assert!(PostureClassifier::new(t).is_err());
    assert!("coco-17".parse::<Layout>().is_ok());
    assert!("h36m".parse::<Layout>().is_err());
}

#[test]
fn feet_tucked_under_a_seat_need_the_pelvis_rule_disabled() {
    // Seated, thighs horizontal, shanks drawn back under the seat: the ankles are almost
    // below the hips, which the default reads as a squat.
    let mut tucked = SynthPosture::standing().with_legs(90.0 * DEG, 150.0 * DEG);
    tucked.pelvis_height_m = Some(0.08 + 0.43 * (60.0 * DEG).cos());
    assert_eq!(codes(tucked).2, Some(Legs::TwoBent));
    let t = PostureThresholds {
        sitting_min_hip_ankle_horizontal_m: 0.0,
        ..Default::default()
    };
    let classifier = PostureClassifier::new(t).expect("valid thresholds");
    let kp = tucked.keypoints(Layout::Coco17);
    let e = classifier.classify(
        &Skeleton::new(Layout::Coco17, &kp).expect("17 joints"),
        None,
    );
    assert_eq!(e.legs, Some(Legs::Sitting));
}
