//! The converted MediaPipe models on ONNX Runtime (feature `onnx`): image and
//! ROI in, typed result out.
//!
//! Every converted model takes one NHWC RGB `f32` tensor named `input_1`
//! with values in [0, 1] and a batch of exactly 1: tf2onnx keeps the TFLite
//! graphs' fixed shapes (their `Reshape` nodes hard-code batch 1), so several
//! ROIs run one after another ([`PoseLandmarker::detect_all`]).

use std::path::Path;
use std::sync::Mutex;

use crate::error::{Error, Result};
use crate::onnx::{Model, ModelOptions, Output};
use crate::view::ImageView;

use super::{
    Border, HAND_INPUT_SIZE, HandLandmarks, HandRawOutputs, PALM_INPUT_SIZE, POSE_INPUT_SIZE,
    PalmDetection, PoseLandmarks, PoseRawOutputs, Roi, TensorRoi, decode_hand, decode_palms,
    decode_pose, image_to_tensor, palm_anchors,
};

/// The converted models' input name.
const INPUT: &str = "input_1";

/// A model with a square NHWC input and the outputs a decoder needs, and a
/// reusable input buffer.
#[derive(Debug)]
struct Wrapped {
    model: Model,
    size: usize,
    buffer: Mutex<Vec<f32>>,
}

impl Wrapped {
    fn new(model: Model, size: usize, outputs: &[&str]) -> Result<Self> {
        let what = model.path().display().to_string();
        let shape = model
            .inputs()
            .iter()
            .find(|(n, _)| n == INPUT)
            .map(|(_, s)| s.clone());
        let s = size as i64;
        let ok = matches!(
            shape.as_deref(),
            Some([b, h, w, 3]) if (*b == 1 || *b == -1) && *h == s && *w == s
        );
        if !ok {
            return Err(Error::Output {
                output: INPUT.into(),
                message: format!(
                    "{what}: expected an input '{INPUT}' of shape [1, {size}, {size}, 3], \
                     the model has {:?}",
                    model.inputs()
                ),
            });
        }
        for o in outputs {
            if !model.outputs().iter().any(|(n, _)| n == o) {
                return Err(Error::Output {
                    output: (*o).into(),
                    message: format!(
                        "{what}: no such output (it has {:?}); convert the model with \
                         perception/reference/mediapipe/convert.sh",
                        model.outputs()
                    ),
                });
            }
        }
        Ok(Self {
            model,
            size,
            buffer: Mutex::new(vec![0.0; size * size * 3]),
        })
    }

    /// Warps `roi` into the input buffer and runs the model.
    fn run(
        &self,
        image: &ImageView<'_>,
        roi: &Roi,
        border: Border,
    ) -> Result<(Vec<Output>, TensorRoi)> {
        let mut buf = self.buffer.lock().map_err(|_| Error::Poisoned {
            model: self.model.path().to_owned(),
        })?;
        let padding = image_to_tensor(image, roi, self.size, self.size, border, &mut buf)?;
        let outputs = self
            .model
            .run(&[(INPUT, &[1, self.size, self.size, 3], &buf)])?;
        Ok((outputs, TensorRoi { roi: *roi, padding }))
    }
}

fn output<'a>(outputs: &'a [Output], name: &str) -> Result<&'a Output> {
    outputs
        .iter()
        .find(|o| o.name == name)
        .ok_or_else(|| Error::Output {
            output: name.into(),
            message: "missing from the run's outputs".into(),
        })
}

fn scalar(outputs: &[Output], name: &str) -> Result<f32> {
    super::at(&output(outputs, name)?.data, 0, name)
}

/// `pose_landmark_full.onnx`: 33 body landmarks with visibility and presence,
/// world landmarks and the pose score for one ROI.
///
/// Input contract: `input_1` `[1, 256, 256, 3]` `f32`, RGB, NHWC, [0, 1],
/// the ROI letterboxed to a square and warped with [`Border::Replicate`].
/// Outputs: `Identity` `[1, 195]` landmarks, `Identity_1` `[1, 1]` score,
/// `Identity_2` `[1, 256, 256, 1]` segmentation logits (unused),
/// `Identity_3` `[1, 64, 64, 39]` heatmap logits, `Identity_4` `[1, 117]`
/// world landmarks.
#[derive(Debug)]
pub struct PoseLandmarker {
    inner: Wrapped,
}

impl PoseLandmarker {
    /// Loads the model file.
    ///
    /// # Errors
    /// ONNX Runtime is missing, the file cannot be loaded, or it is not the
    /// converted `pose_landmark_full`.
    pub fn load(path: impl AsRef<Path>, options: &ModelOptions) -> Result<Self> {
        Self::new(Model::load(path, options)?)
    }

    /// Wraps a loaded model.
    ///
    /// # Errors
    /// Its input or outputs are not `pose_landmark_full`'s.
    pub fn new(model: Model) -> Result<Self> {
        Ok(Self {
            inner: Wrapped::new(
                model,
                POSE_INPUT_SIZE,
                &["Identity", "Identity_1", "Identity_3", "Identity_4"],
            )?,
        })
    }

    /// The underlying model.
    #[must_use]
    pub fn model(&self) -> &Model {
        &self.inner.model
    }

    /// The pose in `roi` of `image` (RGB8 or BGR8).
    ///
    /// # Errors
    /// An invalid ROI, an ONNX Runtime failure, or outputs of the wrong shape.
    pub fn detect(&self, image: &ImageView<'_>, roi: &Roi) -> Result<PoseLandmarks> {
        let (out, t) = self.inner.run(image, roi, Border::Replicate)?;
        let heatmap = output(&out, "Identity_3")?;
        let heatmap_hw = match heatmap.shape.as_slice() {
            [1, h, w, _] => [*h, *w],
            s => {
                return Err(Error::Output {
                    output: "Identity_3".into(),
                    message: format!("expected [1, H, W, 39], got {s:?}"),
                });
            }
        };
        let raw = PoseRawOutputs {
            landmarks: &output(&out, "Identity")?.data,
            score: scalar(&out, "Identity_1")?,
            heatmap: &heatmap.data,
            heatmap_hw,
            world: &output(&out, "Identity_4")?.data,
        };
        decode_pose(&raw, &t, image.width(), image.height())
    }

    /// One pose per ROI (one run each: the model's batch is 1).
    ///
    /// # Errors
    /// As [`Self::detect`].
    pub fn detect_all(&self, image: &ImageView<'_>, rois: &[Roi]) -> Result<Vec<PoseLandmarks>> {
        rois.iter().map(|r| self.detect(image, r)).collect()
    }
}

/// `hand_landmark_full.onnx` or `hand_landmark_lite.onnx`: 21 hand
/// landmarks, world landmarks, presence and handedness for one ROI.
///
/// Input contract: `input_1` `[1, 224, 224, 3]` `f32`, RGB, NHWC, [0, 1],
/// the ROI letterboxed to a square and warped with [`Border::Replicate`].
/// Outputs: `Identity` `[1, 63]` landmarks, `Identity_1` `[1, 1]` presence,
/// `Identity_2` `[1, 1]` probability of "Left", `Identity_3` `[1, 63]` world
/// landmarks.
#[derive(Debug)]
pub struct HandLandmarker {
    inner: Wrapped,
}

impl HandLandmarker {
    /// Loads the model file.
    ///
    /// # Errors
    /// ONNX Runtime is missing, the file cannot be loaded, or it is not a
    /// converted hand landmark model.
    pub fn load(path: impl AsRef<Path>, options: &ModelOptions) -> Result<Self> {
        Self::new(Model::load(path, options)?)
    }

    /// Wraps a loaded model.
    ///
    /// # Errors
    /// Its input or outputs are not `hand_landmark_full`'s.
    pub fn new(model: Model) -> Result<Self> {
        Ok(Self {
            inner: Wrapped::new(
                model,
                HAND_INPUT_SIZE,
                &["Identity", "Identity_1", "Identity_2", "Identity_3"],
            )?,
        })
    }

    /// The underlying model.
    #[must_use]
    pub fn model(&self) -> &Model {
        &self.inner.model
    }

    /// The hand in `roi` of `image` (from [`PalmDetection::hand_roi`] or the
    /// previous [`HandLandmarks::next_roi`]).
    ///
    /// # Errors
    /// An invalid ROI, an ONNX Runtime failure, or outputs of the wrong shape.
    pub fn detect(&self, image: &ImageView<'_>, roi: &Roi) -> Result<HandLandmarks> {
        let (out, t) = self.inner.run(image, roi, Border::Replicate)?;
        let raw = HandRawOutputs {
            landmarks: &output(&out, "Identity")?.data,
            presence: scalar(&out, "Identity_1")?,
            left_probability: scalar(&out, "Identity_2")?,
            world: &output(&out, "Identity_3")?.data,
        };
        decode_hand(&raw, &t, image.width(), image.height())
    }

    /// One hand per ROI (one run each: the model's batch is 1).
    ///
    /// # Errors
    /// As [`Self::detect`].
    pub fn detect_all(&self, image: &ImageView<'_>, rois: &[Roi]) -> Result<Vec<HandLandmarks>> {
        rois.iter().map(|r| self.detect(image, r)).collect()
    }
}

/// `palm_detection_full.onnx` or `palm_detection_lite.onnx`: palms in the
/// whole image.
///
/// Input contract: `input_1` `[1, 192, 192, 3]` `f32`, RGB, NHWC, [0, 1],
/// the whole image letterboxed to a square with [`Border::Zero`]. Outputs:
/// `Identity` `[1, 2016, 18]` boxes and keypoints relative to the anchors,
/// `Identity_1` `[1, 2016, 1]` score logits.
#[derive(Debug)]
pub struct PalmDetector {
    inner: Wrapped,
    anchors: Vec<[f32; 4]>,
}

impl PalmDetector {
    /// Loads the model file.
    ///
    /// # Errors
    /// ONNX Runtime is missing, the file cannot be loaded, or it is not a
    /// converted palm detection model.
    pub fn load(path: impl AsRef<Path>, options: &ModelOptions) -> Result<Self> {
        Self::new(Model::load(path, options)?)
    }

    /// Wraps a loaded model.
    ///
    /// # Errors
    /// Its input or outputs are not `palm_detection_full`'s.
    pub fn new(model: Model) -> Result<Self> {
        Ok(Self {
            inner: Wrapped::new(model, PALM_INPUT_SIZE, &["Identity", "Identity_1"])?,
            anchors: palm_anchors(),
        })
    }

    /// The underlying model.
    #[must_use]
    pub fn model(&self) -> &Model {
        &self.inner.model
    }

    /// The palms in `image`, image-normalized, best first (MediaPipe keeps the
    /// first `num_hands`, 2 by default); [`PalmDetection::hand_roi`] gives
    /// each one's hand ROI.
    ///
    /// # Errors
    /// An ONNX Runtime failure, or outputs of the wrong shape.
    pub fn detect(&self, image: &ImageView<'_>) -> Result<Vec<PalmDetection>> {
        let (out, t) = self.inner.run(image, &Roi::FULL_FRAME, Border::Zero)?;
        decode_palms(
            &output(&out, "Identity")?.data,
            &output(&out, "Identity_1")?.data,
            &self.anchors,
            &t.padding,
        )
    }
}
