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
    /// A value that another crate checked and refused (`[owas]` values by `hrc-owas`, a
    /// recording's intrinsics by `hrc-volumetric`), or a file that could not be read, with
    /// what it was.
    #[error("{what}")]
    Invalid {
        /// What was refused (`configuration owas`, `recording DIR/recording.json: intrinsics`).
        what: String,
        /// Why.
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// A stage failed; the pipeline shuts down and writes its report.
    #[error("stage {stage} failed: {message}")]
    Stage {
        /// The stage's name.
        stage: &'static str,
        /// The error it reported.
        message: String,
    },
    /// A perception model or step failed on a frame.
    #[error("perception, frame {frame} (t = {timestamp_s} s): {what}")]
    Perceive {
        /// The frame's index.
        frame: u64,
        /// Its sensor time, seconds.
        timestamp_s: f64,
        /// The model or step.
        what: String,
        /// What `hrc-perception` reported.
        source: Box<hrc_perception::Error>,
    },
    /// An image file of a recording could not be read or written.
    #[error("{what} image {}", path.display())]
    Image {
        /// Which image (`colour frame 3 of recording DIR`, ...).
        what: String,
        /// The file.
        path: PathBuf,
        /// What the `image` crate reported.
        source: Box<image::ImageError>,
    },
    /// The robot driver reported an error.
    #[error("robot: {0}")]
    Robot(String),
    /// A part of the crate that this build leaves out (a cargo feature).
    #[error("{what} needs the `{feature}` feature of hrc-pipeline")]
    FeatureDisabled {
        /// What was asked for.
        what: &'static str,
        /// The feature to enable.
        feature: &'static str,
    },
    /// Reading or writing a file.
    #[error("{}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Writing JSON.
    #[error("{what}")]
    Json {
        /// What was being written.
        what: String,
        /// The serde_json error.
        source: serde_json::Error,
    },
    /// Drawing a plot.
    #[error("plot {plot}")]
    Plot {
        /// The plot's file stem (`font` for the embedded font).
        plot: String,
        /// What the plotting backend, the font registry or the PNG encoder reported.
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// A configuration or scenario file is not valid TOML for its type (a missing or unknown
    /// key, a value of the wrong type, an unknown kind; the message shows the line).
    #[cfg(feature = "toml")]
    #[cfg_attr(docsrs, doc(cfg(feature = "toml")))]
    #[error("{kind} {name}")]
    Toml {
        /// `configuration` or `scenario`.
        kind: &'static str,
        /// The file or scenario.
        name: String,
        /// What the TOML parser reported.
        source: Box<toml::de::Error>,
    },
    /// From `hrc-owas`.
    #[error(transparent)]
    Owas(#[from] hrc_owas::Error),
    /// From `hrc-ukf`.
    #[error(transparent)]
    Ukf(#[from] hrc_ukf::Error),
    /// From `hrc-volumetric`.
    #[error(transparent)]
    Volumetric(#[from] hrc_volumetric::Error),
    /// From `hrc-bt`.
    #[error(transparent)]
    Bt(#[from] hrc_bt::Error),
    /// From `hrc-perception`.
    #[error(transparent)]
    Perception(#[from] hrc_perception::Error),
}

impl Error {
    /// The message and the messages of its causes, `: `-separated (what `summary.json` and
    /// the `hrc` program show).
    pub fn chain(&self) -> String {
        let mut text = self.to_string();
        let mut cause = std::error::Error::source(self);
        while let Some(c) = cause {
            text.push_str(": ");
            text.push_str(&c.to_string());
            cause = c.source();
        }
        text
    }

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

#[cfg(test)]
mod tests {
    use super::*;

    /// A chain printed cause by cause says each thing once.
    #[test]
    fn a_chain_says_each_thing_once() {
        let io = std::io::Error::new(std::io::ErrorKind::NotFound, "no such file");
        let e = Error::io("/x/hrc.toml", io);
        assert_eq!(e.to_string(), "/x/hrc.toml");
        assert_eq!(e.chain(), "/x/hrc.toml: no such file");
        let json = serde_json::from_str::<serde_json::Value>("{").map_err(|source| Error::Json {
            what: "summary".into(),
            source,
        });
        let chain = json.map(|_| ()).map_err(|e| e.chain());
        assert_eq!(
            chain,
            Err("summary: EOF while parsing an object at line 1 column 1".into())
        );
        let gone = Error::FeatureDisabled {
            what: "reading a scenario",
            feature: "toml",
        };
        assert_eq!(
            gone.chain(),
            "reading a scenario needs the `toml` feature of hrc-pipeline"
        );
    }
}
