#![doc = include_str!("../README.md")]
//!
//! ## Cargo features
#![doc = document_features::document_features!()]
#![cfg_attr(docsrs, feature(doc_cfg))]
#![deny(missing_docs)]

pub mod accuracy;
pub mod error;
pub mod estimate;
pub mod geometry;
pub mod input;
pub mod intrinsics;
pub mod noise;
pub mod render;

pub use error::{Error, Result};
pub use estimate::{Config, Estimate, Estimator, Mode, estimate};
pub use geometry::{Plane, PlaneFit};
pub use input::{DepthImage, Mask, PixelBox, Region};
pub use intrinsics::{Distortion, Intrinsics};
pub use noise::DepthNoise;
pub use render::{BoxSpec, BoxTruth, Camera, Rendering, Scene};

/// The `ndarray` this crate was built with (feature `ndarray`), so the views you pass have
/// the same version.
#[cfg(feature = "ndarray")]
#[cfg_attr(docsrs, doc(cfg(feature = "ndarray")))]
pub use ndarray;
