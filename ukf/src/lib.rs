#![doc = include_str!("../README.md")]
//!
//! ## Feature flags
#![doc = document_features::document_features!()]
#![cfg_attr(docsrs, feature(doc_cfg))]
#![deny(missing_docs)]

mod error;
pub mod filter;
mod kernel;
pub mod model;
pub mod noise;
pub mod sigma;
pub mod sqrt;

pub use error::{Error, IoError, Result};
pub use filter::{BatchOutput, Estimate, Step, Ukf, UkfConfig};
pub use model::{ManifoldModel, Model};
pub use sigma::{SigmaPoints, SigmaWeights};
pub use sqrt::SqrtConfig;

/// The nalgebra this crate's types are built on (`SVector`, `SMatrix`, `DMatrix`). Use it
/// (`hrc_ukf::nalgebra::SVector`) rather than a `nalgebra` dependency of your own, whose
/// version could differ and whose types would then not match the filter's.
pub use nalgebra;

/// A filter for a [`Model`] in ordinary vector spaces (tangent = state dimension).
pub type EuclideanUkf<F, const N: usize, const M: usize> = Ukf<F, N, N, M, M>;
pub mod quat;
pub mod replay;
pub mod scenario;
pub mod tracker;
