//! The user's model: process and measurement functions, and the state-space operations that
//! let states and measurements live on manifolds (angles, quaternions).

use nalgebra::SVector;

/// A model in ordinary vector spaces, with filterpy's hooks.
///
/// `N` is the state dimension, `M` the measurement dimension. Every hook has filterpy's
/// default: plain weighted means (`x_mean_fn`, `z_mean_fn`), `a - b` residuals (`residual_x`,
/// `residual_z`) and `x + dx` (`state_add`, which filterpy also uses to draw sigma points as
/// its `subtract`). Override them for angles that wrap; for a state whose covariance lives in a
/// space of another dimension (unit quaternions), implement [`ManifoldModel`] instead.
pub trait Model<const N: usize, const M: usize> {
    /// The per-step input `u` of the process function (use `()` for none).
    type Input: ?Sized;

    /// The process function `f(x, dt, u)`.
    fn process(&self, x: &SVector<f64, N>, dt_s: f64, u: &Self::Input) -> SVector<f64, N>;

    /// The measurement function `h(x)`.
    fn measure(&self, x: &SVector<f64, N>) -> SVector<f64, M>;

    /// Weighted mean of state sigma points (filterpy `x_mean_fn`).
    fn state_mean(&self, sigmas: &[SVector<f64, N>], wm: &[f64]) -> SVector<f64, N> {
        weighted_sum(sigmas, wm)
    }

    /// Weighted mean of measurement sigma points (filterpy `z_mean_fn`).
    fn measurement_mean(&self, sigmas: &[SVector<f64, M>], wm: &[f64]) -> SVector<f64, M> {
        weighted_sum(sigmas, wm)
    }

    /// `a - b` in state space (filterpy `residual_x`).
    fn state_residual(&self, a: &SVector<f64, N>, b: &SVector<f64, N>) -> SVector<f64, N> {
        a - b
    }

    /// `a - b` in measurement space (filterpy `residual_z`).
    fn measurement_residual(&self, a: &SVector<f64, M>, b: &SVector<f64, M>) -> SVector<f64, M> {
        a - b
    }

    /// `x + dx` (filterpy `state_add`).
    fn state_add(&self, x: &SVector<f64, N>, dx: &SVector<f64, N>) -> SVector<f64, N> {
        x + dx
    }

    /// Called on the predicted mean before the update's sigma points are drawn from it
    /// (e.g. to normalise quaternions); filterpy does nothing here.
    fn normalise_prior(&self, _x: &mut SVector<f64, N>) {}
}

/// A model whose state (dimension `N`) has a tangent space of dimension `D`, in which the
/// covariance lives, and whose measurement (dimension `M`) has a tangent space of dimension
/// `E`. Every [`Model`] is a `ManifoldModel<N, N, M, M>`.
pub trait ManifoldModel<const N: usize, const D: usize, const M: usize, const E: usize> {
    /// The per-step input of the process function.
    type Input: ?Sized;

    /// The process function `f(x, dt, u)`.
    fn process(&self, x: &SVector<f64, N>, dt_s: f64, u: &Self::Input) -> SVector<f64, N>;
    /// The measurement function `h(x)`.
    fn measure(&self, x: &SVector<f64, N>) -> SVector<f64, M>;
    /// Weighted mean of state sigma points on the manifold (weights may be negative).
    fn state_mean(&self, sigmas: &[SVector<f64, N>], wm: &[f64]) -> SVector<f64, N>;
    /// Weighted mean of measurement sigma points.
    fn measurement_mean(&self, sigmas: &[SVector<f64, M>], wm: &[f64]) -> SVector<f64, M>;
    /// `a ⊟ b`: the tangent vector at `b` that leads to `a`.
    fn state_residual(&self, a: &SVector<f64, N>, b: &SVector<f64, N>) -> SVector<f64, D>;
    /// `a ⊟ b` in measurement space.
    fn measurement_residual(&self, a: &SVector<f64, M>, b: &SVector<f64, M>) -> SVector<f64, E>;
    /// `x ⊞ dx`.
    fn state_add(&self, x: &SVector<f64, N>, dx: &SVector<f64, D>) -> SVector<f64, N>;
    /// Called on the predicted mean before the update's sigma points are drawn from it.
    fn normalise_prior(&self, _x: &mut SVector<f64, N>) {}
}

impl<T, const N: usize, const M: usize> ManifoldModel<N, N, M, M> for T
where
    T: Model<N, M>,
{
    type Input = T::Input;
    fn process(&self, x: &SVector<f64, N>, dt_s: f64, u: &Self::Input) -> SVector<f64, N> {
        Model::process(self, x, dt_s, u)
    }
    fn measure(&self, x: &SVector<f64, N>) -> SVector<f64, M> {
        Model::measure(self, x)
    }
    fn state_mean(&self, sigmas: &[SVector<f64, N>], wm: &[f64]) -> SVector<f64, N> {
        Model::state_mean(self, sigmas, wm)
    }
    fn measurement_mean(&self, sigmas: &[SVector<f64, M>], wm: &[f64]) -> SVector<f64, M> {
        Model::measurement_mean(self, sigmas, wm)
    }
    fn state_residual(&self, a: &SVector<f64, N>, b: &SVector<f64, N>) -> SVector<f64, N> {
        Model::state_residual(self, a, b)
    }
    fn measurement_residual(&self, a: &SVector<f64, M>, b: &SVector<f64, M>) -> SVector<f64, M> {
        Model::measurement_residual(self, a, b)
    }
    fn state_add(&self, x: &SVector<f64, N>, dx: &SVector<f64, N>) -> SVector<f64, N> {
        Model::state_add(self, x, dx)
    }
    fn normalise_prior(&self, x: &mut SVector<f64, N>) {
        Model::normalise_prior(self, x);
    }
}

/// `sum_i w_i s_i`, in order (filterpy's `np.dot(Wm, sigmas)`).
#[must_use]
#[inline]
pub fn weighted_sum<const K: usize>(sigmas: &[SVector<f64, K>], w: &[f64]) -> SVector<f64, K> {
    let mut sum = SVector::<f64, K>::zeros();
    for (s, &wi) in sigmas.iter().zip(w) {
        sum.axpy(wi, s, 1.0);
    }
    sum
}
