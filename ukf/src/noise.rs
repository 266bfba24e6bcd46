//! Ready-made process noise: filterpy's `Q_discrete_white_noise`.
//!
//! The discrete white-noise model (Bar-Shalom et al. 2001, 6.3.2, page 274): the highest
//! derivative of each coordinate receives an independent, piecewise-constant white
//! acceleration over each time step, so the noise of the `dim` derivatives of one coordinate
//! is `var * G G^T` with `G = [dt^(dim-1)/(dim-1)!, ..., dt, 1]`. The values are filterpy's
//! (`filterpy.common.Q_discrete_white_noise`, tested against it to 1e-12 in
//! `tests/noise.rs`).

use nalgebra::DMatrix;

use crate::error::{Error, Result, check_finite};

/// How the coordinates and their derivatives are ordered in the state vector
/// (filterpy's `order_by_dim` argument).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum StateOrder {
    /// Each coordinate with its derivatives, then the next coordinate: `[x, x', y, y']`
    /// (filterpy `order_by_dim=True`, its default). Q is block diagonal.
    #[default]
    ByDimension,
    /// All coordinates, then all their first derivatives, ...: `[x, y, x', y']` (filterpy
    /// `order_by_dim=False`).
    ByDerivative,
}

/// The discrete white-noise process noise Q of `block_size` independent coordinates, each
/// with `dim` derivatives (2: position and velocity; 3: also acceleration; 4: also jerk), over
/// a time step `dt_s`, scaled by the variance `var` of the noise; a `(dim * block_size)`
/// square matrix.
///
/// This is filterpy's `Q_discrete_white_noise(dim, dt, var, block_size, order_by_dim)`, with
/// `order_by_dim` as [`StateOrder`]. For one coordinate and `dim = 2`:
/// `var * [[dt^4/4, dt^3/2], [dt^3/2, dt^2]]`.
///
/// # Errors
///
/// [`Error::InvalidParameter`] if `dim` is not 2, 3 or 4 or `block_size` is 0;
/// [`Error::NonFinite`] if `dt_s` or `var` is not finite.
///
/// # Example
///
/// ```
/// use hrc_ukf::nalgebra::SMatrix;
/// use hrc_ukf::noise::{StateOrder, q_discrete_white_noise};
///
/// // x, y, z with their velocities, ordered [x, x', y, y', z, z'], at 30 Hz.
/// let q = q_discrete_white_noise(2, 1.0 / 30.0, 0.5, 3, StateOrder::ByDimension)?;
/// assert_eq!(q.shape(), (6, 6));
/// // A fixed-size Q for a `Ukf` with a 6-dimensional state:
/// let q: SMatrix<f64, 6, 6> = q.fixed_view::<6, 6>(0, 0).into_owned();
/// assert_eq!(q[(1, 1)], 0.5 / 900.0);
/// # Ok::<(), hrc_ukf::Error>(())
/// ```
pub fn q_discrete_white_noise(
    dim: usize,
    dt_s: f64,
    var: f64,
    block_size: usize,
    order: StateOrder,
) -> Result<DMatrix<f64>> {
    check_finite("time step dt_s", [dt_s].iter())?;
    check_finite("noise variance var", [var].iter())?;
    if block_size == 0 {
        return Err(Error::InvalidParameter {
            name: "block_size",
            value: 0.0,
            reason: "must be at least 1",
        });
    }
    let block = derivative_block(dim, dt_s)?;
    let n = dim * block_size;
    // Element (i, j) of the block goes to every coordinate's (i, j) cell; where that cell is
    // depends on the order (filterpy's `block_diag` and `order_by_derivative`).
    let q = DMatrix::from_fn(n, n, |r, c| {
        let ((bi, i), (bj, j)) = match order {
            StateOrder::ByDimension => ((r / dim, r % dim), (c / dim, c % dim)),
            StateOrder::ByDerivative => (
                (r % block_size, r / block_size),
                (c % block_size, c / block_size),
            ),
        };
        if bi == bj {
            block.get((i, j)).copied().unwrap_or(0.0) * var
        } else {
            0.0
        }
    });
    Ok(q)
}

/// The unscaled `dim x dim` block of one coordinate, written as filterpy writes it so that the
/// values round the same way (`powf` is C's `pow`, as Python's `**`).
fn derivative_block(dim: usize, dt: f64) -> Result<DMatrix<f64>> {
    let p = |e: f64| dt.powf(e);
    let values: Vec<f64> = match dim {
        2 => vec![0.25 * p(4.0), 0.5 * p(3.0), 0.5 * p(3.0), p(2.0)],
        3 => vec![
            0.25 * p(4.0),
            0.5 * p(3.0),
            0.5 * p(2.0),
            0.5 * p(3.0),
            p(2.0),
            dt,
            0.5 * p(2.0),
            dt,
            1.0,
        ],
        4 => vec![
            p(6.0) / 36.0,
            p(5.0) / 12.0,
            p(4.0) / 6.0,
            p(3.0) / 6.0,
            p(5.0) / 12.0,
            p(4.0) / 4.0,
            p(3.0) / 2.0,
            p(2.0) / 2.0,
            p(4.0) / 6.0,
            p(3.0) / 2.0,
            p(2.0),
            dt,
            p(3.0) / 6.0,
            p(2.0) / 2.0,
            dt,
            1.0,
        ],
        _ => {
            return Err(Error::InvalidParameter {
                name: "dim",
                value: dim as f64,
                reason: "must be 2, 3 or 4 (the derivatives per coordinate)",
            });
        }
    };
    // The block is symmetric, so row-major and column-major read the same.
    Ok(DMatrix::from_row_slice(dim, dim, &values))
}
