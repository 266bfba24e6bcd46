//! The implementations of the [`FrameSource`](crate::frame::FrameSource) seam: the
//! simulated workcell and recorded sessions.

pub mod recording;
pub mod sim;

pub use recording::RecordingSource;
pub use sim::Workcell;
