//! The replay format: a `t` column sets the time steps, columns are found by name, CRLF
//! files read the same.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

use std::io::BufReader;

use hrc_ukf::replay;
use hrc_ukf::tracker::{Tracker, TrackerModel};

const SCENARIO: &str = include_str!("fixtures/scenario.csv");

/// The first `n` rows of the scenario with a `t` column of uneven steps, the columns in
/// reverse order and an extra column.
fn with_times(n: usize, crlf: bool) -> (String, Vec<f64>) {
    let mut lines = SCENARIO.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let mut out = String::new();
    let mut reversed: Vec<&str> = header.iter().rev().copied().collect();
    reversed.push("t");
    reversed.push("note");
    out += &reversed.join(",");
    let mut times = Vec::new();
    let mut t = 10.0;
    for (k, line) in lines.take(n).enumerate() {
        if k > 0 {
            t += if k % 2 == 0 { 0.02 } else { 0.05 };
        }
        times.push(t);
        let mut cells: Vec<String> = line.split(',').rev().map(str::to_owned).collect();
        cells.push(format!("{t}"));
        cells.push("x".to_owned());
        out += if crlf { "\r\n" } else { "\n" };
        out += &cells.join(",");
    }
    out += "\n";
    (out, times)
}

#[test]
fn a_t_column_gives_the_time_steps() {
    let (text, times) = with_times(40, false);
    let rows = replay::read_input(BufReader::new(text.as_bytes()), "t.csv").unwrap();
    assert_eq!(rows.len(), 40);
    assert_eq!(rows[3].t_s, Some(times[3]));
    for model in [TrackerModel::Paper, TrackerModel::Quaternion] {
        let out = replay::run(model, &rows).unwrap();
        let mut tracker = Tracker::new(model, &rows[0].z).unwrap();
        for (i, row) in rows.iter().enumerate().skip(1) {
            tracker
                .step(times[i] - times[i - 1], &row.omega_radps, &row.z)
                .unwrap();
        }
        let last = out.last().unwrap();
        let body = tracker.bodies()[2];
        let offset = if model == TrackerModel::Quaternion {
            2 * 13
        } else {
            2 * 10
        };
        assert_eq!(last.x[offset], body.position_m[0], "{model:?}");
    }
    // The same rows without the t column use 1/30 s and give other estimates.
    let plain = replay::read_input(BufReader::new(SCENARIO.as_bytes()), "s.csv").unwrap();
    let a = replay::run(TrackerModel::Quaternion, &rows).unwrap();
    let b = replay::run(TrackerModel::Quaternion, &plain[..40]).unwrap();
    assert_ne!(a.last().unwrap().x[3], b.last().unwrap().x[3]);
}

#[test]
fn crlf_and_reordered_columns_read_the_same() {
    let (lf, _) = with_times(10, false);
    let (crlf, _) = with_times(10, true);
    let a = replay::read_input(BufReader::new(lf.as_bytes()), "lf.csv").unwrap();
    let b = replay::read_input(BufReader::new(crlf.as_bytes()), "crlf.csv").unwrap();
    assert_eq!(a, b);
    let plain = replay::read_input(BufReader::new(SCENARIO.as_bytes()), "s.csv").unwrap();
    for (x, y) in a.iter().zip(&plain) {
        assert_eq!((x.k, x.omega_radps, x.z), (y.k, y.omega_radps, y.z));
    }
}

#[test]
fn empty_files_and_non_increasing_times_are_errors() {
    let err = |text: &str| {
        replay::read_input(BufReader::new(text.as_bytes()), "bad.csv")
            .unwrap_err()
            .to_string()
    };
    assert!(err("").contains("the file is empty"));
    let header = SCENARIO.lines().next().unwrap();
    assert!(err(&format!("{header}\n")).contains("no data rows"));
    let (text, _) = with_times(5, false);
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    // Make row 3's t equal row 2's.
    let t2 = lines[2].rsplit(',').nth(1).unwrap().to_owned();
    let mut cells: Vec<String> = lines[3].split(',').map(str::to_owned).collect();
    let n = cells.len();
    cells[n - 2] = t2;
    lines[3] = cells.join(",");
    let message = err(&lines.join("\n"));
    assert!(
        message.contains("row 4, column \"t\"") && message.contains("does not increase"),
        "{message}"
    );
}

#[test]
fn numbers_are_written_with_17_significant_digits() {
    assert_eq!(replay::format_g17(0.1), "0.10000000000000001");
    assert_eq!(replay::format_g17(1.0 / 3.0), "0.33333333333333331");
    assert_eq!(replay::format_g17(100.0), "100");
    assert_eq!(replay::format_g17(-2.5e-7), "-2.4999999999999999e-07");
    assert_eq!(replay::format_g17(1e20), "1e+20");
    assert_eq!(replay::format_g17(0.0), "0");
}

#[test]
fn headers_with_a_bom_or_quotes_read_and_duplicates_are_errors() {
    let (text, _) = with_times(5, false);
    let bom = format!("\u{feff}{}", text.replacen("k,", "\"k\",", 1));
    let rows = replay::read_input(BufReader::new(bom.as_bytes()), "bom.csv").unwrap();
    assert_eq!(rows.len(), 5);
    let duplicate = text.replacen(",note", ",k", 1);
    let err = replay::read_input(BufReader::new(duplicate.as_bytes()), "dup.csv")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("column \"k\": the column appears twice"),
        "{err}"
    );
    let huge_k = SCENARIO.replacen("\n1,", "\n1e30,", 1);
    let err = replay::read_input(BufReader::new(huge_k.as_bytes()), "k.csv")
        .unwrap_err()
        .to_string();
    assert!(err.contains("row 3, column \"k\""), "{err}");
}

#[test]
fn a_failing_step_names_its_k_and_changes_no_body() {
    let mut rows = replay::read_input(BufReader::new(SCENARIO.as_bytes()), "s.csv").unwrap();
    rows.truncate(6);
    rows[4].omega_radps[1][0] = 1e300; // finite, but its prediction overflows
    let err = replay::run(TrackerModel::Paper, &rows).unwrap_err();
    // The step's error is the source, said once in a reported chain.
    assert_eq!(err.to_string(), "step k = 4");
    assert!(std::error::Error::source(&err).is_some(), "{err:?}");
    let mut tracker = Tracker::new(TrackerModel::Paper, &rows[0].z).unwrap();
    for row in &rows[1..4] {
        tracker.step(1.0 / 30.0, &row.omega_radps, &row.z).unwrap();
    }
    let before = tracker.bodies();
    assert!(
        tracker
            .step(1.0 / 30.0, &rows[4].omega_radps, &rows[4].z)
            .is_err()
    );
    assert_eq!(tracker.bodies(), before);
    // And the tracker goes on from there.
    tracker
        .step(1.0 / 30.0, &rows[5].omega_radps, &rows[5].z)
        .unwrap();
}

#[test]
fn small_numbers_use_the_exponent_form_like_c() {
    assert_eq!(replay::format_g17(1e-5), "1.0000000000000001e-05");
    assert_eq!(replay::format_g17(1e-4), "0.0001");
    assert_eq!(replay::format_g17(1e17), "1e+17");
    assert_eq!(replay::format_g17(12345678901234567.0), "12345678901234568");
}
