//! A robot driver of one's own, through the `Robot` seam: a driver that logs every command
//! and finishes each step 1.5 s after it starts, run on the simulated workcell (the paper's
//! scenario) instead of the simulated UR16e.
//!
//! ```sh
//! cargo run -p hrc-examples --example custom_robot -- 120
//! ```
#![allow(clippy::print_stdout)]

use std::sync::{Arc, Mutex};

use hrc_pipeline::config::{Config, RunMode, SourceConfig};
use hrc_pipeline::control::Control;
use hrc_pipeline::launch::Simulation;
use hrc_pipeline::robot::{Robot, RobotCommand, RobotState};

/// How long each step takes, seconds.
const STEP_S: f64 = 1.5;

/// Logs commands; a step is done `STEP_S` after it starts.
struct LoggingRobot {
    log: Arc<Mutex<Vec<String>>>,
    home_m: [f64; 3],
    running: Option<(String, f64)>,
    feedback: Option<String>,
    stopped: bool,
}

impl Robot for LoggingRobot {
    fn name(&self) -> String {
        "logging robot".into()
    }

    fn command(&mut self, command: &RobotCommand, now_s: f64) -> hrc_pipeline::Result<()> {
        let line = match command {
            RobotCommand::Step {
                name,
                target_m,
                parcel_weight_kg,
            } => {
                self.running = Some((name.clone(), now_s));
                self.stopped = false;
                format!("{now_s:8.2} s  {name} to {target_m:?}, parcel {parcel_weight_kg:?} kg")
            }
            RobotCommand::Stop => {
                self.running = None;
                self.stopped = true;
                format!("{now_s:8.2} s  Stop")
            }
        };
        self.log
            .lock()
            .map_err(|_| hrc_pipeline::Error::Robot("the log is poisoned".into()))?
            .push(line);
        Ok(())
    }

    fn update(&mut self, now_s: f64) -> hrc_pipeline::Result<RobotState> {
        if let Some((name, started_s)) = &self.running
            && now_s - started_s >= STEP_S
        {
            self.feedback = Some(format!("{name}:done"));
            self.running = None;
        }
        Ok(RobotState {
            tool_m: self.home_m,
            running: self.running.as_ref().map(|(n, _)| n.clone()),
            feedback: self.feedback.clone(),
            stopped: self.stopped,
        })
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let seconds: f64 = match std::env::args().nth(1) {
        Some(s) => s.parse().map_err(|e| format!("seconds '{s}': {e}"))?,
        None => 120.0,
    };
    let mut config = Config {
        source: SourceConfig::sim("paper", 1, Some(seconds)),
        ..Config::default()
    };
    config.run.mode = RunMode::Fast;
    config.run.out = std::env::temp_dir().join("hrc-example-custom-robot");
    let simulation = Simulation::new(&config.validate()?)?;
    let log = Arc::new(Mutex::new(Vec::new()));
    let robot = LoggingRobot {
        log: Arc::clone(&log),
        home_m: simulation.setup.home_m,
        running: None,
        feedback: None,
        stopped: false,
    };
    let outcome = simulation.run(robot, Arc::new(Control::default()))?;
    let log = log.lock().map_err(|_| "the log is poisoned")?;
    println!("{} commands:", log.len());
    for line in log.iter() {
        println!("{line}");
    }
    let s = &outcome.summary;
    println!(
        "{} risky situations, {} answered by the robot; report: {}",
        s.decision.risky_situations,
        s.decision.responses,
        outcome.report_dir.display()
    );
    Ok(())
}
