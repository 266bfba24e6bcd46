//! The estimator: parcel size, volume and volumetric weight from depth and a mask.

use crate::error::{Error, Result};
use crate::geometry::{self, FittedPlane, Plane, PlaneFit, Rectangle};
use crate::input::{DepthImage, PixelBox, Region};
use crate::intrinsics::{Distortion, Intrinsics};
use crate::noise::DepthNoise;

/// How the volume is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum Mode {
    /// Deprojection, a fitted support plane, the top height and the footprint from the mask's
    /// outline (see the crate documentation).
    #[default]
    Metric,
    /// The paper's formula: `A = w * h` of the box, `V = A * (Dmax - Dobject)`.
    Paper,
}

impl core::str::FromStr for Mode {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self> {
        match s {
            "metric" => Ok(Self::Metric),
            "paper" => Ok(Self::Paper),
            other => Err(Error::Config {
                field: "mode",
                value: other.to_owned(),
                why: "expected metric or paper",
            }),
        }
    }
}

/// Estimator settings. [`Config::default`] is what the CLI uses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Config {
    /// Metric (default) or the paper's formula.
    pub mode: Mode,
    /// Volumetric factor in cm^3 per kg: 6000 (default; the paper and most couriers), 5000
    /// or 4000.
    pub factor_cm3_per_kg: f64,
    /// Paper mode: the distance to the support surface, metres (the paper's `Dmax`).
    pub dmax_m: Option<f64>,
    /// Metric mode: the support plane in the camera frame, if known (otherwise it is fitted
    /// to the pixels around the parcel).
    pub support_plane: Option<Plane>,
    /// Pixels removed from the mask's edge before depth is read (against flying pixels).
    pub erosion_px: u32,
    /// Gap between the mask and the support ring, pixels.
    pub ring_gap_px: u32,
    /// Width of the support ring, pixels.
    pub ring_width_px: u32,
    /// Fewest parcel pixels with depth.
    pub min_parcel_pixels: usize,
    /// Fewest support-ring pixels with depth.
    pub min_support_pixels: usize,
    /// The robust plane fit.
    pub plane_fit: PlaneFit,
    /// The depth-noise model used for the height window and the uncertainty.
    pub noise: DepthNoise,
    /// Standard deviation of one outline edge's position after the area correction, in
    /// pixels (0.3: a uniform error over plus or minus half a pixel).
    pub edge_sigma_px: f64,
}

impl Default for Config {
    fn default() -> Self {
        Self {
            mode: Mode::Metric,
            factor_cm3_per_kg: 6000.0,
            dmax_m: None,
            support_plane: None,
            erosion_px: 2,
            ring_gap_px: 4,
            ring_width_px: 16,
            min_parcel_pixels: 50,
            min_support_pixels: 100,
            plane_fit: PlaneFit::default(),
            noise: DepthNoise::d435(),
            edge_sigma_px: 0.3,
        }
    }
}

impl Config {
    /// Checks every setting; the error names the first bad one.
    pub fn validate(&self) -> Result<()> {
        let bad = |field, value: String, why| Err(Error::Config { field, value, why });
        if !(self.factor_cm3_per_kg.is_finite() && self.factor_cm3_per_kg > 0.0) {
            return bad(
                "factor_cm3_per_kg",
                self.factor_cm3_per_kg.to_string(),
                "must be positive",
            );
        }
        if let Some(d) = self.dmax_m
            && !(d.is_finite() && d > 0.0)
        {
            return bad(
                "dmax_m",
                d.to_string(),
                "must be a positive distance in metres",
            );
        }
        if let Some(p) = self.support_plane {
            let len = p.normal.iter().map(|c| c * c).sum::<f64>().sqrt();
            if !(p.offset_m.is_finite() && (len - 1.0).abs() < 1e-6) {
                return bad(
                    "support_plane",
                    format!("{p:?}"),
                    "needs a unit normal and a finite offset",
                );
            }
        }
        if self.erosion_px > 64 {
            return bad("erosion_px", self.erosion_px.to_string(), "at most 64");
        }
        if self.ring_width_px == 0 || self.ring_gap_px + self.ring_width_px > 256 {
            return bad(
                "ring_width_px",
                self.ring_width_px.to_string(),
                "1 or more, with gap + width at most 256",
            );
        }
        if self.min_parcel_pixels < 3 {
            return bad(
                "min_parcel_pixels",
                self.min_parcel_pixels.to_string(),
                "at least 3",
            );
        }
        if self.min_support_pixels < 3 {
            return bad(
                "min_support_pixels",
                self.min_support_pixels.to_string(),
                "at least 3",
            );
        }
        if self.plane_fit.iterations == 0 {
            return bad("plane_fit.iterations", "0".to_owned(), "at least 1");
        }
        if !(self.edge_sigma_px.is_finite() && self.edge_sigma_px >= 0.0) {
            return bad(
                "edge_sigma_px",
                self.edge_sigma_px.to_string(),
                "must be non-negative",
            );
        }
        if let Some(field) = self.noise.validate() {
            return bad("noise", field.to_owned(), "out of range");
        }
        Ok(())
    }
}

/// The measured parcel.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Estimate {
    /// The mode that produced it.
    pub mode: Mode,
    /// Longer side of the footprint rectangle, metres.
    pub length_m: f64,
    /// Shorter side of the footprint rectangle, metres.
    pub width_m: f64,
    /// Height above the support surface, metres.
    pub height_m: f64,
    /// Area of the footprint (metric: the measured outline; paper: `w * h`), square metres.
    pub footprint_m2: f64,
    /// Volume, cubic metres: `length * width * height` in metric mode (the courier's
    /// enclosing box), `A * (Dmax - Dobject)` in paper mode.
    pub volume_m3: f64,
    /// Volume in cubic centimetres.
    pub volume_cm3: f64,
    /// Volumetric weight, kg: `volume_cm3 / factor`.
    pub weight_kg: f64,
    /// One standard deviation of the weight, kg, from the depth-noise model.
    pub weight_uncertainty_kg: f64,
    /// One standard deviation of the height, metres.
    pub height_uncertainty_m: f64,
    /// Parcel pixels whose depth was used.
    pub valid_pixels: usize,
    /// Support pixels used for the plane (0 when the plane was given, and in paper mode).
    pub support_pixels: usize,
    /// The support plane in the camera frame (metric mode).
    pub support_plane: Option<Plane>,
}

/// A reusable estimator: validated settings and scratch buffers (so repeated estimates do
/// not allocate once the buffers have grown).
#[derive(Debug, Clone)]
pub struct Estimator {
    config: Config,
    scratch: Scratch,
    /// Undistorted normalised coordinates of every pixel, for the intrinsics they were made
    /// with (only for distorted intrinsics: librealsense's ten-iteration undistortion is the
    /// costliest step otherwise).
    rays: Option<(Intrinsics, Vec<[f32; 2]>)>,
}

#[derive(Debug, Clone, Default)]
struct Scratch {
    inside: Vec<bool>,
    dist_out: Vec<u16>,
    dist_in: Vec<u16>,
    ring: Vec<[f64; 3]>,
    top: Vec<TopPixel>,
    boundary: Vec<[f64; 3]>,
    heights: Vec<f64>,
    map_top: Vec<[f64; 2]>,
    map_bottom: Vec<[f64; 2]>,
}

#[derive(Debug, Clone, Copy)]
struct TopPixel {
    ray: [f64; 3],
    depth_m: f64,
    height_m: f64,
}

/// The pixels the estimator looks at: the parcel's bounding box grown by the ring.
#[derive(Debug, Clone, Copy)]
struct Window {
    x0: u32,
    y0: u32,
    width: u32,
    height: u32,
}

const FAR: u16 = u16::MAX;

/// Chessboard distance from every pixel to the nearest pixel where `source` is true, two
/// passes over a buffer padded by one pixel; pixels outside the window count as sources when
/// `outside_is_source`. The result is row-major with stride `w + 2`, pixel `(x, y)` at
/// `(y + 1) * (w + 2) + x + 1`.
fn chessboard_distance(
    source: impl Fn(usize) -> bool,
    w: usize,
    h: usize,
    outside_is_source: bool,
    out: &mut Vec<u16>,
) {
    let pw = w + 2;
    let edge = if outside_is_source { 0 } else { FAR };
    out.clear();
    out.resize(pw * (h + 2), edge);
    for (y, row) in out.chunks_exact_mut(pw).skip(1).take(h).enumerate() {
        for (x, d) in row.iter_mut().skip(1).take(w).enumerate() {
            *d = if source(y * w + x) { 0 } else { FAR };
        }
    }
    for y in 1..=h {
        let (above, rest) = out.split_at_mut(y * pw);
        let (Some(prev), Some(cur)) = (above.get((y - 1) * pw..), rest.get_mut(..pw)) else {
            continue;
        };
        let mut left = cur.first().copied().unwrap_or(edge);
        for (c, p) in cur.iter_mut().skip(1).take(w).zip(prev.windows(3)) {
            let &[a, b, d] = p else { continue };
            let m = left.min(a).min(b).min(d).saturating_add(1);
            *c = (*c).min(m);
            left = *c;
        }
    }
    for y in (1..=h).rev() {
        let (head, below) = out.split_at_mut((y + 1) * pw);
        let (Some(cur), Some(next)) = (head.get_mut(y * pw..), below.get(..pw)) else {
            continue;
        };
        let mut right = cur.last().copied().unwrap_or(edge);
        for (c, p) in cur
            .iter_mut()
            .rev()
            .skip(1)
            .take(w)
            .zip(next.windows(3).rev())
        {
            let &[a, b, d] = p else { continue };
            let m = right.min(a).min(b).min(d).saturating_add(1);
            *c = (*c).min(m);
            right = *c;
        }
    }
}

fn median(values: &mut [f64]) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    let mid = values.len() / 2;
    let (_, m, _) = values.select_nth_unstable_by(mid, f64::total_cmp);
    Some(*m)
}

/// Mean and standard deviation of the central 80 % of `values` (reordered in place).
fn trimmed_mean_std(values: &mut [f64]) -> Option<(f64, f64)> {
    if values.is_empty() {
        return None;
    }
    let n = values.len();
    let cut = n / 10;
    if cut > 0 {
        values.select_nth_unstable_by(cut, f64::total_cmp);
        let upper = values.get_mut(cut..)?;
        let k = upper.len() - cut - 1;
        upper.select_nth_unstable_by(k, f64::total_cmp);
    }
    let kept = values.get(cut..n - cut)?;
    let n = kept.len() as f64;
    let mean = kept.iter().sum::<f64>() / n;
    let var = kept.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1.0).max(1.0);
    // The central 80 % of a normal sample has a smaller spread than the whole: undo that
    // (the variance of a normal truncated at its 10th and 90th percentiles is 0.4386 sigma^2).
    Some((mean, (var / 0.4386).sqrt()))
}

impl Estimator {
    /// An estimator with validated settings.
    pub fn new(config: Config) -> Result<Self> {
        config.validate()?;
        Ok(Self {
            config,
            scratch: Scratch::default(),
            rays: None,
        })
    }

    /// The settings.
    pub fn config(&self) -> &Config {
        &self.config
    }

    /// Measures the parcel at `region` in `depth`, seen with `intrinsics`.
    pub fn estimate(
        &mut self,
        depth: &DepthImage<'_>,
        region: Region<'_>,
        intrinsics: &Intrinsics,
    ) -> Result<Estimate> {
        intrinsics.validate()?;
        if depth.width() != intrinsics.width || depth.height() != intrinsics.height {
            return Err(Error::SizeMismatch {
                what: "depth",
                width: depth.width(),
                height: depth.height(),
                other: "intrinsics",
                other_width: intrinsics.width,
                other_height: intrinsics.height,
            });
        }
        if let Region::Mask(mask) = region
            && (mask.width() != depth.width() || mask.height() != depth.height())
        {
            return Err(Error::SizeMismatch {
                what: "mask",
                width: mask.width(),
                height: mask.height(),
                other: "depth",
                other_width: depth.width(),
                other_height: depth.height(),
            });
        }
        let bbox = match region {
            Region::Mask(mask) => mask.bounding_box().ok_or(Error::EmptyMask)?,
            Region::Box(b) => {
                b.validate(depth.width(), depth.height())?;
                b
            }
        };
        match self.config.mode {
            Mode::Paper => self.paper(depth, bbox, intrinsics),
            Mode::Metric => self.metric(depth, region, bbox, intrinsics),
        }
    }

    fn paper(&self, depth: &DepthImage<'_>, bbox: PixelBox, intr: &Intrinsics) -> Result<Estimate> {
        let cfg = &self.config;
        let dmax = cfg.dmax_m.ok_or(Error::Config {
            field: "dmax_m",
            value: "none".to_owned(),
            why: "paper mode needs Dmax, the distance to the support surface",
        })?;
        let (mut n, mut sum, mut sum2) = (0usize, 0.0f64, 0.0f64);
        for y in bbox.y..bbox.y + bbox.height {
            for x in bbox.x..bbox.x + bbox.width {
                if let Some(d) = depth.depth_m(x, y) {
                    n += 1;
                    sum += d;
                    sum2 += d * d;
                }
            }
        }
        if n < cfg.min_parcel_pixels {
            return Err(Error::TooFewValidPixels {
                region: "box",
                found: n,
                needed: cfg.min_parcel_pixels,
            });
        }
        let d_object = sum / n as f64;
        let var = ((sum2 - sum * sum / n as f64) / (n as f64 - 1.0).max(1.0)).max(0.0);
        if dmax <= d_object {
            return Err(Error::Geometry(
                "Dmax is not beyond the mean depth in the box",
            ));
        }
        // The paper multiplies a box in pixels by a depth in metres; we convert the box sides
        // to metres at the object's mean depth with the focal lengths (pinhole), so that the
        // volume is in cubic metres.
        let w_m = f64::from(bbox.width) * d_object / f64::from(intr.fx);
        let h_m = f64::from(bbox.height) * d_object / f64::from(intr.fy);
        let area = w_m * h_m;
        let height = dmax - d_object;
        let volume = area * height;
        let dv_dd = -area + height * 2.0 * area / d_object;
        let sigma_v = dv_dd.abs() * (var / n as f64).sqrt();
        Ok(self.finish(
            Mode::Paper,
            w_m.max(h_m),
            w_m.min(h_m),
            height,
            area,
            volume,
            sigma_v,
            (var / n as f64).sqrt(),
            n,
            0,
            None,
        ))
    }

    #[allow(clippy::too_many_arguments)]
    fn finish(
        &self,
        mode: Mode,
        length_m: f64,
        width_m: f64,
        height_m: f64,
        footprint_m2: f64,
        volume_m3: f64,
        sigma_volume_m3: f64,
        height_uncertainty_m: f64,
        valid_pixels: usize,
        support_pixels: usize,
        support_plane: Option<Plane>,
    ) -> Estimate {
        let volume_cm3 = volume_m3 * 1e6;
        Estimate {
            mode,
            length_m,
            width_m,
            height_m,
            footprint_m2,
            volume_m3,
            volume_cm3,
            weight_kg: volume_cm3 / self.config.factor_cm3_per_kg,
            weight_uncertainty_kg: sigma_volume_m3 * 1e6 / self.config.factor_cm3_per_kg,
            height_uncertainty_m,
            valid_pixels,
            support_pixels,
            support_plane,
        }
    }

    fn metric(
        &mut self,
        depth: &DepthImage<'_>,
        region: Region<'_>,
        bbox: PixelBox,
        intr: &Intrinsics,
    ) -> Result<Estimate> {
        let cfg = self.config;
        let (iw, ih) = (depth.width(), depth.height());
        if bbox.x == 0 {
            return Err(Error::MaskTouchesBorder { side: "left" });
        }
        if bbox.y == 0 {
            return Err(Error::MaskTouchesBorder { side: "top" });
        }
        if bbox.x + bbox.width >= iw {
            return Err(Error::MaskTouchesBorder { side: "right" });
        }
        if bbox.y + bbox.height >= ih {
            return Err(Error::MaskTouchesBorder { side: "bottom" });
        }
        let margin = cfg.ring_gap_px + cfg.ring_width_px + 1;
        let x0 = bbox.x.saturating_sub(margin);
        let y0 = bbox.y.saturating_sub(margin);
        let win = Window {
            x0,
            y0,
            width: (bbox.x + bbox.width + margin).min(iw) - x0,
            height: (bbox.y + bbox.height + margin).min(ih) - y0,
        };
        let (ww, wh) = (win.width as usize, win.height as usize);
        // Window pixels in row-major order: (window index, padded index, image x, image y).
        let pixels = move || {
            (0..wh).flat_map(move |wy| {
                (0..ww).map(move |wx| {
                    (
                        wy * ww + wx,
                        (wy + 1) * (ww + 2) + wx + 1,
                        win.x0 + wx as u32,
                        win.y0 + wy as u32,
                    )
                })
            })
        };
        let undistorted = intr.model == Distortion::None || intr.coeffs.iter().all(|c| *c == 0.0);
        if !undistorted
            && self
                .rays
                .as_ref()
                .is_none_or(|(made_for, _)| made_for != intr)
        {
            let table = (0..ih)
                .flat_map(|y| (0..iw).map(move |x| intr.undistort([x as f32, y as f32])))
                .collect();
            self.rays = Some((*intr, table));
        }
        let table = if undistorted {
            None
        } else {
            self.rays.as_ref().map(|(_, t)| t.as_slice())
        };
        let ray_at = |x: u32, y: u32| -> [f64; 3] {
            match table.and_then(|t| t.get(y as usize * iw as usize + x as usize)) {
                Some(&[rx, ry]) => [f64::from(rx), f64::from(ry), 1.0],
                None if undistorted => [
                    f64::from((x as f32 - intr.ppx) / intr.fx),
                    f64::from((y as f32 - intr.ppy) / intr.fy),
                    1.0,
                ],
                None => intr.ray([x as f32, y as f32]),
            }
        };

        // The parcel pixels: the mask, or for a bounding box the box itself at first.
        let s = &mut self.scratch;
        s.inside.clear();
        match region {
            Region::Mask(mask) => s
                .inside
                .extend(pixels().map(|(_, _, x, y)| mask.contains(x, y))),
            Region::Box(b) => s.inside.extend(pixels().map(|(_, _, x, y)| {
                x >= b.x && x < b.x + b.width && y >= b.y && y < b.y + b.height
            })),
        }

        // The support ring and the plane.
        let inside = &s.inside;
        chessboard_distance(
            |i| inside.get(i).copied().unwrap_or(false),
            ww,
            wh,
            false,
            &mut s.dist_in,
        );
        s.ring.clear();
        for (_, pi, x, y) in pixels() {
            let d = s.dist_in.get(pi).copied().unwrap_or(FAR);
            if d > cfg.ring_gap_px as u16
                && d <= (cfg.ring_gap_px + cfg.ring_width_px) as u16
                && let Some(z) = depth.depth_m(x, y)
            {
                let r = ray_at(x, y);
                s.ring.push([r[0] * z, r[1] * z, z]);
            }
        }
        let (plane, fitted): (Plane, Option<FittedPlane>) = match cfg.support_plane {
            Some(p) => (p.facing([0.0; 3]), None),
            None => {
                if s.ring.len() < cfg.min_support_pixels {
                    return Err(Error::TooFewValidPixels {
                        region: "support ring",
                        found: s.ring.len(),
                        needed: cfg.min_support_pixels,
                    });
                }
                let f = geometry::fit_plane(&s.ring, &cfg.plane_fit)?;
                (f.plane.facing([0.0; 3]), Some(f))
            }
        };
        let camera_height = plane.signed_distance([0.0; 3]);
        if camera_height < 0.05 {
            return Err(Error::DegeneratePlane(
                "the camera lies on the support plane",
            ));
        }

        // For a bounding box, the parcel is what stands above the plane inside the box.
        if let Region::Box(_) = region {
            for (i, _, x, y) in pixels() {
                let keep = s.inside.get(i).copied().unwrap_or(false)
                    && depth.depth_m(x, y).is_some_and(|z| {
                        let r = ray_at(x, y);
                        let h = plane.signed_distance([r[0] * z, r[1] * z, z]);
                        h > (4.0 * cfg.noise.sigma_m(z)).max(0.02)
                    });
                if let Some(v) = s.inside.get_mut(i) {
                    *v = keep;
                }
            }
        }
        let parcel_pixels = s.inside.iter().filter(|v| **v).count();
        if parcel_pixels == 0 {
            return Err(Error::EmptyMask);
        }
        let inside = &s.inside;
        chessboard_distance(
            |i| !inside.get(i).copied().unwrap_or(false),
            ww,
            wh,
            true,
            &mut s.dist_out,
        );

        // Heights of the eroded parcel pixels, and the outline rays.
        s.top.clear();
        s.boundary.clear();
        for (_, pi, x, y) in pixels() {
            let d = s.dist_out.get(pi).copied().unwrap_or(0);
            if d == 0 {
                continue;
            }
            if d == 1 {
                s.boundary.push(ray_at(x, y));
            }
            if d > cfg.erosion_px as u16
                && let Some(z) = depth.depth_m(x, y)
            {
                let r = ray_at(x, y);
                let h = plane.signed_distance([r[0] * z, r[1] * z, z]);
                s.top.push(TopPixel {
                    ray: r,
                    depth_m: z,
                    height_m: h,
                });
            }
        }
        if s.top.len() < cfg.min_parcel_pixels {
            return Err(Error::TooFewValidPixels {
                region: "parcel top",
                found: s.top.len(),
                needed: cfg.min_parcel_pixels,
            });
        }

        // First top height: the highest dense layer of heights (median mode seeking from the
        // 90th percentile, in a window of the depth noise).
        // A strided subsample of at most 2048 pixels is plenty to find the layer.
        let stride = s.top.len().div_ceil(2048).max(1);
        s.heights.clear();
        s.heights
            .extend(s.top.iter().step_by(stride).map(|t| t.height_m));
        let mut depths: Vec<f64> = s.top.iter().step_by(stride).map(|t| t.depth_m).collect();
        let z_top = median(&mut depths).unwrap_or(1.0);
        let window = (3.0 * cfg.noise.sigma_m(z_top)).max(0.01);
        let k90 = (s.heights.len() * 9) / 10;
        let last = s.heights.len() - 1;
        let (_, p90, _) = s
            .heights
            .select_nth_unstable_by(k90.min(last), f64::total_cmp);
        let mut h0 = *p90;
        let mut layer: Vec<f64> = Vec::with_capacity(s.heights.len());
        for _ in 0..6 {
            fill_layer(&mut layer, &s.heights, h0, window);
            match median(&mut layer) {
                Some(m) => h0 = m,
                None => break,
            }
        }
        if h0.is_nan() || h0 <= 0.0 {
            return Err(Error::Geometry(
                "the parcel does not stand above the support plane",
            ));
        }
        if h0 >= camera_height {
            return Err(Error::Geometry("the parcel top is not below the camera"));
        }

        let basis = plane.basis();
        let foot = plane.normal.map(|c| -c * plane.offset_m);
        let px_m = z_top / f64::from(intr.fx.min(intr.fy));

        // Footprint with the first height, then the top face inside it, then the height again.
        let (_, rect0) =
            footprint_rectangle(s, &plane, basis, foot, h0).ok_or(DEGENERATE_OUTLINE)?;
        let shrink = (3.0 * px_m).max(0.1 * rect0.width);
        let inner = rect0.grown(-shrink);
        let top_plane = plane.raised(h0);
        layer.clear();
        if inner.width > 0.0 {
            for t in &s.top {
                if let Some(p) = top_plane.intersect_ray(t.ray)
                    && rect_contains(&inner, to_2d(p, basis, foot))
                    && (t.height_m - h0).abs() <= 2.0 * window
                {
                    layer.push(t.height_m);
                }
            }
        }
        if layer.len() < cfg.min_parcel_pixels {
            fill_layer(&mut layer, &s.heights, h0, window);
        }
        let used = layer.len();
        let (height, height_std) =
            trimmed_mean_std(&mut layer).ok_or(Error::Geometry("no top surface"))?;
        let (polygon, rect) =
            footprint_rectangle(s, &plane, basis, foot, height).ok_or(DEGENERATE_OUTLINE)?;

        // Pixel quantisation: the outline runs through boundary pixel centres, half a pixel
        // inside the true edge on average. Grow the rectangle until the box it describes
        // covers as many pixels as the mask has (the pixel count is an unbiased area).
        let target = parcel_pixels as f64;
        let silhouette = |margin: f64| {
            silhouette_area_px(intr, &rect.grown(margin), &plane, basis, foot, height)
        };
        let mut a = (0.0, silhouette(0.0) - target);
        let mut b = (px_m, silhouette(px_m) - target);
        for _ in 0..8 {
            if (b.1 - a.1).abs() < 1e-9 || b.1.abs() < 0.25 {
                break;
            }
            let next = b.0 - b.1 * (b.0 - a.0) / (b.1 - a.1);
            let next = next.clamp(-2.0 * px_m, 2.0 * px_m);
            a = b;
            b = (next, silhouette(next) - target);
        }
        let delta = if b.1.is_finite() { b.0 } else { 0.0 };
        let rect = rect.grown(delta);
        let perimeter: f64 = polygon_perimeter(&polygon);
        let footprint_m2 = (geometry::polygon_area(&polygon) + perimeter * delta).max(0.0);
        let volume = rect.length * rect.width * height;

        // Uncertainty: the height (top face and plane), its effect on the outline, and the
        // outline's pixel quantisation.
        let se_top = height_std / (used as f64).sqrt();
        let se_plane = fitted.map_or(0.0, |f| f.rms_m / (f.inliers as f64).sqrt());
        let sigma_h = se_top.hypot(se_plane);
        let mut volume_at = |h: f64| -> Option<f64> {
            let (_, r) = footprint_rectangle(s, &plane, basis, foot, h)?;
            let r = r.grown(delta);
            Some(r.length * r.width * h)
        };
        let hi = volume_at(height + sigma_h);
        let lo = volume_at(height - sigma_h);
        let dv_h = match (hi, lo) {
            (Some(hi), Some(lo)) => (hi - lo).abs() / 2.0,
            _ => volume * sigma_h / height,
        };
        let sigma_edge = cfg.edge_sigma_px * px_m * core::f64::consts::SQRT_2;
        let rel_lw = (sigma_edge / rect.length).hypot(sigma_edge / rect.width);
        let sigma_v = dv_h.hypot(volume * rel_lw);
        if !(volume.is_finite() && volume > 0.0) {
            return Err(Error::Geometry("the measured volume is not positive"));
        }
        Ok(self.finish(
            Mode::Metric,
            rect.length,
            rect.width,
            height,
            footprint_m2,
            volume,
            sigma_v,
            sigma_h,
            used,
            fitted.map_or(0, |f| f.inliers),
            Some(plane),
        ))
    }
}

#[inline]
fn to_2d(p: [f64; 3], basis: ([f64; 3], [f64; 3]), foot: [f64; 3]) -> [f64; 2] {
    let d = [p[0] - foot[0], p[1] - foot[1], p[2] - foot[2]];
    let (u, v) = basis;
    [
        u[0] * d[0] + u[1] * d[1] + u[2] * d[2],
        v[0] * d[0] + v[1] * d[1] + v[2] * d[2],
    ]
}

fn rect_contains(r: &Rectangle, p: [f64; 2]) -> bool {
    let d = [p[0] - r.centre[0], p[1] - r.centre[1]];
    let s = d[0] * r.axis[0] + d[1] * r.axis[1];
    let t = -d[0] * r.axis[1] + d[1] * r.axis[0];
    s.abs() <= r.length / 2.0 && t.abs() <= r.width / 2.0
}

fn polygon_perimeter(polygon: &[[f64; 2]]) -> f64 {
    let n = polygon.len();
    (0..n)
        .filter_map(|i| Some((polygon.get(i)?, polygon.get((i + 1) % n)?)))
        .map(|(a, b)| (b[0] - a[0]).hypot(b[1] - a[1]))
        .sum()
}

const DEGENERATE_OUTLINE: Error = Error::Geometry("the parcel outline is degenerate");

/// Replaces `layer` with the `heights` within `window` of `centre`.
fn fill_layer(layer: &mut Vec<f64>, heights: &[f64], centre: f64, window: f64) {
    layer.clear();
    layer.extend(
        heights
            .iter()
            .copied()
            .filter(|h| (h - centre).abs() <= window),
    );
}

/// The footprint polygon for a top height and its minimum-area rectangle.
fn footprint_rectangle(
    s: &mut Scratch,
    plane: &Plane,
    basis: ([f64; 3], [f64; 3]),
    foot: [f64; 3],
    height_m: f64,
) -> Option<(Vec<[f64; 2]>, Rectangle)> {
    let polygon = footprint(s, plane, basis, foot, height_m)?;
    let rect = geometry::min_area_rectangle(&polygon)?;
    Some((polygon, rect))
}

/// The footprint for a top height: the outline rays met with the top plane and with the
/// support plane, the convex hull of each, and their intersection. For a box, the outline of
/// its silhouette runs along top edges (seen from inside the box's side planes) and bottom
/// edges (seen from outside), so each footprint edge is an edge of one of the two hulls and
/// the intersection is the footprint itself.
fn footprint(
    s: &mut Scratch,
    plane: &Plane,
    basis: ([f64; 3], [f64; 3]),
    foot: [f64; 3],
    height_m: f64,
) -> Option<Vec<[f64; 2]>> {
    let top = plane.raised(height_m);
    s.map_top.clear();
    s.map_bottom.clear();
    for r in &s.boundary {
        if let Some(p) = top.intersect_ray(*r) {
            s.map_top.push(to_2d(p, basis, foot));
        }
        if let Some(p) = plane.intersect_ray(*r) {
            s.map_bottom.push(to_2d(p, basis, foot));
        }
    }
    let hull_top = geometry::convex_hull(&mut s.map_top);
    let hull_bottom = geometry::convex_hull(&mut s.map_bottom);
    if hull_top.len() < 3 || hull_bottom.len() < 3 {
        return None;
    }
    let poly = geometry::clip_convex(&hull_top, &hull_bottom);
    (poly.len() >= 3 && geometry::polygon_area(&poly) > 0.0).then_some(poly)
}

/// The image area in pixels of the box with footprint `rect` (support-plane coordinates)
/// and height `height_m`: the convex hull of its eight projected corners.
fn silhouette_area_px(
    intr: &Intrinsics,
    rect: &Rectangle,
    plane: &Plane,
    basis: ([f64; 3], [f64; 3]),
    foot: [f64; 3],
    height_m: f64,
) -> f64 {
    let (u, v) = basis;
    let n = plane.normal;
    let mut pts: Vec<[f64; 2]> = Vec::with_capacity(8);
    for c in rect.corners() {
        for h in [0.0, height_m] {
            let p: [f64; 3] = core::array::from_fn(|k| {
                foot.get(k).copied().unwrap_or(0.0)
                    + c[0] * u.get(k).copied().unwrap_or(0.0)
                    + c[1] * v.get(k).copied().unwrap_or(0.0)
                    + h * n.get(k).copied().unwrap_or(0.0)
            });
            let Some(px) = intr.try_project([p[0] as f32, p[1] as f32, p[2] as f32]) else {
                return f64::NAN;
            };
            pts.push([f64::from(px[0]), f64::from(px[1])]);
        }
    }
    geometry::polygon_area(&geometry::convex_hull(&mut pts))
}

/// One-shot estimate with `config` (see [`Estimator`] for repeated use).
pub fn estimate(
    depth: &DepthImage<'_>,
    region: Region<'_>,
    intrinsics: &Intrinsics,
    config: &Config,
) -> Result<Estimate> {
    Estimator::new(*config)?.estimate(depth, region, intrinsics)
}
