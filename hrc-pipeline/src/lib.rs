#![doc = include_str!("../README.md")]
//! ## Features
#![doc = document_features::document_features!()]
#![cfg_attr(docsrs, feature(doc_cfg))]
#![deny(missing_docs)]

pub use hrc_bt as bt;
pub use hrc_owas as owas;
pub use hrc_perception as perception;
pub use hrc_ukf as ukf;
pub use hrc_volumetric as volumetric;

pub mod config;
pub mod control;
pub mod error;
pub mod feed;
pub mod frame;
pub mod launch;
pub mod metrics;
pub mod observation;
pub mod perceiver;
pub mod queue;
pub mod recorder;
pub mod report;
pub mod robot;
pub mod runtime;
pub mod source;
pub mod stages;
pub mod truth;

pub use error::{Error, Result};
