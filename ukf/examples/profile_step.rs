//! Runs many tracker steps, for profilers: `cargo run --release -p hrc-ukf --example
//! profile_step -- paper|per-body|quaternion [steps]`.
#![allow(clippy::print_stdout, clippy::unwrap_used, clippy::indexing_slicing)]

use hrc_ukf::scenario::{self, Corruption};
use hrc_ukf::tracker::{FilterLayout, PAPER_DT_S, Tracker, TrackerModel};

fn main() -> hrc_ukf::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let (model, layout) = match args.get(1).map(String::as_str) {
        Some("per-body") => (TrackerModel::Paper, FilterLayout::PerBody),
        Some("quaternion") => (TrackerModel::Quaternion, FilterLayout::PerBody),
        _ => (TrackerModel::Paper, FilterLayout::Joint),
    };
    let steps: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(3000);
    let s = scenario::lifting(
        300,
        7,
        Corruption {
            position_noise_m: 0.005,
            orientation_noise_rad: 0.01,
            flip_period: 0,
        },
    );
    let start = std::time::Instant::now();
    let mut done = 0;
    while done < steps {
        let mut t = Tracker::with_layout(model, layout, &s.rows[0].z)?;
        for row in &s.rows[1..] {
            t.step(PAPER_DT_S, &row.omega_radps, &row.z)?;
            done += 1;
        }
    }
    println!(
        "{:.2} us per step",
        start.elapsed().as_secs_f64() * 1e6 / done as f64
    );
    Ok(())
}
