//! `hand_landmark_full` / `_lite`'s outputs: `TensorsToLandmarks` (z / 0.4),
//! letterbox removal, projection, world landmarks, handedness and
//! `HandLandmarksToRectCalculator` for the next frame's ROI.

use std::f64::consts::FRAC_PI_2;

use crate::error::Result;

use super::pose::{landmark, project, rotate_world};
use super::{Landmark, RectTransform, Roi, TensorRoi, at, expect_len, normalize_radians};

/// The 21 hand landmarks' names, in model order.
pub const HAND_NAMES: [&str; 21] = [
    "wrist",
    "thumb_cmc",
    "thumb_mcp",
    "thumb_ip",
    "thumb_tip",
    "index_finger_mcp",
    "index_finger_pip",
    "index_finger_dip",
    "index_finger_tip",
    "middle_finger_mcp",
    "middle_finger_pip",
    "middle_finger_dip",
    "middle_finger_tip",
    "ring_finger_mcp",
    "ring_finger_pip",
    "ring_finger_dip",
    "ring_finger_tip",
    "pinky_mcp",
    "pinky_pip",
    "pinky_dip",
    "pinky_tip",
];

/// `TensorsToLandmarksCalculator`'s `normalize_z` in the hand graph.
pub const HAND_NORMALIZE_Z: f32 = 0.4;
/// The hand graph's `ThresholdingCalculator` on hand presence: below it the
/// hand is lost and tracking restarts from palm detection.
pub const HAND_PRESENCE_THRESHOLD: f32 = 0.5;

const HAND_NUM_LANDMARKS: usize = 21;

/// The landmarks `HandLandmarksToRectCalculator` uses (wrist, thumb CMC, MCP
/// and IP, and the MCP and PIP joints of the four fingers).
const PARTIAL: [usize; 12] = [0, 1, 2, 3, 5, 6, 9, 10, 13, 14, 17, 18];

/// `hand_landmark_full`'s raw outputs for one ROI.
#[derive(Clone, Copy, Debug)]
pub struct HandRawOutputs<'a> {
    /// `Identity` `[1, 63]`: 21 x (x, y, z) in tensor pixels.
    pub landmarks: &'a [f32],
    /// `Identity_1` `[1, 1]`: hand presence (a probability).
    pub presence: f32,
    /// `Identity_2` `[1, 1]`: probability of the label "Left".
    pub left_probability: f32,
    /// `Identity_3` `[1, 63]`: 21 x (x, y, z) world landmarks, metres.
    pub world: &'a [f32],
}

/// MediaPipe's handedness label. MediaPipe assumes a mirrored (selfie)
/// image: in an unmirrored camera image its "Left" is the person's right hand.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Handedness {
    /// The label "Left" (index 0).
    Left,
    /// The label "Right" (index 1).
    Right,
}

/// One hand: 21 landmarks, their world coordinates, presence, handedness and
/// the ROI for the next frame.
#[derive(Clone, Debug, PartialEq)]
pub struct HandLandmarks {
    /// The 21 landmarks ([`HAND_NAMES`]); `visibility` and `presence` are the
    /// hand's presence.
    pub landmarks: Vec<Landmark>,
    /// The 21 world landmarks `[x, y, z]`, metres, the image's axes after
    /// undoing the ROI rotation.
    pub world_m: Vec<[f32; 3]>,
    /// Hand presence, a probability.
    pub presence: f32,
    /// The more probable label.
    pub handedness: Handedness,
    /// Probability of the label "Left".
    pub left_probability: f32,
    /// The ROI the model saw.
    pub roi: Roi,
    /// The next frame's ROI (`hand_landmark_landmarks_to_roi`).
    pub next_roi: Roi,
}

impl HandLandmarks {
    /// Whether presence reaches [`HAND_PRESENCE_THRESHOLD`].
    #[must_use]
    pub fn is_present(&self) -> bool {
        self.presence >= HAND_PRESENCE_THRESHOLD
    }
}

/// `HandLandmarksToRectCalculator` on the image-normalized landmarks `xy`
/// (21), then `RectTransformation` scale 2, shift y -0.1, square: the rotation
/// points from the wrist to the mean of the index/ring MCP midpoint and the
/// middle MCP; the box is the rotated bounding box of landmarks 0, 1, 2, 3, 5,
/// 6, 9, 10, 13, 14, 17 and 18.
///
/// # Errors
/// Fewer than 21 landmarks, or an empty image.
pub fn hand_roi_from_landmarks(xy: &[[f32; 2]], image_w: usize, image_h: usize) -> Result<Roi> {
    super::check_image_size(image_w, image_h)?;
    let (iw, ih) = (image_w as f64, image_h as f64);
    let mut px = [0f64; PARTIAL.len()];
    let mut py = [0f64; PARTIAL.len()];
    for ((x, y), &i) in px.iter_mut().zip(py.iter_mut()).zip(&PARTIAL) {
        let p = xy.get(i).ok_or_else(|| crate::Error::Parameter {
            name: "hand landmarks",
            value: xy.len().to_string(),
            why: "need 21",
        })?;
        *x = f64::from(p[0]);
        *y = f64::from(p[1]);
    }
    // Partial indices 4, 6, 8: the index, middle and ring MCPs.
    let (x0, y0) = (px[0] * iw, py[0] * ih);
    let x1 = ((px[4] + px[8]) / 2.0 + px[6]) / 2.0 * iw;
    let y1 = ((py[4] + py[8]) / 2.0 + py[6]) / 2.0 * ih;
    let rot = normalize_radians(FRAC_PI_2 - (-(y1 - y0)).atan2(x1 - x0));
    let rev = normalize_radians(-rot);
    let range = |v: &[f64]| {
        v.iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
                (lo.min(x), hi.max(x))
            })
    };
    let ((xlo, xhi), (ylo, yhi)) = (range(&px), range(&py));
    let (acx, acy) = ((xhi + xlo) / 2.0, (yhi + ylo) / 2.0);
    let (cr, sr) = (rev.cos(), rev.sin());
    let mut qx = [0f64; PARTIAL.len()];
    let mut qy = [0f64; PARTIAL.len()];
    for (((x, y), qx), qy) in px.iter().zip(&py).zip(qx.iter_mut()).zip(qy.iter_mut()) {
        let (ox, oy) = ((x - acx) * iw, (y - acy) * ih);
        *qx = ox * cr - oy * sr;
        *qy = ox * sr + oy * cr;
    }
    let ((qxlo, qxhi), (qylo, qyhi)) = (range(&qx), range(&qy));
    let (pcx, pcy) = ((qxhi + qxlo) / 2.0, (qyhi + qylo) / 2.0);
    let (c, s) = (rot.cos(), rot.sin());
    let cx = pcx * c - pcy * s + iw * acx;
    let cy = pcx * s + pcy * c + ih * acy;
    Roi {
        x_center: cx / iw,
        y_center: cy / ih,
        width: (qxhi - qxlo) / iw,
        height: (qyhi - qylo) / ih,
        rotation_rad: rot,
    }
    .transform(&RectTransform::HAND_FROM_LANDMARKS, image_w, image_h)
}

/// Decodes `hand_landmark_full`'s outputs for the tensor `tensor` was cut
/// from, in an image of `image_w` x `image_h`.
///
/// # Errors
/// Outputs of the wrong size, or an empty image.
pub fn decode_hand(
    raw: &HandRawOutputs<'_>,
    tensor: &TensorRoi,
    image_w: usize,
    image_h: usize,
) -> Result<HandLandmarks> {
    super::check_image_size(image_w, image_h)?;
    expect_len(
        raw.landmarks,
        HAND_NUM_LANDMARKS * 3,
        "Identity",
        "21 landmarks x 3",
    )?;
    expect_len(
        raw.world,
        HAND_NUM_LANDMARKS * 3,
        "Identity_3",
        "21 landmarks x 3",
    )?;
    let input = super::HAND_INPUT_SIZE as f32;
    let mut landmarks = Vec::with_capacity(HAND_NUM_LANDMARKS);
    let mut world_m = Vec::with_capacity(HAND_NUM_LANDMARKS);
    for i in 0..HAND_NUM_LANDMARKS {
        let x = at(raw.landmarks, 3 * i, "Identity")? / input;
        let y = at(raw.landmarks, 3 * i + 1, "Identity")? / input;
        let z = at(raw.landmarks, 3 * i + 2, "Identity")? / input / HAND_NORMALIZE_Z;
        let n = project(x, y, z, tensor);
        landmarks.push(landmark(n, raw.presence, raw.presence, image_w, image_h));
        let w = [
            at(raw.world, 3 * i, "Identity_3")?,
            at(raw.world, 3 * i + 1, "Identity_3")?,
            at(raw.world, 3 * i + 2, "Identity_3")?,
        ];
        world_m.push(rotate_world(w, tensor.roi.rotation_rad));
    }
    let xy: Vec<[f32; 2]> = landmarks.iter().map(|l| [l.x_norm, l.y_norm]).collect();
    let next_roi = hand_roi_from_landmarks(&xy, image_w, image_h)?;
    let p_left = f64::from(raw.left_probability);
    let handedness = if p_left >= 1.0 - p_left {
        Handedness::Left
    } else {
        Handedness::Right
    };
    Ok(HandLandmarks {
        landmarks,
        world_m,
        presence: raw.presence,
        handedness,
        left_probability: raw.left_probability,
        roi: tensor.roi,
        next_roi,
    })
}
