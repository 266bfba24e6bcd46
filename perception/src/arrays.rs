//! `ndarray` interoperability (feature `ndarray`): results as arrays.
//!
//! The views borrow arrays in [`crate::view`] (`ImageView::from_array`,
//! `DepthView::from_array`); this module turns what the crate returns into
//! arrays: masks (`[height, width]`, 0 or 1), detections in ultralytics'
//! `Boxes.data` layout, keypoints and landmarks one row per point, lifted
//! joints with NaN where a joint is missing, and model outputs.
//! Geometry stays in plain arrays and `nalgebra` elsewhere; these are for
//! handing results to code that holds its data in `ndarray`.

use ndarray::{Array2, ArrayView2};

use crate::error::{Error, Result};
use crate::lift::Joint3d;
use crate::mask::MaskWindow;
use crate::mediapipe::{HandLandmarks, Landmark, PoseLandmarks};
use crate::rle::Mask;
use crate::yolo::Detection;

impl Mask {
    /// The mask as a `[height, width]` array of 0 and 1, borrowed.
    ///
    /// # Errors
    /// `data` does not hold `width * height` values (the fields are public,
    /// so a hand-made mask can disagree with itself).
    pub fn as_array(&self) -> Result<ArrayView2<'_, u8>> {
        ArrayView2::from_shape((self.height, self.width), &self.data).map_err(|_| Error::Buffer {
            what: "mask",
            message: format!(
                "{} values for {} x {} pixels",
                self.data.len(),
                self.width,
                self.height
            ),
        })
    }

    /// A mask from a `[height, width]` array, any layout: non-zero is set.
    #[must_use]
    pub fn from_array(array: ArrayView2<'_, u8>) -> Self {
        let (height, width) = array.dim();
        Self {
            width,
            height,
            data: array.iter().map(|&v| u8::from(v != 0)).collect(),
        }
    }
}

impl MaskWindow {
    /// The whole image's mask as a `[image_height, image_width]` array of 0
    /// and 1 (zero outside the window).
    #[must_use]
    pub fn to_array(&self) -> Array2<u8> {
        let mut out = Array2::zeros((self.image_height, self.image_width));
        for ((y, x), v) in out.indexed_iter_mut() {
            *v = u8::from(self.get(x, y));
        }
        out
    }
}

impl Detection {
    /// The keypoints as a `[k, 3]` array of `x, y, visibility` in original
    /// pixels (visibility NaN for 2-value keypoints); `[0, 3]` without.
    #[must_use]
    pub fn keypoints_array(&self) -> Array2<f32> {
        let mut out = Array2::zeros((self.keypoints.len(), 3));
        for (mut row, k) in out.rows_mut().into_iter().zip(&self.keypoints) {
            row.assign(&ndarray::aview1(&[
                k.xy[0],
                k.xy[1],
                k.visibility.unwrap_or(f32::NAN),
            ]));
        }
        out
    }
}

/// Detections as a `[n, 6]` array of `x1, y1, x2, y2, score, class` in
/// original pixels, ultralytics' `Results.boxes.data` layout.
#[must_use]
pub fn boxes_array(detections: &[Detection]) -> Array2<f32> {
    let mut out = Array2::zeros((detections.len(), 6));
    for (mut row, d) in out.rows_mut().into_iter().zip(detections) {
        let [x1, y1, x2, y2] = d.xyxy;
        row.assign(&ndarray::aview1(&[x1, y1, x2, y2, d.score, d.class as f32]));
    }
    out
}

/// Landmarks as a `[n, 5]` array of `x_norm, y_norm, z_norm, visibility,
/// presence` (MediaPipe's `NormalizedLandmark` fields, in its order).
#[must_use]
pub fn landmarks_array(landmarks: &[Landmark]) -> Array2<f32> {
    let mut out = Array2::zeros((landmarks.len(), 5));
    for (mut row, l) in out.rows_mut().into_iter().zip(landmarks) {
        row.assign(&ndarray::aview1(&[
            l.x_norm,
            l.y_norm,
            l.z_norm,
            l.visibility,
            l.presence,
        ]));
    }
    out
}

/// Points as a `[n, 3]` array.
#[must_use]
pub fn points_array(points: &[[f32; 3]]) -> Array2<f32> {
    Array2::from(points.to_vec())
}

impl PoseLandmarks {
    /// The 33 landmarks as a `[33, 5]` array ([`landmarks_array`]).
    #[must_use]
    pub fn landmarks_array(&self) -> Array2<f32> {
        landmarks_array(&self.landmarks)
    }

    /// The 33 world landmarks as a `[33, 3]` array, metres.
    #[must_use]
    pub fn world_array(&self) -> Array2<f32> {
        points_array(&self.world_m)
    }
}

impl HandLandmarks {
    /// The 21 landmarks as a `[21, 5]` array ([`landmarks_array`]).
    #[must_use]
    pub fn landmarks_array(&self) -> Array2<f32> {
        landmarks_array(&self.landmarks)
    }

    /// The 21 world landmarks as a `[21, 3]` array, metres.
    #[must_use]
    pub fn world_array(&self) -> Array2<f32> {
        points_array(&self.world_m)
    }
}

/// Lifted joints' camera-frame points as a `[n, 3]` array, metres; a
/// missing joint is a row of NaN.
#[must_use]
pub fn camera_array(joints: &[Joint3d]) -> Array2<f32> {
    joint_rows(joints, Joint3d::camera_m)
}

/// Lifted joints' world-frame points as a `[n, 3]` array, metres; a joint
/// that is missing, or was lifted without a `world_from_camera`, is NaN.
#[must_use]
pub fn world_array(joints: &[Joint3d]) -> Array2<f32> {
    joint_rows(joints, Joint3d::world_m)
}

fn joint_rows(joints: &[Joint3d], point: impl Fn(&Joint3d) -> Option<[f32; 3]>) -> Array2<f32> {
    points_array(
        &joints
            .iter()
            .map(|j| point(j).unwrap_or([f32::NAN; 3]))
            .collect::<Vec<_>>(),
    )
}

#[cfg(feature = "onnx")]
impl crate::onnx::Output {
    /// The output as an array of its shape, borrowed.
    ///
    /// # Errors
    /// The shape does not match the number of values.
    #[cfg_attr(docsrs, doc(cfg(all(feature = "onnx", feature = "ndarray"))))]
    pub fn as_array(&self) -> Result<ndarray::ArrayViewD<'_, f32>> {
        ndarray::ArrayViewD::from_shape(self.shape.as_slice(), &self.data).map_err(|_| {
            Error::Output {
                output: self.name.clone(),
                message: format!(
                    "shape {:?} does not hold its {} values",
                    self.shape,
                    self.data.len()
                ),
            }
        })
    }
}
