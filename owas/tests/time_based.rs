//! The time-based classification against the committed CSV, and its column boundaries.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)] // tests may fail loudly

use hrc_owas::{ActionCategory, Arms, Back, Error, Legs, time_based};

const CSV: &str = include_str!("../data/owas_time_based.csv");

#[test]
fn every_cell_matches_the_committed_csv() -> hrc_owas::Result<()> {
    let mut rows = 0;
    for line in CSV.lines().skip(1) {
        let fields: Vec<&str> = line.split(',').collect();
        let code: i64 = fields[1].parse().unwrap();
        for (column, expected) in fields[2..].iter().enumerate() {
            // The middle of each decile column, and its upper bound.
            for share in [column as f64 / 10.0 + 0.05, (column + 1) as f64 / 10.0] {
                let got = match fields[0] {
                    "back" => time_based::back(Back::new(code)?, share)?,
                    "arms" => time_based::arms(Arms::new(code)?, share)?,
                    "legs" => time_based::legs(Legs::new(code)?, share)?,
                    other => panic!("unknown part {other}"),
                };
                assert_eq!(
                    got,
                    ActionCategory::new(expected.parse().unwrap())?,
                    "{line} at {share}"
                );
            }
        }
        rows += 1;
    }
    assert_eq!(rows, 4 + 3 + 7);
    Ok(())
}

#[test]
fn upper_bounds_are_inclusive() -> hrc_owas::Result<()> {
    // Back bent: 1 up to 30 %, 2 from just above 30 % to 80 %, 3 above 80 %.
    let bent = |share| time_based::back(Back::Bent, share);
    assert_eq!(bent(0.0)?, ActionCategory::NoAction);
    assert_eq!(bent(0.30)?, ActionCategory::NoAction);
    assert_eq!(bent(0.1 + 0.2)?, ActionCategory::NoAction); // 0.30000000000000004
    assert_eq!(bent(0.300_001)?, ActionCategory::NearFuture);
    assert_eq!(bent(0.80)?, ActionCategory::NearFuture);
    assert_eq!(bent(0.800_001)?, ActionCategory::AsSoonAsPossible);
    assert_eq!(bent(1.0)?, ActionCategory::AsSoonAsPossible);
    // Legs two bent: 1 up to 10 %, 2 above.
    assert_eq!(
        time_based::legs(Legs::TwoBent, 0.10)?,
        ActionCategory::NoAction
    );
    assert_eq!(
        time_based::legs(Legs::TwoBent, 0.100_1)?,
        ActionCategory::NearFuture
    );
    Ok(())
}

#[test]
fn shares_outside_zero_to_one_are_errors() {
    assert_eq!(
        time_based::back(Back::Bent, 1.01),
        Err(Error::InvalidTimeShare { share: 1.01 })
    );
    assert!(time_based::arms(Arms::BothAtOrAbove, -0.1).is_err());
    assert!(time_based::legs(Legs::Walking, f64::NAN).is_err());
}

#[test]
fn categories_of_a_session_take_the_worst() {
    let c = time_based::categories(
        &[0.5, 0.5, 0.0, 0.0],
        &[1.0, 0.0, 0.0],
        &[0.0, 0.55, 0.0, 0.45, 0.0, 0.0, 0.0],
    );
    assert_eq!(c.back[1], ActionCategory::NearFuture); // bent 50 %
    assert_eq!(c.legs[3], ActionCategory::AsSoonAsPossible); // two bent legs 45 %
    assert_eq!(c.worst, ActionCategory::AsSoonAsPossible);
}
