//! The accuracy benchmark: a grid of synthetic parcels, rendered with the D435 noise model
//! and measured, with the paper's error metric `E = |estimated - real| / real * 100`.
//!
//! The `accuracy` example runs [`Grid::full`] and prints the tables of the README; the tests
//! run a subset of it.

use crate::error::{Error, Result};
use crate::estimate::{Config, Estimate, Estimator, Mode};
use crate::input::{DepthImage, Mask, Region};
use crate::intrinsics::Intrinsics;
use crate::noise::DepthNoise;
use crate::render::{BoxSpec, Camera, Scene};

/// One configuration of the grid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Case {
    /// Box sides `[length, width, height]`, metres.
    pub size_m: [f64; 3],
    /// Distance from the camera to the centre of the box's top face, metres.
    pub distance_m: f64,
    /// Camera tilt from straight down, degrees.
    pub tilt_deg: f64,
    /// Box yaw about the vertical, degrees.
    pub yaw_deg: f64,
    /// Noise seed.
    pub seed: u64,
}

/// The grid of cases.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    /// Side lengths drawn from (each of length, width, height; width at most length).
    pub sides_m: Vec<f64>,
    /// Camera distances.
    pub distances_m: Vec<f64>,
    /// Camera tilts in degrees.
    pub tilts_deg: Vec<f64>,
    /// Box yaws in degrees.
    pub yaws_deg: Vec<f64>,
}

impl Grid {
    /// The grid: sides 15, 30, 45 and 60 cm, distances 0.8 to 2.0 m in 0.3 m steps,
    /// cameras straight down and tilted by 30 degrees, yaws 0 and 25 degrees (800 cases).
    pub fn full() -> Self {
        Self {
            sides_m: vec![0.15, 0.30, 0.45, 0.60],
            distances_m: vec![0.8, 1.1, 1.4, 1.7, 2.0],
            tilts_deg: vec![0.0, 30.0],
            yaws_deg: vec![0.0, 25.0],
        }
    }

    /// A small grid with the extremes of the full one (the smallest and largest sides, the
    /// nearest and farthest distances), for tests.
    pub fn corners() -> Self {
        Self {
            sides_m: vec![0.15, 0.60],
            distances_m: vec![0.8, 2.0],
            tilts_deg: vec![0.0, 30.0],
            yaws_deg: vec![0.0, 25.0],
        }
    }

    /// Every case, in a fixed order, each with its own seed.
    pub fn cases(&self) -> Vec<Case> {
        let mut out = Vec::new();
        for &l in &self.sides_m {
            for &w in self.sides_m.iter().filter(|w| **w <= l) {
                for &h in &self.sides_m {
                    for &distance_m in &self.distances_m {
                        for &tilt_deg in &self.tilts_deg {
                            for &yaw_deg in &self.yaws_deg {
                                let seed = out.len() as u64 + 1;
                                out.push(Case {
                                    size_m: [l, w, h],
                                    distance_m,
                                    tilt_deg,
                                    yaw_deg,
                                    seed,
                                });
                            }
                        }
                    }
                }
            }
        }
        out
    }
}

/// The outcome of one case.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// The parcel and its support ring are not all in view (not counted).
    OutOfView,
    /// Measured: the estimate and the true volumetric weight.
    Measured {
        /// The estimate.
        estimate: Estimate,
        /// The true volumetric weight, kg.
        true_weight_kg: f64,
    },
    /// The estimator failed on a parcel in view (counted as a failure).
    Failed(Error),
}

impl Outcome {
    /// The error `E` in percent, for a measured case.
    pub fn error_percent(&self) -> Option<f64> {
        match self {
            Self::Measured {
                estimate,
                true_weight_kg,
            } => Some((estimate.weight_kg - true_weight_kg).abs() / true_weight_kg * 100.0),
            _ => None,
        }
    }
}

/// The scene of a case: the D435 colour camera at 640 x 480, looking at the centre of the
/// box's top face.
pub fn scene(case: &Case, noise: DepthNoise) -> Result<Scene> {
    let intrinsics = Intrinsics::d435_colour_640x480();
    let target = [0.0, 0.0, case.size_m[2]];
    let camera = Camera::tilted(
        intrinsics,
        target,
        case.distance_m,
        case.tilt_deg.to_radians(),
    )
    .ok_or_else(|| Error::Scene("camera at its target".to_owned()))?;
    Ok(Scene {
        camera,
        boxes: vec![BoxSpec::on_floor(
            case.size_m,
            0.0,
            0.0,
            case.yaw_deg.to_radians(),
        )],
        noise,
        depth_scale_m: 0.001,
        seed: case.seed,
    })
}

/// Renders and measures one case in `mode`. Paper mode gets the true `Dmax`: the
/// camera-frame depth of the floor point under the box's centre.
pub fn run_case(case: &Case, noise: DepthNoise, mode: Mode) -> Result<Outcome> {
    let scene = scene(case, noise)?;
    let frame = scene.render()?;
    let (Some(truth), Some(mask)) = (frame.truth.first(), frame.masks.first()) else {
        return Ok(Outcome::OutOfView);
    };
    let intr = scene.camera.intrinsics;
    let config = Config::default();
    let ring = (config.ring_gap_px + config.ring_width_px + 1) as usize;
    if truth.touches_border || !ring_in_view(mask, intr.width as usize, intr.height as usize, ring)
    {
        return Ok(Outcome::OutOfView);
    }
    let depth = DepthImage::z16(
        &frame.depth_z16,
        frame.width,
        frame.height,
        frame.depth_scale_m,
    )?;
    let mask = Mask::new(mask, frame.width, frame.height)?;
    let camera_from_world = scene.camera.world_from_camera.inverse();
    let floor_under_box = camera_from_world.transform_point(&nalgebra::Point3::origin());
    let config = Config {
        mode,
        dmax_m: Some(floor_under_box.z),
        ..config
    };
    let mut estimator = Estimator::new(config)?;
    let true_weight_kg = truth.weight_kg(config.factor_cm3_per_kg);
    Ok(
        match estimator.estimate(&depth, Region::Mask(mask), &intr) {
            Ok(estimate) => Outcome::Measured {
                estimate,
                true_weight_kg,
            },
            Err(e) => Outcome::Failed(e),
        },
    )
}

fn ring_in_view(mask: &[u8], w: usize, h: usize, ring: usize) -> bool {
    let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0, 0);
    for (i, _) in mask.iter().enumerate().filter(|(_, m)| **m != 0) {
        let (x, y) = (i % w, i / w);
        x0 = x0.min(x);
        y0 = y0.min(y);
        x1 = x1.max(x);
        y1 = y1.max(y);
    }
    x0 >= ring && y0 >= ring && x1 + ring < w && y1 + ring < h
}

/// Summary statistics of the errors of a set of cases.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Summary {
    /// Cases measured.
    pub measured: usize,
    /// Cases out of view (not counted).
    pub out_of_view: usize,
    /// Cases in view where the estimator returned an error.
    pub failed: usize,
    /// Mean error, percent.
    pub mean_percent: f64,
    /// Median error, percent.
    pub median_percent: f64,
    /// 95th-percentile error, percent.
    pub p95_percent: f64,
    /// Largest error, percent.
    pub max_percent: f64,
    /// Fraction of measured cases whose error is within two stated standard deviations.
    pub within_2_sigma: f64,
}

/// Summarises outcomes.
pub fn summarise(outcomes: &[Outcome]) -> Summary {
    let mut errors: Vec<f64> = outcomes.iter().filter_map(Outcome::error_percent).collect();
    errors.sort_unstable_by(f64::total_cmp);
    let n = errors.len();
    let pick = |q: f64| -> f64 {
        if n == 0 {
            return f64::NAN;
        }
        let k = ((q * n as f64).ceil() as usize).clamp(1, n) - 1;
        errors.get(k).copied().unwrap_or(f64::NAN)
    };
    let within = outcomes
        .iter()
        .filter(|o| match o {
            Outcome::Measured {
                estimate,
                true_weight_kg,
            } => {
                (estimate.weight_kg - true_weight_kg).abs() <= 2.0 * estimate.weight_uncertainty_kg
            }
            _ => false,
        })
        .count();
    Summary {
        measured: n,
        out_of_view: outcomes
            .iter()
            .filter(|o| matches!(o, Outcome::OutOfView))
            .count(),
        failed: outcomes
            .iter()
            .filter(|o| matches!(o, Outcome::Failed(_)))
            .count(),
        mean_percent: if n == 0 {
            f64::NAN
        } else {
            errors.iter().sum::<f64>() / n as f64
        },
        median_percent: pick(0.5),
        p95_percent: pick(0.95),
        max_percent: errors.last().copied().unwrap_or(f64::NAN),
        within_2_sigma: if n == 0 {
            f64::NAN
        } else {
            within as f64 / n as f64
        },
    }
}
