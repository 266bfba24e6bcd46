//! The timeline: the operator's tasks as phases (walk, bend, grasp, carry, place, reach),
//! the parcels' instances and motion, and the true bodies at a time.

use std::f64::consts::PI;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use hrc_owas::Layout;
use hrc_owas::synth::{BodyDimensions, SynthPosture};
use hrc_perception::skeleton_action::SkeletonAction;

use super::operator::{
    bend_pose, carrying, ease, hand_pose, hands_frame, heading_towards, lerp_pose, neutral, solve,
    with_arms, wrap, wrists,
};
use super::scenario::{LiftStyle, ParcelSpec, Scenario, TaskSpec};
use crate::error::{Error, Result};
use crate::truth::{ParcelTruth, Trial};

/// The logistics factor the simulation's volumetric weights use, cm^3 per kg.
pub const VOLUMETRIC_FACTOR_CM3_PER_KG: f64 = 6000.0;

/// The operator's timeline and the parcels of one pass of a scenario.
#[derive(Debug, Clone)]
pub(super) struct Timeline {
    /// The phases, in time order.
    pub(super) segments: Vec<Segment>,
    /// The parcel instances.
    pub(super) instances: Vec<Instance>,
    /// The grasp trials.
    pub(super) trials: Vec<Trial>,
    /// Length of one pass, seconds.
    pub(super) duration_s: f64,
}

/// Builds a [`Timeline`] from a scenario's tasks.
struct Builder<'a> {
    scenario: &'a Scenario,
    segments: Vec<Segment>,
    instances: Vec<Instance>,
    trials: Vec<Trial>,
    duration_s: f64,
}

/// The parcel of the current task, left hand, right hand: true poses and body-frame rates.
pub(super) type Bodies = ([Option<Isometry3<f64>>; 3], [[f64; 3]; 3]);

/// A phase of the operator's timeline.
#[derive(Debug, Clone, Copy)]
pub(super) struct Segment {
    pub(super) start_s: f64,
    pub(super) end_s: f64,
    pub(super) from: SynthPosture,
    pub(super) to: SynthPosture,
    /// Walking from `from.position_m` to `to.position_m` with leg swing.
    pub(super) walking: bool,
    pub(super) holding: Option<usize>,
    pub(super) action: Option<SkeletonAction>,
    pub(super) trial: Option<usize>,
    /// Parcel of the current task.
    pub(super) parcel: Option<usize>,
}

/// A parcel instance with its motion.
#[derive(Debug, Clone)]
pub(super) struct Instance {
    pub(super) truth: ParcelTruth,
    pub(super) rest: Isometry3<f64>,
    /// From grasp to release: the parcel in the hands' frame.
    pub(super) held: Option<(f64, f64, Isometry3<f64>)>,
}

/// Height of the wrists above a parcel's top when the hands hold it, metres.
pub(super) const GRIP_ABOVE_TOP_M: f64 = 0.02;

/// Stride length of the walk, metres.
pub(super) const STRIDE_M: f64 = 0.75;
/// Thigh swing amplitude while walking, radians.
pub(super) const HIP_SWING_RAD: f64 = 0.3;
/// Added knee flexion of the swinging leg, radians.
pub(super) const KNEE_SWING_RAD: f64 = 0.3;

impl Segment {
    pub(super) fn pose_at(&self, t_s: f64) -> SynthPosture {
        let span = (self.end_s - self.start_s).max(1e-9);
        let u = ((t_s - self.start_s) / span).clamp(0.0, 1.0);
        if !self.walking {
            return lerp_pose(&self.from, &self.to, ease(u));
        }
        let mut p = lerp_pose(&self.from, &self.to, u);
        let (dx, dy) = (
            p.position_m[0] - self.from.position_m[0],
            p.position_m[1] - self.from.position_m[1],
        );
        let phase = (dx * dx + dy * dy).sqrt() / STRIDE_M * 2.0 * PI;
        let (s, c) = phase.sin_cos();
        p.left_hip_flexion_rad = HIP_SWING_RAD * s;
        p.right_hip_flexion_rad = -HIP_SWING_RAD * s;
        p.left_knee_flexion_rad = 0.05 + KNEE_SWING_RAD * c.max(0.0);
        p.right_knee_flexion_rad = 0.05 + KNEE_SWING_RAD * (-c).max(0.0);
        if self.holding.is_none() {
            p.left_arm_elevation_rad = 0.05 + 0.2 * (-s).max(0.0);
            p.right_arm_elevation_rad = 0.05 + 0.2 * s.max(0.0);
        }
        p
    }
}

impl Builder<'_> {
    fn push(&mut self, seg: Segment) {
        self.duration_s = seg.end_s;
        self.segments.push(seg);
    }

    /// Walks the operator from `pose` to `to_m` (turning on the spot first), labelled as `seg`.
    fn walk_to(&mut self, t: &mut f64, pose: &mut SynthPosture, to_m: [f64; 2], seg: Segment) {
        let Some(h) = heading_towards(pose.position_m, to_m) else {
            return;
        };
        let mut turned = *pose;
        turned.heading_rad = pose.heading_rad + wrap(h - pose.heading_rad);
        let turn_s = 0.15 + 0.25 * wrap(h - pose.heading_rad).abs() / PI;
        self.phase(t, *pose, turned, turn_s, seg);
        let mut arrived = turned;
        arrived.position_m = to_m;
        let (dx, dy) = (to_m[0] - pose.position_m[0], to_m[1] - pose.position_m[1]);
        let walk_s = (dx * dx + dy * dy).sqrt() / self.scenario.operator.walk_speed_mps;
        self.phase(
            t,
            turned,
            arrived,
            walk_s,
            Segment {
                walking: true,
                ..seg
            },
        );
        *pose = arrived;
    }

    /// The start of a pick or a reach: spawns the parcel `(type, position, yaw in degrees)`
    /// and walks the operator to where, bent `(style, trunk twist)` with the wrists
    /// `above_top_m` over the parcel's top, it will be reached. Returns the parcel type, the
    /// instance, the trial number, the bent pose and the task's label.
    fn approach(
        &mut self,
        t: &mut f64,
        pose: &mut SynthPosture,
        (parcel, at_m, yaw_deg): (&str, [f64; 2], f64),
        (style, twist_rad): (LiftStyle, f64),
        above_top_m: f64,
    ) -> Result<(ParcelSpec, usize, usize, SynthPosture, Segment)> {
        let spec = self.parcel_spec(parcel)?;
        let id = self.spawn(&spec, at_m, yaw_deg, *t);
        let trial = self.trials.len();
        let h = heading_towards(pose.position_m, at_m).unwrap_or(pose.heading_rad);
        let bottom = bend_pose(
            *pose,
            style,
            h,
            twist_rad,
            at_m,
            spec.size_m[2] + above_top_m,
        );
        let tag = Segment {
            start_s: *t,
            end_s: *t,
            from: *pose,
            to: *pose,
            walking: false,
            holding: None,
            action: None,
            trial: Some(trial),
            parcel: Some(id),
        };
        self.walk_to(t, pose, bottom.position_m, tag);
        Ok((spec, id, trial, bottom, tag))
    }

    /// Appends a phase from `from` to `to` lasting `dt_s`, labelled as `tag`, and advances `t`.
    fn phase(
        &mut self,
        t: &mut f64,
        from: SynthPosture,
        to: SynthPosture,
        dt_s: f64,
        tag: Segment,
    ) {
        self.push(Segment {
            from,
            to,
            start_s: *t,
            end_s: *t + dt_s,
            ..tag
        });
        *t += dt_s;
    }

    fn build_timeline(&mut self, dims: BodyDimensions) -> Result<()> {
        let sc = self.scenario.clone();
        let mut t = 0.0;
        let mut pose = neutral(dims);
        pose.position_m = sc.operator.start_m;
        let plain = |from: SynthPosture, to: SynthPosture, t0: f64, dt: f64| Segment {
            start_s: t0,
            end_s: t0 + dt,
            from,
            to,
            walking: false,
            holding: None,
            action: None,
            trial: None,
            parcel: None,
        };
        // Walk (turning first) from the current pose to `to_m`, ending in `end` posture.
        for _ in 0..sc.repeat {
            for task in &sc.tasks {
                match task {
                    TaskSpec::Idle { seconds } => {
                        let p = pose;
                        self.push(plain(p, p, t, *seconds));
                        t += seconds;
                    }
                    TaskSpec::Walk { to_m } => {
                        let seg = plain(pose, pose, t, 0.0);
                        self.walk_to(&mut t, &mut pose, *to_m, seg);
                    }
                    TaskSpec::Pick {
                        parcel,
                        at_m,
                        yaw_deg,
                        style,
                        place_m,
                        place_height_m,
                        twist_deg,
                        lift_twist_deg,
                        hold_s,
                    } => {
                        let start = t;
                        let (spec, id, trial, bottom, tag) = self.approach(
                            &mut t,
                            &mut pose,
                            (parcel, *at_m, *yaw_deg),
                            (*style, lift_twist_deg.to_radians()),
                            GRIP_ABOVE_TOP_M,
                        )?;
                        let top = spec.size_m[2];
                        // Bend down.
                        self.phase(
                            &mut t,
                            pose,
                            bottom,
                            1.1,
                            Segment {
                                action: Some(SkeletonAction::Lifting),
                                ..tag
                            },
                        );
                        // Grasp and hold.
                        let grasp_s = t;
                        self.phase(
                            &mut t,
                            bottom,
                            bottom,
                            *hold_s,
                            Segment {
                                action: Some(SkeletonAction::Lifting),
                                holding: Some(id),
                                ..tag
                            },
                        );
                        // Rise with it.
                        let mut up = carrying(neutral(dims));
                        up.position_m = bottom.position_m;
                        up.heading_rad = bottom.heading_rad;
                        self.phase(
                            &mut t,
                            bottom,
                            up,
                            1.0,
                            Segment {
                                action: Some(SkeletonAction::Lifting),
                                holding: Some(id),
                                ..tag
                            },
                        );
                        pose = up;
                        // Carry.
                        let carry_tag = Segment {
                            action: Some(SkeletonAction::Carrying),
                            holding: Some(id),
                            ..tag
                        };
                        self.walk_to(&mut t, &mut pose, *place_m, carry_tag);
                        // Place.
                        // The wrists where they held the parcel (GRIP_ABOVE_TOP_M above its top) with
                        // the parcel on the surface; below where hanging arms reach, the
                        // operator bends.
                        let target = place_height_m + top + GRIP_ABOVE_TOP_M;
                        let base = with_arms(pose, 0.0, 0.25);
                        let hanging_z = wrists(&base).z;
                        let mut place = if target < hanging_z {
                            let mut b =
                                bend_pose(pose, *style, pose.heading_rad, 0.0, [0.0, 0.0], target);
                            b.position_m = pose.position_m;
                            b
                        } else {
                            let a =
                                solve(0.0, 2.9, target, |a| wrists(&with_arms(base, a, 0.25)).z);
                            let mut p = with_arms(base, a, 0.25);
                            p.trunk_flexion_rad = 0.05;
                            p
                        };
                        place.trunk_twist_rad = twist_deg.to_radians();
                        let place_s = 1.2;
                        self.phase(
                            &mut t,
                            pose,
                            place,
                            place_s,
                            Segment {
                                action: Some(SkeletonAction::Repositioning),
                                holding: Some(id),
                                ..tag
                            },
                        );
                        let release_s = t;
                        self.phase(
                            &mut t,
                            place,
                            place,
                            0.3,
                            Segment {
                                action: Some(SkeletonAction::Repositioning),
                                ..tag
                            },
                        );
                        let mut back = neutral(dims);
                        back.position_m = place.position_m;
                        back.heading_rad = place.heading_rad;
                        self.phase(&mut t, place, back, 0.8, tag);
                        pose = back;
                        // Attach the parcel between grasp and release.
                        let hands = hands_frame(&bottom);
                        if let Some(inst) = self.instances.get_mut(id) {
                            inst.held = Some((grasp_s, release_s, hands.inverse() * inst.rest));
                            inst.truth.remove_s = release_s;
                        }
                        self.trials.push(Trial {
                            id: trial,
                            parcel: id,
                            grasp: true,
                            start_s: start,
                            grasp_s: Some(grasp_s),
                            end_s: t,
                        });
                    }
                    TaskSpec::Reach {
                        parcel,
                        at_m,
                        yaw_deg,
                        style,
                        hover_m,
                    } => {
                        let start = t;
                        let (_, id, trial, bottom, tag) = self.approach(
                            &mut t,
                            &mut pose,
                            (parcel, *at_m, *yaw_deg),
                            (*style, 0.0),
                            *hover_m,
                        )?;
                        self.phase(&mut t, pose, bottom, 1.1, tag);
                        self.phase(&mut t, bottom, bottom, 0.5, tag);
                        let mut back = neutral(dims);
                        back.position_m = bottom.position_m;
                        back.heading_rad = bottom.heading_rad;
                        self.phase(&mut t, bottom, back, 1.0, tag);
                        pose = back;
                        // Step back and leave it.
                        let away = [
                            pose.position_m[0] + 0.6 * pose.heading_rad.sin(),
                            pose.position_m[1] - 0.6 * pose.heading_rad.cos(),
                        ];
                        let mut leave = back;
                        leave.position_m = away;
                        self.phase(
                            &mut t,
                            back,
                            leave,
                            0.8,
                            Segment {
                                walking: true,
                                ..tag
                            },
                        );
                        pose = leave;
                        if let Some(inst) = self.instances.get_mut(id) {
                            inst.truth.remove_s = t;
                        }
                        self.trials.push(Trial {
                            id: trial,
                            parcel: id,
                            grasp: false,
                            start_s: start,
                            grasp_s: None,
                            end_s: t,
                        });
                    }
                }
            }
        }
        if self.duration_s <= 0.0 {
            return Err(Error::Scenario {
                name: sc.name,
                message: "the tasks take no time".into(),
            });
        }
        Ok(())
    }

    fn parcel_spec(&self, name: &str) -> Result<ParcelSpec> {
        self.scenario
            .parcel(name)
            .cloned()
            .ok_or_else(|| Error::Scenario {
                name: self.scenario.name.clone(),
                message: format!("no parcel type named '{name}'"),
            })
    }

    fn spawn(&mut self, spec: &ParcelSpec, at_m: [f64; 2], yaw_deg: f64, t_s: f64) -> usize {
        let [l, w, h] = spec.size_m;
        let volumetric = l * w * h * 1e6 / VOLUMETRIC_FACTOR_CM3_PER_KG;
        let id = self.instances.len();
        let rest = Isometry3::from_parts(
            Translation3::new(at_m[0], at_m[1], h * 0.5),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw_deg.to_radians()),
        );
        self.instances.push(Instance {
            truth: ParcelTruth {
                id,
                kind: spec.name.clone(),
                size_m: spec.size_m,
                weight_kg: spec.weight_kg.unwrap_or(volumetric),
                volumetric_weight_kg: volumetric,
                rest_position_m: [at_m[0], at_m[1], h * 0.5],
                spawn_s: t_s,
                remove_s: f64::INFINITY,
            },
            rest,
            held: None,
        });
        id
    }
}

impl Timeline {
    /// The timeline of `scenario` for a figure of `dims`.
    pub(super) fn build(scenario: &Scenario, dims: BodyDimensions) -> Result<Self> {
        let mut b = Builder {
            scenario,
            segments: Vec::new(),
            instances: Vec::new(),
            trials: Vec::new(),
            duration_s: 0.0,
        };
        b.build_timeline(dims)?;
        Ok(Self {
            segments: b.segments,
            instances: b.instances,
            trials: b.trials,
            duration_s: b.duration_s,
        })
    }

    pub(super) fn segment_at(&self, t_s: f64) -> Option<&Segment> {
        let i = self.segments.partition_point(|s| s.end_s <= t_s);
        self.segments.get(i).or_else(|| self.segments.last())
    }

    /// The parcel's pose at `t_s` and whether it is held; `None` when not in the scene.
    pub(super) fn parcel_pose(&self, id: usize, t_s: f64) -> Option<(Isometry3<f64>, bool)> {
        let inst = self.instances.get(id)?;
        if t_s < inst.truth.spawn_s || t_s >= inst.truth.remove_s {
            return None;
        }
        if let Some((g, r, offset)) = inst.held
            && t_s >= g
            && t_s < r
        {
            let pose = self.segment_at(t_s).map(|s| s.pose_at(t_s))?;
            return Some((hands_frame(&pose) * offset, true));
        }
        Some((inst.rest, false))
    }

    /// True bodies (parcel of the task, left hand, right hand) and their body-frame rates.
    pub(super) fn bodies_at(&self, t_s: f64, seg: &Segment) -> Bodies {
        let dt = 1e-3;
        let hands_at = |t: f64| {
            let p = self.segment_at(t).map_or(seg.pose_at(t), |s| s.pose_at(t));
            let k = p.keypoints(Layout::Coco17);
            let v = |i: usize| {
                k.get(i)
                    .map_or(Vector3::zeros(), |kp| Vector3::from(kp.position_in_world_m))
            };
            [hand_pose(v(7), v(9)), hand_pose(v(8), v(10))]
        };
        let parcel_at = |t: f64| {
            seg.parcel
                .and_then(|id| self.parcel_pose(id, t))
                .map(|(p, _)| p)
        };
        let (h0, h1) = (hands_at(t_s), hands_at(t_s + dt));
        let rate = |a: &Isometry3<f64>, b: &Isometry3<f64>| -> [f64; 3] {
            ((a.rotation.inverse() * b.rotation).scaled_axis() / dt).into()
        };
        let p0 = parcel_at(t_s);
        let pr = match (p0, parcel_at(t_s + dt)) {
            (Some(a), Some(b)) => rate(&a, &b),
            _ => [0.0; 3],
        };
        let [l0, r0] = h0;
        let [l1, r1] = h1;
        (
            [p0, Some(l0), Some(r0)],
            [pr, rate(&l0, &l1), rate(&r0, &r1)],
        )
    }
}
