//! A long run of the quaternion tracker on a noisy scenario: `cargo run --release -p hrc-ukf
//! --example soak -- [steps]` (default 1,000,000: about 9 hours of 30 Hz frames).
//!
//! The measurements come from `scenario::Lifting` one frame at a time (nothing is held for
//! the run), with position noise 1 cm, orientation noise 0.05 rad and the quaternion sign
//! flipped for 10 frames out of every 20. It reports the time per step, how many square
//! roots needed the eigenvalue repair, whether any estimate was not finite, the position and
//! rotation errors against the truth (all steps and the last tenth), and the heap: live bytes
//! before the tracker, after the first tenth and at the end, and the allocations of the steady
//! state (after the first step; the tracker allocates nothing per step).
#![allow(clippy::print_stdout)]

use std::alloc::System;
use std::time::Instant;

use stats_alloc::{INSTRUMENTED_SYSTEM, Region, StatsAlloc};

use hrc_ukf::scenario::{Corruption, Lifting, rotation_error_rad};
use hrc_ukf::tracker::{PAPER_DT_S, Tracker, TrackerModel};

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

/// The noise of the run.
const NOISE: Corruption = Corruption {
    position_noise_m: 0.01,
    orientation_noise_rad: 0.05,
    flip_period: 20,
};

/// Running error statistics.
#[derive(Default)]
struct Errors {
    n: u64,
    position_sq_m2: f64,
    rotation_sq_rad2: f64,
    max_rotation_rad: f64,
}

impl Errors {
    fn add(&mut self, position_m: f64, rotation_rad: f64) {
        self.n += 1;
        self.position_sq_m2 += position_m * position_m;
        self.rotation_sq_rad2 += rotation_rad * rotation_rad;
        self.max_rotation_rad = self.max_rotation_rad.max(rotation_rad);
    }

    fn report(&self, what: &str) {
        let n = self.n.max(1) as f64;
        println!(
            "{what}: position RMSE {:.2} mm, rotation RMSE {:.2} mrad (max {:.1} mrad) over {} body-steps",
            (self.position_sq_m2 / n).sqrt() * 1e3,
            (self.rotation_sq_rad2 / n).sqrt() * 1e3,
            self.max_rotation_rad * 1e3,
            self.n
        );
    }
}

fn live_bytes() -> isize {
    let s = GLOBAL.stats();
    s.bytes_allocated as isize - s.bytes_deallocated as isize + s.bytes_reallocated
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let steps: u64 = match std::env::args().nth(1) {
        Some(s) => s.parse().map_err(|e| format!("steps '{s}': {e}"))?,
        None => 1_000_000,
    };
    let before = live_bytes();
    let mut frames = Lifting::new(11, NOISE);
    let (first, _) = frames.next().ok_or("the scenario has no first frame")?;
    let mut tracker = Tracker::new(TrackerModel::Quaternion, &first.z)?;
    let (mut all, mut last_tenth) = (Errors::default(), Errors::default());
    let mut not_finite = 0u64;
    let mut after_tenth = 0;
    let mut steady = None;
    let start = Instant::now();
    for (k, (row, truth)) in (1..=steps).zip(frames.by_ref()) {
        tracker.step(PAPER_DT_S, &row.omega_radps, &row.z)?;
        if k == 1 {
            steady = Some(Region::new(GLOBAL));
        }
        for (e, t) in tracker.bodies().iter().zip(&truth) {
            let finite = e
                .position_m
                .iter()
                .chain(&e.velocity_mps)
                .chain(&e.orientation)
                .all(|v| v.is_finite());
            if !finite {
                not_finite += 1;
                continue;
            }
            let d = e
                .position_m
                .iter()
                .zip(&t.position_m)
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>()
                .sqrt();
            let r = rotation_error_rad(&e.orientation, &t.orientation);
            all.add(d, r);
            if k > steps - steps / 10 {
                last_tenth.add(d, r);
            }
        }
        if k == steps / 10 {
            after_tenth = live_bytes();
        }
    }
    let elapsed_s = start.elapsed().as_secs_f64();
    let steady_allocs = steady.map_or(0, |r| r.change().allocations);
    // Before printing, which allocates stdout's buffer.
    let at_end = live_bytes();
    println!(
        "{steps} steps of the quaternion tracker (three 13-state filters) in {elapsed_s:.1} s: {:.2} us per step",
        elapsed_s * 1e6 / steps as f64
    );
    println!(
        "square roots repaired: {}; estimates not finite: {not_finite}",
        tracker.repairs()
    );
    all.report("all steps");
    last_tenth.report("last tenth");
    println!(
        "heap: {} B live before the tracker, {} B after a tenth, {} B at the end; {steady_allocs} allocations after the first step",
        before, after_tenth, at_end
    );
    if not_finite > 0 {
        return Err(format!("{not_finite} estimates were not finite").into());
    }
    Ok(())
}
