//! The standard OWAS time-based classification: the action category of each back, arms and
//! legs posture by the share of the observed working time spent in it.
//!
//! The table has ten columns, one per tenth of the working time. A share `s` falls in column
//! `k` (1..=10) when `(k - 1) / 10 < s <= k / 10`; a share of exactly 0 is in column 1. So
//! exactly 30 % is read in the "30 %" column, the usual reading of the printed chart, whose
//! column labels are the upper bounds. Provenance: see the crate README.

use crate::codes::{ActionCategory, Arms, Back, Legs};
use crate::error::{Error, Result};

/// Back postures 1-4, ten share columns each.
#[rustfmt::skip]
pub const BACK: [[u8; 10]; 4] = [
    [1, 1, 1, 1, 1, 1, 1, 1, 1, 1], // 1 straight
    [1, 1, 1, 2, 2, 2, 2, 2, 3, 3], // 2 bent
    [1, 1, 2, 2, 2, 3, 3, 3, 3, 3], // 3 twisted
    [1, 2, 2, 3, 3, 3, 3, 4, 4, 4], // 4 bent and twisted
];

/// Arms postures 1-3.
#[rustfmt::skip]
pub const ARMS: [[u8; 10]; 3] = [
    [1, 1, 1, 1, 1, 1, 1, 1, 1, 1], // 1 both below
    [1, 1, 1, 2, 2, 2, 2, 2, 3, 3], // 2 one at or above
    [1, 1, 2, 2, 2, 2, 2, 3, 3, 3], // 3 both at or above
];

/// Legs postures 1-7.
#[rustfmt::skip]
pub const LEGS: [[u8; 10]; 7] = [
    [1, 1, 1, 1, 1, 1, 1, 1, 1, 2], // 1 sitting
    [1, 1, 1, 1, 1, 1, 1, 1, 2, 2], // 2 two straight
    [1, 1, 1, 2, 2, 2, 2, 2, 3, 3], // 3 one straight
    [1, 2, 2, 3, 3, 3, 3, 4, 4, 4], // 4 two bent
    [1, 2, 2, 3, 3, 3, 3, 4, 4, 4], // 5 one bent
    [1, 1, 2, 2, 2, 3, 3, 3, 3, 3], // 6 kneeling
    [1, 1, 1, 1, 1, 1, 1, 1, 2, 2], // 7 walking
];

/// The column (0..10) of a share in [0, 1].
fn column(share: f64) -> Result<usize> {
    if !(0.0..=1.0).contains(&share) {
        return Err(Error::InvalidTimeShare { share });
    }
    // ceil(10 s) - 1, with s = 0 in the first column. The small epsilon keeps 0.3 (stored as
    // 0.30000000000000004 after arithmetic) in the 30 % column.
    let scaled = (share * 10.0 - 1e-9).ceil();
    Ok((scaled.max(1.0) as usize - 1).min(9))
}

fn category(row: Option<&[u8; 10]>, share: f64) -> Result<ActionCategory> {
    let col = column(share)?;
    let code = row.and_then(|r| r.get(col)).copied().unwrap_or(4);
    ActionCategory::new(i64::from(code))
}

/// Time-based category of a back posture held for `share` (0..=1) of the working time.
pub fn back(posture: Back, share: f64) -> Result<ActionCategory> {
    category(BACK.get(posture.index()), share)
}

/// Time-based category of an arms posture held for `share` of the working time.
pub fn arms(posture: Arms, share: f64) -> Result<ActionCategory> {
    category(ARMS.get(posture.index()), share)
}

/// Time-based category of a legs posture held for `share` of the working time.
pub fn legs(posture: Legs, share: f64) -> Result<ActionCategory> {
    category(LEGS.get(posture.index()), share)
}

/// The time-based category of every posture of a session, from its shares, and the worst.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct TimeBasedCategories {
    /// Category of each back code (index code - 1) by its share.
    pub back: [ActionCategory; 4],
    /// Category of each arms code by its share.
    pub arms: [ActionCategory; 3],
    /// Category of each legs code by its share.
    pub legs: [ActionCategory; 7],
    /// The highest of them all.
    pub worst: ActionCategory,
}

/// Time-based categories from per-code shares (each in [0, 1], as in
/// [`crate::SessionSummary`]). Shares outside [0, 1] are clamped: they only arise from
/// rounding.
#[must_use]
pub fn categories(
    back_share: &[f64; 4],
    arms_share: &[f64; 3],
    legs_share: &[f64; 7],
) -> TimeBasedCategories {
    let or_worst = |r: Result<ActionCategory>| r.unwrap_or(ActionCategory::Immediately);
    let clamp = |s: f64| if s.is_nan() { 0.0 } else { s.clamp(0.0, 1.0) };
    let back_cat = Back::ALL.map(|p| {
        or_worst(back(
            p,
            clamp(back_share.get(p.index()).copied().unwrap_or(0.0)),
        ))
    });
    let arms_cat = Arms::ALL.map(|p| {
        or_worst(arms(
            p,
            clamp(arms_share.get(p.index()).copied().unwrap_or(0.0)),
        ))
    });
    let legs_cat = Legs::ALL.map(|p| {
        or_worst(legs(
            p,
            clamp(legs_share.get(p.index()).copied().unwrap_or(0.0)),
        ))
    });
    let worst = back_cat
        .iter()
        .chain(&arms_cat)
        .chain(&legs_cat)
        .copied()
        .max()
        .unwrap_or(ActionCategory::NoAction);
    TimeBasedCategories {
        back: back_cat,
        arms: arms_cat,
        legs: legs_cat,
        worst,
    }
}
