//! The trackers: per-body against joint filters, the quaternion model on the manifold, and the
//! sign-flip scenario where the paper model fails.
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::indexing_slicing,
    clippy::print_stderr
)]

use hrc_ukf::quat;
use hrc_ukf::scenario::{self, Corruption, TrackingScenario, rotation_error_rad};
use hrc_ukf::tracker::{
    BODIES, FilterLayout, PAPER_DT_S, PaperParams, QuaternionParams, Tracker, TrackerModel,
};

const CLEAN: Corruption = Corruption {
    position_noise_m: 0.005,
    orientation_noise_rad: 0.01,
    flip_period: 0,
};

fn run(
    tracker: &mut Tracker,
    s: &TrackingScenario,
) -> Vec<[hrc_ukf::tracker::BodyEstimate; BODIES]> {
    s.rows[1..]
        .iter()
        .map(|row| {
            tracker.step(PAPER_DT_S, &row.omega_radps, &row.z).unwrap();
            tracker.bodies()
        })
        .collect()
}

/// Rotation error statistics (mean and max, degrees) and the smallest quaternion norm.
fn orientation_quality(
    estimates: &[[hrc_ukf::tracker::BodyEstimate; BODIES]],
    s: &TrackingScenario,
) -> (f64, f64, f64) {
    let mut errors = Vec::new();
    let mut min_norm = f64::INFINITY;
    for (est, truth) in estimates.iter().zip(&s.truth[1..]) {
        for (e, t) in est.iter().zip(truth) {
            errors.push(rotation_error_rad(&e.orientation, &t.orientation).to_degrees());
            min_norm = min_norm.min(quat::norm(&e.orientation));
        }
    }
    let mean = errors.iter().sum::<f64>() / errors.len() as f64;
    (mean, errors.iter().copied().fold(0.0, f64::max), min_norm)
}

#[test]
fn paper_per_body_filters_equal_the_joint_filter() {
    let s = scenario::lifting(300, 1, CLEAN);
    for model in [TrackerModel::Paper, TrackerModel::PaperNormalised] {
        for params in [
            PaperParams::default(),
            PaperParams {
                q: 1e-3,
                ..PaperParams::default()
            },
        ] {
            let mut joint =
                Tracker::paper(model, FilterLayout::Joint, &s.rows[0].z, params).unwrap();
            let mut per_body =
                Tracker::paper(model, FilterLayout::PerBody, &s.rows[0].z, params).unwrap();
            let (a, b) = (run(&mut joint, &s), run(&mut per_body, &s));
            let mut worst = 0.0f64;
            for (ea, eb) in a.iter().zip(&b) {
                for (x, y) in ea.iter().zip(eb) {
                    for (u, v) in x
                        .position_m
                        .iter()
                        .chain(&x.velocity_mps)
                        .chain(&x.orientation)
                        .zip(
                            y.position_m
                                .iter()
                                .chain(&y.velocity_mps)
                                .chain(&y.orientation),
                        )
                    {
                        worst = worst.max((u - v).abs());
                    }
                }
            }
            // Both are the same linear filter; they differ only by rounding amplified by the
            // Merwe weights of about 1e6 (the same 1e-8 as against filterpy).
            assert!(worst < 1e-7, "{model:?} {params:?}: {worst:e}");
            for (va, vb) in joint.variances().iter().zip(per_body.variances()) {
                for (u, v) in va.0.iter().zip(vb.0) {
                    assert!(((u - v) / u).abs() < 1e-7, "{u} vs {v}");
                }
            }
        }
    }
}

#[test]
fn quaternion_model_tracks_pose_and_rate() {
    let s = scenario::lifting(300, 2, CLEAN);
    // Noise matched to the scenario: slow smooth motions, 5 mm / 0.6 degree measurements.
    let params = QuaternionParams {
        acceleration_noise_mps2: 1.0,
        angular_acceleration_noise_radps2: 0.5,
        position_noise_m: 0.005,
        orientation_noise_rad: 0.01,
        ..QuaternionParams::default()
    };
    let mut tracker = Tracker::quaternion(&s.rows[0].z, params).unwrap();
    let estimates = run(&mut tracker, &s);
    let (mean_deg, max_deg, min_norm) = orientation_quality(&estimates, &s);
    let raw: Vec<f64> = s.rows[1..]
        .iter()
        .zip(&s.truth[1..])
        .flat_map(|(r, t)| {
            r.z.iter()
                .zip(t)
                .map(|(z, t)| rotation_error_rad(&z.orientation, &t.orientation).to_degrees())
        })
        .collect();
    let raw_mean = raw.iter().sum::<f64>() / raw.len() as f64;
    assert!(
        mean_deg < raw_mean,
        "filtered {mean_deg} deg vs measured {raw_mean} deg"
    );
    assert!(max_deg < 3.0, "max rotation error {max_deg} deg");
    assert!(
        (min_norm - 1.0).abs() < 1e-12,
        "unit quaternions: {min_norm}"
    );
    // The angular velocity is estimated from the orientations alone: over the last 5 s its
    // mean error is a fraction of the rates (about 1 rad/s).
    let mut sum = 0.0;
    let mut n = 0.0;
    for (est, row) in estimates.iter().zip(&s.rows[1..]).skip(150) {
        for (e, w) in est.iter().zip(row.omega_radps) {
            let w_est = e.angular_velocity_radps.unwrap();
            sum +=
                ((w_est[0] - w[0]).powi(2) + (w_est[1] - w[1]).powi(2) + (w_est[2] - w[2]).powi(2))
                    .sqrt();
            n += 1.0;
        }
    }
    eprintln!("mean angular-velocity error {} rad/s", sum / n);
    assert!(
        sum / n < 0.2,
        "mean angular-velocity error {} rad/s",
        sum / n
    );
    let last = estimates.last().unwrap();
    // Positions to within a few millimetres.
    let pos_err = last
        .iter()
        .zip(s.truth.last().unwrap())
        .map(|(e, t)| {
            (0..3)
                .map(|i| (e.position_m[i] - t.position_m[i]).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .fold(0.0, f64::max);
    assert!(pos_err < 0.01, "{pos_err}");
}

#[test]
fn sign_flips_break_the_paper_model_but_not_the_quaternion_model() {
    // The detector reports -q (the same rotation) for 5 frames of every 10.
    let flips = Corruption {
        flip_period: 10,
        ..CLEAN
    };
    let s = scenario::lifting(300, 3, flips);
    let clean = scenario::lifting(300, 3, CLEAN); // the same noise, no flips
    let tight = PaperParams {
        q: 1e-3,
        ..PaperParams::default()
    };
    let paper_run = |model, s: &TrackingScenario| {
        let mut t = Tracker::paper(model, FilterLayout::Joint, &s.rows[0].z, tight).unwrap();
        orientation_quality(&run(&mut t, s), s)
    };
    let (c_mean, c_max, c_norm) = paper_run(TrackerModel::Paper, &clean);
    let (p_mean, p_max, p_norm) = paper_run(TrackerModel::Paper, &s);
    let (n_mean, n_max, _) = paper_run(TrackerModel::PaperNormalised, &s);
    // Without flips the tight paper filter is fine ...
    assert!(
        c_mean < 0.5 && c_max < 1.5 && c_norm > 0.99,
        "{c_mean} {c_max} {c_norm}"
    );
    // ... with them its quaternion collapses towards zero and the error spikes,
    assert!(
        p_norm < 0.1 && p_max > 10.0,
        "{p_norm} {p_max} (mean {p_mean})"
    );
    // and normalising makes it worse: it turns half-way and stays lost.
    assert!(n_mean > 90.0 && n_max > 170.0, "{n_mean} {n_max}");
    // The quaternion model gives the same estimates with and without flips.
    let mut with = Tracker::new(TrackerModel::Quaternion, &s.rows[0].z).unwrap();
    let mut without = Tracker::new(TrackerModel::Quaternion, &clean.rows[0].z).unwrap();
    let (a, b) = (run(&mut with, &s), run(&mut without, &clean));
    for (ea, eb) in a.iter().zip(&b) {
        for (x, y) in ea.iter().zip(eb) {
            let e = rotation_error_rad(&x.orientation, &y.orientation);
            assert!(e < 1e-9, "{e:e} {:?} {:?}", x.orientation, y.orientation);
            assert!((x.position_m[0] - y.position_m[0]).abs() < 1e-12);
        }
    }
    let (q_mean, q_max, q_norm) = orientation_quality(&a, &s);
    assert!(
        q_mean < 1.0 && q_max < 2.0 && (q_norm - 1.0).abs() < 1e-12,
        "{q_mean} {q_max} {q_norm}"
    );
}

#[test]
fn bad_inputs_are_errors_and_leave_the_state_unchanged() {
    let s = scenario::lifting(5, 4, CLEAN);
    for model in [TrackerModel::Paper, TrackerModel::Quaternion] {
        let mut tracker = Tracker::new(model, &s.rows[0].z).unwrap();
        tracker
            .step(PAPER_DT_S, &s.rows[1].omega_radps, &s.rows[1].z)
            .unwrap();
        let before = tracker.bodies();
        let mut z = s.rows[2].z;
        z[1].position_m[2] = f64::NAN;
        let err = tracker
            .step(PAPER_DT_S, &s.rows[2].omega_radps, &z)
            .unwrap_err();
        assert!(err.to_string().contains("non-finite body pose"), "{err}");
        assert_eq!(tracker.bodies(), before);
        let mut w = s.rows[2].omega_radps;
        w[0][0] = f64::INFINITY;
        assert!(tracker.step(PAPER_DT_S, &w, &s.rows[2].z).is_err());
        assert_eq!(tracker.bodies(), before);
    }
    assert!(
        Tracker::paper(
            TrackerModel::Paper,
            FilterLayout::Joint,
            &s.rows[0].z,
            PaperParams {
                q: -1.0,
                ..PaperParams::default()
            }
        )
        .is_err()
    );
}

/// A missing body is predicted only; the others are updated as in a full step, and with every
/// pose present `step_partial` is `step`.
#[test]
fn partial_steps_predict_the_missing_bodies_only() {
    use hrc_ukf::tracker::{BodyPose, Tracker, TrackerModel};
    let start = [
        BodyPose {
            position_m: [0.5, 0.0, 0.8],
            orientation: [1.0, 0.0, 0.0, 0.0],
        },
        BodyPose {
            position_m: [0.3, 0.2, 0.9],
            orientation: [1.0, 0.0, 0.0, 0.0],
        },
        BodyPose {
            position_m: [0.7, 0.2, 0.9],
            orientation: [1.0, 0.0, 0.0, 0.0],
        },
    ];
    let dt = 1.0 / 30.0;
    let rates = [[0.0; 3]; 3];
    for model in [TrackerModel::Quaternion, TrackerModel::Paper] {
        let layout = hrc_ukf::tracker::FilterLayout::PerBody;
        let mut full = Tracker::with_layout(model, layout, &start).unwrap();
        let mut partial = full.clone();
        let mut moved = start;
        for k in 1..=10 {
            for (b, p) in moved.iter_mut().enumerate() {
                p.position_m[0] = start[b].position_m[0] + 0.01 * k as f64;
            }
            full.step(dt, &rates, &moved).unwrap();
            partial
                .step_partial(dt, &rates, &[Some(moved[0]), None, Some(moved[2])])
                .unwrap();
        }
        let (f, p) = (full.bodies(), partial.bodies());
        // Bodies 0 and 2 saw the same measurements.
        assert_eq!(f[0], p[0], "{model:?}");
        assert_eq!(f[2], p[2], "{model:?}");
        // Body 1 was never measured: it stays where it started (zero velocity, predicted;
        // the unscented transform of the identity is exact to rounding).
        for (a, b) in p[1].position_m.iter().zip(start[1].position_m) {
            assert!((a - b).abs() < 1e-8, "{model:?}: {a} vs {b}");
        }
        // All present: identical to step.
        let mut a = full.clone();
        let mut b = full.clone();
        a.step(dt, &rates, &moved).unwrap();
        b.step_partial(dt, &rates, &moved.map(Some)).unwrap();
        assert_eq!(a.bodies(), b.bodies());
    }
}

/// A reset body restarts at the given pose with zero velocity; the others keep their state.
#[test]
fn reset_body_restarts_one_body() {
    use hrc_ukf::tracker::{BodyPose, Tracker, TrackerModel};
    let start = [BodyPose {
        position_m: [0.0, 0.0, 1.0],
        orientation: [1.0, 0.0, 0.0, 0.0],
    }; 3];
    for model in [TrackerModel::Quaternion, TrackerModel::Paper] {
        let mut t = Tracker::new(model, &start).unwrap();
        let mut z = start;
        for k in 1..=5 {
            for p in &mut z {
                p.position_m[1] = 0.02 * k as f64;
            }
            t.step(1.0 / 30.0, &[[0.0; 3]; 3], &z).unwrap();
        }
        let before = t.bodies();
        let new = BodyPose {
            position_m: [2.0, 1.0, 0.1],
            orientation: [0.0, 0.0, 0.0, 1.0],
        };
        t.reset_body(0, &new).unwrap();
        let after = t.bodies();
        assert_eq!(after[0].position_m, new.position_m, "{model:?}");
        assert_eq!(after[0].velocity_mps, [0.0; 3], "{model:?}");
        assert_eq!(after[1], before[1], "{model:?}");
        assert!(t.reset_body(3, &new).is_err());
        let bad = BodyPose {
            position_m: [f64::NAN, 0.0, 0.0],
            orientation: [1.0, 0.0, 0.0, 0.0],
        };
        assert!(t.reset_body(1, &bad).is_err());
    }
}
