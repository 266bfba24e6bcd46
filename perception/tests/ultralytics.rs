//! YOLO11 pre/post-processing against fixtures made with the real
//! ultralytics package (`reference/ultralytics/make_fixtures.py`; versions in
//! `tests/data/ultralytics/manifest.json`). Inputs are regenerated from the
//! formulas the fixtures document; outputs are compared bit for bit: letterbox
//! bytes, tensor bytes (as hashes), kept anchors, scores, boxes and keypoints
//! (`f32` bits), and masks (COCO RLE strings and hashes of the pixels).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

use std::path::PathBuf;

use hrc_perception::letterbox::{LetterboxGeometry, letterbox, letterbox_into_tensor};
use hrc_perception::mask::{
    Protos, native_upsample_factor, process_mask_native, process_mask_upsample, scale_mask,
    scale_masks_crop, upsample_bilinear,
};
use hrc_perception::yolo::{
    Detection, NmsConfig, PostprocessConfig, RawOutput, YoloTask, non_max_suppression, postprocess,
};
use hrc_perception::{Error, ImageView, Mask, PixelFormat};
use serde_json::Value;

const ANCHORS: usize = 8400;

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/ultralytics")
        .join(name)
}

fn json(name: &str) -> Value {
    serde_json::from_slice(&std::fs::read(data(name)).unwrap()).unwrap()
}

fn fnv(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("0x{h:016x}")
}

fn f32_bytes(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

fn lcg_bytes(seed: u64, n: usize) -> Vec<u8> {
    let mut s = seed;
    (0..n)
        .map(|_| {
            s = s
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (s >> 56) as u8
        })
        .collect()
}

/// The fixtures' pattern images (H x W x 3, channel index fastest).
fn pattern(w: usize, h: usize, kind: &str) -> Vec<u8> {
    let mut out = Vec::with_capacity(w * h * 3);
    for y in 0..h as u32 {
        for x in 0..w as u32 {
            for c in 0..3u32 {
                let v = match kind {
                    "ramp" => (7 * x + 13 * y + 29 * c) % 256,
                    "hash" => {
                        let mut h = x.wrapping_mul(73_856_093)
                            ^ y.wrapping_mul(19_349_663)
                            ^ c.wrapping_mul(83_492_791);
                        h ^= h >> 13;
                        h = h.wrapping_mul(0x5bd1_e995);
                        h ^= h >> 15;
                        h & 255
                    }
                    _ => panic!("{kind}"),
                };
                out.push(v as u8);
            }
        }
    }
    out
}

fn f(v: &Value) -> f32 {
    v.as_f64().unwrap() as f32
}

fn u(v: &Value) -> usize {
    v.as_u64().unwrap() as usize
}

fn fv(v: &Value) -> Vec<f32> {
    v.as_array().unwrap().iter().map(f).collect()
}

fn bits(v: &[f32]) -> Vec<u32> {
    v.iter().map(|x| x.to_bits()).collect()
}

// ---------------------------------------------------------------------------
// letterbox
// ---------------------------------------------------------------------------

fn check_geometry(case: &Value, g: &LetterboxGeometry) {
    let name = &case["name"];
    assert_eq!(
        g.resized.to_vec(),
        case["new_unpad_wh"]
            .as_array()
            .unwrap()
            .iter()
            .map(u)
            .collect::<Vec<_>>(),
        "{name}"
    );
    assert_eq!(
        g.pad,
        [
            u(&case["top"]),
            u(&case["bottom"]),
            u(&case["left"]),
            u(&case["right"])
        ],
        "{name}"
    );
    assert_eq!(g.scale, case["r"].as_f64().unwrap(), "{name}");
}

#[test]
fn letterbox_small_images_equal_ultralytics_byte_for_byte() {
    let fx = json("letterbox_small.json");
    let cases = fx["cases"].as_array().unwrap();
    assert!(cases.len() >= 15);
    for case in cases {
        let name = case["name"].as_str().unwrap();
        let (w, h) = (u(&case["src_w"]), u(&case["src_h"]));
        let new = u(&case["new_shape"][0]);
        let img = pattern(w, h, case["pattern"].as_str().unwrap());
        assert_eq!(fnv(&img), case["input_fnv1a64"], "{name}: the generator");
        // The resize works per channel: an RGB view of the fixture's BGR bytes
        // gives the fixture's bytes unchanged.
        let view = ImageView::rgb(&img, w, h).unwrap();
        let (out, g) = letterbox(&view, [new, new]).unwrap();
        check_geometry(case, &g);
        let want = std::fs::read(data(case["output"].as_str().unwrap())).unwrap();
        assert_eq!(out.len(), want.len(), "{name}");
        let bad: Vec<usize> = (0..out.len()).filter(|&i| out[i] != want[i]).collect();
        assert!(
            bad.is_empty(),
            "{name}: {} bytes differ, first at {:?}",
            bad.len(),
            bad.first()
        );
        assert_eq!(fnv(&out), case["output_fnv1a64"], "{name}");
        // The model input: the image is BGR (as cv2 reads it), the tensor RGB / 255.
        let bgr = ImageView::new(&img, w, h, 3 * w, PixelFormat::Bgr8).unwrap();
        let mut t = vec![0f32; 3 * new * new];
        letterbox_into_tensor(&bgr, [new, new], &mut t).unwrap();
        assert_eq!(fnv(&f32_bytes(&t)), case["tensor_fnv1a64"], "{name} tensor");
        // And a BGR view letterboxes to the RGB of the same pixels.
        let (rgb_out, _) = letterbox(&bgr, [new, new]).unwrap();
        for (a, b) in rgb_out.chunks_exact(3).zip(want.chunks_exact(3)) {
            assert_eq!([a[0], a[1], a[2]], [b[2], b[1], b[0]], "{name}");
        }
    }
}

#[test]
fn letterbox_camera_frames_equal_ultralytics() {
    let fx = json("letterbox_large.json");
    let cases = fx["cases"].as_array().unwrap();
    assert!(cases.len() >= 8);
    for case in cases {
        let name = case["name"].as_str().unwrap();
        let (w, h) = (u(&case["src_w"]), u(&case["src_h"]));
        let img = pattern(w, h, case["pattern"].as_str().unwrap());
        assert_eq!(fnv(&img), case["input_fnv1a64"], "{name}: the generator");
        let view = ImageView::rgb(&img, w, h).unwrap();
        let (out, g) = letterbox(&view, [640, 640]).unwrap();
        check_geometry(case, &g);
        if let Some(rows) = case["row_fnv1a64"].as_array() {
            for (y, want) in rows.iter().enumerate() {
                assert_eq!(
                    fnv(&out[y * 1920..(y + 1) * 1920]),
                    *want,
                    "{name}: row {y}"
                );
            }
        }
        for s in case["samples_y_x_c0_c1_c2"].as_array().unwrap() {
            let (y, x) = (u(&s[0]), u(&s[1]));
            let at = (y * 640 + x) * 3;
            assert_eq!(
                out[at..at + 3].to_vec(),
                vec![u(&s[2]) as u8, u(&s[3]) as u8, u(&s[4]) as u8],
                "{name}: pixel ({x}, {y})"
            );
        }
        assert_eq!(fnv(&out), case["output_fnv1a64"], "{name}");
        let bgr = ImageView::new(&img, w, h, 3 * w, PixelFormat::Bgr8).unwrap();
        let mut t = vec![0f32; 3 * 640 * 640];
        letterbox_into_tensor(&bgr, [640, 640], &mut t).unwrap();
        assert_eq!(fnv(&f32_bytes(&t)), case["tensor_fnv1a64"], "{name} tensor");
    }
}

#[test]
fn letterbox_rounding_matters() {
    // 64 x 45 -> 32 x 22.5: Python rounds half to even (22 rows), padding 5 / 5.
    let g = LetterboxGeometry::new([64, 45], [32, 32]).unwrap();
    assert_eq!(g.resized, [32, 22]);
    assert_eq!(g.pad, [5, 5, 0, 0]);
    // 64 x 47 -> 23.5 -> 24 rows.
    assert_eq!(
        LetterboxGeometry::new([64, 47], [32, 32]).unwrap().resized,
        [32, 24]
    );
    // A thin image keeps one row.
    assert_eq!(
        LetterboxGeometry::new([300, 2], [32, 32]).unwrap().resized,
        [32, 1]
    );
}

// ---------------------------------------------------------------------------
// torch's bilinear interpolation
// ---------------------------------------------------------------------------

#[test]
fn bilinear_upsampling_equals_torch_bit_for_bit() {
    let fx = json("bilinear.json");
    for case in fx["cases"].as_array().unwrap() {
        let name = case["name"].as_str().unwrap();
        let (n, h, w) = (u(&case["n"]), u(&case["h"]), u(&case["w"]));
        let (oh, ow) = (u(&case["out_h"]), u(&case["out_w"]));
        let b = lcg_bytes(case["seed"].as_u64().unwrap(), n * h * w);
        let v: Vec<f32> = match case["values"].as_str().unwrap() {
            "real" => b.iter().map(|&x| (f32::from(x) - 128.0) / 37.0).collect(),
            _ => b.iter().map(|&x| f32::from(x >> 7)).collect(),
        };
        assert_eq!(fnv(&f32_bytes(&v)), case["input_fnv1a64"], "{name}");
        let sf = case["scale_factor"].as_f64();
        let mut out = Vec::new();
        for plane in v.chunks_exact(h * w) {
            out.extend(upsample_bilinear(plane, w, h, ow, oh, sf).unwrap());
        }
        assert_eq!(
            bits(&out[..16]),
            bits(&fv(&case["output_first_16"])),
            "{name}"
        );
        assert_eq!(fnv(&f32_bytes(&out)), case["output_fnv1a64"], "{name}");
        // The case can tell: plain f32 arithmetic gets some values wrong.
        assert!(u(&case["values_differing_without_fma"]) > 0, "{name}");
    }
}

// ---------------------------------------------------------------------------
// raw outputs
// ---------------------------------------------------------------------------

struct Raw {
    nc: usize,
    channels: usize,
    output0: Vec<f32>,
    protos: Option<Vec<f32>>,
}

fn raw(kind: &str) -> Raw {
    let spec = json(&format!("raw_{kind}.json"));
    let channels = u(&spec["shape_output0"][1]);
    let seed = spec["background"]["lcg"]["seed"].as_u64().unwrap();
    let mut output0: Vec<f32> = lcg_bytes(seed, channels * ANCHORS)
        .into_iter()
        .map(|b| f32::from(b) / 1024.0)
        .collect();
    for p in spec["planted"].as_array().unwrap() {
        let a = u(&p["anchor"]);
        for c in 0..channels {
            output0[c * ANCHORS + a] = 0.0;
        }
        for kv in p["set"].as_array().unwrap() {
            output0[u(&kv[0]) * ANCHORS + a] = f(&kv[1]);
        }
    }
    assert_eq!(fnv(&f32_bytes(&output0)), spec["output0_fnv1a64"], "{kind}");
    let protos = spec.get("protos").map(|p| {
        let (nm, ph, pw) = (32usize, 160usize, 160usize);
        let noise = lcg_bytes(p["seed"].as_u64().unwrap(), (nm - 6) * ph * pw);
        let mut v = vec![0f32; nm * ph * pw];
        for row in 0..ph {
            for col in 0..pw {
                // Integer products, as numpy computes them (no -0.0).
                let (xi, yi) = (col as i64 - 80, row as i64 - 80);
                let (x, y) = (xi as f64, yi as f64);
                let planes = [
                    1.0,
                    x / 16.0,
                    y / 16.0,
                    (xi * xi) as f64 / 256.0,
                    (yi * yi) as f64 / 256.0,
                    (xi * yi) as f64 / 256.0,
                ];
                for (k, value) in planes.iter().enumerate() {
                    v[(k * ph + row) * pw + col] = *value as f32;
                }
                for k in 6..nm {
                    let n = noise[((k - 6) * ph + row) * pw + col] >> 4;
                    v[(k * ph + row) * pw + col] = (f32::from(n) - 8.0) / 8.0;
                }
                let (xf, yf) = (x as f32, y as f32);
                v[(30 * ph + row) * pw + col] = 0.1f32 * xf + 0.0317f32 * yf;
                let (dx, dy) = (xf - 20.0, yf + 10.0);
                v[(31 * ph + row) * pw + col] =
                    1.3f32 - ((0.0113f32 * dx) * dx + (0.0171f32 * dy) * dy);
            }
        }
        assert_eq!(fnv(&f32_bytes(&v)), p["output1_fnv1a64"], "{kind} protos");
        v
    });
    Raw {
        nc: u(&spec["nc"]),
        channels,
        output0,
        protos,
    }
}

fn protos_of(r: &Raw) -> Protos<'_> {
    Protos {
        data: r.protos.as_deref().unwrap(),
        channels: 32,
        height: 160,
        width: 160,
    }
}

fn post_files(prefix: &str) -> Vec<Value> {
    let mut names: Vec<String> = std::fs::read_dir(data(""))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.starts_with(prefix) && n.ends_with(".json"))
        .collect();
    names.sort();
    assert!(!names.is_empty(), "{prefix}");
    names.iter().map(|n| json(n)).collect()
}

fn geometry_of(fx: &Value) -> LetterboxGeometry {
    let (h, w) = (u(&fx["orig_hw"][0]), u(&fx["orig_hw"][1]));
    LetterboxGeometry::new([w, h], [640, 640]).unwrap()
}

fn task_of(fx: &Value) -> YoloTask {
    match fx["task"].as_str().unwrap() {
        "det" => YoloTask::Detect,
        "seg" => YoloTask::Segment,
        _ => YoloTask::Pose {
            keypoints: 17,
            dims: 3,
        },
    }
}

// ---------------------------------------------------------------------------
// NMS
// ---------------------------------------------------------------------------

#[test]
fn nms_keeps_what_ultralytics_keeps_in_its_order() {
    let mut checked = 0;
    for prefix in [
        "post_det80",
        "post_det2max",
        "post_seg80",
        "post_seg2",
        "post_pose",
    ] {
        for fx in post_files(prefix) {
            let kind = fx["kind"].as_str().unwrap();
            let r = raw(kind);
            let out = RawOutput::new(&r.output0, r.channels, ANCHORS).unwrap();
            let got = non_max_suppression(&out, r.nc, &NmsConfig::default()).unwrap();
            let want = fx["nms"].as_array().unwrap();
            let ids = |v: &[(usize, usize)]| v.to_vec();
            let got_ids: Vec<(usize, usize)> = got.iter().map(|d| (d.anchor, d.class)).collect();
            let want_ids: Vec<(usize, usize)> = want
                .iter()
                .map(|w| (u(&w["anchor"]), u(&w["cls"])))
                .collect();
            assert_eq!(ids(&got_ids), want_ids, "{kind}");
            for (g, w) in got.iter().zip(want) {
                assert_eq!(g.score.to_bits(), f(&w["conf"]).to_bits(), "{kind}");
                assert_eq!(
                    bits(&g.xyxy),
                    bits(&fv(&w["xyxy_640"])),
                    "{kind} {}",
                    g.anchor
                );
            }
            checked += got.len();
            if kind == "det80" {
                let agnostic = NmsConfig {
                    agnostic: true,
                    ..NmsConfig::default()
                };
                let a: Vec<usize> = non_max_suppression(&out, r.nc, &agnostic)
                    .unwrap()
                    .iter()
                    .map(|d| d.anchor)
                    .collect();
                let want: Vec<usize> = fx["nms_agnostic_anchors"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(u)
                    .collect();
                assert_eq!(a, want, "agnostic");
                let some = NmsConfig {
                    classes: Some(vec![2, 5, 79]),
                    ..NmsConfig::default()
                };
                let a: Vec<usize> = non_max_suppression(&out, r.nc, &some)
                    .unwrap()
                    .iter()
                    .map(|d| d.anchor)
                    .collect();
                let want: Vec<usize> = fx["nms_classes_2_5_79_anchors"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(u)
                    .collect();
                assert_eq!(a, want, "classes");
            }
        }
    }
    assert!(checked > 500, "{checked}");
}

#[test]
fn nms_details_that_the_fixtures_pin_down() {
    let fx = &post_files("post_det80_720")[0];
    let nms: Vec<usize> = fx["nms"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| u(&w["anchor"]))
        .collect();
    let spec = json("raw_det80.json");
    let note = |anchor: usize| -> String {
        spec["planted"]
            .as_array()
            .unwrap()
            .iter()
            .find(|p| u(&p["anchor"]) == anchor)
            .map(|p| p["note"].as_str().unwrap().to_owned())
            .unwrap_or_default()
    };
    // Equal scores: the lower anchor wins (a stable sort), the higher is suppressed.
    assert!(nms.contains(&1001) && !nms.contains(&7001));
    assert!(nms.iter().position(|&a| a == 1001) < nms.iter().position(|&a| a == 1002));
    // Every planted survivor ("S ...") survives and no suppressed one ("x ...") does.
    for p in spec["planted"].as_array().unwrap() {
        let a = u(&p["anchor"]);
        let n = note(a);
        if n.starts_with("S ") {
            assert!(nms.contains(&a), "{n}");
        } else if n.starts_with("x ") {
            assert!(!nms.contains(&a), "{n}");
        }
    }
    // max_det: 400 candidates, 300 kept.
    let fx = &post_files("post_det2max")[0];
    assert_eq!(fx["nms"].as_array().unwrap().len(), 300);
}

#[test]
fn nms_compares_the_f32_iou_with_the_f64_threshold_as_torchvision_does() {
    // Boxes [0, 0, 10, 1] and [0, 0, 3, 1]: IoU 3 / 10 = 0.3f32 = 0.30000001192...,
    // channel-major: cx, cy, w, h, score for two anchors.
    let data = [5.0, 1.5, 0.5, 0.5, 10.0, 3.0, 1.0, 1.0, 0.9, 0.8];
    let out = RawOutput::new(&data, 5, 2).unwrap();
    let kept = |iou: f64| -> usize {
        let cfg = NmsConfig {
            iou_threshold: iou,
            ..NmsConfig::default()
        };
        non_max_suppression(&out, 1, &cfg).unwrap().len()
    };
    // torchvision: `ovr > iou_threshold` with ovr a float and the threshold a double.
    assert_eq!(kept(0.3), 1, "0.3f32 > 0.3: suppressed");
    assert_eq!(kept(f64::from(0.3f32)), 2, "equal is not greater: kept");
    assert_eq!(kept(0.7), 2);
}

// ---------------------------------------------------------------------------
// detect and pose
// ---------------------------------------------------------------------------

#[test]
fn detect_and_pose_results_equal_ultralytics() {
    for prefix in ["post_det80", "post_det2max", "post_pose"] {
        for fx in post_files(prefix) {
            let kind = fx["kind"].as_str().unwrap();
            let r = raw(kind);
            let out = RawOutput::new(&r.output0, r.channels, ANCHORS).unwrap();
            let g = geometry_of(&fx);
            let task = task_of(&fx);
            let got =
                postprocess(task, r.nc, &out, None, &g, &PostprocessConfig::default()).unwrap();
            let want = fx["results"].as_array().unwrap();
            assert_eq!(got.len(), want.len(), "{kind}");
            for (d, w) in got.iter().zip(want) {
                let at = format!("{kind} {:?} anchor {}", fx["orig_hw"], w["anchor"]);
                assert_eq!(d.class, u(&w["cls"]), "{at}");
                assert_eq!(d.score.to_bits(), f(&w["conf"]).to_bits(), "{at}");
                assert_eq!(bits(&d.xyxy), bits(&fv(&w["xyxy"])), "{at}");
                assert!(d.mask.is_none());
                if let Some(kpts) = w["kpts"].as_array() {
                    assert_eq!(d.keypoints.len(), 17);
                    for (k, (got, want)) in d.keypoints.iter().zip(kpts).enumerate() {
                        let want = fv(want);
                        assert_eq!(bits(&got.xy), bits(&want[..2]), "{at} keypoint {k}");
                        assert_eq!(
                            got.visibility.map(f32::to_bits),
                            Some(want[2].to_bits()),
                            "{at} keypoint {k}"
                        );
                    }
                } else {
                    assert!(d.keypoints.is_empty());
                }
            }
        }
    }
}

#[test]
fn pose_keypoints_without_visibility() {
    let r = raw("pose");
    let out = RawOutput::new(&r.output0, r.channels, ANCHORS).unwrap();
    let g = LetterboxGeometry::new([1280, 720], [640, 640]).unwrap();
    // 17 x 3 values read as 25 x 2 + 1 do not fit; 17 x 3 as dims 3 do.
    let bad = postprocess(
        YoloTask::Pose {
            keypoints: 25,
            dims: 2,
        },
        1,
        &out,
        None,
        &g,
        &PostprocessConfig::default(),
    );
    assert!(matches!(bad, Err(Error::Output { .. })), "{bad:?}");
    let three = postprocess(
        YoloTask::Pose {
            keypoints: 17,
            dims: 3,
        },
        1,
        &out,
        None,
        &g,
        &PostprocessConfig::default(),
    )
    .unwrap();
    assert!(
        three
            .iter()
            .all(|d| d.keypoints.iter().all(|k| k.visibility.is_some()))
    );
}

// ---------------------------------------------------------------------------
// segmentation
// ---------------------------------------------------------------------------

/// Each mask's window lies in the image, and its RLE, area and pixels are
/// those of the full-size mask it stands for.
fn check_windowed(got: &[Detection], g: &LetterboxGeometry) {
    for d in got {
        let m = d.mask.as_ref().unwrap();
        assert_eq!(m.image_size(), g.src);
        assert!(m.x0 + m.mask.width <= g.src[0] && m.y0 + m.mask.height <= g.src[1]);
        let full = m.to_full();
        assert_eq!(m.area(), full.area());
        assert_eq!(m.to_rle(), full.to_rle());
        let (x1, y1) = (m.x0.saturating_sub(2), m.y0.saturating_sub(2));
        let x2 = (m.x0 + m.mask.width + 2).min(g.src[0]);
        let y2 = (m.y0 + m.mask.height + 2).min(g.src[1]);
        for y in (y1..y2).step_by(3) {
            for x in (x1..x2).step_by(3) {
                assert_eq!(m.get(x, y), full.get(x, y), "{x},{y}");
            }
        }
    }
}

/// Size, area and a hash of every pixel; with `rle`, also the COCO RLE string
/// (slow in debug builds, so not for every intermediate mask).
fn check_mask(got: &Mask, want: &Value, at: &str, rle: bool) {
    let hw = [u(&want["size_hw"][0]), u(&want["size_hw"][1])];
    assert_eq!([got.height, got.width], hw, "{at}");
    assert_eq!(got.area(), u(&want["area"]), "{at}: area");
    assert_eq!(fnv(&got.data), want["fnv1a64_rowmajor_u8"], "{at}: pixels");
    if rle {
        assert_eq!(
            got.to_rle().to_compressed(),
            want["rle"].as_str().unwrap(),
            "{at}: rle"
        );
    }
}

#[test]
fn segmentation_default_path_equals_ultralytics() {
    let mut masks = 0;
    for prefix in ["post_seg80", "post_seg2"] {
        for fx in post_files(prefix) {
            let kind = fx["kind"].as_str().unwrap();
            let r = raw(kind);
            let out = RawOutput::new(&r.output0, r.channels, ANCHORS).unwrap();
            let protos = protos_of(&r);
            let g = geometry_of(&fx);
            let (h, w) = (g.src[1], g.src[0]);
            let ent = &fx["default"];
            let nms = fx["nms"].as_array().unwrap();
            // The model-input masks, one NMS row at a time (kept or dropped).
            for (row, n) in nms.iter().enumerate() {
                let a = u(&n["anchor"]);
                let coef: Vec<f32> = (0..32).map(|k| out.get(4 + r.nc + k, a)).collect();
                let m = process_mask_upsample(
                    &protos,
                    &coef,
                    fv(&n["xyxy_640"]).try_into().unwrap(),
                    640,
                    640,
                )
                .unwrap();
                let kept = ent["results"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .find(|d| u(&d["nms_row"]) == row);
                match kept {
                    Some(d) => {
                        let at = format!("{kind} {h}x{w} row {row}");
                        check_mask(&m, &d["mask_640"], &at, false);
                        // The public `scale_mask` (one fixture: it is slow in debug builds).
                        if kind == "seg2" {
                            check_mask(&scale_mask(&m, w, h), &d["mask_orig"], &at, false);
                        }
                    }
                    None => assert_eq!(
                        m.area(),
                        0,
                        "{kind} row {row} was dropped for an empty mask"
                    ),
                }
            }
            // The whole post-processing.
            let got = postprocess(
                YoloTask::Segment,
                r.nc,
                &out,
                Some(&protos),
                &g,
                &PostprocessConfig::default(),
            )
            .unwrap();
            check_windowed(&got, &g);
            let want = ent["results"].as_array().unwrap();
            assert_eq!(got.len(), want.len(), "{kind} {h}x{w}");
            for (d, wd) in got.iter().zip(want) {
                let at = format!("{kind} {h}x{w} anchor {}", wd["anchor"]);
                assert_eq!(
                    (d.class, d.score.to_bits()),
                    (u(&wd["cls"]), f(&wd["conf"]).to_bits()),
                    "{at}"
                );
                assert_eq!(bits(&d.xyxy), bits(&fv(&wd["xyxy"])), "{at}");
                check_mask(
                    &d.mask.as_ref().unwrap().to_full(),
                    &wd["mask_orig"],
                    &at,
                    true,
                );
                masks += 1;
            }
        }
    }
    assert!(masks > 100, "{masks}");
}

#[test]
fn segmentation_retina_path_equals_ultralytics() {
    let mut masks = 0;
    for prefix in ["post_seg80", "post_seg2"] {
        for fx in post_files(prefix) {
            let kind = fx["kind"].as_str().unwrap();
            let r = raw(kind);
            let out = RawOutput::new(&r.output0, r.channels, ANCHORS).unwrap();
            let protos = protos_of(&r);
            let g = geometry_of(&fx);
            let (h, w) = (g.src[1], g.src[0]);
            let ent = &fx["retina"];
            assert_eq!(
                native_upsample_factor([160, 160], g.src),
                u(&ent["native_upsample_factor"]),
                "{kind} {h}x{w}"
            );
            let factor = native_upsample_factor([160, 160], g.src);
            let crop = scale_masks_crop([160 * factor, 160 * factor], g.src);
            let tblr: Vec<usize> = ent["native_crop_tblr"]
                .as_array()
                .unwrap()
                .iter()
                .map(u)
                .collect();
            if let Some([l, t, cw, ch]) = crop {
                assert_eq!(vec![t, t + ch, l, l + cw], tblr, "{kind} {h}x{w}");
            }
            let cfg = PostprocessConfig {
                retina_masks: true,
                ..PostprocessConfig::default()
            };
            let got = postprocess(YoloTask::Segment, r.nc, &out, Some(&protos), &g, &cfg).unwrap();
            check_windowed(&got, &g);
            let want = ent["results"].as_array().unwrap();
            assert_eq!(got.len(), want.len(), "{kind} {h}x{w}");
            for (d, wd) in got.iter().zip(want) {
                let at = format!("{kind} {h}x{w} retina anchor {}", wd["anchor"]);
                assert_eq!(
                    (d.class, d.score.to_bits()),
                    (u(&wd["cls"]), f(&wd["conf"]).to_bits()),
                    "{at}"
                );
                assert_eq!(bits(&d.xyxy), bits(&fv(&wd["xyxy"])), "{at}");
                let m = d.mask.as_ref().unwrap().to_full();
                check_mask(&m, &wd["mask_orig"], &at, true);
                let a = u(&wd["anchor"]);
                let coef: Vec<f32> = (0..32).map(|k| out.get(4 + r.nc + k, a)).collect();
                assert_eq!(
                    process_mask_native(&protos, &coef, d.xyxy, &g).unwrap(),
                    m,
                    "{at}"
                );
                masks += 1;
            }
        }
    }
    assert!(masks > 100, "{masks}");
}

#[test]
fn empty_masks_follow_ultralytics() {
    let fx = &post_files("post_seg80_720")[0];
    let nms = fx["nms"].as_array().unwrap();
    let dropped = |path: &str| -> Vec<usize> {
        fx[path]["dropped_nms_rows_empty_mask"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| u(&nms[u(r)]["anchor"]))
            .collect()
    };
    let spec = json("raw_seg80.json");
    let anchor_of = |prefix: &str| -> usize {
        u(&spec["planted"]
            .as_array()
            .unwrap()
            .iter()
            .find(|p| p["note"].as_str().unwrap().starts_with(prefix))
            .unwrap()["anchor"])
    };
    let tiny = anchor_of("seg: tiny box");
    let negative = anchor_of("seg: all-negative");
    // A box with no whole pixel inside at 640 has an empty 640 mask: dropped by
    // the default path, kept by the retina path (its box spans a pixel at 1280 x 720).
    assert!(dropped("default").contains(&tiny));
    assert!(!dropped("retina").contains(&tiny));
    // Logits below 0 everywhere: dropped by both.
    assert!(dropped("default").contains(&negative));
    assert!(dropped("retina").contains(&negative));
    // A portrait original: the default path keeps detections whose 640 mask
    // lies in the padding (their original-size mask is empty); retina drops them.
    let fx = &post_files("post_seg80_500x333")[0];
    let empty = fx["default"]["detections_with_empty_orig_mask"]
        .as_array()
        .unwrap();
    assert!(!empty.is_empty());
    for row in empty {
        assert!(
            fx["retina"]["dropped_nms_rows_empty_mask"]
                .as_array()
                .unwrap()
                .contains(row)
        );
    }
}

// ---------------------------------------------------------------------------
// errors
// ---------------------------------------------------------------------------

#[test]
fn inconsistent_shapes_are_errors() {
    let r = raw("seg80");
    let out = RawOutput::new(&r.output0, r.channels, ANCHORS).unwrap();
    let protos = protos_of(&r);
    let g = LetterboxGeometry::new([1280, 720], [640, 640]).unwrap();
    let cfg = PostprocessConfig::default();
    // Segment needs its prototypes, and 4 + nc + 32 channels.
    let e = postprocess(YoloTask::Segment, r.nc, &out, None, &g, &cfg);
    assert!(matches!(e, Err(Error::Output { .. })), "{e:?}");
    let e = postprocess(YoloTask::Segment, r.nc - 1, &out, Some(&protos), &g, &cfg);
    assert!(matches!(e, Err(Error::Output { .. })), "{e:?}");
    // Detect reads every channel after the box as a class.
    let e = postprocess(YoloTask::Detect, r.nc, &out, None, &g, &cfg);
    assert!(matches!(e, Err(Error::Output { .. })), "{e:?}");
    assert!(postprocess(YoloTask::Detect, r.nc + 32, &out, None, &g, &cfg).is_ok());
    // Prototypes that do not hold their size.
    let short = Protos {
        data: &r.protos.as_deref().unwrap()[..1000],
        ..protos
    };
    let e = postprocess(YoloTask::Segment, r.nc, &out, Some(&short), &g, &cfg);
    assert!(matches!(e, Err(Error::Output { .. })), "{e:?}");
    // Keypoints of 4 values.
    let e = postprocess(
        YoloTask::Pose {
            keypoints: 8,
            dims: 4,
        },
        r.nc,
        &out,
        None,
        &g,
        &cfg,
    );
    assert!(matches!(e, Err(Error::Parameter { .. })), "{e:?}");
    assert!(matches!(
        RawOutput::new(&r.output0, r.channels + 1, ANCHORS),
        Err(Error::Output { .. })
    ));
}
