//! Recorded sessions and the model perception: `write_recording` / `RecordingSource` round
//! trips and their errors, `ModelPerception` on a recording made from a real photograph with
//! a synthetic depth, and `the recording run` end to end.
//!
//! The models are the perception crate's tiny planted test models
//! (`perception/tests/data/models`, see `perception/reference/tiny_models/README.md`): their
//! detections do not depend on what the photograph shows, only on its brightest pixel, so
//! the assertions check the plumbing (lifting, masks, the tracked parcel, hands, clips)
//! against what the same models give when run directly. No trained YOLO11-pose model can be
//! had from a package registry (ultralytics fetches its weights from GitHub releases), so no
//! test here depends on a meaningful skeleton.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

use nalgebra::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion, Vector3};

use hrc_perception::ImageView;
use hrc_perception::models::Yolo;
use hrc_perception::onnx::ModelOptions;
use hrc_perception::yolo::{Detection, NmsConfig, PostprocessConfig};
use hrc_pipeline::config::{Config, ModelsConfig, RecordingSourceConfig, RunMode, SourceConfig};
use hrc_pipeline::control::Control;
use hrc_pipeline::frame::{Clock, ColourImage, DepthFrame, Frame, FrameSource};
use hrc_pipeline::launch::run_configured;
use hrc_pipeline::observation::{Observation, Perception};
use hrc_pipeline::perceiver::ModelPerception;
use hrc_pipeline::source::recording::{MANIFEST, RecordingMeta, RecordingSource, write_recording};
use hrc_volumetric::{Distortion, Intrinsics};

static DIRS: AtomicUsize = AtomicUsize::new(0);

fn tmp(tag: &str) -> PathBuf {
    let n = DIRS.fetch_add(1, Ordering::SeqCst);
    let d = std::env::temp_dir().join(format!(
        "hrc-recording-test-{tag}-{}-{n}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn model(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../perception/tests/data/models")
        .join(name)
}

// ---------------------------------------------------------------------------------------------
// The recording made from a photograph.

const W: u32 = 640;
const H: u32 = 480;
const FRAMES: usize = 36;
const MIN_SCORE: f64 = 0.5;
/// The wall the camera looks at, z16 units (mm).
const WALL: u16 = 2500;
/// The hole in the depth (no data), `[x0, y0, x1, y1)`: over the planted person's face.
const HOLE: [u32; 4] = [100, 110, 140, 150];
/// The planted parcel `A` (see the segmentation model's sidecar), a surface at 2.2 m turned
/// about the vertical: depth `2200 + slope * (x - 200)` mm.
const PARCEL: [u32; 4] = [120, 100, 280, 220];

fn slope(frame: usize) -> f64 {
    1.0 + 0.05 * frame as f64
}

fn timestamp(frame: usize) -> f64 {
    // 30 Hz, in whole microseconds (as a camera's clock gives them).
    (frame as f64 * 1e6 / 30.0).round() / 1e6
}

/// A D435 colour stream (640 x 480) 1.2 m above the floor, looking along world +y at a wall
/// 2.5 m away.
fn camera() -> (Intrinsics, Isometry3<f64>) {
    let wfc = Isometry3::from_parts(
        Translation3::new(0.0, 0.0, 1.2),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), -std::f64::consts::FRAC_PI_2),
    );
    (Intrinsics::d435_colour_640x480(), wfc)
}

fn photo() -> image::RgbImage {
    let p = std::env::var_os(hrc_perception::mediapipe::CACHE_ENV)
        .filter(|v| !v.is_empty())
        .map_or_else(
            || std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../.cache/hrc-perception"),
            std::path::PathBuf::from,
        )
        .join("images/messi5.png");
    assert!(
        p.is_file(),
        "missing {}: run perception/reference/mediapipe/convert.sh first (it writes the test \
         photographs; set HRC_PERCEPTION_CACHE to use another cache)",
        p.display()
    );
    let img = image::open(&p).unwrap().to_rgb8();
    // 548 x 342 -> 768 x 480 (the same aspect), then a 640 x 480 window moving right.
    image::imageops::resize(&img, 768, 480, image::imageops::FilterType::Triangle)
}

fn depth_of(frame: usize) -> DepthFrame {
    let mut z = vec![WALL; (W * H) as usize];
    for y in 0..H {
        for x in 0..W {
            let i = (y * W + x) as usize;
            if x >= PARCEL[0] && x < PARCEL[2] && y >= PARCEL[1] && y < PARCEL[3] {
                z[i] = (2200.0 + slope(frame) * (f64::from(x) - 200.0)).round() as u16;
            }
            if x >= HOLE[0] && x < HOLE[2] && y >= HOLE[1] && y < HOLE[3] {
                z[i] = 0;
            }
            // Scattered invalid pixels, as on a real sensor.
            if (x * 7 + y * 13 + frame as u32).is_multiple_of(17) {
                z[i] = 0;
            }
        }
    }
    DepthFrame {
        width: W,
        height: H,
        depth_z16: z,
        depth_scale_m: 0.001,
        version: frame as u64,
    }
}

fn make_recording(tag: &str) -> PathBuf {
    let dir = tmp(tag);
    let big = photo();
    let (intrinsics, wfc) = camera();
    let frames: Vec<(f64, ColourImage, DepthFrame)> = (0..FRAMES)
        .map(|k| {
            let x0 = (k * 3) as u32;
            let c = image::imageops::crop_imm(&big, x0, 0, W, H).to_image();
            let colour = ColourImage {
                width: W,
                height: H,
                rgb: c.into_raw(),
            };
            (timestamp(k), colour, depth_of(k))
        })
        .collect();
    write_recording(
        &dir,
        &RecordingMeta {
            rate_hz: 30.0,
            depth_scale_m: 0.001,
            intrinsics,
            world_from_camera: wfc,
        },
        frames.iter().map(|(t, c, d)| (*t, c, d)),
    )
    .unwrap();
    dir
}

fn models_config() -> ModelsConfig {
    ModelsConfig {
        segmentation: Some(model("tiny_yolo_seg.onnx")),
        slowonly: Some(model("tiny_slowonly.onnx")),
        min_score: MIN_SCORE,
        threads: 1,
        ..ModelsConfig::with_pose(model("tiny_yolo_pose.onnx"))
    }
}

/// What a model gives on an image, with the configuration's threshold.
fn detect(file: &str, img: &ColourImage) -> Vec<Detection> {
    let yolo = Yolo::load(model(file), &ModelOptions::default())
        .unwrap()
        .with_config(PostprocessConfig {
            nms: NmsConfig {
                conf_threshold: MIN_SCORE as f32,
                ..NmsConfig::default()
            },
            ..PostprocessConfig::default()
        });
    let view = ImageView::rgb(&img.rgb, img.width as usize, img.height as usize).unwrap();
    yolo.predict(&[view])
        .unwrap()
        .remove(0)
        .into_iter()
        .filter(|d| f64::from(d.score) >= MIN_SCORE)
        .collect()
}

fn in_rect(r: [u32; 4], x: f64, y: f64) -> bool {
    x >= f64::from(r[0]) && x < f64::from(r[2]) && y >= f64::from(r[1]) && y < f64::from(r[3])
}

fn overlap(a: &[f64; 4], b: &[f32; 4]) -> bool {
    let b = b.map(f64::from);
    a[0].max(b[0]) < a[2].min(b[2]) && a[1].max(b[1]) < a[3].min(b[3])
}

/// The yaw of the parcel surface's trace on the floor (its two ends deprojected).
fn expected_yaw(frame: usize) -> f64 {
    let (intr, wfc) = camera();
    let end = |x: f64| {
        let z = (2200.0 + slope(frame) * (x - 200.0)) / 1000.0;
        let c = intr.deproject([x as f32, 160.0], z as f32);
        wfc * Point3::new(f64::from(c[0]), f64::from(c[1]), f64::from(c[2]))
    };
    let (a, b) = (end(120.0), end(279.0));
    (b.y - a.y).atan2(b.x - a.x)
}

#[test]
fn model_perception_lifts_the_skeleton_and_measures_parcels_hands_and_actions() {
    let dir = make_recording("perceive");
    let mut source = RecordingSource::open(&dir).unwrap();
    let mut perception = ModelPerception::load(&models_config()).unwrap();
    assert!(perception.has_segmentation());
    assert_eq!(
        perception.action_labels().unwrap(),
        ["lifting", "carrying", "repositioning"]
    );
    assert_eq!(
        perception.name(),
        "models (pose tiny_yolo_pose.onnx, seg tiny_yolo_seg.onnx, slowonly tiny_slowonly.onnx)"
    );
    let (intr, wfc) = camera();
    let clock = Clock::start();
    let mut seen: Vec<(Frame, Observation)> = Vec::new();
    while let Some(frame) = source.next_frame(&clock).unwrap() {
        let obs = perception.perceive(&frame).unwrap();
        seen.push((frame, obs));
    }
    assert_eq!(seen.len(), FRAMES);

    // The planted detections are the same on every frame (the photograph's brightest pixel
    // does not change): compute them once, directly.
    let colour = seen[0].0.colour.clone().unwrap();
    let people = detect("tiny_yolo_pose.onnx", &colour);
    let person = people
        .iter()
        .max_by(|a, b| a.score.total_cmp(&b.score))
        .unwrap();
    let seg = detect("tiny_yolo_seg.onnx", &colour);
    let parcels: Vec<&Detection> = seg.iter().filter(|d| d.class == 0).collect();
    let hands: Vec<&Detection> = seg.iter().filter(|d| d.class == 1).collect();
    assert!(parcels.len() >= 2 && !hands.is_empty(), "{seg:?}");

    // Every planted hand is nearer the person's left wrist than the right one.
    let wrist = |j: usize| {
        let [x, y] = person.keypoints[j].xy;
        [f64::from(x) - 0.5, f64::from(y) - 0.5]
    };
    let (left, right) = (wrist(9), wrist(10));
    let d2 = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2);
    let centre = |h: &Detection| {
        let m = h.mask.as_ref().unwrap().to_full();
        let (mut sx, mut sy, mut n) = (0.0, 0.0, 0.0);
        for y in 0..m.height {
            for x in 0..m.width {
                if m.get(x, y) {
                    (sx, sy, n) = (sx + x as f64, sy + y as f64, n + 1.0);
                }
            }
        }
        [sx / n, sy / n]
    };
    assert!(
        hands
            .iter()
            .all(|h| d2(centre(h), left) < d2(centre(h), right))
    );
    let mut previous_yaw: Option<(f64, f64)> = None;
    for (frame, obs) in &seen {
        let k = frame.index as usize;
        assert_eq!(obs.layout, hrc_owas::Layout::Coco17);

        // Skeleton: the best person's keypoints, missing where their score is low or the
        // depth has a hole, else on the ray of their pixel.
        let skeleton = obs.skeleton.as_ref().unwrap();
        assert_eq!(skeleton.len(), 17);
        let mut found = 0;
        for (j, (kp, det)) in skeleton.iter().zip(&person.keypoints).enumerate() {
            let vis = f64::from(det.visibility.unwrap());
            let (px, py) = (f64::from(det.xy[0]) - 0.5, f64::from(det.xy[1]) - 0.5);
            if vis < MIN_SCORE || in_rect(HOLE, px.round(), py.round()) {
                assert_eq!(kp.confidence, 0.0, "frame {k} joint {j}");
                assert!(kp.position_in_world_m.iter().all(|v| v.is_nan()));
                continue;
            }
            found += 1;
            assert!((kp.confidence - vis).abs() < 1e-6, "joint {j}");
            let w = kp.position_in_world_m;
            let c = wfc.inverse() * Point3::new(w[0], w[1], w[2]);
            assert!(c.z > 2.0 && c.z < 2.6, "frame {k} joint {j} depth {}", c.z);
            let back = intr.project([c.x as f32, c.y as f32, c.z as f32]);
            assert!(
                (f64::from(back[0]) - px).abs() < 1e-2 && (f64::from(back[1]) - py).abs() < 1e-2,
                "frame {k} joint {j}: {back:?} vs {px}, {py}"
            );
            // The wall is 2.5 m ahead along world y; the parcel surface is nearer.
            assert!(w[1] > 2.0 && w[1] < 2.6, "{w:?}");
        }
        // Face in the hole (nose, eyes), ears below the score: 12 joints remain.
        assert_eq!(found, 12, "frame {k}");

        // Parcels: every parcel detection, full-size masks of 0 and 1, held when a hand box
        // overlaps.
        assert_eq!(obs.parcels.len(), parcels.len());
        for (p, d) in obs.parcels.iter().zip(&parcels) {
            assert_eq!(p.xyxy, d.xyxy.map(f64::from));
            assert!((p.score - f64::from(d.score).min(1.0)).abs() < 1e-6);
            assert_eq!(p.held, hands.iter().any(|h| overlap(&p.xyxy, &h.xyxy)));
            let area = d.mask.as_ref().map_or(0, |m| m.area());
            match &p.mask {
                Some(m) => {
                    assert_eq!((m.width, m.height), (W as usize, H as usize));
                    assert!(m.data.iter().all(|&v| v == 0 || v == 1));
                    assert_eq!(m.area(), area);
                }
                None => assert_eq!(area, 0),
            }
        }
        // Parcel A is held: the planted hand H lies on it.
        assert!(obs.parcels.iter().any(|p| p.held));

        // The tracked parcel is A (nearest the hands): the median depth at its centroid,
        // yawed like its surface, turning as the surface turns.
        let parcel = obs.parcel.unwrap();
        let p = parcel.pose.position_m;
        assert!((p[1] - 2.2).abs() < 0.02, "{p:?}");
        let c = wfc.inverse() * Point3::new(p[0], p[1], p[2]);
        let px = intr.project([c.x as f32, c.y as f32, c.z as f32]);
        assert!(
            in_rect(PARCEL, f64::from(px[0]), f64::from(px[1])),
            "{px:?}"
        );
        let [qw, qx, qy, qz] = parcel.pose.orientation;
        assert_eq!((qx, qy), (0.0, 0.0));
        assert!((qw * qw + qz * qz - 1.0).abs() < 1e-12);
        let yaw = 2.0 * qz.atan2(qw);
        assert!(
            (yaw - expected_yaw(k)).abs() < 0.02,
            "frame {k}: yaw {yaw} vs {}",
            expected_yaw(k)
        );
        let [rx, ry, rz] = parcel.rate_radps;
        assert_eq!((rx, ry), (0.0, 0.0));
        match previous_yaw {
            Some((y0, t0)) => {
                let want = (yaw - y0) / (frame.timestamp_s - t0);
                assert!((rz - want).abs() < 1e-6, "frame {k}: {rz} vs {want}");
                assert!(rz > 0.0, "the surface turns anticlockwise: {rz}");
            }
            None => assert_eq!(rz, 0.0),
        }
        previous_yaw = Some((yaw, frame.timestamp_s));
        assert!((parcel.score - 0.9).abs() < 1e-6);

        // Hands: each at the nearer wrist (all at the left one); positions measured,
        // orientations not.
        assert!(
            obs.hands[0].is_some() && obs.hands[1].is_none(),
            "{:?}",
            obs.hands
        );
        for h in obs.hands.iter().flatten() {
            assert_eq!(h.pose.orientation, [1.0, 0.0, 0.0, 0.0]);
            assert_eq!(h.rate_radps, [0.0; 3]);
            assert!(h.score >= MIN_SCORE && h.score <= 1.0);
            assert!(h.pose.position_m.iter().all(|v| v.is_finite()));
            assert!(h.pose.position_m[1] > 2.0 && h.pose.position_m[1] < 2.6);
        }

        // Action: a clip is 8 frames taken every 4th, so the first one completes at frame
        // 28; the scores are repeated until the next clip.
        if k < 28 {
            assert!(obs.action.is_none(), "frame {k}");
        } else {
            let a = obs.action.as_ref().unwrap();
            assert_eq!(&*a.labels, ["lifting", "carrying", "repositioning"]);
            assert_eq!(a.scores.len(), 3);
            assert!((a.scores.iter().sum::<f64>() - 1.0).abs() < 1e-5);
            if !k.is_multiple_of(4) {
                assert_eq!(seen[k - 1].1.action, obs.action);
            }
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn run_recording_assesses_every_frame_and_writes_the_report() {
    let dir = make_recording("run");
    let mut config = Config {
        source: SourceConfig::Recording(RecordingSourceConfig {
            path: dir.clone(),
            seconds: None,
            models: models_config(),
        }),
        ..Config::default()
    };
    config.run.mode = RunMode::Fast;
    config.run.out = tmp("run-report");
    let outcome =
        run_configured(&config.validate().unwrap(), Arc::new(Control::default())).unwrap();
    let s = &outcome.summary;
    assert!(s.error.is_none(), "{:?}", s.error);
    assert!(!s.interrupted);
    assert_eq!(s.frames_captured, FRAMES as u64);
    assert_eq!(s.frames_dropped, 0);
    assert_eq!(s.frames_assessed, FRAMES as u64);
    assert!(s.source.starts_with("recording "), "{}", s.source);
    assert!(s.perception.starts_with("models (pose tiny_yolo_pose.onnx"));
    assert!((s.sensor_span_s - timestamp(FRAMES - 1)).abs() < 1e-9);
    for f in ["summary.json", "events.jsonl", "report.html"] {
        let p = outcome.report_dir.join(f);
        assert!(std::fs::metadata(&p).unwrap().len() > 0, "{}", p.display());
    }
    assert!(outcome.files.iter().all(|f| f.is_file()));
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(outcome.report_dir.join("summary.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(summary["frames_assessed"], FRAMES as u64);
    // One OWAS event per frame, in order; the SlowOnly action from the first clip on.
    let events = std::fs::read_to_string(outcome.report_dir.join("events.jsonl")).unwrap();
    let owas: Vec<serde_json::Value> = events
        .lines()
        .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap())
        .filter(|v| v["type"] == "owas")
        .collect();
    assert_eq!(owas.len(), FRAMES);
    for (k, e) in owas.iter().enumerate() {
        assert_eq!(e["frame"], k as u64);
        assert!((e["t_s"].as_f64().unwrap() - timestamp(k)).abs() < 1e-12);
        assert!(e["truth_category"].is_null());
        if k >= 28 {
            let a = e["action"].as_str().unwrap();
            assert!(["lifting", "carrying", "repositioning"].contains(&a), "{a}");
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
    std::fs::remove_dir_all(&outcome.report_dir).unwrap();
}

// ---------------------------------------------------------------------------------------------
// Round trips and errors on a small synthetic recording.

const SW: u32 = 64;
const SH: u32 = 48;

fn small_meta() -> RecordingMeta {
    RecordingMeta {
        rate_hz: 15.0,
        depth_scale_m: 0.000_125,
        intrinsics: Intrinsics {
            width: SW,
            height: SH,
            ppx: 31.75,
            ppy: 23.5,
            fx: 60.25,
            fy: 61.5,
            model: Distortion::BrownConrady,
            coeffs: [0.125, -0.0625, 0.001, -0.002, 0.01],
        },
        world_from_camera: Isometry3::from_parts(
            Translation3::new(0.25, -1.5, 2.75),
            UnitQuaternion::from_quaternion(Quaternion::new(0.5, -0.5, 0.5, -0.5)),
        ),
    }
}

fn small_frames() -> Vec<(f64, ColourImage, DepthFrame)> {
    (0..5u32)
        .map(|k| {
            let mut rgb = Vec::with_capacity((SW * SH * 3) as usize);
            let mut z = Vec::with_capacity((SW * SH) as usize);
            for y in 0..SH {
                for x in 0..SW {
                    rgb.extend_from_slice(&[(x * 4) as u8, (y * 5) as u8, (x * y + k * 37) as u8]);
                    // The whole z16 range, 0 (no data) and 65535 included.
                    z.push(((x * 1021 + y * 1373 + k * 4099) % 65536) as u16);
                }
            }
            z[0] = 0;
            z[1] = u16::MAX;
            (
                f64::from(k) * 0.066_667 + 12.5,
                ColourImage {
                    width: SW,
                    height: SH,
                    rgb,
                },
                DepthFrame {
                    width: SW,
                    height: SH,
                    depth_z16: z,
                    depth_scale_m: 0.000_125,
                    version: 0,
                },
            )
        })
        .collect()
}

fn write_small(tag: &str) -> PathBuf {
    let dir = tmp(tag);
    let frames = small_frames();
    write_recording(
        &dir,
        &small_meta(),
        frames.iter().map(|(t, c, d)| (*t, c, d)),
    )
    .unwrap();
    dir
}

/// The error and its causes, as the program prints them.
fn open_err(dir: &Path) -> String {
    RecordingSource::open(dir).unwrap_err().chain()
}

fn edit_manifest(dir: &Path, f: impl FnOnce(&mut serde_json::Value)) {
    let p = dir.join(MANIFEST);
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
    f(&mut v);
    std::fs::write(&p, serde_json::to_string_pretty(&v).unwrap()).unwrap();
}

#[test]
fn a_written_recording_reads_back_exactly() {
    let dir = write_small("roundtrip");
    let frames = small_frames();
    let mut source = RecordingSource::open(&dir).unwrap();
    assert_eq!(source.meta(), &small_meta());
    assert_eq!(source.len(), frames.len());
    assert_eq!(source.rate_hz(), 15.0);
    assert!(
        source
            .name()
            .starts_with("recording hrc-recording-test-roundtrip")
    );
    assert_eq!(
        source.frames()[2].colour,
        dir.join("colour/000002.png"),
        "paths resolve against the directory"
    );
    let clock = Clock::start();
    let mut last_capture = 0;
    for (k, (t, colour, depth)) in frames.iter().enumerate() {
        assert_eq!(source.next_timestamp_s(), Some(*t));
        let f = source.next_frame(&clock).unwrap().unwrap();
        assert_eq!(f.index, k as u64);
        assert_eq!(f.timestamp_s, *t, "timestamps are exact");
        assert_eq!(f.intrinsics, small_meta().intrinsics);
        assert_eq!(f.world_from_camera, small_meta().world_from_camera);
        assert_eq!(f.colour.as_deref(), Some(colour), "frame {k} colour");
        let d = f.depth.as_deref().unwrap();
        assert_eq!(d.depth_z16, depth.depth_z16, "frame {k} depth");
        assert_eq!((d.width, d.height, d.depth_scale_m), (SW, SH, 0.000_125));
        assert_eq!(d.version, k as u64 + 1);
        assert!(f.capture_ns >= last_capture);
        last_capture = f.capture_ns;
    }
    assert_eq!(source.next_timestamp_s(), None);
    assert!(source.next_frame(&clock).unwrap().is_none());
    // The manifest is the documented format.
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join(MANIFEST)).unwrap()).unwrap();
    assert_eq!(v["intrinsics"]["model"], "brown_conrady");
    assert_eq!(
        v["world_from_camera"]["rotation_wxyz"],
        serde_json::json!([0.5, -0.5, 0.5, -0.5])
    );
    assert_eq!(v["frames"][1]["depth"], "depth/000001.png");
    // A duration keeps the first frames.
    let short = RecordingSource::open(&dir).unwrap().with_duration(0.1);
    assert_eq!(short.len(), 2);
    // Colour may be a JPEG, or a PNG of another colour type (converted to RGB8).
    let rgb = image::RgbImage::from_raw(SW, SH, frames[0].1.rgb.clone()).unwrap();
    rgb.save(dir.join("colour/a.jpg")).unwrap();
    image::DynamicImage::ImageRgb8(rgb)
        .to_rgba8()
        .save(dir.join("colour/b.png"))
        .unwrap();
    edit_manifest(&dir, |v| {
        v["frames"][0]["colour"] = "colour/a.jpg".into();
        v["frames"][1]["colour"] = "colour/b.png".into();
        v["frames"][1]["depth"] = "depth/000000.png".into();
    });
    let source = RecordingSource::open(&dir).unwrap();
    let (jpeg, _) = source.load(0).unwrap();
    assert_eq!(
        (jpeg.width, jpeg.height, jpeg.rgb.len()),
        (SW, SH, frames[0].1.rgb.len())
    );
    let (rgba, depth) = source.load(1).unwrap();
    assert_eq!(rgba, frames[0].1);
    assert_eq!(depth.depth_z16, frames[0].2.depth_z16);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_recordings_are_refused_naming_the_file_and_the_frame() {
    // No directory, no manifest.
    let missing = tmp("nothing");
    assert!(open_err(&missing).contains("does not exist"));
    std::fs::create_dir_all(&missing).unwrap();
    let e = open_err(&missing);
    assert!(e.contains(MANIFEST), "{e}");
    std::fs::remove_dir_all(&missing).unwrap();

    // A missing image file.
    let dir = write_small("missing-file");
    std::fs::remove_file(dir.join("depth/000002.png")).unwrap();
    let e = open_err(&dir);
    assert!(
        e.contains("frame 2") && e.contains("depth/000002.png") && e.contains("does not exist"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();

    // An image of the wrong size: found when its frame is read.
    let dir = write_small("wrong-size");
    image::RgbImage::new(32, 24)
        .save(dir.join("colour/000001.png"))
        .unwrap();
    let mut source = RecordingSource::open(&dir).unwrap();
    let clock = Clock::start();
    assert!(source.next_frame(&clock).unwrap().is_some());
    let e = source.next_frame(&clock).unwrap_err().to_string();
    assert!(
        e.contains("frame 1")
            && e.contains("colour/000001.png")
            && e.contains("32 x 24")
            && e.contains("64 x 48"),
        "{e}"
    );
    // Depth that is not 16-bit.
    image::GrayImage::new(SW, SH)
        .save(dir.join("depth/000003.png"))
        .unwrap();
    let e = source.load(3).unwrap_err().to_string();
    assert!(
        e.contains("frame 3") && e.contains("depth/000003.png") && e.contains("16-bit"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();

    // Timestamps that do not increase.
    let dir = write_small("timestamps");
    let mut original = serde_json::Value::Null;
    edit_manifest(&dir, |v| {
        original = v["frames"][3]["timestamp_s"].clone();
        v["frames"][3]["timestamp_s"] = v["frames"][2]["timestamp_s"].clone();
    });
    let e = open_err(&dir);
    assert!(
        e.contains(MANIFEST) && e.contains("frame 3") && e.contains("strictly increasing"),
        "{e}"
    );
    // Bad intrinsics and pose; unknown fields.
    edit_manifest(&dir, |v| {
        v["frames"][3]["timestamp_s"] = original;
        v["intrinsics"]["fx"] = serde_json::json!(0.0);
    });
    let e = open_err(&dir);
    assert!(e.contains("intrinsics") && e.contains("fx"), "{e}");
    edit_manifest(&dir, |v| {
        v["intrinsics"]["fx"] = serde_json::json!(60.0);
        v["world_from_camera"]["rotation_wxyz"] = serde_json::json!([0.0, 0.0, 0.0, 0.0]);
    });
    let e = open_err(&dir);
    assert!(e.contains("rotation_wxyz"), "{e}");
    edit_manifest(&dir, |v| {
        v["world_from_camera"]["rotation_wxyz"] = serde_json::json!([2.0, 0.0, 0.0, 0.0]);
        v["frame_rate"] = serde_json::json!(30);
    });
    let e = open_err(&dir);
    assert!(e.contains("frame_rate"), "{e}");
    edit_manifest(&dir, |v| {
        v.as_object_mut().unwrap().remove("frame_rate");
    });
    // A quaternion of any non-zero norm is normalised.
    let s = RecordingSource::open(&dir).unwrap();
    assert_eq!(
        s.meta().world_from_camera.rotation,
        UnitQuaternion::identity()
    );
    std::fs::remove_dir_all(&dir).unwrap();

    // Writing checks what it writes.
    let frames = small_frames();
    let dir = tmp("write-errors");
    let e = write_recording(
        &dir,
        &small_meta(),
        [
            (0.0, &frames[0].1, &frames[0].2),
            (0.0, &frames[1].1, &frames[1].2),
        ],
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("frame 1") && e.contains("not after"), "{e}");
    let mut meta = small_meta();
    meta.intrinsics.width = 65;
    let e = write_recording(&dir, &meta, [(0.0, &frames[0].1, &frames[0].2)])
        .unwrap_err()
        .to_string();
    assert!(e.contains("frame 0") && e.contains("65 x 48"), "{e}");
    let e = write_recording(&dir, &small_meta(), std::iter::empty())
        .unwrap_err()
        .to_string();
    assert!(e.contains("no frames"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn model_perception_refuses_unfit_models_and_frames_without_images() {
    let seg = model("tiny_yolo_seg.onnx");
    let e = ModelPerception::load(&ModelsConfig {
        parcel_class: "box".into(),
        ..models_config()
    })
    .unwrap_err()
    .to_string();
    assert!(
        e.contains(&seg.display().to_string())
            && e.contains(r#"["parcel", "hand"]"#)
            && e.contains(r#""box""#),
        "{e}"
    );
    let e = ModelPerception::load(&ModelsConfig {
        pose: seg.clone(),
        ..models_config()
    })
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("models.pose") && e.contains("YOLO11-pose"),
        "{e}"
    );

    // SlowOnly labels without the paper's three.
    let dir = tmp("labels");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(model("tiny_slowonly.onnx"), dir.join("m.onnx")).unwrap();
    std::fs::write(dir.join("m.txt"), "walking\ncarrying\nsitting\n").unwrap();
    let e = ModelPerception::load(&ModelsConfig {
        slowonly: Some(dir.join("m.onnx")),
        ..models_config()
    })
    .unwrap_err()
    .to_string();
    assert!(
        e.contains(r#"["walking", "carrying", "sitting"]"#)
            && e.contains(r#"["lifting", "repositioning"]"#),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();

    // Only pose: no parcels, hands or action.
    let mut p = ModelPerception::load(&ModelsConfig {
        segmentation: None,
        slowonly: None,
        ..models_config()
    })
    .unwrap();
    assert!(!p.has_segmentation() && p.action_labels().is_none());
    let (intrinsics, wfc) = camera();
    let mut frame = Frame {
        index: 7,
        capture_ns: 0,
        timestamp_s: 0.25,
        intrinsics,
        world_from_camera: wfc,
        colour: None,
        depth: Some(Arc::new(depth_of(0))),
    };
    let e = p.perceive(&frame).unwrap_err();
    assert!(matches!(
        e,
        hrc_pipeline::Error::Stage {
            stage: "perception",
            ..
        }
    ));
    let e = e.to_string();
    assert!(e.contains("frame 7") && e.contains("colour"), "{e}");
    frame.colour = Some(Arc::new(ColourImage {
        width: W,
        height: H,
        rgb: vec![255; (W * H * 3) as usize],
    }));
    let obs = p.perceive(&frame).unwrap();
    assert_eq!(obs.skeleton.as_ref().map(Vec::len), Some(17));
    assert!(obs.parcel.is_none() && obs.parcels.is_empty() && obs.action.is_none());
    assert_eq!(obs.hands, [None, None]);
    frame.depth = None;
    let e = p.perceive(&frame).unwrap_err().to_string();
    assert!(e.contains("frame 7") && e.contains("depth"), "{e}");
}
