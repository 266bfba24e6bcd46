#![doc = include_str!("../README.md")]

pub mod accuracy;
pub mod error;
pub mod estimate;
pub mod frame;
pub mod geometry;
pub mod intrinsics;
pub mod noise;
pub mod render;

pub use error::{Result, VolumetricError};
pub use estimate::{Config, Estimate, Estimator, Mode, estimate};
pub use frame::{DepthImage, Mask, PixelBox, Region};
pub use geometry::{Plane, PlaneFit};
pub use intrinsics::{Distortion, Intrinsics};
pub use noise::DepthNoise;
pub use render::{BoxSpec, BoxTruth, Camera, Rendering, Scene};
