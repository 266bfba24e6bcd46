//! The `ukf-replay` program, run as a user runs it.
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::indexing_slicing,
    clippy::print_stderr
)]

use std::path::PathBuf;
use std::process::Command;

fn dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("ukf-replay-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn replay(model: &str, input: &str, output: &PathBuf) -> (bool, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_ukf-replay"))
        .args(["--model", model, "--input", input, "--output"])
        .arg(output)
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

const SCENARIO: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/scenario.csv");

#[test]
fn paper_replay_reproduces_filterpy() {
    let output = dir().join("paper.csv");
    let (ok, stderr) = replay("paper", SCENARIO, &output);
    assert!(ok, "{stderr}");
    let ours = std::fs::read_to_string(&output).unwrap();
    let reference = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/paper_filterpy.csv"
    ))
    .unwrap();
    let (ours, reference): (Vec<&str>, Vec<&str>) =
        (ours.lines().collect(), reference.lines().collect());
    assert_eq!(ours[0], reference[0], "same header");
    assert_eq!(ours.len(), 301);
    for (a, b) in ours[1..].iter().zip(&reference[1..]) {
        let a: Vec<f64> = a.split(',').map(|v| v.parse().unwrap()).collect();
        let b: Vec<f64> = b.split(',').map(|v| v.parse().unwrap()).collect();
        for (i, (x, y)) in a.iter().zip(&b).enumerate().skip(1) {
            let err = if i <= 30 {
                (x - y).abs()
            } else {
                ((x - y) / y).abs()
            };
            assert!(err <= 1e-7, "column {i}: {x} vs {y}");
        }
    }
}

#[test]
fn quaternion_replay_has_angular_velocity_columns() {
    let output = dir().join("quaternion.csv");
    let (ok, stderr) = replay("quaternion", SCENARIO, &output);
    assert!(ok, "{stderr}");
    let text = std::fs::read_to_string(&output).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    assert_eq!(header.len(), 1 + 2 * 3 * 13);
    assert!(header.contains(&"xpost_rhand_wz") && header.contains(&"Ppost_parcel_wx"));
    assert_eq!(text.lines().count(), 301);
}

#[test]
fn bad_files_name_the_row_and_column() {
    let d = dir();
    let scenario = std::fs::read_to_string(SCENARIO).unwrap();
    let lines: Vec<&str> = scenario.lines().collect();
    let header = lines[0];
    // A missing column.
    let missing = header.replace("z_lhand_qx", "z_lhand_qq");
    let second_column = header.split(',').nth(1).unwrap();
    let not_a_number = format!("row 3, column \"{second_column}\": not a number");
    let cases: Vec<(String, &str)> = vec![
        (
            format!("{missing}\n{}\n", lines[1]),
            "row 1, column \"z_lhand_qx\": missing column",
        ),
        (
            format!(
                "{header}\n{}\n{}\n",
                lines[1],
                lines[2]
                    .replacen(',', ",abc,", 1)
                    .replacen(",abc,", ",abc", 1)
            ),
            &not_a_number,
        ),
        (
            format!("{header}\n{}\n{}\n{}\n", lines[1], lines[3], lines[2]),
            "row 4, column \"k\": k = 1 does not increase (previous 2)",
        ),
        (
            format!("{header}\n{}\n", lines[2]),
            "row 2, column \"k\": the first row must have k = 0",
        ),
    ];
    for (i, (text, expected)) in cases.iter().enumerate() {
        let input = d.join(format!("bad{i}.csv"));
        std::fs::write(&input, text).unwrap();
        let (ok, stderr) = replay("paper", input.to_str().unwrap(), &d.join("out.csv"));
        assert!(!ok, "case {i} accepted");
        assert!(stderr.contains(expected), "case {i}: {stderr}");
    }
    let (ok, stderr) = replay("paper", "does/not/exist.csv", &d.join("out.csv"));
    assert!(
        !ok && stderr.contains("cannot open does/not/exist.csv"),
        "{stderr}"
    );
}
