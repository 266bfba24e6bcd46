//! The perception stage: a [`Perception`] on each frame, short skeleton gaps filled, the
//! result shared by the stages behind it.

use std::sync::Arc;

use super::skeleton::JointGapFiller;
use super::stage::{FrameIndexed, Stage};
use crate::error::Result;
use crate::frame::DepthFrame;
use crate::frame::Frame;
use crate::observation::Observation;
use crate::observation::Perception;
use hrc_volumetric::Intrinsics;
use nalgebra::Isometry3;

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

/// A perceived frame, shared by the stages behind perception.
#[derive(Debug)]
pub struct Perceived {
    /// Frame index.
    pub index: u64,
    /// Capture time, nanoseconds on the run's clock.
    pub capture_ns: u64,
    /// Sensor time, seconds.
    pub timestamp_s: f64,
    /// What perception saw (skeleton gaps filled).
    pub observation: Observation,
    /// The aligned depth image.
    pub depth: Option<Arc<DepthFrame>>,
    /// The colour stream's intrinsics.
    pub intrinsics: Intrinsics,
    /// World from camera.
    pub world_from_camera: Isometry3<f64>,
}

impl FrameIndexed for Arc<Perceived> {
    fn frame_index(&self) -> u64 {
        self.index
    }
}
