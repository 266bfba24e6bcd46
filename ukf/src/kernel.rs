//! The dense arithmetic of the hot path on column-major slices: the product `out = A B` (and
//! `out -= A B`) behind every sigma-point covariance, and the joint filter's gain solve
//! `X = B S^-1` from the Cholesky factor of `S`.
//!
//! Why hand-written: these matrices have a few tens of rows and columns, too small for a
//! blocked GEMM library to help (faer, used before, cost most of the crate's compile time) and
//! too large for nalgebra's unfused fixed-size loops to be fast. Each product element is
//! `fma(a_k, b_k, ...fma(a_0, b_0, 0))`, summed in order in registers: the order and rounding
//! of faer's small-matrix kernels (nano-gemm) on processors with FMA, so the per-body and
//! quaternion filters give the results they gave with faer bit for bit; a fused multiply-add
//! rounds once wherever it runs, so they are also the same on every processor. `pulp`
//! compiles the loops for AVX2 + FMA and picks that or the portable version at run time,
//! without unsafe code here.

use pulp::{Arch, Simd, WithSimd};

/// Below this many multiply-adds (`m n k`) the covariance update and the gain solve use
/// nalgebra's fixed-size routines, whose call overhead is lower.
pub(crate) const MIN_MULADDS: usize = 8 * 1024;

/// `out = A B` with `A` `M x k`, `B` `k x n`, `out` `M x n`, all column-major. Slices shorter
/// than their shape leave the rest of `out` as it is. `M` is a constant so that a column's
/// sums stay in registers.
pub(crate) fn product<const M: usize>(out: &mut [f64], a: &[f64], b: &[f64], k: usize, n: usize) {
    Arch::new().dispatch(Product::<M> {
        out,
        a,
        b,
        k,
        n,
        subtract: false,
    });
}

/// `out = out - A B` (shapes as [`product`]); `A B` is summed first and then subtracted.
pub(crate) fn sub_product<const M: usize>(
    out: &mut [f64],
    a: &[f64],
    b: &[f64],
    k: usize,
    n: usize,
) {
    Arch::new().dispatch(Product::<M> {
        out,
        a,
        b,
        k,
        n,
        subtract: true,
    });
}

struct Product<'a, const M: usize> {
    out: &'a mut [f64],
    a: &'a [f64],
    b: &'a [f64],
    k: usize,
    n: usize,
    subtract: bool,
}

impl<const M: usize> WithSimd for Product<'_, M> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: Simd>(self, _simd: S) {
        let Self {
            out,
            a,
            b,
            k,
            n,
            subtract,
        } = self;
        if M == 0 {
            return;
        }
        let columns = out.chunks_exact_mut(M).take(n);
        if k == 0 {
            if !subtract {
                columns.for_each(|c| c.fill(0.0));
            }
            return;
        }
        for (out_col, b_col) in columns.zip(b.chunks_exact(k)) {
            let mut acc = [0.0; M];
            for (a_col, &bd) in a.chunks_exact(M).zip(b_col) {
                let Ok(a_col) = <&[f64; M]>::try_from(a_col) else {
                    continue;
                };
                for (s, &ad) in acc.iter_mut().zip(a_col) {
                    *s = ad.mul_add(bd, *s);
                }
            }
            for (o, &s) in out_col.iter_mut().zip(&acc) {
                *o = if subtract { *o - s } else { s };
            }
        }
    }
}

/// Overwrites `b` (`M x e`, column-major) with `X = B S^-1`, given the lower Cholesky factor
/// `l` of `S = L L^T` (`e x e`, column-major; only its lower triangle is read). Two
/// triangular solves by columns, `X L^T = B` then `Y L = X`, each column update a fused
/// `axpy` over `M` contiguous values.
pub(crate) fn solve_right_cholesky<const M: usize>(b: &mut [f64], l: &[f64], e: usize) {
    Arch::new().dispatch(SolveRight::<M> { b, l, e });
}

struct SolveRight<'a, const M: usize> {
    b: &'a mut [f64],
    l: &'a [f64],
    e: usize,
}

impl<const M: usize> WithSimd for SolveRight<'_, M> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: Simd>(self, _simd: S) {
        let Self { b, l, e } = self;
        if M == 0 || b.len() < M * e || l.len() < e * e {
            return;
        }
        let at = |row: usize, col: usize| l.get(col * e + row).copied().unwrap_or(1.0);
        // X L^T = B: column j of X from the columns before it.
        for j in 0..e {
            let (done, rest) = b.split_at_mut(j * M);
            let Some(Ok(col)) = rest.get_mut(..M).map(<&mut [f64; M]>::try_from) else {
                return;
            };
            let mut c = *col;
            for (k, x_k) in done.chunks_exact(M).enumerate() {
                let factor = at(j, k);
                for (c, &x) in c.iter_mut().zip(x_k) {
                    *c = x.mul_add(-factor, *c);
                }
            }
            let diagonal = at(j, j);
            for (o, c) in col.iter_mut().zip(c) {
                *o = c / diagonal;
            }
        }
        // Y L = X: column j of Y from the columns after it.
        for j in (0..e).rev() {
            let (head, done) = b.split_at_mut((j + 1) * M);
            let Some(Ok(col)) = head.get_mut(j * M..).map(<&mut [f64; M]>::try_from) else {
                return;
            };
            let mut c = *col;
            for (offset, y_k) in done.chunks_exact(M).enumerate() {
                let factor = at(j + 1 + offset, j);
                for (c, &y) in c.iter_mut().zip(y_k) {
                    *c = y.mul_add(-factor, *c);
                }
            }
            let diagonal = at(j, j);
            for (o, c) in col.iter_mut().zip(c) {
                *o = c / diagonal;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use nalgebra::SMatrix;

    use super::*;

    /// Deterministic values in [-1, 1).
    fn values<const R: usize, const C: usize>(seed: u64) -> SMatrix<f64, R, C> {
        let mut state = seed;
        SMatrix::from_fn(|_, _| {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1);
            (state >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        })
    }

    #[test]
    fn products_equal_nalgebra() {
        let a = values::<30, 61>(1);
        let b = values::<61, 21>(2);
        let mut out = SMatrix::<f64, 30, 21>::zeros();
        product::<30>(out.as_mut_slice(), a.as_slice(), b.as_slice(), 61, 21);
        assert!((out - a * b).amax() < 1e-12);
        let mut p = values::<30, 30>(3);
        let expected = p - a * a.transpose();
        sub_product::<30>(
            p.as_mut_slice(),
            a.as_slice(),
            a.transpose().as_slice(),
            61,
            30,
        );
        assert!((p - expected).amax() < 1e-12);
    }

    #[test]
    fn the_right_solve_equals_nalgebra() {
        let m = values::<21, 21>(4);
        let s = m * m.transpose() + SMatrix::<f64, 21, 21>::identity();
        let pxz = values::<30, 21>(5);
        let chol = s.cholesky().unwrap();
        let mut k = pxz;
        solve_right_cholesky::<30>(k.as_mut_slice(), chol.l_dirty().as_slice(), 21);
        let expected = chol.solve(&pxz.transpose()).transpose();
        assert!((k - expected).amax() < 1e-12, "{}", (k - expected).amax());
    }
}
