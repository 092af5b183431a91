//! Dense kernels on caller slices. Matrices are column-major `n × n` with the
//! lower triangle used, unless a function says otherwise.
//!
//! Determinism: every reduction runs in one fixed order (four interleaved
//! partial sums combined as `(s0 + s1) + (s2 + s3)`), with no fused
//! multiply-add, so the bits are the same on every target.

/// Correctly rounded square root (IEEE 754), the same bits on every target.
#[inline]
pub(crate) fn sqrt(x: f64) -> f64 {
    libm::sqrt(x)
}

/// `Σ a_i b_i` in a fixed, target-independent order.
///
/// Written over exact chunks (no index bounds checks in the loop); the
/// operations and their order are those of the indexed form: four partial
/// sums over the full chunks, the tail into the first, then
/// `(s0 + s1) + (s2 + s3)`.
#[inline]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    debug_assert_eq!(a.len(), b.len());
    let b = &b[..a.len()];
    let mut s = [0.0f64; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ta, tb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        s[0] += x[0] * y[0];
        s[1] += x[1] * y[1];
        s[2] += x[2] * y[2];
        s[3] += x[3] * y[3];
    }
    for (x, y) in ta.iter().zip(tb) {
        s[0] += x * y;
    }
    (s[0] + s[1]) + (s[2] + s[3])
}

/// `y += alpha · x`.
#[inline]
pub(crate) fn axpy(alpha: f64, x: &[f64], y: &mut [f64]) {
    debug_assert_eq!(x.len(), y.len());
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += alpha * *xi;
    }
}

/// ∞-norm of a slice.
#[inline]
pub(crate) fn norm_inf(a: &[f64]) -> f64 {
    a.iter().fold(0.0f64, |m, v| {
        let v = v.abs();
        if v > m {
            v
        } else {
            m
        }
    })
}

/// `y += f[0]·x[0] + f[1]·x[1] + …`, one term after the other per element:
/// the same bits as that many [`axpy`] calls, with one pass over `y`.
#[inline]
pub(crate) fn axpy4(f: [f64; 4], x: [&[f64]; 4], y: &mut [f64]) {
    let n = y.len();
    let (x0, x1, x2, x3) = (&x[0][..n], &x[1][..n], &x[2][..n], &x[3][..n]);
    for i in 0..n {
        let mut v = y[i];
        v += f[0] * x0[i];
        v += f[1] * x1[i];
        v += f[2] * x2[i];
        v += f[3] * x3[i];
        y[i] = v;
    }
}

/// In-place Cholesky `A = L Lᵀ` of the lower triangle of column-major `a`
/// (`n × n`). The strict upper triangle is not read.
///
/// Right-looking, in panels of four columns whose update of the trailing
/// columns is fused into one pass ([`axpy4`]); every element sees the same
/// operations in the same order as the unblocked algorithm.
///
/// # Errors
/// The index of the first pivot that is not positive and finite.
pub(crate) fn cholesky(a: &mut [f64], n: usize) -> Result<(), usize> {
    debug_assert_eq!(a.len(), n * n);
    let mut j0 = 0;
    while j0 < n {
        let jb = (n - j0).min(4);
        // the panel, unblocked
        for j in j0..j0 + jb {
            let (left, right) = a.split_at_mut((j + 1) * n);
            let col = &mut left[j * n..];
            let d = col[j];
            if !(d > 0.0 && d.is_finite()) {
                return Err(j);
            }
            let d = sqrt(d);
            col[j] = d;
            let inv = 1.0 / d;
            for v in &mut col[j + 1..] {
                *v *= inv;
            }
            for kk in (j + 1)..(j0 + jb) {
                let l = col[kk];
                if l != 0.0 {
                    let ck = &mut right[(kk - j - 1) * n..(kk - j) * n];
                    axpy(-l, &col[kk..], &mut ck[kk..]);
                }
            }
        }
        // the trailing columns, four pivots per pass
        let (panel, rest) = a.split_at_mut((j0 + jb) * n);
        let cols = |c: usize| &panel[(j0 + c.min(jb - 1)) * n..(j0 + c.min(jb - 1) + 1) * n];
        for kk in (j0 + jb)..n {
            let ck = &mut rest[(kk - j0 - jb) * n..(kk - j0 - jb + 1) * n];
            let mut f = [0.0f64; 4];
            for c in 0..jb {
                f[c] = -cols(c)[kk];
            }
            if f.iter().all(|v| *v == 0.0) {
                continue;
            }
            axpy4(
                f,
                [
                    &cols(0)[kk..],
                    &cols(1)[kk..],
                    &cols(2)[kk..],
                    &cols(3)[kk..],
                ],
                &mut ck[kk..],
            );
        }
        j0 += jb;
    }
    Ok(())
}

/// Solves `L w = w` in place (forward substitution), `L` from [`cholesky`].
pub(crate) fn solve_lower(l: &[f64], n: usize, w: &mut [f64]) {
    for j in 0..n {
        let col = &l[j * n..(j + 1) * n];
        let v = w[j] / col[j];
        w[j] = v;
        if v != 0.0 {
            axpy(-v, &col[j + 1..], &mut w[j + 1..n]);
        }
    }
}

/// Solves `Lᵀ w = w` in place (backward substitution).
pub(crate) fn solve_lower_t(l: &[f64], n: usize, w: &mut [f64]) {
    for j in (0..n).rev() {
        let col = &l[j * n..(j + 1) * n];
        let s = dot(&col[j + 1..], &w[j + 1..n]);
        w[j] = (w[j] - s) / col[j];
    }
}

/// `J = L⁻¹` (lower triangular, column-major) into `j`.
pub(crate) fn lower_inverse(l: &[f64], n: usize, j: &mut [f64]) {
    for c in 0..n {
        let col = &mut j[c * n..(c + 1) * n];
        col.fill(0.0);
        col[c] = 1.0;
        for i in c..n {
            let li = &l[i * n..(i + 1) * n];
            let v = col[i] / li[i];
            col[i] = v;
            if v != 0.0 {
                axpy(-v, &li[i + 1..], &mut col[i + 1..]);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spd(n: usize) -> [f64; 16] {
        let mut a = [0.0; 16];
        for i in 0..n {
            for j in 0..n {
                a[j * n + i] = 1.0 / (1.0 + i as f64 + j as f64) + if i == j { 2.0 } else { 0.0 };
            }
        }
        a
    }

    #[test]
    fn cholesky_reproduces_matrix_and_solves() {
        let n = 4;
        let a = spd(n);
        let mut l = a;
        cholesky(&mut l, n).unwrap();
        for i in 0..n {
            for j in 0..=i {
                let mut s = 0.0;
                for k in 0..=j {
                    s += l[k * n + i] * l[k * n + j];
                }
                assert!((s - a[j * n + i]).abs() < 1e-14);
            }
        }
        let b = [1.0, -2.0, 0.5, 3.0];
        let mut x = b;
        solve_lower(&l, n, &mut x);
        solve_lower_t(&l, n, &mut x);
        for i in 0..n {
            let mut s = 0.0;
            for j in 0..n {
                s += a[j * n + i] * x[j];
            }
            assert!((s - b[i]).abs() < 1e-13);
        }
        let mut jinv = [0.0; 16];
        lower_inverse(&l, n, &mut jinv);
        for i in 0..n {
            for c in 0..n {
                let mut s = 0.0;
                for k in 0..=i {
                    s += l[k * n + i] * jinv[c * n + k];
                }
                let want = if i == c { 1.0 } else { 0.0 };
                assert!((s - want).abs() < 1e-14);
            }
        }
    }

    #[test]
    fn cholesky_rejects_indefinite_and_nan() {
        let mut a = [1.0, 2.0, 2.0, 1.0];
        assert_eq!(cholesky(&mut a, 2), Err(1));
        let mut b = [f64::NAN, 0.0, 0.0, 1.0];
        assert_eq!(cholesky(&mut b, 2), Err(0));
    }

    #[test]
    fn dot_handles_tails() {
        let a = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        assert_eq!(dot(&a, &a), 91.0);
        assert_eq!(norm_inf(&[-3.0, 2.0]), 3.0);
    }
}
