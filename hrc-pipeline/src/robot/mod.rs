//! The [`Robot`] seam: commands, states, and the robot stage's thread. The simulated UR16e
//! and its base are in [`sim`].
//!
//! The behaviour tree writes step names (`MoveToParcel`, ..., `GoHoming`) or `Stop` into
//! `robot_command`; the decision stage turns a new command into [`RobotCommand`] for the
//! driver and feeds the driver's [`RobotState`] back (`robot_pose`, `robot_feedback`).
//! Time is the sensor clock (seconds), so a simulated run is deterministic.

use serde::Serialize;

use crate::error::{Error, Result};

/// A command for the robot driver.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum RobotCommand {
    /// Start a step of the role-allocation tree.
    Step {
        /// The step (one of `hrc_bt::paper::ROBOT_STEPS` or `GoHoming`).
        name: String,
        /// Where the tool goes, metres (world), for the moving steps.
        target_m: Option<[f64; 3]>,
        /// The parcel's estimated weight, kg, for the grasping steps.
        parcel_weight_kg: Option<f64>,
    },
    /// Stop now (a protective stop: halted action, stale input).
    Stop,
}

/// What the driver reports.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RobotState {
    /// Tool position, metres (world).
    pub tool_m: [f64; 3],
    /// The step running, if any.
    pub running: Option<String>,
    /// `NAME:done` or `NAME:failed` of the last finished step.
    pub feedback: Option<String>,
    /// Whether the robot is stopped (after `Stop`, until the next step).
    pub stopped: bool,
}

/// A robot driver: the simulated robot here, Universal Robots in a later release.
pub trait Robot: Send {
    /// A short name for reports.
    fn name(&self) -> String;

    /// Starts `command` at sensor time `now_s`.
    fn command(&mut self, command: &RobotCommand, now_s: f64) -> Result<()>;

    /// Advances to `now_s` and reports the state.
    fn update(&mut self, now_s: f64) -> Result<RobotState>;

    /// Stops at once.
    fn stop(&mut self, now_s: f64) -> Result<()> {
        self.command(&RobotCommand::Stop, now_s)
    }
}

enum Request {
    Command(RobotCommand, f64),
    Update(f64),
    Stop(f64),
}

/// A robot in a thread of its own: the pipeline's robot stage. Each call is a request on a
/// bounded queue and waits for the reply, so the decision stage sees the same states in the
/// same order as with the robot in its own thread (a simulated run stays deterministic),
/// while a hardware driver does its I/O in the robot's thread.
#[derive(Debug)]
pub struct RobotThread {
    name: String,
    requests: Option<std::sync::mpsc::SyncSender<Request>>,
    replies: std::sync::mpsc::Receiver<Result<Option<RobotState>>>,
    handle: Option<std::thread::JoinHandle<()>>,
}

impl RobotThread {
    /// Moves `robot` into a new thread named `hrc-robot`.
    pub fn spawn<R: Robot + 'static>(mut robot: R) -> Result<Self> {
        let name = robot.name();
        let (requests, inbox) = std::sync::mpsc::sync_channel::<Request>(1);
        let (outbox, replies) = std::sync::mpsc::sync_channel(1);
        let handle = std::thread::Builder::new()
            .name("hrc-robot".into())
            .spawn(move || {
                for request in inbox {
                    let reply = match request {
                        Request::Command(c, t) => robot.command(&c, t).map(|()| None),
                        Request::Update(t) => robot.update(t).map(Some),
                        Request::Stop(t) => robot.stop(t).map(|()| None),
                    };
                    if outbox.send(reply).is_err() {
                        break;
                    }
                }
            })
            .map_err(|e| Error::io("thread robot", e))?;
        Ok(Self {
            name,
            requests: Some(requests),
            replies,
            handle: Some(handle),
        })
    }

    fn call(&mut self, request: Request) -> Result<Option<RobotState>> {
        let gone = || Error::Robot("the robot thread has stopped".into());
        self.requests
            .as_ref()
            .ok_or_else(gone)?
            .send(request)
            .map_err(|_| gone())?;
        self.replies.recv().map_err(|_| gone())?
    }
}

impl Robot for RobotThread {
    fn name(&self) -> String {
        self.name.clone()
    }

    fn command(&mut self, command: &RobotCommand, now_s: f64) -> Result<()> {
        self.call(Request::Command(command.clone(), now_s))
            .map(|_| ())
    }

    fn update(&mut self, now_s: f64) -> Result<RobotState> {
        self.call(Request::Update(now_s))?.ok_or_else(|| {
            Error::Robot("the robot thread answered an update without a state".into())
        })
    }

    fn stop(&mut self, now_s: f64) -> Result<()> {
        self.call(Request::Stop(now_s)).map(|_| ())
    }
}

impl Drop for RobotThread {
    fn drop(&mut self) {
        // Closing the request queue ends the thread.
        self.requests = None;
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}

pub mod sim;
