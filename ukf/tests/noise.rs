//! `noise::q_discrete_white_noise` against filterpy's `Q_discrete_white_noise`
//! (`reference/make_noise_fixture.py`), and its errors.
#![allow(clippy::indexing_slicing, clippy::print_stderr)]

use hrc_ukf::Error;
use hrc_ukf::noise::{StateOrder, q_discrete_white_noise};
use serde_json::Value;

const FIXTURE: &str = include_str!("fixtures/q_discrete_white_noise.json");

/// Relative to the larger of the value and 1e-300 (the fixture's smallest entries are ~1e-11).
const TOLERANCE: f64 = 1e-12;

fn number(v: &Value, key: &str) -> Result<f64, Box<dyn std::error::Error>> {
    v[key]
        .as_f64()
        .ok_or_else(|| format!("{key} is not a number").into())
}

#[test]
fn matches_filterpy() -> Result<(), Box<dyn std::error::Error>> {
    let doc: Value = serde_json::from_str(FIXTURE)?;
    let cases = doc["cases"].as_array().ok_or("no cases")?;
    assert_eq!(cases.len(), 54);
    let mut worst = 0.0_f64;
    for case in cases {
        let dim = case["dim"].as_u64().ok_or("dim")? as usize;
        let block_size = case["block_size"].as_u64().ok_or("block_size")? as usize;
        let (dt, var) = (number(case, "dt")?, number(case, "var")?);
        let order = if case["order_by_dim"].as_bool().ok_or("order_by_dim")? {
            StateOrder::ByDimension
        } else {
            StateOrder::ByDerivative
        };
        let q = q_discrete_white_noise(dim, dt, var, block_size, order)?;
        let rows = case["q"].as_array().ok_or("q")?;
        assert_eq!(q.shape(), (rows.len(), rows.len()), "{case}");
        for (r, row) in rows.iter().enumerate() {
            for (c, expected) in row.as_array().ok_or("row")?.iter().enumerate() {
                let expected = expected.as_f64().ok_or("cell")?;
                let error = (q[(r, c)] - expected).abs() / expected.abs().max(1e-300);
                assert!(
                    error <= TOLERANCE || q[(r, c)] == expected,
                    "dim {dim}, dt {dt}, var {var}, block_size {block_size}, {order:?}: \
                     ({r}, {c}) = {} != {expected}",
                    q[(r, c)]
                );
                if expected != 0.0 {
                    worst = worst.max(error);
                }
            }
        }
    }
    eprintln!("worst relative error against filterpy: {worst:e}");
    Ok(())
}

#[test]
fn rejects_bad_arguments() {
    for dim in [0, 1, 5] {
        assert!(matches!(
            q_discrete_white_noise(dim, 0.1, 1.0, 1, StateOrder::ByDimension),
            Err(Error::InvalidParameter { name: "dim", .. })
        ));
    }
    assert!(matches!(
        q_discrete_white_noise(2, 0.1, 1.0, 0, StateOrder::ByDimension),
        Err(Error::InvalidParameter {
            name: "block_size",
            ..
        })
    ));
    assert!(matches!(
        q_discrete_white_noise(2, f64::NAN, 1.0, 1, StateOrder::ByDimension),
        Err(Error::NonFinite { .. })
    ));
    assert!(matches!(
        q_discrete_white_noise(2, 0.1, f64::INFINITY, 1, StateOrder::ByDerivative),
        Err(Error::NonFinite { .. })
    ));
}
