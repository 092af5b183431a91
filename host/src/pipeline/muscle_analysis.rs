//! Muscle analysis: every muscle's muscle–tendon length and its moment arm
//! about every coordinate along a motion, as OpenSim's `MuscleAnalysis`
//! writes them (its `Length` and `MomentArm_<coordinate>` tables; the
//! fibre, tendon and force tables need a muscle state and are not
//! written).
//!
//! The moment arm of a path about coordinate `q_j` is `−∂l/∂q_j`: minus the
//! path's lengthening speed at `q̇ = e_j` (its points' velocities, a moving
//! point's motion on its body included, wrapping included), which equals
//! the generalized force of a unit tension, OpenSim's `computeMomentArm`.
//!
//! In a model with couplers or point or weld constraints it is, as
//! OpenSim's `MomentArmSolver` computes it, `r_j = cᵀ f`: `f_k` the
//! generalized force of a unit tension on speed `k` (the moment arm above,
//! about every speed, a locked coordinate's too), and `c` the unit speed of
//! `j` projected onto the constraints' velocity equations `G u = 0`
//! (`computeCouplingVector` with Simbody's `projectU`): the least change
//! of `u = e_j` in the Euclidean norm (Simbody's default unit `u` weights
//! and constraint-error weights) that satisfies every coupler
//! (`u_dep − s f'(q_ind) u_ind = 0`), point and weld constraint, and the
//! locks of every locked coordinate but `j`, `c = (I − G⁺G) e_j`, then
//! scaled so that `c_j = 1` (`c = 0` where the constraints leave `j` no
//! motion). Without those constraints `c = e_j` and `r_j = f_j`.

use std::path::Path;

use crate::biomech::assembly::Assembler;
use crate::formats::output::TableWriter;
use crate::pipeline::prepare::PrepareOptions;

/// The lengths (m) and moment arms (m, or dimensionless about a
/// translational coordinate) of every bundle of `asm` at coordinates `q`:
/// `lengths[b]`, `arms[b * n_q + j]` about coordinate `j` in the
/// skeleton's order. The caller owns both (lengths of `n_bundles` and
/// `n_bundles · n_q`).
///
/// # Errors
/// A one-line message: the kinematics or a path failed.
pub fn lengths_and_moment_arms(
    asm: &Assembler,
    q: &[f64],
    lengths: &mut [f64],
    arms: &mut [f64],
) -> Result<(), String> {
    // every speed free, a locked coordinate at its lock (its default), so
    // that f has a locked coordinate's component too (OpenSim unlocks the
    // coordinate whose moment arm it takes)
    let locked = asm.skeleton();
    let info = locked.coordinate_info();
    let unlocked;
    let sk = if info.iter().any(|i| i.locked) {
        unlocked = locked.unlocked();
        &unlocked
    } else {
        locked
    };
    let q: Vec<f64> = q
        .iter()
        .zip(info)
        .map(|(&v, i)| if i.locked { i.default } else { v })
        .collect();
    let (n_q, n_b) = (sk.n_q(), lengths.len());
    let zero = vec![0.0; n_q];
    let states = sk.state(&q, &zero, &zero).map_err(|e| e.to_string())?;
    for (b, length) in lengths.iter_mut().enumerate() {
        *length = asm
            .bundle_path(&states, &q, &zero, b)
            .map_err(|e| format!("muscle {b}: {e:?}"))?
            .length;
    }
    // f (n_q × n_b, in `arms` order transposed): minus the lengthening
    // speed at u = e_k; and the point and weld constraints' velocity
    // Jacobian, column by column
    let mut f = vec![0.0; n_q * n_b];
    let mut rates: Vec<Vec<f64>> = Vec::with_capacity(n_q);
    let mut unit = zero.clone();
    for k in 0..n_q {
        unit[k] = 1.0;
        let moving = sk.state(&q, &unit, &zero).map_err(|e| e.to_string())?;
        for b in 0..n_b {
            let path = asm
                .bundle_path(&moving, &q, &unit, b)
                .map_err(|e| format!("muscle {b}: {e:?}"))?;
            f[k * n_b + b] = -path.speed;
        }
        rates.push(asm.constraint_rates(&moving));
        unit[k] = 0.0;
    }
    let m_c = rates.first().map_or(0, Vec::len);
    if m_c == 0 && sk.couplers().is_empty() {
        // nothing couples the speeds (locks alone leave e_j as it is)
        for j in 0..n_q {
            for b in 0..n_b {
                arms[b * n_q + j] = f[j * n_b + b];
            }
        }
        return Ok(());
    }
    for j in 0..n_q {
        // G: the locks but j's, the couplers, the point and weld constraints
        let mut rows: Vec<Vec<f64>> = Vec::new();
        for (k, i) in info.iter().enumerate() {
            if i.locked && k != j {
                let mut r = zero.clone();
                r[k] = 1.0;
                rows.push(r);
            }
        }
        for c in sk.couplers() {
            let mut r = zero.clone();
            r[c.dependent] += 1.0;
            r[c.independent] -= c.scale * c.function.eval(q[c.independent])[1];
            rows.push(r);
        }
        for e in 0..m_c {
            rows.push((0..n_q).map(|k| rates[k][e]).collect());
        }
        let mut c = nalgebra::DVector::<f64>::zeros(n_q);
        c[j] = 1.0;
        let g = nalgebra::DMatrix::from_fn(rows.len(), n_q, |r, k| rows[r][k]);
        let svd = g.svd(false, true);
        let v_t = svd.v_t.expect("asked for V");
        let largest = svd.singular_values.max();
        let tol = largest * rank_tolerance(rows.len());
        for (r, &sigma) in svd.singular_values.iter().enumerate() {
            if sigma > tol {
                let v = v_t.row(r).transpose();
                let along = v[j];
                c -= v * along;
            }
        }
        let cj = c[j];
        for b in 0..n_b {
            arms[b * n_q + j] = if cj.abs() > f64::EPSILON {
                (0..n_q).map(|k| c[k] / cj * f[k * n_b + b]).sum()
            } else {
                0.0
            };
        }
    }
    Ok(())
}

/// Singular values below this, relative to the largest, count as zero in
/// the constraints' velocity Jacobian (Simbody's `projectU` drops a
/// constraint at `m · √ε` in its QTZ factorization, `m` the equations).
fn rank_tolerance(equations: usize) -> f64 {
    equations as f64 * f64::EPSILON.sqrt()
}

/// What [`run`] wrote: the coordinates and muscles, and the frames.
#[derive(Clone, Debug, PartialEq)]
pub struct Written {
    /// The coordinates, one `MomentArm` table each, in the skeleton's order.
    pub coordinates: Vec<String>,
    /// The muscles, the columns of every table.
    pub muscles: Vec<String>,
    /// Frames analysed.
    pub frames: usize,
    /// The file names written (`.sto` and `.csv` of each table), in order.
    pub files: Vec<String>,
}

/// `wmido muscle-analysis`: reads the model (`None`: the embedded default)
/// and motion as [`crate::pipeline::input::load`] does, smooths the
/// coordinates as `preprocessing` says (its cut-off; derivatives are not
/// needed), and streams `MuscleAnalysis_Length.{sto,csv}` and
/// `MuscleAnalysis_MomentArm_<coordinate>.{sto,csv}` into `out`, columns
/// `time` and the muscles, in memory that does not grow with the
/// recording; each file is complete or not there.
///
/// # Errors
/// A one-line message naming the file or frame and the problem.
pub fn run(
    model: Option<&Path>,
    motion: Option<&Path>,
    preprocessing: &PrepareOptions,
    out: &Path,
) -> Result<Written, String> {
    let located = crate::pipeline::input::locate(model, motion, true)?;
    let options = PrepareOptions {
        reserves: None,
        ..*preprocessing
    };
    let (_, mut stream) = crate::pipeline::input::frame_stream(&located, &options)?;
    let asm = stream.assembler();
    let coordinates = asm.skeleton().coordinate_names().to_vec();
    let muscles: Vec<String> = asm.bundles().into_iter().map(|(n, _, _)| n).collect();
    let (n_q, n_m) = (coordinates.len(), muscles.len());
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let names: Vec<String> = std::iter::once("MuscleAnalysis_Length".to_string())
        .chain(
            coordinates
                .iter()
                .map(|c| format!("MuscleAnalysis_MomentArm_{c}")),
        )
        .collect();
    let mut tables = names
        .iter()
        .map(|n| TableWriter::create(out, n, muscles.clone(), stream.len()))
        .collect::<Result<Vec<_>, _>>()?;
    let (mut lengths, mut arms) = (vec![0.0; n_m], vec![0.0; n_m * n_q]);
    let mut row = vec![0.0; n_m];
    let mut frames = 0;
    while let Some(t) = stream
        .next_coordinates()
        .map_err(|e| format!("{}: {e}", located.motion_name))?
    {
        let q = stream.coordinates().0.to_vec();
        lengths_and_moment_arms(stream.assembler(), &q, &mut lengths, &mut arms)
            .map_err(|e| format!("frame {frames} (t = {t} s): {e}"))?;
        tables[0].push(t, &lengths)?;
        for (j, table) in tables.iter_mut().skip(1).enumerate() {
            for (b, x) in row.iter_mut().enumerate() {
                *x = arms[b * n_q + j];
            }
            table.push(t, &row)?;
        }
        frames += 1;
    }
    for t in tables {
        t.commit()?;
    }
    Ok(Written {
        coordinates,
        muscles,
        frames,
        files: names
            .iter()
            .flat_map(|n| [format!("{n}.sto"), format!("{n}.csv")])
            .collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formats::model::parse_model;

    /// One hinge about z at the origin; the muscle runs from the ground at
    /// (0.1, 0, 0) over a conditional point on the arm at (0, −0.1, 0)
    /// (in the path for q in [0, 0.5]) to a point moving along the arm,
    /// at (0, −(0.2 + 0.1 q), 0) on it, clamped to q in [−1, 1].
    const MODEL: &str = r#"
[model]
name = "points"
gravity = [0.0, -9.81, 0.0]
source = "ours: a test of conditional and moving path points"
[[body]]
name = "arm"
mass = 1.0
com = [0.0, -0.1, 0.0]
inertia = [0.01, 0.001, 0.01]
[[joint]]
name = "hinge"
kind = "hinge"
parent = "ground"
child = "arm"
parent_location = [0.0, 0.0, 0.0]
child_location = [0.0, 0.0, 0.0]
axis = [0.0, 0.0, 1.0]
coordinates = ["q"]
[[muscle]]
name = "m"
[[muscle.bundle]]
name = "m"
f0 = 100.0
optimal_fibre_length = 0.1
tendon_slack_length = 0.1
volume = 1e-4
pcsa = 1e-3
points = [
  { body = "ground", position = [0.1, 0.0, 0.0] },
  { body = "arm", position = [0.0, -0.1, 0.0], active = { coordinate = "q", range = [0.0, 0.5] } },
  { body = "arm", moving = { coordinate = "q", x = { constant = 0.0 }, y = { linear = [-0.1, -0.2] }, z = { constant = 0.0 }, clamp = [-1.0, 1.0] } },
]
"#;

    /// The length by hand: the arm's points in ground are R(q) p.
    fn length(q: f64) -> f64 {
        let (s, c) = q.sin_cos();
        let on_arm = |y: f64| [-s * y, c * y];
        let dist =
            |a: [f64; 2], b: [f64; 2]| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
        let end = on_arm(-(0.2 + 0.1 * q.clamp(-1.0, 1.0)));
        if (-1e-5..=0.5 + 1e-5).contains(&q) {
            let via = on_arm(-0.1);
            dist([0.1, 0.0], via) + dist(via, end)
        } else {
            dist([0.1, 0.0], end)
        }
    }

    #[test]
    fn conditional_and_moving_points_give_the_length_and_its_derivative() {
        let model = parse_model(MODEL, "points.toml").unwrap();
        let asm = Assembler::new(&model, Default::default()).unwrap();
        let (mut l, mut ma) = ([0.0], [0.0]);
        // inside and outside the conditional range, and beyond the clamp
        for q in [-1.3, -0.4, 0.0, 0.2, 0.5, 0.7, 1.2] {
            lengths_and_moment_arms(&asm, &[q], &mut l, &mut ma).unwrap();
            assert!(
                (l[0] - length(q)).abs() < 1e-15,
                "q {q}: {} vs {}",
                l[0],
                length(q)
            );
            // −dl/dq, except beyond the clamp, where OpenSim's moving-point
            // velocity keeps f'(q) q̇ though the position no longer moves
            let h = 1e-6;
            let (lo, hi) = if (q - 0.5f64).abs() < 2e-5 || q.abs() < 2e-5 {
                (q - h, q) // one-sided at a switching edge
            } else {
                (q - h, q + h)
            };
            let fd = -(length(hi) - length(lo)) / (hi - lo);
            let extra = if q.abs() > 1.0 {
                // the clamp: the point's velocity −0.1 (on the arm's y)
                // rotated, dotted with the direction to the previous point
                let (s, c) = q.sin_cos();
                let y = -(0.2 + 0.1 * q.signum());
                let x_end = [-s * y, c * y];
                let d = [0.1 - x_end[0], 0.0 - x_end[1]];
                let n = (d[0] * d[0] + d[1] * d[1]).sqrt();
                let v = [-s * -0.1, c * -0.1];
                (v[0] * d[0] + v[1] * d[1]) / n
            } else {
                0.0
            };
            assert!(
                (ma[0] - (fd + extra)).abs() < 1e-7,
                "q {q}: moment arm {} vs {}",
                ma[0],
                fd + extra
            );
        }
        // the equations of motion hold the moving point's generalized
        // force: with the reactions eliminated (the left null vector y of
        // their columns), the muscle's column over a unit reserve's on the
        // same coordinate is its moment arm times its force per activation
        let asm = asm.with_reserves(1.0);
        for q in [-0.4, 0.2, 0.7] {
            let f = asm.frame(&[q], &[0.3], &[0.5]).unwrap();
            let d = asm.dims();
            let n = d.reactions + d.bundles;
            let a = nalgebra::DMatrix::from_row_slice(d.equations, n, &f.eom_mat);
            let lambda = a.columns(0, d.reactions).into_owned();
            // y spans the left null space of the reaction columns
            let svd = lambda.clone().svd(true, false);
            let u = svd.u.unwrap();
            let full =
                nalgebra::DMatrix::<f64>::identity(d.equations, d.equations) - &u * u.transpose();
            let y = full
                .column_iter()
                .max_by(|a, b| a.norm().total_cmp(&b.norm()))
                .unwrap()
                .into_owned();
            assert!(
                (lambda.transpose() * &y).norm() < 1e-12 * y.norm(),
                "a left null vector"
            );
            let col = |c: usize| y.dot(&a.column(c));
            lengths_and_moment_arms(&asm, &[q], &mut l, &mut ma).unwrap();
            let ratio = col(d.reactions) / col(d.reactions + 1);
            let want = ma[0] * f.active_force[0];
            assert!(
                (ratio - want).abs() < 1e-9 * want.abs().max(1.0),
                "q {q}: {ratio} vs {want}"
            );
        }
    }
}
