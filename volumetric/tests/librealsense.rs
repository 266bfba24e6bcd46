//! Deprojection and projection against librealsense itself: `pyrealsense2` 2.59.1 output
//! committed by `volumetric/reference/make_fixtures.py`.
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::indexing_slicing,
    clippy::print_stderr
)]

use hrc_volumetric::{Distortion, Intrinsics};

fn camera(model: &str, coeffs: [f32; 5]) -> Intrinsics {
    let model = match model {
        "none" => Distortion::None,
        "inverse_brown_conrady" => Distortion::InverseBrownConrady,
        _ => Distortion::BrownConrady,
    };
    Intrinsics {
        width: 640,
        height: 480,
        ppx: 321.4375,
        ppy: 238.8125,
        fx: 615.0 + 35.0 / 128.0,  // 615.2734375, exact in f32
        fy: 614.0 + 127.0 / 128.0, // 614.9921875
        model,
        coeffs,
    }
}

fn rows(text: &str) -> Vec<(String, Vec<f32>)> {
    text.lines()
        .skip(1)
        .map(|line| {
            let mut fields = line.split(',');
            let name = fields.next().unwrap().to_owned();
            (name, fields.map(|f| f.parse::<f32>().unwrap()).collect())
        })
        .collect()
}

/// Distance in units in the last place.
fn ulps(a: f32, b: f32) -> u32 {
    if a == b {
        return 0;
    }
    let (ia, ib) = (a.to_bits() as i32, b.to_bits() as i32);
    let key = |i: i32| if i < 0 { i32::MIN - i } else { i };
    key(ia).abs_diff(key(ib))
}

#[test]
fn deprojection_matches_librealsense_bit_for_bit() {
    let data = rows(include_str!("fixtures/librealsense_deproject.csv"));
    assert_eq!(data.len(), 4 * 7 * 7 * 3);
    let mut worst = 0;
    for (name, v) in &data {
        let intr = camera(name, [v[0], v[1], v[2], v[3], v[4]]);
        let got = intr.deproject([v[5], v[6]], v[7]);
        for k in 0..3 {
            let u = ulps(got[k], v[8 + k]);
            worst = worst.max(u);
            assert!(
                u == 0,
                "{name} pixel ({}, {}) depth {}: axis {k}: {} vs librealsense {}",
                v[5],
                v[6],
                v[7],
                got[k],
                v[8 + k]
            );
        }
    }
    eprintln!("worst deprojection difference: {worst} ulp");
}

#[test]
fn projection_matches_librealsense_bit_for_bit() {
    let data = rows(include_str!("fixtures/librealsense_project.csv"));
    assert_eq!(data.len(), 4 * 5 * 6 * 3);
    let mut worst = 0;
    for (name, v) in &data {
        let intr = camera(name, [v[0], v[1], v[2], v[3], v[4]]);
        let got = intr.project([v[5], v[6], v[7]]);
        for k in 0..2 {
            let u = ulps(got[k], v[8 + k]);
            worst = worst.max(u);
            assert!(
                u == 0,
                "{name} point ({}, {}, {}): axis {k}: {} vs librealsense {}",
                v[5],
                v[6],
                v[7],
                got[k],
                v[8 + k]
            );
        }
    }
    eprintln!("worst projection difference: {worst} ulp");
}

#[test]
fn deprojection_undoes_projection_for_brown_conrady() {
    // librealsense's ten iterations converge for the mild distortion of a real D400 lens.
    let intr = camera("brown_conrady", [0.01, -0.002, 0.0004, 0.0003, 0.0]);
    for &(x, y) in &[(-0.4f32, -0.3f32), (0.0, 0.0), (0.25, -0.1), (0.45, 0.33)] {
        let pixel = intr.project([x, y, 1.0]);
        let back = intr.deproject(pixel, 1.0);
        assert!(
            (back[0] - x).abs() < 1e-5 && (back[1] - y).abs() < 1e-5,
            "({x}, {y}) -> {pixel:?} -> {back:?}"
        );
    }
}

#[test]
fn points_behind_the_camera_do_not_project() {
    let intr = Intrinsics::d435_colour_640x480();
    assert_eq!(intr.try_project([0.1, 0.2, 0.0]), None);
    assert_eq!(intr.try_project([0.1, 0.2, -1.0]), None);
    assert_eq!(intr.try_project([0.1, 0.2, f32::NAN]), None);
    assert_eq!(intr.try_project([0.0, 0.0, 2.0]), Some([319.5, 239.5]));
}
