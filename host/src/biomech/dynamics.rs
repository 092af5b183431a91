//! Inverse dynamics of the whole skeleton: the generalized force of every
//! coordinate that, with gravity and the given loads, produces the motion
//! `(q, q̇, q̈)`, constraint forces left out (OpenSim's
//! `InverseDynamicsSolver`, Simbody's `calcResidualForceIgnoringConstraints`:
//! `τ = M(q) q̈ + C(q, q̇) − τ_applied`).
//!
//! Written over [`Skeleton::state`] only, never over a joint kind: the
//! velocities of a state are linear in the speeds, so the state at
//! `(q, e_i, 0)` gives every body's partial velocities with respect to
//! speed `i` (its COM's linear velocity `v_b,i` and its angular velocity
//! `ω_b,i`), and by the principle of virtual power
//!
//! `τ_i = Σ_b v_b,i · (m_b (a_b − g) − F_b) + ω_b,i · (I_b α_b + ω_b × I_b ω_b − M_b)`
//!
//! where `a_b`, `α_b`, `ω_b` come from the state at `(q, q̇, q̈)`, `I_b` is
//! the inertia about the COM in ground axes, and `F_b`, `M_b` the applied
//! load's resultant and moment about the COM. The speeds are the
//! skeleton's (OpenSim's `u`, see [`JointMotion`]): coordinate rates `q̇`
//! for hinge, spherical and custom joints, so for a spherical joint's
//! three Euler angles `τ_i` is the generalized force conjugate to `q̇_i`,
//! not a moment about a fixed axis; angular velocities for ball, free and
//! scapulothoracic joints, as Simbody's mobilities.

use crate::biomech::geometry::{add, cross, dot, mat_mul, mat_vec, scale, sub, M3, V3};
use crate::biomech::kinematics::{BodyState, JointMotion, KinematicsError, Skeleton, SkeletonBody};
use crate::formats::expression::{Expression, ExpressionError};
use crate::formats::external_loads::{ExternalForce, ExternalLoads};
use crate::formats::file_error::FileError;
use crate::formats::function::Function;
use crate::formats::model::{CoordinateForceKind, CoordinateForceSpec, ModelFile};

/// A load on one body at one instant, everything in ground coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyLoad {
    /// The body, an index into [`Skeleton::bodies`].
    pub body: usize,
    /// Where the force acts: a ground position, m.
    pub point: V3,
    /// The force, N.
    pub force: V3,
    /// A free torque on the body, N·m.
    pub torque: V3,
}

/// A passive generalized force on one coordinate (`[[coordinate_force]]`),
/// in SI units: its value `Q(q, q̇)` (N·m or N) at the coordinate's value
/// `q` (rad or m) and rate `q̇`.
#[derive(Clone, Debug, PartialEq)]
pub enum CoordinateForceLaw {
    /// OpenSim's `CoordinateLimitForce`: `Q = −K_u(q) (q − q_u) + K_l(q)
    /// (q_l − q) − c (K_u(q)/k_u + K_l(q)/k_l) q̇`, the stiffness `K_u`
    /// rising from 0 at `q_u` to `k_u` at `q_u + w` and `K_l` falling from
    /// `k_l` at `q_l − w` to 0 at `q_l`, each by the quintic step
    /// `s(t) = t³ (10 − 15 t + 6 t²)`.
    Limit {
        /// `q_u`, rad or m.
        upper: f64,
        /// `k_u`, N·m/rad or N/m.
        upper_stiffness: f64,
        /// `q_l`, rad or m.
        lower: f64,
        /// `k_l`, N·m/rad or N/m.
        lower_stiffness: f64,
        /// `c`, N·m·s/rad or N·s/m.
        damping: f64,
        /// `w`, rad or m (> 0).
        transition: f64,
    },
    /// OpenSim's `SpringGeneralizedForce`: `Q = −k (q − q_0) − c q̇`.
    Spring {
        /// `k`, N·m/rad or N/m.
        stiffness: f64,
        /// `q_0`, rad or m.
        rest: f64,
        /// `c`, N·m·s/rad or N·s/m.
        viscosity: f64,
    },
    /// OpenSim's `ExpressionBasedCoordinateForce`: `Q = f(q, q̇)`, a Lepton
    /// expression in SI units (`q` rad or m, `qdot` rad/s or m/s, `Q` N·m
    /// or N; no degrees), evaluated as OpenSim evaluates it.
    Expression(Expression),
}

/// The model's `[[coordinate_force]]`s on `skeleton`: each one's
/// coordinate (index into the skeleton's coordinates) and law.
///
/// # Errors
/// A coordinate the skeleton does not have, naming the force; an
/// expression that does not parse (which the model check refuses first).
pub fn coordinate_forces(
    model: &ModelFile,
    skeleton: &Skeleton,
) -> Result<Vec<(usize, CoordinateForceLaw)>, KinematicsError> {
    let motion = motion_types(skeleton);
    model
        .coordinate_force
        .iter()
        .map(|c| {
            let name = c.coordinate.get_ref();
            let i = skeleton.coordinate_index(name).ok_or_else(|| {
                KinematicsError::UnknownCoordinate {
                    user: format!("coordinate force `{}`", c.name.get_ref()),
                    coordinate: name.clone(),
                }
            })?;
            let law = CoordinateForceLaw::new(c, motion[i]).map_err(|e| {
                KinematicsError::BadExpression {
                    force: c.name.get_ref().clone(),
                    message: e.to_string(),
                }
            })?;
            Ok((i, law))
        })
        .collect()
}

/// The quintic step from 0 at `x0` to 1 at `x1` (flat outside).
fn quintic_step(x: f64, x0: f64, x1: f64) -> f64 {
    let t = ((x - x0) / (x1 - x0)).clamp(0.0, 1.0);
    t * t * t * (10.0 + t * (6.0 * t - 15.0))
}

impl CoordinateForceLaw {
    /// The law of `spec` on a coordinate of `motion` type: a limit force's
    /// properties are in degrees on a rotational coordinate (converted
    /// here, as OpenSim does), as given on any other; an expression is in
    /// SI units on any coordinate.
    ///
    /// # Errors
    /// An expression that does not parse.
    pub fn new(spec: &CoordinateForceSpec, motion: MotionType) -> Result<Self, ExpressionError> {
        let v: Vec<f64> = spec.values().into_iter().map(|(_, x)| x).collect();
        Ok(match spec.kind.get_ref() {
            CoordinateForceKind::Limit => {
                let w = if motion == MotionType::Rotational {
                    std::f64::consts::PI / 180.0
                } else {
                    1.0
                };
                CoordinateForceLaw::Limit {
                    upper_stiffness: v[0] / w,
                    upper: v[1] * w,
                    lower_stiffness: v[2] / w,
                    lower: v[3] * w,
                    damping: v[4] / w,
                    transition: v[5] * w,
                }
            }
            CoordinateForceKind::Spring => CoordinateForceLaw::Spring {
                stiffness: v[0],
                rest: v[1],
                viscosity: v[2],
            },
            CoordinateForceKind::Expression => {
                CoordinateForceLaw::Expression(spec.parsed_expression()?)
            }
        })
    }

    /// `Q(q, q̇)`, N·m or N.
    pub fn value(&self, q: f64, qd: f64) -> f64 {
        match self {
            &CoordinateForceLaw::Limit {
                upper,
                upper_stiffness,
                lower,
                lower_stiffness,
                damping,
                transition,
            } => {
                let ku = upper_stiffness * quintic_step(q, upper, upper + transition);
                let kl = lower_stiffness * (1.0 - quintic_step(q, lower - transition, lower));
                -ku * (q - upper) + kl * (lower - q)
                    - damping * (ku / upper_stiffness + kl / lower_stiffness) * qd
            }
            &CoordinateForceLaw::Spring {
                stiffness,
                rest,
                viscosity,
            } => -stiffness * (q - rest) - viscosity * qd,
            CoordinateForceLaw::Expression(e) => e.eval(q, qd),
        }
    }
}

/// OpenSim's external loads bound to a skeleton's bodies, to be evaluated
/// at any time and pose (§10 of `../shared/research/opensim-mechanics.md`):
/// the force and the torque are given in `force_expressed_in_body` and
/// turned into ground with its current rotation; the point is given in
/// `point_expressed_in_body` and moves with it (a point given in ground
/// stays fixed in ground, one given in the body moves with the body);
/// without a point the force acts at the body's origin.
#[derive(Clone, Debug)]
pub struct AppliedLoads {
    forces: Vec<(ExternalForce, Frames)>,
}

/// The bodies of one force: `None` is the ground.
#[derive(Clone, Copy, Debug)]
struct Frames {
    body: usize,
    force: Option<usize>,
    point: Option<usize>,
}

impl AppliedLoads {
    /// Binds `loads` to the bodies of `skeleton`.
    ///
    /// # Errors
    /// A [`FileError`] naming the loads file, the force's line and the
    /// property for a body or frame the skeleton does not have (OpenSim
    /// falls back to ground, with a warning, for an unknown frame; wmido
    /// refuses it), or a force applied to the ground.
    pub fn new(skeleton: &Skeleton, loads: &ExternalLoads) -> Result<AppliedLoads, FileError> {
        let mut forces = Vec::with_capacity(loads.forces.len());
        for f in &loads.forces {
            let resolve = |property: &str, name: &str| {
                skeleton.resolve_body(name).map_err(|_| FileError {
                    file: loads.file.clone(),
                    line: f.line,
                    field: format!("ExternalForce `{}` {property}", f.name),
                    message: format!(
                        "no body `{name}` in the model (bodies welded to the ground or massless ones are merged by the .osim import)"
                    ),
                })
            };
            let body =
                resolve("applied_to_body", &f.applied_to_body)?.ok_or_else(|| FileError {
                    file: loads.file.clone(),
                    line: f.line,
                    field: format!("ExternalForce `{}` applied_to_body", f.name),
                    message: "a load on the ground moves nothing".into(),
                })?;
            let frames = Frames {
                body,
                force: resolve("force_expressed_in_body", &f.force_expressed_in_body)?,
                point: resolve("point_expressed_in_body", &f.point_expressed_in_body)?,
            };
            forces.push((f.clone(), frames));
        }
        Ok(AppliedLoads { forces })
    }

    /// The loads at time `t` (s) and the pose `states` (from
    /// [`Skeleton::state`] of the skeleton they were bound to), one per
    /// force, in ground coordinates.
    ///
    /// # Panics
    /// If `states` is shorter than that skeleton's bodies.
    pub fn at(&self, t: f64, states: &[BodyState]) -> Vec<BodyLoad> {
        let rotate = |frame: Option<usize>, v: V3| match frame {
            None => v,
            Some(i) => states[i].direction_to_ground(v),
        };
        self.forces
            .iter()
            .map(|(f, fr)| {
                let force = f
                    .force
                    .as_ref()
                    .map_or([0.0; 3], |l| rotate(fr.force, l.at(t)));
                let torque = f
                    .torque
                    .as_ref()
                    .map_or([0.0; 3], |l| rotate(fr.force, l.at(t)));
                let point = match &f.point {
                    Some(p) => {
                        let local = p.at(t);
                        match fr.point {
                            None => local,
                            Some(i) => states[i].to_ground(local),
                        }
                    }
                    None => states[fr.body].origin,
                };
                BodyLoad {
                    body: fr.body,
                    point,
                    force,
                    torque,
                }
            })
            .collect()
    }
}

/// The body's inertia about its COM in ground axes, `R I Rᵀ` (kg·m²),
/// `I` the tensor in body axes from its moments and products.
fn inertia_in_ground(body: &SkeletonBody, state: &BodyState) -> M3 {
    let (i, [xy, xz, yz]) = (body.inertia, body.products);
    let local = [[i[0], xy, xz], [xy, i[1], yz], [xz, yz, i[2]]];
    let r = &state.rotation;
    let rt = [
        [r[0][0], r[1][0], r[2][0]],
        [r[0][1], r[1][1], r[2][1]],
        [r[0][2], r[1][2], r[2][2]],
    ];
    mat_mul(&mat_mul(r, &local), &rt)
}

/// What a coordinate is, as OpenSim's `Coordinate::MotionType`: it names
/// inverse dynamics' columns (`_moment` for rotational, `_force` for every
/// other) and says which motion columns are converted from degrees.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MotionType {
    /// An angle, rad.
    Rotational,
    /// A length, m.
    Translational,
    /// Neither purely (a custom joint's axis driven through a function
    /// other than `±q`).
    Coupled,
    /// Driving no axis.
    Undefined,
}

/// The motion type of every coordinate, by index: rotational for hinge,
/// spherical, ball and scapulothoracic joints; a free joint's rotations
/// then translations; for a custom joint OpenSim's rule
/// (`CustomJoint::constructCoordinates`): over the six axes in order, an
/// axis driven by the coordinate through a linear function of slope ±1
/// makes it rotational (axes 1–3) or translational (axes 4–6), the last
/// such axis winning; driven otherwise, it is coupled unless an earlier
/// axis decided.
pub fn motion_types(skeleton: &Skeleton) -> Vec<MotionType> {
    let mut out = vec![MotionType::Undefined; skeleton.n_q()];
    for b in skeleton.bodies() {
        let r = b.joint.coordinates.clone();
        match &b.joint.motion {
            JointMotion::Hinge { .. }
            | JointMotion::Spherical { .. }
            | JointMotion::Ball
            | JointMotion::Scapulothoracic { .. } => {
                out[r].fill(MotionType::Rotational);
            }
            JointMotion::Free => {
                for (k, i) in r.enumerate() {
                    out[i] = if k < 3 {
                        MotionType::Rotational
                    } else {
                        MotionType::Translational
                    };
                }
            }
            JointMotion::Weld => {}
            JointMotion::Custom(axes) => {
                for (k, i) in r.enumerate() {
                    let mut mt = MotionType::Undefined;
                    for (j, a) in axes.iter().enumerate() {
                        if a.mobility != Some(k) {
                            continue;
                        }
                        let pure = matches!(a.function, Function::Linear { slope, .. } if slope.abs() == 1.0);
                        if pure {
                            mt = if j < 3 {
                                MotionType::Rotational
                            } else {
                                MotionType::Translational
                            };
                        } else if mt == MotionType::Undefined {
                            mt = MotionType::Coupled;
                        }
                    }
                    out[i] = mt;
                }
            }
        }
    }
    out
}

/// The generalized forces `τ` (one per coordinate, in the skeleton's
/// coordinate order: N·m for an angle, N for a length) that produce the
/// motion `q` (rad or m), `qd` (rad/s or m/s), `qdd` (rad/s² or m/s²) under
/// `gravity` (m/s², ground) and the loads `loads` gives for the pose (the
/// states of [`Skeleton::state`]; e.g. [`AppliedLoads::at`]), constraints
/// left out.
///
/// # Errors
/// [`KinematicsError::Length`] or [`KinematicsError::NonFinite`] for `q`,
/// `qd`, `qdd`; a load naming a body the skeleton does not have is
/// [`KinematicsError::Length`] with `what = "load body"`.
pub fn generalized_forces(
    skeleton: &Skeleton,
    gravity: V3,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    loads: impl FnOnce(&[BodyState]) -> Vec<BodyLoad>,
) -> Result<Vec<f64>, KinematicsError> {
    let bodies = skeleton.bodies();
    let states = skeleton.state(q, qd, qdd)?;
    let loads = loads(&states);
    if let Some(l) = loads.iter().find(|l| l.body >= bodies.len()) {
        return Err(KinematicsError::Length {
            what: "load body",
            expected: bodies.len(),
            got: l.body,
        });
    }
    // the residual wrench of each body at its COM: inertial minus applied
    let mut wrench: Vec<(V3, V3)> = bodies
        .iter()
        .zip(&states)
        .map(|(b, s)| {
            let inertia = inertia_in_ground(b, s);
            let force = scale(b.mass, sub(s.com_acc, gravity));
            let moment = add(
                mat_vec(&inertia, s.alpha),
                cross(s.omega, mat_vec(&inertia, s.omega)),
            );
            (force, moment)
        })
        .collect();
    for l in &loads {
        let (f, m) = &mut wrench[l.body];
        let arm = sub(l.point, states[l.body].com);
        *f = sub(*f, l.force);
        *m = sub(sub(*m, cross(arm, l.force)), l.torque);
    }
    let n = skeleton.n_q();
    let zeros = vec![0.0; n];
    let mut unit = vec![0.0; n];
    let mut tau = Vec::with_capacity(n);
    for i in 0..n {
        unit[i] = 1.0;
        let partial = skeleton.state(q, &unit, &zeros)?;
        unit[i] = 0.0;
        let t = partial.iter().zip(&wrench).fold(0.0, |t, (p, (f, m))| {
            t + dot(p.com_vel, *f) + dot(p.omega, *m)
        });
        tau.push(t);
    }
    Ok(tau)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formats::default_model;

    /// A rod on a hinge about z at (0, 1, 0), its COM 0.4 m below.
    const PENDULUM: &str = r#"
[model]
name = "pendulum"
gravity = [0.0, -9.81, 0.0]

[[body]]
name = "rod"
mass = 2.0
com = [0.0, -0.4, 0.0]
inertia = [0.05, 0.03, 0.07]

[[joint]]
name = "pivot"
kind = "hinge"
parent = "ground"
child = "rod"
parent_location = [0.0, 1.0, 0.0]
child_location = [0.0, 0.0, 0.0]
axis = [0.0, 0.0, 1.0]
coordinates = ["theta"]
"#;

    /// A pendulum (one hinge about z, COM at distance `l` below the pivot)
    /// against its analytic moment `(I_z + m l²) θ̈ + m g l sin θ`.
    #[test]
    fn a_pendulum_matches_its_equation_of_motion() {
        let model = crate::formats::model::parse_model(PENDULUM, "pendulum.toml").unwrap();
        let sk = Skeleton::new(&model).unwrap();
        let (m, l, iz, g) = (2.0, 0.4, 0.07, 9.81);
        for &(th, thd, thdd) in &[(0.3, 1.2, -2.0), (-1.1, -0.4, 3.5), (2.0, 0.0, 0.0)] {
            let tau =
                generalized_forces(&sk, [0.0, -g, 0.0], &[th], &[thd], &[thdd], |_| Vec::new())
                    .unwrap();
            let want = (iz + m * l * l) * thdd + m * g * l * f64::sin(th);
            assert!(
                (tau[0] - want).abs() < 1e-12 * want.abs().max(1.0),
                "{tau:?} vs {want}"
            );
        }
        // a horizontal force F at the tip (distance 2l) adds −F·2l·cos θ
        let tip = |th: f64| [2.0 * l * f64::sin(th), 1.0 - 2.0 * l * f64::cos(th), 0.0];
        let th = 0.7;
        let load = BodyLoad {
            body: 0,
            point: tip(th),
            force: [5.0, 0.0, 0.0],
            torque: [0.0, 0.0, 0.25],
        };
        let tau =
            generalized_forces(&sk, [0.0, -g, 0.0], &[th], &[0.0], &[0.0], |_| vec![load]).unwrap();
        let want = m * g * l * f64::sin(th) - 5.0 * 2.0 * l * f64::cos(th) - 0.25;
        assert!((tau[0] - want).abs() < 1e-12, "{} vs {want}", tau[0]);
    }

    /// The default model (spherical joints): the power balance `Σ τ_i q̇_i =
    /// dT/dt + d(potential)/dt`, with the kinetic energy `T` and the
    /// potential `−Σ m g·c` differentiated by central differences along a
    /// smooth motion (an independent route: no partial velocities).
    #[test]
    fn the_default_model_balances_power() {
        let model = default_model::load().unwrap().0;
        let sk = Skeleton::new(&model).unwrap();
        let g = model.model.gravity.value();
        let n = sk.n_q();
        let motion = |t: f64| -> (Vec<f64>, Vec<f64>, Vec<f64>) {
            let mut q = vec![0.0; n];
            let mut qd = vec![0.0; n];
            let mut qdd = vec![0.0; n];
            for k in 0..n {
                let (a, w, p) = (0.3 + 0.05 * k as f64, 1.0 + 0.37 * k as f64, 0.2 * k as f64);
                q[k] = a * f64::sin(w * t + p);
                qd[k] = a * w * f64::cos(w * t + p);
                qdd[k] = -a * w * w * f64::sin(w * t + p);
            }
            (q, qd, qdd)
        };
        let energy = |t: f64| -> f64 {
            let (q, qd, qdd) = motion(t);
            let st = sk.state(&q, &qd, &qdd).unwrap();
            sk.bodies().iter().zip(&st).fold(0.0, |e, (b, s)| {
                let iw = mat_vec(&inertia_in_ground(b, s), s.omega);
                e + 0.5 * b.mass * dot(s.com_vel, s.com_vel) + 0.5 * dot(s.omega, iw)
                    - b.mass * dot(g, s.com)
            })
        };
        let h = 1e-4;
        for &t in &[0.1, 0.8, 1.7] {
            let (q, qd, qdd) = motion(t);
            let tau = generalized_forces(&sk, g, &q, &qd, &qdd, |_| Vec::new()).unwrap();
            let power: f64 = tau.iter().zip(&qd).map(|(a, b)| a * b).sum();
            let de = (energy(t + h) - energy(t - h)) / (2.0 * h);
            assert!(
                (power - de).abs() < 1e-6 * power.abs().max(1.0),
                "t = {t}: power {power}, dE/dt {de}"
            );
        }
    }

    /// The pendulum of the first test with an `ExternalLoads` file: a
    /// point given in ground stays in ground, one given in the body moves
    /// with it, the force is turned from its frame, and bodies the model
    /// lacks are errors naming the file, line and property.
    #[test]
    fn loads_follow_their_frames() {
        use crate::formats::external_loads::parse_external_loads;
        use crate::formats::motion::Motion;
        let model = crate::formats::model::parse_model(PENDULUM, "pendulum.toml").unwrap();
        let sk = Skeleton::new(&model).unwrap();
        let force = |body: &str, frame: &str, point_frame: &str| {
            format!(
                r#"<OpenSimDocument Version="40000"><ExternalLoads name="l"><objects>
<ExternalForce name="f">
<applied_to_body>{body}</applied_to_body>
<force_expressed_in_body>{frame}</force_expressed_in_body>
<point_expressed_in_body>{point_frame}</point_expressed_in_body>
<force_identifier>f_</force_identifier>
<point_identifier>p_</point_identifier>
</ExternalForce></objects><datafile>d.mot</datafile></ExternalLoads></OpenSimDocument>"#
            )
        };
        let data = || Motion {
            names: ["f_x", "f_y", "f_z", "p_x", "p_y", "p_z"]
                .map(String::from)
                .to_vec(),
            time: vec![0.0],
            values: [1.0, 0.0, 0.0, 0.0, -0.8, 0.0].map(|v| vec![v]).to_vec(),
            in_degrees: false,
            labels_at: None,
        };
        let bind = |xml: String| {
            let l = parse_external_loads(&xml, "l.xml", |_| Ok(("d.mot".into(), data()))).unwrap();
            AppliedLoads::new(&sk, &l)
        };
        let th = 0.5f64;
        let st = sk.state(&[th], &[0.0], &[0.0]).unwrap();
        // in ground: the point (0, −0.8) of ground, the force along ground x
        let g = bind(force("rod", "ground", "ground")).unwrap().at(0.0, &st);
        assert_eq!(
            (g[0].point, g[0].force),
            ([0.0, -0.8, 0.0], [1.0, 0.0, 0.0])
        );
        // in the rod: its point (0, −0.8) below the pivot at (0, 1), turned by θ
        let b = bind(force("rod", "rod", "rod")).unwrap().at(0.0, &st);
        let (s, c) = th.sin_cos();
        let want_p = [0.8 * s, 1.0 - 0.8 * c, 0.0];
        let want_f = [c, s, 0.0];
        for k in 0..3 {
            assert!((b[0].point[k] - want_p[k]).abs() < 1e-15);
            assert!((b[0].force[k] - want_f[k]).abs() < 1e-15);
        }
        let e = bind(force("arm", "ground", "ground")).unwrap_err();
        assert_eq!((e.file.as_str(), e.line), ("l.xml", 2));
        assert!(
            e.field.contains("applied_to_body") && e.message.contains("`arm`"),
            "{e}"
        );
        let e = bind(force("rod", "hand", "ground")).unwrap_err();
        assert!(e.field.contains("force_expressed_in_body"), "{e}");
        let e = bind(force("ground", "ground", "ground")).unwrap_err();
        assert!(e.message.contains("ground"), "{e}");
    }

    #[test]
    fn a_load_on_an_unknown_body_is_an_error() {
        let model = default_model::load().unwrap().0;
        let sk = Skeleton::new(&model).unwrap();
        let n = sk.n_q();
        let load = BodyLoad {
            body: sk.n_bodies(),
            point: [0.0; 3],
            force: [0.0; 3],
            torque: [0.0; 3],
        };
        let z = vec![0.0; n];
        assert!(generalized_forces(&sk, [0.0; 3], &z, &z, &z, |_| vec![load]).is_err());
    }
}
