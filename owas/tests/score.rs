//! The weighted score: its calibrated defaults and their agreement with the table.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)] // tests may fail loudly

use hrc_owas::score::{CalibrationGrid, DEFAULT_THRESHOLDS, DEFAULT_WEIGHTS, calibrate};
use hrc_owas::{ActionCategory, Error, PostureCode, ScoreWeights, WeightedScore};

#[test]
fn default_score_agrees_with_146_of_252_cells() {
    let agreement = WeightedScore::default().agreement_with_table();
    assert_eq!(agreement.matching, 146);
    assert_eq!(agreement.total, 252);
    assert!((agreement.rate() - 0.579_365).abs() < 1e-6);
    assert_eq!(
        agreement.confusion,
        [
            [43, 1, 0, 28],
            [16, 12, 8, 17],
            [1, 3, 23, 28],
            [0, 0, 4, 68]
        ]
    );
}

#[test]
fn calibration_reproduces_the_defaults() -> hrc_owas::Result<()> {
    // A small grid around the default weights (steps of 0.05 up to 0.5) keeps the test fast;
    // the example `calibrate` runs the full default grid.
    let grid = CalibrationGrid {
        back: 1.0,
        min: 0.0,
        max: 0.5,
        steps: 10,
    };
    let fit = calibrate(&grid)?;
    assert_eq!(fit.agreement.matching, 146);
    let w = fit.score.weights();
    for (got, want) in [
        (w.arms, DEFAULT_WEIGHTS.arms),
        (w.legs, DEFAULT_WEIGHTS.legs),
        (w.load, DEFAULT_WEIGHTS.load),
    ] {
        assert!((got - want).abs() < 1e-12, "{got} vs {want}");
    }
    for (got, want) in fit.score.thresholds().iter().zip(DEFAULT_THRESHOLDS) {
        assert!((got - want).abs() < 1e-9, "{got} vs {want}");
    }
    Ok(())
}

#[test]
fn score_is_the_weighted_sum() -> hrc_owas::Result<()> {
    let weights = ScoreWeights {
        back: 1.0,
        arms: 0.5,
        legs: 0.25,
        load: 2.0,
    };
    let score = WeightedScore::new(weights, [3.0, 5.0, 7.0])?;
    let code: PostureCode = "2143".parse()?;
    assert_eq!(score.score(code), 2.0 + 0.5 + 1.0 + 6.0);
    assert_eq!(score.category(code), ActionCategory::Immediately);
    assert_eq!(score.category_of_score(2.999), ActionCategory::NoAction);
    assert_eq!(score.category_of_score(3.0), ActionCategory::NearFuture);
    assert_eq!(
        score.category_of_score(5.0),
        ActionCategory::AsSoonAsPossible
    );
    Ok(())
}

#[test]
fn invalid_scores_are_rejected() {
    let w = DEFAULT_WEIGHTS;
    assert!(matches!(
        WeightedScore::new(w, [3.0, 2.0, 4.0]),
        Err(Error::InvalidConfig {
            name: "thresholds[1]",
            ..
        })
    ));
    assert!(matches!(
        WeightedScore::new(ScoreWeights { load: -1.0, ..w }, [1.0, 2.0, 3.0]),
        Err(Error::InvalidConfig {
            name: "weights.load",
            ..
        })
    ));
    assert!(
        WeightedScore::new(
            ScoreWeights {
                arms: f64::NAN,
                ..w
            },
            [1.0, 2.0, 3.0]
        )
        .is_err()
    );
    assert!(
        calibrate(&CalibrationGrid {
            steps: 0,
            ..CalibrationGrid::default()
        })
        .is_err()
    );
}

#[test]
#[ignore = "the full default grid takes about 15 s unoptimised; run with --ignored or the calibrate example"]
fn full_grid_calibration_gives_the_defaults() -> hrc_owas::Result<()> {
    let fit = calibrate(&CalibrationGrid::default())?;
    assert_eq!(fit.agreement.matching, 146);
    assert_eq!(fit.score, WeightedScore::default());
    Ok(())
}

#[test]
fn thresholds_name_the_one_out_of_order() {
    let r = WeightedScore::new(DEFAULT_WEIGHTS, [1.0, 2.0, 2.0]);
    assert!(
        matches!(
            r,
            Err(Error::InvalidConfig {
                name: "thresholds[2]",
                ..
            })
        ),
        "{r:?}"
    );
}
