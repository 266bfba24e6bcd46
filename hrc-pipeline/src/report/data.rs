//! What the report is made from besides `summary.json`: the plots' series and the plot files.

use std::path::PathBuf;

pub use crate::metrics::OwasSample;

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
