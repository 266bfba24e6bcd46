//! Perception of real frames with ONNX models (feature `onnx`): [`ModelPerception`] turns a
//! frame's colour and aligned depth into an [`Observation`] (`crate::launch` runs it on a
//! recorded session, `docs/recording.md`).
//!
//! - **Skeleton** (`models.pose`, required): a YOLO11-pose model (COCO-17 keypoints). On
//!   each frame the highest-score person is taken; its keypoints are lifted to 3D with
//!   [`hrc_perception::lift::Lifter`] (a robust median of the depth in a 7 x 7 window) and
//!   the camera's intrinsics, then moved to the world with the frame's `world_from_camera`.
//!   A keypoint whose score is below `models.min_score`, or without depth around it, is
//!   [`Keypoint::MISSING`]; the others carry their score as confidence. The layout is
//!   [`Layout::Coco17`].
//! - **Parcels and hands** (`models.segmentation`, optional): a YOLO11-seg model whose
//!   classes include `models.parcel_class` and `models.hand_class`. Every parcel becomes a
//!   [`ParcelDetection`] (full-size mask, 255 inside; `held` when its box overlaps a hand's
//!   box). A body's position is the world point of the median valid depth in a 15 x 15
//!   window around its mask's centroid (inside the mask; the box centre for a hand without
//!   a mask). The parcel nearest the hands (the detected hands, else the skeleton's wrists,
//!   else the highest score) is [`Observation::parcel`]; its orientation is a yaw about the
//!   world z axis from the principal axis of its mask's deprojected points on the floor
//!   plane (roll and pitch are not measured: they are 0), and its angular rate is the finite
//!   difference of that yaw over the frame time (a rate about the body z axis, which is the
//!   world z axis here). Each hand detection is assigned to the nearer of the skeleton's
//!   left and right wrists in the image (the nearest hand per side is kept; without wrists
//!   no hand is reported, as left and right cannot be told); hand orientations are not
//!   measured (identity) and their rates are 0.
//! - **Action** (`models.slowonly`, optional): a SlowOnly model whose labels include
//!   `lifting`, `carrying` and `repositioning`. Every fourth camera frame is preprocessed
//!   into the clip sampler ([`hrc_perception::slowonly::ClipSampler`]; after a dropped frame
//!   the next one is taken), and each time a clip of 8 is complete it is classified; the
//!   last scores are repeated on the frames between clips ([`Observation::action`] is
//!   `None` before the first clip).
//!
//! Detections below `models.min_score` are dropped (it is also the models' NMS confidence
//! threshold); scores are clamped to 0-1. YOLO coordinates (pixel `i` spans `[i, i + 1)`)
//! are moved by half a pixel to the intrinsics' convention (pixel centres at integers)
//! before lifting.

use std::path::Path;
use std::sync::Arc;

use nalgebra::{Isometry3, Point3};

use hrc_owas::{Keypoint, Layout};
use hrc_perception::lift::{self, Keypoint2d, Lifter, SampleConfig};
use hrc_perception::mask::MaskWindow;
use hrc_perception::models::{SlowOnly, Yolo};
use hrc_perception::onnx::ModelOptions;
use hrc_perception::slowonly::{ClipSampler, FRAME_INTERVAL, PAPER_LABELS, preprocess_frame};
use hrc_perception::yolo::{Detection, NmsConfig, PostprocessConfig, YoloTask};
use hrc_perception::{DepthView, ImageView};
use hrc_ukf::tracker::BodyPose;
use hrc_volumetric::Intrinsics;

use crate::config::ModelsConfig;
use crate::error::{Error, Result};
use crate::frame::{DepthFrame, Frame};
use crate::observation::{
    LabelledActionScores, MeasuredPose, Observation, ParcelDetection, Perception,
};

/// COCO-17 indices of the wrists.
const LEFT_WRIST: usize = 9;
const RIGHT_WRIST: usize = 10;
/// Half-size of the window whose median depth places a parcel or a hand, pixels.
const BODY_RADIUS_PX: i64 = 7;
/// Fewest valid depth pixels in that window.
const BODY_MIN_SAMPLES: usize = 5;
/// Mask points farther than this in depth from the centroid's are not the parcel, metres.
const AXIS_DEPTH_BAND_M: f64 = 0.3;
/// At most about this many mask points enter the principal axis.
const AXIS_MAX_POINTS: usize = 4096;
/// The tracked parcel of the previous frame is the same parcel when it was at most this far
/// and this long ago (the yaw is then continued and differenced).
const SAME_PARCEL_M: f64 = 0.5;
const SAME_PARCEL_S: f64 = 0.5;

#[derive(Debug)]
struct Segmenter {
    yolo: Yolo,
    parcel: usize,
    hand: usize,
}

#[derive(Debug)]
struct ActionModel {
    model: SlowOnly,
    path: String,
    labels: Arc<[String]>,
    sampler: ClipSampler,
    next_sample: u64,
    last: Option<LabelledActionScores>,
}

#[derive(Debug, Clone, Copy)]
struct ParcelTrack {
    timestamp_s: f64,
    position_m: [f64; 3],
    yaw: f64,
}

/// The model stack on real frames: YOLO11-pose for the skeleton, optionally YOLO11-seg for
/// parcels and hands and SlowOnly for the action (see the module docs for what each gives).
#[derive(Debug)]
pub struct ModelPerception {
    pose: Yolo,
    pose_path: String,
    segmenter: Option<Segmenter>,
    seg_path: String,
    action: Option<ActionModel>,
    min_score: f64,
    lifter: Option<(Intrinsics, Lifter)>,
    last_parcel: Option<ParcelTrack>,
}

fn config_err(name: &str, message: String) -> Error {
    Error::Config {
        name: name.to_owned(),
        message,
    }
}

impl ModelPerception {
    /// Loads the models of `config` with `config.threads` ONNX Runtime threads each. Fails
    /// when the pose model is not a 17-keypoint pose model, when the
    /// segmentation model is not a segmentation model or lacks `parcel_class` or
    /// `hand_class` (the error lists its classes), or when the SlowOnly labels lack
    /// `lifting`, `carrying` or `repositioning` (the error lists them).
    pub fn load(config: &ModelsConfig) -> Result<Self> {
        if !(config.min_score.is_finite() && (0.0..=1.0).contains(&config.min_score)) {
            return Err(config_err(
                "models.min_score",
                format!("{}: must be in [0, 1]", config.min_score),
            ));
        }
        let options = ModelOptions {
            threads: config.threads,
            ..ModelOptions::default()
        };
        let post = PostprocessConfig {
            nms: NmsConfig {
                conf_threshold: config.min_score as f32,
                ..NmsConfig::default()
            },
            ..PostprocessConfig::default()
        };
        let pose_file = config.pose.as_path();
        let pose_path = pose_file.display().to_string();
        let pose = Yolo::load(pose_file, &options)?.with_config(post.clone());
        match pose.task() {
            YoloTask::Pose { keypoints: 17, .. } => {}
            other => {
                return Err(config_err(
                    "models.pose",
                    format!(
                        "{pose_path} is a {other:?} model; a YOLO11-pose model with the 17 COCO \
                         keypoints is needed"
                    ),
                ));
            }
        }
        let (segmenter, seg_path) = match config.segmentation.as_deref() {
            Some(file) => {
                let s = load_segmenter(file, config, &options, post)?;
                (Some(s), file.display().to_string())
            }
            None => (None, String::new()),
        };
        let action = match config.slowonly.as_deref() {
            Some(file) => Some(load_action(file, &options)?),
            None => None,
        };
        Ok(Self {
            pose,
            pose_path,
            segmenter,
            seg_path,
            action,
            min_score: config.min_score,
            lifter: None,
            last_parcel: None,
        })
    }

    /// The SlowOnly labels, when an action model is loaded.
    pub fn action_labels(&self) -> Option<&[String]> {
        self.action.as_ref().map(|a| &*a.labels)
    }

    /// Whether a segmentation model is loaded.
    pub fn has_segmentation(&self) -> bool {
        self.segmenter.is_some()
    }

    fn lifter(&mut self, intrinsics: &Intrinsics) -> Result<&mut Lifter> {
        let fresh = !matches!(&self.lifter, Some((i, _)) if i == intrinsics);
        if fresh {
            let l = Lifter::new(
                to_lift_intrinsics(intrinsics),
                SampleConfig::default(),
                None,
            )?;
            self.lifter = Some((*intrinsics, l));
        }
        match &mut self.lifter {
            Some((_, l)) => Ok(l),
            None => Err(Error::Stage {
                stage: "perception",
                message: "the keypoint lifter was not created".into(),
            }),
        }
    }
}

fn load_segmenter(
    file: &Path,
    config: &ModelsConfig,
    options: &ModelOptions,
    post: PostprocessConfig,
) -> Result<Segmenter> {
    let path = file.display().to_string();
    let yolo = Yolo::load(file, options)?.with_config(post);
    if yolo.task() != YoloTask::Segment {
        return Err(config_err(
            "models.segmentation",
            format!(
                "{path} is a {:?} model; a YOLO11-seg model is needed",
                yolo.task()
            ),
        ));
    }
    let find = |class: &str| yolo.names().iter().position(|n| n == class);
    let (Some(parcel), Some(hand)) = (find(&config.parcel_class), find(&config.hand_class)) else {
        return Err(config_err(
            "models.segmentation",
            format!(
                "{path} has the classes {:?}, which lack {} (models.parcel_class = {:?}, \
                 models.hand_class = {:?})",
                yolo.names(),
                [&config.parcel_class, &config.hand_class]
                    .iter()
                    .filter(|c| find(c).is_none())
                    .map(|c| format!("{c:?}"))
                    .collect::<Vec<_>>()
                    .join(" and "),
                config.parcel_class,
                config.hand_class
            ),
        ));
    };
    Ok(Segmenter { yolo, parcel, hand })
}

fn load_action(file: &Path, options: &ModelOptions) -> Result<ActionModel> {
    let path = file.display().to_string();
    let model = SlowOnly::load(file, options)?;
    let missing: Vec<&str> = PAPER_LABELS
        .iter()
        .copied()
        .filter(|l| !model.labels().iter().any(|m| m == l))
        .collect();
    if !missing.is_empty() {
        return Err(config_err(
            "models.slowonly",
            format!(
                "{path} has the labels {:?}, which lack {:?}; the action stage needs lifting, \
                 carrying and repositioning",
                model.labels(),
                missing
            ),
        ));
    }
    let labels: Arc<[String]> = model.labels().to_vec().into();
    Ok(ActionModel {
        model,
        path,
        labels,
        sampler: ClipSampler::new(),
        next_sample: 0,
        last: None,
    })
}

fn to_lift_intrinsics(i: &Intrinsics) -> lift::Intrinsics {
    lift::Intrinsics {
        width: i.width,
        height: i.height,
        ppx: i.ppx,
        ppy: i.ppy,
        fx: i.fx,
        fy: i.fy,
        model: match i.model {
            hrc_volumetric::Distortion::None => lift::Distortion::None,
            hrc_volumetric::Distortion::BrownConrady => lift::Distortion::BrownConrady,
            hrc_volumetric::Distortion::InverseBrownConrady => {
                lift::Distortion::InverseBrownConrady
            }
        },
        coeffs: i.coeffs,
    }
}

fn world_point(world_from_camera: &Isometry3<f64>, p: [f32; 3]) -> [f64; 3] {
    let [x, y, z] = p.map(f64::from);
    (world_from_camera * Point3::new(x, y, z)).coords.into()
}

fn clamp01(v: f32) -> f64 {
    f64::from(v).clamp(0.0, 1.0)
}

fn overlaps(a: &[f32; 4], b: &[f32; 4]) -> bool {
    a[0].max(b[0]) < a[2].min(b[2]) && a[1].max(b[1]) < a[3].min(b[3])
}

/// A detection's image centre in the intrinsics' pixel convention: its mask's centroid, else
/// its box's centre.
fn centre_px(d: &Detection) -> [f64; 2] {
    if let Some(m) = d.mask.as_ref().filter(|m| m.area() > 0) {
        let (mut sx, mut sy, mut n) = (0.0f64, 0.0f64, 0.0f64);
        for (x, y) in window_pixels(m, 1) {
            sx += x as f64;
            sy += y as f64;
            n += 1.0;
        }
        if n > 0.0 {
            return [sx / n, sy / n];
        }
    }
    let [x1, y1, x2, y2] = d.xyxy.map(f64::from);
    [0.5 * (x1 + x2) - 0.5, 0.5 * (y1 + y2) - 0.5]
}

/// The set pixels of a mask window (image coordinates), every `step`-th row and column.
fn window_pixels(m: &MaskWindow, step: usize) -> impl Iterator<Item = (usize, usize)> + '_ {
    let w = m.mask.width.max(1);
    let step = step.max(1);
    m.mask
        .data
        .chunks_exact(w)
        .enumerate()
        .step_by(step)
        .flat_map(move |(dy, row)| {
            row.iter()
                .enumerate()
                .step_by(step)
                .filter(|(_, v)| **v != 0)
                .map(move |(dx, _)| (m.x0 + dx, m.y0 + dy))
        })
}

/// The median valid z16 value in the window around `centre` (restricted to the mask when
/// there is one), metres.
fn median_depth_m(depth: &DepthFrame, mask: Option<&MaskWindow>, centre: [f64; 2]) -> Option<f64> {
    let (cx, cy) = (centre[0].round() as i64, centre[1].round() as i64);
    let (w, h) = (i64::from(depth.width), i64::from(depth.height));
    let mut v: Vec<u16> = Vec::with_capacity(((2 * BODY_RADIUS_PX + 1).pow(2)) as usize);
    for y in (cy - BODY_RADIUS_PX).max(0)..=(cy + BODY_RADIUS_PX).min(h - 1) {
        for x in (cx - BODY_RADIUS_PX).max(0)..=(cx + BODY_RADIUS_PX).min(w - 1) {
            let (xu, yu) = (x as usize, y as usize);
            if mask.is_some_and(|m| !m.get(xu, yu)) {
                continue;
            }
            let z = depth
                .depth_z16
                .get(yu * depth.width as usize + xu)
                .copied()
                .unwrap_or(0);
            if z > 0 {
                v.push(z);
            }
        }
    }
    if v.len() < BODY_MIN_SAMPLES {
        return None;
    }
    v.sort_unstable();
    let n = v.len();
    let hi = f64::from(*v.get(n / 2)?);
    let med = if n % 2 == 1 {
        hi
    } else {
        0.5 * (f64::from(*v.get(n / 2 - 1)?) + hi)
    };
    Some(med * depth.depth_scale_m)
}

/// The world position of a detection: the median depth around its centre, deprojected.
fn body_position(
    d: &Detection,
    depth: &DepthFrame,
    intrinsics: &Intrinsics,
    world_from_camera: &Isometry3<f64>,
) -> Option<([f64; 3], f64)> {
    let [x1, y1, x2, y2] = d.xyxy;
    if !(x2 > x1 && y2 > y1) {
        // A box collapsed on the image border shows nothing to measure.
        return None;
    }
    let c = centre_px(d);
    let mask = d.mask.as_ref().filter(|m| m.area() > 0);
    let z = median_depth_m(depth, mask, c)?;
    let p = intrinsics.deproject([c[0] as f32, c[1] as f32], z as f32);
    let w = world_point(world_from_camera, p);
    w.iter().all(|v| v.is_finite()).then_some((w, z))
}

/// The yaw (about world z) of the principal axis of the mask's deprojected points on the
/// floor plane, in (-pi/2, pi/2]; `None` with too few points.
fn principal_yaw(
    m: &MaskWindow,
    depth: &DepthFrame,
    intrinsics: &Intrinsics,
    world_from_camera: &Isometry3<f64>,
    centre_depth_m: f64,
) -> Option<f64> {
    let step = ((m.area() as f64 / AXIS_MAX_POINTS as f64).sqrt().ceil() as usize).max(1);
    let (mut n, mut sx, mut sy, mut sxx, mut syy, mut sxy) = (0.0f64, 0.0, 0.0, 0.0, 0.0, 0.0);
    for (x, y) in window_pixels(m, step) {
        let z = depth
            .depth_z16
            .get(y * depth.width as usize + x)
            .copied()
            .unwrap_or(0);
        if z == 0 {
            continue;
        }
        let zm = f64::from(z) * depth.depth_scale_m;
        if (zm - centre_depth_m).abs() > AXIS_DEPTH_BAND_M {
            continue;
        }
        let p = intrinsics.deproject([x as f32, y as f32], zm as f32);
        let [px, py, _] = world_point(world_from_camera, p);
        n += 1.0;
        sx += px;
        sy += py;
        sxx += px * px;
        syy += py * py;
        sxy += px * py;
    }
    if n < 10.0 {
        return None;
    }
    let (mx, my) = (sx / n, sy / n);
    let cxx = sxx / n - mx * mx;
    let cyy = syy / n - my * my;
    let cxy = sxy / n - mx * my;
    let yaw = 0.5 * (2.0 * cxy).atan2(cxx - cyy);
    yaw.is_finite().then_some(yaw)
}

/// `yaw + k pi` closest to `reference` (the principal axis has no direction).
fn unwrap_axis(yaw: f64, reference: f64) -> f64 {
    let k = ((reference - yaw) / std::f64::consts::PI).round();
    yaw + k * std::f64::consts::PI
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

fn perceive_err(frame: &Frame, what: impl Into<String>, source: hrc_perception::Error) -> Error {
    Error::Perceive {
        frame: frame.index,
        timestamp_s: frame.timestamp_s,
        what: what.into(),
        source: Box::new(source),
    }
}

fn stage_err(frame: &Frame, message: String) -> Error {
    Error::Stage {
        stage: "perception",
        message: format!(
            "frame {} (t = {} s): {message}",
            frame.index, frame.timestamp_s
        ),
    }
}

impl Perception for ModelPerception {
    fn name(&self) -> String {
        let mut parts = vec![format!("pose {}", file_name(&self.pose_path))];
        if self.segmenter.is_some() {
            parts.push(format!("seg {}", file_name(&self.seg_path)));
        }
        if let Some(a) = &self.action {
            parts.push(format!("slowonly {}", file_name(&a.path)));
        }
        format!("models ({})", parts.join(", "))
    }

    fn perceive(&mut self, frame: &Frame) -> Result<Observation> {
        let colour = frame.colour.as_deref().ok_or_else(|| {
            stage_err(
                frame,
                "no colour image: model perception needs colour and aligned depth (a recording \
                 source)"
                    .into(),
            )
        })?;
        let depth = frame.depth.as_deref().ok_or_else(|| {
            stage_err(
                frame,
                "no depth image: model perception needs colour and aligned depth (a recording \
                 source)"
                    .into(),
            )
        })?;
        let intr = frame.intrinsics;
        let (w, h) = (intr.width, intr.height);
        if (colour.width, colour.height) != (w, h) || (depth.width, depth.height) != (w, h) {
            return Err(stage_err(
                frame,
                format!(
                    "colour {} x {}, depth {} x {}, intrinsics {w} x {h}: they must agree",
                    colour.width, colour.height, depth.width, depth.height
                ),
            ));
        }
        let (wu, hu) = (w as usize, h as usize);
        let view = ImageView::rgb(&colour.rgb, wu, hu)
            .map_err(|e| perceive_err(frame, "colour image", e))?;
        let depth_view = DepthView::new(&depth.depth_z16, wu, hu, wu, depth.depth_scale_m as f32)
            .map_err(|e| perceive_err(frame, "depth image", e))?;
        let skeleton = self.skeleton(frame, view, &depth_view)?;
        let (joints, wrists) = match &skeleton {
            Some((j, w)) => (Some(j.as_slice()), *w),
            None => (None, [None, None]),
        };
        let (parcel, hands, parcels) = self.segment(frame, view, depth, joints, wrists)?;
        let action = self.action(frame, view)?;
        Ok(Observation {
            skeleton: skeleton.map(|(joints, _)| joints),
            layout: Layout::Coco17,
            parcel,
            hands,
            parcels,
            action,
        })
    }
}

/// The left and right wrists in the image (pixel centres at integers), when scored.
type Wrists = [Option<[f64; 2]>; 2];

/// The tracked parcel, the hands and every parcel detection of a frame.
type Segmented = (
    Option<MeasuredPose>,
    [Option<MeasuredPose>; 2],
    Vec<ParcelDetection>,
);

impl ModelPerception {
    /// The best person's joints in the world and its wrists in the image (pixel centres at
    /// integers), `None` without a person.
    fn skeleton(
        &mut self,
        frame: &Frame,
        view: ImageView<'_>,
        depth_view: &DepthView<'_>,
    ) -> Result<Option<(Vec<Keypoint>, Wrists)>> {
        let min_score = self.min_score;
        let people = self
            .pose
            .predict(&[view])
            .map_err(|e| perceive_err(frame, format!("pose model {}", self.pose_path), e))?;
        let Some(person) = people
            .first()
            .into_iter()
            .flatten()
            .filter(|d| f64::from(d.score) >= min_score)
            .max_by(|a, b| a.score.total_cmp(&b.score))
        else {
            return Ok(None);
        };
        let kps: Vec<Option<Keypoint2d>> = person
            .keypoints
            .iter()
            .map(|k| {
                let [x, y] = k.xy;
                Some(Keypoint2d {
                    x: x - 0.5,
                    y: y - 0.5,
                    confidence: k.visibility.unwrap_or(person.score),
                })
            })
            .collect();
        let mut wrists: Wrists = [None, None];
        for (slot, i) in wrists.iter_mut().zip([LEFT_WRIST, RIGHT_WRIST]) {
            *slot = kps.get(i).copied().flatten().and_then(|k| {
                (f64::from(k.confidence) >= min_score).then_some([f64::from(k.x), f64::from(k.y)])
            });
        }
        let lifted = self
            .lifter(&frame.intrinsics)?
            .lift(&kps, depth_view, None, min_score as f32)
            .map_err(|e| perceive_err(frame, "lifting keypoints", e))?;
        let wfc = frame.world_from_camera;
        let joints = lifted
            .iter()
            .zip(&kps)
            .map(|(j, k)| match (j.camera_m(), k) {
                (Some(c), Some(k)) => {
                    Keypoint::with_confidence(world_point(&wfc, c), clamp01(k.confidence))
                }
                _ => Keypoint::MISSING,
            })
            .collect();
        Ok(Some((joints, wrists)))
    }

    /// Parcels and hands from the segmentation model (nothing without one).
    fn segment(
        &mut self,
        frame: &Frame,
        view: ImageView<'_>,
        depth: &DepthFrame,
        skeleton: Option<&[Keypoint]>,
        wrists: Wrists,
    ) -> Result<Segmented> {
        let mut hands: [Option<MeasuredPose>; 2] = [None, None];
        let mut parcels = Vec::new();
        let Some(seg) = &self.segmenter else {
            return Ok((None, hands, parcels));
        };
        let min_score = self.min_score;
        let intr = frame.intrinsics;
        let wfc = frame.world_from_camera;
        let (w, h) = (intr.width, intr.height);
        let dets = seg
            .yolo
            .predict(&[view])
            .map_err(|e| perceive_err(frame, format!("segmentation model {}", self.seg_path), e))?;
        let dets: Vec<&Detection> = dets
            .first()
            .into_iter()
            .flatten()
            .filter(|d| f64::from(d.score) >= min_score)
            .collect();
        let hand_dets: Vec<&Detection> = dets
            .iter()
            .copied()
            .filter(|d| d.class == seg.hand)
            .collect();
        // Each hand to the nearer wrist; the nearest hand per side.
        let mut best: [Option<(f64, &Detection)>; 2] = [None, None];
        for d in &hand_dets {
            let c = centre_px(d);
            let side = wrists
                .iter()
                .enumerate()
                .filter_map(|(s, w)| {
                    w.map(|w| (s, ((w[0] - c[0]).powi(2) + (w[1] - c[1]).powi(2)).sqrt()))
                })
                .min_by(|a, b| a.1.total_cmp(&b.1));
            if let Some((s, dd)) = side
                && let Some(slot) = best.get_mut(s)
                && slot.is_none_or(|(bd, _)| dd < bd)
            {
                *slot = Some((dd, d));
            }
        }
        for (slot, b) in hands.iter_mut().zip(best) {
            if let Some((_, d)) = b
                && let Some((p, _)) = body_position(d, depth, &intr, &wfc)
            {
                *slot = Some(MeasuredPose {
                    pose: BodyPose {
                        position_m: p,
                        orientation: [1.0, 0.0, 0.0, 0.0],
                    },
                    rate_radps: [0.0; 3],
                    score: clamp01(d.score),
                });
            }
        }
        let mut candidates: Vec<(&Detection, [f64; 3], f64)> = Vec::new();
        for d in dets.iter().copied().filter(|d| d.class == seg.parcel) {
            let held = hand_dets.iter().any(|hd| overlaps(&d.xyxy, &hd.xyxy));
            parcels.push(ParcelDetection {
                score: clamp01(d.score),
                xyxy: d.xyxy.map(f64::from),
                // Perception's dense mask at the frame's size (an empty one is no mask).
                mask: d
                    .mask
                    .as_ref()
                    .filter(|m| m.area() > 0 && m.image_size() == [w as usize, h as usize])
                    .map(|m| Arc::new(m.to_full())),
                held,
            });
            if let Some((p, z)) = body_position(d, depth, &intr, &wfc) {
                candidates.push((d, p, z));
            }
        }
        // The parcel nearest the hands, else the wrists, else the highest score.
        let mut hand_points: Vec<[f64; 3]> =
            hands.iter().flatten().map(|m| m.pose.position_m).collect();
        if hand_points.is_empty()
            && let Some(s) = skeleton
        {
            hand_points = [LEFT_WRIST, RIGHT_WRIST]
                .iter()
                .filter_map(|&i| s.get(i).and_then(|k| k.valid_position(min_score)))
                .collect();
        }
        let chosen = if hand_points.is_empty() {
            candidates
                .iter()
                .max_by(|a, b| a.0.score.total_cmp(&b.0.score))
        } else {
            let near = |p: [f64; 3]| {
                hand_points
                    .iter()
                    .map(|h| dist(*h, p))
                    .fold(f64::INFINITY, f64::min)
            };
            candidates
                .iter()
                .min_by(|a, b| near(a.1).total_cmp(&near(b.1)))
        };
        let Some(&(d, p, z)) = chosen else {
            return Ok((None, hands, parcels));
        };
        let t = frame.timestamp_s;
        let previous = self.last_parcel.filter(|l| {
            t > l.timestamp_s
                && t - l.timestamp_s <= SAME_PARCEL_S
                && dist(l.position_m, p) <= SAME_PARCEL_M
        });
        let measured = d
            .mask
            .as_ref()
            .filter(|m| m.area() > 0)
            .and_then(|m| principal_yaw(m, depth, &intr, &wfc, z));
        let (yaw, rate) = match (measured, previous) {
            (Some(y), Some(l)) => {
                let y = unwrap_axis(y, l.yaw);
                (y, (y - l.yaw) / (t - l.timestamp_s))
            }
            (Some(y), None) => (y, 0.0),
            (None, Some(l)) => (l.yaw, 0.0),
            (None, None) => (0.0, 0.0),
        };
        self.last_parcel = Some(ParcelTrack {
            timestamp_s: t,
            position_m: p,
            yaw,
        });
        let half = 0.5 * yaw;
        let parcel = MeasuredPose {
            pose: BodyPose {
                position_m: p,
                orientation: [half.cos(), 0.0, 0.0, half.sin()],
            },
            rate_radps: [0.0, 0.0, rate],
            score: clamp01(d.score),
        };
        Ok((Some(parcel), hands, parcels))
    }

    /// The SlowOnly scores: a new clip's on every fourth frame once 8 are sampled, else the
    /// last clip's (nothing without a model).
    fn action(
        &mut self,
        frame: &Frame,
        view: ImageView<'_>,
    ) -> Result<Option<LabelledActionScores>> {
        let Some(a) = &mut self.action else {
            return Ok(None);
        };
        if frame.index >= a.next_sample {
            let interval = FRAME_INTERVAL as u64;
            a.next_sample = (frame.index / interval + 1) * interval;
            let f = preprocess_frame(&view)
                .map_err(|e| perceive_err(frame, "SlowOnly preprocessing", e))?;
            if a.sampler.push(f)
                && let Some(clip) = a.sampler.clip()
            {
                let scores = a
                    .model
                    .classify(&clip, 1)
                    .map_err(|e| perceive_err(frame, format!("SlowOnly model {}", a.path), e))?;
                let s = scores.into_iter().next().ok_or_else(|| {
                    stage_err(frame, format!("SlowOnly model {} gave no scores", a.path))
                })?;
                a.last = Some(LabelledActionScores {
                    labels: Arc::clone(&a.labels),
                    scores: s.scores.into_iter().map(f64::from).collect(),
                });
            }
        }
        Ok(a.last.clone())
    }
}

fn file_name(path: &str) -> String {
    Path::new(path)
        .file_name()
        .map_or_else(|| path.to_owned(), |n| n.to_string_lossy().into_owned())
}
