//! The implementations of the [`Perception`](crate::observation::Perception) seam: the
//! simulated perception of the simulated workcell, and ONNX models on real frames (feature
//! `onnx`).

#[cfg(feature = "onnx")]
#[cfg_attr(docsrs, doc(cfg(feature = "onnx")))]
pub mod onnx;
pub mod simulated;

#[cfg(feature = "onnx")]
#[cfg_attr(docsrs, doc(cfg(feature = "onnx")))]
pub use onnx::ModelPerception;
pub use simulated::SimulatedPerception;
