//! The simulated workcell: a deterministic operator, parcels, camera and the simulated
//! perception, from a [`Scenario`] and a seed.
//!
//! The operator is `hrc_owas::synth`'s stick figure driven through a timeline built from the
//! scenario's tasks: walk to a parcel, bend (stoop or squat) until the hands reach it, grasp,
//! rise, carry, place it (on the floor, a table, or above the shoulders, with an optional
//! trunk twist), release, straighten. A reach task bends towards a parcel and withdraws
//! without grasping. Each frame gives
//! - the ground truth ([`Truth`]): the OWAS code of the generating angles (not of a
//!   classifier), the action label, whether a parcel is held, the grasp trials, the parcels'
//!   real sizes and weights;
//! - the simulated perception output ([`Observation`]): 3D joints with noise (twice as
//!   large along the viewing ray, as for depth-lifted keypoints) and dropouts, noisy 6-DoF
//!   poses and angular rates of the parcel and both hands, noisy parcel boxes and masks;
//! - the aligned depth image of the parcels at rest, rendered by `hrc_volumetric::Scene`
//!   with the D435 noise model (re-rendered only when the set of resting parcels changes:
//!   the renderer draws boxes, not the operator, so a held parcel is not in the depth).
//!
//! Everything random comes from one PCG stream seeded by the seed, so a seed reproduces a
//! run bit for bit.

use std::f64::consts::PI;
use std::sync::Arc;

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;
use rand_pcg::Pcg64Mcg;

use hrc_owas::synth::{BodyDimensions, SynthPosture};
use hrc_owas::{Arms, Back, Keypoint, Layout, Legs, Load, PostureCode, PostureThresholds};
use hrc_ukf::tracker::BodyPose;
use hrc_volumetric::Intrinsics;
use hrc_volumetric::{BoxSpec, Camera, DepthNoise, Scene};

use hrc_perception::skeleton_action::SkeletonAction;

use crate::error::{Error, Result};
use crate::feed::{self, FeedSender};
use crate::frame::{Clock, DepthFrame, Frame, FrameSource};
use crate::observation::{InstanceMask, MeasuredPose, Observation, ParcelDetection};
use crate::perceiver::SimulatedPerception;
use crate::truth::{ParcelTruth, Trial, Truth, TruthFeed};

pub mod scenario;

use scenario::{FaultSpec, LiftStyle, ParcelSpec, Scenario, TaskSpec};

/// The logistics factor the simulation's volumetric weights use, cm^3 per kg.
pub const VOLUMETRIC_FACTOR_CM3_PER_KG: f64 = 6000.0;

/// A depth rendering of a set of resting parcels, with their noisy masks.
#[derive(Debug, Clone)]
struct Rendered {
    resting: Vec<usize>,
    depth: Arc<DepthFrame>,
    masks: Vec<Arc<InstanceMask>>,
}

/// The parcel of the current task, left hand, right hand: true poses and body-frame rates.
type Bodies = ([Option<Isometry3<f64>>; 3], [[f64; 3]; 3]);

/// The depth image and the masks of the parcels in it.
type DepthAndMasks = (Arc<DepthFrame>, Vec<(usize, Arc<InstanceMask>)>);

/// A phase of the operator's timeline.
#[derive(Debug, Clone, Copy)]
struct Segment {
    start_s: f64,
    end_s: f64,
    from: SynthPosture,
    to: SynthPosture,
    /// Walking from `from.position_m` to `to.position_m` with leg swing.
    walking: bool,
    holding: Option<usize>,
    action: Option<SkeletonAction>,
    trial: Option<usize>,
    /// Parcel of the current task.
    parcel: Option<usize>,
}

/// A parcel instance with its motion.
#[derive(Debug, Clone)]
struct Instance {
    truth: ParcelTruth,
    rest: Isometry3<f64>,
    /// From grasp to release: the parcel in the hands' frame.
    held: Option<(f64, f64, Isometry3<f64>)>,
}

/// The arms and legs of the basic postures.
fn neutral(dims: BodyDimensions) -> SynthPosture {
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

fn carrying(base: SynthPosture) -> SynthPosture {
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

fn with_arms(mut p: SynthPosture, elevation_rad: f64, elbow_rad: f64) -> SynthPosture {
    p.left_arm_elevation_rad = elevation_rad;
    p.right_arm_elevation_rad = elevation_rad;
    p.left_elbow_flexion_rad = elbow_rad;
    p.right_elbow_flexion_rad = elbow_rad;
    p
}

/// Wrist midpoint of a pose, world.
fn wrists(p: &SynthPosture) -> Vector3<f64> {
    let k = p.keypoints(Layout::Coco17);
    let at = |i: usize| {
        k.get(i)
            .map_or(Vector3::zeros(), |kp| Vector3::from(kp.position_in_world_m))
    };
    (at(9) + at(10)) * 0.5
}

/// Bisection on a monotonic parameter so that `f(x)` reaches `target`.
fn solve(lo: f64, hi: f64, target: f64, f: impl Fn(f64) -> f64) -> f64 {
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
fn bend_pose(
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
fn heading_towards(from: [f64; 2], to: [f64; 2]) -> Option<f64> {
    let (dx, dy) = (to[0] - from[0], to[1] - from[1]);
    ((dx * dx + dy * dy).sqrt() > 1e-6).then(|| (-dx).atan2(dy))
}

fn wrap(a: f64) -> f64 {
    (a + PI).rem_euclid(2.0 * PI) - PI
}

fn ease(u: f64) -> f64 {
    let u = u.clamp(0.0, 1.0);
    u * u * (3.0 - 2.0 * u)
}

fn lerp_pose(a: &SynthPosture, b: &SynthPosture, u: f64) -> SynthPosture {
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

/// Height of the wrists above a parcel's top when the hands hold it, metres.
const GRIP_ABOVE_TOP_M: f64 = 0.02;

/// Stride length of the walk, metres.
const STRIDE_M: f64 = 0.75;
/// Thigh swing amplitude while walking, radians.
const HIP_SWING_RAD: f64 = 0.3;
/// Added knee flexion of the swinging leg, radians.
const KNEE_SWING_RAD: f64 = 0.3;

impl Segment {
    fn pose_at(&self, t_s: f64) -> SynthPosture {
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

/// The hands' frame: origin at the wrist midpoint, axes of the heading plus the trunk twist.
fn hands_frame(p: &SynthPosture) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::from(wrists(p)),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), p.heading_rad + p.trunk_twist_rad),
    )
}

fn quat_wxyz(q: &UnitQuaternion<f64>) -> [f64; 4] {
    [q.w, q.i, q.j, q.k]
}

fn tracked(iso: &Isometry3<f64>) -> BodyPose {
    BodyPose {
        position_m: iso.translation.vector.into(),
        orientation: quat_wxyz(&iso.rotation),
    }
}

/// Hand pose: at the wrist, x along the forearm, z as near world-up as possible.
fn hand_pose(elbow: Vector3<f64>, wrist: Vector3<f64>) -> Isometry3<f64> {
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
fn truth_code(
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

/// The simulated workcell; a [`FrameSource`].
#[derive(Debug)]
pub struct Workcell {
    scenario: Scenario,
    seed: u64,
    layout: Layout,
    intrinsics: Intrinsics,
    camera: Camera,
    segments: Vec<Segment>,
    instances: Vec<Instance>,
    trials: Vec<Trial>,
    duration_s: f64,
    thresholds: PostureThresholds,
    rng: Pcg64Mcg,
    frame: u64,
    /// The end of the run (defaults to the timeline's end).
    stop_s: f64,
    /// The current rendering and the empty floor's (rendered once).
    rendered: Option<Rendered>,
    empty: Option<Arc<DepthFrame>>,
    renders: u64,
    /// Where the simulated perception's observations go, once it is made.
    observations: Option<FeedSender<Observation>>,
    /// Where the ground truth goes, once a recorder asks for it.
    truths: Option<FeedSender<Truth>>,
}

impl Workcell {
    /// Builds the workcell of `scenario` with `seed`; the skeleton comes in `layout`.
    pub fn new(scenario: Scenario, seed: u64, layout: Layout) -> Result<Self> {
        let intrinsics = Intrinsics::d435_colour_640x480();
        let camera =
            Camera::looking_at(intrinsics, scenario.camera.eye_m, scenario.camera.target_m)
                .ok_or_else(|| Error::Scenario {
                    name: scenario.name.clone(),
                    message: "camera.eye_m equals camera.target_m".into(),
                })?;
        let mut dims = BodyDimensions::default();
        let s = scenario.operator.height_scale;
        for v in [
            &mut dims.thigh_m,
            &mut dims.shank_m,
            &mut dims.ankle_height_m,
            &mut dims.hip_width_m,
            &mut dims.trunk_m,
            &mut dims.shoulder_width_m,
            &mut dims.upper_arm_m,
            &mut dims.forearm_m,
            &mut dims.head_m,
        ] {
            *v *= s;
        }
        let mut w = Self {
            seed,
            layout,
            intrinsics,
            camera,
            segments: Vec::new(),
            instances: Vec::new(),
            trials: Vec::new(),
            duration_s: 0.0,
            thresholds: PostureThresholds::default(),
            rng: Pcg64Mcg::seed_from_u64(seed),
            frame: 0,
            stop_s: 0.0,
            rendered: None,
            empty: None,
            renders: 0,
            observations: None,
            truths: None,
            scenario,
        };
        w.build_timeline(dims)?;
        w.stop_s = w.duration_s;
        Ok(w)
    }

    /// Ends the run after `seconds` of scenario time (the timeline wraps around when it is
    /// shorter).
    pub fn with_duration(mut self, seconds: f64) -> Self {
        self.stop_s = seconds.max(0.0);
        self
    }

    /// The scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The seed.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Length of one pass of the timeline, seconds.
    pub fn timeline_s(&self) -> f64 {
        self.duration_s
    }

    /// Scenario time at which the run ends, seconds.
    pub fn stop_s(&self) -> f64 {
        self.stop_s
    }

    /// The grasp trials of one pass of the timeline.
    pub fn trials(&self) -> &[Trial] {
        &self.trials
    }

    /// The parcel instances of one pass of the timeline.
    pub fn parcels(&self) -> Vec<ParcelTruth> {
        self.instances.iter().map(|i| i.truth.clone()).collect()
    }

    /// The number of frames the run delivers (blacked-out frames excluded).
    pub fn frame_count(&self) -> u64 {
        let mut n = 0;
        let mut k = 0;
        while let Some((next, _)) = self.time_of(k) {
            n += 1;
            k = next + 1;
        }
        n
    }

    /// The simulated perception of this workcell: it receives the workcell's observation
    /// of every frame made from now on (a second call replaces the first).
    pub fn perception(&mut self) -> SimulatedPerception {
        let (tx, rx) = feed::channel();
        self.observations = Some(tx);
        SimulatedPerception::new(rx)
    }

    /// The ground truth of this workcell's run: the parcels and the timeline, and the truth
    /// of every frame made from now on (a second call replaces the first).
    pub fn ground_truth(&mut self) -> TruthFeed {
        let (tx, rx) = feed::channel();
        self.truths = Some(tx);
        TruthFeed {
            parcels: self.parcels(),
            timeline_s: self.timeline_s(),
            frames: rx,
        }
    }

    /// Depth renderings made so far.
    pub fn renders(&self) -> u64 {
        self.renders
    }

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

    fn segment_at(&self, t_s: f64) -> Option<&Segment> {
        let i = self.segments.partition_point(|s| s.end_s <= t_s);
        self.segments.get(i).or_else(|| self.segments.last())
    }

    /// The parcel's pose at `t_s` and whether it is held; `None` when not in the scene.
    fn parcel_pose(&self, id: usize, t_s: f64) -> Option<(Isometry3<f64>, bool)> {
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

    fn normal(&mut self) -> f64 {
        self.rng.sample(StandardNormal)
    }

    fn noisy_pose(&mut self, iso: &Isometry3<f64>, rate: [f64; 3]) -> MeasuredPose {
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

    /// True bodies (parcel of the task, left hand, right hand) and their body-frame rates.
    fn bodies_at(&self, t_s: f64, seg: &Segment) -> Bodies {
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

    /// Renders the resting parcels if their set changed.
    fn depth_for(&mut self, t_s: f64) -> Result<DepthAndMasks> {
        let resting: Vec<usize> = (0..self.instances.len())
            .filter(|&id| matches!(self.parcel_pose(id, t_s), Some((_, false))))
            .collect();
        if let Some(r) = &self.rendered
            && r.resting == resting
        {
            return Ok((
                Arc::clone(&r.depth),
                resting
                    .iter()
                    .copied()
                    .zip(r.masks.iter().cloned())
                    .collect(),
            ));
        }
        if resting.is_empty()
            && let Some(empty) = &self.empty
        {
            self.rendered = Some(Rendered {
                resting,
                depth: Arc::clone(empty),
                masks: Vec::new(),
            });
            return Ok((Arc::clone(empty), Vec::new()));
        }
        let boxes = resting
            .iter()
            .filter_map(|&id| self.instances.get(id))
            .map(|inst| BoxSpec {
                size_m: inst.truth.size_m,
                world_from_box: inst.rest,
            })
            .collect();
        self.renders += 1;
        let scene = Scene {
            camera: self.camera,
            boxes,
            noise: DepthNoise::d435(),
            depth_scale_m: 0.001,
            seed: self
                .seed
                .wrapping_mul(0x9E37_79B9_7F4A_7C15)
                .wrapping_add(self.renders),
        };
        let r = scene.render()?;
        let (w, h) = (r.width, r.height);
        let flip = self.scenario.operator.mask_edge_flip;
        let mut masks = Vec::with_capacity(r.masks.len());
        for m in &r.masks {
            let mut data = m.clone();
            // Flip boundary pixels: a segmenter's edge is uncertain by about a pixel.
            let (wu, hu) = (w as usize, h as usize);
            for y in 1..hu.saturating_sub(1) {
                for x in 1..wu.saturating_sub(1) {
                    let i = y * wu + x;
                    let c = m.get(i).copied().unwrap_or(0);
                    let edge = [i - 1, i + 1, i - wu, i + wu]
                        .iter()
                        .any(|&j| m.get(j).copied().unwrap_or(0) != c);
                    if edge
                        && self.rng.random::<f64>() < flip
                        && let Some(d) = data.get_mut(i)
                    {
                        *d = 255 - c;
                    }
                }
            }
            masks.push(Arc::new(InstanceMask {
                width: w,
                height: h,
                data,
            }));
        }
        let depth = Arc::new(DepthFrame {
            width: w,
            height: h,
            depth_z16: r.depth_z16,
            depth_scale_m: r.depth_scale_m,
            version: self.renders,
        });
        let out = resting.iter().copied().zip(masks.iter().cloned()).collect();
        if resting.is_empty() {
            self.empty = Some(Arc::clone(&depth));
        }
        self.rendered = Some(Rendered {
            resting,
            depth: Arc::clone(&depth),
            masks,
        });
        Ok((depth, out))
    }

    fn box_of(&mut self, iso: &Isometry3<f64>, size: [f64; 3]) -> Option<[f64; 4]> {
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

    /// Builds frame `k` of the run.
    fn make(&mut self, t_run_s: f64, clock: &Clock) -> Result<Frame> {
        // The timeline wraps around when the run is longer than one pass.
        let t_s = t_run_s % self.duration_s;
        let seg = *self.segment_at(t_s).ok_or_else(|| Error::Scenario {
            name: self.scenario.name.clone(),
            message: "empty timeline".into(),
        })?;
        let pose = seg.pose_at(t_s);
        let holding = seg
            .holding
            .filter(|&id| matches!(self.parcel_pose(id, t_s), Some((_, true))));
        let load_kg = holding
            .and_then(|id| self.instances.get(id))
            .map_or(0.0, |i| i.truth.weight_kg);
        let load = Load::from_kg(load_kg)?;
        let coco = pose.keypoints(Layout::Coco17);
        let code = truth_code(&pose, &coco, seg.walking, load, &self.thresholds);
        let joints = if self.layout == Layout::Coco17 {
            coco
        } else {
            pose.keypoints(self.layout)
        };
        let (bodies, rates) = self.bodies_at(t_s, &seg);

        // Simulated perception.
        let op = self.scenario.operator;
        let cam = self.camera.world_from_camera;
        let skeleton = if self.rng.random::<f64>() < op.skeleton_dropout {
            None
        } else {
            let mut out = Vec::with_capacity(joints.len());
            for k in &joints {
                if self.rng.random::<f64>() < op.joint_dropout {
                    out.push(Keypoint::MISSING);
                    continue;
                }
                let p = Point3::from(k.position_in_world_m);
                let pc = cam.inverse_transform_point(&p);
                let n = Vector3::new(self.normal(), self.normal(), 2.0 * self.normal())
                    * op.joint_noise_m;
                let pw = cam * (pc + n);
                out.push(Keypoint::with_confidence(pw.coords.into(), 0.9));
            }
            Some(out)
        };
        let mut hands = [None, None];
        for (slot, (body, rate)) in hands.iter_mut().zip(bodies.iter().zip(&rates).skip(1)) {
            if let Some(b) = body
                && self.rng.random::<f64>() >= op.hand_dropout
            {
                *slot = Some(self.noisy_pose(b, *rate));
            }
        }
        let parcel = match bodies.first() {
            Some(Some(b)) => Some(self.noisy_pose(b, rates[0])),
            _ => None,
        };
        let (depth, masks) = self.depth_for(t_s)?;
        let mut parcels = Vec::new();
        for id in 0..self.instances.len() {
            let Some((iso, held)) = self.parcel_pose(id, t_s) else {
                continue;
            };
            let size = self.instances.get(id).map_or([0.0; 3], |i| i.truth.size_m);
            let Some(xyxy) = self.box_of(&iso, size) else {
                continue;
            };
            let mask = masks
                .iter()
                .find(|(m, _)| *m == id)
                .map(|(_, m)| Arc::clone(m));
            parcels.push(ParcelDetection {
                score: 0.9,
                xyxy,
                mask,
                held,
            });
        }
        let observation = Observation {
            skeleton,
            layout: self.layout,
            parcel,
            hands,
            parcels,
            action: None,
        };
        let truth = Truth {
            time_s: t_s,
            code,
            category: code.action_category(),
            action: seg.action,
            holding,
            trial: seg.trial,
            bodies: bodies.map(|b| b.map(|i| tracked(&i))),
            joints,
        };
        let index = self.frame;
        self.frame += 1;
        // A receiver that is gone asks for nothing more; that is not the source's error.
        if let Some(tx) = &self.observations
            && !tx.send(index, observation)
        {
            self.observations = None;
        }
        if let Some(tx) = &self.truths
            && !tx.send(index, truth)
        {
            self.truths = None;
        }
        Ok(Frame {
            index,
            capture_ns: clock.now_ns(),
            timestamp_s: t_run_s,
            intrinsics: self.intrinsics,
            world_from_camera: cam,
            colour: None,
            depth: Some(depth),
        })
    }

    fn dt_s(&self) -> f64 {
        1.0 / self.scenario.camera_hz
    }

    /// Scenario time of frame `k`, skipping blacked-out frames; `None` past the end.
    fn time_of(&self, mut k: u64) -> Option<(u64, f64)> {
        loop {
            let t = k as f64 * self.dt_s();
            if t >= self.stop_s {
                return None;
            }
            let dark = self.scenario.faults.iter().any(|f| match f {
                FaultSpec::CameraBlackout {
                    start_s,
                    duration_s,
                } => t >= *start_s && t < start_s + duration_s,
            });
            if !dark {
                return Some((k, t));
            }
            k += 1;
        }
    }
}

impl FrameSource for Workcell {
    fn name(&self) -> String {
        self.scenario.name.clone()
    }

    fn rate_hz(&self) -> f64 {
        self.scenario.camera_hz
    }

    fn next_frame(&mut self, clock: &Clock) -> Result<Option<Frame>> {
        let Some((k, t)) = self.time_of(self.frame) else {
            return Ok(None);
        };
        self.frame = k;
        self.make(t, clock).map(Some)
    }

    fn next_timestamp_s(&self) -> Option<f64> {
        self.time_of(self.frame).map(|(_, t)| t)
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::indexing_slicing)]
    use super::*;
    use crate::observation::Perception;

    fn paper() -> Workcell {
        Workcell::new(Scenario::builtin("paper").unwrap(), 1, Layout::Coco17).unwrap()
    }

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

    #[test]
    fn the_paper_timeline_has_40_trials_and_parcels() {
        let w = paper();
        assert_eq!(w.trials().len(), 40);
        assert_eq!(w.trials().iter().filter(|t| t.grasp).count(), 30);
        assert_eq!(w.parcels().len(), 40);
        for t in w.trials() {
            assert!(t.start_s < t.end_s);
            if let Some(g) = t.grasp_s {
                assert!(g > t.start_s && g < t.end_s);
            }
            let p = &w.parcels()[t.parcel];
            assert!(p.spawn_s <= t.start_s && p.remove_s <= t.end_s + 1e-9);
        }
        let medium = w
            .parcels()
            .into_iter()
            .find(|p| p.kind == "medium")
            .unwrap();
        assert!((medium.volumetric_weight_kg - 0.4 * 0.3 * 0.25 * 1e6 / 6000.0).abs() < 1e-9);
        assert_eq!(medium.weight_kg, 7.5);
    }

    #[test]
    fn a_seed_reproduces_the_frames_and_the_parcel_moves_with_the_hands() {
        let clock = Clock::start();
        let (mut a, mut b) = (paper(), paper());
        let mut c = Workcell::new(Scenario::builtin("paper").unwrap(), 2, Layout::Coco17).unwrap();
        let mut feeds = [&mut a, &mut b, &mut c].map(|w| (w.perception(), w.ground_truth()));
        let mut held_frames = 0;
        for _ in 0..400 {
            let frames = [&mut a, &mut b, &mut c].map(|w| w.next_frame(&clock).unwrap().unwrap());
            // Missing joints are NaN, so compare the printed values (NaN prints equal).
            let seen: Vec<(String, String, Truth)> = frames
                .iter()
                .zip(&mut feeds)
                .map(|(f, (perception, truth))| {
                    let t = truth.frames.take(f.index).unwrap();
                    let obs = perception.perceive(f).unwrap();
                    (format!("{obs:?}"), format!("{t:?}"), t)
                })
                .collect();
            let (da, db, dc) = (&seen[0], &seen[1], &seen[2]);
            assert!(
                da.0 == db.0 && da.1 == db.1,
                "same seed, different frame {}",
                frames[0].index
            );
            assert!(da.1 == dc.1, "the truth does not depend on the seed");
            assert!(da.0 != dc.0, "another seed, same noise");
            let t = &da.2;
            if t.holding.is_some() {
                held_frames += 1;
                let (Some(p), Some(l), Some(r)) = (t.bodies[0], t.bodies[1], t.bodies[2]) else {
                    panic!("held parcel without bodies");
                };
                let mid = [0, 1, 2].map(|i| (l.position_m[i] + r.position_m[i]) / 2.0);
                let d = (0..3)
                    .map(|i| (p.position_m[i] - mid[i]).powi(2))
                    .sum::<f64>()
                    .sqrt();
                assert!(d < 0.3, "parcel {d} m from the hands");
            }
        }
        assert!(held_frames > 100);
        // The depth image is rendered only when the resting parcels change.
        assert!(a.renders() <= 3, "{}", a.renders());
    }

    #[test]
    fn a_blackout_skips_frames_and_the_run_ends() {
        let clock = Clock::start();
        let mut w = Workcell::new(Scenario::builtin("faults").unwrap(), 1, Layout::Coco17)
            .unwrap()
            .with_duration(5.0);
        let mut times = Vec::new();
        while let Some(f) = w.next_frame(&clock).unwrap() {
            times.push(f.timestamp_s);
        }
        // 150 frames in 5 s, minus the 45 of the 1.5 s blackout from 3.0 s.
        assert_eq!(times.len(), 105);
        let gap = times.windows(2).map(|p| p[1] - p[0]).fold(0.0, f64::max);
        assert!((gap - 1.5 - 1.0 / 30.0).abs() < 1e-9, "{gap}");
    }
}
