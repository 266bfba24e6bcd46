//! Borrowed camera images: colour (RGB8 or BGR8 rows with a stride, from raw
//! camera buffers, the `image` crate or, with the feature `ndarray`, an
//! `ArrayView3<u8>`) and z16 depth aligned to it (a slice or an
//! `ArrayView2<u16>`).
//!
//! An `ndarray` view is borrowed, not copied, whenever each row's pixels lie
//! packed in memory (channel stride 1, column stride 3 for colour, column
//! stride 1 for depth): a standard-layout array, a crop of a larger one
//! (`s![y0..y1, x0..x1, ..]`), rows with padding. Anything else (a CHW array
//! turned into HWC with `permuted_axes`, a column step, a negative stride)
//! is refused with [`Error::ArrayLayout`](crate::Error) naming the shape and
//! strides; `as_standard_layout()` makes a copy that can be borrowed.

use crate::error::{Error, Result};

/// Where the rows of an image come from.
#[derive(Clone, Copy, Debug)]
enum Rows<'a, T> {
    /// Rows `stride` elements apart in one slice.
    Slice { data: &'a [T], stride: usize },
    /// An `ndarray` view (height first) whose rows are each packed in memory.
    #[cfg(feature = "ndarray")]
    Array2(ndarray::ArrayView2<'a, T>),
    /// An `ndarray` view `[height, width, channels]` whose rows are each packed.
    #[cfg(feature = "ndarray")]
    Array3(ndarray::ArrayView3<'a, T>),
}

impl<'a, T> Rows<'a, T> {
    /// Row `y`, `len` elements long (empty outside).
    #[inline]
    fn row(&self, y: usize, height: usize, len: usize) -> &'a [T] {
        if y >= height {
            return &[];
        }
        match *self {
            Rows::Slice { data, stride } => {
                let start = y * stride;
                data.get(start..start + len).unwrap_or(&[])
            }
            #[cfg(feature = "ndarray")]
            Rows::Array2(a) => a
                .index_axis_move(ndarray::Axis(0), y)
                .to_slice()
                .unwrap_or(&[]),
            #[cfg(feature = "ndarray")]
            Rows::Array3(a) => a
                .index_axis_move(ndarray::Axis(0), y)
                .to_slice()
                .unwrap_or(&[]),
        }
    }

    /// Elements from one row to the next.
    fn stride(&self) -> usize {
        match *self {
            Rows::Slice { stride, .. } => stride,
            #[cfg(feature = "ndarray")]
            Rows::Array2(a) => a.strides().first().map_or(0, |s| s.unsigned_abs()),
            #[cfg(feature = "ndarray")]
            Rows::Array3(a) => a.strides().first().map_or(0, |s| s.unsigned_abs()),
        }
    }
}

/// Checks that an array's rows can be borrowed as slices: no negative
/// stride, and every axis after the first packed (`packed[i]` is the stride
/// axis `i + 1` must have). Axes of length one have no stride to check.
#[cfg(feature = "ndarray")]
fn check_packed_rows(
    what: &'static str,
    shape: &[usize],
    strides: &[isize],
    packed: &[isize],
) -> Result<()> {
    let err = |why| Error::ArrayLayout {
        what,
        shape: shape.to_vec(),
        strides: strides.to_vec(),
        why,
    };
    if shape.contains(&0) {
        return Err(err("is empty"));
    }
    let long = |i: usize| shape.get(i).is_some_and(|&n| n > 1);
    if strides.iter().enumerate().any(|(i, &s)| s < 0 && long(i)) {
        return Err(err(
            "has a negative stride (a flipped view); borrow `as_standard_layout()` of it",
        ));
    }
    for (i, &want) in packed.iter().enumerate() {
        if long(i + 1) && strides.get(i + 1) != Some(&want) {
            return Err(err(
                "does not keep each row's pixels packed (channel stride 1, column stride 1 \
                 or 3 for colour): a permuted (CHW) array or a column step cannot be \
                 borrowed; borrow `as_standard_layout()` of it",
            ));
        }
    }
    Ok(())
}

/// The channel order of an 8-bit, 3-channel image.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum PixelFormat {
    /// Red, green, blue (the `image` crate, RealSense `RS2_FORMAT_RGB8`).
    Rgb8,
    /// Blue, green, red (OpenCV, RealSense `RS2_FORMAT_BGR8`).
    Bgr8,
}

/// A borrowed 8-bit, 3-channel image.
#[derive(Clone, Copy, Debug)]
pub struct ImageView<'a> {
    rows: Rows<'a, u8>,
    width: usize,
    height: usize,
    format: PixelFormat,
}

impl<'a> ImageView<'a> {
    /// A view of `height` rows of `width` pixels, rows `stride` bytes apart.
    ///
    /// # Errors
    /// An empty image, a stride shorter than a row, or a buffer too short.
    pub fn new(
        data: &'a [u8],
        width: usize,
        height: usize,
        stride: usize,
        format: PixelFormat,
    ) -> Result<Self> {
        let what = match format {
            PixelFormat::Rgb8 => "RGB8 image",
            PixelFormat::Bgr8 => "BGR8 image",
        };
        if width == 0 || height == 0 {
            return Err(Error::Buffer {
                what,
                message: format!("{width} x {height} is empty"),
            });
        }
        let row = width.checked_mul(3).ok_or_else(|| Error::Buffer {
            what,
            message: format!("a width of {width} overflows"),
        })?;
        if stride < row {
            return Err(Error::Buffer {
                what,
                message: format!(
                    "stride {stride} is shorter than a row of {width} pixels ({row} bytes)"
                ),
            });
        }
        let need = stride
            .checked_mul(height - 1)
            .and_then(|v| v.checked_add(row))
            .ok_or_else(|| Error::Buffer {
                what,
                message: "size overflows".into(),
            })?;
        if data.len() < need {
            return Err(Error::Buffer {
                what,
                message: format!(
                    "{} bytes, but {height} rows of {width} pixels with stride {stride} need {need}",
                    data.len()
                ),
            });
        }
        Ok(Self {
            rows: Rows::Slice { data, stride },
            width,
            height,
            format,
        })
    }

    /// A view of an `ndarray` array `[height, width, 3]` (HWC, as numpy,
    /// OpenCV and `image`'s raw buffers hold it), borrowed without copying;
    /// rows may be padded or cropped out of a larger array.
    ///
    /// ```
    /// use hrc_perception::ndarray::{Array3, Axis, Slice};
    /// use hrc_perception::{ImageView, PixelFormat};
    ///
    /// let frame = Array3::<u8>::from_shape_fn((480, 640, 3), |(y, x, c)| (x + y + c) as u8);
    /// // A 100 x 50 crop: its rows are 1920 bytes apart, nothing is copied.
    /// // (`s![10..60, 20..120, ..]`, written without the macro.)
    /// let crop = frame
    ///     .slice_axis(Axis(0), Slice::from(10..60))
    ///     .slice_axis_move(Axis(1), Slice::from(20..120));
    /// let view = ImageView::from_array(crop, PixelFormat::Rgb8)?;
    /// assert_eq!((view.width(), view.height(), view.stride()), (100, 50, 1920));
    /// assert_eq!(view.rgb_at(0, 0), [30, 31, 32]);
    /// # Ok::<(), hrc_perception::Error>(())
    /// ```
    ///
    /// # Errors
    /// An empty array, a channel count other than 3, or a layout whose rows
    /// are not packed pixels ([`Error::ArrayLayout`]: a channel stride other
    /// than 1, a column stride other than 3, a negative stride).
    #[cfg(feature = "ndarray")]
    #[cfg_attr(docsrs, doc(cfg(feature = "ndarray")))]
    pub fn from_array(array: ndarray::ArrayView3<'a, u8>, format: PixelFormat) -> Result<Self> {
        let what = match format {
            PixelFormat::Rgb8 => "RGB8 image",
            PixelFormat::Bgr8 => "BGR8 image",
        };
        let &[height, width, channels] = array.shape() else {
            return Err(Error::Buffer {
                what,
                message: "an ArrayView3 without three axes".into(),
            });
        };
        if channels != 3 {
            return Err(Error::Buffer {
                what,
                message: format!(
                    "shape {:?} has {channels} channels, not 3 ([height, width, 3])",
                    array.shape()
                ),
            });
        }
        check_packed_rows(what, array.shape(), array.strides(), &[3, 1])?;
        let rows = match array.to_slice() {
            Some(data) => Rows::Slice {
                data,
                stride: width * 3,
            },
            None => Rows::Array3(array),
        };
        Ok(Self {
            rows,
            width,
            height,
            format,
        })
    }

    /// A packed RGB8 view (stride = 3 x width).
    ///
    /// # Errors
    /// As [`ImageView::new`].
    pub fn rgb(data: &'a [u8], width: usize, height: usize) -> Result<Self> {
        Self::new(
            data,
            width,
            height,
            width.saturating_mul(3),
            PixelFormat::Rgb8,
        )
    }

    /// A view of an `image::RgbImage`.
    ///
    /// # Errors
    /// An empty image.
    pub fn from_rgb_image(img: &'a image::RgbImage) -> Result<Self> {
        Self::rgb(img.as_raw(), img.width() as usize, img.height() as usize)
    }

    /// Width in pixels.
    #[must_use]
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in pixels.
    #[must_use]
    pub fn height(&self) -> usize {
        self.height
    }

    /// Bytes from one row to the next.
    #[must_use]
    pub fn stride(&self) -> usize {
        self.rows.stride()
    }

    /// The channel order.
    #[must_use]
    pub fn format(&self) -> PixelFormat {
        self.format
    }

    /// Row `y` as `3 x width` bytes in the view's channel order.
    #[must_use]
    pub fn row(&self, y: usize) -> &'a [u8] {
        self.rows.row(y, self.height, self.width * 3)
    }

    /// The pixel at `(x, y)` as `[r, g, b]`; black outside the image.
    #[must_use]
    pub fn rgb_at(&self, x: usize, y: usize) -> [u8; 3] {
        if x >= self.width || y >= self.height {
            return [0; 3];
        }
        let row = self.row(y);
        let p = row.get(x * 3..x * 3 + 3).unwrap_or(&[0, 0, 0]);
        match (self.format, p) {
            (PixelFormat::Rgb8, [r, g, b]) => [*r, *g, *b],
            (PixelFormat::Bgr8, [b, g, r]) => [*r, *g, *b],
            _ => [0; 3],
        }
    }

    /// A packed RGB8 copy.
    #[must_use]
    pub fn to_rgb_vec(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(self.width * self.height * 3);
        for y in 0..self.height {
            let row = self.row(y);
            match self.format {
                PixelFormat::Rgb8 => out.extend_from_slice(row),
                PixelFormat::Bgr8 => {
                    for p in row.chunks_exact(3) {
                        if let [b, g, r] = p {
                            out.extend_from_slice(&[*r, *g, *b]);
                        }
                    }
                }
            }
        }
        out
    }
}

/// A borrowed z16 depth image aligned to the colour image.
#[derive(Clone, Copy, Debug)]
pub struct DepthView<'a> {
    rows: Rows<'a, u16>,
    pub(crate) width: usize,
    pub(crate) height: usize,
    pub(crate) depth_scale_m: f32,
}

impl<'a> DepthView<'a> {
    /// `height` rows of `width` z16 values, rows `stride` values apart, one
    /// unit being `depth_scale_m` metres (0.001 on a D435). 0 means no depth.
    ///
    /// # Errors
    /// An empty image, a short stride or buffer, a bad depth scale.
    pub fn new(
        data: &'a [u16],
        width: usize,
        height: usize,
        stride: usize,
        depth_scale_m: f32,
    ) -> Result<Self> {
        let what = "z16 depth";
        if width == 0 || height == 0 {
            return Err(Error::Buffer {
                what,
                message: format!("{width} x {height} is empty"),
            });
        }
        if stride < width {
            return Err(Error::Buffer {
                what,
                message: format!("stride {stride} < width {width}"),
            });
        }
        let need = stride * (height - 1) + width;
        if data.len() < need {
            return Err(Error::Buffer {
                what,
                message: format!(
                    "{} values, but {height} rows of {width} with stride {stride} need {need}",
                    data.len()
                ),
            });
        }
        check_depth_scale(depth_scale_m)?;
        Ok(Self {
            rows: Rows::Slice { data, stride },
            width,
            height,
            depth_scale_m,
        })
    }

    /// A view of an `ndarray` array `[height, width]` of z16 values (one
    /// unit being `depth_scale_m` metres), borrowed without copying; rows
    /// may be padded or cropped out of a larger array.
    ///
    /// ```
    /// use hrc_perception::DepthView;
    /// use hrc_perception::ndarray::{Array2, Axis, Slice};
    ///
    /// let depth_mm = Array2::<u16>::from_elem((720, 1280), 1200);
    /// let right_half = depth_mm.slice_axis(Axis(1), Slice::from(640..)); // s![.., 640..]
    /// let view = DepthView::from_array(right_half, 0.001)?;
    /// assert_eq!((view.width(), view.height(), view.raw(0, 0)), (640, 720, 1200));
    /// # Ok::<(), hrc_perception::Error>(())
    /// ```
    ///
    /// # Errors
    /// An empty array, a column stride other than 1 or a negative stride
    /// ([`Error::ArrayLayout`]), a bad depth scale.
    #[cfg(feature = "ndarray")]
    #[cfg_attr(docsrs, doc(cfg(feature = "ndarray")))]
    pub fn from_array(array: ndarray::ArrayView2<'a, u16>, depth_scale_m: f32) -> Result<Self> {
        check_packed_rows("z16 depth", array.shape(), array.strides(), &[1])?;
        check_depth_scale(depth_scale_m)?;
        let (height, width) = array.dim();
        let rows = match array.to_slice() {
            Some(data) => Rows::Slice {
                data,
                stride: width,
            },
            None => Rows::Array2(array),
        };
        Ok(Self {
            rows,
            width,
            height,
            depth_scale_m,
        })
    }

    /// Width in pixels.
    #[must_use]
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in pixels.
    #[must_use]
    pub fn height(&self) -> usize {
        self.height
    }

    /// The depth scale: metres per z16 unit.
    #[must_use]
    pub fn depth_scale_m(&self) -> f32 {
        self.depth_scale_m
    }

    /// Row `y`: `width` raw values (empty outside the image).
    #[must_use]
    pub fn row(&self, y: usize) -> &'a [u16] {
        self.rows.row(y, self.height, self.width)
    }

    /// The raw value at `(x, y)` (0 outside).
    #[must_use]
    pub fn raw(&self, x: usize, y: usize) -> u16 {
        if x >= self.width {
            return 0;
        }
        self.row(y).get(x).copied().unwrap_or(0)
    }
}

fn check_depth_scale(depth_scale_m: f32) -> Result<()> {
    if depth_scale_m.is_finite() && depth_scale_m > 0.0 {
        Ok(())
    } else {
        Err(Error::Parameter {
            name: "depth_scale_m",
            value: depth_scale_m.to_string(),
            why: "must be positive and finite",
        })
    }
}

/// Reads a PNG or JPEG file as RGB8.
///
/// # Errors
/// The file cannot be read or decoded.
pub fn load_rgb(path: impl AsRef<std::path::Path>) -> Result<image::RgbImage> {
    let path = path.as_ref();
    image::open(path)
        .map(|i| i.to_rgb8())
        .map_err(|source| Error::Image {
            path: path.to_owned(),
            source,
        })
}
