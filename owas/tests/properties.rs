//! Invariants, by proptest: categories in 1..=4, more load never lowers the category (table
//! and score), parse/display round trip, and arbitrary skeletons never panic.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)] // tests may fail loudly

use proptest::prelude::*;

use hrc_owas::synth::SynthPosture;
use hrc_owas::{Keypoint, Layout, Load, PostureClassifier, PostureCode, Skeleton, WeightedScore};

fn code() -> impl Strategy<Value = PostureCode> {
    (1i64..=4, 1i64..=3, 1i64..=7, 1i64..=3)
        .prop_map(|(b, a, l, w)| PostureCode::from_digits(b, a, l, w).expect("in range"))
}

proptest! {
    #[test]
    fn category_is_always_1_to_4(code in code()) {
        prop_assert!((1..=4).contains(&code.action_category().code()));
        prop_assert!((1..=4).contains(&WeightedScore::default().category(code).code()));
    }

    #[test]
    fn more_load_never_lowers_the_category(code in code(), arms in 0.0f64..3.0, legs in 0.0f64..3.0, load in 0.0f64..3.0) {
        let weights = hrc_owas::ScoreWeights { back: 1.0, arms, legs, load };
        let score = WeightedScore::new(weights, [2.0, 4.0, 6.0]).expect("valid");
        for heavier in Load::ALL.into_iter().filter(|l| *l >= code.load) {
            let h = PostureCode { load: heavier, ..code };
            prop_assert!(h.action_category() >= code.action_category());
            prop_assert!(score.category(h) >= score.category(code));
            prop_assert!(WeightedScore::default().category(h) >= WeightedScore::default().category(code));
        }
    }

    #[test]
    fn parse_display_round_trip(code in code()) {
        let text = code.to_string();
        prop_assert_eq!(text.len(), 4);
        prop_assert_eq!(text.parse::<PostureCode>().expect("round trip"), code);
    }

    #[test]
    fn any_digits_parse_or_fail_cleanly(text in "[0-9]{0,6}") {
        let _ = text.parse::<PostureCode>();
    }

    #[test]
    fn load_code_is_monotone_in_kg(a in 0.0f64..100.0, b in 0.0f64..100.0) {
        let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
        prop_assert!(Load::from_kg(lo).expect("valid") <= Load::from_kg(hi).expect("valid"));
    }

    #[test]
    fn arbitrary_skeletons_never_panic(
        joints in prop::collection::vec(
            (prop::array::uniform3(prop_oneof![-3.0f64..3.0, Just(f64::NAN), Just(f64::INFINITY)]), 0.0f64..1.0),
            17,
        )
    ) {
        let kp: Vec<Keypoint> = joints.into_iter().map(|(p, c)| Keypoint::with_confidence(p, c)).collect();
        let skeleton = Skeleton::new(Layout::Coco17, &kp).expect("17 joints");
        let e = PostureClassifier::default().classify(&skeleton, Some(Load::UpTo10Kg));
        if let Some(c) = e.action_category() {
            prop_assert!((1..=4).contains(&c.code()));
        }
        for m in [e.measures.trunk_flexion_rad, e.measures.lateral_bend_rad, e.measures.trunk_twist_rad,
                  e.measures.left_knee_flexion_rad, e.measures.right_knee_flexion_rad].into_iter().flatten() {
            prop_assert!(m.is_finite());
        }
    }

    #[test]
    fn synthetic_poses_classify_the_same_in_every_layout(
        flexion in -0.5f64..1.5, lateral in -0.6f64..0.6, twist in -0.8f64..0.8,
        left_arm in 0.0f64..3.1, right_arm in 0.0f64..3.1, hip in 0.0f64..1.5, knee in 0.0f64..2.0,
        heading in -3.1f64..3.1,
    ) {
        let mut pose = SynthPosture::standing().with_trunk(flexion, lateral, twist).with_arms(left_arm, right_arm).with_legs(hip, knee);
        pose.heading_rad = heading;
        let results: Vec<_> = Layout::ALL.iter().map(|&layout| {
            let kp = pose.keypoints(layout);
            let e = PostureClassifier::default().classify(&Skeleton::new(layout, &kp).expect("sized"), None);
            (e.back, e.arms, e.legs)
        }).collect();
        prop_assert!(results.iter().all(|r| *r == results[0]));
        prop_assert!(results[0].0.is_some() && results[0].1.is_some() && results[0].2.is_some());
    }
}
