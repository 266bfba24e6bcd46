//! `hrc`: the simulated workcell end to end (`hrc demo`), or a configured run (`hrc run`).
#![allow(clippy::print_stdout, clippy::print_stderr)]

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::Duration;

use clap::{Parser, Subcommand};

use hrc_pipeline::config::{Config, RunMode, SourceConfig, ValidConfig};
use hrc_pipeline::control::Control;
use hrc_pipeline::launch::{expected_frames, run_configured};
use hrc_pipeline::runtime::Outcome;

#[derive(Parser)]
#[command(
    name = "hrc",
    version,
    about = "Ergonomics-aware human-robot collaboration: the whole pipeline"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Runs the simulated workcell (no hardware, no model weights) and writes the report.
    Demo {
        /// A built-in scenario (paper, warehouse, faults) or a scenario TOML file.
        #[arg(long, default_value = "paper")]
        scenario: String,
        /// Seed of the simulation.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Scenario seconds to run (default: the whole scenario once).
        #[arg(long)]
        seconds: Option<f64>,
        /// At the camera's rate (default).
        #[arg(long, conflicts_with = "fast")]
        realtime: bool,
        /// As fast as the stages go, with a progress bar.
        #[arg(long)]
        fast: bool,
        /// Report directory.
        #[arg(long, default_value = "hrc-report")]
        out: PathBuf,
    },
    /// Runs with a configuration file (see docs/configuration.md).
    Run {
        /// The configuration file.
        #[arg(long)]
        config: PathBuf,
    },
}

fn pct(x: f64) -> String {
    format!("{:.1} %", x * 100.0)
}

fn print_summary(o: &Outcome) {
    let s = &o.summary;
    println!();
    let seed = s
        .seed
        .map_or(String::new(), |seed| format!(", seed {seed}"));
    println!(
        "hrc {} ({:?}{seed}): {} frames in {:.1} s sensor time, {:.2} s wall",
        s.source, s.mode, s.frames_assessed, s.sensor_span_s, s.wall_s
    );
    println!();
    println!("| figure | paper | this run |");
    println!("|---|---|---|");
    println!(
        "| pose update rate | 14.99 Hz | {:.2} Hz |",
        s.update_rate_hz
    );
    println!(
        "| pose latency, capture -> OWAS (mean / p99) | 0.57 s | {:.3} / {:.3} ms |",
        s.pose_latency.mean_ms, s.pose_latency.p99_ms
    );
    println!(
        "| response, risky posture -> robot command (mean / p99) | 0.07 s | {:.3} / {:.3} ms ({} responses) |",
        s.response.mean_ms, s.response.p99_ms, s.response.n
    );
    println!(
        "| OWAS agreement with ground truth | - | {} |",
        pct(s.owas.agreement)
    );
    println!(
        "| OWAS class shares 1/2/3/4 | 12.8 / 84.6 / 0 / 2.6 % | {:.1} / {:.1} / {:.1} / {:.1} % (truth {:.1} / {:.1} / {:.1} / {:.1}) |",
        s.owas.class_share[0] * 100.0,
        s.owas.class_share[1] * 100.0,
        s.owas.class_share[2] * 100.0,
        s.owas.class_share[3] * 100.0,
        s.owas.truth_share[0] * 100.0,
        s.owas.truth_share[1] * 100.0,
        s.owas.truth_share[2] * 100.0,
        s.owas.truth_share[3] * 100.0
    );
    println!(
        "| grasp-intention accuracy | 92.5 % (37/40) | {} ({}/{}) |",
        pct(s.grasp.accuracy),
        s.grasp.correct,
        s.grasp.trials
    );
    println!(
        "| volumetric weight mean error | 17.58 % (40) | {:.2} % ({}) |",
        s.volumetric.mean_error_pct, s.volumetric.measurements
    );
    println!(
        "| action accuracy, 32-frame clips (frames) | 95.83 % | {} ({}) |",
        pct(s.action.clip_accuracy),
        pct(s.action.frame_accuracy)
    );
    println!();
    println!(
        "decision: {} ticks, {} commands, {} stops ({} stale), {} risky situations, {} robot takeovers; camera drops {}",
        s.decision.ticks,
        s.decision.commands,
        s.decision.stops,
        s.decision.stale_stops,
        s.decision.risky_situations,
        s.decision.responses,
        s.frames_dropped
    );
    if let Some(e) = &s.error {
        println!("error: {e}");
    }
    if s.interrupted {
        println!("interrupted: the report covers the frames up to the interruption");
    }
    println!("report: {}", o.report_dir.join("report.html").display());
}

fn progress(control: &Control, total: u64, done: &std::sync::atomic::AtomicBool) {
    let start = std::time::Instant::now();
    while !done.load(Ordering::SeqCst) {
        std::thread::sleep(Duration::from_millis(200));
        let n = control.assessed.load(Ordering::Relaxed);
        let frac = if total > 0 {
            (n as f64 / total as f64).min(1.0)
        } else {
            0.0
        };
        let width = 30usize;
        let filled = (frac * width as f64) as usize;
        let rate = n as f64 / start.elapsed().as_secs_f64().max(1e-9);
        eprint!(
            "\r[{}{}] {:5.1} % {n}/{total} frames {rate:.0} frames/s ",
            "#".repeat(filled),
            " ".repeat(width - filled),
            frac * 100.0
        );
    }
    eprintln!();
}

fn execute(config: &ValidConfig) -> Result<Outcome, hrc_pipeline::Error> {
    let control = Arc::new(Control::default());
    let c = Arc::clone(&control);
    // Ctrl-C: stop the source; the stages drain and the report is written.
    let _ = ctrlc::set_handler(move || c.stop.store(true, Ordering::SeqCst));
    let done = Arc::new(std::sync::atomic::AtomicBool::new(false));
    let bar = if config.run.progress {
        let total = expected_frames(config)?.unwrap_or(0);
        let (c, d) = (Arc::clone(&control), Arc::clone(&done));
        Some(std::thread::spawn(move || progress(&c, total, &d)))
    } else {
        None
    };
    let outcome = run_configured(config, control);
    done.store(true, Ordering::SeqCst);
    if let Some(b) = bar {
        let _ = b.join();
    }
    outcome
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let config = match cli.command {
        Command::Demo {
            scenario,
            seed,
            seconds,
            realtime: _,
            fast,
            out,
        } => {
            let mut c = Config {
                source: SourceConfig::sim(&scenario, seed, seconds),
                ..Config::default()
            };
            c.run.mode = if fast {
                RunMode::Fast
            } else {
                RunMode::Realtime
            };
            c.run.progress = fast;
            c.run.out = out;
            match c.validate() {
                Ok(c) => c,
                Err(e) => {
                    eprintln!("hrc: error: {}", e.chain());
                    return ExitCode::FAILURE;
                }
            }
        }
        Command::Run { config } => match Config::load(&config) {
            Ok(c) => c,
            Err(e) => {
                eprintln!("hrc: error: {}", e.chain());
                return ExitCode::FAILURE;
            }
        },
    };
    match execute(&config) {
        Ok(o) => {
            print_summary(&o);
            if o.summary.error.is_some() {
                ExitCode::FAILURE
            } else if o.summary.interrupted {
                // Ended by Ctrl-C: the conventional 128 + SIGINT.
                ExitCode::from(130)
            } else {
                ExitCode::SUCCESS
            }
        }
        Err(e) => {
            eprintln!("hrc: error: {}", e.chain());
            ExitCode::FAILURE
        }
    }
}
