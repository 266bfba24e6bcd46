//! The estimator on rendered scenes: accuracy, robustness and every error.
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::indexing_slicing,
    clippy::print_stderr
)]

use hrc_volumetric::accuracy::{Case, Grid, Outcome, run_case, summarise};
use hrc_volumetric::{
    BoxSpec, Camera, Config, DepthImage, DepthNoise, Distortion, Error, Estimator, Intrinsics,
    Mask, Mode, PixelBox, Plane, Region, Rendering, Scene, estimate,
};

fn scene(size: [f64; 3], distance: f64, tilt_deg: f64, yaw_deg: f64, noise: DepthNoise) -> Scene {
    let intr = Intrinsics::d435_colour_640x480();
    Scene {
        camera: Camera::tilted(intr, [0.0, 0.0, size[2]], distance, tilt_deg.to_radians()).unwrap(),
        boxes: vec![BoxSpec::on_floor(size, 0.0, 0.0, yaw_deg.to_radians())],
        noise,
        depth_scale_m: 0.001,
        seed: 7,
    }
}

fn measure(
    frame: &Rendering,
    intr: &Intrinsics,
    config: Config,
) -> Result<hrc_volumetric::Estimate, Error> {
    let depth = DepthImage::z16(
        &frame.depth_z16,
        frame.width,
        frame.height,
        frame.depth_scale_m,
    )?;
    let mask = Mask::new(&frame.masks[0], frame.width, frame.height)?;
    estimate(&depth, Region::Mask(mask), intr, &config)
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b
}

#[test]
fn exact_depth_straight_down_measures_the_box() {
    let s = scene([0.40, 0.30, 0.25], 1.2, 0.0, 0.0, DepthNoise::none());
    let frame = s.render().unwrap();
    let e = measure(&frame, &s.camera.intrinsics, Config::default()).unwrap();
    eprintln!("{e:?}");
    assert!(rel(e.length_m, 0.40) < 0.005, "length {}", e.length_m);
    assert!(rel(e.width_m, 0.30) < 0.005, "width {}", e.width_m);
    assert!((e.height_m - 0.25).abs() < 0.001, "height {}", e.height_m);
    assert!(
        rel(e.weight_kg, 0.40 * 0.30 * 0.25 * 1e6 / 6000.0) < 0.01,
        "weight {}",
        e.weight_kg
    );
    assert!(
        rel(e.footprint_m2, 0.12) < 0.01,
        "footprint {}",
        e.footprint_m2
    );
    assert!((e.volume_cm3 - e.volume_m3 * 1e6).abs() < 1e-6);
    assert_eq!(e.mode, Mode::Metric);
    // The fitted plane is the floor.
    let p = e.support_plane.unwrap();
    let f = frame.floor_in_camera;
    let dot: f64 = p.normal.iter().zip(f.normal).map(|(a, b)| a * b).sum();
    assert!(
        dot > 0.99999,
        "plane normal {:?} vs floor {:?}",
        p.normal,
        f.normal
    );
    assert!((p.offset_m - f.offset_m).abs() < 0.001);
}

#[test]
fn tilted_camera_and_rotated_box_with_noise() {
    let s = scene([0.50, 0.20, 0.35], 1.6, 30.0, 35.0, DepthNoise::d435());
    let frame = s.render().unwrap();
    let e = measure(&frame, &s.camera.intrinsics, Config::default()).unwrap();
    eprintln!("{e:?}");
    assert!(rel(e.length_m, 0.50) < 0.02, "length {}", e.length_m);
    assert!(rel(e.width_m, 0.20) < 0.03, "width {}", e.width_m);
    assert!((e.height_m - 0.35).abs() < 0.005, "height {}", e.height_m);
    let truth = 0.5 * 0.2 * 0.35 * 1e6 / 6000.0;
    assert!(
        rel(e.weight_kg, truth) < 0.04,
        "weight {} vs {truth}",
        e.weight_kg
    );
    assert!(e.weight_uncertainty_kg > 0.0 && e.weight_uncertainty_kg < 0.1 * truth);
    assert!(e.valid_pixels > 1000 && e.support_pixels > 1000);
}

#[test]
fn the_corner_grid_is_within_three_percent_on_average() {
    // The extremes of the README's grid (15 and 60 cm sides, 0.8 and 2.0 m, straight down
    // and tilted by 30 degrees, two yaws), with the D435 noise model on.
    let outcomes: Vec<Outcome> = Grid::corners()
        .cases()
        .iter()
        .map(|c| run_case(c, DepthNoise::d435(), Mode::Metric).unwrap())
        .collect();
    let s = summarise(&outcomes);
    eprintln!("{s:?}");
    assert_eq!(s.failed, 0);
    assert!(s.measured >= 30, "{s:?}");
    assert!(s.mean_percent <= 3.0, "{s:?}");
    assert!(s.max_percent <= 6.0, "{s:?}");
    // The stated uncertainty means something: most errors lie within two of it.
    assert!(s.within_2_sigma >= 0.8, "{s:?}");
}

#[test]
fn paper_mode_follows_the_papers_formula() {
    let s = scene([0.40, 0.30, 0.25], 1.2, 0.0, 0.0, DepthNoise::none());
    let frame = s.render().unwrap();
    let intr = s.camera.intrinsics;
    let dmax = 1.45;
    let e = measure(
        &frame,
        &intr,
        Config {
            mode: Mode::Paper,
            dmax_m: Some(dmax),
            ..Config::default()
        },
    )
    .unwrap();
    // Recompute by hand: the mask's bounding box, the mean depth in it, sides at that depth.
    let mask = Mask::new(&frame.masks[0], frame.width, frame.height).unwrap();
    let b = mask.bounding_box().unwrap();
    let (mut n, mut sum) = (0.0, 0.0);
    for y in b.y..b.y + b.height {
        for x in b.x..b.x + b.width {
            let d = frame.depth_z16[(y * frame.width + x) as usize];
            if d > 0 {
                n += 1.0;
                sum += f64::from(d) * 0.001;
            }
        }
    }
    let d_object = sum / n;
    let area = f64::from(b.width) * d_object / 615.0 * f64::from(b.height) * d_object / 615.0;
    let volume = area * (dmax - d_object);
    assert!(
        rel(e.volume_m3, volume) < 1e-9,
        "{} vs {volume}",
        e.volume_m3
    );
    assert!(rel(e.weight_kg, volume * 1e6 / 6000.0) < 1e-9);
    assert!((e.height_m - (dmax - d_object)).abs() < 1e-9);
    assert_eq!(e.mode, Mode::Paper);
    // Paper mode needs Dmax.
    let err = measure(
        &frame,
        &intr,
        Config {
            mode: Mode::Paper,
            ..Config::default()
        },
    )
    .unwrap_err();
    assert!(err.to_string().contains("Dmax"), "{err}");
    let err = measure(
        &frame,
        &intr,
        Config {
            mode: Mode::Paper,
            dmax_m: Some(0.5),
            ..Config::default()
        },
    )
    .unwrap_err();
    assert!(matches!(err, Error::Geometry(_)), "{err}");
}

#[test]
fn the_factor_divides_the_volume() {
    let s = scene([0.30, 0.30, 0.30], 1.0, 0.0, 10.0, DepthNoise::none());
    let frame = s.render().unwrap();
    let a = measure(&frame, &s.camera.intrinsics, Config::default()).unwrap();
    let b = measure(
        &frame,
        &s.camera.intrinsics,
        Config {
            factor_cm3_per_kg: 5000.0,
            ..Config::default()
        },
    )
    .unwrap();
    let c = measure(
        &frame,
        &s.camera.intrinsics,
        Config {
            factor_cm3_per_kg: 4000.0,
            ..Config::default()
        },
    )
    .unwrap();
    assert_eq!(a.volume_m3, b.volume_m3);
    assert!((a.weight_kg * 6000.0 - b.weight_kg * 5000.0).abs() < 1e-9);
    assert!((c.weight_kg - a.volume_cm3 / 4000.0).abs() < 1e-12);
}

#[test]
fn a_given_plane_is_used_as_is() {
    let s = scene([0.40, 0.30, 0.25], 1.2, 30.0, 0.0, DepthNoise::d435());
    let frame = s.render().unwrap();
    let plane = frame.floor_in_camera;
    let e = measure(
        &frame,
        &s.camera.intrinsics,
        Config {
            support_plane: Some(plane),
            ..Config::default()
        },
    )
    .unwrap();
    assert_eq!(e.support_pixels, 0);
    assert_eq!(e.support_plane, Some(plane));
    assert!(rel(e.weight_kg, 5.0) < 0.03, "{}", e.weight_kg);
}

#[test]
fn a_bounding_box_region_finds_the_parcel_above_the_plane() {
    let s = scene([0.40, 0.30, 0.25], 1.2, 0.0, 0.0, DepthNoise::d435());
    let frame = s.render().unwrap();
    let mask = Mask::new(&frame.masks[0], frame.width, frame.height).unwrap();
    let b = mask.bounding_box().unwrap();
    let grown = PixelBox {
        x: b.x - 5,
        y: b.y - 5,
        width: b.width + 10,
        height: b.height + 10,
    };
    let depth = DepthImage::z16(&frame.depth_z16, frame.width, frame.height, 0.001).unwrap();
    let e = estimate(
        &depth,
        Region::Box(grown),
        &s.camera.intrinsics,
        &Config::default(),
    )
    .unwrap();
    assert!(rel(e.weight_kg, 5.0) < 0.05, "{e:?}");
}

#[test]
fn flying_pixels_holes_and_clutter_are_ignored() {
    // Heavy edge noise and many holes.
    let noise = DepthNoise {
        hole_probability: 0.2,
        flying_probability: 0.8,
        edge_hole_probability: 0.1,
        ..DepthNoise::d435()
    };
    let s = scene([0.40, 0.30, 0.25], 1.2, 30.0, 20.0, noise);
    let mut frame = s.render().unwrap();
    // Clutter on the support ring: a third of it stands 10 cm closer.
    let mask = frame.masks[0].clone();
    let w = frame.width as usize;
    for (i, d) in frame.depth_z16.iter_mut().enumerate() {
        let (x, y) = (i % w, i / w);
        let near_mask = (x.saturating_sub(12)..x + 12)
            .any(|xx| xx < w && mask.get(y * w + xx).is_some_and(|m| *m != 0));
        if !near_mask && mask[i] == 0 && x % 3 == 0 {
            *d = d.saturating_sub(100);
        }
    }
    let e = measure(&frame, &s.camera.intrinsics, Config::default()).unwrap();
    assert!(rel(e.weight_kg, 5.0) < 0.04, "{e:?}");
}

#[test]
fn the_estimator_is_deterministic_and_reusable() {
    let s = scene([0.25, 0.20, 0.15], 1.5, 30.0, 10.0, DepthNoise::d435());
    let frame = s.render().unwrap();
    let depth = DepthImage::z16(&frame.depth_z16, frame.width, frame.height, 0.001).unwrap();
    let mask = Mask::new(&frame.masks[0], frame.width, frame.height).unwrap();
    let mut est = Estimator::new(Config::default()).unwrap();
    let a = est
        .estimate(&depth, Region::Mask(mask), &s.camera.intrinsics)
        .unwrap();
    let b = est
        .estimate(&depth, Region::Mask(mask), &s.camera.intrinsics)
        .unwrap();
    assert_eq!(a, b);
    assert_eq!(
        a,
        estimate(
            &depth,
            Region::Mask(mask),
            &s.camera.intrinsics,
            &Config::default()
        )
        .unwrap()
    );
}

#[test]
fn metre_depth_and_distorted_cameras() {
    let mut intr = Intrinsics::d435_colour_640x480();
    intr.model = Distortion::BrownConrady;
    intr.coeffs = [0.02, -0.01, 0.0005, -0.0004, 0.0];
    let s = Scene {
        camera: Camera::tilted(intr, [0.0, 0.0, 0.3], 1.3, 0.4).unwrap(),
        boxes: vec![BoxSpec::on_floor([0.45, 0.35, 0.3], 0.0, 0.0, 0.3)],
        noise: DepthNoise::none(),
        depth_scale_m: 0.001,
        seed: 1,
    };
    let frame = s.render().unwrap();
    let metres: Vec<f32> = frame
        .depth_z16
        .iter()
        .map(|&d| f32::from(d) * 0.001)
        .collect();
    let depth = DepthImage::metres(&metres, frame.width, frame.height).unwrap();
    let mask = Mask::new(&frame.masks[0], frame.width, frame.height).unwrap();
    let e = estimate(&depth, Region::Mask(mask), &intr, &Config::default()).unwrap();
    let truth = 0.45 * 0.35 * 0.3 * 1e6 / 6000.0;
    assert!(
        rel(e.weight_kg, truth) < 0.015,
        "{} vs {truth}",
        e.weight_kg
    );
}

#[test]
fn errors_say_what_is_wrong() {
    let s = scene([0.40, 0.30, 0.25], 1.2, 0.0, 0.0, DepthNoise::none());
    let frame = s.render().unwrap();
    let intr = s.camera.intrinsics;
    let depth = DepthImage::z16(&frame.depth_z16, frame.width, frame.height, 0.001).unwrap();
    let cfg = Config::default();

    // Size mismatches.
    let small = vec![255u8; 320 * 240];
    let mask = Mask::new(&small, 320, 240).unwrap();
    let err = estimate(&depth, Region::Mask(mask), &intr, &cfg).unwrap_err();
    assert_eq!(err.to_string(), "mask is 320 x 240 but depth is 640 x 480");
    let other = Intrinsics {
        width: 1280,
        height: 720,
        ..intr
    };
    let mask = Mask::new(&frame.masks[0], 640, 480).unwrap();
    let err = estimate(&depth, Region::Mask(mask), &other, &cfg).unwrap_err();
    assert_eq!(
        err.to_string(),
        "depth is 640 x 480 but intrinsics is 1280 x 720"
    );

    // Buffers that do not hold the image.
    let err = Mask::new(&small, 640, 480).unwrap_err();
    assert!(
        err.to_string().starts_with("mask: buffer of 76800 values"),
        "{err}"
    );
    let err = DepthImage::z16(&frame.depth_z16, 640, 480, -1.0).unwrap_err();
    assert_eq!(err, Error::DepthScale(-1.0));

    // An empty mask, a mask at the border.
    let empty = vec![0u8; 640 * 480];
    let err = estimate(
        &depth,
        Region::Mask(Mask::new(&empty, 640, 480).unwrap()),
        &intr,
        &cfg,
    )
    .unwrap_err();
    assert_eq!(err, Error::EmptyMask);
    let mut border = frame.masks[0].clone();
    border[640 * 200] = 255;
    let err = estimate(
        &depth,
        Region::Mask(Mask::new(&border, 640, 480).unwrap()),
        &intr,
        &cfg,
    )
    .unwrap_err();
    assert_eq!(err, Error::MaskTouchesBorder { side: "left" });

    // No depth on the parcel.
    let mut holes = frame.depth_z16.clone();
    for (d, m) in holes.iter_mut().zip(&frame.masks[0]) {
        if *m != 0 {
            *d = 0;
        }
    }
    let depth_holes = DepthImage::z16(&holes, 640, 480, 0.001).unwrap();
    let err = estimate(
        &depth_holes,
        Region::Mask(Mask::new(&frame.masks[0], 640, 480).unwrap()),
        &intr,
        &cfg,
    )
    .unwrap_err();
    assert!(
        matches!(
            err,
            Error::TooFewValidPixels {
                region: "parcel top",
                found: 0,
                needed: 50
            }
        ),
        "{err}"
    );
    assert_eq!(
        err.to_string(),
        "too few valid depth pixels on the parcel top: 0 found, 50 needed"
    );

    // No depth around it.
    let mut no_floor = frame.depth_z16.clone();
    for (d, m) in no_floor.iter_mut().zip(&frame.masks[0]) {
        if *m == 0 {
            *d = 0;
        }
    }
    let depth_nf = DepthImage::z16(&no_floor, 640, 480, 0.001).unwrap();
    let err = estimate(
        &depth_nf,
        Region::Mask(Mask::new(&frame.masks[0], 640, 480).unwrap()),
        &intr,
        &cfg,
    )
    .unwrap_err();
    assert!(
        matches!(
            err,
            Error::TooFewValidPixels {
                region: "support ring",
                ..
            }
        ),
        "{err}"
    );

    // A support ring that is no plane: random depths.
    let mut chaos = frame.depth_z16.clone();
    for (i, (d, m)) in chaos.iter_mut().zip(&frame.masks[0]).enumerate() {
        if *m == 0 {
            *d = 500 + ((i as u64 * 2654435761) % 1500) as u16;
        }
    }
    let depth_chaos = DepthImage::z16(&chaos, 640, 480, 0.001).unwrap();
    let err = estimate(
        &depth_chaos,
        Region::Mask(Mask::new(&frame.masks[0], 640, 480).unwrap()),
        &intr,
        &cfg,
    )
    .unwrap_err();
    assert!(matches!(err, Error::DegeneratePlane(_)), "{err}");

    // A box outside the image, bad intrinsics, bad settings.
    let err = estimate(
        &depth,
        Region::Box(PixelBox {
            x: 600,
            y: 10,
            width: 100,
            height: 10,
        }),
        &intr,
        &cfg,
    )
    .unwrap_err();
    assert!(matches!(err, Error::BoundingBox { .. }), "{err}");
    let bad = Intrinsics { fx: 0.0, ..intr };
    let err = estimate(
        &depth,
        Region::Mask(Mask::new(&frame.masks[0], 640, 480).unwrap()),
        &bad,
        &cfg,
    )
    .unwrap_err();
    assert_eq!(
        err.to_string(),
        "invalid intrinsics: fx = 0 (must be positive and finite)"
    );
    let err = Estimator::new(Config {
        factor_cm3_per_kg: 0.0,
        ..cfg
    })
    .unwrap_err();
    assert!(err.to_string().contains("factor_cm3_per_kg"), "{err}");
    let err = Estimator::new(Config {
        support_plane: Some(Plane {
            normal: [0.0, 0.0, 2.0],
            offset_m: 1.0,
        }),
        ..cfg
    })
    .unwrap_err();
    assert!(err.to_string().contains("support_plane"), "{err}");
    let err = "fisheye".parse::<Distortion>().unwrap_err();
    assert_eq!(
        err.to_string(),
        "unknown distortion model \"fisheye\": expected none, brown_conrady or inverse_brown_conrady"
    );
}

#[test]
fn a_parcel_seen_from_below_its_top_is_an_error() {
    // A camera level with a tall box's top cannot see the top face.
    let case = Case {
        size_m: [0.3, 0.3, 0.3],
        distance_m: 1.0,
        tilt_deg: 0.0,
        yaw_deg: 0.0,
        seed: 1,
    };
    let s = hrc_volumetric::accuracy::scene(&case, DepthNoise::none()).unwrap();
    let frame = s.render().unwrap();
    let plane = frame.floor_in_camera;
    // Claim the support plane is 1.5 m above the real one: the parcel is "below" it.
    let lifted = plane.raised(1.5).facing([0.0; 3]);
    let err = measure(
        &frame,
        &s.camera.intrinsics,
        Config {
            support_plane: Some(lifted),
            ..Config::default()
        },
    )
    .unwrap_err();
    assert!(
        matches!(err, Error::DegeneratePlane(_) | Error::Geometry(_)),
        "{err}"
    );
}
