//! The perception stage: a [`Perception`] on each frame, short skeleton gaps filled, the
//! result shared by the stages behind it.

use std::sync::Arc;

use super::{Perceived, Stage};
use crate::error::Result;
use crate::frame::Frame;
use crate::observation::Perception;
use crate::stages::JointGapFiller;

/// Runs a [`Perception`] and fills short skeleton gaps.
#[derive(Debug)]
pub struct PerceptionStage<P> {
    perception: P,
    filler: JointGapFiller,
    min_confidence: f64,
}

impl<P: Perception> PerceptionStage<P> {
    /// `perception`, with gaps of at most `max_gap_s` filled from joints of at least
    /// `min_confidence`.
    pub fn new(perception: P, max_gap_s: f64, min_confidence: f64) -> Self {
        Self {
            perception,
            filler: JointGapFiller::new(max_gap_s),
            min_confidence,
        }
    }
}

impl<P: Perception + 'static> Stage for PerceptionStage<P> {
    type In = Frame;
    type Out = Arc<Perceived>;

    fn handle(&mut self, frame: Frame) -> Result<Option<Arc<Perceived>>> {
        let mut observation = self.perception.perceive(&frame)?;
        let n = observation.layout.joint_count();
        self.filler.fill(
            frame.timestamp_s,
            &mut observation.skeleton,
            n,
            self.min_confidence,
        );
        Ok(Some(Arc::new(Perceived {
            index: frame.index,
            capture_ns: frame.capture_ns,
            timestamp_s: frame.timestamp_s,
            observation,
            depth: frame.depth,
            intrinsics: frame.intrinsics,
            world_from_camera: frame.world_from_camera,
        })))
    }
}
