//! The operator: the stick figure's basic postures, bending to a height, the hands' frame
//! and poses, and the OWAS code of a generating posture (the ground truth).

use std::f64::consts::PI;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use hrc_owas::synth::{BodyDimensions, SynthPosture};
use hrc_owas::{Arms, Back, Keypoint, Layout, Legs, Load, PostureCode, PostureThresholds};

use super::scenario::LiftStyle;

/// The arms and legs of the basic postures.
pub(super) fn neutral(dims: BodyDimensions) -> SynthPosture {
    let mut p = SynthPosture::standing();
    p.dimensions = dims;
    p.left_arm_elevation_rad = 0.05;
    p.right_arm_elevation_rad = 0.05;
    p.left_elbow_flexion_rad = 0.15;
    p.right_elbow_flexion_rad = 0.15;
    p.left_knee_flexion_rad = 0.05;
    p.right_knee_flexion_rad = 0.05;
    p
}

pub(super) fn carrying(base: SynthPosture) -> SynthPosture {
    let mut p = base;
    p.trunk_flexion_rad = 0.05;
    p.trunk_twist_rad = 0.0;
    p.lateral_bend_rad = 0.0;
    p.left_arm_elevation_rad = 0.25;
    p.right_arm_elevation_rad = 0.25;
    p.left_elbow_flexion_rad = 1.1;
    p.right_elbow_flexion_rad = 1.1;
    p.left_hip_flexion_rad = 0.0;
    p.right_hip_flexion_rad = 0.0;
    p.left_knee_flexion_rad = 0.05;
    p.right_knee_flexion_rad = 0.05;
    p
}

pub(super) fn with_arms(mut p: SynthPosture, elevation_rad: f64, elbow_rad: f64) -> SynthPosture {
    p.left_arm_elevation_rad = elevation_rad;
    p.right_arm_elevation_rad = elevation_rad;
    p.left_elbow_flexion_rad = elbow_rad;
    p.right_elbow_flexion_rad = elbow_rad;
    p
}

/// Wrist midpoint of a pose, world.
pub(super) fn wrists(p: &SynthPosture) -> Vector3<f64> {
    let k = p.keypoints(Layout::Coco17);
    let at = |i: usize| {
        k.get(i)
            .map_or(Vector3::zeros(), |kp| Vector3::from(kp.position_in_world_m))
    };
    (at(9) + at(10)) * 0.5
}

/// Bisection on a monotonic parameter so that `f(x)` reaches `target`.
pub(super) fn solve(lo: f64, hi: f64, target: f64, f: impl Fn(f64) -> f64) -> f64 {
    let (mut a, mut b) = (lo, hi);
    let increasing = f(hi) > f(lo);
    for _ in 0..40 {
        let m = 0.5 * (a + b);
        if (f(m) < target) == increasing {
            a = m;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

/// The bent-down pose whose wrists are at `wrist_z_m`, facing `heading_rad`, its wrists over
/// `over_m`.
pub(super) fn bend_pose(
    base: SynthPosture,
    style: LiftStyle,
    heading_rad: f64,
    twist_rad: f64,
    over_m: [f64; 2],
    wrist_z_m: f64,
) -> SynthPosture {
    let mut p = with_arms(base, 0.1, 0.1);
    p.heading_rad = heading_rad;
    p.position_m = [0.0, 0.0];
    p.trunk_twist_rad = twist_rad;
    p.lateral_bend_rad = 0.0;
    let (hip, knee, range) = match style {
        LiftStyle::Stoop => (0.05, 0.25, (0.0, 2.0)),
        LiftStyle::Squat => (1.35, 1.9, (0.1, 1.0)),
    };
    p.left_hip_flexion_rad = hip;
    p.right_hip_flexion_rad = hip;
    p.left_knee_flexion_rad = knee;
    p.right_knee_flexion_rad = knee;
    let flex = solve(range.0, range.1, wrist_z_m, |f| {
        let mut q = p;
        q.trunk_flexion_rad = f;
        wrists(&q).z
    });
    p.trunk_flexion_rad = flex;
    // Too high for this style's legs even at the smallest flexion: straighten the legs.
    if wrists(&p).z < wrist_z_m - 0.005 {
        p.trunk_flexion_rad = range.0;
        let legs = |q: &mut SynthPosture, k: f64| {
            q.left_hip_flexion_rad = hip * k;
            q.right_hip_flexion_rad = hip * k;
            q.left_knee_flexion_rad = knee * k;
            q.right_knee_flexion_rad = knee * k;
        };
        let k = solve(0.0, 1.0, wrist_z_m, |k| {
            let mut q = p;
            legs(&mut q, k);
            wrists(&q).z
        });
        legs(&mut p, k);
    }
    let w = wrists(&p);
    p.position_m = [over_m[0] - w.x, over_m[1] - w.y];
    p
}

/// Heading that faces from `from` towards `to` (0 faces +y, counter-clockwise positive).
pub(super) fn heading_towards(from: [f64; 2], to: [f64; 2]) -> Option<f64> {
    let (dx, dy) = (to[0] - from[0], to[1] - from[1]);
    ((dx * dx + dy * dy).sqrt() > 1e-6).then(|| (-dx).atan2(dy))
}

pub(super) fn wrap(a: f64) -> f64 {
    (a + PI).rem_euclid(2.0 * PI) - PI
}

pub(super) fn ease(u: f64) -> f64 {
    let u = u.clamp(0.0, 1.0);
    u * u * (3.0 - 2.0 * u)
}

pub(super) fn lerp_pose(a: &SynthPosture, b: &SynthPosture, u: f64) -> SynthPosture {
    let l = |x: f64, y: f64| x + (y - x) * u;
    let mut p = *a;
    p.position_m = [
        l(a.position_m[0], b.position_m[0]),
        l(a.position_m[1], b.position_m[1]),
    ];
    p.heading_rad = a.heading_rad + wrap(b.heading_rad - a.heading_rad) * u;
    p.trunk_flexion_rad = l(a.trunk_flexion_rad, b.trunk_flexion_rad);
    p.lateral_bend_rad = l(a.lateral_bend_rad, b.lateral_bend_rad);
    p.trunk_twist_rad = l(a.trunk_twist_rad, b.trunk_twist_rad);
    p.left_arm_elevation_rad = l(a.left_arm_elevation_rad, b.left_arm_elevation_rad);
    p.right_arm_elevation_rad = l(a.right_arm_elevation_rad, b.right_arm_elevation_rad);
    p.left_elbow_flexion_rad = l(a.left_elbow_flexion_rad, b.left_elbow_flexion_rad);
    p.right_elbow_flexion_rad = l(a.right_elbow_flexion_rad, b.right_elbow_flexion_rad);
    p.left_hip_flexion_rad = l(a.left_hip_flexion_rad, b.left_hip_flexion_rad);
    p.right_hip_flexion_rad = l(a.right_hip_flexion_rad, b.right_hip_flexion_rad);
    p.left_knee_flexion_rad = l(a.left_knee_flexion_rad, b.left_knee_flexion_rad);
    p.right_knee_flexion_rad = l(a.right_knee_flexion_rad, b.right_knee_flexion_rad);
    p
}

/// The hands' frame: origin at the wrist midpoint, axes of the heading plus the trunk twist.
pub(super) fn hands_frame(p: &SynthPosture) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::from(wrists(p)),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), p.heading_rad + p.trunk_twist_rad),
    )
}

/// Hand pose: at the wrist, x along the forearm, z as near world-up as possible.
pub(super) fn hand_pose(elbow: Vector3<f64>, wrist: Vector3<f64>) -> Isometry3<f64> {
    let x = (wrist - elbow)
        .try_normalize(1e-9)
        .unwrap_or_else(Vector3::x);
    let y = Vector3::z()
        .cross(&x)
        .try_normalize(1e-9)
        .unwrap_or_else(Vector3::y);
    let z = x.cross(&y);
    let r = nalgebra::Rotation3::from_basis_unchecked(&[x, y, z]);
    Isometry3::from_parts(
        Translation3::from(wrist),
        UnitQuaternion::from_rotation_matrix(&r),
    )
}

/// The OWAS code of a generating pose (the angles and the clean joints, not a classifier).
pub(super) fn truth_code(
    pose: &SynthPosture,
    joints_coco: &[Keypoint],
    walking: bool,
    load: Load,
    th: &PostureThresholds,
) -> PostureCode {
    let bent = pose.trunk_flexion_rad.abs() >= th.trunk_flexion_bent_rad;
    let twisted = pose.trunk_twist_rad.abs() >= th.trunk_twist_rad
        || pose.lateral_bend_rad.abs() >= th.lateral_bend_rad;
    let back = match (bent, twisted) {
        (false, false) => Back::Straight,
        (true, false) => Back::Bent,
        (false, true) => Back::Twisted,
        (true, true) => Back::BentAndTwisted,
    };
    let z = |i: usize| joints_coco.get(i).map_or(0.0, |k| k.position_in_world_m[2]);
    let raised = |shoulder: usize, elbow: usize, wrist: usize| {
        z(elbow).max(z(wrist)) >= z(shoulder) - th.shoulder_level_tolerance_m
    };
    let arms = match (raised(5, 7, 9), raised(6, 8, 10)) {
        (false, false) => Arms::BothBelow,
        (true, true) => Arms::BothAtOrAbove,
        _ => Arms::OneAtOrAbove,
    };
    let knee = th.knee_flexion_bent_rad;
    let (lb, rb) = (
        pose.left_knee_flexion_rad >= knee,
        pose.right_knee_flexion_rad >= knee,
    );
    let lifted = (z(15) - z(16)).abs() >= th.foot_lifted_m;
    let legs = if walking {
        Legs::Walking
    } else {
        match (lb, rb, lifted) {
            (true, true, _) => Legs::TwoBent,
            (true, false, _) | (false, true, _) => Legs::OneBent,
            (false, false, true) => Legs::OneStraight,
            (false, false, false) => Legs::TwoStraight,
        }
    };
    PostureCode::new(back, arms, legs, load)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::indexing_slicing)]
    use super::*;

    #[test]
    fn truth_codes_come_from_the_generating_angles() {
        let th = PostureThresholds::default();
        let dims = BodyDimensions::default();
        let code = |p: &SynthPosture, walking: bool, kg: f64| {
            truth_code(
                p,
                &p.keypoints(Layout::Coco17),
                walking,
                Load::from_kg(kg).unwrap(),
                &th,
            )
            .to_string()
        };
        let stand = neutral(dims);
        assert_eq!(code(&stand, false, 0.0), "1121");
        assert_eq!(code(&stand, true, 0.0), "1171");
        let stoop = bend_pose(stand, LiftStyle::Stoop, 0.0, 0.0, [0.0, 0.5], 0.3);
        assert!(stoop.trunk_flexion_rad > 1.0);
        assert_eq!(code(&stoop, false, 0.0), "2121");
        let squat = bend_pose(
            stand,
            LiftStyle::Squat,
            0.0,
            35f64.to_radians(),
            [0.0, 0.5],
            0.35,
        );
        assert_eq!(code(&squat, false, 15.0), "4142");
        let shelf = with_arms(stand, 2.6, 0.25);
        assert_eq!(code(&shelf, false, 25.0), "1323");
        // The bent pose puts the wrists where it was asked to.
        assert!((wrists(&stoop).z - 0.3).abs() < 1e-6);
        let w = wrists(&squat);
        assert!(
            (w.x - 0.0).abs() < 1e-6 && (w.y - 0.5).abs() < 1e-6,
            "{w:?}"
        );
    }
}
