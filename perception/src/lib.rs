#![doc = include_str!("../README.md")]
#![forbid(unsafe_code)]

pub mod action;
pub mod error;
pub mod image;
pub mod layout;
pub mod letterbox;
pub mod lift;
pub mod mask;
pub mod mediapipe;
pub mod metadata;
#[cfg(feature = "onnx")]
pub mod models;
#[cfg(feature = "onnx")]
pub mod onnx;
pub mod rle;
pub mod skeleton_action;
pub mod yolo;

pub use error::{PerceptionError, Result};
pub use image::{ImageView, PixelFormat};
pub use layout::Layout;
pub use lift::{
    DepthView, Intrinsics, Joint3d, Keypoint2d, Lifter, Missing, SampleConfig, WorldFromCamera,
};
pub use rle::{Mask, Rle};
