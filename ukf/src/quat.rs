//! Unit-quaternion helpers in the crate's convention: (w, x, y, z), Hamilton product,
//! body-to-world, rotation vectors (axis times angle, radians) as the tangent space.

/// A quaternion as `[w, x, y, z]`.
pub type Quat = [f64; 4];

/// The Hamilton product `a ⊗ b`.
#[must_use]
#[inline]
pub fn mul(a: &Quat, b: &Quat) -> Quat {
    let [w1, x1, y1, z1] = *a;
    let [w2, x2, y2, z2] = *b;
    [
        w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
        w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
        w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
        w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
    ]
}

/// The conjugate (the inverse of a unit quaternion).
#[must_use]
#[inline]
pub fn conj(q: &Quat) -> Quat {
    [q[0], -q[1], -q[2], -q[3]]
}

/// The Euclidean norm.
#[must_use]
#[inline]
pub fn norm(q: &Quat) -> f64 {
    (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt()
}

/// `q / |q|`, or the identity for a zero quaternion.
#[must_use]
#[inline]
pub fn normalise(q: &Quat) -> Quat {
    let n = norm(q);
    if n > 0.0 && n.is_finite() {
        q.map(|v| v / n)
    } else {
        [1.0, 0.0, 0.0, 0.0]
    }
}

/// The exponential map: the unit quaternion of rotation vector `v` (radians).
#[must_use]
#[inline]
pub fn exp(v: &[f64; 3]) -> Quat {
    let theta2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    let theta = theta2.sqrt();
    // Below 1e-3 rad the series is exact to double precision (next terms ~ theta^6 / 46080).
    let (w, s) = if theta < 1e-3 {
        (
            1.0 - theta2 / 8.0 + theta2 * theta2 / 384.0,
            0.5 - theta2 / 48.0 + theta2 * theta2 / 3840.0,
        )
    } else {
        let half = 0.5 * theta;
        (half.cos(), half.sin() / theta)
    };
    [w, s * v[0], s * v[1], s * v[2]]
}

/// The logarithmic map: the rotation vector of unit quaternion `q`, taking the shorter way
/// (`q` and `-q` give the same vector, of angle at most pi).
#[must_use]
#[inline]
pub fn log(q: &Quat) -> [f64; 3] {
    let q = if q[0] < 0.0 { q.map(|v| -v) } else { *q };
    let u2 = q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
    let u = u2.sqrt();
    // 2 atan2(u, w) / u, with its series where u is small relative to w (to double
    // precision for u / w < 1e-3: the next term is (u / w)^8 / 9).
    let scale = if u < 1e-3 * q[0] {
        let t = u2 / (q[0] * q[0]);
        2.0 / q[0] * (1.0 - t / 3.0 + t * t / 5.0 - t * t * t / 7.0)
    } else {
        2.0 * u.atan2(q[0]) / u
    };
    [scale * q[1], scale * q[2], scale * q[3]]
}

/// The rotation vector from `b` to `a` in `b`'s body frame: `log(b^-1 ⊗ a)`.
#[must_use]
#[inline]
pub fn between(a: &Quat, b: &Quat) -> [f64; 3] {
    log(&mul(&conj(b), a))
}

/// `q ⊗ exp(v)`: `q` turned by rotation vector `v` in its body frame.
#[must_use]
#[inline]
pub fn boxplus(q: &Quat, v: &[f64; 3]) -> Quat {
    mul(q, &exp(v))
}

/// Largest number of iterations of [`weighted_mean`].
pub const MEAN_MAX_ITERATIONS: usize = 20;
/// [`weighted_mean`] stops once its correction is below this angle, radians, or stops
/// shrinking (the rounding floor under Merwe weights of about 1e6 is near 1e-10).
pub const MEAN_TOLERANCE_RAD: f64 = 1e-12;

/// The weighted mean of unit quaternions on the manifold: the fixed point of
/// `m <- m ⊗ exp(sum_i w_i log(m^-1 ⊗ q_i))`, started at `quats[start]`.
///
/// Unlike the eigenvector method (Markley et al. 2007), this stays correct for weights that
/// are negative (a Merwe centre weight near -1e6 at alpha = 1e-3) as long as they sum to 1:
/// the correction is a weighted mean of tangent vectors, which such weights still give
/// exactly. Signs do not matter: `q_i` and `-q_i` contribute the same.
#[must_use]
pub fn weighted_mean(
    quats: impl Iterator<Item = Quat> + Clone,
    weights: &[f64],
    start: Quat,
) -> Quat {
    let mut m = normalise(&start);
    let mut previous = f64::INFINITY;
    for _ in 0..MEAN_MAX_ITERATIONS {
        let mut e = [0.0; 3];
        for (q, &w) in quats.clone().zip(weights) {
            let d = between(&q, &m);
            e[0] += w * d[0];
            e[1] += w * d[1];
            e[2] += w * d[2];
        }
        let size = (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt();
        if size >= previous {
            break; // at the rounding floor: this correction is noise
        }
        m = normalise(&boxplus(&m, &e));
        if size < MEAN_TOLERANCE_RAD {
            break;
        }
        previous = size;
    }
    m
}
