//! An independent check of a solution against the KKT conditions of the
//! *original* (unreduced) window QP, sharing no code with the solver.

use wmido_core::{Dims, Solver, WindowQp};

/// KKT measures of a solution on the original window QP, all relative
/// (∞-norms over `max(1, data scale)`).
#[derive(Clone, Copy, Debug)]
pub struct Kkt {
    /// Equality, inequality, bound and coupling violation.
    pub primal: f64,
    /// Stationarity of the Lagrangian.
    pub dual: f64,
    /// Largest `|multiplier · slack|` over `max(1, |objective|)`, and the
    /// sign violation of the multipliers.
    pub complementarity: f64,
}

/// Checks the KKT conditions of the solver's last solution against the
/// original data, independently of the solver's own reduced residuals.
pub fn kkt_of(dims: &Dims, qp: &WindowQp<'_>, s: &Solver<'_>) -> Kkt {
    let (n, m, p, q) = (dims.n(), dims.m(), dims.p(), dims.q());
    let (c0, nc) = (dims.coupled_start(), dims.coupled_len());
    let k = qp.frames;
    let inf = |v: &[f64]| v.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    let (mut prim, mut dual, mut comp) = (0.0f64, 0.0f64, 0.0f64);
    let mut grad = vec![0.0; k * n];
    let scale_b = inf(qp.eq_rhs).max(1.0);
    let mut scale_g = inf(qp.lin).max(1.0);
    for t in 0..k {
        let x = s.x(t);
        let (y, zg, zl, zu, zc) = (
            s.y(t),
            s.z_ineq(t),
            s.z_lower(t),
            s.z_upper(t),
            s.z_coupling(t),
        );
        for v in zg.iter().chain(zl).chain(zu).chain(zc) {
            comp = comp.max(-v.min(0.0));
        }
        let g = &mut grad[t * n..(t + 1) * n];
        for j in 0..n {
            g[j] += qp.hess[t * n + j] * x[j] + qp.lin[t * n + j] - zl[j] + zu[j];
            if qp.lower[t * n + j].is_finite() {
                let sl = x[j] - qp.lower[t * n + j];
                prim = prim.max((-sl).max(0.0) / scale_b);
                comp = comp.max((zl[j] * sl).abs());
            }
            if qp.upper[t * n + j].is_finite() {
                let sl = qp.upper[t * n + j] - x[j];
                prim = prim.max((-sl).max(0.0) / scale_b);
                comp = comp.max((zu[j] * sl).abs());
            }
        }
        for r in 0..m {
            let row = &qp.eq_mat[(t * m + r) * n..(t * m + r + 1) * n];
            let ax: f64 = row.iter().zip(x).map(|(a, b)| a * b).sum();
            prim = prim.max((ax - qp.eq_rhs[t * m + r]).abs() / scale_b);
            for j in 0..n {
                g[j] += row[j] * y[r];
            }
        }
        for r in 0..p {
            let row = &qp.ineq_mat[(t * p + r) * n..(t * p + r + 1) * n];
            let h = qp.ineq_rhs[t * p + r];
            if h.is_finite() {
                let gx: f64 = row.iter().zip(x).map(|(a, b)| a * b).sum();
                prim = prim.max((gx - h).max(0.0) / scale_b);
                comp = comp.max((zg[r] * (h - gx)).abs());
                for j in 0..n {
                    g[j] += row[j] * zg[r];
                }
            }
        }
        for l in 0..q {
            let f = qp.cpl_rhs[t * q + l];
            let j = c0 + l % nc;
            let exists = f.is_finite() && (t > 0 || qp.x_prev.is_some());
            if !exists {
                continue;
            }
            let (e, d) = (qp.cpl_prev[t * q + l], qp.cpl_cur[t * q + l]);
            let xprev = if t > 0 {
                s.x(t - 1)[j]
            } else {
                qp.x_prev.unwrap()[l % nc]
            };
            let val = e * xprev + d * x[j];
            scale_g = scale_g.max(f.abs());
            prim = prim.max((val - f).max(0.0) / scale_b.max(f.abs()));
            comp = comp.max((zc[l] * (f - val)).abs());
            grad[t * n + j] += d * zc[l];
            if t > 0 {
                grad[(t - 1) * n + j] += e * zc[l];
            }
        }
    }
    for v in &grad {
        dual = dual.max(v.abs() / scale_g);
    }
    let objective = s.info().objective.abs().max(1.0);
    Kkt {
        primal: prim,
        dual,
        complementarity: comp / objective,
    }
}
