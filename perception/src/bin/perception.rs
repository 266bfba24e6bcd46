//! `perception`: run a perception model on images and print JSON.
//!
//! ```text
//! perception segment --model yolo11n-seg.onnx [--conf 0.25] [--iou 0.7] [--retina-masks]
//!     [--annotate OUT.png] IMAGE...
//! perception pose    --model yolo11n-pose.onnx|pose_landmark_full.onnx [--annotate OUT.png] IMAGE...
//! perception hands   --model hand_landmark_full.onnx [--palm palm_detection_full.onnx]
//!     [--annotate OUT.png] IMAGE...
//! perception action  --model slowonly.onnx [--clips N] FRAME...
//! ```
//!
//! One JSON object a line per image (for `action`, one for the clip):
//! detections with class, score, box in original pixels and the mask as
//! COCO RLE (`{"size": [h, w], "counts": "..."}`, the compressed string of
//! pycocotools); keypoints with visibility; action scores. With several
//! images, `--annotate OUT.png` writes `OUT_0.png`, `OUT_1.png`, ...

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand};
use hrc_perception::layout::{HAND_BONES, Layout};
use hrc_perception::mask::MaskWindow;
use hrc_perception::mediapipe::{
    HandLandmarker, Handedness, POSE_INPUT_SIZE, PalmDetector, PoseLandmarker, Roi,
};
use hrc_perception::models::{SlowOnly, Yolo};
use hrc_perception::onnx::{Model, ModelOptions};
use hrc_perception::slowonly::{self, Frame};
use hrc_perception::yolo::{Detection, PostprocessConfig, YoloTask};
use hrc_perception::{Error, ImageView};
use image::{Rgb, RgbImage};
use serde_json::{Value, json};

#[derive(Parser)]
#[command(
    name = "perception",
    version,
    about = "YOLO11, MediaPipe and SlowOnly on images; JSON out"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Args)]
struct Common {
    /// The ONNX model.
    #[arg(long, value_name = "M.onnx")]
    model: PathBuf,
    /// ONNX Runtime intra-op threads (0: its default).
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// Draw the results onto the image(s) and save PNG(s) here.
    #[arg(long, value_name = "OUT.png")]
    annotate: Option<PathBuf>,
    /// PNG or JPEG images.
    #[arg(required = true, value_name = "IMAGE")]
    images: Vec<PathBuf>,
}

#[derive(Subcommand)]
enum Command {
    /// YOLO11-seg (or plain YOLO11 detection): boxes, classes, masks as COCO RLE.
    Segment {
        #[command(flatten)]
        common: Common,
        /// Confidence threshold.
        #[arg(long, default_value_t = 0.25)]
        conf: f32,
        /// NMS IoU threshold.
        #[arg(long, default_value_t = 0.7)]
        iou: f64,
        /// Masks at the original resolution (ultralytics' `retina_masks=True`).
        #[arg(long)]
        retina_masks: bool,
    },
    /// YOLO11-pose (COCO-17 per person) or MediaPipe pose landmark (33 joints, full frame).
    Pose {
        #[command(flatten)]
        common: Common,
        /// Confidence threshold (YOLO11-pose).
        #[arg(long, default_value_t = 0.25)]
        conf: f32,
    },
    /// MediaPipe hand landmarks (21 per hand), in palm-detection regions or the full frame.
    Hands {
        #[command(flatten)]
        common: Common,
        /// The palm detection model; without it the whole image is one hand region.
        #[arg(long, value_name = "PALM.onnx")]
        palm: Option<PathBuf>,
    },
    /// SlowOnly action scores for the clip made of the given frames.
    Action {
        /// The ONNX model (labels: `<stem>.txt` or `labels.txt` next to it).
        #[arg(long, value_name = "M.onnx")]
        model: PathBuf,
        /// ONNX Runtime intra-op threads (0: its default).
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// Clips (views) sampled over the frames, mmaction2's test mode.
        #[arg(long, default_value_t = 1)]
        clips: usize,
        /// The frames, in order (at least one).
        #[arg(required = true, value_name = "FRAME")]
        frames: Vec<PathBuf>,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // The whole chain: wrapped errors keep their cause as the source.
            let mut message = e.to_string();
            let mut source = e.source();
            while let Some(s) = source {
                message.push_str(": ");
                message.push_str(&s.to_string());
                source = s.source();
            }
            let _ = writeln!(std::io::stderr(), "perception: {message}");
            ExitCode::FAILURE
        }
    }
}

type Res<T> = Result<T, Box<dyn std::error::Error>>;

fn emit(v: &Value) -> Res<()> {
    let mut out = std::io::stdout().lock();
    serde_json::to_writer(&mut out, v)?;
    writeln!(out)?;
    Ok(())
}

fn options(threads: usize) -> ModelOptions {
    ModelOptions {
        threads,
        ..ModelOptions::default()
    }
}

fn annotate_path(base: &Path, index: usize, count: usize) -> PathBuf {
    if count == 1 {
        return base.to_owned();
    }
    let stem = base
        .file_stem()
        .map_or_else(String::new, |s| s.to_string_lossy().into_owned());
    let ext = base
        .extension()
        .map_or_else(|| "png".to_owned(), |e| e.to_string_lossy().into_owned());
    base.with_file_name(format!("{stem}_{index}.{ext}"))
}

fn run(cli: Cli) -> Res<()> {
    match cli.command {
        Command::Segment {
            common,
            conf,
            iou,
            retina_masks,
        } => {
            let mut config = PostprocessConfig {
                retina_masks,
                ..PostprocessConfig::default()
            };
            config.nms.conf_threshold = conf;
            config.nms.iou_threshold = iou;
            let yolo = Yolo::load(&common.model, &options(common.threads))?.with_config(config);
            if matches!(yolo.task(), YoloTask::Pose { .. }) {
                return Err("this is a pose model; use `perception pose`".into());
            }
            yolo_images(&yolo, &common)
        }
        Command::Pose { common, conf } => {
            let model = Model::load(&common.model, &options(common.threads))?;
            let mediapipe_input = [1, POSE_INPUT_SIZE as i64, POSE_INPUT_SIZE as i64, 3];
            if model
                .inputs()
                .first()
                .is_some_and(|(_, s)| s.as_slice() == mediapipe_input)
            {
                let model = PoseLandmarker::new(model)?;
                for_images(&common, |path, img, view| {
                    let pose = model.detect(view, &Roi::FULL_FRAME)?;
                    let joints: Vec<Value> = Layout::MediaPipe33
                        .names()
                        .iter()
                        .zip(&pose.landmarks)
                        .zip(&pose.world_m)
                        .map(|((name, l), w)| {
                            json!({"name": name, "x": l.x_px, "y": l.y_px, "z": l.z_px,
                                   "visibility": l.visibility, "presence": l.presence,
                                   "world_m": w})
                        })
                        .collect();
                    let points: Vec<Option<[f32; 2]>> = pose
                        .landmarks
                        .iter()
                        .map(|l| (l.visibility >= 0.5).then_some([l.x_px, l.y_px]))
                        .collect();
                    draw_skeleton(img, &points, Layout::MediaPipe33.bones(), Rgb([0, 255, 0]));
                    Ok(
                        json!({"image": path, "width": view.width(), "height": view.height(),
                              "layout": "mediapipe33", "pose_score": pose.score,
                              "present": pose.is_present(),
                              "keypoints": joints}),
                    )
                })
            } else {
                drop(model);
                let mut config = PostprocessConfig::default();
                config.nms.conf_threshold = conf;
                let yolo = Yolo::load(&common.model, &options(common.threads))?.with_config(config);
                if !matches!(yolo.task(), YoloTask::Pose { .. }) {
                    return Err("not a pose model (YOLO11-pose or MediaPipe pose landmark)".into());
                }
                yolo_images(&yolo, &common)
            }
        }
        Command::Hands { common, palm } => {
            let hands = HandLandmarker::load(&common.model, &options(common.threads))?;
            let palm = palm
                .map(|p| PalmDetector::load(p, &options(common.threads)))
                .transpose()?;
            for_images(&common, |path, img, view| {
                let rois = match &palm {
                    Some(p) => p
                        .detect(view)?
                        .iter()
                        .map(|d| d.hand_roi(view.width(), view.height()))
                        .collect::<Result<Vec<_>, _>>()?,
                    None => vec![Roi::FULL_FRAME],
                };
                let mut out = Vec::new();
                for roi in &rois {
                    let hand = hands.detect(view, roi)?;
                    if !hand.is_present() {
                        continue;
                    }
                    let points: Vec<Option<[f32; 2]>> = hand
                        .landmarks
                        .iter()
                        .map(|l| Some([l.x_px, l.y_px]))
                        .collect();
                    draw_skeleton(img, &points, &HAND_BONES, Rgb([255, 128, 0]));
                    out.push(json!({
                        "presence": hand.presence,
                        "handedness": match hand.handedness { Handedness::Left => "left", Handedness::Right => "right" },
                        "left_probability": hand.left_probability,
                        "keypoints": hand.landmarks.iter().zip(hrc_perception::mediapipe::HAND_NAMES)
                            .map(|(l, n)| json!({"name": n, "x": l.x_px, "y": l.y_px, "z": l.z_px}))
                            .collect::<Vec<_>>(),
                        "world_m": hand.world_m,
                    }));
                }
                Ok(
                    json!({"image": path, "width": view.width(), "height": view.height(), "hands": out}),
                )
            })
        }
        Command::Action {
            model,
            threads,
            clips,
            frames,
        } => {
            let slowonly = SlowOnly::load(&model, &options(threads))?;
            let indices = slowonly::test_mode_indices(frames.len(), clips.max(1));
            let mut cache: Vec<Option<Frame>> = vec![None; frames.len()];
            let mut input = Vec::new();
            for clip in &indices {
                let mut views: Vec<Frame> = Vec::with_capacity(clip.len());
                for &i in clip {
                    let slot = cache.get_mut(i).ok_or("frame index out of range")?;
                    if slot.is_none() {
                        let path = frames.get(i).ok_or("frame index out of range")?;
                        let img = hrc_perception::view::load_rgb(path)?;
                        *slot = Some(slowonly::preprocess_frame(&ImageView::from_rgb_image(
                            &img,
                        )?)?);
                    }
                    views.push(slot.clone().ok_or("frame missing")?);
                }
                input.extend(slowonly::clip_tensor(&views.iter().collect::<Vec<_>>()));
            }
            let result = slowonly.classify(&input, indices.len())?;
            let r = result.first().ok_or("no scores")?;
            let labels = slowonly.labels();
            let scores: serde_json::Map<String, Value> = labels
                .iter()
                .zip(&r.scores)
                .map(|(l, s)| (l.clone(), json!(s)))
                .collect();
            emit(&json!({
                "frames": frames.len(),
                "clips": indices.len(),
                "frame_indices": indices,
                "best": labels.get(r.best),
                "scores": scores,
            }))
        }
    }
}

/// Loads each image, calls `f`, prints its JSON and saves the annotation.
fn for_images(
    common: &Common,
    mut f: impl FnMut(&str, &mut RgbImage, &ImageView<'_>) -> Result<Value, Error>,
) -> Res<()> {
    let count = common.images.len();
    for (k, path) in common.images.iter().enumerate() {
        let img = hrc_perception::view::load_rgb(path)?;
        let mut canvas = img.clone();
        let view = ImageView::from_rgb_image(&img)?;
        let v = f(&path.display().to_string(), &mut canvas, &view)?;
        emit(&v)?;
        if let Some(base) = &common.annotate {
            let out = annotate_path(base, k, count);
            canvas
                .save(&out)
                .map_err(|e| format!("{}: {e}", out.display()))?;
        }
    }
    Ok(())
}

fn yolo_images(yolo: &Yolo, common: &Common) -> Res<()> {
    for_images(common, |path, canvas, view| {
        let dets = yolo.predict(std::slice::from_ref(view))?;
        let dets = dets.into_iter().next().unwrap_or_default();
        for d in &dets {
            draw_detection(canvas, d, yolo.task());
        }
        Ok(json!({
            "image": path,
            "width": view.width(),
            "height": view.height(),
            "detections": dets.iter().map(|d| detection_json(d, yolo.names())).collect::<Vec<_>>(),
        }))
    })
}

fn detection_json(d: &Detection, names: &[String]) -> Value {
    let mut v = json!({
        "class_id": d.class,
        "class": names.get(d.class),
        "score": d.score,
        "box_xyxy": d.xyxy,
    });
    if let (Some(m), Some(obj)) = (&d.mask, v.as_object_mut()) {
        obj.insert("mask".into(), mask_json(m));
        obj.insert("area".into(), json!(m.area()));
    }
    if !d.keypoints.is_empty()
        && let Some(obj) = v.as_object_mut()
    {
        let names = Layout::Coco17.names();
        let kps: Vec<Value> = d
            .keypoints
            .iter()
            .enumerate()
            .map(|(i, k)| {
                json!({"name": names.get(i), "x": k.xy[0], "y": k.xy[1], "visibility": k.visibility})
            })
            .collect();
        obj.insert("keypoints".into(), json!(kps));
    }
    v
}

fn mask_json(m: &MaskWindow) -> Value {
    let rle = m.to_rle();
    json!({"size": [rle.height, rle.width], "counts": rle.to_compressed()})
}

const PALETTE: [[u8; 3]; 8] = [
    [255, 56, 56],
    [56, 56, 255],
    [72, 249, 10],
    [255, 178, 29],
    [207, 210, 49],
    [146, 204, 23],
    [61, 219, 134],
    [255, 55, 199],
];

fn colour(class: usize) -> Rgb<u8> {
    Rgb(PALETTE
        .get(class % PALETTE.len())
        .copied()
        .unwrap_or([255, 0, 0]))
}

fn draw_detection(canvas: &mut RgbImage, d: &Detection, task: YoloTask) {
    let c = colour(d.class);
    if let Some(m) = &d.mask {
        for (x, y, px) in canvas.enumerate_pixels_mut() {
            if m.get(x as usize, y as usize) {
                for (p, q) in px.0.iter_mut().zip(c.0) {
                    *p = ((u16::from(*p) + u16::from(q)) / 2) as u8;
                }
            }
        }
    }
    let [x1, y1, x2, y2] = d.xyxy;
    let (w, h) = ((x2 - x1).round().max(1.0), (y2 - y1).round().max(1.0));
    for inset in 0..2i32 {
        let r = imageproc::rect::Rect::at(x1.round() as i32 + inset, y1.round() as i32 + inset)
            .of_size(
                (w as i32 - 2 * inset).max(1) as u32,
                (h as i32 - 2 * inset).max(1) as u32,
            );
        imageproc::drawing::draw_hollow_rect_mut(canvas, r, c);
    }
    if let YoloTask::Pose { .. } = task {
        let points: Vec<Option<[f32; 2]>> = d
            .keypoints
            .iter()
            .map(|k| (k.visibility.unwrap_or(1.0) >= 0.5).then_some(k.xy))
            .collect();
        draw_skeleton(canvas, &points, Layout::Coco17.bones(), Rgb([0, 255, 0]));
    }
}

fn draw_skeleton(
    canvas: &mut RgbImage,
    points: &[Option<[f32; 2]>],
    bones: &[(usize, usize)],
    c: Rgb<u8>,
) {
    for &(a, b) in bones {
        if let (Some(Some(p)), Some(Some(q))) = (points.get(a), points.get(b)) {
            imageproc::drawing::draw_line_segment_mut(canvas, (p[0], p[1]), (q[0], q[1]), c);
        }
    }
    for p in points.iter().flatten() {
        imageproc::drawing::draw_filled_circle_mut(
            canvas,
            (p[0].round() as i32, p[1].round() as i32),
            3,
            Rgb([255, 255, 255]),
        );
    }
}
