//! What perception gives the other stages for one frame, and the [`Perception`] seam.

use std::sync::Arc;

use hrc_owas::{Keypoint, Layout};
use hrc_perception::rle::Mask;
use hrc_ukf::tracker::BodyPose;

use crate::error::Result;
use crate::frame::Frame;

/// A measured 6-DoF pose of a tracked body (parcel or hand), world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeasuredPose {
    /// Position and orientation (w, x, y, z), body to world.
    pub pose: BodyPose,
    /// Body-frame angular rate, rad/s (from the source; the paper's tracker takes it as an
    /// input).
    pub rate_radps: [f64; 3],
    /// Detection confidence, 0-1.
    pub score: f64,
}

/// A detected parcel.
#[derive(Debug, Clone, PartialEq)]
pub struct ParcelDetection {
    /// Confidence, 0-1.
    pub score: f64,
    /// Box in pixels, `[x1, y1, x2, y2]`.
    pub xyxy: [f64; 4],
    /// The instance mask at the image's size, when the segmenter gives one (perception's
    /// dense mask, 1 inside; shared between frames while it is unchanged).
    pub mask: Option<Arc<Mask>>,
    /// Whether the parcel is in a hand (a held parcel's depth is not measured).
    pub held: bool,
}

/// Action-class scores, when perception runs an action model itself (SlowOnly).
#[derive(Debug, Clone, PartialEq)]
pub struct LabelledActionScores {
    /// Label of each score.
    pub labels: Arc<[String]>,
    /// Softmax scores.
    pub scores: Vec<f64>,
}

/// Perception's output for one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Observation {
    /// The operator's 3D joints in the world frame (metres, z up), `None` if not detected.
    pub skeleton: Option<Vec<Keypoint>>,
    /// The skeleton's layout.
    pub layout: Layout,
    /// The tracked parcel's measured pose (the one nearest the hands), if seen.
    pub parcel: Option<MeasuredPose>,
    /// Left and right hand poses, if seen.
    pub hands: [Option<MeasuredPose>; 2],
    /// Every detected parcel.
    pub parcels: Vec<ParcelDetection>,
    /// Action scores from an action model, if one runs in perception.
    pub action: Option<LabelledActionScores>,
}

/// Turns frames into observations: a model stack on real frames, or the simulated perception
/// on simulated ones.
pub trait Perception: Send {
    /// A short name for reports.
    fn name(&self) -> String;

    /// Perceives one frame.
    fn perceive(&mut self, frame: &Frame) -> Result<Observation>;
}
