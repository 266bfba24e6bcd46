//! Instance masks from YOLO11-seg prototypes, equal pixel for pixel to
//! current ultralytics (8.4, with torch's CPU kernels), and computed only
//! where they can be non-zero.
//!
//! ultralytics' two predictor paths (`SegmentationPredictor.construct_result`):
//!
//! - default, [`process_mask_upsample`]: the logits `coefficients @ prototypes`
//!   are upsampled bilinearly to the model input (`F.interpolate`,
//!   `align_corners=False`), thresholded at 0, then cropped to the box in
//!   model-input pixels (`crop_mask`: column `i` kept when `x1 <= i < x2`);
//!   the original-image mask is that mask through `ops.scale_masks` (crop
//!   of the letterbox padding, bilinear to the original size) and `> 0.5`,
//!   as ultralytics' plotting does it ([`scale_mask`]);
//! - `retina_masks=True`, [`process_mask_native`]: the logits are upsampled
//!   by an integer factor (1, 2 or 4, see [`native_upsample_factor`]), go
//!   through `scale_masks` to the original size, are thresholded at 0 and
//!   cropped to the box in original pixels.
//!
//! Every bilinear stage uses torch's arithmetic (see [`upsample_bilinear`]):
//! `f32` source positions and weights without fused operations, and fused
//! multiply-adds in the interpolation itself. The sparse evaluation below
//! first computes each value the fast way (plain `f32`, vectorisable) and
//! redoes the exact computation for the rare values too close to the
//! threshold for the fast one to decide, so it gives torch's bits.
//!
//! Not reproduced: torch switches to another kernel when the output's
//! height plus width is at most 128 pixels (a tiny original image), which
//! can differ in the last bit. The logits are summed in channel order;
//! torch's `matmul` (MKL) may sum in another order, so a logit within a few
//! ulps of 0 may fall on the other side (the fixtures use logits that are
//! exact in any order).

use std::ops::Range;

use crate::error::{Error, Result};
use crate::letterbox::{LetterboxGeometry, py_round};
use crate::rle::Mask;

/// The mask prototypes of one image: `channels` planes of `height x width`.
#[derive(Clone, Copy, Debug)]
pub struct Protos<'a> {
    /// `channels * height * width` values, plane by plane.
    pub data: &'a [f32],
    /// Number of prototypes (32).
    pub channels: usize,
    /// Height of a plane (160).
    pub height: usize,
    /// Width of a plane (160).
    pub width: usize,
}

impl Protos<'_> {
    /// The mask logit at prototype pixel `(x, y)`: `coefficients . protos[:, y, x]`,
    /// summed in channel order.
    #[inline]
    #[must_use]
    pub fn logit(&self, coefficients: &[f32], x: usize, y: usize) -> f32 {
        let plane = self.height * self.width;
        let at = y * self.width + x;
        let mut acc = 0f32;
        for (c, k) in coefficients.iter().enumerate().take(self.channels) {
            acc += k * self.data.get(c * plane + at).copied().unwrap_or(0.0);
        }
        acc
    }

    /// Checks that the data holds `channels x height x width` values.
    ///
    /// # Errors
    /// It does not, or a dimension is 0.
    pub fn validate(&self) -> Result<()> {
        if self.channels == 0
            || self.height == 0
            || self.width == 0
            || self.data.len() != self.channels * self.height * self.width
        {
            return Err(Error::Output {
                output: "output1".into(),
                message: format!(
                    "{} values, expected {} prototypes x {} x {} (none of them 0)",
                    self.data.len(),
                    self.channels,
                    self.height,
                    self.width
                ),
            });
        }
        Ok(())
    }
}

/// One output index of torch's linear interpolation: two source indices
/// and their weights.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Tap {
    i0: usize,
    i1: usize,
    l0: f32,
    l1: f32,
}

/// torch's `compute_source_index_and_lambda` (linear, `align_corners=False`)
/// for every output index, in `f32` as its CPU kernel computes them:
/// `real = max(ratio * (d + 0.5) - 0.5, 0)`, `i0 = min(floor(real), in - 1)`,
/// `i1 = i0 + (i0 < in - 1)`, `l1 = clamp(real - i0, 0, 1)`, `l0 = 1 - l1`.
fn taps(in_len: usize, out_len: usize, ratio: f32) -> Vec<Tap> {
    let last = in_len.saturating_sub(1);
    (0..out_len)
        .map(|d| {
            let real = (ratio * (d as f32 + 0.5) - 0.5).max(0.0);
            let i0 = (real.floor() as usize).min(last);
            let i1 = if i0 < last { i0 + 1 } else { i0 };
            let l1 = (real - i0 as f32).clamp(0.0, 1.0);
            Tap {
                i0,
                i1,
                l0: 1.0 - l1,
                l1,
            }
        })
        .collect()
}

/// torch's ratio for an interpolation to a given size: `(float)in / out`.
fn size_ratio(in_len: usize, out_len: usize) -> f32 {
    in_len as f32 / out_len as f32
}

/// One linear step exactly as torch's kernel computes it (a fused multiply-add).
#[inline]
fn lerp_exact(v0: f32, v1: f32, t: Tap) -> f32 {
    v0.mul_add(t.l0, v1 * t.l1)
}

/// torch's `upsample_bilinear2d` (CPU, `align_corners=False`) of one plane
/// of `w x h` values to `out_w x out_h`: with `scale_factor`, the ratio is
/// `1 / scale_factor` (as `F.interpolate(x, scale_factor=f)`), otherwise
/// `in / out` (as `F.interpolate(x, size)`). Each output is
/// `fma(t0, h0, t1 * h1)` with `t = fma(v0, w0, v1 * w1)` along rows.
/// Bit-exact when `out_w + out_h > 128` (torch's generic kernel).
///
/// # Errors
/// `src` is not `w * h` long, or a size is 0.
pub fn upsample_bilinear(
    src: &[f32],
    w: usize,
    h: usize,
    out_w: usize,
    out_h: usize,
    scale_factor: Option<f64>,
) -> Result<Vec<f32>> {
    if w == 0 || h == 0 || out_w == 0 || out_h == 0 || src.len() != w * h {
        return Err(Error::Parameter {
            name: "upsample_bilinear input",
            value: format!("{} values, {w} x {h} -> {out_w} x {out_h}", src.len()),
            why: "must hold w * h values and no size may be 0",
        });
    }
    let (rx, ry) = match scale_factor {
        Some(f) => ((1.0 / f) as f32, (1.0 / f) as f32),
        None => (size_ratio(w, out_w), size_ratio(h, out_h)),
    };
    let (tx, ty) = (taps(w, out_w, rx), taps(h, out_h, ry));
    let at = |x: usize, y: usize| src.get(y * w + x).copied().unwrap_or(0.0);
    let mut out = Vec::with_capacity(out_w * out_h);
    for t in &ty {
        for s in &tx {
            let top = lerp_exact(at(s.i0, t.i0), at(s.i1, t.i0), *s);
            let bottom = lerp_exact(at(s.i0, t.i1), at(s.i1, t.i1), *s);
            out.push(lerp_exact(top, bottom, *t));
        }
    }
    Ok(out)
}

/// Values of a grid on the window `[x0, x0 + w) x [y0, y0 + h)`; zero outside.
#[derive(Clone, Debug, Default)]
struct Window {
    x0: usize,
    y0: usize,
    w: usize,
    h: usize,
    v: Vec<f32>,
}

impl Window {
    #[inline]
    fn at(&self, x: usize, y: usize) -> f32 {
        match (x.checked_sub(self.x0), y.checked_sub(self.y0)) {
            (Some(dx), Some(dy)) if dx < self.w && dy < self.h => {
                self.v.get(dy * self.w + dx).copied().unwrap_or(0.0)
            }
            _ => 0.0,
        }
    }

    /// Row `y` (absolute) of the window, empty outside.
    fn row(&self, y: usize) -> &[f32] {
        match y.checked_sub(self.y0) {
            Some(dy) if dy < self.h => self.v.get(dy * self.w..(dy + 1) * self.w).unwrap_or(&[]),
            _ => &[],
        }
    }

    fn max_abs(&self) -> f32 {
        self.v.iter().fold(0f32, |m, v| m.max(v.abs()))
    }
}

/// The logits `coefficients @ protos` on a window of the prototype grid,
/// summed in channel order as [`Protos::logit`] does.
fn logit_window(
    protos: &Protos<'_>,
    coefficients: &[f32],
    xs: Range<usize>,
    ys: Range<usize>,
) -> Window {
    let xs = xs.start.min(protos.width)..xs.end.min(protos.width);
    let ys = ys.start.min(protos.height)..ys.end.min(protos.height);
    let (w, h) = (xs.len(), ys.len());
    let mut v = vec![0f32; w * h];
    let plane = protos.width * protos.height;
    if w > 0 {
        for (c, &k) in coefficients.iter().enumerate().take(protos.channels) {
            for (dy, out) in v.chunks_exact_mut(w).enumerate() {
                let start = c * plane + (ys.start + dy) * protos.width + xs.start;
                if let Some(src) = protos.data.get(start..start + w) {
                    for (o, p) in out.iter_mut().zip(src) {
                        *o += k * p;
                    }
                }
            }
        }
    }
    Window {
        x0: xs.start,
        y0: ys.start,
        w,
        h,
        v,
    }
}

/// The fast value is trusted only this far (relative to the largest source
/// magnitude) from the threshold: the fast and exact computations differ by
/// a few roundings of 2^-24 each, so 2^-18 leaves a wide safety factor.
const FAST_MARGIN: f32 = 1.0 / 262_144.0;

/// The horizontal half of a fast bilinear stage for a range of output
/// columns: each column's two window-relative source columns
/// (`usize::MAX`, read as 0, outside the window) and weights, and, for
/// large upsampling factors, the runs of columns that read the same two.
struct Columns {
    cols: Vec<(usize, usize, f32, f32)>,
    l0: Vec<f32>,
    l1: Vec<f32>,
    /// Empty when runs are too short to pay (the per-column loop is used).
    runs: Vec<(Range<usize>, usize, usize)>,
}

/// Runs at least this long on average are interpolated run by run
/// (vectorised) instead of column by column.
const LONG_RUN: usize = 4;

impl Columns {
    fn new(taps: &[Tap], offset: usize, x0: usize) -> Self {
        let rel = |i: usize| (i + offset).checked_sub(x0).unwrap_or(usize::MAX);
        let cols: Vec<(usize, usize, f32, f32)> = taps
            .iter()
            .map(|t| (rel(t.i0), rel(t.i1), t.l0, t.l1))
            .collect();
        let mut runs: Vec<(Range<usize>, usize, usize)> = Vec::new();
        for (dx, &(c0, c1, _, _)) in cols.iter().enumerate() {
            match runs.last_mut() {
                Some((r, a, b)) if *a == c0 && *b == c1 => r.end = dx + 1,
                _ => runs.push((dx..dx + 1, c0, c1)),
            }
        }
        if runs.len() * LONG_RUN > cols.len() {
            runs.clear();
        }
        Self {
            l0: taps.iter().map(|t| t.l0).collect(),
            l1: taps.iter().map(|t| t.l1).collect(),
            cols,
            runs,
        }
    }

    /// `row[c0] * l0 + row[c1] * l1` for every output column.
    fn lerp(&self, row: &[f32], out: &mut [f32]) {
        let at = |c: usize| row.get(c).copied().unwrap_or(0.0);
        if self.runs.is_empty() {
            for (o, &(c0, c1, l0, l1)) in out.iter_mut().zip(&self.cols) {
                *o = at(c0) * l0 + at(c1) * l1;
            }
            return;
        }
        for (r, c0, c1) in &self.runs {
            let (a, b) = (at(*c0), at(*c1));
            if let (Some(o), Some(w0), Some(w1)) = (
                out.get_mut(r.clone()),
                self.l0.get(r.clone()),
                self.l1.get(r.clone()),
            ) {
                for ((o, p), q) in o.iter_mut().zip(w0).zip(w1) {
                    *o = a * p + b * q;
                }
            }
        }
    }
}

/// A bilinear stage: output pixels `xs x ys` sample source index `tap + offset`.
struct Stage<'t> {
    tx: &'t [Tap],
    ty: &'t [Tap],
    offset: [usize; 2],
}

impl Stage<'_> {
    /// The source window (absolute source coordinates) the outputs `xs x ys` read.
    fn source_range(&self, xs: &Range<usize>, ys: &Range<usize>) -> Option<[Range<usize>; 2]> {
        let first_x = self.tx.get(xs.start)?.i0;
        let last_x = self.tx.get(xs.end.checked_sub(1)?)?.i1;
        let first_y = self.ty.get(ys.start)?.i0;
        let last_y = self.ty.get(ys.end.checked_sub(1)?)?.i1;
        Some([
            first_x + self.offset[0]..last_x + self.offset[0] + 1,
            first_y + self.offset[1]..last_y + self.offset[1] + 1,
        ])
    }

    /// Visits the output rows `ys` with the fast horizontal interpolation of
    /// their two source rows (`f(dy, tap, top, bottom)`), each source row
    /// interpolated once while consecutive output rows share it.
    fn rows(
        &self,
        src: &Window,
        xs: &Range<usize>,
        ys: &Range<usize>,
        mut f: impl FnMut(usize, Tap, &[f32], &[f32]),
    ) {
        let cols = Columns::new(
            self.tx.get(xs.clone()).unwrap_or(&[]),
            self.offset[0],
            src.x0,
        );
        let w = xs.len();
        let (mut r0, mut r1) = (vec![0f32; w], vec![0f32; w]);
        let mut held: [Option<usize>; 2] = [None, None];
        for (dy, t) in self.ty.get(ys.clone()).unwrap_or(&[]).iter().enumerate() {
            let (s0, s1) = (t.i0 + self.offset[1], t.i1 + self.offset[1]);
            if held[0] != Some(s0) {
                if held[1] == Some(s0) {
                    std::mem::swap(&mut r0, &mut r1);
                    held = [Some(s0), None];
                } else {
                    cols.lerp(src.row(s0), &mut r0);
                    held[0] = Some(s0);
                }
            }
            if held[1] != Some(s1) {
                cols.lerp(src.row(s1), &mut r1);
                held[1] = Some(s1);
            }
            f(dy, *t, &r0, &r1);
        }
    }

    /// The fast (plain `f32`) values of the outputs `xs x ys` from `src`.
    fn fast(&self, src: &Window, xs: Range<usize>, ys: Range<usize>) -> Window {
        let (w, h) = (xs.len(), ys.len());
        let mut v = Vec::with_capacity(w * h);
        self.rows(src, &xs, &ys, |_, t, r0, r1| {
            v.extend(r0.iter().zip(r1).map(|(a, b)| a * t.l0 + b * t.l1));
        });
        Window {
            x0: xs.start,
            y0: ys.start,
            w,
            h,
            v,
        }
    }

    /// `value > threshold` at the outputs `xs x ys`, from `src` (fast values
    /// within `margin` of the exact ones), row-major bits: computed the fast
    /// way (vectorised), and exactly (`exact`) where that is too close to the
    /// threshold to decide.
    fn decide(
        &self,
        src: &Window,
        xs: Range<usize>,
        ys: Range<usize>,
        test: Test,
        margin: f32,
        exact: &dyn Fn(usize, usize) -> f32,
    ) -> Vec<u8> {
        let w = xs.len();
        let mut bits = vec![0u8; w * ys.len()];
        if w == 0 {
            return bits;
        }
        let threshold = match test {
            Test::Positive => 0.0,
            Test::AboveHalf => 0.5,
        };
        let (lo, hi) = (threshold - margin, threshold + margin);
        let mut out_rows = bits.chunks_exact_mut(w);
        self.rows(src, &xs, &ys, |dy, t, r0, r1| {
            let Some(out) = out_rows.next() else { return };
            let mut unsure = false;
            for ((o, a), b) in out.iter_mut().zip(r0).zip(r1) {
                let v = a * t.l0 + b * t.l1;
                *o = u8::from(v > hi);
                unsure |= !(v > hi || v < lo);
            }
            if unsure {
                for ((dx, o), (a, b)) in out.iter_mut().enumerate().zip(r0.iter().zip(r1)) {
                    let v = a * t.l0 + b * t.l1;
                    let sure = v > hi || v < lo;
                    if !sure {
                        *o = u8::from(exact(xs.start + dx, ys.start + dy) > threshold);
                    }
                }
            }
        });
        bits
    }

    /// The exact value at output `(x, y)` from an exact source.
    fn exact(&self, x: usize, y: usize, src: &dyn Fn(usize, usize) -> f32) -> f32 {
        let (Some(&tx), Some(&ty)) = (self.tx.get(x), self.ty.get(y)) else {
            return 0.0;
        };
        let [ox, oy] = self.offset;
        let (x0, x1, y0, y1) = (tx.i0 + ox, tx.i1 + ox, ty.i0 + oy, ty.i1 + oy);
        let top = lerp_exact(src(x0, y0), src(x1, y0), tx);
        let bottom = lerp_exact(src(x0, y1), src(x1, y1), tx);
        lerp_exact(top, bottom, ty)
    }
}

/// The threshold a mask stage applies.
#[derive(Clone, Copy, Debug)]
enum Test {
    /// Logits: `value > 0`.
    Positive,
    /// A 0/1 mask resampled: `value > 0.5`.
    AboveHalf,
}

/// A binary mask of an image that is zero outside a window: `mask` covers
/// `[x0, x0 + mask.width) x [y0, y0 + mask.height)` of an
/// `image_width x image_height` image. Cheaper than a full-size [`Mask`]
/// per detection when only the detection's region is needed.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MaskWindow {
    /// First column of the window.
    pub x0: usize,
    /// First row of the window.
    pub y0: usize,
    /// Width of the whole image.
    pub image_width: usize,
    /// Height of the whole image.
    pub image_height: usize,
    /// The window's pixels.
    pub mask: Mask,
}

impl MaskWindow {
    /// The number of set pixels.
    #[must_use]
    pub fn area(&self) -> usize {
        self.mask.area()
    }

    /// The whole image's width and height.
    #[must_use]
    pub fn image_size(&self) -> [usize; 2] {
        [self.image_width, self.image_height]
    }

    /// Whether image pixel `(x, y)` is set (false outside the window).
    #[must_use]
    pub fn get(&self, x: usize, y: usize) -> bool {
        x >= self.x0
            && y >= self.y0
            && x - self.x0 < self.mask.width
            && y - self.y0 < self.mask.height
            && self.mask.get(x - self.x0, y - self.y0)
    }

    /// The COCO RLE of the whole image's mask, computed from the window
    /// (equal to `self.to_full().to_rle()`, without the full mask).
    #[must_use]
    pub fn to_rle(&self) -> crate::rle::Rle {
        let (w, h) = (self.mask.width, self.mask.height);
        let ih = self.image_height;
        let mut counts = Vec::new();
        let mut current = false;
        let mut run = 0u32;
        let push_zeros = |n: usize, current: &mut bool, run: &mut u32, counts: &mut Vec<u32>| {
            if n == 0 {
                return;
            }
            if *current {
                counts.push(*run);
                *run = 0;
                *current = false;
            }
            *run = run.saturating_add(u32::try_from(n).unwrap_or(u32::MAX));
        };
        // Columns before the window are all zeros.
        push_zeros(self.x0 * ih, &mut current, &mut run, &mut counts);
        for x in 0..w {
            push_zeros(self.y0, &mut current, &mut run, &mut counts);
            for y in 0..h {
                let v = self.mask.get(x, y);
                if v != current {
                    counts.push(run);
                    run = 0;
                    current = v;
                }
                run += 1;
            }
            push_zeros(
                ih.saturating_sub(self.y0 + h),
                &mut current,
                &mut run,
                &mut counts,
            );
        }
        let after = self.image_width.saturating_sub(self.x0 + w);
        push_zeros(after * ih, &mut current, &mut run, &mut counts);
        counts.push(run);
        crate::rle::Rle {
            width: self.image_width,
            height: self.image_height,
            counts,
        }
    }

    /// The full-size mask.
    #[must_use]
    pub fn to_full(&self) -> Mask {
        full_mask(
            [self.image_width, self.image_height],
            [self.x0, self.y0],
            self.mask.width,
            &self.mask.data,
        )
    }
}

/// A full-size mask from the rows of a window at `origin`. `Mask::new`
/// allocates zeroed memory (`calloc`), so pages the window does not touch
/// may never be written at all.
fn full_mask(size: [usize; 2], origin: [usize; 2], w: usize, rows: &[u8]) -> Mask {
    let [width, height] = size;
    let mut m = Mask::new(width, height);
    if w > 0 {
        for (dy, row) in rows.chunks_exact(w).enumerate() {
            let start = (origin[1] + dy) * width + origin[0];
            if let Some(d) = m.data.get_mut(start..start + w) {
                d.copy_from_slice(row);
            }
        }
    }
    m
}

/// A binary mask that is zero outside a window.
#[derive(Clone, Debug, Default)]
pub(crate) struct SparseMask {
    /// Full size.
    width: usize,
    height: usize,
    /// The window and its bits (0 or 1), row-major.
    x0: usize,
    y0: usize,
    w: usize,
    h: usize,
    bits: Vec<u8>,
}

impl SparseMask {
    /// Whether no pixel is set (ultralytics drops such detections).
    pub(crate) fn is_empty(&self) -> bool {
        !self.bits.contains(&1)
    }

    /// The window as a public [`MaskWindow`].
    pub(crate) fn into_window(self) -> MaskWindow {
        MaskWindow {
            x0: self.x0,
            y0: self.y0,
            image_width: self.width,
            image_height: self.height,
            mask: Mask {
                width: self.w,
                height: self.h,
                data: self.bits,
            },
        }
    }

    /// The full-size mask.
    pub(crate) fn to_mask(&self) -> Mask {
        full_mask(
            [self.width, self.height],
            [self.x0, self.y0],
            self.w,
            &self.bits,
        )
    }

    /// The same mask on the smallest window that holds its set pixels.
    fn tight(&self) -> Self {
        let mut rows = (usize::MAX, 0);
        let mut cols = (usize::MAX, 0);
        if self.w > 0 {
            for (dy, row) in self.bits.chunks_exact(self.w).enumerate() {
                if let (Some(first), Some(last)) = (
                    row.iter().position(|&b| b != 0),
                    row.iter().rposition(|&b| b != 0),
                ) {
                    rows = (rows.0.min(dy), dy + 1);
                    cols = (cols.0.min(first), cols.1.max(last + 1));
                }
            }
        }
        if rows.0 >= rows.1 {
            return Self {
                width: self.width,
                height: self.height,
                ..Self::default()
            };
        }
        let (w, h) = (cols.1 - cols.0, rows.1 - rows.0);
        let mut bits = Vec::with_capacity(w * h);
        for row in self.bits.chunks_exact(self.w).skip(rows.0).take(h) {
            bits.extend_from_slice(row.get(cols.0..cols.1).unwrap_or(&[]));
        }
        Self {
            width: self.width,
            height: self.height,
            x0: self.x0 + cols.0,
            y0: self.y0 + rows.0,
            w,
            h,
            bits,
        }
    }

    /// The window as 0/1 values.
    fn to_window(&self) -> Window {
        Window {
            x0: self.x0,
            y0: self.y0,
            w: self.w,
            h: self.h,
            v: self.bits.iter().map(|&b| f32::from(b)).collect(),
        }
    }
}

/// `crop_mask`'s kept indices along one axis: `lo <= i < hi` with `i` as `f32`,
/// within `[0, len)`.
fn crop_range(lo: f32, hi: f32, len: usize) -> Range<usize> {
    // For integers i < 2^24: i >= lo <=> i >= ceil(lo), and i < hi <=> i < ceil(hi).
    let bound = |v: f32| {
        if v.is_nan() {
            0
        } else {
            (v.ceil().max(0.0) as usize).min(len)
        }
    };
    let (a, b) = (bound(lo), bound(hi));
    if lo.is_nan() || hi.is_nan() || b <= a {
        0..0
    } else {
        a..b
    }
}

/// `ops.scale_masks`' crop of an `in_w x in_h` letterboxed mask for an
/// `out_w x out_h` image: `[left, top, width, height]`, or `None` when the
/// sizes are equal (`scale_masks` then returns the mask as it is).
#[must_use]
pub fn scale_masks_crop(in_wh: [usize; 2], out_wh: [usize; 2]) -> Option<[usize; 4]> {
    if in_wh == out_wh {
        return None;
    }
    let [iw, ih] = in_wh.map(|v| v as f64);
    let [ow, oh] = out_wh.map(|v| v as f64);
    let gain = (ih / oh).min(iw / ow);
    let nw = py_round(ow * gain).max(1.0);
    let nh = py_round(oh * gain).max(1.0);
    let left = py_round((iw - nw) / 2.0 - 0.1).max(0.0) as usize;
    let top = py_round((ih - nh) / 2.0 - 0.1).max(0.0) as usize;
    // Python slicing stops at the end of the tensor.
    let right = (left + nw as usize).min(in_wh[0]);
    let bottom = (top + nh as usize).min(in_wh[1]);
    Some([
        left,
        top,
        right.saturating_sub(left),
        bottom.saturating_sub(top),
    ])
}

/// `process_mask_native`'s upsampling factor before `scale_masks`: the
/// smallest of 1, 2, 4 that crops the letterbox padding on whole pixels
/// (`4 // gcd(4, pad | pad // 2)` with `pad` from a model input of 4 x the
/// prototype size).
#[must_use]
pub fn native_upsample_factor(proto_wh: [usize; 2], image_wh: [usize; 2]) -> usize {
    let [mw, mh] = proto_wh.map(|v| 4 * v as i64);
    let [w, h] = image_wh.map(|v| v as f64);
    let gain = (mh as f64 / h).min(mw as f64 / w);
    let side = |v: f64| (py_round(v * gain) as i64).max(1);
    let pad = (mh - side(h)) | (mw - side(w));
    let g = gcd(4, pad | (pad >> 1));
    if g == 0 { 1 } else { (4 / g) as usize }
}

fn gcd(a: i64, b: i64) -> i64 {
    let (mut a, mut b) = (a.abs(), b.abs());
    while b != 0 {
        (a, b) = (b, a % b);
    }
    a
}

/// ultralytics' `scale_masks` from the letterboxed mask to the original
/// image, shared by all detections of one image.
struct ToOriginal {
    /// `None` when the letterboxed size equals the original (identity).
    crop: Option<[usize; 4]>,
    tx: Vec<Tap>,
    ty: Vec<Tap>,
}

impl ToOriginal {
    fn new(in_wh: [usize; 2], out_wh: [usize; 2]) -> Self {
        let crop = scale_masks_crop(in_wh, out_wh);
        let (tx, ty) = match crop {
            Some([_, _, cw, ch]) => (
                taps(cw, out_wh[0], size_ratio(cw, out_wh[0])),
                taps(ch, out_wh[1], size_ratio(ch, out_wh[1])),
            ),
            None => (identity_taps(out_wh[0]), identity_taps(out_wh[1])),
        };
        Self { crop, tx, ty }
    }

    fn stage(&self) -> Stage<'_> {
        let offset = self.crop.map_or([0, 0], |[l, t, _, _]| [l, t]);
        Stage {
            tx: &self.tx,
            ty: &self.ty,
            offset,
        }
    }

    /// The output indices whose taps read source indices in `src` (absolute).
    fn outputs_reading(taps: &[Tap], offset: usize, src: &Range<usize>) -> Range<usize> {
        let lo = taps.partition_point(|t| t.i1 + offset < src.start);
        let hi = taps.partition_point(|t| t.i0 + offset < src.end);
        lo..hi.max(lo)
    }
}

/// Taps that copy (`scale_masks` at equal sizes).
fn identity_taps(n: usize) -> Vec<Tap> {
    (0..n)
        .map(|i| Tap {
            i0: i,
            i1: i,
            l0: 1.0,
            l1: 0.0,
        })
        .collect()
}

/// Everything the default path (`process_mask(..., upsample=True)`, then
/// `scale_masks` to the original) shares between the detections of one image.
pub(crate) struct UpsamplePlan {
    input_wh: [usize; 2],
    image_wh: [usize; 2],
    tx: Vec<Tap>,
    ty: Vec<Tap>,
    original: ToOriginal,
}

impl UpsamplePlan {
    /// For prototypes of `proto_wh`, a model input of `input_wh` and an
    /// original image of `image_wh`.
    pub(crate) fn new(proto_wh: [usize; 2], input_wh: [usize; 2], image_wh: [usize; 2]) -> Self {
        let [pw, ph] = proto_wh;
        let [iw, ih] = input_wh;
        Self {
            input_wh,
            image_wh,
            tx: taps(pw, iw, size_ratio(pw, iw)),
            ty: taps(ph, ih, size_ratio(ph, ih)),
            original: ToOriginal::new(input_wh, image_wh),
        }
    }

    /// The mask at model-input size (ultralytics' `Results.masks` in this path).
    pub(crate) fn input_mask(
        &self,
        protos: &Protos<'_>,
        coefficients: &[f32],
        xyxy: [f32; 4],
    ) -> SparseMask {
        let [iw, ih] = self.input_wh;
        let xs = crop_range(xyxy[0], xyxy[2], iw);
        let ys = crop_range(xyxy[1], xyxy[3], ih);
        let stage = Stage {
            tx: &self.tx,
            ty: &self.ty,
            offset: [0, 0],
        };
        let Some([sx, sy]) = stage.source_range(&xs, &ys) else {
            return SparseMask {
                width: iw,
                height: ih,
                ..SparseMask::default()
            };
        };
        let logits = logit_window(protos, coefficients, sx, sy);
        let margin = FAST_MARGIN * logits.max_abs();
        let bits = stage.decide(
            &logits,
            xs.clone(),
            ys.clone(),
            Test::Positive,
            margin,
            &|x, y| stage.exact(x, y, &|u, v| logits.at(u, v)),
        );
        SparseMask {
            width: iw,
            height: ih,
            x0: xs.start,
            y0: ys.start,
            w: xs.len(),
            h: ys.len(),
            bits,
        }
    }

    /// `scale_masks(mask, original) > 0.5` for a mask from [`Self::input_mask`].
    pub(crate) fn original_mask(&self, m: &SparseMask) -> SparseMask {
        scale_sparse(&self.original, &m.tight(), self.image_wh)
    }
}

/// `scale_masks(mask, out) > 0.5` of a sparse 0/1 mask.
fn scale_sparse(to: &ToOriginal, m: &SparseMask, out_wh: [usize; 2]) -> SparseMask {
    let stage = to.stage();
    let xs = ToOriginal::outputs_reading(&to.tx, stage.offset[0], &(m.x0..m.x0 + m.w));
    let ys = ToOriginal::outputs_reading(&to.ty, stage.offset[1], &(m.y0..m.y0 + m.h));
    let src = m.to_window();
    let bits = stage.decide(
        &src,
        xs.clone(),
        ys.clone(),
        Test::AboveHalf,
        FAST_MARGIN,
        &|x, y| stage.exact(x, y, &|u, v| src.at(u, v)),
    );
    SparseMask {
        width: out_wh[0],
        height: out_wh[1],
        x0: xs.start,
        y0: ys.start,
        w: xs.len(),
        h: ys.len(),
        bits,
    }
}

/// Everything the `retina_masks=True` path (`process_mask_native`) shares
/// between the detections of one image.
pub(crate) struct NativePlan {
    image_wh: [usize; 2],
    factor: usize,
    /// The factor's upsampling of the prototypes (unused when the factor is 1).
    ux: Vec<Tap>,
    uy: Vec<Tap>,
    original: ToOriginal,
}

impl NativePlan {
    /// For prototypes of `proto_wh` and an original image of `image_wh`.
    pub(crate) fn new(proto_wh: [usize; 2], image_wh: [usize; 2]) -> Self {
        let factor = native_upsample_factor(proto_wh, image_wh);
        let up = proto_wh.map(|v| v * factor);
        let ratio = (1.0 / factor as f64) as f32;
        Self {
            image_wh,
            factor,
            ux: taps(proto_wh[0], up[0], ratio),
            uy: taps(proto_wh[1], up[1], ratio),
            original: ToOriginal::new(up, image_wh),
        }
    }

    /// The mask at original size for a box in original pixels.
    pub(crate) fn mask(
        &self,
        protos: &Protos<'_>,
        coefficients: &[f32],
        xyxy: [f32; 4],
    ) -> SparseMask {
        let [w, h] = self.image_wh;
        let xs = crop_range(xyxy[0], xyxy[2], w);
        let ys = crop_range(xyxy[1], xyxy[3], h);
        let empty = SparseMask {
            width: w,
            height: h,
            ..SparseMask::default()
        };
        let last = self.original.stage();
        let Some([ux, uy]) = last.source_range(&xs, &ys) else {
            return empty;
        };
        let bits = if self.factor == 1 {
            let logits = logit_window(protos, coefficients, ux, uy);
            let margin = FAST_MARGIN * logits.max_abs();
            last.decide(
                &logits,
                xs.clone(),
                ys.clone(),
                Test::Positive,
                margin,
                &|x, y| last.exact(x, y, &|u, v| logits.at(u, v)),
            )
        } else {
            let first = Stage {
                tx: &self.ux,
                ty: &self.uy,
                offset: [0, 0],
            };
            let Some([px, py]) = first.source_range(&ux, &uy) else {
                return empty;
            };
            let logits = logit_window(protos, coefficients, px, py);
            let up = first.fast(&logits, ux, uy);
            // The fast intermediate carries its own error: the margin covers both stages.
            let margin = 4.0 * FAST_MARGIN * logits.max_abs();
            last.decide(
                &up,
                xs.clone(),
                ys.clone(),
                Test::Positive,
                margin,
                &|x, y| last.exact(x, y, &|u, v| first.exact(u, v, &|p, q| logits.at(p, q))),
            )
        };
        SparseMask {
            width: w,
            height: h,
            x0: xs.start,
            y0: ys.start,
            w: xs.len(),
            h: ys.len(),
            bits,
        }
    }
}

/// Current ultralytics' `process_mask(protos, coefficients, box, (out_h, out_w), upsample=True)`
/// for one detection: logits upsampled to `out_w x out_h`, `> 0`, then
/// cropped to the box (in `out_w x out_h` pixels).
///
/// # Errors
/// The prototypes do not hold `channels x height x width` values.
pub fn process_mask_upsample(
    protos: &Protos<'_>,
    coefficients: &[f32],
    xyxy: [f32; 4],
    out_w: usize,
    out_h: usize,
) -> Result<Mask> {
    protos.validate()?;
    let plan = UpsamplePlan::new(
        [protos.width, protos.height],
        [out_w, out_h],
        [out_w, out_h],
    );
    Ok(plan.input_mask(protos, coefficients, xyxy).to_mask())
}

/// `ops.scale_masks(mask[None].float(), (h, w))[0] > 0.5`: a mask of the
/// letterboxed image on the original one (how ultralytics draws default-path
/// masks on the original image).
#[must_use]
pub fn scale_mask(mask: &Mask, out_w: usize, out_h: usize) -> Mask {
    let to = ToOriginal::new([mask.width, mask.height], [out_w, out_h]);
    let sparse = SparseMask {
        width: mask.width,
        height: mask.height,
        x0: 0,
        y0: 0,
        w: mask.width,
        h: mask.height,
        bits: mask.data.iter().map(|&v| u8::from(v != 0)).collect(),
    };
    scale_sparse(&to, &sparse.tight(), [out_w, out_h]).to_mask()
}

/// ultralytics' `process_mask_native(protos, coefficients, box, (h, w))` for
/// one detection: `box` in original-image pixels, the mask at original size.
///
/// # Errors
/// The prototypes do not hold `channels x height x width` values.
pub fn process_mask_native(
    protos: &Protos<'_>,
    coefficients: &[f32],
    xyxy: [f32; 4],
    geometry: &LetterboxGeometry,
) -> Result<Mask> {
    protos.validate()?;
    let plan = NativePlan::new([protos.width, protos.height], geometry.src);
    Ok(plan.mask(protos, coefficients, xyxy).to_mask())
}

// ---------------------------------------------------------------------------
// The older form (ultralytics before its #24272): crop the logits to the box
// at prototype resolution, then upsample and threshold. Its masks are larger
// than current ultralytics' by the bilinear smear outside the box.
// ---------------------------------------------------------------------------

/// PyTorch's source index for `align_corners=False` linear upsampling:
/// `max((dst + 0.5) * scale - 0.5, 0)` in `f32`, its floor, the next index
/// (clamped) and the weight of the next one.
#[inline]
fn source_index(dst: usize, scale: f32, in_len: usize) -> (usize, usize, f32) {
    let real = ((dst as f32 + 0.5) * scale - 0.5).max(0.0);
    let i0 = (real as usize).min(in_len - 1);
    let i1 = if i0 < in_len - 1 { i0 + 1 } else { i0 };
    (i0, i1, real - i0 as f32)
}

/// A proto-space map cropped to a box, evaluated lazily on the box (plus a
/// margin) and zero elsewhere.
struct Cropped {
    /// First column and row of the evaluated window.
    x0: usize,
    y0: usize,
    /// Window size.
    w: usize,
    h: usize,
    values: Vec<f32>,
}

impl Cropped {
    /// Evaluates `f` at the proto pixels `i` with `x1 <= i < x2` (and the same
    /// for rows); other pixels are 0.
    fn new(width: usize, height: usize, bx: [f32; 4], f: impl Fn(usize, usize) -> f32) -> Self {
        let lo = |v: f32| (v.max(0.0).ceil() as usize).min(width.max(height));
        let x0 = lo(bx[0]).min(width);
        let y0 = lo(bx[1]).min(height);
        // The first index not kept: i < x2.
        let x_end = ((bx[2].ceil()).max(0.0) as usize).min(width);
        let y_end = ((bx[3].ceil()).max(0.0) as usize).min(height);
        let (w, h) = (x_end.saturating_sub(x0), y_end.saturating_sub(y0));
        let mut values = Vec::with_capacity(w * h);
        for y in y0..y0 + h {
            for x in x0..x0 + w {
                let keep = (x as f32) >= bx[0]
                    && (x as f32) < bx[2]
                    && (y as f32) >= bx[1]
                    && (y as f32) < bx[3];
                values.push(if keep { f(x, y) } else { 0.0 });
            }
        }
        Self {
            x0,
            y0,
            w,
            h,
            values,
        }
    }

    #[inline]
    fn get(&self, x: usize, y: usize) -> f32 {
        if x < self.x0 || y < self.y0 || x >= self.x0 + self.w || y >= self.y0 + self.h {
            return 0.0;
        }
        self.values
            .get((y - self.y0) * self.w + (x - self.x0))
            .copied()
            .unwrap_or(0.0)
    }
}

/// The older ultralytics `process_mask(protos, coefficients, box, (out_h, out_w), upsample=True)`
/// for one detection (crop at prototype resolution, then upsample; current
/// ultralytics is [`process_mask_upsample`]): the box is in model-input
/// pixels (`out_w x out_h`).
#[must_use]
pub fn process_mask(
    protos: &Protos<'_>,
    coefficients: &[f32],
    xyxy: [f32; 4],
    out_w: usize,
    out_h: usize,
) -> Mask {
    let (mw, mh) = (protos.width, protos.height);
    let wr = mw as f32 / out_w as f32;
    let hr = mh as f32 / out_h as f32;
    let down = [xyxy[0] * wr, xyxy[1] * hr, xyxy[2] * wr, xyxy[3] * hr];
    let cropped = Cropped::new(mw, mh, down, |x, y| protos.logit(coefficients, x, y));
    let mut mask = Mask::new(out_w, out_h);
    if cropped.w == 0 || cropped.h == 0 {
        return mask;
    }
    upsample_into(
        &cropped,
        mw,
        mh,
        &mut mask,
        [0, 0, out_w, out_h],
        mw as f32 / out_w as f32,
        mh as f32 / out_h as f32,
        0,
        0,
    );
    mask
}

/// Bilinearly upsamples `src` (`sw x sh`, zero outside its window) into the
/// output pixels of `region` (`[x0, y0, x1, y1)`), setting `mask` where the
/// value is above 0. Output pixel `(X, Y)` samples source coordinates of
/// `X + ox`, `Y + oy` with the given scales (the offsets let callers sample
/// a crop of the source, as `scale_masks` does).
#[allow(clippy::too_many_arguments)]
fn upsample_into(
    src: &Cropped,
    sw: usize,
    sh: usize,
    mask: &mut Mask,
    region: [usize; 4],
    sx: f32,
    sy: f32,
    ox: usize,
    oy: usize,
) {
    // Only output pixels whose source neighbourhood touches the window can
    // be non-zero: a conservative range, one pixel wider on each side.
    let first = |lo: usize, scale: f32| -> usize {
        let real = (lo as f32 - 1.0 + 0.5) / scale - 0.5;
        (real.floor().max(0.0) as usize).saturating_sub(1)
    };
    let last = |hi: usize, scale: f32| -> usize {
        ((hi as f32 + 0.5) / scale + 0.5).ceil().max(0.0) as usize + 1
    };
    let x_start = first(src.x0.saturating_sub(ox), sx).max(region[0]);
    let y_start = first(src.y0.saturating_sub(oy), sy).max(region[1]);
    let x_end = last((src.x0 + src.w).saturating_sub(ox), sx)
        .min(region[2])
        .min(mask.width);
    let y_end = last((src.y0 + src.h).saturating_sub(oy), sy)
        .min(region[3])
        .min(mask.height);
    let src_w = sw - ox;
    let src_h = sh - oy;
    for y in y_start..y_end {
        let (y0, y1, ly) = source_index(y, sy, src_h);
        let (y0, y1) = (y0 + oy, y1 + oy);
        for x in x_start..x_end {
            let (x0, x1, lx) = source_index(x, sx, src_w);
            let (x0, x1) = (x0 + ox, x1 + ox);
            let (h0, h1) = (1.0 - ly, ly);
            let (w0, w1) = (1.0 - lx, lx);
            let v = h0 * (w0 * src.get(x0, y0) + w1 * src.get(x1, y0))
                + h1 * (w0 * src.get(x0, y1) + w1 * src.get(x1, y1));
            if v > 0.0 {
                mask.set(x, y, true);
            }
        }
    }
}

/// The dense reference of [`process_mask`]: every tensor computed in full,
/// as ultralytics does (for tests).
#[must_use]
pub fn process_mask_dense(
    protos: &Protos<'_>,
    coefficients: &[f32],
    xyxy: [f32; 4],
    out_w: usize,
    out_h: usize,
) -> Mask {
    let (mw, mh) = (protos.width, protos.height);
    let wr = mw as f32 / out_w as f32;
    let hr = mh as f32 / out_h as f32;
    let b = [xyxy[0] * wr, xyxy[1] * hr, xyxy[2] * wr, xyxy[3] * hr];
    let mut m = vec![0f32; mw * mh];
    for y in 0..mh {
        for x in 0..mw {
            let keep =
                (x as f32) >= b[0] && (x as f32) < b[2] && (y as f32) >= b[1] && (y as f32) < b[3];
            if let Some(v) = m.get_mut(y * mw + x) {
                *v = if keep {
                    protos.logit(coefficients, x, y)
                } else {
                    0.0
                };
            }
        }
    }
    let at = |x: usize, y: usize| m.get(y * mw + x).copied().unwrap_or(0.0);
    let (sx, sy) = (mw as f32 / out_w as f32, mh as f32 / out_h as f32);
    let mut out = Mask::new(out_w, out_h);
    for y in 0..out_h {
        let (y0, y1, ly) = source_index(y, sy, mh);
        for x in 0..out_w {
            let (x0, x1, lx) = source_index(x, sx, mw);
            let v = (1.0 - ly) * ((1.0 - lx) * at(x0, y0) + lx * at(x1, y0))
                + ly * ((1.0 - lx) * at(x0, y1) + lx * at(x1, y1));
            out.set(x, y, v > 0.0);
        }
    }
    out
}
