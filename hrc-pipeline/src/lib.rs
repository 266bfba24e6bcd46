#![doc = include_str!("../README.md")]

pub use hrc_bt as bt;
pub use hrc_owas as owas;
pub use hrc_perception as perception;
pub use hrc_ukf as ukf;
pub use hrc_volumetric as volumetric;

pub mod error;
pub mod queue;
pub mod report;

pub use error::{Error, Result};
pub mod config;
pub mod decision;
pub mod frame;
pub mod metrics;
#[cfg(feature = "onnx")]
pub mod models;
pub mod observation;
pub mod recording;
pub mod robot;
pub mod runtime;
pub mod scenario;
pub mod sim;
pub mod stages;
