//! The standard OWAS action-category table: all 4 x 3 x 7 x 3 = 252 combinations of back, arms,
//! legs and load codes, each mapped to an action category 1-4.
//!
//! Provenance and the cross-check of published transcriptions are documented in the crate
//! README ("The action-category table"); the table is tested cell by cell against
//! `data/owas_action_categories.csv`.

use crate::codes::{ActionCategory, Arms, Back, Legs, Load, PostureCode};

/// The table as OWAS prints it: `TABLE[back - 1][arms - 1]` is one row of the printed matrix,
/// 7 leg codes x 3 load codes.
#[rustfmt::skip]
pub const TABLE: [[[[u8; 3]; 7]; 3]; 4] = [
    // legs:  1          2          3          4          5          6          7
    [ // back 1
        [[1, 1, 1], [1, 1, 1], [1, 1, 1], [2, 2, 2], [2, 2, 2], [1, 1, 1], [1, 1, 1]], // arms 1
        [[1, 1, 1], [1, 1, 1], [1, 1, 1], [2, 2, 2], [2, 2, 2], [1, 1, 1], [1, 1, 1]], // arms 2
        [[1, 1, 1], [1, 1, 1], [1, 1, 1], [2, 2, 3], [2, 2, 3], [1, 1, 1], [1, 1, 2]], // arms 3
    ],
    [ // back 2
        [[2, 2, 3], [2, 2, 3], [2, 2, 3], [3, 3, 3], [3, 3, 3], [2, 2, 2], [2, 3, 3]],
        [[2, 2, 3], [2, 2, 3], [2, 3, 3], [3, 4, 4], [3, 4, 4], [3, 3, 4], [2, 3, 4]],
        [[3, 3, 4], [2, 2, 3], [3, 3, 3], [3, 4, 4], [4, 4, 4], [4, 4, 4], [2, 3, 4]],
    ],
    [ // back 3
        [[1, 1, 1], [1, 1, 1], [1, 1, 2], [3, 3, 3], [4, 4, 4], [1, 1, 1], [1, 1, 1]],
        [[2, 2, 3], [1, 1, 1], [1, 1, 2], [4, 4, 4], [4, 4, 4], [3, 3, 3], [1, 1, 1]],
        [[2, 2, 3], [1, 1, 1], [2, 3, 3], [4, 4, 4], [4, 4, 4], [4, 4, 4], [1, 1, 1]],
    ],
    [ // back 4
        [[2, 3, 3], [2, 2, 3], [2, 2, 3], [4, 4, 4], [4, 4, 4], [4, 4, 4], [2, 3, 4]],
        [[3, 3, 4], [2, 3, 4], [3, 3, 4], [4, 4, 4], [4, 4, 4], [4, 4, 4], [2, 3, 4]],
        [[4, 4, 4], [2, 3, 4], [3, 3, 4], [4, 4, 4], [4, 4, 4], [4, 4, 4], [2, 3, 4]],
    ],
];

/// Number of cells in the table.
pub const CELL_COUNT: usize = 4 * 3 * 7 * 3;

const fn category(code: u8) -> ActionCategory {
    match code {
        1 => ActionCategory::NoAction,
        2 => ActionCategory::NearFuture,
        3 => ActionCategory::AsSoonAsPossible,
        _ => ActionCategory::Immediately,
    }
}

/// The table flattened in [`PostureCode::all`] order, as categories, for a branch-free lookup.
#[allow(clippy::indexing_slicing)] // const evaluation: an out-of-range index fails the build
const FLAT: [ActionCategory; CELL_COUNT] = {
    let mut flat = [ActionCategory::NoAction; CELL_COUNT];
    let mut i = 0;
    while i < CELL_COUNT {
        let (back, rest) = (i / 63, i % 63);
        let (arms, rest) = (rest / 21, rest % 21);
        let (legs, load) = (rest / 3, rest % 3);
        flat[i] = category(TABLE[back][arms][legs][load]);
        i += 1;
    }
    flat
};

/// Position of a code in [`PostureCode::all`] order (0..252).
#[must_use]
pub const fn cell_index(code: PostureCode) -> usize {
    code.back.index() * 63 + code.arms.index() * 21 + code.legs.index() * 3 + code.load.index()
}

/// The action category of a posture code from the standard table.
#[must_use]
#[inline]
pub fn action_category(code: PostureCode) -> ActionCategory {
    // `cell_index` of valid codes is < CELL_COUNT by construction; the fallback is unreachable.
    FLAT.get(cell_index(code))
        .copied()
        .unwrap_or(ActionCategory::Immediately)
}

/// The action category of four codes; the same as [`action_category`].
#[must_use]
pub fn lookup(back: Back, arms: Arms, legs: Legs, load: Load) -> ActionCategory {
    action_category(PostureCode::new(back, arms, legs, load))
}
