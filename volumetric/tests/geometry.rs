//! Hulls, clipping, minimum-area rectangles and plane fits, with proptest invariants.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

use hrc_volumetric::geometry::{
    PlaneFit, clip_convex, convex_hull, fit_plane, least_squares_plane, min_area_rectangle,
    polygon_area,
};
use proptest::prelude::*;

#[test]
fn hull_of_a_square_with_inner_points() {
    let mut pts = vec![
        [0.0, 0.0],
        [1.0, 0.0],
        [1.0, 1.0],
        [0.0, 1.0],
        [0.5, 0.5],
        [0.5, 0.0],
        [0.2, 0.7],
    ];
    let hull = convex_hull(&mut pts);
    assert_eq!(hull, vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]);
    assert_eq!(polygon_area(&hull), 1.0);
}

#[test]
fn minimum_rectangle_of_a_rotated_rectangle() {
    let (c, s) = (0.6f64.cos(), 0.6f64.sin());
    let mut pts: Vec<[f64; 2]> = [[-2.0, -0.5], [2.0, -0.5], [2.0, 0.5], [-2.0, 0.5]]
        .iter()
        .map(|p| [c * p[0] - s * p[1] + 3.0, s * p[0] + c * p[1] - 1.0])
        .collect();
    let r = min_area_rectangle(&convex_hull(&mut pts)).unwrap();
    assert!(
        (r.length - 4.0).abs() < 1e-12 && (r.width - 1.0).abs() < 1e-12,
        "{r:?}"
    );
    assert!((r.centre[0] - 3.0).abs() < 1e-12 && (r.centre[1] + 1.0).abs() < 1e-12);
    assert!((r.axis[0].abs() - c).abs() < 1e-12);
}

#[test]
fn clipping_two_squares() {
    let a = [[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]];
    let b = [[1.0, 1.0], [3.0, 1.0], [3.0, 3.0], [1.0, 3.0]];
    let c = clip_convex(&a, &b);
    assert!((polygon_area(&c) - 1.0).abs() < 1e-12, "{c:?}");
    let far = [[5.0, 5.0], [6.0, 5.0], [6.0, 6.0]];
    assert!(clip_convex(&a, &far).is_empty());
}

#[test]
fn plane_fit_rejects_outliers_and_degenerate_input() {
    let mut pts = Vec::new();
    for i in 0..40 {
        for j in 0..40 {
            let (x, y) = (i as f64 * 0.01 - 0.2, j as f64 * 0.01 - 0.2);
            // The plane z = 1 + 0.1 x, with a fifth of the points 5 cm off it.
            let z = 1.0 + 0.1 * x + if (i * 40 + j) % 5 == 0 { -0.05 } else { 0.0 };
            pts.push([x, y, z]);
        }
    }
    let f = fit_plane(&pts, &PlaneFit::default()).unwrap();
    assert_eq!(f.inliers, 1600 - 320);
    let n = f.plane.normal;
    let expected = [0.1, 0.0, -1.0].map(|c: f64| c / 1.01f64.sqrt());
    let dot: f64 = n.iter().zip(expected).map(|(a, b)| a * b).sum();
    assert!(dot.abs() > 1.0 - 1e-12, "{n:?}");
    assert!(f.rms_m < 1e-9);
    let line: Vec<[f64; 3]> = (0..50).map(|i| [i as f64, 2.0 * i as f64, 1.0]).collect();
    assert!(least_squares_plane(&line).is_none());
    assert!(fit_plane(&line, &PlaneFit::default()).is_err());
    assert!(fit_plane(&line[..2], &PlaneFit::default()).is_err());
}

proptest! {
    #[test]
    fn rectangle_encloses_the_hull_and_is_no_larger_than_its_axis_box(
        pts in proptest::collection::vec((-10.0f64..10.0, -10.0f64..10.0), 3..60)
    ) {
        let mut pts: Vec<[f64; 2]> = pts.into_iter().map(|(x, y)| [x, y]).collect();
        let hull = convex_hull(&mut pts.clone());
        prop_assume!(hull.len() >= 3);
        let r = min_area_rectangle(&hull).unwrap();
        prop_assert!(r.length >= r.width);
        // Every point lies in the rectangle.
        for p in &pts {
            let d = [p[0] - r.centre[0], p[1] - r.centre[1]];
            let s = d[0] * r.axis[0] + d[1] * r.axis[1];
            let t = -d[0] * r.axis[1] + d[1] * r.axis[0];
            prop_assert!(s.abs() <= r.length / 2.0 + 1e-9 && t.abs() <= r.width / 2.0 + 1e-9);
        }
        // No larger than the axis-aligned box, no smaller than the hull.
        let (x0, x1) = pts.iter().fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p[0]), b.max(p[0])));
        let (y0, y1) = pts.iter().fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p[1]), b.max(p[1])));
        prop_assert!(r.area() <= (x1 - x0) * (y1 - y0) + 1e-9);
        prop_assert!(r.area() >= polygon_area(&hull) - 1e-9);
        // The hull is convex and counter-clockwise.
        prop_assert!(polygon_area(&hull) > 0.0);
        let _ = convex_hull(&mut pts);
    }

    #[test]
    fn clipping_a_polygon_by_itself_keeps_it(
        pts in proptest::collection::vec((-10.0f64..10.0, -10.0f64..10.0), 3..30)
    ) {
        let mut pts: Vec<[f64; 2]> = pts.into_iter().map(|(x, y)| [x, y]).collect();
        let hull = convex_hull(&mut pts);
        prop_assume!(hull.len() >= 3 && polygon_area(&hull) > 1e-6);
        let c = clip_convex(&hull, &hull);
        prop_assert!((polygon_area(&c) - polygon_area(&hull)).abs() < 1e-6 * polygon_area(&hull).max(1.0));
    }
}
