//! The one dense product of the hot path: `out = A B` (and `out -= A B`) on column-major
//! slices, every element summed in order with fused multiply-adds.
//!
//! Why hand-written: the sigma-point covariances are products of a few tens of rows and
//! columns, too small for a blocked GEMM library to help and too large for nalgebra's
//! unfused fixed-size loops to be fast. Each element is `fma(a_k, b_k, ...fma(a_0, b_0, 0))`,
//! the order and rounding of faer's small-matrix kernels (nano-gemm) on processors with FMA,
//! which the crate used before, so the filter's results stay bit for bit what they were
//! there; here they are also the same on every processor, since a fused multiply-add rounds
//! once wherever it runs. `pulp` compiles the loops for the processor's instruction set
//! (AVX2 + FMA, AVX-512) and picks one at run time, without unsafe code here.

use pulp::{Arch, Simd, WithSimd};

/// Below this many multiply-adds (`m n k`) the covariance update uses nalgebra's fixed-size
/// product, whose call overhead is lower.
pub(crate) const MIN_MULADDS: usize = 8 * 1024;

/// `out = A B` with `A` `m x k`, `B` `k x n`, `out` `m x n`, all column-major. Slices shorter
/// than their shape leave the rest of `out` as it is.
pub(crate) fn product(out: &mut [f64], a: &[f64], b: &[f64], m: usize, k: usize, n: usize) {
    Arch::new().dispatch(Product {
        out,
        a,
        b,
        m,
        k,
        n,
        subtract: false,
    });
}

/// `out = out - A B` (shapes as [`product`]); `A B` is summed first and then subtracted.
pub(crate) fn sub_product(out: &mut [f64], a: &[f64], b: &[f64], m: usize, k: usize, n: usize) {
    Arch::new().dispatch(Product {
        out,
        a,
        b,
        m,
        k,
        n,
        subtract: true,
    });
}

struct Product<'a> {
    out: &'a mut [f64],
    a: &'a [f64],
    b: &'a [f64],
    m: usize,
    k: usize,
    n: usize,
    subtract: bool,
}

impl WithSimd for Product<'_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: Simd>(self, _simd: S) {
        let Self {
            out,
            a,
            b,
            m,
            k,
            n,
            subtract,
        } = self;
        if m == 0 {
            return;
        }
        if k == 0 {
            if !subtract {
                out.iter_mut().take(m * n).for_each(|o| *o = 0.0);
            }
            return;
        }
        for (out_col, b_col) in out.chunks_exact_mut(m).zip(b.chunks_exact(k)).take(n) {
            // Rows in blocks that fit the stack buffer: each element is still summed over
            // the whole depth in order.
            for (block, out_rows) in out_col.chunks_mut(BLOCK_ROWS).enumerate() {
                let first = block * BLOCK_ROWS;
                let mut acc = [0.0; BLOCK_ROWS];
                let (acc, _) = acc.split_at_mut(out_rows.len());
                for (a_col, &bd) in a.chunks_exact(m).zip(b_col) {
                    let a_rows = a_col.get(first..first + acc.len()).unwrap_or(&[]);
                    for (s, &ad) in acc.iter_mut().zip(a_rows) {
                        *s = ad.mul_add(bd, *s);
                    }
                }
                for (o, &s) in out_rows.iter_mut().zip(acc.iter()) {
                    *o = if subtract { *o - s } else { s };
                }
            }
        }
    }
}

/// Rows of an output column summed at once on the stack (the largest tangent dimension of
/// the trackers is 30, so their columns are one block).
const BLOCK_ROWS: usize = 32;
