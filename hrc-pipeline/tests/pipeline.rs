//! The whole pipeline on the simulated workcell: the paper's figures against the ground
//! truth, determinism, and the fault behaviour (stale input, a failing stage, Ctrl-C, a slow
//! stage in real time).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

use hrc_pipeline::config::{Config, RunMode, SourceConfig};
use hrc_pipeline::control::Control;
use hrc_pipeline::frame::{Clock, Frame, FrameSource};
use hrc_pipeline::launch::run_configured;
use hrc_pipeline::observation::{Observation, Perception};
use hrc_pipeline::perceiver::SimulatedPerception;
use hrc_pipeline::robot::sim::SimRobot;
use hrc_pipeline::runtime::{Outcome, RunSetup, run};
use hrc_pipeline::source::sim::Workcell;
use hrc_pipeline::source::sim::scenario::Scenario;
use hrc_pipeline::truth::TruthFeed;

static DIRS: AtomicUsize = AtomicUsize::new(0);

fn out_dir(tag: &str) -> PathBuf {
    let n = DIRS.fetch_add(1, Ordering::SeqCst);
    let d = std::env::temp_dir().join(format!(
        "hrc-pipeline-test-{tag}-{}-{n}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn config(scenario: &str, seed: u64, seconds: Option<f64>, mode: RunMode, tag: &str) -> Config {
    let mut c = Config {
        source: SourceConfig::sim(scenario, seed, seconds),
        ..Config::default()
    };
    c.run.mode = mode;
    c.run.out = out_dir(tag);
    c
}

fn fast(scenario: &str, seed: u64, seconds: Option<f64>, tag: &str) -> Outcome {
    run_configured(
        &config(scenario, seed, seconds, RunMode::Fast, tag)
            .validate()
            .unwrap(),
        Arc::new(Control::default()),
    )
    .unwrap()
}

/// The paper's experiment, measured the paper's way, against the simulation's ground truth:
/// every figure the issue names.
#[test]
fn the_paper_scenario_meets_the_figures() {
    let o = fast("paper", 1, None, "paper");
    let s = &o.summary;
    assert!(s.error.is_none(), "{:?}", s.error);
    // Every frame the camera delivered was assessed (fast mode drops nothing).
    assert_eq!(s.frames_dropped, 0);
    assert_eq!(s.frames_assessed, s.frames_captured);
    assert!(s.frames_assessed > 10_000, "{}", s.frames_assessed);
    // Pose update rate: the camera's 30 Hz (paper 14.99 Hz).
    assert!(
        (s.update_rate_hz - 30.0).abs() < 1e-6,
        "{}",
        s.update_rate_hz
    );
    // OWAS: >= 95 % of frames agree with the truth; the class shares are the paper's shape:
    // mostly class 2, short class-4 peaks.
    assert!(s.owas.agreement >= 0.95, "agreement {}", s.owas.agreement);
    let share = s.owas.class_share;
    assert!(
        share[1] > 0.5 && share[1] > share[0] && share[1] > share[2] + share[3],
        "{share:?}"
    );
    assert!(share[3] > 0.0 && share[3] < 0.05, "{share:?}");
    for (m, t) in share.iter().zip(s.owas.truth_share) {
        assert!(
            (m - t).abs() < 0.02,
            "measured {share:?} truth {:?}",
            s.owas.truth_share
        );
    }
    // Grasp intention over >= 40 trials: >= 97.5 % (paper 92.5 %), detected before the grasp.
    assert!(s.grasp.trials >= 40, "{:?}", s.grasp);
    assert!(s.grasp.accuracy >= 0.975, "{:?}", s.grasp);
    assert!(s.grasp.mean_lead_s > 0.0, "{:?}", s.grasp);
    assert_eq!(o.trials.iter().filter(|t| !t.grasp).count(), 10);
    // Volumetric weight over >= 40 measurements: mean error <= 3 % (paper 17.58 %).
    assert!(s.volumetric.measurements >= 40, "{:?}", s.volumetric);
    assert!(s.volumetric.mean_error_pct <= 3.0, "{:?}", s.volumetric);
    assert_eq!(s.volumetric.failed, 0);
    // Actions on the three classes: clip top-1 above the paper's 95.83 %.
    assert!(s.action.clips >= 100, "{:?}", s.action);
    assert!(s.action.clip_accuracy > 0.9583, "{:?}", s.action);
    assert!(s.action.frame_accuracy > 0.8, "{:?}", s.action);
    // The tree saw the risky peaks and the robot was commanded.
    assert!(s.decision.risky_situations >= 5, "{:?}", s.decision);
    assert!(
        s.decision.responses >= 1 && s.response.n == s.decision.responses,
        "{:?}",
        s.decision
    );
    assert!(s.decision.commands > 0 && s.decision.ticks > s.frames_assessed);
    // The report.
    for f in [
        "summary.json",
        "events.jsonl",
        "report.html",
        "owas_distribution.png",
        "owas_distribution.svg",
        "owas_trend.png",
        "owas_trend.svg",
        "pose_latency.png",
        "pose_latency.svg",
        "response_times.png",
        "response_times.svg",
    ] {
        assert!(o.report_dir.join(f).is_file(), "{f} missing");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(o.report_dir.join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["frames_assessed"], s.frames_assessed);
    assert_eq!(summary["paper"]["update_rate_hz"], s.update_rate_hz);
    let events = std::fs::read_to_string(o.report_dir.join("events.jsonl")).unwrap();
    let mut owas_lines = 0;
    let mut kinds = std::collections::BTreeSet::new();
    for line in events.lines() {
        let v: serde_json::Value = serde_json::from_str(line).unwrap();
        let kind = v["type"].as_str().unwrap().to_owned();
        assert!(v["t_s"].is_number(), "{line}");
        if kind == "owas" {
            owas_lines += 1;
            assert!(v["latency_ms"].as_f64().unwrap() >= 0.0);
        }
        kinds.insert(kind);
    }
    assert_eq!(owas_lines, s.frames_assessed);
    for k in [
        "owas",
        "robot",
        "response",
        "grasp_intention",
        "volumetric",
        "end",
    ] {
        assert!(kinds.contains(k), "no {k} event in {kinds:?}");
    }
    let _ = std::fs::remove_dir_all(&o.report_dir);
}

/// A seed reproduces a fast run exactly (everything but the wall-clock timings).
#[test]
fn a_seed_reproduces_the_run() {
    let a = fast("warehouse", 7, Some(60.0), "seed-a");
    let b = fast("warehouse", 7, Some(60.0), "seed-b");
    let c = fast("warehouse", 8, Some(60.0), "seed-c");
    let (sa, sb, sc) = (&a.summary, &b.summary, &c.summary);
    assert_eq!(sa.owas, sb.owas);
    assert_eq!(sa.owas_session, sb.owas_session);
    assert_eq!(sa.grasp, sb.grasp);
    assert_eq!(sa.volumetric, sb.volumetric);
    assert_eq!(sa.action, sb.action);
    assert_eq!(sa.decision, sb.decision);
    assert_eq!(a.trials, b.trials);
    // Another seed: other noise.
    assert_ne!(sa.volumetric.mean_error_pct, sc.volumetric.mean_error_pct);
    for o in [a, b, c] {
        let _ = std::fs::remove_dir_all(&o.report_dir);
    }
}

/// A camera blackout (no assessment for longer than `stale_after_s`) stops the robot; the
/// pipeline goes on when frames return.
#[test]
fn stale_input_stops_the_robot() {
    let o = fast("faults", 1, None, "faults");
    let s = &o.summary;
    assert!(s.error.is_none());
    assert!(s.decision.stale_stops >= 1, "{:?}", s.decision);
    let events = std::fs::read_to_string(o.report_dir.join("events.jsonl")).unwrap();
    let stale: Vec<serde_json::Value> = events
        .lines()
        .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap())
        .filter(|v| v["type"] == "stale" || v["type"] == "resumed")
        .collect();
    // The blackout is 3.0 s to 4.5 s: stale at the first tick 0.5 s after the last frame,
    // resumed with the first frame after it.
    assert_eq!(stale[0]["type"], "stale");
    let t = stale[0]["t_s"].as_f64().unwrap();
    assert!((3.4..3.6).contains(&t), "{t}");
    assert_eq!(stale[1]["type"], "resumed");
    assert!((stale[1]["t_s"].as_f64().unwrap() - 4.5).abs() < 1e-9);
    // Frames after the blackout were assessed.
    assert!(s.sensor_span_s > 10.0);
    let _ = std::fs::remove_dir_all(&o.report_dir);
}

/// A perception that fails on frame 60.
struct Failing {
    inner: SimulatedPerception,
}

impl Perception for Failing {
    fn name(&self) -> String {
        "failing".into()
    }
    fn perceive(&mut self, frame: &Frame) -> hrc_pipeline::Result<Observation> {
        if frame.index == 60 {
            return Err(hrc_pipeline::Error::Stage {
                stage: "perception",
                message: "model output has the wrong shape".into(),
            });
        }
        self.inner.perceive(frame)
    }
}

/// What `run` needs besides the source, for a simulated workcell: the setup, the robot,
/// the workcell's perception and its ground truth.
fn setup_for(
    cell: &mut Workcell,
    c: Config,
) -> (RunSetup, SimRobot, SimulatedPerception, TruthFeed) {
    let sc = cell.scenario().clone();
    (
        RunSetup {
            config: c.validate().unwrap(),
            seed: Some(cell.seed()),
            layout: hrc_pipeline::owas::Layout::Coco17,
            home_m: sc.robot.home_m,
            container_m: sc.robot.container_m,
            weight_limit_kg: 16.0,
        },
        SimRobot::new(sc.robot.home_m, Default::default()).unwrap(),
        cell.perception(),
        cell.ground_truth(),
    )
}

/// A stage that fails reports its error; the pipeline shuts down cleanly and the report is
/// written with what was assessed before.
#[test]
fn a_failing_stage_shuts_down_with_the_report() {
    let mut cell = Workcell::new(
        Scenario::builtin("paper").unwrap(),
        1,
        hrc_pipeline::owas::Layout::Coco17,
    )
    .unwrap();
    let (setup, robot, inner, truth) = setup_for(
        &mut cell,
        config("paper", 1, None, RunMode::Fast, "failing"),
    );
    let o = run(
        cell,
        Failing { inner },
        robot,
        Some(truth),
        setup,
        Arc::new(Control::default()),
    )
    .unwrap();
    let s = &o.summary;
    let e = s.error.as_deref().unwrap();
    assert!(e.contains("perception") && e.contains("wrong shape"), "{e}");
    assert_eq!(s.frames_assessed, 60);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(o.report_dir.join("summary.json")).unwrap())
            .unwrap();
    assert!(summary["error"].as_str().unwrap().contains("wrong shape"));
    assert!(o.report_dir.join("report.html").is_file());
    let _ = std::fs::remove_dir_all(&o.report_dir);
}

/// The source of a Ctrl-C: the stop flag, set by the frame source after 90 frames.
struct StopAfter {
    inner: Workcell,
    control: Arc<Control>,
    frames: u64,
}

impl FrameSource for StopAfter {
    fn name(&self) -> String {
        self.inner.name()
    }
    fn rate_hz(&self) -> f64 {
        self.inner.rate_hz()
    }
    fn next_frame(&mut self, clock: &Clock) -> hrc_pipeline::Result<Option<Frame>> {
        if self.frames == 90 {
            self.control.stop.store(true, Ordering::SeqCst);
        }
        self.frames += 1;
        self.inner.next_frame(clock)
    }
    fn next_timestamp_s(&self) -> Option<f64> {
        self.inner.next_timestamp_s()
    }
}

/// Ctrl-C (the stop flag) ends the run; the frames so far are assessed and reported.
#[test]
fn the_stop_flag_writes_the_report() {
    let mut cell = Workcell::new(
        Scenario::builtin("paper").unwrap(),
        1,
        hrc_pipeline::owas::Layout::Coco17,
    )
    .unwrap();
    let (setup, robot, perception, truth) =
        setup_for(&mut cell, config("paper", 1, None, RunMode::Fast, "stop"));
    let control = Arc::new(Control::default());
    let source = StopAfter {
        inner: cell,
        control: Arc::clone(&control),
        frames: 0,
    };
    let o = run(source, perception, robot, Some(truth), setup, control).unwrap();
    assert!(o.summary.interrupted);
    assert!(o.summary.error.is_none());
    assert_eq!(o.summary.frames_captured, 91);
    assert_eq!(o.summary.frames_assessed, 91);
    assert!(o.report_dir.join("summary.json").is_file());
    let _ = std::fs::remove_dir_all(&o.report_dir);
}

/// A perception slower than the camera, in real time: the camera is never blocked, the
/// oldest frames are dropped and counted, and every frame taken is assessed.
struct Slow(SimulatedPerception);

impl Perception for Slow {
    fn name(&self) -> String {
        "slow".into()
    }
    fn perceive(&mut self, frame: &Frame) -> hrc_pipeline::Result<Observation> {
        std::thread::sleep(std::time::Duration::from_millis(100));
        self.0.perceive(frame)
    }
}

#[test]
fn a_slow_stage_drops_the_oldest_frames_in_real_time() {
    let mut cell = Workcell::new(
        Scenario::builtin("paper").unwrap(),
        1,
        hrc_pipeline::owas::Layout::Coco17,
    )
    .unwrap()
    .with_duration(2.0);
    let (setup, robot, perception, truth) = setup_for(
        &mut cell,
        config("paper", 1, Some(2.0), RunMode::Realtime, "slow"),
    );
    let start = std::time::Instant::now();
    let o = run(
        cell,
        Slow(perception),
        robot,
        Some(truth),
        setup,
        Arc::new(Control::default()),
    )
    .unwrap();
    let s = &o.summary;
    // All 60 frames were captured on time (the camera did not wait for perception)...
    assert_eq!(s.frames_captured, 60);
    // ...most were dropped at the camera queue, each counted, the rest assessed.
    assert!(s.frames_dropped >= 30, "{s:?}");
    assert_eq!(s.frames_dropped + s.frames_assessed, 60);
    let camera = s.queues.iter().find(|q| q.name == "camera").unwrap();
    assert_eq!(camera.dropped, s.frames_dropped);
    assert_eq!(camera.pushed, 60);
    assert!(start.elapsed().as_secs_f64() < 6.0);
    let _ = std::fs::remove_dir_all(&o.report_dir);
}
