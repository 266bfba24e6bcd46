//! ultralytics' letterbox: scale to fit, centre, pad with 114, exactly as
//! `ultralytics.data.augment.LetterBox` does with OpenCV's `cv2.resize`
//! (`INTER_LINEAR`) and `cv2.copyMakeBorder`, and the inverse mapping its
//! predictors use (`ops.scale_boxes`, `ops.scale_coords`).
//!
//! The resize reproduces OpenCV's 8-bit arithmetic bit for bit (checked
//! against `cv2.resize` 5.1 by the fixtures in `tests/data/ultralytics`):
//! source positions `(d + 0.5) * (1 / (dst / src)) - 0.5` in `f64`, rounded
//! to `f32`; 11-bit fixed-point weights (`saturate_cast<short>`, ties to
//! even); columns clamped to the image, rows clamped but their weights kept;
//! the horizontal pass in 32-bit integers; the vertical pass as OpenCV's
//! SIMD kernel computes it for the whole row
//! (`((s0 >> 4) * b0 >> 16) + ((s1 >> 4) * b1 >> 16)`, then `(v + 2) >> 2`);
//! and an exact halving in both directions as OpenCV's 2 x 2 area average.

use crate::error::{Error, Result};
use crate::view::{ImageView, PixelFormat};

/// The grey ultralytics pads with (`LetterBox(padding_value=114)`).
pub const PAD_VALUE: u8 = 114;

/// Where the original image sits in the letterboxed one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LetterboxGeometry {
    /// Original width and height.
    pub src: [usize; 2],
    /// Letterboxed width and height (e.g. 640 x 640).
    pub dst: [usize; 2],
    /// The scale `r = min(dst_h / src_h, dst_w / src_w)`.
    pub scale: f64,
    /// The resized image's width and height, `max(round(src * r), 1)`.
    pub resized: [usize; 2],
    /// Padding: top, bottom, left, right.
    pub pad: [usize; 4],
}

/// Python's `round()` for floats: halves to even.
#[must_use]
pub fn py_round(x: f64) -> f64 {
    x.round_ties_even()
}

impl LetterboxGeometry {
    /// The geometry ultralytics computes for an image of `src` (w, h) into
    /// `dst` (w, h): `LetterBox(auto=False, scale_fill=False, scaleup=True, center=True)`.
    ///
    /// # Errors
    /// An empty source or destination.
    pub fn new(src: [usize; 2], dst: [usize; 2]) -> Result<Self> {
        if src.contains(&0) || dst.contains(&0) {
            return Err(Error::Parameter {
                name: "letterbox size",
                value: format!("{src:?} -> {dst:?}"),
                why: "must not be empty",
            });
        }
        let (w, h) = (src[0] as f64, src[1] as f64);
        let (nw, nh) = (dst[0] as f64, dst[1] as f64);
        let r = (nh / h).min(nw / w);
        // LetterBox keeps thin images at least one pixel wide.
        let unpad_w = (py_round(w * r) as usize).max(1);
        let unpad_h = (py_round(h * r) as usize).max(1);
        // The padding is an integer, then halved: k or k + 0.5, never a tie after -/+ 0.1.
        let dw = (nw - unpad_w as f64) / 2.0;
        let dh = (nh - unpad_h as f64) / 2.0;
        let side = |v: f64| py_round(v).max(0.0) as usize;
        Ok(Self {
            src,
            dst,
            scale: r,
            resized: [unpad_w, unpad_h],
            pad: [
                side(dh - 0.1),
                side(dh + 0.1),
                side(dw - 0.1),
                side(dw + 0.1),
            ],
        })
    }

    /// `scale_boxes`' gains `[new_w / src_w, new_h / src_h]` (each side's
    /// own rounding, as current ultralytics computes them).
    #[must_use]
    pub fn scale_boxes_gain(&self) -> [f64; 2] {
        [
            self.resized[0] as f64 / self.src[0] as f64,
            self.resized[1] as f64 / self.src[1] as f64,
        ]
    }

    /// `scale_boxes`' padding `[round((dst_w - new_w) / 2 - 0.1), round((dst_h - new_h) / 2 - 0.1)]`,
    /// which is the letterbox's left and top.
    #[must_use]
    pub fn scale_boxes_pad(&self) -> [usize; 2] {
        let [top, _, left, _] = self.pad;
        [left, top]
    }

    /// Maps a point of the letterboxed image back to the original without
    /// clipping, in `f32` as ultralytics' tensors do: `(x - pad_x) / gain_x`
    /// (the gain rounded to `f32` first, as torch does with a Python scalar).
    #[must_use]
    pub fn to_original(&self, x: f32, y: f32) -> [f32; 2] {
        let [pad_x, pad_y] = self.scale_boxes_pad();
        let [gain_x, gain_y] = self.scale_boxes_gain();
        [
            (x - pad_x as f32) / gain_x as f32,
            (y - pad_y as f32) / gain_y as f32,
        ]
    }
}

/// OpenCV's `INTER_RESIZE_COEF_SCALE` (`1 << INTER_RESIZE_COEF_BITS`, 11 bits).
const COEF_SCALE: f32 = 2048.0;

/// OpenCV's `saturate_cast<short>(float)`: round half to even, then clamp.
fn sat_short(v: f32) -> i32 {
    v.round_ties_even().clamp(-32768.0, 32767.0) as i32
}

/// OpenCV's source position for output index `d` along an axis:
/// the floor and the fraction of `(float)((d + 0.5) * scale - 0.5)`.
fn source_position(d: usize, scale: f64) -> (i64, f32) {
    let f = ((d as f64 + 0.5) * scale - 0.5) as f32;
    let s = f.floor();
    (s as i64, f - s)
}

/// One output column: its two source pixels and their weights.
#[derive(Clone, Copy, Debug)]
struct ColumnTap {
    x0: usize,
    x1: usize,
    a0: i32,
    a1: i32,
}

/// One output row: its two (clamped) source rows and their weights.
#[derive(Clone, Copy, Debug)]
struct RowTap {
    y0: usize,
    y1: usize,
    b0: i32,
    b1: i32,
}

/// `cv::resize`'s horizontal table: positions below 0 and at or past the
/// last pixel are clamped with a zero fraction.
fn column_taps(src: usize, dst: usize) -> Vec<ColumnTap> {
    let scale = 1.0 / (dst as f64 / src as f64);
    let last = src as i64 - 1;
    (0..dst)
        .map(|d| {
            let (mut s, mut f) = source_position(d, scale);
            if s < 0 {
                s = 0;
                f = 0.0;
            }
            if s >= last {
                s = last;
                f = 0.0;
            }
            let s = s as usize;
            ColumnTap {
                x0: s,
                x1: (s + 1).min(src - 1),
                a0: sat_short((1.0 - f) * COEF_SCALE),
                a1: sat_short(f * COEF_SCALE),
            }
        })
        .collect()
}

/// `cv::resize`'s vertical table: the fraction is kept as it is and the rows
/// are clamped to the image.
fn row_taps(src: usize, dst: usize) -> Vec<RowTap> {
    let scale = 1.0 / (dst as f64 / src as f64);
    let last = src as i64 - 1;
    (0..dst)
        .map(|d| {
            let (s, f) = source_position(d, scale);
            RowTap {
                y0: s.clamp(0, last) as usize,
                y1: (s + 1).clamp(0, last) as usize,
                b0: sat_short((1.0 - f) * COEF_SCALE),
                b1: sat_short(f * COEF_SCALE),
            }
        })
        .collect()
}

/// The horizontal pass of one source row into `out` (3 values a pixel).
fn horizontal(src: &[u8], taps: &[ColumnTap], out: &mut Vec<i32>) {
    out.resize(taps.len() * 3, 0);
    let (pixels, _) = src.as_chunks::<3>();
    let (outs, _) = out.as_chunks_mut::<3>();
    for (o, t) in outs.iter_mut().zip(taps) {
        let p = pixels.get(t.x0).copied().unwrap_or([0; 3]);
        let q = pixels.get(t.x1).copied().unwrap_or([0; 3]);
        let mix = |a: u8, b: u8| i32::from(a) * t.a0 + i32::from(b) * t.a1;
        *o = [mix(p[0], q[0]), mix(p[1], q[1]), mix(p[2], q[2])];
    }
}

/// The vertical pass of OpenCV's SIMD kernel (`VResizeLinearVec_32s8u`).
fn vertical(s0: &[i32], s1: &[i32], b0: i32, b1: i32, out: &mut [u8]) {
    if b1 == 0 {
        for (o, &a) in out.iter_mut().zip(s0) {
            *o = (((((a >> 4) * b0) >> 16) + 2) >> 2).clamp(0, 255) as u8;
        }
        return;
    }
    for ((o, &a), &b) in out.iter_mut().zip(s0).zip(s1) {
        let v = (((a >> 4) * b0) >> 16) + (((b >> 4) * b1) >> 16);
        *o = ((v + 2) >> 2).clamp(0, 255) as u8;
    }
}

/// OpenCV's 2 x 2 area average (`(a + b + c + d + 2) >> 2`) of two source
/// rows into one output row.
fn halve(r0: &[u8], r1: &[u8], out: &mut [u8]) {
    // Two output pixels at a time: fixed-size arrays the compiler vectorises.
    let (o2, o_rest) = out.as_chunks_mut::<6>();
    let (a2, a_rest) = r0.as_chunks::<12>();
    let (b2, b_rest) = r1.as_chunks::<12>();
    for ((o, a), b) in o2.iter_mut().zip(a2).zip(b2) {
        let mut s = [0u16; 12];
        for ((s, &x), &y) in s.iter_mut().zip(a).zip(b) {
            *s = u16::from(x) + u16::from(y);
        }
        *o = [
            ((s[0] + s[3] + 2) >> 2) as u8,
            ((s[1] + s[4] + 2) >> 2) as u8,
            ((s[2] + s[5] + 2) >> 2) as u8,
            ((s[6] + s[9] + 2) >> 2) as u8,
            ((s[7] + s[10] + 2) >> 2) as u8,
            ((s[8] + s[11] + 2) >> 2) as u8,
        ];
    }
    // An odd last output pixel.
    if let (Some([o0, o1, o2]), Some([a0, a1, a2, a3, a4, a5]), Some([b0, b1, b2, b3, b4, b5])) =
        (o_rest.get_mut(..3), a_rest.get(..6), b_rest.get(..6))
    {
        let avg = |p: u8, q: u8, r: u8, s: u8| {
            ((u16::from(p) + u16::from(q) + u16::from(r) + u16::from(s) + 2) >> 2) as u8
        };
        *o0 = avg(*a0, *a3, *b0, *b3);
        *o1 = avg(*a1, *a4, *b1, *b4);
        *o2 = avg(*a2, *a5, *b2, *b5);
    }
}

/// How a resize is done.
enum Plan {
    /// Same size: rows are copied.
    Copy,
    /// Exactly half in both directions: OpenCV's area fast path.
    Halve,
    /// Separable bilinear with OpenCV's tables.
    Linear {
        columns: Vec<ColumnTap>,
        rows: Vec<RowTap>,
        /// Horizontally resized source rows, with the source row they hold.
        cache: [(Option<usize>, Vec<i32>); 2],
    },
}

/// `cv2.resize(img, (dw, dh), interpolation=cv2.INTER_LINEAR)`, produced
/// row by row (rows must be asked for in increasing order for the row cache
/// to help; any order gives the same bytes).
struct Resizer<'a> {
    img: ImageView<'a>,
    plan: Plan,
}

impl<'a> Resizer<'a> {
    fn new(img: &ImageView<'a>, dw: usize, dh: usize) -> Self {
        let (sw, sh) = (img.width(), img.height());
        let plan = if sw == dw && sh == dh {
            Plan::Copy
        } else if sw == 2 * dw && sh == 2 * dh {
            Plan::Halve
        } else {
            Plan::Linear {
                columns: column_taps(sw, dw),
                rows: row_taps(sh, dh),
                cache: [(None, Vec::new()), (None, Vec::new())],
            }
        };
        Self { img: *img, plan }
    }

    /// Writes output row `y` (3 bytes a pixel, the image's channel order) into `out`.
    fn row(&mut self, y: usize, out: &mut [u8]) {
        let img = &self.img;
        match &mut self.plan {
            Plan::Copy => {
                let src = img.row(y);
                if let Some(o) = out.get_mut(..src.len()) {
                    o.copy_from_slice(src);
                }
            }
            Plan::Halve => halve(img.row(2 * y), img.row(2 * y + 1), out),
            Plan::Linear {
                columns,
                rows,
                cache,
            } => {
                let Some(t) = rows.get(y) else { return };
                let [c0, c1] = cache;
                // Keep the two most recent source rows: a row shared by
                // consecutive output rows is resized once.
                if c0.0 != Some(t.y0) {
                    if c1.0 == Some(t.y0) {
                        std::mem::swap(c0, c1);
                    } else {
                        horizontal(img.row(t.y0), columns, &mut c0.1);
                        c0.0 = Some(t.y0);
                    }
                }
                if t.b1 != 0 && c1.0 != Some(t.y1) {
                    horizontal(img.row(t.y1), columns, &mut c1.1);
                    c1.0 = Some(t.y1);
                }
                vertical(&c0.1, &c1.1, t.b0, t.b1, out);
            }
        }
    }
}

/// Resizes a packed RGB8 image as `cv2.resize(img, (dw, dh), interpolation=cv2.INTER_LINEAR)`.
#[must_use]
pub fn resize_linear(src: &[u8], sw: usize, sh: usize, dw: usize, dh: usize) -> Vec<u8> {
    let mut out = vec![0u8; dw * dh * 3];
    let Ok(view) = ImageView::rgb(src, sw, sh) else {
        return out;
    };
    let mut r = Resizer::new(&view, dw, dh);
    for (y, row) in out.chunks_exact_mut((dw * 3).max(1)).enumerate() {
        r.row(y, row);
    }
    out
}

/// Resizes `img` to `dw x dh` as `cv2.resize(..., INTER_LINEAR)` does,
/// handing each output row (3 bytes a pixel, in the image's channel order)
/// to `emit` in order, so callers write it where they need it.
pub fn resize_rows(img: &ImageView<'_>, dw: usize, dh: usize, emit: &mut dyn FnMut(usize, &[u8])) {
    if dw == 0 || dh == 0 {
        return;
    }
    let mut r = Resizer::new(img, dw, dh);
    let mut row = vec![0u8; dw * 3];
    for y in 0..dh {
        r.row(y, &mut row);
        emit(y, &row);
    }
}

/// Swaps the first and third byte of every pixel (BGR <-> RGB).
fn swap_rb(row: &mut [u8]) {
    for p in row.chunks_exact_mut(3) {
        p.swap(0, 2);
    }
}

/// The letterboxed image as packed RGB8 plus its geometry
/// (`LetterBox(new_shape, auto=False, scaleup=True, center=True)`; a BGR
/// view is resized as it is and its channels swapped, which is the same
/// since the resize works per channel).
///
/// # Errors
/// An empty image or destination.
pub fn letterbox(img: &ImageView<'_>, dst: [usize; 2]) -> Result<(Vec<u8>, LetterboxGeometry)> {
    let g = LetterboxGeometry::new([img.width(), img.height()], dst)?;
    let [ow, oh] = dst;
    let [rw, rh] = g.resized;
    let [top, _, left, _] = g.pad;
    let row_len = ow * 3;
    let mut out = vec![PAD_VALUE; row_len * oh];
    let bgr = img.format() == PixelFormat::Bgr8;
    let mut r = Resizer::new(img, rw, rh);
    let content = left * 3..(left + rw) * 3;
    for (y, row) in out.chunks_exact_mut(row_len).skip(top).take(rh).enumerate() {
        if let Some(d) = row.get_mut(content.clone()) {
            r.row(y, d);
            if bgr {
                swap_rb(d);
            }
        }
    }
    Ok((out, g))
}

/// `u8 / 255` in `f32`, as `BasePredictor.preprocess` computes it (`.float().div_(255)`).
fn unit_table() -> [f32; 256] {
    let mut t = [0f32; 256];
    for (v, o) in t.iter_mut().enumerate() {
        *o = f32::from(v as u8) / 255.0;
    }
    t
}

/// Letterboxes straight into a model input: `[3, h, w]` planes of RGB / 255
/// (ultralytics' `preprocess`), written into `out` (one image of a batch).
///
/// # Errors
/// An empty image, or `out` is not `3 * w * h` long.
pub fn letterbox_into_tensor(
    img: &ImageView<'_>,
    dst: [usize; 2],
    out: &mut [f32],
) -> Result<LetterboxGeometry> {
    let g = LetterboxGeometry::new([img.width(), img.height()], dst)?;
    let [w, h] = dst;
    let plane = w * h;
    // Checked here, so the splits below are in bounds.
    if out.len() != 3 * plane {
        return Err(Error::Buffer {
            what: "model input",
            message: format!(
                "{} floats, but 3 x {w} x {h} = {} are needed",
                out.len(),
                3 * plane
            ),
        });
    }
    let (r_plane, rest) = out.split_at_mut(plane);
    let (g_plane, b_plane) = rest.split_at_mut(plane);
    let unit = unit_table();
    let pad = unit.get(usize::from(PAD_VALUE)).copied().unwrap_or(0.0);
    let [rw, rh] = g.resized;
    let [top, _, left, _] = g.pad;
    let bgr = img.format() == PixelFormat::Bgr8;
    let mut resizer = Resizer::new(img, rw, rh);
    let mut line = vec![0u8; rw * 3];
    let rows = r_plane
        .chunks_exact_mut(w)
        .zip(g_plane.chunks_exact_mut(w))
        .zip(b_plane.chunks_exact_mut(w));
    for (y, ((rr, gg), bb)) in rows.enumerate() {
        let content = y.checked_sub(top).filter(|cy| *cy < rh);
        let Some(cy) = content else {
            rr.fill(pad);
            gg.fill(pad);
            bb.fill(pad);
            continue;
        };
        resizer.row(cy, &mut line);
        for plane_row in [&mut *rr, &mut *gg, &mut *bb] {
            if let Some(l) = plane_row.get_mut(..left) {
                l.fill(pad);
            }
            if let Some(r) = plane_row.get_mut(left + rw..) {
                r.fill(pad);
            }
        }
        let span = left..left + rw;
        if let (Some(rr), Some(gg), Some(bb)) = (
            rr.get_mut(span.clone()),
            gg.get_mut(span.clone()),
            bb.get_mut(span),
        ) {
            let (pixels, _) = line.as_chunks::<3>();
            let at = |v: u8| unit.get(usize::from(v)).copied().unwrap_or(0.0);
            for (((&[p0, p1, p2], r), g), b) in pixels.iter().zip(rr).zip(gg).zip(bb) {
                let (red, blue) = if bgr { (p2, p0) } else { (p0, p2) };
                *r = at(red);
                *g = at(p1);
                *b = at(blue);
            }
        }
    }
    Ok(g)
}
