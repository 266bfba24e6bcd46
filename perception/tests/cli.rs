//! The `perception` program on the tiny planted models and the converted
//! MediaPipe models.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

use std::path::{Path, PathBuf};
use std::process::Command;

use hrc_perception::Rle;
use hrc_perception::slowonly::{MEAN_RGB, STD_RGB};
use serde_json::Value;

mod support;

fn models(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/models")
        .join(name)
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("hrc-perception-cli-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

fn png(path: &Path, w: u32, h: u32, v: u8) {
    image::RgbImage::from_pixel(w, h, image::Rgb([v, v, v]))
        .save(path)
        .unwrap();
}

fn perception(args: &[&str]) -> (bool, Vec<Value>, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_perception"))
        .args(args)
        .output()
        .unwrap();
    let stdout = String::from_utf8(out.stdout).unwrap();
    let values = stdout
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    (
        out.status.success(),
        values,
        String::from_utf8(out.stderr).unwrap(),
    )
}

#[test]
fn segment_prints_classes_boxes_and_coco_rle_masks_and_draws_them() {
    let img = tmp("black.png");
    png(&img, 640, 640, 0);
    let ann = tmp("seg.png");
    let model = models("tiny_yolo_seg.onnx");
    let (ok, out, err) = perception(&[
        "segment",
        "--model",
        model.to_str().unwrap(),
        "--annotate",
        ann.to_str().unwrap(),
        img.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    assert_eq!(out.len(), 1);
    let v = &out[0];
    assert_eq!(
        (v["width"].as_u64(), v["height"].as_u64()),
        (Some(640), Some(640))
    );
    let dets = v["detections"].as_array().unwrap();
    let classes: Vec<&str> = dets.iter().map(|d| d["class"].as_str().unwrap()).collect();
    // The planted parcel A, hands B, C, H (E's mask is empty at s = 0, so
    // ultralytics drops it).
    assert_eq!(classes, ["parcel", "hand", "hand", "hand"]);
    assert_eq!(
        dets[0]["box_xyxy"],
        serde_json::json!([120.0, 180.0, 280.0, 300.0])
    );
    let rle = &dets[0]["mask"];
    assert_eq!(rle["size"], serde_json::json!([640, 640]));
    // Parcel A's mask is its 160 x 120 box exactly (ultralytics 8.4 crops
    // after upsampling).
    let decoded = Rle::from_compressed(640, 640, rle["counts"].as_str().unwrap()).unwrap();
    assert_eq!(decoded.area(), 160 * 120);
    assert_eq!(dets[0]["area"].as_u64(), Some(160 * 120));
    let drawn = image::open(&ann).unwrap().to_rgb8();
    assert_eq!(drawn.dimensions(), (640, 640));
    // Inside parcel A's mask the picture is tinted; far from everything it is not.
    assert_ne!(drawn.get_pixel(200, 240).0, [0, 0, 0]);
    assert_eq!(drawn.get_pixel(600, 620).0, [0, 0, 0]);
}

#[test]
fn pose_prints_coco_keypoints_with_visibility() {
    let img = tmp("black_pose.png");
    png(&img, 640, 640, 0);
    let model = models("tiny_yolo_pose.onnx");
    let (ok, out, err) = perception(&[
        "pose",
        "--model",
        model.to_str().unwrap(),
        img.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let dets = out[0]["detections"].as_array().unwrap();
    assert_eq!(dets.len(), 1);
    let kps = dets[0]["keypoints"].as_array().unwrap();
    assert_eq!(kps.len(), 17);
    assert_eq!(kps[0]["name"], "nose");
    assert_eq!(
        (kps[0]["x"].as_f64(), kps[0]["y"].as_f64()),
        (Some(320.0), Some(170.0))
    );
    assert!((kps[3]["visibility"].as_f64().unwrap() - 0.3).abs() < 1e-6);
}

#[test]
fn action_scores_a_clip_of_frames() {
    let frames: Vec<PathBuf> = (0..8)
        .map(|i| {
            let p = tmp(&format!("frame{i}.png"));
            png(&p, 320, 240, 0);
            p
        })
        .collect();
    let model = models("tiny_slowonly.onnx");
    let mut args = vec!["action", "--model", model.to_str().unwrap()];
    args.extend(frames.iter().map(|p| p.to_str().unwrap()));
    let (ok, out, err) = perception(&args);
    assert!(ok, "{err}");
    // Black frames normalise to -mean/std per channel; the tiny model's
    // logit c is 4.5 x that + (0, 0.25, -0.25).
    let bias = [0.0f32, 0.25, -0.25];
    let logits: Vec<f32> = (0..3)
        .map(|c| 4.5 * (-MEAN_RGB[c] / STD_RGB[c]) + bias[c])
        .collect();
    let max = logits.iter().copied().fold(f32::MIN, f32::max);
    let sum: f32 = logits.iter().map(|l| (l - max).exp()).sum();
    let v = &out[0];
    assert_eq!(v["frames"].as_u64(), Some(8));
    for (c, name) in ["lifting", "carrying", "repositioning"].iter().enumerate() {
        let want = (logits[c] - max).exp() / sum;
        let got = v["scores"][name].as_f64().unwrap() as f32;
        assert!((got - want).abs() < 1e-5, "{name}: {got} vs {want}");
    }
    assert_eq!(
        v["frame_indices"],
        serde_json::json!([[0, 4, 0, 4, 0, 4, 0, 4]])
    );
}

#[test]
fn bad_input_is_an_error_that_names_it() {
    let model = models("tiny_yolo_pose.onnx");
    let img = tmp("black_bad.png");
    png(&img, 64, 64, 0);
    let (ok, _, err) = perception(&[
        "segment",
        "--model",
        model.to_str().unwrap(),
        img.to_str().unwrap(),
    ]);
    assert!(!ok);
    assert!(err.contains("pose model"), "{err}");
    let (ok, _, err) = perception(&[
        "segment",
        "--model",
        "/nonexistent.onnx",
        img.to_str().unwrap(),
    ]);
    assert!(!ok);
    assert!(err.contains("/nonexistent.onnx"), "{err}");
    let seg = models("tiny_yolo_seg.onnx");
    let (ok, _, err) = perception(&[
        "segment",
        "--model",
        seg.to_str().unwrap(),
        "/nonexistent.png",
    ]);
    assert!(!ok);
    assert!(err.contains("/nonexistent.png"), "{err}");
}

fn cache(rel: &str) -> String {
    let p = support::project_cache_dir().join(rel);
    assert!(
        p.is_file(),
        "{} is missing: run perception/reference/mediapipe/convert.sh",
        p.display()
    );
    p.to_str().unwrap().to_owned()
}

#[test]
fn pose_runs_mediapipe_pose_landmarks_on_a_photograph() {
    let ann = tmp("astronaut_pose.png");
    let (ok, out, err) = perception(&[
        "pose",
        "--model",
        &cache("models/pose_landmark_full.onnx"),
        "--annotate",
        ann.to_str().unwrap(),
        &cache("images/astronaut.png"),
    ]);
    assert!(ok, "{err}");
    let v = &out[0];
    assert_eq!(v["layout"], "mediapipe33");
    assert_eq!(v["present"], true);
    let kps = v["keypoints"].as_array().unwrap();
    assert_eq!(kps.len(), 33);
    let y = |name: &str| {
        kps.iter().find(|k| k["name"] == name).unwrap()["y"]
            .as_f64()
            .unwrap()
    };
    assert!(y("nose") < y("left_shoulder") && y("nose") < y("right_shoulder"));
    assert!(y("left_shoulder") < y("left_hip") && y("right_shoulder") < y("right_hip"));
    assert!(kps[0]["world_m"].as_array().unwrap().len() == 3);
    assert_eq!(
        image::open(&ann).unwrap().to_rgb8().dimensions(),
        (512, 512)
    );
}

#[test]
fn hands_finds_the_palm_then_21_landmarks() {
    let (ok, out, err) = perception(&[
        "hands",
        "--model",
        &cache("models/hand_landmark_full.onnx"),
        "--palm",
        &cache("models/palm_detection_full.onnx"),
        &cache("images/messi5.png"),
    ]);
    assert!(ok, "{err}");
    let hands = out[0]["hands"].as_array().unwrap();
    assert!(!hands.is_empty());
    let kps = hands[0]["keypoints"].as_array().unwrap();
    assert_eq!(kps.len(), 21);
    assert_eq!(kps[0]["name"], "wrist");
    // Messi's left hand, stretched out to the right of the picture.
    let (x, y) = (kps[0]["x"].as_f64().unwrap(), kps[0]["y"].as_f64().unwrap());
    assert!(
        (300.0..400.0).contains(&x) && (120.0..200.0).contains(&y),
        "{x} {y}"
    );
}
