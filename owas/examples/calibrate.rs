//! Fits the weighted score's weights and thresholds to the standard OWAS table and prints
//! them with the agreement, so the crate's defaults can be re-derived:
//!
//! ```text
//! cargo run --release -p hrc-owas --example calibrate
//! ```
#![allow(clippy::print_stdout)]

use hrc_owas::score::{CalibrationGrid, calibrate};

fn main() -> Result<(), hrc_owas::Error> {
    let grid = CalibrationGrid::default();
    let fit = calibrate(&grid)?;
    let w = fit.score.weights();
    let a = fit.agreement;
    println!(
        "grid: back = {}, others {}..={} in {} steps",
        grid.back, grid.min, grid.max, grid.steps
    );
    println!(
        "weights: back {} arms {} legs {} load {}",
        w.back, w.arms, w.legs, w.load
    );
    println!("thresholds: {:?}", fit.score.thresholds());
    println!(
        "agreement: {}/{} = {:.1} %",
        a.matching,
        a.total,
        100.0 * a.rate()
    );
    println!("confusion (rows: table category 1-4, columns: score category 1-4):");
    for row in a.confusion {
        println!("  {row:?}");
    }
    Ok(())
}
