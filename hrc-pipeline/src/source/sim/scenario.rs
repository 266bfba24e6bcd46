//! Scenario files: what the simulated workcell does (TOML).
//!
//! A scenario names parcels (sizes, weights), a camera, the robot's positions, the simulated
//! perception's noise, a list of operator tasks (repeated `repeat` times) and optional
//! injected faults. The shipped scenarios are in `hrc-pipeline/scenarios/` and built in
//! ([`Scenario::builtin`]); `docs/scenarios.md` documents every field.
//!
//! ```
//! use hrc_pipeline::source::sim::scenario::Scenario;
//!
//! let paper = Scenario::builtin("paper")?;
//! assert_eq!(paper.name, "paper");
//! assert!(paper.task_count() >= 40);
//! # Ok::<(), hrc_pipeline::Error>(())
//! ```

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// The shipped scenarios: name and TOML text.
pub const BUILTIN: [(&str, &str); 3] = [
    ("paper", include_str!("../../../scenarios/paper.toml")),
    (
        "warehouse",
        include_str!("../../../scenarios/warehouse.toml"),
    ),
    ("faults", include_str!("../../../scenarios/faults.toml")),
];

/// A whole scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Short name (used in reports).
    pub name: String,
    /// One line on what it shows.
    #[serde(default)]
    pub description: String,
    /// Camera frame rate, Hz (default 30, the D435's).
    #[serde(default = "default_rate")]
    pub camera_hz: f64,
    /// How many times the task list runs.
    #[serde(default = "one")]
    pub repeat: u32,
    /// The camera.
    pub camera: CameraSpec,
    /// The operator and the noise of the simulated perception.
    #[serde(default)]
    pub operator: OperatorSpec,
    /// The robot.
    #[serde(default)]
    pub robot: RobotSpec,
    /// Parcel types the tasks use.
    pub parcels: Vec<ParcelSpec>,
    /// The operator's tasks, in order.
    pub tasks: Vec<TaskSpec>,
    /// Injected faults.
    #[serde(default)]
    pub faults: Vec<FaultSpec>,
}

fn default_rate() -> f64 {
    30.0
}
fn one() -> u32 {
    1
}

/// The camera: a D435 colour stream at 640 x 480, aligned depth.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraSpec {
    /// Optical centre in the world, metres.
    pub eye_m: [f64; 3],
    /// The world point the optical axis goes through, metres.
    pub target_m: [f64; 3],
}

/// The operator's body, pace, and the simulated perception's noise.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OperatorSpec {
    /// Starting position on the floor, metres.
    pub start_m: [f64; 2],
    /// Walking speed, m/s.
    pub walk_speed_mps: f64,
    /// Body height scale against the 1.75 m default figure.
    pub height_scale: f64,
    /// Standard deviation of each 3D joint across the image, metres (along the viewing ray it
    /// is twice this, as for depth-lifted keypoints).
    pub joint_noise_m: f64,
    /// Probability that a joint is missing in a frame.
    pub joint_dropout: f64,
    /// Probability that the whole skeleton is missing in a frame.
    pub skeleton_dropout: f64,
    /// Standard deviation of a measured parcel or hand position, metres.
    pub pose_noise_m: f64,
    /// Standard deviation of a measured parcel or hand orientation, radians.
    pub pose_noise_rad: f64,
    /// Probability that a hand is not detected in a frame.
    pub hand_dropout: f64,
    /// Standard deviation of a box corner, pixels.
    pub box_noise_px: f64,
    /// Probability that a boundary pixel of a parcel mask is flipped.
    pub mask_edge_flip: f64,
}

impl Default for OperatorSpec {
    fn default() -> Self {
        Self {
            start_m: [0.0, -1.0],
            walk_speed_mps: 1.2,
            height_scale: 1.0,
            joint_noise_m: 0.012,
            joint_dropout: 0.01,
            skeleton_dropout: 0.002,
            pose_noise_m: 0.008,
            pose_noise_rad: 0.03,
            hand_dropout: 0.02,
            box_noise_px: 1.5,
            mask_edge_flip: 0.3,
        }
    }
}

/// Where the robot works (its limits, payload included, are in the configuration's
/// `[robot.limits]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RobotSpec {
    /// The tool's home position, metres.
    pub home_m: [f64; 3],
    /// Where the robot puts parcels, metres.
    pub container_m: [f64; 3],
}

impl Default for RobotSpec {
    fn default() -> Self {
        Self {
            home_m: [1.6, 1.2, 1.0],
            container_m: [2.0, 0.0, 0.8],
        }
    }
}

/// A parcel type.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParcelSpec {
    /// Its name, referenced by the tasks.
    pub name: String,
    /// Length, width, height, metres.
    pub size_m: [f64; 3],
    /// Real mass, kg; default: its volumetric weight (volume / 6000 cm^3 per kg).
    pub weight_kg: Option<f64>,
}

/// How the operator bends down.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum LiftStyle {
    /// Straight legs, bent back.
    #[default]
    Stoop,
    /// Bent knees, a more upright back.
    Squat,
}

/// One task of the operator.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum TaskSpec {
    /// Walk to a parcel on the floor, lift it, carry it, place it; the parcel then leaves
    /// the scene (taken away).
    Pick {
        /// The parcel type.
        parcel: String,
        /// Where it lies on the floor (centre), metres.
        at_m: [f64; 2],
        /// Its yaw, degrees.
        #[serde(default)]
        yaw_deg: f64,
        /// How the operator bends.
        #[serde(default)]
        style: LiftStyle,
        /// Where the operator stands to place it, metres.
        place_m: [f64; 2],
        /// Height of the surface it goes on, metres (0 = floor; above about 1.45 the hands
        /// go above the shoulders).
        #[serde(default)]
        place_height_m: f64,
        /// Trunk twist while placing, degrees.
        #[serde(default)]
        twist_deg: f64,
        /// Trunk twist at the bottom of the lift (a parcel picked beside the feet), degrees.
        #[serde(default)]
        lift_twist_deg: f64,
        /// How long the operator stays bent with the hands on the parcel, seconds (the grasp
        /// happens when the hands arrive, at the start of the hold).
        #[serde(default = "default_hold")]
        hold_s: f64,
    },
    /// Walk to a parcel and reach for it, but withdraw without grasping (a non-grasp trial
    /// for grasp-intention detection); the parcel then leaves the scene.
    Reach {
        /// The parcel type.
        parcel: String,
        /// Where it lies on the floor (centre), metres.
        at_m: [f64; 2],
        /// Its yaw, degrees.
        #[serde(default)]
        yaw_deg: f64,
        /// How the operator bends.
        #[serde(default)]
        style: LiftStyle,
        /// Height above the parcel's top at which the hands stop, metres.
        #[serde(default = "default_hover")]
        hover_m: f64,
    },
    /// Stand still.
    Idle {
        /// Seconds.
        seconds: f64,
    },
    /// Walk somewhere without a parcel.
    Walk {
        /// Destination, metres.
        to_m: [f64; 2],
    },
}

fn default_hold() -> f64 {
    0.4
}
fn default_hover() -> f64 {
    0.35
}

/// An injected fault.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum FaultSpec {
    /// The camera delivers no frames for a while.
    CameraBlackout {
        /// Start, seconds of scenario time.
        start_s: f64,
        /// Duration, seconds.
        duration_s: f64,
    },
}

impl Scenario {
    /// Parses and validates a scenario from TOML text; `name` says where it came from.
    /// Without the `toml` feature: [`Error::FeatureDisabled`].
    pub fn from_toml(name: &str, text: &str) -> Result<Self> {
        #[cfg(feature = "toml")]
        {
            let scenario: Self = toml::from_str(text).map_err(|e| Error::Toml {
                kind: "scenario",
                name: name.to_owned(),
                source: Box::new(e),
            })?;
            scenario.check(name)?;
            Ok(scenario)
        }
        #[cfg(not(feature = "toml"))]
        {
            let _ = (name, text);
            Err(Error::FeatureDisabled {
                what: "reading a scenario",
                feature: "toml",
            })
        }
    }

    /// Checks a scenario made in code the way [`Scenario::from_toml`] checks a file; `name`
    /// says where it came from.
    pub fn check(&self, name: &str) -> Result<()> {
        self.validate().map_err(|message| Error::Scenario {
            name: name.to_owned(),
            message,
        })
    }

    /// A shipped scenario by name (see [`BUILTIN`]).
    pub fn builtin(name: &str) -> Result<Self> {
        let (_, text) =
            BUILTIN
                .iter()
                .find(|(n, _)| *n == name)
                .ok_or_else(|| Error::Scenario {
                    name: name.to_owned(),
                    message: format!(
                        "no such built-in scenario (built in: {})",
                        BUILTIN.map(|(n, _)| n).join(", ")
                    ),
                })?;
        Self::from_toml(name, text)
    }

    /// A shipped scenario's name, or a TOML file's path.
    pub fn load(name_or_path: &str) -> Result<Self> {
        if BUILTIN.iter().any(|(n, _)| *n == name_or_path) {
            return Self::builtin(name_or_path);
        }
        let path = Path::new(name_or_path);
        if !path.exists() {
            return Err(Error::Scenario {
                name: name_or_path.to_owned(),
                message: format!(
                    "neither a built-in scenario ({}) nor a file",
                    BUILTIN.map(|(n, _)| n).join(", ")
                ),
            });
        }
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Self::from_toml(name_or_path, &text)
    }

    /// The number of tasks after repetition.
    pub fn task_count(&self) -> usize {
        self.tasks.len() * self.repeat as usize
    }

    /// The parcel type called `name`.
    pub fn parcel(&self, name: &str) -> Option<&ParcelSpec> {
        self.parcels.iter().find(|p| p.name == name)
    }

    fn validate(&self) -> std::result::Result<(), String> {
        let positive = |what: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(format!("{what} = {v}: must be finite and > 0"))
            }
        };
        let unit = |what: &str, v: f64| {
            if (0.0..=1.0).contains(&v) {
                Ok(())
            } else {
                Err(format!("{what} = {v}: must be a probability in [0, 1]"))
            }
        };
        let finite = |what: &str, v: &[f64]| {
            if v.iter().all(|x| x.is_finite()) {
                Ok(())
            } else {
                Err(format!("{what} = {v:?}: must be finite"))
            }
        };
        positive("camera_hz", self.camera_hz)?;
        if self.repeat == 0 {
            return Err("repeat = 0: must be >= 1".into());
        }
        finite("camera.eye_m", &self.camera.eye_m)?;
        finite("camera.target_m", &self.camera.target_m)?;
        if self.camera.eye_m == self.camera.target_m {
            return Err("camera.eye_m equals camera.target_m".into());
        }
        let o = &self.operator;
        finite("operator.start_m", &o.start_m)?;
        positive("operator.walk_speed_mps", o.walk_speed_mps)?;
        positive("operator.height_scale", o.height_scale)?;
        for (what, v) in [
            ("operator.joint_noise_m", o.joint_noise_m),
            ("operator.pose_noise_m", o.pose_noise_m),
            ("operator.pose_noise_rad", o.pose_noise_rad),
            ("operator.box_noise_px", o.box_noise_px),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("{what} = {v}: must be finite and >= 0"));
            }
        }
        unit("operator.joint_dropout", o.joint_dropout)?;
        unit("operator.skeleton_dropout", o.skeleton_dropout)?;
        unit("operator.hand_dropout", o.hand_dropout)?;
        unit("operator.mask_edge_flip", o.mask_edge_flip)?;
        finite("robot.home_m", &self.robot.home_m)?;
        finite("robot.container_m", &self.robot.container_m)?;
        for (i, p) in self.parcels.iter().enumerate() {
            if self.parcels.iter().take(i).any(|q| q.name == p.name) {
                return Err(format!("two parcel types are named '{}'", p.name));
            }
            for s in p.size_m {
                positive(&format!("parcel {} size_m", p.name), s)?;
            }
            if let Some(w) = p.weight_kg {
                positive(&format!("parcel {} weight_kg", p.name), w)?;
            }
        }
        if self.tasks.is_empty() {
            return Err("no tasks".into());
        }
        for (i, t) in self.tasks.iter().enumerate() {
            let n = i + 1;
            match t {
                TaskSpec::Pick {
                    parcel,
                    at_m,
                    yaw_deg,
                    place_m,
                    place_height_m,
                    twist_deg,
                    lift_twist_deg,
                    hold_s,
                    ..
                } => {
                    if self.parcel(parcel).is_none() {
                        return Err(format!("task {n}: no parcel type named '{parcel}'"));
                    }
                    finite(&format!("task {n} at_m"), at_m)?;
                    finite(&format!("task {n} place_m"), place_m)?;
                    finite(
                        &format!("task {n} angles"),
                        &[*yaw_deg, *twist_deg, *lift_twist_deg, *place_height_m],
                    )?;
                    if !(0.0..=2.2).contains(place_height_m) {
                        return Err(format!(
                            "task {n}: place_height_m = {place_height_m}: must be in [0, 2.2]"
                        ));
                    }
                    if !(0.0..=10.0).contains(hold_s) {
                        return Err(format!("task {n}: hold_s = {hold_s}: must be in [0, 10]"));
                    }
                }
                TaskSpec::Reach {
                    parcel,
                    at_m,
                    yaw_deg,
                    hover_m,
                    ..
                } => {
                    if self.parcel(parcel).is_none() {
                        return Err(format!("task {n}: no parcel type named '{parcel}'"));
                    }
                    finite(&format!("task {n} at_m"), at_m)?;
                    finite(&format!("task {n} yaw_deg"), &[*yaw_deg])?;
                    if !(0.1..=1.0).contains(hover_m) {
                        return Err(format!(
                            "task {n}: hover_m = {hover_m}: must be in [0.1, 1.0] (closer is a grasp)"
                        ));
                    }
                }
                TaskSpec::Idle { seconds } => positive(&format!("task {n} seconds"), *seconds)?,
                TaskSpec::Walk { to_m } => finite(&format!("task {n} to_m"), to_m)?,
            }
        }
        for f in &self.faults {
            match f {
                FaultSpec::CameraBlackout {
                    start_s,
                    duration_s,
                } => {
                    if !(start_s.is_finite() && *start_s >= 0.0) {
                        return Err(format!("fault start_s = {start_s}: must be >= 0"));
                    }
                    positive("fault duration_s", *duration_s)?;
                }
            }
        }
        Ok(())
    }
}
