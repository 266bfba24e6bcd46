#![doc = include_str!("../README.md")]
#![deny(missing_docs)]

mod error;
pub mod filter;
pub mod model;
pub mod sigma;
pub mod sqrt;

pub use error::{Error, Result};
pub use filter::{BatchOutput, Estimate, Step, Ukf, UkfConfig};
pub use model::{ManifoldModel, Model};
pub use sigma::{SigmaPoints, SigmaWeights};
pub use sqrt::SqrtConfig;

/// A filter for a [`Model`] in ordinary vector spaces (tangent = state dimension).
pub type EuclideanUkf<F, const N: usize, const M: usize> = Ukf<F, N, N, M, M>;
pub mod quat;
pub mod replay;
pub mod scenario;
pub mod tracker;
