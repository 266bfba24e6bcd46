//! Synthetic motion scenarios for tests, examples and benchmarks: three bodies moving and
//! turning smoothly, measured with noise, deterministic from a seed.

use crate::quat::{self, Quat};
use crate::replay::InputRow;
use crate::tracker::{BODIES, BodyPose, PAPER_DT_S};

/// How the measurements are corrupted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Corruption {
    /// Position noise, metres (standard deviation).
    pub position_noise_m: f64,
    /// Orientation noise, radians (standard deviation of each rotation-vector component).
    pub orientation_noise_rad: f64,
    /// Every `flip_period` frames, the measured quaternions of the next `flip_period / 2`
    /// frames are negated (`q -> -q`, the same rotation); 0 never flips.
    pub flip_period: usize,
}

/// A simulated sequence: the measurements and the truth.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackingScenario {
    /// Measurements in replay form (row 0 holds the initial measured pose).
    pub rows: Vec<InputRow>,
    /// The true pose of every body at every row.
    pub truth: Vec<[BodyPose; BODIES]>,
}

/// SplitMix64, for deterministic noise without a dependency.
#[derive(Debug, Clone)]
struct Rng(u64);

impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Standard normal by Box-Muller.
    fn normal(&mut self) -> f64 {
        let u1 = self.uniform().max(1e-300);
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

/// `steps` frames at 30 Hz of lifting-like motions with turning wrists.
#[must_use]
pub fn lifting(steps: usize, seed: u64, corruption: Corruption) -> TrackingScenario {
    let mut rows = Vec::with_capacity(steps + 1);
    let mut truth = Vec::with_capacity(steps + 1);
    for (row, true_poses) in Lifting::new(seed, corruption).take(steps + 1) {
        rows.push(row);
        truth.push(true_poses);
    }
    TrackingScenario { rows, truth }
}

/// The frames of [`lifting`] one at a time, without end (row 0 holds the initial measured
/// pose): for runs too long to hold in memory. `lifting(n, seed, c)` is the first `n + 1`.
#[derive(Debug, Clone)]
pub struct Lifting {
    rng: Rng,
    q: [Quat; BODIES],
    k: usize,
    corruption: Corruption,
}

impl Lifting {
    /// The motion with the noise of `seed` and `corruption`.
    #[must_use]
    pub fn new(seed: u64, corruption: Corruption) -> Self {
        Self {
            rng: Rng(seed),
            q: [[0.0, 0.0, 0.3], [0.2, -0.1, 0.0], [-0.2, 0.1, 0.5]].map(|v| quat::exp(&v)),
            k: 0,
            corruption,
        }
    }
}

impl Iterator for Lifting {
    /// The measurement row and the true pose of every body.
    type Item = (InputRow, [BodyPose; BODIES]);

    fn next(&mut self) -> Option<Self::Item> {
        let k = self.k;
        self.k += 1;
        let (rng, q, corruption) = (&mut self.rng, &mut self.q, self.corruption);
        let t = k as f64 * PAPER_DT_S;
        let mut omega = [[0.0; 3]; BODIES];
        let mut z = [BodyPose {
            position_m: [0.0; 3],
            orientation: [1.0, 0.0, 0.0, 0.0],
        }; BODIES];
        let mut true_poses = z;
        let bodies = q
            .iter_mut()
            .zip(omega.iter_mut())
            .zip(z.iter_mut().zip(true_poses.iter_mut()));
        for (b, ((qb, omega_b), (zb, true_b))) in bodies.enumerate() {
            let phase = 0.7 * b as f64;
            let p = [
                0.5 + 0.15 * (0.8 * t + phase).sin() + 0.05 * b as f64,
                0.2 * b as f64 - 0.2 + 0.1 * (1.1 * t + phase).cos(),
                0.8 + 0.25 * (1.0 - (0.6 * t + phase).cos()),
            ];
            let w = [
                0.6 * (0.9 * t + phase).sin(),
                0.4 * (0.5 * t).cos(),
                0.8 + 0.3 * (1.3 * t + phase).sin(),
            ];
            if k > 0 {
                *qb = quat::boxplus(qb, &w.map(|v| v * PAPER_DT_S));
                *omega_b = w;
            }
            *true_b = BodyPose {
                position_m: p,
                orientation: *qb,
            };
            let noise = [rng.normal(), rng.normal(), rng.normal()]
                .map(|v| v * corruption.orientation_noise_rad);
            let mut zq = quat::boxplus(qb, &noise);
            let flipped = corruption.flip_period > 0
                && (k % corruption.flip_period) >= corruption.flip_period / 2;
            if flipped {
                zq = zq.map(|v| -v);
            }
            *zb = BodyPose {
                position_m: p.map(|v| v + corruption.position_noise_m * rng.normal()),
                orientation: zq,
            };
        }
        Some((
            InputRow {
                k: k as i64,
                t_s: None,
                omega_radps: omega,
                z,
            },
            true_poses,
        ))
    }
}

/// The rotation angle between two orientations, radians (sign and norm of `estimate`
/// ignored); precise near zero, unlike `2 acos(|<a, b>|)`.
#[must_use]
pub fn rotation_error_rad(estimate: &Quat, truth: &Quat) -> f64 {
    let [x, y, z] = quat::between(&quat::normalise(estimate), truth);
    (x * x + y * y + z * z).sqrt()
}
