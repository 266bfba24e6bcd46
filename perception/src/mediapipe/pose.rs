//! `pose_landmark_full`'s outputs: `TensorsToLandmarksCalculator`,
//! `RefineLandmarksFromHeatmapCalculator`, `LandmarkLetterboxRemoval`,
//! `LandmarkProjection`, `WorldLandmarkProjection` and `pose_landmarks_to_roi`.

use std::f64::consts::FRAC_PI_2;

use crate::error::{Error, Result};
use crate::layout::Layout;
use crate::lift::Keypoint2d;

use super::{Landmark, RectTransform, Roi, TensorRoi, at, expect_len, sigmoid};

/// Landmarks in the model's output: 33 body joints, 2 auxiliary (ROI) points
/// and 4 unused.
pub const POSE_NUM_LANDMARKS: usize = 39;
/// Body landmarks ([`Layout::MediaPipe33`]).
pub const POSE_NUM_BODY: usize = 33;
/// The auxiliary landmarks: 33 (the hips' centre, the next ROI's centre) and
/// 34 (the point whose direction and distance give the ROI's rotation and
/// size).
pub const POSE_AUXILIARY: [usize; 2] = [33, 34];
/// `RefineLandmarksFromHeatmapCalculator`'s `kernel_size` in the pose graph.
pub const POSE_HEATMAP_KERNEL: usize = 7;
/// `RefineLandmarksFromHeatmapCalculator`'s `min_confidence_to_refine` (the
/// proto default, unset in the graph).
pub const POSE_HEATMAP_MIN_CONFIDENCE: f32 = 0.5;
/// `pose_landmarks_to_roi`'s `RectTransformation` scale.
pub const POSE_ROI_SCALE: f64 = 1.25;
/// The pose graph's `ThresholdingCalculator` on the pose score: below it the
/// pose is lost and tracking must restart from a detector box.
pub const POSE_PRESENCE_THRESHOLD: f32 = 0.5;

/// Values per landmark in `Identity`: x, y, z, visibility logit, presence logit.
const POSE_DIMS: usize = 5;

/// `pose_landmark_full`'s raw outputs for one ROI.
#[derive(Clone, Copy, Debug)]
pub struct PoseRawOutputs<'a> {
    /// `Identity` `[1, 195]`: 39 x (x, y, z in tensor pixels, visibility
    /// logit, presence logit).
    pub landmarks: &'a [f32],
    /// `Identity_1` `[1, 1]`: the pose score (already a probability).
    pub score: f32,
    /// `Identity_3` `[1, 64, 64, 39]`: heatmap logits, row-major HWC.
    pub heatmap: &'a [f32],
    /// The heatmap's height and width (64, 64).
    pub heatmap_hw: [usize; 2],
    /// `Identity_4` `[1, 117]`: 39 x (x, y, z) world landmarks, metres.
    pub world: &'a [f32],
}

/// What the heatmap refinement did to one landmark.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HeatmapRefinement {
    /// The heatmap column of the landmark (truncated toward zero).
    pub col: i64,
    /// The heatmap row.
    pub row: i64,
    /// The highest confidence in the window; `None` when the landmark was
    /// outside the map and no window was read.
    pub max_confidence: Option<f32>,
    /// Whether the landmark moved to the window's confidence-weighted mean.
    pub refined: bool,
}

/// One pose: 33 landmarks, their world coordinates, the score and the ROI for
/// the next frame.
#[derive(Clone, Debug, PartialEq)]
pub struct PoseLandmarks {
    /// The 33 body landmarks in [`Layout::MediaPipe33`] order.
    pub landmarks: Vec<Landmark>,
    /// The 2 auxiliary landmarks ([`POSE_AUXILIARY`]).
    pub auxiliary: [Landmark; 2],
    /// The 33 world landmarks `[x, y, z]`, metres, origin between the hips,
    /// the image's axes (x right, y down, z away from the camera).
    pub world_m: Vec<[f32; 3]>,
    /// The pose score (`Identity_1`), a probability.
    pub score: f32,
    /// The ROI the model saw.
    pub roi: Roi,
    /// The next frame's ROI, from the auxiliary landmarks
    /// (`pose_landmarks_to_roi`).
    pub next_roi: Roi,
    /// Per model landmark (39), what the heatmap refinement did.
    pub refinement: Vec<HeatmapRefinement>,
}

impl PoseLandmarks {
    /// Whether the score reaches [`POSE_PRESENCE_THRESHOLD`] (MediaPipe keeps
    /// tracking with [`Self::next_roi`] only then).
    #[must_use]
    pub fn is_present(&self) -> bool {
        self.score >= POSE_PRESENCE_THRESHOLD
    }

    /// The landmarks as keypoints in the layout `to`, `None` where the
    /// visibility is below `min_visibility` (or `to` has a joint MediaPipe
    /// lacks). BODY_25's Neck and MidHip are midpoints, with the lower
    /// confidence of the two.
    ///
    /// # Errors
    /// Never for a decoded pose (33 landmarks); kept for the layout check.
    pub fn keypoints(&self, to: Layout, min_visibility: f32) -> Result<Vec<Option<Keypoint2d>>> {
        let joints: Vec<Option<Keypoint2d>> = self
            .landmarks
            .iter()
            .map(|l| (l.visibility >= min_visibility).then(|| l.keypoint()))
            .collect();
        Layout::MediaPipe33.convert(to, &joints, |a, b| Keypoint2d {
            x: (a.x + b.x) / 2.0,
            y: (a.y + b.y) / 2.0,
            confidence: a.confidence.min(b.confidence),
        })
    }

    /// The world landmarks (metres) in the layout `to`, `None` where the
    /// visibility is below `min_visibility`.
    ///
    /// # Errors
    /// As [`Self::keypoints`].
    pub fn world_joints(&self, to: Layout, min_visibility: f32) -> Result<Vec<Option<[f32; 3]>>> {
        let joints: Vec<Option<[f32; 3]>> = self
            .landmarks
            .iter()
            .zip(&self.world_m)
            .map(|(l, w)| (l.visibility >= min_visibility).then_some(*w))
            .collect();
        Layout::MediaPipe33.convert(to, &joints, |a, b| {
            [
                (a[0] + b[0]) / 2.0,
                (a[1] + b[1]) / 2.0,
                (a[2] + b[2]) / 2.0,
            ]
        })
    }
}

/// `RefineLandmarksFromHeatmapCalculator`, bug for bug: for landmark `k` at
/// tensor-normalized `xy[k]`, the cell `(col, row) = (int(x * W), int(y * H))`
/// (truncated toward zero); skipped when `col < 0`, `col >= W`, `row < 0` or
/// `col >= H` (sic, MediaPipe compares `col` with the height); else the
/// `kernel_size` window around it, clipped to the map, gives confidences
/// `sigmoid(logit)`, and if the highest is at least `min_confidence` the
/// landmark becomes the confidence-weighted mean of the cell *indices*
/// divided by the map size. `heatmap` is `[H, W, xy.len()]` row-major.
///
/// # Errors
/// `heatmap` does not have `H * W * xy.len()` values.
pub fn refine_from_heatmap(
    xy: &mut [[f32; 2]],
    heatmap: &[f32],
    heatmap_hw: [usize; 2],
    kernel_size: usize,
    min_confidence: f32,
) -> Result<Vec<HeatmapRefinement>> {
    let [hh, wh] = heatmap_hw;
    let n = xy.len();
    expect_len(
        heatmap,
        hh * wh * n,
        "Identity_3",
        "heatmap H x W x landmarks",
    )?;
    let off = (kernel_size.saturating_sub(1) / 2) as i64;
    let (hh_i, wh_i) = (hh as i64, wh as i64);
    let mut info = Vec::with_capacity(n);
    for (k, p) in xy.iter_mut().enumerate() {
        let fc = p[0] * wh as f32;
        let fr = p[1] * hh as f32;
        let (col, row) = (fc as i64, fr as i64);
        let mut rec = HeatmapRefinement {
            col,
            row,
            max_confidence: None,
            refined: false,
        };
        if !fc.is_finite() || !fr.is_finite() || col < 0 || col >= wh_i || row < 0 || col >= hh_i {
            info.push(rec);
            continue;
        }
        let (c0, c1) = ((col - off).max(0), (col + off + 1).min(wh_i));
        let (r0, r1) = ((row - off).max(0), (row + off + 1).min(hh_i));
        let (mut sum, mut wc, mut wr, mut mx) = (0f32, 0f32, 0f32, 0f32);
        for rr in r0..r1 {
            for cc in c0..c1 {
                // In range: 0 <= rr < H, 0 <= cc < W.
                let i = ((rr * wh_i + cc) as usize) * n + k;
                let conf = sigmoid(at(heatmap, i, "Identity_3")?);
                sum += conf;
                mx = mx.max(conf);
                wc += cc as f32 * conf;
                wr += rr as f32 * conf;
            }
        }
        rec.max_confidence = Some(mx);
        if mx >= min_confidence && sum > 0.0 {
            p[0] = wc / wh as f32 / sum;
            p[1] = wr / hh as f32 / sum;
            rec.refined = true;
        }
        info.push(rec);
    }
    Ok(info)
}

/// `LandmarkLetterboxRemovalCalculator` + `LandmarkProjectionCalculator`: a
/// tensor-normalized point to image-normalized `[x, y, z]` (z scaled by the
/// ROI's normalized width), in `f32`.
pub(crate) fn project(x: f32, y: f32, z: f32, t: &TensorRoi) -> [f32; 3] {
    let p = &t.padding;
    let (l, tp, r, b) = (p.left as f32, p.top as f32, p.right as f32, p.bottom as f32);
    let x = (x - l) / (1.0 - l - r);
    let y = (y - tp) / (1.0 - tp - b);
    let roi = &t.roi;
    let rot = roi.rotation_rad as f32;
    let (c, s) = (f64::from(rot).cos() as f32, f64::from(rot).sin() as f32);
    let (dx, dy) = (x - 0.5, y - 0.5);
    let nx = c * dx - s * dy;
    let ny = s * dx + c * dy;
    let w = roi.width as f32;
    [
        nx * w + roi.x_center as f32,
        ny * roi.height as f32 + roi.y_center as f32,
        z * w,
    ]
}

/// `WorldLandmarkProjectionCalculator`: undoes the ROI rotation (metres,
/// origin kept).
pub(crate) fn rotate_world(p: [f32; 3], rotation_rad: f64) -> [f32; 3] {
    let (c, s) = (rotation_rad.cos() as f32, rotation_rad.sin() as f32);
    [c * p[0] - s * p[1], s * p[0] + c * p[1], p[2]]
}

/// An image-normalized point as a [`Landmark`].
pub(crate) fn landmark(
    n: [f32; 3],
    visibility: f32,
    presence: f32,
    image_w: usize,
    image_h: usize,
) -> Landmark {
    let (w, h) = (image_w as f32, image_h as f32);
    Landmark {
        x_px: n[0] * w,
        y_px: n[1] * h,
        z_px: n[2] * w,
        x_norm: n[0],
        y_norm: n[1],
        z_norm: n[2],
        visibility,
        presence,
    }
}

/// `pose_landmarks_to_roi`: `AlignmentPointsRects` from auxiliary landmark 33
/// (centre) to 34 (target angle 90 degrees), then scale 1.25, square. The
/// points are image-normalized.
///
/// # Errors
/// An empty image.
pub fn pose_roi_from_landmarks(
    center: [f64; 2],
    alignment: [f64; 2],
    image_w: usize,
    image_h: usize,
) -> Result<Roi> {
    Roi::from_alignment_points(center, alignment, FRAC_PI_2, image_w, image_h)?.transform(
        &RectTransform::POSE_FROM_LANDMARKS,
        image_w,
        image_h,
    )
}

/// Decodes `pose_landmark_full`'s outputs for the tensor `tensor` was cut
/// from, in an image of `image_w` x `image_h`: landmarks (tensor pixels / 256,
/// visibility and presence through the sigmoid), heatmap refinement, letterbox
/// removal, projection into the image, world landmarks rotated back, and the
/// next ROI.
///
/// # Errors
/// Outputs of the wrong size, or an empty image.
pub fn decode_pose(
    raw: &PoseRawOutputs<'_>,
    tensor: &TensorRoi,
    image_w: usize,
    image_h: usize,
) -> Result<PoseLandmarks> {
    super::check_image_size(image_w, image_h)?;
    expect_len(
        raw.landmarks,
        POSE_NUM_LANDMARKS * POSE_DIMS,
        "Identity",
        "39 landmarks x 5",
    )?;
    expect_len(
        raw.world,
        POSE_NUM_LANDMARKS * 3,
        "Identity_4",
        "39 landmarks x 3",
    )?;
    let input = super::POSE_INPUT_SIZE as f32;
    let mut xy = Vec::with_capacity(POSE_NUM_LANDMARKS);
    let mut zvp = Vec::with_capacity(POSE_NUM_LANDMARKS);
    for l in raw.landmarks.chunks_exact(POSE_DIMS) {
        if let [x, y, z, vis, pres] = *l {
            xy.push([x / input, y / input]);
            zvp.push([z / input / 1.0, sigmoid(vis), sigmoid(pres)]);
        }
    }
    let refinement = refine_from_heatmap(
        &mut xy,
        raw.heatmap,
        raw.heatmap_hw,
        POSE_HEATMAP_KERNEL,
        POSE_HEATMAP_MIN_CONFIDENCE,
    )?;
    let all: Vec<Landmark> = xy
        .iter()
        .zip(&zvp)
        .map(|(&[x, y], &[z, vis, pres])| {
            landmark(project(x, y, z, tensor), vis, pres, image_w, image_h)
        })
        .collect();
    let world_m: Vec<[f32; 3]> = raw
        .world
        .chunks_exact(3)
        .take(POSE_NUM_BODY)
        .filter_map(|w| match *w {
            [x, y, z] => Some(rotate_world([x, y, z], tensor.roi.rotation_rad)),
            _ => None,
        })
        .collect();
    let aux = |i: usize| {
        all.get(i).copied().ok_or_else(|| Error::Output {
            output: "Identity".into(),
            message: format!("no landmark {i}"),
        })
    };
    let auxiliary = [aux(POSE_AUXILIARY[0])?, aux(POSE_AUXILIARY[1])?];
    let next_roi = pose_roi_from_landmarks(
        [
            f64::from(auxiliary[0].x_norm),
            f64::from(auxiliary[0].y_norm),
        ],
        [
            f64::from(auxiliary[1].x_norm),
            f64::from(auxiliary[1].y_norm),
        ],
        image_w,
        image_h,
    )?;
    let mut landmarks = all;
    landmarks.truncate(POSE_NUM_BODY);
    Ok(PoseLandmarks {
        landmarks,
        auxiliary,
        world_m,
        score: raw.score,
        roi: tensor.roi,
        next_roi,
        refinement,
    })
}
