//! The simulated perception: what the simulated workcell says a detector stack would see in
//! each frame (noisy boxes and masks, keypoints with dropouts, noisy poses), handed over
//! through the workcell's own channel, not through the frame.

use crate::error::{Error, Result};
use crate::feed::FeedReceiver;
use crate::frame::Frame;
use crate::observation::{Observation, Perception};

/// A [`Perception`] that returns the simulated workcell's observation of each frame; made
/// by `Workcell::perception`.
#[derive(Debug)]
pub struct SimulatedPerception {
    observations: FeedReceiver<Observation>,
}

impl SimulatedPerception {
    /// Reads the observations `observations` delivers (one per frame, by index).
    pub fn new(observations: FeedReceiver<Observation>) -> Self {
        Self { observations }
    }
}

impl Perception for SimulatedPerception {
    fn name(&self) -> String {
        "simulated".into()
    }

    fn perceive(&mut self, frame: &Frame) -> Result<Observation> {
        self.observations
            .take(frame.index)
            .ok_or_else(|| Error::Stage {
                stage: "perception",
                message: format!(
                    "no simulated observation for frame {}: the simulated perception reads \
                     the observations of the workcell that made it (Workcell::perception)",
                    frame.index
                ),
            })
    }
}
