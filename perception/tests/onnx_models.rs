//! The whole path through ONNX Runtime on the tiny committed models
//! (`reference/tiny_models/make_models.py`): raw outputs equal Python
//! onnxruntime 1.32.0's, and post-processing finds the planted detections.
#![cfg(feature = "onnx")]
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::indexing_slicing,
    clippy::print_stderr
)]

use std::path::{Path, PathBuf};

use hrc_perception::mask::{Protos, process_mask};
use hrc_perception::onnx::{Model, ModelOptions};
use hrc_perception::yolo::{NmsConfig, RawOutput, non_max_suppression};
use serde_json::Value;

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/models")
        .join(name)
}

fn sidecar(name: &str) -> Value {
    serde_json::from_str(&std::fs::read_to_string(data(name)).unwrap()).unwrap()
}

/// The input a case describes: each image filled with `fill`, then the `set` pixels.
fn images(case: &Value, c: usize, h: usize, w: usize) -> Vec<f32> {
    let imgs = case["images"].as_array().unwrap();
    let mut out = Vec::with_capacity(imgs.len() * c * h * w);
    for img in imgs {
        let fill = img["fill"].as_f64().unwrap() as f32;
        let start = out.len();
        out.resize(start + c * h * w, fill);
        for s in img
            .get("set")
            .and_then(Value::as_array)
            .into_iter()
            .flatten()
        {
            let s = s.as_array().unwrap();
            let (ch, y, x) = (
                s[0].as_u64().unwrap() as usize,
                s[1].as_u64().unwrap() as usize,
                s[2].as_u64().unwrap() as usize,
            );
            out[start + (ch * h + y) * w + x] = s[3].as_f64().unwrap() as f32;
        }
    }
    out
}

fn check_sparse(out: &hrc_perception::onnx::Output, expected: &Value, n_img: usize) {
    let shape: Vec<usize> = expected["shape"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap() as usize)
        .collect();
    assert_eq!(out.shape, shape, "{}", out.name);
    let (ch, anchors) = (shape[1], shape[2]);
    let background = expected["background"].as_f64().unwrap() as f32;
    for i in 0..n_img {
        let cols = expected["columns_per_image"][i].as_object().unwrap();
        let img = &out.data[i * ch * anchors..(i + 1) * ch * anchors];
        for a in 0..anchors {
            for c in 0..ch {
                let want = cols
                    .get(&a.to_string())
                    .map_or(background, |col| col[c].as_f64().unwrap() as f32);
                assert_eq!(
                    img[c * anchors + a].to_bits(),
                    want.to_bits(),
                    "{} image {i} anchor {a} channel {c}",
                    out.name
                );
            }
        }
    }
}

#[test]
fn yolo_models_match_onnxruntime_and_decode_to_the_planted_detections() {
    for (model, nc) in [("tiny_yolo_det", 2usize), ("tiny_yolo_seg", 2)] {
        let m = Model::load(data(&format!("{model}.onnx")), &ModelOptions::default()).unwrap();
        assert_eq!(m.metadata("names"), Some("{0: 'parcel', 1: 'hand'}"));
        let side = sidecar(&format!("{model}.json"));
        for case in side["cases"].as_array().unwrap() {
            let n = case["images"].as_array().unwrap().len();
            let input = images(case, 3, 640, 640);
            let outs = m.run(&[("images", &[n, 3, 640, 640], &input)]).unwrap();
            let out0 = outs.iter().find(|o| o.name == "output0").unwrap();
            check_sparse(out0, &case["outputs"]["output0"], n);
            let (ch, anchors) = (out0.shape[1], out0.shape[2]);
            for i in 0..n {
                let raw = RawOutput::new(
                    &out0.data[i * ch * anchors..(i + 1) * ch * anchors],
                    ch,
                    anchors,
                )
                .unwrap();
                let got = non_max_suppression(&raw, nc, &NmsConfig::default()).unwrap();
                let want = case["expected_detections_per_image"][i].as_array().unwrap();
                let got_ids: Vec<(usize, usize)> =
                    got.iter().map(|d| (d.anchor, d.class)).collect();
                let want_ids: Vec<(usize, usize)> = want
                    .iter()
                    .map(|d| {
                        (
                            d["anchor"].as_u64().unwrap() as usize,
                            d["class"].as_u64().unwrap() as usize,
                        )
                    })
                    .collect();
                if model == "tiny_yolo_seg" {
                    // Seg keeps only detections whose mask is not empty; compare after masks below.
                    assert!(
                        want_ids.iter().all(|w| got_ids.contains(w)),
                        "{model} {}: {got_ids:?} vs {want_ids:?}",
                        case["name"]
                    );
                } else {
                    assert_eq!(got_ids, want_ids, "{model} {}", case["name"]);
                }
                for d in &got {
                    if let Some(w) = want
                        .iter()
                        .find(|w| w["anchor"].as_u64().unwrap() as usize == d.anchor)
                    {
                        assert_eq!(
                            d.score.to_bits(),
                            (w["score"].as_f64().unwrap() as f32).to_bits()
                        );
                        let xy: Vec<f32> = w["xyxy"]
                            .as_array()
                            .unwrap()
                            .iter()
                            .map(|v| v.as_f64().unwrap() as f32)
                            .collect();
                        assert_eq!(d.xyxy.to_vec(), xy);
                    }
                }
                if model == "tiny_yolo_seg" {
                    let out1 = outs.iter().find(|o| o.name == "output1").unwrap();
                    let plane = 32 * 160 * 160;
                    let protos = Protos {
                        data: &out1.data[i * plane..(i + 1) * plane],
                        channels: 32,
                        height: 160,
                        width: 160,
                    };
                    for w in want {
                        let d = got
                            .iter()
                            .find(|d| d.anchor == w["anchor"].as_u64().unwrap() as usize)
                            .unwrap();
                        let coef: Vec<f32> =
                            (0..32).map(|k| raw.get(4 + nc + k, d.anchor)).collect();
                        let mask = process_mask(&protos, &coef, d.xyxy, 640, 640);
                        let area =
                            w["mask_area_px"]["crop_then_upsample"].as_u64().unwrap() as usize;
                        assert_eq!(mask.area(), area, "{} anchor {}", case["name"], d.anchor);
                        for p in w["mask_probe_inside"].as_array().unwrap() {
                            assert!(mask.get(
                                p[0].as_u64().unwrap() as usize,
                                p[1].as_u64().unwrap() as usize
                            ));
                        }
                        for p in w["mask_probe_outside"].as_array().unwrap() {
                            assert!(!mask.get(
                                p[0].as_u64().unwrap() as usize,
                                p[1].as_u64().unwrap() as usize
                            ));
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn a_missing_runtime_error_says_how_to_install_it() {
    let e = hrc_perception::Error::RuntimeNotFound { tried: "x".into() }.to_string();
    assert!(
        e.contains("pip install onnxruntime==1.32.0") && e.contains("ORT_DYLIB_PATH"),
        "{e}"
    );
}

#[test]
fn models_are_send_and_sync() {
    fn send_sync<T: Send + Sync>() {}
    send_sync::<hrc_perception::onnx::Model>();
    send_sync::<hrc_perception::models::Yolo>();
    send_sync::<hrc_perception::models::SlowOnly>();
    send_sync::<hrc_perception::mediapipe::PoseLandmarker>();
    send_sync::<hrc_perception::mediapipe::HandLandmarker>();
    send_sync::<hrc_perception::mediapipe::PalmDetector>();
    send_sync::<hrc_perception::Error>();
}
