//! Ground truth: what a simulated source knows about its run and each of its frames. It
//! travels from the source to the recorder on a channel of its own ([`TruthFeed`]), joined
//! there by frame index; frames carry none of it.

use serde::Serialize;

use hrc_owas::{ActionCategory, Keypoint, PostureCode};
use hrc_perception::skeleton_action::SkeletonAction;
use hrc_ukf::tracker::BodyPose;

use crate::feed::FeedReceiver;

/// One grasp trial: an approach to a parcel that ends in a grasp or not.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Trial {
    /// Trial number, from 0.
    pub id: usize,
    /// The parcel instance approached.
    pub parcel: usize,
    /// Whether the operator grasps it.
    pub grasp: bool,
    /// When the approach starts, seconds.
    pub start_s: f64,
    /// When the hands close on the parcel (grasp trials), seconds.
    pub grasp_s: Option<f64>,
    /// When the trial ends (the operator has straightened after releasing the parcel, or has
    /// stepped back from a reach), seconds.
    pub end_s: f64,
}

/// One parcel instance of the run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParcelTruth {
    /// Instance number, from 0.
    pub id: usize,
    /// Its type's name.
    pub kind: String,
    /// Length, width, height, metres.
    pub size_m: [f64; 3],
    /// Real mass, kg.
    pub weight_kg: f64,
    /// Volumetric weight at the source's logistics factor, kg.
    pub volumetric_weight_kg: f64,
    /// Where it rests before the task, metres (box centre).
    pub rest_position_m: [f64; 3],
    /// When it appears, seconds.
    pub spawn_s: f64,
    /// When it leaves the scene, seconds.
    pub remove_s: f64,
}

/// The ground truth of one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Truth {
    /// Scenario time, seconds.
    pub time_s: f64,
    /// The OWAS code of the generating posture.
    pub code: PostureCode,
    /// Its action category.
    pub category: ActionCategory,
    /// The action, when the operator is doing one of the three.
    pub action: Option<SkeletonAction>,
    /// The parcel instance in the operator's hands.
    pub holding: Option<usize>,
    /// The grasp trial in progress.
    pub trial: Option<usize>,
    /// The true poses of the parcel of the current task, left hand, right hand.
    pub bodies: [Option<BodyPose>; 3],
    /// The clean joints (the figure's keypoints in the scenario's layout).
    pub joints: Vec<Keypoint>,
}

/// The ground truth of a run: what is known before it starts, and the per-frame truth.
#[derive(Debug)]
pub struct TruthFeed {
    /// The parcel instances of one pass of the source's timeline.
    pub parcels: Vec<ParcelTruth>,
    /// Length of one pass of the timeline, seconds (a run longer than that repeats it).
    pub timeline_s: f64,
    /// The truth of each frame, by frame index.
    pub frames: FeedReceiver<Truth>,
}
