//! The paper tracker against filterpy 2.0 (fixtures made by `reference/make_fixtures.py`):
//! 1e-7 absolute on x and 1e-7 relative on diag(P) at every one of 300 steps.
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::indexing_slicing,
    clippy::print_stderr
)]

use std::io::BufReader;

use hrc_ukf::replay::{self, output_header};
use hrc_ukf::tracker::TrackerModel;

fn fixture(name: &str) -> String {
    format!("{}/tests/fixtures/{name}", env!("CARGO_MANIFEST_DIR"))
}

/// The reference CSV as (header, rows).
fn reference(name: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(fixture(name)).unwrap();
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_owned)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

fn compare(model: TrackerModel, name: &str) {
    let input = replay::read_input(
        BufReader::new(std::fs::File::open(fixture("scenario.csv")).unwrap()),
        "scenario.csv",
    )
    .unwrap();
    assert_eq!(input.len(), 301);
    let ours = replay::run(model, &input).unwrap();
    let (header, expected) = reference(name);
    assert_eq!(header, output_header(model));
    assert_eq!(ours.len(), 300);
    assert_eq!(expected.len(), 300);
    let (mut worst_x, mut worst_p) = (0.0f64, 0.0f64);
    for (row, want) in ours.iter().zip(&expected) {
        assert_eq!(row.k as f64, want[0]);
        let values: Vec<f64> = row.x.iter().chain(&row.p).copied().collect();
        for (i, (&got, &exp)) in values.iter().zip(&want[1..]).enumerate() {
            let column = &header[i + 1];
            if i < 30 {
                let err = (got - exp).abs();
                worst_x = worst_x.max(err);
                assert!(
                    err <= 1e-7,
                    "k {}: {column}: {got} vs filterpy {exp}",
                    row.k
                );
            } else {
                let err = ((got - exp) / exp).abs();
                worst_p = worst_p.max(err);
                assert!(
                    err <= 1e-7,
                    "k {}: {column}: {got} vs filterpy {exp} (relative {err:e})",
                    row.k
                );
            }
        }
    }
    eprintln!("{name}: worst |dx| = {worst_x:e}, worst relative d diag(P) = {worst_p:e}");
}

#[test]
fn paper_model_matches_filterpy_at_every_step() {
    compare(TrackerModel::Paper, "paper_filterpy.csv");
}

#[test]
fn paper_normalised_model_matches_filterpy_at_every_step() {
    compare(
        TrackerModel::PaperNormalised,
        "paper_normalised_filterpy.csv",
    );
}

/// The engine directly, with the paper model and Q = 1e-4 I, against filterpy.
fn compare_tight_q(normalise: bool, name: &str) {
    use hrc_ukf::tracker::PaperModel;
    use hrc_ukf::{EuclideanUkf, UkfConfig};
    use nalgebra::{SMatrix, SVector};

    let input = replay::read_input(
        BufReader::new(std::fs::File::open(fixture("scenario.csv")).unwrap()),
        "scenario.csv",
    )
    .unwrap();
    let mut x0 = SVector::<f64, 30>::zeros();
    for (b, pose) in input[0].z.iter().enumerate() {
        x0.fixed_rows_mut::<3>(10 * b)
            .copy_from_slice(&pose.position_m);
        x0.fixed_rows_mut::<4>(10 * b + 6)
            .copy_from_slice(&pose.orientation);
    }
    let mut ukf: EuclideanUkf<PaperModel, 30, 21> = EuclideanUkf::new(
        PaperModel { normalise },
        x0,
        SMatrix::identity() * 0.01,
        SMatrix::identity() * 1e-4,
        SMatrix::identity() * 0.01,
        UkfConfig::default(),
    )
    .unwrap();
    let (_, expected) = reference(name);
    let mut worst = (0.0f64, 0.0f64);
    for (row, want) in input[1..].iter().zip(&expected) {
        let mut z = SVector::<f64, 21>::zeros();
        for (b, pose) in row.z.iter().enumerate() {
            z.fixed_rows_mut::<3>(7 * b)
                .copy_from_slice(&pose.position_m);
            z.fixed_rows_mut::<4>(7 * b + 3)
                .copy_from_slice(&pose.orientation);
        }
        ukf.predict(1.0 / 30.0, &row.omega_radps).unwrap();
        ukf.update(&z).unwrap();
        for i in 0..30 {
            let err = (ukf.x()[i] - want[1 + i]).abs();
            worst.0 = worst.0.max(err);
            assert!(
                err <= 1e-7,
                "k {}: x[{i}] {} vs filterpy {}",
                row.k,
                ukf.x()[i],
                want[1 + i]
            );
            let (got, exp) = (ukf.p()[(i, i)], want[31 + i]);
            worst.1 = worst.1.max(((got - exp) / exp).abs());
            assert!(
                ((got - exp) / exp).abs() <= 1e-7,
                "k {}: P[{i}] {got} vs filterpy {exp}",
                row.k
            );
        }
    }
    eprintln!(
        "{name}: worst |dx| = {:e}, worst relative d diag(P) = {:e}",
        worst.0, worst.1
    );
}

#[test]
fn tight_q_matches_filterpy() {
    compare_tight_q(false, "tight_q_filterpy.csv");
}

#[test]
fn tight_q_normalised_matches_filterpy() {
    compare_tight_q(true, "tight_q_normalised_filterpy.csv");
}

#[test]
fn the_variants_differ_where_normalisation_counts() {
    // Guards the two tests above: each variant is 1e-7-close to its own reference only.
    let (_, plain) = reference("tight_q_filterpy.csv");
    let (_, normalised) = reference("tight_q_normalised_filterpy.csv");
    let max = plain
        .iter()
        .zip(&normalised)
        .flat_map(|(a, b)| a.iter().zip(b).map(|(x, y)| (x - y).abs()))
        .fold(0.0, f64::max);
    assert!(max > 1e-4, "{max}");
}
