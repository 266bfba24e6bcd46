//! The running pipeline: each stage in its own thread, bounded queues between them, capture
//! timestamps on every message, fault handling, and the report. This module owns how the
//! stages are wired; which source, perception and robot run is the caller's choice
//! ([`crate::launch`] makes it from a configuration).
//!
//! ```text
//! camera ─► [camera queue, drop-oldest] ─► perception ─┬─► tracking ───┐
//!                                                      ├─► volumetric ─┴─► grasp ─► OWAS ─┐
//!                                                      └─► action ───────────────────────┴─► decision ─► recorder
//! ```
//!
//! Every stage runs through one helper (`spawn_stage`): an inlet (a queue, or two queues
//! joined by frame), a [`Stage`] and an outlet (a queue, or several fed the same message).
//! Only the camera queue drops (its oldest frame, counted); the queues behind it wait, so
//! every frame perception takes reaches every stage and the joins pair messages of the same
//! frame. A stage that fails records its error and returns; its queues close, the others
//! drain and stop, and the report is written with the error. Setting the stop flag (Ctrl-C)
//! ends the source; the stages drain and the report is written.

use std::path::PathBuf;
use std::sync::atomic::Ordering;
use std::sync::{Arc, Mutex};
use std::thread;
use std::time::{Duration, Instant};

use hrc_owas::Layout;

use crate::config::{RunMode, ValidConfig};
pub use crate::control::Control;
use crate::error::{Error, Result};
use crate::frame::{Clock, Frame, FrameSource};
use crate::metrics::{RunFacts, Summary, TrialOutcome};
use crate::observation::Perception;
use crate::queue::{Pushed, QueueStats, Receiver, RecvError, Sender, queue};
use crate::recorder::Recorder;
use crate::report::PlotData;
use crate::robot::Robot;
use crate::stages::decision::{Decider, DecisionStage};
use crate::stages::{
    ActionStage, FrameIndexed, GraspStage, OwasStage, PerceptionStage, Stage, TrackingStage,
    VolumetricStage, robot_stage,
};
use crate::truth::TruthFeed;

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

/// What [`run`] needs besides the source, perception, robot and ground truth.
#[derive(Debug, Clone)]
pub struct RunSetup {
    /// The configuration.
    pub config: ValidConfig,
    /// The seed of a simulated source (for the report).
    pub seed: Option<u64>,
    /// The skeleton layout the perception delivers.
    pub layout: Layout,
    /// The robot's home.
    pub home_m: [f64; 3],
    /// The container.
    pub container_m: [f64; 3],
    /// The tree's weight limit, kg.
    pub weight_limit_kg: f64,
}

/// The first error of a run; setting it stops the run.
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

/// What a stage's input gave.
enum Received<T> {
    Item(T),
    Timeout,
    Closed,
}

/// Where a stage's messages come from.
trait Inlet: Send + 'static {
    type Item;

    /// The next message, waiting at most until `deadline`.
    fn recv(&mut self, deadline: Option<Instant>) -> Result<Received<Self::Item>>;
}

impl<T: Send + 'static> Inlet for Receiver<T> {
    type Item = T;

    fn recv(&mut self, deadline: Option<Instant>) -> Result<Received<T>> {
        Ok(match self.recv_deadline(deadline) {
            Ok(x) => Received::Item(x),
            Err(RecvError::Timeout) => Received::Timeout,
            Err(RecvError::Closed) => Received::Closed,
        })
    }
}

/// Two queues joined by frame: the deadline applies to the first, then the second's message
/// of the same frame is awaited (the queues behind perception lose nothing, so it comes).
struct Join<A, B> {
    stage: &'static str,
    names: (&'static str, &'static str),
    a: Receiver<A>,
    b: Receiver<B>,
}

impl<A, B> Inlet for Join<A, B>
where
    A: FrameIndexed + Send + 'static,
    B: FrameIndexed + Send + 'static,
{
    type Item = (A, B);

    fn recv(&mut self, deadline: Option<Instant>) -> Result<Received<(A, B)>> {
        let a = match self.a.recv_deadline(deadline) {
            Ok(a) => a,
            Err(RecvError::Timeout) => return Ok(Received::Timeout),
            Err(RecvError::Closed) => return Ok(Received::Closed),
        };
        let Ok(b) = self.b.recv() else {
            return Ok(Received::Closed);
        };
        if a.frame_index() != b.frame_index() {
            return Err(Error::Stage {
                stage: self.stage,
                message: format!(
                    "frames out of step: {} {} vs {} {}",
                    self.names.0,
                    a.frame_index(),
                    self.names.1,
                    b.frame_index()
                ),
            });
        }
        Ok(Received::Item((a, b)))
    }
}

/// The camera: frames from the source, paced at their sensor times in real time, until the
/// source ends or the stop flag is set.
struct Camera<S> {
    source: S,
    clock: Clock,
    mode: RunMode,
    control: Arc<Control>,
    started: Option<(Instant, f64)>,
}

impl<S: FrameSource + 'static> Inlet for Camera<S> {
    type Item = Frame;

    fn recv(&mut self, _deadline: Option<Instant>) -> Result<Received<Frame>> {
        if self.control.stop.load(Ordering::SeqCst) {
            return Ok(Received::Closed);
        }
        if self.mode == RunMode::Realtime
            && let Some(t) = self.source.next_timestamp_s()
        {
            let (t0, first_s) = *self.started.get_or_insert((Instant::now(), t));
            let due = t0 + Duration::from_secs_f64((t - first_s).max(0.0));
            let now = Instant::now();
            if due > now {
                thread::sleep(due - now);
            }
        }
        Ok(match self.source.next_frame(&self.clock)? {
            Some(frame) => {
                self.control.captured.fetch_add(1, Ordering::Relaxed);
                Received::Item(frame)
            }
            None => Received::Closed,
        })
    }
}

/// A stage that passes its input on (the camera's).
struct Pass<T>(std::marker::PhantomData<fn() -> T>);

impl<T: Send + 'static> Stage for Pass<T> {
    type In = T;
    type Out = T;

    fn handle(&mut self, input: T) -> Result<Option<T>> {
        Ok(Some(input))
    }
}

/// Where a stage's messages go; `false` when nobody listens any more.
trait Outlet<T>: Send + 'static {
    fn send(&self, item: T) -> bool;
}

impl<T: Send + 'static> Outlet<T> for Sender<T> {
    fn send(&self, item: T) -> bool {
        self.push_wait(item) != Pushed::Closed
    }
}

/// The camera queue: drop-oldest in real time, waiting in fast mode (nothing dropped).
struct CameraQueue {
    tx: Sender<Frame>,
    mode: RunMode,
}

impl Outlet<Frame> for CameraQueue {
    fn send(&self, frame: Frame) -> bool {
        let pushed = match self.mode {
            RunMode::Realtime => self.tx.push(frame),
            RunMode::Fast => self.tx.push_wait(frame),
        };
        pushed != Pushed::Closed
    }
}

/// One message to several queues.
struct Fanout<T>(Vec<Sender<Arc<T>>>);

impl<T: Send + Sync + 'static> Outlet<Arc<T>> for Fanout<T> {
    fn send(&self, item: Arc<T>) -> bool {
        self.0
            .iter()
            .all(|tx| tx.push_wait(Arc::clone(&item)) != Pushed::Closed)
    }
}

/// The end of the line.
struct Nowhere;

impl Outlet<()> for Nowhere {
    fn send(&self, (): ()) -> bool {
        true
    }
}

/// Runs `stage` in a thread named `hrc-NAME`: messages from `inlet` through the stage to
/// `outlet`, until the inlet closes (then [`Stage::finish`]) or the outlet does. An error
/// is recorded in `failure`, which stops the run. The thread gives the stage back.
fn spawn_stage<S, I, O>(
    name: &'static str,
    mut inlet: I,
    mut stage: S,
    outlet: O,
    failure: &Arc<Failure>,
    control: &Arc<Control>,
) -> Result<thread::JoinHandle<Option<S>>>
where
    S: Stage,
    I: Inlet<Item = S::In>,
    O: Outlet<S::Out>,
{
    let failure = Arc::clone(failure);
    let control = Arc::clone(control);
    let body = move || -> Result<S> {
        loop {
            let out = match inlet.recv(stage.deadline())? {
                Received::Item(x) => stage.handle(x)?,
                Received::Timeout => stage.on_deadline()?,
                Received::Closed => {
                    if let Some(last) = stage.finish()? {
                        outlet.send(last);
                    }
                    return Ok(stage);
                }
            };
            if let Some(o) = out
                && !outlet.send(o)
            {
                return Ok(stage);
            }
        }
    };
    thread::Builder::new()
        .name(format!("hrc-{name}"))
        .spawn(move || match body() {
            Ok(s) => Some(s),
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
    h.join().unwrap_or_else(|_| {
        failure.set(
            Error::Stage {
                stage,
                message: "the thread panicked".into(),
            },
            control,
        );
        None
    })
}

/// Runs a pipeline on any source, perception and robot, with the source's ground truth when
/// it has one, writing the report into `setup.config.run.out`.
pub fn run<S, P, R>(
    source: S,
    perception: P,
    robot: R,
    truth: Option<TruthFeed>,
    setup: RunSetup,
    control: Arc<Control>,
) -> Result<Outcome>
where
    S: FrameSource + 'static,
    P: Perception + 'static,
    R: Robot + 'static,
{
    let config = &setup.config;
    let out_dir = config.run.out.clone();
    let source_name = source.name();
    let perception_name = perception.name();
    let robot_name = robot.name();
    let rate_hz = source.rate_hz();
    let mode = config.run.mode;
    let clock = Clock::start();
    let wall0 = Instant::now();
    let failure = Arc::new(Failure(Mutex::new(None)));

    // Every stage is made before its thread starts, so a bad setting fails the run before a
    // frame is captured. The robot stage runs first: the decision stage asks the robot for
    // its state when it is made.
    let (robot_link, robot, robot_queues) = robot_stage(robot);
    let rob = spawn_stage(
        "robot",
        robot_queues.requests,
        robot,
        robot_queues.replies,
        &failure,
        &control,
    )?;
    let decision = DecisionStage::new(
        &config.decision,
        config.fatigue.threshold,
        setup.weight_limit_kg,
        setup.home_m,
        setup.container_m,
        robot_link,
    )?;
    let tracking = TrackingStage::new(&config.tracking)?;
    let volumetric = VolumetricStage::new(&config.volumetric)?;
    let owas = OwasStage::new(config.owas, config.fatigue, setup.layout, clock)?;
    let action = ActionStage::new(setup.layout)?;
    // The report directory and its event log come last: a stage that cannot be made leaves
    // no empty report behind.
    std::fs::create_dir_all(&out_dir).map_err(|e| Error::io(&out_dir, e))?;
    let recorder = Recorder::create(
        &out_dir,
        truth,
        config.volumetric.factor_cm3_per_kg,
        Arc::clone(&control),
    )?;

    let cap = config.run.stage_queue;
    let (cam_tx, cam_rx) = queue("camera", config.run.camera_queue);
    let (trk_tx, trk_rx) = queue("perception->tracking", cap);
    let (vol_tx, vol_rx) = queue("perception->volumetric", cap);
    let (act_tx, act_rx) = queue("perception->action", cap);
    let (trk_out_tx, trk_out_rx) = queue("tracking->grasp", cap);
    let (vol_out_tx, vol_out_rx) = queue("volumetric->grasp", cap);
    let (grasp_tx, grasp_rx) = queue("grasp->owas", cap);
    let (owas_tx, owas_rx) = queue("owas->decision", cap);
    let (action_tx, action_rx) = queue("action->decision", cap);
    let (rec_tx, rec_rx) = queue("decision->recorder", cap);
    // The recorder's queue is not in the report's list (it did not exist when the list was
    // fixed; the digest of summary.json keeps it stable).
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

    let camera = Camera {
        source,
        clock,
        mode,
        control: Arc::clone(&control),
        started: None,
    };
    let (f, c) = (&failure, &control);
    let cam = spawn_stage(
        "camera",
        camera,
        Pass(std::marker::PhantomData),
        CameraQueue { tx: cam_tx, mode },
        f,
        c,
    )?;
    let perceive = PerceptionStage::new(
        perception,
        config.skeleton.max_gap_s,
        config.owas.posture.min_joint_confidence,
    );
    let per = spawn_stage(
        "perception",
        cam_rx,
        perceive,
        Fanout(vec![trk_tx, vol_tx, act_tx]),
        f,
        c,
    )?;
    let trk = spawn_stage("tracking", trk_rx, tracking, trk_out_tx, f, c)?;
    let vol = spawn_stage("volumetric", vol_rx, volumetric, vol_out_tx, f, c)?;
    let grasp_in = Join {
        stage: "grasp",
        names: ("tracking", "volumetric"),
        a: trk_out_rx,
        b: vol_out_rx,
    };
    let grs = spawn_stage(
        "grasp",
        grasp_in,
        GraspStage::new(&config.grasp),
        grasp_tx,
        f,
        c,
    )?;
    let ows = spawn_stage("owas", grasp_rx, owas, owas_tx, f, c)?;
    let act = spawn_stage("action", act_rx, action, action_tx, f, c)?;
    let decision_in = Join {
        stage: "decision",
        names: ("owas", "action"),
        a: owas_rx,
        b: action_rx,
    };
    let decider = Decider::new(decision, mode, clock);
    let dec = spawn_stage("decision", decision_in, decider, rec_tx, f, c)?;
    let rec = spawn_stage("recorder", rec_rx, recorder, Nowhere, f, c)?;

    let _ = join("camera", cam, &failure, &control);
    let _ = join("perception", per, &failure, &control);
    let resets = join("tracking", trk, &failure, &control).map_or(0, |s| s.resets());
    let _ = join("volumetric", vol, &failure, &control);
    let _ = join("grasp", grs, &failure, &control);
    let session = join("owas", ows, &failure, &control).map(|s| s.summary());
    let _ = join("action", act, &failure, &control);
    let _ = join("decision", dec, &failure, &control);
    let _ = join("robot", rob, &failure, &control);
    let recorded = join("recorder", rec, &failure, &control);
    let error = failure.take();
    let interrupted = error.is_none() && control.stop.load(Ordering::SeqCst);
    let wall_s = wall0.elapsed().as_secs_f64();
    let (metrics, stats) = match recorded {
        Some(r) => r.into_parts(),
        // The recorder failed: its error is in the summary, its numbers are lost.
        None => (
            crate::metrics::Metrics::new(Vec::new(), 0.0, config.volumetric.factor_cm3_per_kg),
            crate::metrics::DecisionStats::default(),
        ),
    };
    let facts = RunFacts {
        source: source_name,
        seed: setup.seed,
        mode,
        perception: perception_name,
        robot: robot_name,
        tree: config.decision.tree.name(),
        rate_hz,
        frames_captured: control.captured.load(Ordering::Relaxed),
        wall_s,
        queues: probes.iter().map(|f| f()).collect(),
        tracker_resets: resets,
        owas_session: session
            .unwrap_or_else(|| hrc_owas::stream::SummaryAccumulator::default().summary()),
        error: error.as_ref().map(Error::chain),
        interrupted,
    };
    let summary = Summary::new(facts, &metrics, stats);
    let files = crate::report::write(
        &out_dir,
        &summary,
        &PlotData::from_metrics(&metrics, &summary.source),
    )?;
    Ok(Outcome {
        summary,
        trials: metrics.trials().to_vec(),
        report_dir: out_dir,
        files,
    })
}
