//! RealSense-style intrinsics, with projection and deprojection exactly as librealsense does them.
//!
//! The arithmetic follows `rs2_project_point_to_pixel` and `rs2_deproject_pixel_to_point`
//! of librealsense 2.5x (`include/librealsense2/rsutil.h`) operation for operation in `f32`, so
//! results agree with librealsense to the last bit (the `librealsense` test checks this against
//! `pyrealsense2` 2.59.1 output). In particular:
//!
//! - `brown_conrady` deprojection undoes the distortion with librealsense's fixed ten
//!   fixed-point iterations (OpenCV's `undistortPoints` scheme);
//! - `inverse_brown_conrady` deprojection runs the same ten iterations on librealsense's
//!   variant of the update (the one that divides by the radial factor before the tangential
//!   terms), and its projection applies the radial factor before the tangential terms
//!   ("modified" Brown-Conrady), as librealsense does.

use crate::error::{Error, Result};

/// The lens distortion model of a stream, as librealsense names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum Distortion {
    /// Rectilinear image (`RS2_DISTORTION_NONE`).
    #[default]
    None,
    /// Brown-Conrady (`RS2_DISTORTION_BROWN_CONRADY`), what D400 depth streams report.
    BrownConrady,
    /// Inverse Brown-Conrady (`RS2_DISTORTION_INVERSE_BROWN_CONRADY`), what D435 colour
    /// streams report.
    InverseBrownConrady,
}

impl Distortion {
    /// The librealsense-style name: `none`, `brown_conrady`, `inverse_brown_conrady`.
    pub fn name(self) -> &'static str {
        match self {
            Self::None => "none",
            Self::BrownConrady => "brown_conrady",
            Self::InverseBrownConrady => "inverse_brown_conrady",
        }
    }
}

impl core::str::FromStr for Distortion {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self> {
        match s {
            "none" => Ok(Self::None),
            "brown_conrady" => Ok(Self::BrownConrady),
            "inverse_brown_conrady" => Ok(Self::InverseBrownConrady),
            other => Err(Error::UnknownDistortion(other.to_owned())),
        }
    }
}

impl core::fmt::Display for Distortion {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.name())
    }
}

/// Pinhole intrinsics with distortion, field for field `rs2_intrinsics`.
///
/// The JSON form (feature `serde`) is
/// `{"width":640,"height":480,"ppx":..,"ppy":..,"fx":..,"fy":..,"model":"brown_conrady","coeffs":[k1,k2,p1,p2,k3]}`;
/// `model` defaults to `none` and `coeffs` to zeros.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct Intrinsics {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Principal point, pixels from the left edge (pixel centres at integers).
    pub ppx: f32,
    /// Principal point, pixels from the top edge.
    pub ppy: f32,
    /// Focal length in multiples of the pixel width.
    pub fx: f32,
    /// Focal length in multiples of the pixel height.
    pub fy: f32,
    /// The distortion model.
    #[cfg_attr(feature = "serde", serde(default))]
    pub model: Distortion,
    /// `[k1, k2, p1, p2, k3]`.
    #[cfg_attr(feature = "serde", serde(default))]
    pub coeffs: [f32; 5],
}

impl Intrinsics {
    /// Undistorted pinhole intrinsics.
    pub fn pinhole(width: u32, height: u32, fx: f32, fy: f32, ppx: f32, ppy: f32) -> Self {
        Self {
            width,
            height,
            ppx,
            ppy,
            fx,
            fy,
            model: Distortion::None,
            coeffs: [0.0; 5],
        }
    }

    /// The colour stream of a D435 at 640 x 480 as librealsense typically reports it
    /// (fx = fy = 615, principal point at the centre, inverse Brown-Conrady with zero
    /// coefficients).
    pub fn d435_colour_640x480() -> Self {
        Self {
            width: 640,
            height: 480,
            ppx: 319.5,
            ppy: 239.5,
            fx: 615.0,
            fy: 615.0,
            model: Distortion::InverseBrownConrady,
            coeffs: [0.0; 5],
        }
    }

    /// Checks that the intrinsics describe a camera: a non-empty image, positive finite focal
    /// lengths, finite principal point and coefficients.
    pub fn validate(&self) -> Result<()> {
        let bad = |field, value: String, why| Err(Error::Intrinsics { field, value, why });
        if self.width == 0 {
            return bad("width", self.width.to_string(), "must be at least 1");
        }
        if self.height == 0 {
            return bad("height", self.height.to_string(), "must be at least 1");
        }
        for (field, v) in [("fx", self.fx), ("fy", self.fy)] {
            if !(v.is_finite() && v > 0.0) {
                return bad(field, v.to_string(), "must be positive and finite");
            }
        }
        for (field, v) in [("ppx", self.ppx), ("ppy", self.ppy)] {
            if !v.is_finite() {
                return bad(field, v.to_string(), "must be finite");
            }
        }
        const NAMES: [&str; 5] = [
            "coeffs[0]",
            "coeffs[1]",
            "coeffs[2]",
            "coeffs[3]",
            "coeffs[4]",
        ];
        for (field, v) in NAMES.into_iter().zip(self.coeffs) {
            if !v.is_finite() {
                return bad(field, v.to_string(), "must be finite");
            }
        }
        Ok(())
    }

    /// The normalised image coordinates `(x, y)` (the point at depth 1) seen at `pixel`,
    /// with the distortion undone: `rs2_deproject_pixel_to_point` at depth 1.
    pub fn undistort(&self, pixel: [f32; 2]) -> [f32; 2] {
        let c = &self.coeffs;
        let mut x = (pixel[0] - self.ppx) / self.fx;
        let mut y = (pixel[1] - self.ppy) / self.fy;
        // All-zero coefficients leave every iteration at the starting point (icdist = 1,
        // no tangential terms), so skipping the loop gives the same bits.
        if self.coeffs == [0.0; 5] {
            return [x, y];
        }
        match self.model {
            Distortion::None => {}
            Distortion::InverseBrownConrady => {
                let (x0, y0) = (x, y);
                for _ in 0..10 {
                    let r2 = x * x + y * y;
                    let icdist = 1.0f32 / (1.0 + ((c[4] * r2 + c[1]) * r2 + c[0]) * r2);
                    let xq = x / icdist;
                    let yq = y / icdist;
                    let delta_x = 2.0 * c[2] * xq * yq + c[3] * (r2 + 2.0 * xq * xq);
                    let delta_y = 2.0 * c[3] * xq * yq + c[2] * (r2 + 2.0 * yq * yq);
                    x = (x0 - delta_x) * icdist;
                    y = (y0 - delta_y) * icdist;
                }
            }
            Distortion::BrownConrady => {
                let (x0, y0) = (x, y);
                for _ in 0..10 {
                    let r2 = x * x + y * y;
                    let icdist = 1.0f32 / (1.0 + ((c[4] * r2 + c[1]) * r2 + c[0]) * r2);
                    let delta_x = 2.0 * c[2] * x * y + c[3] * (r2 + 2.0 * x * x);
                    let delta_y = 2.0 * c[3] * x * y + c[2] * (r2 + 2.0 * y * y);
                    x = (x0 - delta_x) * icdist;
                    y = (y0 - delta_y) * icdist;
                }
            }
        }
        [x, y]
    }

    /// The camera-frame point (metres, OpenCV axes) seen at `pixel` with depth `depth_m`
    /// (the z coordinate, as RealSense depth is): `rs2_deproject_pixel_to_point`.
    pub fn deproject(&self, pixel: [f32; 2], depth_m: f32) -> [f32; 3] {
        let [x, y] = self.undistort(pixel);
        [depth_m * x, depth_m * y, depth_m]
    }

    /// The pixel at which the camera-frame point `point_m` is seen:
    /// `rs2_project_point_to_pixel`. The point must be in front of the camera (z > 0): like
    /// librealsense, this does not check, and z = 0 gives non-finite pixels. Use
    /// [`Intrinsics::try_project`] for points that may be behind the camera.
    pub fn project(&self, point_m: [f32; 3]) -> [f32; 2] {
        let c = &self.coeffs;
        let mut x = point_m[0] / point_m[2];
        let mut y = point_m[1] / point_m[2];
        match self.model {
            Distortion::None => {}
            Distortion::InverseBrownConrady => {
                let r2 = x * x + y * y;
                let f = 1.0 + c[0] * r2 + c[1] * r2 * r2 + c[4] * r2 * r2 * r2;
                x *= f;
                y *= f;
                let dx = x + 2.0 * c[2] * x * y + c[3] * (r2 + 2.0 * x * x);
                let dy = y + 2.0 * c[3] * x * y + c[2] * (r2 + 2.0 * y * y);
                x = dx;
                y = dy;
            }
            Distortion::BrownConrady => {
                let r2 = x * x + y * y;
                let f = 1.0 + c[0] * r2 + c[1] * r2 * r2 + c[4] * r2 * r2 * r2;
                let xf = x * f;
                let yf = y * f;
                let dx = xf + 2.0 * c[2] * x * y + c[3] * (r2 + 2.0 * x * x);
                let dy = yf + 2.0 * c[3] * x * y + c[2] * (r2 + 2.0 * y * y);
                x = dx;
                y = dy;
            }
        }
        [x * self.fx + self.ppx, y * self.fy + self.ppy]
    }

    /// [`Intrinsics::project`] for a point in front of the camera with a finite result, else
    /// `None`.
    pub fn try_project(&self, point_m: [f32; 3]) -> Option<[f32; 2]> {
        if point_m[2].is_nan() || point_m[2] <= 0.0 {
            return None;
        }
        let p = self.project(point_m);
        p.iter().all(|c| c.is_finite()).then_some(p)
    }

    /// The viewing ray through `pixel` as an `f64` direction with z = 1 (camera frame).
    pub fn ray(&self, pixel: [f32; 2]) -> [f64; 3] {
        let [x, y] = self.undistort(pixel);
        [f64::from(x), f64::from(y), 1.0]
    }
}
