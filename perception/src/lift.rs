//! Lifting 2D keypoints to 3D with aligned depth: RealSense deprojection
//! (distortion undone exactly as librealsense does), a robust depth sample
//! around each keypoint, and the camera-to-world transform.
//!
//! [`Intrinsics::deproject`] follows `rs2_deproject_pixel_to_point` of
//! librealsense 2.5x operation for operation in `f32` (ten fixed-point
//! undistortion iterations for both Brown-Conrady models), so its output
//! agrees with pyrealsense2 to the bit. The same arithmetic lives in
//! `hrc-volumetric`; leaf crates do not depend on each other, so each keeps
//! its copy and each is tested against the same pyrealsense2 fixtures.

use crate::error::{Error, Result};
use crate::view::DepthView;

/// The lens model, as librealsense names it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Distortion {
    /// `RS2_DISTORTION_NONE`.
    #[default]
    None,
    /// `RS2_DISTORTION_BROWN_CONRADY` (D400 depth streams).
    BrownConrady,
    /// `RS2_DISTORTION_INVERSE_BROWN_CONRADY` (D435 colour streams).
    InverseBrownConrady,
}

/// Pinhole intrinsics with distortion, field for field `rs2_intrinsics`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Intrinsics {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Principal point x, pixels.
    pub ppx: f32,
    /// Principal point y, pixels.
    pub ppy: f32,
    /// Focal length x, pixels.
    pub fx: f32,
    /// Focal length y, pixels.
    pub fy: f32,
    /// Distortion model.
    pub model: Distortion,
    /// `[k1, k2, p1, p2, k3]`.
    pub coeffs: [f32; 5],
}

impl Intrinsics {
    /// Checks the intrinsics describe a camera.
    ///
    /// # Errors
    /// An empty image, a non-positive or non-finite focal length, a
    /// non-finite principal point or coefficient.
    pub fn validate(&self) -> Result<()> {
        let bad = |name, value: f32, why| {
            Err(Error::Parameter {
                name,
                value: value.to_string(),
                why,
            })
        };
        if self.width == 0 || self.height == 0 {
            return Err(Error::Parameter {
                name: "intrinsics size",
                value: format!("{}x{}", self.width, self.height),
                why: "must not be empty",
            });
        }
        if !(self.fx.is_finite() && self.fx > 0.0) {
            return bad("fx", self.fx, "must be positive and finite");
        }
        if !(self.fy.is_finite() && self.fy > 0.0) {
            return bad("fy", self.fy, "must be positive and finite");
        }
        if !self.ppx.is_finite() {
            return bad("ppx", self.ppx, "must be finite");
        }
        if !self.ppy.is_finite() {
            return bad("ppy", self.ppy, "must be finite");
        }
        if let Some(c) = self.coeffs.iter().find(|c| !c.is_finite()) {
            return bad("coeffs", *c, "must be finite");
        }
        Ok(())
    }

    /// The normalised coordinates (the point at depth 1) seen at `pixel`.
    #[must_use]
    pub fn undistort(&self, pixel: [f32; 2]) -> [f32; 2] {
        let c = &self.coeffs;
        let mut x = (pixel[0] - self.ppx) / self.fx;
        let mut y = (pixel[1] - self.ppy) / self.fy;
        let (x0, y0) = (x, y);
        match self.model {
            Distortion::None => {}
            Distortion::InverseBrownConrady => {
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

    /// `rs2_deproject_pixel_to_point`: the camera-frame point (metres,
    /// OpenCV axes) at `pixel` with depth `depth_m` (its z).
    #[must_use]
    pub fn deproject(&self, pixel: [f32; 2], depth_m: f32) -> [f32; 3] {
        let [x, y] = self.undistort(pixel);
        [depth_m * x, depth_m * y, depth_m]
    }
}

/// How depth is sampled around a keypoint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampleConfig {
    /// Half-size of the square window: 3 gives 7 x 7 pixels.
    pub radius_px: usize,
    /// Fewest valid depth pixels for a sample (else the joint is missing).
    pub min_valid: usize,
    /// Samples further than this from the window median are outliers, at
    /// least; the bound widens to 3 scaled MADs when the surface is rough.
    pub inlier_tolerance_m: f32,
    /// Depths outside this range are invalid (D435: about 0.1 to 10 m).
    pub range_m: [f32; 2],
}

impl Default for SampleConfig {
    fn default() -> Self {
        Self {
            radius_px: 3,
            min_valid: 5,
            inlier_tolerance_m: 0.05,
            range_m: [0.1, 10.0],
        }
    }
}

/// Why a joint has no 3D point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Missing {
    /// The 2D keypoint was absent, not finite, or below the confidence threshold.
    NoKeypoint,
    /// The keypoint lies outside the depth image.
    OutsideImage,
    /// Too few valid depth pixels around the keypoint (holes, other objects).
    NoDepth,
}

/// A lifted joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Joint3d {
    /// The joint in the camera frame and, when an extrinsic is given, the world frame.
    Found {
        /// Camera frame, metres (OpenCV axes).
        camera_m: [f32; 3],
        /// World frame, metres.
        world_m: Option<[f32; 3]>,
        /// Depth pixels used after outlier rejection.
        samples: u16,
    },
    /// No reliable 3D point.
    Missing(Missing),
}

impl Joint3d {
    /// The camera-frame point, if found.
    #[must_use]
    pub fn camera_m(&self) -> Option<[f32; 3]> {
        match self {
            Joint3d::Found { camera_m, .. } => Some(*camera_m),
            Joint3d::Missing(_) => None,
        }
    }

    /// The world-frame point, if found and an extrinsic was given.
    #[must_use]
    pub fn world_m(&self) -> Option<[f32; 3]> {
        match self {
            Joint3d::Found { world_m, .. } => *world_m,
            Joint3d::Missing(_) => None,
        }
    }
}

/// A rigid transform `world_from_camera`: `p_world = rotation * p_camera + translation_m`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WorldFromCamera {
    /// Rotation, row-major.
    pub rotation: [[f32; 3]; 3],
    /// Translation, metres.
    pub translation_m: [f32; 3],
}

impl WorldFromCamera {
    /// A transform after checking the rotation is orthonormal with det +1
    /// (to 1e-4).
    ///
    /// # Errors
    /// A non-finite value or a matrix that is not a rotation.
    pub fn new(rotation: [[f32; 3]; 3], translation_m: [f32; 3]) -> Result<Self> {
        let r = rotation;
        if r.iter()
            .flatten()
            .chain(translation_m.iter())
            .any(|v| !v.is_finite())
        {
            return Err(Error::Parameter {
                name: "world_from_camera",
                value: format!("{r:?} {translation_m:?}"),
                why: "must be finite",
            });
        }
        for i in 0..3 {
            for j in 0..3 {
                // Column i . column j of R.
                let dot: f32 = r
                    .iter()
                    .map(|row| {
                        row.get(i).copied().unwrap_or(0.0) * row.get(j).copied().unwrap_or(0.0)
                    })
                    .sum();
                let want = if i == j { 1.0 } else { 0.0 };
                if (dot - want).abs() > 1e-4 {
                    return Err(Error::Parameter {
                        name: "world_from_camera.rotation",
                        value: format!("{r:?}"),
                        why: "must be orthonormal",
                    });
                }
            }
        }
        let det = r[0][0] * (r[1][1] * r[2][2] - r[1][2] * r[2][1])
            - r[0][1] * (r[1][0] * r[2][2] - r[1][2] * r[2][0])
            + r[0][2] * (r[1][0] * r[2][1] - r[1][1] * r[2][0]);
        if (det - 1.0).abs() > 1e-4 {
            return Err(Error::Parameter {
                name: "world_from_camera.rotation",
                value: format!("det {det}"),
                why: "must be a rotation (det +1), not a reflection",
            });
        }
        Ok(Self {
            rotation,
            translation_m,
        })
    }

    /// The identity.
    #[must_use]
    pub fn identity() -> Self {
        Self {
            rotation: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            translation_m: [0.0; 3],
        }
    }

    /// Applies the transform.
    #[must_use]
    pub fn apply(&self, p: [f32; 3]) -> [f32; 3] {
        let r = &self.rotation;
        let t = &self.translation_m;
        [
            r[0][0] * p[0] + r[0][1] * p[1] + r[0][2] * p[2] + t[0],
            r[1][0] * p[0] + r[1][1] * p[1] + r[1][2] * p[2] + t[1],
            r[2][0] * p[0] + r[2][1] * p[1] + r[2][2] * p[2] + t[2],
        ]
    }
}

/// A 2D keypoint in colour-image pixels with a confidence (visibility).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Keypoint2d {
    /// x, pixels (pixel centres at integers).
    pub x: f32,
    /// y, pixels.
    pub y: f32,
    /// Confidence or visibility, 0..1.
    pub confidence: f32,
}

/// Lifts keypoints to 3D, reusing its sample buffer across calls.
#[derive(Clone, Debug)]
pub struct Lifter {
    intrinsics: Intrinsics,
    config: SampleConfig,
    world_from_camera: Option<WorldFromCamera>,
    buf: Vec<u16>,
    dev: Vec<u32>,
}

impl Lifter {
    /// A lifter for a camera.
    ///
    /// # Errors
    /// Bad intrinsics or configuration.
    pub fn new(
        intrinsics: Intrinsics,
        config: SampleConfig,
        world_from_camera: Option<WorldFromCamera>,
    ) -> Result<Self> {
        intrinsics.validate()?;
        if config.min_valid == 0 {
            return Err(Error::Parameter {
                name: "min_valid",
                value: "0".into(),
                why: "must be at least 1",
            });
        }
        if !(config.inlier_tolerance_m.is_finite() && config.inlier_tolerance_m > 0.0) {
            return Err(Error::Parameter {
                name: "inlier_tolerance_m",
                value: config.inlier_tolerance_m.to_string(),
                why: "must be positive",
            });
        }
        if !(config.range_m[0] >= 0.0 && config.range_m[1] > config.range_m[0]) {
            return Err(Error::Parameter {
                name: "range_m",
                value: format!("{:?}", config.range_m),
                why: "must be [near, far] with 0 <= near < far",
            });
        }
        let side = 2 * config.radius_px + 1;
        Ok(Self {
            intrinsics,
            config,
            world_from_camera,
            buf: Vec::with_capacity(side * side),
            dev: Vec::with_capacity(side * side),
        })
    }

    /// The robust depth at a pixel: the median of the inliers among the valid
    /// depths in the window (restricted to `person` when given), or why not.
    fn sample(
        &mut self,
        depth: &DepthView<'_>,
        x: f32,
        y: f32,
        person: Option<&crate::rle::Mask>,
    ) -> std::result::Result<(f32, u16), Missing> {
        let (cx, cy) = (x.round(), y.round());
        if cx < 0.0 || cy < 0.0 || cx >= depth.width as f32 || cy >= depth.height as f32 {
            return Err(Missing::OutsideImage);
        }
        let (cx, cy) = (cx as usize, cy as usize);
        let r = self.config.radius_px;
        let scale = depth.depth_scale_m;
        // The valid range and the tolerance in raw z16 units: the statistics
        // run on integers, and only the result is scaled to metres.
        let [near, far] = self.config.range_m;
        let near_raw = (near / scale).ceil().max(1.0);
        let far_raw = (far / scale).floor().min(f32::from(u16::MAX));
        let (near_raw, far_raw) = (near_raw as u16, far_raw as u16);
        self.buf.clear();
        let (x0, x1) = (cx.saturating_sub(r), (cx + r).min(depth.width - 1));
        for yy in cy.saturating_sub(r)..=(cy + r).min(depth.height - 1) {
            let Some(row) = depth.row(yy).get(x0..=x1) else {
                continue;
            };
            for (k, &raw) in row.iter().enumerate() {
                if raw < near_raw || raw > far_raw {
                    continue;
                }
                if person.is_some_and(|m| !m.get(x0 + k, yy)) {
                    continue;
                }
                self.buf.push(raw);
            }
        }
        if self.buf.len() < self.config.min_valid {
            return Err(Missing::NoDepth);
        }
        // Selection, not sorting: one linear-time selection for the median,
        // and one each for the MAD and the inliers' median only when they
        // can differ from the shortcuts below; the values are exactly those
        // of a full sort (the same multisets).
        let med = select_median(&mut self.buf);
        let n_valid = self.buf.len();
        // Deviations in half units, |2 z - 2 med|: integers, since the median
        // of integers is an integer or a half-integer.
        let med2 = (2.0 * med) as i64;
        self.dev.clear();
        self.dev.extend(
            self.buf
                .iter()
                .map(|&z| (2 * i64::from(z) - med2).unsigned_abs() as u32),
        );
        let tolerance = self.config.inlier_tolerance_m / scale;
        // The MAD only matters when it widens the bound past the tolerance.
        // That test is monotone in the deviation, so when more than half of
        // the deviations pass it, the MAD (their median) does too and the
        // bound is the tolerance: no selection needed (the usual, smooth case).
        let widens = |half: u32| 3.0 * 1.4826 * (half as f32 / 2.0) > tolerance;
        let narrow = self.dev.iter().filter(|&&d| !widens(d)).count();
        let bound = if narrow > n_valid / 2 {
            tolerance
        } else {
            let mad = select_median(&mut self.dev) / 2.0;
            tolerance.max(3.0 * 1.4826 * mad)
        };
        let (lo, hi) = (med - bound, med + bound);
        self.buf.retain(|&z| {
            let z = f32::from(z);
            z >= lo && z <= hi
        });
        if self.buf.len() < self.config.min_valid {
            return Err(Missing::NoDepth);
        }
        // With nothing rejected, the inliers' median is the median.
        let z = if self.buf.len() == n_valid {
            med
        } else {
            select_median(&mut self.buf)
        };
        let n = u16::try_from(self.buf.len()).unwrap_or(u16::MAX);
        Ok((z * scale, n))
    }

    /// Lifts each keypoint: below `min_confidence`, absent or non-finite
    /// keypoints are [`Missing::NoKeypoint`]; a point never has z = 0.
    ///
    /// # Errors
    /// The depth image does not match the intrinsics' size.
    pub fn lift(
        &mut self,
        keypoints: &[Option<Keypoint2d>],
        depth: &DepthView<'_>,
        person: Option<&crate::rle::Mask>,
        min_confidence: f32,
    ) -> Result<Vec<Joint3d>> {
        if depth.width != self.intrinsics.width as usize
            || depth.height != self.intrinsics.height as usize
        {
            return Err(Error::Buffer {
                what: "z16 depth",
                message: format!(
                    "{} x {} but the intrinsics are {} x {} (depth must be aligned to colour)",
                    depth.width, depth.height, self.intrinsics.width, self.intrinsics.height
                ),
            });
        }
        let mut out = Vec::with_capacity(keypoints.len());
        for kp in keypoints {
            let j = match kp {
                Some(k) if k.x.is_finite() && k.y.is_finite() && k.confidence >= min_confidence => {
                    match self.sample(depth, k.x, k.y, person) {
                        Ok((z, samples)) => {
                            let camera_m = self.intrinsics.deproject([k.x, k.y], z);
                            let world_m = self.world_from_camera.map(|t| t.apply(camera_m));
                            Joint3d::Found {
                                camera_m,
                                world_m,
                                samples,
                            }
                        }
                        Err(m) => Joint3d::Missing(m),
                    }
                }
                _ => Joint3d::Missing(Missing::NoKeypoint),
            };
            out.push(j);
        }
        Ok(out)
    }
}

/// The median of integer values (the mean of the two middle ones for an
/// even count), by selection; reorders `v`. NaN for no values.
fn select_median<T: Copy + Ord + Into<f64>>(v: &mut [T]) -> f32 {
    let n = v.len();
    if n == 0 {
        return f32::NAN;
    }
    let (left, &mut hi, _) = v.select_nth_unstable(n / 2);
    let hi = hi.into() as f32;
    if n % 2 == 1 {
        hi
    } else {
        let lo = left.iter().copied().max().map_or(hi, |x| x.into() as f32);
        0.5 * (lo + hi)
    }
}
