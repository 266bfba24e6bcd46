//! `ImageToTensorCalculator` (keep_aspect_ratio, float range [0, 1]): the ROI
//! is letterboxed to the tensor's aspect ratio (`PadRoi`) and its rotated
//! rectangle is sampled bilinearly into an NHWC RGB `f32` tensor.

use crate::error::{Error, Result};
use crate::view::{ImageView, PixelFormat};

use super::Roi;

/// How taps outside the image are read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Border {
    /// The nearest edge pixel (`cv2.BORDER_REPLICATE`; the pose and hand
    /// landmark graphs, whose `ImageToTensor` leaves `border_mode` unset).
    Replicate,
    /// Black (`cv2.BORDER_CONSTANT` 0; the palm and pose detection graphs set
    /// `BORDER_ZERO`).
    Zero,
}

/// The letterbox added by `PadRoi`, as fractions of the tensor (MediaPipe's
/// `LETTERBOX_PADDING`).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct LetterboxPadding {
    /// Left.
    pub left: f64,
    /// Top.
    pub top: f64,
    /// Right.
    pub right: f64,
    /// Bottom.
    pub bottom: f64,
}

/// Where a model input came from: the ROI it was cut from and the letterbox
/// inside it. The decoders need both.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TensorRoi {
    /// The ROI as given (before `PadRoi`).
    pub roi: Roi,
    /// The letterbox `PadRoi` added.
    pub padding: LetterboxPadding,
}

/// `PadRoi` (keep_aspect_ratio): the ROI size in pixels enlarged to the
/// tensor's aspect ratio, and the letterbox that adds.
#[must_use]
pub fn pad_roi(
    roi_w_px: f64,
    roi_h_px: f64,
    tensor_w: usize,
    tensor_h: usize,
) -> ([f64; 2], LetterboxPadding) {
    let tensor_ar = tensor_h as f64 / tensor_w as f64;
    let roi_ar = roi_h_px / roi_w_px;
    if tensor_ar > roi_ar {
        let v = (1.0 - roi_ar / tensor_ar) / 2.0;
        (
            [roi_w_px, roi_w_px * tensor_ar],
            LetterboxPadding {
                left: 0.0,
                top: v,
                right: 0.0,
                bottom: v,
            },
        )
    } else {
        let h = (1.0 - tensor_ar / roi_ar) / 2.0;
        (
            [roi_h_px / tensor_ar, roi_h_px],
            LetterboxPadding {
                left: h,
                top: 0.0,
                right: h,
                bottom: 0.0,
            },
        )
    }
}

/// Bytes to [0, 1] (mp_reference: `r * ((hi - lo) / 255.0) + lo`, lo = 0).
const SCALE: f64 = 1.0 / 255.0;

/// Source positions beyond this many pixels from the image are refused: the
/// integer tap indices must be exact (and such a ROI sees nothing anyway).
const MAX_REACH_PX: f64 = 1e9;

/// `x + 1.5 * 2^52` rounds `x` to an integer (ties to even) held in the low
/// mantissa bits, exact for `|x| < 2^31`; no saturating float-to-int cast.
const MAGIC: f64 = 6_755_399_441_055_744.0;

/// `floor(x)` and `x - floor(x)` for `|x| <= MAX_REACH_PX`, as mp_reference
/// computes them (bit-equal to `x.floor()`, without the libm call baseline
/// x86-64 makes, and branch-free).
#[inline(always)]
fn floor_frac(x: f64) -> (f64, f64) {
    let rf = (x + MAGIC) - MAGIC;
    // Rounded up: floor is one less (exact, both are integers).
    let floor = if rf > x { rf - 1.0 } else { rf };
    (floor, x - floor)
}

/// [`floor_frac`] with the floor as an integer.
#[inline(always)]
fn split(x: f64) -> (i32, f64) {
    let (floor, f) = floor_frac(x);
    ((floor + MAGIC).to_bits() as u32 as i32, f)
}

/// For `x >= 0` (and `x <= MAX_REACH_PX`): `r = round(x - 0.5)` (ties to
/// even) and `x - r`, two operations cheaper than [`floor_frac`]. `x - 0.5`
/// is exact there, so `r` is `floor(x)`, except for an odd integer `x`,
/// where it is `x - 1` with weight 1: the tensor is the same, the other tap
/// has weight exactly 0 either way and adds exactly +0. (A negative `x`
/// must take [`floor_frac`]: `x - 0.5` may round there.)
#[inline(always)]
fn round_frac(x: f64) -> (f64, f64) {
    let r = ((x - 0.5) + MAGIC) - MAGIC;
    (r, x - r)
}

/// A byte as `f64` through the table (a load instead of a conversion).
#[inline(always)]
fn byte(lut: &[f64; 256], v: u8) -> f64 {
    // Never out of range: a u8 indexes 256 entries.
    lut.get(usize::from(v)).copied().unwrap_or(0.0)
}

/// Two lanes: the same value of two neighbouring output pixels.
type F2 = [f64; 2];

#[inline(always)]
fn mul(a: F2, b: F2) -> F2 {
    let ([a0, a1], [b0, b1]) = (a, b);
    [a0 * b0, a1 * b1]
}

#[inline(always)]
fn add(a: F2, b: F2) -> F2 {
    let ([a0, a1], [b0, b1]) = (a, b);
    [a0 + b0, a1 + b1]
}

/// The bilinear value in mp_reference's order of operations, `(1 - fy)
/// ((1 - fx) p00 + fx p10) + fy ((1 - fx) p01 + fx p11)`, times `1 / 255`,
/// rounded to `f32` once; `w` is `[1 - fx, fx, 1 - fy, fy]`. Plain `f64`
/// products and sums (never fused), so the order fixes every bit.
#[inline(always)]
fn lerp(w: [F2; 4], p00: F2, p10: F2, p01: F2, p11: F2) -> [f32; 2] {
    let [gx, fx, gy, fy] = w;
    let top = add(mul(gx, p00), mul(fx, p10));
    let bottom = add(mul(gx, p01), mul(fx, p11));
    let [r0, r1] = mul(add(mul(gy, top), mul(fy, bottom)), [SCALE; 2]);
    [r0 as f32, r1 as f32]
}

/// The four taps of one output pixel (memory channel order): two
/// neighbouring pixels of the upper row and two of the lower row.
type Taps<'a, T> = (&'a [T; 6], &'a [T; 6]);

/// Two output pixels (RGB) from their taps: lane 0 is `a`, lane 1 is `b`.
#[inline(always)]
fn blend_pair<T: Copy, const BGR: bool>(
    value: impl Fn(T) -> f64,
    a: Taps<'_, T>,
    b: Taps<'_, T>,
    w: [F2; 4],
) -> [f32; 6] {
    let (&[a0, a1, a2, a3, a4, a5], &[a6, a7, a8, a9, a10, a11]) = a;
    let (&[b0, b1, b2, b3, b4, b5], &[b6, b7, b8, b9, b10, b11]) = b;
    let l = |x: T, y: T| [value(x), value(y)];
    let [c0, d0] = lerp(w, l(a0, b0), l(a3, b3), l(a6, b6), l(a9, b9));
    let [c1, d1] = lerp(w, l(a1, b1), l(a4, b4), l(a7, b7), l(a10, b10));
    let [c2, d2] = lerp(w, l(a2, b2), l(a5, b5), l(a8, b8), l(a11, b11));
    if BGR {
        [c2, c1, c0, d2, d1, d0]
    } else {
        [c0, c1, c2, d0, d1, d2]
    }
}

/// Bytes 0 to 5 of the 8 at the start of `s`.
#[inline(always)]
fn six(s: &[u8]) -> Option<[u8; 6]> {
    let [a, b, c, d, e, f, _, _] = u64::from_le_bytes(*s.first_chunk()?).to_le_bytes();
    Some([a, b, c, d, e, f])
}

/// A cached source sample: a byte (read through the table) or its `f64`.
trait Sample: Copy + Default {
    /// The values read past a tap row's start (at least 6).
    const SPAN: usize;

    /// Two output pixels (RGB) whose taps start at value offsets `oa` and
    /// `ob` of `data` (`stride` values a row); the caller clamps the offsets
    /// to `data.len() - span`, `span = stride + SPAN`, so that no bounds
    /// check remains.
    fn blend<const BGR: bool>(
        data: &[Self],
        stride_span: (usize, usize),
        lut: &[f64; 256],
        oa: usize,
        ob: usize,
        w: [F2; 4],
    ) -> Option<[f32; 6]>;
}

impl Sample for u8 {
    const SPAN: usize = 8;

    #[inline(always)]
    fn blend<const BGR: bool>(
        data: &[u8],
        (stride, span): (usize, usize),
        lut: &[f64; 256],
        oa: usize,
        ob: usize,
        w: [F2; 4],
    ) -> Option<[f32; 6]> {
        // One 8-byte load a row rather than six byte loads.
        let taps = |o: usize| -> Option<([u8; 6], [u8; 6])> {
            let t = data.get(o..o + span)?;
            Some((six(t)?, six(t.get(stride..)?)?))
        };
        let ((at, ab), (bt, bb)) = (taps(oa)?, taps(ob)?);
        Some(blend_pair::<u8, BGR>(
            |v| byte(lut, v),
            (&at, &ab),
            (&bt, &bb),
            w,
        ))
    }
}

impl Sample for f64 {
    const SPAN: usize = 6;

    #[inline(always)]
    fn blend<const BGR: bool>(
        data: &[f64],
        (_, span): (usize, usize),
        _: &[f64; 256],
        oa: usize,
        ob: usize,
        w: [F2; 4],
    ) -> Option<[f32; 6]> {
        let taps = |o: usize| -> Option<Taps<'_, f64>> {
            let t = data.get(o..o + span)?;
            Some((t.first_chunk()?, t.last_chunk()?))
        };
        Some(blend_pair::<f64, BGR>(|v| v, taps(oa)?, taps(ob)?, w))
    }
}

/// One bilinear axis of a tap pair: the two (clamped) indices and whether
/// each index was inside the image.
#[derive(Clone, Copy)]
struct Axis {
    a: usize,
    b: usize,
    a_in: bool,
    b_in: bool,
}

impl Axis {
    fn new(i0: i64, max: i64) -> Self {
        Self {
            a: i0.clamp(0, max) as usize,
            b: (i0 + 1).clamp(0, max) as usize,
            a_in: (0..=max).contains(&i0),
            b_in: (0..=max).contains(&(i0 + 1)),
        }
    }
}

/// The image as the border reads it, and the slow path: one tap at a time.
struct Source<'a> {
    rows: &'a [&'a [u8]],
    lut: &'a [f64; 256],
    max_x: i64,
    max_y: i64,
    zero: bool,
    bgr: bool,
}

impl Source<'_> {
    /// The pixel at `(x, y)` (memory channel order): the nearest edge pixel
    /// (replicate) or black (zero) outside.
    fn at(&self, x: i64, y: i64) -> [u8; 3] {
        let inside = (0..=self.max_x).contains(&x) && (0..=self.max_y).contains(&y);
        let row = self
            .rows
            .get(y.clamp(0, self.max_y) as usize)
            .copied()
            .unwrap_or(&[]);
        let x = x.clamp(0, self.max_x) as usize;
        match row.get(x * 3..x * 3 + 3) {
            Some(&[a, b, c]) if inside || !self.zero => [a, b, c],
            _ => [0; 3],
        }
    }

    /// The output pixel (RGB) at source position `(x, y)`, exactly as
    /// mp_reference: [`floor_frac`] and the four taps read one by one.
    #[cold]
    #[inline(never)]
    fn sample(&self, x: f64, y: f64, out: &mut [f32]) {
        let ((x0, fx), (y0, fy)) = (split(x), split(y));
        let (x0, y0) = (i64::from(x0), i64::from(y0));
        let p = [
            self.at(x0, y0),
            self.at(x0 + 1, y0),
            self.at(x0, y0 + 1),
            self.at(x0 + 1, y0 + 1),
        ];
        let w = [[1.0 - fx; 2], [fx; 2], [1.0 - fy; 2], [fy; 2]];
        let m: [f32; 3] = std::array::from_fn(|k| {
            let [t00, t10, t01, t11] =
                p.map(|q| [byte(self.lut, q.get(k).copied().unwrap_or(0)); 2]);
            lerp(w, t00, t10, t01, t11)[0]
        });
        if let ([o0, o1, o2, ..], [m0, m1, m2]) = (out, m) {
            [*o0, *o1, *o2] = if self.bgr { [m2, m1, m0] } else { [m0, m1, m2] };
        }
    }
}

/// The rectangle of the source (the image and its border) that a rotated
/// ROI's taps read, three values a pixel (memory channel order), the
/// border's values filled in, so that no tap needs a check.
struct Cache<T> {
    /// The rows, then 8 values of padding (for [`Sample::blend`]).
    data: Vec<T>,
    /// Source column and row of the first pixel.
    x0: f64,
    y0: f64,
    /// Values per row.
    stride: usize,
}

impl<T: Sample> Cache<T> {
    /// Columns `x0 .. x0 + w`, rows `y0 .. y0 + h` of the source.
    fn new(src: &Source<'_>, x0: i64, y0: i64, w: usize, h: usize, conv: impl Fn(u8) -> T) -> Self {
        let mut data = Vec::with_capacity(w * h * 3 + 8);
        // The columns inside the image, and how many lie left and right.
        let in0 = x0.clamp(0, src.max_x + 1);
        let left = (in0 - x0).clamp(0, w as i64) as usize;
        let inner = ((x0 + w as i64).clamp(0, src.max_x + 1) - in0).max(0) as usize;
        let right = w.saturating_sub(left + inner);
        for y in y0..y0 + h as i64 {
            if src.zero && !(0..=src.max_y).contains(&y) {
                data.resize(data.len() + w * 3, T::default());
                continue;
            }
            let edge = |x: i64| if src.zero { [0; 3] } else { src.at(x, y) }.map(&conv);
            let (first, last) = (edge(0), edge(src.max_x));
            for _ in 0..left {
                data.extend_from_slice(&first);
            }
            let row = src
                .rows
                .get(y.clamp(0, src.max_y) as usize)
                .copied()
                .unwrap_or(&[]);
            let span = row
                .get(in0 as usize * 3..(in0 as usize + inner) * 3)
                .unwrap_or(&[]);
            data.extend(span.iter().map(|&v| conv(v)));
            for _ in 0..right {
                data.extend_from_slice(&last);
            }
        }
        data.resize(data.len() + 8, T::default());
        Self {
            data,
            x0: x0 as f64,
            y0: y0 as f64,
            stride: w * 3,
        }
    }
}

/// The cache offsets and the weights `fx`, `fy` of one output row of a
/// rotated ROI, per pixel.
struct Lanes {
    off: Vec<u32>,
    fx: Vec<f64>,
    fy: Vec<f64>,
}

impl Lanes {
    fn new(n: usize) -> Self {
        Self {
            off: vec![0; n],
            fx: vec![0.0; n],
            fy: vec![0.0; n],
        }
    }

    /// The offsets and weights at the positions `ax - sv`, `ay + cv` (by
    /// [`round_frac`]: they hold where both are >= 0). A loop of its own, so
    /// that it vectorises.
    #[inline(never)]
    fn fill<T>(&mut self, cache: &Cache<T>, ax: &[f64], ay: &[f64], sv: f64, cv: f64) {
        let stride = cache.stride as f64;
        let lanes = self
            .off
            .iter_mut()
            .zip(self.fx.iter_mut().zip(self.fy.iter_mut()))
            .zip(ax.iter().zip(ay));
        for ((o, (fx, fy)), (&ax, &ay)) in lanes {
            let ((xr, xf), (yr, yf)) = (round_frac(ax - sv), round_frac(ay + cv));
            // An exact integer, below 2^31 within the cache.
            let o_f = (yr - cache.y0) * stride + (xr - cache.x0) * 3.0 + MAGIC;
            *o = o_f.to_bits() as u32;
            (*fx, *fy) = (xf, yf);
        }
    }
}

/// The run `lo .. hi` of columns whose positions `ax - sv` and `ay + cv` are
/// both >= 0. Each is monotonic in the column (a sum and product of
/// monotonic terms, rounded), so the columns where it is >= 0 are a prefix
/// or a suffix, found by bisection.
fn nonnegative(ax: &[f64], ay: &[f64], sv: f64, cv: f64) -> (usize, usize) {
    let run = |ok: &dyn Fn(usize) -> bool, n: usize| -> (usize, usize) {
        // The first column where `ok(j) != want`.
        let boundary = |want: bool| {
            let (mut lo, mut hi) = (0, n);
            while lo < hi {
                let mid = lo + (hi - lo) / 2;
                if ok(mid) == want {
                    lo = mid + 1;
                } else {
                    hi = mid;
                }
            }
            lo
        };
        match (n > 0 && ok(0), n > 0 && ok(n - 1)) {
            (true, true) => (0, n),
            (false, false) => (0, 0),
            (true, false) => (0, boundary(true)),
            (false, true) => (boundary(false), n),
        }
    };
    let at = |a: &[f64], j: usize| a.get(j).copied().unwrap_or(-1.0);
    let (xl, xh) = run(&|j| at(ax, j) - sv >= 0.0, ax.len());
    let (yl, yh) = run(&|j| at(ay, j) + cv >= 0.0, ay.len());
    let lo = xl.max(yl);
    (lo, xh.min(yh).max(lo))
}

/// Pixels `j` and `j + 1` of a row by [`Source::sample`].
#[cold]
#[inline(never)]
fn slow_pair(src: &Source<'_>, x: [f64; 2], y: [f64; 2], px: &mut [f32; 6]) {
    let (a, b) = px.split_at_mut(3);
    src.sample(x[0], y[0], a);
    src.sample(x[1], y[1], b);
}

/// Samples a rotated ROI into `out` through `cache`, two pixels at a time:
/// `ax`, `ay` the column terms of the positions, `row_terms` the row terms.
fn rotated<T: Sample, const BGR: bool>(
    src: &Source<'_>,
    cache: &Cache<T>,
    ax: &[f64],
    ay: &[f64],
    row_terms: impl Fn(usize) -> (f64, f64),
    out: &mut [f32],
) {
    let n = ax.len();
    let mut l = Lanes::new(n);
    let stride = cache.stride;
    // The largest offset whose taps lie in the cache. Clamping to it costs
    // less than a bounds check; the bounding box makes it a no-op.
    let span = stride + T::SPAN;
    let Some(last) = cache.data.len().checked_sub(span) else {
        return;
    };
    let at = |a: &[f64], j: usize| a.get(j).copied().unwrap_or(0.0);
    for (i, row_out) in out.chunks_exact_mut(n * 3).enumerate() {
        let (sv, cv) = row_terms(i);
        l.fill(cache, ax, ay, sv, cv);
        let (lo, hi) = nonnegative(ax, ay, sv, cv);
        let fast = lo.div_ceil(2)..hi / 2;
        let (pairs, rest) = row_out.as_chunks_mut::<6>();
        let lanes = l
            .off
            .chunks_exact(2)
            .zip(l.fx.chunks_exact(2).zip(l.fy.chunks_exact(2)));
        for (j, (px, (o, (fx, fy)))) in pairs.iter_mut().zip(lanes).enumerate() {
            if let ([oa, ob], &[fx0, fx1], &[fy0, fy1], true) = (o, fx, fy, fast.contains(&j)) {
                let (oa, ob) = ((*oa as usize).min(last), (*ob as usize).min(last));
                let w = [
                    [1.0 - fx0, 1.0 - fx1],
                    [fx0, fx1],
                    [1.0 - fy0, 1.0 - fy1],
                    [fy0, fy1],
                ];
                if let Some(m) = T::blend::<BGR>(&cache.data, (stride, span), src.lut, oa, ob, w) {
                    *px = m;
                    continue;
                }
            }
            let (k0, k1) = (2 * j, 2 * j + 1);
            let x = [at(ax, k0) - sv, at(ax, k1) - sv];
            slow_pair(src, x, [at(ay, k0) + cv, at(ay, k1) + cv], px);
        }
        // An odd width: the last pixel alone.
        if !rest.is_empty() {
            src.sample(at(ax, n - 1) - sv, at(ay, n - 1) + cv, rest);
        }
    }
}

/// Samples an upright ROI into `out`: `ax` the column positions, `ys` the
/// row positions (rounded like mp_reference's: its `sin(0)` terms are +-0,
/// which change neither).
fn upright<const BGR: bool>(
    src: &Source<'_>,
    ax: &[f64],
    ys: impl Iterator<Item = f64>,
    out: &mut [f32],
) {
    let n = ax.len();
    let cols: Vec<(i32, f64)> = ax.iter().map(|&x| split(x)).collect();
    // The columns the taps read; rows are copied with their border filled
    // in when these reach beyond the image, else read in place.
    let (x_lo, x_hi) = cols
        .iter()
        .fold((i64::MAX, i64::MIN), |(lo, hi), &(x0, _)| {
            (lo.min(i64::from(x0)), hi.max(i64::from(x0) + 1))
        });
    // (Not for a ROI far wider than image and tensor: its edge columns take
    // the slow path.)
    let pad = (x_lo < 0 || x_hi > src.max_x) && x_hi - x_lo < 4 * (n as i64 + src.max_x) + 64;
    let (base, width) = if pad {
        (x_lo, (x_hi - x_lo + 1) as usize)
    } else {
        (0, src.max_x as usize + 1)
    };
    // A padded copy ends in 8 bytes of padding.
    let row_len = width * 3 + if pad { 8 } else { 0 };
    // Byte offsets of the upper left taps; `u32::MAX` for a column left of
    // an unpadded row.
    let off: Vec<u32> = cols
        .iter()
        .map(|&(x0, _)| u32::try_from((i64::from(x0) - base) * 3).unwrap_or(u32::MAX))
        .collect();
    let gx: Vec<f64> = cols.iter().map(|&(_, f)| 1.0 - f).collect();
    let fx: Vec<f64> = cols.iter().map(|&(_, f)| f).collect();
    // The columns whose taps can be read 8 bytes at a time: all of them in
    // a padded row, else one run (x is monotonic in the column). Whole pairs
    // of them take the fast path.
    let fast_col = |j: &usize| {
        off.get(*j)
            .is_some_and(|&o| (o as usize).saturating_add(8) <= row_len)
    };
    let c_lo = (0..n).find(fast_col).unwrap_or(n);
    let c_hi = (c_lo..n).find(|j| !fast_col(j)).unwrap_or(n);
    let fast = c_lo.div_ceil(2)..c_hi / 2;
    let zeros = vec![0u8; row_len];
    // Padded copies of the last two source rows read: (row, copy).
    let mut copies: [Option<(usize, Vec<u8>)>; 2] = [None, None];
    let mut oldest = 0;
    // The horizontal blend of one clamped row (replicate's rows above and
    // below the image), kept for the rows that read it twice.
    let mut same: Option<(usize, Vec<f64>)> = None;
    for (row_out, y) in out.chunks_exact_mut(n * 3).zip(ys) {
        let (y0, fy) = split(y);
        let ya = Axis::new(i64::from(y0), src.max_y);
        if src.zero && !ya.a_in && !ya.b_in {
            // A letterbox row: every tap reads zero.
            row_out.fill(0.0);
            continue;
        }
        if !src.zero && ya.a == ya.b {
            // Both tap rows are the same clamped row: blend it horizontally
            // once (the same products and sums as `lerp`'s `top`).
            let h = match &same {
                Some((r, h)) if *r == ya.a => h,
                _ => {
                    let mut h = vec![0.0; n * 3];
                    for (hj, &(x0, f)) in h.chunks_exact_mut(3).zip(&cols) {
                        let (x0, g) = (i64::from(x0), 1.0 - f);
                        let (p, q) = (src.at(x0, i64::from(y0)), src.at(x0 + 1, i64::from(y0)));
                        for ((h, &p), &q) in hj.iter_mut().zip(&p).zip(&q) {
                            *h = g * byte(src.lut, p) + f * byte(src.lut, q);
                        }
                    }
                    &same.insert((ya.a, h)).1
                }
            };
            let gy = 1.0 - fy;
            if BGR {
                for (o, h) in row_out.chunks_exact_mut(3).zip(h.chunks_exact(3)) {
                    for (o, &h) in o.iter_mut().rev().zip(h) {
                        *o = ((gy * h + fy * h) * SCALE) as f32;
                    }
                }
            } else {
                for (o, &h) in row_out.iter_mut().zip(h) {
                    *o = ((gy * h + fy * h) * SCALE) as f32;
                }
            }
            continue;
        }
        // The two tap rows (clamped, what replicate reads; or black) as
        // slices of `row_len` bytes.
        if pad {
            for (r, inside) in [(ya.a, ya.a_in), (ya.b, ya.b_in)] {
                if (inside || !src.zero) && !copies.iter().flatten().any(|(k, _)| *k == r) {
                    let c = Cache::<u8>::new(src, base, r as i64, width, 1, |v| v);
                    if let Some(slot) = copies.get_mut(oldest) {
                        *slot = Some((r, c.data));
                    }
                    oldest = 1 - oldest;
                }
            }
        }
        let row = |y: usize, inside: bool| -> &[u8] {
            if src.zero && !inside {
                return &zeros;
            }
            let r = if pad {
                copies
                    .iter()
                    .flatten()
                    .find(|(k, _)| *k == y)
                    .map(|(_, d)| d.as_slice())
            } else {
                src.rows.get(y).copied()
            };
            r.and_then(|r| r.get(..row_len)).unwrap_or(&zeros)
        };
        let (r0, r1) = (row(ya.a, ya.a_in), row(ya.b, ya.b_in));
        let cols = Columns {
            ax,
            off: &off,
            gx: &gx,
            fx: &fx,
            fast: fast.clone(),
        };
        upright_row::<BGR>(src, (r0, r1), &cols, y, fy, row_out);
    }
}

/// The columns of an upright ROI: positions, offsets into a (padded) row,
/// weights, and the pairs that take the fast path.
struct Columns<'a> {
    ax: &'a [f64],
    off: &'a [u32],
    gx: &'a [f64],
    fx: &'a [f64],
    fast: std::ops::Range<usize>,
}

/// One output row of an upright ROI from its two tap rows (`y` its
/// position, `fy` its weight).
#[inline(never)]
fn upright_row<const BGR: bool>(
    src: &Source<'_>,
    (r0, r1): (&[u8], &[u8]),
    c: &Columns<'_>,
    y: f64,
    fy: f64,
    out: &mut [f32],
) {
    let Some(r1) = r1.get(..r0.len()) else {
        return;
    };
    let last = r0.len().saturating_sub(8);
    let (gy, fy) = ([1.0 - fy; 2], [fy; 2]);
    let (pairs, rest) = out.as_chunks_mut::<6>();
    let lanes = c
        .off
        .chunks_exact(2)
        .zip(c.gx.chunks_exact(2).zip(c.fx.chunks_exact(2)));
    for (j, (px, (o, (gx, fx)))) in pairs.iter_mut().zip(lanes).enumerate() {
        if let ([oa, ob], &[gx0, gx1], &[fx0, fx1], true) = (o, gx, fx, c.fast.contains(&j)) {
            let taps = |o: u32| -> Option<([u8; 6], [u8; 6])> {
                let o = (o as usize).min(last);
                Some((six(r0.get(o..o + 8)?)?, six(r1.get(o..o + 8)?)?))
            };
            if let (Some((at, ab)), Some((bt, bb))) = (taps(*oa), taps(*ob)) {
                let w = [[gx0, gx1], [fx0, fx1], gy, fy];
                let (a, b) = ((&at, &ab), (&bt, &bb));
                *px = blend_pair::<u8, BGR>(|v| byte(src.lut, v), a, b, w);
                continue;
            }
        }
        let at = |k: usize| c.ax.get(k).copied().unwrap_or(0.0);
        slow_pair(src, [at(2 * j), at(2 * j + 1)], [y; 2], px);
    }
    if let (false, Some(&x)) = (rest.is_empty(), c.ax.last()) {
        src.sample(x, y, rest);
    }
}

/// Samples `roi` of `image` into `out`, a `[tensor_h, tensor_w, 3]` RGB `f32`
/// tensor in [0, 1] (one batch item, NHWC), as MediaPipe's CPU
/// `ImageToTensorCalculator` does with `keep_aspect_ratio`:
///
/// * the ROI (pixels: centre `x_center * width`, ...) is enlarged by
///   [`pad_roi`];
/// * its corners map onto the tensor's corners (OpenCV
///   `getPerspectiveTransform` + `warpPerspective`): tensor pixel (row `i`,
///   column `j`) reads the image at the pixel-index position
///   `x = cx + cos(r) u w - sin(r) v h`, `y = cy + sin(r) u w + cos(r) v h`
///   with `u = j / tensor_w - 0.5`, `v = i / tensor_h - 0.5`;
/// * bilinear between the four taps around `(x, y)`, `border` outside the
///   image, in `f64`, times `1 / 255`, rounded to `f32` once.
///
/// The tensor is bit-identical to mp_reference's `image_to_tensor`. Returns
/// the letterbox padding, which the decoders need.
///
/// # Errors
/// An invalid ROI (or one reaching more than 1e9 pixels away), an empty
/// tensor size, or `out` not `tensor_w * tensor_h * 3` long.
pub fn image_to_tensor(
    image: &ImageView<'_>,
    roi: &Roi,
    tensor_w: usize,
    tensor_h: usize,
    border: Border,
    out: &mut [f32],
) -> Result<LetterboxPadding> {
    roi.validate()?;
    if tensor_w == 0 || tensor_h == 0 {
        return Err(Error::Parameter {
            name: "tensor size",
            value: format!("{tensor_w} x {tensor_h}"),
            why: "must not be empty",
        });
    }
    let need = tensor_w * tensor_h * 3;
    if out.len() != need {
        return Err(Error::Buffer {
            what: "model input tensor",
            message: format!(
                "{} values, but [{tensor_h}, {tensor_w}, 3] needs {need}",
                out.len()
            ),
        });
    }
    let (iw, ih) = (image.width(), image.height());
    let [cx, cy] = roi.center_px(iw, ih);
    let [rw, rh] = roi.size_px(iw, ih);
    let ([w, h], padding) = pad_roi(rw, rh, tensor_w, tensor_h);
    let reach = cx.abs().max(cy.abs()) + w.abs().max(h.abs());
    if reach.is_nan() || reach > MAX_REACH_PX {
        return Err(Error::Parameter {
            name: "roi",
            value: format!("{roi:?}"),
            why: "reaches more than 1e9 pixels away from the image",
        });
    }
    let (c, s) = (roi.rotation_rad.cos(), roi.rotation_rad.sin());
    // The same products and sums, in the same order, as mp_reference's numpy
    // broadcasting (`cx + c * U * w - s * V * h`), so the tensor is
    // bit-identical: per column `cx + c u w` and `cy + s u w`, per row
    // `s v h` and `c v h`.
    let (ax, ay): (Vec<f64>, Vec<f64>) = (0..tensor_w)
        .map(|j| {
            let u = j as f64 / tensor_w as f64 - 0.5;
            (cx + c * u * w, cy + s * u * w)
        })
        .unzip();
    let row_terms = |i: usize| {
        let v = i as f64 / tensor_h as f64 - 0.5;
        (s * v * h, c * v * h)
    };
    let rows: Vec<&[u8]> = (0..ih).map(|y| image.row(y)).collect();
    let lut: [f64; 256] = std::array::from_fn(|v| v as f64);
    let bgr = image.format() == PixelFormat::Bgr8;
    let src = Source {
        rows: &rows,
        lut: &lut,
        max_x: iw as i64 - 1,
        max_y: ih as i64 - 1,
        zero: border == Border::Zero,
        bgr,
    };
    if roi.rotation_rad == 0.0 {
        let ys = (0..tensor_h).map(|i| cy + row_terms(i).1);
        if bgr {
            upright::<true>(&src, &ax, ys, out);
        } else {
            upright::<false>(&src, &ax, ys, out);
        }
        return Ok(padding);
    }
    // The taps' bounding box: the positions are monotonic in the row and in
    // the column, so their extremes are at the corners (plus margin for
    // `round_frac`'s `x - 1` and the second tap).
    let (mut x_lo, mut x_hi, mut y_lo, mut y_hi) = (i64::MAX, i64::MIN, i64::MAX, i64::MIN);
    for j in [0, tensor_w - 1] {
        let (a, b) = (
            ax.get(j).copied().unwrap_or(0.0),
            ay.get(j).copied().unwrap_or(0.0),
        );
        for i in [0, tensor_h - 1] {
            let (sv, cv) = row_terms(i);
            let (x, y) = (i64::from(split(a - sv).0), i64::from(split(b + cv).0));
            (x_lo, x_hi, y_lo, y_hi) = (x_lo.min(x), x_hi.max(x), y_lo.min(y), y_hi.max(y));
        }
    }
    let (bw, bh) = ((x_hi - x_lo + 4) as usize, (y_hi - y_lo + 4) as usize);
    let (bx, by) = (x_lo - 1, y_lo - 1);
    let (area, pixels) = (bw.saturating_mul(bh), tensor_w * tensor_h);
    if area > pixels * 8 + 4096 {
        // Far more source than tensor (or a ROI far outside the image): no
        // cache, every pixel the slow path.
        for (i, row_out) in out.chunks_exact_mut(tensor_w * 3).enumerate() {
            let (sv, cv) = row_terms(i);
            for ((&ax, &ay), px) in ax.iter().zip(&ay).zip(row_out.chunks_exact_mut(3)) {
                src.sample(ax - sv, ay + cv, px);
            }
        }
    } else if area <= pixels {
        // Upsampling (hands): each source value serves several pixels, so it
        // is converted once.
        let cache = Cache::<f64>::new(&src, bx, by, bw, bh, |v| byte(&lut, v));
        if bgr {
            rotated::<f64, true>(&src, &cache, &ax, &ay, row_terms, out);
        } else {
            rotated::<f64, false>(&src, &cache, &ax, &ay, row_terms, out);
        }
    } else {
        let cache = Cache::<u8>::new(&src, bx, by, bw, bh, |v| v);
        if bgr {
            rotated::<u8, true>(&src, &cache, &ax, &ay, row_terms, out);
        } else {
            rotated::<u8, false>(&src, &cache, &ax, &ay, row_terms, out);
        }
    }
    Ok(padding)
}
