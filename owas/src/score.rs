//! The paper's continuous weighted score P = a*back + b*arms + c*legs + d*load, mapped to an
//! action category by three thresholds, and its calibration against the standard table.
//!
//! The paper gives neither the weights nor the thresholds. The defaults here are fitted: an
//! exhaustive search over a grid of weights, and for each weight vector the thresholds that
//! maximise the number of the 252 table cells whose category the score reproduces (found
//! exactly by dynamic programming over the sorted scores). [`calibrate`] is that fit; the
//! example `calibrate` re-runs it. The legs code is nominal (7, walking, is a light posture),
//! so no linear score reproduces the table fully: the agreement is reported, not assumed.

use crate::codes::{ActionCategory, PostureCode};
use crate::error::{Error, Result};
use crate::table::CELL_COUNT;

/// The four weights of the score.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ScoreWeights {
    /// Weight of the back code (the paper's alpha).
    pub back: f64,
    /// Weight of the arms code (beta).
    pub arms: f64,
    /// Weight of the legs code (gamma).
    pub legs: f64,
    /// Weight of the load code (delta); must be >= 0 so more load never lowers the score.
    pub load: f64,
}

/// Default weights, fitted by [`calibrate`] on [`CalibrationGrid::default`].
pub const DEFAULT_WEIGHTS: ScoreWeights = ScoreWeights {
    back: 1.0,
    arms: 0.2,
    legs: 0.05,
    load: 0.2,
};
/// Default thresholds for categories 2, 3 and 4, fitted with [`DEFAULT_WEIGHTS`].
pub const DEFAULT_THRESHOLDS: [f64; 3] = [2.425, 2.775, 3.175];

/// The weighted score with its category thresholds.
///
/// ```
/// use hrc_owas::{ActionCategory, PostureCode, WeightedScore};
/// let score = WeightedScore::default();
/// let code: PostureCode = "1121".parse()?;
/// assert_eq!(score.category(code), ActionCategory::NoAction);
/// # Ok::<(), hrc_owas::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(try_from = "WeightedScoreParts"))]
pub struct WeightedScore {
    weights: ScoreWeights,
    thresholds: [f64; 3],
}

/// The fields of a [`WeightedScore`] as read from a file, validated by [`WeightedScore::new`].
#[cfg(feature = "serde")]
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct WeightedScoreParts {
    weights: ScoreWeights,
    thresholds: [f64; 3],
}

#[cfg(feature = "serde")]
impl TryFrom<WeightedScoreParts> for WeightedScore {
    type Error = Error;
    fn try_from(parts: WeightedScoreParts) -> Result<Self> {
        Self::new(parts.weights, parts.thresholds)
    }
}

impl Default for WeightedScore {
    fn default() -> Self {
        Self {
            weights: DEFAULT_WEIGHTS,
            thresholds: DEFAULT_THRESHOLDS,
        }
    }
}

/// How well a score reproduces the standard table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct TableAgreement {
    /// Cells where the score's category equals the table's.
    pub matching: usize,
    /// Cells compared (252).
    pub total: usize,
    /// `confusion[table - 1][score - 1]`: how many cells of each table category got each
    /// score category.
    pub confusion: [[usize; 4]; 4],
}

impl TableAgreement {
    /// Share of matching cells, 0..=1.
    #[must_use]
    pub fn rate(&self) -> f64 {
        self.matching as f64 / self.total as f64
    }
}

impl WeightedScore {
    /// A score with the given weights and thresholds. Every value must be finite, the
    /// thresholds strictly increasing and the load weight >= 0.
    pub fn new(weights: ScoreWeights, thresholds: [f64; 3]) -> Result<Self> {
        let named = [
            ("weights.back", weights.back),
            ("weights.arms", weights.arms),
            ("weights.legs", weights.legs),
            ("weights.load", weights.load),
            ("thresholds[0]", thresholds[0]),
            ("thresholds[1]", thresholds[1]),
            ("thresholds[2]", thresholds[2]),
        ];
        for (name, value) in named {
            if !value.is_finite() {
                return Err(Error::InvalidConfig {
                    name,
                    value,
                    reason: "must be finite",
                });
            }
        }
        if weights.load < 0.0 {
            return Err(Error::InvalidConfig {
                name: "weights.load",
                value: weights.load,
                reason: "must be >= 0 so that more load never lowers the category",
            });
        }
        let [t2, t3, t4] = thresholds;
        for (name, value, previous) in [("thresholds[1]", t3, t2), ("thresholds[2]", t4, t3)] {
            if value <= previous {
                return Err(Error::InvalidConfig {
                    name,
                    value,
                    reason: "thresholds must be strictly increasing",
                });
            }
        }
        Ok(Self {
            weights,
            thresholds,
        })
    }

    /// The weights.
    #[must_use]
    pub const fn weights(&self) -> ScoreWeights {
        self.weights
    }

    /// The thresholds: a score at or above `thresholds[k]` is at least category `k + 2`.
    #[must_use]
    pub const fn thresholds(&self) -> [f64; 3] {
        self.thresholds
    }

    /// The score P of a posture code.
    #[must_use]
    #[inline]
    pub fn score(&self, code: PostureCode) -> f64 {
        let w = &self.weights;
        w.back * f64::from(code.back.code())
            + w.arms * f64::from(code.arms.code())
            + w.legs * f64::from(code.legs.code())
            + w.load * f64::from(code.load.code())
    }

    /// The category of a score value.
    #[must_use]
    #[inline]
    pub fn category_of_score(&self, score: f64) -> ActionCategory {
        let [t2, t3, t4] = self.thresholds;
        if score >= t4 {
            ActionCategory::Immediately
        } else if score >= t3 {
            ActionCategory::AsSoonAsPossible
        } else if score >= t2 {
            ActionCategory::NearFuture
        } else {
            ActionCategory::NoAction
        }
    }

    /// The category of a posture code by the score.
    #[must_use]
    #[inline]
    pub fn category(&self, code: PostureCode) -> ActionCategory {
        self.category_of_score(self.score(code))
    }

    /// Compares the score's categories with the standard table over all 252 cells.
    #[must_use]
    pub fn agreement_with_table(&self) -> TableAgreement {
        let mut confusion = [[0usize; 4]; 4];
        let mut matching = 0;
        for code in PostureCode::all() {
            let (table, ours) = (code.action_category(), self.category(code));
            if let Some(cell) = confusion
                .get_mut(table.index())
                .and_then(|row| row.get_mut(ours.index()))
            {
                *cell += 1;
            }
            matching += usize::from(table == ours);
        }
        TableAgreement {
            matching,
            total: CELL_COUNT,
            confusion,
        }
    }
}

/// The weight grid [`calibrate`] searches: the back weight is fixed (the score's scale is
/// free), the other three run over `min..=max` in `steps` equal steps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CalibrationGrid {
    /// Fixed weight of the back code.
    pub back: f64,
    /// Smallest arms, legs and load weight tried.
    pub min: f64,
    /// Largest arms, legs and load weight tried.
    pub max: f64,
    /// Number of steps between `min` and `max`.
    pub steps: usize,
}

impl Default for CalibrationGrid {
    /// Weights 0 to 2 in steps of 0.05 (41^3 = 68,921 weight vectors), back fixed at 1.
    fn default() -> Self {
        Self {
            back: 1.0,
            min: 0.0,
            max: 2.0,
            steps: 40,
        }
    }
}

/// For fixed weights, the thresholds that maximise the agreement with the table, and that
/// agreement (number of matching cells). Ties keep the smallest weights and the lowest
/// thresholds, so the result is deterministic.
#[must_use]
pub fn best_thresholds(weights: ScoreWeights) -> ([f64; 3], usize) {
    let probe = WeightedScore {
        weights,
        thresholds: [0.0, 1.0, 2.0],
    };
    let mut cells: Vec<(f64, usize)> = PostureCode::all()
        .map(|c| (probe.score(c), c.action_category().index()))
        .collect();
    cells.sort_by(|a, b| a.0.total_cmp(&b.0));
    // Groups of equal score: a threshold can only fall between groups.
    let mut groups: Vec<(f64, [usize; 4])> = Vec::new();
    for (score, category) in cells {
        match groups.last_mut() {
            Some((s, counts)) if (*s - score).abs() < 1e-9 => {
                if let Some(n) = counts.get_mut(category) {
                    *n += 1;
                }
            }
            _ => {
                let mut counts = [0; 4];
                if let Some(n) = counts.get_mut(category) {
                    *n = 1;
                }
                groups.push((score, counts));
            }
        }
    }
    // best[g][k]: most matches with groups 0..=g assigned non-decreasing categories, group g
    // getting category k; from[g][k] is then the category of group g - 1.
    let mut best: Vec<[usize; 4]> = Vec::with_capacity(groups.len());
    let mut from: Vec<[usize; 4]> = Vec::with_capacity(groups.len());
    for (_, counts) in &groups {
        let previous = best.last().copied();
        let mut row = [0usize; 4];
        let mut back = [0usize; 4];
        for (k, (cell, link)) in row.iter_mut().zip(back.iter_mut()).enumerate() {
            let (prev_best, prev_k) = previous.map_or((0, 0), |p| argmax(p.iter().take(k + 1)));
            *cell = prev_best + counts.get(k).copied().unwrap_or(0);
            *link = prev_k;
        }
        best.push(row);
        from.push(back);
    }
    let (matches, mut k) = best.last().map_or((0, 0), |last| argmax(last.iter()));
    // Walk back to find each group's category, then put each threshold midway between the
    // last group below it and the first group at or above it.
    let mut assigned = vec![0usize; groups.len()];
    for (a, links) in assigned.iter_mut().zip(&from).rev() {
        *a = k;
        k = links.get(k).copied().unwrap_or(0);
    }
    let top = groups.last().map_or(0.0, |g| g.0);
    let mut thresholds = [top + 1.0, top + 2.0, top + 3.0];
    for (category, threshold) in (1..).zip(thresholds.iter_mut()) {
        if let Some(g) = assigned.iter().position(|&a| a >= category) {
            let above = groups.get(g).map_or(top, |x| x.0);
            *threshold = match g.checked_sub(1).and_then(|b| groups.get(b)) {
                Some(below) => (below.0 + above) / 2.0,
                None => above - 0.5,
            };
        }
    }
    // Empty categories at the top would leave equal thresholds; keep them strictly increasing.
    let [t2, mut t3, mut t4] = thresholds;
    if t3 <= t2 {
        t3 = t2 + 1e-6;
    }
    if t4 <= t3 {
        t4 = t3 + 1e-6;
    }
    let thresholds = [t2, t3, t4];
    (thresholds, matches)
}

/// The largest value and its position; the first one on ties.
fn argmax<'a>(values: impl Iterator<Item = &'a usize>) -> (usize, usize) {
    values
        .enumerate()
        .fold((0, 0), |acc, (i, &v)| if v > acc.0 { (v, i) } else { acc })
}

/// The result of [`calibrate`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Calibration {
    /// The best score found.
    pub score: WeightedScore,
    /// Its agreement with the table.
    pub agreement: TableAgreement,
}

/// Fits weights and thresholds to the standard table by exhaustive search over `grid`.
pub fn calibrate(grid: &CalibrationGrid) -> Result<Calibration> {
    if grid.steps == 0 || !(grid.min.is_finite() && grid.max.is_finite() && grid.min <= grid.max) {
        return Err(Error::InvalidConfig {
            name: "grid.steps",
            value: grid.steps as f64,
            reason: "the grid needs steps >= 1 and finite min <= max",
        });
    }
    let value = |i: usize| grid.min + (grid.max - grid.min) * i as f64 / grid.steps as f64;
    let mut best: Option<(usize, ScoreWeights, [f64; 3])> = None;
    for i in 0..=grid.steps {
        for j in 0..=grid.steps {
            for k in 0..=grid.steps {
                let weights = ScoreWeights {
                    back: grid.back,
                    arms: value(i),
                    legs: value(j),
                    load: value(k),
                };
                let (thresholds, matches) = best_thresholds(weights);
                if best.as_ref().is_none_or(|b| matches > b.0) {
                    best = Some((matches, weights, thresholds));
                }
            }
        }
    }
    let (_, weights, thresholds) = best.ok_or(Error::InvalidConfig {
        name: "grid.steps",
        value: grid.steps as f64,
        reason: "the grid is empty",
    })?;
    let score = WeightedScore::new(weights, thresholds)?;
    Ok(Calibration {
        score,
        agreement: score.agreement_with_table(),
    })
}
