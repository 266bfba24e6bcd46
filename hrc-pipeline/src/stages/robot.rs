//! The robot's stage: a [`Robot`] in a thread of its own, spawned like every other stage.
//! The decision stage holds a [`RobotLink`], itself a `Robot`: each call is a request on a
//! queue of one that the stage answers before the next, so the decision stage sees the same
//! states in the same order as with the robot called directly (a simulated run stays
//! deterministic), while a hardware driver does its I/O in the robot's thread.

use super::stage::Stage;
use crate::error::{Error, Result};
use crate::queue::{Pushed, Receiver, Sender, queue};
use crate::robot::{Robot, RobotCommand, RobotState};

/// A call on the robot.
#[derive(Debug, Clone)]
pub enum RobotRequest {
    /// `Robot::command`.
    Command(RobotCommand, f64),
    /// `Robot::update`.
    Update(f64),
    /// `Robot::stop`.
    Stop(f64),
}

/// The robot's answer: a state for an update, nothing for a command or a stop.
pub type RobotReply = Result<Option<RobotState>>;

/// The robot stage: answers each request with the robot's reply.
#[derive(Debug)]
pub struct RobotStage<R> {
    robot: R,
}

impl<R: Robot + 'static> Stage for RobotStage<R> {
    type In = RobotRequest;
    type Out = RobotReply;

    fn handle(&mut self, request: RobotRequest) -> Result<Option<RobotReply>> {
        let reply = match request {
            RobotRequest::Command(c, t) => self.robot.command(&c, t).map(|()| None),
            RobotRequest::Update(t) => self.robot.update(t).map(Some),
            RobotRequest::Stop(t) => self.robot.stop(t).map(|()| None),
        };
        // The robot's own error goes back to the caller, whose stage fails with it.
        Ok(Some(reply))
    }
}

/// The decision stage's side of the robot stage.
#[derive(Debug)]
pub struct RobotLink {
    name: String,
    requests: Sender<RobotRequest>,
    replies: Receiver<RobotReply>,
}

/// The queues between a link and its stage, for the runtime to connect.
#[derive(Debug)]
pub struct RobotQueues {
    /// The stage's input.
    pub requests: Receiver<RobotRequest>,
    /// The stage's output.
    pub replies: Sender<RobotReply>,
}

/// `robot` as a stage, the link that calls it, and the queues between them.
pub fn robot_stage<R: Robot + 'static>(robot: R) -> (RobotLink, RobotStage<R>, RobotQueues) {
    let (request_tx, request_rx) = queue("decision->robot", 1);
    let (reply_tx, reply_rx) = queue("robot->decision", 1);
    let link = RobotLink {
        name: robot.name(),
        requests: request_tx,
        replies: reply_rx,
    };
    let queues = RobotQueues {
        requests: request_rx,
        replies: reply_tx,
    };
    (link, RobotStage { robot }, queues)
}

impl RobotLink {
    fn call(&mut self, request: RobotRequest) -> RobotReply {
        let gone = || Error::Robot("the robot stage has stopped".into());
        if self.requests.push_wait(request) == Pushed::Closed {
            return Err(gone());
        }
        self.replies.recv().map_err(|_| gone())?
    }
}

impl Robot for RobotLink {
    fn name(&self) -> String {
        self.name.clone()
    }

    fn command(&mut self, command: &RobotCommand, now_s: f64) -> Result<()> {
        self.call(RobotRequest::Command(command.clone(), now_s))
            .map(|_| ())
    }

    fn update(&mut self, now_s: f64) -> Result<RobotState> {
        self.call(RobotRequest::Update(now_s))?.ok_or_else(|| {
            Error::Robot("the robot stage answered an update without a state".into())
        })
    }

    fn stop(&mut self, now_s: f64) -> Result<()> {
        self.call(RobotRequest::Stop(now_s)).map(|_| ())
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::robot::sim::{SimRobot, SimRobotLimits};

    /// Through the stage (run here by hand, as the runtime's helper does), the robot gives
    /// the same states as called directly, and its errors come back.
    #[test]
    fn the_stage_answers_as_the_robot_would() {
        let limits = SimRobotLimits::default();
        let mut direct = SimRobot::new([0.0, 0.0, 1.0], limits).unwrap();
        let (mut link, mut stage, q) = robot_stage(SimRobot::new([0.0, 0.0, 1.0], limits).unwrap());
        let server = std::thread::spawn(move || {
            while let Ok(r) = q.requests.recv() {
                if let Some(reply) = stage.handle(r).unwrap()
                    && q.replies.push_wait(reply) == Pushed::Closed
                {
                    break;
                }
            }
        });
        assert_eq!(link.name(), "simulated UR16e");
        let cmd = RobotCommand::Step {
            name: "MoveToParcel".into(),
            target_m: Some([0.5, 0.3, 0.8]),
            parcel_weight_kg: None,
        };
        direct.command(&cmd, 0.0).unwrap();
        link.command(&cmd, 0.0).unwrap();
        for k in 1..100 {
            let t = f64::from(k) * 0.02;
            assert_eq!(direct.update(t).unwrap(), link.update(t).unwrap());
        }
        direct.stop(2.0).unwrap();
        link.stop(2.0).unwrap();
        assert_eq!(direct.update(2.1).unwrap(), link.update(2.1).unwrap());
        assert!(link.update(f64::NAN).is_err());
        drop(link);
        server.join().unwrap();
    }
}
