//! The report directory: `summary.json`, `events.jsonl`, plots (PNG and SVG) and
//! `report.html`.

pub mod html;
#[cfg(feature = "report")]
#[cfg_attr(docsrs, doc(cfg(feature = "report")))]
pub mod plots;

#[cfg(test)]
pub(crate) mod test_dir {
    //! A temporary directory for the report's tests.
    use std::path::PathBuf;
    use std::sync::atomic::{AtomicUsize, Ordering};

    /// A fresh directory under the system temp dir, removed when dropped (also when a test
    /// fails).
    pub(crate) struct TempDir(pub(crate) PathBuf);

    impl TempDir {
        pub(crate) fn new(tag: &str) -> Self {
            static COUNTER: AtomicUsize = AtomicUsize::new(0);
            let n = COUNTER.fetch_add(1, Ordering::Relaxed);
            let dir = std::env::temp_dir().join(format!(
                "hrc-pipeline-report-{tag}-{}-{n}",
                std::process::id()
            ));
            let _ = std::fs::remove_dir_all(&dir);
            Self(dir)
        }
    }

    impl Drop for TempDir {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// One plot written by `plots::write_plots`: its file stem, its title and its two files.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PlotFile {
    /// The file stem, e.g. `owas_trend` (the files are `STEM.png` and `STEM.svg`).
    pub stem: &'static str,
    /// The plot's title as drawn on it (includes [`PlotData::title`]).
    pub title: String,
    /// The PNG file.
    pub png: PathBuf,
    /// The SVG file.
    pub svg: PathBuf,
}

/// Writes `summary.json`, the plots (feature `report`) and `report.html` into `dir` (`events.jsonl` is written
/// during the run); returns the files.
pub fn write<S: serde::Serialize>(
    dir: &Path,
    summary: &S,
    data: &PlotData,
) -> Result<Vec<PathBuf>> {
    let path = dir.join("summary.json");
    let value = serde_json::to_value(summary).map_err(|e| Error::Json {
        what: "summary".into(),
        source: e,
    })?;
    let text = serde_json::to_string_pretty(&value).map_err(|e| Error::Json {
        what: "summary".into(),
        source: e,
    })?;
    std::fs::write(&path, text + "\n").map_err(|e| Error::io(&path, e))?;
    #[cfg(feature = "report")]
    let plots = plots::write_plots(dir, data)?;
    #[cfg(not(feature = "report"))]
    let plots: Vec<PlotFile> = Vec::new();
    let html = html::write_html(dir, &value, data, &plots)?;
    let mut files = vec![path, dir.join("events.jsonl")];
    for p in &plots {
        files.push(p.png.clone());
        files.push(p.svg.clone());
    }
    files.push(html);
    Ok(files)
}

impl PlotData {
    /// The series of a run's metrics, titled `title`.
    pub fn from_metrics(metrics: &crate::metrics::Metrics, title: &str) -> Self {
        let o = metrics.owas();
        Self {
            title: title.to_owned(),
            owas: metrics.owas_series().to_vec(),
            truth_share: (o.frames > 0).then_some(o.truth_share),
            category_share: o.class_share,
            pose_latency: metrics.pose_latency_series().to_vec(),
            response: metrics.response_series().to_vec(),
            trials: metrics.trials().to_vec(),
        }
    }
}

/// The time series the plots draw, gathered during a run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PlotData {
    /// Scenario or source name, for titles.
    pub title: String,
    /// Per assessed frame: sensor time (s), the frame's OWAS action category (1-4, `None` when
    /// unknown) and the median over the last 4 samples (`None` when unknown).
    pub owas: Vec<OwasSample>,
    /// Ground-truth category share (index = category - 1), when the source knows it.
    pub truth_share: Option<[f64; 4]>,
    /// Measured category share over the known frames (index = category - 1).
    pub category_share: [f64; 4],
    /// Per assessed frame: sensor time (s) and the capture -> OWAS latency (ms).
    pub pose_latency: Vec<(f64, f64)>,
    /// Per risky situation: sensor time (s) and the response time, risky assessment -> robot
    /// command (ms).
    pub response: Vec<(f64, f64)>,
    /// Every grasp trial's outcome, in order.
    pub trials: Vec<crate::metrics::TrialOutcome>,
}

pub use crate::metrics::OwasSample;
