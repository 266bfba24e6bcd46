//! The skeleton-session file format: parsing, validation errors, and the shipped examples.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)] // tests may fail loudly
#![cfg(feature = "serde")]

use hrc_owas::session::{FrameRecord, SkeletonSession};
use hrc_owas::{Layout, StreamConfig};

fn data(name: &str) -> String {
    let path = format!("{}/examples/data/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

fn frame(joints: &str, n: usize) -> String {
    vec![joints; n].join(",")
}

#[test]
fn parses_null_three_and_four_element_joints() -> hrc_owas::Result<()> {
    let joints = format!("null,[0,0,1],[0,0,1,0.5],{}", frame("[0,0,1]", 14));
    let text = format!(r#"{{"layout":"coco17","fps":30.0,"load_kg":5.0,"frames":[[{joints}]]}}"#);
    let s = SkeletonSession::from_json_str(&text)?;
    assert_eq!(s.layout, Layout::Coco17);
    assert_eq!(s.frames.len(), 1);
    assert!(s.frames[0][0].valid_position(0.0).is_none());
    assert_eq!(s.frames[0][1].confidence, 1.0);
    assert_eq!(s.frames[0][2].confidence, 0.5);
    // Round trip through the writer.
    assert_eq!(
        SkeletonSession::from_json_str(&s.to_json()?)?.frames[0][2],
        s.frames[0][2]
    );
    Ok(())
}

#[test]
fn malformed_sessions_name_the_problem() {
    let ok17 = frame("[0,0,1]", 17);
    let cases = [
        (
            r#"{"layout":"coco17","fps":30.0,"frames":[[[0,0,1]]]}"#.to_owned(),
            "frame 0: layout coco17 needs 17 joints, got 1",
        ),
        (
            format!(
                r#"{{"layout":"coco17","fps":30.0,"frames":[[{ok17}],[{}]]}}"#,
                frame("[0,0]", 17)
            ),
            "frame 1, joint 0: expected [x, y, z] or [x, y, z, confidence], got 2 numbers",
        ),
        (
            format!(
                r#"{{"layout":"coco17","fps":30.0,"frames":[[[0,0,1,1.5],{}]]}}"#,
                frame("[0,0,1]", 16)
            ),
            "frame 0, joint 0: confidence 1.5 is outside [0, 1]",
        ),
        (
            format!(r#"{{"layout":"h36m","fps":30.0,"frames":[[{ok17}]]}}"#),
            "unknown joint layout \"h36m\"",
        ),
        (
            format!(r#"{{"layout":"coco17","fps":0,"frames":[[{ok17}]]}}"#),
            "fps must be > 0, got 0",
        ),
        (
            format!(r#"{{"layout":"coco17","fps":30,"load_kg":-2,"frames":[[{ok17}]]}}"#),
            "load of -2 kg is invalid",
        ),
        (
            r#"{"layout":"coco17","fps":30.0}"#.to_owned(),
            "missing field `frames`",
        ),
        (
            r#"{"layout":"coco17","fps":30.0,"frames":[[["a",0,1]]]}"#.to_owned(),
            "invalid type: string \"a\"",
        ),
        (
            r#"{"layout":"coco17","fps":30.0,"frames":[]"#.to_owned(),
            "EOF while parsing",
        ),
        (
            r#"{"layout":"coco17","fps":30.0,"frames":[],"extra":1}"#.to_owned(),
            "unknown field `extra`",
        ),
    ];
    for (text, expected) in cases {
        let err = SkeletonSession::from_json_str(&text)
            .map(|_| ())
            .map_err(|e| e.to_string());
        match err {
            Err(message) => assert!(
                message.contains(expected),
                "{message:?} does not contain {expected:?}"
            ),
            Ok(()) => panic!("accepted: {text}"),
        }
    }
}

#[test]
fn shipped_lifting_session_has_the_scripted_postures() -> hrc_owas::Result<()> {
    let session = SkeletonSession::from_json_str(&data("lifting.json"))?;
    assert_eq!(
        (session.layout, session.frames.len(), session.load_kg),
        (Layout::Coco17, 345, Some(12.0))
    );
    let (frames, summary) = session.assess(StreamConfig::default())?;
    let code = |i: usize| FrameRecord::new(i, &frames[i]).code;
    assert_eq!(code(5).as_deref(), Some("1122")); // standing, 12 kg
    assert_eq!(code(120).as_deref(), Some("2142")); // squat lift, bent back: category 3
    assert_eq!(code(300).as_deref(), Some("1172")); // carrying
    assert_eq!(code(340).as_deref(), Some("1322")); // placing above the shoulders
    assert_eq!(summary.risk_events.len(), 1);
    assert!(summary.risk_events[0].duration_s() > 5.0);
    assert!(summary.category_share[2] > 0.5);
    Ok(())
}

#[test]
fn shipped_sessions_cover_every_layout() -> hrc_owas::Result<()> {
    let walking = SkeletonSession::from_json_str(&data("walking.json"))?;
    assert_eq!(walking.layout, Layout::Body25);
    let (_, summary) = walking.assess(StreamConfig::default())?;
    assert!(summary.legs_share[6] > 0.7, "{:?}", summary.legs_share);
    let shelving = SkeletonSession::from_json_str(&data("shelving.json"))?;
    assert_eq!(shelving.layout, Layout::MediaPipe33);
    let (frames, summary) = shelving.assess(StreamConfig::default())?;
    assert!(
        summary.legs_share[5] > 0.3,
        "kneeling: {:?}",
        summary.legs_share
    );
    assert!(
        summary.back_share[2] > 0.3,
        "twisted or side bent: {:?}",
        summary.back_share
    );
    assert!(
        summary.arms_share[2] > 0.1,
        "both arms up: {:?}",
        summary.arms_share
    );
    assert!(
        frames.iter().any(|f| f.category.is_none()),
        "dropouts give unknown frames"
    );
    Ok(())
}

#[test]
fn configurations_reject_unknown_fields_and_scores_are_validated() {
    let err = serde_json::from_str::<StreamConfig>(r#"{"bogus": 1}"#)
        .map(|_| ())
        .map_err(|e| e.to_string());
    assert!(err.is_err_and(|e| e.contains("unknown field `bogus`")));
    let err = serde_json::from_str::<StreamConfig>(r#"{"posture": {"knee_flexion_bent": 0.5}}"#);
    assert!(err.is_err());
    let ok: StreamConfig =
        serde_json::from_str(r#"{"risk_min_duration_s": 2.0}"#).expect("partial config");
    assert_eq!(ok.risk_min_duration_s, 2.0);
    let bad =
        r#"{"weights":{"back":1.0,"arms":0.2,"legs":0.05,"load":0.2},"thresholds":[3.0,2.0,4.0]}"#;
    assert!(serde_json::from_str::<hrc_owas::WeightedScore>(bad).is_err());
    let good = serde_json::to_string(&hrc_owas::WeightedScore::default()).expect("serialise");
    assert_eq!(
        serde_json::from_str::<hrc_owas::WeightedScore>(&good).expect("round trip"),
        hrc_owas::WeightedScore::default()
    );
}

#[test]
fn a_tiny_fps_is_rejected() {
    let frame = vec!["[0,0,1]"; 17].join(",");
    let text = format!(r#"{{"layout":"coco17","fps":1e-310,"frames":[[{frame}],[{frame}]]}}"#);
    let err = SkeletonSession::from_json_str(&text)
        .map(|_| ())
        .map_err(|e| e.to_string());
    assert!(
        err.as_ref()
            .is_err_and(|e| e.contains("frame times that are not finite")),
        "{err:?}"
    );
}

#[test]
fn session_errors_are_typed() {
    use hrc_owas::{Error, JointProblem};
    let one_joint = r#"{"layout":"coco17","fps":30.0,"frames":[[[0,0,1]]]}"#;
    assert_eq!(
        SkeletonSession::from_json_str(one_joint).map(|_| ()),
        Err(Error::SessionJointCount {
            frame: 0,
            layout: "coco17",
            expected: 17,
            got: 1
        })
    );
    let confidence = format!(
        r#"{{"layout":"coco17","fps":30.0,"frames":[[[0,0,1,1.5],{}]]}}"#,
        vec!["[0,0,1]"; 16].join(",")
    );
    assert_eq!(
        SkeletonSession::from_json_str(&confidence).map(|_| ()),
        Err(Error::InvalidSessionJoint {
            frame: 0,
            joint: 0,
            problem: JointProblem::Confidence(1.5)
        })
    );
    // serde_json's error is kept (line and column), and its message is said once.
    let Err(Error::SessionJson(json)) = SkeletonSession::from_json_str("{\"layout\":") else {
        panic!("not a JSON error");
    };
    assert_eq!(json.get().line(), 1);
    let err = Error::SessionJson(json);
    assert!(std::error::Error::source(&err).is_none());
    assert_eq!(err.to_string(), err.clone().to_string());
}
