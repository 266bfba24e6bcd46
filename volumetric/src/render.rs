//! A small depth renderer: boxes on the floor seen by a RealSense-like camera.
//!
//! Every pixel centre is cast as a ray through [`Intrinsics::ray`] (so the image carries the
//! camera's distortion exactly as librealsense would undo it), intersected with the floor
//! (world z = 0, z up) and with each box; the nearest hit gives the depth (the camera-frame z,
//! as RealSense reports it) and, for a box, the box's instance mask. The optional
//! [`DepthNoise`] is then applied: Gaussian error with the stereo `sigma_z`, holes, flying
//! pixels at depth edges, range limits, and quantisation to the depth unit. A scene renders
//! the same bytes for the same seed on every machine (PCG64 and a portable normal sampler).

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;

use crate::error::{Error, Result};
use crate::geometry::Plane;
use crate::intrinsics::Intrinsics;
use crate::noise::DepthNoise;

/// A box (a parcel) with its size and pose in the world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoxSpec {
    /// Length, width and height in metres (along the box's own x, y and z axes).
    pub size_m: [f64; 3],
    /// The box's centre pose: world from box.
    pub world_from_box: Isometry3<f64>,
}

impl BoxSpec {
    /// A box standing on the floor, its centre above `(x_m, y_m)`, turned `yaw_rad` about
    /// the vertical.
    pub fn on_floor(size_m: [f64; 3], x_m: f64, y_m: f64, yaw_rad: f64) -> Self {
        Self {
            size_m,
            world_from_box: Isometry3::from_parts(
                Translation3::new(x_m, y_m, size_m[2] / 2.0),
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw_rad),
            ),
        }
    }

    /// Volume in cubic metres.
    pub fn volume_m3(&self) -> f64 {
        self.size_m[0] * self.size_m[1] * self.size_m[2]
    }

    /// Ray parameter of the first hit of `origin + t * direction` (world frame), if any.
    fn hit(&self, origin: &Point3<f64>, direction: &Vector3<f64>) -> Option<f64> {
        let o = self.world_from_box.inverse_transform_point(origin);
        let d = self.world_from_box.inverse_transform_vector(direction);
        let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
        let (o, d): ([f64; 3], [f64; 3]) = (o.coords.into(), d.into());
        for ((size, oa), da) in self.size_m.into_iter().zip(o).zip(d) {
            let half = size / 2.0;
            if da.abs() < 1e-15 {
                if oa.abs() > half {
                    return None;
                }
                continue;
            }
            let (a, b) = ((-half - oa) / da, (half - oa) / da);
            let (near, far) = if a < b { (a, b) } else { (b, a) };
            t0 = t0.max(near);
            t1 = t1.min(far);
            if t0 > t1 {
                return None;
            }
        }
        (t0 > 0.0).then_some(t0)
    }
}

/// A camera: intrinsics and pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Intrinsics of the (colour-aligned) depth image.
    pub intrinsics: Intrinsics,
    /// Pose: world from camera (OpenCV camera axes: x right, y down, z forward).
    pub world_from_camera: Isometry3<f64>,
}

impl Camera {
    /// A camera at `eye_m` looking at `target_m`, its image x axis kept horizontal (as far
    /// as possible). `None` when eye and target coincide.
    pub fn looking_at(intrinsics: Intrinsics, eye_m: [f64; 3], target_m: [f64; 3]) -> Option<Self> {
        let eye = Vector3::from(eye_m);
        let z = (Vector3::from(target_m) - eye).try_normalize(1e-12)?;
        // Image x horizontal; for a camera looking straight down, world -y (the limit of a
        // small tilt in the x-z plane).
        let x = z
            .cross(&Vector3::z())
            .try_normalize(1e-9)
            .unwrap_or_else(|| -Vector3::y());
        let y = z.cross(&x);
        let rotation = nalgebra::Rotation3::from_basis_unchecked(&[x, y, z]);
        Some(Self {
            intrinsics,
            world_from_camera: Isometry3::from_parts(
                Translation3::from(eye),
                UnitQuaternion::from_rotation_matrix(&rotation),
            ),
        })
    }

    /// A camera looking at the floor point `target_m` from `distance_m` away, its optical
    /// axis `tilt_rad` from the vertical (0 = straight down), tilted in the world x-z plane.
    pub fn tilted(
        intrinsics: Intrinsics,
        target_m: [f64; 3],
        distance_m: f64,
        tilt_rad: f64,
    ) -> Option<Self> {
        let eye = [
            target_m[0] - distance_m * tilt_rad.sin(),
            target_m[1],
            target_m[2] + distance_m * tilt_rad.cos(),
        ];
        Self::looking_at(intrinsics, eye, target_m)
    }

    /// The floor (world z = 0) in this camera's frame, its normal facing the camera.
    pub fn floor_in_camera(&self) -> Plane {
        let camera_from_world = self.world_from_camera.inverse();
        let normal = camera_from_world.transform_vector(&Vector3::z());
        let point = camera_from_world.transform_point(&Point3::origin());
        Plane {
            normal: normal.into(),
            offset_m: -normal.dot(&point.coords),
        }
    }
}

/// What the renderer draws: a camera, boxes, a noise model and a seed.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// The camera.
    pub camera: Camera,
    /// The boxes, in instance order (mask `i` is box `i`).
    pub boxes: Vec<BoxSpec>,
    /// Depth noise; [`DepthNoise::none`] for exact depth.
    pub noise: DepthNoise,
    /// Metres per z16 unit (0.001 for a D435 by default).
    pub depth_scale_m: f64,
    /// Seed of the noise: the same seed renders the same frame.
    pub seed: u64,
}

/// Ground truth of one rendered box.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct BoxTruth {
    /// Longer horizontal side, metres.
    pub length_m: f64,
    /// Shorter horizontal side, metres.
    pub width_m: f64,
    /// Height, metres.
    pub height_m: f64,
    /// Volume, cubic metres.
    pub volume_m3: f64,
    /// Number of pixels in the box's mask.
    pub mask_pixels: usize,
    /// Whether the mask reaches the image border (the box is cut off).
    pub touches_border: bool,
}

impl BoxTruth {
    /// Volumetric weight in kg for a factor in cm^3 per kg.
    pub fn weight_kg(&self, factor_cm3_per_kg: f64) -> f64 {
        self.volume_m3 * 1e6 / factor_cm3_per_kg
    }
}

/// A rendered frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Rendering {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// z16 depth, row-major; 0 = no data.
    pub depth_z16: Vec<u16>,
    /// Metres per z16 unit.
    pub depth_scale_m: f64,
    /// One mask per box, row-major, 255 = box pixel.
    pub masks: Vec<Vec<u8>>,
    /// Ground truth per box.
    pub truth: Vec<BoxTruth>,
    /// The floor in the camera frame (the true support plane).
    pub floor_in_camera: Plane,
}

impl Scene {
    /// Renders the scene. Errors for invalid intrinsics, noise parameters or depth scale, or
    /// a box with a non-positive or non-finite size.
    pub fn render(&self) -> Result<Rendering> {
        let intr = &self.camera.intrinsics;
        intr.validate()?;
        if let Some(field) = self.noise.validate() {
            return Err(Error::Scene(format!(
                "noise parameter {field} is out of range"
            )));
        }
        if !(self.depth_scale_m.is_finite() && self.depth_scale_m > 0.0) {
            return Err(Error::DepthScale(self.depth_scale_m));
        }
        if self.boxes.len() >= usize::from(u16::MAX) {
            return Err(Error::Scene(format!(
                "{} boxes: at most 65534",
                self.boxes.len()
            )));
        }
        for (i, b) in self.boxes.iter().enumerate() {
            if !b.size_m.iter().all(|s| s.is_finite() && *s > 0.0) {
                return Err(Error::Scene(format!(
                    "box {i} has size {:?}: sides must be positive",
                    b.size_m
                )));
            }
        }
        let (w, h) = (intr.width as usize, intr.height as usize);
        let pose = &self.camera.world_from_camera;
        let origin = Point3::from(pose.translation.vector);
        let mut depth = vec![0.0f64; w * h];
        let mut owner = vec![u16::MAX; w * h];
        for v in 0..h {
            for u in 0..w {
                let ray = intr.ray([u as f32, v as f32]);
                let dir = pose.transform_vector(&Vector3::from(ray));
                let mut best = f64::INFINITY;
                let mut who = u16::MAX;
                if dir.z < 0.0 {
                    best = -origin.z / dir.z;
                }
                for (i, b) in self.boxes.iter().enumerate() {
                    if let Some(t) = b.hit(&origin, &dir)
                        && t < best
                    {
                        best = t;
                        who = i as u16;
                    }
                }
                let i = v * w + u;
                if best.is_finite() && best > 0.0 {
                    // The ray's camera-frame z is 1, so t is the depth.
                    if let (Some(d), Some(o)) = (depth.get_mut(i), owner.get_mut(i)) {
                        *d = best;
                        *o = who;
                    }
                }
            }
        }
        let noisy = self.apply_noise(&depth, w, h);
        let depth_z16 = noisy
            .iter()
            .map(|&d| {
                if d <= 0.0 || !d.is_finite() {
                    0
                } else {
                    (d / self.depth_scale_m)
                        .round()
                        .clamp(0.0, f64::from(u16::MAX)) as u16
                }
            })
            .collect();
        let mut masks = vec![vec![0u8; w * h]; self.boxes.len()];
        let mut truth: Vec<BoxTruth> = self
            .boxes
            .iter()
            .map(|b| {
                let (l, wd) = if b.size_m[0] >= b.size_m[1] {
                    (b.size_m[0], b.size_m[1])
                } else {
                    (b.size_m[1], b.size_m[0])
                };
                BoxTruth {
                    length_m: l,
                    width_m: wd,
                    height_m: b.size_m[2],
                    volume_m3: b.volume_m3(),
                    mask_pixels: 0,
                    touches_border: false,
                }
            })
            .collect();
        for (i, &o) in owner.iter().enumerate() {
            if let (Some(mask), Some(t)) = (masks.get_mut(o as usize), truth.get_mut(o as usize)) {
                if let Some(m) = mask.get_mut(i) {
                    *m = 255;
                }
                t.mask_pixels += 1;
                let (u, v) = (i % w, i / w);
                if u == 0 || v == 0 || u + 1 == w || v + 1 == h {
                    t.touches_border = true;
                }
            }
        }
        Ok(Rendering {
            width: intr.width,
            height: intr.height,
            depth_z16,
            depth_scale_m: self.depth_scale_m,
            masks,
            truth,
            floor_in_camera: self.camera.floor_in_camera(),
        })
    }

    fn apply_noise(&self, clean: &[f64], w: usize, h: usize) -> Vec<f64> {
        let n = &self.noise;
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(self.seed);
        let at = |u: usize, v: usize| clean.get(v * w + u).copied().unwrap_or(0.0);
        let mut out = clean.to_vec();
        for v in 0..h {
            for u in 0..w {
                let d = at(u, v);
                let i = v * w + u;
                // Draw the same number of variates for every pixel, so one pixel's fate does
                // not shift the noise of the rest.
                let gauss: f64 = rng.sample(StandardNormal);
                let hole: f64 = rng.random();
                let fly: f64 = rng.random();
                let mix: f64 = rng.random();
                if d <= 0.0 {
                    continue;
                }
                // The farthest 4-neighbour across a depth edge, if any.
                let mut far = None::<f64>;
                for (du, dv) in [(-1i64, 0i64), (1, 0), (0, -1), (0, 1)] {
                    let (nu, nv) = (u as i64 + du, v as i64 + dv);
                    if nu < 0 || nv < 0 || nu >= w as i64 || nv >= h as i64 {
                        continue;
                    }
                    let dn = at(nu as usize, nv as usize);
                    if (dn - d).abs() > n.edge_jump_fraction * d {
                        far = Some(far.map_or(dn, |f: f64| {
                            if (dn - d).abs() > (f - d).abs() {
                                dn
                            } else {
                                f
                            }
                        }));
                    }
                }
                let mut value = d + gauss * n.sigma_m(d);
                if let Some(other) = far {
                    if hole < n.edge_hole_probability {
                        value = 0.0;
                    } else if fly < n.flying_probability {
                        value = d + mix * (other - d) / 2.0 + gauss * n.sigma_m(d);
                    }
                } else if hole < n.hole_probability {
                    value = 0.0;
                }
                if d < n.min_range_m || d > n.max_range_m {
                    value = 0.0;
                }
                if let Some(o) = out.get_mut(i) {
                    *o = value;
                }
            }
        }
        out
    }
}
