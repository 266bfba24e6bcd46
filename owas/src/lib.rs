#![doc = include_str!("../README.md")]
#![deny(missing_docs)]

pub mod classify;
pub mod codes;
mod error;
pub mod score;
#[cfg(feature = "serde")]
pub mod session;
pub mod skeleton;
pub mod stream;
pub mod synth;
pub mod table;
pub mod time_based;

pub use classify::{PostureClassifier, PostureEstimate, PostureMeasures, PostureThresholds};
pub use codes::{ActionCategory, Arms, Back, BodyPart, Legs, Load, PostureCode};
pub use error::{Error, Result};
pub use score::{ScoreWeights, TableAgreement, WeightedScore};
pub use skeleton::{Joint, Keypoint, Layout, Skeleton};
pub use stream::{
    FrameAssessment, MedianSmoother, RiskEvent, RiskSignal, SessionSummary, StreamConfig,
    StreamingClassifier, SustainedRiskDetector,
};
pub use time_based::TimeBasedCategories;
