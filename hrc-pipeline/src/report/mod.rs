//! The report directory: `summary.json`, `events.jsonl`, plots (PNG and SVG) and
//! `report.html`.

mod data;
pub mod html;
#[cfg(feature = "report")]
#[cfg_attr(docsrs, doc(cfg(feature = "report")))]
pub mod plots;

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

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

pub use data::{OwasSample, PlotData, PlotFile};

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
