//! Sigma-point sets and their weights, exactly as filterpy 2.0 defines them.
//!
//! Each set draws its points as `x ⊞ (L u_i)`, with `L` the lower Cholesky factor of
//! `scale * P` (filterpy's upper factor `U` has `U[k] = L[:, k]`) and `u_i` fixed unit
//! offsets: for Merwe and Julier `0, +e_k, -e_k` (2n + 1 points, `L u_i` a column of `L`), for
//! the simplex set the columns of Moireau's `sqrt(n) I*` (n + 1 points).

use nalgebra::SVector;

use crate::error::{Error, Result};

/// Which sigma points to use.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SigmaPoints {
    /// Van der Merwe's scaled sigma points (filterpy `MerweScaledSigmaPoints`): 2n + 1 points,
    /// `lambda = alpha^2 (n + kappa) - n`, scale `n + lambda`.
    Merwe {
        /// Spread, usually small (1e-3).
        alpha: f64,
        /// Prior knowledge of the distribution; 2 is optimal for Gaussians.
        beta: f64,
        /// Secondary scaling, usually 0 or 3 - n.
        kappa: f64,
    },
    /// Julier's original points (filterpy `JulierSigmaPoints`): 2n + 1 points, scale `n + kappa`.
    Julier {
        /// Scaling; `n + kappa` must be positive.
        kappa: f64,
    },
    /// Moireau's simplex points (filterpy `SimplexSigmaPoints`): n + 1 points, equal weights.
    Simplex,
}

impl SigmaPoints {
    /// The paper's choice: Merwe with alpha = 1e-3, beta = 2, kappa = 0.
    pub const PAPER: Self = Self::Merwe {
        alpha: 1e-3,
        beta: 2.0,
        kappa: 0.0,
    };

    /// Number of points for a tangent dimension `n`.
    #[must_use]
    pub const fn count(&self, n: usize) -> usize {
        match self {
            Self::Merwe { .. } | Self::Julier { .. } => 2 * n + 1,
            Self::Simplex => n + 1,
        }
    }
}

/// Weights and offsets of a sigma-point set for tangent dimension `D`.
#[derive(Debug, Clone, PartialEq)]
pub struct SigmaWeights<const D: usize> {
    /// Mean weights, one per point.
    pub wm: Vec<f64>,
    /// Covariance weights, one per point.
    pub wc: Vec<f64>,
    /// The factor applied to P before its square root is taken.
    pub scale: f64,
    /// For the simplex set, the unit offsets `u_i` (columns of `sqrt(n) I*`); empty for the
    /// symmetric sets, whose offsets are `0, +e_k, -e_k`.
    pub simplex_offsets: Vec<SVector<f64, D>>,
}

impl<const D: usize> SigmaWeights<D> {
    /// Weights for `points` in dimension `D`, as filterpy computes them.
    pub fn new(points: SigmaPoints) -> Result<Self> {
        let n = D as f64;
        if D == 0 {
            return Err(Error::InvalidParameter {
                name: "D",
                value: 0.0,
                reason: "the state needs at least one dimension",
            });
        }
        match points {
            SigmaPoints::Merwe { alpha, beta, kappa } => {
                for (name, value) in [("alpha", alpha), ("beta", beta), ("kappa", kappa)] {
                    if !value.is_finite() {
                        return Err(Error::InvalidParameter {
                            name,
                            value,
                            reason: "must be finite",
                        });
                    }
                }
                let lambda = alpha * alpha * (n + kappa) - n;
                if (n + lambda).partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
                    return Err(Error::InvalidParameter {
                        name: "alpha",
                        value: alpha,
                        reason: "alpha^2 (n + kappa) must be positive",
                    });
                }
                let c = 0.5 / (n + lambda);
                let mut wm = vec![c; 2 * D + 1];
                let mut wc = vec![c; 2 * D + 1];
                if let (Some(m0), Some(c0)) = (wm.first_mut(), wc.first_mut()) {
                    *m0 = lambda / (n + lambda);
                    *c0 = lambda / (n + lambda) + (1.0 - alpha * alpha + beta);
                }
                Ok(Self {
                    wm,
                    wc,
                    scale: n + lambda,
                    simplex_offsets: Vec::new(),
                })
            }
            SigmaPoints::Julier { kappa } => {
                if !(kappa.is_finite() && n + kappa > 0.0) {
                    return Err(Error::InvalidParameter {
                        name: "kappa",
                        value: kappa,
                        reason: "n + kappa must be positive",
                    });
                }
                let mut wm = vec![0.5 / (n + kappa); 2 * D + 1];
                if let Some(w0) = wm.first_mut() {
                    *w0 = kappa / (n + kappa);
                }
                Ok(Self {
                    wc: wm.clone(),
                    wm,
                    scale: n + kappa,
                    simplex_offsets: Vec::new(),
                })
            }
            SigmaPoints::Simplex => {
                // Moireau's I*, built row by row as filterpy does, then scaled by sqrt(n).
                let lambda = n / (n + 1.0);
                let mut columns = vec![SVector::<f64, D>::zeros(); D + 1];
                let first = 1.0 / (2.0 * lambda).sqrt();
                if let [c0, c1, ..] = columns.as_mut_slice() {
                    set(c0, 0, -first);
                    set(c1, 0, first);
                }
                for d in 2..=D {
                    let df = d as f64;
                    let value = 1.0 / (lambda * df * (df + 1.0)).sqrt();
                    for (j, column) in columns.iter_mut().enumerate().take(d + 1) {
                        set(column, d - 1, if j == d { -df * value } else { value });
                    }
                }
                for column in &mut columns {
                    *column *= n.sqrt();
                }
                let w = vec![1.0 / (n + 1.0); D + 1];
                Ok(Self {
                    wm: w.clone(),
                    wc: w,
                    scale: 1.0,
                    simplex_offsets: columns,
                })
            }
        }
    }
}

fn set<const D: usize>(v: &mut SVector<f64, D>, i: usize, value: f64) {
    if let Some(x) = v.get_mut(i) {
        *x = value;
    }
}
