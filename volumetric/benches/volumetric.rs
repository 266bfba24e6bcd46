//! Criterion benchmarks of the hot paths: one estimate from a 640 x 480 frame with a
//! 10,000-pixel mask (metric, metric with lens distortion, paper), and rendering a frame.
#![allow(
    missing_docs,
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::indexing_slicing,
    clippy::print_stderr
)]

use criterion::{Criterion, criterion_group, criterion_main};
use hrc_volumetric::{
    BoxSpec, Camera, Config, DepthImage, DepthNoise, Distortion, Estimator, Intrinsics, Mask, Mode,
    Region, Scene,
};
use std::hint::black_box;

fn scene(intrinsics: Intrinsics) -> Scene {
    // 0.30 x 0.25 x 0.20 m seen from 1.68 m: about 10,000 mask pixels.
    Scene {
        camera: Camera::tilted(intrinsics, [0.0, 0.0, 0.2], 1.68, 0.0).unwrap(),
        boxes: vec![BoxSpec::on_floor([0.30, 0.25, 0.20], 0.0, 0.0, 0.35)],
        noise: DepthNoise::d435(),
        depth_scale_m: 0.001,
        seed: 11,
    }
}

fn bench_estimate(c: &mut Criterion) {
    let plain = Intrinsics::d435_colour_640x480();
    let distorted = Intrinsics {
        model: Distortion::BrownConrady,
        coeffs: [0.02, -0.01, 0.0005, -0.0004, 0.0],
        ..plain
    };
    for (name, intr, mode) in [
        ("estimate_metric_640x480_10k_mask", plain, Mode::Metric),
        (
            "estimate_metric_brown_conrady_640x480_10k_mask",
            distorted,
            Mode::Metric,
        ),
        ("estimate_paper_640x480_10k_mask", plain, Mode::Paper),
    ] {
        let frame = scene(intr).render().unwrap();
        eprintln!("{name}: mask of {} pixels", frame.truth[0].mask_pixels);
        let depth = DepthImage::z16(&frame.depth_z16, frame.width, frame.height, 0.001).unwrap();
        let mask = Mask::new(&frame.masks[0], frame.width, frame.height).unwrap();
        let mut estimator = Estimator::new(Config {
            mode,
            dmax_m: Some(1.88),
            ..Config::default()
        })
        .unwrap();
        c.bench_function(name, |b| {
            b.iter(|| {
                estimator
                    .estimate(
                        black_box(&depth),
                        black_box(Region::Mask(mask)),
                        black_box(&intr),
                    )
                    .unwrap()
            })
        });
    }
}

fn bench_render(c: &mut Criterion) {
    let s = scene(Intrinsics::d435_colour_640x480());
    c.bench_function("render_640x480_one_box_d435_noise", |b| {
        b.iter(|| black_box(&s).render().unwrap())
    });
}

criterion_group!(benches, bench_estimate, bench_render);
criterion_main!(benches);
