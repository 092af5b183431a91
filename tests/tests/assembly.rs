//! Newton–Euler assembly (issue #4): the assembled equations against
//! analytic mechanics and against the path geometry, and the core's
//! solutions against the assembled equations, on `models/arm2d`.

use std::path::PathBuf;

use wmido::biomech::assembly::Assembler;
use wmido::biomech::hill::Curves;
use wmido::formats::model::{parse_model, read_model};
use wmido::formats::motion::read_motion;
use wmido::pipeline::smoothing::smooth_and_differentiate;
use wmido_core::{
    Criterion, Frame, FrameResult, Glenoid, Marcher, Method, Model, Settings, SolveStatus,
};
use wmido_tests::Rng;

fn arm2d() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models/arm2d")
}

/// A single pendulum on a hinge about z with two antagonist bundles.
const PENDULUM: &str = r#"
[model]
name = "pendulum"
gravity = [0.0, -9.81, 0.0]
[[body]]
name = "rod"
mass = 2.0
com = [0.0, -0.25, 0.0]
inertia = [0.04, 0.001, 0.04]
[[joint]]
name = "pivot"
kind = "hinge"
parent = "ground"
child = "rod"
parent_location = [0.0, 0.0, 0.0]
child_location = [0.0, 0.0, 0.0]
axis = [0.0, 0.0, 1.0]
coordinates = ["theta"]
[[muscle]]
name = "left"
[[muscle.bundle]]
name = "left"
f0 = 2000.0
optimal_fibre_length = 0.15
tendon_slack_length = 0.1
volume = 1e-4
pcsa = 1e-3
points = [{ body = "ground", position = [-0.1, 0.05, 0.0] }, { body = "rod", position = [0.0, -0.2, 0.0] }]
[[muscle]]
name = "right"
[[muscle.bundle]]
name = "right"
f0 = 2000.0
optimal_fibre_length = 0.15
tendon_slack_length = 0.1
volume = 1e-4
pcsa = 1e-3
points = [{ body = "ground", position = [0.1, 0.05, 0.0] }, { body = "rod", position = [0.0, -0.2, 0.0] }]
"#;

fn cross_z(r: [f64; 3], f: [f64; 3]) -> f64 {
    r[0] * f[1] - r[1] * f[0]
}

#[test]
fn pendulum_joint_torque_and_reaction_are_the_analytic_ones() {
    let model = parse_model(PENDULUM, "pendulum.toml").unwrap();
    let asm = Assembler::new(&model, Curves::DeGroote2016).unwrap();
    let dims = asm.dims();
    assert_eq!((dims.reactions, dims.bundles, dims.equations), (5, 2, 6));
    let (m, l, izz) = (2.0, 0.25, 0.04);
    for (theta, w, al) in [(0.3, 1.0, -2.0), (-0.7, -0.5, 4.0), (1.2, 2.0, 0.5)] {
        let f = asm.frame(&[theta], &[w], &[al]).unwrap();
        let n = dims.reactions + dims.bundles;
        // torque about the pivot of each column: moment about the COM plus
        // r_com × force; the pivot reactions have none
        let com = [l * f64::sin(theta), -l * f64::cos(theta), 0.0];
        let torque_of = |col: usize| {
            f.eom_mat[5 * n + col] + cross_z(com, [f.eom_mat[col], f.eom_mat[n + col], 0.0])
        };
        for col in 0..5 {
            assert!(
                torque_of(col).abs() < 1e-12,
                "reaction {col} has a torque about the pivot"
            );
        }
        // required torque: I_O θ̈ + m g l sin θ (analytic pendulum), of which
        // the passive fibre forces (known, on the right-hand side) give some
        let required = (izz + m * l * l) * al + m * 9.81 * l * theta.sin();
        let passive: f64 = (0..2)
            .map(|b| f.passive_force[b] * torque_of(5 + b) / f.active_force[b])
            .sum();
        let rhs_torque = f.eom_rhs[5] + cross_z(com, [f.eom_rhs[0], f.eom_rhs[1], 0.0]);
        assert!(
            (rhs_torque - (required - passive)).abs() < 1e-12,
            "b: {rhs_torque} vs {required} − {passive}"
        );
        // and the reaction force is m (a_com − g) minus the muscle forces
        let a_com = [
            l * (al * theta.cos() - w * w * theta.sin()),
            l * (al * theta.sin() + w * w * theta.cos()),
        ];
        let passive_f = |k: usize| {
            (0..2)
                .map(|b| f.passive_force[b] * f.eom_mat[k * n + 5 + b] / f.active_force[b])
                .sum::<f64>()
        };
        assert!((f.eom_rhs[0] + passive_f(0) - m * a_com[0]).abs() < 1e-12);
        assert!((f.eom_rhs[1] + passive_f(1) - m * (a_com[1] + 9.81)).abs() < 1e-12);
    }
}

#[test]
fn bundle_wrenches_do_the_virtual_work_of_their_length() {
    // Q_i = Σ_bodies F·∂p_com/∂q_i + M·∂θ/∂q_i equals −∂L/∂q_i per unit tension
    let model = read_model(&arm2d().join("model.toml")).unwrap();
    let asm = Assembler::new(&model, Curves::DeGroote2016).unwrap();
    let dims = asm.dims();
    let n = dims.reactions + dims.bundles;
    let nq = asm.skeleton().n_q();
    let mut rng = Rng::new(5);
    let mut worst = 0.0f64;
    let mut wrapped = 0;
    for _ in 0..30 {
        let q: Vec<f64> = (0..nq)
            .map(|i| {
                if i == 0 {
                    rng.range(0.0, 1.2)
                } else {
                    rng.range(0.1, 1.2)
                }
            })
            .collect();
        let f = asm.frame(&q, &vec![0.0; nq], &vec![0.0; nq]).unwrap();
        let states = asm
            .skeleton()
            .state(&q, &vec![0.0; nq], &vec![0.0; nq])
            .unwrap();
        for b in 0..dims.bundles {
            let path = asm.bundle_path(&states, &q, &vec![0.0; nq], b).unwrap();
            wrapped += path.segments.iter().filter(|s| s.contact.is_some()).count();
        }
        for i in 0..nq {
            let mut e = vec![0.0; nq];
            e[i] = 1.0;
            let jac = asm.skeleton().state(&q, &e, &vec![0.0; nq]).unwrap();
            let h = 1e-6;
            let mut qp = q.clone();
            let mut qm = q.clone();
            qp[i] += h;
            qm[i] -= h;
            let (fp, fm) = (
                asm.frame(&qp, &vec![0.0; nq], &vec![0.0; nq]).unwrap(),
                asm.frame(&qm, &vec![0.0; nq], &vec![0.0; nq]).unwrap(),
            );
            for b in 0..dims.bundles {
                let col = dims.reactions + b;
                let mut power = 0.0;
                for (bi, st) in jac.iter().enumerate() {
                    for k in 0..3 {
                        power += f.eom_mat[(6 * bi + k) * n + col] * st.com_vel[k];
                        power += f.eom_mat[(6 * bi + 3 + k) * n + col] * st.omega[k];
                    }
                }
                let per_tension = power / f.active_force[b];
                let dl = (fp.lengths[b] - fm.lengths[b]) / (2.0 * h);
                let err = (per_tension + dl).abs() / dl.abs().max(1e-3);
                worst = worst.max(err);
            }
        }
    }
    assert!(
        worst < 1e-6,
        "virtual work differs from −dL/dq by {worst:e} (relative)"
    );
    assert!(
        wrapped > 10,
        "the elbow cylinder wrapped the triceps only {wrapped} times"
    );
}

#[test]
fn arm2d_solutions_satisfy_the_assembled_equations() {
    let model = read_model(&arm2d().join("model.toml")).unwrap();
    let motion = read_motion(&arm2d().join("abduction.csv")).unwrap();
    let asm = Assembler::new(&model, Curves::DeGroote2016).unwrap();
    let dims = asm.dims();
    let nq = asm.skeleton().n_q();
    let k = motion.frames();
    assert_eq!(k, 301);
    // coordinates by name, smoothed at 6 Hz
    let mut cols = Vec::new();
    for name in asm.skeleton().coordinate_names() {
        let x = motion
            .column(name)
            .expect("the motion has every coordinate");
        cols.push(smooth_and_differentiate(&motion.time, x, Some(6.0)).unwrap());
    }
    let frames: Vec<_> = (0..k)
        .map(|t| {
            let q: Vec<f64> = (0..nq).map(|i| cols[i].0[t]).collect();
            let qd: Vec<f64> = (0..nq).map(|i| cols[i].1[t]).collect();
            let qdd: Vec<f64> = (0..nq).map(|i| cols[i].2[t]).collect();
            asm.frame(&q, &qd, &qdd).unwrap()
        })
        .collect();
    let bundles = asm.bundles();
    let volume: Vec<f64> = bundles.iter().map(|b| b.1).collect();
    let pcsa: Vec<f64> = bundles.iter().map(|b| b.2).collect();
    let weight = vec![1.0; dims.bundles];
    let core_model = Model {
        dims,
        volume: &volume,
        pcsa: &pcsa,
        weight: &weight,
        nonnegative: &[],
        gh: None,
    };
    let glenoid = Glenoid {
        normal: [1.0, 0.0, 0.0],
        directions: [[0.0; 3]; 4],
    };
    let n = dims.reactions + dims.bundles;
    for method in [Method::so(), Method::wmido(10, 5, Some(Default::default()))] {
        let mut ws = vec![0.0; Marcher::workspace_len(&dims, false, &method, method.window)];
        let mut ws_idx = vec![0; Marcher::index_len(&dims, false, &method, method.window)];
        let mut m = Marcher::new(
            core_model,
            Criterion::SumSquares,
            method,
            Settings::default(),
            method.window,
            &mut ws,
            &mut ws_idx,
        )
        .unwrap();
        let mut worst = 0.0f64;
        let mut solved = 0;
        let mut sink = |r: &FrameResult<'_>| {
            assert_eq!(r.status, SolveStatus::Solved, "frame {}", r.index);
            solved += 1;
            let f = &frames[r.index];
            let x: Vec<f64> = r.reactions.iter().chain(r.activations).copied().collect();
            let scale = f.eom_rhs.iter().fold(1.0f64, |s, v| s.max(v.abs()));
            for row in 0..dims.equations {
                let ax: f64 = (0..n).map(|j| f.eom_mat[row * n + j] * x[j]).sum();
                worst = worst.max((ax - f.eom_rhs[row]).abs() / scale);
            }
        };
        for (t, f) in frames.iter().enumerate() {
            let frame = Frame {
                time: motion.time[t],
                eom_mat: &f.eom_mat,
                eom_rhs: &f.eom_rhs,
                active_force: &f.active_force,
                passive_force: &f.passive_force,
                glenoid,
            };
            m.push(&frame, &mut sink).unwrap();
        }
        m.finish(&mut sink);
        assert_eq!(solved, 301);
        assert!(
            worst <= 1e-8,
            "{method:?}: equations of motion residual {worst:e}"
        );
    }
}

/// Two planar links on hinges about z, no muscles.
const TWO_LINK: &str = r#"
[model]
name = "two-link"
gravity = [0.0, -9.81, 0.0]
[[body]]
name = "upper"
mass = 2.0
com = [0.0, -0.15, 0.0]
inertia = [0.015, 0.002, 0.015]
[[body]]
name = "lower"
mass = 1.5
com = [0.0, -0.175, 0.0]
inertia = [0.0153125, 0.0015, 0.0153125]
[[joint]]
name = "shoulder"
kind = "hinge"
parent = "ground"
child = "upper"
parent_location = [0.0, 0.0, 0.0]
child_location = [0.0, 0.0, 0.0]
axis = [0.0, 0.0, 1.0]
coordinates = ["q1"]
[[joint]]
name = "elbow"
kind = "hinge"
parent = "upper"
child = "lower"
parent_location = [0.0, -0.30, 0.0]
child_location = [0.0, 0.0, 0.0]
axis = [0.0, 0.0, 1.0]
coordinates = ["q2"]
"#;

/// Solves the square system `m x = r` (Gaussian elimination, partial pivoting).
fn solve_square(mut m: Vec<Vec<f64>>, mut r: Vec<f64>) -> Vec<f64> {
    let n = r.len();
    for c in 0..n {
        let p = (c..n)
            .max_by(|a, b| m[*a][c].abs().total_cmp(&m[*b][c].abs()))
            .unwrap();
        m.swap(c, p);
        r.swap(c, p);
        for i in c + 1..n {
            let f = m[i][c] / m[c][c];
            for j in c..n {
                m[i][j] -= f * m[c][j];
            }
            r[i] -= f * r[c];
        }
    }
    let mut x = vec![0.0; n];
    for i in (0..n).rev() {
        let s: f64 = (i + 1..n).map(|j| m[i][j] * x[j]).sum();
        x[i] = (r[i] - s) / m[i][i];
    }
    x
}

#[test]
fn two_link_reactions_and_joint_torques_are_the_analytic_ones() {
    let model = parse_model(TWO_LINK, "two-link.toml").unwrap();
    let asm = Assembler::new(&model, Curves::DeGroote2016).unwrap();
    let dims = asm.dims();
    assert_eq!((dims.reactions, dims.bundles, dims.equations), (10, 0, 12));
    let (m1, m2, l1, c1, c2, i1, i2, g) = (2.0, 1.5, 0.30, 0.15, 0.175, 0.015, 0.0153125, 9.81);
    for (q, qd, qdd) in [
        ([0.4, 0.7], [1.0, -0.5], [2.0, 3.0]),
        ([1.3, 0.2], [-0.3, 2.0], [-1.0, 0.5]),
    ] {
        let f = asm.frame(&q, &qd, &qdd).unwrap();
        // unknowns: the 10 reactions and two ideal joint torques (+z on the
        // child, −z on the parent), solved from the 12 rows
        let n = dims.reactions;
        let mut mat = vec![vec![0.0; 12]; 12];
        for r in 0..12 {
            for c in 0..n {
                mat[r][c] = f.eom_mat[r * n + c];
            }
        }
        mat[5][10] = 1.0; // shoulder torque on the upper link
        mat[11][11] = 1.0; // elbow torque on the lower link
        mat[5][11] = -1.0; // and its reaction on the upper link
        let x = solve_square(mat, f.eom_rhs.clone());
        // analytic planar two-link inverse dynamics (angles from −y)
        let (a1, a2) = (q[0], q[0] + q[1]);
        let (w1, w2) = (qd[0], qd[0] + qd[1]);
        let (al1, al2) = (qdd[0], qdd[0] + qdd[1]);
        let pos = |a: f64, r: f64| [r * a.sin(), -r * a.cos()];
        let acc = |a: f64, w: f64, al: f64, r: f64| {
            [
                r * (al * a.cos() - w * w * a.sin()),
                r * (al * a.sin() + w * w * a.cos()),
            ]
        };
        let e = pos(a1, l1);
        let ae = acc(a1, w1, al1, l1);
        let ac1 = acc(a1, w1, al1, c1);
        let rel = acc(a2, w2, al2, c2);
        let ac2 = [ae[0] + rel[0], ae[1] + rel[1]];
        let c2p = [e[0] + pos(a2, c2)[0], e[1] + pos(a2, c2)[1]];
        // elbow force on the lower link, shoulder force on the upper link
        let fe = [m2 * ac2[0], m2 * (ac2[1] + g)];
        let fs = [m1 * ac1[0] + fe[0], m1 * (ac1[1] + g) + fe[1]];
        // torques: elbow about E, shoulder about O
        let cz = |r: [f64; 2], f: [f64; 2]| r[0] * f[1] - r[1] * f[0];
        let tau2 = i2 * al2
            + cz(
                [c2p[0] - e[0], c2p[1] - e[1]],
                [m2 * ac2[0], m2 * (ac2[1] + g)],
            );
        let c1p = pos(a1, c1);
        let tau1 = i1 * al1 + cz(c1p, [m1 * ac1[0], m1 * (ac1[1] + g)]) + cz(e, fe) + tau2;
        let close = |a: f64, b: f64, what: &str| {
            assert!(
                (a - b).abs() < 1e-10 * (1.0 + b.abs()),
                "{what}: {a} vs {b}"
            )
        };
        close(x[0], fs[0], "shoulder Fx");
        close(x[1], fs[1], "shoulder Fy");
        close(x[5], fe[0], "elbow Fx");
        close(x[6], fe[1], "elbow Fy");
        for k in [2, 3, 4, 7, 8, 9] {
            close(x[k], 0.0, "out-of-plane reaction");
        }
        close(x[10], tau1, "shoulder torque");
        close(x[11], tau2, "elbow torque");
    }
}

#[test]
fn contact_forces_push_along_the_ellipsoid_normal() {
    // a plate on a hinge with a point on a fixed ellipsoid (a scapula on the
    // thorax, in miniature)
    let text = TWO_LINK.to_string()
        + r#"
[[contact]]
name = "st"
body = "upper"
ellipsoid_body = "ground"
centre = [0.1, -0.2, 0.0]
radii = [0.12, 0.2, 0.1]
points = [[0.02, -0.1, 0.0], [0.0, -0.2, 0.0]]
"#;
    let model = parse_model(&text, "contact.toml").unwrap();
    let asm = Assembler::new(&model, Curves::DeGroote2016).unwrap();
    assert_eq!(asm.dims().reactions, 12);
    assert_eq!(asm.nonnegative(), vec![10, 11]);
    let q = [0.5, 0.3];
    let f = asm.frame(&q, &[0.0, 0.0], &[0.0, 0.0]).unwrap();
    let n = 12;
    let states = asm.skeleton().state(&q, &[0.0, 0.0], &[0.0, 0.0]).unwrap();
    for (k, pt) in [[0.02, -0.1, 0.0], [0.0, -0.2, 0.0]].iter().enumerate() {
        let p = states[0].to_ground(*pt);
        let grad = [(p[0] - 0.1) / 0.0144, (p[1] + 0.2) / 0.04, p[2] / 0.01];
        let norm = (grad[0] * grad[0] + grad[1] * grad[1] + grad[2] * grad[2]).sqrt();
        let col = 10 + k;
        for r in 0..3 {
            let want = grad[r] / norm;
            assert!(
                (f.eom_mat[r * n + col] - want).abs() < 1e-12,
                "point {k} axis {r}"
            );
        }
        // its moment about the upper link's COM is r × n
        let r = [p[0] - states[0].com[0], p[1] - states[0].com[1]];
        let mz = r[0] * grad[1] / norm - r[1] * grad[0] / norm;
        assert!((f.eom_mat[5 * n + col] - mz).abs() < 1e-12);
    }
}

#[test]
fn arm2d_prepares_and_solves_with_gh_limits() {
    use wmido::pipeline::prepare::{prepare, PrepareOptions};
    let model = read_model(&arm2d().join("model.toml")).unwrap();
    let motion = read_motion(&arm2d().join("abduction.csv")).unwrap();
    let p = prepare(&model, &motion, &PrepareOptions::default()).unwrap();
    assert!(p.gh.is_some());
    assert!(matches!(p.criterion, Criterion::J1 { .. }));
    let method = Method::wmido(10, 5, Some(Default::default()));
    let mut ws = p.workspace(&method);
    let mut m = p.marcher(p.criterion, method, &mut ws).unwrap();
    let limits = p.gh.unwrap().threshold;
    let mut frames = 0;
    let mut sink = |r: &FrameResult<'_>| {
        assert_eq!(r.status, SolveStatus::Solved, "frame {}", r.index);
        let g = r.gh.unwrap();
        assert!(g.normal > 0.0);
        for d in 0..4 {
            assert!(
                g.ratios[d] <= limits[d] + 1e-7,
                "frame {}: ratio {d} = {}",
                r.index,
                g.ratios[d]
            );
        }
        frames += 1;
    };
    for i in 0..p.frames.len() {
        m.push(&p.frame(i), &mut sink).unwrap();
    }
    m.finish(&mut sink);
    assert_eq!(frames, 301);
}

#[test]
fn a_missing_coordinate_is_named() {
    use wmido::formats::motion::parse_motion;
    use wmido::pipeline::prepare::{prepare, PrepareError, PrepareOptions};
    let model = read_model(&arm2d().join("model.toml")).unwrap();
    let motion = parse_motion("time,shoulder_elevation\n0,0\n0.01,0\n0.02,0\n", "m.csv").unwrap();
    match prepare(&model, &motion, &PrepareOptions::default()) {
        Err(PrepareError::MissingCoordinate { name, .. }) => assert_eq!(name, "elbow_flexion"),
        other => panic!("{:?}", other.err()),
    }
}

#[test]
fn every_method_solves_every_arm2d_frame() {
    // regression: before the reduced rows were equilibrated, EID without
    // activation dynamics stalled on these windows (rows in N, N·m and 1)
    use wmido::pipeline::prepare::{prepare, PrepareOptions};
    let model = read_model(&arm2d().join("model.toml")).unwrap();
    let motion = read_motion(&arm2d().join("abduction.csv")).unwrap();
    let p = prepare(&model, &motion, &PrepareOptions::default()).unwrap();
    let ad = Some(Default::default());
    for method in [
        Method::eid(301, None),
        Method::eid(301, ad),
        Method::wmido(10, 5, None),
        Method::wmido(3, 3, None),
        Method::so(),
    ] {
        let mut ws = p.workspace(&method);
        let mut m = p.marcher(p.criterion, method, &mut ws).unwrap();
        let mut sink = |_: &FrameResult<'_>| {};
        for i in 0..p.frames.len() {
            m.push(&p.frame(i), &mut sink).unwrap();
        }
        m.finish(&mut sink);
        assert_eq!(m.stats().failed_frames, 0, "{method:?}");
        assert!(
            m.stats().max_iterations <= 35,
            "{method:?}: {} iterations",
            m.stats().max_iterations
        );
    }
}
