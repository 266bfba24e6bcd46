#![doc = include_str!("../README.md")]
//!
//! ## Cargo features
#![doc = document_features::document_features!()]
#![cfg_attr(docsrs, feature(doc_cfg))]
#![deny(missing_docs)]
#![forbid(unsafe_code)]

#[cfg(feature = "ndarray")]
#[cfg_attr(docsrs, doc(cfg(feature = "ndarray")))]
pub mod arrays;
pub mod error;
pub mod layout;
pub mod letterbox;
pub mod lift;
pub mod mask;
pub mod mediapipe;
pub mod metadata;
#[cfg(feature = "onnx")]
#[cfg_attr(docsrs, doc(cfg(feature = "onnx")))]
pub mod models;
#[cfg(feature = "onnx")]
#[cfg_attr(docsrs, doc(cfg(feature = "onnx")))]
pub mod onnx;
pub mod rle;
pub mod skeleton_action;
pub mod slowonly;
pub mod view;
pub mod yolo;

pub use error::{Error, Result};
pub use layout::Layout;
pub use lift::{Intrinsics, Joint3d, Keypoint2d, Lifter, Missing, SampleConfig, WorldFromCamera};
pub use rle::{Mask, Rle};
pub use view::{DepthView, ImageView, PixelFormat};

/// The `ndarray` this crate was built with (feature `ndarray`), so the
/// arrays you pass and get back have the same version.
#[cfg(feature = "ndarray")]
#[cfg_attr(docsrs, doc(cfg(feature = "ndarray")))]
pub use ndarray;
