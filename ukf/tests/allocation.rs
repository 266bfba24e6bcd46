//! The steady state allocates nothing: predict and update of every tracker model, counted by
//! an instrumented global allocator. One test in this binary, so no other test allocates
//! while it counts.
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::indexing_slicing,
    clippy::print_stderr
)]

use std::alloc::System;

use hrc_ukf::scenario::{self, Corruption};
use hrc_ukf::tracker::{FilterLayout, PAPER_DT_S, PaperParams, Tracker, TrackerModel};
use stats_alloc::{INSTRUMENTED_SYSTEM, Region, StatsAlloc};

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

#[test]
fn steps_allocate_nothing() {
    let s = scenario::lifting(
        40,
        6,
        Corruption {
            position_noise_m: 0.005,
            orientation_noise_rad: 0.01,
            flip_period: 0,
        },
    );
    let trackers = [
        (
            "paper joint",
            Tracker::new(TrackerModel::Paper, &s.rows[0].z).unwrap(),
        ),
        (
            "paper-normalised joint",
            Tracker::new(TrackerModel::PaperNormalised, &s.rows[0].z).unwrap(),
        ),
        (
            "paper per body",
            Tracker::paper(
                TrackerModel::Paper,
                FilterLayout::PerBody,
                &s.rows[0].z,
                PaperParams::default(),
            )
            .unwrap(),
        ),
        (
            "quaternion",
            Tracker::new(TrackerModel::Quaternion, &s.rows[0].z).unwrap(),
        ),
    ];
    for (name, mut tracker) in trackers {
        // Warm up, then count.
        tracker
            .step(PAPER_DT_S, &s.rows[1].omega_radps, &s.rows[1].z)
            .unwrap();
        let region = Region::new(GLOBAL);
        for row in &s.rows[2..] {
            tracker.step(PAPER_DT_S, &row.omega_radps, &row.z).unwrap();
        }
        let _ = std::hint::black_box(tracker.bodies());
        let stats = region.change();
        assert_eq!(
            (stats.allocations, stats.reallocations),
            (0, 0),
            "{name}: {stats:?}"
        );
    }
}
