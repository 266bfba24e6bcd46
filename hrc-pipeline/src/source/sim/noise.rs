//! The simulated perception's noise: noisy 6-DoF poses and rates, parcel boxes in the image.

use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};
use rand::RngExt;
use rand_distr::StandardNormal;

use hrc_ukf::tracker::BodyPose;

use hrc_volumetric::{Camera, Intrinsics};
use rand_pcg::Pcg64Mcg;

use super::scenario::OperatorSpec;
use crate::observation::MeasuredPose;

/// A rotation as (w, x, y, z).
pub(super) fn quat_wxyz(q: &UnitQuaternion<f64>) -> [f64; 4] {
    [q.w, q.i, q.j, q.k]
}

/// A pose as the tracker's `BodyPose`.
pub(super) fn tracked(iso: &Isometry3<f64>) -> BodyPose {
    BodyPose {
        position_m: iso.translation.vector.into(),
        orientation: quat_wxyz(&iso.rotation),
    }
}

/// A standard normal sample.
pub(super) fn normal(rng: &mut Pcg64Mcg) -> f64 {
    rng.sample(StandardNormal)
}

/// The pose `iso` and body-frame `rate` as the simulated perception measures them, with the
/// operator spec's pose noise.
pub(super) fn noisy_pose(
    rng: &mut Pcg64Mcg,
    op: &OperatorSpec,
    iso: &Isometry3<f64>,
    rate: [f64; 3],
) -> MeasuredPose {
    let dp = Vector3::new(normal(rng), normal(rng), normal(rng)) * op.pose_noise_m;
    let dr = Vector3::new(normal(rng), normal(rng), normal(rng)) * op.pose_noise_rad;
    let rot = iso.rotation * UnitQuaternion::from_scaled_axis(dr);
    let dw = [normal(rng), normal(rng), normal(rng)];
    MeasuredPose {
        pose: BodyPose {
            position_m: (iso.translation.vector + dp).into(),
            orientation: quat_wxyz(&rot),
        },
        rate_radps: [
            rate[0] + 0.05 * dw[0],
            rate[1] + 0.05 * dw[1],
            rate[2] + 0.05 * dw[2],
        ],
        score: 0.9,
    }
}

/// The image box of a parcel of `size` at `iso`, with `noise_px` of noise on each edge;
/// `None` when a corner does not project or the box is empty.
pub(super) fn box_of(
    rng: &mut Pcg64Mcg,
    camera: &Camera,
    intrinsics: &Intrinsics,
    noise_px: f64,
    iso: &Isometry3<f64>,
    size: [f64; 3],
) -> Option<[f64; 4]> {
    let cam_from_world = camera.world_from_camera.inverse();
    let (mut x0, mut y0, mut x1, mut y1) = (
        f64::INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NEG_INFINITY,
    );
    for c in 0..8u8 {
        let s = |bit: u8, half: f64| if c & bit == 0 { -half } else { half };
        let p = iso
            * Point3::new(
                s(1, size[0] / 2.0),
                s(2, size[1] / 2.0),
                s(4, size[2] / 2.0),
            );
        let pc = cam_from_world * p;
        let px = intrinsics.try_project([pc.x as f32, pc.y as f32, pc.z as f32])?;
        x0 = x0.min(f64::from(px[0]));
        y0 = y0.min(f64::from(px[1]));
        x1 = x1.max(f64::from(px[0]));
        y1 = y1.max(f64::from(px[1]));
    }
    let n = noise_px;
    let (w, h) = (f64::from(intrinsics.width), f64::from(intrinsics.height));
    let xyxy = [
        (x0 + n * normal(rng)).clamp(0.0, w),
        (y0 + n * normal(rng)).clamp(0.0, h),
        (x1 + n * normal(rng)).clamp(0.0, w),
        (y1 + n * normal(rng)).clamp(0.0, h),
    ];
    (xyxy[2] > xyxy[0] && xyxy[3] > xyxy[1]).then_some(xyxy)
}
