//! The running pipeline: each stage in its own thread, bounded queues between them, capture
//! timestamps on every message, fault handling, and the report.
//!
//! ```text
//! camera ─► [camera queue, drop-oldest] ─► perception ─┬─► tracking ───┐
//!                                                      ├─► volumetric ─┴─► grasp ─► OWAS ─┐
//!                                                      └─► action ───────────────────────┴─► decision (BT + robot)
//! ```
//!
//! Only the camera queue drops (its oldest frame, counted); the queues behind it wait, so
//! every frame perception takes reaches every stage and the joins pair messages of the same
//! frame. A stage that fails records its error and returns; its queues close, the others
//! drain and stop, and the report is written with the error. Setting the stop flag (Ctrl-C)
//! ends the source; the stages drain and the report is written.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::thread;
use std::time::{Duration, Instant};

use nalgebra::Isometry3;
use serde::Serialize;
use serde_json::json;

use hrc_owas::{Keypoint, RiskSignal};
use hrc_perception::skeleton_action::SkeletonAction;
use hrc_ukf::tracker::BodyEstimate;
use hrc_volumetric::Intrinsics;

use crate::config::{Config, RunMode};
use crate::decision::{DecisionInput, DecisionStage};
use crate::error::{Error, Result};
use crate::frame::{Clock, DepthFrame, FrameSource};
use crate::metrics::{
    ActionMetrics, GraspMetrics, LatencyStats, Metrics, OwasMetrics, TrialOutcome,
    VolumetricMetrics,
};
use crate::observation::{Observation, Perception, SimulatedPerception};
use crate::queue::{Pushed, QueueStats, RecvError, Sender, queue};
use crate::robot::{Robot, RobotCommand, SimRobot};
use crate::scenario::Scenario;
use crate::sim::{ParcelTruth, Truth, Workcell};
use crate::stages::{
    ActionStage, GraspOutput, GraspStage, JointGapFiller, OwasOutput, OwasStage, TrackingStage,
    VolumetricOutput, VolumetricStage, layout_len,
};

/// A perceived frame, shared by the stages behind perception.
#[derive(Debug)]
struct Perceived {
    index: u64,
    capture_ns: u64,
    timestamp_s: f64,
    obs: Observation,
    depth: Option<Arc<DepthFrame>>,
    intrinsics: Intrinsics,
    world_from_camera: Isometry3<f64>,
    truth: Option<Box<Truth>>,
}

struct TrackMsg {
    p: Arc<Perceived>,
    bodies: [Option<BodyEstimate>; 3],
}

struct VolMsg {
    index: u64,
    out: VolumetricOutput,
}

struct GraspMsg {
    p: Arc<Perceived>,
    bodies: [Option<BodyEstimate>; 3],
    grasp: GraspOutput,
    vol: VolumetricOutput,
}

struct OwasMsg {
    g: GraspMsg,
    owas: OwasOutput,
    done_ns: u64,
}

struct ActionMsg {
    index: u64,
    action: Option<SkeletonAction>,
}

/// Controls a run from outside: the stop flag (Ctrl-C) and progress counters.
#[derive(Debug, Default)]
pub struct Control {
    /// Set to end the run (the report is still written).
    pub stop: AtomicBool,
    /// Frames captured so far.
    pub captured: AtomicU64,
    /// Frames assessed so far.
    pub assessed: AtomicU64,
}

/// Counters of the decision stage.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct DecisionStats {
    /// Ticks.
    pub ticks: u64,
    /// Commands sent to the robot.
    pub commands: u64,
    /// Stops (halted actions, stale input).
    pub stops: u64,
    /// Stale-input stops.
    pub stale_stops: u64,
    /// Risky situations (the fatigue level crossing the threshold).
    pub risky_situations: u64,
    /// Risky situations the robot answered with a command on the same tick.
    pub responses: u64,
    /// Risky situations left to the human: parcel over the weight limit or unmeasured.
    pub left_weight: u64,
    /// ... the operator still handling a parcel.
    pub left_human_busy: u64,
    /// ... the robot already running a step.
    pub left_robot_busy: u64,
    /// ... someone within the safety distance, or another reason.
    pub left_other: u64,
}

/// The paper's figures next to ours.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PaperFigures {
    /// Pose update rate, Hz (paper 14.99).
    pub update_rate_hz: f64,
    /// Mean pose monitoring latency, s (paper 0.57).
    pub pose_latency_mean_s: f64,
    /// Mean response time, s (paper 0.07).
    pub response_mean_s: f64,
    /// Grasp-intention accuracy, % (paper 92.5).
    pub grasp_accuracy_pct: f64,
    /// Volumetric weight mean error, % (paper 17.58).
    pub volumetric_error_pct: f64,
    /// Action accuracy on clips, % (paper 95.83).
    pub action_accuracy_pct: f64,
    /// OWAS class shares 1-4, % (paper 12.8 / 84.6 / 0 / 2.6).
    pub owas_class_share_pct: [f64; 4],
}

/// `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Source name (scenario).
    pub source: String,
    /// Seed.
    pub seed: u64,
    /// `realtime` or `fast`.
    pub mode: RunMode,
    /// The perception's and the robot's names.
    pub perception: String,
    /// The robot driver.
    pub robot: String,
    /// The tree.
    pub tree: String,
    /// Frames the camera delivered.
    pub frames_captured: u64,
    /// Frames the camera queue dropped.
    pub frames_dropped: u64,
    /// Frames assessed end to end.
    pub frames_assessed: u64,
    /// Sensor time covered, seconds.
    pub sensor_span_s: f64,
    /// Wall time of the run, seconds.
    pub wall_s: f64,
    /// Frames assessed per wall second.
    pub throughput_fps: f64,
    /// Assessed frames per sensor second (the paper's pose update rate).
    pub update_rate_hz: f64,
    /// Capture -> OWAS result.
    pub pose_latency: LatencyStats,
    /// Risky assessment -> robot command.
    pub response: LatencyStats,
    /// Capture of the risky frame -> robot command.
    pub capture_to_command: LatencyStats,
    /// OWAS against the truth.
    pub owas: OwasMetrics,
    /// The OWAS session summary.
    pub owas_session: hrc_owas::SessionSummary,
    /// Grasp intention.
    pub grasp: GraspMetrics,
    /// Volumetric weight.
    pub volumetric: VolumetricMetrics,
    /// Actions.
    pub action: ActionMetrics,
    /// Decision counters.
    pub decision: DecisionStats,
    /// The paper's figures, ours.
    pub paper: PaperFigures,
    /// Queue counters.
    pub queues: Vec<QueueStats>,
    /// Tracker restarts (new parcels).
    pub tracker_resets: u64,
    /// The error that ended the run, if one did.
    pub error: Option<String>,
    /// Whether the run was interrupted (Ctrl-C).
    pub interrupted: bool,
}

/// The result of a run.
#[derive(Debug)]
pub struct Outcome {
    /// The summary (also in `summary.json`).
    pub summary: Summary,
    /// The trials' outcomes.
    pub trials: Vec<TrialOutcome>,
    /// Where the report is.
    pub report_dir: PathBuf,
    /// The report's files.
    pub files: Vec<PathBuf>,
}

struct Failure(Mutex<Option<Error>>);

impl Failure {
    fn set(&self, e: Error, control: &Control) {
        let mut slot = self
            .0
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        if slot.is_none() {
            *slot = Some(e);
        }
        control.stop.store(true, Ordering::SeqCst);
    }

    fn take(&self) -> Option<Error> {
        self.0
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .take()
    }
}

fn send<T>(tx: &Sender<T>, item: T) -> bool {
    tx.push_wait(item) != Pushed::Closed
}

/// Runs what `config` describes: the simulated workcell (`source.kind = "sim"`) or a
/// recording with the ONNX models (`"recording"`, feature `onnx`).
pub fn run_configured(config: &Config, control: Arc<Control>) -> Result<Outcome> {
    config.validate()?;
    match config.source.kind.as_str() {
        #[cfg(feature = "onnx")]
        "recording" => crate::models::run_recording(config, control),
        "sim" => run_simulated(config, control),
        other => Err(Error::Config {
            name: "source.kind".into(),
            message: format!(
                "'{other}' cannot run in this build (sim, or recording with --features onnx)"
            ),
        }),
    }
}

/// The number of frames the configured source will deliver, when known in advance (for a
/// progress bar).
pub fn expected_frames(config: &Config) -> Result<Option<u64>> {
    match config.source.kind.as_str() {
        "sim" => {
            let scenario = Scenario::load(&config.source.scenario)?;
            let mut cell = Workcell::new(scenario, config.source.seed, hrc_owas::Layout::Coco17)?;
            if let Some(s) = config.source.seconds {
                cell = cell.with_duration(s);
            }
            Ok(Some(cell.frame_count()))
        }
        "recording" => match &config.source.path {
            Some(dir) => {
                let mut r = crate::recording::RecordingSource::open(dir)?;
                if let Some(s) = config.source.seconds {
                    r = r.with_duration(s);
                }
                Ok(Some(r.len() as u64))
            }
            None => Ok(None),
        },
        _ => Ok(None),
    }
}

/// Runs the simulated workcell described by `config` (scenario, seed, seconds) with the
/// simulated perception and robot.
pub fn run_simulated(config: &Config, control: Arc<Control>) -> Result<Outcome> {
    config.validate()?;
    if config.source.kind != "sim" {
        return Err(Error::Config {
            name: "source.kind".into(),
            message: format!(
                "'{}': run_simulated runs the simulated workcell ('sim')",
                config.source.kind
            ),
        });
    }
    let scenario = Scenario::load(&config.source.scenario)?;
    let layout = match config.source.layout.as_str() {
        "mediapipe33" => hrc_owas::Layout::MediaPipe33,
        "body25" => hrc_owas::Layout::Body25,
        _ => hrc_owas::Layout::Coco17,
    };
    let mut cell = Workcell::new(scenario.clone(), config.source.seed, layout)?;
    if let Some(s) = config.source.seconds {
        cell = cell.with_duration(s);
    }
    let home = config.robot.home_m.unwrap_or(scenario.robot.home_m);
    let container = config
        .robot
        .container_m
        .unwrap_or(scenario.robot.container_m);
    let limits = config.robot.limits;
    let robot = SimRobot::new(home, limits)?;
    let parcels = cell.parcels();
    let timeline = cell.timeline_s();
    let weight_limit = config.decision.weight_limit_kg.unwrap_or(limits.payload_kg);
    run(
        cell,
        SimulatedPerception,
        robot,
        RunSetup {
            config: config.clone(),
            seed: config.source.seed,
            parcels,
            timeline_s: timeline,
            home_m: home,
            container_m: container,
            weight_limit_kg: weight_limit,
        },
        control,
    )
}

/// What [`run`] needs besides the source, perception and robot.
#[derive(Debug, Clone)]
pub struct RunSetup {
    /// The configuration.
    pub config: Config,
    /// Seed (for the report).
    pub seed: u64,
    /// Ground-truth parcels of one timeline pass (empty for real sources).
    pub parcels: Vec<ParcelTruth>,
    /// Length of one timeline pass, seconds (0 for real sources).
    pub timeline_s: f64,
    /// The robot's home.
    pub home_m: [f64; 3],
    /// The container.
    pub container_m: [f64; 3],
    /// The tree's weight limit, kg.
    pub weight_limit_kg: f64,
}

fn spawn<T: Send + 'static>(
    name: &str,
    failure: &Arc<Failure>,
    control: &Arc<Control>,
    body: impl FnOnce() -> Result<T> + Send + 'static,
) -> Result<thread::JoinHandle<Option<T>>> {
    let failure = Arc::clone(failure);
    let control = Arc::clone(control);
    thread::Builder::new()
        .name(format!("hrc-{name}"))
        .spawn(move || match body() {
            Ok(v) => Some(v),
            Err(e) => {
                failure.set(e, &control);
                None
            }
        })
        .map_err(|e| Error::io(format!("thread {name}"), e))
}

fn join<T>(
    stage: &'static str,
    h: thread::JoinHandle<Option<T>>,
    failure: &Failure,
    control: &Control,
) -> Option<T> {
    match h.join() {
        Ok(v) => v,
        Err(_) => {
            failure.set(
                Error::Stage {
                    stage,
                    message: "the thread panicked".into(),
                },
                control,
            );
            None
        }
    }
}

fn joints(obs: &Observation) -> Vec<[f64; 3]> {
    obs.skeleton
        .as_ref()
        .map(|s| {
            s.iter()
                .filter_map(|k: &Keypoint| k.valid_position(0.3))
                .collect()
        })
        .unwrap_or_default()
}

/// Writes events as JSON lines from a thread of its own, so a slow disk never holds up the
/// decision stage (the channel is unbounded: a stall costs memory, not latency).
struct Events {
    tx: Option<std::sync::mpsc::Sender<serde_json::Value>>,
    writer: Option<thread::JoinHandle<Result<()>>>,
    path: PathBuf,
}

impl Events {
    fn create(dir: &Path) -> Result<Self> {
        let path = dir.join("events.jsonl");
        let f = File::create(&path).map_err(|e| Error::io(&path, e))?;
        let (tx, rx) = std::sync::mpsc::channel::<serde_json::Value>();
        let p = path.clone();
        let writer = thread::Builder::new()
            .name("hrc-events".into())
            .spawn(move || -> Result<()> {
                let mut out = BufWriter::new(f);
                for v in rx {
                    serde_json::to_writer(&mut out, &v).map_err(|e| Error::Json {
                        what: p.display().to_string(),
                        source: e,
                    })?;
                    out.write_all(b"\n").map_err(|e| Error::io(&p, e))?;
                }
                out.flush().map_err(|e| Error::io(&p, e))
            })
            .map_err(|e| Error::io("thread events", e))?;
        Ok(Self {
            tx: Some(tx),
            writer: Some(writer),
            path,
        })
    }

    fn write(&mut self, v: serde_json::Value) -> Result<()> {
        let sent = self.tx.as_ref().is_some_and(|tx| tx.send(v).is_ok());
        if sent {
            Ok(())
        } else {
            // The writer stopped: its error says why.
            self.finish()
        }
    }

    /// Closes the channel and waits for the writer.
    fn finish(&mut self) -> Result<()> {
        self.tx = None;
        match self.writer.take().map(thread::JoinHandle::join) {
            Some(Ok(r)) => r,
            Some(Err(_)) => Err(Error::Stage {
                stage: "events",
                message: format!("the writer of {} panicked", self.path.display()),
            }),
            None => Err(Error::Stage {
                stage: "events",
                message: format!("{} is already closed", self.path.display()),
            }),
        }
    }
}

/// Runs a pipeline on any source, perception and robot, writing the report into
/// `setup.config.run.out`.
pub fn run<S, P, R>(
    mut source: S,
    mut perception: P,
    robot: R,
    setup: RunSetup,
    control: Arc<Control>,
) -> Result<Outcome>
where
    S: FrameSource + 'static,
    P: Perception + 'static,
    R: Robot + 'static,
{
    let config = setup.config.clone();
    let out_dir = config.run.out.clone();
    std::fs::create_dir_all(&out_dir).map_err(|e| Error::io(&out_dir, e))?;
    let mut events = Events::create(&out_dir)?;
    let source_name = source.name();
    let perception_name = perception.name();
    let robot_name = robot.name();
    let rate_hz = source.rate_hz();
    // The robot stage: the robot in its own thread, answering the decision stage.
    let robot = crate::robot::RobotThread::spawn(robot)?;
    let clock = Clock::start();
    let wall0 = Instant::now();
    let failure = Arc::new(Failure(Mutex::new(None)));
    let mode = config.run.mode;
    let cap = config.run.stage_queue;

    let (cam_tx, cam_rx) = queue("camera", config.run.camera_queue);
    let (trk_tx, trk_rx) = queue::<Arc<Perceived>>("perception->tracking", cap);
    let (vol_tx, vol_rx) = queue::<Arc<Perceived>>("perception->volumetric", cap);
    let (act_tx, act_rx) = queue::<Arc<Perceived>>("perception->action", cap);
    let (trk_out_tx, trk_out_rx) = queue::<TrackMsg>("tracking->grasp", cap);
    let (vol_out_tx, vol_out_rx) = queue::<VolMsg>("volumetric->grasp", cap);
    let (grasp_tx, grasp_rx) = queue::<GraspMsg>("grasp->owas", cap);
    let (owas_tx, owas_rx) = queue::<OwasMsg>("owas->decision", cap);
    let (action_tx, action_rx) = queue::<ActionMsg>("action->decision", cap);
    let probes: Vec<Box<dyn Fn() -> QueueStats + Send>> = vec![
        Box::new(cam_rx.probe()),
        Box::new(trk_rx.probe()),
        Box::new(vol_rx.probe()),
        Box::new(act_rx.probe()),
        Box::new(trk_out_rx.probe()),
        Box::new(vol_out_rx.probe()),
        Box::new(grasp_rx.probe()),
        Box::new(owas_rx.probe()),
        Box::new(action_rx.probe()),
    ];

    // Camera.
    let cam_control = Arc::clone(&control);
    let cam = spawn("camera", &failure, &control, move || {
        let t0 = Instant::now();
        let mut first_s: Option<f64> = None;
        while !cam_control.stop.load(Ordering::SeqCst) {
            if mode == RunMode::Realtime
                && let Some(t) = source.next_timestamp_s()
            {
                let f = *first_s.get_or_insert(t);
                let due = t0 + Duration::from_secs_f64((t - f).max(0.0));
                let now = Instant::now();
                if due > now {
                    thread::sleep(due - now);
                }
            }
            let Some(frame) = source.next_frame(&clock)? else {
                break;
            };
            cam_control.captured.fetch_add(1, Ordering::Relaxed);
            let pushed = match mode {
                RunMode::Realtime => cam_tx.push(frame),
                RunMode::Fast => cam_tx.push_wait(frame),
            };
            if pushed == Pushed::Closed {
                break;
            }
        }
        Ok(())
    })?;

    // Perception.
    let gap_s = config.skeleton.max_gap_s;
    let min_conf = config.owas.posture.min_joint_confidence;
    let per = spawn("perception", &failure, &control, move || {
        let mut filler = JointGapFiller::new(gap_s);
        while let Ok(frame) = cam_rx.recv() {
            let mut obs = perception.perceive(&frame)?;
            let n = layout_len(obs.layout);
            filler.fill(frame.timestamp_s, &mut obs.skeleton, n, min_conf);
            let p = Arc::new(Perceived {
                index: frame.index,
                capture_ns: frame.capture_ns,
                timestamp_s: frame.timestamp_s,
                obs,
                depth: frame.depth.clone(),
                intrinsics: frame.intrinsics,
                world_from_camera: frame.world_from_camera,
                truth: frame.truth,
            });
            if !(send(&trk_tx, Arc::clone(&p)) && send(&vol_tx, Arc::clone(&p)) && send(&act_tx, p))
            {
                break;
            }
        }
        Ok(())
    })?;

    // Tracking.
    let tracking_cfg = config.tracking.clone();
    let trk = spawn("tracking", &failure, &control, move || {
        let mut stage = TrackingStage::new(&tracking_cfg)?;
        while let Ok(p) = trk_rx.recv() {
            let bodies = stage.step(p.timestamp_s, &p.obs)?;
            if !send(&trk_out_tx, TrackMsg { p, bodies }) {
                break;
            }
        }
        Ok(stage.resets())
    })?;

    // Volumetric.
    let vol_cfg = config.volumetric;
    let vol = spawn("volumetric", &failure, &control, move || {
        let mut stage = VolumetricStage::new(&vol_cfg)?;
        while let Ok(p) = vol_rx.recv() {
            let out = stage.step(
                p.timestamp_s,
                &p.obs,
                p.depth.as_deref(),
                &p.intrinsics,
                &p.world_from_camera,
            )?;
            if !send(
                &vol_out_tx,
                VolMsg {
                    index: p.index,
                    out,
                },
            ) {
                break;
            }
        }
        Ok(())
    })?;

    // Grasp intention (joins tracking and volumetric).
    let grasp_cfg = config.grasp;
    let grs = spawn("grasp", &failure, &control, move || {
        let mut stage = GraspStage::new(&grasp_cfg);
        while let (Ok(t), Ok(v)) = (trk_out_rx.recv(), vol_out_rx.recv()) {
            if t.p.index != v.index {
                return Err(Error::Stage {
                    stage: "grasp",
                    message: format!(
                        "frames out of step: tracking {} vs volumetric {}",
                        t.p.index, v.index
                    ),
                });
            }
            let grasp = stage.step(t.p.timestamp_s, &t.bodies, &v.out.known);
            if !send(
                &grasp_tx,
                GraspMsg {
                    p: t.p,
                    bodies: t.bodies,
                    grasp,
                    vol: v.out,
                },
            ) {
                break;
            }
        }
        Ok(())
    })?;

    // OWAS.
    let owas_cfg = config.owas;
    let fatigue = config.fatigue;
    let owas_clock = clock;
    let ows = spawn("owas", &failure, &control, move || {
        let mut stage: Option<OwasStage> = None;
        while let Ok(g) = grasp_rx.recv() {
            let st = match &mut stage {
                Some(s) => s,
                None => stage.insert(OwasStage::new(owas_cfg, fatigue, g.p.obs.layout)?),
            };
            let load = if g.grasp.holding {
                g.grasp.target.as_ref().map(|t| t.estimate.weight_kg)
            } else {
                None
            };
            let owas = st.step(g.p.timestamp_s, g.p.obs.skeleton.as_deref(), load)?;
            let done_ns = owas_clock.now_ns();
            if !send(&owas_tx, OwasMsg { g, owas, done_ns }) {
                break;
            }
        }
        Ok(stage.map(|s| s.summary()))
    })?;

    // Action.
    let act = spawn("action", &failure, &control, move || {
        let mut stage: Option<ActionStage> = None;
        while let Ok(p) = act_rx.recv() {
            let st = match &mut stage {
                Some(s) => s,
                None => stage.insert(ActionStage::new(p.obs.layout)?),
            };
            let action = st.step(p.timestamp_s, &p.obs)?;
            if !send(
                &action_tx,
                ActionMsg {
                    index: p.index,
                    action,
                },
            ) {
                break;
            }
        }
        Ok(())
    })?;

    // Decision (the tree and the robot live in this thread).
    let dec_control = Arc::clone(&control);
    let dec_setup = setup.clone();
    let dec_clock = clock;
    let dec = spawn("decision", &failure, &control, move || {
        let cfg = &dec_setup.config;
        let mut stage = DecisionStage::new(
            &cfg.decision,
            cfg.fatigue.threshold,
            dec_setup.weight_limit_kg,
            dec_setup.home_m,
            dec_setup.container_m,
            robot,
        )?;
        let mut metrics = Metrics::new(
            dec_setup.parcels.clone(),
            dec_setup.timeline_s,
            dec_setup.config.volumetric.factor_cm3_per_kg,
        );
        let mut stats = DecisionStats::default();
        let tick_dt = 1.0 / cfg.decision.tick_hz;
        let stale_after = cfg.decision.stale_after_s;
        let mut next_tick_s: Option<f64> = None;
        let mut last_assessed: Option<(f64, Instant)> = None;
        let mut stale = false;
        let mut next_wall_tick = Instant::now() + Duration::from_secs_f64(tick_dt);
        let mut result: Result<()> = Ok(());
        let on_tick = |stage: &mut DecisionStage<crate::robot::RobotThread>,
                       now_s: f64,
                       stale: &mut bool,
                       last: Option<f64>,
                       stats: &mut DecisionStats,
                       events: &mut Events|
         -> Result<()> {
            if let Some(last) = last
                && now_s - last > stale_after
            {
                if !*stale {
                    *stale = true;
                    stage.stop(now_s)?;
                    stats.stops += 1;
                    stats.stale_stops += 1;
                    events.write(json!({"type": "stale", "t_s": now_s, "since_s": last}))?;
                }
                return Ok(());
            }
            let r = stage.tick(now_s)?;
            if r.status_changed {
                events.write(json!({"type": "bt", "t_s": now_s, "status": format!("{:?}", r.status), "tick": "fixed"}))?;
            }
            if let Some(cmd) = &r.command {
                if *cmd == RobotCommand::Stop {
                    stats.stops += 1;
                }
                events.write(
                    json!({"type": "robot", "t_s": now_s, "command": cmd, "tick": "fixed"}),
                )?;
            }
            Ok(())
        };
        loop {
            // Fixed-rate ticks in real time while waiting.
            let owas = if mode == RunMode::Realtime {
                match owas_rx.recv_deadline(Some(next_wall_tick)) {
                    Ok(m) => m,
                    Err(RecvError::Timeout) => {
                        // The next grid point; after a stall, one period from now (no
                        // burst of catch-up ticks).
                        let period = Duration::from_secs_f64(tick_dt);
                        next_wall_tick += period;
                        let now = Instant::now();
                        if next_wall_tick < now {
                            next_wall_tick = now + period;
                        }
                        if let Some((t, at)) = last_assessed {
                            let now_s = t + at.elapsed().as_secs_f64();
                            if let Err(e) = on_tick(
                                &mut stage,
                                now_s,
                                &mut stale,
                                Some(t),
                                &mut stats,
                                &mut events,
                            ) {
                                result = Err(e);
                                break;
                            }
                        }
                        continue;
                    }
                    Err(RecvError::Closed) => break,
                }
            } else {
                match owas_rx.recv() {
                    Ok(m) => m,
                    Err(_) => break,
                }
            };
            let Ok(action) = action_rx.recv() else {
                break;
            };
            let p = Arc::clone(&owas.g.p);
            if action.index != p.index {
                result = Err(Error::Stage {
                    stage: "decision",
                    message: format!(
                        "frames out of step: owas {} vs action {}",
                        p.index, action.index
                    ),
                });
                break;
            }
            let t = p.timestamp_s;
            // Simulated-time fixed-rate ticks up to this frame.
            if mode == RunMode::Fast {
                let mut nt = next_tick_s.unwrap_or(t);
                while nt < t {
                    if let Err(e) = on_tick(
                        &mut stage,
                        nt,
                        &mut stale,
                        last_assessed.map(|l| l.0),
                        &mut stats,
                        &mut events,
                    ) {
                        result = Err(e);
                        break;
                    }
                    nt += tick_dt;
                }
                if result.is_err() {
                    break;
                }
                next_tick_s = Some(nt.max(t + tick_dt));
            }
            if stale {
                stale = false;
                events.write(json!({"type": "resumed", "t_s": t}))?;
            }
            last_assessed = Some((t, Instant::now()));
            let latency_ns = owas.done_ns.saturating_sub(p.capture_ns);
            let a = &owas.owas.assessment;
            events.write(json!({
                "type": "owas",
                "t_s": t,
                "frame": p.index,
                "capture_ns": p.capture_ns,
                "latency_ms": latency_ns as f64 / 1e6,
                "code": a.estimate.code().map(|c| c.to_string()),
                "category": a.category.map(|c| c.code()),
                "smoothed": a.smoothed.map(|c| c.code()),
                "fatigue_level": owas.owas.fatigue_level,
                "action": action.action.map(SkeletonAction::label),
                "truth_category": p.truth.as_ref().map(|t| t.category.code()),
                "truth_action": p.truth.as_ref().and_then(|t| t.action).map(crate::sim::Action::label),
            }))?;
            if let Some(r) = &a.risk {
                let v = match r {
                    RiskSignal::Started { start_s, peak } => {
                        json!({"type": "risk", "t_s": t, "event": "started", "start_s": start_s, "peak": peak.code()})
                    }
                    RiskSignal::Ended(e) => {
                        json!({"type": "risk", "t_s": t, "event": "ended", "start_s": e.start_s, "end_s": e.end_s, "peak": e.peak.code()})
                    }
                };
                events.write(v)?;
            }
            if owas.g.grasp.intention_started {
                events.write(json!({"type": "grasp_intention", "t_s": t, "distance_m": owas.g.grasp.distance_m}))?;
            }
            for m in &owas.g.vol.measured {
                let err = metrics.volumetric(m);
                events.write(
                    json!({"type": "volumetric", "t_s": t, "parcel": m, "error_pct": err}),
                )?;
            }
            for f in &owas.g.vol.failed {
                metrics.volumetric_failed();
                events.write(json!({"type": "volumetric_failed", "t_s": t, "error": f}))?;
            }
            metrics.frame(
                t,
                latency_ns,
                &owas.owas,
                action.action,
                owas.g.grasp.intention_started,
                p.truth.as_deref(),
            );
            let risky_rising = owas.owas.risk_rising;
            let running_before = stage.robot_running();
            let input = DecisionInput {
                timestamp_s: t,
                owas: owas.owas.clone(),
                action: action.action,
                grasp: owas.g.grasp.clone(),
                bodies: owas.g.bodies,
                joints_m: joints(&p.obs),
            };
            let weight_known = input
                .grasp
                .target
                .as_ref()
                .is_some_and(|x| x.estimate.weight_kg <= dec_setup.weight_limit_kg);
            let holding = input.grasp.holding
                || matches!(
                    input.action,
                    Some(SkeletonAction::Carrying | SkeletonAction::Repositioning)
                );
            let r = stage.assess(input)?;
            if r.status_changed {
                events.write(json!({"type": "bt", "t_s": t, "status": format!("{:?}", r.status), "tick": "assessment"}))?;
            }
            let sent_ns = dec_clock.now_ns();
            dec_control.assessed.fetch_add(1, Ordering::Relaxed);
            if let Some(cmd) = &r.command {
                if *cmd == RobotCommand::Stop {
                    stats.stops += 1;
                }
                events.write(json!({"type": "robot", "t_s": t, "command": cmd, "tick": "assessment", "status": format!("{:?}", r.status)}))?;
            }
            if risky_rising {
                stats.risky_situations += 1;
                match &r.command {
                    Some(RobotCommand::Step { .. }) => {
                        stats.responses += 1;
                        let response_ns = sent_ns.saturating_sub(owas.done_ns);
                        let e2e_ns = sent_ns.saturating_sub(p.capture_ns);
                        metrics.response(t, response_ns, e2e_ns);
                        events.write(json!({"type": "response", "t_s": t, "response_ms": response_ns as f64 / 1e6, "capture_to_command_ms": e2e_ns as f64 / 1e6, "command": r.command}))?;
                    }
                    _ => {
                        let why = if running_before {
                            stats.left_robot_busy += 1;
                            "robot busy"
                        } else if holding {
                            stats.left_human_busy += 1;
                            "operator handling a parcel"
                        } else if !weight_known {
                            stats.left_weight += 1;
                            "parcel over the weight limit or not measured"
                        } else {
                            stats.left_other += 1;
                            "safety distance or tree"
                        };
                        events.write(
                            json!({"type": "risk_left_to_human", "t_s": t, "reason": why}),
                        )?;
                    }
                }
            }
        }
        result?;
        metrics.finish();
        stats.ticks = stage.ticks();
        stats.commands = stage.commands();
        let end_s = last_assessed.map_or(0.0, |l| l.0);
        stage.stop(end_s)?;
        events.write(json!({"type": "end", "t_s": end_s}))?;
        events.finish()?;
        Ok((metrics, stats))
    })?;

    let _ = join("camera", cam, &failure, &control);
    let _ = join("perception", per, &failure, &control);
    let resets = join("tracking", trk, &failure, &control).unwrap_or(0);
    let _ = join("volumetric", vol, &failure, &control);
    let _ = join("grasp", grs, &failure, &control);
    let session = join("owas", ows, &failure, &control).flatten();
    let _ = join("action", act, &failure, &control);
    let decided = join("decision", dec, &failure, &control);
    let error = failure.take();
    let interrupted = error.is_none() && control.stop.load(Ordering::SeqCst);
    let wall_s = wall0.elapsed().as_secs_f64();
    let (mut metrics, stats) = decided.unwrap_or_else(|| {
        (
            Metrics::new(
                setup.parcels.clone(),
                setup.timeline_s,
                setup.config.volumetric.factor_cm3_per_kg,
            ),
            DecisionStats::default(),
        )
    });
    metrics.finish();
    let queues: Vec<QueueStats> = probes.iter().map(|f| f()).collect();
    let frames = metrics.frames();
    let span = metrics.span_s();
    let owas = metrics.owas();
    let grasp = metrics.grasp();
    let volm = metrics.volumetric_metrics();
    let action = metrics.action();
    let pose = metrics.pose_latency.stats();
    let response = metrics.response.stats();
    let summary = Summary {
        source: source_name,
        seed: setup.seed,
        mode,
        perception: perception_name,
        robot: robot_name,
        tree: config.decision.tree.clone(),
        frames_captured: control.captured.load(Ordering::Relaxed),
        frames_dropped: queues.first().map_or(0, |q| q.dropped),
        frames_assessed: frames,
        sensor_span_s: span,
        wall_s,
        throughput_fps: if wall_s > 0.0 {
            frames as f64 / wall_s
        } else {
            0.0
        },
        update_rate_hz: if span > 0.0 {
            (frames.saturating_sub(1)) as f64 / span
        } else {
            rate_hz
        },
        pose_latency: pose,
        response,
        capture_to_command: metrics.end_to_end.stats(),
        paper: PaperFigures {
            update_rate_hz: if span > 0.0 {
                (frames.saturating_sub(1)) as f64 / span
            } else {
                0.0
            },
            pose_latency_mean_s: pose.mean_ms / 1e3,
            response_mean_s: response.mean_ms / 1e3,
            grasp_accuracy_pct: grasp.accuracy * 100.0,
            volumetric_error_pct: volm.mean_error_pct,
            action_accuracy_pct: action.clip_accuracy * 100.0,
            owas_class_share_pct: owas.class_share.map(|s| s * 100.0),
        },
        owas,
        owas_session: session
            .unwrap_or_else(|| hrc_owas::stream::SummaryAccumulator::default().summary()),
        grasp,
        volumetric: volm,
        action,
        decision: stats,
        queues,
        tracker_resets: resets,
        error: error.as_ref().map(ToString::to_string),
        interrupted,
    };
    let files = crate::report::write(&out_dir, &summary, &metrics.plot_data(&summary.source))?;
    Ok(Outcome {
        summary,
        trials: metrics.trials().to_vec(),
        report_dir: out_dir,
        files,
    })
}
