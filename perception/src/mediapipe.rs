//! MediaPipe pose and hand landmarks (MediaPipe 0.10.21's `pose_landmark_full`,
//! `hand_landmark_full` / `_lite` and `palm_detection_full` / `_lite`, converted
//! from the wheel's `.tflite` files to ONNX by
//! `perception/reference/mediapipe/convert.sh`): the region of interest, the
//! rotated-ROI warp into the model's input tensor, and the decoding of every
//! output, in pure Rust; the model wrappers (`PoseLandmarker`,
//! `HandLandmarker`, `PalmDetector`) need the feature `onnx`.
//!
//! Everything equals `perception/reference/mediapipe/mp_reference.py`, the
//! numpy port of MediaPipe's CPU graphs (`graphs/*.pbtxt`) that is itself
//! cross-checked against the MediaPipe runtime
//! (`tests/data/mediapipe/mediapipe_runtime_crosscheck.json`): the ROI
//! arithmetic in `f64`, the tensor in `f64` rounded to `f32` once, the decoding
//! in `f32` like the C++ calculators.
//!
//! ```
//! use hrc_perception::ImageView;
//! use hrc_perception::mediapipe::{Border, POSE_INPUT_SIZE, Roi, image_to_tensor};
//!
//! let (w, h) = (640, 480);
//! let rgb = vec![128u8; w * h * 3];
//! let image = ImageView::rgb(&rgb, w, h)?;
//! // A person detector's box, in pixels: the first ROI of a track.
//! let roi = Roi::from_person_box_px([200.0, 80.0, 320.0, 440.0], w, h)?;
//! let mut input = vec![0f32; POSE_INPUT_SIZE * POSE_INPUT_SIZE * 3];
//! let padding = image_to_tensor(
//!     &image, &roi, POSE_INPUT_SIZE, POSE_INPUT_SIZE, Border::Replicate, &mut input,
//! )?;
//! assert_eq!(padding.left, 0.0); // the ROI is square: no letterbox
//! assert!((input[0] - 128.0 / 255.0).abs() < 1e-6);
//! # Ok::<(), hrc_perception::Error>(())
//! ```
//!
//! With the models (feature `onnx`; `convert.sh` made them), tracking one
//! person:
//!
//! ```no_run
//! # #[cfg(feature = "onnx")]
//! # fn main() -> hrc_perception::Result<()> {
//! use hrc_perception::mediapipe::{MediaPipeModel, PoseLandmarker, Roi, default_cache_dir};
//! use hrc_perception::onnx::ModelOptions;
//! use hrc_perception::{ImageView, Layout};
//!
//! let path = MediaPipeModel::PoseLandmarkFull.path_in(&default_cache_dir());
//! let pose = PoseLandmarker::load(path, &ModelOptions::default())?;
//! let frame = hrc_perception::view::load_rgb("frame.png")?;
//! let image = ImageView::from_rgb_image(&frame)?;
//! let mut roi = Roi::FULL_FRAME;
//! let p = pose.detect(&image, &roi)?;
//! if p.is_present() {
//!     let coco = p.keypoints(Layout::Coco17, 0.5)?; // 17 joints, None if not visible
//!     println!("nose {:?}", coco[0]);
//!     roi = p.next_roi; // the next frame's ROI
//! }
//! # let _ = roi;
//! # Ok(())
//! # }
//! # #[cfg(not(feature = "onnx"))]
//! # fn main() {}
//! ```
//!
//! # Coordinates
//! * A [`Roi`] is MediaPipe's `NormalizedRect`: centre and size divided by the
//!   image width and height, rotation in radians, positive clockwise on screen
//!   (y points down).
//! * Landmarks come both normalized (`x_norm = x_px / width`) and in pixels.
//!   MediaPipe hands `x_norm * width` to OpenCV as a pixel *index* position, so
//!   `x_px` is in the convention of [`crate::Keypoint2d`] (pixel centres at
//!   integers) as far as MediaPipe's own sampling goes.
//! * World landmarks are metres, origin between the hips (pose) or at the
//!   hand's centre (hands), axes those of the image (x right, y down, z away
//!   from the camera) after undoing the ROI rotation.
//!
//! # Tracking without pose detection
//! `pose_detection.tflite` does not convert to ONNX, so the first ROI comes
//! from a person detector's box ([`Roi::from_person_box_px`]), a known box
//! ([`Roi::from_center_size_px`]) or the whole frame ([`Roi::FULL_FRAME`]);
//! every later frame uses the previous result's [`PoseLandmarks::next_roi`]
//! (MediaPipe's `pose_landmarks_to_roi`) while [`PoseLandmarks::is_present`].
//! Hands: [`PalmDetection::hand_roi`] first, then
//! [`HandLandmarks::next_roi`].
//!
//! # Deviations from MediaPipe
//! * The warp computes bilinear taps in `f64` at the exact source position;
//!   OpenCV's `warpPerspective` (MediaPipe's CPU path) quantizes position and
//!   weights to 1/32 pixel and rounds the warped image to `u8`. The landmarks
//!   move by up to about a pixel (see the cross-check JSON).
//! * No temporal filtering: MediaPipe's `LandmarksSmoothingCalculator`,
//!   `VisibilitySmoothingCalculator` and segmentation smoothing are not ported;
//!   the segmentation output is not decoded.
//! * The ROI arithmetic is `f64` (MediaPipe: `f32`).
//! * Hands: no `AssociationNormRectCalculator` (de-duplicating tracked hands
//!   against new palms) and no `ClipDetectionVectorSize` (the caller keeps as
//!   many palms as it wants; they are sorted by score).

mod hand;
#[cfg(feature = "onnx")]
mod models;
mod palm;
mod pose;
mod roi;
mod tensor;

pub use hand::{
    HAND_NAMES, HAND_NORMALIZE_Z, HAND_PRESENCE_THRESHOLD, HandLandmarks, HandRawOutputs,
    Handedness, decode_hand, hand_roi_from_landmarks,
};
#[cfg(feature = "onnx")]
#[cfg_attr(docsrs, doc(cfg(feature = "onnx")))]
pub use models::{HandLandmarker, PalmDetector, PoseLandmarker};
pub use palm::{
    PALM_MIN_SCORE, PALM_NMS_IOU, PALM_NUM_ANCHORS, PALM_NUM_COORDS, PALM_NUM_KEYPOINTS,
    PalmCandidate, PalmDetection, decode_palm_candidates, decode_palms, palm_anchors, weighted_nms,
};
pub use pose::{
    HeatmapRefinement, POSE_AUXILIARY, POSE_HEATMAP_KERNEL, POSE_HEATMAP_MIN_CONFIDENCE,
    POSE_NUM_BODY, POSE_NUM_LANDMARKS, POSE_PRESENCE_THRESHOLD, POSE_ROI_SCALE, PoseLandmarks,
    PoseRawOutputs, decode_pose, pose_roi_from_landmarks, refine_from_heatmap,
};
pub use roi::{PERSON_BOX_SCALE, RectTransform, Roi, normalize_radians};
pub use tensor::{Border, LetterboxPadding, TensorRoi, image_to_tensor, pad_roi};

/// Side of `pose_landmark_full`'s square input (`input_1 [1, 256, 256, 3]`).
pub const POSE_INPUT_SIZE: usize = 256;
/// Side of `hand_landmark_full` / `_lite`'s square input (`[1, 224, 224, 3]`).
pub const HAND_INPUT_SIZE: usize = 224;
/// Side of `palm_detection_full` / `_lite`'s square input (`[1, 192, 192, 3]`).
pub const PALM_INPUT_SIZE: usize = 192;

/// The environment variable that names the model cache explicitly (see
/// [`default_cache_dir`]).
pub const CACHE_ENV: &str = "HRC_PERCEPTION_CACHE";

/// The folder under the user's cache folder that holds this crate's cache.
pub const CACHE_FOLDER: &str = "hrc-perception";

/// Where the converted models are looked for by default (they are in its
/// `models/` folder, [`MediaPipeModel::path_in`]):
///
/// 1. `$HRC_PERCEPTION_CACHE`, when set and not empty;
/// 2. else the user's cache folder (the XDG base directory rule):
///    `$XDG_CACHE_HOME/hrc-perception` when `XDG_CACHE_HOME` is an absolute
///    path, else `$HOME/.cache/hrc-perception`;
/// 3. else (no home folder) `.cache/hrc-perception` in the current folder.
///
/// `convert.sh` writes to `$HRC_PERCEPTION_CACHE`, else to the development
/// checkout's git-ignored `.cache/hrc-perception`; the crate's own tests,
/// benches and examples read that same folder. To use models converted into
/// a checkout from another program, set `HRC_PERCEPTION_CACHE` to it, or
/// pass the folder to [`MediaPipeModel::path_in`] directly.
#[must_use]
pub fn default_cache_dir() -> std::path::PathBuf {
    let var = |name: &str| std::env::var_os(name).filter(|v| !v.is_empty());
    if let Some(p) = var(CACHE_ENV) {
        return p.into();
    }
    if let Some(xdg) = var("XDG_CACHE_HOME").map(std::path::PathBuf::from)
        && xdg.is_absolute()
    {
        return xdg.join(CACHE_FOLDER);
    }
    match var("HOME") {
        Some(home) => std::path::Path::new(&home)
            .join(".cache")
            .join(CACHE_FOLDER),
        None => std::path::Path::new(".cache").join(CACHE_FOLDER),
    }
}

/// The converted models `convert.sh` writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MediaPipeModel {
    /// `pose_landmark_full.onnx`: input `input_1` `[1, 256, 256, 3]`.
    PoseLandmarkFull,
    /// `hand_landmark_full.onnx`: input `input_1` `[1, 224, 224, 3]`.
    HandLandmarkFull,
    /// `hand_landmark_lite.onnx`: as the full one, smaller.
    HandLandmarkLite,
    /// `palm_detection_full.onnx`: input `input_1` `[1, 192, 192, 3]`.
    PalmDetectionFull,
    /// `palm_detection_lite.onnx`: as the full one, smaller.
    PalmDetectionLite,
}

impl MediaPipeModel {
    /// The file name, e.g. `pose_landmark_full.onnx`.
    #[must_use]
    pub fn file_name(self) -> &'static str {
        match self {
            Self::PoseLandmarkFull => "pose_landmark_full.onnx",
            Self::HandLandmarkFull => "hand_landmark_full.onnx",
            Self::HandLandmarkLite => "hand_landmark_lite.onnx",
            Self::PalmDetectionFull => "palm_detection_full.onnx",
            Self::PalmDetectionLite => "palm_detection_lite.onnx",
        }
    }

    /// `cache/models/<file name>`.
    #[must_use]
    pub fn path_in(self, cache: &std::path::Path) -> std::path::PathBuf {
        cache.join("models").join(self.file_name())
    }
}

/// One landmark of a pose or a hand.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Landmark {
    /// x in image pixels (`x_norm * width`, in `f32`).
    pub x_px: f32,
    /// y in image pixels (`y_norm * height`).
    pub y_px: f32,
    /// Depth in pixels of the image width (`z_norm * width`): relative to the
    /// hips (pose) or the wrist (hands); smaller is closer to the camera.
    pub z_px: f32,
    /// x divided by the image width (MediaPipe's `NormalizedLandmark.x`).
    pub x_norm: f32,
    /// y divided by the image height.
    pub y_norm: f32,
    /// Depth on the scale of `x_norm` (MediaPipe's `NormalizedLandmark.z`).
    pub z_norm: f32,
    /// Probability that the landmark is visible (not occluded), after the
    /// sigmoid. Hands have no per-landmark visibility: their hand presence.
    pub visibility: f32,
    /// Probability that the landmark is inside the image, after the sigmoid.
    /// Hands: their hand presence.
    pub presence: f32,
}

impl Landmark {
    /// The landmark as a [`crate::Keypoint2d`] (pixels, confidence =
    /// visibility).
    #[must_use]
    pub fn keypoint(&self) -> crate::Keypoint2d {
        crate::Keypoint2d {
            x: self.x_px,
            y: self.y_px,
            confidence: self.visibility,
        }
    }
}

/// `x` as `f32` from an output buffer, or an error naming the output.
pub(crate) fn at(data: &[f32], i: usize, output: &str) -> crate::Result<f32> {
    data.get(i).copied().ok_or_else(|| crate::Error::Output {
        output: output.to_owned(),
        message: format!("index {i} out of {} values", data.len()),
    })
}

/// Checks that an output has `n` values.
pub(crate) fn expect_len(data: &[f32], n: usize, output: &str, what: &str) -> crate::Result<()> {
    if data.len() == n {
        Ok(())
    } else {
        Err(crate::Error::Output {
            output: output.to_owned(),
            message: format!("expected {n} values ({what}), got {}", data.len()),
        })
    }
}

/// The numerically plain sigmoid MediaPipe uses, in `f32`.
pub(crate) fn sigmoid(x: f32) -> f32 {
    1.0 / (1.0 + (-x).exp())
}

/// Checks an image size for the decoders.
pub(crate) fn check_image_size(image_w: usize, image_h: usize) -> crate::Result<()> {
    if image_w == 0 || image_h == 0 {
        return Err(crate::Error::Parameter {
            name: "image size",
            value: format!("{image_w} x {image_h}"),
            why: "must not be empty",
        });
    }
    Ok(())
}
