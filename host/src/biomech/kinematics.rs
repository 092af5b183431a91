//! Forward kinematics of the model's tree of rigid bodies:
//! poses, angular and linear velocities and accelerations of every body from
//! the generalized coordinates and their first two time derivatives.
//!
//! # Frames and conventions
//!
//! * Every frame is right-handed; vectors are column vectors.
//! * A body's **rotation** `R` maps body coordinates to ground coordinates:
//!   `x_ground = R · x_body + p`, where `p` is the ground position of the
//!   body frame's origin. Column `j` of `R` is body axis `j` written in
//!   ground coordinates. `rotation[i][j]` is row `i`, column `j`.
//! * The **ground** is the fixed root frame (`R = I`, `p = 0`). It is not a
//!   body and has no index: wherever a body index is expected, `None` means
//!   the ground.
//! * Angular velocities `ω` and accelerations `α`, linear velocities and
//!   accelerations are all written in **ground** coordinates (rad/s, rad/s²,
//!   m/s, m/s²), and are derivatives with respect to the ground frame.
//! * Units: lengths m, angles rad, time s, mass kg, inertia kg·m².
//!
//! # Joints
//!
//! Each body has exactly one joint to its parent (another body or the
//! ground). The joint centre is the point `parent_location` of the parent
//! frame and, coinciding with it, the point `child_location` of the child
//! frame. The child's rotation is `R_child = R_parent · R_joint(q)`, so
//!
//! ```text
//! p_child = p_parent + R_parent · parent_location − R_child · child_location
//! ```
//!
//! * **hinge**: `R_joint(q) = Rot(axis, q)`, a right-handed rotation by `q`
//!   (rad) about the unit `axis` written in the parent frame (the model file
//!   gives any non-zero vector; it is normalized here). Since
//!   `Rot(axis, q) · axis = axis`, the axis has the same coordinates in the
//!   child frame.
//! * **spherical** with sequence `"abc"` (consecutive axes different: a
//!   permutation of `xyz`, or a proper Euler sequence such as ISB's `yzy`) and
//!   coordinates `(q0, q1, q2)`:
//!   `R_joint = R_a(q0) · R_b(q1) · R_c(q2)`, where `R_x`, `R_y`, `R_z` are
//!   the elementary right-handed rotations about the coordinate axes. These
//!   are **body-fixed (intrinsic)** successive rotations: first by `q0`
//!   about the parent's axis `a`, then by `q1` about the once-rotated
//!   (intermediate) frame's axis `b`, then by `q2` about the twice-rotated
//!   (child) frame's axis `c`. (Read right to left, the same matrix is the
//!   extrinsic sequence `c, b, a` about the fixed parent axes.) At `q = 0`
//!   the child frame is aligned with the parent frame.
//! * **weld**: `R_joint = I`; the child moves rigidly with its parent.
//!
//! These three, when the model gives no joint-frame orientation, use the
//! formulas below. Every other joint ([`JointMotion`]: OpenSim's custom,
//! ball, free and scapulothoracic joints, and any joint whose frames are
//! oriented) goes through OpenSim's frames (`opensim-mechanics.md` §1.1):
//!
//! ```text
//! X_G,child = X_G,parent · X_PF · X_FM(q) · X_CM⁻¹
//! ```
//!
//! with `X_PF = (R(parent_orientation), parent_location)` the parent joint
//! frame F in the parent body, `X_CM` likewise the child joint frame M in
//! the child body, and `X_FM(q)` Simbody's mobilizer of the kind, whose
//! velocity `(ω_FM, ṗ_FM)` and acceleration are in F. `qd` and `qdd` are
//! OpenSim's speeds `u` and their rates, which are not always `q̇`: for
//! ball, free and the first three coordinates of scapulothoracic joints
//! `u` is the angular velocity of M in F in F's axes (and, for free, M's
//! origin velocity in F), see [`JointMotion`]. Locked coordinates are
//! held at their defaults (rates 0) whatever `q` says;
//! [`Skeleton::fill_coupled`] computes coupled coordinates.
//!
//! # Velocities and accelerations (the Newton–Euler forward pass)
//!
//! With `w` the child's angular velocity relative to the parent, in parent
//! coordinates (`[w]× = Ṙ_joint · R_jointᵀ`), and `ẇ` its time derivative
//! (in the parent frame):
//!
//! ```text
//! ω_c = ω_p + R_p w
//! α_c = α_p + R_p ẇ + ω_p × (R_p w)
//! ```
//!
//! * hinge: `w = e q̇`, `ẇ = e q̈` (`e` the unit axis).
//! * spherical `"abc"`: with `u0 = e_a`, `u1 = R_a(q0) e_b`,
//!   `u2 = R_a(q0) R_b(q1) e_c` and `w01 = u0 q̇0 + u1 q̇1` (the angular
//!   velocity of the intermediate frame),
//!
//!   ```text
//!   w = u0 q̇0 + u1 q̇1 + u2 q̇2
//!   ẇ = u0 q̈0 + u1 q̈1 + u2 q̈2 + q̇0 q̇1 (u0 × u1) + q̇2 (w01 × u2)
//!   ```
//!
//!   (the last two terms come from the rotating axes: `u̇1 = (u0 q̇0) × u1`
//!   and `u̇2 = w01 × u2`).
//!
//! The joint centre is a material point of both bodies; its velocity and
//! acceleration follow from the parent, and every point `x` of a body from
//! a reference point `o` of the same body by the rigid-body formulas
//! `v = v_o + ω × r`, `a = a_o + α × r + ω × (ω × r)` with `r = x − o`.
//!
//! # Coordinates
//!
//! The generalized coordinates are numbered `0..n_q` in the order the
//! joints appear in the model file, each joint's coordinates in the order
//! it lists them ([`Skeleton::coordinate_names`]), so a motion file's
//! columns can be mapped by name. Bodies are stored (and their states
//! returned) in a topological order, parents before children; this order is
//! the model file's where that is already topological.

use std::collections::BTreeMap;
use std::fmt;
use std::ops::Range;

use crate::formats::function::Function;
use crate::formats::model::{Joint, JointKind, ModelFile};

use crate::biomech::geometry::{
    add, cross, dot, mat_mul, mat_vec, scale, sub, transpose, IDENTITY, M3, V3,
};

fn unit_vector(k: usize) -> V3 {
    let mut e = [0.0; 3];
    e[k] = 1.0;
    e
}

/// The elementary right-handed rotation by `q` about coordinate axis `k`.
fn elementary(k: usize, q: f64) -> M3 {
    let (s, c) = q.sin_cos();
    match k {
        0 => [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]],
        1 => [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]],
        _ => [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]],
    }
}

/// Rodrigues: the right-handed rotation by `q` about the unit vector `e`.
fn axis_angle(e: V3, q: f64) -> M3 {
    let (s, c) = q.sin_cos();
    let t = 1.0 - c;
    [
        [
            c + t * e[0] * e[0],
            t * e[0] * e[1] - s * e[2],
            t * e[0] * e[2] + s * e[1],
        ],
        [
            t * e[1] * e[0] + s * e[2],
            c + t * e[1] * e[1],
            t * e[1] * e[2] - s * e[0],
        ],
        [
            t * e[2] * e[0] - s * e[1],
            t * e[2] * e[1] + s * e[0],
            c + t * e[2] * e[2],
        ],
    ]
}

fn finite3(v: &V3) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// Why a skeleton could not be built or a state computed.
#[derive(Clone, Debug, PartialEq)]
pub enum KinematicsError {
    /// A joint names a body that does not exist (`ground` may only be a
    /// parent).
    UnknownBody {
        /// The joint.
        joint: String,
        /// The name it uses.
        body: String,
    },
    /// Two bodies share a name, or a body is called `ground`.
    DuplicateBody {
        /// The name.
        body: String,
    },
    /// A body has no joint to a parent.
    NoParentJoint {
        /// The body.
        body: String,
    },
    /// A body is the child of more than one joint.
    TwoParentJoints {
        /// The body.
        body: String,
    },
    /// Some bodies are not connected to the ground: their parent chain loops.
    Cycle {
        /// The bodies on or hanging from the loop, in model-file order.
        bodies: Vec<String>,
    },
    /// A joint lists the wrong number of coordinates for its kind.
    CoordinateCount {
        /// The joint.
        joint: String,
        /// What its kind (or a custom joint's transform) uses.
        expected: usize,
        /// What it lists.
        got: usize,
    },
    /// Two coordinates share a name.
    DuplicateCoordinate {
        /// The name.
        coordinate: String,
    },
    /// A hinge has no axis, or a zero or non-finite one.
    BadAxis {
        /// The joint.
        joint: String,
    },
    /// A spherical joint has no sequence, or one that is not a permutation
    /// of `xyz`.
    BadSequence {
        /// The joint.
        joint: String,
        /// What it gives (empty when missing).
        sequence: String,
    },
    /// A location, COM, mass or inertia of the model is not finite.
    NonFiniteModel {
        /// Which field (e.g. `joint elbow parent_location`).
        field: String,
    },
    /// A `custom` joint's transform or a `scapulothoracic` joint's
    /// parameters are missing or wrong (the model parser checks them too).
    BadJoint {
        /// The joint.
        joint: String,
        /// What is wrong.
        message: String,
    },
    /// An input slice has the wrong length.
    Length {
        /// `q`, `qd` or `qdd`.
        what: &'static str,
        /// The number of coordinates.
        expected: usize,
        /// Its length.
        got: usize,
    },
    /// An input value is NaN or infinite.
    NonFinite {
        /// `q`, `qd` or `qdd`.
        what: &'static str,
        /// The coordinate index.
        index: usize,
    },
    /// A coupler, coordinate description or path point names a
    /// coordinate no joint has.
    UnknownCoordinate {
        /// What names it (`bundle BIC point 2`, `[[coordinate]]`).
        user: String,
        /// The name.
        coordinate: String,
    },
    /// A `[[coordinate_force]]` of kind `expression` whose expression does
    /// not parse (the model check refuses it first).
    BadExpression {
        /// The force.
        force: String,
        /// The parser's message.
        message: String,
    },
}

impl fmt::Display for KinematicsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::UnknownBody { joint, body } => {
                write!(f, "joint `{joint}` names unknown body `{body}`")
            }
            Self::DuplicateBody { body } => write!(f, "duplicate or reserved body name `{body}`"),
            Self::NoParentJoint { body } => write!(f, "body `{body}` has no joint to a parent"),
            Self::TwoParentJoints { body } => {
                write!(f, "body `{body}` is the child of two joints")
            }
            Self::Cycle { bodies } => write!(
                f,
                "bodies not connected to the ground (their joints form a loop): {}",
                bodies.join(", ")
            ),
            Self::CoordinateCount {
                joint,
                expected,
                got,
            } => write!(
                f,
                "joint `{joint}` needs {expected} coordinates, lists {got}"
            ),
            Self::DuplicateCoordinate { coordinate } => {
                write!(f, "duplicate coordinate `{coordinate}`")
            }
            Self::BadAxis { joint } => {
                write!(f, "hinge `{joint}` needs a non-zero finite axis")
            }
            Self::BadSequence { joint, sequence } => write!(
                f,
                "spherical joint `{joint}` needs a rotation sequence of three axes of x, y, z with consecutive ones different, got \"{sequence}\""
            ),
            Self::NonFiniteModel { field } => write!(f, "{field} is not finite"),
            Self::BadJoint { joint, message } => write!(f, "joint `{joint}`: {message}"),
            Self::Length {
                what,
                expected,
                got,
            } => write!(f, "{what} has {got} values, the skeleton has {expected} coordinates"),
            Self::NonFinite { what, index } => {
                write!(f, "{what}[{index}] is not a finite number")
            }
            Self::UnknownCoordinate { user, coordinate } => {
                write!(f, "{user} names an unknown coordinate `{coordinate}`")
            }
            Self::BadExpression { force, message } => {
                write!(f, "coordinate force `{force}`: expression {message}")
            }
        }
    }
}

impl std::error::Error for KinematicsError {}

/// One axis of a `custom` joint's spatial transform, as the skeleton
/// evaluates it: the value `function(q_k)` of the joint's coordinate `k`
/// (rad about `axis` for a rotation, m along it for a translation), or
/// `function(0)` when no coordinate drives it.
#[derive(Clone, Debug, PartialEq)]
pub struct CustomAxis {
    /// Unit axis, parent joint frame F.
    pub axis: [f64; 3],
    /// The driving coordinate, as an index among the joint's own
    /// coordinates (Simbody's mobility index).
    pub mobility: Option<usize>,
    /// The function.
    pub function: Function,
}

/// How a joint lets its child move relative to its parent.
///
/// Every kind moves the child joint frame M relative to the parent joint
/// frame F (`X_FM`, Simbody's mobilizer); `qd` and `qdd` in
/// [`Skeleton::state`] are, per kind, OpenSim's speeds `u` and their rates:
/// `q̇` for spherical, hinge and custom joints; the angular velocity of M
/// in F, in F's axes (and for `Free` then M's origin velocity in F) for
/// ball, free and the first three of scapulothoracic (whose fourth, the
/// winging, is `q̇`).
#[derive(Clone, Debug, PartialEq)]
pub enum JointMotion {
    /// Three rotations `R_a(q0) · R_b(q1) · R_c(q2)` (body-fixed, see the
    /// module docs).
    Spherical {
        /// The axes `a, b, c` as indices (0 = x, 1 = y, 2 = z).
        sequence: [usize; 3],
    },
    /// One rotation by `q` about `axis`.
    Hinge {
        /// Unit rotation axis, parent frame (equal in the child frame).
        axis: [f64; 3],
    },
    /// No relative motion.
    Weld,
    /// OpenSim's `CustomJoint`: `R_FM = R(v1, a1) R(v2, a2) R(v3, a3)`,
    /// `p_FM = v4 a4 + v5 a5 + v6 a6` (in F), `v_i` the axes' values.
    ///
    /// Velocities and accelerations are Simbody's `FunctionBased`
    /// mobilizer's, `V = H u`, `A = H u̇ + Ḣ u`, `u = q̇`, with its two
    /// departures from the exact derivatives of the pose
    /// (`opensim-mechanics.md` §1.2): in `H` the angle of a rotation with no
    /// coordinate counts as 0 (quirk 1; exact when rotation1 and rotation2
    /// are not non-zero constants), and in `Ḣ` the rate of the second
    /// column of `W = [a1, R1 a2, R1 R2 a3]` is `ω₁ × W₂` with `ω₁` the
    /// angular velocity of mobility 0 alone and that of the third `ω₂ × W₃`
    /// with `ω₂` the one of every mobility but index 2 (quirk 2; exact when
    /// each rotation has its own coordinate in mobility order, not when one
    /// coordinate drives several rotations, as Rajagopal's knee).
    Custom(Box<[CustomAxis; 6]>),
    /// OpenSim's `BallJoint`: `R_FM = R_x(q0) R_y(q1) R_z(q2)`; speeds are
    /// `ω_FM` in F.
    Ball,
    /// OpenSim's `FreeJoint`: rotation as `Ball`, `p_FM = (q3, q4, q5)` in
    /// F; speeds `(ω_FM, ṗ_FM)` in F.
    Free,
    /// OpenSim's `ScapulothoracicJoint` (`opensim-mechanics.md` §2): an
    /// ellipsoid mobilizer in the frame `F·R_z(π/2)` (`R = R_x(q0) R_y(q1)
    /// R_z(q2)`, `p = semi ∘ n`, `n` the rotated z axis; speeds `ω` in that
    /// frame), then `R_z(−π/2)`, then the winging pin by `q3` about the line
    /// through `pin_origin` along `pin[·][2]`.
    Scapulothoracic {
        /// The ellipsoid's semi-axes in the ellipsoid frame, m
        /// (`(rY, rX, rZ)` of OpenSim's radii).
        semi: [f64; 3],
        /// The pin frame in the intermediate body: its rotation (z column
        /// the winging axis).
        pin: [[f64; 3]; 3],
        /// The pin frame's origin there, m.
        pin_origin: [f64; 3],
    },
}

/// A mobilizer's motion across the joint: `X_FM` and its rates, all in F.
#[derive(Clone, Copy, Debug)]
struct Across {
    /// `R_FM`.
    r: M3,
    /// `p_FM`, m.
    p: V3,
    /// `ω_FM`, rad/s.
    w: V3,
    /// `ṗ_FM` (derivative in F), m/s.
    v: V3,
    /// `ω̇_FM`, rad/s².
    wd: V3,
    /// `p̈_FM`, m/s².
    a: V3,
}

fn body_fixed_xyz(q: &[f64]) -> M3 {
    mat_mul(
        &mat_mul(&elementary(0, q[0]), &elementary(1, q[1])),
        &elementary(2, q[2]),
    )
}

/// The angular velocity `ω` (in the parent's axes) of `R_x(a) R_y(b)
/// R_z(c)` ([`body_fixed_xyz`]) at angles `q` with rates `qd`, `qdd`:
/// `ω = ȧ x̂ + ḃ e₂ + ċ e₃` with `e₂ = R_x ŷ`, `e₃ = R_x R_y ẑ`, and
/// `ω̇ = ä x̂ + b̈ e₂ + c̈ e₃ + ḃ ė₂ + ċ ė₃`, `ė₂ = ȧ x̂ × e₂`, `ė₃ = (ȧ x̂
/// + ḃ e₂) × e₃` (rad/s, rad/s²).
fn xyz_angular_velocity(q: V3, qd: V3, qdd: V3) -> (V3, V3) {
    let (sa, ca) = q[0].sin_cos();
    let (sb, cb) = q[1].sin_cos();
    let e1 = [1.0, 0.0, 0.0];
    let e2 = [0.0, ca, sa];
    let e3 = [sb, -sa * cb, ca * cb];
    let w12 = add(scale(qd[0], e1), scale(qd[1], e2));
    let w = add(w12, scale(qd[2], e3));
    let e2d = scale(qd[0], cross(e1, e2));
    let e3d = cross(w12, e3);
    let wd = add(
        add(add(scale(qdd[0], e1), scale(qdd[1], e2)), scale(qdd[2], e3)),
        add(scale(qd[1], e2d), scale(qd[2], e3d)),
    );
    (w, wd)
}

/// Simbody's FunctionBased mobilizer (see [`JointMotion::Custom`]).
fn custom_across(axes: &[CustomAxis; 6], q: &[f64], u: &[f64], ud: &[f64]) -> Across {
    let n = q.len();
    let mut val = [0.0; 6];
    let mut d1 = [0.0; 6];
    let mut d2 = [0.0; 6];
    for (i, a) in axes.iter().enumerate() {
        match a.mobility {
            Some(k) => [val[i], d1[i], d2[i]] = a.function.eval(q[k]),
            None => val[i] = a.function.eval(0.0)[0],
        }
    }
    let ax = |i: usize| axes[i].axis;
    let r1 = axis_angle(ax(0), val[0]);
    let r12 = mat_mul(&r1, &axis_angle(ax(1), val[1]));
    let r = mat_mul(&r12, &axis_angle(ax(2), val[2]));
    // W of H: a constant angle counts as 0 (quirk 1)
    let angle = |i: usize| {
        if axes[i].mobility.is_some() {
            val[i]
        } else {
            0.0
        }
    };
    let h1 = axis_angle(ax(0), angle(0));
    let h12 = mat_mul(&h1, &axis_angle(ax(1), angle(1)));
    let wh = [ax(0), mat_vec(&h1, ax(1)), mat_vec(&h12, ax(2))];
    // W of Ḣ: the true angles
    let wt = [ax(0), mat_vec(&r1, ax(1)), mat_vec(&r12, ax(2))];
    let (mut w, mut w1, mut w2) = ([0.0; 3], [0.0; 3], [0.0; 3]);
    for i in 0..3 {
        if let Some(k) = axes[i].mobility {
            let c = scale(d1[i] * u[k], wh[i]);
            w = add(w, c);
            if k == 0 {
                w1 = add(w1, c);
            }
            if n <= 2 || k != 2 {
                w2 = add(w2, c);
            }
        }
    }
    let wdot = [[0.0; 3], cross(w1, wt[1]), cross(w2, wt[2])];
    let mut wd = [0.0; 3];
    for i in 0..3 {
        if let Some(k) = axes[i].mobility {
            wd = add(wd, scale(d1[i] * ud[k], wh[i]));
            wd = add(wd, scale(d1[i] * u[k], wdot[i]));
            wd = add(wd, scale(d2[i] * u[k] * u[k], wt[i]));
        }
    }
    let (mut p, mut v, mut a) = ([0.0; 3], [0.0; 3], [0.0; 3]);
    for i in 3..6 {
        p = add(p, scale(val[i], ax(i)));
        if let Some(k) = axes[i].mobility {
            v = add(v, scale(d1[i] * u[k], ax(i)));
            a = add(a, scale(d1[i] * ud[k] + d2[i] * u[k] * u[k], ax(i)));
        }
    }
    Across { r, p, w, v, wd, a }
}

impl JointMotion {
    /// The model-file kind.
    pub fn kind(&self) -> JointKind {
        match self {
            Self::Spherical { .. } => JointKind::Spherical,
            Self::Hinge { .. } => JointKind::Hinge,
            Self::Weld => JointKind::Weld,
            Self::Custom(_) => JointKind::Custom,
            Self::Ball => JointKind::Ball,
            Self::Free => JointKind::Free,
            Self::Scapulothoracic { .. } => JointKind::Scapulothoracic,
        }
    }

    /// The number of generalized coordinates.
    pub fn n_coordinates(&self) -> usize {
        match self {
            Self::Spherical { .. } | Self::Ball => 3,
            Self::Hinge { .. } => 1,
            Self::Weld => 0,
            Self::Free => 6,
            Self::Scapulothoracic { .. } => 4,
            Self::Custom(axes) => axes
                .iter()
                .filter_map(|a| a.mobility)
                .max()
                .map_or(0, |k| k + 1),
        }
    }

    /// `(R_joint, w, ẇ)` for the joint's coordinates and their derivatives:
    /// the relative rotation (child to parent coordinates), the relative
    /// angular velocity and its derivative, in parent coordinates (the
    /// spherical, hinge and weld joints without offset frames).
    fn relative(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> (M3, V3, V3) {
        match *self {
            Self::Hinge { axis } => (
                axis_angle(axis, q[0]),
                scale(qd[0], axis),
                scale(qdd[0], axis),
            ),
            Self::Spherical {
                sequence: [a, b, c],
            } => {
                let ra = elementary(a, q[0]);
                let rab = mat_mul(&ra, &elementary(b, q[1]));
                let r = mat_mul(&rab, &elementary(c, q[2]));
                let u0 = unit_vector(a);
                let u1 = mat_vec(&ra, unit_vector(b));
                let u2 = mat_vec(&rab, unit_vector(c));
                let w01 = add(scale(qd[0], u0), scale(qd[1], u1));
                let w = add(w01, scale(qd[2], u2));
                let mut wd = add(add(scale(qdd[0], u0), scale(qdd[1], u1)), scale(qdd[2], u2));
                wd = add(wd, scale(qd[0] * qd[1], cross(u0, u1)));
                wd = add(wd, scale(qd[2], cross(w01, u2)));
                (r, w, wd)
            }
            _ => (IDENTITY, [0.0; 3], [0.0; 3]),
        }
    }

    /// The whole motion across the joint (every kind but scapulothoracic,
    /// which is a chain: see [`Skeleton::state`]).
    fn across(&self, q: &[f64], u: &[f64], ud: &[f64]) -> Across {
        let zero = [0.0; 3];
        match self {
            Self::Custom(axes) => custom_across(axes, q, u, ud),
            Self::Ball => Across {
                r: body_fixed_xyz(q),
                p: zero,
                w: [u[0], u[1], u[2]],
                v: zero,
                wd: [ud[0], ud[1], ud[2]],
                a: zero,
            },
            Self::Free => Across {
                r: body_fixed_xyz(q),
                p: [q[3], q[4], q[5]],
                w: [u[0], u[1], u[2]],
                v: [u[3], u[4], u[5]],
                wd: [ud[0], ud[1], ud[2]],
                a: [ud[3], ud[4], ud[5]],
            },
            Self::Scapulothoracic { semi, .. } => {
                // the ellipsoid mobilizer alone
                let r = body_fixed_xyz(q);
                let nrm = [r[0][2], r[1][2], r[2][2]];
                let w = [u[0], u[1], u[2]];
                let wd = [ud[0], ud[1], ud[2]];
                let d = |x: V3| [semi[0] * x[0], semi[1] * x[1], semi[2] * x[2]];
                let ndot = cross(w, nrm);
                Across {
                    r,
                    p: d(nrm),
                    w,
                    v: d(ndot),
                    wd,
                    a: d(add(cross(wd, nrm), cross(w, ndot))),
                }
            }
            _ => {
                let (r, w, wd) = self.relative(q, u, ud);
                Across {
                    r,
                    p: zero,
                    w,
                    v: zero,
                    wd,
                    a: zero,
                }
            }
        }
    }
}

/// The state of the frame fixed to `s`'s body with pose `(r, p)` in `s`.
fn attach(s: &BodyState, r: &M3, p: V3) -> BodyState {
    let rp = mat_vec(&s.rotation, p);
    let origin = add(s.origin, rp);
    BodyState {
        rotation: mat_mul(&s.rotation, r),
        origin,
        origin_vel: s.velocity_of(origin),
        origin_acc: s.acceleration_of(origin),
        ..*s
    }
}

/// The state of frame M moving across a mobilizer from frame `f` (F).
fn across(f: &BodyState, m: &Across) -> BodyState {
    let r_g = mat_vec(&f.rotation, m.p);
    let w_g = mat_vec(&f.rotation, m.w);
    let v_g = mat_vec(&f.rotation, m.v);
    let origin = add(f.origin, r_g);
    BodyState {
        rotation: mat_mul(&f.rotation, &m.r),
        origin,
        origin_vel: add(f.velocity_of(origin), v_g),
        origin_acc: add(
            add(f.acceleration_of(origin), scale(2.0, cross(f.omega, v_g))),
            mat_vec(&f.rotation, m.a),
        ),
        omega: add(f.omega, w_g),
        alpha: add(
            add(f.alpha, mat_vec(&f.rotation, m.wd)),
            cross(f.omega, w_g),
        ),
        ..*f
    }
}

/// A coordinate set by a coupler: `q_dependent = scale · f(q_independent)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Coupler {
    /// The coordinate it sets (index).
    pub dependent: usize,
    /// The coordinate it reads (index).
    pub independent: usize,
    /// `f`.
    pub function: Function,
    /// The factor.
    pub scale: f64,
}

/// What kinematics knows of a coordinate beside its joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CoordinateInfo {
    /// Default value, rad or m.
    pub default: f64,
    /// Held at `default` by [`Skeleton::state`].
    pub locked: bool,
    /// `[min, max]` when clamped: a motion leaving it is reported by
    /// [`Skeleton::range_violations`].
    pub clamped_range: Option<[f64; 2]>,
}

/// A body's joint to its parent.
#[derive(Clone, Debug, PartialEq)]
pub struct SkeletonJoint {
    /// The joint's name in the model file.
    pub name: String,
    /// Its kind and parameters.
    pub motion: JointMotion,
    /// The parent's index in [`Skeleton::bodies`]; `None` is the ground.
    /// Always smaller than the child's index.
    pub parent: Option<usize>,
    /// Joint centre in the parent frame, m.
    pub parent_location: [f64; 3],
    /// Joint centre in the child frame, m.
    pub child_location: [f64; 3],
    /// Rotations of the parent and child joint frames in their bodies
    /// (`x_body = R x_frame + location`); `None` when both are the
    /// identity.
    pub frames: Option<[[[f64; 3]; 3]; 2]>,
    /// Its generalized coordinates' indices (contiguous; empty for a weld).
    pub coordinates: Range<usize>,
}

/// A rigid body of the skeleton.
#[derive(Clone, Debug, PartialEq)]
pub struct SkeletonBody {
    /// The body's name.
    pub name: String,
    /// Its index in the model file's `[[body]]` list.
    pub model_index: usize,
    /// Its joint to its parent.
    pub joint: SkeletonJoint,
    /// Mass, kg.
    pub mass: f64,
    /// Centre of mass, body frame, m.
    pub com: [f64; 3],
    /// Principal moments of inertia about the COM along the body axes
    /// (the inertia tensor in the body frame is `diag(inertia)` when
    /// `products` is zero), kg·m².
    pub inertia: [f64; 3],
    /// Products of inertia `[Ixy, Ixz, Iyz]`: the off-diagonal entries of
    /// the tensor about the COM in body axes, kg·m².
    pub products: [f64; 3],
}

/// The model's bodies as a tree rooted at the ground, ready for forward
/// kinematics.
#[derive(Clone, Debug, PartialEq)]
pub struct Skeleton {
    bodies: Vec<SkeletonBody>,
    coordinates: Vec<String>,
    by_name: BTreeMap<String, usize>,
    info: Vec<CoordinateInfo>,
    couplers: Vec<Coupler>,
}

/// The kinematic state of one body at one instant. All vectors are in
/// ground coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyState {
    /// Body-to-ground rotation: `x_ground = rotation · x_body + origin`.
    pub rotation: [[f64; 3]; 3],
    /// Ground position of the body frame's origin, m.
    pub origin: [f64; 3],
    /// Velocity of the body point at the origin, m/s.
    pub origin_vel: [f64; 3],
    /// Acceleration of the body point at the origin, m/s².
    pub origin_acc: [f64; 3],
    /// Angular velocity, rad/s.
    pub omega: [f64; 3],
    /// Angular acceleration, rad/s².
    pub alpha: [f64; 3],
    /// Ground position of the centre of mass, m.
    pub com: [f64; 3],
    /// Velocity of the centre of mass, m/s.
    pub com_vel: [f64; 3],
    /// Acceleration of the centre of mass, m/s².
    pub com_acc: [f64; 3],
}

impl BodyState {
    /// The ground frame: identity rotation, everything else zero.
    pub const GROUND: BodyState = BodyState {
        rotation: IDENTITY,
        origin: [0.0; 3],
        origin_vel: [0.0; 3],
        origin_acc: [0.0; 3],
        omega: [0.0; 3],
        alpha: [0.0; 3],
        com: [0.0; 3],
        com_vel: [0.0; 3],
        com_acc: [0.0; 3],
    };

    /// Ground position (m) of the point with body-frame coordinates
    /// `local` (m).
    pub fn to_ground(&self, local: [f64; 3]) -> [f64; 3] {
        add(mat_vec(&self.rotation, local), self.origin)
    }

    /// A body-frame direction (e.g. a unit vector) in ground coordinates.
    pub fn direction_to_ground(&self, local: [f64; 3]) -> [f64; 3] {
        mat_vec(&self.rotation, local)
    }

    /// Velocity (m/s, ground frame) of the material point of this body that
    /// is at ground position `point` (m): `v_o + ω × (point − origin)`.
    pub fn velocity_of(&self, point: [f64; 3]) -> [f64; 3] {
        add(self.origin_vel, cross(self.omega, sub(point, self.origin)))
    }

    /// Acceleration (m/s², ground frame) of the material point of this body
    /// that is at ground position `point` (m):
    /// `a_o + α × r + ω × (ω × r)` with `r = point − origin`.
    pub fn acceleration_of(&self, point: [f64; 3]) -> [f64; 3] {
        let r = sub(point, self.origin);
        add(
            add(self.origin_acc, cross(self.alpha, r)),
            cross(self.omega, cross(self.omega, r)),
        )
    }
}

fn axis_index(c: char) -> Option<usize> {
    match c {
        'x' => Some(0),
        'y' => Some(1),
        'z' => Some(2),
        _ => None,
    }
}

fn parse_sequence(s: &str) -> Option<[usize; 3]> {
    let v: Vec<usize> = s.chars().map(axis_index).collect::<Option<_>>()?;
    match v.as_slice() {
        // Tait–Bryan (a permutation, e.g. "yzx") or proper Euler ("yzy"):
        // consecutive axes must differ
        [a, b, c] if a != b && b != c => Some([*a, *b, *c]),
        _ => None,
    }
}

/// A joint as [`Skeleton::new`] reads it: its motion, the parent and child
/// bodies (model indices; `None`: the ground) and its coordinates' range.
type JointInfo = (JointMotion, Option<usize>, usize, Range<usize>);

/// The model's bodies by name, each with finite mass, centre of mass and
/// inertia.
fn body_indices(model: &ModelFile) -> Result<BTreeMap<&str, usize>, KinematicsError> {
    // bodies by name
    let mut model_body: BTreeMap<&str, usize> = BTreeMap::new();
    for (i, b) in model.body.iter().enumerate() {
        let name = b.name.get_ref().as_str();
        if name == "ground" || model_body.insert(name, i).is_some() {
            return Err(KinematicsError::DuplicateBody { body: name.into() });
        }
        let mass = b.mass.get_ref().value();
        let inertia = b.inertia.get_ref().value();
        let products = b.products.as_ref().map_or([0.0; 3], |p| p.value());
        if !mass.is_finite()
            || !finite3(&inertia)
            || !finite3(&products)
            || !finite3(&b.com.value())
        {
            return Err(KinematicsError::NonFiniteModel {
                field: format!("body `{name}` mass, com or inertia"),
            });
        }
    }
    Ok(model_body)
}

/// Every joint in file order, with the coordinates in joint order; every
/// body has exactly one parent joint.
fn joint_infos(
    model: &ModelFile,
    model_body: &BTreeMap<&str, usize>,
) -> Result<(Vec<JointInfo>, Vec<String>), KinematicsError> {
    // joints: parent of each body, coordinates in joint order
    let mut parent_joint: Vec<Option<usize>> = vec![None; model.body.len()];
    let mut coordinates: Vec<String> = Vec::new();
    let mut coord_seen: BTreeMap<&str, ()> = BTreeMap::new();
    let mut joint_info: Vec<JointInfo> = Vec::new();
    for j in &model.joint {
        let name = j.name.get_ref().as_str();
        let unknown = |body: &str| KinematicsError::UnknownBody {
            joint: name.into(),
            body: body.into(),
        };
        let parent_name = j.parent.get_ref().as_str();
        let parent = if parent_name == "ground" {
            None
        } else {
            Some(
                *model_body
                    .get(parent_name)
                    .ok_or_else(|| unknown(parent_name))?,
            )
        };
        let child_name = j.child.get_ref().as_str();
        let child = *model_body
            .get(child_name)
            .ok_or_else(|| unknown(child_name))?;
        if parent_joint[child].is_some() {
            return Err(KinematicsError::TwoParentJoints {
                body: child_name.into(),
            });
        }
        parent_joint[child] = Some(joint_info.len());
        let motion = joint_motion(j, name)?;
        let names = j.coordinates.get_ref();
        if names.len() != motion.n_coordinates() {
            return Err(KinematicsError::CoordinateCount {
                joint: name.into(),
                expected: motion.n_coordinates(),
                got: names.len(),
            });
        }
        for c in names {
            if coord_seen.insert(c.as_str(), ()).is_some() {
                return Err(KinematicsError::DuplicateCoordinate {
                    coordinate: c.clone(),
                });
            }
        }
        let range = coordinates.len()..coordinates.len() + names.len();
        coordinates.extend(names.iter().cloned());
        let zero = crate::formats::model::Num::Plain([0.0; 3]);
        for (field, v) in [
            ("parent_location", j.parent_location.value()),
            ("child_location", j.child_location.value()),
            (
                "parent_orientation",
                j.parent_orientation.as_ref().unwrap_or(&zero).value(),
            ),
            (
                "child_orientation",
                j.child_orientation.as_ref().unwrap_or(&zero).value(),
            ),
        ] {
            if !finite3(&v) {
                return Err(KinematicsError::NonFiniteModel {
                    field: format!("joint `{name}` {field}"),
                });
            }
        }
        joint_info.push((motion, parent, child, range));
    }
    if let Some(i) = parent_joint.iter().position(Option::is_none) {
        return Err(KinematicsError::NoParentJoint {
            body: model.body[i].name.get_ref().clone(),
        });
    }
    Ok((joint_info, coordinates))
}

/// A joint's motion: a weld, a hinge about its (normalized, finite,
/// non-zero) axis, or a spherical joint with a valid rotation sequence.
fn joint_motion(j: &Joint, name: &str) -> Result<JointMotion, KinematicsError> {
    Ok(match j.kind {
        JointKind::Weld => JointMotion::Weld,
        JointKind::Hinge => {
            let a = j
                .axis
                .as_ref()
                .map(|a| *a.get_ref())
                .ok_or_else(|| KinematicsError::BadAxis { joint: name.into() })?;
            let n = dot(a, a).sqrt();
            if !(finite3(&a) && n.is_finite() && n > 0.0) {
                return Err(KinematicsError::BadAxis { joint: name.into() });
            }
            JointMotion::Hinge {
                axis: scale(1.0 / n, a),
            }
        }
        JointKind::Spherical => {
            let s = j.sequence.as_ref().map_or("", |s| s.get_ref().as_str());
            let sequence = parse_sequence(s).ok_or_else(|| KinematicsError::BadSequence {
                joint: name.into(),
                sequence: s.into(),
            })?;
            JointMotion::Spherical { sequence }
        }
        JointKind::Ball => JointMotion::Ball,
        JointKind::Free => JointMotion::Free,
        JointKind::Custom => custom_motion(j, name)?,
        JointKind::Scapulothoracic => {
            let bad = |message: &str| KinematicsError::BadJoint {
                joint: name.into(),
                message: message.into(),
            };
            let p = j
                .scapulothoracic
                .ok_or_else(|| bad("a scapulothoracic joint needs its parameters"))?;
            let [rx, ry, rz] = p.radii;
            let finite = p.radii.iter().all(|r| r.is_finite() && *r > 0.0)
                && p.winging_origin.iter().all(|v| v.is_finite())
                && p.winging_direction.is_finite();
            if !finite {
                return Err(bad(
                    "radii must be positive and finite, the winging axis finite",
                ));
            }
            // the pin frame: z along (−sin d, cos d, 0), x = (cos d, sin d, 0)
            let (sd, cd) = p.winging_direction.sin_cos();
            JointMotion::Scapulothoracic {
                semi: [ry, rx, rz],
                pin: [[cd, 0.0, -sd], [sd, 0.0, cd], [0.0, -1.0, 0.0]],
                pin_origin: [p.winging_origin[0], p.winging_origin[1], 0.0],
            }
        }
    })
}

/// A `custom` joint's six axes: unit, finite, each driven by one of the
/// joint's coordinates (its index there) or by none.
fn custom_motion(j: &Joint, name: &str) -> Result<JointMotion, KinematicsError> {
    let bad = |message: String| KinematicsError::BadJoint {
        joint: name.into(),
        message,
    };
    let t = j
        .transform
        .as_ref()
        .ok_or_else(|| bad("a custom joint needs a transform".into()))?;
    let names = j.coordinates.get_ref();
    let mut axes = Vec::with_capacity(6);
    for (i, a) in t.get_ref().iter().enumerate() {
        let n = dot(a.axis, a.axis).sqrt();
        if !(finite3(&a.axis) && n.is_finite() && n > 0.0) {
            return Err(bad(format!("transform axis {i} is zero or not finite")));
        }
        let mobility =
            match &a.coordinate {
                None => None,
                Some(c) => Some(names.iter().position(|x| x == c).ok_or_else(|| {
                    bad(format!("transform axis {i}: `{c}` is not its coordinate"))
                })?),
            };
        axes.push(CustomAxis {
            axis: scale(1.0 / n, a.axis),
            mobility,
            function: a.function.clone(),
        });
    }
    let axes: [CustomAxis; 6] = axes
        .try_into()
        .map_err(|v: Vec<CustomAxis>| bad(format!("six transform axes needed, got {}", v.len())))?;
    let motion = JointMotion::Custom(Box::new(axes));
    if motion.n_coordinates() != names.len() {
        return Err(bad(format!(
            "its transform uses {} coordinates, it lists {}",
            motion.n_coordinates(),
            names.len()
        )));
    }
    Ok(motion)
}

/// A joint frame's rotation from body-fixed X-Y-Z angles (rad); `None`
/// for none or zero angles.
fn orientation(o: Option<&crate::formats::model::Num<[f64; 3]>>) -> Option<M3> {
    let v = o?.value();
    (v != [0.0; 3]).then(|| body_fixed_xyz(&v))
}

/// The coordinates' defaults, locks and clamped ranges (from
/// `[[coordinate]]`; others default 0, free) and the couplers.
fn coordinate_info(
    model: &ModelFile,
    coordinates: &[String],
) -> Result<(Vec<CoordinateInfo>, Vec<Coupler>), KinematicsError> {
    let index = |name: &str| {
        coordinates.iter().position(|c| c == name).ok_or_else(|| {
            KinematicsError::UnknownCoordinate {
                user: "a [[coordinate]] or [[coupler]]".into(),
                coordinate: name.into(),
            }
        })
    };
    let mut info = vec![
        CoordinateInfo {
            default: 0.0,
            locked: false,
            clamped_range: None,
        };
        coordinates.len()
    ];
    for c in &model.coordinate {
        let i = index(c.name.get_ref())?;
        if !c.default.is_finite() {
            return Err(KinematicsError::NonFiniteModel {
                field: format!("coordinate `{}` default", c.name.get_ref()),
            });
        }
        info[i] = CoordinateInfo {
            default: c.default,
            locked: c.locked,
            clamped_range: if c.clamped { c.range } else { None },
        };
    }
    let mut couplers = Vec::new();
    for c in &model.coupler {
        couplers.push(Coupler {
            dependent: index(c.dependent.get_ref())?,
            independent: index(c.independent.get_ref())?,
            function: c.function.clone(),
            scale: c.scale,
        });
    }
    Ok((info, couplers))
}

/// The joints in an order that places every parent before its children,
/// and each model body's place in it.
fn topological_order(
    model: &ModelFile,
    joint_info: &[JointInfo],
) -> Result<(Vec<usize>, Vec<Option<usize>>), KinematicsError> {
    // topological order: sweep the joints in file order, placing every
    // child whose parent is placed, until nothing changes
    let mut placed: Vec<Option<usize>> = vec![None; model.body.len()];
    let mut order: Vec<usize> = Vec::with_capacity(joint_info.len());
    loop {
        let before = order.len();
        for (ji, (_, parent, child, _)) in joint_info.iter().enumerate() {
            let ready = parent.is_none_or(|p| placed[p].is_some());
            if ready && placed[*child].is_none() {
                placed[*child] = Some(order.len());
                order.push(ji);
            }
        }
        if order.len() == before {
            break;
        }
    }
    if order.len() < model.body.len() {
        let bodies = (0..model.body.len())
            .filter(|&i| placed[i].is_none())
            .map(|i| model.body[i].name.get_ref().clone())
            .collect();
        return Err(KinematicsError::Cycle { bodies });
    }
    Ok((order, placed))
}

/// A hinge, spherical or weld joint without joint-frame rotations: the
/// formulas of the module docs.
fn classic_state(
    p: &BodyState,
    j: &SkeletonJoint,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
) -> BodyState {
    let (r_rel, w, wd) = j.motion.relative(q, qd, qdd);
    let rotation = mat_mul(&p.rotation, &r_rel);
    let w_g = mat_vec(&p.rotation, w);
    let omega = add(p.omega, w_g);
    let alpha = add(add(p.alpha, mat_vec(&p.rotation, wd)), cross(p.omega, w_g));
    // joint centre, a point of the parent
    let centre = p.to_ground(j.parent_location);
    let v_centre = p.velocity_of(centre);
    let a_centre = p.acceleration_of(centre);
    // from the joint centre to the child's origin, a point of the child
    let r_o = scale(-1.0, mat_vec(&rotation, j.child_location));
    BodyState {
        rotation,
        origin: add(centre, r_o),
        origin_vel: add(v_centre, cross(omega, r_o)),
        origin_acc: add(
            add(a_centre, cross(alpha, r_o)),
            cross(omega, cross(omega, r_o)),
        ),
        omega,
        alpha,
        com: [0.0; 3],
        com_vel: [0.0; 3],
        com_acc: [0.0; 3],
    }
}

/// Any joint through its frames: `X_G,child = X_G,parent · X_PF · X_FM(q)
/// · X_CM⁻¹` (the scapulothoracic joint's `X_FM` a chain of three
/// mobilizers and fixed frames).
fn general_state(p: &BodyState, j: &SkeletonJoint, q: &[f64], u: &[f64], ud: &[f64]) -> BodyState {
    let [rp, rc] = j.frames.unwrap_or([IDENTITY, IDENTITY]);
    let f = attach(p, &rp, j.parent_location);
    let m = match &j.motion {
        JointMotion::Scapulothoracic {
            pin, pin_origin, ..
        } => {
            let ellipsoid = attach(&f, &elementary(2, std::f64::consts::FRAC_PI_2), [0.0; 3]);
            let moved = across(&ellipsoid, &j.motion.across(&q[..3], &u[..3], &ud[..3]));
            let b1 = attach(
                &moved,
                &elementary(2, -std::f64::consts::FRAC_PI_2),
                [0.0; 3],
            );
            let pin_frame = attach(&b1, pin, *pin_origin);
            let winged = across(
                &pin_frame,
                &JointMotion::Hinge {
                    axis: [0.0, 0.0, 1.0],
                }
                .across(&q[3..], &u[3..], &ud[3..]),
            );
            let pt = transpose(pin);
            attach(&winged, &pt, scale(-1.0, mat_vec(&pt, *pin_origin)))
        }
        motion => across(&f, &motion.across(q, u, ud)),
    };
    let rct = transpose(&rc);
    attach(&m, &rct, scale(-1.0, mat_vec(&rct, j.child_location)))
}

impl Skeleton {
    /// Builds the skeleton of a parsed model.
    ///
    /// # Errors
    /// A [`KinematicsError`] for unknown or duplicate names, bodies without
    /// or with two parent joints, loops, wrong coordinate counts, a zero or
    /// non-finite hinge axis, a bad spherical sequence, or non-finite
    /// numbers. (The model parser already rejects most of these; this does
    /// not rely on it and never panics.)
    pub fn new(model: &ModelFile) -> Result<Skeleton, KinematicsError> {
        let model_body = body_indices(model)?;
        let (joint_info, coordinates) = joint_infos(model, &model_body)?;
        let (order, placed) = topological_order(model, &joint_info)?;
        let mut bodies = Vec::with_capacity(order.len());
        let mut by_name = BTreeMap::new();
        for ji in order {
            let (motion, parent, child, range) = joint_info[ji].clone();
            let j = &model.joint[ji];
            let b = &model.body[child];
            let name = b.name.get_ref().clone();
            by_name.insert(name.clone(), bodies.len());
            bodies.push(SkeletonBody {
                name,
                model_index: child,
                joint: SkeletonJoint {
                    name: j.name.get_ref().clone(),
                    motion,
                    parent: parent.map(|p| placed[p].unwrap_or(0)),
                    parent_location: j.parent_location.value(),
                    child_location: j.child_location.value(),
                    frames: match (
                        orientation(j.parent_orientation.as_ref()),
                        orientation(j.child_orientation.as_ref()),
                    ) {
                        (None, None) => None,
                        (p, c) => Some([p.unwrap_or(IDENTITY), c.unwrap_or(IDENTITY)]),
                    },
                    coordinates: range,
                },
                mass: b.mass.get_ref().value(),
                com: b.com.value(),
                inertia: b.inertia.get_ref().value(),
                products: b.products.as_ref().map_or([0.0; 3], |p| p.value()),
            });
        }
        let (info, couplers) = coordinate_info(model, &coordinates)?;
        Ok(Skeleton {
            bodies,
            coordinates,
            by_name,
            info,
            couplers,
        })
    }

    /// Each coordinate's default, lock and clamped range, by index.
    pub fn coordinate_info(&self) -> &[CoordinateInfo] {
        &self.info
    }

    /// This skeleton with no coordinate locked: [`Skeleton::state`] then
    /// takes every coordinate as given (inverse dynamics, where OpenSim
    /// gives a locked coordinate the motion's value and its own residual).
    pub fn unlocked(&self) -> Skeleton {
        let mut s = self.clone();
        for c in &mut s.info {
            c.locked = false;
        }
        s
    }

    /// The couplers, in model-file order.
    pub fn couplers(&self) -> &[Coupler] {
        &self.couplers
    }

    /// Sets every coupled coordinate whose `given[dependent]` is false from
    /// its coupler (value, rate and acceleration by the chain rule:
    /// `q = s f(x)`, `q̇ = s f'(x) ẋ`, `q̈ = s (f''(x) ẋ² + f'(x) ẍ)`), the
    /// couplers in model-file order (so a coupler may read a coordinate an
    /// earlier one set).
    ///
    /// # Panics
    /// If a slice is shorter than [`Skeleton::n_q`].
    pub fn fill_coupled(&self, given: &[bool], q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        fill_coupled(&self.couplers, given, q, qd, qdd);
    }

    /// The speeds `u` and their rates `u̇` ([`Skeleton::state`]'s `qd`,
    /// `qdd`) of coordinates' rates `q̇`, `q̈` (per s, per s²): `u = q̇`
    /// except for the rotations of ball and free joints and the first
    /// three coordinates of scapulothoracic joints, whose `u` is the
    /// angular velocity of M in F (`R = R_x(a) R_y(b) R_z(c)`): `ω = ȧ x̂ +
    /// ḃ R_x ŷ + ċ R_x R_y ẑ` (Simbody's `u = N(q)⁻¹ q̇`), and `ω̇` its time
    /// derivative. `q`, `qd`, `qdd` have [`Skeleton::n_q`] entries; `qd`
    /// and `qdd` are overwritten. A joint with one of those three locked
    /// keeps its rates (its lock holds them at 0 anyway).
    ///
    /// # Panics
    /// If a slice is shorter than [`Skeleton::n_q`].
    pub fn speeds_of_rates(&self, q: &[f64], qd: &mut [f64], qdd: &mut [f64]) {
        for sb in &self.bodies {
            let j = &sb.joint;
            if !matches!(
                j.motion,
                JointMotion::Ball | JointMotion::Free | JointMotion::Scapulothoracic { .. }
            ) {
                continue;
            }
            let c = j.coordinates.start;
            if (c..c + 3).any(|k| self.info[k].locked) {
                continue;
            }
            let (w, wd) = xyz_angular_velocity(
                [q[c], q[c + 1], q[c + 2]],
                [qd[c], qd[c + 1], qd[c + 2]],
                [qdd[c], qdd[c + 1], qdd[c + 2]],
            );
            qd[c..c + 3].copy_from_slice(&w);
            qdd[c..c + 3].copy_from_slice(&wd);
        }
    }

    /// The coordinates of `q` outside their clamped range, as
    /// `(index, value, [min, max])`, for a warning (wmido does not clamp,
    /// as OpenSim's inverse dynamics and analyses do not).
    pub fn range_violations(&self, q: &[f64]) -> Vec<(usize, f64, [f64; 2])> {
        self.info
            .iter()
            .zip(q)
            .enumerate()
            .filter_map(|(i, (c, &x))| {
                let r = c.clamped_range?;
                (!(r[0]..=r[1]).contains(&x)).then_some((i, x, r))
            })
            .collect()
    }

    /// The bodies, parents before children; states from [`Skeleton::state`]
    /// use the same indices.
    pub fn bodies(&self) -> &[SkeletonBody] {
        &self.bodies
    }

    /// The number of bodies (the ground not counted).
    pub fn n_bodies(&self) -> usize {
        self.bodies.len()
    }

    /// The number of generalized coordinates.
    pub fn n_q(&self) -> usize {
        self.coordinates.len()
    }

    /// The coordinates' names, by index (the order the joints list them).
    pub fn coordinate_names(&self) -> &[String] {
        &self.coordinates
    }

    /// The index of a coordinate, or `None` if no joint has it.
    pub fn coordinate_index(&self, name: &str) -> Option<usize> {
        self.coordinates.iter().position(|c| c == name)
    }

    /// The index of body `name`; `None` for `"ground"` **and** for unknown
    /// names (use [`Skeleton::resolve_body`] to tell them apart).
    pub fn body_index(&self, name: &str) -> Option<usize> {
        self.by_name.get(name).copied()
    }

    /// `Ok(None)` for `"ground"`, `Ok(Some(index))` for a body.
    ///
    /// # Errors
    /// [`KinematicsError::UnknownBody`] (with an empty joint name) for any
    /// other name.
    pub fn resolve_body(&self, name: &str) -> Result<Option<usize>, KinematicsError> {
        if name == "ground" {
            return Ok(None);
        }
        self.body_index(name)
            .map(Some)
            .ok_or_else(|| KinematicsError::UnknownBody {
                joint: String::new(),
                body: name.into(),
            })
    }

    /// Forward kinematics: the state of every body (indexed as
    /// [`Skeleton::bodies`]) for coordinates `q` (rad or m), their speeds
    /// `qd` (OpenSim's `u`: `q̇` except for ball, free and scapulothoracic
    /// joints, see [`JointMotion`]) and the speeds' rates `qdd`, each of
    /// length [`Skeleton::n_q`]. Locked coordinates take their defaults and
    /// zero rates whatever these say.
    ///
    /// # Errors
    /// [`KinematicsError::Length`] or [`KinematicsError::NonFinite`].
    pub fn state(
        &self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
    ) -> Result<Vec<BodyState>, KinematicsError> {
        for (what, v) in [("q", q), ("qd", qd), ("qdd", qdd)] {
            if v.len() != self.n_q() {
                return Err(KinematicsError::Length {
                    what,
                    expected: self.n_q(),
                    got: v.len(),
                });
            }
            if let Some(index) = v.iter().position(|x| !x.is_finite()) {
                return Err(KinematicsError::NonFinite { what, index });
            }
        }
        // locked coordinates are held at their defaults
        let held: Option<[Vec<f64>; 3]> = self.info.iter().any(|c| c.locked).then(|| {
            let mut h = [q.to_vec(), qd.to_vec(), qdd.to_vec()];
            for (i, c) in self.info.iter().enumerate() {
                if c.locked {
                    h[0][i] = c.default;
                    h[1][i] = 0.0;
                    h[2][i] = 0.0;
                }
            }
            h
        });
        let (q, qd, qdd) = match &held {
            Some([a, b, c]) => (a.as_slice(), b.as_slice(), c.as_slice()),
            None => (q, qd, qdd),
        };
        let mut states: Vec<BodyState> = Vec::with_capacity(self.bodies.len());
        for b in &self.bodies {
            let j = &b.joint;
            let p = match j.parent {
                Some(i) => states[i],
                None => BodyState::GROUND,
            };
            let r = j.coordinates.clone();
            let (q, qd, qdd) = (&q[r.clone()], &qd[r.clone()], &qdd[r]);
            let classic = matches!(
                j.motion,
                JointMotion::Hinge { .. } | JointMotion::Spherical { .. } | JointMotion::Weld
            );
            let mut s = if classic && j.frames.is_none() {
                classic_state(&p, j, q, qd, qdd)
            } else {
                general_state(&p, j, q, qd, qdd)
            };
            s.com = s.to_ground(b.com);
            s.com_vel = s.velocity_of(s.com);
            s.com_acc = s.acceleration_of(s.com);
            states.push(s);
        }
        Ok(states)
    }

    /// Ground position (m) of the point `local` (m) fixed to `body`
    /// (`None` = ground, where `local` is already a ground position), at
    /// the `states` from [`Skeleton::state`].
    ///
    /// # Panics
    /// If `body` is not an index into `states`.
    pub fn point_to_ground(
        &self,
        states: &[BodyState],
        body: Option<usize>,
        local: [f64; 3],
    ) -> [f64; 3] {
        match body {
            None => local,
            Some(i) => states[i].to_ground(local),
        }
    }
}

/// [`Skeleton::fill_coupled`] with `couplers` (a skeleton's, in its
/// order).
///
/// # Panics
/// If a slice is shorter than a coupler's coordinate index.
pub fn fill_coupled(
    couplers: &[Coupler],
    given: &[bool],
    q: &mut [f64],
    qd: &mut [f64],
    qdd: &mut [f64],
) {
    for c in couplers {
        if given[c.dependent] {
            continue;
        }
        let i = c.independent;
        let [f, f1, f2] = c.function.eval(q[i]);
        q[c.dependent] = c.scale * f;
        qd[c.dependent] = c.scale * f1 * qd[i];
        qdd[c.dependent] = c.scale * (f2 * qd[i] * qd[i] + f1 * qdd[i]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formats::model::{Body, Joint, ModelHeader, Num};
    use toml::Spanned;

    fn sp<T>(v: T) -> Spanned<T> {
        Spanned::new(0..0, v)
    }

    /// `xyz_angular_velocity` against central differences of the rotation
    /// along `q(t) = (0.3 + 0.7 t², −0.4 + 0.9 t − 0.2 t³, 1.1 sin t)`:
    /// `[ω]× = Ṙ Rᵀ`, then `ω̇` by differences of `ω` (error O(h²)).
    #[test]
    fn xyz_angular_velocity_is_the_rotation_rate() {
        let q = |t: f64| {
            [
                0.3 + 0.7 * t * t,
                -0.4 + 0.9 * t - 0.2 * t.powi(3),
                1.1 * t.sin(),
            ]
        };
        let qd = |t: f64| [1.4 * t, 0.9 - 0.6 * t * t, 1.1 * t.cos()];
        let qdd = |t: f64| [1.4, -1.2 * t, -1.1 * t.sin()];
        let h = 1e-5;
        let omega_fd = |t: f64| {
            let (rp, rm, r) = (
                body_fixed_xyz(&q(t + h)),
                body_fixed_xyz(&q(t - h)),
                body_fixed_xyz(&q(t)),
            );
            let mut rd = [[0.0; 3]; 3];
            for i in 0..3 {
                for j in 0..3 {
                    rd[i][j] = (rp[i][j] - rm[i][j]) / (2.0 * h);
                }
            }
            let w = mat_mul(&rd, &transpose(&r));
            [w[2][1], w[0][2], w[1][0]]
        };
        for t in [0.0, 0.4, 1.3] {
            let (w, wd) = xyz_angular_velocity(q(t), qd(t), qdd(t));
            let (wp, _) = xyz_angular_velocity(q(t + h), qd(t + h), qdd(t + h));
            let (wm, _) = xyz_angular_velocity(q(t - h), qd(t - h), qdd(t - h));
            let fd = omega_fd(t);
            for k in 0..3 {
                assert!((w[k] - fd[k]).abs() < 1e-8, "t {t}: ω {w:?} vs {fd:?}");
                let wd_fd = (wp[k] - wm[k]) / (2.0 * h);
                assert!(
                    (wd[k] - wd_fd).abs() < 1e-7,
                    "t {t}: ω̇ {wd:?}, differences {wd_fd}"
                );
            }
        }
    }

    fn body(name: &str, com: V3) -> Body {
        Body {
            name: sp(name.into()),
            mass: sp(Num::Plain(1.5)),
            com: Num::Plain(com),
            inertia: sp(Num::Plain([0.01, 0.02, 0.03])),
            products: None,
            source: None,
        }
    }

    fn joint(name: &str, kind: JointKind, parent: &str, child: &str, pl: V3, cl: V3) -> Joint {
        let n = kind.n_coordinates().unwrap_or(0);
        Joint {
            name: sp(name.into()),
            kind,
            parent: sp(parent.into()),
            child: sp(child.into()),
            parent_location: Num::Plain(pl),
            child_location: Num::Plain(cl),
            axis: (kind == JointKind::Hinge).then(|| sp([0.0, 0.0, 1.0])),
            coordinates: sp((0..n).map(|k| format!("{name}_{k}")).collect()),
            sequence: (kind == JointKind::Spherical).then(|| sp("zxy".into())),
            parent_orientation: None,
            child_orientation: None,
            transform: None,
            scapulothoracic: None,
        }
    }

    fn model(body: Vec<Body>, joint: Vec<Joint>) -> ModelFile {
        ModelFile {
            model: ModelHeader {
                name: "test".into(),
                description: String::new(),
                gravity: Num::Plain([0.0, -9.81, 0.0]),
                default_motion: None,
                source: None,
            },
            body,
            joint,
            obstacle: Vec::new(),
            wrap_object: Vec::new(),
            muscle: Vec::new(),
            contact: Vec::new(),
            glenoid: None,
            criterion: None,
            coordinate: Vec::new(),
            coupler: Vec::new(),
            point_constraint: Vec::new(),
            actuator: Vec::new(),
            weld_constraint: Vec::new(),
            coordinate_force: Vec::new(),
            ligament: Vec::new(),
            point_spring: Vec::new(),
            bushing: Vec::new(),
        }
    }

    fn close(a: V3, b: V3, tol: f64) -> bool {
        (0..3).all(|k| (a[k] - b[k]).abs() <= tol)
    }

    fn norm_inf(a: V3) -> f64 {
        a.iter().fold(0.0, |m, x| m.max(x.abs()))
    }

    /// Relative error |a − b|∞ / (|a|∞ + 1).
    fn rel(a: V3, b: V3) -> f64 {
        norm_inf(sub(a, b)) / (norm_inf(a) + 1.0)
    }

    fn orthonormality_error(r: &M3) -> f64 {
        let mut e: f64 = 0.0;
        for i in 0..3 {
            for j in 0..3 {
                let d = (0..3).map(|k| r[k][i] * r[k][j]).sum::<f64>();
                e = e.max((d - if i == j { 1.0 } else { 0.0 }).abs());
            }
        }
        let det = dot(
            [r[0][0], r[1][0], r[2][0]],
            cross([r[0][1], r[1][1], r[2][1]], [r[0][2], r[1][2], r[2][2]]),
        );
        e.max((det - 1.0).abs())
    }

    struct Lcg(u64);
    impl Lcg {
        /// Uniform in [lo, hi).
        fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            lo + (hi - lo) * ((self.0 >> 11) as f64 / (1u64 << 53) as f64)
        }
        fn vec(&mut self, s: f64) -> V3 {
            [
                self.uniform(-s, s),
                self.uniform(-s, s),
                self.uniform(-s, s),
            ]
        }
    }

    #[test]
    fn single_pendulum_matches_the_analytic_formulas() {
        let l = 0.7;
        let pivot = [0.1, 0.2, -0.3];
        let m = model(
            vec![body("rod", [0.0, -l / 2.0, 0.0])],
            vec![joint(
                "pin",
                JointKind::Hinge,
                "ground",
                "rod",
                pivot,
                [0.0; 3],
            )],
        );
        let sk = Skeleton::new(&m).unwrap();
        assert_eq!(sk.coordinate_names(), ["pin_0"]);
        for (th, thd, thdd) in [(0.0, 0.0, 0.0), (0.4, 1.3, -2.1), (-2.5, -3.0, 0.7)] {
            let s = sk.state(&[th], &[thd], &[thdd]).unwrap();
            let rh = [f64::sin(th), -f64::cos(th), 0.0];
            let th_hat = [f64::cos(th), f64::sin(th), 0.0];
            let c = add(pivot, scale(l / 2.0, rh));
            let v = scale(l / 2.0 * thd, th_hat);
            let a = add(
                scale(l / 2.0 * thdd, th_hat),
                scale(-l / 2.0 * thd * thd, rh),
            );
            assert!(close(s[0].com, c, 1e-12), "{:?} vs {c:?}", s[0].com);
            assert!(close(s[0].com_vel, v, 1e-12), "{:?} vs {v:?}", s[0].com_vel);
            assert!(close(s[0].com_acc, a, 1e-12), "{:?} vs {a:?}", s[0].com_acc);
            assert!(close(s[0].omega, [0.0, 0.0, thd], 1e-15));
            assert!(close(s[0].alpha, [0.0, 0.0, thdd], 1e-15));
            assert!(close(s[0].origin_vel, [0.0; 3], 1e-15));
        }
    }

    #[test]
    fn two_link_arm_matches_the_planar_formula() {
        let (l1, c1, c2, d) = (0.32, 0.15, 0.12, 0.03);
        // the second link's frame origin is `d` beyond the elbow (towards the
        // shoulder), so its joint is at y = d in its own frame
        let mut elbow = joint(
            "elbow",
            JointKind::Hinge,
            "upper",
            "fore",
            [0.0, -l1, 0.0],
            [0.0, d, 0.0],
        );
        elbow.axis = Some(sp([0.0, 0.0, 2.5])); // normalized by the skeleton
        let m = model(
            vec![
                body("upper", [0.0, -c1, 0.0]),
                body("fore", [0.0, d - c2, 0.0]),
            ],
            vec![
                joint(
                    "shoulder",
                    JointKind::Hinge,
                    "ground",
                    "upper",
                    [0.0; 3],
                    [0.0; 3],
                ),
                elbow,
            ],
        );
        let sk = Skeleton::new(&m).unwrap();
        let r_hat = |t: f64| [t.sin(), -t.cos(), 0.0];
        let t_hat = |t: f64| [t.cos(), t.sin(), 0.0];
        for (q, qd, qdd) in [
            ([0.3, 0.9], [1.1, -2.0], [0.5, 3.0]),
            ([-1.2, 2.4], [-0.4, 2.2], [-1.5, 0.25]),
            ([0.0, 0.0], [0.0, 0.0], [0.0, 0.0]),
        ] {
            let s = sk.state(&q, &qd, &qdd).unwrap();
            let (t1, t12) = (q[0], q[0] + q[1]);
            let (w1, w12) = (qd[0], qd[0] + qd[1]);
            let (a1, a12) = (qdd[0], qdd[0] + qdd[1]);
            let pos = add(scale(l1, r_hat(t1)), scale(c2, r_hat(t12)));
            let acc = add(
                add(scale(l1 * a1, t_hat(t1)), scale(-l1 * w1 * w1, r_hat(t1))),
                add(
                    scale(c2 * a12, t_hat(t12)),
                    scale(-c2 * w12 * w12, r_hat(t12)),
                ),
            );
            assert!(close(s[1].com, pos, 1e-12), "{:?} vs {pos:?}", s[1].com);
            assert!(
                close(s[1].com_acc, acc, 1e-12),
                "{:?} vs {acc:?}",
                s[1].com_acc
            );
            assert!(close(s[1].omega, [0.0, 0.0, w12], 1e-14));
            assert!(close(s[1].alpha, [0.0, 0.0, a12], 1e-14));
        }
    }

    /// ground → spherical "zxy" → hinge (tilted axis) → spherical "xyz" →
    /// weld, random locations; the joints listed in a shuffled order.
    fn random_chain(rng: &mut Lcg) -> ModelFile {
        let names = ["a", "b", "c", "w"];
        let bodies = names.iter().map(|n| body(n, rng.vec(0.3))).collect();
        let mut j1 = joint(
            "j1",
            JointKind::Spherical,
            "ground",
            "a",
            rng.vec(0.3),
            rng.vec(0.3),
        );
        j1.sequence = Some(sp("zxy".into()));
        let mut j2 = joint("j2", JointKind::Hinge, "a", "b", rng.vec(0.3), rng.vec(0.3));
        let mut axis = rng.vec(1.0);
        while norm_inf(axis) < 0.2 {
            axis = rng.vec(1.0);
        }
        j2.axis = Some(sp(axis));
        let mut j3 = joint(
            "j3",
            JointKind::Spherical,
            "b",
            "c",
            rng.vec(0.3),
            rng.vec(0.3),
        );
        // a proper Euler sequence (ISB's GH "yzy") on some chains
        j3.sequence = Some(sp(if rng.vec(1.0)[0] > 0.0 { "yzy" } else { "xyz" }.into()));
        let j4 = joint("j4", JointKind::Weld, "c", "w", rng.vec(0.3), rng.vec(0.3));
        let mut joints = vec![j1, j2, j3, j4];
        // a seeded rotation of the list (the skeleton must sort it)
        let k = (rng.uniform(0.0, 4.0) as usize).min(3);
        joints.rotate_left(k);
        model(bodies, joints)
    }

    #[test]
    fn random_chains_agree_with_finite_differences() {
        let mut rng = Lcg(0x5eed_2016);
        let h = 1e-5; // first differences
        let hh = 1e-4; // second differences of positions
        let mut worst = [0.0f64; 6];
        let mut worst_orth: f64 = 0.0;
        for _ in 0..60 {
            let m = random_chain(&mut rng);
            let sk = Skeleton::new(&m).unwrap();
            assert_eq!(sk.n_q(), 7);
            let n = sk.n_q();
            let c: Vec<[f64; 4]> = (0..n)
                .map(|_| {
                    [
                        rng.uniform(-1.5, 1.5),
                        rng.uniform(-1.5, 1.5),
                        rng.uniform(-1.0, 1.0),
                        rng.uniform(-1.0, 1.0),
                    ]
                })
                .collect();
            let t0 = rng.uniform(-1.0, 1.0);
            let at = |t: f64| {
                let q: Vec<f64> = c
                    .iter()
                    .map(|k| k[0] + k[1] * t + k[2] * t * t + k[3] * t.sin())
                    .collect();
                let qd: Vec<f64> = c
                    .iter()
                    .map(|k| k[1] + 2.0 * k[2] * t + k[3] * t.cos())
                    .collect();
                let qdd: Vec<f64> = c.iter().map(|k| 2.0 * k[2] - k[3] * t.sin()).collect();
                sk.state(&q, &qd, &qdd).unwrap()
            };
            let s0 = at(t0);
            let (sp1, sm1) = (at(t0 + h), at(t0 - h));
            let (sp2, sm2) = (at(t0 + hh), at(t0 - hh));
            // a material point of each body, fixed in the body frame
            let locals: Vec<V3> = (0..sk.n_bodies()).map(|_| rng.vec(0.4)).collect();
            for (i, b) in sk.bodies().iter().enumerate() {
                worst_orth = worst_orth.max(orthonormality_error(&s0[i].rotation));
                // ω from Ṙ Rᵀ
                let r = &s0[i].rotation;
                let mut rd = [[0.0; 3]; 3];
                for p in 0..3 {
                    for q in 0..3 {
                        rd[p][q] = (sp1[i].rotation[p][q] - sm1[i].rotation[p][q]) / (2.0 * h);
                    }
                }
                let rt = [
                    [r[0][0], r[1][0], r[2][0]],
                    [r[0][1], r[1][1], r[2][1]],
                    [r[0][2], r[1][2], r[2][2]],
                ];
                let w = mat_mul(&rd, &rt);
                let omega_fd = [
                    0.5 * (w[2][1] - w[1][2]),
                    0.5 * (w[0][2] - w[2][0]),
                    0.5 * (w[1][0] - w[0][1]),
                ];
                let e = rel(s0[i].omega, omega_fd);
                assert!(e < 1e-7, "ω of {}: {e:e}", b.name);
                worst[0] = worst[0].max(e);
                let alpha_fd = scale(1.0 / (2.0 * h), sub(sp1[i].omega, sm1[i].omega));
                let e = rel(s0[i].alpha, alpha_fd);
                assert!(e < 1e-6, "α of {}: {e:e}", b.name);
                worst[1] = worst[1].max(e);
                for local in [[0.0; 3], b.com, locals[i]] {
                    let x = |s: &[BodyState]| sk.point_to_ground(s, Some(i), local);
                    let x0 = x(&s0);
                    let v = s0[i].velocity_of(x0);
                    let a = s0[i].acceleration_of(x0);
                    let v_fd = scale(1.0 / (2.0 * h), sub(x(&sp1), x(&sm1)));
                    let e = rel(v, v_fd);
                    assert!(e < 1e-7, "v of {}: {e:e}", b.name);
                    worst[2] = worst[2].max(e);
                    let a_fd = scale(1.0 / (hh * hh), add(sub(x(&sp2), x0), sub(x(&sm2), x0)));
                    let e = rel(a, a_fd);
                    assert!(e < 1e-5, "a of {}: {e:e}", b.name);
                    worst[3] = worst[3].max(e);
                    // the acceleration also against the difference of velocities
                    let v_at = |s: &[BodyState]| s[i].velocity_of(x(s));
                    let a_fd1 = scale(1.0 / (2.0 * h), sub(v_at(&sp1), v_at(&sm1)));
                    let e = rel(a, a_fd1);
                    assert!(e < 1e-6, "a (from v) of {}: {e:e}", b.name);
                    worst[4] = worst[4].max(e);
                }
                // the stored COM state is the COM point's
                assert!(close(s0[i].com, s0[i].to_ground(b.com), 1e-15));
                let e = rel(s0[i].com_acc, s0[i].acceleration_of(s0[i].com));
                worst[5] = worst[5].max(e);
                // the joint centre is one point of parent and child
                let j = &b.joint;
                let centre_c = s0[i].to_ground(j.child_location);
                let centre_p = sk.point_to_ground(&s0, j.parent, j.parent_location);
                assert!(close(centre_c, centre_p, 1e-14));
                if let Some(p) = j.parent {
                    let e = rel(s0[i].velocity_of(centre_c), s0[p].velocity_of(centre_p));
                    assert!(e < 1e-14, "joint centre velocity {e:e}");
                    let e = rel(
                        s0[i].acceleration_of(centre_c),
                        s0[p].acceleration_of(centre_p),
                    );
                    assert!(e < 1e-13, "joint centre acceleration {e:e}");
                }
            }
        }
        assert!(worst_orth < 1e-13, "orthonormality {worst_orth:e}");
        println!(
            "worst relative errors over 60 chains: ω {:.1e}, α {:.1e}, v {:.1e}, \
             a (2nd diff of x, h = 1e-4) {:.1e}, a (diff of v) {:.1e}; \
             orthonormality {:.1e}",
            worst[0], worst[1], worst[2], worst[3], worst[4], worst_orth
        );
    }

    #[test]
    fn rotations_stay_orthonormal_and_welds_are_rigid() {
        let mut rng = Lcg(42);
        for _ in 0..50 {
            let m = random_chain(&mut rng);
            let sk = Skeleton::new(&m).unwrap();
            let n = sk.n_q();
            let q: Vec<f64> = (0..n).map(|_| rng.uniform(-7.0, 7.0)).collect();
            let qd: Vec<f64> = (0..n).map(|_| rng.uniform(-5.0, 5.0)).collect();
            let qdd: Vec<f64> = (0..n).map(|_| rng.uniform(-20.0, 20.0)).collect();
            let s = sk.state(&q, &qd, &qdd).unwrap();
            for st in &s {
                let e = orthonormality_error(&st.rotation);
                assert!(e < 1e-13, "orthonormality {e:e}");
            }
            let wi = sk.body_index("w").unwrap();
            let ci = sk.body_index("c").unwrap();
            let j = &sk.bodies()[wi].joint;
            assert_eq!(j.parent, Some(ci));
            assert_eq!(j.motion.kind(), JointKind::Weld);
            assert!(j.coordinates.is_empty());
            // same orientation and rates as the parent
            for r in 0..3 {
                assert!(close(s[wi].rotation[r], s[ci].rotation[r], 0.0));
            }
            assert!(close(s[wi].omega, s[ci].omega, 0.0));
            assert!(close(s[wi].alpha, s[ci].alpha, 0.0));
            // its origin is a fixed point of the parent, and every point moves
            // as the parent's
            let o_in_c = sub(j.parent_location, j.child_location);
            assert!(close(s[wi].origin, s[ci].to_ground(o_in_c), 1e-14));
            let x = s[wi].to_ground(rng.vec(0.5));
            assert!(rel(s[wi].velocity_of(x), s[ci].velocity_of(x)) < 1e-14);
            assert!(rel(s[wi].acceleration_of(x), s[ci].acceleration_of(x)) < 1e-13);
            assert!(rel(s[wi].com_acc, s[ci].acceleration_of(s[wi].com)) < 1e-13);
        }
    }

    #[test]
    fn bodies_are_sorted_and_coordinates_follow_the_joint_list() {
        let mut rng = Lcg(7);
        let m = random_chain(&mut rng);
        let sk = Skeleton::new(&m).unwrap();
        for (i, b) in sk.bodies().iter().enumerate() {
            assert!(
                b.joint.parent.is_none_or(|p| p < i),
                "{} before its parent",
                b.name
            );
            assert_eq!(sk.body_index(&b.name), Some(i));
            assert_eq!(m.body[b.model_index].name.get_ref(), &b.name);
            for (k, c) in b.joint.coordinates.clone().enumerate() {
                assert_eq!(sk.coordinate_names()[c], format!("{}_{k}", b.joint.name));
            }
        }
        let listed: Vec<String> = m
            .joint
            .iter()
            .flat_map(|j| j.coordinates.get_ref().clone())
            .collect();
        assert_eq!(sk.coordinate_names(), listed.as_slice());
        assert_eq!(
            sk.coordinate_index("j3_2"),
            listed.iter().position(|c| c == "j3_2")
        );
        assert_eq!(sk.body_index("ground"), None);
        assert_eq!(sk.resolve_body("ground"), Ok(None));
        assert!(sk.resolve_body("femur").is_err());
        assert_eq!(
            sk.point_to_ground(&[], None, [1.0, 2.0, 3.0]),
            [1.0, 2.0, 3.0]
        );
        // the body order follows the tree: a, b, c, w
        let order: Vec<&str> = sk.bodies().iter().map(|b| b.name.as_str()).collect();
        assert_eq!(order, ["a", "b", "c", "w"]);
    }

    #[test]
    fn spherical_sequence_is_intrinsic() {
        // "zxy" with (q0, q1, q2) = R_z(q0) R_x(q1) R_y(q2): a rotation about
        // z alone turns the body x axis towards y; then x is about the new x
        let mut j = joint("s", JointKind::Spherical, "ground", "a", [0.0; 3], [0.0; 3]);
        j.sequence = Some(sp("zxy".into()));
        let sk = Skeleton::new(&model(vec![body("a", [0.0; 3])], vec![j])).unwrap();
        let h = std::f64::consts::FRAC_PI_2;
        let s = sk.state(&[h, h, 0.0], &[0.0; 3], &[0.0; 3]).unwrap();
        // R_z(90°) R_x(90°): body x → ground y, body y → ground z, body z → ground x
        let r = &s[0].rotation;
        assert!(close([r[0][0], r[1][0], r[2][0]], [0.0, 1.0, 0.0], 1e-15));
        assert!(close([r[0][1], r[1][1], r[2][1]], [0.0, 0.0, 1.0], 1e-15));
        assert!(close([r[0][2], r[1][2], r[2][2]], [1.0, 0.0, 0.0], 1e-15));
        // the second rate turns about the once-rotated x axis (ground y)
        let s = sk
            .state(&[h, 0.0, 0.0], &[0.0, 2.0, 0.0], &[0.0; 3])
            .unwrap();
        assert!(close(s[0].omega, [0.0, 2.0, 0.0], 1e-15));
    }

    #[test]
    fn the_documented_model_file_builds() {
        let m = crate::formats::model::parse_model(
            crate::formats::model::tests_support::GOOD,
            "m.toml",
        )
        .unwrap();
        let sk = Skeleton::new(&m).unwrap();
        assert_eq!(sk.coordinate_names(), ["shoulder_elevation"]);
        let b = &sk.bodies()[0];
        assert_eq!(
            (b.mass, b.com, b.inertia),
            (2.0, [0.0, -0.15, 0.0], [0.015, 0.002, 0.015])
        );
        assert_eq!(
            b.joint.motion,
            JointMotion::Hinge {
                axis: [0.0, 0.0, 1.0]
            }
        );
    }

    #[test]
    fn bad_inputs_are_errors() {
        let mut rng = Lcg(1);
        let sk = Skeleton::new(&random_chain(&mut rng)).unwrap();
        let ok = vec![0.1; 7];
        let short = vec![0.1; 6];
        assert!(matches!(
            sk.state(&short, &ok, &ok),
            Err(KinematicsError::Length {
                what: "q",
                expected: 7,
                got: 6
            })
        ));
        assert!(matches!(
            sk.state(&ok, &[], &ok),
            Err(KinematicsError::Length { what: "qd", .. })
        ));
        assert!(matches!(
            sk.state(&ok, &ok, &[0.0; 8]),
            Err(KinematicsError::Length { what: "qdd", .. })
        ));
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let mut v = ok.clone();
            v[3] = bad;
            assert_eq!(
                sk.state(&v, &ok, &ok),
                Err(KinematicsError::NonFinite {
                    what: "q",
                    index: 3
                })
            );
            assert!(matches!(
                sk.state(&ok, &v, &ok),
                Err(KinematicsError::NonFinite { what: "qd", .. })
            ));
            assert!(matches!(
                sk.state(&ok, &ok, &v),
                Err(KinematicsError::NonFinite { what: "qdd", .. })
            ));
        }
        assert!(sk.state(&ok, &ok, &ok).is_ok());
    }

    #[test]
    fn bad_models_are_errors() {
        let two = || {
            model(
                vec![body("a", [0.0; 3]), body("b", [0.0; 3])],
                vec![
                    joint("ja", JointKind::Hinge, "ground", "a", [0.0; 3], [0.0; 3]),
                    joint("jb", JointKind::Spherical, "a", "b", [0.0; 3], [0.0; 3]),
                ],
            )
        };
        assert!(Skeleton::new(&two()).is_ok());
        let check = |m: ModelFile, want: &str| {
            let e = Skeleton::new(&m).expect_err(want);
            assert!(e.to_string().contains(want), "`{e}` should say `{want}`");
        };
        // a loop: a ↔ b, neither reaches the ground
        let mut m = two();
        m.joint[0].parent = sp("b".into());
        check(m, "loop");
        let mut m = two();
        m.joint[1].child = sp("a".into());
        m.joint[1].parent = sp("a".into());
        check(m, "two joints");
        let mut m = two();
        m.joint[1].parent = sp("femur".into());
        check(m, "unknown body `femur`");
        let mut m = two();
        m.joint[0].child = sp("ground".into());
        check(m, "unknown body `ground`");
        let mut m = two();
        m.joint.pop();
        check(m, "no joint");
        let mut m = two();
        m.body[1].name = sp("a".into());
        check(m, "duplicate");
        for axis in [Some(sp([0.0; 3])), Some(sp([f64::NAN, 1.0, 0.0])), None] {
            let mut m = two();
            m.joint[0].axis = axis;
            check(m, "axis");
        }
        for seq in [
            Some(sp("xxz".to_string())),
            Some(sp("xy".into())),
            Some(sp("xyw".into())),
            None,
        ] {
            let mut m = two();
            m.joint[1].sequence = seq;
            check(m, "sequence");
        }
        let mut m = two();
        m.joint[1].coordinates = sp(vec!["u".into()]);
        check(m, "needs 3 coordinates");
        let mut m = two();
        m.joint[1].coordinates = sp(vec!["ja_0".into(), "x".into(), "y".into()]);
        check(m, "duplicate coordinate");
        let mut m = two();
        m.joint[1].parent_location = Num::Plain([0.0, f64::INFINITY, 0.0]);
        check(m, "parent_location");
        let mut m = two();
        m.body[0].com = Num::Plain([f64::NAN, 0.0, 0.0]);
        check(m, "not finite");
    }

    /// A one-body model with `joint` (TOML lines after `child = "b"`)
    /// from the ground; the body's frame origin is its COM.
    fn one_joint(joint: &str, extra: &str) -> Skeleton {
        let text = format!(
            "[model]\nname = \"t\"\ngravity = [0.0, -9.81, 0.0]\n\n[[body]]\nname = \"b\"\nmass = 1.0\ncom = [0.0, 0.0, 0.0]\ninertia = [0.1, 0.1, 0.1]\n\n[[joint]]\nname = \"j\"\nparent = \"ground\"\nchild = \"b\"\n{joint}\n{extra}"
        );
        let m = crate::formats::model::parse_model(&text, "t.toml").unwrap();
        Skeleton::new(&m).unwrap()
    }

    const CONST0: &str = "function = { constant = 0.0 }";

    #[test]
    fn slider_moves_along_its_turned_x_axis() {
        // OpenSim's SliderJoint: x of the parent frame, here turned by π/2
        // about z so the slide is along ground y
        let t = format!(
            "kind = \"custom\"\nparent_location = [0.1, 0.2, 0.3]\nchild_location = [0.0, 0.0, 0.0]\nparent_orientation = [0.0, 0.0, {}]\ncoordinates = [\"s\"]\ntransform = [{{ axis = [1.0, 0.0, 0.0], {CONST0} }}, {{ axis = [0.0, 1.0, 0.0], {CONST0} }}, {{ axis = [0.0, 0.0, 1.0], {CONST0} }}, {{ axis = [1.0, 0.0, 0.0], coordinate = \"s\", function = {{ linear = [1.0, 0.0] }} }}, {{ axis = [0.0, 1.0, 0.0], {CONST0} }}, {{ axis = [0.0, 0.0, 1.0], {CONST0} }}]",
            std::f64::consts::FRAC_PI_2
        );
        let sk = one_joint(&t, "");
        let (q, qd, qdd) = (0.35, -1.2, 2.5);
        let s = sk.state(&[q], &[qd], &[qdd]).unwrap()[0];
        assert!(
            close(s.origin, [0.1, 0.2 + q, 0.3], 1e-15),
            "{:?}",
            s.origin
        );
        assert!(close(s.origin_vel, [0.0, qd, 0.0], 1e-15));
        assert!(close(s.origin_acc, [0.0, qdd, 0.0], 1e-15));
        assert!(close(s.omega, [0.0; 3], 0.0) && close(s.alpha, [0.0; 3], 0.0));
    }

    /// `R_x(q0) R_y(q1)` with its body-fixed rates.
    fn universal_expected(q: [f64; 2], qd: [f64; 2], qdd: [f64; 2]) -> (M3, V3, V3) {
        let rx = elementary(0, q[0]);
        let r = mat_mul(&rx, &elementary(1, q[1]));
        let x = [1.0, 0.0, 0.0];
        let y1 = mat_vec(&rx, [0.0, 1.0, 0.0]);
        let w = add(scale(qd[0], x), scale(qd[1], y1));
        let a = add(
            add(scale(qdd[0], x), scale(qdd[1], y1)),
            scale(qd[0] * qd[1], cross(x, y1)),
        );
        (r, w, a)
    }

    #[test]
    fn universal_is_x_then_y() {
        let t = format!(
            "kind = \"custom\"\nparent_location = [0.0, 0.0, 0.0]\nchild_location = [0.0, 0.5, 0.0]\ncoordinates = [\"a\", \"b\"]\ntransform = [{{ axis = [1.0, 0.0, 0.0], coordinate = \"a\", function = {{ linear = [1.0, 0.0] }} }}, {{ axis = [0.0, 1.0, 0.0], coordinate = \"b\", function = {{ linear = [1.0, 0.0] }} }}, {{ axis = [0.0, 0.0, 1.0], {CONST0} }}, {{ axis = [1.0, 0.0, 0.0], {CONST0} }}, {{ axis = [0.0, 1.0, 0.0], {CONST0} }}, {{ axis = [0.0, 0.0, 1.0], {CONST0} }}]"
        );
        let sk = one_joint(&t, "");
        let (q, qd, qdd) = ([0.4, -0.9], [1.5, 0.7], [-2.0, 3.0]);
        let s = sk.state(&q, &qd, &qdd).unwrap()[0];
        let (r, w, a) = universal_expected(q, qd, qdd);
        for i in 0..3 {
            assert!(close(s.rotation[i], r[i], 1e-15));
        }
        assert!(close(s.omega, w, 1e-15) && close(s.alpha, a, 1e-14));
        // the joint centre (child point (0, 0.5, 0)) stays at the origin
        let r_c = mat_vec(&r, [0.0, 0.5, 0.0]);
        assert!(close(add(s.origin, r_c), [0.0; 3], 1e-15));
        let v = cross(w, scale(-1.0, r_c));
        assert!(close(s.origin_vel, v, 1e-14));
    }

    #[test]
    fn ball_speeds_are_the_angular_velocity() {
        let t = "kind = \"ball\"\nparent_location = [0.0, 1.0, 0.0]\nchild_location = [0.0, 0.3, 0.0]\ncoordinates = [\"x\", \"y\", \"z\"]";
        let sk = one_joint(t, "");
        let (q, u, ud) = ([0.3, -0.5, 1.1], [0.7, -1.9, 0.4], [2.0, 0.5, -3.0]);
        let s = sk.state(&q, &u, &ud).unwrap()[0];
        let r = body_fixed_xyz(&q);
        for i in 0..3 {
            assert!(close(s.rotation[i], r[i], 1e-15));
        }
        // ω = u, α = u̇ in the (ground-aligned) parent frame
        assert!(close(s.omega, u, 0.0) && close(s.alpha, ud, 0.0));
        let rr = scale(-1.0, mat_vec(&r, [0.0, 0.3, 0.0]));
        assert!(close(s.origin, add([0.0, 1.0, 0.0], rr), 1e-15));
        assert!(close(s.origin_vel, cross(u, rr), 1e-15));
        let a = add(cross(ud, rr), cross(u, cross(u, rr)));
        assert!(close(s.origin_acc, a, 1e-14));
    }

    #[test]
    fn free_speeds_are_the_angular_and_linear_velocities() {
        let t = "kind = \"free\"\nparent_location = [0.0, 0.0, 0.0]\nchild_location = [0.0, 0.0, 0.0]\ncoordinates = [\"rx\", \"ry\", \"rz\", \"tx\", \"ty\", \"tz\"]";
        let sk = one_joint(t, "");
        let q = [0.3, -0.5, 1.1, 0.1, 0.9, -0.2];
        let u = [0.7, -1.9, 0.4, 1.0, 2.0, 3.0];
        let ud = [2.0, 0.5, -3.0, -1.0, 0.25, 4.0];
        let s = sk.state(&q, &u, &ud).unwrap()[0];
        assert!(close(s.origin, [0.1, 0.9, -0.2], 0.0));
        assert!(close(s.origin_vel, [1.0, 2.0, 3.0], 0.0));
        assert!(close(s.origin_acc, [-1.0, 0.25, 4.0], 0.0));
        assert!(close(s.omega, [0.7, -1.9, 0.4], 0.0) && close(s.alpha, [2.0, 0.5, -3.0], 0.0));
    }

    #[test]
    fn one_coordinate_driving_three_rotations_takes_simbodys_bias() {
        // rotation1..3 = q about x, y, z: Simbody's Ḣ rates W₂ with the
        // angular velocity of mobility 0 (all three rotations) where the
        // exact rate has rotation 1's alone, so its α exceeds the exact
        // one by u² W₃ × W₂ (quirk 2); at u = 0 the two agree
        let lin = "function = { linear = [1.0, 0.0] }";
        let t = format!(
            "kind = \"custom\"\nparent_location = [0.0, 0.0, 0.0]\nchild_location = [0.0, 0.0, 0.0]\ncoordinates = [\"q\"]\ntransform = [{{ axis = [1.0, 0.0, 0.0], coordinate = \"q\", {lin} }}, {{ axis = [0.0, 1.0, 0.0], coordinate = \"q\", {lin} }}, {{ axis = [0.0, 0.0, 1.0], coordinate = \"q\", {lin} }}, {{ axis = [1.0, 0.0, 0.0], {CONST0} }}, {{ axis = [0.0, 1.0, 0.0], {CONST0} }}, {{ axis = [0.0, 0.0, 1.0], {CONST0} }}]"
        );
        let sk = one_joint(&t, "");
        let (q, u, ud) = (0.6, 1.7, -0.8);
        let s = sk.state(&[q], &[u], &[ud]).unwrap()[0];
        let r1 = elementary(0, q);
        let r12 = mat_mul(&r1, &elementary(1, q));
        let w = [
            [1.0, 0.0, 0.0],
            mat_vec(&r1, [0.0, 1.0, 0.0]),
            mat_vec(&r12, [0.0, 0.0, 1.0]),
        ];
        let h = add(add(w[0], w[1]), w[2]);
        assert!(close(s.omega, scale(u, h), 1e-15));
        // exact: d/dt W₂ = (W₁ u) × W₂, d/dt W₃ = ((W₁ + W₂) u) × W₃
        let exact = add(
            scale(ud, h),
            add(
                scale(u * u, cross(w[0], w[1])),
                scale(u * u, cross(add(w[0], w[1]), w[2])),
            ),
        );
        let bias = scale(u * u, cross(w[2], w[1]));
        assert!(close(s.alpha, add(exact, bias), 1e-14), "{:?}", s.alpha);
        assert!(norm_inf(bias) > 0.1);
    }

    #[test]
    fn locked_coordinates_are_held_and_couplers_fill_their_coordinate() {
        let lin = "function = { linear = [1.0, 0.0] }";
        let t = format!(
            "kind = \"custom\"\nparent_location = [0.0, 0.0, 0.0]\nchild_location = [0.0, 0.0, 0.0]\ncoordinates = [\"a\", \"b\"]\ntransform = [{{ axis = [0.0, 0.0, 1.0], coordinate = \"a\", {lin} }}, {{ axis = [1.0, 0.0, 0.0], {CONST0} }}, {{ axis = [0.0, 1.0, 0.0], {CONST0} }}, {{ axis = [1.0, 0.0, 0.0], coordinate = \"b\", {lin} }}, {{ axis = [0.0, 1.0, 0.0], {CONST0} }}, {{ axis = [0.0, 0.0, 1.0], {CONST0} }}]"
        );
        let held = "[[coordinate]]\nname = \"a\"\ndefault = 0.25\nlocked = true\n\n[[coordinate]]\nname = \"b\"\nrange = [-0.1, 0.1]\nclamped = true\n";
        let sk = one_joint(&t, held);
        let s = sk.state(&[1.0, 0.05], &[3.0, 0.0], &[4.0, 0.0]).unwrap()[0];
        assert!(close(s.omega, [0.0; 3], 0.0) && close(s.alpha, [0.0; 3], 0.0));
        assert!((s.rotation[1][0] - 0.25f64.sin()).abs() < 1e-15);
        assert_eq!(sk.range_violations(&[1.0, 0.05]), []);
        assert_eq!(sk.range_violations(&[1.0, 0.2]), [(1, 0.2, [-0.1, 0.1])]);
        // b = 2 a² − 1 by a coupler
        let coupler = "[[coupler]]\ndependent = \"b\"\nindependent = \"a\"\nfunction = { polynomial = [1.0, 0.0, -0.5] }\nscale = 2.0\n";
        let sk = one_joint(&t, coupler);
        let (mut q, mut qd, mut qdd) = ([0.3, 9.0], [2.0, 9.0], [-1.0, 9.0]);
        sk.fill_coupled(&[true, false], &mut q, &mut qd, &mut qdd);
        assert!((q[1] - (2.0 * 0.09 - 1.0)).abs() < 1e-15);
        assert!((qd[1] - 4.0 * 0.3 * 2.0).abs() < 1e-15);
        // q̈ = s (f'' q̇² + f' q̈) = 2 (2 · 4 + 0.6 · (−1))
        assert!((qdd[1] - (16.0 - 1.2)).abs() < 1e-15);
    }
}
