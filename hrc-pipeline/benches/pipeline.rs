//! Criterion benchmarks of the pipeline: the whole threaded run and each stage alone.
//!
//! ```text
//! cargo bench -p hrc-pipeline --bench pipeline
//! cargo bench -p hrc-pipeline --bench pipeline -- --warm-up-time 1 --measurement-time 3
//! ```
//!
//! - `pipeline/fast_paper_30s`: `run_simulated` on the built-in `paper` scenario, seed 1,
//!   30 s of scenario time (900 frames), fast mode, the report written into a temporary
//!   folder; the throughput is frames per second of the whole pipeline (report included).
//! - `sim/frame`: one frame of the simulated workcell (`Workcell::next_frame`).
//! - `stage/*`: one frame of each stage on inputs recorded from the workcell (the first
//!   `RECORDED` frames of the `paper` scenario, run once through the stages in order), cycled;
//!   each pass over the recording is shifted in time by the recording's length so the stages
//!   that need increasing timestamps get them.
#![allow(
    missing_docs,
    clippy::unwrap_used,
    clippy::expect_used,
    // The recorded inputs are indexed modulo their (non-zero) length.
    clippy::indexing_slicing
)]

use std::hint::black_box;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};
use nalgebra::Isometry3;

use hrc_pipeline::config::{Config, RobotConfig, RunMode, SourceConfig};
use hrc_pipeline::control::Control;
use hrc_pipeline::frame::{Clock, DepthFrame, FrameSource};
use hrc_pipeline::launch::run_configured;
use hrc_pipeline::observation::{Observation, Perception};
use hrc_pipeline::owas::{Keypoint, Layout};
use hrc_pipeline::robot::sim::SimRobot;
use hrc_pipeline::source::sim::Workcell;
use hrc_pipeline::source::sim::scenario::Scenario;
use hrc_pipeline::stages::decision::{DecisionInput, DecisionStage};
use hrc_pipeline::stages::{
    ActionStage, GraspStage, JointGapFiller, MeasuredParcel, OwasStage, TrackingStage,
    VolumetricStage,
};
use hrc_pipeline::ukf::tracker::BodyEstimate;
use hrc_pipeline::volumetric::Intrinsics;

/// Frames recorded from the workcell for the stage benchmarks (20 s at 30 Hz).
const RECORDED: usize = 600;

/// The whole pipeline's run: 30 s of scenario time at 30 Hz.
const PIPELINE_SECONDS: f64 = 30.0;
const PIPELINE_FRAMES: u64 = 900;

fn workcell(scenario: &Scenario) -> Workcell {
    Workcell::new(scenario.clone(), 1, Layout::Coco17).expect("the paper workcell builds")
}

/// One frame's inputs of every stage, recorded by running the stages in the pipeline's order.
struct Recorded {
    timestamp_s: f64,
    /// The skeleton as perception gives it (before gap filling).
    raw_skeleton: Option<Vec<Keypoint>>,
    /// The observation after gap filling (what the stages behind perception get).
    obs: Observation,
    depth: Option<Arc<DepthFrame>>,
    intrinsics: Intrinsics,
    world_from_camera: Isometry3<f64>,
    bodies: [Option<BodyEstimate>; 3],
    known: Arc<Vec<MeasuredParcel>>,
    load_kg: Option<f64>,
    decision: DecisionInput,
}

struct Recording {
    frames: Vec<Recorded>,
    /// Shift of each pass over `frames`, seconds.
    pass_s: f64,
}

impl Recording {
    /// Frame `k` of the endless, time-shifted repetition of the recording.
    fn at(&self, k: usize) -> (f64, &Recorded) {
        let n = self.frames.len();
        let r = &self.frames[k % n];
        (r.timestamp_s + (k / n) as f64 * self.pass_s, r)
    }
}

fn record(config: &Config, scenario: &Scenario) -> Recording {
    let mut cell = workcell(scenario);
    let mut perception = cell.perception();
    let clock = Clock::start();
    let min_conf = config.owas.posture.min_joint_confidence;
    let mut filler = JointGapFiller::new(config.skeleton.max_gap_s);
    let mut tracking = TrackingStage::new(&config.tracking).expect("tracking stage");
    let mut volumetric = VolumetricStage::new(&config.volumetric).expect("volumetric stage");
    let mut grasp = GraspStage::new(&config.grasp);
    let mut owas =
        OwasStage::new(config.owas, config.fatigue, Layout::Coco17, clock).expect("owas");
    let mut action = ActionStage::new(Layout::Coco17).expect("action stage");
    let mut frames = Vec::with_capacity(RECORDED);
    while frames.len() < RECORDED {
        let frame = cell
            .next_frame(&clock)
            .expect("a workcell frame")
            .expect("the paper scenario is longer than the recording");
        let t = frame.timestamp_s;
        let mut obs = perception
            .perceive(&frame)
            .expect("simulated perception output");
        let raw_skeleton = obs.skeleton.clone();
        filler.fill(t, &mut obs.skeleton, obs.layout.joint_count(), min_conf);
        let bodies = tracking.step(t, &obs).expect("tracking step");
        let vol = volumetric
            .step(
                t,
                &obs,
                frame.depth.as_deref(),
                &frame.intrinsics,
                &frame.world_from_camera,
            )
            .expect("volumetric step");
        let g = grasp.step(t, &bodies, &vol.known);
        let load_kg = if g.holding {
            g.target.as_ref().map(|x| x.estimate.weight_kg)
        } else {
            None
        };
        let o = owas
            .step(t, obs.skeleton.as_deref(), load_kg)
            .expect("owas step");
        let a = action.step(t, &obs).expect("action step");
        let joints_m = obs
            .skeleton
            .as_ref()
            .map(|s| s.iter().filter_map(|k| k.valid_position(0.3)).collect())
            .unwrap_or_default();
        let decision = DecisionInput {
            timestamp_s: t,
            owas: o,
            action: a,
            grasp: g,
            bodies,
            joints_m,
        };
        frames.push(Recorded {
            timestamp_s: t,
            raw_skeleton,
            obs,
            depth: frame.depth.clone(),
            intrinsics: frame.intrinsics,
            world_from_camera: frame.world_from_camera,
            bodies,
            known: vol.known,
            load_kg,
            decision,
        });
    }
    let first = frames.first().map_or(0.0, |r| r.timestamp_s);
    let last = frames.last().map_or(0.0, |r| r.timestamp_s);
    let pass_s = last - first + 1.0 / scenario.camera_hz;
    Recording { frames, pass_s }
}

fn report_dir() -> PathBuf {
    std::env::temp_dir().join(format!("hrc-pipeline-bench-{}", std::process::id()))
}

fn whole_pipeline(c: &mut Criterion) {
    let dir = report_dir();
    let mut config = Config {
        source: SourceConfig::sim("paper", 1, Some(PIPELINE_SECONDS)),
        ..Config::default()
    };
    config.run.mode = RunMode::Fast;
    config.run.progress = false;
    config.run.out.clone_from(&dir);
    let config = config.validate().expect("a valid configuration");
    let mut g = c.benchmark_group("pipeline");
    g.sample_size(10);
    g.throughput(Throughput::Elements(PIPELINE_FRAMES));
    g.bench_function("fast_paper_30s", |b| {
        b.iter(|| {
            let outcome = run_configured(black_box(&config), Arc::new(Control::default()))
                .expect("the pipeline runs");
            assert_eq!(
                outcome.summary.error, None,
                "the pipeline reported an error"
            );
            assert_eq!(outcome.summary.frames_assessed, PIPELINE_FRAMES);
            outcome.summary.frames_assessed
        });
    });
    g.finish();
    // Nothing to do if it fails: the folder is in the temporary directory.
    let _ = std::fs::remove_dir_all(&dir);
}

fn simulated_frames(c: &mut Criterion) {
    let scenario = Scenario::builtin("paper").expect("the paper scenario");
    let clock = Clock::start();
    let mut cell = workcell(&scenario);
    let mut g = c.benchmark_group("sim");
    g.throughput(Throughput::Elements(1));
    g.bench_function("frame", |b| {
        b.iter(|| {
            if let Some(f) = cell.next_frame(&clock).expect("a workcell frame") {
                return f;
            }
            cell = workcell(&scenario);
            cell.next_frame(&clock)
                .expect("a workcell frame")
                .expect("a new workcell has frames")
        });
    });
    g.finish();
}

fn stages(c: &mut Criterion) {
    let config = Config::default();
    let scenario = Scenario::builtin("paper").expect("the paper scenario");
    let rec = record(&config, &scenario);
    let min_conf = config.owas.posture.min_joint_confidence;
    let mut g = c.benchmark_group("stage");
    g.throughput(Throughput::Elements(1));

    let mut filler = JointGapFiller::new(config.skeleton.max_gap_s);
    let mut k = 0;
    g.bench_function("gap_filler", |b| {
        b.iter_batched_ref(
            || {
                let (t, r) = rec.at(k);
                k += 1;
                (t, r.raw_skeleton.clone())
            },
            |(t, skeleton)| {
                filler.fill(*t, skeleton, Layout::Coco17.joint_count(), min_conf);
            },
            BatchSize::SmallInput,
        );
    });

    let mut tracking = TrackingStage::new(&config.tracking).expect("tracking stage");
    let mut k = 0;
    g.bench_function("tracking", |b| {
        b.iter(|| {
            let (t, r) = rec.at(k);
            k += 1;
            tracking.step(t, black_box(&r.obs)).expect("tracking step")
        });
    });

    let mut volumetric = VolumetricStage::new(&config.volumetric).expect("volumetric stage");
    let mut k = 0;
    g.bench_function("volumetric", |b| {
        b.iter(|| {
            let (t, r) = rec.at(k);
            k += 1;
            volumetric
                .step(
                    t,
                    black_box(&r.obs),
                    r.depth.as_deref(),
                    &r.intrinsics,
                    &r.world_from_camera,
                )
                .expect("volumetric step")
        });
    });

    let mut grasp = GraspStage::new(&config.grasp);
    let mut k = 0;
    g.bench_function("grasp", |b| {
        b.iter(|| {
            let (t, r) = rec.at(k);
            k += 1;
            grasp.step(t, black_box(&r.bodies), &r.known)
        });
    });

    let mut owas = OwasStage::new(config.owas, config.fatigue, Layout::Coco17, Clock::start())
        .expect("owas stage");
    let mut k = 0;
    g.bench_function("owas", |b| {
        b.iter(|| {
            let (t, r) = rec.at(k);
            k += 1;
            owas.step(t, black_box(r.obs.skeleton.as_deref()), r.load_kg)
                .expect("owas step")
        });
    });

    let mut action = ActionStage::new(Layout::Coco17).expect("action stage");
    let mut k = 0;
    g.bench_function("action", |b| {
        b.iter(|| {
            let (t, r) = rec.at(k);
            k += 1;
            action.step(t, black_box(&r.obs)).expect("action step")
        });
    });

    let RobotConfig::Sim(robot) = &config.robot;
    let limits = robot.limits;
    let robot = SimRobot::new(scenario.robot.home_m, limits).expect("the simulated robot");
    let mut decision = DecisionStage::new(
        &config.decision,
        config.fatigue.threshold,
        limits.payload_kg,
        scenario.robot.home_m,
        scenario.robot.container_m,
        robot,
    )
    .expect("decision stage");
    let mut k = 0;
    g.bench_function("decision_tick", |b| {
        b.iter_batched(
            || {
                let (t, r) = rec.at(k);
                k += 1;
                let mut input = r.decision.clone();
                input.timestamp_s = t;
                input
            },
            |input| decision.assess(input).expect("decision assess"),
            BatchSize::SmallInput,
        );
    });
    g.finish();
}

fn config() -> Criterion {
    Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3))
}

criterion_group! {
    name = benches;
    config = config();
    targets = whole_pipeline, simulated_frames, stages
}
criterion_main!(benches);
