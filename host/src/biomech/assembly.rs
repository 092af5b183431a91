//! Newton–Euler assembly: from a model and one instant of motion to the
//! equations of motion `A [λ; a] = b` the core solves (README.md, "The method in a few lines").
//!
//! Rows: six per moving body, in the skeleton's order: the force balance in
//! ground axes, then the moment balance about the body's centre of mass in
//! ground axes:
//!
//! ```text
//! Σ F = m (a_com − g)          Σ M_com = I α + ω × (I ω),  I = R diag(I_body) Rᵀ
//! ```
//!
//! Unknowns: the joint reactions `λ` (per joint, in the skeleton's order: a
//! spherical joint has 3 force components along the ground axes; a hinge
//! adds 2 moments about ground-frame directions perpendicular to its axis;
//! a weld adds 3 moments about the ground axes; each acts positively on the
//! child at the joint centre and negatively on the parent; the general
//! joints' whole wrenches and the couplers' generalized forces, see
//! [`Assembler::reaction_labels`]), then each point constraint's force (3,
//! ground axes) and each weld constraint's force and couple (6) on its
//! second body at its point and the opposite on its first there (Simbody's
//! `Ball` and `Weld`), then the contacts' normal forces; then one
//! activation per bundle, in model order. A bundle's column is the wrench
//! its path applies to every body per unit activation (`F0·f_L·f_V·cos α`
//! times the unit directions from [`crate::biomech::path`]); its passive force is
//! known and moves to the right-hand side. After the bundles, one column
//! per `[[actuator]]` (control `a` in `[min_control, max_control]`, force
//! `a · optimal_force`): a CoordinateActuator is a generalized force in
//! its coordinate's generalized-force row (the coordinate's joint gets the
//! general reactions, as for a locked or coupled coordinate, whatever its
//! kind); a TorqueActuator its couple on `body_a` and the opposite on
//! `body_b`; a PointActuator its force at its point. Then the reserves'
//! columns ([`Assembler::with_reserves`]).

use std::fmt;

use crate::biomech::bushing::{BushingError, Bushings};
use crate::biomech::degroote;
use crate::biomech::dynamics::{coordinate_forces, AppliedLoads, BodyLoad, CoordinateForceLaw};
use crate::biomech::geometry::{
    add, cross, dot, mat_mul, mat_t_vec, mat_vec, norm, scale, sub, xyz_body_rotation,
};
use crate::biomech::hill::{
    factors, rigid_tendon_state, thelen_force_length, thelen_force_velocity_shaped, Curves,
    FibreState, HillError, HillFactors, MuscleParams,
};
use crate::biomech::kinematics::{
    BodyState, JointMotion, KinematicsError, Skeleton, SkeletonJoint,
};
use crate::biomech::millard::{self, MillardCurves, MillardError};
use crate::biomech::path::{
    bundle_path, Obstacle, PathError, PathPoint, RigidMotion, Surface, WrapSide,
};
use crate::biomech::path_force::{PathForceError, PathForces};
use crate::biomech::path_wrap::{wrapped_path, PathWrap, Shape, WrapObject};
use crate::formats::function::Function;
use crate::formats::model::Quadrant;
use crate::formats::model::{
    ActuatorKind, DeGrooteShape, JointKind, MillardShape, ModelFile, ObstacleKind, PathPointSpec,
    ThelenShape, WrapObjectKind,
};

/// Something that stops a frame from being assembled.
#[derive(Clone, Debug, PartialEq)]
pub enum AssemblyError {
    /// From the kinematics (bad coordinates, …).
    Kinematics(KinematicsError),
    /// A muscle path could not be built (a point inside an obstacle, …).
    Path {
        /// The bundle.
        bundle: String,
        /// Why.
        error: PathError,
    },
    /// The Hill model rejected a state (fibre shorter than possible, …).
    Hill {
        /// The bundle.
        bundle: String,
        /// Why.
        error: HillError,
    },
    /// A Millard bundle's curves could not be built or its fibre state
    /// computed (a curve property OpenSim refuses, …).
    Millard {
        /// The bundle.
        bundle: String,
        /// Why.
        error: MillardError,
    },
    /// A ligament's or point spring's path could not be built.
    PathForce(PathForceError),
    /// A bushing is at a singular rotation.
    Bushing(BushingError),
    /// The model has parts the equations of motion do not represent yet.
    Unsupported {
        /// What, and why.
        what: String,
    },
}

impl fmt::Display for AssemblyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            AssemblyError::Kinematics(e) => write!(f, "kinematics: {e}"),
            AssemblyError::PathForce(e) => write!(f, "path force {e}"),
            AssemblyError::Bushing(e) => write!(f, "{e}"),
            AssemblyError::Path { bundle, error } => {
                write!(f, "bundle `{bundle}`: path: {error:?}")
            }
            AssemblyError::Hill { bundle, error } => {
                write!(f, "bundle `{bundle}`: muscle model: {error}")
            }
            AssemblyError::Millard { bundle, error } => {
                write!(f, "bundle `{bundle}`: {error}")
            }
            AssemblyError::Unsupported { what } => {
                write!(f, "not supported yet by the equations of motion: {what}")
            }
        }
    }
}

impl std::error::Error for AssemblyError {}

struct BundleSpec {
    name: String,
    params: MuscleParams,
    volume: f64,
    pcsa: f64,
    /// Its path points, in order.
    points: Vec<PointSpec>,
    /// `(segment, obstacle index)`.
    wraps: Vec<(usize, usize)>,
    /// OpenSim-style wraps: `(wrap object index, first, last)`.
    path_wraps: Vec<PathWrap>,
    /// Thelen curve shape (OpenSim import).
    thelen: Option<ThelenShape>,
    /// Millard 2012 settings and curves (OpenSim import), the curves as
    /// built (an error is reported when a frame needs them).
    millard: Option<(MillardShape, Result<MillardCurves, MillardError>)>,
    /// De Groote–Fregly 2016 settings (OpenSim import).
    degroote: Option<DeGrooteShape>,
    /// The OpenSim muscle class, when its force is not modelled.
    opensim_muscle: Option<String>,
    /// Activation bounds `(lower, upper)`, dimensionless.
    controls: (f64, f64),
}

/// A Millard bundle's force factors at path length `l_mt` (m) and speed
/// `v_mt` (m/s) with OpenSim's rigid-tendon fixed-width fibre
/// ([`millard::rigid_tendon_state`]): [`ForceModel::Physiological`] as
/// OpenSim's static optimization (`F0 f_L f_V cos φ′`, no passive force),
/// [`ForceModel::Hill`] with the true pennation and the passive fibre
/// force ([`millard::factors`]).
///
/// With [`Tendon::Equilibrium`] a bundle whose tendon is compliant
/// (`ignore_tendon_compliance` false) takes its fibre in equilibrium at its
/// `default_activation` instead ([`millard::equilibrium_state`]).
fn millard_factors(
    spec: &BundleSpec,
    shape: &MillardShape,
    curves: &Result<MillardCurves, MillardError>,
    (force_model, tendon): (ForceModel, Tendon),
    l_mt: f64,
    v_mt: f64,
) -> Result<HillFactors, MillardError> {
    let curves = curves.as_ref().map_err(|e| *e)?;
    let p = &spec.params;
    let fibre = if tendon == Tendon::Equilibrium && !shape.ignore_tendon_compliance {
        millard::equilibrium_state(
            shape,
            curves,
            p.l_opt,
            p.l_tendon_slack,
            p.pennation_opt_rad,
            l_mt,
            v_mt,
            shape.default_activation,
        )?
    } else {
        millard::rigid_tendon_state(
            shape,
            p.l_opt,
            p.l_tendon_slack,
            p.pennation_opt_rad,
            l_mt,
            v_mt,
        )?
    };
    Ok(millard::factors(
        curves,
        p.f0,
        &fibre,
        force_model == ForceModel::Physiological,
    ))
}

/// A path's geometry: its points, its OpenSim-style wraps (over
/// `wrap_objects`) or its obstacle wraps (`(segment, index into
/// obstacles)`).
pub(crate) struct PathGeometry<'a> {
    pub(crate) points: &'a [PointSpec],
    pub(crate) path_wraps: &'a [PathWrap],
    pub(crate) wraps: &'a [(usize, usize)],
    pub(crate) wrap_objects: &'a [WrapObjectSpec],
    pub(crate) obstacles: &'a [ObstacleSpec],
}

impl PathGeometry<'_> {
    /// The path at one instant (ground frame): the bodies' `states`,
    /// coordinates `q` and rates `qd`.
    ///
    /// # Errors
    /// As [`crate::biomech::path::bundle_path`].
    pub(crate) fn path(
        &self,
        states: &[BodyState],
        q: &[f64],
        qd: &[f64],
    ) -> Result<crate::biomech::path::BundlePath, PathError> {
        let (points_spec, path_wraps, wraps) = (self.points, self.path_wraps, self.wraps);
        let (wrap_objects, obstacles) = (self.wrap_objects, self.obstacles);
        let id = |body: Option<usize>| body.map_or(0, |i| i + 1);
        let state = |body: Option<usize>| body.map_or(BodyState::GROUND, |i| states[i]);
        // the points in the path now, and each one's index among all
        let mut points = Vec::with_capacity(points_spec.len());
        let mut placed = Vec::with_capacity(points_spec.len());
        for (k, p) in points_spec.iter().enumerate() {
            if let Some(x) = p.place(states, q, qd) {
                points.push(x);
                placed.push(k);
            }
        }
        if !path_wraps.is_empty() {
            // pose only this bundle's objects; wrap j uses object j
            let objects: Vec<WrapObject> = path_wraps
                .iter()
                .map(|w| {
                    let o = &wrap_objects[w.object];
                    let s = state(o.body);
                    let origin = s.to_ground(o.translation);
                    WrapObject {
                        body: id(o.body),
                        origin,
                        rotation: mat_mul(&s.rotation, &o.rotation),
                        shape: o.shape,
                        quadrant: o.quadrant,
                        motion: RigidMotion {
                            linear: s.velocity_of(origin),
                            angular: s.omega,
                        },
                    }
                })
                .collect();
            // a wrap's range over the points in the path, as OpenSim's
            // GeometryPath::applyWrapObjects takes it: from the first point
            // in the path at or after `first` to the last at or before
            // `last`; a wrap with one point there has no segment to wrap,
            // and one with none ends the wrapping (OpenSim returns there,
            // skipping the wraps after it too)
            let mut wraps: Vec<PathWrap> = Vec::with_capacity(path_wraps.len());
            for (j, w) in path_wraps.iter().enumerate() {
                let first = placed.iter().position(|&k| k >= w.first && k <= w.last);
                let last = placed.iter().rposition(|&k| k <= w.last && k >= w.first);
                let (Some(first), Some(last)) = (first, last) else {
                    break;
                };
                if first < last {
                    wraps.push(PathWrap {
                        object: j,
                        first,
                        last,
                        method: w.method,
                    });
                }
            }
            return wrapped_path(&points, &objects, &wraps);
        }
        let posed: Vec<Obstacle> = wraps
            .iter()
            .map(|&(segment, oi)| {
                let o = &obstacles[oi];
                let s = state(o.body);
                let centre = s.to_ground(o.centre);
                let surface = match o.kind {
                    ObstacleKind::Sphere => Surface::Sphere {
                        body: id(o.body),
                        centre,
                        radius: o.radius,
                    },
                    ObstacleKind::Cylinder => Surface::Cylinder {
                        body: id(o.body),
                        centre,
                        axis: s.direction_to_ground(o.axis),
                        radius: o.radius,
                        side: o.side.map_or(WrapSide::Positive, |v| {
                            WrapSide::Toward(s.direction_to_ground(v))
                        }),
                    },
                };
                Obstacle {
                    segment,
                    surface,
                    motion: RigidMotion {
                        linear: s.velocity_of(centre),
                        angular: s.omega,
                    },
                }
            })
            .collect();
        bundle_path(&points, &posed)
    }

    /// Per unit tension along `path` (this geometry's, at `states`, `q`,
    /// `qd`), the generalized force each moving point's motion on its body
    /// puts on its coordinate, `d·R f'(q)` (OpenSim's `getdPointdQ`): `(coordinate, value)`.
    pub(crate) fn moving_point_terms(
        &self,
        path: &crate::biomech::path::BundlePath,
        states: &[BodyState],
        q: &[f64],
        qd: &[f64],
    ) -> Vec<(usize, f64)> {
        let mut terms = Vec::new();
        for p in self.points {
            let PointSpec::Moving {
                body: Some(b),
                coordinate,
                functions,
                ..
            } = p
            else {
                continue;
            };
            let Some(x) = p.place(states, q, qd) else {
                continue;
            };
            let d: [f64; 3] = path
                .forces
                .iter()
                .filter(|f| f.body == b + 1 && f.point == x.position)
                .fold([0.0; 3], |acc, f| add(acc, f.direction));
            let df = [0, 1, 2].map(|k| functions[k].eval(q[*coordinate])[1]);
            terms.push((*coordinate, dot(d, states[*b].direction_to_ground(df))));
        }
        terms
    }
}

/// A path point: on a body (skeleton index, `None` the ground), fixed,
/// conditional or moving (see [`crate::formats::model::PathPointSpec`]).
pub(crate) enum PointSpec {
    /// Fixed at `local` (body frame, m).
    Fixed {
        body: Option<usize>,
        local: [f64; 3],
    },
    /// Fixed at `local`, in the path while coordinate `coordinate` is in
    /// `range` widened by [`CONDITIONAL_MARGIN`] at each end.
    Conditional {
        body: Option<usize>,
        local: [f64; 3],
        coordinate: usize,
        range: [f64; 2],
    },
    /// At `functions(clamp(q))` in the body frame, `q` coordinate
    /// `coordinate`.
    Moving {
        body: Option<usize>,
        coordinate: usize,
        functions: Box<[Function; 3]>,
        clamp: [f64; 2],
    },
}

/// How far outside its range a conditional path point's coordinate may go
/// with the point still in the path, rad or m (OpenSim's
/// `ConditionalPathPoint::isActive`).
pub const CONDITIONAL_MARGIN: f64 = 1e-5;

impl PointSpec {
    /// The point in ground at coordinates `q` and rates `qd` with the
    /// bodies' `states`, or `None` while a conditional point is out of the
    /// path. A moving point's velocity adds its motion on the body,
    /// `R f'(q) q̇` with `q` not clamped (as OpenSim's
    /// `MovingPathPoint::getVelocity`).
    fn place(&self, states: &[BodyState], q: &[f64], qd: &[f64]) -> Option<PathPoint> {
        let state = |body: Option<usize>| body.map_or(BodyState::GROUND, |i| states[i]);
        let at = |body: Option<usize>, local: [f64; 3], on_body: [f64; 3]| {
            let s = state(body);
            let x = s.to_ground(local);
            PathPoint {
                body: body.map_or(0, |i| i + 1),
                position: x,
                velocity: add(s.velocity_of(x), s.direction_to_ground(on_body)),
            }
        };
        match self {
            PointSpec::Fixed { body, local } => Some(at(*body, *local, [0.0; 3])),
            PointSpec::Conditional {
                body,
                local,
                coordinate,
                range,
            } => {
                let v = q[*coordinate];
                (range[0] - CONDITIONAL_MARGIN <= v && v <= range[1] + CONDITIONAL_MARGIN)
                    .then(|| at(*body, *local, [0.0; 3]))
            }
            PointSpec::Moving {
                body,
                coordinate,
                functions,
                clamp,
            } => {
                let v = q[*coordinate];
                let c = v.clamp(clamp[0], clamp[1]);
                let local = [0, 1, 2].map(|k| functions[k].eval(c)[0]);
                let rate = [0, 1, 2].map(|k| functions[k].eval(v)[1] * qd[*coordinate]);
                Some(at(*body, local, rate))
            }
        }
    }
}

/// A `[[wrap_object]]` in its body's frame.
pub(crate) struct WrapObjectSpec {
    body: Option<usize>,
    translation: [f64; 3],
    /// Object-to-body rotation.
    rotation: [[f64; 3]; 3],
    shape: Shape,
    quadrant: Option<Quadrant>,
}

/// How a bundle's force along its path follows from its activation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ForceModel {
    /// `F = a F0 f_L f_V cos α + F0 f_PE cos α` with the chosen [`Curves`],
    /// rigid tendon; the passive part moves to the right-hand side. The
    /// default. A Millard bundle (`millard`) uses its own curves and
    /// OpenSim's fixed-width pennation instead ([`millard::factors`]), a
    /// De Groote bundle (`degroote`) OpenSim's De Groote curves
    /// ([`degroote::factors`]).
    #[default]
    Hill,
    /// OpenSim's ideal force generator: `F = a F0`, no passive force
    /// (OpenSim static optimization with `use_muscle_physiology` false).
    Ideal,
    /// OpenSim static optimization with `use_muscle_physiology` true:
    /// `F = a F0 f_L f_V cos α` with Thelen 2003's curves and each bundle's
    /// shape (`thelen`, Thelen's defaults without; `f_V` at full
    /// activation), rigid tendon, passive fibre force left out. A Millard
    /// bundle (`millard`) uses its own curves and OpenSim's projection
    /// `cos φ′` (see [`millard::MillardFibre::cos_alpha_so`]); a De Groote
    /// bundle (`degroote`) OpenSim's `F0 f_L f_V` without `cos α`
    /// ([`degroote::factors`]).
    Physiological,
}

/// The tendon of a bundle whose model says it is compliant.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Tendon {
    /// Rigid (`l_T = l_ts`), every bundle: OpenSim's static optimization,
    /// and what `ignore_tendon_compliance` asks. The default.
    #[default]
    Rigid,
    /// A Millard bundle with a compliant tendon (`ignore_tendon_compliance`
    /// false) takes the fibre length of its static equilibrium at its
    /// `default_activation`, a state that does not depend on the solved
    /// activation, so its force stays linear in activation
    /// ([`millard::equilibrium_state`]); every other bundle stays rigid.
    Equilibrium,
}

/// A reserve actuator of `strength` (N·m or N per unit activation), in two
/// columns (positive, negative): a couple about `axis` (unit, in the parent
/// body's frame, or ground's) between skeleton body `body` and its parent
/// (classic joints), or a generalized force on the coordinate of
/// generalized-force row `row` (general joints, `Some`).
struct ReserveSpec {
    name: String,
    body: usize,
    parent: Option<usize>,
    axis: [f64; 3],
    row: Option<usize>,
    strength: f64,
}

/// What an `[[actuator]]` column applies per unit control (its optimal
/// force folded in).
enum Actuation {
    /// A generalized force on the coordinate of generalized-force row `row`.
    Row(usize),
    /// A generalized force on a locked coordinate: the lock takes it, as
    /// in OpenSim's static optimization (its equations leave locked
    /// coordinates out), so it enters no equation and its control is 0
    /// at the optimum (Rajagopal2016's wrist actuators).
    Locked,
    /// The couple `axis` (N·m) on `body_a`, its opposite on `body_b`
    /// (skeleton bodies, `None` the ground); `axis` in ground axes when
    /// `frame` is `None`, else in skeleton body `frame`'s.
    Couple {
        body_a: Option<usize>,
        body_b: Option<usize>,
        axis: [f64; 3],
        frame: Option<usize>,
    },
    /// The force `direction` (N) on skeleton body `body` at `point`; each
    /// in ground coordinates when its flag is set, else in the body's.
    Point {
        body: usize,
        point: [f64; 3],
        point_is_global: bool,
        direction: [f64; 3],
        force_is_global: bool,
    },
}

/// An `[[actuator]]`: one column after the muscles' (before the reserves'),
/// control bounded to `bounds`, force `control · optimal_force`.
struct ActuatorColumn {
    name: String,
    actuation: Actuation,
    optimal_force: f64,
    bounds: (f64, f64),
}

/// Volume (m³) that a reserve actuator's column carries into the criterion:
/// about 10⁴ times a muscle's, so that reserves cost far more than any
/// muscle and are used only where the muscles cannot do the work (our
/// choice, in the spirit of OpenSim's reserve actuators).
pub const RESERVE_VOLUME: f64 = 1.0;
/// Volume (m³) an `[[actuator]]` column carries into the J1/J2 criteria
/// (our choice: OpenSim's SO has only `Σ a²`, where an actuator's control
/// counts as a muscle's activation, weight 1), PCSA 1 m².
pub const ACTUATOR_VOLUME: f64 = 1.0;
/// Sum-of-squares weight of a reserve column (our choice, as above).
pub const RESERVE_WEIGHT: f64 = 1e4;

/// A `[[point_constraint]]` or `[[weld_constraint]]`: its bodies
/// (skeleton index, `None` the ground) and their points (body frames, m):
/// the point of a point constraint, the frame origin of a weld.
struct ConstraintSpec {
    name: String,
    bodies: [Option<usize>; 2],
    points: [[f64; 3]; 2],
    /// A weld's frames' orientations in their bodies (identity for a
    /// point constraint).
    rotations: [[[f64; 3]; 3]; 2],
    /// A weld (a force and a couple), else a point constraint (a force).
    weld: bool,
}

impl ConstraintSpec {
    /// Its unknowns: 3 (force) or 6 (force and couple).
    fn len(&self) -> usize {
        if self.weld {
            6
        } else {
            3
        }
    }
}

struct ContactSpec {
    /// The contact's name in the model file.
    name: String,
    body: usize,
    ellipsoid_body: Option<usize>,
    centre: [f64; 3],
    radii: [f64; 3],
    points: Vec<[f64; 3]>,
}

struct GlenoidFrameSpec {
    joint_body: usize,
    parent: Option<usize>,
    /// The first body jointed to the glenoid joint's child (the forearm):
    /// its joint centre and the GH centre give the humeral long axis.
    distal: Option<usize>,
    normal: [f64; 3],
    superior: [f64; 3],
    anterior: [f64; 3],
    thresholds: [f64; 4],
    /// `[glenoid.elevation]`: the reference body (`None` the ground), its
    /// downward axis (body frame) and the humerus' long axis (the GH joint
    /// child's frame; `None`: GH centre to the distal joint's centre).
    elevation: Option<ElevationRef>,
}

/// `[glenoid.elevation]` resolved: reference body (`None` the ground), its
/// downward axis, the humerus' long axis (or `None`).
type ElevationRef = (Option<usize>, [f64; 3], Option<[f64; 3]>);

pub(crate) struct ObstacleSpec {
    kind: ObstacleKind,
    body: Option<usize>,
    centre: [f64; 3],
    radius: f64,
    axis: [f64; 3],
    side: Option<[f64; 3]>,
}

/// The equations of motion being assembled: `A` (row-major, `n` columns)
/// and `b`, six rows per body (force, then moment about the centre of
/// mass), with the bodies' states.
struct Equations<'s> {
    a: Vec<f64>,
    b: Vec<f64>,
    n: usize,
    states: &'s [BodyState],
}

impl Equations<'_> {
    /// Moves known loads on the bodies to the right-hand side: each force
    /// at its point and its free torque, about the body's centre of mass.
    fn subtract_loads(&mut self, loads: &[BodyLoad]) {
        for l in loads {
            let mo = add(
                cross(sub(l.point, self.states[l.body].com), l.force),
                l.torque,
            );
            for k in 0..3 {
                self.b[6 * l.body + k] -= l.force[k];
                self.b[6 * l.body + 3 + k] -= mo[k];
            }
        }
    }

    /// Adds force `f` at ground point `p` on body `i` to column `col`.
    fn add_force(&mut self, i: usize, col: usize, p: [f64; 3], f: [f64; 3]) {
        let n = self.n;
        let r = sub(p, self.states[i].com);
        let mo = cross(r, f);
        for k in 0..3 {
            self.a[(6 * i + k) * n + col] += f[k];
            self.a[(6 * i + 3 + k) * n + col] += mo[k];
        }
    }
}

/// Per activation column (bundles, actuators, then reserves): the active and passive
/// force (N per unit activation, N), musculotendon length and speed.
struct BundleColumns {
    active_force: Vec<f64>,
    passive_force: Vec<f64>,
    lengths: Vec<f64>,
    speeds: Vec<f64>,
}

impl BundleColumns {
    fn push(&mut self, active: f64, passive: f64, length: f64, speed: f64) {
        self.active_force.push(active);
        self.passive_force.push(passive);
        self.lengths.push(length);
        self.speeds.push(speed);
    }
}

/// One assembled instant.
#[derive(Clone, Debug, PartialEq)]
pub struct AssembledFrame {
    /// `m × (nr + na)` row-major.
    pub eom_mat: Vec<f64>,
    /// `m`.
    pub eom_rhs: Vec<f64>,
    /// `F0·f_L·f_V·cos α` per bundle, N per unit activation.
    pub active_force: Vec<f64>,
    /// `F0·f_PE·cos α` per bundle, N (already on the right-hand side).
    pub passive_force: Vec<f64>,
    /// Muscle–tendon lengths, m.
    pub lengths: Vec<f64>,
    /// Lengthening speeds, m/s.
    pub speeds: Vec<f64>,
    /// The glenoid axes in ground coordinates, when the model has them.
    pub glenoid: Option<wmido_core::Glenoid>,
    /// Humeral elevation, degrees: the angle between gravity and the line
    /// from the GH centre to the next joint's centre (the elbow); 0 with the
    /// arm hanging. When the model has a glenoid, a body distal to it and
    /// non-zero gravity; with `[glenoid.elevation]`, the angle between its
    /// humerus axis and its reference body's downward axis.
    pub elevation_deg: Option<f64>,
    /// Per point or weld constraint (in [`Assembler::constraint_names`]'s
    /// order): how far the frame is from it, `[distance of its points (m),
    /// angle between its frames (rad, 0 for a point constraint)]`.
    pub constraint_gaps: Vec<[f64; 2]>,
}

/// A model ready to turn coordinates into equations of motion.
pub struct Assembler {
    skeleton: Skeleton,
    gravity: [f64; 3],
    curves: Curves,
    bundles: Vec<BundleSpec>,
    obstacles: Vec<ObstacleSpec>,
    contacts: Vec<ContactSpec>,
    glenoid: Option<GlenoidFrameSpec>,
    reserves: Vec<ReserveSpec>,
    /// The `[[actuator]]` columns, after the bundles' and before the
    /// reserves'.
    actuators: Vec<ActuatorColumn>,
    wrap_objects: Vec<WrapObjectSpec>,
    force_model: ForceModel,
    tendon: Tendon,
    /// Per skeleton body, whether its joint's reactions are general
    /// ([`general_joints`]).
    general: Vec<bool>,
    /// The generalized-force rows: `(body, coordinate)` (see
    /// [`generalized_rows`]).
    rows: Vec<(usize, usize)>,
    /// The first column of the couplers' constraint forces (one each).
    coupler_start: usize,
    /// Point and weld constraints, in that order.
    constraints: Vec<ConstraintSpec>,
    /// The first column of their forces (3 or 6 each).
    constraint_start: usize,
    /// External loads on the bodies' rows (none by default).
    loads: Option<AppliedLoads>,
    /// The model's passive generalized forces (`[[coordinate_force]]`):
    /// each one's generalized-force row and law, on the right-hand side.
    coordinate_forces: Vec<(usize, usize, CoordinateForceLaw)>,
    /// The model's ligaments and point springs, on the right-hand side.
    path_forces: PathForces,
    /// The model's bushings, on the right-hand side.
    bushings: Bushings,
    /// Reaction layout: first component of each joint, then the couplers'
    /// forces, the point and weld constraints' forces, then the contact
    /// forces; and the total.
    reaction_start: Vec<usize>,
    contact_start: usize,
    reactions: usize,
}

fn unit(v: [f64; 3]) -> [f64; 3] {
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    scale(1.0 / n, v)
}

/// Two unit vectors perpendicular to `a` (unit) and to each other.
fn perpendiculars(a: [f64; 3]) -> [[f64; 3]; 2] {
    let helper = if a[0].abs() < 0.9 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let u = unit(cross(a, helper));
    [u, cross(a, u)]
}

/// Names to indices, for the bundles' references.
pub(crate) type Index = std::collections::BTreeMap<String, usize>;

/// `spec` of every item, and the items' indices by name.
fn specs<I, T>(
    items: &[I],
    name: impl Fn(&I) -> &String,
    spec: impl Fn(&I) -> Result<T, KinematicsError>,
) -> Result<(Vec<T>, Index), KinematicsError> {
    let mut specs = Vec::with_capacity(items.len());
    let mut index = Index::new();
    for (i, item) in items.iter().enumerate() {
        index.insert(name(item).clone(), i);
        specs.push(spec(item)?);
    }
    Ok((specs, index))
}

/// The model's obstacles, and their indices by name.
fn obstacle_specs(
    model: &ModelFile,
    skeleton: &Skeleton,
) -> Result<(Vec<ObstacleSpec>, Index), KinematicsError> {
    specs(
        &model.obstacle,
        |o| o.name.get_ref(),
        |o| {
            Ok(ObstacleSpec {
                kind: o.kind,
                body: skeleton.resolve_body(o.body.get_ref())?,
                centre: o.centre.value(),
                radius: o.radius.get_ref().value(),
                axis: o.axis.as_ref().map_or([0.0, 0.0, 1.0], |a| *a.get_ref()),
                side: o.side,
            })
        },
    )
}

/// The model's OpenSim wrap objects, and their indices by name.
pub(crate) fn wrap_object_specs(
    model: &ModelFile,
    skeleton: &Skeleton,
) -> Result<(Vec<WrapObjectSpec>, Index), KinematicsError> {
    specs(
        &model.wrap_object,
        |w| w.name.get_ref(),
        |w| {
            let size = |v: &Option<toml::Spanned<crate::formats::model::Num<f64>>>| {
                v.as_ref().map_or(0.0, |x| x.get_ref().value())
            };
            let shape = match w.kind {
                WrapObjectKind::Cylinder => Shape::Cylinder {
                    radius: size(&w.radius),
                    length: size(&w.length),
                },
                WrapObjectKind::Sphere => Shape::Sphere {
                    radius: size(&w.radius),
                },
                WrapObjectKind::Ellipsoid => Shape::Ellipsoid {
                    radii: w.radii.as_ref().map_or([0.0; 3], |r| r.get_ref().value()),
                },
            };
            Ok(WrapObjectSpec {
                body: skeleton.resolve_body(w.body.get_ref())?,
                translation: w.translation.value(),
                rotation: xyz_body_rotation(w.xyz_body_rotation_deg.value().map(f64::to_radians)),
                shape,
                quadrant: w
                    .quadrant
                    .as_ref()
                    .and_then(|q| Quadrant::parse(q.get_ref()))
                    .flatten(),
            })
        },
    )
}

/// Every bundle of every muscle, in model order: its Hill parameters and
/// its path (points on bodies, obstacle wraps, wrap-object ranges).
fn bundle_specs(
    model: &ModelFile,
    skeleton: &Skeleton,
    obstacle_index: &Index,
    wrap_object_index: &Index,
) -> Result<Vec<BundleSpec>, KinematicsError> {
    let mut bundles = Vec::new();
    for m in &model.muscle {
        for b in &m.bundle {
            let mut points = Vec::new();
            for (k, p) in b.points.get_ref().iter().enumerate() {
                points.push(point_spec(p, skeleton, || {
                    format!("bundle `{}` point {k}", b.name.get_ref())
                })?);
            }
            let wraps = b
                .wrap
                .iter()
                .map(|w| (*w.segment.get_ref(), obstacle_index[w.obstacle.get_ref()]))
                .collect();
            let n_points = points.len();
            let path_wraps = b
                .path_wrap
                .iter()
                .map(|w| PathWrap {
                    object: wrap_object_index[w.object.get_ref()],
                    first: w.first.as_ref().map_or(0, |f| *f.get_ref()),
                    last: w.last.as_ref().map_or(n_points - 1, |l| *l.get_ref()),
                    method: w.method,
                })
                .collect();
            let mut params = MuscleParams::new(
                b.f0.get_ref().value(),
                b.optimal_fibre_length.get_ref().value(),
                b.tendon_slack_length.get_ref().value(),
                b.pennation_deg.get_ref().value().to_radians(),
            );
            if let Some(t) = &b.thelen {
                params.v_max_factor = t.max_contraction_velocity;
            }
            if let Some(m) = &b.millard {
                params.v_max_factor = m.max_contraction_velocity;
            }
            if let Some(d) = &b.degroote {
                params.v_max_factor = d.max_contraction_velocity;
            }
            bundles.push(BundleSpec {
                name: b.name.get_ref().clone(),
                params,
                path_wraps,
                thelen: b.thelen,
                millard: b.millard.map(|m| (m, MillardCurves::new(&m))),
                degroote: b.degroote,
                opensim_muscle: b.opensim_muscle.as_ref().map(|c| c.get_ref().clone()),
                controls: b.control_bounds(),
                volume: b.volume.get_ref().value(),
                pcsa: b.pcsa.get_ref().value(),
                points,
                wraps,
            });
        }
    }
    Ok(bundles)
}

/// A path point of the model file on the skeleton.
pub(crate) fn point_spec(
    p: &PathPointSpec,
    skeleton: &Skeleton,
    user: impl Fn() -> String,
) -> Result<PointSpec, KinematicsError> {
    let body = skeleton.resolve_body(p.body.get_ref())?;
    let coordinate = |name: &toml::Spanned<String>| {
        skeleton.coordinate_index(name.get_ref()).ok_or_else(|| {
            KinematicsError::UnknownCoordinate {
                user: user(),
                coordinate: name.get_ref().clone(),
            }
        })
    };
    Ok(match (&p.position, &p.moving, &p.active) {
        (_, Some(m), _) => PointSpec::Moving {
            body,
            coordinate: coordinate(&m.coordinate)?,
            functions: Box::new([m.x.clone(), m.y.clone(), m.z.clone()]),
            clamp: m.clamp,
        },
        (Some(x), None, Some(a)) => PointSpec::Conditional {
            body,
            local: x.value(),
            coordinate: coordinate(&a.coordinate)?,
            range: a.range,
        },
        (x, None, None) => PointSpec::Fixed {
            body,
            local: x.as_ref().map_or([0.0; 3], |x| x.value()),
        },
        (None, None, Some(_)) => unreachable!("validate_model: a point has a position"),
    })
}

/// The first reaction column of each body's joint (a spherical joint has
/// 3, a hinge 5, a weld 6), and the column after the last.
fn reaction_starts(skeleton: &Skeleton, general: &[bool]) -> (Vec<usize>, usize) {
    let mut reaction_start = Vec::new();
    let mut reactions = 0;
    for (sb, &g) in skeleton.bodies().iter().zip(general) {
        reaction_start.push(reactions);
        reactions += reaction_components(&sb.joint, g).len();
    }
    (reaction_start, reactions)
}

/// Per skeleton body, whether its joint's reactions are the general set
/// (the whole wrench, and one generalized-force row per free coordinate)
/// rather than the classic reduced one (a spherical joint's three forces,
/// a hinge's three forces and two couples, a weld's six): every joint but
/// a hinge, spherical joint or weld in joint frames aligned with its
/// bodies, and those too when a coordinate of theirs is locked, coupled or
/// moves a path point (what acts on a coordinate needs its row).
fn general_joints(skeleton: &Skeleton, bundles: &[BundleSpec], actuated: &[usize]) -> Vec<bool> {
    let info = skeleton.coordinate_info();
    let mut needs_row = vec![false; skeleton.n_q()];
    for &c in actuated {
        needs_row[c] = true;
    }
    for (c, i) in info.iter().enumerate() {
        needs_row[c] |= i.locked;
    }
    for c in skeleton.couplers() {
        needs_row[c.dependent] = true;
        needs_row[c.independent] = true;
    }
    for b in bundles {
        for p in &b.points {
            if let PointSpec::Moving { coordinate, .. } = p {
                needs_row[*coordinate] = true;
            }
        }
    }
    skeleton
        .bodies()
        .iter()
        .map(|sb| {
            let j = &sb.joint;
            let classic = matches!(
                j.motion,
                JointMotion::Hinge { .. } | JointMotion::Spherical { .. } | JointMotion::Weld
            ) && j.frames.is_none();
            !classic || j.coordinates.clone().any(|c| needs_row[c])
        })
        .collect()
}

/// A joint's reaction components, in column order: the classic reduced
/// sets, or, for every other joint, the whole wrench the parent applies
/// to the child at the child's joint-frame origin, in ground axes
/// (OpenSim's JointReaction `_on_<child>_in_ground_fx … _mz`).
fn reaction_components(j: &SkeletonJoint, general: bool) -> &'static [&'static str] {
    const SPHERICAL: &[&str] = &["in_ground_fx", "in_ground_fy", "in_ground_fz"];
    const HINGE: &[&str] = &[
        "in_ground_fx",
        "in_ground_fy",
        "in_ground_fz",
        "m_perp1",
        "m_perp2",
    ];
    const WRENCH: &[&str] = &[
        "in_ground_fx",
        "in_ground_fy",
        "in_ground_fz",
        "in_ground_mx",
        "in_ground_my",
        "in_ground_mz",
    ];
    if general {
        return WRENCH;
    }
    match j.motion.kind() {
        JointKind::Spherical => SPHERICAL,
        JointKind::Hinge => HINGE,
        _ => WRENCH,
    }
}

/// The generalized-force rows of the general joints: per body (skeleton
/// index) whose joint is not classic, each of its coordinates that is not
/// locked, in coordinate order: `(body, coordinate)`. Row `6 n_bodies + r`
/// of the equations is `H_jᵀ W_J = τ_j`: the joint's wrench does work
/// only through its actuation on coordinate `j` (reserves, a moving path
/// point's generalized force, couplers' constraint forces).
fn generalized_rows(skeleton: &Skeleton, general: &[bool]) -> Vec<(usize, usize)> {
    let info = skeleton.coordinate_info();
    let mut rows = Vec::new();
    for (i, sb) in skeleton.bodies().iter().enumerate() {
        if !general[i] {
            continue;
        }
        rows.extend(
            sb.joint
                .coordinates
                .clone()
                .filter(|&c| !info[c].locked)
                .map(|c| (i, c)),
        );
    }
    rows
}

/// The coordinates of the model's `CoordinateActuator`s (each needs its
/// generalized-force row).
fn actuated_coordinates(
    model: &ModelFile,
    skeleton: &Skeleton,
) -> Result<Vec<usize>, KinematicsError> {
    model
        .actuator
        .iter()
        .filter(|a| *a.kind.get_ref() == ActuatorKind::Coordinate)
        .map(|a| {
            let name = a.coordinate.as_ref().map_or("", |c| c.get_ref().as_str());
            skeleton
                .coordinate_index(name)
                .ok_or_else(|| KinematicsError::UnknownCoordinate {
                    user: format!("actuator `{}`", a.name.get_ref()),
                    coordinate: name.to_string(),
                })
        })
        .collect()
}

/// The model's actuators as columns: a `CoordinateActuator` a generalized
/// force in its coordinate's row (of `rows`, every actuated coordinate has
/// one), a `TorqueActuator` a couple, a `PointActuator` a point force.
fn actuator_columns(
    model: &ModelFile,
    skeleton: &Skeleton,
    rows: &[(usize, usize)],
) -> Result<Vec<ActuatorColumn>, KinematicsError> {
    let mut out = Vec::new();
    for a in &model.actuator {
        let body = |s: &Option<toml::Spanned<String>>, default: &str| {
            let name = s.as_ref().map_or(default, |b| b.get_ref().as_str());
            skeleton
                .resolve_body(name)
                .map_err(|_| KinematicsError::UnknownBody {
                    joint: format!("actuator `{}`", a.name.get_ref()),
                    body: name.to_string(),
                })
        };
        let f = a.optimal_force();
        let actuation = match a.kind.get_ref() {
            ActuatorKind::Coordinate => {
                let name = a.coordinate.as_ref().map_or("", |c| c.get_ref().as_str());
                let c = skeleton
                    .coordinate_index(name)
                    .expect("checked by actuated_coordinates");
                match rows.iter().position(|&(_, rc)| rc == c) {
                    Some(row) => Actuation::Row(row),
                    None if skeleton.coordinate_info()[c].locked => Actuation::Locked,
                    None => unreachable!("an unlocked actuated coordinate has a row"),
                }
            }
            ActuatorKind::Torque => {
                let body_a = body(&a.body_a, "ground")?;
                let axis = a.axis.as_ref().map_or([0.0, 0.0, 1.0], |v| *v.get_ref());
                Actuation::Couple {
                    body_a,
                    body_b: body(&a.body_b, "ground")?,
                    axis: scale(f, unit(axis)),
                    frame: if a.torque_is_global.unwrap_or(true) {
                        None
                    } else {
                        body_a
                    },
                }
            }
            ActuatorKind::Point => {
                let name = a.body.as_ref().map_or("ground", |b| b.get_ref().as_str());
                let Some(b) = body(&a.body, "ground")? else {
                    return Err(KinematicsError::UnknownBody {
                        joint: format!("actuator `{}`", a.name.get_ref()),
                        body: format!("{name} (a point actuator on the ground moves nothing)"),
                    });
                };
                let d = a
                    .direction
                    .as_ref()
                    .map_or([1.0, 0.0, 0.0], |v| *v.get_ref());
                Actuation::Point {
                    body: b,
                    point: a.point.as_ref().map_or([0.0; 3], |v| *v.get_ref()),
                    point_is_global: a.point_is_global.unwrap_or(false),
                    direction: scale(f, unit(d)),
                    force_is_global: a.force_is_global.unwrap_or(false),
                }
            }
        };
        out.push(ActuatorColumn {
            name: a.name.get_ref().clone(),
            actuation,
            optimal_force: f,
            bounds: a.control_bounds(),
        });
    }
    Ok(out)
}

/// The model's point constraints, then its weld constraints.
fn constraint_specs(
    model: &ModelFile,
    skeleton: &Skeleton,
) -> Result<Vec<ConstraintSpec>, KinematicsError> {
    let spec = |name: &toml::Spanned<String>,
                bodies: [&toml::Spanned<String>; 2],
                points: [[f64; 3]; 2],
                orientations: [[f64; 3]; 2],
                weld: bool| {
        Ok(ConstraintSpec {
            name: name.get_ref().clone(),
            bodies: [
                skeleton.resolve_body(bodies[0].get_ref())?,
                skeleton.resolve_body(bodies[1].get_ref())?,
            ],
            points,
            rotations: orientations.map(xyz_body_rotation),
            weld,
        })
    };
    let points = model.point_constraint.iter().map(|c| {
        let at = [c.location_1.value(), c.location_2.value()];
        spec(&c.name, [&c.body_1, &c.body_2], at, [[0.0; 3]; 2], false)
    });
    let welds = model.weld_constraint.iter().map(|c| {
        let at = [c.location_1.value(), c.location_2.value()];
        let turned = [c.orientation_1.value(), c.orientation_2.value()];
        spec(&c.name, [&c.body_1, &c.body_2], at, turned, true)
    });
    points.chain(welds).collect()
}

/// The model's contacts (their bodies must move).
fn contact_specs(
    model: &ModelFile,
    skeleton: &Skeleton,
) -> Result<Vec<ContactSpec>, KinematicsError> {
    let mut contacts = Vec::new();
    for c in &model.contact {
        let moving = skeleton.resolve_body(c.body.get_ref())?.ok_or_else(|| {
            KinematicsError::UnknownBody {
                joint: c.name.get_ref().clone(),
                body: "ground (a contact's body must move)".into(),
            }
        })?;
        contacts.push(ContactSpec {
            name: c.name.get_ref().clone(),
            body: moving,
            ellipsoid_body: skeleton.resolve_body(c.ellipsoid_body.get_ref())?,
            centre: c.centre.value(),
            radii: c.radii.get_ref().value(),
            points: c.points.get_ref().iter().map(|p| p.value()).collect(),
        });
    }
    Ok(contacts)
}

/// The glenoid frame, on the body its joint moves.
fn glenoid_spec(
    model: &ModelFile,
    skeleton: &Skeleton,
) -> Result<Option<GlenoidFrameSpec>, KinematicsError> {
    Ok(match &model.glenoid {
        None => None,
        Some(g) => {
            let jn = g.joint.get_ref();
            let joint_body = skeleton
                .bodies()
                .iter()
                .position(|b| &b.joint.name == jn)
                .ok_or_else(|| KinematicsError::UnknownBody {
                    joint: jn.clone(),
                    body: "(the glenoid's joint)".into(),
                })?;
            let t = &g.thresholds;
            let elevation = match &g.elevation {
                None => None,
                Some(e) => Some((
                    skeleton.resolve_body(e.body.get_ref())?,
                    *e.down.get_ref(),
                    e.humerus_axis.as_ref().map(|a| *a.get_ref()),
                )),
            };
            Some(GlenoidFrameSpec {
                joint_body,
                parent: skeleton.bodies()[joint_body].joint.parent,
                distal: skeleton
                    .bodies()
                    .iter()
                    .position(|b| b.joint.parent == Some(joint_body)),
                normal: *g.normal.get_ref(),
                superior: *g.superior.get_ref(),
                anterior: *g.anterior.get_ref(),
                thresholds: [
                    t.anterior.value(),
                    t.posterior.value(),
                    t.superior.value(),
                    t.inferior.value(),
                ],
                elevation,
            })
        }
    })
}

impl Assembler {
    /// Prepares a parsed model (see [`crate::formats::model::parse_model`]).
    ///
    /// # Errors
    /// From [`Skeleton::new`] and the model's references (bodies,
    /// coordinates). Every joint kind, locked and coupled coordinates and
    /// moving path points are in the equations of motion.
    pub fn new(model: &ModelFile, curves: Curves) -> Result<Self, KinematicsError> {
        let skeleton = Skeleton::new(model)?;
        let (obstacles, obstacle_index) = obstacle_specs(model, &skeleton)?;
        let (wrap_objects, wrap_object_index) = wrap_object_specs(model, &skeleton)?;
        let bundles = bundle_specs(model, &skeleton, &obstacle_index, &wrap_object_index)?;
        let mut actuated = actuated_coordinates(model, &skeleton)?;
        let passive = coordinate_forces(model, &skeleton)?;
        actuated.extend(passive.iter().map(|(c, _)| *c));
        let path_forces = PathForces::new(model, &skeleton)?;
        let bushings = Bushings::new(model, &skeleton)?;
        actuated.extend(path_forces.moving_coordinates());
        let general = general_joints(&skeleton, &bundles, &actuated);
        let rows = generalized_rows(&skeleton, &general);
        let coordinate_forces = passive
            .into_iter()
            .map(|(c, law)| {
                let row = rows
                    .iter()
                    .position(|&(_, rc)| rc == c)
                    .expect("a coordinate with a passive force has a row");
                (row, c, law)
            })
            .collect();
        let actuators = actuator_columns(model, &skeleton, &rows)?;
        let (reaction_start, coupler_start) = reaction_starts(&skeleton, &general);
        let constraints = constraint_specs(model, &skeleton)?;
        let constraint_start = coupler_start + skeleton.couplers().len();
        let contact_start =
            constraint_start + constraints.iter().map(ConstraintSpec::len).sum::<usize>();
        let contacts = contact_specs(model, &skeleton)?;
        let reactions = contact_start + contacts.iter().map(|c| c.points.len()).sum::<usize>();
        let glenoid = glenoid_spec(model, &skeleton)?;
        Ok(Assembler {
            skeleton,
            gravity: model.model.gravity.value(),
            curves,
            bundles,
            obstacles,
            contacts,
            glenoid,
            reserves: Vec::new(),
            actuators,
            wrap_objects,
            force_model: ForceModel::Hill,
            tendon: Tendon::Rigid,
            general,
            rows,
            coupler_start,
            constraints,
            constraint_start,
            loads: None,
            coordinate_forces,
            path_forces,
            bushings,
            reaction_start,
            contact_start,
            reactions,
        })
    }

    /// Puts `loads` (bound to this assembler's [`Assembler::skeleton`]) on
    /// the right-hand side of the bodies' Newton–Euler rows: each force
    /// and torque at the time [`Assembler::frame_at`] is given, moved to
    /// the body's COM.
    pub fn with_external_loads(mut self, loads: AppliedLoads) -> Self {
        self.loads = Some(loads);
        self
    }

    /// Uses `model` for the bundles' forces (default [`ForceModel::Hill`]).
    pub fn with_force_model(mut self, model: ForceModel) -> Self {
        self.force_model = model;
        self
    }

    /// Uses `tendon` for the bundles whose tendon is compliant (default
    /// [`Tendon::Rigid`]).
    pub fn with_tendon(mut self, tendon: Tendon) -> Self {
        self.tendon = tendon;
        self
    }

    /// Adds reserve actuators, one per rotational degree of freedom of each
    /// classic joint (three about the parent frame's axes for a spherical
    /// joint, one about the axis of a hinge) and one per free coordinate of
    /// every other joint (a generalized force, N·m or N, as OpenSim's
    /// CoordinateActuator), each `strength` at full activation in either
    /// direction: two columns after the muscles, named
    /// `reserve_<joint>_<x|y|z|axis|coordinate>_pos` / `_neg`, with
    /// [`RESERVE_VOLUME`] and [`RESERVE_WEIGHT`] in the criterion.
    pub fn with_reserves(mut self, strength: f64) -> Self {
        self.reserves.clear();
        let names = self.skeleton.coordinate_names();
        for (i, b) in self.skeleton.bodies().iter().enumerate() {
            if self.general[i] {
                for (r, &(body, c)) in self.rows.iter().enumerate() {
                    if body == i {
                        self.reserves.push(ReserveSpec {
                            name: format!("reserve_{}_{}", b.joint.name, names[c]),
                            body: i,
                            parent: b.joint.parent,
                            axis: [0.0; 3],
                            row: Some(r),
                            strength,
                        });
                    }
                }
                continue;
            }
            let axes: Vec<(&str, [f64; 3])> = match &b.joint.motion {
                JointMotion::Spherical { .. } => vec![
                    ("x", [1.0, 0.0, 0.0]),
                    ("y", [0.0, 1.0, 0.0]),
                    ("z", [0.0, 0.0, 1.0]),
                ],
                JointMotion::Hinge { axis } => vec![("axis", *axis)],
                _ => Vec::new(),
            };
            for (tag, axis) in axes {
                self.reserves.push(ReserveSpec {
                    name: format!("reserve_{}_{tag}", b.joint.name),
                    body: i,
                    parent: b.joint.parent,
                    axis,
                    row: None,
                    strength,
                });
            }
        }
        self
    }

    /// The skeleton (coordinate names and order).
    pub fn skeleton(&self) -> &Skeleton {
        &self.skeleton
    }

    /// Problem sizes for the core.
    pub fn dims(&self) -> wmido_core::MuscleDims {
        wmido_core::MuscleDims {
            reactions: self.reactions,
            bundles: self.bundles.len() + self.actuators.len() + 2 * self.reserves.len(),
            equations: 6 * self.skeleton.n_bodies() + self.rows.len(),
            nonnegative: self.reactions - self.contact_start,
        }
    }

    /// Bundle names, volumes (m³) and PCSAs (m²), in column order (the
    /// reserve actuators' columns last, with PCSA 1).
    pub fn bundles(&self) -> Vec<(String, f64, f64)> {
        let reserves = self.reserves.iter().flat_map(|r| {
            ["pos", "neg"].map(|sign| (format!("{}_{sign}", r.name), RESERVE_VOLUME, 1.0))
        });
        let actuators = self
            .actuators
            .iter()
            .map(|a| (a.name.clone(), ACTUATOR_VOLUME, 1.0));
        self.bundles
            .iter()
            .map(|b| (b.name.clone(), b.volume, b.pcsa))
            .chain(actuators)
            .chain(reserves)
            .collect()
    }

    /// Activation bounds of every bundle column, in the order of
    /// [`Assembler::bundles`]: `(lower, upper)`, dimensionless; the
    /// muscles' `min_control`/`max_control` (0 and 1 by default), the
    /// actuators' (`±∞` by default), `[0, 1]` for each reserve column.
    pub fn activation_bounds(&self) -> (Vec<f64>, Vec<f64>) {
        let reserves = (0..self.reserve_columns()).map(|_| (0.0, 1.0));
        self.bundles
            .iter()
            .map(|b| b.controls)
            .chain(self.actuators.iter().map(|a| a.bounds))
            .chain(reserves)
            .unzip()
    }

    /// The `[[actuator]]` columns among the bundle columns (after the
    /// muscles', before the reserves').
    pub fn actuator_columns(&self) -> std::ops::Range<usize> {
        self.bundles.len()..self.bundles.len() + self.actuators.len()
    }

    /// Number of reserve-actuator columns (the last columns of the bundles).
    pub fn reserve_columns(&self) -> usize {
        2 * self.reserves.len()
    }

    /// First reaction component of the joint of skeleton body `i`.
    pub fn reaction_start(&self, i: usize) -> usize {
        self.reaction_start[i]
    }

    /// A name for every component of `λ`, in column order, after OpenSim's
    /// JointReaction (`<joint>_on_<child>_in_<frame>_<component>`): a
    /// joint's three forces on its child at the joint centre along the
    /// ground axes (`_in_ground_fx`, `_fy`, `_fz`); a weld's three couples
    /// about the ground axes (`_in_ground_mx`, `_my`, `_mz`); a hinge's two
    /// couples about the ground-frame directions perpendicular to its axis
    /// (`_m_perp1`, `_m_perp2`: the axis's two perpendiculars, in that
    /// order, as the equations of motion use them); any other joint's
    /// whole wrench on its child at the child's joint-frame origin
    /// (`_in_ground_fx … _mz`); then each coupler's constraint force, the
    /// generalized force it applies to its dependent coordinate
    /// (`coupler_<dependent>_generalized_force`, N·m or N); then each
    /// point constraint's force on its second body along the ground axes
    /// (`<constraint>_on_<body_2>_in_ground_fx … _fz`, N), each weld
    /// constraint's force and couple on its second body
    /// (`<constraint>_on_<body_2>_in_ground_fx … _mz`, N and N·m); then each
    /// contact point's normal force (`<contact>_point<j>_normal`, N, >= 0).
    pub fn reaction_labels(&self) -> Vec<String> {
        let mut labels = Vec::with_capacity(self.reactions);
        for (i, b) in self.skeleton.bodies().iter().enumerate() {
            let components = reaction_components(&b.joint, self.general[i]);
            labels.extend(
                components
                    .iter()
                    .map(|c| format!("{}_on_{}_{c}", b.joint.name, b.name)),
            );
        }
        let names = self.skeleton.coordinate_names();
        labels.extend(
            self.skeleton
                .couplers()
                .iter()
                .map(|c| format!("coupler_{}_generalized_force", names[c.dependent])),
        );
        const WRENCH: [&str; 6] = ["fx", "fy", "fz", "mx", "my", "mz"];
        for c in &self.constraints {
            let body = c.bodies[1].map_or("ground", |i| &self.skeleton.bodies()[i].name);
            labels.extend(
                WRENCH[..c.len()]
                    .iter()
                    .map(|k| format!("{}_on_{body}_in_ground_{k}", c.name)),
            );
        }
        for c in &self.contacts {
            labels.extend((0..c.points.len()).map(|j| format!("{}_point{j}_normal", c.name)));
        }
        labels
    }

    /// The point and weld constraints' velocity errors at the bodies'
    /// `states` (ground axes): per point constraint the velocity of its
    /// second point less that of its first (3, m/s), per weld that of its
    /// frame origins then the angular velocity of its second body less the
    /// first's (6, m/s and rad/s), in [`Assembler::reaction_labels`]'
    /// order; the first body's velocity is that of its material point at
    /// the second point (Simbody's `Ball` and `Weld`: unchanged by a rigid
    /// motion of both bodies also when the constraint does not hold). At the state of a unit speed `u = e_k` they are column `k` of
    /// the constraints' velocity Jacobian (Simbody's `Ball` and `Weld`).
    pub fn constraint_rates(&self, states: &[BodyState]) -> Vec<f64> {
        let mut out = Vec::new();
        for c in &self.constraints {
            let state = |side: usize| c.bodies[side].map_or(BodyState::GROUND, |i| states[i]);
            let (s1, s2) = (state(0), state(1));
            let p2 = s2.to_ground(c.points[1]);
            out.extend(sub(s2.velocity_of(p2), s1.velocity_of(p2)));
            if c.weld {
                out.extend(sub(s2.omega, s1.omega));
            }
        }
        out
    }

    /// The point and weld constraints' names, in their columns' order.
    pub fn constraint_names(&self) -> impl Iterator<Item = &str> {
        self.constraints.iter().map(|c| c.name.as_str())
    }

    /// How far coordinates `q` are from each point or weld constraint:
    /// `(name, distance of its points (m), angle between its frames (rad,
    /// 0 for a point constraint))` ([`AssembledFrame::constraint_gaps`]
    /// gives the same for an assembled frame).
    ///
    /// # Errors
    /// As [`Skeleton::state`].
    pub fn constraint_gaps(&self, q: &[f64]) -> Result<Vec<(String, f64, f64)>, KinematicsError> {
        if self.constraints.is_empty() {
            return Ok(Vec::new());
        }
        let zero = vec![0.0; q.len()];
        let states = self.skeleton.state(q, &zero, &zero)?;
        Ok(self
            .constraint_names()
            .zip(self.gaps(&states))
            .map(|(n, [d, angle])| (n.to_string(), d, angle))
            .collect())
    }

    /// Per point or weld constraint, `[distance, angle]` at `states`.
    fn gaps(&self, states: &[BodyState]) -> Vec<[f64; 2]> {
        self.constraints
            .iter()
            .map(|c| {
                let state = |side: usize| c.bodies[side].map_or(BodyState::GROUND, |i| states[i]);
                let (s1, s2) = (state(0), state(1));
                let d = norm(sub(s2.to_ground(c.points[1]), s1.to_ground(c.points[0])));
                let r1 = mat_mul(&s1.rotation, &c.rotations[0]);
                let r2 = mat_mul(&s2.rotation, &c.rotations[1]);
                // the angle of R1ᵀ R2 from its trace
                let trace: f64 = (0..3)
                    .map(|k| (0..3).map(|i| r1[i][k] * r2[i][k]).sum::<f64>())
                    .sum();
                let angle = ((trace - 1.0) / 2.0).clamp(-1.0, 1.0).acos();
                [d, if c.weld { angle } else { 0.0 }]
            })
            .collect()
    }

    /// Indices in `λ` of the contact normal forces (must be `>= 0`).
    pub fn nonnegative(&self) -> Vec<usize> {
        (self.contact_start..self.reactions).collect()
    }

    /// The GH stability model for the core, when the model has a glenoid.
    pub fn gh_model(&self) -> Option<wmido_core::GhModel> {
        self.glenoid.as_ref().map(|g| {
            let s = self.reaction_start[g.joint_body];
            wmido_core::GhModel {
                index: [s, s + 1, s + 2],
                threshold: g.thresholds,
            }
        })
    }

    /// The bundle's path at one instant (ground frame), for checks.
    ///
    /// # Errors
    /// As [`crate::biomech::path::bundle_path`].
    pub fn bundle_path(
        &self,
        states: &[BodyState],
        q: &[f64],
        qd: &[f64],
        b: usize,
    ) -> Result<crate::biomech::path::BundlePath, PathError> {
        self.geometry(&self.bundles[b]).path(states, q, qd)
    }

    /// A bundle's path geometry on this model's wrap objects and obstacles.
    fn geometry<'a>(&'a self, spec: &'a BundleSpec) -> PathGeometry<'a> {
        PathGeometry {
            points: &spec.points,
            path_wraps: &spec.path_wraps,
            wraps: &spec.wraps,
            wrap_objects: &self.wrap_objects,
            obstacles: &self.obstacles,
        }
    }

    /// Assembles the equations at coordinates `q` (rad), rates `qd` and
    /// accelerations `qdd`; external loads, if any, at time 0 (see
    /// [`Assembler::frame_at`]).
    ///
    /// # Errors
    /// [`AssemblyError`] naming the stage and, for muscles, the bundle.
    pub fn frame(
        &self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
    ) -> Result<AssembledFrame, AssemblyError> {
        self.frame_at(0.0, q, qd, qdd)
    }

    /// [`Assembler::frame`] at `time` (s), the time the external loads are
    /// taken at.
    ///
    /// # Errors
    /// As [`Assembler::frame`].
    pub fn frame_at(
        &self,
        time: f64,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
    ) -> Result<AssembledFrame, AssemblyError> {
        let states = self
            .skeleton
            .state(q, qd, qdd)
            .map_err(AssemblyError::Kinematics)?;
        let dims = self.dims();
        let (m, nr, na) = (dims.equations, dims.reactions, dims.bundles);
        let mut eq = Equations {
            a: vec![0.0; m * (nr + na)],
            b: vec![0.0; m],
            n: nr + na,
            states: &states,
        };
        self.body_rows(&mut eq);
        let twists = self.joint_twists(q, &states)?;
        self.generalized_rows(&mut eq, &twists, q);
        // known generalized forces Q on a coordinate: H_jᵀ W − τ_act = Q
        let m0 = 6 * self.skeleton.n_bodies();
        for (row, c, law) in &self.coordinate_forces {
            eq.b[m0 + row] += law.value(q[*c], qd[*c]);
        }
        // ligaments, point springs and bushings: known loads, as the
        // external ones
        if !self.path_forces.is_empty() {
            let applied = self
                .path_forces
                .at(&states, q, qd)
                .map_err(AssemblyError::PathForce)?;
            eq.subtract_loads(&applied.loads);
            for &(c, value) in &applied.generalized {
                if let Some(r) = self.row_of(c) {
                    eq.b[m0 + r] += value;
                }
            }
        }
        if !self.bushings.is_empty() {
            let (loads, _) = self.bushings.at(&states).map_err(AssemblyError::Bushing)?;
            eq.subtract_loads(&loads);
        }
        if let Some(loads) = &self.loads {
            // applied: m (a − g) − F = reactions + muscles, likewise the
            // moments about the COM
            for l in loads.at(time, &states) {
                let mo = add(cross(sub(l.point, states[l.body].com), l.force), l.torque);
                for k in 0..3 {
                    eq.b[6 * l.body + k] -= l.force[k];
                    eq.b[6 * l.body + 3 + k] -= mo[k];
                }
            }
        }
        self.constraint_rows(&mut eq);
        self.contact_rows(&mut eq);
        let mut columns = BundleColumns {
            active_force: Vec::with_capacity(na),
            passive_force: Vec::with_capacity(na),
            lengths: Vec::with_capacity(na),
            speeds: Vec::with_capacity(na),
        };
        self.bundle_rows(&mut eq, q, qd, &mut columns)?;
        self.actuator_rows(&mut eq, &mut columns);
        self.reserve_rows(&mut eq, &mut columns);
        Ok(AssembledFrame {
            eom_mat: eq.a,
            eom_rhs: eq.b,
            active_force: columns.active_force,
            passive_force: columns.passive_force,
            lengths: columns.lengths,
            speeds: columns.speeds,
            glenoid: self.glenoid_axes(&states),
            elevation_deg: self.elevation_deg(&states),
            constraint_gaps: self.gaps(&states),
        })
    }

    /// Each body's Newton–Euler right-hand side (`m (a_com − g)`, `I α + ω ×
    /// I ω`) and its joint's reaction columns: three forces at the joint
    /// centre, and the couples the joint transmits (none for a spherical
    /// joint, two ⊥ a hinge's axis, three for a weld), equal and opposite
    /// on the parent.
    fn body_rows(&self, eq: &mut Equations<'_>) {
        let (states, n) = (eq.states, eq.n);
        let bodies = self.skeleton.bodies();
        for (i, sb) in bodies.iter().enumerate() {
            let st = &states[i];
            // right-hand side
            let acc = sub(st.com_acc, self.gravity);
            let inertia_w = |v: [f64; 3]| {
                // I v with I = R I_body Rᵀ, I_body = diag(inertia) plus
                // the products [Ixy, Ixz, Iyz] off the diagonal
                let local = mat_t_vec(&st.rotation, v);
                let mut iv = [
                    sb.inertia[0] * local[0],
                    sb.inertia[1] * local[1],
                    sb.inertia[2] * local[2],
                ];
                if sb.products != [0.0; 3] {
                    let [xy, xz, yz] = sb.products;
                    iv[0] += xy * local[1] + xz * local[2];
                    iv[1] += xy * local[0] + yz * local[2];
                    iv[2] += xz * local[0] + yz * local[1];
                }
                mat_vec(&st.rotation, iv)
            };
            let ia = inertia_w(st.alpha);
            let iw = inertia_w(st.omega);
            let gyro = cross(st.omega, iw);
            for k in 0..3 {
                eq.b[6 * i + k] = sb.mass * acc[k];
                eq.b[6 * i + 3 + k] = ia[k] + gyro[k];
            }
            // reactions of this body's joint
            let parent_state = sb.joint.parent.map_or(BodyState::GROUND, |p| states[p]);
            let c0 = self.reaction_start[i];
            let axes = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
            if self.general[i] {
                // the whole wrench at the child's joint-frame origin
                let centre = st.to_ground(sb.joint.child_location);
                for (k, e) in axes.iter().enumerate() {
                    eq.add_force(i, c0 + k, centre, *e);
                    if let Some(p) = sb.joint.parent {
                        eq.add_force(p, c0 + k, centre, scale(-1.0, *e));
                    }
                    for r in 0..3 {
                        eq.a[(6 * i + 3 + r) * n + c0 + 3 + k] += e[r];
                        if let Some(p) = sb.joint.parent {
                            eq.a[(6 * p + 3 + r) * n + c0 + 3 + k] -= e[r];
                        }
                    }
                }
                continue;
            }
            let centre = parent_state.to_ground(sb.joint.parent_location);
            for (k, e) in axes.iter().enumerate() {
                eq.add_force(i, c0 + k, centre, *e);
                if let Some(p) = sb.joint.parent {
                    eq.add_force(p, c0 + k, centre, scale(-1.0, *e));
                }
            }
            let moments: Vec<[f64; 3]> = match sb.joint.motion.kind() {
                JointKind::Spherical => Vec::new(),
                JointKind::Hinge => {
                    let axis = match sb.joint.motion {
                        crate::biomech::kinematics::JointMotion::Hinge { axis } => axis,
                        _ => [0.0, 0.0, 1.0],
                    };
                    perpendiculars(parent_state.direction_to_ground(axis)).to_vec()
                }
                _ => axes.to_vec(),
            };
            for (k, u) in moments.iter().enumerate() {
                let col = c0 + 3 + k;
                for r in 0..3 {
                    eq.a[(6 * i + 3 + r) * n + col] += u[r];
                    if let Some(p) = sb.joint.parent {
                        eq.a[(6 * p + 3 + r) * n + col] -= u[r];
                    }
                }
            }
        }
    }

    /// Point and weld constraint forces: per unit of each ground axis, a
    /// force on the second body at its point and the opposite on the first
    /// at the same place; a weld's couples likewise (the ground takes
    /// nothing).
    fn constraint_rows(&self, eq: &mut Equations<'_>) {
        let (states, n) = (eq.states, eq.n);
        let axes = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let mut col = self.constraint_start;
        for c in &self.constraints {
            // at the second point, on both bodies (Simbody's Ball and Weld:
            // the first body's share acts at its material point coincident
            // with the second point, which is its own point while the
            // constraint holds)
            let p = c.bodies[1]
                .map_or(BodyState::GROUND, |i| states[i])
                .to_ground(c.points[1]);
            for (side, sign) in [(1, 1.0), (0, -1.0)] {
                let Some(i) = c.bodies[side] else { continue };
                for (k, e) in axes.iter().enumerate() {
                    eq.add_force(i, col + k, p, scale(sign, *e));
                    if c.weld {
                        for r in 0..3 {
                            eq.a[(6 * i + 3 + r) * n + col + 3 + k] += sign * e[r];
                        }
                    }
                }
            }
            col += c.len();
        }
    }

    /// Contact normal forces: on the body at the point, along the
    /// ellipsoid's outward normal; the opposite on the ellipsoid's body.
    fn contact_rows(&self, eq: &mut Equations<'_>) {
        let states = eq.states;
        let mut col = self.contact_start;
        for c in &self.contacts {
            let eb = c.ellipsoid_body.map_or(BodyState::GROUND, |i| states[i]);
            for pt in &c.points {
                let p = states[c.body].to_ground(*pt);
                let local = sub(mat_t_vec(&eb.rotation, sub(p, eb.origin)), c.centre);
                let grad = [
                    local[0] / (c.radii[0] * c.radii[0]),
                    local[1] / (c.radii[1] * c.radii[1]),
                    local[2] / (c.radii[2] * c.radii[2]),
                ];
                let nrm = unit(mat_vec(&eb.rotation, grad));
                eq.add_force(c.body, col, p, nrm);
                if let Some(e) = c.ellipsoid_body {
                    eq.add_force(e, col, p, scale(-1.0, nrm));
                }
                col += 1;
            }
        }
    }

    /// The glenoid's normal and rim directions in the ground frame.
    fn glenoid_axes(&self, states: &[BodyState]) -> Option<wmido_core::Glenoid> {
        self.glenoid.as_ref().map(|g| {
            let ps = g.parent.map_or(BodyState::GROUND, |i| states[i]);
            let n = unit(ps.direction_to_ground(g.normal));
            let s0 = ps.direction_to_ground(g.superior);
            let s = unit(sub(
                s0,
                scale(n[0] * s0[0] + n[1] * s0[1] + n[2] * s0[2], n),
            ));
            let a0 = ps.direction_to_ground(g.anterior);
            let dn = n[0] * a0[0] + n[1] * a0[1] + n[2] * a0[2];
            let ds = s[0] * a0[0] + s[1] * a0[1] + s[2] * a0[2];
            let an = unit(sub(sub(a0, scale(dn, n)), scale(ds, s)));
            wmido_core::Glenoid {
                normal: n,
                directions: [an, scale(-1.0, an), s, scale(-1.0, s)],
            }
        })
    }

    /// Humeral elevation, deg: the angle between the humerus (GH centre to
    /// elbow) and gravity, when the glenoid names a distal body; with
    /// `[glenoid.elevation]`, between its humerus axis and its reference
    /// body's downward axis.
    fn elevation_deg(&self, states: &[BodyState]) -> Option<f64> {
        let bodies = self.skeleton.bodies();
        self.glenoid.as_ref().and_then(|g| {
            if let Some((body, down, axis)) = g.elevation {
                let down = body
                    .map_or(BodyState::GROUND, |i| states[i])
                    .direction_to_ground(down);
                let hb = &bodies[g.joint_body];
                let v = match axis {
                    Some(a) => states[g.joint_body].direction_to_ground(a),
                    None => {
                        let db = &bodies[g.distal?];
                        sub(
                            states[g.joint_body].to_ground(db.joint.parent_location),
                            states[g.joint_body].to_ground(hb.joint.child_location),
                        )
                    }
                };
                let c = dot(v, down) / (norm(v) * norm(down));
                return c
                    .is_finite()
                    .then(|| c.clamp(-1.0, 1.0).acos().to_degrees());
            }
            let d = g.distal?;
            let gn = norm(self.gravity);
            let (hb, db) = (&bodies[g.joint_body], &bodies[d]);
            let gh = states[g.joint_body].to_ground(hb.joint.child_location);
            let elbow = states[g.joint_body].to_ground(db.joint.parent_location);
            let v = sub(elbow, gh);
            let c = dot(v, self.gravity) / (norm(v) * gn);
            (gn > 0.0 && c.is_finite()).then(|| c.clamp(-1.0, 1.0).acos().to_degrees())
        })
    }

    /// Per generalized-force row `(body, coordinate)`, the joint's twist at
    /// unit speed of the coordinate: the child's motion relative to the
    /// parent, `[v; ω]` (m/s, rad/s per unit speed), `v` of the child's
    /// point at its joint-frame origin: the column of `H` for the
    /// coordinate (only the joint's own coordinates move the child
    /// relative to the parent).
    fn joint_twists(
        &self,
        q: &[f64],
        states: &[BodyState],
    ) -> Result<Vec<[f64; 6]>, AssemblyError> {
        let n_q = self.skeleton.n_q();
        let zero = vec![0.0; n_q];
        let mut unit = zero.clone();
        let bodies = self.skeleton.bodies();
        let mut twists = Vec::with_capacity(self.rows.len());
        for &(i, c) in &self.rows {
            unit[c] = 1.0;
            let moving = self
                .skeleton
                .state(q, &unit, &zero)
                .map_err(AssemblyError::Kinematics)?;
            unit[c] = 0.0;
            let x = states[i].to_ground(bodies[i].joint.child_location);
            let (child, parent) = (
                &moving[i],
                bodies[i]
                    .joint
                    .parent
                    .map_or(BodyState::GROUND, |p| moving[p]),
            );
            let v = sub(child.velocity_of(x), parent.velocity_of(x));
            let w = sub(child.omega, parent.omega);
            twists.push([v[0], v[1], v[2], w[0], w[1], w[2]]);
        }
        Ok(twists)
    }

    /// The generalized-force rows (row `6 n_bodies + r`): `H_jᵀ W_J`, the
    /// power of joint `J`'s wrench at unit speed of coordinate `j`, equals
    /// the generalized force of what acts on `j` besides the joint: the
    /// couplers' constraint forces here (`μ` on the dependent coordinate,
    /// `−s f'(x) μ` on the independent one), reserves and moving path
    /// points in their own rows.
    fn generalized_rows(&self, eq: &mut Equations<'_>, twists: &[[f64; 6]], q: &[f64]) {
        let (n, m0) = (eq.n, 6 * self.skeleton.n_bodies());
        for (r, (&(i, _), h)) in self.rows.iter().zip(twists).enumerate() {
            let c0 = self.reaction_start[i];
            for k in 0..6 {
                eq.a[(m0 + r) * n + c0 + k] = h[k];
            }
        }
        for (ci, c) in self.skeleton.couplers().iter().enumerate() {
            let col = self.coupler_start + ci;
            let slope = c.scale * c.function.eval(q[c.independent])[1];
            for (coordinate, g) in [(c.dependent, 1.0), (c.independent, -slope)] {
                if let Some(r) = self.row_of(coordinate) {
                    // H_jᵀ W − τ_j = 0 with τ_j the coupler's share
                    eq.a[(m0 + r) * n + col] -= g;
                }
            }
        }
    }

    /// The generalized-force row of coordinate `c`, if it has one.
    fn row_of(&self, c: usize) -> Option<usize> {
        self.rows.iter().position(|&(_, rc)| rc == c)
    }

    /// Each bundle's column, `F_active` along its path's point forces, and
    /// its passive force's wrench subtracted from `b`.
    fn bundle_rows(
        &self,
        eq: &mut Equations<'_>,
        q: &[f64],
        qd: &[f64],
        out: &mut BundleColumns,
    ) -> Result<(), AssemblyError> {
        let (states, nr, n) = (eq.states, self.reactions, eq.n);
        let m0 = 6 * self.skeleton.n_bodies();
        for (bi, spec) in self.bundles.iter().enumerate() {
            if spec.opensim_muscle.is_some() && self.force_model != ForceModel::Ideal {
                return Err(AssemblyError::Unsupported {
                    what: format!(
                        "bundle `{}`: the {} class's force–length–velocity curves (only Thelen2003Muscle's, Millard2012EquilibriumMuscle's and DeGrooteFregly2016Muscle's are modelled; the ideal force model, F = a·F0, needs none)",
                        spec.name,
                        spec.opensim_muscle.as_deref().unwrap_or("?")
                    ),
                });
            }
            let path =
                self.bundle_path(states, q, qd, bi)
                    .map_err(|error| AssemblyError::Path {
                        bundle: spec.name.clone(),
                        error,
                    })?;
            let hf = self.bundle_factors(spec, path.length, path.speed)?;
            let col = nr + bi;
            for pf in &path.forces {
                if pf.body == 0 {
                    continue;
                }
                let i = pf.body - 1;
                eq.add_force(i, col, pf.point, scale(hf.active, pf.direction));
                // the passive force is known: subtract its wrench from b
                let f = scale(hf.passive, pf.direction);
                let mo = cross(sub(pf.point, states[i].com), f);
                for k in 0..3 {
                    eq.b[6 * i + k] -= f[k];
                    eq.b[6 * i + 3 + k] -= mo[k];
                }
            }
            // a moving point's motion on its body: the generalized force
            // T d·R f'(q) on its coordinate (OpenSim's getdPointdQ), in the
            // coordinate's row (a locked coordinate has none: its lock
            // takes it)
            for (c, g) in self.geometry(spec).moving_point_terms(&path, states, q, qd) {
                if let Some(r) = self.row_of(c) {
                    eq.a[(m0 + r) * n + col] -= hf.active * g;
                    eq.b[m0 + r] += hf.passive * g;
                }
            }
            out.push(hf.active, hf.passive, path.length, path.speed);
        }
        Ok(())
    }

    /// A bundle's active and passive force per unit activation under the
    /// force model at path length `l_mt` (m) and lengthening speed `v_mt`
    /// (m/s): a Millard bundle (see [`millard_factors`]) or a Hill bundle
    /// with a rigid tendon ([`Self::hill_factors`]).
    fn bundle_factors(
        &self,
        spec: &BundleSpec,
        l_mt: f64,
        v_mt: f64,
    ) -> Result<HillFactors, AssemblyError> {
        if let (Some((shape, curves)), false) =
            (&spec.millard, self.force_model == ForceModel::Ideal)
        {
            let models = (self.force_model, self.tendon);
            return millard_factors(spec, shape, curves, models, l_mt, v_mt).map_err(|error| {
                AssemblyError::Millard {
                    bundle: spec.name.clone(),
                    error,
                }
            });
        }
        if let (Some(shape), false) = (&spec.degroote, self.force_model == ForceModel::Ideal) {
            let p = &spec.params;
            let hf = degroote::factors(
                shape,
                [p.f0, p.l_opt, p.l_tendon_slack, p.pennation_opt_rad],
                l_mt,
                v_mt,
                self.force_model == ForceModel::Physiological,
            );
            return if hf.active.is_finite() && hf.passive.is_finite() {
                Ok(hf)
            } else {
                Err(AssemblyError::Hill {
                    bundle: spec.name.clone(),
                    error: HillError::NonFiniteResult,
                })
            };
        }
        let hill_err = |error| AssemblyError::Hill {
            bundle: spec.name.clone(),
            error,
        };
        let fibre = rigid_tendon_state(&spec.params, l_mt, v_mt).map_err(hill_err)?;
        self.hill_factors(spec, &fibre).map_err(hill_err)
    }

    /// A bundle's active and passive force per unit activation under the
    /// force model.
    fn hill_factors(
        &self,
        spec: &BundleSpec,
        fibre: &FibreState,
    ) -> Result<HillFactors, HillError> {
        Ok(match self.force_model {
            ForceModel::Hill => factors(self.curves, &spec.params, fibre, 1.0)?,
            ForceModel::Ideal => HillFactors {
                active: spec.params.f0,
                passive: 0.0,
            },
            ForceModel::Physiological => {
                let t = spec.thelen.unwrap_or(ThelenShape {
                    kshape_active: crate::biomech::hill::THELEN_GAMMA,
                    af: crate::biomech::hill::THELEN_AF,
                    flen: crate::biomech::hill::THELEN_FLEN,
                    max_contraction_velocity: spec.params.v_max_factor,
                });
                let f_l = thelen_force_length(fibre.l_norm, t.kshape_active);
                let f_v = thelen_force_velocity_shaped(fibre.v_norm, 1.0, t.af, t.flen);
                HillFactors {
                    active: spec.params.f0 * f_l * f_v * fibre.cos_alpha,
                    passive: 0.0,
                }
            }
        })
    }

    /// The `[[actuator]]` columns, per unit control: a generalized force
    /// of `optimal_force` in its coordinate's row (`H_jᵀ W − τ = 0`, as the
    /// reserves'), a couple, or a point force.
    fn actuator_rows(&self, eq: &mut Equations<'_>, out: &mut BundleColumns) {
        let (states, n) = (eq.states, eq.n);
        let m0 = 6 * self.skeleton.n_bodies();
        for (ai, a) in self.actuators.iter().enumerate() {
            let col = self.reactions + self.bundles.len() + ai;
            match a.actuation {
                Actuation::Row(row) => eq.a[(m0 + row) * n + col] -= a.optimal_force,
                Actuation::Locked => {}
                Actuation::Couple {
                    body_a,
                    body_b,
                    axis,
                    frame,
                } => {
                    let t = frame.map_or(axis, |f| states[f].direction_to_ground(axis));
                    for (body, sign) in [(body_a, 1.0), (body_b, -1.0)] {
                        if let Some(b) = body {
                            for k in 0..3 {
                                eq.a[(6 * b + 3 + k) * n + col] += sign * t[k];
                            }
                        }
                    }
                }
                Actuation::Point {
                    body,
                    point,
                    point_is_global,
                    direction,
                    force_is_global,
                } => {
                    let s = &states[body];
                    let p = if point_is_global {
                        point
                    } else {
                        s.to_ground(point)
                    };
                    let f = if force_is_global {
                        direction
                    } else {
                        s.direction_to_ground(direction)
                    };
                    eq.add_force(body, col, p, f);
                }
            }
            out.push(a.optimal_force, 0.0, 0.0, 0.0);
        }
    }

    /// The reserve actuators' columns: per rotational degree of freedom,
    /// a couple of `strength` N·m each way.
    fn reserve_rows(&self, eq: &mut Equations<'_>, out: &mut BundleColumns) {
        let (states, n, nr) = (eq.states, eq.n, self.reactions);
        let m0 = 6 * self.skeleton.n_bodies();
        for (ri, r) in self.reserves.iter().enumerate() {
            if let Some(row) = r.row {
                // a generalized force on the coordinate: H_jᵀ W − τ = 0
                for (side, sign) in [1.0, -1.0].into_iter().enumerate() {
                    let col = nr + self.bundles.len() + self.actuators.len() + 2 * ri + side;
                    eq.a[(m0 + row) * n + col] -= sign * r.strength;
                    out.push(r.strength, 0.0, 0.0, 0.0);
                }
                continue;
            }
            let frame_rot = r.parent.map_or(BodyState::GROUND, |p| states[p]);
            let u = frame_rot.direction_to_ground(r.axis);
            for (side, sign) in [1.0, -1.0].into_iter().enumerate() {
                let col = nr + self.bundles.len() + self.actuators.len() + 2 * ri + side;
                // per unit activation: a couple of `strength` N·m
                let t = scale(sign * r.strength, u);
                for k in 0..3 {
                    eq.a[(6 * r.body + 3 + k) * n + col] += t[k];
                    if let Some(p) = r.parent {
                        eq.a[(6 * p + 3 + k) * n + col] -= t[k];
                    }
                }
                out.push(r.strength, 0.0, 0.0, 0.0);
            }
        }
    }
}
