//! Classification over time: walking detection, median smoothing over a sliding window,
//! sustained-risk events and the session summary.
//!
//! OWAS is a sampling method: the share of working time in a posture is the share of the
//! observations in it. The summary therefore counts frames; feed it frames at a steady rate.

use std::collections::VecDeque;

use nalgebra::{Vector2, Vector3};

use crate::classify::{PostureClassifier, PostureEstimate, PostureThresholds};
use crate::codes::{ActionCategory, Arms, Back, Legs, Load};
use crate::error::{Error, Result};
use crate::skeleton::Skeleton;
use crate::time_based::{self, TimeBasedCategories};

/// Length of the walking-detection window, seconds: about two steps at a slow gait (project
/// choice, as are the other walking thresholds: OWAS defines walking only by observation).
pub const WALKING_WINDOW_S: f64 = 1.0;
/// Smallest average horizontal pelvis speed over the window for walking, m/s.
///
/// Slow walking is 0.5-0.8 m/s; a lift shifts the pelvis backwards by about 0.1-0.2 m without
/// a step, which stays below 0.3 m/s over a one-second window.
pub const WALKING_MIN_PELVIS_SPEED_MPS: f64 = 0.3;
/// Smallest horizontal displacement of at least one ankle over the window for walking, metres:
/// a foot must actually step, not only the pelvis sway.
pub const WALKING_MIN_ANKLE_TRAVEL_M: f64 = 0.15;
/// Smallest span of history, seconds, before walking can be detected at all.
pub const WALKING_MIN_HISTORY_S: f64 = 0.5;
/// The paper's smoothing window: the median over 4 samples.
pub const SMOOTHING_WINDOW: usize = 4;
/// Smallest category that counts as risky for sustained-risk events (OWAS category 3,
/// "corrective actions as soon as possible").
pub const SUSTAINED_RISK_MIN_CATEGORY: ActionCategory = ActionCategory::AsSoonAsPossible;
/// How long a risky category must hold before it is a sustained-risk event, seconds.
///
/// Source: ISO 11226:2000 treats a posture held for more than 4 s as static.
pub const SUSTAINED_RISK_MIN_DURATION_S: f64 = 4.0;
/// Longest run of unknown frames, seconds, that does not end a risk episode (short detector
/// dropouts do not reset the clock; project choice).
pub const SUSTAINED_RISK_MAX_GAP_S: f64 = 0.5;

/// Walking-detection thresholds; defaults are the constants of the same name.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct WalkingThresholds {
    /// See [`WALKING_WINDOW_S`].
    pub window_s: f64,
    /// See [`WALKING_MIN_PELVIS_SPEED_MPS`].
    pub min_pelvis_speed_mps: f64,
    /// See [`WALKING_MIN_ANKLE_TRAVEL_M`].
    pub min_ankle_travel_m: f64,
    /// See [`WALKING_MIN_HISTORY_S`].
    pub min_history_s: f64,
}

impl Default for WalkingThresholds {
    fn default() -> Self {
        Self {
            window_s: WALKING_WINDOW_S,
            min_pelvis_speed_mps: WALKING_MIN_PELVIS_SPEED_MPS,
            min_ankle_travel_m: WALKING_MIN_ANKLE_TRAVEL_M,
            min_history_s: WALKING_MIN_HISTORY_S,
        }
    }
}

/// How the median of an even number of samples is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
pub enum MedianTie {
    /// The higher of the two middle values: the conservative choice for safety (default).
    #[default]
    Upper,
    /// The lower of the two middle values.
    Lower,
}

/// Which category stream the sustained-risk detector reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
pub enum RiskSource {
    /// The median-smoothed category (default): single-frame blips do not start episodes.
    #[default]
    Smoothed,
    /// The raw per-frame category.
    Raw,
}

/// Configuration of the streaming classifier.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct StreamConfig {
    /// Per-frame posture thresholds.
    pub posture: PostureThresholds,
    /// Walking detection.
    pub walking: WalkingThresholds,
    /// Number of samples in the median window (1 disables smoothing).
    pub smoothing_window: usize,
    /// Median of an even window.
    pub median_tie: MedianTie,
    /// See [`SUSTAINED_RISK_MIN_CATEGORY`].
    pub risk_min_category: ActionCategory,
    /// See [`SUSTAINED_RISK_MIN_DURATION_S`].
    pub risk_min_duration_s: f64,
    /// See [`SUSTAINED_RISK_MAX_GAP_S`].
    pub risk_max_gap_s: f64,
    /// Which category the risk detector reads.
    pub risk_source: RiskSource,
}

impl Default for StreamConfig {
    fn default() -> Self {
        Self {
            posture: PostureThresholds::default(),
            walking: WalkingThresholds::default(),
            smoothing_window: SMOOTHING_WINDOW,
            median_tie: MedianTie::Upper,
            risk_min_category: SUSTAINED_RISK_MIN_CATEGORY,
            risk_min_duration_s: SUSTAINED_RISK_MIN_DURATION_S,
            risk_max_gap_s: SUSTAINED_RISK_MAX_GAP_S,
            risk_source: RiskSource::Smoothed,
        }
    }
}

impl StreamConfig {
    /// Checks every setting.
    pub fn validate(&self) -> Result<()> {
        self.posture.validate()?;
        let w = &self.walking;
        let positive = [
            ("walking.window_s", w.window_s),
            ("walking.min_pelvis_speed_mps", w.min_pelvis_speed_mps),
            ("walking.min_ankle_travel_m", w.min_ankle_travel_m),
            ("walking.min_history_s", w.min_history_s),
        ];
        for (name, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(Error::InvalidConfig {
                    name,
                    value,
                    reason: "must be finite and > 0",
                });
            }
        }
        if w.min_history_s > w.window_s {
            return Err(Error::InvalidConfig {
                name: "walking.min_history_s",
                value: w.min_history_s,
                reason: "must not exceed walking.window_s",
            });
        }
        if self.smoothing_window == 0 {
            return Err(Error::InvalidConfig {
                name: "smoothing_window",
                value: 0.0,
                reason: "must be >= 1",
            });
        }
        for (name, value) in [
            ("risk_min_duration_s", self.risk_min_duration_s),
            ("risk_max_gap_s", self.risk_max_gap_s),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(Error::InvalidConfig {
                    name,
                    value,
                    reason: "must be finite and >= 0",
                });
            }
        }
        Ok(())
    }
}

/// Median of the last `window` categories, unknown samples skipped.
#[derive(Debug, Clone)]
pub struct MedianSmoother {
    window: usize,
    tie: MedianTie,
    samples: VecDeque<Option<ActionCategory>>,
    counts: [usize; 4],
}

impl MedianSmoother {
    /// A smoother over `window` samples (at least 1).
    pub fn new(window: usize, tie: MedianTie) -> Result<Self> {
        if window == 0 {
            return Err(Error::InvalidConfig {
                name: "window",
                value: 0.0,
                reason: "must be >= 1",
            });
        }
        Ok(Self {
            window,
            tie,
            samples: VecDeque::with_capacity(window + 1),
            counts: [0; 4],
        })
    }

    /// Adds a sample and returns the median of the window, or `None` if every sample in it is
    /// unknown.
    pub fn push(&mut self, category: Option<ActionCategory>) -> Option<ActionCategory> {
        self.samples.push_back(category);
        if let Some(c) = category.and_then(|c| self.counts.get_mut(c.index())) {
            *c += 1;
        }
        if self.samples.len() > self.window
            && let Some(c) = self
                .samples
                .pop_front()
                .flatten()
                .and_then(|c| self.counts.get_mut(c.index()))
        {
            *c -= 1;
        }
        let known: usize = self.counts.iter().sum();
        if known == 0 {
            return None;
        }
        // Zero-based rank of the median among the known samples, sorted ascending.
        let rank = match self.tie {
            MedianTie::Upper => known / 2,
            MedianTie::Lower => (known - 1) / 2,
        };
        let mut below = 0;
        for (category, &n) in ActionCategory::ALL.iter().zip(&self.counts) {
            below += n;
            if rank < below {
                return Some(*category);
            }
        }
        None
    }
}

/// A finished sustained-risk episode.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RiskEvent {
    /// When the risky category began, seconds.
    pub start_s: f64,
    /// The last risky sample, seconds.
    pub end_s: f64,
    /// The highest category during the episode.
    pub peak: ActionCategory,
}

impl RiskEvent {
    /// How long the episode lasted, seconds.
    #[must_use]
    pub fn duration_s(&self) -> f64 {
        self.end_s - self.start_s
    }
}

/// What the sustained-risk detector reports on a frame.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum RiskSignal {
    /// A risky category has now held for the minimum duration.
    Started {
        /// When the risky category began, seconds.
        start_s: f64,
        /// The highest category so far.
        peak: ActionCategory,
    },
    /// A sustained episode ended.
    Ended(RiskEvent),
}

/// Detects a category at or above a minimum held for at least a minimum time.
#[derive(Debug, Clone)]
pub struct SustainedRiskDetector {
    min_category: ActionCategory,
    min_duration_s: f64,
    max_gap_s: f64,
    episode: Option<Episode>,
}

#[derive(Debug, Clone, Copy)]
struct Episode {
    start_s: f64,
    last_risky_s: f64,
    peak: ActionCategory,
    reported: bool,
}

impl SustainedRiskDetector {
    /// A detector; durations must be finite and >= 0.
    pub fn new(min_category: ActionCategory, min_duration_s: f64, max_gap_s: f64) -> Result<Self> {
        for (name, value) in [("min_duration_s", min_duration_s), ("max_gap_s", max_gap_s)] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(Error::InvalidConfig {
                    name,
                    value,
                    reason: "must be finite and >= 0",
                });
            }
        }
        Ok(Self {
            min_category,
            min_duration_s,
            max_gap_s,
            episode: None,
        })
    }

    /// Feeds one sample; `None` is an unknown category, which neither extends nor (within
    /// the gap allowance) ends an episode.
    pub fn push(
        &mut self,
        timestamp_s: f64,
        category: Option<ActionCategory>,
    ) -> Option<RiskSignal> {
        match category {
            Some(c) if c >= self.min_category => {
                let episode = self.episode.get_or_insert(Episode {
                    start_s: timestamp_s,
                    last_risky_s: timestamp_s,
                    peak: c,
                    reported: false,
                });
                episode.last_risky_s = timestamp_s;
                episode.peak = episode.peak.max(c);
                if !episode.reported && timestamp_s - episode.start_s >= self.min_duration_s {
                    episode.reported = true;
                    return Some(RiskSignal::Started {
                        start_s: episode.start_s,
                        peak: episode.peak,
                    });
                }
                None
            }
            Some(_) => self.close(),
            None => match self.episode {
                Some(e) if timestamp_s - e.last_risky_s > self.max_gap_s => self.close(),
                _ => None,
            },
        }
    }

    /// Ends the open episode, if any (at the end of a session); reports it if it was
    /// sustained.
    pub fn close(&mut self) -> Option<RiskSignal> {
        let e = self.episode.take()?;
        e.reported.then_some(RiskSignal::Ended(RiskEvent {
            start_s: e.start_s,
            end_s: e.last_risky_s,
            peak: e.peak,
        }))
    }
}

/// One frame's result from the [`StreamingClassifier`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct FrameAssessment {
    /// Frame time, seconds.
    pub timestamp_s: f64,
    /// The codes (legs include walking).
    pub estimate: PostureEstimate,
    /// The frame's action category, if every code is known.
    pub category: Option<ActionCategory>,
    /// The median-smoothed category.
    pub smoothed: Option<ActionCategory>,
    /// A sustained-risk signal raised on this frame.
    pub risk: Option<RiskSignal>,
}

#[derive(Debug, Clone, Copy)]
struct MotionSample {
    timestamp_s: f64,
    pelvis: Vector2<f64>,
    ankles: [Vector2<f64>; 2],
}

/// Classifies a skeleton sequence frame by frame: per-frame codes, walking from the recent
/// motion, the smoothed category, sustained-risk events, and a running session summary.
///
/// ```
/// use hrc_owas::{Layout, Load, Skeleton, StreamingClassifier, StreamConfig};
/// use hrc_owas::synth::SynthPosture;
///
/// let mut stream = StreamingClassifier::new(StreamConfig::default())?;
/// let keypoints = SynthPosture::standing().keypoints(Layout::Coco17);
/// for frame in 0..90 {
///     let skeleton = Skeleton::new(Layout::Coco17, &keypoints)?;
///     stream.push(frame as f64 / 30.0, &skeleton, Some(Load::UpTo10Kg))?;
/// }
/// let summary = stream.finish();
/// assert_eq!(summary.frames, 90);
/// assert_eq!(summary.category_share[0], 1.0); // all category 1
/// # Ok::<(), hrc_owas::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct StreamingClassifier {
    config: StreamConfig,
    classifier: PostureClassifier,
    motion: VecDeque<MotionSample>,
    smoother: MedianSmoother,
    risk: SustainedRiskDetector,
    previous_s: Option<f64>,
    summary: SummaryAccumulator,
}

impl StreamingClassifier {
    /// A streaming classifier; the configuration is validated.
    pub fn new(config: StreamConfig) -> Result<Self> {
        config.validate()?;
        Ok(Self {
            classifier: PostureClassifier::new(config.posture)?,
            motion: VecDeque::new(),
            smoother: MedianSmoother::new(config.smoothing_window, config.median_tie)?,
            risk: SustainedRiskDetector::new(
                config.risk_min_category,
                config.risk_min_duration_s,
                config.risk_max_gap_s,
            )?,
            previous_s: None,
            summary: SummaryAccumulator::default(),
            config,
        })
    }

    /// The configuration.
    #[must_use]
    pub const fn config(&self) -> &StreamConfig {
        &self.config
    }

    /// Classifies the next frame. Timestamps must be finite and strictly increasing.
    pub fn push(
        &mut self,
        timestamp_s: f64,
        skeleton: &Skeleton<'_>,
        load: Option<Load>,
    ) -> Result<FrameAssessment> {
        let previous_s = self.previous_s.unwrap_or(f64::NEG_INFINITY);
        if !(timestamp_s.is_finite() && timestamp_s > previous_s) {
            return Err(Error::NonMonotonicTime {
                timestamp_s,
                previous_s,
            });
        }
        self.previous_s = Some(timestamp_s);

        let joints = skeleton
            .gather(self.config.posture.min_joint_confidence)
            .map(|p| p.map(|[x, y, z]| Vector3::new(x, y, z)));
        let mut estimate = self.classifier.classify_joints(&joints, load);
        let walking = self.update_motion(timestamp_s, &joints);
        // Walking needs the static legs code to be known (kneeling cannot be ruled out
        // without the knees) and to be a standing one.
        if walking && !matches!(estimate.legs, None | Some(Legs::Kneeling | Legs::Sitting)) {
            estimate.legs = Some(Legs::Walking);
        }
        let category = estimate.action_category();
        let smoothed = self.smoother.push(category);
        let risk_input = match self.config.risk_source {
            RiskSource::Smoothed => smoothed,
            RiskSource::Raw => category,
        };
        let risk = self.risk.push(timestamp_s, risk_input);
        let assessment = FrameAssessment {
            timestamp_s,
            estimate,
            category,
            smoothed,
            risk,
        };
        self.summary.add(&assessment);
        Ok(assessment)
    }

    /// Records the pelvis and ankles and says whether the recent motion is walking.
    fn update_motion(&mut self, timestamp_s: f64, joints: &[Option<Vector3<f64>>; 12]) -> bool {
        let w = &self.config.walking;
        while self
            .motion
            .front()
            .is_some_and(|s| timestamp_s - s.timestamp_s > w.window_s)
        {
            self.motion.pop_front();
        }
        let at = |i: usize| joints.get(i).copied().flatten().map(|p| p.xy());
        // Slots of Joint::ALL: hips 6, 7; ankles 10, 11.
        let (Some(lh), Some(rh), Some(la), Some(ra)) = (at(6), at(7), at(10), at(11)) else {
            return false;
        };
        let sample = MotionSample {
            timestamp_s,
            pelvis: (lh + rh) * 0.5,
            ankles: [la, ra],
        };
        self.motion.push_back(sample);
        let Some(oldest) = self.motion.front() else {
            return false;
        };
        let span_s = timestamp_s - oldest.timestamp_s;
        if span_s < w.min_history_s {
            return false;
        }
        let pelvis_speed = (sample.pelvis - oldest.pelvis).norm() / span_s;
        let ankle_travel = (sample.ankles[0] - oldest.ankles[0])
            .norm()
            .max((sample.ankles[1] - oldest.ankles[1]).norm());
        pelvis_speed >= w.min_pelvis_speed_mps && ankle_travel >= w.min_ankle_travel_m
    }

    /// The summary of the frames so far (open risk episodes not yet included).
    #[must_use]
    pub fn summary(&self) -> SessionSummary {
        self.summary.summary()
    }

    /// Ends the session: closes an open risk episode and returns the summary.
    #[must_use]
    pub fn finish(mut self) -> SessionSummary {
        if let Some(RiskSignal::Ended(event)) = self.risk.close() {
            self.summary.events.push(event);
        }
        self.summary.summary()
    }
}

/// Running counts behind a [`SessionSummary`]; O(1) per frame.
#[derive(Debug, Clone, Default)]
pub struct SummaryAccumulator {
    frames: u64,
    first_s: Option<f64>,
    last_s: f64,
    category: [u64; 4],
    unknown: u64,
    back: [u64; 4],
    arms: [u64; 3],
    legs: [u64; 7],
    load: [u64; 3],
    events: Vec<RiskEvent>,
}

fn bump<const N: usize>(counts: &mut [u64; N], index: Option<usize>) {
    if let Some(c) = index.and_then(|i| counts.get_mut(i)) {
        *c += 1;
    }
}

fn shares<const N: usize>(counts: &[u64; N]) -> [f64; N] {
    let total: u64 = counts.iter().sum();
    counts.map(|c| {
        if total == 0 {
            0.0
        } else {
            c as f64 / total as f64
        }
    })
}

impl SummaryAccumulator {
    /// Adds one frame.
    pub fn add(&mut self, frame: &FrameAssessment) {
        self.frames += 1;
        self.first_s.get_or_insert(frame.timestamp_s);
        self.last_s = frame.timestamp_s;
        match frame.category {
            Some(c) => bump(&mut self.category, Some(c.index())),
            None => self.unknown += 1,
        }
        let e = &frame.estimate;
        bump(&mut self.back, e.back.map(Back::index));
        bump(&mut self.arms, e.arms.map(Arms::index));
        bump(&mut self.legs, e.legs.map(Legs::index));
        bump(&mut self.load, e.load.map(Load::index));
        if let Some(RiskSignal::Ended(event)) = frame.risk {
            self.events.push(event);
        }
    }

    /// The summary of the frames added so far.
    #[must_use]
    pub fn summary(&self) -> SessionSummary {
        let back_share = shares(&self.back);
        let arms_share = shares(&self.arms);
        let legs_share = shares(&self.legs);
        SessionSummary {
            frames: self.frames,
            duration_s: self.first_s.map_or(0.0, |first| self.last_s - first),
            known_frames: self.frames - self.unknown,
            unknown_share: if self.frames == 0 {
                0.0
            } else {
                self.unknown as f64 / self.frames as f64
            },
            category_frames: self.category,
            category_share: shares(&self.category),
            back_share,
            arms_share,
            legs_share,
            load_share: shares(&self.load),
            time_based: time_based::categories(&back_share, &arms_share, &legs_share),
            sustained_risk_s: self.events.iter().map(RiskEvent::duration_s).sum(),
            risk_events: self.events.clone(),
        }
    }
}

/// The session summary: how the observed time splits over the categories and postures.
///
/// Every `*_share` array is indexed by code - 1 and sums to 1 over the frames where that part
/// was known (0 everywhere if it never was).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SessionSummary {
    /// Frames observed.
    pub frames: u64,
    /// Time from the first to the last frame, seconds.
    pub duration_s: f64,
    /// Frames whose category was known.
    pub known_frames: u64,
    /// Share of frames whose category was unknown.
    pub unknown_share: f64,
    /// Frames in each action category.
    pub category_frames: [u64; 4],
    /// Share of known frames in each action category.
    pub category_share: [f64; 4],
    /// Share of each back code.
    pub back_share: [f64; 4],
    /// Share of each arms code.
    pub arms_share: [f64; 3],
    /// Share of each legs code.
    pub legs_share: [f64; 7],
    /// Share of each load code.
    pub load_share: [f64; 3],
    /// The standard time-based categories of each posture by its share.
    pub time_based: TimeBasedCategories,
    /// Total time in sustained-risk episodes, seconds.
    pub sustained_risk_s: f64,
    /// The sustained-risk episodes.
    pub risk_events: Vec<RiskEvent>,
}
