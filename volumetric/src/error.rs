//! The crate's error type.

/// Everything that can go wrong in this crate. Each variant says what was wrong and where.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// Camera intrinsics that cannot describe a camera.
    #[error("invalid intrinsics: {field} = {value} ({why})")]
    Intrinsics {
        /// The offending field (`fx`, `width`, `coeffs[2]`, ...).
        field: &'static str,
        /// Its value, as written.
        value: String,
        /// Why it is rejected.
        why: &'static str,
    },
    /// A distortion model name that is not `none`, `brown_conrady` or `inverse_brown_conrady`.
    #[error(
        "unknown distortion model {0:?}: expected none, brown_conrady or inverse_brown_conrady"
    )]
    UnknownDistortion(String),
    /// An image buffer whose length is not width x height (or whose stride is too short).
    #[error(
        "{what}: buffer of {len} values does not hold a {width} x {height} image (stride {stride})"
    )]
    BufferSize {
        /// Which image (`depth`, `mask`).
        what: &'static str,
        /// Buffer length in elements.
        len: usize,
        /// Claimed width in pixels.
        width: u32,
        /// Claimed height in pixels.
        height: u32,
        /// Claimed row stride in elements.
        stride: usize,
    },
    /// An `ndarray` view whose memory layout cannot be borrowed row by row (feature
    /// `ndarray`): a column stride other than 1, a negative stride, or an empty view.
    #[cfg(feature = "ndarray")]
    #[cfg_attr(docsrs, doc(cfg(feature = "ndarray")))]
    #[error("{what}: array with shape {shape:?} and strides {strides:?} {why}")]
    ArrayLayout {
        /// Which input (`depth`, `mask`).
        what: &'static str,
        /// The view's shape, `[height, width]`.
        shape: Vec<usize>,
        /// Its strides, in elements.
        strides: Vec<isize>,
        /// What about the layout cannot be borrowed.
        why: &'static str,
    },
    /// Two inputs that must be the same size are not.
    #[error("{what} is {width} x {height} but {other} is {other_width} x {other_height}")]
    SizeMismatch {
        /// The first input (`mask`).
        what: &'static str,
        /// Its width.
        width: u32,
        /// Its height.
        height: u32,
        /// The input it must match (`depth`, `intrinsics`).
        other: &'static str,
        /// That input's width.
        other_width: u32,
        /// That input's height.
        other_height: u32,
    },
    /// A depth scale that is not a positive finite number of metres per unit.
    #[error("depth scale {0} m per unit is not a positive finite number")]
    DepthScale(f64),
    /// A bounding box that is empty or leaves the image.
    #[error(
        "bounding box x={x} y={y} {width} x {height} is empty or leaves the {image_width} x {image_height} image"
    )]
    BoundingBox {
        /// Left column.
        x: u32,
        /// Top row.
        y: u32,
        /// Width in pixels.
        width: u32,
        /// Height in pixels.
        height: u32,
        /// Image width.
        image_width: u32,
        /// Image height.
        image_height: u32,
    },
    /// The mask (or box) selects no pixel at all.
    #[error("the mask selects no pixel")]
    EmptyMask,
    /// The parcel reaches the edge of the image, so part of it is not seen.
    #[error(
        "the mask touches the image border at {side}: the parcel is cut off and cannot be measured"
    )]
    MaskTouchesBorder {
        /// `left`, `right`, `top` or `bottom`.
        side: &'static str,
    },
    /// Too few pixels with depth to measure from.
    #[error("too few valid depth pixels on the {region}: {found} found, {needed} needed")]
    TooFewValidPixels {
        /// `parcel top`, `support ring`, `box`.
        region: &'static str,
        /// Pixels with a usable depth.
        found: usize,
        /// The configured minimum.
        needed: usize,
    },
    /// The support plane could not be determined.
    #[error("degenerate support plane: {0}")]
    DegeneratePlane(&'static str),
    /// The geometry does not allow a measurement (the camera below the parcel top, ...).
    #[error("cannot measure: {0}")]
    Geometry(&'static str),
    /// A configuration value out of its range.
    #[error("invalid configuration: {field} = {value} ({why})")]
    Config {
        /// The field.
        field: &'static str,
        /// Its value.
        value: String,
        /// Why it is rejected.
        why: &'static str,
    },
    /// A scene the renderer cannot draw.
    #[error("invalid scene: {0}")]
    Scene(String),
}

/// `Result` with [`Error`].
pub type Result<T, E = Error> = core::result::Result<T, E>;
