//! The launch layer: a checked configuration becomes a typed source, perception and robot,
//! which [`crate::runtime::run`] wires. This module owns "which implementation"; the runtime
//! knows none of them.
//!
//! | `source.kind` | source | perception | ground truth |
//! |---|---|---|---|
//! | `sim` | [`Workcell`] | [`SimulatedPerception`] (the workcell's) | the workcell's |
//! | `recording` | [`RecordingSource`] | `ModelPerception` (feature `onnx`) | none |
//!
//! | `robot.kind` | robot |
//! |---|---|
//! | `sim` | [`SimRobot`] |

use std::sync::Arc;

use crate::config::{
    RecordingSourceConfig, RobotConfig, SimSourceConfig, SourceConfig, ValidConfig,
};
use crate::control::Control;
use crate::error::Result;
use crate::perceiver::SimulatedPerception;
use crate::robot::sim::SimRobot;
use crate::runtime::{Outcome, RunSetup, run};
use crate::source::recording::RecordingSource;
use crate::source::sim::Workcell;
use crate::source::sim::scenario::Scenario;
use crate::truth::TruthFeed;

/// The robot's home when `robot.home_m` is not set and the source has no scenario (a
/// recording), metres.
pub const DEFAULT_HOME_M: [f64; 3] = [1.5, 1.5, 1.0];
/// The container's position when `robot.container_m` is not set and the source has no
/// scenario, metres.
pub const DEFAULT_CONTAINER_M: [f64; 3] = [2.0, 0.0, 0.8];

/// The simulated workcell a configuration describes, with its simulated perception, its
/// ground truth and the run setup (robot home and container from the scenario unless
/// configured): what [`run`] needs besides a robot. For running the simulation with a robot
/// of one's own.
#[derive(Debug)]
pub struct Simulation {
    /// The frame source.
    pub workcell: Workcell,
    /// The workcell's simulated perception.
    pub perception: SimulatedPerception,
    /// The workcell's ground truth.
    pub truth: TruthFeed,
    /// The rest of what [`run`] takes.
    pub setup: RunSetup,
}

impl Simulation {
    /// The simulation of `config` (`source.kind = "sim"`, else an error naming the kind).
    pub fn new(config: &ValidConfig) -> Result<Self> {
        let SourceConfig::Sim(sim) = &config.source else {
            return Err(crate::error::Error::Config {
                name: "source.kind".into(),
                message: format!(
                    "'{}': a simulation needs the simulated workcell ('sim')",
                    config.source.kind()
                ),
            });
        };
        let (mut workcell, scenario) = workcell(sim)?;
        let perception = workcell.perception();
        let truth = workcell.ground_truth();
        let r = robot(config, scenario.robot.home_m, scenario.robot.container_m);
        Ok(Self {
            workcell,
            perception,
            truth,
            setup: RunSetup {
                config: config.clone(),
                seed: Some(sim.seed),
                layout: sim.layout,
                home_m: r.home_m,
                container_m: r.container_m,
                weight_limit_kg: r.weight_limit_kg,
            },
        })
    }

    /// Runs it with `robot`.
    pub fn run<R: crate::robot::Robot + 'static>(
        self,
        robot: R,
        control: Arc<Control>,
    ) -> Result<Outcome> {
        run(
            self.workcell,
            self.perception,
            robot,
            Some(self.truth),
            self.setup,
            control,
        )
    }
}

/// Runs what `config` describes.
pub fn run_configured(config: &ValidConfig, control: Arc<Control>) -> Result<Outcome> {
    match &config.source {
        SourceConfig::Sim(_) => run_sim(config, control),
        SourceConfig::Recording(rec) => run_recording(config, rec, control),
    }
}

/// The number of frames the configured source will deliver, when known in advance (for a
/// progress bar).
pub fn expected_frames(config: &ValidConfig) -> Result<Option<u64>> {
    match &config.source {
        SourceConfig::Sim(sim) => Ok(Some(workcell(sim)?.0.frame_count())),
        SourceConfig::Recording(rec) => Ok(Some(recording(rec)?.len() as u64)),
    }
}

fn workcell(sim: &SimSourceConfig) -> Result<(Workcell, Scenario)> {
    let scenario = Scenario::load(&sim.scenario)?;
    let mut cell = Workcell::new(scenario.clone(), sim.seed, sim.layout)?;
    if let Some(s) = sim.seconds {
        cell = cell.with_duration(s);
    }
    Ok((cell, scenario))
}

fn recording(rec: &RecordingSourceConfig) -> Result<RecordingSource> {
    let mut source = RecordingSource::open(&rec.path)?;
    if let Some(s) = rec.seconds {
        source = source.with_duration(s);
    }
    Ok(source)
}

/// Where the configured robot's home and container are and the tree's weight limit.
struct RobotPlaces {
    home_m: [f64; 3],
    container_m: [f64; 3],
    weight_limit_kg: f64,
}

fn robot(
    config: &ValidConfig,
    default_home_m: [f64; 3],
    default_container_m: [f64; 3],
) -> RobotPlaces {
    RobotPlaces {
        home_m: config.robot.home_m().unwrap_or(default_home_m),
        container_m: config.robot.container_m().unwrap_or(default_container_m),
        weight_limit_kg: config
            .decision
            .weight_limit_kg
            .unwrap_or(config.robot.payload_kg()),
    }
}

/// The configured robot driver at `home_m`.
fn robot_driver(config: &ValidConfig, home_m: [f64; 3]) -> Result<SimRobot> {
    let RobotConfig::Sim(sim) = &config.robot;
    SimRobot::new(home_m, sim.limits)
}

/// The simulated workcell with its simulated perception and ground truth, and the simulated
/// robot (home and container from the scenario unless configured).
fn run_sim(config: &ValidConfig, control: Arc<Control>) -> Result<Outcome> {
    let sim = Simulation::new(config)?;
    let robot = robot_driver(config, sim.setup.home_m)?;
    sim.run(robot, control)
}

/// The recording with the ONNX models and the simulated robot (home `robot.home_m`, else
/// [`DEFAULT_HOME_M`]; container `robot.container_m`, else [`DEFAULT_CONTAINER_M`]). A
/// recording has no ground truth: the report's agreement figures are empty. `seconds`, when
/// set, keeps the frames within that many seconds of the first.
#[cfg(feature = "onnx")]
fn run_recording(
    config: &ValidConfig,
    rec: &RecordingSourceConfig,
    control: Arc<Control>,
) -> Result<Outcome> {
    let source = recording(rec)?;
    let perception = crate::perceiver::ModelPerception::load(&rec.models)?;
    let r = robot(config, DEFAULT_HOME_M, DEFAULT_CONTAINER_M);
    let setup = RunSetup {
        config: config.clone(),
        seed: None,
        layout: hrc_owas::Layout::Coco17,
        home_m: r.home_m,
        container_m: r.container_m,
        weight_limit_kg: r.weight_limit_kg,
    };
    let robot = robot_driver(config, r.home_m)?;
    run(source, perception, robot, None, setup, control)
}

#[cfg(not(feature = "onnx"))]
fn run_recording(
    _config: &ValidConfig,
    _rec: &RecordingSourceConfig,
    _control: Arc<Control>,
) -> Result<Outcome> {
    // `Config::validate` refuses a recording source in this build; this is its message.
    Err(crate::error::Error::Config {
        name: "source.kind".into(),
        message: "'recording' runs ONNX models: build with --features onnx".into(),
    })
}
