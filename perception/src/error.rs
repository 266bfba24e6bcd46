//! The crate's error type.
//!
//! Errors that wrap another error (ONNX Runtime's, the `image` crate's, an
//! I/O error) keep it as their [`std::error::Error::source`] and do not
//! repeat its text in their own message, so a report that prints the whole
//! chain (`anyhow`'s `{:#}`, or walking `source()`) shows each part once.

use std::path::PathBuf;

/// What can go wrong in perception: bad buffers, bad parameters, bad model
/// outputs, files that cannot be read, ONNX Runtime failures.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// An image or depth buffer does not match its declared size.
    #[error("{what}: {message}")]
    Buffer {
        /// Which buffer (e.g. "RGB8 image", "z16 depth").
        what: &'static str,
        /// What is wrong with it.
        message: String,
    },
    /// A parameter is out of range.
    #[error("{name} = {value}: {why}")]
    Parameter {
        /// The parameter.
        name: &'static str,
        /// Its value.
        value: String,
        /// The rule it breaks.
        why: &'static str,
    },
    /// A model output does not have the shape its decoder expects.
    #[error("model output '{output}': {message}")]
    Output {
        /// The output's name.
        output: String,
        /// What is wrong.
        message: String,
    },
    /// An array's memory layout cannot be borrowed as the view asks (feature
    /// `ndarray`): a channel or column stride other than one, a negative
    /// stride, or rows that overlap.
    #[cfg(feature = "ndarray")]
    #[cfg_attr(docsrs, doc(cfg(feature = "ndarray")))]
    #[error("{what}: array with shape {shape:?} and strides {strides:?} {why}")]
    ArrayLayout {
        /// Which view (e.g. "RGB8 image", "z16 depth").
        what: &'static str,
        /// The array's shape.
        shape: Vec<usize>,
        /// The array's strides, in elements.
        strides: Vec<isize>,
        /// What about the layout cannot be borrowed.
        why: &'static str,
    },
    /// ONNX Runtime's shared library was not found.
    #[error(
        "ONNX Runtime (libonnxruntime.so, version 1.31 or newer) was not found; looked at: {tried}. \
         Install it from PyPI into the project's environment with \
         `python3 -m venv .venv && .venv/bin/pip install onnxruntime==1.32.0` (run in the project \
         root), or set ORT_DYLIB_PATH to the library's path"
    )]
    RuntimeNotFound {
        /// The places searched, `;`-separated.
        tried: String,
    },
    /// ONNX Runtime's shared library was found but could not be loaded (not
    /// a library, too old); the loader's message, with the path, is the source.
    #[cfg(feature = "onnx")]
    #[cfg_attr(docsrs, doc(cfg(feature = "onnx")))]
    #[error("cannot load ONNX Runtime")]
    RuntimeLoad(#[source] ort::LoadDynamicError),
    /// ONNX Runtime reported an error (creating its environment or a model, or
    /// running it); the runtime's own message is the source.
    #[cfg(feature = "onnx")]
    #[cfg_attr(docsrs, doc(cfg(feature = "onnx")))]
    #[error("ONNX Runtime failed {context}")]
    Runtime {
        /// What was being done ("loading MODEL", "running MODEL", ...).
        context: String,
        /// ONNX Runtime's error.
        #[source]
        source: ort::Error,
    },
    /// A model was used again after a call on it panicked in another thread.
    #[error("{model}: a previous call on this model panicked")]
    Poisoned {
        /// The model file.
        model: PathBuf,
    },
    /// An image file could not be read or decoded.
    #[error("cannot read image {}", path.display())]
    Image {
        /// The file.
        path: PathBuf,
        /// The `image` crate's error.
        #[source]
        source: image::ImageError,
    },
    /// A file (a label list) could not be read.
    #[error("cannot read {}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// A label file has no labels.
    #[error("{}: no labels (one class name a line)", path.display())]
    NoLabels {
        /// The file.
        path: PathBuf,
    },
}

/// `Result` with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
