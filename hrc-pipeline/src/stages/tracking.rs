//! The tracking stage: the parcel and both hands through the UKF tracker, restarted on a jump
//! (a new parcel), reported lost when unmeasured too long.

use std::sync::Arc;

use hrc_ukf::tracker::{BODIES, BodyEstimate, BodyPose, Tracker, TrackerModel};

use super::perceive::Perceived;
use super::stage::{FrameIndexed, Stage, dist};
use crate::config::{TrackingConfig, TrackingModel};
use crate::error::{Error, Result};
use crate::observation::Observation;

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
        let model = match config.model {
            TrackingModel::Quaternion => TrackerModel::Quaternion,
            TrackingModel::Paper => TrackerModel::Paper,
            TrackingModel::PaperNormalised => TrackerModel::PaperNormalised,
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
                        m => Tracker::with_layout(
                            m,
                            hrc_ukf::tracker::FilterLayout::PerBody,
                            &[a, b, c],
                        )?,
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

impl Stage for TrackingStage {
    type In = Arc<Perceived>;
    type Out = Tracked;

    fn handle(&mut self, perceived: Arc<Perceived>) -> Result<Option<Tracked>> {
        let bodies = self.step(perceived.timestamp_s, &perceived.observation)?;
        Ok(Some(Tracked { perceived, bodies }))
    }
}

/// The tracking stage's message.
#[derive(Debug)]
pub struct Tracked {
    /// The frame.
    pub perceived: Arc<Perceived>,
    /// Tracked parcel, left hand, right hand.
    pub bodies: [Option<BodyEstimate>; 3],
}

impl FrameIndexed for Tracked {
    fn frame_index(&self) -> u64 {
        self.perceived.index
    }
}
