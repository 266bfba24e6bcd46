//! The renderer: geometry, ground truth, determinism and the noise model's statistics.
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::indexing_slicing,
    clippy::print_stderr
)]

use hrc_volumetric::{BoxSpec, Camera, DepthNoise, Intrinsics, Scene};

fn overhead(noise: DepthNoise, seed: u64) -> Scene {
    let intr = Intrinsics::pinhole(320, 240, 300.0, 300.0, 159.5, 119.5);
    Scene {
        camera: Camera::tilted(intr, [0.0, 0.0, 0.0], 1.5, 0.0).unwrap(),
        boxes: vec![BoxSpec::on_floor([0.4, 0.2, 0.3], 0.0, 0.0, 0.0)],
        noise,
        depth_scale_m: 0.001,
        seed,
    }
}

#[test]
fn exact_depth_of_floor_and_box_top() {
    let frame = overhead(DepthNoise::none(), 1).render().unwrap();
    // The centre pixel sees the box top at 1.5 - 0.3 m, a corner pixel the floor at 1.5 m.
    assert_eq!(frame.depth_z16[120 * 320 + 160], 1200);
    assert_eq!(frame.depth_z16[0], 1500);
    // The box's projected size: 0.4 m at 1.2 m with f = 300 is 100 px; 0.2 m is 50 px.
    let mask = &frame.masks[0];
    let row: usize = (0..320).filter(|&x| mask[120 * 320 + x] != 0).count();
    let col: usize = (0..240).filter(|&y| mask[y * 320 + 160] != 0).count();
    assert_eq!((row.min(col), row.max(col)), (50, 100));
    let t = frame.truth[0];
    assert_eq!((t.length_m, t.width_m, t.height_m), (0.4, 0.2, 0.3));
    assert!((t.volume_m3 - 0.024).abs() < 1e-15);
    assert!((t.weight_kg(6000.0) - 4.0).abs() < 1e-12);
    assert_eq!(t.mask_pixels, mask.iter().filter(|m| **m != 0).count());
    assert!(!t.touches_border);
    // The floor plane in the camera frame: normal towards the camera, 1.5 m away.
    let f = frame.floor_in_camera;
    assert!((f.signed_distance([0.0; 3]) - 1.5).abs() < 1e-12);
}

#[test]
fn the_same_seed_renders_the_same_frame() {
    let a = overhead(DepthNoise::d435(), 42).render().unwrap();
    let b = overhead(DepthNoise::d435(), 42).render().unwrap();
    let c = overhead(DepthNoise::d435(), 43).render().unwrap();
    assert_eq!(a, b);
    assert_ne!(a.depth_z16, c.depth_z16);
    assert_eq!(a.masks, c.masks, "noise never changes the mask");
}

#[test]
fn noise_follows_the_d435_model() {
    let noise = DepthNoise {
        hole_probability: 0.05,
        ..DepthNoise::d435()
    };
    let scene = Scene {
        boxes: vec![],
        ..overhead(noise, 9)
    };
    let frame = scene.render().unwrap();
    let n = frame.depth_z16.len() as f64;
    let holes = frame.depth_z16.iter().filter(|d| **d == 0).count() as f64;
    assert!(
        (holes / n - 0.05).abs() < 0.005,
        "hole fraction {}",
        holes / n
    );
    // On the bare floor at 1.5 m, the error's spread is sigma_z(1.5 m) = 8.5 mm.
    let valid: Vec<f64> = frame
        .depth_z16
        .iter()
        .filter(|d| **d > 0)
        .map(|&d| f64::from(d) * 0.001 - 1.5)
        .collect();
    let mean = valid.iter().sum::<f64>() / valid.len() as f64;
    let sd = (valid.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / valid.len() as f64).sqrt();
    let expected = noise.sigma_m(1.5);
    assert!((expected - 0.008_49).abs() < 1e-4, "{expected}");
    assert!(mean.abs() < 2e-4, "mean error {mean}");
    assert!(
        (sd - expected).abs() < 0.03 * expected,
        "sd {sd} vs {expected}"
    );
}

#[test]
fn edges_get_flying_pixels_and_holes() {
    let noise = DepthNoise {
        subpixel: 0.0,
        hole_probability: 0.0,
        ..DepthNoise::d435()
    };
    let frame = overhead(noise, 3).render().unwrap();
    let clean = overhead(DepthNoise::none(), 3).render().unwrap();
    let (mut flying, mut edge_holes, mut elsewhere) = (0, 0, 0);
    for (i, (&d, &c)) in frame.depth_z16.iter().zip(&clean.depth_z16).enumerate() {
        if d == c {
            continue;
        }
        let (x, y) = (i % 320, i / 320);
        let near_edge = [(-1i64, 0i64), (1, 0), (0, -1), (0, 1)]
            .iter()
            .any(|(dx, dy)| {
                let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                (0..320).contains(&nx)
                    && (0..240).contains(&ny)
                    && clean.depth_z16[(ny * 320 + nx) as usize].abs_diff(c) > 20
            });
        match (near_edge, d) {
            (true, 0) => edge_holes += 1,
            (true, _) => {
                // A flying pixel lies between its own depth and the other side of the edge.
                assert!(d.abs_diff(c) <= 150, "pixel {x},{y}: {d} vs {c}");
                flying += 1
            }
            (false, _) => elsewhere += 1,
        }
    }
    eprintln!("flying {flying}, edge holes {edge_holes}");
    assert_eq!(elsewhere, 0);
    assert!(flying > 50 && edge_holes > 30);
}

#[test]
fn bad_scenes_are_errors() {
    let mut s = overhead(DepthNoise::none(), 1);
    s.boxes[0].size_m[1] = -0.1;
    assert!(
        s.render()
            .unwrap_err()
            .to_string()
            .contains("box 0 has size")
    );
    let mut s = overhead(DepthNoise::none(), 1);
    s.noise.hole_probability = 1.5;
    assert!(
        s.render()
            .unwrap_err()
            .to_string()
            .contains("hole_probability")
    );
    let mut s = overhead(DepthNoise::none(), 1);
    s.depth_scale_m = 0.0;
    assert!(s.render().is_err());
    assert!(Camera::looking_at(Intrinsics::d435_colour_640x480(), [1.0; 3], [1.0; 3]).is_none());
}
