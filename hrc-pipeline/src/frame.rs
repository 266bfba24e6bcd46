//! Frames, the clock, and the [`FrameSource`] seam.

use std::sync::Arc;
use std::time::Instant;

use nalgebra::Isometry3;

use crate::error::Result;

/// The pipeline's monotonic clock: nanoseconds since the run started. Every message carries
/// the capture time read from it; latency is always `now - capture`.
#[derive(Debug, Clone, Copy)]
pub struct Clock {
    epoch: Instant,
}

impl Clock {
    /// A clock starting now.
    pub fn start() -> Self {
        Self {
            epoch: Instant::now(),
        }
    }

    /// Nanoseconds since the start.
    pub fn now_ns(&self) -> u64 {
        u64::try_from(self.epoch.elapsed().as_nanos()).unwrap_or(u64::MAX)
    }

    /// The `Instant` of a clock reading.
    pub fn instant(&self, ns: u64) -> Instant {
        self.epoch + std::time::Duration::from_nanos(ns)
    }
}

/// An aligned depth image (RealSense z16 with its scale).
#[derive(Debug, Clone, PartialEq)]
pub struct DepthFrame {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// Row-major z16 depth; 0 = no data.
    pub depth_z16: Vec<u16>,
    /// Metres per z16 unit.
    pub depth_scale_m: f64,
    /// Changes whenever the image content changes (a simulated scene re-render, or every
    /// live frame), so consumers can skip work on an unchanged image.
    pub version: u64,
}

/// A colour image, RGB8, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct ColourImage {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// `3 * width * height` bytes.
    pub rgb: Vec<u8>,
}

/// One camera frame: colour, aligned depth, intrinsics, the camera pose and the capture time.
#[derive(Debug, Clone)]
pub struct Frame {
    /// Frame number from the source (gaps mean the source skipped frames).
    pub index: u64,
    /// Capture time on the pipeline's [`Clock`], nanoseconds.
    pub capture_ns: u64,
    /// Sensor time, seconds; strictly increasing.
    pub timestamp_s: f64,
    /// Intrinsics of the colour stream the depth is aligned to (librealsense fields).
    pub intrinsics: hrc_volumetric::Intrinsics,
    /// Pose of the camera: world from camera (OpenCV axes).
    pub world_from_camera: Isometry3<f64>,
    /// The colour image; `None` from the simulated workcell (its perception is simulated).
    pub colour: Option<Arc<ColourImage>>,
    /// The aligned depth image.
    pub depth: Option<Arc<DepthFrame>>,
}

/// A source of frames: a camera, a recording, or the simulated workcell.
pub trait FrameSource: Send {
    /// A short name for reports.
    fn name(&self) -> String;

    /// The nominal frame rate, Hz.
    fn rate_hz(&self) -> f64;

    /// The next frame, captured now (`capture_ns` read from `clock` when the frame is
    /// complete); `None` at the end of the source.
    fn next_frame(&mut self, clock: &Clock) -> Result<Option<Frame>>;

    /// Sensor time of the next frame, seconds, if known in advance (simulated sources);
    /// real-time pacing uses it.
    fn next_timestamp_s(&self) -> Option<f64> {
        None
    }
}
