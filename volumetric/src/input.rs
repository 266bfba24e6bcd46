//! The estimator's inputs, borrowed from the caller: depth images and parcel regions
//! (masks and bounding boxes).
//!
//! With the feature `ndarray`, depth images and masks can also be borrowed from `ndarray`
//! views `[height, width]` without copying, whenever each row is packed (column stride 1): a
//! standard-layout array, a crop of a larger one, padded rows. A transposed view, a column
//! step or a negative stride is refused with `Error::ArrayLayout`; `as_standard_layout()`
//! makes a copy that can be borrowed.

use crate::error::{Error, Result};

/// The depth samples of a frame, aligned to the colour image. Zero means "no data".
#[derive(Debug, Clone, Copy)]
enum Samples<'a> {
    Z16 {
        data: &'a [u16],
        depth_scale_m: f64,
    },
    Metres(&'a [f32]),
    /// An `ndarray` view whose rows are packed but not contiguous with each other.
    #[cfg(feature = "ndarray")]
    Z16Array {
        data: ndarray::ArrayView2<'a, u16>,
        depth_scale_m: f64,
    },
    #[cfg(feature = "ndarray")]
    MetresArray(ndarray::ArrayView2<'a, f32>),
}

/// Checks an `ndarray` view `[height, width]` can be borrowed row by row (no negative
/// stride, column stride 1) and returns its size.
#[cfg(feature = "ndarray")]
fn check_array<T>(what: &'static str, array: &ndarray::ArrayView2<'_, T>) -> Result<(u32, u32)> {
    let err = |why| Error::ArrayLayout {
        what,
        shape: array.shape().to_vec(),
        strides: array.strides().to_vec(),
        why,
    };
    let (height, width) = array.dim();
    if width == 0 || height == 0 {
        return Err(err("is empty"));
    }
    let [row_stride, column_stride] = [0, 1].map(|i| array.strides().get(i).copied().unwrap_or(0));
    if (height > 1 && row_stride < 0) || (width > 1 && column_stride < 0) {
        return Err(err(
            "has a negative stride (a flipped view); borrow `as_standard_layout()` of it",
        ));
    }
    if width > 1 && column_stride != 1 {
        return Err(err(
            "does not keep each row packed (column stride 1): a transposed view or a column \
             step cannot be borrowed; borrow `as_standard_layout()` of it",
        ));
    }
    let size = |n: usize| u32::try_from(n).map_err(|_| err("is wider or taller than u32::MAX"));
    Ok((size(width)?, size(height)?))
}

/// A borrowed depth image: RealSense z16 units with a depth scale, or `f32` metres.
///
/// Rows may be padded (`stride` elements apart). Zero, negative, NaN or infinite samples
/// mean "no data" and are never used.
#[derive(Debug, Clone, Copy)]
pub struct DepthImage<'a> {
    samples: Samples<'a>,
    width: u32,
    height: u32,
    stride: usize,
}

fn check_buffer(
    what: &'static str,
    len: usize,
    width: u32,
    height: u32,
    stride: usize,
) -> Result<()> {
    let err = || Error::BufferSize {
        what,
        len,
        width,
        height,
        stride,
    };
    if width == 0 || height == 0 || stride < width as usize {
        return Err(err());
    }
    let needed = stride
        .checked_mul(height as usize - 1)
        .and_then(|n| n.checked_add(width as usize))
        .ok_or_else(err)?;
    if len < needed {
        return Err(err());
    }
    Ok(())
}

impl<'a> DepthImage<'a> {
    /// RealSense z16 depth: `depth_m = unit * depth_scale_m` (0.001 for a D435 by default).
    pub fn z16(data: &'a [u16], width: u32, height: u32, depth_scale_m: f64) -> Result<Self> {
        Self::z16_with_stride(data, width, height, width as usize, depth_scale_m)
    }

    /// z16 depth whose rows start `stride` elements apart.
    pub fn z16_with_stride(
        data: &'a [u16],
        width: u32,
        height: u32,
        stride: usize,
        depth_scale_m: f64,
    ) -> Result<Self> {
        check_buffer("depth", data.len(), width, height, stride)?;
        if !(depth_scale_m.is_finite() && depth_scale_m > 0.0) {
            return Err(Error::DepthScale(depth_scale_m));
        }
        Ok(Self {
            samples: Samples::Z16 {
                data,
                depth_scale_m,
            },
            width,
            height,
            stride,
        })
    }

    /// z16 depth borrowed from an `ndarray` view `[height, width]` (no copy; rows may be
    /// padded or cropped out of a larger array).
    ///
    /// ```
    /// use hrc_volumetric::DepthImage;
    /// use hrc_volumetric::ndarray::{Array2, Axis, Slice};
    ///
    /// let frame = Array2::<u16>::from_elem((480, 848), 1500); // a D435 at 848 x 480
    /// let left = frame.slice_axis(Axis(1), Slice::from(..640)); // s![.., ..640]
    /// let depth = DepthImage::from_array_z16(left, 0.001)?;
    /// assert_eq!((depth.width(), depth.height(), depth.depth_m(0, 0)), (640, 480, Some(1.5)));
    /// # Ok::<(), hrc_volumetric::Error>(())
    /// ```
    ///
    /// # Errors
    /// An empty view, a column stride other than 1 or a negative stride
    /// ([`Error::ArrayLayout`]), a bad depth scale.
    #[cfg(feature = "ndarray")]
    #[cfg_attr(docsrs, doc(cfg(feature = "ndarray")))]
    pub fn from_array_z16(data: ndarray::ArrayView2<'a, u16>, depth_scale_m: f64) -> Result<Self> {
        let (width, height) = check_array("depth", &data)?;
        if let Some(slice) = data.to_slice() {
            return Self::z16(slice, width, height, depth_scale_m);
        }
        if !(depth_scale_m.is_finite() && depth_scale_m > 0.0) {
            return Err(Error::DepthScale(depth_scale_m));
        }
        Ok(Self {
            samples: Samples::Z16Array {
                data,
                depth_scale_m,
            },
            width,
            height,
            stride: 0,
        })
    }

    /// Depth in metres borrowed from an `ndarray` view `[height, width]` (no copy).
    ///
    /// # Errors
    /// An empty view, a column stride other than 1 or a negative stride
    /// ([`Error::ArrayLayout`]).
    #[cfg(feature = "ndarray")]
    #[cfg_attr(docsrs, doc(cfg(feature = "ndarray")))]
    pub fn from_array_metres(data: ndarray::ArrayView2<'a, f32>) -> Result<Self> {
        let (width, height) = check_array("depth", &data)?;
        if let Some(slice) = data.to_slice() {
            return Self::metres(slice, width, height);
        }
        Ok(Self {
            samples: Samples::MetresArray(data),
            width,
            height,
            stride: 0,
        })
    }

    /// Depth already in metres.
    pub fn metres(data: &'a [f32], width: u32, height: u32) -> Result<Self> {
        Self::metres_with_stride(data, width, height, width as usize)
    }

    /// Depth in metres whose rows start `stride` elements apart.
    pub fn metres_with_stride(
        data: &'a [f32],
        width: u32,
        height: u32,
        stride: usize,
    ) -> Result<Self> {
        check_buffer("depth", data.len(), width, height, stride)?;
        Ok(Self {
            samples: Samples::Metres(data),
            width,
            height,
            stride,
        })
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The depth in metres at column `x`, row `y`, or `None` where there is no data (or the
    /// pixel is outside the image).
    #[inline]
    pub fn depth_m(&self, x: u32, y: u32) -> Option<f64> {
        if x >= self.width || y >= self.height {
            return None;
        }
        let i = y as usize * self.stride + x as usize;
        let d = match self.samples {
            Samples::Z16 {
                data,
                depth_scale_m,
            } => f64::from(*data.get(i)?) * depth_scale_m,
            Samples::Metres(data) => f64::from(*data.get(i)?),
            #[cfg(feature = "ndarray")]
            Samples::Z16Array {
                data,
                depth_scale_m,
            } => f64::from(*data.get((y as usize, x as usize))?) * depth_scale_m,
            #[cfg(feature = "ndarray")]
            Samples::MetresArray(data) => f64::from(*data.get((y as usize, x as usize))?),
        };
        (d.is_finite() && d > 0.0).then_some(d)
    }

    /// The size of one depth unit in metres (the quantisation step): the depth scale for
    /// z16, zero for `f32` metres.
    pub fn quantum_m(&self) -> f64 {
        match self.samples {
            Samples::Z16 { depth_scale_m, .. } => depth_scale_m,
            Samples::Metres(_) => 0.0,
            #[cfg(feature = "ndarray")]
            Samples::Z16Array { depth_scale_m, .. } => depth_scale_m,
            #[cfg(feature = "ndarray")]
            Samples::MetresArray(_) => 0.0,
        }
    }
}

/// A pixel rectangle: columns `x..x + width`, rows `y..y + height`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PixelBox {
    /// Left column.
    pub x: u32,
    /// Top row.
    pub y: u32,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
}

impl PixelBox {
    /// Checks the box is non-empty and inside a `width` x `height` image.
    pub fn validate(&self, image_width: u32, image_height: u32) -> Result<()> {
        let inside = self.width > 0
            && self.height > 0
            && u64::from(self.x) + u64::from(self.width) <= u64::from(image_width)
            && u64::from(self.y) + u64::from(self.height) <= u64::from(image_height);
        if inside {
            Ok(())
        } else {
            Err(Error::BoundingBox {
                x: self.x,
                y: self.y,
                width: self.width,
                height: self.height,
                image_width,
                image_height,
            })
        }
    }
}

/// Where a mask's rows come from.
#[derive(Debug, Clone, Copy)]
enum MaskRows<'a> {
    /// Rows `stride` bytes apart in one slice.
    Slice { data: &'a [u8], stride: usize },
    /// An `ndarray` view whose rows are each packed.
    #[cfg(feature = "ndarray")]
    Array(ndarray::ArrayView2<'a, u8>),
}

/// A borrowed instance mask: non-zero bytes are the parcel.
#[derive(Debug, Clone, Copy)]
pub struct Mask<'a> {
    rows: MaskRows<'a>,
    width: u32,
    height: u32,
}

impl<'a> Mask<'a> {
    /// A `width` x `height` mask, one byte per pixel, rows packed.
    pub fn new(data: &'a [u8], width: u32, height: u32) -> Result<Self> {
        Self::with_stride(data, width, height, width as usize)
    }

    /// A mask whose rows start `stride` bytes apart.
    pub fn with_stride(data: &'a [u8], width: u32, height: u32, stride: usize) -> Result<Self> {
        check_buffer("mask", data.len(), width, height, stride)?;
        Ok(Self {
            rows: MaskRows::Slice { data, stride },
            width,
            height,
        })
    }

    /// A mask borrowed from an `ndarray` view `[height, width]` (no copy; rows may be padded
    /// or cropped out of a larger array).
    ///
    /// # Errors
    /// An empty view, a column stride other than 1 or a negative stride
    /// ([`Error::ArrayLayout`]).
    #[cfg(feature = "ndarray")]
    #[cfg_attr(docsrs, doc(cfg(feature = "ndarray")))]
    pub fn from_array(data: ndarray::ArrayView2<'a, u8>) -> Result<Self> {
        let (width, height) = check_array("mask", &data)?;
        if let Some(slice) = data.to_slice() {
            return Self::new(slice, width, height);
        }
        Ok(Self {
            rows: MaskRows::Array(data),
            width,
            height,
        })
    }

    /// The mask as a `[height, width]` array of its bytes (a copy; non-zero is parcel).
    #[cfg(feature = "ndarray")]
    #[cfg_attr(docsrs, doc(cfg(feature = "ndarray")))]
    pub fn to_array(&self) -> ndarray::Array2<u8> {
        let mut out = ndarray::Array2::zeros((self.height as usize, self.width as usize));
        for (y, mut row) in out.rows_mut().into_iter().enumerate() {
            if let Some(src) = self.row(y as u32) {
                for (d, s) in row.iter_mut().zip(src) {
                    *d = *s;
                }
            }
        }
        out
    }

    /// Row `y`'s `width` bytes (`None` outside the image).
    #[inline]
    fn row(&self, y: u32) -> Option<&'a [u8]> {
        if y >= self.height {
            return None;
        }
        match self.rows {
            MaskRows::Slice { data, stride } => {
                let start = y as usize * stride;
                data.get(start..start + self.width as usize)
            }
            #[cfg(feature = "ndarray")]
            MaskRows::Array(a) => a.index_axis_move(ndarray::Axis(0), y as usize).to_slice(),
        }
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Whether the pixel at column `x`, row `y` is parcel (false outside the image).
    #[inline]
    pub fn contains(&self, x: u32, y: u32) -> bool {
        x < self.width
            && self
                .row(y)
                .and_then(|row| row.get(x as usize))
                .is_some_and(|&b| b != 0)
    }

    /// The smallest box holding every parcel pixel, or `None` for an empty mask.
    pub fn bounding_box(&self) -> Option<PixelBox> {
        let (mut x0, mut y0, mut x1, mut y1) = (u32::MAX, u32::MAX, 0u32, 0u32);
        for y in 0..self.height {
            let Some(row) = self.row(y) else {
                continue;
            };
            let Some(first) = first_nonzero(row) else {
                continue;
            };
            let last = row.iter().rposition(|&b| b != 0).unwrap_or(first);
            x0 = x0.min(first as u32);
            x1 = x1.max(last as u32);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
        (x0 <= x1).then(|| PixelBox {
            x: x0,
            y: y0,
            width: x1 - x0 + 1,
            height: y1 - y0 + 1,
        })
    }
}

/// The index of the first non-zero byte, skipping zero runs sixteen bytes at a time.
fn first_nonzero(row: &[u8]) -> Option<usize> {
    let mut chunks = row.chunks_exact(16);
    let mut offset = 0;
    for chunk in &mut chunks {
        let word = u128::from_ne_bytes(<[u8; 16]>::try_from(chunk).unwrap_or([0; 16]));
        if word != 0 {
            return chunk.iter().position(|&b| b != 0).map(|i| offset + i);
        }
        offset += 16;
    }
    chunks
        .remainder()
        .iter()
        .position(|&b| b != 0)
        .map(|i| offset + i)
}

/// Where the parcel is in the image: its instance mask, or only its bounding box.
#[derive(Debug, Clone, Copy)]
pub enum Region<'a> {
    /// The parcel's instance mask (from segmentation). Preferred: the footprint is measured
    /// from its outline.
    Mask(Mask<'a>),
    /// Only a bounding box: the parcel is taken as the pixels in the box that stand above the
    /// support plane.
    Box(PixelBox),
}
