//! The stages' logic, one struct per stage, free of threads so each can be tested and
//! benchmarked alone; [`crate::runtime`] runs each in its own thread.

use std::sync::Arc;

use nalgebra::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion, Vector3};

use hrc_owas::{Keypoint, Layout, Load, RiskSignal, Skeleton, StreamingClassifier};
use hrc_perception::skeleton_action::{SkeletonAction, SkeletonActionRecognizer};
use hrc_ukf::tracker::{BODIES, BodyEstimate, BodyPose, Tracker, TrackerModel};
use hrc_volumetric::{DepthImage, Estimate, Estimator, Intrinsics, Mask, Region};

use crate::config::{
    FatigueConfig, FatigueRule, GraspConfig, TrackingConfig, VolumetricConfig, VolumetricMode,
};
use crate::error::{Error, Result};
use crate::frame::DepthFrame;
use crate::observation::{InstanceMask, Observation};

// ---------------------------------------------------------------------------------------------
// Skeleton gap filling.

/// Fills short gaps in the skeleton: a joint (or the whole skeleton) missing in a frame takes
/// its last detected position if that is at most `max_gap_s` old, so one missed detection
/// does not make the OWAS codes unknown. Older gaps stay missing ("unknown is a value").
#[derive(Debug, Clone)]
pub struct JointGapFiller {
    max_gap_s: f64,
    last: Vec<Option<(f64, Keypoint)>>,
    filled: u64,
}

impl JointGapFiller {
    /// A filler bridging gaps of at most `max_gap_s` (0 disables it).
    pub fn new(max_gap_s: f64) -> Self {
        Self {
            max_gap_s,
            last: Vec::new(),
            filled: 0,
        }
    }

    /// Joints filled so far.
    pub fn filled(&self) -> u64 {
        self.filled
    }

    /// Fills `skeleton` in place (joints with confidence below `min_confidence` are missing).
    pub fn fill(
        &mut self,
        timestamp_s: f64,
        skeleton: &mut Option<Vec<Keypoint>>,
        n_joints: usize,
        min_confidence: f64,
    ) {
        if self.last.len() != n_joints {
            self.last = vec![None; n_joints];
        }
        if skeleton.is_none() {
            if self.max_gap_s <= 0.0 || self.last.iter().all(Option::is_none) {
                return;
            }
            *skeleton = Some(vec![Keypoint::MISSING; n_joints]);
        }
        let Some(joints) = skeleton else {
            return;
        };
        for (k, last) in joints.iter_mut().zip(self.last.iter_mut()) {
            if k.valid_position(min_confidence).is_some() {
                *last = Some((timestamp_s, *k));
            } else if let Some((t, prev)) = *last
                && timestamp_s - t <= self.max_gap_s
            {
                *k = prev;
                self.filled += 1;
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Tracking.

/// The tracking stage: one `hrc_ukf` tracker for the parcel and both hands.
#[derive(Debug)]
pub struct TrackingStage {
    model: TrackerModel,
    config: TrackingConfig,
    tracker: Option<Tracker>,
    last_s: Option<f64>,
    last_seen_s: [Option<f64>; BODIES],
    resets: u64,
}

impl TrackingStage {
    /// A stage with `config`.
    pub fn new(config: &TrackingConfig) -> Result<Self> {
        let model = match config.model.as_str() {
            "quaternion" => TrackerModel::Quaternion,
            "paper" => TrackerModel::Paper,
            "paper-normalised" => TrackerModel::PaperNormalised,
            other => {
                return Err(Error::Config {
                    name: "tracking.model".into(),
                    message: format!("'{other}': quaternion, paper or paper-normalised"),
                });
            }
        };
        Ok(Self {
            model,
            config: config.clone(),
            tracker: None,
            last_s: None,
            last_seen_s: [None; BODIES],
            resets: 0,
        })
    }

    /// Bodies restarted so far (new parcels, re-found hands).
    pub fn resets(&self) -> u64 {
        self.resets
    }

    /// One frame: the tracked parcel, left and right hand (`None`: not tracked or lost).
    pub fn step(
        &mut self,
        timestamp_s: f64,
        obs: &Observation,
    ) -> Result<[Option<BodyEstimate>; BODIES]> {
        let z: [Option<BodyPose>; BODIES] = [
            obs.parcel.map(|m| m.pose),
            obs.hands[0].map(|m| m.pose),
            obs.hands[1].map(|m| m.pose),
        ];
        let rates = [
            obs.parcel.map_or([0.0; 3], |m| m.rate_radps),
            obs.hands[0].map_or([0.0; 3], |m| m.rate_radps),
            obs.hands[1].map_or([0.0; 3], |m| m.rate_radps),
        ];
        for (seen, m) in self.last_seen_s.iter_mut().zip(&z) {
            if m.is_some() {
                *seen = Some(timestamp_s);
            }
        }
        match (&mut self.tracker, self.last_s) {
            (Some(tracker), Some(last)) => {
                let dt = timestamp_s - last;
                if !(dt.is_finite() && dt > 0.0) {
                    return Err(Error::Stage {
                        stage: "tracking",
                        message: format!("frame time {timestamp_s} s is not after {last} s"),
                    });
                }
                // A measurement far from its track is a new body (another parcel).
                let estimates = tracker.bodies();
                for (i, (m, e)) in z.iter().zip(&estimates).enumerate() {
                    if let Some(m) = m {
                        let d = dist(m.position_m, e.position_m);
                        if d > self.config.reset_jump_m {
                            tracker.reset_body(i, m)?;
                            self.resets += 1;
                        }
                    }
                }
                tracker.step_partial(dt, &rates, &z)?;
            }
            _ => {
                if let [Some(a), Some(b), Some(c)] = z {
                    self.tracker = Some(match self.model {
                        TrackerModel::Quaternion => {
                            Tracker::new(TrackerModel::Quaternion, &[a, b, c])?
                        }
                        m => {
                            Tracker::with_layout(m, hrc_ukf::tracker::Layout::PerBody, &[a, b, c])?
                        }
                    });
                }
            }
        }
        if self.tracker.is_some() {
            self.last_s = Some(timestamp_s);
        }
        let Some(tracker) = &self.tracker else {
            return Ok([None; BODIES]);
        };
        let lost = self.config.lost_after_s;
        let bodies = tracker.bodies();
        Ok(std::array::from_fn(|i| {
            let fresh = self
                .last_seen_s
                .get(i)
                .copied()
                .flatten()
                .is_some_and(|s| timestamp_s - s <= lost);
            if fresh { bodies.get(i).copied() } else { None }
        }))
    }
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

// ---------------------------------------------------------------------------------------------
// Volumetric weight.

/// A parcel measured at rest.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MeasuredParcel {
    /// Measurement number, from 0.
    pub id: u64,
    /// Sensor time of the measurement, seconds.
    pub timestamp_s: f64,
    /// Top-face centre in the world, metres.
    pub position_m: [f64; 3],
    /// Pixels in its mask when measured.
    pub mask_pixels: u64,
    /// The estimate.
    pub estimate: Estimate,
}

/// The volumetric stage: measures each parcel once where it rests, remembers it by position.
#[derive(Debug)]
pub struct VolumetricStage {
    config: VolumetricConfig,
    estimator: Estimator,
    /// The estimator's settings (paper mode without a `Dmax` takes it from the floor per
    /// measurement).
    settings: hrc_volumetric::Config,
    known: Vec<(MeasuredParcel, f64)>,
    next_id: u64,
    /// The masks of the last frame and the parcel each showed (unchanged masks are not
    /// measured again).
    seen_masks: Vec<(Arc<InstanceMask>, Option<u64>)>,
    failures: u64,
    shared: Arc<Vec<MeasuredParcel>>,
}

/// What the volumetric stage did on a frame.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct VolumetricOutput {
    /// Parcels measured on this frame.
    pub measured: Vec<MeasuredParcel>,
    /// Every remembered parcel.
    pub known: Arc<Vec<MeasuredParcel>>,
    /// Measurements that failed on this frame (error text).
    pub failed: Vec<String>,
}

impl VolumetricStage {
    /// A stage with `config`.
    pub fn new(config: &VolumetricConfig) -> Result<Self> {
        let est = hrc_volumetric::Config {
            mode: match config.mode {
                VolumetricMode::Metric => hrc_volumetric::Mode::Metric,
                VolumetricMode::Paper => hrc_volumetric::Mode::Paper,
            },
            factor_cm3_per_kg: config.factor_cm3_per_kg,
            dmax_m: config.dmax_m,
            ..hrc_volumetric::Config::default()
        };
        Ok(Self {
            config: *config,
            estimator: Estimator::new(est)?,
            settings: est,
            known: Vec::new(),
            next_id: 0,
            seen_masks: Vec::new(),
            failures: 0,
            shared: Arc::new(Vec::new()),
        })
    }

    /// Measurements that failed so far.
    pub fn failures(&self) -> u64 {
        self.failures
    }

    /// One frame.
    pub fn step(
        &mut self,
        timestamp_s: f64,
        obs: &Observation,
        depth: Option<&DepthFrame>,
        intrinsics: &Intrinsics,
        world_from_camera: &Isometry3<f64>,
    ) -> Result<VolumetricOutput> {
        let mut out = VolumetricOutput::default();
        let forget = self.config.forget_after_s;
        let before = self.known.len();
        self.known.retain(|(_, last)| timestamp_s - last <= forget);
        let mut changed = self.known.len() != before;
        let masks: Vec<Arc<InstanceMask>> = obs
            .parcels
            .iter()
            .filter(|d| !d.held)
            .filter_map(|d| d.mask.clone())
            .collect();
        let mut seen = Vec::with_capacity(masks.len());
        if let Some(depth) = depth {
            for mask in &masks {
                if let Some((_, id)) = self.seen_masks.iter().find(|(m, _)| Arc::ptr_eq(m, mask)) {
                    // The same mask as before: its parcel is still there.
                    if let Some((_, last)) = self.known.iter_mut().find(|(k, _)| Some(k.id) == *id)
                    {
                        *last = timestamp_s;
                    }
                    seen.push((Arc::clone(mask), *id));
                    continue;
                }
                let Some((position, pixels, centroid)) =
                    mask_top_world(mask, depth, intrinsics, world_from_camera)
                else {
                    seen.push((Arc::clone(mask), None));
                    continue;
                };
                if let Some((k, last)) = self.known.iter_mut().find(|(k, _)| {
                    // Same place and about the same size in the image.
                    let area =
                        (pixels as f64 - k.mask_pixels as f64).abs() / k.mask_pixels.max(1) as f64;
                    dist_xy(k.position_m, position) <= self.config.same_parcel_m && area <= 0.25
                }) {
                    *last = timestamp_s;
                    seen.push((Arc::clone(mask), Some(k.id)));
                    continue;
                }
                let image = DepthImage::z16(
                    &depth.depth_z16,
                    depth.width,
                    depth.height,
                    depth.depth_scale_m,
                )?;
                let m = Mask::new(&mask.data, mask.width, mask.height)?;
                let result = match (self.settings.mode, self.settings.dmax_m) {
                    // The paper's Dmax: the floor's depth behind the parcel, from the camera
                    // pose (the floor is z = 0).
                    (hrc_volumetric::Mode::Paper, None) => {
                        match floor_depth_m(intrinsics, world_from_camera, centroid) {
                            Some(d) => Estimator::new(hrc_volumetric::Config {
                                dmax_m: Some(d),
                                ..self.settings
                            })
                            .and_then(|mut e| e.estimate(&image, Region::Mask(m), intrinsics)),
                            None => Err(hrc_volumetric::VolumetricError::Scene(
                                "the floor is not in view behind the parcel (no Dmax)".into(),
                            )),
                        }
                    }
                    _ => self.estimator.estimate(&image, Region::Mask(m), intrinsics),
                };
                match result {
                    Ok(estimate) => {
                        let p = MeasuredParcel {
                            id: self.next_id,
                            timestamp_s,
                            position_m: position,
                            mask_pixels: pixels,
                            estimate,
                        };
                        self.next_id += 1;
                        seen.push((Arc::clone(mask), Some(p.id)));
                        self.known.push((p.clone(), timestamp_s));
                        out.measured.push(p);
                    }
                    Err(e) => {
                        self.failures += 1;
                        seen.push((Arc::clone(mask), None));
                        out.failed.push(e.to_string());
                    }
                }
            }
        }
        // Remember only the masks of this frame.
        self.seen_masks = seen;
        changed |= !out.measured.is_empty();
        if changed {
            self.shared = Arc::new(self.known.iter().map(|(k, _)| k.clone()).collect());
        }
        out.known = Arc::clone(&self.shared);
        Ok(out)
    }
}

fn dist_xy(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

/// The world position of a parcel's top-face centre from its mask, the mask's pixel count
/// and its centroid pixel.
fn mask_top_world(
    mask: &InstanceMask,
    depth: &DepthFrame,
    intr: &Intrinsics,
    world_from_camera: &Isometry3<f64>,
) -> Option<([f64; 3], u64, [f64; 2])> {
    let (mut sx, mut sy, mut n) = (0.0f64, 0.0f64, 0u64);
    let w = mask.width as usize;
    for (i, &v) in mask.data.iter().enumerate() {
        if v != 0 {
            sx += (i % w) as f64;
            sy += (i / w) as f64;
            n += 1;
        }
    }
    if n == 0 {
        return None;
    }
    let (cx, cy) = (sx / n as f64, sy / n as f64);
    // The parcel's top face: deproject (a subsample of) the mask's pixels with depth, keep
    // the points within TOP_BAND_M of the highest (its 98th percentile, against flying
    // pixels) and take their centre. The mask's own centroid would lean towards the camera
    // on a tall box seen at an angle (its side face is in the mask too).
    let step = (n as usize / MAX_TOP_POINTS).max(1);
    let mut points: Vec<[f64; 3]> = Vec::with_capacity(MAX_TOP_POINTS + 1);
    for (k, (i, _)) in mask
        .data
        .iter()
        .enumerate()
        .filter(|(_, v)| **v != 0)
        .enumerate()
    {
        if k % step != 0 {
            continue;
        }
        let z = depth.depth_z16.get(i).copied().unwrap_or(0);
        if z == 0 {
            continue;
        }
        let (u, v) = ((i % w) as f32, (i / w) as f32);
        let p = intr.deproject([u, v], (f64::from(z) * depth.depth_scale_m) as f32);
        let pw = world_from_camera * Point3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]));
        points.push(pw.coords.into());
    }
    if points.is_empty() {
        return None;
    }
    let mut zs: Vec<f64> = points.iter().map(|p| p[2]).collect();
    zs.sort_by(f64::total_cmp);
    let top = zs.get((zs.len() - 1) * 98 / 100).copied()?;
    let (mut acc, mut m) = ([0.0f64; 3], 0usize);
    for p in points.iter().filter(|p| p[2] >= top - TOP_BAND_M) {
        for (a, v) in acc.iter_mut().zip(p) {
            *a += v;
        }
        m += 1;
    }
    if m == 0 {
        return None;
    }
    Some((acc.map(|a| a / m as f64), n, [cx, cy]))
}

/// At most about this many mask points place a parcel.
const MAX_TOP_POINTS: usize = 4096;
/// Points this far below the highest belong to the top face, metres.
const TOP_BAND_M: f64 = 0.03;

/// The depth (camera z) of the floor (world z = 0) seen at `pixel`, if the ray hits it.
fn floor_depth_m(
    intr: &Intrinsics,
    world_from_camera: &Isometry3<f64>,
    pixel: [f64; 2],
) -> Option<f64> {
    let ray = intr.ray([pixel[0] as f32, pixel[1] as f32]);
    let dir = world_from_camera.transform_vector(&nalgebra::Vector3::from(ray));
    let origin = world_from_camera.translation.vector;
    // The ray's camera-frame z is 1, so the parameter is the depth.
    (dir.z < -1e-9)
        .then(|| -origin.z / dir.z)
        .filter(|d| d.is_finite() && *d > 0.0)
}

// ---------------------------------------------------------------------------------------------
// Grasp intention.

/// The grasp stage's view of one frame.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GraspOutput {
    /// The smaller hand-to-parcel-surface distance, metres.
    pub distance_m: Option<f64>,
    /// How fast that hand closes in on the parcel, m/s (positive: approaching).
    pub approach_mps: Option<f64>,
    /// Whether the operator shows the intention to grasp (or holds) the parcel.
    pub intention: bool,
    /// The intention started on this frame.
    pub intention_started: bool,
    /// Whether the parcel is held (moving with a hand in contact).
    pub holding: bool,
    /// The measured parcel the tracked parcel is (held, or the one the hands go to).
    pub target: Option<MeasuredParcel>,
}

/// Grasp-intention detection from the tracked hands and parcel: distance of each hand to the
/// parcel's surface (the parcel's box in its tracked pose, its size from the volumetric
/// stage), the approach speed (relative velocity along the closing direction), contact.
#[derive(Debug, Clone)]
pub struct GraspStage {
    config: GraspConfig,
    contact_since_s: Option<f64>,
    intention: bool,
    holding: bool,
    target: Option<MeasuredParcel>,
    last_parcel_m: Option<[f64; 3]>,
}

impl GraspStage {
    /// A stage with `config`.
    pub fn new(config: &GraspConfig) -> Self {
        Self {
            config: *config,
            contact_since_s: None,
            intention: false,
            holding: false,
            target: None,
            last_parcel_m: None,
        }
    }

    /// One frame: tracked bodies, the remembered parcels.
    pub fn step(
        &mut self,
        timestamp_s: f64,
        bodies: &[Option<BodyEstimate>; BODIES],
        known: &[MeasuredParcel],
    ) -> GraspOutput {
        let c = self.config;
        let [parcel, lh, rh] = bodies;
        let Some(parcel) = parcel else {
            // The parcel is gone (taken away or lost): nothing to grasp.
            self.reset();
            return GraspOutput::default();
        };
        // A jump of the tracked parcel is another parcel.
        if self
            .last_parcel_m
            .is_some_and(|p| dist(p, parcel.position_m) > c.jump_m)
        {
            self.reset();
        }
        self.last_parcel_m = Some(parcel.position_m);
        if !(self.holding || self.intention) || self.target.is_none() {
            self.target = known
                .iter()
                .filter(|k| dist_xy(k.position_m, parcel.position_m) <= c.target_radius_m)
                .min_by(|a, b| {
                    dist_xy(a.position_m, parcel.position_m)
                        .total_cmp(&dist_xy(b.position_m, parcel.position_m))
                })
                .cloned();
        }
        let size = self.target.as_ref().map_or(c.default_size_m, |t| {
            [t.estimate.length_m, t.estimate.width_m, t.estimate.height_m]
        });
        let q = parcel.orientation;
        let rot = UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3]));
        let world_from_parcel =
            Isometry3::from_parts(Translation3::from(Vector3::from(parcel.position_m)), rot);
        let pv = Vector3::from(parcel.velocity_mps);
        let mut best: Option<(f64, f64)> = None;
        for hand in [lh, rh].into_iter().flatten() {
            let local = world_from_parcel.inverse_transform_point(&Point3::from(hand.position_m));
            let half = [size[0] / 2.0, size[1] / 2.0, size[2] / 2.0];
            let out = Vector3::new(
                (local.x.abs() - half[0]).max(0.0) * local.x.signum(),
                (local.y.abs() - half[1]).max(0.0) * local.y.signum(),
                (local.z.abs() - half[2]).max(0.0) * local.z.signum(),
            );
            let d = out.norm();
            // Closing speed: relative velocity against the outward direction.
            let dir_world = rot * out.try_normalize(1e-9).unwrap_or_else(Vector3::zeros);
            let rel = Vector3::from(hand.velocity_mps) - pv;
            let approach = -rel.dot(&dir_world);
            if best.is_none_or(|(bd, _)| d < bd) {
                best = Some((d, approach));
            }
        }
        let Some((d, approach)) = best else {
            return GraspOutput {
                intention: self.intention,
                holding: self.holding,
                target: self.target.clone(),
                ..GraspOutput::default()
            };
        };
        let contact = d <= c.contact_m;
        if contact {
            self.contact_since_s.get_or_insert(timestamp_s);
        } else {
            self.contact_since_s = None;
        }
        let dwelt = self
            .contact_since_s
            .is_some_and(|s| timestamp_s - s >= c.dwell_s);
        let was = self.intention;
        if !self.intention && ((d <= c.near_m && approach >= c.approach_mps) || dwelt) {
            self.intention = true;
        }
        // Held: the hand closed on the parcel (contact held for the dwell time), or the
        // parcel moves with a hand in contact.
        if self.intention && !self.holding && contact && (dwelt || pv.norm() >= c.lift_mps) {
            self.holding = true;
        }
        if d > c.release_m {
            self.intention = false;
            self.holding = false;
        }
        GraspOutput {
            distance_m: Some(d),
            approach_mps: Some(approach),
            intention: self.intention,
            intention_started: self.intention && !was,
            holding: self.holding,
            target: self.target.clone(),
        }
    }

    fn reset(&mut self) {
        self.contact_since_s = None;
        self.intention = false;
        self.holding = false;
        self.target = None;
        self.last_parcel_m = None;
    }
}

// ---------------------------------------------------------------------------------------------
// OWAS.

/// The OWAS stage's result for one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct OwasOutput {
    /// The streaming classifier's assessment.
    pub assessment: hrc_owas::FrameAssessment,
    /// The tree's `fatigue_level`, 0-1.
    pub fatigue_level: f64,
    /// Whether the level is at or above the threshold.
    pub risky: bool,
    /// The level crossed the threshold upwards on this frame.
    pub risk_rising: bool,
    /// A sustained-risk episode is open.
    pub sustained: bool,
}

/// OWAS from the 3D skeleton (`hrc_owas::StreamingClassifier`) and the fatigue rule.
#[derive(Debug, Clone)]
pub struct OwasStage {
    stream: StreamingClassifier,
    fatigue: FatigueConfig,
    layout: Layout,
    missing: Vec<Keypoint>,
    level: f64,
    risky_until_s: Option<(f64, f64)>,
    sustained: bool,
    risky: bool,
}

impl OwasStage {
    /// A stage reading skeletons in `layout`.
    pub fn new(
        config: hrc_owas::StreamConfig,
        fatigue: FatigueConfig,
        layout: Layout,
    ) -> Result<Self> {
        let n = layout_len(layout);
        Ok(Self {
            stream: StreamingClassifier::new(config)?,
            fatigue,
            layout,
            missing: vec![Keypoint::MISSING; n],
            level: 0.0,
            risky_until_s: None,
            sustained: false,
            risky: false,
        })
    }

    /// The running session summary.
    pub fn summary(&self) -> hrc_owas::SessionSummary {
        self.stream.summary()
    }

    /// One frame.
    pub fn step(
        &mut self,
        timestamp_s: f64,
        skeleton: Option<&[Keypoint]>,
        load_kg: Option<f64>,
    ) -> Result<OwasOutput> {
        let joints = skeleton.unwrap_or(&self.missing);
        let sk = Skeleton::new(self.layout, joints)?;
        let load = load_kg
            .map(Load::from_kg)
            .transpose()?
            .unwrap_or(Load::UpTo10Kg);
        let a = self.stream.push(timestamp_s, &sk, Some(load))?;
        match a.risk {
            Some(RiskSignal::Started { .. }) => self.sustained = true,
            Some(RiskSignal::Ended(_)) => self.sustained = false,
            None => {}
        }
        let from_category =
            |c: Option<hrc_owas::ActionCategory>| c.map(|c| (f64::from(c.code()) - 1.0) / 3.0);
        let now = match self.fatigue.rule {
            FatigueRule::Smoothed => from_category(a.smoothed),
            FatigueRule::Raw => from_category(a.category),
            FatigueRule::Sustained => Some(if self.sustained { 1.0 } else { 0.0 }),
        };
        // Unknown keeps the last level.
        if let Some(level) = now {
            self.level = level;
        }
        let th = self.fatigue.threshold;
        if self.level >= th {
            self.risky_until_s = Some((timestamp_s + self.fatigue.hold_s, self.level));
        }
        let level = match self.risky_until_s {
            Some((until, held)) if timestamp_s <= until => self.level.max(held),
            _ => self.level,
        };
        let risky = level >= th;
        let rising = risky && !self.risky;
        self.risky = risky;
        Ok(OwasOutput {
            assessment: a,
            fatigue_level: level,
            risky,
            risk_rising: rising,
            sustained: self.sustained,
        })
    }
}

/// The number of joints of a layout.
pub fn layout_len(layout: Layout) -> usize {
    match layout {
        Layout::Coco17 => 17,
        Layout::Body25 => 25,
        Layout::MediaPipe33 => 33,
    }
}

// ---------------------------------------------------------------------------------------------
// Action recognition.

/// Action recognition: the action model's scores when perception gives them (SlowOnly),
/// else the skeleton-based recogniser of `hrc-perception`.
#[derive(Debug, Clone)]
pub struct ActionStage {
    recognizer: SkeletonActionRecognizer,
    buffer: Vec<Option<[f64; 3]>>,
}

impl ActionStage {
    /// A stage for skeletons in `layout`.
    pub fn new(layout: Layout) -> Result<Self> {
        let l = match layout {
            Layout::Coco17 => hrc_perception::Layout::Coco17,
            Layout::Body25 => hrc_perception::Layout::Body25,
            Layout::MediaPipe33 => hrc_perception::Layout::MediaPipe33,
        };
        Ok(Self {
            recognizer: SkeletonActionRecognizer::new(l)?,
            buffer: Vec::new(),
        })
    }

    /// One frame: the action (`None`: none of the three).
    pub fn step(&mut self, timestamp_s: f64, obs: &Observation) -> Result<Option<SkeletonAction>> {
        if let Some(scores) = &obs.action {
            let best = scores
                .scores
                .iter()
                .enumerate()
                .max_by(|a, b| a.1.total_cmp(b.1))
                .and_then(|(i, _)| scores.labels.get(i));
            return Ok(best.and_then(|l| SkeletonAction::ALL.into_iter().find(|a| a.label() == l)));
        }
        let Some(joints) = &obs.skeleton else {
            return Ok(self.recognizer.state());
        };
        self.buffer.clear();
        self.buffer
            .extend(joints.iter().map(|k| k.valid_position(0.3)));
        Ok(self.recognizer.push(timestamp_s, &self.buffer)?)
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::indexing_slicing)]
    use super::*;
    use crate::observation::MeasuredPose;
    use hrc_owas::synth::BodyPose as Figure;

    fn body(p: [f64; 3], v: [f64; 3]) -> Option<BodyEstimate> {
        Some(BodyEstimate {
            position_m: p,
            velocity_mps: v,
            orientation: [1.0, 0.0, 0.0, 0.0],
            angular_velocity_radps: None,
        })
    }

    /// A hand coming down onto a 0.4 x 0.3 x 0.2 m parcel shows the intention before it
    /// touches, holds it after the dwell; a hand stopping 0.3 m above shows none.
    #[test]
    fn grasp_intention_from_distance_approach_and_contact() {
        let c = GraspConfig {
            default_size_m: [0.4, 0.3, 0.2],
            ..GraspConfig::default()
        };
        let parcel = body([0.0, 0.0, 0.1], [0.0; 3]);
        let run = |stop_z: f64| {
            let mut g = GraspStage::new(&c);
            let mut started = None;
            let mut held = None;
            for k in 0..90 {
                let t = k as f64 / 30.0;
                // From 0.9 m down at 0.5 m/s to stop_z, then stay.
                let z = (0.9 - 0.5 * t).max(stop_z);
                let vz = if z > stop_z { -0.5 } else { 0.0 };
                let out = g.step(t, &[parcel, body([0.0, 0.0, z], [0.0, 0.0, vz]), None], &[]);
                if out.intention_started {
                    started.get_or_insert(t);
                }
                if out.holding {
                    held.get_or_insert(t);
                }
            }
            (started, held)
        };
        let (started, held) = run(0.22);
        let (s, h) = (started.unwrap(), held.unwrap());
        // The surface is at 0.2 m: intention within 0.18 m while approaching (z <= 0.38).
        assert!((s - (0.9 - 0.38) / 0.5).abs() < 0.05, "{s}");
        // Contact (<= 0.12 m) from z = 0.32, held 0.2 s later.
        assert!(h > s && (h - (0.9 - 0.32) / 0.5 - 0.2).abs() < 0.05, "{h}");
        assert_eq!(run(0.5), (None, None));
    }

    #[test]
    fn the_gap_filler_bridges_short_gaps_only() {
        let mut f = JointGapFiller::new(0.2);
        let joint = |x: f64| Keypoint::with_confidence([x, 0.0, 1.0], 0.9);
        let mut s = Some(vec![joint(1.0), joint(2.0)]);
        f.fill(0.0, &mut s, 2, 0.3);
        let mut s = Some(vec![Keypoint::MISSING, joint(2.1)]);
        f.fill(0.1, &mut s, 2, 0.3);
        assert_eq!(s.as_ref().unwrap()[0].position_in_world_m, [1.0, 0.0, 1.0]);
        let mut none = None;
        f.fill(0.2, &mut none, 2, 0.3);
        assert_eq!(
            none.as_ref().unwrap()[1].position_in_world_m,
            [2.1, 0.0, 1.0]
        );
        let mut s = Some(vec![Keypoint::MISSING, Keypoint::MISSING]);
        f.fill(0.35, &mut s, 2, 0.3);
        // Joint 0 was last seen at 0.0 s: too old; joint 1 at 0.1 s was filled, not seen.
        assert!(s.as_ref().unwrap()[0].valid_position(0.3).is_none());
        assert!(s.as_ref().unwrap()[1].valid_position(0.3).is_none());
        assert_eq!(f.filled(), 3);
    }

    /// The fatigue rules: the smoothed category (c - 1) / 3, held for hold_s after a risky
    /// level; raw follows single frames.
    #[test]
    fn fatigue_levels_follow_the_rule() {
        let deg = std::f64::consts::PI / 180.0;
        let upright = Figure::standing().keypoints(Layout::Coco17);
        // Bent and twisted in a squat: 4141, category 4.
        let squat = Figure::standing()
            .with_trunk(40.0 * deg, 0.0, 35.0 * deg)
            .with_legs(70.0 * deg, 95.0 * deg)
            .keypoints(Layout::Coco17);
        let fatigue = |rule: FatigueRule, hold_s: f64| {
            let mut st = OwasStage::new(
                hrc_owas::StreamConfig::default(),
                FatigueConfig {
                    rule,
                    threshold: 0.6,
                    hold_s,
                },
                Layout::Coco17,
            )
            .unwrap();
            let mut out = Vec::new();
            for k in 0..40 {
                let sk = if (10..20).contains(&k) {
                    &squat
                } else {
                    &upright
                };
                out.push(st.step(k as f64 / 30.0, Some(sk), None).unwrap());
            }
            out
        };
        let smoothed = fatigue(FatigueRule::Smoothed, 0.0);
        assert_eq!(smoothed[9].fatigue_level, 0.0);
        // The median of 4 (upper on ties) turns to 4 on the second risky frame.
        assert!(!smoothed[10].risky && smoothed[11].risky && smoothed[11].risk_rising);
        assert_eq!(smoothed[15].fatigue_level, 1.0);
        assert!(smoothed[25].fatigue_level < 0.6);
        let raw = fatigue(FatigueRule::Raw, 0.0);
        assert!(raw[10].risky && raw[10].risk_rising && !raw[20].risky);
        let held = fatigue(FatigueRule::Smoothed, 10.0);
        assert!(held[39].risky && held[39].fatigue_level == 1.0);
        assert_eq!(held.iter().filter(|o| o.risk_rising).count(), 1);
        // Sustained: 10 frames are far from the 4 s a sustained episode needs.
        assert!(
            fatigue(FatigueRule::Sustained, 0.0)
                .iter()
                .all(|o| o.fatigue_level == 0.0)
        );
    }

    /// The tracker starts once all three bodies are seen, restarts a body that jumps, and
    /// reports a body lost after lost_after_s.
    #[test]
    fn tracking_starts_restarts_and_loses_bodies() {
        let pose = |x: f64| {
            Some(MeasuredPose {
                pose: BodyPose {
                    position_m: [x, 0.0, 1.0],
                    orientation: [1.0, 0.0, 0.0, 0.0],
                },
                rate_radps: [0.0; 3],
                score: 0.9,
            })
        };
        let obs = |p: Option<MeasuredPose>, l: Option<MeasuredPose>| Observation {
            skeleton: None,
            layout: Layout::Coco17,
            parcel: p,
            hands: [l, pose(0.5)],
            parcels: Vec::new(),
            action: None,
        };
        let mut st = TrackingStage::new(&TrackingConfig::default()).unwrap();
        assert_eq!(st.step(0.0, &obs(None, pose(0.3))).unwrap(), [None; 3]);
        let b = st.step(1.0 / 30.0, &obs(pose(0.0), pose(0.3))).unwrap();
        assert!(b.iter().all(Option::is_some));
        let b = st.step(2.0 / 30.0, &obs(pose(2.0), pose(0.3))).unwrap();
        assert_eq!(st.resets(), 1);
        assert!((b[0].unwrap().position_m[0] - 2.0).abs() < 0.01);
        // The left hand disappears: still predicted for 0.5 s, then lost.
        let mut t = 2.0 / 30.0;
        let mut lost_at = None;
        for _ in 0..30 {
            t += 1.0 / 30.0;
            let b = st.step(t, &obs(pose(2.0), None)).unwrap();
            if b[1].is_none() {
                lost_at.get_or_insert(t);
            }
        }
        assert!(
            (lost_at.unwrap() - 2.0 / 30.0 - 0.5).abs() < 0.04,
            "{lost_at:?}"
        );
        assert!(st.step(t, &obs(pose(2.0), None)).is_err());
    }
}
