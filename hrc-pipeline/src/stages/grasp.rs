//! The grasp-intention stage: hand-to-parcel distance, closing speed and contact dwell on the
//! tracked bodies.

use nalgebra::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion, Vector3};

use hrc_ukf::tracker::{BODIES, BodyEstimate};

use std::sync::Arc;

use super::perceive::Perceived;
use super::stage::{Stage, dist, dist_xy};
use super::tracking::Tracked;
use super::volumetric::{Measured, MeasuredParcel, VolumetricOutput};
use crate::config::GraspConfig;
use crate::error::Result;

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

impl Stage for GraspStage {
    type In = (Tracked, Measured);
    type Out = Grasped;

    fn handle(&mut self, (tracked, measured): (Tracked, Measured)) -> Result<Option<Grasped>> {
        let grasp = self.step(
            tracked.perceived.timestamp_s,
            &tracked.bodies,
            &measured.volumetric.known,
        );
        Ok(Some(Grasped {
            perceived: tracked.perceived,
            bodies: tracked.bodies,
            grasp,
            volumetric: measured.volumetric,
        }))
    }
}

/// The grasp stage's message: tracking and volumetric joined, and the grasp intention.
#[derive(Debug)]
pub struct Grasped {
    /// The frame.
    pub perceived: Arc<Perceived>,
    /// Tracked parcel, left hand, right hand.
    pub bodies: [Option<BodyEstimate>; 3],
    /// The grasp intention.
    pub grasp: GraspOutput,
    /// The volumetric stage's result.
    pub volumetric: VolumetricOutput,
}
