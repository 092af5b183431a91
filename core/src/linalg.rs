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

/// Where a lower-triangular (or symmetric, lower half) `n × n` matrix
/// keeps its entries: column-major, column `c` from its diagonal down
/// contiguous; the columns either `n` apart ([`Tri::full`], the strict upper
/// triangle unused) or one after the other ([`Tri::packed`], `n (n + 1) / 2`
/// values). The kernels below touch the same entries in the same order in
/// both: the same bits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Tri {
    /// Order `n`.
    pub(crate) n: usize,
    packed: bool,
}

impl Tri {
    /// `n × n` values.
    pub(crate) const fn full(n: usize) -> Tri {
        Tri { n, packed: false }
    }
    /// `n (n + 1) / 2` values.
    pub(crate) const fn packed(n: usize) -> Tri {
        Tri { n, packed: true }
    }
    /// Values the matrix takes.
    pub(crate) const fn len(self) -> usize {
        self.start(self.n)
    }
    /// Index of the first stored value of column `c` (`c <= n`; `c = n`
    /// gives [`Tri::len`]).
    #[inline]
    pub(crate) const fn start(self, c: usize) -> usize {
        if self.packed {
            c * (2 * self.n + 1 - c) / 2
        } else {
            c * self.n
        }
    }
    /// Index of entry `(c, c)`.
    #[inline]
    const fn diag(self, c: usize) -> usize {
        if self.packed {
            self.start(c)
        } else {
            c * self.n + c
        }
    }
    /// [`Tri::diag`] of column `c + 1` from `d`, that of column `c`: for
    /// loops that walk along a row (no multiplication per entry).
    #[inline]
    pub(crate) const fn next_diag(self, d: usize, c: usize) -> usize {
        if self.packed {
            d + self.n - c
        } else {
            d + self.n + 1
        }
    }
    /// Index of entry `(r, c)`, `r >= c`.
    #[inline]
    pub(crate) const fn at(self, r: usize, c: usize) -> usize {
        self.diag(c) + r - c
    }
    /// Column `c` from row `from >= c` down: `n − from` values.
    #[inline]
    pub(crate) const fn col(self, c: usize, from: usize) -> core::ops::Range<usize> {
        self.at(from, c)..self.diag(c) + self.n - c
    }
    /// Entry `(i, j)` of a symmetric matrix stored as its lower half.
    #[inline]
    pub(crate) fn sym(self, a: &[f64], i: usize, j: usize) -> f64 {
        if i >= j {
            a[self.at(i, j)]
        } else {
            a[self.at(j, i)]
        }
    }
}

/// In-place Cholesky `A = L Lᵀ` of the lower triangle of `a`, laid out as
/// `t` says. The strict upper triangle is not read.
///
/// Right-looking, in panels of four columns whose update of the trailing
/// columns is fused into one pass ([`axpy4`]); every element sees the same
/// operations in the same order as the unblocked algorithm.
///
/// # Errors
/// The index of the first pivot that is not positive and finite.
pub(crate) fn cholesky(a: &mut [f64], t: Tri) -> Result<(), usize> {
    let n = t.n;
    debug_assert_eq!(a.len(), t.len());
    let mut j0 = 0;
    while j0 < n {
        let jb = (n - j0).min(4);
        // the panel, unblocked
        for j in j0..j0 + jb {
            let split = t.start(j + 1);
            let (left, right) = a.split_at_mut(split);
            let col = &mut left[t.col(j, j)];
            let d = col[0];
            if !(d > 0.0 && d.is_finite()) {
                return Err(j);
            }
            let d = sqrt(d);
            col[0] = d;
            let inv = 1.0 / d;
            for v in &mut col[1..] {
                *v *= inv;
            }
            for kk in (j + 1)..(j0 + jb) {
                let l = col[kk - j];
                if l != 0.0 {
                    let ck = t.col(kk, kk);
                    axpy(
                        -l,
                        &col[kk - j..],
                        &mut right[ck.start - split..ck.end - split],
                    );
                }
            }
        }
        // the trailing columns, four pivots per pass
        let split = t.start(j0 + jb);
        let (panel, rest) = a.split_at_mut(split);
        // the panel's columns' diagonal entries, and column `kk`'s
        let mut dp = [0usize; 4];
        for (c, d) in dp.iter_mut().enumerate() {
            *d = t.diag(j0 + c.min(jb - 1));
        }
        let mut dkk = t.diag(j0 + jb);
        for kk in (j0 + jb)..n {
            let seg = |c: usize| {
                let col = j0 + c.min(jb - 1);
                &panel[dp[c] + kk - col..dp[c] + n - col]
            };
            let mut f = [0.0f64; 4];
            for c in 0..jb {
                f[c] = -seg(c)[0];
            }
            let ck = dkk - split..dkk + n - kk - split;
            dkk = t.next_diag(dkk, kk);
            if f.iter().all(|v| *v == 0.0) {
                continue;
            }
            axpy4(f, [seg(0), seg(1), seg(2), seg(3)], &mut rest[ck]);
        }
        j0 += jb;
    }
    Ok(())
}

/// Solves `L w = w` in place (forward substitution), `L` from [`cholesky`].
pub(crate) fn solve_lower(l: &[f64], t: Tri, w: &mut [f64]) {
    let n = t.n;
    let mut d = 0;
    for j in 0..n {
        let col = &l[d..d + n - j];
        d = t.next_diag(d, j);
        let v = w[j] / col[0];
        w[j] = v;
        if v != 0.0 {
            axpy(-v, &col[1..], &mut w[j + 1..n]);
        }
    }
}

/// Solves `Lᵀ w = w` in place (backward substitution).
pub(crate) fn solve_lower_t(l: &[f64], t: Tri, w: &mut [f64]) {
    let n = t.n;
    for j in (0..n).rev() {
        let col = &l[t.col(j, j)];
        let s = dot(&col[1..], &w[j + 1..n]);
        w[j] = (w[j] - s) / col[0];
    }
}

/// `J = L⁻¹` (lower triangular, laid out as `tj`) into `j`.
pub(crate) fn lower_inverse(l: &[f64], t: Tri, j: &mut [f64], tj: Tri) {
    let n = t.n;
    for c in 0..n {
        let col = &mut j[tj.col(c, c)];
        col.fill(0.0);
        col[0] = 1.0;
        for i in c..n {
            let li = &l[t.col(i, i)];
            let v = col[i - c] / li[0];
            col[i - c] = v;
            if v != 0.0 {
                axpy(-v, &li[1..], &mut col[i - c + 1..]);
            }
        }
    }
}

/// `a += alpha · v vᵀ` on the lower triangle of `a` (laid out as `t`).
pub(crate) fn rank1_lower(a: &mut [f64], t: Tri, alpha: f64, v: &[f64]) {
    for c in 0..t.n {
        let f = alpha * v[c];
        if f != 0.0 {
            axpy(f, &v[c..], &mut a[t.col(c, c)]);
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
        let t = Tri::full(n);
        cholesky(&mut l, t).unwrap();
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
        solve_lower(&l, t, &mut x);
        solve_lower_t(&l, t, &mut x);
        for i in 0..n {
            let mut s = 0.0;
            for j in 0..n {
                s += a[j * n + i] * x[j];
            }
            assert!((s - b[i]).abs() < 1e-13);
        }
        let mut jinv = [0.0; 16];
        lower_inverse(&l, t, &mut jinv, t);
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
        assert_eq!(cholesky(&mut a, Tri::full(2)), Err(1));
        let mut b = [f64::NAN, 0.0, 0.0, 1.0];
        assert_eq!(cholesky(&mut b, Tri::full(2)), Err(0));
        let mut p = [1.0, 2.0, 1.0];
        assert_eq!(cholesky(&mut p, Tri::packed(2)), Err(1));
    }

    /// Packed storage: the same kernels give the same bits as full storage,
    /// entry for entry, at orders around the panel width of four.
    #[test]
    fn packed_is_full_bit_for_bit() {
        for n in [1, 3, 4, 5, 9, 13] {
            let (tf, tp) = (Tri::full(n), Tri::packed(n));
            assert_eq!(tp.len(), n * (n + 1) / 2);
            for c in 0..n {
                for t in [tf, tp] {
                    assert_eq!(t.next_diag(t.at(c, c), c), t.at(c + 1, c + 1));
                }
            }
            let entry = |i: usize, j: usize| {
                1.0 / (1.0 + i as f64 + j as f64) + if i == j { 3.0 } else { 0.0 }
            };
            let mut full = vec![f64::NAN; tf.len()];
            let mut packed = vec![f64::NAN; tp.len()];
            for c in 0..n {
                for r in c..n {
                    full[tf.at(r, c)] = entry(r, c);
                    packed[tp.at(r, c)] = entry(r, c);
                }
            }
            let v: Vec<f64> = (0..n).map(|i| 0.3 * i as f64 - 1.0).collect();
            rank1_lower(&mut full, tf, 0.25, &v);
            rank1_lower(&mut packed, tp, 0.25, &v);
            cholesky(&mut full, tf).unwrap();
            cholesky(&mut packed, tp).unwrap();
            let (mut wf, mut wp) = (v.clone(), v.clone());
            solve_lower(&full, tf, &mut wf);
            solve_lower_t(&full, tf, &mut wf);
            solve_lower(&packed, tp, &mut wp);
            solve_lower_t(&packed, tp, &mut wp);
            let (mut jf, mut jp) = (vec![0.0; tf.len()], vec![0.0; tp.len()]);
            lower_inverse(&full, tf, &mut jf, tf);
            lower_inverse(&packed, tp, &mut jp, tp);
            for c in 0..n {
                for r in c..n {
                    assert_eq!(full[tf.at(r, c)].to_bits(), packed[tp.at(r, c)].to_bits());
                    assert_eq!(jf[tf.at(r, c)].to_bits(), jp[tp.at(r, c)].to_bits());
                    assert_eq!(tf.sym(&full, c, r), tf.sym(&full, r, c));
                }
            }
            assert_eq!(wf, wp);
            // and the solve solves: L Lᵀ w = v
            let mut back = vec![0.0; n];
            for i in 0..n {
                for j in 0..n {
                    let (lo, hi) = if i >= j { (i, j) } else { (j, i) };
                    let mut s = 0.0;
                    for k in 0..=hi {
                        s += packed[tp.at(lo, k)] * packed[tp.at(hi, k)];
                    }
                    back[i] += s * wp[j];
                }
            }
            for i in 0..n {
                assert!((back[i] - v[i]).abs() < 1e-12, "n {n}");
            }
        }
    }

    #[test]
    fn dot_handles_tails() {
        let a = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        assert_eq!(dot(&a, &a), 91.0);
        assert_eq!(norm_inf(&[-3.0, 2.0]), 3.0);
    }
}
