//! The report directory: `summary.json`, `events.jsonl`, plots (PNG and SVG) and
//! `report.html`.

pub mod html;
pub mod plots;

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
}

/// One frame of the OWAS trend.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OwasSample {
    /// Sensor time, seconds.
    pub t_s: f64,
    /// The frame's category, 1-4.
    pub category: Option<u8>,
    /// The median over windows of 4 samples, 1-4.
    pub smoothed: Option<u8>,
}
