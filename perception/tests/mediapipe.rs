//! MediaPipe pre- and post-processing without a model: the decoders on the
//! committed raw outputs of `reference/mediapipe/make_reference.py` (Python
//! onnxruntime on the converted models) against its decoded values, and the
//! ROI warp against its input-tensor statistics and SHA-256 on the real
//! photographs (those need `reference/mediapipe/convert.sh`'s cache).
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::indexing_slicing,
    clippy::print_stderr,
    missing_docs
)]

use std::path::{Path, PathBuf};

use hrc_perception::mediapipe::{
    Border, HandRawOutputs, Handedness, LetterboxPadding, PALM_NMS_IOU, PALM_NUM_ANCHORS,
    PALM_NUM_COORDS, PoseRawOutputs, RectTransform, Roi, TensorRoi, decode_hand,
    decode_palm_candidates, decode_pose, image_to_tensor, normalize_radians, palm_anchors,
    weighted_nms,
};
use hrc_perception::view::{ImageView, PixelFormat, load_rgb};
use hrc_perception::{Error, Layout};
use serde_json::Value;

mod support;

/// Everything decoded must equal the reference to this (the bound).
const TOL: f64 = 1e-4;
/// The bound on pixel coordinates: `f32` pixels are 6e-5 apart at 768 px, so
/// an ulp of the f32 arithmetic (numpy's `exp` vs libm's) is already 6e-5.
const PX_TOL: f64 = 1e-3;

fn data(name: &str) -> Value {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/mediapipe")
        .join(name);
    serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap()
}

const POSE_FILES: [&str; 4] = [
    "pose_astronaut.json",
    "pose_messi5.json",
    "pose_vtest_person_left.json",
    "pose_vtest_person_right.json",
];

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

fn floats(v: &Value) -> Vec<f32> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| num(x) as f32)
        .collect()
}

#[track_caller]
fn close(what: &str, got: f64, want: f64, tol: f64) {
    assert!(
        (got - want).abs() <= tol,
        "{what}: got {got}, reference {want} (|diff| {} > {tol})",
        (got - want).abs()
    );
}

fn roi(v: &Value) -> Roi {
    Roi {
        x_center: num(&v["x_center"]),
        y_center: num(&v["y_center"]),
        width: num(&v["width"]),
        height: num(&v["height"]),
        rotation_rad: num(&v["rotation"]),
    }
}

#[track_caller]
fn roi_close(what: &str, got: &Roi, want: &Value, tol: f64) {
    close(
        &format!("{what}.x_center"),
        got.x_center,
        num(&want["x_center"]),
        tol,
    );
    close(
        &format!("{what}.y_center"),
        got.y_center,
        num(&want["y_center"]),
        tol,
    );
    close(
        &format!("{what}.width"),
        got.width,
        num(&want["width"]),
        tol,
    );
    close(
        &format!("{what}.height"),
        got.height,
        num(&want["height"]),
        tol,
    );
    close(
        &format!("{what}.rotation"),
        got.rotation_rad,
        num(&want["rotation"]),
        tol,
    );
}

fn tensor_roi(stage: &Value) -> TensorRoi {
    TensorRoi {
        roi: roi(&stage["roi"]),
        padding: padding(&stage["preprocess"]),
    }
}

fn padding(preprocess: &Value) -> LetterboxPadding {
    let p: Vec<f64> = preprocess["letterbox_padding"]
        .as_array()
        .unwrap()
        .iter()
        .map(num)
        .collect();
    LetterboxPadding {
        left: p[0],
        top: p[1],
        right: p[2],
        bottom: p[3],
    }
}

fn image_size(doc: &Value, stage: &Value) -> (usize, usize) {
    let meta = match stage.get("image").and_then(Value::as_str) {
        Some(name) => doc["images"]
            .as_array()
            .unwrap()
            .iter()
            .find(|m| m["name"] == name)
            .unwrap(),
        None => &doc["image"],
    };
    (
        meta["width"].as_u64().unwrap() as usize,
        meta["height"].as_u64().unwrap() as usize,
    )
}

/// The heatmap `Identity_3` rebuilt from the committed windows (the only
/// cells the refinement reads); everything else a very low logit.
fn heatmap(stage: &Value) -> Vec<f32> {
    let (h, w, c) = (64, 64, 39);
    let mut hm = vec![-100f32; h * w * c];
    for win in stage["heatmap_windows"].as_array().unwrap() {
        let k = win["landmark"].as_u64().unwrap() as usize;
        if win["rows"].is_null() {
            continue;
        }
        let r = floats(&win["rows"]);
        let cols = floats(&win["cols"]);
        let logits = floats(&win["logits"]);
        let mut it = logits.iter();
        for rr in r[0] as usize..r[1] as usize {
            for cc in cols[0] as usize..cols[1] as usize {
                hm[(rr * w + cc) * c + k] = *it.next().unwrap();
            }
        }
        assert!(it.next().is_none());
    }
    hm
}

#[test]
fn pose_decoding_equals_reference() {
    let mut max_px = 0f64;
    for file in POSE_FILES {
        let doc = data(file);
        for stage in doc["stages"].as_array().unwrap() {
            let label = format!("{file} {}", stage["label"]);
            let (w, h) = image_size(&doc, stage);
            let raw_l = floats(&stage["raw_outputs"]["Identity"]);
            let raw_w = floats(&stage["raw_outputs"]["Identity_4"]);
            let hm = heatmap(stage);
            let raw = PoseRawOutputs {
                landmarks: &raw_l,
                score: floats(&stage["raw_outputs"]["Identity_1"])[0],
                heatmap: &hm,
                heatmap_hw: [64, 64],
                world: &raw_w,
            };
            let p = decode_pose(&raw, &tensor_roi(stage), w, h).unwrap();
            let d = &stage["decoded"];
            assert_eq!(p.score, num(&d["pose_score"]) as f32, "{label}");
            assert_eq!(p.is_present(), d["pose_present"].as_bool().unwrap());
            assert_eq!(p.landmarks.len(), 33);
            for (i, (l, r)) in p
                .landmarks
                .iter()
                .zip(d["landmarks"].as_array().unwrap())
                .enumerate()
            {
                let what = format!("{label} landmark {i} {}", r["name"]);
                close(&what, f64::from(l.x_norm), num(&r["x"]), TOL);
                close(&what, f64::from(l.y_norm), num(&r["y"]), TOL);
                close(&what, f64::from(l.z_norm), num(&r["z"]), TOL);
                close(&what, f64::from(l.x_px), num(&r["x_px"]), PX_TOL);
                close(&what, f64::from(l.y_px), num(&r["y_px"]), PX_TOL);
                close(&what, f64::from(l.visibility), num(&r["visibility"]), TOL);
                close(&what, f64::from(l.presence), num(&r["presence"]), TOL);
                max_px = max_px
                    .max((f64::from(l.x_px) - num(&r["x_px"])).abs())
                    .max((f64::from(l.y_px) - num(&r["y_px"])).abs());
            }
            for (l, r) in p
                .auxiliary
                .iter()
                .zip(d["auxiliary_landmarks"].as_array().unwrap())
            {
                close(&label, f64::from(l.x_norm), num(&r["x"]), TOL);
                close(&label, f64::from(l.y_norm), num(&r["y"]), TOL);
                close(&label, f64::from(l.z_norm), num(&r["z"]), TOL);
            }
            for (wl, r) in p
                .world_m
                .iter()
                .zip(d["world_landmarks"].as_array().unwrap())
            {
                close(&label, f64::from(wl[0]), num(&r["x"]), TOL);
                close(&label, f64::from(wl[1]), num(&r["y"]), TOL);
                close(&label, f64::from(wl[2]), num(&r["z"]), TOL);
            }
            for (info, r) in p
                .refinement
                .iter()
                .zip(d["heatmap_refine"].as_array().unwrap())
            {
                assert_eq!(info.col, r["col"].as_i64().unwrap(), "{label}");
                assert_eq!(info.row, r["row"].as_i64().unwrap(), "{label}");
                assert_eq!(info.refined, r["refined"].as_bool().unwrap(), "{label}");
                match (info.max_confidence, r.get("max_conf")) {
                    (Some(m), Some(v)) => close(&label, f64::from(m), num(v), TOL),
                    (None, None) => {}
                    other => panic!("{label}: max confidence {other:?}"),
                }
            }
            // 1e-6: the auxiliary landmarks are f32 (an ulp of exp in the heatmap
            // refinement moves them by 3e-8).
            roi_close(
                &format!("{label} next_roi"),
                &p.next_roi,
                &d["next_roi"],
                1e-6,
            );
        }
    }
    eprintln!("pose decoding: max |pixel diff| {max_px:.3e}");
}

#[test]
fn tracking_chain_uses_the_decoded_next_roi() {
    // Every second stage of the reference ran on the first one's next ROI.
    for file in POSE_FILES {
        let doc = data(file);
        let s = doc["stages"].as_array().unwrap();
        assert_eq!(s[0]["decoded"]["next_roi"], s[1]["roi"], "{file}");
    }
}

#[test]
fn hand_decoding_equals_reference() {
    let doc = data("hand_messi5.json");
    let (w, h) = image_size(&doc, &Value::Null);
    let stages = doc["stages"].as_array().unwrap();
    assert!(!stages.is_empty());
    for stage in stages {
        let label = stage["label"].to_string();
        let ro = &stage["raw_outputs"];
        let (lm, world) = (floats(&ro["Identity"]), floats(&ro["Identity_3"]));
        let raw = HandRawOutputs {
            landmarks: &lm,
            presence: floats(&ro["Identity_1"])[0],
            left_probability: floats(&ro["Identity_2"])[0],
            world: &world,
        };
        let hand = decode_hand(&raw, &tensor_roi(stage), w, h).unwrap();
        let d = &stage["decoded"];
        assert_eq!(hand.presence, num(&d["presence"]) as f32, "{label}");
        assert_eq!(hand.is_present(), d["present"].as_bool().unwrap());
        let want = match d["handedness"]["label"].as_str().unwrap() {
            "Left" => Handedness::Left,
            _ => Handedness::Right,
        };
        assert_eq!(hand.handedness, want);
        close(
            &label,
            f64::from(hand.left_probability),
            num(&d["handedness"]["Left"]),
            1e-7,
        );
        for (l, r) in hand
            .landmarks
            .iter()
            .zip(d["landmarks"].as_array().unwrap())
        {
            let what = format!("{label} {}", r["name"]);
            close(&what, f64::from(l.x_norm), num(&r["x"]), TOL);
            close(&what, f64::from(l.y_norm), num(&r["y"]), TOL);
            close(&what, f64::from(l.z_norm), num(&r["z"]), TOL);
            close(&what, f64::from(l.x_px), num(&r["x_px"]), PX_TOL);
            close(&what, f64::from(l.y_px), num(&r["y_px"]), PX_TOL);
        }
        for (wl, r) in hand
            .world_m
            .iter()
            .zip(d["world_landmarks"].as_array().unwrap())
        {
            close(&label, f64::from(wl[0]), num(&r["x"]), TOL);
            close(&label, f64::from(wl[1]), num(&r["y"]), TOL);
            close(&label, f64::from(wl[2]), num(&r["z"]), TOL);
        }
        roi_close(
            &format!("{label} next_roi"),
            &hand.next_roi,
            &d["next_roi"],
            1e-12,
        );
    }
}

#[test]
fn palm_decoding_equals_reference() {
    let doc = data("hand_messi5.json");
    let (w, h) = image_size(&doc, &Value::Null);
    let palm = &doc["palm_detection"];
    let anchors = palm_anchors();
    let a = &palm["anchors"];
    assert_eq!(anchors.len(), a["count"].as_u64().unwrap() as usize);
    assert_eq!(anchors.len(), PALM_NUM_ANCHORS);
    for (got, want) in [
        (anchors[0], &a["first"][0]),
        (anchors[1], &a["first"][1]),
        (anchors[2], &a["first"][2]),
        (anchors[1151], &a["index_1151"]),
        (anchors[1152], &a["index_1152"]),
        (anchors[2015], &a["last"]),
    ] {
        assert_eq!(got.to_vec(), floats(want));
    }
    let sum: f64 = anchors.iter().flatten().map(|v| f64::from(*v)).sum();
    close("anchor sum", sum, num(&a["sum"]), 1e-6);

    // The committed rows of every candidate above the threshold; every other
    // anchor scores sigmoid(-100).
    let mut boxes = vec![0f32; PALM_NUM_ANCHORS * PALM_NUM_COORDS];
    let mut scores = vec![-100f32; PALM_NUM_ANCHORS];
    for row in palm["raw_candidate_rows"].as_array().unwrap() {
        let i = row["index"].as_u64().unwrap() as usize;
        scores[i] = num(&row["score_logit"]) as f32;
        boxes[i * PALM_NUM_COORDS..(i + 1) * PALM_NUM_COORDS].copy_from_slice(&floats(&row["box"]));
        assert_eq!(anchors[i].to_vec(), floats(&row["anchor"]));
    }
    let cands = decode_palm_candidates(&boxes, &scores, &anchors).unwrap();
    let want = palm["candidates_tensor_coords"].as_array().unwrap();
    assert_eq!(cands.len(), want.len());
    for (c, r) in cands.iter().zip(want) {
        assert_eq!(c.index, r["index"].as_u64().unwrap() as usize);
        close("score", f64::from(c.score), num(&r["score"]), 1e-6);
        close("xmin", f64::from(c.x_min), num(&r["xmin"]), 1e-7);
        close("ymin", f64::from(c.y_min), num(&r["ymin"]), 1e-7);
        close("w", f64::from(c.width), num(&r["w"]), 1e-7);
        close("h", f64::from(c.height), num(&r["h"]), 1e-7);
        for (k, rk) in c.keypoints.iter().zip(r["keypoints"].as_array().unwrap()) {
            close("kp x", f64::from(k[0]), num(&rk[0]), 1e-7);
            close("kp y", f64::from(k[1]), num(&rk[1]), 1e-7);
        }
    }
    let nms = weighted_nms(&cands, PALM_NMS_IOU);
    let want_nms = palm["after_weighted_nms_tensor_coords"].as_array().unwrap();
    let want_img = palm["detections_image_coords"].as_array().unwrap();
    assert_eq!(nms.len(), want_nms.len());
    let pad = padding(&palm["preprocess"]);
    for (i, ((d, r), ri)) in nms.iter().zip(want_nms).zip(want_img).enumerate() {
        let merged: Vec<usize> = r["merged"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_u64().unwrap() as usize)
            .collect();
        assert_eq!(d.merged, merged);
        for (dd, rr) in [(d.clone(), r), (d.remove_letterbox(&pad), ri)] {
            close("score", f64::from(dd.score), num(&rr["score"]), 1e-6);
            close("xmin", dd.x_min, num(&rr["xmin"]), 1e-7);
            close("ymin", dd.y_min, num(&rr["ymin"]), 1e-7);
            close("w", dd.width, num(&rr["w"]), 1e-7);
            close("h", dd.height, num(&rr["h"]), 1e-7);
            for (k, rk) in dd.keypoints.iter().zip(rr["keypoints"].as_array().unwrap()) {
                close("kp x", k[0], num(&rk[0]), 1e-7);
                close("kp y", k[1], num(&rk[1]), 1e-7);
            }
        }
        // The hand stage of this palm ran on its hand ROI.
        let hand_roi = d.remove_letterbox(&pad).hand_roi(w, h).unwrap();
        let stage = doc["stages"]
            .as_array()
            .unwrap()
            .iter()
            .find(|s| s["label"] == format!("palm{i}_roi_from_palm_detection"))
            .unwrap();
        roi_close("hand roi from palm", &hand_roi, &stage["roi"], 1e-12);
    }
}

// ------------------------------------------------------------ preprocessing

/// SHA-256 (FIPS 180-4), to compare the tensor bytes with the reference's
/// `sha256_f32le` without a dependency.
fn sha256(msg: &[u8]) -> String {
    const K: [u32; 64] = [
        0x428a2f98, 0x71374491, 0xb5c0fbcf, 0xe9b5dba5, 0x3956c25b, 0x59f111f1, 0x923f82a4,
        0xab1c5ed5, 0xd807aa98, 0x12835b01, 0x243185be, 0x550c7dc3, 0x72be5d74, 0x80deb1fe,
        0x9bdc06a7, 0xc19bf174, 0xe49b69c1, 0xefbe4786, 0x0fc19dc6, 0x240ca1cc, 0x2de92c6f,
        0x4a7484aa, 0x5cb0a9dc, 0x76f988da, 0x983e5152, 0xa831c66d, 0xb00327c8, 0xbf597fc7,
        0xc6e00bf3, 0xd5a79147, 0x06ca6351, 0x14292967, 0x27b70a85, 0x2e1b2138, 0x4d2c6dfc,
        0x53380d13, 0x650a7354, 0x766a0abb, 0x81c2c92e, 0x92722c85, 0xa2bfe8a1, 0xa81a664b,
        0xc24b8b70, 0xc76c51a3, 0xd192e819, 0xd6990624, 0xf40e3585, 0x106aa070, 0x19a4c116,
        0x1e376c08, 0x2748774c, 0x34b0bcb5, 0x391c0cb3, 0x4ed8aa4a, 0x5b9cca4f, 0x682e6ff3,
        0x748f82ee, 0x78a5636f, 0x84c87814, 0x8cc70208, 0x90befffa, 0xa4506ceb, 0xbef9a3f7,
        0xc67178f2,
    ];
    let mut h: [u32; 8] = [
        0x6a09e667, 0xbb67ae85, 0x3c6ef372, 0xa54ff53a, 0x510e527f, 0x9b05688c, 0x1f83d9ab,
        0x5be0cd19,
    ];
    let mut m = msg.to_vec();
    m.push(0x80);
    while m.len() % 64 != 56 {
        m.push(0);
    }
    m.extend_from_slice(&((msg.len() as u64) * 8).to_be_bytes());
    for block in m.chunks_exact(64) {
        let mut w = [0u32; 64];
        for (i, c) in block.chunks_exact(4).enumerate() {
            w[i] = u32::from_be_bytes([c[0], c[1], c[2], c[3]]);
        }
        for i in 16..64 {
            let s0 = w[i - 15].rotate_right(7) ^ w[i - 15].rotate_right(18) ^ (w[i - 15] >> 3);
            let s1 = w[i - 2].rotate_right(17) ^ w[i - 2].rotate_right(19) ^ (w[i - 2] >> 10);
            w[i] = w[i - 16]
                .wrapping_add(s0)
                .wrapping_add(w[i - 7])
                .wrapping_add(s1);
        }
        let mut v = h;
        for i in 0..64 {
            let s1 = v[4].rotate_right(6) ^ v[4].rotate_right(11) ^ v[4].rotate_right(25);
            let ch = (v[4] & v[5]) ^ (!v[4] & v[6]);
            let t1 = v[7]
                .wrapping_add(s1)
                .wrapping_add(ch)
                .wrapping_add(K[i])
                .wrapping_add(w[i]);
            let s0 = v[0].rotate_right(2) ^ v[0].rotate_right(13) ^ v[0].rotate_right(22);
            let maj = (v[0] & v[1]) ^ (v[0] & v[2]) ^ (v[1] & v[2]);
            let t2 = s0.wrapping_add(maj);
            v = [
                t1.wrapping_add(t2),
                v[0],
                v[1],
                v[2],
                v[3].wrapping_add(t1),
                v[4],
                v[5],
                v[6],
            ];
        }
        for (a, b) in h.iter_mut().zip(v) {
            *a = a.wrapping_add(b);
        }
    }
    h.iter().map(|x| format!("{x:08x}")).collect()
}

#[test]
fn sha256_is_sha256() {
    assert_eq!(
        sha256(b"abc"),
        "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
    );
    assert_eq!(
        sha256(&[b'a'; 1000]),
        "41edece42d63e8d9bf515a9ba6932e1c20cbc9f5a5d134645adb5db1b9737ea3"
    );
}

fn cache_image(name: &str) -> image::RgbImage {
    let p: PathBuf = support::project_cache_dir()
        .join("images")
        .join(format!("{name}.png"));
    assert!(
        p.is_file(),
        "missing {}: run perception/reference/mediapipe/convert.sh first (it converts the \
         MediaPipe models and writes the test photographs into the cache; set \
         HRC_PERCEPTION_CACHE to use another cache)",
        p.display()
    );
    load_rgb(&p).unwrap()
}

/// Checks one committed `input_stats` against our tensor: bit for bit.
fn check_tensor(
    label: &str,
    img: &image::RgbImage,
    roi: &Roi,
    size: usize,
    border: Border,
    stats: &Value,
) {
    let view = ImageView::from_rgb_image(img).unwrap();
    let mut t = vec![0f32; size * size * 3];
    image_to_tensor(&view, roi, size, size, border, &mut t).unwrap();
    let bytes: Vec<u8> = t.iter().flat_map(|v| v.to_le_bytes()).collect();
    for s in stats["samples"].as_array().unwrap() {
        let i = s[0].as_u64().unwrap() as usize;
        assert_eq!(t[i], num(&s[1]) as f32, "{label}: tensor value {i}");
    }
    let argmax = t
        .iter()
        .enumerate()
        .fold(0, |b, (i, v)| if *v > t[b] { i } else { b });
    let argmin = t
        .iter()
        .enumerate()
        .fold(0, |b, (i, v)| if *v < t[b] { i } else { b });
    assert_eq!(argmax as u64, stats["argmax"].as_u64().unwrap(), "{label}");
    assert_eq!(argmin as u64, stats["argmin"].as_u64().unwrap(), "{label}");
    let sum: f64 = t.iter().map(|v| f64::from(*v)).sum();
    let sum_sq: f64 = t.iter().map(|v| f64::from(*v) * f64::from(*v)).sum();
    close(
        label,
        sum,
        num(&stats["sum"]),
        1e-6 * num(&stats["sum"]).abs(),
    );
    close(
        label,
        sum_sq,
        num(&stats["sum_sq"]),
        1e-6 * num(&stats["sum_sq"]).abs(),
    );
    assert_eq!(
        sha256(&bytes),
        stats["sha256_f32le"].as_str().unwrap(),
        "{label}: the tensor is not bit-identical to mp_reference's"
    );
}

fn check_image_hash(img: &image::RgbImage, meta: &Value) {
    assert_eq!(
        sha256(img.as_raw()),
        meta["rgb_sha256"].as_str().unwrap(),
        "{}: the cached image's pixels differ from the reference's",
        meta["name"]
    );
}

#[test]
fn roi_warp_is_bit_identical_to_reference() {
    for file in POSE_FILES {
        let doc = data(file);
        for stage in doc["stages"].as_array().unwrap() {
            let (name, meta) = match stage.get("image").and_then(Value::as_str) {
                Some(n) => (
                    n.to_owned(),
                    doc["images"]
                        .as_array()
                        .unwrap()
                        .iter()
                        .find(|m| m["name"] == n)
                        .unwrap()
                        .clone(),
                ),
                None => (
                    doc["image"]["name"].as_str().unwrap().to_owned(),
                    doc["image"].clone(),
                ),
            };
            let img = cache_image(&name);
            check_image_hash(&img, &meta);
            assert_eq!(stage["preprocess"]["border"], "replicate");
            check_tensor(
                &format!("{file} {}", stage["label"]),
                &img,
                &roi(&stage["roi"]),
                256,
                Border::Replicate,
                &stage["input_stats"],
            );
        }
    }
    let doc = data("hand_messi5.json");
    let img = cache_image("messi5");
    check_image_hash(&img, &doc["image"]);
    let palm = &doc["palm_detection"];
    assert_eq!(palm["preprocess"]["border"], "zero");
    check_tensor(
        "palm",
        &img,
        &Roi::FULL_FRAME,
        192,
        Border::Zero,
        &palm["input_stats"],
    );
    for stage in doc["stages"].as_array().unwrap() {
        check_tensor(
            &stage["label"].to_string(),
            &img,
            &roi(&stage["roi"]),
            224,
            Border::Replicate,
            &stage["input_stats"],
        );
    }
}

// ------------------------------------------------------------ synthetic

fn pattern(w: usize, h: usize) -> Vec<u8> {
    (0..w * h * 3)
        .map(|i| ((i * 37 + i / 7) % 256) as u8)
        .collect()
}

#[test]
fn warp_of_a_constant_image_is_constant() {
    let img = vec![51u8; 40 * 30 * 3];
    let view = ImageView::rgb(&img, 40, 30).unwrap();
    let roi = Roi {
        x_center: 0.3,
        y_center: 0.8,
        width: 1.7,
        height: 0.4,
        rotation_rad: 0.7,
    };
    let mut t = vec![0f32; 16 * 16 * 3];
    image_to_tensor(&view, &roi, 16, 16, Border::Replicate, &mut t).unwrap();
    assert!(t.iter().all(|v| (*v - 0.2).abs() < 1e-7), "{t:?}");
    // Zero border: the part outside the image darkens, nothing brightens.
    image_to_tensor(&view, &roi, 16, 16, Border::Zero, &mut t).unwrap();
    assert!(t.iter().all(|v| *v <= 0.2 + 1e-7));
    assert!(t.contains(&0.0));
}

#[test]
fn bgr_and_rgb_give_the_same_tensor() {
    let (w, h) = (33, 21);
    let rgb = pattern(w, h);
    let bgr: Vec<u8> = rgb.chunks(3).flat_map(|p| [p[2], p[1], p[0]]).collect();
    // BGR with a padded stride.
    let stride = w * 3 + 5;
    let mut padded = vec![0u8; stride * h];
    for y in 0..h {
        padded[y * stride..y * stride + w * 3].copy_from_slice(&bgr[y * w * 3..(y + 1) * w * 3]);
    }
    let a = ImageView::rgb(&rgb, w, h).unwrap();
    let b = ImageView::new(&padded, w, h, stride, PixelFormat::Bgr8).unwrap();
    let roi = Roi {
        x_center: 0.45,
        y_center: 0.55,
        width: 0.8,
        height: 0.9,
        rotation_rad: -0.4,
    };
    let (mut ta, mut tb) = (vec![0f32; 24 * 24 * 3], vec![0f32; 24 * 24 * 3]);
    let pa = image_to_tensor(&a, &roi, 24, 24, Border::Zero, &mut ta).unwrap();
    let pb = image_to_tensor(&b, &roi, 24, 24, Border::Zero, &mut tb).unwrap();
    assert_eq!(ta, tb);
    assert_eq!(pa, pb);
}

#[test]
fn full_frame_warp_samples_pixel_indices_and_letterboxes() {
    // A 4 x 2 image into a 4 x 4 tensor: the ROI grows to 4 x 4 pixels, tensor
    // row i reads image row i - 1 (replicated above and below), column j
    // reads column j exactly (u = j / 4 - 0.5 maps to x = j).
    let (w, h) = (4, 2);
    let img: Vec<u8> = (0..w * h).flat_map(|i| [i as u8 * 10, 0, 255]).collect();
    let view = ImageView::rgb(&img, w, h).unwrap();
    let mut t = vec![0f32; 4 * 4 * 3];
    let pad = image_to_tensor(&view, &Roi::FULL_FRAME, 4, 4, Border::Replicate, &mut t).unwrap();
    assert_eq!(
        pad,
        LetterboxPadding {
            left: 0.0,
            top: 0.25,
            right: 0.0,
            bottom: 0.25
        }
    );
    for i in 0..4 {
        for j in 0..4 {
            let src_row = (i as i64 - 1).clamp(0, 1) as usize;
            let want = (src_row * w + j) as f32 * 10.0 / 255.0;
            assert!((t[(i * 4 + j) * 3] - want).abs() < 1e-6, "({i}, {j})");
            assert!((t[(i * 4 + j) * 3 + 2] - 1.0).abs() < 1e-7);
        }
    }
    image_to_tensor(&view, &Roi::FULL_FRAME, 4, 4, Border::Zero, &mut t).unwrap();
    assert!(
        t[..12].iter().all(|v| *v == 0.0),
        "row 0 is outside the image"
    );
}

#[test]
fn bad_inputs_are_errors() {
    let img = pattern(8, 8);
    let view = ImageView::rgb(&img, 8, 8).unwrap();
    let mut t = vec![0f32; 10];
    assert!(matches!(
        image_to_tensor(&view, &Roi::FULL_FRAME, 4, 4, Border::Zero, &mut t),
        Err(Error::Buffer { .. })
    ));
    let mut t = vec![0f32; 48];
    let flat = Roi {
        height: 0.0,
        ..Roi::FULL_FRAME
    };
    assert!(image_to_tensor(&view, &flat, 4, 4, Border::Zero, &mut t).is_err());
    let nan = Roi {
        x_center: f64::NAN,
        ..Roi::FULL_FRAME
    };
    assert!(image_to_tensor(&view, &nan, 4, 4, Border::Zero, &mut t).is_err());
    assert!(Roi::from_person_box_px([10.0, 10.0, 5.0, 20.0], 64, 64).is_err());
    assert!(Roi::from_center_size_px([1.0, 1.0], [0.0, 3.0], 0.0, 64, 64).is_err());
    let raw = PoseRawOutputs {
        landmarks: &[0.0; 10],
        score: 1.0,
        heatmap: &[],
        heatmap_hw: [64, 64],
        world: &[0.0; 117],
    };
    let tr = TensorRoi {
        roi: Roi::FULL_FRAME,
        padding: LetterboxPadding::default(),
    };
    assert!(matches!(
        decode_pose(&raw, &tr, 64, 64),
        Err(Error::Output { .. })
    ));
    assert!(decode_palm_candidates(&[0.0; 18], &[0.0; 2], &palm_anchors()).is_err());
}

#[test]
fn roi_constructors_and_transforms() {
    let r = Roi::from_person_box_px([100.0, 50.0, 140.0, 250.0], 640, 480).unwrap();
    close("cx", r.x_center * 640.0, 120.0, 1e-9);
    close("cy", r.y_center * 480.0, 150.0, 1e-9);
    close("w", r.width * 640.0, 250.0, 1e-9);
    close("h", r.height * 480.0, 250.0, 1e-9);
    // Alignment points straight up: no rotation; to the right: -90 degrees.
    let up = Roi::from_alignment_points(
        [0.5, 0.5],
        [0.5, 0.25],
        std::f64::consts::FRAC_PI_2,
        100,
        100,
    )
    .unwrap();
    close("up", up.rotation_rad, 0.0, 1e-12);
    close("side", up.width, 0.5, 1e-12);
    let right = Roi::from_alignment_points(
        [0.5, 0.5],
        [0.75, 0.5],
        std::f64::consts::FRAC_PI_2,
        100,
        100,
    )
    .unwrap();
    close(
        "right",
        right.rotation_rad,
        std::f64::consts::FRAC_PI_2,
        1e-12,
    );
    // A shift of -0.5 along y for a rotated ROI moves it against its own y axis.
    let t = RectTransform {
        scale_x: 1.0,
        scale_y: 1.0,
        shift_x: 0.0,
        shift_y: -0.5,
        square_long: false,
    };
    let moved = right.transform(&t, 100, 100).unwrap();
    close("shifted x", moved.x_center, 0.5 + 0.25, 1e-12);
    close("shifted y", moved.y_center, 0.5, 1e-12);
    for a in [-10.0, -3.2, -1.0, 0.0, 3.1, 3.2, 7.0, 100.0] {
        let n = normalize_radians(a);
        assert!(
            (-std::f64::consts::PI..std::f64::consts::PI).contains(&n),
            "{a} -> {n}"
        );
        close("same angle", n.sin(), f64::sin(a), 1e-9);
        close("same angle", n.cos(), f64::cos(a), 1e-9);
    }
}

#[test]
fn pose_converts_to_other_layouts() {
    let doc = data("pose_messi5.json");
    let stage = &doc["stages"][0];
    let raw_l = floats(&stage["raw_outputs"]["Identity"]);
    let raw_w = floats(&stage["raw_outputs"]["Identity_4"]);
    let hm = heatmap(stage);
    let raw = PoseRawOutputs {
        landmarks: &raw_l,
        score: 1.0,
        heatmap: &hm,
        heatmap_hw: [64, 64],
        world: &raw_w,
    };
    let p = decode_pose(&raw, &tensor_roi(stage), 548, 342).unwrap();
    let coco = p.keypoints(Layout::Coco17, 0.0).unwrap();
    assert_eq!(coco.len(), 17);
    assert_eq!(coco[0].unwrap(), p.landmarks[0].keypoint());
    assert_eq!(coco[5].unwrap(), p.landmarks[11].keypoint());
    let body = p.keypoints(Layout::Body25, 0.0).unwrap();
    let neck = body[1].unwrap();
    close(
        "neck",
        f64::from(neck.x),
        f64::from((p.landmarks[11].x_px + p.landmarks[12].x_px) / 2.0),
        1e-4,
    );
    // Nothing is visible with a threshold above 1.
    assert!(
        p.keypoints(Layout::Coco17, 1.5)
            .unwrap()
            .iter()
            .all(Option::is_none)
    );
    let world = p.world_joints(Layout::MediaPipe33, 0.0).unwrap();
    assert_eq!(world[23].unwrap(), p.world_m[23]);
}
