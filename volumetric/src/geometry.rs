//! Planes, robust plane fitting, convex hulls, convex clipping and minimum-area rectangles.
//!
//! Written by hand rather than taken from `geo`: the estimator needs four small routines
//! (Andrew's monotone chain, Sutherland-Hodgman clipping of convex polygons, rotating
//! calipers, the shoelace area) on `[f64; 2]` arrays it already has, and `geo` would add a
//! dozen crates and conversions for them.

use nalgebra::{Matrix3, SymmetricEigen, Vector3};
use rand::{RngExt, SeedableRng};

use crate::error::{Error, Result};

/// A plane `normal . p + offset = 0` with a unit normal; `signed_distance` is positive on the
/// side the normal points to.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Plane {
    /// Unit normal.
    pub normal: [f64; 3],
    /// Offset in metres.
    pub offset_m: f64,
}

impl Plane {
    /// The plane through `point` with normal `normal` (normalised here). `None` for a zero
    /// or non-finite normal.
    pub fn from_point_normal(point: [f64; 3], normal: [f64; 3]) -> Option<Self> {
        let n = Vector3::from(normal);
        let len = n.norm();
        if !(len.is_finite() && len > 0.0 && point.iter().all(|c| c.is_finite())) {
            return None;
        }
        let n = n / len;
        Some(Self {
            normal: n.into(),
            offset_m: -n.dot(&Vector3::from(point)),
        })
    }

    /// Signed distance of `p` from the plane, metres.
    #[inline]
    pub fn signed_distance(&self, p: [f64; 3]) -> f64 {
        self.normal[0] * p[0] + self.normal[1] * p[1] + self.normal[2] * p[2] + self.offset_m
    }

    /// The same plane with the normal turned to face `p` (so `signed_distance(p) >= 0`).
    pub fn facing(self, p: [f64; 3]) -> Self {
        if self.signed_distance(p) < 0.0 {
            Self {
                normal: self.normal.map(|c| -c),
                offset_m: -self.offset_m,
            }
        } else {
            self
        }
    }

    /// The plane moved `height_m` along its normal.
    pub fn raised(self, height_m: f64) -> Self {
        Self {
            normal: self.normal,
            offset_m: self.offset_m - height_m,
        }
    }

    /// Where the ray `t * direction` (t > 0, from the origin) meets the plane, or `None` if
    /// it runs parallel to or away from it.
    #[inline]
    pub fn intersect_ray(&self, direction: [f64; 3]) -> Option<[f64; 3]> {
        let denom = self.normal[0] * direction[0]
            + self.normal[1] * direction[1]
            + self.normal[2] * direction[2];
        if denom.abs() < 1e-12 {
            return None;
        }
        let t = -self.offset_m / denom;
        (t > 0.0 && t.is_finite()).then(|| direction.map(|c| c * t))
    }

    /// Two unit vectors spanning the plane, orthogonal to each other and to the normal.
    pub fn basis(&self) -> ([f64; 3], [f64; 3]) {
        let n = Vector3::from(self.normal);
        let helper = if n.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        let u = n.cross(&helper).normalize();
        let v = n.cross(&u);
        (u.into(), v.into())
    }
}

/// Settings of the robust plane fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaneFit {
    /// RANSAC hypotheses drawn.
    pub iterations: usize,
    /// Inlier distance in metres at 1 m depth; it grows with the square of the depth, as
    /// stereo depth noise does.
    pub inlier_m_at_1m: f64,
    /// Smallest inlier distance, metres.
    pub min_inlier_m: f64,
    /// At most this many points are scored per hypothesis (a fixed subsample).
    pub max_scored: usize,
    /// Seed of the hypothesis sampler: the fit is deterministic.
    pub seed: u64,
}

impl Default for PlaneFit {
    fn default() -> Self {
        Self {
            iterations: 64,
            inlier_m_at_1m: 0.012,
            min_inlier_m: 0.004,
            max_scored: 800,
            seed: 0x5eed,
        }
    }
}

/// A fitted plane with its statistics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FittedPlane {
    /// The plane (least squares on the RANSAC inliers).
    pub plane: Plane,
    /// Number of inliers used in the final fit.
    pub inliers: usize,
    /// Root-mean-square distance of the inliers from the plane, metres.
    pub rms_m: f64,
}

fn tolerance(fit: &PlaneFit, p: &[f64; 3]) -> f64 {
    (fit.inlier_m_at_1m * p[2] * p[2]).max(fit.min_inlier_m)
}

/// Least-squares plane through `points` (total least squares: the eigenvector of the
/// smallest eigenvalue of the scatter matrix).
pub fn least_squares_plane(points: &[[f64; 3]]) -> Option<FittedPlane> {
    if points.len() < 3 {
        return None;
    }
    let n = points.len() as f64;
    let mut centroid = Vector3::zeros();
    for p in points {
        centroid += Vector3::from(*p);
    }
    centroid /= n;
    let mut scatter = Matrix3::zeros();
    for p in points {
        let d = Vector3::from(*p) - centroid;
        scatter += d * d.transpose();
    }
    let eig = SymmetricEigen::new(scatter);
    let values: [f64; 3] = eig.eigenvalues.into();
    let mut order = [0usize, 1, 2];
    order.sort_by(|a, b| {
        values
            .get(*a)
            .unwrap_or(&0.0)
            .total_cmp(values.get(*b).unwrap_or(&0.0))
    });
    let imin = order[0];
    let sorted = order.map(|i| values.get(i).copied().unwrap_or(0.0));
    let [smallest, middle, largest] = sorted;
    // Collinear (or coincident) points do not determine a plane.
    if middle.is_nan() || middle <= 1e-9 * largest.max(f64::MIN_POSITIVE) {
        return None;
    }
    let normal: [f64; 3] = eig.eigenvectors.column(imin).into_owned().into();
    let plane = Plane::from_point_normal(centroid.into(), normal)?;
    Some(FittedPlane {
        plane,
        inliers: points.len(),
        rms_m: (smallest.max(0.0) / n).sqrt(),
    })
}

/// RANSAC on three-point hypotheses, then least squares on the inliers of the best one, then
/// one more least-squares pass on the inliers of that.
pub fn fit_plane(points: &[[f64; 3]], fit: &PlaneFit) -> Result<FittedPlane> {
    if points.len() < 3 {
        return Err(Error::DegeneratePlane("fewer than three support points"));
    }
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(fit.seed);
    let step = points.len().div_ceil(fit.max_scored.max(1));
    let scored: Vec<[f64; 3]> = points.iter().step_by(step.max(1)).copied().collect();
    let mut best: Option<(usize, Plane)> = None;
    for _ in 0..fit.iterations.max(1) {
        let pick =
            |rng: &mut rand_pcg::Pcg64Mcg| points.get(rng.random_range(0..points.len())).copied();
        let (Some(a), Some(b), Some(c)) = (pick(&mut rng), pick(&mut rng), pick(&mut rng)) else {
            continue;
        };
        let (a, b, c) = (Vector3::from(a), Vector3::from(b), Vector3::from(c));
        let normal = (b - a).cross(&(c - a));
        let Some(plane) = Plane::from_point_normal(a.into(), normal.into()) else {
            continue;
        };
        let count = scored
            .iter()
            .filter(|p| plane.signed_distance(**p).abs() <= tolerance(fit, p))
            .count();
        if best.is_none_or(|(n, _)| count > n) {
            best = Some((count, plane));
        }
    }
    let (_, hypothesis) = best.ok_or(Error::DegeneratePlane("all support points are collinear"))?;
    let mut plane = hypothesis;
    let mut result = None;
    for _ in 0..2 {
        let inliers: Vec<[f64; 3]> = points
            .iter()
            .copied()
            .filter(|p| plane.signed_distance(*p).abs() <= tolerance(fit, p))
            .collect();
        if inliers.len() < 3 {
            break;
        }
        let Some(lsq) = least_squares_plane(&inliers) else {
            break;
        };
        plane = lsq.plane;
        result = Some(lsq);
    }
    let fitted = result.ok_or(Error::DegeneratePlane(
        "the support points do not span a plane",
    ))?;
    if fitted.inliers * 2 < points.len() {
        return Err(Error::DegeneratePlane(
            "fewer than half the support points lie on one plane",
        ));
    }
    Ok(fitted)
}

/// Twice the signed area of the triangle `o a b` (positive if counter-clockwise).
#[inline]
fn cross(o: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
}

/// The convex hull, counter-clockwise, without repeated or collinear points (Andrew's
/// monotone chain). Sorts `points` in place.
pub fn convex_hull(points: &mut [[f64; 2]]) -> Vec<[f64; 2]> {
    points.sort_unstable_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    if points.len() < 3 {
        return points.to_vec();
    }
    let mut hull: Vec<[f64; 2]> = Vec::with_capacity(points.len() + 1);
    chain(&mut hull, points.iter());
    chain(&mut hull, points.iter().rev());
    hull
}

/// One half of the monotone chain: appends the turning points of `points` to `hull`, dropping
/// the last one (it starts the other half).
fn chain<'a>(hull: &mut Vec<[f64; 2]>, points: impl Iterator<Item = &'a [f64; 2]>) {
    let start = hull.len();
    for &p in points {
        while hull.len() >= start + 2 {
            let n = hull.len();
            let (Some(&o), Some(&a)) = (hull.get(n - 2), hull.get(n - 1)) else {
                break;
            };
            if cross(o, a, p) <= 0.0 {
                hull.pop();
            } else {
                break;
            }
        }
        hull.push(p);
    }
    hull.pop();
}

/// Signed area of a polygon (positive for counter-clockwise), square metres.
pub fn polygon_area(polygon: &[[f64; 2]]) -> f64 {
    let n = polygon.len();
    let mut twice = 0.0;
    for i in 0..n {
        let (Some(a), Some(b)) = (polygon.get(i), polygon.get((i + 1) % n)) else {
            continue;
        };
        twice += a[0] * b[1] - a[1] * b[0];
    }
    twice / 2.0
}

/// The intersection of two convex counter-clockwise polygons (Sutherland-Hodgman).
pub fn clip_convex(subject: &[[f64; 2]], clip: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let mut output = subject.to_vec();
    let n = clip.len();
    for i in 0..n {
        let (Some(&a), Some(&b)) = (clip.get(i), clip.get((i + 1) % n)) else {
            continue;
        };
        let input = core::mem::take(&mut output);
        let m = input.len();
        for j in 0..m {
            let (Some(&p), Some(&q)) = (input.get(j), input.get((j + 1) % m)) else {
                continue;
            };
            let (dp, dq) = (cross(a, b, p), cross(a, b, q));
            if dp >= 0.0 {
                output.push(p);
            }
            if (dp >= 0.0) != (dq >= 0.0) {
                let t = dp / (dp - dq);
                output.push([p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])]);
            }
        }
        if output.is_empty() {
            break;
        }
    }
    output
}

/// A rectangle in the plane: centre, unit axis along the length, half-extents.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rectangle {
    /// Centre.
    pub centre: [f64; 2],
    /// Unit vector along the longer side.
    pub axis: [f64; 2],
    /// Length of the longer side.
    pub length: f64,
    /// Length of the shorter side.
    pub width: f64,
}

impl Rectangle {
    /// Area.
    pub fn area(&self) -> f64 {
        self.length * self.width
    }

    /// The four corners, counter-clockwise.
    pub fn corners(&self) -> [[f64; 2]; 4] {
        let (a, b) = (self.axis, [-self.axis[1], self.axis[0]]);
        let (hl, hw) = (self.length / 2.0, self.width / 2.0);
        let c = self.centre;
        let at = |s: f64, t: f64| {
            [
                c[0] + s * hl * a[0] + t * hw * b[0],
                c[1] + s * hl * a[1] + t * hw * b[1],
            ]
        };
        [at(-1.0, -1.0), at(1.0, -1.0), at(1.0, 1.0), at(-1.0, 1.0)]
    }

    /// The rectangle grown by `margin` on every side.
    pub fn grown(&self, margin: f64) -> Self {
        Self {
            length: self.length + 2.0 * margin,
            width: self.width + 2.0 * margin,
            ..*self
        }
    }
}

/// The minimum-area enclosing rectangle of a convex counter-clockwise polygon (rotating
/// calipers: one side of the optimum lies on a hull edge). `None` for fewer than 3 points.
pub fn min_area_rectangle(hull: &[[f64; 2]]) -> Option<Rectangle> {
    let n = hull.len();
    if n < 3 {
        return None;
    }
    let mut best: Option<Rectangle> = None;
    for i in 0..n {
        let (Some(&p), Some(&q)) = (hull.get(i), hull.get((i + 1) % n)) else {
            continue;
        };
        let (dx, dy) = (q[0] - p[0], q[1] - p[1]);
        let len = dx.hypot(dy);
        if len <= 0.0 {
            continue;
        }
        let (ux, uy) = (dx / len, dy / len);
        let (mut s0, mut s1, mut t0, mut t1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for r in hull {
            let s = r[0] * ux + r[1] * uy;
            let t = -r[0] * uy + r[1] * ux;
            s0 = s0.min(s);
            s1 = s1.max(s);
            t0 = t0.min(t);
            t1 = t1.max(t);
        }
        let (sm, tm) = ((s0 + s1) / 2.0, (t0 + t1) / 2.0);
        let centre = [sm * ux - tm * uy, sm * uy + tm * ux];
        let (ls, lt) = (s1 - s0, t1 - t0);
        let rect = if ls >= lt {
            Rectangle {
                centre,
                axis: [ux, uy],
                length: ls,
                width: lt,
            }
        } else {
            Rectangle {
                centre,
                axis: [-uy, ux],
                length: lt,
                width: ls,
            }
        };
        if best.is_none_or(|b| rect.area() < b.area()) {
            best = Some(rect);
        }
    }
    best
}
