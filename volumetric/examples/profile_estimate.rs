//! Runs the benchmark's metric estimate in a loop, for a profiler:
//! `cargo build --profile profiling -p hrc-volumetric --example profile_estimate`.
#![allow(clippy::print_stdout)]
use hrc_volumetric::{
    BoxSpec, Camera, Config, DepthImage, DepthNoise, Estimator, Intrinsics, Mask, Region, Scene,
};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let intr = Intrinsics::d435_colour_640x480();
    let scene = Scene {
        camera: Camera::tilted(intr, [0.0, 0.0, 0.2], 1.68, 0.0).ok_or("camera")?,
        boxes: vec![BoxSpec::on_floor([0.30, 0.25, 0.20], 0.0, 0.0, 0.35)],
        noise: DepthNoise::d435(),
        depth_scale_m: 0.001,
        seed: 11,
    };
    let frame = scene.render()?;
    let depth = DepthImage::z16(&frame.depth_z16, frame.width, frame.height, 0.001)?;
    let mask = Mask::new(
        frame.masks.first().ok_or("mask")?,
        frame.width,
        frame.height,
    )?;
    let mut estimator = Estimator::new(Config::default())?;
    let start = std::time::Instant::now();
    let n = 2000;
    let mut w = 0.0;
    for _ in 0..n {
        w += estimator
            .estimate(&depth, Region::Mask(mask), &intr)?
            .weight_kg;
    }
    println!(
        "{:.1} us per estimate (weight {:.4} kg)",
        start.elapsed().as_secs_f64() * 1e6 / f64::from(n),
        w / f64::from(n)
    );
    Ok(())
}
