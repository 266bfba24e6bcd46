//! Criterion benchmarks of one tracker step (predict + update):
//!
//! ```text
//! cargo bench -p hrc-ukf --bench ukf
//! ```
//!
//! - `paper_joint`: the paper model as one dense 30-state filter;
//! - `paper_per_body`: the same model as three 10-state filters;
//! - `paper_normalised_joint`: the normalised variant, one filter;
//! - `quaternion`: the quaternion model, three 13-state filters.
//!
//! filterpy on the same model is timed by `reference/bench_filterpy.py`.
#![allow(
    missing_docs,
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::indexing_slicing
)]

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use hrc_ukf::scenario::{self, Corruption};
use hrc_ukf::tracker::{FilterLayout, PAPER_DT_S, Tracker, TrackerModel};

fn steps(c: &mut Criterion) {
    let s = scenario::lifting(
        300,
        7,
        Corruption {
            position_noise_m: 0.005,
            orientation_noise_rad: 0.01,
            flip_period: 0,
        },
    );
    let cases = [
        ("paper_joint", TrackerModel::Paper, FilterLayout::Joint),
        ("paper_per_body", TrackerModel::Paper, FilterLayout::PerBody),
        (
            "paper_normalised_joint",
            TrackerModel::PaperNormalised,
            FilterLayout::Joint,
        ),
        (
            "quaternion",
            TrackerModel::Quaternion,
            FilterLayout::PerBody,
        ),
    ];
    for (name, model, layout) in cases {
        let fresh = || Tracker::with_layout(model, layout, &s.rows[0].z).unwrap();
        let mut tracker = fresh();
        let mut k = 1;
        c.bench_function(name, |b| {
            b.iter(|| {
                if k == s.rows.len() {
                    tracker = fresh();
                    k = 1;
                }
                let row = &s.rows[k];
                k += 1;
                tracker
                    .step(PAPER_DT_S, black_box(&row.omega_radps), black_box(&row.z))
                    .unwrap();
            })
        });
    }
}

criterion_group!(benches, steps);
criterion_main!(benches);
