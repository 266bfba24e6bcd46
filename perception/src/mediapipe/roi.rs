//! MediaPipe's regions of interest (`NormalizedRect`) and the calculators that
//! make them: `RectTransformationCalculator`, `AlignmentPointsRectsCalculator`.

use std::f64::consts::PI;

use crate::error::{Error, Result};

/// MediaPipe's `NormalizedRect`: a rotated rectangle in an image, centre and
/// size divided by the image's width and height.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Roi {
    /// Centre x / image width.
    pub x_center: f64,
    /// Centre y / image height.
    pub y_center: f64,
    /// Width / image width.
    pub width: f64,
    /// Height / image height.
    pub height: f64,
    /// Rotation in radians, positive clockwise on screen (y points down); the
    /// model sees the ROI rotated back upright.
    pub rotation_rad: f64,
}

/// A person box is widened to a square of its long side times this before it
/// becomes a pose ROI: MediaPipe's pose ROI is 1.25 x the detector's
/// body-enclosing circle (`pose_detection_to_roi`, `RectTransformation` scale
/// 1.25), and that circle's diameter is about the body's height.
pub const PERSON_BOX_SCALE: f64 = 1.25;

/// A `RectTransformationCalculator`'s options (no extra rotation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RectTransform {
    /// Width factor.
    pub scale_x: f64,
    /// Height factor.
    pub scale_y: f64,
    /// Shift along the rotated x axis, in ROI widths.
    pub shift_x: f64,
    /// Shift along the rotated y axis, in ROI heights.
    pub shift_y: f64,
    /// Make the ROI square on its longer side (in pixels) before scaling.
    pub square_long: bool,
}

impl RectTransform {
    /// `pose_landmarks_to_roi`: scale 1.25, square.
    pub const POSE_FROM_LANDMARKS: Self = Self {
        scale_x: super::POSE_ROI_SCALE,
        scale_y: super::POSE_ROI_SCALE,
        shift_x: 0.0,
        shift_y: 0.0,
        square_long: true,
    };
    /// `hand_landmark_landmarks_to_roi`: scale 2.0, shift y -0.1, square.
    pub const HAND_FROM_LANDMARKS: Self = Self {
        scale_x: 2.0,
        scale_y: 2.0,
        shift_x: 0.0,
        shift_y: -0.1,
        square_long: true,
    };
    /// `palm_detection_detection_to_roi`: scale 2.6, shift y -0.5, square.
    pub const HAND_FROM_PALM: Self = Self {
        scale_x: 2.6,
        scale_y: 2.6,
        shift_x: 0.0,
        shift_y: -0.5,
        square_long: true,
    };
}

/// MediaPipe's `NormalizeRadians`: wraps an angle to `[-pi, pi)`.
#[must_use]
pub fn normalize_radians(angle_rad: f64) -> f64 {
    angle_rad - 2.0 * PI * ((angle_rad - (-PI)) / (2.0 * PI)).floor()
}

fn check_size(image_w: usize, image_h: usize) -> Result<(f64, f64)> {
    super::check_image_size(image_w, image_h)?;
    Ok((image_w as f64, image_h as f64))
}

impl Roi {
    /// The whole image, upright (MediaPipe's default when no ROI is given).
    pub const FULL_FRAME: Roi = Roi {
        x_center: 0.5,
        y_center: 0.5,
        width: 1.0,
        height: 1.0,
        rotation_rad: 0.0,
    };

    /// A ROI from its centre and size in pixels.
    ///
    /// # Errors
    /// An empty image, or a size that is not positive and finite.
    pub fn from_center_size_px(
        center_px: [f64; 2],
        size_px: [f64; 2],
        rotation_rad: f64,
        image_w: usize,
        image_h: usize,
    ) -> Result<Self> {
        let (w, h) = check_size(image_w, image_h)?;
        let finite = center_px.iter().chain(&size_px).all(|v| v.is_finite());
        if !finite || size_px.iter().any(|v| *v <= 0.0) || !rotation_rad.is_finite() {
            return Err(Error::Parameter {
                name: "roi",
                value: format!("centre {center_px:?} size {size_px:?} rotation {rotation_rad}"),
                why: "must be finite with a positive size",
            });
        }
        Ok(Self {
            x_center: center_px[0] / w,
            y_center: center_px[1] / h,
            width: size_px[0] / w,
            height: size_px[1] / h,
            rotation_rad,
        })
    }

    /// A pose ROI from a person detector's box `[x_min, y_min, x_max, y_max]`
    /// in pixels: same centre, a square of the long side times
    /// [`PERSON_BOX_SCALE`], upright.
    ///
    /// # Errors
    /// An empty image, or a box that is not finite with a positive size.
    pub fn from_person_box_px(xyxy_px: [f64; 4], image_w: usize, image_h: usize) -> Result<Self> {
        let [x0, y0, x1, y1] = xyxy_px;
        // `!(>)` so that NaN is refused too.
        if !(x1 > x0 && y1 > y0) {
            return Err(Error::Parameter {
                name: "person box",
                value: format!("{xyxy_px:?}"),
                why: "must be finite with x_max > x_min and y_max > y_min",
            });
        }
        let side = (x1 - x0).max(y1 - y0) * PERSON_BOX_SCALE;
        Self::from_center_size_px(
            [(x0 + x1) / 2.0, (y0 + y1) / 2.0],
            [side, side],
            0.0,
            image_w,
            image_h,
        )
    }

    /// `AlignmentPointsRectsCalculator`: centre at `p0`, a square of side
    /// `2 |p1 - p0|` (pixels), rotated so that `p0 -> p1` points at
    /// `target_angle_rad` (counter-clockwise from the x axis, y up; MediaPipe
    /// uses pi / 2). Points are normalized.
    ///
    /// # Errors
    /// An empty image.
    pub fn from_alignment_points(
        p0: [f64; 2],
        p1: [f64; 2],
        target_angle_rad: f64,
        image_w: usize,
        image_h: usize,
    ) -> Result<Self> {
        let (w, h) = check_size(image_w, image_h)?;
        let (x0, y0) = (p0[0] * w, p0[1] * h);
        let (x1, y1) = (p1[0] * w, p1[1] * h);
        let (dx, dy) = (x1 - x0, y1 - y0);
        let side = (dx * dx + dy * dy).sqrt() * 2.0;
        let rotation_rad = normalize_radians(target_angle_rad - (-dy).atan2(dx));
        Ok(Self {
            x_center: x0 / w,
            y_center: y0 / h,
            width: side / w,
            height: side / h,
            rotation_rad,
        })
    }

    /// `RectTransformationCalculator::TransformNormalizedRect`: shift along
    /// the rotated axes, square on the long side, scale.
    ///
    /// # Errors
    /// An empty image.
    pub fn transform(&self, t: &RectTransform, image_w: usize, image_h: usize) -> Result<Self> {
        let (iw, ih) = check_size(image_w, image_h)?;
        let Roi {
            mut x_center,
            mut y_center,
            mut width,
            mut height,
            rotation_rad: rot,
        } = *self;
        if rot == 0.0 {
            x_center += width * t.shift_x;
            y_center += height * t.shift_y;
        } else {
            let xs =
                (iw * width * t.shift_x * rot.cos() - ih * height * t.shift_y * rot.sin()) / iw;
            let ys =
                (iw * width * t.shift_x * rot.sin() + ih * height * t.shift_y * rot.cos()) / ih;
            x_center += xs;
            y_center += ys;
        }
        if t.square_long {
            let long_side = (width * iw).max(height * ih);
            width = long_side / iw;
            height = long_side / ih;
        }
        Ok(Self {
            x_center,
            y_center,
            width: width * t.scale_x,
            height: height * t.scale_y,
            rotation_rad: rot,
        })
    }

    /// The centre in pixels.
    #[must_use]
    pub fn center_px(&self, image_w: usize, image_h: usize) -> [f64; 2] {
        [
            self.x_center * image_w as f64,
            self.y_center * image_h as f64,
        ]
    }

    /// The size (width, height) in pixels.
    #[must_use]
    pub fn size_px(&self, image_w: usize, image_h: usize) -> [f64; 2] {
        [self.width * image_w as f64, self.height * image_h as f64]
    }

    /// Checks that the ROI can be sampled: finite, positive size.
    ///
    /// # Errors
    /// It cannot.
    pub fn validate(&self) -> Result<()> {
        let v = [
            self.x_center,
            self.y_center,
            self.width,
            self.height,
            self.rotation_rad,
        ];
        if v.iter().all(|x| x.is_finite()) && self.width > 0.0 && self.height > 0.0 {
            Ok(())
        } else {
            Err(Error::Parameter {
                name: "roi",
                value: format!("{self:?}"),
                why: "must be finite with a positive width and height",
            })
        }
    }
}
