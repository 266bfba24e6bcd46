//! YOLO11 post-processing exactly as ultralytics 8.4 does it: confidence
//! filter, class-aware NMS (torchvision's), boxes and keypoints mapped back
//! through the letterbox (`scale_boxes`, `scale_coords`, both clipped), and
//! instance masks from prototypes in both predictor paths (see
//! [`crate::mask`]), with detections whose mask is empty dropped as
//! `SegmentationPredictor` drops them.
//!
//! Tested against fixtures made by the real ultralytics predictors
//! (`tests/ultralytics.rs`, `reference/ultralytics/`).

use crate::error::{Error, Result};
use crate::letterbox::LetterboxGeometry;
use crate::mask::{MaskWindow, NativePlan, Protos, SparseMask, UpsamplePlan};

/// Confidence threshold of ultralytics' predictor (`conf`).
pub const DEFAULT_CONF: f32 = 0.25;
/// IoU threshold of ultralytics' predictor (`iou`).
pub const DEFAULT_IOU: f64 = 0.7;
/// Detections per image of ultralytics' predictor (`max_det`).
pub const DEFAULT_MAX_DET: usize = 300;
/// Candidates entering NMS in ultralytics' `non_max_suppression` (`max_nms`).
pub const DEFAULT_MAX_NMS: usize = 30000;
/// Class offset of ultralytics' `non_max_suppression` (`max_wh`, pixels).
pub const DEFAULT_MAX_WH: f32 = 7680.0;

/// NMS settings (ultralytics' `non_max_suppression` arguments and the
/// predictor's defaults).
#[derive(Clone, Debug, PartialEq)]
pub struct NmsConfig {
    /// Candidates whose best class score is not above this are dropped
    /// (`conf`, 0.25; compared in `f32`, as torch compares a tensor with a scalar).
    pub conf_threshold: f32,
    /// A candidate overlapping a kept one of the same class by more than this
    /// IoU is suppressed (`iou`, 0.7; torchvision compares the `f32` IoU with
    /// this `f64`).
    pub iou_threshold: f64,
    /// At most this many detections per image (`max_det`, 300).
    pub max_det: usize,
    /// At most this many candidates enter NMS, the highest scores (`max_nms`, 30000).
    pub max_nms: usize,
    /// The class offset that keeps classes apart in one NMS pass (`max_wh`, 7680).
    pub max_wh: f32,
    /// NMS across classes (`agnostic_nms`, false).
    pub agnostic: bool,
    /// Keep only these classes (`classes`, all).
    pub classes: Option<Vec<usize>>,
}

impl Default for NmsConfig {
    fn default() -> Self {
        Self {
            conf_threshold: DEFAULT_CONF,
            iou_threshold: DEFAULT_IOU,
            max_det: DEFAULT_MAX_DET,
            max_nms: DEFAULT_MAX_NMS,
            max_wh: DEFAULT_MAX_WH,
            agnostic: false,
            classes: None,
        }
    }
}

/// What a YOLO11 head outputs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum YoloTask {
    /// Boxes and class scores: `4 + nc` channels.
    Detect,
    /// Boxes, class scores and mask coefficients: `4 + nc + 32` channels,
    /// plus the prototypes (`output1`).
    Segment,
    /// Boxes, class scores and keypoints: `4 + nc + keypoints * dims` channels.
    Pose {
        /// Keypoints per detection (17 for COCO).
        keypoints: usize,
        /// Values per keypoint: 2 (x, y) or 3 (x, y, visibility).
        dims: usize,
    },
}

/// Post-processing settings (ultralytics predictor defaults).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct PostprocessConfig {
    /// Confidence filter and NMS.
    pub nms: NmsConfig,
    /// Masks at the original resolution (`retina_masks=True`,
    /// `process_mask_native`) instead of upsampled to the model input and
    /// scaled to the original (the default).
    pub retina_masks: bool,
}

/// A keypoint in original-image pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct YoloKeypoint {
    /// `[x, y]`, clipped to the image (`scale_coords` clips).
    pub xy: [f32; 2],
    /// The model's visibility score (already a sigmoid), for 3-value keypoints.
    pub visibility: Option<f32>,
}

/// A detection mapped to the original image.
#[derive(Clone, Debug, PartialEq)]
pub struct Detection {
    /// The best class.
    pub class: usize,
    /// Its score.
    pub score: f32,
    /// `[x1, y1, x2, y2]` in original pixels, clipped to the image.
    pub xyxy: [f32; 4],
    /// The instance mask in original-image pixels (segmentation only), kept
    /// on its window: zero outside it. In the default path it can be empty
    /// though the detection is kept: ultralytics drops a detection only when
    /// its model-input-size mask is empty.
    pub mask: Option<MaskWindow>,
    /// Keypoints (pose only), in the model's order.
    pub keypoints: Vec<YoloKeypoint>,
}

/// A candidate that survived NMS, in model-input (letterboxed) pixels.
#[derive(Clone, Debug, PartialEq)]
pub struct RawDetection {
    /// Index of the candidate among the model's anchors.
    pub anchor: usize,
    /// `[x1, y1, x2, y2]`.
    pub xyxy: [f32; 4],
    /// The best class score.
    pub score: f32,
    /// The best class.
    pub class: usize,
}

/// A view of one image's raw output: `channels` rows of `anchors` values
/// (ultralytics' `[4 + nc + extra, 8400]`, channel-major).
#[derive(Clone, Copy, Debug)]
pub struct RawOutput<'a> {
    data: &'a [f32],
    channels: usize,
    anchors: usize,
}

impl<'a> RawOutput<'a> {
    /// Wraps one image's slice of the output tensor.
    ///
    /// # Errors
    /// The slice is not `channels x anchors` long, or has fewer than 5 channels.
    pub fn new(data: &'a [f32], channels: usize, anchors: usize) -> Result<Self> {
        if channels < 5 || anchors == 0 || data.len() != channels * anchors {
            return Err(Error::Output {
                output: "output0".into(),
                message: format!(
                    "{} values, expected {channels} channels x {anchors} anchors (at least 5 channels)",
                    data.len()
                ),
            });
        }
        Ok(Self {
            data,
            channels,
            anchors,
        })
    }

    /// Channel `c` of anchor `a`.
    #[inline]
    #[must_use]
    pub fn get(&self, c: usize, a: usize) -> f32 {
        self.data
            .get(c * self.anchors + a)
            .copied()
            .unwrap_or(f32::NAN)
    }

    /// Channel `c` for every anchor (empty past the last channel).
    #[must_use]
    pub fn channel(&self, c: usize) -> &'a [f32] {
        self.data
            .get(c * self.anchors..(c + 1) * self.anchors)
            .unwrap_or(&[])
    }

    /// The number of anchors.
    #[must_use]
    pub fn anchors(&self) -> usize {
        self.anchors
    }

    /// The number of channels.
    #[must_use]
    pub fn channels(&self) -> usize {
        self.channels
    }
}

/// torchvision's IoU as its CPU `nms` kernel computes it: areas
/// `(x2 - x1) * (y2 - y1)`, intersection clamped at 0, `inter / (a + b - inter)`.
#[inline]
fn iou(a: &[f32; 4], area_a: f32, b: &[f32; 4], area_b: f32) -> f32 {
    let w = (a[2].min(b[2]) - a[0].max(b[0])).max(0.0);
    let h = (a[3].min(b[3]) - a[1].max(b[1])).max(0.0);
    let inter = w * h;
    inter / (area_a + area_b - inter)
}

/// Confidence filter and class-aware NMS over one image's output with `nc`
/// classes (ultralytics' `non_max_suppression`, `multi_label=False`, with
/// torchvision's `nms`). Returns the kept candidates, highest score first
/// (equal scores in anchor order).
///
/// # Errors
/// `nc` does not fit the output's channels.
pub fn non_max_suppression(
    out: &RawOutput<'_>,
    nc: usize,
    cfg: &NmsConfig,
) -> Result<Vec<RawDetection>> {
    if nc == 0 || 4 + nc > out.channels {
        return Err(Error::Output {
            output: "output0".into(),
            message: format!(
                "{} channels cannot hold 4 box values and {nc} classes",
                out.channels
            ),
        });
    }
    // The best score per anchor, channel by channel (contiguous, vectorised).
    let mut best: Vec<f32> = out.channel(4).to_vec();
    for c in 1..nc {
        for (b, &s) in best.iter_mut().zip(out.channel(4 + c)) {
            *b = if s > *b { s } else { *b };
        }
    }
    let [cx, cy, bw, bh] = [0, 1, 2, 3].map(|c| out.channel(c));
    let mut cands: Vec<RawDetection> = Vec::new();
    for (a, &score) in best.iter().enumerate() {
        // NaN scores never pass (ultralytics compares with `>`).
        if score.partial_cmp(&cfg.conf_threshold) != Some(std::cmp::Ordering::Greater) {
            continue;
        }
        // The class: the first of the maxima, as torch's `max` returns it; a
        // NaN among the scores makes torch's maximum NaN, which never passes.
        let scores = (0..nc).map(|c| out.get(4 + c, a));
        let mut class = None;
        let mut nan = false;
        for (c, s) in scores.enumerate() {
            nan |= s.is_nan();
            if class.is_none() && s == score {
                class = Some(c);
            }
        }
        let Some(k) = class.filter(|_| !nan) else {
            continue;
        };
        if let Some(keep) = &cfg.classes
            && !keep.contains(&k)
        {
            continue;
        }
        let at = |v: &[f32]| v.get(a).copied().unwrap_or(f32::NAN);
        let (x, y, w, h) = (at(cx), at(cy), at(bw), at(bh));
        // xywh2xyxy: half sizes, then centre -/+ half.
        let (dw, dh) = (w / 2.0, h / 2.0);
        cands.push(RawDetection {
            anchor: a,
            xyxy: [x - dw, y - dh, x + dw, y + dh],
            score,
            class: k,
        });
    }
    // Highest score first; equal scores keep anchor order (torchvision sorts stably).
    cands.sort_by(|x, y| y.score.total_cmp(&x.score));
    cands.truncate(cfg.max_nms);
    let boxes: Vec<([f32; 4], f32)> = cands
        .iter()
        .map(|d| {
            let o = if cfg.agnostic {
                0.0
            } else {
                d.class as f32 * cfg.max_wh
            };
            let b = [d.xyxy[0] + o, d.xyxy[1] + o, d.xyxy[2] + o, d.xyxy[3] + o];
            (b, (b[2] - b[0]) * (b[3] - b[1]))
        })
        .collect();
    let mut suppressed = vec![false; cands.len()];
    let mut keep = Vec::new();
    for (i, (bi, area_i)) in boxes.iter().enumerate() {
        if keep.len() >= cfg.max_det {
            break;
        }
        if suppressed.get(i).copied().unwrap_or(true) {
            continue;
        }
        keep.push(i);
        for (s, (bj, area_j)) in suppressed.iter_mut().zip(&boxes).skip(i + 1) {
            if !*s && f64::from(iou(bi, *area_i, bj, *area_j)) > cfg.iou_threshold {
                *s = true;
            }
        }
    }
    Ok(keep
        .into_iter()
        .filter_map(|i| cands.get(i).cloned())
        .collect())
}

/// ultralytics' `scale_boxes` for one box: the letterbox padding removed,
/// divided by each side's gain (both in `f32`), clipped to the original image.
#[must_use]
pub fn scale_box(xyxy: [f32; 4], geometry: &LetterboxGeometry) -> [f32; 4] {
    let [x1, y1] = scale_point(xyxy[0], xyxy[1], geometry);
    let [x2, y2] = scale_point(xyxy[2], xyxy[3], geometry);
    [x1, y1, x2, y2]
}

/// ultralytics' `scale_coords` for one point (clipped to the original image).
#[must_use]
pub fn scale_point(x: f32, y: f32, geometry: &LetterboxGeometry) -> [f32; 2] {
    let [ox, oy] = geometry.to_original(x, y);
    let [w, h] = geometry.src.map(|v| v as f32);
    // torch's clamp_(0, w): max then min.
    [ox.max(0.0).min(w), oy.max(0.0).min(h)]
}

/// Values after the class scores that a task needs, and a description.
fn extra_channels(task: YoloTask, protos: Option<&Protos<'_>>) -> Result<usize> {
    match task {
        YoloTask::Detect => Ok(0),
        YoloTask::Segment => {
            let p = protos.ok_or_else(|| Error::Output {
                output: "output1".into(),
                message: "a segmentation head needs its mask prototypes".into(),
            })?;
            p.validate()?;
            Ok(p.channels)
        }
        YoloTask::Pose { keypoints, dims } => {
            if dims != 2 && dims != 3 {
                return Err(Error::Parameter {
                    name: "pose keypoint dims",
                    value: dims.to_string(),
                    why: "must be 2 (x, y) or 3 (x, y, visibility)",
                });
            }
            Ok(keypoints * dims)
        }
    }
}

/// Everything after the model for one image: `output0` is `[4 + nc + extra, anchors]` (channel-major);
/// `protos` is required for Segment; `geometry.src` is the original (w, h), `geometry.dst` the model input.
///
/// The same steps as ultralytics' `DetectionPredictor`, `SegmentationPredictor`
/// and `PosePredictor.postprocess`: [`non_max_suppression`], then boxes and
/// keypoints through [`scale_box`] / [`scale_point`], and for segmentation the
/// masks of the chosen path (`config.retina_masks`), dropping detections whose
/// mask is empty. Each mask is kept on its window (a box-sized
/// [`MaskWindow`], zero outside it, as ultralytics' crop makes it), which
/// saves allocating and zeroing a whole frame per detection;
/// [`MaskWindow::to_full`] gives the full-size mask and
/// [`MaskWindow::to_rle`] its COCO RLE.
///
/// # Errors
/// `output0` does not have `4 + nc + extra` channels (extra: 0, the prototype
/// count, or `keypoints * dims`), `nc` is 0, the prototypes are missing or do
/// not hold their declared size, or the pose has neither 2 nor 3 values per
/// keypoint.
pub fn postprocess(
    task: YoloTask,
    nc: usize,
    output0: &RawOutput<'_>,
    protos: Option<&crate::mask::Protos<'_>>,
    geometry: &crate::letterbox::LetterboxGeometry,
    config: &PostprocessConfig,
) -> crate::error::Result<Vec<Detection>> {
    Ok(run(task, nc, output0, protos, geometry, config)?
        .into_iter()
        .map(|(mut d, m)| {
            d.mask = m.map(SparseMask::into_window);
            d
        })
        .collect())
}

/// The post-processing, masks still sparse.
fn run(
    task: YoloTask,
    nc: usize,
    output0: &RawOutput<'_>,
    protos: Option<&Protos<'_>>,
    geometry: &LetterboxGeometry,
    config: &PostprocessConfig,
) -> Result<Vec<(Detection, Option<SparseMask>)>> {
    let extra = extra_channels(task, protos)?;
    if nc == 0 || output0.channels() != 4 + nc + extra {
        return Err(Error::Output {
            output: "output0".into(),
            message: format!(
                "{} channels, but {task:?} with {nc} classes needs 4 + {nc} + {extra}",
                output0.channels()
            ),
        });
    }
    let kept = non_max_suppression(output0, nc, &config.nms)?;
    let base = |d: &RawDetection| Detection {
        class: d.class,
        score: d.score,
        xyxy: scale_box(d.xyxy, geometry),
        mask: None,
        keypoints: Vec::new(),
    };
    match (task, protos) {
        (YoloTask::Detect, _) => Ok(kept.iter().map(|d| (base(d), None)).collect()),
        (YoloTask::Pose { keypoints, dims }, _) => Ok(kept
            .iter()
            .map(|d| {
                let mut det = base(d);
                det.keypoints = (0..keypoints)
                    .map(|k| {
                        let c = 4 + nc + k * dims;
                        let v = |i: usize| output0.get(c + i, d.anchor);
                        YoloKeypoint {
                            xy: scale_point(v(0), v(1), geometry),
                            visibility: (dims == 3).then(|| v(2)),
                        }
                    })
                    .collect();
                (det, None)
            })
            .collect()),
        (YoloTask::Segment, Some(p)) => {
            let coefficients = |d: &RawDetection| -> Vec<f32> {
                (0..p.channels)
                    .map(|k| output0.get(4 + nc + k, d.anchor))
                    .collect()
            };
            let proto_wh = [p.width, p.height];
            let mut out = Vec::with_capacity(kept.len());
            if config.retina_masks {
                // Boxes first scaled to the original, the masks cropped there.
                let plan = NativePlan::new(proto_wh, geometry.src);
                for d in &kept {
                    let det = base(d);
                    let m = plan.mask(p, &coefficients(d), det.xyxy);
                    if !m.is_empty() {
                        out.push((det, Some(m)));
                    }
                }
            } else {
                // Masks cropped with the model-input box; dropped when empty there.
                let plan = UpsamplePlan::new(proto_wh, geometry.dst, geometry.src);
                for d in &kept {
                    let m = plan.input_mask(p, &coefficients(d), d.xyxy);
                    if !m.is_empty() {
                        out.push((base(d), Some(plan.original_mask(&m))));
                    }
                }
            }
            Ok(out)
        }
        // `extra_channels` has already rejected a segmentation without prototypes.
        (YoloTask::Segment, None) => Ok(Vec::new()),
    }
}
