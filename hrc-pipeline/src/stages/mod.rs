//! The stages' logic, one struct per stage, free of threads so each can be tested and
//! benchmarked alone, and the [`Stage`] trait through which [`crate::runtime`] runs each in
//! its own thread: one message in, at most one message out.
//!
//! ```text
//! Frame ─► PerceptionStage ─► Arc<Perceived> ─┬─► tracking ─► Tracked ──┐
//!                                             ├─► volumetric ─► Measured ┴─► grasp ─► Grasped ─► owas ─► Assessed ─┐
//!                                             └─► action ─► Recognised ─────────────────────────────────────────┴─► decision ─► Decided ─► recorder
//! ```

use std::sync::Arc;
use std::time::Instant;

use nalgebra::Isometry3;

use hrc_perception::skeleton_action::SkeletonAction;
use hrc_ukf::tracker::BodyEstimate;
use hrc_volumetric::Intrinsics;

use crate::error::Result;
use crate::frame::DepthFrame;
use crate::observation::Observation;

mod action;
pub mod decision;
mod grasp;
mod owas;
mod perceive;
mod skeleton;
mod tracking;
mod volumetric;

pub use action::ActionStage;
pub use grasp::{GraspOutput, GraspStage};
pub use owas::{OwasOutput, OwasStage};
pub use perceive::PerceptionStage;
pub use skeleton::JointGapFiller;
pub use tracking::TrackingStage;
pub use volumetric::{MeasuredParcel, VolumetricOutput, VolumetricStage};

/// One stage of the pipeline as the runtime runs it: a step function from its input
/// message to at most one output message, with an optional deadline (a stage that acts when
/// no input comes, like the tree's fixed-rate ticks) and a last message when its input ends.
pub trait Stage: Send + 'static {
    /// What the stage receives.
    type In: Send + 'static;
    /// What it sends on.
    type Out: Send + 'static;

    /// Handles one input; `None` sends nothing on.
    fn handle(&mut self, input: Self::In) -> Result<Option<Self::Out>>;

    /// When the stage wants [`Stage::on_deadline`] called if no input has come by then.
    fn deadline(&self) -> Option<Instant> {
        None
    }

    /// Called at the deadline when no input came.
    fn on_deadline(&mut self) -> Result<Option<Self::Out>> {
        Ok(None)
    }

    /// Called once when the input has ended; its message is the stage's last.
    fn finish(&mut self) -> Result<Option<Self::Out>> {
        Ok(None)
    }
}

/// A message that belongs to one frame, so two streams can be joined by frame.
pub trait FrameIndexed {
    /// The frame's index.
    fn frame_index(&self) -> u64;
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

/// The tracking stage's message.
#[derive(Debug)]
pub struct Tracked {
    /// The frame.
    pub perceived: Arc<Perceived>,
    /// Tracked parcel, left hand, right hand.
    pub bodies: [Option<BodyEstimate>; 3],
}

/// The volumetric stage's message.
#[derive(Debug)]
pub struct Measured {
    /// Frame index.
    pub index: u64,
    /// What it measured.
    pub volumetric: VolumetricOutput,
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

/// The OWAS stage's message.
#[derive(Debug)]
pub struct Assessed {
    /// Everything before it.
    pub grasped: Grasped,
    /// The OWAS result.
    pub owas: OwasOutput,
    /// When the OWAS result was ready, nanoseconds on the run's clock.
    pub done_ns: u64,
}

/// The action stage's message.
#[derive(Debug, Clone, Copy)]
pub struct Recognised {
    /// Frame index.
    pub index: u64,
    /// The recognised action.
    pub action: Option<SkeletonAction>,
}

impl FrameIndexed for Arc<Perceived> {
    fn frame_index(&self) -> u64 {
        self.index
    }
}

impl FrameIndexed for Tracked {
    fn frame_index(&self) -> u64 {
        self.perceived.index
    }
}

impl FrameIndexed for Measured {
    fn frame_index(&self) -> u64 {
        self.index
    }
}

impl FrameIndexed for Assessed {
    fn frame_index(&self) -> u64 {
        self.grasped.perceived.index
    }
}

impl FrameIndexed for Recognised {
    fn frame_index(&self) -> u64 {
        self.index
    }
}

/// Distance between two points, metres.
fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// Horizontal distance between two points, metres.
fn dist_xy(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

#[cfg(test)]
mod tests;
