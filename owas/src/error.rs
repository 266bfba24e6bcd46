//! The crate's error type.

use crate::codes::BodyPart;

/// Everything that can go wrong in `hrc-owas`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A posture code outside the range OWAS defines for that body part.
    #[error("{part} code {value} is out of range (valid: 1..={max})")]
    CodeOutOfRange {
        /// Which code was wrong.
        part: BodyPart,
        /// The value that was given.
        value: i64,
        /// The largest valid code for this body part.
        max: u8,
    },
    /// A four-digit posture code string that could not be parsed.
    #[error("invalid OWAS posture code {text:?}: {reason}")]
    InvalidPostureCode {
        /// The text that was given.
        text: String,
        /// What was wrong with it.
        reason: &'static str,
    },
    /// An action category outside 1..=4.
    #[error("action category {value} is out of range (valid: 1..=4)")]
    CategoryOutOfRange {
        /// The value that was given.
        value: i64,
    },
    /// A load that is negative or not finite.
    #[error("load of {load_kg} kg is invalid: it must be finite and >= 0")]
    InvalidLoad {
        /// The load that was given, in kilograms.
        load_kg: f64,
    },
    /// A share of working time outside [0, 1] or not finite.
    #[error("share of working time {share} is invalid: it must be in [0, 1]")]
    InvalidTimeShare {
        /// The share that was given.
        share: f64,
    },
    /// A configuration value that is not allowed.
    #[error("invalid configuration: {name} = {value} ({reason})")]
    InvalidConfig {
        /// The name of the setting.
        name: &'static str,
        /// The value that was given.
        value: f64,
        /// Why it is not allowed.
        reason: &'static str,
    },
    /// A skeleton whose joint count does not match its layout.
    #[error("skeleton has {got} joints but layout {layout} needs {expected}")]
    JointCountMismatch {
        /// The layout's name.
        layout: &'static str,
        /// The number of joints the layout has.
        expected: usize,
        /// The number of joints given.
        got: usize,
    },
    /// A joint-layout name that is not known.
    #[error("unknown joint layout {name:?} (known: coco17, body25, mediapipe33)")]
    UnknownLayout {
        /// The name that was given.
        name: String,
    },
    /// Timestamps that do not increase, or are not finite.
    #[error("timestamp {timestamp_s} s is not after the previous one ({previous_s} s)")]
    NonMonotonicTime {
        /// The timestamp that was given, in seconds.
        timestamp_s: f64,
        /// The previous timestamp, in seconds.
        previous_s: f64,
    },
    /// A skeleton-session file that is malformed.
    #[error("invalid skeleton session: {0}")]
    InvalidSession(String),
}

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
