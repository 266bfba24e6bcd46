//! The role-allocation tree of the paper, and the node types its leaves use.
//!
//! Two trees ship as XML:
//! - [`ROLE_ALLOCATION_XML`]: the paper's tree. `ROOT` Fallback → `MainSequence` →
//!   GoHoming, CheckHumanSequenceCompleted, CheckBiomechanicsFatigue,
//!   CheckParcelWeight, `ActionSequenceFallback` → [`NoWalkWithParcelSequence`:
//!   MoveToParcel, MoveArmToGrasp, CorrectGrip, GraspParcel, LiftParcel,
//!   MoveToContainer, ReleaseParcel] | [`WalkWithParcelSequence`:
//!   ExecuteHumanActions]. Its flaw: the operator's condition is checked once,
//!   before the robot acts; `MainSequence` is a plain Sequence, so a running
//!   robot action is never re-checked.
//! - [`ROLE_ALLOCATION_REACTIVE_XML`] (recommended): fatigue, weight and a
//!   safety distance sit in a ReactiveSequence with the action fallback, so
//!   they are re-checked on every tick and a running robot action is halted
//!   (it sends `Stop`) as soon as one fails.
//!
//! # Ports (the pipeline feeds them through the blackboard)
//! | node | inputs | outputs |
//! |---|---|---|
//! | CheckHumanSequenceCompleted | `human_sequence_completed` (bool) | |
//! | CheckBiomechanicsFatigue | `fatigue_level`, `fatigue_threshold` (default 0.6) | |
//! | CheckParcelWeight | `parcel_weight_kg`, `weight_limit_kg` (default 16, the UR16e payload) | |
//! | CheckSafety | `human_distance_m`, `safety_distance_m` (default 0.5) | |
//! | GoHoming | `robot_pose`, `home_pose` (`x;y;z`, m), `home_tolerance_m`, `robot_feedback` (the shipped trees read `home_pose` and `home_tolerance_m` from the blackboard) | `robot_command` |
//! | the robot steps | `robot_feedback` | `robot_command` |
//!
//! CheckBiomechanicsFatigue succeeds when `fatigue_level >= fatigue_threshold`:
//! the operator is at risk, so the robot takes over. CheckParcelWeight
//! succeeds when the parcel is within the robot's limit.
//!
//! A robot step writes its own name into `robot_command` when it starts and
//! stays RUNNING until `robot_feedback` reads `NAME:done` (SUCCESS) or
//! `NAME:failed` (FAILURE); halting it writes `Stop`. The robot driver (e.g.
//! ur_rtde on the pipeline side) reads the command and writes the feedback.

use crate::error::{Error, Result};
use crate::node::{Condition, NodeCtx, PortSpec, StatefulAction};
use crate::registry::Registry;
use crate::status::Status;

/// The paper's tree.
pub const ROLE_ALLOCATION_XML: &str = include_str!("../trees/role_allocation.xml");
/// The reactive variant (recommended).
pub const ROLE_ALLOCATION_REACTIVE_XML: &str =
    include_str!("../trees/role_allocation_reactive.xml");

/// The robot steps of `NoWalkWithParcelSequence`, in order, then the human's.
pub const ROBOT_STEPS: [&str; 8] = [
    "MoveToParcel",
    "MoveArmToGrasp",
    "CorrectGrip",
    "GraspParcel",
    "LiftParcel",
    "MoveToContainer",
    "ReleaseParcel",
    "ExecuteHumanActions",
];

fn finite(ctx: &NodeCtx<'_>, port: &str) -> Result<f64> {
    let v: f64 = ctx.get_input(port)?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(Error::Port {
            node: ctx.name().to_owned(),
            port: port.to_owned(),
            message: format!("{v} is not a finite number"),
        })
    }
}

struct HumanSequenceCompleted;
impl Condition for HumanSequenceCompleted {
    fn tick(&mut self, ctx: &mut NodeCtx<'_>) -> Result<Status> {
        let done: bool = ctx.get_input("human_sequence_completed")?;
        Ok(if done {
            Status::Success
        } else {
            Status::Failure
        })
    }
}

struct BiomechanicsFatigue;
impl Condition for BiomechanicsFatigue {
    fn tick(&mut self, ctx: &mut NodeCtx<'_>) -> Result<Status> {
        let level = finite(ctx, "fatigue_level")?;
        let threshold = finite(ctx, "fatigue_threshold")?;
        Ok(if level >= threshold {
            Status::Success
        } else {
            Status::Failure
        })
    }
}

struct ParcelWeight;
impl Condition for ParcelWeight {
    fn tick(&mut self, ctx: &mut NodeCtx<'_>) -> Result<Status> {
        let weight_kg = finite(ctx, "parcel_weight_kg")?;
        let limit_kg = finite(ctx, "weight_limit_kg")?;
        if weight_kg < 0.0 {
            return Err(Error::Port {
                node: ctx.name().to_owned(),
                port: "parcel_weight_kg".into(),
                message: format!("a weight of {weight_kg} kg is negative"),
            });
        }
        Ok(if weight_kg <= limit_kg {
            Status::Success
        } else {
            Status::Failure
        })
    }
}

struct Safety;
impl Condition for Safety {
    fn tick(&mut self, ctx: &mut NodeCtx<'_>) -> Result<Status> {
        let distance_m = finite(ctx, "human_distance_m")?;
        let min_m = finite(ctx, "safety_distance_m")?;
        Ok(if distance_m >= min_m {
            Status::Success
        } else {
            Status::Failure
        })
    }
}

/// A robot step driven through `robot_command` / `robot_feedback`.
struct RobotStep {
    step: &'static str,
    homing: bool,
}

impl RobotStep {
    fn poll(&self, ctx: &mut NodeCtx<'_>) -> Result<Status> {
        let feedback: Option<String> = ctx.get_input_opt("robot_feedback")?;
        let Some(feedback) = feedback else {
            return Ok(Status::Running);
        };
        match feedback.split_once(':') {
            Some((s, "done")) if s == self.step => Ok(Status::Success),
            Some((s, "failed")) if s == self.step => Ok(Status::Failure),
            _ => Ok(Status::Running),
        }
    }
}

impl StatefulAction for RobotStep {
    fn on_start(&mut self, ctx: &mut NodeCtx<'_>) -> Result<Status> {
        if self.homing {
            let pose: Option<Vec<f64>> = ctx.get_input_opt("robot_pose")?;
            let home: Vec<f64> = ctx.get_input("home_pose")?;
            let tol_m = finite(ctx, "home_tolerance_m")?;
            if let Some(pose) = pose {
                if pose.len() != home.len() {
                    return Err(Error::Port {
                        node: ctx.name().to_owned(),
                        port: "robot_pose".into(),
                        message: format!(
                            "{} coordinates, home_pose has {}",
                            pose.len(),
                            home.len()
                        ),
                    });
                }
                let d2: f64 = pose.iter().zip(&home).map(|(a, b)| (a - b) * (a - b)).sum();
                if d2.sqrt() <= tol_m {
                    return Ok(Status::Success);
                }
            }
        }
        ctx.set_output("robot_command", self.step.to_owned())?;
        Ok(Status::Running)
    }

    fn on_running(&mut self, ctx: &mut NodeCtx<'_>) -> Result<Status> {
        self.poll(ctx)
    }

    fn on_halted(&mut self, ctx: &mut NodeCtx<'_>) {
        // A halted action must stop the robot; a tree without the port is fine.
        let _ = ctx.set_output("robot_command", "Stop".to_owned());
    }
}

fn step_ports() -> Vec<PortSpec> {
    vec![
        PortSpec::output::<String>("robot_command")
            .with_description("the command for the robot driver"),
        PortSpec::input::<String>("robot_feedback")
            .with_description("NAME:done or NAME:failed from the driver"),
    ]
}

/// Registers the four condition node types only (for trees that drive the
/// robot through their own action nodes).
///
/// # Errors
/// One of the IDs is already registered.
pub fn register_conditions(reg: &mut Registry) -> Result<()> {
    reg.register_condition(
        "CheckHumanSequenceCompleted",
        vec![PortSpec::input::<bool>("human_sequence_completed")],
        |_| HumanSequenceCompleted,
    )?;
    reg.register_condition(
        "CheckBiomechanicsFatigue",
        vec![
            PortSpec::input::<f64>("fatigue_level"),
            PortSpec::input::<f64>("fatigue_threshold").with_default("0.6"),
        ],
        |_| BiomechanicsFatigue,
    )?;
    reg.register_condition(
        "CheckParcelWeight",
        vec![
            PortSpec::input::<f64>("parcel_weight_kg"),
            PortSpec::input::<f64>("weight_limit_kg").with_default("16.0"),
        ],
        |_| ParcelWeight,
    )?;
    reg.register_condition(
        "CheckSafety",
        vec![
            PortSpec::input::<f64>("human_distance_m"),
            PortSpec::input::<f64>("safety_distance_m").with_default("0.5"),
        ],
        |_| Safety,
    )
}

/// Registers the node types of both trees.
///
/// # Errors
/// One of the IDs is already registered.
pub fn register(reg: &mut Registry) -> Result<()> {
    register_conditions(reg)?;
    let mut homing = step_ports();
    homing.push(PortSpec::input::<Vec<f64>>("robot_pose"));
    homing.push(PortSpec::input::<Vec<f64>>("home_pose").with_default("0;0;0"));
    homing.push(PortSpec::input::<f64>("home_tolerance_m").with_default("0.05"));
    reg.register_stateful("GoHoming", homing, |_| RobotStep {
        step: "GoHoming",
        homing: true,
    })?;
    for step in ROBOT_STEPS {
        reg.register_stateful(step, step_ports(), move |_| RobotStep {
            step,
            homing: false,
        })?;
    }
    Ok(())
}

/// A registry with the built-ins and this module's node types.
///
/// # Errors
/// Never in practice (the IDs are fresh); kept for uniformity.
pub fn registry() -> Result<Registry> {
    let mut reg = Registry::new();
    register(&mut reg)?;
    Ok(reg)
}
