//! The pipeline embedded as a library: the simulated workcell (the paper's scenario) for N
//! seconds in fast mode, then the figures read from the summary.
//!
//! ```sh
//! cargo run -p hrc-examples --example embedded -- 30
//! ```
#![allow(clippy::print_stdout)]

use std::sync::Arc;

use hrc_pipeline::config::{Config, RunMode, SourceConfig};
use hrc_pipeline::control::Control;
use hrc_pipeline::launch::run_configured;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let seconds: f64 = match std::env::args().nth(1) {
        Some(s) => s.parse().map_err(|e| format!("seconds '{s}': {e}"))?,
        None => 30.0,
    };
    let mut config = Config {
        source: SourceConfig::sim("paper", 1, Some(seconds)),
        ..Config::default()
    };
    config.run.mode = RunMode::Fast;
    config.run.out = std::env::temp_dir().join("hrc-example-embedded");
    let outcome = run_configured(&config.validate()?, Arc::new(Control::default()))?;
    let s = &outcome.summary;
    println!(
        "{} frames ({:.0} s) in {:.2} s wall: {:.0} frames/s",
        s.frames_assessed, s.sensor_span_s, s.wall_s, s.throughput_fps
    );
    println!(
        "OWAS agreement with the ground truth {:.1} %, class shares {:.1} / {:.1} / {:.1} / {:.1} %",
        s.owas.agreement * 100.0,
        s.paper.owas_class_share_pct[0],
        s.paper.owas_class_share_pct[1],
        s.paper.owas_class_share_pct[2],
        s.paper.owas_class_share_pct[3]
    );
    println!(
        "grasp intention {}/{} trials, volumetric weight error {:.2} % over {} parcels, {} robot takeovers",
        s.grasp.correct,
        s.grasp.trials,
        s.volumetric.mean_error_pct,
        s.volumetric.measurements,
        s.decision.responses
    );
    println!("report: {}", outcome.report_dir.display());
    Ok(())
}
