//! The converted MediaPipe models on real photographs, through ONNX Runtime:
//! the whole path (ROI, warp, model, decoding, next ROI) equals Python
//! onnxruntime + `reference/mediapipe/mp_reference.py` (the committed
//! `tests/data/mediapipe/*.json`, made by `make_reference.py`) to 1e-4, and
//! the poses and hands are anatomically plausible.
//!
//! Needs `perception/reference/mediapipe/convert.sh` to have filled the
//! cache (`$HRC_PERCEPTION_CACHE` or `<workspace>/.cache/hrc-perception`).
#![cfg(feature = "onnx")]
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::indexing_slicing,
    clippy::print_stderr,
    missing_docs
)]

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use hrc_perception::ImageView;
use hrc_perception::mediapipe::{
    HandLandmarker, HandLandmarks, Handedness, MediaPipeModel, PalmDetector, PoseLandmarker,
    PoseLandmarks, Roi,
};
use hrc_perception::onnx::ModelOptions;
use hrc_perception::view::load_rgb;
use serde_json::Value;

mod support;

/// The bound between our landmarks and Python onnxruntime's, on
/// normalized coordinates, visibility, presence and world metres.
const TOL: f64 = 1e-4;
/// The bound on pixel coordinates: `f32` pixels are 6e-5 apart at 768 px, so
/// an ulp of the f32 arithmetic (numpy's `exp` vs libm's) is already 6e-5.
const PX_TOL: f64 = 1e-3;

const SCRIPT: &str = "perception/reference/mediapipe/convert.sh";

fn cached(rel: &str) -> PathBuf {
    let p = support::project_cache_dir().join(rel);
    assert!(
        p.is_file(),
        "missing {}: run {SCRIPT} first (it downloads the mediapipe 0.10.21 wheel from PyPI, \
         converts its models to ONNX and writes the test photographs; set \
         HRC_PERCEPTION_CACHE to use another cache)",
        p.display()
    );
    p
}

fn options() -> ModelOptions {
    // One thread, like make_reference.py, so the reductions run in the same order.
    ModelOptions {
        threads: 1,
        ..ModelOptions::default()
    }
}

fn model_file(m: MediaPipeModel) -> PathBuf {
    cached(&format!("models/{}", m.file_name()))
}

fn pose_model() -> &'static PoseLandmarker {
    static M: OnceLock<PoseLandmarker> = OnceLock::new();
    M.get_or_init(|| {
        PoseLandmarker::load(model_file(MediaPipeModel::PoseLandmarkFull), &options()).unwrap()
    })
}

fn data(name: &str) -> Value {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/mediapipe")
        .join(name);
    serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap()
}

fn image(name: &str) -> image::RgbImage {
    load_rgb(cached(&format!("images/{name}.png"))).unwrap()
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// The largest difference seen, per quantity, for the report at the end.
#[derive(Default, Debug)]
struct MaxDiff {
    norm: f64,
    px: f64,
    world_m: f64,
    visibility: f64,
}

#[track_caller]
fn close(what: &str, got: f64, want: f64, tol: f64, seen: &mut f64) {
    let d = (got - want).abs();
    *seen = seen.max(d);
    assert!(
        d <= tol,
        "{what}: got {got}, Python onnxruntime {want} (|diff| {d:e} > {tol:e})"
    );
}

#[track_caller]
fn roi_close(what: &str, got: &Roi, want: &Value) {
    let mut seen = 0.0;
    for (g, k) in [
        (got.x_center, "x_center"),
        (got.y_center, "y_center"),
        (got.width, "width"),
        (got.height, "height"),
        (got.rotation_rad, "rotation"),
    ] {
        close(&format!("{what}.{k}"), g, num(&want[k]), 1e-6, &mut seen);
    }
}

fn check_pose(label: &str, p: &PoseLandmarks, d: &Value, px_tol: f64, m: &mut MaxDiff) {
    close(
        label,
        f64::from(p.score),
        num(&d["pose_score"]),
        TOL,
        &mut 0.0,
    );
    for (i, (l, r)) in p
        .landmarks
        .iter()
        .zip(d["landmarks"].as_array().unwrap())
        .enumerate()
    {
        let what = format!("{label} landmark {i} {}", r["name"]);
        close(&what, f64::from(l.x_norm), num(&r["x"]), TOL, &mut m.norm);
        close(&what, f64::from(l.y_norm), num(&r["y"]), TOL, &mut m.norm);
        close(&what, f64::from(l.z_norm), num(&r["z"]), TOL, &mut m.norm);
        close(&what, f64::from(l.x_px), num(&r["x_px"]), px_tol, &mut m.px);
        close(&what, f64::from(l.y_px), num(&r["y_px"]), px_tol, &mut m.px);
        close(
            &what,
            f64::from(l.visibility),
            num(&r["visibility"]),
            TOL,
            &mut m.visibility,
        );
        close(
            &what,
            f64::from(l.presence),
            num(&r["presence"]),
            TOL,
            &mut m.visibility,
        );
    }
    for (w, r) in p
        .world_m
        .iter()
        .zip(d["world_landmarks"].as_array().unwrap())
    {
        for (g, k) in w.iter().zip(["x", "y", "z"]) {
            close(label, f64::from(*g), num(&r[k]), TOL, &mut m.world_m);
        }
    }
    roi_close(&format!("{label} next_roi"), &p.next_roi, &d["next_roi"]);
}

fn joint(name: &str) -> usize {
    hrc_perception::Layout::MediaPipe33
        .index(name)
        .unwrap_or_else(|| panic!("{name}"))
}

/// Anatomy that holds for an upright person facing the camera.
fn check_plausible(label: &str, p: &PoseLandmarks) {
    assert!(p.is_present(), "{label}: score {}", p.score);
    let y = |n: &str| p.landmarks[joint(n)].y_px;
    let x = |n: &str| p.landmarks[joint(n)].x_px;
    let mid = |a: &str, b: &str| (y(a) + y(b)) / 2.0;
    let shoulders = mid("left_shoulder", "right_shoulder");
    let hips = mid("left_hip", "right_hip");
    let knees = mid("left_knee", "right_knee");
    let ankles = mid("left_ankle", "right_ankle");
    assert!(y("nose") < shoulders, "{label}: nose below the shoulders");
    assert!(shoulders < hips, "{label}: shoulders below the hips");
    assert!(hips < knees, "{label}: hips below the knees");
    assert!(knees < ankles, "{label}: knees below the ankles");
    assert!(
        y("left_eye").max(y("right_eye")) < y("mouth_left").min(y("mouth_right")),
        "{label}: eyes below the mouth"
    );
    // The torso is taller than it is wide, and every joint is in the image's
    // neighbourhood.
    let shoulder_w = (x("left_shoulder") - x("right_shoulder")).abs();
    assert!(
        hips - shoulders > 0.5 * shoulder_w,
        "{label}: torso too flat"
    );
    // Core joints are visible.
    for n in [
        "nose",
        "left_shoulder",
        "right_shoulder",
        "left_hip",
        "right_hip",
    ] {
        let v = p.landmarks[joint(n)].visibility;
        assert!(v > 0.5, "{label}: {n} visibility {v}");
    }
    // World landmarks: origin between the hips, human-sized, head up (y down).
    let w = |n: &str| p.world_m[joint(n)];
    let (lh, rh) = (w("left_hip"), w("right_hip"));
    let hip_mid = [
        (lh[0] + rh[0]) / 2.0,
        (lh[1] + rh[1]) / 2.0,
        (lh[2] + rh[2]) / 2.0,
    ];
    let norm = |v: [f32; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    assert!(
        norm(hip_mid) < 0.05,
        "{label}: world origin {hip_mid:?} not between the hips"
    );
    let (ls, rs) = (w("left_shoulder"), w("right_shoulder"));
    let sw = norm([ls[0] - rs[0], ls[1] - rs[1], ls[2] - rs[2]]);
    assert!((0.2..0.55).contains(&sw), "{label}: shoulder width {sw} m");
    let nose_up = hip_mid[1] - w("nose")[1];
    assert!(
        (0.3..1.0).contains(&nose_up),
        "{label}: nose {nose_up} m above the hips"
    );
    // (No world check on the legs: messi5 kicks with one leg raised, and the
    // astronaut's legs are outside the photograph.)
    // The left joints are on the person's left: mirrored in the image of a
    // person facing the camera.
    assert!(
        x("left_shoulder") > x("right_shoulder"),
        "{label}: shoulders swapped"
    );
    assert!(x("left_hip") > x("right_hip"), "{label}: hips swapped");
}

fn roi_of(v: &Value) -> Roi {
    Roi {
        x_center: num(&v["x_center"]),
        y_center: num(&v["y_center"]),
        width: num(&v["width"]),
        height: num(&v["height"]),
        rotation_rad: num(&v["rotation"]),
    }
}

/// Runs a two-stage pose case: `first` on `images[0]`, then the next ROI on
/// `images[1]`. The second stage runs twice: on the reference's ROI (the same
/// input as Python: everything to the tolerances), and on our own
/// `next_roi`, which differs from it in the last `f32` bits (the heatmap
/// refinement's `exp`), enough to move the model output by ~1e-3 px.
fn pose_case(file: &str, images: [&str; 2], first: Roi, facing: bool) {
    let doc = data(file);
    let stages = doc["stages"].as_array().unwrap();
    let model = pose_model();
    let mut m = MaxDiff::default();
    let mut ours = first;
    for (stage, name) in stages.iter().zip(images) {
        let label = format!("{file} {}", stage["label"]);
        roi_close(&format!("{label} roi"), &ours, &stage["roi"]);
        let img = image(name);
        let view = ImageView::from_rgb_image(&img).unwrap();
        let roi = roi_of(&stage["roi"]);
        let p = model.detect(&view, &roi).unwrap();
        assert_eq!(p.roi, roi);
        check_pose(&label, &p, &stage["decoded"], PX_TOL, &mut m);
        if facing {
            check_plausible(&label, &p);
        } else {
            check_upright(&label, &p);
        }
        if ours != roi {
            let tracked = model.detect(&view, &ours).unwrap();
            let max_px = f64::from(view.width().max(view.height()) as u32) * TOL;
            check_pose(
                &format!("{label} (our ROI)"),
                &tracked,
                &stage["decoded"],
                max_px,
                &mut MaxDiff::default(),
            );
        }
        ours = p.next_roi;
    }
    eprintln!("{file}: max |diff| vs Python onnxruntime: {m:?}");
}

/// The vtest pedestrians are small and seen from above and behind: only the
/// vertical order and the world frame are checked.
fn check_upright(label: &str, p: &PoseLandmarks) {
    assert!(p.is_present(), "{label}: score {}", p.score);
    let y = |n: &str| p.landmarks[joint(n)].y_px;
    let mid = |a: &str, b: &str| (y(a) + y(b)) / 2.0;
    assert!(
        y("nose") < mid("left_shoulder", "right_shoulder"),
        "{label}"
    );
    assert!(
        mid("left_shoulder", "right_shoulder") < mid("left_hip", "right_hip"),
        "{label}"
    );
    assert!(
        mid("left_hip", "right_hip") < mid("left_knee", "right_knee"),
        "{label}"
    );
    assert!(
        mid("left_knee", "right_knee") < mid("left_ankle", "right_ankle"),
        "{label}"
    );
    let w = |n: &str| p.world_m[joint(n)];
    let hip_y = (w("left_hip")[1] + w("right_hip")[1]) / 2.0;
    assert!(
        w("nose")[1] < hip_y - 0.3,
        "{label}: world nose not above the hips"
    );
    let h_px = mid("left_ankle", "right_ankle") - y("nose");
    assert!(h_px > 30.0, "{label}: person only {h_px} px tall");
}

#[test]
fn pose_astronaut() {
    pose_case(
        "pose_astronaut.json",
        ["astronaut", "astronaut"],
        Roi::FULL_FRAME,
        true,
    );
}

#[test]
fn pose_messi5() {
    pose_case(
        "pose_messi5.json",
        ["messi5", "messi5"],
        Roi::FULL_FRAME,
        true,
    );
}

fn vtest(file: &str) {
    let doc = data(file);
    let b = &doc["detector_box_pixels"];
    let side = num(&b["side"]);
    let first =
        Roi::from_center_size_px([num(&b["cx"]), num(&b["cy"])], [side, side], 0.0, 768, 576)
            .unwrap();
    pose_case(file, ["vtest_f0000", "vtest_f0001"], first, false);
}

#[test]
fn pose_vtest_person_left_tracked_over_two_frames() {
    vtest("pose_vtest_person_left.json");
}

#[test]
fn pose_vtest_person_right_tracked_over_two_frames() {
    vtest("pose_vtest_person_right.json");
}

#[test]
fn pose_from_a_bgr_frame_equals_rgb() {
    let img = image("messi5");
    let bgr: Vec<u8> = img
        .as_raw()
        .chunks(3)
        .flat_map(|p| [p[2], p[1], p[0]])
        .collect();
    let (w, h) = (img.width() as usize, img.height() as usize);
    let a = ImageView::from_rgb_image(&img).unwrap();
    let b = ImageView::new(&bgr, w, h, w * 3, hrc_perception::PixelFormat::Bgr8).unwrap();
    let model = pose_model();
    assert_eq!(
        model.detect(&a, &Roi::FULL_FRAME).unwrap(),
        model.detect(&b, &Roi::FULL_FRAME).unwrap()
    );
    let all = model
        .detect_all(&a, &[Roi::FULL_FRAME, Roi::FULL_FRAME])
        .unwrap();
    assert_eq!(all[0], all[1]);
}

fn check_hand(label: &str, hand: &HandLandmarks, d: &Value, m: &mut MaxDiff) {
    close(
        label,
        f64::from(hand.presence),
        num(&d["presence"]),
        TOL,
        &mut 0.0,
    );
    close(
        label,
        f64::from(hand.left_probability),
        num(&d["handedness"]["Left"]),
        TOL,
        &mut 0.0,
    );
    let want = if d["handedness"]["label"] == "Left" {
        Handedness::Left
    } else {
        Handedness::Right
    };
    assert_eq!(hand.handedness, want, "{label}");
    for (l, r) in hand
        .landmarks
        .iter()
        .zip(d["landmarks"].as_array().unwrap())
    {
        let what = format!("{label} {}", r["name"]);
        close(&what, f64::from(l.x_norm), num(&r["x"]), TOL, &mut m.norm);
        close(&what, f64::from(l.y_norm), num(&r["y"]), TOL, &mut m.norm);
        close(&what, f64::from(l.z_norm), num(&r["z"]), TOL, &mut m.norm);
        close(&what, f64::from(l.x_px), num(&r["x_px"]), PX_TOL, &mut m.px);
        close(&what, f64::from(l.y_px), num(&r["y_px"]), PX_TOL, &mut m.px);
    }
    for (w, r) in hand
        .world_m
        .iter()
        .zip(d["world_landmarks"].as_array().unwrap())
    {
        for (g, k) in w.iter().zip(["x", "y", "z"]) {
            close(label, f64::from(*g), num(&r[k]), TOL, &mut m.world_m);
        }
    }
    roi_close(&format!("{label} next_roi"), &hand.next_roi, &d["next_roi"]);
}

fn check_hand_plausible(label: &str, hand: &HandLandmarks) {
    assert!(hand.is_present(), "{label}: presence {}", hand.presence);
    let px = |i: usize| [hand.landmarks[i].x_px, hand.landmarks[i].y_px];
    let dist2 = |a: [f32; 2], b: [f32; 2]| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
    // Each fingertip is further from the wrist than its finger's base.
    for (tip, base) in [(4, 2), (8, 5), (12, 9), (16, 13), (20, 17)] {
        assert!(
            dist2(px(0), px(tip)) > dist2(px(0), px(base)),
            "{label}: tip {tip} closer to the wrist than joint {base}"
        );
    }
    let w = |i: usize| hand.world_m[i];
    let d3 = |a: [f32; 3], b: [f32; 3]| {
        ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
    };
    // An adult palm: wrist to middle-finger MCP 7-12 cm, to its tip 14-22 cm.
    let palm = d3(w(0), w(9));
    assert!((0.07..0.12).contains(&palm), "{label}: palm {palm} m");
    let finger = d3(w(0), w(12));
    assert!(
        (0.14..0.22).contains(&finger),
        "{label}: hand length {finger} m"
    );
    // The hand is where the ROI was.
    let r = &hand.roi;
    for l in &hand.landmarks {
        let (dx, dy) = (
            f64::from(l.x_norm) - r.x_center,
            f64::from(l.y_norm) - r.y_center,
        );
        assert!(
            dx.abs() < r.width && dy.abs() < r.height,
            "{label}: landmark outside its ROI"
        );
    }
}

#[test]
fn hands_on_messi5_palm_detection_then_tracking() {
    let doc = data("hand_messi5.json");
    let palm_model =
        PalmDetector::load(model_file(MediaPipeModel::PalmDetectionFull), &options()).unwrap();
    let hand_model =
        HandLandmarker::load(model_file(MediaPipeModel::HandLandmarkFull), &options()).unwrap();
    let img = image("messi5");
    let view = ImageView::from_rgb_image(&img).unwrap();
    let (w, h) = (view.width(), view.height());

    let palms = palm_model.detect(&view).unwrap();
    let want = doc["palm_detection"]["detections_image_coords"]
        .as_array()
        .unwrap();
    assert_eq!(palms.len(), want.len());
    assert!(!palms.is_empty(), "no palm in messi5");
    let stages = doc["stages"].as_array().unwrap();
    let mut m = MaxDiff::default();
    for (i, (p, r)) in palms.iter().zip(want).enumerate() {
        let mut s = 0.0;
        close(
            "palm score",
            f64::from(p.score),
            num(&r["score"]),
            TOL,
            &mut s,
        );
        close("palm xmin", p.x_min, num(&r["xmin"]), TOL, &mut s);
        close("palm ymin", p.y_min, num(&r["ymin"]), TOL, &mut s);
        close("palm w", p.width, num(&r["w"]), TOL, &mut s);
        close("palm h", p.height, num(&r["h"]), TOL, &mut s);
        for (k, rk) in p.keypoints.iter().zip(r["keypoints"].as_array().unwrap()) {
            close("palm keypoint", k[0], num(&rk[0]), TOL, &mut s);
            close("palm keypoint", k[1], num(&rk[1]), TOL, &mut s);
        }
        let merged: Vec<u64> = r["merged"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_u64().unwrap())
            .collect();
        assert_eq!(
            p.merged.iter().map(|v| *v as u64).collect::<Vec<_>>(),
            merged
        );
        eprintln!("palm {i}: max |diff| {s:e}");

        // Palm -> hand ROI -> landmarks -> next ROI -> landmarks.
        let mut roi = p.hand_roi(w, h).unwrap();
        for stage in stages.iter().filter(|s| {
            s["label"]
                .as_str()
                .unwrap()
                .starts_with(&format!("palm{i}_"))
        }) {
            let label = stage["label"].as_str().unwrap();
            roi_close(&format!("{label} roi"), &roi, &stage["roi"]);
            let hand = hand_model.detect(&view, &roi).unwrap();
            check_hand(label, &hand, &stage["decoded"], &mut m);
            check_hand_plausible(label, &hand);
            roi = hand.next_roi;
        }
    }
    eprintln!("hands: max |diff| vs Python onnxruntime: {m:?}");
}

#[test]
fn lite_models_load_and_find_the_same_hand() {
    let palm_model =
        PalmDetector::load(model_file(MediaPipeModel::PalmDetectionLite), &options()).unwrap();
    let hand_model =
        HandLandmarker::load(model_file(MediaPipeModel::HandLandmarkLite), &options()).unwrap();
    let full = data("hand_messi5.json");
    let img = image("messi5");
    let view = ImageView::from_rgb_image(&img).unwrap();
    // The lite hand model on the full pipeline's ROI agrees with the full
    // model to a few pixels.
    let stage = &full["stages"][0];
    let roi = roi_of(&stage["roi"]);
    let hand = hand_model.detect(&view, &roi).unwrap();
    assert!(hand.is_present());
    for (l, want) in hand
        .landmarks
        .iter()
        .zip(stage["decoded"]["landmarks"].as_array().unwrap())
    {
        let d =
            (f64::from(l.x_px) - num(&want["x_px"])).hypot(f64::from(l.y_px) - num(&want["y_px"]));
        assert!(d < 6.0, "lite vs full: {} px at {}", d, want["name"]);
    }
    // The lite palm detector runs (whether it finds this small palm is its business).
    let palms = palm_model.detect(&view).unwrap();
    for p in &palms {
        assert!(p.score >= 0.5);
        p.hand_roi(view.width(), view.height())
            .unwrap()
            .validate()
            .unwrap();
    }
}

#[test]
fn a_wrong_model_is_refused() {
    let e = HandLandmarker::load(model_file(MediaPipeModel::PoseLandmarkFull), &options())
        .unwrap_err()
        .to_string();
    assert!(e.contains("input_1"), "{e}");
}
