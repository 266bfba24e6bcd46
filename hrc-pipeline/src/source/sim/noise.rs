//! The simulated perception's noise: noisy 6-DoF poses and rates, parcel boxes in the image.

use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};
use rand::RngExt;
use rand_distr::StandardNormal;

use hrc_ukf::tracker::BodyPose;

use super::*;
use crate::observation::MeasuredPose;

pub(super) fn quat_wxyz(q: &UnitQuaternion<f64>) -> [f64; 4] {
    [q.w, q.i, q.j, q.k]
}

pub(super) fn tracked(iso: &Isometry3<f64>) -> BodyPose {
    BodyPose {
        position_m: iso.translation.vector.into(),
        orientation: quat_wxyz(&iso.rotation),
    }
}

impl Workcell {
    pub(super) fn normal(&mut self) -> f64 {
        self.rng.sample(StandardNormal)
    }

    pub(super) fn noisy_pose(&mut self, iso: &Isometry3<f64>, rate: [f64; 3]) -> MeasuredPose {
        let op = self.scenario.operator;
        let dp = Vector3::new(self.normal(), self.normal(), self.normal()) * op.pose_noise_m;
        let dr = Vector3::new(self.normal(), self.normal(), self.normal()) * op.pose_noise_rad;
        let rot = iso.rotation * UnitQuaternion::from_scaled_axis(dr);
        let dw = [self.normal(), self.normal(), self.normal()];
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

    pub(super) fn box_of(&mut self, iso: &Isometry3<f64>, size: [f64; 3]) -> Option<[f64; 4]> {
        let cam_from_world = self.camera.world_from_camera.inverse();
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
            let px = self
                .intrinsics
                .try_project([pc.x as f32, pc.y as f32, pc.z as f32])?;
            x0 = x0.min(f64::from(px[0]));
            y0 = y0.min(f64::from(px[1]));
            x1 = x1.max(f64::from(px[0]));
            y1 = y1.max(f64::from(px[1]));
        }
        let n = self.scenario.operator.box_noise_px;
        let (w, h) = (
            f64::from(self.intrinsics.width),
            f64::from(self.intrinsics.height),
        );
        let xyxy = [
            (x0 + n * self.normal()).clamp(0.0, w),
            (y0 + n * self.normal()).clamp(0.0, h),
            (x1 + n * self.normal()).clamp(0.0, w),
            (y1 + n * self.normal()).clamp(0.0, h),
        ];
        (xyxy[2] > xyxy[0] && xyxy[3] > xyxy[1]).then_some(xyxy)
    }
}
