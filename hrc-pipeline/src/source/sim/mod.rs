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

use std::sync::Arc;

use nalgebra::{Point3, Vector3};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;

use hrc_owas::synth::BodyDimensions;
use hrc_owas::{Keypoint, Layout, Load, PostureThresholds};
use hrc_volumetric::Camera;
use hrc_volumetric::Intrinsics;

use crate::error::{Error, Result};
use crate::feed::{self, FeedSender};
use crate::frame::{Clock, Frame, FrameSource};
use crate::observation::{Observation, ParcelDetection};
use crate::perceiver::SimulatedPerception;
use crate::truth::{ParcelTruth, Trial, Truth, TruthFeed};

mod depth;
mod noise;
mod operator;
pub mod scenario;
mod timeline;

use depth::{DepthCache, DepthScene};
use noise::{box_of, noisy_pose, normal, tracked};
use operator::truth_code;
use scenario::{FaultSpec, Scenario};
use timeline::Timeline;
pub use timeline::VOLUMETRIC_FACTOR_CM3_PER_KG;

/// The simulated workcell; a [`FrameSource`].
#[derive(Debug)]
pub struct Workcell {
    scenario: Scenario,
    seed: u64,
    layout: Layout,
    intrinsics: Intrinsics,
    camera: Camera,
    timeline: Timeline,
    thresholds: PostureThresholds,
    rng: Pcg64Mcg,
    frame: u64,
    /// The end of the run (defaults to the timeline's end).
    stop_s: f64,
    /// The depth renderings.
    depth: DepthCache,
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
            timeline: Timeline::build(&scenario, dims)?,
            thresholds: PostureThresholds::default(),
            rng: Pcg64Mcg::seed_from_u64(seed),
            frame: 0,
            stop_s: 0.0,
            depth: DepthCache::default(),
            observations: None,
            truths: None,
            scenario,
        };
        w.stop_s = w.timeline.duration_s;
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
        self.timeline.duration_s
    }

    /// Scenario time at which the run ends, seconds.
    pub fn stop_s(&self) -> f64 {
        self.stop_s
    }

    /// The grasp trials of one pass of the timeline.
    pub fn trials(&self) -> &[Trial] {
        &self.timeline.trials
    }

    /// The parcel instances of one pass of the timeline.
    pub fn parcels(&self) -> Vec<ParcelTruth> {
        self.timeline
            .instances
            .iter()
            .map(|i| i.truth.clone())
            .collect()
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
        self.depth.renders
    }
}

impl Workcell {
    /// Builds frame `k` of the run.
    fn make(&mut self, t_run_s: f64, clock: &Clock) -> Result<Frame> {
        // The timeline wraps around when the run is longer than one pass.
        let t_s = t_run_s % self.timeline.duration_s;
        let seg = *self
            .timeline
            .segment_at(t_s)
            .ok_or_else(|| Error::Scenario {
                name: self.scenario.name.clone(),
                message: "empty timeline".into(),
            })?;
        let pose = seg.pose_at(t_s);
        let holding = seg
            .holding
            .filter(|&id| matches!(self.timeline.parcel_pose(id, t_s), Some((_, true))));
        let load_kg = holding
            .and_then(|id| self.timeline.instances.get(id))
            .map_or(0.0, |i| i.truth.weight_kg);
        let load = Load::from_kg(load_kg)?;
        let coco = pose.keypoints(Layout::Coco17);
        let code = truth_code(&pose, &coco, seg.walking, load, &self.thresholds);
        let joints = if self.layout == Layout::Coco17 {
            coco
        } else {
            pose.keypoints(self.layout)
        };
        let (bodies, rates) = self.timeline.bodies_at(t_s, &seg);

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
                let n = Vector3::new(
                    normal(&mut self.rng),
                    normal(&mut self.rng),
                    2.0 * normal(&mut self.rng),
                ) * op.joint_noise_m;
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
                *slot = Some(noisy_pose(&mut self.rng, &op, b, *rate));
            }
        }
        let parcel = match bodies.first() {
            Some(Some(b)) => Some(noisy_pose(&mut self.rng, &op, b, rates[0])),
            _ => None,
        };
        let scene = DepthScene {
            timeline: &self.timeline,
            camera: self.camera,
            seed: self.seed,
            mask_edge_flip: op.mask_edge_flip,
        };
        let (depth, masks) = self.depth.depth_for(t_s, &scene, &mut self.rng)?;
        let mut parcels = Vec::new();
        for id in 0..self.timeline.instances.len() {
            let Some((iso, held)) = self.timeline.parcel_pose(id, t_s) else {
                continue;
            };
            let size = self
                .timeline
                .instances
                .get(id)
                .map_or([0.0; 3], |i| i.truth.size_m);
            let Some(xyxy) = box_of(
                &mut self.rng,
                &self.camera,
                &self.intrinsics,
                op.box_noise_px,
                &iso,
                size,
            ) else {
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
