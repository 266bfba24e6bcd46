//! The pipeline's configuration (`hrc run --config hrc.toml`); every field has a default, and
//! `docs/configuration.md` documents them all.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::robot::SimRobotLimits;

/// The whole configuration.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Config {
    /// Where frames come from.
    pub source: SourceConfig,
    /// How the run is paced and where the report goes.
    pub run: RunConfig,
    /// Optional ONNX models.
    pub models: ModelsConfig,
    /// The skeleton from perception.
    pub skeleton: SkeletonConfig,
    /// The parcel and hands tracker.
    pub tracking: TrackingConfig,
    /// The OWAS stage (`hrc_owas::StreamConfig`: posture thresholds, walking, windows,
    /// sustained risk).
    pub owas: hrc_owas::StreamConfig,
    /// How OWAS results become the tree's `fatigue_level`.
    pub fatigue: FatigueConfig,
    /// Grasp-intention detection.
    pub grasp: GraspConfig,
    /// Volumetric weight.
    pub volumetric: VolumetricConfig,
    /// The behaviour tree and its thresholds.
    pub decision: DecisionConfig,
    /// The robot.
    pub robot: RobotConfig,
}

/// Frame source.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SourceConfig {
    /// `sim` (the simulated workcell) or `recording` (a recorded colour + depth session
    /// directory, see `docs/recording.md`; needs the `onnx` feature and `models`).
    pub kind: String,
    /// The recording's directory (`kind = "recording"`).
    pub path: Option<PathBuf>,
    /// Built-in scenario name or TOML path.
    pub scenario: String,
    /// Seed of the simulation.
    pub seed: u64,
    /// Scenario seconds to run (default: one pass of the scenario).
    pub seconds: Option<f64>,
    /// Joint layout of the skeleton: `coco17`, `mediapipe33` or `body25`.
    pub layout: String,
}

impl Default for SourceConfig {
    fn default() -> Self {
        Self {
            kind: "sim".into(),
            path: None,
            scenario: "paper".into(),
            seed: 1,
            seconds: None,
            layout: "coco17".into(),
        }
    }
}

/// Pacing, queues and the report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RunConfig {
    /// `realtime` (the camera's rate) or `fast` (as fast as the stages go).
    pub mode: RunMode,
    /// Report directory.
    pub out: PathBuf,
    /// Capacity of the camera queue (the oldest frame is dropped when it is full).
    pub camera_queue: usize,
    /// Capacity of the queues between the stages.
    pub stage_queue: usize,
    /// Show a progress bar on stderr (fast mode).
    pub progress: bool,
}

impl Default for RunConfig {
    fn default() -> Self {
        Self {
            mode: RunMode::Realtime,
            out: PathBuf::from("hrc-report"),
            camera_queue: 2,
            stage_queue: 8,
            progress: false,
        }
    }
}

/// How the source is paced.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum RunMode {
    /// Frames at the camera's rate; a full camera queue drops its oldest frame.
    #[default]
    Realtime,
    /// Frames as fast as the stages take them; the simulated camera waits for room, so
    /// nothing is dropped and a seed reproduces the run.
    Fast,
}

/// The ONNX models that perceive real frames (a `recording` source; `onnx` feature).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ModelsConfig {
    /// A YOLO11-seg model whose classes include `parcel_class` and `hand_class`.
    pub segmentation: Option<PathBuf>,
    /// The segmentation class name of parcels.
    pub parcel_class: String,
    /// The segmentation class name of hands.
    pub hand_class: String,
    /// A YOLO11-pose model (COCO-17 keypoints) for the operator's skeleton.
    pub pose: Option<PathBuf>,
    /// A SlowOnly model (8-frame clips every 4th frame) for the action; without it the
    /// skeleton-based recogniser runs. Its labels must include the paper's three
    /// (`lifting`, `carrying`, `repositioning`).
    pub slowonly: Option<PathBuf>,
    /// Smallest detection score kept.
    pub min_score: f64,
    /// ONNX Runtime intra-op threads per model (0: its default).
    pub threads: usize,
}

impl Default for ModelsConfig {
    fn default() -> Self {
        Self {
            segmentation: None,
            parcel_class: "parcel".into(),
            hand_class: "hand".into(),
            pose: None,
            slowonly: None,
            min_score: 0.25,
            threads: 1,
        }
    }
}

/// The skeleton from perception.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SkeletonConfig {
    /// A missing joint takes its last position if that is at most this old, seconds (0: no
    /// filling).
    pub max_gap_s: f64,
}

impl Default for SkeletonConfig {
    fn default() -> Self {
        Self { max_gap_s: 0.2 }
    }
}

/// The tracker.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrackingConfig {
    /// `quaternion` (the corrected model, default), `paper` or `paper-normalised`.
    pub model: String,
    /// A measurement this far from its track restarts the body (a new parcel), metres.
    pub reset_jump_m: f64,
    /// A body unmeasured this long is reported lost, seconds.
    pub lost_after_s: f64,
}

impl Default for TrackingConfig {
    fn default() -> Self {
        Self {
            model: "quaternion".into(),
            reset_jump_m: 0.5,
            lost_after_s: 0.5,
        }
    }
}

/// How the OWAS stage's results become `fatigue_level` (0-1; the tree's threshold is
/// `threshold`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FatigueConfig {
    /// Which category stream: `smoothed` (the median over the window, default), `raw` (the
    /// frame's category) or `sustained` (1 while a sustained-risk episode is open, else 0).
    pub rule: FatigueRule,
    /// The tree's `fatigue_threshold`: 0.6, so categories 3 and 4 ((c - 1) / 3 = 0.67, 1.0)
    /// are risky, 1 and 2 (0, 0.33) are not; the paper's "class 3 or 4" rule.
    pub threshold: f64,
    /// After a risky level, the level is held this long, seconds (fatigue does not vanish
    /// when the posture improves, and a started takeover is not halted by it).
    pub hold_s: f64,
}

impl Default for FatigueConfig {
    fn default() -> Self {
        Self {
            rule: FatigueRule::Smoothed,
            threshold: 0.6,
            hold_s: 10.0,
        }
    }
}

/// See [`FatigueConfig::rule`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum FatigueRule {
    /// `(smoothed category - 1) / 3`.
    #[default]
    Smoothed,
    /// `(frame category - 1) / 3`.
    Raw,
    /// 1 during a sustained-risk episode, else 0.
    Sustained,
}

/// Grasp-intention detection (from the tracked hands and parcel).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GraspConfig {
    /// A hand this close to the parcel's surface touches it, metres: 0.12 (the hand
    /// keypoint is the wrist, and the fingertips reach 10 cm beyond it).
    pub contact_m: f64,
    /// A hand this close and approaching shows the intention, metres.
    pub near_m: f64,
    /// The approach speed that counts, m/s.
    pub approach_mps: f64,
    /// Contact held this long shows the intention without an approach, seconds.
    pub dwell_s: f64,
    /// The parcel moving this fast with a hand in contact is held, m/s.
    pub lift_mps: f64,
    /// Hands farther than this from the parcel end the intention, metres.
    pub release_m: f64,
    /// Parcel size used before it is measured, metres.
    pub default_size_m: [f64; 3],
    /// The tracked parcel is a measured parcel resting within this horizontal distance,
    /// metres.
    pub target_radius_m: f64,
    /// The tracked parcel jumping this far between frames is another parcel (the intention
    /// starts over), metres.
    pub jump_m: f64,
}

impl Default for GraspConfig {
    fn default() -> Self {
        Self {
            contact_m: 0.12,
            near_m: 0.18,
            approach_mps: 0.05,
            dwell_s: 0.2,
            lift_mps: 0.08,
            release_m: 0.35,
            default_size_m: [0.3, 0.3, 0.3],
            target_radius_m: 0.25,
            jump_m: 0.5,
        }
    }
}

/// Volumetric weight.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VolumetricConfig {
    /// `metric` (default) or `paper`.
    pub mode: VolumetricMode,
    /// The logistics factor, cm^3 per kg.
    pub factor_cm3_per_kg: f64,
    /// Paper mode's `Dmax` (camera to floor along the axis), metres; default: measured
    /// from the scene's floor.
    pub dmax_m: Option<f64>,
    /// Detections this close to a measured parcel are the same parcel, metres.
    pub same_parcel_m: f64,
    /// A measured parcel not seen for this long is forgotten, seconds.
    pub forget_after_s: f64,
}

impl Default for VolumetricConfig {
    fn default() -> Self {
        Self {
            mode: VolumetricMode::Metric,
            factor_cm3_per_kg: 6000.0,
            dmax_m: None,
            same_parcel_m: 0.15,
            forget_after_s: 1.0,
        }
    }
}

/// See [`VolumetricConfig::mode`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum VolumetricMode {
    /// Deprojection and plane fit.
    #[default]
    Metric,
    /// The paper's `A * (Dmax - Dobject)`.
    Paper,
}

/// The behaviour tree.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DecisionConfig {
    /// `reactive` (recommended), `paper`, or a path to a BT.CPP v4 XML file using the
    /// node types of `hrc_bt::paper`.
    pub tree: String,
    /// Ticks per second between assessments.
    pub tick_hz: f64,
    /// No assessment for this long stops the robot, seconds.
    pub stale_after_s: f64,
    /// The tree's `weight_limit_kg` (default: the robot's payload).
    pub weight_limit_kg: Option<f64>,
    /// The tree's `safety_distance_m`.
    pub safety_distance_m: f64,
    /// The last seen human distance is used this long when the operator is not seen, then
    /// the distance reads 0 (unsafe), seconds.
    pub human_memory_s: f64,
}

impl Default for DecisionConfig {
    fn default() -> Self {
        Self {
            tree: "reactive".into(),
            tick_hz: 50.0,
            stale_after_s: 0.5,
            weight_limit_kg: None,
            safety_distance_m: 0.5,
            human_memory_s: 0.3,
        }
    }
}

/// The robot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RobotConfig {
    /// `sim` (the only driver of this release).
    pub kind: String,
    /// Home position of the tool, metres (default: the scenario's).
    pub home_m: Option<[f64; 3]>,
    /// Container position, metres (default: the scenario's).
    pub container_m: Option<[f64; 3]>,
    /// Limits of the simulated robot.
    pub limits: SimRobotLimits,
}

impl Default for RobotConfig {
    fn default() -> Self {
        Self {
            kind: "sim".into(),
            home_m: None,
            container_m: None,
            limits: SimRobotLimits::default(),
        }
    }
}

impl Config {
    /// Reads and checks a TOML file.
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Self::from_toml(&path.display().to_string(), &text)
    }

    /// Parses and checks TOML text; `name` says where it came from.
    pub fn from_toml(name: &str, text: &str) -> Result<Self> {
        let c: Self = toml::from_str(text).map_err(|e| Error::Config {
            name: name.to_owned(),
            message: e.to_string(),
        })?;
        c.validate()?;
        Ok(c)
    }

    /// Checks every value.
    pub fn validate(&self) -> Result<()> {
        let bad = |name: &str, message: String| {
            Err(Error::Config {
                name: name.to_owned(),
                message,
            })
        };
        let positive = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                bad(name, format!("{v}: must be finite and > 0"))
            }
        };
        match self.source.kind.as_str() {
            "sim" => {
                if self.models.segmentation.is_some()
                    || self.models.pose.is_some()
                    || self.models.slowonly.is_some()
                {
                    return bad(
                        "models",
                        "the simulated workcell renders no colour, so it runs the simulated \
                         perception; models need a source with colour frames (source.kind = \
                         \"recording\")"
                            .into(),
                    );
                }
            }
            "recording" => {
                if self.source.path.is_none() {
                    return bad(
                        "source.path",
                        "a recording source needs its directory".into(),
                    );
                }
                if self.models.pose.is_none() {
                    return bad(
                        "models.pose",
                        "a recording source needs a pose model".into(),
                    );
                }
                if self.source.layout != "coco17" {
                    return bad(
                        "source.layout",
                        format!(
                            "'{}': a recording's skeleton comes from the YOLO11-pose model, whose \
                             layout is coco17",
                            self.source.layout
                        ),
                    );
                }
                if !cfg!(feature = "onnx") {
                    return bad(
                        "source.kind",
                        "'recording' runs ONNX models: build with --features onnx".into(),
                    );
                }
            }
            other => {
                return bad("source.kind", format!("'{other}': sim or recording"));
            }
        }
        if !(self.models.min_score.is_finite() && (0.0..=1.0).contains(&self.models.min_score)) {
            return bad(
                "models.min_score",
                format!("{}: must be in [0, 1]", self.models.min_score),
            );
        }
        if !matches!(
            self.source.layout.as_str(),
            "coco17" | "mediapipe33" | "body25"
        ) {
            return bad(
                "source.layout",
                format!("'{}': coco17, mediapipe33 or body25", self.source.layout),
            );
        }
        if let Some(s) = self.source.seconds {
            positive("source.seconds", s)?;
        }
        if self.run.camera_queue == 0 || self.run.stage_queue == 0 {
            return bad("run", "queue capacities must be >= 1".into());
        }
        if !matches!(
            self.tracking.model.as_str(),
            "quaternion" | "paper" | "paper-normalised"
        ) {
            return bad(
                "tracking.model",
                format!(
                    "'{}': quaternion, paper or paper-normalised",
                    self.tracking.model
                ),
            );
        }
        if !(self.skeleton.max_gap_s.is_finite() && (0.0..=2.0).contains(&self.skeleton.max_gap_s))
        {
            return bad(
                "skeleton.max_gap_s",
                format!("{}: must be in [0, 2]", self.skeleton.max_gap_s),
            );
        }
        positive("tracking.reset_jump_m", self.tracking.reset_jump_m)?;
        positive("tracking.lost_after_s", self.tracking.lost_after_s)?;
        self.owas.validate().map_err(|e| Error::Config {
            name: "owas".into(),
            message: e.to_string(),
        })?;
        if !(self.fatigue.threshold.is_finite() && (0.0..=1.0).contains(&self.fatigue.threshold)) {
            return bad(
                "fatigue.threshold",
                format!("{}: must be in [0, 1]", self.fatigue.threshold),
            );
        }
        if !(self.fatigue.hold_s.is_finite() && self.fatigue.hold_s >= 0.0) {
            return bad(
                "fatigue.hold_s",
                format!("{}: must be >= 0", self.fatigue.hold_s),
            );
        }
        let g = &self.grasp;
        for (n, v) in [
            ("grasp.contact_m", g.contact_m),
            ("grasp.near_m", g.near_m),
            ("grasp.approach_mps", g.approach_mps),
            ("grasp.dwell_s", g.dwell_s),
            ("grasp.lift_mps", g.lift_mps),
            ("grasp.release_m", g.release_m),
            ("grasp.target_radius_m", g.target_radius_m),
            ("grasp.jump_m", g.jump_m),
        ] {
            positive(n, v)?;
        }
        for s in g.default_size_m {
            positive("grasp.default_size_m", s)?;
        }
        if g.near_m < g.contact_m || g.release_m < g.near_m {
            return bad(
                "grasp",
                "contact_m <= near_m <= release_m is required".into(),
            );
        }
        positive(
            "volumetric.factor_cm3_per_kg",
            self.volumetric.factor_cm3_per_kg,
        )?;
        positive("volumetric.same_parcel_m", self.volumetric.same_parcel_m)?;
        positive("volumetric.forget_after_s", self.volumetric.forget_after_s)?;
        if let Some(d) = self.volumetric.dmax_m {
            positive("volumetric.dmax_m", d)?;
        }
        positive("decision.tick_hz", self.decision.tick_hz)?;
        positive("decision.stale_after_s", self.decision.stale_after_s)?;
        positive(
            "decision.safety_distance_m",
            self.decision.safety_distance_m,
        )?;
        if let Some(w) = self.decision.weight_limit_kg {
            positive("decision.weight_limit_kg", w)?;
        }
        if !(self.decision.human_memory_s.is_finite() && self.decision.human_memory_s >= 0.0) {
            return bad("decision.human_memory_s", "must be >= 0".into());
        }
        self.robot.limits.validate()?;
        for (name, p) in [
            ("robot.home_m", self.robot.home_m),
            ("robot.container_m", self.robot.container_m),
        ] {
            if let Some(p) = p
                && !p.iter().all(|v| v.is_finite())
            {
                return bad(name, format!("{p:?}: must be finite"));
            }
        }
        if self.robot.kind != "sim" {
            return bad(
                "robot.kind",
                format!(
                    "'{}': this release has the simulated robot only ('sim')",
                    self.robot.kind
                ),
            );
        }
        Ok(())
    }
}
