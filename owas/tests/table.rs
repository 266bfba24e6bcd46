//! The action-category table against the committed CSV, cell by cell, and the contested cells.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)] // tests may fail loudly

use hrc_owas::{ActionCategory, PostureCode, table};

const CSV: &str = include_str!("../data/owas_action_categories.csv");

#[test]
fn every_cell_matches_the_committed_csv() -> hrc_owas::Result<()> {
    let mut lines = CSV.lines();
    assert_eq!(lines.next(), Some("back,arms,legs,load,ac"));
    let mut seen = 0;
    for (line, expected_code) in lines.zip(PostureCode::all()) {
        let v: Vec<i64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        let code = PostureCode::from_digits(v[0], v[1], v[2], v[3])?;
        assert_eq!(code, expected_code, "CSV row order: {line}");
        assert_eq!(
            code.action_category(),
            ActionCategory::new(v[4])?,
            "cell back {} arms {} legs {} load {}",
            v[0],
            v[1],
            v[2],
            v[3]
        );
        seen += 1;
    }
    assert_eq!(seen, table::CELL_COUNT);
    Ok(())
}

#[test]
fn contested_cells_take_the_consensus_value() -> hrc_owas::Result<()> {
    // See the crate README: each value is the majority of independent transcriptions.
    for (code, category) in [
        ("2253", 4),
        ("3373", 1),
        ("4132", 2),
        ("1253", 2),
        ("1343", 3),
    ] {
        let code: PostureCode = code.parse()?;
        assert_eq!(
            code.action_category(),
            ActionCategory::new(category)?,
            "{code}"
        );
    }
    Ok(())
}

#[test]
fn known_rows_read_as_printed() -> hrc_owas::Result<()> {
    // Row back 2 / arms 2 of the printed matrix: 223 223 233 344 344 334 234.
    let printed = "223223233344344334234";
    for (i, digit) in printed.bytes().enumerate() {
        let code = PostureCode::from_digits(2, 2, (i / 3 + 1) as i64, (i % 3 + 1) as i64)?;
        assert_eq!(code.action_category().code(), digit - b'0', "{code}");
    }
    assert_eq!(table::TABLE[3][2][0], [4, 4, 4]);
    Ok(())
}

#[test]
fn more_load_never_lowers_the_category() {
    for code in PostureCode::all() {
        for heavier in hrc_owas::Load::ALL.into_iter().filter(|l| *l > code.load) {
            let h = PostureCode {
                load: heavier,
                ..code
            };
            assert!(
                h.action_category() >= code.action_category(),
                "{code} -> {h}"
            );
        }
    }
}

#[test]
fn a_straight_back_never_exceeds_category_3() {
    let worst = PostureCode::all()
        .filter(|c| c.back == hrc_owas::Back::Straight)
        .map(PostureCode::action_category)
        .max();
    assert_eq!(worst, Some(ActionCategory::AsSoonAsPossible));
}
