//! The unscented Kalman filter: predict, update, batch filtering and RTS smoothing.
//!
//! # Semantics (filterpy 2.0's `UnscentedKalmanFilter`)
//!
//! - `predict(dt, u)`: draw sigma points from `(x, P)`, pass each through `f(x, dt, u)`, take
//!   the weighted mean and `P = sum_i Wc_i r_i r_i^T + Q` with `r_i = f_i ⊟ x`; then, as
//!   filterpy does, **re-draw the sigma points from the predicted `(x, P)`**; `update` uses
//!   those, not the propagated ones. `Q` is added once per predict, not scaled by `dt`.
//! - `update(z)`: `h` of each sigma point, their mean `z_pred`, `S = sum_i Wc_i dz_i dz_i^T +
//!   R`, `Pxz = sum_i Wc_i dx_i dz_i^T`, `K = Pxz S^-1`, `x = x ⊞ K (z ⊟ z_pred)`,
//!   `P = P - K S K^T`. A second `update` without a `predict` reuses the same sigma points,
//!   as in filterpy.
//! - With a [`crate::Model`]'s defaults every mean is the plain weighted sum, every residual
//!   `a - b` and `⊞` is `+`: filterpy's default configuration.
//!
//! Where we differ on purpose: the RTS smoother propagates step `k` to `k + 1` with step
//! `k + 1`'s time step and input and uses the model's residual and add functions (filterpy's
//! uses `dts[k]`, no input, and plain `+`); `batch_filter` takes per-step inputs and time
//! steps. Every step checks its inputs and outputs and leaves the state untouched on error.

use nalgebra::{SMatrix, SVector};

use crate::error::{Error, Result, check_finite, first_non_finite};
use crate::kernel;
use crate::model::ManifoldModel;
use crate::sigma::{SigmaPoints, SigmaWeights};
use crate::sqrt::{SqrtConfig, regularised_cholesky};

/// A state estimate: mean and covariance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate<const N: usize, const D: usize> {
    /// Mean.
    pub x: SVector<f64, N>,
    /// Covariance (in the tangent space).
    pub p: SMatrix<f64, D, D>,
}

/// One step of a sequence for [`Ukf::batch_filter`] and [`Ukf::rts_smoother`]: its time
/// step, input, measurement and, optionally, its own noise (as filterpy's `batch_filter(zs,
/// Rs, dts)` and `rts_smoother(Xs, Ps, Qs, dts)` take per-step R and Q).
#[derive(Debug)]
pub struct Step<'a, U: ?Sized, const D: usize, const M: usize, const E: usize> {
    /// Time since the previous step, seconds.
    pub dt_s: f64,
    /// The process input over that interval.
    pub input: &'a U,
    /// The measurement at this step, if any (`None`: predict only).
    pub z: Option<SVector<f64, M>>,
    /// Process noise for this step (`None`: the filter's Q).
    pub q: Option<SMatrix<f64, D, D>>,
    /// Measurement noise for this step (`None`: the filter's R).
    pub r: Option<SMatrix<f64, E, E>>,
}

impl<'a, U: ?Sized, const D: usize, const M: usize, const E: usize> Step<'a, U, D, M, E> {
    /// A step with the filter's default noise.
    pub const fn new(dt_s: f64, input: &'a U, z: Option<SVector<f64, M>>) -> Self {
        Self {
            dt_s,
            input,
            z,
            q: None,
            r: None,
        }
    }
}

/// Priors and posteriors of every step of a batch.
#[derive(Debug, Clone, PartialEq)]
pub struct BatchOutput<const N: usize, const D: usize> {
    /// The predicted estimate of each step.
    pub priors: Vec<Estimate<N, D>>,
    /// The estimate after each step's update (the prior where there was no measurement).
    pub posteriors: Vec<Estimate<N, D>>,
}

/// Sigma points and safeguards of a filter.
///
/// **`UkfConfig::default()` is the paper's configuration, not filterpy's:** besides Merwe's
/// points (alpha = 1e-3, beta = 2, kappa = 0) it takes [`SqrtConfig::PAPER`], which adds
/// `1e-8 I` to the matrix whose square root draws the sigma points. For filterpy's
/// `UnscentedKalmanFilter` exactly, take [`SqrtConfig::PLAIN`] (no jitter; a failed Cholesky
/// factorisation, where filterpy would raise, is repaired and counted instead):
///
/// ```
/// use hrc_ukf::{SigmaPoints, SqrtConfig, UkfConfig};
///
/// // filterpy: MerweScaledSigmaPoints(n, alpha=1e-3, beta=2., kappa=0.)
/// let filterpy = UkfConfig { sqrt: SqrtConfig::PLAIN, ..UkfConfig::default() };
/// assert_eq!(filterpy.points, SigmaPoints::Merwe { alpha: 1e-3, beta: 2.0, kappa: 0.0 });
/// assert_eq!(filterpy.sqrt.jitter, 0.0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UkfConfig {
    /// The sigma-point set.
    pub points: SigmaPoints,
    /// The square-root safeguards.
    pub sqrt: SqrtConfig,
}

impl Default for UkfConfig {
    /// Merwe points with alpha = 1e-3, beta = 2, kappa = 0 and the `+ 1e-8 I` regulariser
    /// (the paper's configuration; filterpy's has no regulariser: [`SqrtConfig::PLAIN`]).
    fn default() -> Self {
        Self {
            points: SigmaPoints::PAPER,
            sqrt: SqrtConfig::PAPER,
        }
    }
}

/// An unscented Kalman filter with state dimension `N` (tangent `D`) and measurement
/// dimension `M` (tangent `E`); for models in ordinary vector spaces `D = N` and `E = M`
/// (see [`crate::EuclideanUkf`]).
///
/// Every buffer is allocated in [`Ukf::new`]; `predict` and `update` allocate nothing.
#[derive(Debug, Clone)]
pub struct Ukf<F, const N: usize, const D: usize, const M: usize, const E: usize>
where
    F: ManifoldModel<N, D, M, E>,
{
    model: F,
    config: UkfConfig,
    weights: SigmaWeights<D>,
    x: SVector<f64, N>,
    p: SMatrix<f64, D, D>,
    q: SMatrix<f64, D, D>,
    r: SMatrix<f64, E, E>,
    sigmas: Vec<SVector<f64, N>>,
    sigmas_h: Vec<SVector<f64, M>>,
    dx: Residuals<D>,
    dz: Residuals<E>,
    sigmas_ready: bool,
    repairs: u64,
    innovation: SVector<f64, E>,
    innovation_cov: SMatrix<f64, E, E>,
    gain: SMatrix<f64, D, E>,
}

impl<F, const N: usize, const D: usize, const M: usize, const E: usize> Ukf<F, N, D, M, E>
where
    F: ManifoldModel<N, D, M, E>,
{
    /// A filter starting at `(x0, p0)` with process noise `q` and measurement noise `r`.
    pub fn new(
        model: F,
        x0: SVector<f64, N>,
        p0: SMatrix<f64, D, D>,
        q: SMatrix<f64, D, D>,
        r: SMatrix<f64, E, E>,
        config: UkfConfig,
    ) -> Result<Self> {
        config.sqrt.validate()?;
        check_finite("initial state x0", x0.as_slice().iter())?;
        check_finite("initial covariance P0", p0.as_slice().iter())?;
        check_finite("process noise Q", q.as_slice().iter())?;
        check_finite("measurement noise R", r.as_slice().iter())?;
        let weights = SigmaWeights::new(config.points)?;
        let count = config.points.count(D);
        Ok(Self {
            model,
            config,
            weights,
            x: x0,
            p: p0,
            q,
            r,
            sigmas: Vec::with_capacity(count),
            sigmas_h: vec![SVector::zeros(); count],
            dx: Residuals::new(count),
            dz: Residuals::new(count),
            sigmas_ready: false,
            repairs: 0,
            innovation: SVector::zeros(),
            innovation_cov: SMatrix::zeros(),
            gain: SMatrix::zeros(),
        })
    }

    /// The state mean.
    pub const fn x(&self) -> &SVector<f64, N> {
        &self.x
    }
    /// The state covariance.
    pub const fn p(&self) -> &SMatrix<f64, D, D> {
        &self.p
    }
    /// The estimate `(x, P)`.
    pub fn estimate(&self) -> Estimate<N, D> {
        Estimate {
            x: self.x,
            p: self.p,
        }
    }
    /// Replaces the state and its covariance (and forgets the sigma points).
    pub fn set_state(&mut self, x: SVector<f64, N>, p: SMatrix<f64, D, D>) -> Result<()> {
        check_finite("state x", x.as_slice().iter())?;
        check_finite("covariance P", p.as_slice().iter())?;
        self.x = x;
        self.p = p;
        self.sigmas_ready = false;
        Ok(())
    }
    /// The default process noise.
    pub const fn q(&self) -> &SMatrix<f64, D, D> {
        &self.q
    }
    /// The default measurement noise.
    pub const fn r(&self) -> &SMatrix<f64, E, E> {
        &self.r
    }
    /// The model.
    pub const fn model(&self) -> &F {
        &self.model
    }
    /// The configuration.
    pub const fn config(&self) -> &UkfConfig {
        &self.config
    }
    /// The sigma-point weights.
    pub const fn weights(&self) -> &SigmaWeights<D> {
        &self.weights
    }
    /// The current sigma points (after `predict`: drawn from the predicted estimate).
    pub fn sigma_points(&self) -> &[SVector<f64, N>] {
        &self.sigmas
    }
    /// How many times a square root needed the eigenvalue repair.
    pub const fn repairs(&self) -> u64 {
        self.repairs
    }
    /// The last update's innovation `z ⊟ z_pred`.
    pub const fn innovation(&self) -> &SVector<f64, E> {
        &self.innovation
    }
    /// The last update's innovation covariance `S`.
    pub const fn innovation_covariance(&self) -> &SMatrix<f64, E, E> {
        &self.innovation_cov
    }
    /// The last update's gain `K`.
    pub const fn gain(&self) -> &SMatrix<f64, D, E> {
        &self.gain
    }

    /// Draws the sigma points of `(x, p)` into `out`.
    fn draw(
        model: &F,
        weights: &SigmaWeights<D>,
        sqrt: &SqrtConfig,
        x: &SVector<f64, N>,
        p: &SMatrix<f64, D, D>,
        repairs: &mut u64,
        out: &mut Vec<SVector<f64, N>>,
    ) -> Result<()> {
        let mut repaired = false;
        let l = regularised_cholesky(
            &(p * weights.scale),
            sqrt,
            "covariance for sigma points",
            &mut repaired,
        )?;
        *repairs += u64::from(repaired);
        out.clear();
        if weights.simplex_offsets.is_empty() {
            out.push(*x);
            for k in 0..D {
                out.push(model.state_add(x, &l.column(k).into_owned()));
            }
            for k in 0..D {
                out.push(model.state_add(x, &(-l.column(k))));
            }
        } else {
            for u in &weights.simplex_offsets {
                out.push(model.state_add(x, &(l * u)));
            }
        }
        for (sigma, s) in out.iter().enumerate() {
            if let Some(index) = first_non_finite(s.as_slice().iter()) {
                return Err(Error::NonFiniteModelOutput {
                    function: "state_add",
                    sigma,
                    index,
                });
            }
        }
        Ok(())
    }

    /// Predicts over `dt_s` with input `u` and the default `Q`.
    pub fn predict(&mut self, dt_s: f64, u: &F::Input) -> Result<()> {
        self.predict_with(dt_s, u, None)
    }

    /// Predicts with an optional per-call process noise (replacing the default for this call).
    pub fn predict_with(
        &mut self,
        dt_s: f64,
        u: &F::Input,
        q: Option<&SMatrix<f64, D, D>>,
    ) -> Result<()> {
        check_finite("time step dt_s", [dt_s].iter())?;
        let q = match q {
            Some(q) => {
                check_finite("process noise Q", q.as_slice().iter())?;
                *q
            }
            None => self.q,
        };
        let mut repairs = self.repairs;
        // The buffer is overwritten from here on: until the end, it holds no points that an
        // update could use.
        self.sigmas_ready = false;
        Self::draw(
            &self.model,
            &self.weights,
            &self.config.sqrt,
            &self.x,
            &self.p,
            &mut repairs,
            &mut self.sigmas,
        )?;
        for (i, s) in self.sigmas.iter_mut().enumerate() {
            *s = self.model.process(s, dt_s, u);
            if let Some(index) = first_non_finite(s.as_slice().iter()) {
                return Err(Error::NonFiniteModelOutput {
                    function: "process function f",
                    sigma: i,
                    index,
                });
            }
        }
        let mut x = self.model.state_mean(&self.sigmas, &self.weights.wm);
        for (i, (s, &w)) in self.sigmas.iter().zip(&self.weights.wc).enumerate() {
            self.dx.set(i, &self.model.state_residual(s, &x), w);
        }
        let p = self.dx.covariance_with(&self.dx) + q;
        self.model.normalise_prior(&mut x);
        if let Some(index) = first_non_finite(x.as_slice().iter().chain(p.as_slice().iter())) {
            return Err(Error::NonFinite {
                what: "predicted estimate (x, then P by columns)",
                index,
            });
        }
        Self::draw(
            &self.model,
            &self.weights,
            &self.config.sqrt,
            &x,
            &p,
            &mut repairs,
            &mut self.sigmas,
        )?;
        self.x = x;
        self.p = p;
        self.repairs = repairs;
        self.sigmas_ready = true;
        Ok(())
    }

    /// Updates with measurement `z` and the default `R`.
    pub fn update(&mut self, z: &SVector<f64, M>) -> Result<()> {
        self.update_with(z, None)
    }

    /// Updates with an optional per-call measurement noise.
    pub fn update_with(
        &mut self,
        z: &SVector<f64, M>,
        r: Option<&SMatrix<f64, E, E>>,
    ) -> Result<()> {
        if !self.sigmas_ready {
            return Err(Error::UpdateBeforePredict);
        }
        check_finite("measurement z", z.as_slice().iter())?;
        let r = match r {
            Some(r) => {
                check_finite("measurement noise R", r.as_slice().iter())?;
                *r
            }
            None => self.r,
        };
        for (i, (h, s)) in self.sigmas_h.iter_mut().zip(&self.sigmas).enumerate() {
            *h = self.model.measure(s);
            if let Some(index) = first_non_finite(h.as_slice().iter()) {
                return Err(Error::NonFiniteModelOutput {
                    function: "measurement function h",
                    sigma: i,
                    index,
                });
            }
        }
        let zp = self
            .model
            .measurement_mean(&self.sigmas_h, &self.weights.wm);
        for (i, (h, &w)) in self.sigmas_h.iter().zip(&self.weights.wc).enumerate() {
            self.dz.set(i, &self.model.measurement_residual(h, &zp), w);
        }
        let s = self.dz.covariance_with(&self.dz) + r;
        for (i, (sx, &w)) in self.sigmas.iter().zip(&self.weights.wc).enumerate() {
            self.dx.set(i, &self.model.state_residual(sx, &self.x), w);
        }
        let pxz = self.dx.covariance_with(&self.dz);
        // K^T = S^-1 Pxz^T; then K S K^T = Pxz K^T.
        let kt = solve_gain_transposed(&s, &pxz).ok_or(Error::NotPositiveDefinite {
            which: "innovation covariance S",
        })?;
        let y = self.model.measurement_residual(z, &zp);
        let x = self.model.state_add(&self.x, &kt.tr_mul(&y));
        let mut p = self.p;
        if D * D * E < kernel::MIN_MULADDS {
            p -= pxz * kt;
        } else {
            kernel::sub_product::<D>(p.as_mut_slice(), pxz.as_slice(), kt.as_slice(), E, D);
        }
        if let Some(index) = first_non_finite(x.as_slice().iter().chain(p.as_slice().iter())) {
            return Err(Error::NonFinite {
                what: "updated estimate (x, then P by columns)",
                index,
            });
        }
        self.x = x;
        self.p = p;
        self.innovation = y;
        self.innovation_cov = s;
        self.gain = kt.transpose();
        Ok(())
    }

    /// Filters a whole sequence from the current state: for each step, predict with its
    /// `dt_s` and input, then update with its measurement if it has one.
    pub fn batch_filter<'a, I>(&mut self, steps: I) -> Result<BatchOutput<N, D>>
    where
        I: IntoIterator<Item = Step<'a, F::Input, D, M, E>>,
        F::Input: 'a,
    {
        let steps = steps.into_iter();
        let mut out = BatchOutput {
            priors: Vec::with_capacity(steps.size_hint().0),
            posteriors: Vec::with_capacity(steps.size_hint().0),
        };
        for step in steps {
            self.predict_with(step.dt_s, step.input, step.q.as_ref())?;
            out.priors.push(self.estimate());
            if let Some(z) = &step.z {
                self.update_with(z, step.r.as_ref())?;
            }
            out.posteriors.push(self.estimate());
        }
        Ok(out)
    }

    /// The unscented Rauch-Tung-Striebel smoother (Särkkä 2008) over filtered `posteriors`;
    /// `steps[k]` is the step that led to `posteriors[k]` (its `dt_s` and input are used to
    /// propagate `k - 1` to `k`, with its Q if it has one; measurements are ignored). Uses the
    /// model's mean, residual and add functions.
    pub fn rts_smoother(
        &self,
        posteriors: &[Estimate<N, D>],
        steps: &[Step<'_, F::Input, D, M, E>],
    ) -> Result<Vec<Estimate<N, D>>> {
        if steps.len() != posteriors.len() {
            return Err(Error::LengthMismatch {
                what: "steps",
                got: steps.len(),
                expected: posteriors.len(),
            });
        }
        let count = self.config.points.count(D);
        let mut smoothed = posteriors.to_vec();
        let mut sigmas = Vec::with_capacity(count);
        let mut propagated = Vec::with_capacity(count);
        let mut dx_f = Residuals::<D>::new(count);
        let mut dx_s = Residuals::<D>::new(count);
        let mut repairs = 0;
        for k in (0..posteriors.len().saturating_sub(1)).rev() {
            let (Some(filtered), Some(next_step)) = (posteriors.get(k), steps.get(k + 1)) else {
                continue;
            };
            let next = smoothed.get(k + 1).copied().unwrap_or(*filtered);
            Self::draw(
                &self.model,
                &self.weights,
                &self.config.sqrt,
                &filtered.x,
                &filtered.p,
                &mut repairs,
                &mut sigmas,
            )?;
            propagated.clear();
            for (i, s) in sigmas.iter().enumerate() {
                let f = self.model.process(s, next_step.dt_s, next_step.input);
                if let Some(index) = first_non_finite(f.as_slice().iter()) {
                    return Err(Error::NonFiniteModelOutput {
                        function: "process function f",
                        sigma: i,
                        index,
                    });
                }
                propagated.push(f);
            }
            let xb = self.model.state_mean(&propagated, &self.weights.wm);
            let wc = &self.weights.wc;
            for (i, ((f, s), &w)) in propagated.iter().zip(&sigmas).zip(wc).enumerate() {
                dx_f.set(i, &self.model.state_residual(f, &xb), w);
                dx_s.set(i, &self.model.state_residual(s, &filtered.x), w);
            }
            let pb = dx_f.covariance_with(&dx_f) + next_step.q.unwrap_or(self.q);
            let c = dx_s.covariance_with(&dx_f);
            // The smoother gain G = C Pb^-1 is solved as the filter's gain is.
            let g = solve_gain_transposed(&pb, &c)
                .ok_or(Error::NotPositiveDefinite {
                    which: "smoother predicted covariance",
                })?
                .transpose();
            let x = self
                .model
                .state_add(&filtered.x, &(g * self.model.state_residual(&next.x, &xb)));
            let p = filtered.p + g * (next.p - pb) * g.transpose();
            if let Some(index) = first_non_finite(x.as_slice().iter().chain(p.as_slice().iter())) {
                let source = Box::new(Error::NonFinite {
                    what: "smoothed estimate (x, then P by columns)",
                    index,
                });
                return Err(Error::AtStep {
                    k: i64::try_from(k).unwrap_or(i64::MAX),
                    source,
                });
            }
            if let Some(slot) = smoothed.get_mut(k) {
                *slot = Estimate { x, p };
            }
        }
        Ok(smoothed)
    }
}

/// Residuals of the sigma points, kept twice so that each covariance is one matrix product:
/// as weighted columns (`w_i r_i`, a K x count column-major buffer) and as rows (`r_i^T`, a
/// count x K column-major buffer). The products run on [`kernel::product`], allocation-free in
/// the steady state (the crate's allocation test).
#[derive(Debug, Clone)]
struct Residuals<const K: usize> {
    count: usize,
    weighted_columns: Vec<f64>,
    rows: Vec<f64>,
}

impl<const K: usize> Residuals<K> {
    fn new(count: usize) -> Self {
        Self {
            count,
            weighted_columns: vec![0.0; K * count],
            rows: vec![0.0; K * count],
        }
    }

    #[inline]
    fn set(&mut self, i: usize, r: &SVector<f64, K>, w: f64) {
        if i >= self.count {
            return;
        }
        if let Some(column) = self.weighted_columns.get_mut(i * K..(i + 1) * K) {
            for (c, &v) in column.iter_mut().zip(r.as_slice().iter()) {
                *c = w * v;
            }
        }
        for (k, &v) in r.as_slice().iter().enumerate() {
            if let Some(cell) = self.rows.get_mut(k * self.count + i) {
                *cell = v;
            }
        }
    }

    /// `sum_i w_i a_i b_i^T` with `a` = self (weighted) and `b` = other.
    #[inline]
    fn covariance_with<const C: usize>(&self, other: &Residuals<C>) -> SMatrix<f64, K, C> {
        let mut m = SMatrix::<f64, K, C>::zeros();
        kernel::product::<K>(
            m.as_mut_slice(),
            &self.weighted_columns,
            &other.rows,
            self.count.min(other.count),
            C,
        );
        m
    }
}

/// The transposed gain `K^T = S^-1 Pxz^T`, from `S = L L^T` by two triangular solves with
/// all of `Pxz^T`'s columns at once (nalgebra's for small sizes, [`kernel`]'s by columns of
/// `Pxz` above). A matrix `S` that is not numerically SPD falls back to its inverse.
fn solve_gain_transposed<const D: usize, const E: usize>(
    s: &SMatrix<f64, E, E>,
    pxz: &SMatrix<f64, D, E>,
) -> Option<SMatrix<f64, E, D>> {
    let mut kt = pxz.transpose();
    match s.cholesky() {
        Some(chol) if D * E * E < kernel::MIN_MULADDS => chol.solve_mut(&mut kt),
        Some(chol) => {
            // K = Pxz S^-1 by columns of Pxz (contiguous), then transposed.
            let mut k = *pxz;
            kernel::solve_right_cholesky::<D>(k.as_mut_slice(), chol.l_dirty().as_slice(), E);
            kt = k.transpose();
        }
        None => kt = s.try_inverse()? * kt,
    }
    Some(kt).filter(|k| k.as_slice().iter().all(|v| v.is_finite()))
}
