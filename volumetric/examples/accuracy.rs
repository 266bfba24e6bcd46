//! The accuracy benchmark of the README: `cargo run --release -p hrc-volumetric --example accuracy`.
#![allow(clippy::print_stdout, clippy::print_stderr)]
use hrc_volumetric::accuracy::{Case, Grid, Outcome, run_case, summarise};
use hrc_volumetric::{DepthNoise, Mode};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let quick = std::env::args().any(|a| a == "--quick");
    let grid = if quick { Grid::corners() } else { Grid::full() };
    let cases = grid.cases();
    println!(
        "{} cases (sides {:?} m, distances {:?} m, tilts {:?} deg, yaws {:?} deg), D435 noise on",
        cases.len(),
        grid.sides_m,
        grid.distances_m,
        grid.tilts_deg,
        grid.yaws_deg
    );
    println!();
    println!(
        "| Mode | Camera | Measured | Out of view | Failed | Mean E | Median E | 95th pct E | Max E | Within 2 sigma |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for mode in [Mode::Metric, Mode::Paper] {
        let mut all = Vec::new();
        for tilt in &grid.tilts_deg {
            let subset: Vec<_> = cases
                .iter()
                .filter(|c| c.tilt_deg == *tilt)
                .copied()
                .collect();
            let outcomes = run_parallel(&subset, mode)?;
            for (case, o) in subset.iter().zip(&outcomes) {
                if let Outcome::Failed(e) = o {
                    eprintln!("failed: {case:?}: {e}");
                }
            }
            row(mode, &format!("tilt {tilt} deg"), &outcomes);
            all.extend(outcomes);
        }
        row(mode, "all", &all);
    }
    Ok(())
}

/// Runs the cases on every core, keeping their order.
fn run_parallel(cases: &[Case], mode: Mode) -> Result<Vec<Outcome>, hrc_volumetric::Error> {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let chunk = cases.len().div_ceil(threads).max(1);
    std::thread::scope(|scope| {
        let handles: Vec<_> = cases
            .chunks(chunk)
            .map(|part| {
                scope.spawn(move || {
                    part.iter()
                        .map(|c| run_case(c, DepthNoise::d435(), mode))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        let mut out = Vec::with_capacity(cases.len());
        for h in handles {
            for r in h.join().unwrap_or_default() {
                out.push(r?);
            }
        }
        Ok(out)
    })
}

fn row(mode: Mode, camera: &str, outcomes: &[Outcome]) {
    let s = summarise(outcomes);
    println!(
        "| {mode:?} | {camera} | {} | {} | {} | {:.2} % | {:.2} % | {:.2} % | {:.2} % | {:.0} % |",
        s.measured,
        s.out_of_view,
        s.failed,
        s.mean_percent,
        s.median_percent,
        s.p95_percent,
        s.max_percent,
        s.within_2_sigma * 100.0
    );
}
