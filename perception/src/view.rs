//! Borrowed camera images: colour (RGB8 or BGR8 rows with a stride, from raw
//! camera buffers or from the `image` crate) and z16 depth aligned to it.

use crate::error::{Error, Result};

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
    data: &'a [u8],
    width: usize,
    height: usize,
    stride: usize,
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
            data,
            width,
            height,
            stride,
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
        self.stride
    }

    /// The channel order.
    #[must_use]
    pub fn format(&self) -> PixelFormat {
        self.format
    }

    /// Row `y` as `3 x width` bytes in the view's channel order.
    #[must_use]
    pub fn row(&self, y: usize) -> &'a [u8] {
        let start = y.saturating_mul(self.stride);
        self.data.get(start..start + self.width * 3).unwrap_or(&[])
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
    pub(crate) data: &'a [u16],
    pub(crate) width: usize,
    pub(crate) height: usize,
    pub(crate) stride: usize,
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
        if !(depth_scale_m.is_finite() && depth_scale_m > 0.0) {
            return Err(Error::Parameter {
                name: "depth_scale_m",
                value: depth_scale_m.to_string(),
                why: "must be positive and finite",
            });
        }
        Ok(Self {
            data,
            width,
            height,
            stride,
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

    /// The raw value at `(x, y)` (0 outside).
    #[must_use]
    pub fn raw(&self, x: usize, y: usize) -> u16 {
        if x >= self.width || y >= self.height {
            return 0;
        }
        self.data.get(y * self.stride + x).copied().unwrap_or(0)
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
