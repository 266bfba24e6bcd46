//! The `hrc` program.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

use std::path::PathBuf;
use std::process::Command;

fn dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("hrc-cli-test-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn hrc(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_hrc"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn demo_prints_the_table_and_writes_the_report() {
    let out = dir("demo");
    let (ok, stdout, stderr) = hrc(&[
        "demo",
        "--fast",
        "--seconds",
        "20",
        "--seed",
        "3",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{stderr}");
    for row in [
        "| pose update rate | 14.99 Hz | 30.00 Hz |",
        "| grasp-intention accuracy |",
        "| volumetric weight mean error |",
        "report: ",
    ] {
        assert!(stdout.contains(row), "{row} not in\n{stdout}");
    }
    // The progress bar goes to stderr in fast mode.
    assert!(stderr.contains("frames/s"), "{stderr}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["seed"], 3);
    assert_eq!(summary["mode"], "fast");
    assert_eq!(summary["frames_assessed"], 600);
    assert!(out.join("report.html").is_file() && out.join("owas_trend.svg").is_file());
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn demo_in_real_time_runs_at_the_camera_rate() {
    let out = dir("realtime");
    let start = std::time::Instant::now();
    let (ok, stdout, stderr) = hrc(&[
        "demo",
        "--scenario",
        "faults",
        "--seconds",
        "1.5",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{stderr}");
    let wall = start.elapsed().as_secs_f64();
    assert!(wall >= 1.4, "{wall}");
    assert!(
        stdout.contains("hrc faults (Realtime, seed 1):"),
        "{stdout}"
    );
    // The camera delivered every frame on time; a debug build may drop a few while the
    // first depth image renders (counted).
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["frames_captured"], 45);
    assert_eq!(
        summary["frames_assessed"].as_u64().unwrap() + summary["frames_dropped"].as_u64().unwrap(),
        45
    );
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn run_reads_a_configuration_file() {
    let out = dir("run");
    std::fs::create_dir_all(&out).unwrap();
    let cfg = out.join("hrc.toml");
    std::fs::write(
        &cfg,
        format!(
            "[source]\nkind = \"sim\"\nscenario = \"warehouse\"\nseed = 5\nseconds = 15.0\n\n[run]\nmode = \"fast\"\nout = {:?}\n\n[decision]\ntree = \"paper\"\n",
            out.join("report").display().to_string()
        ),
    )
    .unwrap();
    let (ok, stdout, stderr) = hrc(&["run", "--config", cfg.to_str().unwrap()]);
    assert!(ok, "{stderr}");
    assert!(
        stdout.contains("hrc warehouse (Fast, seed 5): 450 frames"),
        "{stdout}"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report/summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["tree"], "paper");
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn bad_input_is_a_clear_error() {
    let out = dir("bad");
    std::fs::create_dir_all(&out).unwrap();
    let cfg = out.join("bad.toml");
    std::fs::write(&cfg, "[fatigue]\nthreshold = 1.5\n").unwrap();
    let (ok, _, stderr) = hrc(&["run", "--config", cfg.to_str().unwrap()]);
    assert!(!ok);
    assert!(
        stderr.contains("hrc: error: configuration fatigue.threshold: 1.5"),
        "{stderr}"
    );
    let (ok, _, stderr) = hrc(&[
        "demo",
        "--scenario",
        "nowhere",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!ok);
    assert!(
        stderr.contains("hrc: error: scenario nowhere: neither a built-in scenario (paper, warehouse, faults) nor a file"),
        "{stderr}"
    );
    let (ok, _, stderr) = hrc(&["demo", "--fast", "--realtime"]);
    assert!(!ok && stderr.contains("cannot be used with"), "{stderr}");
    let _ = std::fs::remove_dir_all(&out);
}

/// Ctrl-C (SIGINT) ends a real-time run; the stages drain and the report is written.
#[cfg(unix)]
#[test]
fn ctrl_c_writes_the_report() {
    let out = dir("ctrlc");
    let child = Command::new(env!("CARGO_BIN_EXE_hrc"))
        .args(["demo", "--out", out.to_str().unwrap()])
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Let it run a second and a half of the 373 s scenario.
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let killed = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let output = child.wait_with_output().unwrap();
    // The conventional status of a run ended by SIGINT: 128 + 2.
    assert_eq!(output.status.code(), Some(130), "{output:?}");
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(stdout.contains("interrupted"), "{stdout}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["interrupted"], true);
    let frames = summary["frames_assessed"].as_u64().unwrap();
    assert!(frames > 10 && frames < 200, "{frames}");
    assert!(out.join("report.html").is_file());
    let _ = std::fs::remove_dir_all(&out);
}
