//! Live heap over a long simulated session: a one-hour run of the `paper` scenario in fast
//! mode, the heap counted by `stats_alloc`.
//!
//! ```text
//! cargo bench -p hrc-pipeline --bench memory
//! HRC_MEMORY_SECONDS=600 cargo bench -p hrc-pipeline --bench memory
//! ```
//!
//! The pipeline runs in a thread; the main thread samples the live heap bytes (allocated
//! minus freed, every thread together) and the frames assessed so far every 0.25 s. The
//! table shows 10 evenly spaced samples; then the peak of the samples, the live bytes at
//! 10 % of the run against those at its end (the last sample taken while frames were still
//! being assessed, before the report is written), and the growth per simulated hour between
//! the two.
#![allow(
    missing_docs,
    // A benchmark program: its output is the table on stdout, its errors on stderr.
    clippy::print_stdout,
    clippy::print_stderr
)]

use std::alloc::System;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::thread;
use std::time::{Duration, Instant};

use stats_alloc::{INSTRUMENTED_SYSTEM, StatsAlloc};

use hrc_pipeline::config::{Config, RunMode, SourceConfig};
use hrc_pipeline::control::Control;
use hrc_pipeline::launch::run_configured;
use hrc_pipeline::runtime::Outcome;

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

/// Camera rate of the `paper` scenario, frames per simulated second.
const FPS: f64 = 30.0;
const SAMPLE_EVERY: Duration = Duration::from_millis(250);
const ROWS: usize = 10;
const MIB: f64 = 1024.0 * 1024.0;

/// Live heap bytes now (allocated minus freed; reallocations are counted in both).
fn live_bytes() -> i64 {
    let s = GLOBAL.stats();
    let alloc = i64::try_from(s.bytes_allocated).unwrap_or(i64::MAX);
    let freed = i64::try_from(s.bytes_deallocated).unwrap_or(i64::MAX);
    alloc - freed
}

#[derive(Debug, Clone, Copy)]
struct Sample {
    wall_s: f64,
    frames: u64,
    live: i64,
}

fn mib(bytes: i64) -> f64 {
    bytes as f64 / MIB
}

fn minutes(frames: u64) -> f64 {
    frames as f64 / FPS / 60.0
}

fn seconds() -> Result<f64, String> {
    match std::env::var("HRC_MEMORY_SECONDS") {
        Err(std::env::VarError::NotPresent) => Ok(3600.0),
        Err(e) => Err(format!("HRC_MEMORY_SECONDS: {e}")),
        Ok(v) => match v.trim().parse::<f64>() {
            Ok(s) if s.is_finite() && s > 0.0 => Ok(s),
            _ => Err(format!(
                "HRC_MEMORY_SECONDS: '{v}' is not a positive number of seconds"
            )),
        },
    }
}

fn main() -> ExitCode {
    // `cargo bench` passes `--bench` (and filters); this program takes no arguments.
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("memory bench: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run() -> Result<(), String> {
    let seconds = seconds()?;
    let out = std::env::temp_dir().join(format!("hrc-pipeline-memory-{}", std::process::id()));
    let mut config = Config {
        source: SourceConfig::sim("paper", 1, Some(seconds)),
        ..Config::default()
    };
    config.run.mode = RunMode::Fast;
    config.run.progress = false;
    config.run.out.clone_from(&out);
    let config = config.validate().map_err(|e| e.to_string())?;

    println!(
        "memory: paper scenario, seed 1, {seconds} s simulated ({:.0} frames), fast mode",
        seconds * FPS
    );
    let before = live_bytes();
    let control = Arc::new(Control::default());
    let t0 = Instant::now();
    let handle = {
        let control = Arc::clone(&control);
        thread::Builder::new()
            .name("hrc-memory-run".into())
            .spawn(move || run_configured(&config, control))
            .map_err(|e| format!("cannot start the run thread: {e}"))?
    };
    let mut samples = Vec::with_capacity(4096);
    samples.push(Sample {
        wall_s: 0.0,
        frames: 0,
        live: before,
    });
    while !handle.is_finished() {
        thread::sleep(SAMPLE_EVERY);
        samples.push(Sample {
            wall_s: t0.elapsed().as_secs_f64(),
            frames: control.assessed.load(Ordering::Relaxed),
            live: live_bytes(),
        });
    }
    let result = handle
        .join()
        .map_err(|_| "the run thread panicked".to_owned())?;
    let after_run = live_bytes();
    let outcome: Outcome = match result {
        Ok(o) => o,
        Err(e) => {
            let _ = std::fs::remove_dir_all(&out);
            return Err(format!("the run failed: {e}"));
        }
    };
    let summary = outcome.summary.clone();
    drop(outcome);
    let after_drop = live_bytes();
    // Nothing to do if it fails: the folder is in the temporary directory.
    let _ = std::fs::remove_dir_all(&out);
    if let Some(e) = &summary.error {
        return Err(format!("the run ended with an error: {e}"));
    }
    let total = summary.frames_assessed;
    if total == 0 {
        return Err("no frame was assessed".into());
    }

    // The samples taken while frames were assessed (the report is written after the last).
    let running: Vec<Sample> = samples
        .iter()
        .copied()
        .filter(|s| s.frames > 0 && s.frames < total)
        .collect();
    println!();
    println!(
        "{:>9} {:>10} {:>9} {:>11}",
        "frames", "sim min", "wall s", "live MiB"
    );
    if running.is_empty() {
        println!("(the run ended before the first sample)");
    }
    for i in 0..ROWS {
        let want = total * (i as u64 + 1) / ROWS as u64;
        let nearest = running
            .iter()
            .min_by_key(|s| s.frames.abs_diff(want))
            .copied();
        if let Some(s) = nearest
            && (i == 0 || s.frames.abs_diff(want) < total / (2 * ROWS as u64) + 1)
        {
            println!(
                "{:>9} {:>10.1} {:>9.2} {:>11.2}",
                s.frames,
                minutes(s.frames),
                s.wall_s,
                mib(s.live)
            );
        }
    }
    println!();
    println!(
        "samples                   {} every {SAMPLE_EVERY:?}",
        samples.len()
    );
    println!("live before the run       {:>10.2} MiB", mib(before));
    let peak = samples.iter().map(|s| s.live).max().unwrap_or(before);
    println!(
        "peak live (of samples)    {:>10.2} MiB ({peak} bytes)",
        mib(peak)
    );
    let at10 = running.iter().find(|s| s.frames * 10 >= total).copied();
    let end = running.last().copied();
    match (at10, end) {
        (Some(a), Some(b)) if b.frames > a.frames => {
            let hours = (b.frames - a.frames) as f64 / FPS / 3600.0;
            let growth = (b.live - a.live) as f64 / hours;
            println!(
                "live at 10 %              {:>10.2} MiB (frame {}, {:.1} sim min)",
                mib(a.live),
                a.frames,
                minutes(a.frames)
            );
            println!(
                "live at the end           {:>10.2} MiB (frame {}, {:.1} sim min)",
                mib(b.live),
                b.frames,
                minutes(b.frames)
            );
            println!(
                "growth per simulated hour {:>10.2} MiB ({:.0} bytes/h, {:.1} bytes/frame)",
                growth / MIB,
                growth,
                (b.live - a.live) as f64 / (b.frames - a.frames) as f64
            );
        }
        _ => println!("growth: too few samples while running (the run was too short)"),
    }
    // Single samples swing by several MiB (depth frames in flight in the queues); the
    // smallest sample of a window is the memory the run keeps.
    let floor = |lo: u64, hi: u64| {
        running
            .iter()
            .filter(|s| s.frames * 100 >= total * lo && s.frames * 100 < total * hi)
            .min_by_key(|s| s.live)
            .copied()
    };
    if let (Some(a), Some(b)) = (floor(5, 20), floor(85, 100))
        && b.frames > a.frames
    {
        let hours = (b.frames - a.frames) as f64 / FPS / 3600.0;
        println!(
            "floor 5-20 % / 85-100 %   {:>10.2} MiB / {:.2} MiB (frames {} / {}): {:.2} MiB per \
             simulated hour",
            mib(a.live),
            mib(b.live),
            a.frames,
            b.frames,
            (b.live - a.live) as f64 / hours / MIB
        );
    }
    println!(
        "live after the run        {:>10.2} MiB (outcome held), {:.2} MiB after dropping it",
        mib(after_run),
        mib(after_drop)
    );
    println!();
    println!("frames_assessed           {:>10}", summary.frames_assessed);
    println!("frames_captured           {:>10}", summary.frames_captured);
    println!("frames_dropped            {:>10}", summary.frames_dropped);
    println!("wall_s                    {:>10.2}", summary.wall_s);
    println!("throughput_fps            {:>10.1}", summary.throughput_fps);
    Ok(())
}
