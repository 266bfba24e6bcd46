//! The [`Stage`] trait the runtime runs every stage through, and frame-indexed messages.

use std::time::Instant;

use crate::error::Result;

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

/// Distance between two points, metres.
pub(crate) fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// Horizontal distance between two points, metres.
pub(crate) fn dist_xy(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}
