//! The pipeline's error type.

use std::path::PathBuf;

/// Everything that can go wrong in the pipeline, with what was wrong and where.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A scenario file or built-in scenario is invalid.
    #[error("scenario {name}: {message}")]
    Scenario {
        /// The scenario's name or path.
        name: String,
        /// What is wrong.
        message: String,
    },
    /// A configuration file or option is invalid.
    #[error("configuration {name}: {message}")]
    Config {
        /// The file or option.
        name: String,
        /// What is wrong.
        message: String,
    },
    /// A stage failed; the pipeline shuts down and writes its report.
    #[error("stage {stage} failed: {message}")]
    Stage {
        /// The stage's name.
        stage: &'static str,
        /// The error it reported.
        message: String,
    },
    /// The robot driver reported an error.
    #[error("robot: {0}")]
    Robot(String),
    /// Reading or writing a file.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Writing JSON.
    #[error("{what}: {source}")]
    Json {
        /// What was being written.
        what: String,
        /// The serde_json error.
        source: serde_json::Error,
    },
    /// Drawing a plot.
    #[error("plot {plot}: {message}")]
    Plot {
        /// The plot's file stem.
        plot: String,
        /// What the plotting backend reported.
        message: String,
    },
    /// From `hrc-owas`.
    #[error("owas: {0}")]
    Owas(#[from] hrc_owas::Error),
    /// From `hrc-ukf`.
    #[error("ukf: {0}")]
    Ukf(#[from] hrc_ukf::Error),
    /// From `hrc-volumetric`.
    #[error("volumetric: {0}")]
    Volumetric(#[from] hrc_volumetric::Error),
    /// From `hrc-bt`.
    #[error("bt: {0}")]
    Bt(#[from] hrc_bt::Error),
    /// From `hrc-perception`.
    #[error("perception: {0}")]
    Perception(#[from] hrc_perception::Error),
}

impl Error {
    /// An I/O error on `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::Io {
            path: path.into(),
            source,
        }
    }
}

/// The pipeline's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
