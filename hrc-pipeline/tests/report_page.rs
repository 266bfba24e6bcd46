//! `report.html` in a real browser: Debian's `chromium`, headless, loads the page and a
//! test-only wrapper page reports whether every image loaded and whether the paper table is
//! there. Skipped, with a message, when no Chromium is installed (CI installs `chromium`);
//! `HRC_CHROMIUM` names the binary explicitly. With `HRC_REPORT_SCREENSHOT=FILE.png` the test
//! also saves a screenshot of the page (the command is in `docs/report.md`).

use std::error::Error;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use hrc_pipeline::metrics::TrialOutcome;
use hrc_pipeline::report::{self, OwasSample, PlotData};
use serde_json::json;

type TestResult = Result<(), Box<dyn Error>>;

/// How long Chromium may take to load the page before the test fails.
const BROWSER_TIMEOUT: Duration = Duration::from_secs(120);

/// Virtual time Chromium lets the page run before it dumps the DOM, ms.
const VIRTUAL_TIME_BUDGET_MS: u32 = 10_000;

/// Rows of the paper table: six figures, the OWAS agreement and four class shares.
const PAPER_ROWS: usize = 11;

/// A fresh directory under the system temp dir, removed when dropped.
struct TempDir(PathBuf);

impl TempDir {
    fn new(tag: &str) -> Result<Self, Box<dyn Error>> {
        static COUNTER: AtomicUsize = AtomicUsize::new(0);
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!(
            "hrc-pipeline-report-page-{tag}-{}-{n}",
            std::process::id()
        ));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir)?;
        Ok(Self(dir))
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// The Chromium binary: `HRC_CHROMIUM`, else the first of the usual names on `PATH`.
fn chromium() -> Option<PathBuf> {
    if let Some(path) = std::env::var_os("HRC_CHROMIUM") {
        return Some(PathBuf::from(path));
    }
    let names = [
        "chromium",
        "chromium-browser",
        "google-chrome",
        "google-chrome-stable",
    ];
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .flat_map(|dir| names.iter().map(move |name| dir.join(name)))
        .find(|candidate| candidate.is_file())
}

#[allow(clippy::print_stderr)]
fn skip(why: &str) {
    eprintln!("report_page: skipped: {why}");
}

/// A report directory as a short paper run leaves it: summary, event log, plots and page.
fn write_report(dir: &Path) -> Result<PathBuf, Box<dyn Error>> {
    let events = [
        json!({"type": "owas", "t_s": 41.3, "category": 2, "smoothed": 2, "code": "2171", "fatigue_level": 0.33, "truth_category": 4}),
        json!({"type": "owas", "t_s": 41.333, "category": 4, "smoothed": 4, "code": "4141", "fatigue_level": 1.0, "truth_category": 4}),
        json!({"type": "robot", "t_s": 41.333, "command": {"Step": {"name": "MoveToParcel", "parcel_weight_kg": 9.99, "target_m": [0.0, 0.77, 0.58]}}, "tick": "assessment", "status": "Running"}),
        json!({"type": "response", "t_s": 41.333, "response_ms": 0.246, "capture_to_command_ms": 76.5, "command": null}),
        json!({"type": "owas", "t_s": 43.5, "category": 1, "smoothed": 1, "code": "1171", "fatigue_level": 0.67, "truth_category": 1}),
        json!({"type": "robot", "t_s": 43.5, "command": "Stop", "tick": "assessment", "status": "Failure"}),
        json!({"type": "robot", "t_s": 43.52, "command": {"Step": {"name": "GoHoming", "parcel_weight_kg": 9.99, "target_m": [1.8, 1.6, 1.0]}}, "tick": "fixed"}),
        json!({"type": "owas", "t_s": 116.0, "category": 4, "smoothed": 3, "code": "4141", "fatigue_level": 0.67, "truth_category": 4}),
        json!({"type": "risk_left_to_human", "t_s": 116.0, "reason": "operator handling a parcel"}),
        json!({"type": "end", "t_s": 120.0}),
    ];
    let mut log = String::new();
    for e in &events {
        log.push_str(&e.to_string());
        log.push('\n');
    }
    std::fs::write(dir.join("events.jsonl"), log)?;

    let summary = json!({
        "source": "paper", "seed": 1, "mode": "fast", "perception": "simulated",
        "robot": "simulated UR16e", "tree": "reactive",
        "frames_assessed": 3600, "frames_dropped": 0, "sensor_span_s": 119.97, "wall_s": 19.7,
        "pose_latency": {"n": 3600, "mean_ms": 60.9, "p50_ms": 61.0, "p99_ms": 96.3, "max_ms": 136.8},
        "response": {"n": 1, "mean_ms": 0.246, "p50_ms": 0.246, "p99_ms": 0.246, "max_ms": 0.246},
        "capture_to_command": {"n": 1, "mean_ms": 76.5, "p50_ms": 76.5, "p99_ms": 76.5, "max_ms": 76.5},
        "owas": {"frames": 3600, "agreement": 0.974, "agreement_smoothed": 0.963, "unknown": 0.0,
                 "class_share": [0.332, 0.629, 0.024, 0.016], "truth_share": [0.326, 0.631, 0.023, 0.019]},
        "owas_session": {"sustained_risk_s": -0.0, "risk_events": []},
        "grasp": {"trials": 3, "correct": 3, "accuracy": 1.0, "missed": 0, "false_alarms": 0, "mean_lead_s": 0.29},
        "volumetric": {"measurements": 13, "mean_error_pct": 0.31, "max_error_pct": 0.79, "failed": 0},
        "action": {"frames": 2711, "frame_accuracy": 0.864, "clips": 71, "clip_accuracy": 0.972,
                   "confusion": [[1796, 0, 0, 136], [145, 184, 0, 0], [0, 88, 362, 0]]},
        "decision": {"ticks": 7199, "commands": 3, "stops": 1, "stale_stops": 0,
                     "risky_situations": 2, "responses": 1},
        "paper": {"update_rate_hz": 30.0, "pose_latency_mean_s": 0.0609, "response_mean_s": 0.000246,
                  "grasp_accuracy_pct": 100.0, "volumetric_error_pct": 0.31, "action_accuracy_pct": 97.2,
                  "owas_class_share_pct": [33.2, 62.9, 2.4, 1.6]},
        "error": null, "interrupted": false
    });
    let data = PlotData {
        title: "paper".to_owned(),
        owas: (0..600)
            .map(|i| OwasSample {
                t_s: f64::from(i) / 5.0,
                category: Some(1 + u8::from(i % 40 > 25) + u8::from(i % 80 == 41) * 2),
                smoothed: Some(1 + u8::from(i % 40 > 26)),
            })
            .collect(),
        truth_share: Some([0.326, 0.631, 0.023, 0.019]),
        category_share: [0.332, 0.629, 0.024, 0.016],
        pose_latency: (0..600)
            .map(|i| (f64::from(i) / 5.0, 55.0 + f64::from(i % 13)))
            .collect(),
        response: vec![(41.333, 0.246)],
        trials: (0..3)
            .map(|trial| TrialOutcome {
                pass: 0,
                trial,
                grasp: trial != 1,
                detected: trial != 1,
                lead_s: (trial != 1).then_some(0.3),
            })
            .collect(),
    };
    report::write(dir, &summary, &data)?;
    Ok(dir.join("report.html"))
}

/// A test-only page that loads `page` in an iframe and, once everything has loaded, writes
/// what it found into the attributes of `#result` (the report itself has no script).
fn wrapper(page: &str) -> String {
    format!(
        r#"<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>report check</title></head><body>
<iframe id="page" src="{page}" width="1200" height="4000"></iframe>
<div id="result" data-state="pending"></div>
<script>
window.addEventListener("load", function () {{
  var r = document.getElementById("result");
  try {{
    var doc = document.getElementById("page").contentDocument;
    var images = Array.prototype.slice.call(doc.images);
    var broken = images.filter(function (i) {{ return !(i.complete && i.naturalWidth > 0); }});
    var table = doc.getElementById("paper-figures");
    r.setAttribute("data-images", String(images.length));
    r.setAttribute("data-broken", broken.map(function (i) {{ return i.getAttribute("src"); }}).join(" "));
    r.setAttribute("data-paper-rows", table ? String(table.tBodies[0].rows.length) : "missing");
    r.setAttribute("data-first-figure", table ? table.tBodies[0].rows[0].cells[0].textContent : "");
    r.setAttribute("data-scripts", String(doc.scripts.length));
    r.setAttribute("data-state", "done");
  }} catch (e) {{
    r.setAttribute("data-state", "error: " + e);
  }}
}});
</script>
</body></html>
"#
    )
}

/// Runs Chromium headless with `args`, failing after [`BROWSER_TIMEOUT`]; returns stdout.
fn run_chromium(binary: &Path, profile: &Path, args: &[String]) -> Result<String, Box<dyn Error>> {
    let mut child = Command::new(binary)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--no-first-run",
            "--hide-scrollbars",
            "--allow-file-access-from-files",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()?;
    let started = Instant::now();
    loop {
        if child.try_wait()?.is_some() {
            break;
        }
        if started.elapsed() > BROWSER_TIMEOUT {
            let _ = child.kill();
            let _ = child.wait();
            return Err(
                format!("{} did not finish in {BROWSER_TIMEOUT:?}", binary.display()).into(),
            );
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let output = child.wait_with_output()?;
    if !output.status.success() {
        return Err(format!("{} exited with {}", binary.display(), output.status).into());
    }
    Ok(String::from_utf8_lossy(&output.stdout).into_owned())
}

/// The value of `name="..."` on the `#result` element of a dumped DOM.
fn result_attribute(dom: &str, name: &str) -> Option<String> {
    let start = dom.find("id=\"result\"")?;
    let element = dom.get(start..)?;
    let element = element.get(..element.find('>')?)?;
    let key = format!("{name}=\"");
    let value = element.get(element.find(&key)? + key.len()..)?;
    Some(value.get(..value.find('"')?)?.to_owned())
}

/// What the wrapper found in the page.
#[derive(Debug)]
struct PageCheck {
    /// `<img>` elements.
    images: String,
    /// The `src` of every image that did not load, space-separated.
    broken: String,
    /// Body rows of `#paper-figures`, or `missing`.
    paper_rows: String,
    /// The first cell of the paper table.
    first_figure: String,
    /// `<script>` elements.
    scripts: String,
}

/// Loads `page` (in `dir`) through the wrapper and returns what it found.
fn check_page(binary: &Path, dir: &Path, page: &str) -> Result<PageCheck, Box<dyn Error>> {
    let wrapper_name = format!("check-{page}");
    std::fs::write(dir.join(&wrapper_name), wrapper(page))?;
    let profile = TempDir::new("profile")?;
    let dom = run_chromium(
        binary,
        &profile.0,
        &[
            "--run-all-compositor-stages-before-draw".to_owned(),
            format!("--virtual-time-budget={VIRTUAL_TIME_BUDGET_MS}"),
            "--dump-dom".to_owned(),
            format!("file://{}", dir.join(&wrapper_name).display()),
        ],
    )?;
    let get = |name: &str| {
        result_attribute(&dom, name)
            .ok_or_else(|| format!("no {name} on #result in the dumped DOM:\n{dom}"))
    };
    let state = get("data-state")?;
    if state != "done" {
        return Err(format!("the check did not finish: {state}").into());
    }
    Ok(PageCheck {
        images: get("data-images")?,
        broken: get("data-broken")?,
        paper_rows: get("data-paper-rows")?,
        first_figure: get("data-first-figure")?,
        scripts: get("data-scripts")?,
    })
}

#[test]
fn every_image_loads_and_the_paper_table_is_there() -> TestResult {
    let tmp = TempDir::new("page")?;
    let dir = tmp.0.canonicalize()?;
    let page = write_report(&dir)?;
    let html = std::fs::read_to_string(&page)?;
    assert!(html.contains("<table id=\"paper-figures\">"));
    // The plots the writer made (four with the `report` feature's plotters, none without);
    // the page shows each.
    let svgs = std::fs::read_dir(&dir)?
        .filter_map(|entry| entry.ok())
        .filter(|entry| entry.path().extension().is_some_and(|ext| ext == "svg"))
        .count();
    assert_eq!(html.matches("<img ").count(), svgs);

    let Some(binary) = chromium() else {
        skip("no chromium on PATH (install Debian's `chromium` or set HRC_CHROMIUM)");
        return Ok(());
    };

    let check = check_page(&binary, &dir, "report.html")?;
    assert_eq!(
        check.images,
        svgs.to_string(),
        "the report's plots: {check:?}"
    );
    assert_eq!(check.broken, "", "images that did not load");
    assert_eq!(check.paper_rows, PAPER_ROWS.to_string());
    assert_eq!(check.first_figure, "pose update rate");
    assert_eq!(check.scripts, "0", "the report has no script");

    // The check itself sees a broken image.
    let spoiled = html.replacen("</body>", "<img src=\"missing.svg\" alt=\"\"></body>", 1);
    std::fs::write(dir.join("spoiled.html"), spoiled)?;
    let check = check_page(&binary, &dir, "spoiled.html")?;
    assert_eq!(check.images, (svgs + 1).to_string());
    assert_eq!(check.broken, "missing.svg");

    if let Some(shot) = std::env::var_os("HRC_REPORT_SCREENSHOT") {
        let profile = TempDir::new("shot")?;
        run_chromium(
            &binary,
            &profile.0,
            &[
                format!("--screenshot={}", PathBuf::from(&shot).display()),
                "--window-size=1200,3000".to_owned(),
                format!("file://{}", page.display()),
            ],
        )?;
        assert!(Path::new(&shot).is_file());
    }
    Ok(())
}
