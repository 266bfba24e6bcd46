//! Binary masks and COCO run-length encoding (as `pycocotools` writes it).
//!
//! COCO RLE reads the mask column by column (Fortran order) and stores the
//! lengths of alternating runs, starting with a run of zeros (possibly
//! empty). The compressed string form is pycocotools' `rleToString`: each
//! count (after the third, minus the count two before) in a LEB128-like code
//! of 5 bits per character, offset by 48.

use crate::error::{Error, Result};

/// A binary mask, row-major, one byte (0 or 1) per pixel.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Mask {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// `height` rows of `width` values, each 0 or 1.
    pub data: Vec<u8>,
}

impl Mask {
    /// An all-zero mask.
    #[must_use]
    pub fn new(width: usize, height: usize) -> Self {
        Self {
            width,
            height,
            data: vec![0; width * height],
        }
    }

    /// The value at `(x, y)` (false outside).
    #[must_use]
    pub fn get(&self, x: usize, y: usize) -> bool {
        x < self.width && self.data.get(y * self.width + x).is_some_and(|v| *v != 0)
    }

    /// Sets `(x, y)` (ignored outside).
    pub fn set(&mut self, x: usize, y: usize, on: bool) {
        if x < self.width
            && let Some(v) = self.data.get_mut(y * self.width + x)
        {
            *v = u8::from(on);
        }
    }

    /// The number of set pixels.
    #[must_use]
    pub fn area(&self) -> usize {
        self.data.iter().filter(|v| **v != 0).count()
    }

    /// COCO RLE of the mask.
    #[must_use]
    pub fn to_rle(&self) -> Rle {
        let mut counts = Vec::new();
        let mut current = 0u8;
        let mut run = 0u32;
        for x in 0..self.width {
            for y in 0..self.height {
                let v = u8::from(self.get(x, y));
                if v != current {
                    counts.push(run);
                    run = 0;
                    current = v;
                }
                run += 1;
            }
        }
        counts.push(run);
        Rle {
            width: self.width,
            height: self.height,
            counts,
        }
    }
}

/// A COCO run-length encoding: `size` is `[height, width]` in COCO JSON.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Rle {
    /// Width of the mask.
    pub width: usize,
    /// Height of the mask.
    pub height: usize,
    /// Alternating run lengths in column-major order, starting with zeros.
    pub counts: Vec<u32>,
}

impl Rle {
    /// The number of set pixels.
    #[must_use]
    pub fn area(&self) -> u64 {
        self.counts
            .iter()
            .skip(1)
            .step_by(2)
            .map(|c| u64::from(*c))
            .sum()
    }

    /// Decodes back into a mask.
    ///
    /// # Errors
    /// The counts do not add up to `width * height`.
    pub fn to_mask(&self) -> Result<Mask> {
        let total: u64 = self.counts.iter().map(|c| u64::from(*c)).sum();
        if total != (self.width * self.height) as u64 {
            return Err(Error::Parameter {
                name: "rle.counts",
                value: total.to_string(),
                why: "the run lengths must add up to width * height",
            });
        }
        let mut m = Mask::new(self.width, self.height);
        let mut i = 0usize;
        for (k, c) in self.counts.iter().enumerate() {
            for _ in 0..*c {
                if k % 2 == 1 && self.height > 0 {
                    m.set(i / self.height, i % self.height, true);
                }
                i += 1;
            }
        }
        Ok(m)
    }

    /// pycocotools' compressed string (`rleToString`).
    #[must_use]
    pub fn to_compressed(&self) -> String {
        let mut s = String::new();
        for (i, &c) in self.counts.iter().enumerate() {
            let mut x = i64::from(c);
            if i > 2 {
                x -= i64::from(self.counts.get(i - 2).copied().unwrap_or(0));
            }
            loop {
                let mut ch = (x & 0x1f) as u8;
                x >>= 5;
                let more = if ch & 0x10 != 0 { x != -1 } else { x != 0 };
                if more {
                    ch |= 0x20;
                }
                s.push(char::from(ch + 48));
                if !more {
                    break;
                }
            }
        }
        s
    }

    /// Reads pycocotools' compressed string (`rleFrString`).
    ///
    /// # Errors
    /// A character outside the code, or a negative count.
    pub fn from_compressed(width: usize, height: usize, s: &str) -> Result<Self> {
        let bytes = s.as_bytes();
        let mut counts: Vec<u32> = Vec::new();
        let mut p = 0usize;
        while p < bytes.len() {
            let mut x: i64 = 0;
            let mut k = 0u32;
            loop {
                let Some(&b) = bytes.get(p) else {
                    return Err(Error::Parameter {
                        name: "rle string",
                        value: s.to_owned(),
                        why: "ends inside a count",
                    });
                };
                if !(48..48 + 64).contains(&b) {
                    return Err(Error::Parameter {
                        name: "rle string",
                        value: s.to_owned(),
                        why: "has a character outside '0'..'o'",
                    });
                }
                let c = i64::from(b - 48);
                x |= (c & 0x1f) << (5 * k);
                let more = c & 0x20 != 0;
                p += 1;
                k += 1;
                if !more {
                    if c & 0x10 != 0 {
                        x |= -1i64 << (5 * k);
                    }
                    break;
                }
            }
            let i = counts.len();
            if i > 2 {
                x += i64::from(counts.get(i - 2).copied().unwrap_or(0));
            }
            let c = u32::try_from(x).map_err(|_| Error::Parameter {
                name: "rle string",
                value: s.to_owned(),
                why: "decodes to a negative or huge count",
            })?;
            counts.push(c);
        }
        Ok(Self {
            width,
            height,
            counts,
        })
    }
}
