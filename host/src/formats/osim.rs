//! OpenSim model import: the parts of an OpenSim 4.0 `.osim` file
//! (`<OpenSimDocument Version="40000">` and later) that inverse dynamics and
//! static optimization need, read into [`OsimModel`] and converted to a
//! [`ModelFile`] ([`to_model_file`]).
//!
//! Read: `Ground`; `Body` (mass, mass centre, inertia with its products,
//! `WrapObjectSet` with `WrapCylinder`, `WrapEllipsoid` and `WrapSphere`);
//! `WeldJoint`, `PinJoint`, `SliderJoint`, `UniversalJoint`, `GimbalJoint`,
//! `BallJoint`, `FreeJoint`, `PlanarJoint`, `ScapulothoracicJoint` and
//! `CustomJoint` (its `SpatialTransform`, one coordinate or none per axis,
//! any [`Function`] kind OpenSim writes that wmido reads) with their `PhysicalOffsetFrame`s
//! (translation and orientation); coordinates with their default value,
//! lock, range and clamp; enforced `CoordinateCouplerConstraint`s of one
//! independent coordinate, `PointConstraint`s and `WeldConstraint`s (their
//! sockets on bodies, the ground, their own or a joint's offset frames);
//! `Thelen2003Muscle` with its `GeometryPath`
//! (`PathPoint`s, `PathWrap`s with method and range) and Hill parameters;
//! `Millard2012EquilibriumMuscle` likewise, with its four curves'
//! properties and the settings that shape them ([`MillardShape`]),
//! `DeGrooteFregly2016Muscle` with its settings ([`DeGrooteShape`]); the
//! other muscle classes of [`MUSCLES`] for their paths; a muscle's
//! `min_control`/`max_control` (default 0 and 1; `min_control` 0.01 for
//! Millard and Thelen muscles, as OpenSim 4.6 constructs them) become its activation
//! bounds. `CoordinateActuator`, `TorqueActuator` and `PointActuator`
//! ([`OsimActuator`], optimal force and control bounds, default ±∞) become
//! `[[actuator]]` tables; an actuator file as OpenSim's `force_set_files`
//! is read by [`read_actuator_file`] and added by [`actuator_specs`].
//! `CoordinateLimitForce`, `SpringGeneralizedForce` and
//! `ExpressionBasedCoordinateForce` (its Lepton `expression` in `q` and
//! `qdot`, SI units, [`crate::formats::expression`]) become
//! `[[coordinate_force]]` tables, generalized forces known at each frame;
//! `Ligament` (its `GeometryPath` as a muscle's, `resting_length`,
//! `pcsa_force`, `force_length_curve`) `[[ligament]]`,
//! `PointToPointSpring` `[[point_spring]]` and `BushingForce` (its two
//! frames and four properties) `[[bushing]]`. A
//! force with `appliesForce` false, of any class, is listed in
//! [`OsimModel::ignored`].
//!
//! Anything else that could change the mechanics (another joint, force,
//! path-point or function type, another constraint, a prescribed
//! coordinate) is an error naming the element, its name and line: nothing
//! is dropped silently. Parts without mechanical effect on inverse methods
//! (display geometry, markers, controllers, probes) and constraints that
//! are not enforced are listed in [`OsimModel::ignored`].
//! [`parse_osim_skeleton`] reads the kinematic part and the passive forces
//! only (inverse dynamics counts them) and lists the other forces and
//! constraints there instead.
//!
//! Units are OpenSim's: SI, angles in radians.

use std::collections::BTreeMap;
use std::path::Path;

use roxmltree::{Document, Node};

use crate::formats::file_error::{parse_xml, read_text, FileError};
use crate::formats::function::Function;
pub use crate::formats::model::Quadrant;
use crate::formats::model::{
    ActiveRange, ActuatorKind, ActuatorSpec, Body, BushingSpec, CoordinateForceKind,
    CoordinateForceSpec, CoordinateSpec, CouplerSpec, CriterionKind, CriterionSpec, DeGrooteShape,
    Joint, JointKind, LigamentSpec, MillardActive, MillardFiber, MillardShape, MillardTendon,
    MillardVelocity, ModelFile, ModelHeader, MovingPoint, Muscle, Num, PathPointSpec, PathWrapSpec,
    PointConstraintSpec, PointSpringSpec, ScapulothoracicSpec, ThelenShape, TransformAxisSpec,
    WeldConstraintSpec, WrapMethod, WrapObject, WrapObjectKind,
};

/// The shape of a wrap object.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WrapShape {
    /// A cylinder along the object's z axis, centred on its origin.
    Cylinder {
        /// m.
        radius: f64,
        /// m.
        length: f64,
    },
    /// An ellipsoid with semi-axes along the object's axes.
    Ellipsoid {
        /// m.
        radii: [f64; 3],
    },
    /// A sphere.
    Sphere {
        /// m.
        radius: f64,
    },
}

/// A wrap object fixed to a body.
#[derive(Clone, Debug, PartialEq)]
pub struct OsimWrapObject {
    /// Its name.
    pub name: String,
    /// The body it is fixed to (a body name or `ground`).
    pub body: String,
    /// Shape and size.
    pub shape: WrapShape,
    /// Body-fixed x-y-z rotation of its frame in the body, rad.
    pub xyz_body_rotation: [f64; 3],
    /// Origin of its frame in the body frame, m.
    pub translation: [f64; 3],
    /// Side constraint, `None` for `all`.
    pub quadrant: Option<Quadrant>,
    /// Line in the file.
    pub line: usize,
}

/// A rigid body.
#[derive(Clone, Debug, PartialEq)]
pub struct OsimBody {
    /// Its name.
    pub name: String,
    /// kg.
    pub mass: f64,
    /// Mass centre in the body frame, m.
    pub mass_center: [f64; 3],
    /// `[Ixx Iyy Izz Ixy Ixz Iyz]` about the mass centre, body axes, kg·m².
    pub inertia: [f64; 6],
    /// Line in the file.
    pub line: usize,
}

/// A fixed frame on a body: `x_body = translation + R(orientation) x_frame`.
#[derive(Clone, Debug, PartialEq)]
pub struct OffsetFrame {
    /// The body (or `ground`).
    pub body: String,
    /// m, body frame.
    pub translation: [f64; 3],
    /// Body-fixed x-y-z rotation, rad.
    pub orientation: [f64; 3],
}

/// A rotation or translation of a `CustomJoint`'s spatial transform:
/// `value = function(q)` (rad or m) of its coordinate `q`, or
/// `function()` of none (a constant).
#[derive(Clone, Debug, PartialEq)]
pub struct TransformAxis {
    /// The axis in the joint's parent frame (unit after normalization).
    pub axis: [f64; 3],
    /// The driving coordinate (OpenSim allows one per axis in practice;
    /// several are refused).
    pub coordinate: Option<String>,
    /// The function (a `LinearFunction` 1 0 when the file gives none and a
    /// coordinate, `Constant` 0 when neither, as OpenSim fills them in).
    pub function: Function,
}

/// How a joint moves (Simbody's mobilizer, `opensim-mechanics.md` §1.3).
#[derive(Clone, Debug, PartialEq)]
pub enum OsimJointKind {
    /// No motion.
    Weld,
    /// One rotation about the joint frames' common z axis.
    Pin,
    /// One translation along the joint frames' common x axis.
    Slider,
    /// Body-fixed x then y rotations.
    Universal,
    /// Body-fixed x, y, z rotations.
    Gimbal,
    /// Body-fixed x, y, z angles; speeds the angular velocity in F.
    Ball,
    /// Ball's rotation, then the translation in F; speeds `(ω, v)` in F.
    Free,
    /// A rotation about z, then translations along x and y of F.
    Planar,
    /// Three rotations then three translations (`rotation1..3`,
    /// `translation1..3`).
    Custom(Box<[TransformAxis; 6]>),
    /// The scapula on an ellipsoid over the thorax (§2).
    Scapulothoracic {
        /// `thoracic_ellipsoid_radii_x_y_z`, m.
        radii: [f64; 3],
        /// `scapula_winging_axis_origin`, m.
        winging_origin: [f64; 2],
        /// `scapula_winging_axis_direction`, rad.
        winging_direction: f64,
    },
}

/// A joint's coordinate with what kinematics needs of it.
#[derive(Clone, Debug, PartialEq)]
pub struct OsimCoordinate {
    /// Its name.
    pub name: String,
    /// `default_value`, rad or m.
    pub default_value: f64,
    /// `locked`: held at its default.
    pub locked: bool,
    /// `range`, rad or m.
    pub range: [f64; 2],
    /// `clamped`.
    pub clamped: bool,
}

/// A `CoordinateCouplerConstraint`: `q_dependent = scale · f(q_independent)`.
#[derive(Clone, Debug, PartialEq)]
pub struct OsimCoupler {
    /// Its name.
    pub name: String,
    /// `dependent_coordinate_name`.
    pub dependent: String,
    /// `independent_coordinate_names` (one).
    pub independent: String,
    /// `coupled_coordinates_function`.
    pub function: Function,
    /// `scale_factor`.
    pub scale: f64,
    /// Line in the file.
    pub line: usize,
}

/// A `PointConstraint`: point `location_1` of body `body_1` coincides
/// with point `location_2` of body `body_2`. The locations are in the
/// sockets' base bodies, as OpenSim hands them to Simbody's `Ball` (a
/// socket naming an offset frame stands for its base body; its offset is
/// not applied).
#[derive(Clone, Debug, PartialEq)]
pub struct OsimPointConstraint {
    /// Its name.
    pub name: String,
    /// The first socket's base body (or `ground`).
    pub body_1: String,
    /// m, `body_1`'s frame.
    pub location_1: [f64; 3],
    /// The second socket's base body (or `ground`).
    pub body_2: String,
    /// m, `body_2`'s frame.
    pub location_2: [f64; 3],
    /// Line in the file.
    pub line: usize,
}

/// A `WeldConstraint`: its two frames (`socket_frame1`, `socket_frame2`)
/// coincide, each as its transform in its base body (OpenSim's
/// `findTransformInBaseFrame`).
#[derive(Clone, Debug, PartialEq)]
pub struct OsimWeldConstraint {
    /// Its name.
    pub name: String,
    /// Frame 1 in its base body.
    pub frame_1: OffsetFrame,
    /// Frame 2 in its base body.
    pub frame_2: OffsetFrame,
    /// Line in the file.
    pub line: usize,
}

/// A joint.
#[derive(Clone, Debug, PartialEq)]
pub struct OsimJoint {
    /// Its name.
    pub name: String,
    /// Its kind.
    pub kind: OsimJointKind,
    /// The parent frame.
    pub parent: OffsetFrame,
    /// The child frame.
    pub child: OffsetFrame,
    /// Its coordinates, in Simbody's mobility order (a `CustomJoint`'s in
    /// order of first use by its axes, as OpenSim reorders them).
    pub coordinates: Vec<OsimCoordinate>,
    /// Line in the file.
    pub line: usize,
}

/// A `PathWrap` of a muscle's path.
#[derive(Clone, Debug, PartialEq)]
pub struct OsimPathWrap {
    /// The wrap object's name.
    pub object: String,
    /// `hybrid`, `midpoint` or `axial`.
    pub method: String,
    /// 1-based first and last path point considered (`-1`: the ends).
    pub range: [i64; 2],
}

/// A point of a muscle's `GeometryPath`, on a body (or frame) by name.
#[derive(Clone, Debug, PartialEq)]
pub enum OsimPathPoint {
    /// A `PathPoint`: `location` (m) in the body.
    Fixed {
        /// The body.
        body: String,
        /// m, body frame.
        location: [f64; 3],
    },
    /// A `ConditionalPathPoint`: in the path while `coordinate` is in
    /// `range` (rad or m).
    Conditional {
        /// The body.
        body: String,
        /// m, body frame.
        location: [f64; 3],
        /// The coordinate.
        coordinate: String,
        /// Its least and largest value with the point in the path.
        range: [f64; 2],
    },
    /// A `MovingPathPoint`: its body-frame x, y, z are functions of one
    /// coordinate, evaluated at the coordinate clamped to its range.
    Moving {
        /// The body.
        body: String,
        /// The coordinate (the three sockets name the same one, as OpenSim
        /// 4 requires); `None`: the functions are evaluated at 0.
        coordinate: Option<String>,
        /// `x_location`, `y_location`, `z_location`.
        functions: Box<[Function; 3]>,
        /// The coordinate's `range`.
        clamp: [f64; 2],
    },
}

/// A muscle: any OpenSim muscle class with a `GeometryPath`; its Hill
/// parameters (`Thelen2003Muscle`'s shape factors, their defaults for the
/// other classes).
#[derive(Clone, Debug, PartialEq)]
pub struct OsimMuscle {
    /// Its name.
    pub name: String,
    /// Its class (`Thelen2003Muscle`, `Millard2012EquilibriumMuscle`, …).
    pub class: String,
    /// N.
    pub max_isometric_force: f64,
    /// m.
    pub optimal_fiber_length: f64,
    /// m.
    pub tendon_slack_length: f64,
    /// rad.
    pub pennation_angle_at_optimal: f64,
    /// Optimal fibre lengths per second.
    pub max_contraction_velocity: f64,
    /// Thelen's passive strain at one F0 (`FmaxMuscleStrain`).
    pub fmax_muscle_strain: f64,
    /// Thelen's passive shape factor (`KshapePassive`).
    pub kshape_passive: f64,
    /// Thelen's active force–length shape factor (`KshapeActive`).
    pub kshape_active: f64,
    /// Force–velocity shape factor (`Af`).
    pub af: f64,
    /// Largest normalized eccentric force (`Flen`).
    pub flen: f64,
    /// `Millard2012EquilibriumMuscle`'s curve properties and settings
    /// (the file's, OpenSim's defaults for what it leaves out); `None` for
    /// other classes.
    pub millard: Option<MillardShape>,
    /// `DeGrooteFregly2016Muscle`'s settings; `None` for other classes.
    pub degroote: Option<DeGrooteShape>,
    /// Activation bounds `[min_control, max_control]` (OpenSim's defaults
    /// for a muscle: 0 and 1; `min_control` 0.01 for Millard and Thelen
    /// muscles, their default `minimum_activation`).
    pub controls: [f64; 2],
    /// Path points in order.
    pub points: Vec<OsimPathPoint>,
    /// Path wraps in order.
    pub wraps: Vec<OsimPathWrap>,
    /// Line in the file.
    pub line: usize,
}

/// What an [`OsimActuator`] drives, with OpenSim's properties (bodies by
/// name; vectors as written, not normalized).
#[derive(Clone, Debug, PartialEq)]
pub enum OsimActuation {
    /// `CoordinateActuator`: a generalized force on `coordinate`.
    Coordinate {
        /// The coordinate's name.
        coordinate: String,
    },
    /// `TorqueActuator`: `+T` on `body_a`, `−T` on `body_b`.
    Torque {
        /// `bodyA`.
        body_a: String,
        /// `bodyB` (`ground` when empty, as OpenSim).
        body_b: String,
        /// `axis` (default `[0, 0, 1]`).
        axis: [f64; 3],
        /// `torque_is_global` (default true): axis in ground, else in
        /// `body_a`.
        torque_is_global: bool,
    },
    /// `PointActuator`: a force on `body` at `point`.
    Point {
        /// `body`.
        body: String,
        /// `point`, m (default origin).
        point: [f64; 3],
        /// `point_is_global` (default false).
        point_is_global: bool,
        /// `direction` (default `[1, 0, 0]`).
        direction: [f64; 3],
        /// `force_is_global` (default false).
        force_is_global: bool,
    },
}

/// An OpenSim actuator of a `ForceSet` (the model's or an actuator file's).
#[derive(Clone, Debug, PartialEq)]
pub struct OsimActuator {
    /// Its name.
    pub name: String,
    /// What it drives.
    pub actuation: OsimActuation,
    /// `optimal_force` (default 1), N·m or N per unit control.
    pub optimal_force: f64,
    /// `[min_control, max_control]` (default `[−∞, +∞]`).
    pub controls: [f64; 2],
    /// The file it was read from.
    pub file: String,
    /// Line in that file.
    pub line: usize,
}

/// The actuator classes read from a `ForceSet`.
const ACTUATORS: [&str; 3] = ["CoordinateActuator", "TorqueActuator", "PointActuator"];

/// An actuator of class [`ACTUATORS`] from its element `f`.
fn read_actuator(r: &Reader, f: Node) -> Result<OsimActuator, FileError> {
    let what = Reader::what(f);
    let name = r.name(f)?;
    let body = |tag: &str, default: Option<&str>| -> Result<String, FileError> {
        match r.child(f, tag).map(Reader::text) {
            Some(t) if !t.is_empty() => Ok(socket_name(t).to_string()),
            _ => default
                .map(str::to_string)
                .ok_or_else(|| r.err(f, format!("{what}/{tag}"), "missing body")),
        }
    };
    let actuation = match f.tag_name().name() {
        "CoordinateActuator" => OsimActuation::Coordinate {
            coordinate: match r.child(f, "coordinate").map(Reader::text) {
                Some(t) if !t.is_empty() => t.to_string(),
                _ => return Err(r.err(f, format!("{what}/coordinate"), "missing coordinate")),
            },
        },
        "TorqueActuator" => OsimActuation::Torque {
            body_a: body("bodyA", None)?,
            body_b: body("bodyB", Some("ground"))?,
            axis: r.fixed_or(f, "axis", [0.0, 0.0, 1.0])?,
            torque_is_global: flag_or(r, f, "torque_is_global", true)?,
        },
        _ => OsimActuation::Point {
            body: body("body", None)?,
            point: r.fixed_or(f, "point", [0.0; 3])?,
            point_is_global: flag_or(r, f, "point_is_global", false)?,
            direction: r.fixed_or(f, "direction", [1.0, 0.0, 0.0])?,
            force_is_global: flag_or(r, f, "force_is_global", false)?,
        },
    };
    let control = |tag: &str, default: f64| -> Result<f64, FileError> {
        match r.child(f, tag) {
            None => Ok(default),
            Some(n) => {
                let t = Reader::text(n);
                t.parse::<f64>()
                    .ok()
                    .filter(|v| !v.is_nan())
                    .ok_or_else(|| {
                        r.err(n, format!("{what}/{tag}"), format!("`{t}` is not a number"))
                    })
            }
        }
    };
    let a = OsimActuator {
        name,
        actuation,
        optimal_force: r.scalar_or(f, "optimal_force", 1.0)?,
        controls: [
            control("min_control", f64::NEG_INFINITY)?,
            control("max_control", f64::INFINITY)?,
        ],
        file: r.file.to_string(),
        line: r.line(f),
    };
    if !(a.optimal_force > 0.0) {
        return Err(r.err(f, format!("{what}/optimal_force"), "must be positive"));
    }
    let vector = match &a.actuation {
        OsimActuation::Coordinate { .. } => None,
        OsimActuation::Torque { axis, .. } => Some(("axis", axis)),
        OsimActuation::Point { direction, .. } => Some(("direction", direction)),
    };
    if let Some((tag, v)) = vector {
        if v.iter().all(|c| *c == 0.0) {
            return Err(r.err(f, format!("{what}/{tag}"), "must not be zero"));
        }
    }
    let [lo, hi] = a.controls;
    if lo > hi || lo == f64::INFINITY || hi == f64::NEG_INFINITY {
        return Err(r.err(
            f,
            format!("{what}/min_control"),
            format!("[min_control, max_control] = [{lo}, {hi}] must have min <= max"),
        ));
    }
    Ok(a)
}

/// The passive generalized-force classes read from a `ForceSet`.
const COORDINATE_FORCES: [&str; 3] = [
    "CoordinateLimitForce",
    "SpringGeneralizedForce",
    "ExpressionBasedCoordinateForce",
];

/// A force of class [`COORDINATE_FORCES`] from its element `f`, with
/// OpenSim's properties (and defaults) as a `[[coordinate_force]]`.
fn read_coordinate_force(r: &Reader, f: Node) -> Result<CoordinateForceSpec, FileError> {
    use CoordinateForceKind::{Expression, Limit, Spring};
    let what = Reader::what(f);
    let coordinate = match r.child(f, "coordinate").map(Reader::text) {
        Some(t) if !t.is_empty() => t.to_string(),
        _ => return Err(r.err(f, format!("{what}/coordinate"), "missing coordinate")),
    };
    let value = |tag: &str| -> Result<Option<f64>, FileError> {
        match r.child(f, tag) {
            None => Ok(None),
            Some(_) => r.scalar_or(f, tag, 0.0).map(Some),
        }
    };
    let kind = match f.tag_name().name() {
        "CoordinateLimitForce" => Limit,
        "SpringGeneralizedForce" => Spring,
        _ => Expression,
    };
    // a numeric property of the class `of`, read only for that class
    let of = |tag: &str, class: CoordinateForceKind| -> Result<Option<f64>, FileError> {
        if class == kind {
            value(tag)
        } else {
            Ok(None)
        }
    };
    // OpenSim's default expression is `0.0` (kept as absent)
    let expression = r.child(f, "expression").filter(|_| kind == Expression);
    let spec = CoordinateForceSpec {
        name: sp(r.name(f)?),
        kind: sp(kind),
        coordinate: sp(coordinate),
        upper_stiffness: of("upper_stiffness", Limit)?,
        upper_limit: of("upper_limit", Limit)?,
        lower_stiffness: of("lower_stiffness", Limit)?,
        lower_limit: of("lower_limit", Limit)?,
        damping: of("damping", Limit)?,
        transition: of("transition", Limit)?,
        stiffness: of("stiffness", Spring)?,
        rest_length: of("rest_length", Spring)?,
        viscosity: of("viscosity", Spring)?,
        expression: expression.map(|e| Reader::text(e).to_string()),
        source: Some(format!(
            "OpenSim model {}, line {}: {what}",
            r.file,
            r.line(f)
        )),
    };
    if let Some((field, message)) = spec.problem() {
        // an expression's error at its own element's line
        let at = expression.filter(|_| field == "expression").unwrap_or(f);
        return Err(r.err(at, format!("{what}/{field}"), message));
    }
    Ok(spec)
}

/// The passive force classes on bodies read from a `ForceSet`.
const PATH_FORCES: [&str; 3] = ["Ligament", "PointToPointSpring", "BushingForce"];

/// A `Ligament`, as read (OpenSim's properties).
#[derive(Clone, Debug, PartialEq)]
pub struct OsimLigament {
    /// Its name.
    pub name: String,
    /// m.
    pub resting_length: f64,
    /// N.
    pub pcsa_force: f64,
    /// Its `force_length_curve`, `None` for OpenSim's default.
    pub curve: Option<Function>,
    /// Path points in order.
    pub points: Vec<OsimPathPoint>,
    /// Path wraps in order.
    pub wraps: Vec<OsimPathWrap>,
    /// Line in the file.
    pub line: usize,
}

/// A `PointToPointSpring`, as read (OpenSim's properties).
#[derive(Clone, Debug, PartialEq)]
pub struct OsimPointSpring {
    /// Its name.
    pub name: String,
    /// `[body1, body2]`: a body, the ground or a joint's frame.
    pub bodies: [String; 2],
    /// `[point1, point2]`, m, each in its body's frame.
    pub points: [[f64; 3]; 2],
    /// N/m.
    pub stiffness: f64,
    /// m.
    pub rest_length: f64,
    /// Line in the file.
    pub line: usize,
}

/// A `Ligament` from its element `f`: `resting_length` and `pcsa_force`
/// (OpenSim's defaults 0, which are refused: a ligament with no resting
/// length has no tension law), its path and its `force_length_curve`.
fn read_ligament(r: &Reader, f: Node) -> Result<OsimLigament, FileError> {
    let what = Reader::what(f);
    let (points, wraps) = read_geometry_path(r, f)?;
    let curve = match r.child(f, "force_length_curve") {
        None => None,
        Some(c) => {
            let inner = c
                .children()
                .find(|n| n.is_element())
                .ok_or_else(|| r.err(c, format!("{what}/force_length_curve"), "no function"))?;
            Some(read_function(
                r,
                inner,
                &format!("{what}/force_length_curve"),
            )?)
        }
    };
    let ligament = OsimLigament {
        name: r.name(f)?,
        resting_length: r.scalar_or(f, "resting_length", 0.0)?,
        pcsa_force: r.scalar_or(f, "pcsa_force", 0.0)?,
        curve,
        points,
        wraps,
        line: r.line(f),
    };
    if !(ligament.resting_length > 0.0 && ligament.resting_length.is_finite()) {
        return Err(r.err(
            f,
            format!("{what}/resting_length"),
            format!(
                "must be a positive length (m), got {} (OpenSim divides the path length by it)",
                ligament.resting_length
            ),
        ));
    }
    if !(ligament.pcsa_force >= 0.0 && ligament.pcsa_force.is_finite()) {
        return Err(r.err(
            f,
            format!("{what}/pcsa_force"),
            "must be a finite force >= 0 (N)",
        ));
    }
    Ok(ligament)
}

/// A `BushingForce`, as read (OpenSim's properties).
#[derive(Clone, Debug, PartialEq)]
pub struct OsimBushing {
    /// Its name.
    pub name: String,
    /// Its two frames, each in its base body.
    pub frames: [OffsetFrame; 2],
    /// `[rotational, translational]` stiffness, N·m/rad and N/m.
    pub stiffness: [[f64; 3]; 2],
    /// `[rotational, translational]` damping, N·m·s/rad and N·s/m.
    pub damping: [[f64; 3]; 2],
    /// Line in the file.
    pub line: usize,
}

/// A `BushingForce` from its element `f` in `model`: its two frames (its
/// own offset frames, a joint's or a body) and its four properties
/// (OpenSim's defaults 0).
fn read_bushing(r: &Reader, f: Node, model: Node) -> Result<OsimBushing, FileError> {
    let v = |tag: &str| r.fixed_or::<3>(f, tag, [0.0; 3]);
    Ok(OsimBushing {
        name: r.name(f)?,
        frames: [
            constraint_frame(r, f, model, "socket_frame1")?,
            constraint_frame(r, f, model, "socket_frame2")?,
        ],
        stiffness: [v("rotational_stiffness")?, v("translational_stiffness")?],
        damping: [v("rotational_damping")?, v("translational_damping")?],
        line: r.line(f),
    })
}

/// A `PointToPointSpring` from its element `f` (OpenSim's defaults:
/// stiffness 1 N/m, rest length 0).
fn read_point_spring(r: &Reader, f: Node) -> Result<OsimPointSpring, FileError> {
    let what = Reader::what(f);
    let body = |tag: &str| match r.child(f, tag).map(Reader::text) {
        Some(t) if !t.is_empty() => Ok(socket_name(t).to_string()),
        _ => Err(r.err(f, format!("{what}/{tag}"), "missing body")),
    };
    let spring = OsimPointSpring {
        name: r.name(f)?,
        bodies: [body("socket_body1")?, body("socket_body2")?],
        points: [
            r.bound(f, "point1", r.fixed_or(f, "point1", [0.0; 3])?, &LENGTH)?,
            r.bound(f, "point2", r.fixed_or(f, "point2", [0.0; 3])?, &LENGTH)?,
        ],
        stiffness: r.scalar_or(f, "stiffness", 1.0)?,
        rest_length: r.scalar_or(f, "rest_length", 0.0)?,
        line: r.line(f),
    };
    if !(spring.rest_length >= 0.0) {
        return Err(r.err(f, format!("{what}/rest_length"), "must be >= 0 (m)"));
    }
    Ok(spring)
}

/// An OpenSim model, as read.
#[derive(Clone, Debug, PartialEq)]
pub struct OsimModel {
    /// The model's name.
    pub name: String,
    /// m/s², ground frame.
    pub gravity: [f64; 3],
    /// Bodies in file order.
    pub bodies: Vec<OsimBody>,
    /// Joints in file order.
    pub joints: Vec<OsimJoint>,
    /// Wrap objects of all bodies.
    pub wrap_objects: Vec<OsimWrapObject>,
    /// Muscles in file order.
    pub muscles: Vec<OsimMuscle>,
    /// Enforced coordinate couplers in file order.
    pub couplers: Vec<OsimCoupler>,
    /// Enforced point constraints in file order.
    pub point_constraints: Vec<OsimPointConstraint>,
    /// Enforced weld constraints in file order.
    pub weld_constraints: Vec<OsimWeldConstraint>,
    /// `CoordinateActuator`, `TorqueActuator` and `PointActuator` forces
    /// in file order.
    pub actuators: Vec<OsimActuator>,
    /// `CoordinateLimitForce` and `SpringGeneralizedForce` forces in file
    /// order, as `[[coordinate_force]]` tables.
    pub coordinate_forces: Vec<CoordinateForceSpec>,
    /// `Ligament` forces in file order.
    pub ligaments: Vec<OsimLigament>,
    /// `PointToPointSpring` forces in file order.
    pub point_springs: Vec<OsimPointSpring>,
    /// `BushingForce` forces in file order.
    pub bushings: Vec<OsimBushing>,
    /// What was read but has no effect on inverse dynamics or static
    /// optimization (`"MarkerSet (4 markers)"`, …).
    pub ignored: Vec<String>,
}

struct Reader<'a> {
    file: &'a str,
    doc: &'a Document<'a>,
    /// Every unsupported element met so far, reported together at the end.
    found: std::cell::RefCell<Vec<Unsupported>>,
}

/// How many unsupported elements of one kind the report names; the
/// others are counted, with the last one's line.
const LISTED: usize = 8;

const IDENTITY3: M3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// An element the reader does not support, for the report of all of them.
#[derive(Clone)]
struct Unsupported {
    /// What kind: `joint \`BallJoint\``, `Coordinate (locked)`, …
    kind: String,
    /// Its name, if it has one.
    name: Option<String>,
    /// Its error, alone.
    error: FileError,
}

impl<'a> Reader<'a> {
    fn new(file: &'a str, doc: &'a Document<'a>) -> Self {
        Reader {
            file,
            doc,
            found: Default::default(),
        }
    }
    /// Whether force `f` applies (`appliesForce` absent or not `false`).
    fn applies(&self, f: Node) -> bool {
        self.child(f, "appliesForce")
            .is_none_or(|n| Reader::text(n) != "false")
    }
    fn line(&self, n: Node) -> usize {
        self.doc.text_pos_at(n.range().start).row as usize
    }
    fn err(&self, n: Node, field: impl Into<String>, message: impl Into<String>) -> FileError {
        FileError {
            file: self.file.to_string(),
            line: self.line(n),
            field: field.into(),
            message: message.into(),
        }
    }
    /// `Type \`name\``, for messages.
    fn what(n: Node) -> String {
        match n.attribute("name") {
            Some(name) => format!("{} `{name}`", n.tag_name().name()),
            None => n.tag_name().name().to_string(),
        }
    }
    fn child<'b>(&self, n: Node<'b, 'b>, tag: &str) -> Option<Node<'b, 'b>> {
        n.children()
            .find(|c| c.is_element() && c.tag_name().name() == tag)
    }
    fn need<'b>(&self, n: Node<'b, 'b>, tag: &str) -> Result<Node<'b, 'b>, FileError> {
        self.child(n, tag).ok_or_else(|| {
            self.err(
                n,
                format!("{}/{tag}", Self::what(n)),
                "missing element".to_string(),
            )
        })
    }
    fn text<'b>(n: Node<'b, 'b>) -> &'b str {
        n.text().unwrap_or("").trim()
    }
    fn numbers(&self, n: Node, parent: Node) -> Result<Vec<f64>, FileError> {
        let field = format!("{}/{}", Self::what(parent), n.tag_name().name());
        Self::text(n)
            .split_whitespace()
            .map(|t| {
                let v: f64 = t
                    .parse()
                    .map_err(|_| self.err(n, &field, format!("`{t}` is not a number")))?;
                if v.is_finite() {
                    Ok(v)
                } else {
                    Err(self.err(n, &field, format!("`{t}` is not a finite number")))
                }
            })
            .collect()
    }
    fn fixed<const N: usize>(&self, parent: Node, tag: &str) -> Result<[f64; N], FileError> {
        let n = self.need(parent, tag)?;
        let v = self.numbers(n, parent)?;
        v.as_slice().try_into().map_err(|_| {
            self.err(
                n,
                format!("{}/{tag}", Self::what(parent)),
                format!("expected {N} numbers, got {}", v.len()),
            )
        })
    }
    fn scalar(&self, parent: Node, tag: &str) -> Result<f64, FileError> {
        Ok(self.fixed::<1>(parent, tag)?[0])
    }
    fn fixed_or<const N: usize>(
        &self,
        parent: Node,
        tag: &str,
        default: [f64; N],
    ) -> Result<[f64; N], FileError> {
        match self.child(parent, tag) {
            Some(_) => self.fixed(parent, tag),
            None => Ok(default),
        }
    }
    fn scalar_or(&self, parent: Node, tag: &str, default: f64) -> Result<f64, FileError> {
        Ok(self.fixed_or::<1>(parent, tag, [default])?[0])
    }
    /// `v`, read from `parent/tag`, if every value is one a body can
    /// have ([`Limit`]); else the error naming the element and the limit.
    fn bound<const N: usize>(
        &self,
        parent: Node,
        tag: &str,
        v: [f64; N],
        limit: &Limit,
    ) -> Result<[f64; N], FileError> {
        match v.iter().find(|x| !(limit.lo..=limit.hi).contains(*x)) {
            None => Ok(v),
            Some(x) => Err(self.err(
                self.child(parent, tag).unwrap_or(parent),
                format!("{}/{tag}", Self::what(parent)),
                format!(
                    "{} {} is not {} any body can have (our limits: {} to {} {})",
                    show(*x),
                    limit.unit,
                    limit.what,
                    show(limit.lo),
                    show(limit.hi),
                    limit.unit
                ),
            )),
        }
    }
    fn objects<'b>(&self, set: Node<'b, 'b>) -> Vec<Node<'b, 'b>> {
        match self.child(set, "objects") {
            Some(o) => o.children().filter(|c| c.is_element()).collect(),
            None => Vec::new(),
        }
    }
    fn name(&self, n: Node) -> Result<String, FileError> {
        match n.attribute("name") {
            Some(s) if !s.trim().is_empty() => Ok(s.trim().to_string()),
            _ => Err(self.err(n, n.tag_name().name(), "missing `name` attribute")),
        }
    }
    fn unsupported(&self, n: Node, context: &str) -> FileError {
        let e = self.err(
            n,
            Self::what(n),
            format!("unsupported {context} `{}`", n.tag_name().name()),
        );
        self.record(
            format!("{context} `{}`", n.tag_name().name()),
            n.attribute("name"),
            e.clone(),
        );
        e
    }
    /// Notes an unsupported element (or property) `kind` named `name`;
    /// returns its error.
    fn record(&self, kind: String, name: Option<&str>, error: FileError) -> FileError {
        self.found.borrow_mut().push(Unsupported {
            kind,
            name: name.map(str::to_string),
            error: error.clone(),
        });
        error
    }
    /// `Ok(None)` for an error already noted as unsupported (reading goes
    /// on, to report them all), the value or any other error as is.
    fn tolerate<T>(&self, r: Result<T, FileError>) -> Result<Option<T>, FileError> {
        match r {
            Ok(v) => Ok(Some(v)),
            Err(e) if self.found.borrow().iter().any(|u| u.error == e) => Ok(None),
            Err(e) => Err(e),
        }
    }
    /// The one error for every unsupported element: the element's own
    /// if there is one, else a list by kind (count, names and lines).
    fn report(&self) -> Option<FileError> {
        let found = self.found.borrow();
        match found.as_slice() {
            [] => None,
            [one] => Some(one.error.clone()),
            all => {
                let mut kinds: Vec<(&str, Vec<&Unsupported>)> = Vec::new();
                for u in all {
                    match kinds.iter_mut().find(|(k, _)| *k == u.kind) {
                        Some((_, v)) => v.push(u),
                        None => kinds.push((&u.kind, vec![u])),
                    }
                }
                let groups: Vec<String> = kinds
                    .iter()
                    .map(|(k, v)| {
                        let mut each: Vec<String> = v
                            .iter()
                            .take(LISTED)
                            .map(|u| match &u.name {
                                Some(n) => format!("`{n}` line {}", u.error.line),
                                None => format!("line {}", u.error.line),
                            })
                            .collect();
                        if v.len() > LISTED {
                            each.push(format!(
                                "{} more to line {}",
                                v.len() - LISTED,
                                v[v.len() - 1].error.line
                            ));
                        }
                        format!("{k} ×{} ({})", v.len(), each.join(", "))
                    })
                    .collect();
                Some(FileError {
                    file: self.file.to_string(),
                    line: all[0].error.line,
                    field: "unsupported elements".into(),
                    message: format!(
                        "{} unsupported elements of {} kinds, nothing read: {}",
                        all.len(),
                        kinds.len(),
                        groups.join("; ")
                    ),
                })
            }
        }
    }
}

/// The body or frame a socket path names, in every form OpenSim 4.0–4.6
/// write: a bare name (`r_humerus_offset`, a frame of the joint, or a
/// body), absolute (`/bodyset/r_humerus`, `/ground`,
/// `/jointset/<joint>/<frame>`), or relative to the component (`../…`, as
/// many as there are, e.g. `../../bodyset/r_humerus` or `../ground` in a
/// model OpenSim upgraded and saved): the last name of a body, the ground
/// or a joint's frame.
fn socket_name(path: &str) -> &str {
    let mut p = path.trim();
    while let Some(rest) = p.strip_prefix("../") {
        p = rest;
    }
    let p = p.strip_prefix('/').unwrap_or(p);
    if let Some(body) = p.strip_prefix("bodyset/") {
        return body;
    }
    match p.split('/').collect::<Vec<_>>().as_slice() {
        ["jointset", _joint, frame] => frame,
        _ => p,
    }
}

/// The values a body can have, by our choice (OpenSim checks none of
/// these): a value outside `lo ..= hi` (in `unit`) is an error naming it.
/// They are far beyond any human or animal model, and keep out the
/// values that pass every finite-number check and leave every frame
/// infeasible (a mass or gravity of 1e308).
pub struct Limit {
    /// What the value is, for the message (`a mass`).
    pub what: &'static str,
    /// The least, in `unit`.
    pub lo: f64,
    /// The largest, in `unit`.
    pub hi: f64,
    /// The unit.
    pub unit: &'static str,
}

/// A body's mass: 0 to 10 000 kg (ours; massless bodies are merged).
pub const MASS: Limit = Limit {
    what: "a mass",
    lo: 0.0,
    hi: 1e4,
    unit: "kg",
};
/// A principal moment of inertia: 0 to 10 000 kg·m² (ours).
pub const INERTIA: Limit = Limit {
    what: "a moment of inertia",
    lo: 0.0,
    hi: 1e4,
    unit: "kg·m²",
};
/// A product of inertia: ±10 000 kg·m² (ours).
pub const PRODUCT_OF_INERTIA: Limit = Limit {
    what: "a product of inertia",
    lo: -1e4,
    hi: 1e4,
    unit: "kg·m²",
};
/// A component of gravity: ±100 m/s², about ten g (ours).
pub const GRAVITY: Limit = Limit {
    what: "a gravity",
    lo: -100.0,
    hi: 100.0,
    unit: "m/s²",
};
/// A position or length in a body (mass centre, frame origin, path
/// point, wrap object size, muscle and tendon lengths): ±10 m (ours).
pub const LENGTH: Limit = Limit {
    what: "a length or position",
    lo: -10.0,
    hi: 10.0,
    unit: "m",
};
/// A muscle's maximum isometric force: up to 1 000 000 N (ours).
pub const FORCE: Limit = Limit {
    what: "a muscle force",
    lo: f64::MIN,
    hi: 1e6,
    unit: "N",
};

/// A number for a message: plain, or in exponent form when very large or
/// small.
fn show(x: f64) -> String {
    if x != 0.0 && !(1e-3..1e6).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// The refusal of a model in a format before OpenSim 4.0, with the remedy:
/// OpenSim 4 upgrades a model when it loads it and writes the 4.x format
/// when it saves it.
fn old_format(file: &str, version: i64) -> String {
    let release = if version >= 10000 {
        format!("OpenSim {}.x model (Version {version})", version / 10000)
    } else {
        format!("OpenSim model of an unknown version (Version {version})")
    };
    let upgraded = match file.strip_suffix(".osim") {
        Some(stem) => format!("{stem}_v4.osim"),
        None => format!("{file}_v4.osim"),
    };
    format!(
        "{release}; wmido reads OpenSim 4.0 and later (Version >= 40000); OpenSim 4 upgrades it when it loads and saves it: python -c \"import opensim as o; o.Model('{file}').printToXML('{upgraded}')\""
    )
}

/// Parses the text of an `.osim` file; `file` names it in errors.
///
/// # Errors
/// A [`FileError`] naming the file, line and element: malformed XML, a
/// version before 4.0, a missing or non-numeric property, an unsupported
/// element.
pub fn parse_osim(text: &str, file: &str) -> Result<OsimModel, FileError> {
    parse(text, file, false)
}

/// Parses the skeleton of an `.osim` file and its muscles' paths: bodies,
/// joints, coordinates, coordinate couplers, point and weld constraints
/// (kinematic: muscle analysis projects its moment arms onto them),
/// muscles and the passive generalized forces (`CoordinateLimitForce`,
/// `SpringGeneralizedForce`: inverse dynamics counts them), as
/// [`parse_osim`] reads them; the other forces and constraints are not
/// read and are
/// listed in [`OsimModel::ignored`] as such (a kinematic model: the
/// coordinates must satisfy those constraints already, as an OpenSim
/// motion does).
///
/// # Errors
/// As [`parse_osim`] for the parts it reads.
pub fn parse_osim_skeleton(text: &str, file: &str) -> Result<OsimModel, FileError> {
    parse(text, file, true)
}

/// Reads the skeleton of an `.osim` file ([`parse_osim_skeleton`]).
///
/// # Errors
/// As [`parse_osim_skeleton`], or the file cannot be read.
pub fn read_osim_skeleton(path: &Path) -> Result<OsimModel, FileError> {
    let (file, text) = read_text(path, |e| e.to_string())?;
    parse_osim_skeleton(&text, &file)
}

fn parse(text: &str, file: &str, skeleton_only: bool) -> Result<OsimModel, FileError> {
    let doc = parse_xml(text, file)?;
    let r = Reader::new(file, &doc);
    let root = doc.root_element();
    if root.tag_name().name() != "OpenSimDocument" {
        return Err(r.err(root, "OpenSimDocument", "not an OpenSim document"));
    }
    let version: i64 = root
        .attribute("Version")
        .and_then(|v| v.trim().parse().ok())
        .unwrap_or(0);
    if version < 40000 {
        return Err(r.err(root, "OpenSimDocument/Version", old_format(file, version)));
    }
    let model = r.need(root, "Model")?;
    let name = r.name(model)?;
    let gravity = r.bound(model, "gravity", r.fixed::<3>(model, "gravity")?, &GRAVITY)?;
    let mut out = OsimModel {
        name,
        gravity,
        bodies: Vec::new(),
        joints: Vec::new(),
        wrap_objects: Vec::new(),
        muscles: Vec::new(),
        couplers: Vec::new(),
        point_constraints: Vec::new(),
        weld_constraints: Vec::new(),
        actuators: Vec::new(),
        coordinate_forces: Vec::new(),
        ligaments: Vec::new(),
        point_springs: Vec::new(),
        bushings: Vec::new(),
        ignored: Vec::new(),
    };
    for part in model.children().filter(|c| c.is_element()) {
        match part.tag_name().name() {
            "BodySet" => {
                for b in r.objects(part) {
                    if b.tag_name().name() != "Body" {
                        r.unsupported(b, "body type");
                        continue;
                    }
                    read_body(&r, b, &mut out)?;
                }
            }
            "JointSet" => {
                for j in r.objects(part) {
                    if let Some(j) = r.tolerate(read_joint(&r, j))? {
                        out.joints.push(j);
                    }
                }
            }
            "ForceSet" => {
                let mut others = 0;
                for f in r.objects(part) {
                    let class = f.tag_name().name();
                    let applies = r.applies(f);
                    if !MUSCLES.contains(&class) {
                        // a skeleton's inverse dynamics counts the passive
                        // forces, as OpenSim's does
                        let passive =
                            COORDINATE_FORCES.contains(&class) || PATH_FORCES.contains(&class);
                        if skeleton_only && !(applies && passive) {
                            others += 1;
                        } else if !applies {
                            out.ignored
                                .push(format!("{} (appliesForce false)", Reader::what(f)));
                        } else if ACTUATORS.contains(&class) {
                            if let Some(a) = r.tolerate(read_actuator(&r, f))? {
                                out.actuators.push(a);
                            }
                        } else if COORDINATE_FORCES.contains(&class) {
                            if let Some(c) = r.tolerate(read_coordinate_force(&r, f))? {
                                out.coordinate_forces.push(c);
                            }
                        } else if class == "Ligament" {
                            if let Some(l) = r.tolerate(read_ligament(&r, f))? {
                                out.ligaments.push(l);
                            }
                        } else if class == "PointToPointSpring" {
                            if let Some(p) = r.tolerate(read_point_spring(&r, f))? {
                                out.point_springs.push(p);
                            }
                        } else if class == "BushingForce" {
                            if let Some(b) = r.tolerate(read_bushing(&r, f, model))? {
                                out.bushings.push(b);
                            }
                        } else {
                            r.unsupported(f, "force");
                        }
                        continue;
                    }
                    if !applies {
                        out.ignored
                            .push(format!("{} (appliesForce false)", Reader::what(f)));
                        continue;
                    }
                    if let Some(m) = r.tolerate(read_muscle(&r, f))? {
                        out.muscles.push(m);
                    }
                }
                if others > 0 {
                    out.ignored.push(format!(
                        "ForceSet: {others} forces other than muscles (not read: skeleton and paths only)"
                    ));
                }
            }
            "ConstraintSet" => {
                for c in r.objects(part) {
                    let enforced = r
                        .child(c, "isEnforced")
                        .is_none_or(|n| Reader::text(n) != "false");
                    if !enforced {
                        out.ignored
                            .push(format!("{} (not enforced)", Reader::what(c)));
                    } else if c.tag_name().name() == "CoordinateCouplerConstraint" {
                        if let Some(k) = r.tolerate(read_coupler(&r, c))? {
                            out.couplers.push(k);
                        }
                    } else if c.tag_name().name() == "PointConstraint" {
                        if let Some(k) = r.tolerate(read_point_constraint(&r, c, model))? {
                            out.point_constraints.push(k);
                        }
                    } else if c.tag_name().name() == "WeldConstraint" {
                        if let Some(k) = r.tolerate(read_weld_constraint(&r, c, model))? {
                            out.weld_constraints.push(k);
                        }
                    } else if skeleton_only {
                        out.ignored
                            .push(format!("{} (not enforced: skeleton only)", Reader::what(c)));
                    } else {
                        r.unsupported(c, "element");
                    }
                }
            }
            "ContactGeometrySet" => {
                for c in r.objects(part) {
                    if skeleton_only {
                        out.ignored
                            .push(format!("{} (not read: skeleton only)", Reader::what(c)));
                    } else {
                        r.unsupported(c, "element");
                    }
                }
            }
            "MarkerSet" | "ControllerSet" | "ProbeSet" | "ComponentSet" => {
                let n = r.objects(part).len();
                if n > 0 {
                    out.ignored
                        .push(format!("{} ({n} objects)", part.tag_name().name()));
                }
            }
            _ => {}
        }
    }
    match r.report() {
        Some(e) => Err(e),
        None => Ok(out),
    }
}

/// The muscle classes whose `GeometryPath` and Hill parameters are read
/// (the paths of all of them; the force of `Thelen2003Muscle`,
/// `Millard2012EquilibriumMuscle` and `DeGrooteFregly2016Muscle` only, see
/// [`to_model_file`]).
pub const MUSCLES: &[&str] = &[
    "Thelen2003Muscle",
    "Millard2012EquilibriumMuscle",
    "Millard2012AccelerationMuscle",
    "DeGrooteFregly2016Muscle",
    "RigidTendonMuscle",
    "Schutte1993Muscle_Deprecated",
    "Delp1990Muscle_Deprecated",
];

/// An OpenSim actuator file, as OpenSim's tools' `force_set_files`: an
/// `<OpenSimDocument>` holding a `<ForceSet>` of `CoordinateActuator`,
/// `TorqueActuator` and `PointActuator` elements. Returns the actuators
/// and what was ignored (`appliesForce` false).
///
/// # Errors
/// Malformed XML, no `ForceSet`, another force class (all of them named
/// together), or a bad actuator: each naming the file, line and element.
pub fn parse_actuator_file(
    text: &str,
    file: &str,
) -> Result<(Vec<OsimActuator>, Vec<String>), FileError> {
    let doc = parse_xml(text, file)?;
    let r = Reader::new(file, &doc);
    let root = doc.root_element();
    let set = if root.tag_name().name() == "ForceSet" {
        root
    } else if root.tag_name().name() == "OpenSimDocument" {
        r.need(root, "ForceSet")?
    } else {
        return Err(r.err(root, "OpenSimDocument", "not an OpenSim document"));
    };
    let (mut actuators, mut ignored) = (Vec::new(), Vec::new());
    for f in r.objects(set) {
        if !r.applies(f) {
            ignored.push(format!("{} (appliesForce false)", Reader::what(f)));
        } else if ACTUATORS.contains(&f.tag_name().name()) {
            if let Some(a) = r.tolerate(read_actuator(&r, f))? {
                actuators.push(a);
            }
        } else {
            r.unsupported(f, "force");
        }
    }
    match r.report() {
        Some(e) => Err(e),
        None => Ok((actuators, ignored)),
    }
}

/// Reads an actuator file ([`parse_actuator_file`]).
///
/// # Errors
/// As [`parse_actuator_file`], or the file cannot be read.
pub fn read_actuator_file(path: &Path) -> Result<(Vec<OsimActuator>, Vec<String>), FileError> {
    let (file, text) = read_text(path, |e| e.to_string())?;
    parse_actuator_file(&text, &file)
}

/// `actuators` (from an actuator file) as `[[actuator]]` tables of
/// `model`: their bodies must be bodies of `model` (or `ground`; a body
/// welded to its parent is merged into it on import and cannot be named),
/// their coordinates its coordinates, their names new.
///
/// # Errors
/// An unknown body or coordinate, or a name already used, naming the
/// actuator file, line and element.
pub fn actuator_specs(
    actuators: &[OsimActuator],
    model: &ModelFile,
) -> Result<Vec<ActuatorSpec>, FileError> {
    let bodies: Vec<&str> = model
        .body
        .iter()
        .map(|b| b.name.get_ref().as_str())
        .collect();
    let coordinates: Vec<&str> = model
        .joint
        .iter()
        .flat_map(|j| j.coordinates.get_ref())
        .map(String::as_str)
        .collect();
    let mut used: Vec<String> = model
        .muscle
        .iter()
        .flat_map(|m| &m.bundle)
        .map(|b| b.name.get_ref().clone())
        .chain(model.actuator.iter().map(|a| a.name.get_ref().clone()))
        .collect();
    let mut out = Vec::new();
    for a in actuators {
        let class = actuator_class(&a.actuation);
        let err = |field: &str, message: String| FileError {
            file: a.file.clone(),
            line: a.line,
            field: format!("{class} `{}`/{field}", a.name),
            message,
        };
        if used.contains(&a.name) {
            return Err(err(
                "name",
                format!("`{}` is already a bundle or actuator of the model", a.name),
            ));
        }
        used.push(a.name.clone());
        if let OsimActuation::Coordinate { coordinate } = &a.actuation {
            if !coordinates.contains(&coordinate.as_str()) {
                return Err(err(
                    "coordinate",
                    format!("unknown coordinate `{coordinate}`"),
                ));
            }
        }
        // bodies as named (a body welded to its parent has no place here),
        // points and directions as given
        let spec = actuator_spec(
            a,
            |field, b, x| {
                if b == "ground" || bodies.contains(&b) {
                    Ok((b.to_string(), x))
                } else {
                    Err(err(
                        field,
                        format!("unknown body `{b}` (a body welded to its parent is merged into it on import: name that one)"),
                    ))
                }
            },
            |_, d| d,
        )?;
        out.push(spec);
    }
    Ok(out)
}

/// The OpenSim class of an actuation.
fn actuator_class(a: &OsimActuation) -> &'static str {
    match a {
        OsimActuation::Coordinate { .. } => "CoordinateActuator",
        OsimActuation::Torque { .. } => "TorqueActuator",
        OsimActuation::Point { .. } => "PointActuator",
    }
}

/// `a` as an `[[actuator]]` table: its bodies and body-fixed points where
/// `place(field, body, point)` puts them (the body they are on, the point
/// there), its body-fixed directions turned by `turn(body, direction)`;
/// global points and directions as given. What the model file and an
/// actuator file share; each says where bodies are.
fn actuator_spec(
    a: &OsimActuator,
    place: impl Fn(&str, &str, [f64; 3]) -> Result<(String, [f64; 3]), FileError>,
    turn: impl Fn(&str, [f64; 3]) -> [f64; 3],
) -> Result<ActuatorSpec, FileError> {
    let mut spec = ActuatorSpec {
        name: sp(a.name.clone()),
        kind: sp(ActuatorKind::Coordinate),
        optimal_force: Some(sp(a.optimal_force)),
        min_control: a.controls[0].is_finite().then(|| sp(a.controls[0])),
        max_control: a.controls[1].is_finite().then(|| sp(a.controls[1])),
        coordinate: None,
        body_a: None,
        body_b: None,
        axis: None,
        torque_is_global: None,
        body: None,
        point: None,
        point_is_global: None,
        direction: None,
        force_is_global: None,
        source: Some(format!(
            "OpenSim {} `{}` ({}, line {})",
            actuator_class(&a.actuation),
            a.name,
            a.file,
            a.line
        )),
    };
    match &a.actuation {
        OsimActuation::Coordinate { coordinate } => {
            spec.coordinate = Some(sp(coordinate.clone()));
        }
        OsimActuation::Torque {
            body_a,
            body_b,
            axis,
            torque_is_global,
        } => {
            spec.kind = sp(ActuatorKind::Torque);
            let (ta, _) = place("bodyA", body_a, [0.0; 3])?;
            let (tb, _) = place("bodyB", body_b, [0.0; 3])?;
            spec.axis = Some(sp(if *torque_is_global {
                *axis
            } else {
                turn(body_a, *axis)
            }));
            spec.body_a = Some(sp(ta));
            spec.body_b = Some(sp(tb));
            spec.torque_is_global = Some(*torque_is_global);
        }
        OsimActuation::Point {
            body,
            point,
            point_is_global,
            direction,
            force_is_global,
        } => {
            spec.kind = sp(ActuatorKind::Point);
            let (tb, p) = place("body", body, *point)?;
            spec.point = Some(sp(if *point_is_global { *point } else { p }));
            spec.direction = Some(sp(if *force_is_global {
                *direction
            } else {
                turn(body, *direction)
            }));
            spec.body = Some(sp(tb));
            spec.point_is_global = Some(*point_is_global);
            spec.force_is_global = Some(*force_is_global);
        }
    }
    Ok(spec)
}

/// Reads an `.osim` file.
///
/// # Errors
/// As [`parse_osim`], or the file cannot be read.
pub fn read_osim(path: &Path) -> Result<OsimModel, FileError> {
    let (file, text) = read_text(path, |e| e.to_string())?;
    parse_osim(&text, &file)
}

fn read_body(r: &Reader, b: Node, out: &mut OsimModel) -> Result<(), FileError> {
    let name = r.name(b)?;
    out.bodies.push(OsimBody {
        name: name.clone(),
        mass: r.bound(b, "mass", [r.scalar(b, "mass")?], &MASS)?[0],
        mass_center: r.bound(b, "mass_center", r.fixed::<3>(b, "mass_center")?, &LENGTH)?,
        inertia: {
            let i = r.fixed::<6>(b, "inertia")?;
            r.bound(b, "inertia", [i[0], i[1], i[2]], &INERTIA)?;
            r.bound(b, "inertia", [i[3], i[4], i[5]], &PRODUCT_OF_INERTIA)?;
            i
        },
        line: r.line(b),
    });
    if let Some(set) = r.child(b, "WrapObjectSet") {
        for w in r.objects(set) {
            let active = r
                .child(w, "active")
                .is_none_or(|n| Reader::text(n) != "false");
            if !active {
                out.ignored.push(format!("{} (inactive)", Reader::what(w)));
                continue;
            }
            let shape = match w.tag_name().name() {
                "WrapCylinder" => WrapShape::Cylinder {
                    radius: r.bound(w, "radius", [r.scalar(w, "radius")?], &LENGTH)?[0],
                    length: r.bound(w, "length", [r.scalar(w, "length")?], &LENGTH)?[0],
                },
                "WrapEllipsoid" => WrapShape::Ellipsoid {
                    radii: r.bound(w, "dimensions", r.fixed::<3>(w, "dimensions")?, &LENGTH)?,
                },
                "WrapSphere" => WrapShape::Sphere {
                    radius: r.bound(w, "radius", [r.scalar(w, "radius")?], &LENGTH)?[0],
                },
                _ => {
                    r.unsupported(w, "wrap object");
                    continue;
                }
            };
            let positive = match shape {
                WrapShape::Cylinder { radius, length } => radius > 0.0 && length > 0.0,
                WrapShape::Ellipsoid { radii } => radii.iter().all(|&a| a > 0.0),
                WrapShape::Sphere { radius } => radius > 0.0,
            };
            if !positive {
                return Err(r.err(w, Reader::what(w), "dimensions must be positive"));
            }
            let quadrant = match r.child(w, "quadrant") {
                None => None,
                Some(q) => Quadrant::parse(Reader::text(q)).ok_or_else(|| {
                    r.err(
                        q,
                        format!("{}/quadrant", Reader::what(w)),
                        "expected all, x, y, z, +x, -x, +y, -y, +z or -z",
                    )
                })?,
            };
            out.wrap_objects.push(OsimWrapObject {
                name: r.name(w)?,
                body: name.clone(),
                shape,
                xyz_body_rotation: r.fixed_or(w, "xyz_body_rotation", [0.0; 3])?,
                translation: r.bound(
                    w,
                    "translation",
                    r.fixed_or(w, "translation", [0.0; 3])?,
                    &LENGTH,
                )?,
                quadrant,
                line: r.line(w),
            });
        }
    }
    Ok(())
}

fn read_joint(r: &Reader, j: Node) -> Result<OsimJoint, FileError> {
    let name = r.name(j)?;
    let what = Reader::what(j);
    let mut unsupported: Option<FileError> = None;
    let kind = match j.tag_name().name() {
        "WeldJoint" => OsimJointKind::Weld,
        "PinJoint" => OsimJointKind::Pin,
        "SliderJoint" => OsimJointKind::Slider,
        "UniversalJoint" => OsimJointKind::Universal,
        "GimbalJoint" => OsimJointKind::Gimbal,
        "BallJoint" => OsimJointKind::Ball,
        "FreeJoint" => OsimJointKind::Free,
        "PlanarJoint" => OsimJointKind::Planar,
        "ScapulothoracicJoint" => {
            let radii = r.bound(
                j,
                "thoracic_ellipsoid_radii_x_y_z",
                r.fixed::<3>(j, "thoracic_ellipsoid_radii_x_y_z")?,
                &LENGTH,
            )?;
            if radii.iter().any(|x| *x <= 0.0) {
                return Err(r.err(
                    j,
                    format!("{what}/thoracic_ellipsoid_radii_x_y_z"),
                    "radii must be positive",
                ));
            }
            OsimJointKind::Scapulothoracic {
                radii,
                winging_origin: r.fixed_or::<2>(j, "scapula_winging_axis_origin", [0.0; 2])?,
                winging_direction: r.scalar_or(j, "scapula_winging_axis_direction", 0.0)?,
            }
        }
        "CustomJoint" => {
            let st = r.need(j, "SpatialTransform")?;
            let mut axes = Vec::new();
            for name in [
                "rotation1",
                "rotation2",
                "rotation3",
                "translation1",
                "translation2",
                "translation3",
            ] {
                let ta = st
                    .children()
                    .find(|c| c.is_element() && c.attribute("name") == Some(name))
                    .ok_or_else(|| {
                        r.err(
                            st,
                            format!("{what}/SpatialTransform"),
                            format!("no `{name}`"),
                        )
                    })?;
                match r.tolerate(read_transform_axis(r, ta, &what))? {
                    Some(a) => axes.push(a),
                    None => unsupported = r.found.borrow().last().map(|u| u.error.clone()),
                }
            }
            if axes.len() != 6 {
                return Err(unsupported.expect("an unsupported function"));
            }
            OsimJointKind::Custom(Box::new(axes.try_into().expect("six axes")))
        }
        _ => return Err(r.unsupported(j, "joint")),
    };
    // offset frames owned by the joint
    let frames = owned_frames(r, j, &mut unsupported)?;
    let frame = |tag: &str| -> Result<OffsetFrame, FileError> {
        let n = r.need(j, tag)?;
        let s = socket_name(Reader::text(n));
        Ok(frames.get(s).cloned().unwrap_or(OffsetFrame {
            body: s.to_string(),
            translation: [0.0; 3],
            orientation: [0.0; 3],
        }))
    };
    let parent = frame("socket_parent_frame")?;
    let child = frame("socket_child_frame")?;
    let mut coordinates = Vec::new();
    if let Some(cs) = r.child(j, "coordinates") {
        for c in cs.children().filter(|c| c.is_element()) {
            let cname = r.name(c)?;
            if let Some(p) = r.child(c, "prescribed_function") {
                let prescribed = r
                    .child(c, "prescribed")
                    .is_none_or(|n| Reader::text(n) != "false");
                if prescribed && p.children().any(|n| n.is_element()) {
                    let e = r.err(
                        p,
                        format!("{}/prescribed_function", Reader::what(c)),
                        "prescribed coordinates are not supported",
                    );
                    unsupported.get_or_insert(r.record(
                        "prescribed Coordinate".into(),
                        c.attribute("name"),
                        e,
                    ));
                }
            }
            let flag = |tag: &str| r.child(c, tag).is_some_and(|n| Reader::text(n) == "true");
            coordinates.push(OsimCoordinate {
                name: cname,
                default_value: r.scalar_or(c, "default_value", 0.0)?,
                locked: flag("locked"),
                range: r.fixed_or::<2>(c, "range", [-f64::MAX, f64::MAX])?,
                clamped: flag("clamped"),
            });
        }
    }
    if let Some(e) = unsupported {
        return Err(e);
    }
    if let OsimJointKind::Custom(axes) = &kind {
        coordinates = mobility_order(r, j, &what, axes, coordinates)?;
    } else {
        let want = match kind {
            OsimJointKind::Weld => 0,
            OsimJointKind::Pin | OsimJointKind::Slider => 1,
            OsimJointKind::Universal => 2,
            OsimJointKind::Gimbal | OsimJointKind::Ball | OsimJointKind::Planar => 3,
            OsimJointKind::Scapulothoracic { .. } => 4,
            OsimJointKind::Free => 6,
            OsimJointKind::Custom(_) => coordinates.len(),
        };
        if coordinates.len() != want {
            return Err(r.err(
                j,
                format!("{what}/coordinates"),
                format!("expected {want} coordinates, got {}", coordinates.len()),
            ));
        }
    }
    Ok(OsimJoint {
        name,
        kind,
        parent,
        child,
        coordinates,
        line: r.line(j),
    })
}

/// A `CustomJoint`'s coordinates in order of first use by its axes
/// (rotation1 → translation3), as OpenSim orders its mobilities; every
/// axis's coordinate must be the joint's, and every coordinate used.
fn mobility_order(
    r: &Reader,
    j: Node,
    what: &str,
    axes: &[TransformAxis; 6],
    mut listed: Vec<OsimCoordinate>,
) -> Result<Vec<OsimCoordinate>, FileError> {
    let mut ordered = Vec::with_capacity(listed.len());
    for a in axes.iter() {
        let Some(c) = &a.coordinate else { continue };
        if ordered.iter().any(|o: &OsimCoordinate| &o.name == c) {
            continue;
        }
        let k = listed.iter().position(|o| &o.name == c).ok_or_else(|| {
            r.err(
                j,
                format!("{what}/SpatialTransform"),
                format!("coordinate `{c}` is not one of the joint's coordinates"),
            )
        })?;
        ordered.push(listed.remove(k));
    }
    if let Some(o) = listed.first() {
        return Err(r.err(
            j,
            format!("{what}/coordinates"),
            format!("coordinate `{}` drives none of the joint's axes", o.name),
        ));
    }
    Ok(ordered)
}

fn read_transform_axis(r: &Reader, ta: Node, joint: &str) -> Result<TransformAxis, FileError> {
    let axis = r.fixed::<3>(ta, "axis")?;
    let field = format!("{joint}/{}", Reader::what(ta));
    let coords: Vec<String> = r
        .child(ta, "coordinates")
        .map(|n| {
            Reader::text(n)
                .split_whitespace()
                .map(str::to_string)
                .collect()
        })
        .unwrap_or_default();
    if coords.len() > 1 {
        return Err(r.err(
            ta,
            &field,
            "more than one coordinate per axis is not supported",
        ));
    }
    let jname = joint.split('`').nth(1).unwrap_or(joint);
    let owner = format!("{jname}/{}", ta.attribute("name").unwrap_or("?"));
    let func = ta
        .children()
        .find(|c| c.is_element() && !matches!(c.tag_name().name(), "axis" | "coordinates"));
    // OpenSim's defaults: LinearFunction 1 0 of one coordinate, Constant 0
    // of none (SpatialTransform::connectToJoint)
    let function = match func {
        Some(f) => read_function(r, f, &owner)?,
        None if coords.is_empty() => Function::Constant(0.0),
        None => Function::Linear {
            slope: 1.0,
            intercept: 0.0,
        },
    };
    if coords.is_empty() && function.as_constant().is_none() {
        return Err(r.err(ta, &field, "a function of no coordinate must be a constant"));
    }
    let norm = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
    if norm < 1e-12 {
        return Err(r.err(ta, format!("{field}/axis"), "zero axis"));
    }
    Ok(TransformAxis {
        axis: [axis[0] / norm, axis[1] / norm, axis[2] / norm],
        coordinate: coords.into_iter().next(),
        function,
    })
}

/// The `PhysicalOffsetFrame`s a component (joint, constraint) owns, by
/// name; the first frame of another kind is recorded in `unsupported`.
fn owned_frames(
    r: &Reader,
    owner: Node,
    unsupported: &mut Option<FileError>,
) -> Result<BTreeMap<String, OffsetFrame>, FileError> {
    let mut frames = BTreeMap::new();
    if let Some(fs) = r.child(owner, "frames") {
        for f in fs.children().filter(|c| c.is_element()) {
            if f.tag_name().name() != "PhysicalOffsetFrame" {
                unsupported.get_or_insert(r.unsupported(f, "frame"));
                continue;
            }
            let parent = r.need(f, "socket_parent")?;
            frames.insert(
                r.name(f)?,
                OffsetFrame {
                    body: socket_name(Reader::text(parent)).to_string(),
                    translation: r.bound(
                        f,
                        "translation",
                        r.fixed::<3>(f, "translation")?,
                        &LENGTH,
                    )?,
                    orientation: r.fixed::<3>(f, "orientation")?,
                },
            );
        }
    }
    Ok(frames)
}

/// The frame a constraint's socket `tag` names, as its transform in its
/// base body: a frame the constraint owns, a joint's frame
/// (`/jointset/<joint>/<frame>`, also relative), or a body or the ground
/// (at its origin), in every form [`socket_name`] reads.
fn constraint_frame(r: &Reader, c: Node, model: Node, tag: &str) -> Result<OffsetFrame, FileError> {
    let mut unsupported = None;
    let own = owned_frames(r, c, &mut unsupported)?;
    if let Some(e) = unsupported {
        return Err(e);
    }
    let text = Reader::text(r.need(c, tag)?);
    let name = socket_name(text);
    if let Some(f) = own.get(name) {
        return Ok(f.clone());
    }
    // a joint's frame: the joint named before the frame in the path
    let parts: Vec<&str> = text.trim().split('/').collect();
    if let [.., "jointset", joint, frame] = parts.as_slice() {
        let j = r
            .child(model, "JointSet")
            .map(|set| r.objects(set))
            .unwrap_or_default()
            .into_iter()
            .find(|j| j.attribute("name") == Some(*joint))
            .ok_or_else(|| {
                r.err(
                    c,
                    format!("{}/{tag}", Reader::what(c)),
                    format!("unknown joint `{joint}`"),
                )
            })?;
        let mut unsupported = None;
        let frames = owned_frames(r, j, &mut unsupported)?;
        return frames.get(*frame).cloned().ok_or_else(|| {
            r.err(
                c,
                format!("{}/{tag}", Reader::what(c)),
                format!("joint `{joint}` has no frame `{frame}`"),
            )
        });
    }
    Ok(OffsetFrame {
        body: name.to_string(),
        translation: [0.0; 3],
        orientation: [0.0; 3],
    })
}

/// A `PointConstraint` (sockets `body_1`, `body_2`; its locations in their
/// base bodies).
fn read_point_constraint(
    r: &Reader,
    c: Node,
    model: Node,
) -> Result<OsimPointConstraint, FileError> {
    let location = |tag: &str| -> Result<[f64; 3], FileError> {
        r.bound(c, tag, r.fixed_or::<3>(c, tag, [0.0; 3])?, &LENGTH)
    };
    Ok(OsimPointConstraint {
        name: r.name(c)?,
        body_1: constraint_frame(r, c, model, "socket_body_1")?.body,
        location_1: location("location_body_1")?,
        body_2: constraint_frame(r, c, model, "socket_body_2")?.body,
        location_2: location("location_body_2")?,
        line: r.line(c),
    })
}

/// A `WeldConstraint` (sockets `frame1`, `frame2`).
fn read_weld_constraint(r: &Reader, c: Node, model: Node) -> Result<OsimWeldConstraint, FileError> {
    Ok(OsimWeldConstraint {
        name: r.name(c)?,
        frame_1: constraint_frame(r, c, model, "socket_frame1")?,
        frame_2: constraint_frame(r, c, model, "socket_frame2")?,
        line: r.line(c),
    })
}

/// A `CoordinateCouplerConstraint` of one independent coordinate.
fn read_coupler(r: &Reader, c: Node) -> Result<OsimCoupler, FileError> {
    let what = Reader::what(c);
    let name = r.name(c)?;
    let text = |tag: &str| -> Result<String, FileError> {
        Ok(Reader::text(r.need(c, tag)?).trim().to_string())
    };
    let independent: Vec<String> = text("independent_coordinate_names")?
        .split_whitespace()
        .map(str::to_string)
        .collect();
    if independent.len() != 1 {
        return Err(r.err(
            c,
            format!("{what}/independent_coordinate_names"),
            format!(
                "one independent coordinate is supported, got {}",
                independent.len()
            ),
        ));
    }
    let f = r
        .need(c, "coupled_coordinates_function")?
        .children()
        .find(|n| n.is_element())
        .ok_or_else(|| {
            r.err(
                c,
                format!("{what}/coupled_coordinates_function"),
                "no function",
            )
        })?;
    Ok(OsimCoupler {
        function: read_function(r, f, &format!("{name}/coupled_coordinates_function"))?,
        name,
        dependent: text("dependent_coordinate_name")?,
        independent: independent.into_iter().next().expect("one"),
        scale: r.scalar_or(c, "scale_factor", 1.0)?,
        line: r.line(c),
    })
}

/// The function element `f` (any of OpenSim's kinds, nested in a
/// `MultiplierFunction` as deep as it goes). `owner` names what holds it
/// in messages (`CustomJoint \`knee_r\`/translation1`). A kind not read is
/// recorded as unsupported (reading goes on to report them all).
fn read_function(r: &Reader, f: Node, owner: &str) -> Result<Function, FileError> {
    let field = format!("{owner}/{}", f.tag_name().name());
    let checked = |v: Result<Function, String>| v.map_err(|m| r.err(f, &field, m));
    match f.tag_name().name() {
        "Constant" => checked(Function::constant(r.scalar_or(f, "value", 0.0)?)),
        "LinearFunction" => {
            let c = r.fixed_or::<2>(f, "coefficients", [1.0, 0.0])?;
            checked(Function::linear(c[0], c[1]))
        }
        "PolynomialFunction" => {
            let c = match r.child(f, "coefficients") {
                Some(n) => r.numbers(n, f)?,
                None => vec![1.0],
            };
            checked(Function::polynomial(c))
        }
        // OpenSim 4 reads the two old tags as SimmSpline
        "SimmSpline" | "NaturalCubicSpline" | "natCubicSpline" => {
            let (x, y) = (
                r.numbers(r.need(f, "x")?, f)?,
                r.numbers(r.need(f, "y")?, f)?,
            );
            checked(Function::simm_spline(x, y))
        }
        "PiecewiseLinearFunction" => {
            let (x, y) = (
                r.numbers(r.need(f, "x")?, f)?,
                r.numbers(r.need(f, "y")?, f)?,
            );
            checked(Function::piecewise_linear(x, y))
        }
        // OpenSim refits the spline from x and y whenever it is used (its
        // `coefficients` are an output it overwrites, so not read here);
        // it passes unit weights to GCVSPL whatever `weights` says
        "GCVSpline" => {
            let m = r.scalar_or(f, "half_order", 0.0)?;
            if !matches!(m, 1.0 | 2.0 | 3.0 | 4.0) {
                let e = format!("half_order {m}: expected 1, 2, 3 or 4 (degree 1, 3, 5 or 7)");
                return Err(r.err(f, format!("{field}/half_order"), e));
            }
            let variance = r.scalar_or(f, "error_variance", 0.0)?;
            let weights = match r.child(f, "weights") {
                Some(n) => r.numbers(n, f)?,
                None => Vec::new(),
            };
            let refuse = if variance != 0.0 {
                Some(format!(
                    "error_variance {variance}: a smoothing GCVSpline (OpenSim fits it by GCVSPL's search for the smoothing parameter) is not supported, only 0 (interpolation, what OpenSim's tools use)"
                ))
            } else if weights.iter().any(|&w| w != 1.0) {
                Some("weights other than 1: a weighted fit is not supported (OpenSim 4.6 itself passes unit weights to GCVSPL, so the file asks for what OpenSim does not do)".to_string())
            } else {
                None
            };
            if let Some(why) = refuse {
                let e = r.err(f, &field, why);
                return Err(r.record(
                    "function `GCVSpline` (smoothing or weighted)".into(),
                    Some(owner),
                    e,
                ));
            }
            let (x, y) = (
                r.numbers(r.need(f, "x")?, f)?,
                r.numbers(r.need(f, "y")?, f)?,
            );
            checked(Function::gcv_spline(2 * m as usize - 1, x, y))
        }
        "MultiplierFunction" => {
            let inner = r
                .need(f, "function")?
                .children()
                .find(|c| c.is_element())
                .ok_or_else(|| r.err(f, format!("{field}/function"), "no function"))?;
            let g = read_function(r, inner, owner)?;
            checked(Function::multiplier(r.scalar_or(f, "scale", 1.0)?, g))
        }
        kind => {
            let e = r.err(f, &field, format!("unsupported function `{kind}`"));
            Err(r.record(format!("function `{kind}`"), Some(owner), e))
        }
    }
}

/// The coordinate a socket path names (`/jointset/knee_r/knee_angle_r`, or
/// a bare name): its last name.
fn coordinate_socket(path: &str) -> &str {
    path.trim().rsplit('/').next().unwrap_or("")
}

/// The `range` of the coordinate named `name` anywhere in the model
/// (`[-inf, inf]` if it has none; an unknown coordinate is the caller's
/// error, reported where it is used).
fn coordinate_range(r: &Reader, name: &str) -> Result<[f64; 2], FileError> {
    let c = r.doc.descendants().find(|n| {
        n.is_element() && n.tag_name().name() == "Coordinate" && n.attribute("name") == Some(name)
    });
    match c {
        Some(c) => r.fixed_or(c, "range", [f64::NEG_INFINITY, f64::INFINITY]),
        None => Ok([f64::NEG_INFINITY, f64::INFINITY]),
    }
}

/// A path point of any kind OpenSim 4 writes, or `None` for a kind not
/// read.
fn read_path_point(r: &Reader, p: Node) -> Result<Option<OsimPathPoint>, FileError> {
    let what = Reader::what(p);
    let frame = r.need(p, "socket_parent_frame")?;
    let body = socket_name(Reader::text(frame)).to_string();
    let location = || r.bound(p, "location", r.fixed::<3>(p, "location")?, &LENGTH);
    Ok(Some(match p.tag_name().name() {
        "PathPoint" => OsimPathPoint::Fixed {
            body,
            location: location()?,
        },
        "ConditionalPathPoint" => {
            let socket = r.need(p, "socket_coordinate")?;
            let range = r.fixed::<2>(p, "range")?;
            if !(range[0] <= range[1]) {
                return Err(r.err(p, format!("{what}/range"), "expected [least, largest]"));
            }
            OsimPathPoint::Conditional {
                body,
                location: location()?,
                coordinate: coordinate_socket(Reader::text(socket)).to_string(),
                range,
            }
        }
        "MovingPathPoint" => {
            let mut sockets = Vec::new();
            for axis in ["x", "y", "z"] {
                if let Some(n) = r.child(p, &format!("socket_{axis}_coordinate")) {
                    let c = coordinate_socket(Reader::text(n));
                    if !c.is_empty() {
                        sockets.push(c.to_string());
                    }
                }
            }
            sockets.dedup();
            if sockets.len() > 1 {
                return Err(r.err(
                    p,
                    what,
                    format!(
                        "the x, y and z locations follow different coordinates ({}); OpenSim 4 requires one",
                        sockets.join(", ")
                    ),
                ));
            }
            let mut functions = Vec::with_capacity(3);
            for axis in ["x", "y", "z"] {
                let tag = format!("{axis}_location");
                let f = r
                    .need(p, &tag)?
                    .children()
                    .find(|c| c.is_element())
                    .ok_or_else(|| r.err(p, format!("{what}/{tag}"), "no function"))?;
                functions.push(read_function(r, f, &format!("{what}/{tag}"))?);
            }
            let coordinate = sockets.pop();
            let clamp = match &coordinate {
                Some(c) => coordinate_range(r, c)?,
                None => [f64::NEG_INFINITY, f64::INFINITY],
            };
            let [x, y, z]: [Function; 3] = functions.try_into().expect("three functions");
            OsimPathPoint::Moving {
                body,
                coordinate,
                functions: Box::new([x, y, z]),
                clamp,
            }
        }
        _ => return Ok(None),
    }))
}

/// `true`/`false` of `parent/tag`, `default` when absent.
fn flag_or(r: &Reader, parent: Node, tag: &str, default: bool) -> Result<bool, FileError> {
    match r.child(parent, tag) {
        None => Ok(default),
        Some(n) => match Reader::text(n) {
            "true" => Ok(true),
            "false" => Ok(false),
            t => Err(r.err(
                n,
                format!("{}/{tag}", Reader::what(parent)),
                format!("`{t}` is not true or false"),
            )),
        },
    }
}

/// A `Millard2012EquilibriumMuscle`'s curve properties and the settings
/// that shape its curves and pennation ([`MillardShape`]), OpenSim 4.6's
/// defaults for elements the file leaves out.
fn read_millard(r: &Reader, m: Node) -> Result<MillardShape, FileError> {
    let d = MillardShape::default();
    let num = |parent: Option<Node>, tag: &str, default: f64| match parent {
        Some(p) => r.scalar_or(p, tag, default),
        None => Ok(default),
    };
    let opt = |parent: Option<Node>, tag: &str| match parent.and_then(|p| r.child(p, tag)) {
        Some(_) => r.scalar(parent.unwrap_or(m), tag).map(Some),
        None => Ok(None),
    };
    let fal = r.child(m, "ActiveForceLengthCurve");
    let fv = r.child(m, "ForceVelocityCurve");
    let fpe = r.child(m, "FiberForceLengthCurve");
    let fse = r.child(m, "TendonForceLengthCurve");
    let (a, v, f, t) = (
        d.active_force_length,
        d.force_velocity,
        d.fiber_force_length,
        d.tendon_force_length,
    );
    let shape = MillardShape {
        active_force_length: MillardActive {
            min_norm_active_fiber_length: num(
                fal,
                "min_norm_active_fiber_length",
                a.min_norm_active_fiber_length,
            )?,
            transition_norm_fiber_length: num(
                fal,
                "transition_norm_fiber_length",
                a.transition_norm_fiber_length,
            )?,
            max_norm_active_fiber_length: num(
                fal,
                "max_norm_active_fiber_length",
                a.max_norm_active_fiber_length,
            )?,
            shallow_ascending_slope: num(
                fal,
                "shallow_ascending_slope",
                a.shallow_ascending_slope,
            )?,
            minimum_value: num(fal, "minimum_value", a.minimum_value)?,
        },
        force_velocity: MillardVelocity {
            concentric_slope_at_vmax: num(
                fv,
                "concentric_slope_at_vmax",
                v.concentric_slope_at_vmax,
            )?,
            concentric_slope_near_vmax: num(
                fv,
                "concentric_slope_near_vmax",
                v.concentric_slope_near_vmax,
            )?,
            isometric_slope: num(fv, "isometric_slope", v.isometric_slope)?,
            eccentric_slope_at_vmax: num(fv, "eccentric_slope_at_vmax", v.eccentric_slope_at_vmax)?,
            eccentric_slope_near_vmax: num(
                fv,
                "eccentric_slope_near_vmax",
                v.eccentric_slope_near_vmax,
            )?,
            max_eccentric_velocity_force_multiplier: num(
                fv,
                "max_eccentric_velocity_force_multiplier",
                v.max_eccentric_velocity_force_multiplier,
            )?,
            concentric_curviness: num(fv, "concentric_curviness", v.concentric_curviness)?,
            eccentric_curviness: num(fv, "eccentric_curviness", v.eccentric_curviness)?,
        },
        fiber_force_length: MillardFiber {
            strain_at_zero_force: num(fpe, "strain_at_zero_force", f.strain_at_zero_force)?,
            strain_at_one_norm_force: num(
                fpe,
                "strain_at_one_norm_force",
                f.strain_at_one_norm_force,
            )?,
            stiffness_at_low_force: opt(fpe, "stiffness_at_low_force")?,
            stiffness_at_one_norm_force: opt(fpe, "stiffness_at_one_norm_force")?,
            curviness: opt(fpe, "curviness")?,
        },
        tendon_force_length: MillardTendon {
            strain_at_one_norm_force: num(
                fse,
                "strain_at_one_norm_force",
                t.strain_at_one_norm_force,
            )?,
            stiffness_at_one_norm_force: opt(fse, "stiffness_at_one_norm_force")?,
            norm_force_at_toe_end: opt(fse, "norm_force_at_toe_end")?,
            curviness: opt(fse, "curviness")?,
        },
        ignore_tendon_compliance: flag_or(
            r,
            m,
            "ignore_tendon_compliance",
            d.ignore_tendon_compliance,
        )?,
        fiber_damping: r.scalar_or(m, "fiber_damping", d.fiber_damping)?,
        maximum_pennation_angle: r.scalar_or(
            m,
            "maximum_pennation_angle",
            d.maximum_pennation_angle,
        )?,
        max_contraction_velocity: r.scalar_or(
            m,
            "max_contraction_velocity",
            d.max_contraction_velocity,
        )?,
        default_activation: r.scalar_or(m, "default_activation", d.default_activation)?,
    };
    let what = Reader::what(m);
    for (node, tags) in [
        (
            fpe,
            [
                "stiffness_at_low_force",
                "stiffness_at_one_norm_force",
                "curviness",
            ],
        ),
        (
            fse,
            [
                "stiffness_at_one_norm_force",
                "norm_force_at_toe_end",
                "curviness",
            ],
        ),
    ] {
        if let Some(n) = node {
            let given = tags.iter().filter(|t| r.child(n, t).is_some()).count();
            if given != 0 && given != 3 {
                return Err(r.err(
                    n,
                    format!("{what}/{}", n.tag_name().name()),
                    format!(
                        "{}, {} and {} must all be given or all be absent (OpenSim's rule)",
                        tags[0], tags[1], tags[2]
                    ),
                ));
            }
        }
    }
    Ok(shape)
}

/// A muscle's `min_control` when its file gives none, as OpenSim 4.6
/// constructs the class: Millard2012EquilibriumMuscle and Thelen2003Muscle
/// set it to their default `minimum_activation`, 0.01 (OpenSim 4.6 reports
/// `getMinControl()` 0.01 for the thoracoscapular, gait10dof18musc and
/// arm26 muscles, and its SO floors them there); every other class keeps
/// `Muscle`'s 0. (arm26's StaticOptimization results shipped with the
/// OpenSim models were made by an older OpenSim whose floor was 0: the
/// tests that compare with them say so.)
fn default_min_control(class: &str) -> f64 {
    match class {
        "Millard2012EquilibriumMuscle" | "Thelen2003Muscle" => 0.01,
        _ => 0.0,
    }
}

/// The points and wraps of `owner`'s `GeometryPath` (a muscle's or a
/// ligament's): at least two points, each of a kind
/// [`read_path_point`] reads, and `PathWrap`s.
fn read_geometry_path(
    r: &Reader,
    owner: Node,
) -> Result<(Vec<OsimPathPoint>, Vec<OsimPathWrap>), FileError> {
    let what = Reader::what(owner);
    let path = r.need(owner, "GeometryPath")?;
    let mut unsupported: Option<FileError> = None;
    let mut points = Vec::new();
    if let Some(set) = r.child(path, "PathPointSet") {
        for p in r.objects(set) {
            match read_path_point(r, p)? {
                Some(point) => points.push(point),
                None => {
                    unsupported.get_or_insert(r.unsupported(p, "path point"));
                }
            }
        }
    }
    if let Some(e) = unsupported {
        return Err(e);
    }
    if points.len() < 2 {
        return Err(r.err(
            path,
            format!("{what}/PathPointSet"),
            "a path needs 2 or more points",
        ));
    }
    let mut wraps = Vec::new();
    if let Some(set) = r.child(path, "PathWrapSet") {
        for w in r.objects(set) {
            if w.tag_name().name() != "PathWrap" {
                unsupported.get_or_insert(r.unsupported(w, "path wrap"));
                continue;
            }
            let object = Reader::text(r.need(w, "wrap_object")?).to_string();
            let method = r
                .child(w, "method")
                .map_or("hybrid".to_string(), |n| Reader::text(n).to_string());
            let range = match r.child(w, "range") {
                Some(n) => {
                    let v = r.numbers(n, w)?;
                    if v.len() != 2 || v.iter().any(|x| x.fract() != 0.0) {
                        return Err(r.err(n, format!("{what}/range"), "expected two integers"));
                    }
                    [v[0] as i64, v[1] as i64]
                }
                None => [-1, -1],
            };
            wraps.push(OsimPathWrap {
                object,
                method,
                range,
            });
        }
    }
    Ok((points, wraps))
}

fn read_muscle(r: &Reader, m: Node) -> Result<OsimMuscle, FileError> {
    let name = r.name(m)?;
    let what = Reader::what(m);
    let (points, wraps) = read_geometry_path(r, m)?;
    let get = |tag: &str, limit: &Limit| {
        Ok::<_, FileError>(r.bound(m, tag, [r.scalar(m, tag)?], limit)?[0])
    };
    let muscle = OsimMuscle {
        name,
        class: m.tag_name().name().to_string(),
        max_isometric_force: get("max_isometric_force", &FORCE)?,
        optimal_fiber_length: get("optimal_fiber_length", &LENGTH)?,
        tendon_slack_length: get("tendon_slack_length", &LENGTH)?,
        pennation_angle_at_optimal: r.scalar_or(m, "pennation_angle_at_optimal", 0.0)?,
        max_contraction_velocity: r.scalar_or(m, "max_contraction_velocity", 10.0)?,
        fmax_muscle_strain: r.scalar_or(m, "FmaxMuscleStrain", 0.6)?,
        kshape_passive: r.scalar_or(m, "KshapePassive", 4.0)?,
        kshape_active: r.scalar_or(m, "KshapeActive", 0.45)?,
        af: r.scalar_or(m, "Af", 0.25)?,
        flen: r.scalar_or(m, "Flen", 1.4)?,
        millard: if m.tag_name().name() == "Millard2012EquilibriumMuscle" {
            Some(read_millard(r, m)?)
        } else {
            None
        },
        degroote: if m.tag_name().name() == "DeGrooteFregly2016Muscle" {
            let d = DeGrooteShape::default();
            Some(DeGrooteShape {
                active_force_width_scale: r.scalar_or(
                    m,
                    "active_force_width_scale",
                    d.active_force_width_scale,
                )?,
                passive_fiber_strain_at_one_norm_force: r.scalar_or(
                    m,
                    "passive_fiber_strain_at_one_norm_force",
                    d.passive_fiber_strain_at_one_norm_force,
                )?,
                ignore_passive_fiber_force: flag_or(r, m, "ignore_passive_fiber_force", false)?,
                max_contraction_velocity: r.scalar_or(m, "max_contraction_velocity", 10.0)?,
            })
        } else {
            None
        },
        controls: [
            r.scalar_or(m, "min_control", default_min_control(m.tag_name().name()))?,
            r.scalar_or(m, "max_control", 1.0)?,
        ],
        points,
        wraps,
        line: r.line(m),
    };
    for (v, tag) in [
        (muscle.max_isometric_force, "max_isometric_force"),
        (muscle.optimal_fiber_length, "optimal_fiber_length"),
        (muscle.max_contraction_velocity, "max_contraction_velocity"),
    ] {
        if !(v > 0.0) {
            return Err(r.err(m, format!("{what}/{tag}"), "must be positive"));
        }
    }
    if !(muscle.tendon_slack_length >= 0.0) {
        return Err(r.err(m, format!("{what}/tendon_slack_length"), "must be >= 0"));
    }
    let [lo, hi] = muscle.controls;
    if !(lo.is_finite() && hi.is_finite() && 0.0 <= lo && lo <= hi) {
        return Err(r.err(
            m,
            format!("{what}/min_control"),
            format!("activation bounds [min_control, max_control] = [{lo}, {hi}] must be finite with 0 <= min <= max"),
        ));
    }
    if !(0.0..std::f64::consts::FRAC_PI_2).contains(&muscle.pennation_angle_at_optimal) {
        return Err(r.err(
            m,
            format!("{what}/pennation_angle_at_optimal"),
            "must be in [0, π/2)",
        ));
    }
    Ok(muscle)
}

/// The value, or `None` with its error noted in `problems`.
fn keep<T>(r: Result<T, FileError>, problems: &mut Vec<FileError>) -> Option<T> {
    match r {
        Ok(v) => Some(v),
        Err(e) => {
            problems.push(e);
            None
        }
    }
}

/// The one error for `problems` (not empty): the problem itself if it
/// is alone, else all of them in file order, each with its line.
fn one_report(file: &str, mut problems: Vec<FileError>) -> FileError {
    if problems.len() == 1 {
        return problems.remove(0);
    }
    problems.sort_by_key(|e| e.line);
    let each: Vec<String> = problems
        .iter()
        .map(|e| format!("line {}: {}: {}", e.line, e.field, e.message))
        .collect();
    FileError {
        file: file.to_string(),
        line: problems[0].line,
        field: "unsupported model".into(),
        message: format!(
            "{} parts wmido cannot represent, nothing read: {}",
            problems.len(),
            each.join("; ")
        ),
    }
}

/// Specific tension used to give imported muscles a PCSA (`F0 / σ`) and a
/// volume (`PCSA · l_opt`) for the energy criteria: 0.25 MPa (our choice;
/// OpenSim models carry neither, and Σ a², OpenSim's criterion, needs
/// neither).
pub const SPECIFIC_TENSION_PA: f64 = 0.25e6;

fn sp<T>(v: T) -> toml::Spanned<T> {
    toml::Spanned::new(0..0, v)
}

/// Where a body of the OpenSim model ends up: the ground or a kept body,
/// the body's origin there and its rotation (`x_target = offset +
/// rotation · x_body`; `None`: the identity).
#[derive(Clone, Debug)]
struct Placement {
    target: String,
    offset: [f64; 3],
    rotation: Option<M3>,
}

type M3 = [[f64; 3]; 3];

fn mat_mul(a: &M3, b: &M3) -> M3 {
    [0, 1, 2].map(|i| [0, 1, 2].map(|j| (0..3).map(|k| a[i][k] * b[k][j]).sum()))
}

fn mat_vec(a: &M3, v: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|i| (0..3).map(|k| a[i][k] * v[k]).sum())
}

fn transpose(a: &M3) -> M3 {
    [0, 1, 2].map(|i| [0, 1, 2].map(|j| a[j][i]))
}

/// `R_x(o0) R_y(o1) R_z(o2)` (OpenSim's body-fixed X-Y-Z orientation).
fn xyz_rotation(o: [f64; 3]) -> M3 {
    let (sa, ca) = o[0].sin_cos();
    let (sb, cb) = o[1].sin_cos();
    let (sc, cc) = o[2].sin_cos();
    let rx = [[1.0, 0.0, 0.0], [0.0, ca, -sa], [0.0, sa, ca]];
    let ry = [[cb, 0.0, sb], [0.0, 1.0, 0.0], [-sb, 0.0, cb]];
    let rz = [[cc, -sc, 0.0], [sc, cc, 0.0], [0.0, 0.0, 1.0]];
    mat_mul(&mat_mul(&rx, &ry), &rz)
}

/// The body-fixed X-Y-Z angles of `r` (the inverse of [`xyz_rotation`],
/// the middle angle in [−π/2, π/2]).
fn xyz_angles(r: &M3) -> [f64; 3] {
    let b = r[0][2].clamp(-1.0, 1.0).asin();
    [(-r[1][2]).atan2(r[2][2]), b, (-r[0][1]).atan2(r[0][0])]
}

/// Converts an imported model to a wmido model: bodies welded to the
/// ground (and massless bodies welded to another body) are merged into
/// their parent (through oriented frames too); `CustomJoint`s of one
/// rotation equal to its coordinate and nothing else, and `PinJoint`s,
/// become hinges, other `WeldJoint`s welds, `Slider`, `Universal`,
/// `Gimbal`, `Planar` and other `CustomJoint`s custom joints of the same
/// transform, `Ball`, `Free` and `Scapulothoracic` joints their kinds;
/// joint frames keep their orientation; locked, clamped or non-zero-default
/// coordinates get a `[[coordinate]]`, couplers a `[[coupler]]`, point and weld constraints a
/// `[[point_constraint]]` / `[[weld_constraint]]` on the kept bodies; each
/// `Thelen2003Muscle` becomes a muscle of one bundle whose wrap objects use
/// OpenSim's rules (`path_wrap`); the criterion is Σ a² (OpenSim's static
/// optimization). Every number carries `file` and the element as its source.
///
/// # Errors
/// A [`FileError`] naming the element for what the wmido model cannot
/// represent: a frame on an unknown body, a non-finite orientation, a
/// function of no coordinate that is not a constant, a coupler of unknown
/// coordinates, a massive body welded to a moving body's frame elsewhere
/// than at its origin, a joint tree that is not a tree; then the model
/// rules of [`crate::formats::model::validate_model`].
pub fn to_model_file(
    osim: &OsimModel,
    file: &str,
) -> Result<crate::formats::model::ModelFile, FileError> {
    let mut import = Import {
        osim,
        file,
        bodies: osim.bodies.iter().map(|b| (b.name.as_str(), b)).collect(),
        place: BTreeMap::new(),
    };
    // what the wmido model cannot represent, all of it in one report
    let mut problems = Vec::new();
    let frames = import.check_frames();
    let unknown = frames.iter().any(|e| e.message.starts_with("unknown body"));
    problems.extend(frames);
    if unknown {
        return Err(one_report(file, problems));
    }
    let kept_joints = import.place_bodies()?;
    let mut model_bodies = Vec::new();
    let mut model_joints = Vec::new();
    for j in &kept_joints {
        model_bodies.extend(keep(import.body(j), &mut problems));
        model_joints.extend(keep(import.joint(j), &mut problems));
    }
    let mut wrap_objects = Vec::new();
    for w in &osim.wrap_objects {
        wrap_objects.extend(keep(import.wrap_object(w), &mut problems));
    }
    let mut muscles = Vec::new();
    for m in &osim.muscles {
        muscles.extend(keep(import.muscle(m), &mut problems));
    }
    let (coordinate, coupler) = import.coordinates(&model_joints, &mut problems);
    let mut point_constraint = Vec::new();
    for c in &osim.point_constraints {
        point_constraint.extend(keep(import.point_constraint(c), &mut problems));
    }
    let mut weld_constraint = Vec::new();
    for c in &osim.weld_constraints {
        weld_constraint.extend(keep(import.weld_constraint(c), &mut problems));
    }
    let mut actuator = Vec::new();
    for a in &osim.actuators {
        actuator.extend(keep(import.actuator(a), &mut problems));
    }
    let mut ligament = Vec::new();
    for l in &osim.ligaments {
        ligament.extend(keep(import.ligament(l), &mut problems));
    }
    let mut point_spring = Vec::new();
    for p in &osim.point_springs {
        point_spring.extend(keep(import.point_spring(p), &mut problems));
    }
    let mut bushing = Vec::new();
    for b in &osim.bushings {
        bushing.extend(keep(import.bushing(b), &mut problems));
    }
    if !problems.is_empty() {
        return Err(one_report(file, problems));
    }
    let model = ModelFile {
        model: ModelHeader {
            name: osim.name.clone(),
            description: format!("imported from the OpenSim model {file}"),
            gravity: Num::Sourced {
                value: osim.gravity,
                source: format!("OpenSim model {file}: gravity"),
            },
            default_motion: None,
            source: None,
        },
        body: model_bodies,
        joint: model_joints,
        obstacle: Vec::new(),
        wrap_object: wrap_objects,
        muscle: muscles,
        contact: Vec::new(),
        glenoid: None,
        coordinate,
        coupler,
        point_constraint,
        weld_constraint,
        actuator,
        coordinate_force: osim.coordinate_forces.clone(),
        ligament,
        point_spring,
        bushing,
        criterion: Some(CriterionSpec {
            kind: CriterionKind::Sumsq,
            c1: None,
            c2: None,
            c3: None,
            source: Some("OpenSim static optimization: Σ a², activation exponent 2".into()),
        }),
    };
    crate::formats::model::validate_model(&model, file)?;
    Ok(model)
}

/// A joint's kind, coordinates and what its kind needs.
struct JointShape {
    kind: JointKind,
    axis: Option<[f64; 3]>,
    coordinates: Vec<String>,
    transform: Option<Vec<TransformAxisSpec>>,
    scapulothoracic: Option<ScapulothoracicSpec>,
}

/// The conversion of one imported model: the model, its file (for
/// messages and sources), its bodies by name and where each body ends up.
struct Import<'o> {
    osim: &'o OsimModel,
    file: &'o str,
    bodies: BTreeMap<&'o str, &'o OsimBody>,
    place: BTreeMap<String, Placement>,
}

impl<'o> Import<'o> {
    fn err(&self, line: usize, field: String, message: String) -> FileError {
        FileError {
            file: self.file.to_string(),
            line,
            field,
            message,
        }
    }

    /// The source of a number taken from the element `what`.
    fn src(&self, what: &str) -> Option<String> {
        Some(format!("OpenSim model {}: {what}", self.file))
    }

    /// Every joint frame on a known body, its orientation finite: the
    /// frames that are not.
    fn check_frames(&self) -> Vec<FileError> {
        let mut out = Vec::new();
        for j in &self.osim.joints {
            for (f, which) in [(&j.parent, "parent"), (&j.child, "child")] {
                if !f.orientation.iter().all(|v| v.is_finite()) {
                    out.push(self.err(
                        j.line,
                        format!("Joint `{}`/{which} frame", j.name),
                        "orientation is not finite".into(),
                    ));
                }
                if f.body != "ground" && !self.bodies.contains_key(f.body.as_str()) {
                    out.push(self.err(
                        j.line,
                        format!("Joint `{}`/{which} frame", j.name),
                        format!("unknown body or frame `{}`", f.body),
                    ));
                }
            }
        }
        out
    }

    /// Walks the joint tree from the ground and places every body: merged
    /// into its parent (a weld to the ground, or a massless body welded to
    /// another) or kept; returns the joints of the kept bodies.
    fn place_bodies(&mut self) -> Result<Vec<&'o OsimJoint>, FileError> {
        let osim = self.osim;
        self.place.insert(
            "ground".into(),
            Placement {
                target: "ground".into(),
                offset: [0.0; 3],
                rotation: None,
            },
        );
        let mut kept_joints: Vec<&OsimJoint> = Vec::new();
        let mut pending: Vec<&OsimJoint> = osim.joints.iter().collect();
        while !pending.is_empty() {
            let before = pending.len();
            let mut rest = Vec::new();
            for j in pending {
                let Some(parent) = self.place.get(&j.parent.body).cloned() else {
                    rest.push(j);
                    continue;
                };
                if self.place.contains_key(&j.child.body) {
                    return Err(self.err(
                        j.line,
                        format!("Joint `{}`", j.name),
                        format!("body `{}` has two parent joints", j.child.body),
                    ));
                }
                let child = self.bodies[j.child.body.as_str()];
                let merge = matches!(j.kind, OsimJointKind::Weld)
                    && (parent.target == "ground" || child.mass == 0.0);
                let oriented = |f: &OffsetFrame| f.orientation.iter().any(|v| *v != 0.0);
                if merge && (parent.rotation.is_some() || oriented(&j.parent) || oriented(&j.child))
                {
                    // X_target,child = X_target,parent · X_parent,F · X_child,M⁻¹
                    let rp = parent.rotation.unwrap_or(IDENTITY3);
                    let r = mat_mul(
                        &mat_mul(&rp, &xyz_rotation(j.parent.orientation)),
                        &transpose(&xyz_rotation(j.child.orientation)),
                    );
                    let tp = mat_vec(&rp, j.parent.translation);
                    let tc = mat_vec(&r, j.child.translation);
                    self.place.insert(
                        child.name.clone(),
                        Placement {
                            target: parent.target.clone(),
                            offset: [0, 1, 2].map(|k| parent.offset[k] + tp[k] - tc[k]),
                            rotation: Some(r),
                        },
                    );
                } else if merge {
                    // x_target = parent.offset + Tp − Tc + x_child
                    let o = [0, 1, 2].map(|k| {
                        parent.offset[k] + j.parent.translation[k] - j.child.translation[k]
                    });
                    self.place.insert(
                        child.name.clone(),
                        Placement {
                            target: parent.target.clone(),
                            offset: o,
                            rotation: None,
                        },
                    );
                } else {
                    self.place.insert(
                        child.name.clone(),
                        Placement {
                            target: child.name.clone(),
                            offset: [0.0; 3],
                            rotation: None,
                        },
                    );
                    kept_joints.push(j);
                }
            }
            if rest.len() == before {
                let j = rest[0];
                return Err(self.err(
                    j.line,
                    format!("Joint `{}`", j.name),
                    format!("parent `{}` is not connected to the ground", j.parent.body),
                ));
            }
            pending = rest;
        }
        Ok(kept_joints)
    }

    /// Where the point `x` of `body` ends up: the kept body (or the
    /// ground) and the point in its frame.
    fn placed(
        &self,
        body: &str,
        x: [f64; 3],
        line: usize,
        what: &str,
    ) -> Result<(String, [f64; 3]), FileError> {
        let p = self.place.get(body).ok_or_else(|| {
            self.err(
                line,
                what.to_string(),
                format!("body `{body}` has no joint to the ground"),
            )
        })?;
        let x = match &p.rotation {
            Some(r) => mat_vec(r, x),
            None => x,
        };
        Ok((p.target.clone(), [0, 1, 2].map(|k| p.offset[k] + x[k])))
    }

    /// A frame of `body` with orientation `o` (body-fixed X-Y-Z, rad), as
    /// an orientation in the body it is merged into.
    fn placed_orientation(&self, body: &str, o: [f64; 3]) -> [f64; 3] {
        match self.place.get(body).and_then(|p| p.rotation) {
            Some(r) => xyz_angles(&mat_mul(&r, &xyz_rotation(o))),
            None => o,
        }
    }

    /// The kept child body of `j` (products of inertia when not zero).
    fn body(&self, j: &OsimJoint) -> Result<Body, FileError> {
        let b = self.bodies[j.child.body.as_str()];
        let what = format!("Body `{}`", b.name);
        let products = [b.inertia[3], b.inertia[4], b.inertia[5]];
        Ok(Body {
            name: sp(b.name.clone()),
            mass: sp(Num::Plain(b.mass)),
            com: Num::Plain(b.mass_center),
            inertia: sp(Num::Plain([b.inertia[0], b.inertia[1], b.inertia[2]])),
            products: (products != [0.0; 3]).then_some(Num::Plain(products)),
            source: self.src(&what),
        })
    }

    /// The joint `j` to a kept body.
    fn joint(&self, j: &OsimJoint) -> Result<Joint, FileError> {
        let b = self.bodies[j.child.body.as_str()];
        let jwhat = format!("Joint `{}`", j.name);
        let (parent, parent_location) =
            self.placed(&j.parent.body, j.parent.translation, j.line, &jwhat)?;
        let shape = self.joint_kind(j, &jwhat)?;
        let orientation = |o: [f64; 3]| (o != [0.0; 3]).then_some(Num::Plain(o));
        Ok(Joint {
            name: sp(j.name.clone()),
            kind: shape.kind,
            parent: sp(parent),
            child: sp(b.name.clone()),
            parent_location: Num::Plain(parent_location),
            child_location: Num::Plain(j.child.translation),
            axis: shape.axis.map(sp),
            coordinates: sp(shape.coordinates),
            sequence: None,
            parent_orientation: orientation(
                self.placed_orientation(&j.parent.body, j.parent.orientation),
            ),
            child_orientation: orientation(j.child.orientation),
            transform: shape.transform.map(sp),
            scapulothoracic: shape.scapulothoracic,
        })
    }

    /// A joint's kind and what the kind needs: a weld; a hinge for a pin
    /// (about z) or a custom joint of one rotation equal to its coordinate
    /// and nothing else; OpenSim's other joints as `custom` joints of the
    /// same motion, or as `ball`, `free`, `scapulothoracic`.
    fn joint_kind(&self, j: &OsimJoint, jwhat: &str) -> Result<JointShape, FileError> {
        let names: Vec<String> = j.coordinates.iter().map(|c| c.name.clone()).collect();
        let shape = |kind, coordinates| JointShape {
            kind,
            axis: None,
            coordinates,
            transform: None,
            scapulothoracic: None,
        };
        // a custom transform of built-in axes: (axis index, mobility) per
        // rotation1..3, translation1..3
        let builtin = |slots: [Option<usize>; 6]| -> JointShape {
            let e = |k: usize| [0, 1, 2].map(|i| if i == k { 1.0 } else { 0.0 });
            let axes = [0, 1, 2, 0, 1, 2];
            let transform = (0..6)
                .map(|i| TransformAxisSpec {
                    axis: e(axes[i]),
                    coordinate: slots[i].map(|m| names[m].clone()),
                    function: match slots[i] {
                        Some(_) => Function::Linear {
                            slope: 1.0,
                            intercept: 0.0,
                        },
                        None => Function::Constant(0.0),
                    },
                })
                .collect();
            JointShape {
                transform: Some(transform),
                ..shape(JointKind::Custom, names.clone())
            }
        };
        Ok(match &j.kind {
            OsimJointKind::Weld => shape(JointKind::Weld, Vec::new()),
            OsimJointKind::Pin => JointShape {
                axis: Some([0.0, 0.0, 1.0]),
                ..shape(JointKind::Hinge, names.clone())
            },
            OsimJointKind::Ball => shape(JointKind::Ball, names.clone()),
            OsimJointKind::Free => shape(JointKind::Free, names.clone()),
            OsimJointKind::Slider => builtin([None, None, None, Some(0), None, None]),
            OsimJointKind::Universal => builtin([Some(0), Some(1), None, None, None, None]),
            OsimJointKind::Gimbal => builtin([Some(0), Some(1), Some(2), None, None, None]),
            OsimJointKind::Planar => {
                // rotation1 about z, then x, y translations
                let mut s = builtin([Some(0), None, None, Some(1), Some(2), None]);
                if let Some(t) = s.transform.as_mut() {
                    t[0].axis = [0.0, 0.0, 1.0];
                    t[1].axis = [1.0, 0.0, 0.0];
                    t[2].axis = [0.0, 1.0, 0.0];
                }
                s
            }
            OsimJointKind::Scapulothoracic {
                radii,
                winging_origin,
                winging_direction,
            } => JointShape {
                scapulothoracic: Some(ScapulothoracicSpec {
                    radii: *radii,
                    winging_origin: *winging_origin,
                    winging_direction: *winging_direction,
                }),
                ..shape(JointKind::Scapulothoracic, names.clone())
            },
            OsimJointKind::Custom(axes) => {
                let zero = |t: &TransformAxis| t.function.as_constant() == Some(0.0);
                let identity = |t: &TransformAxis| {
                    t.coordinate.is_some()
                        && matches!(
                            t.function,
                            Function::Linear {
                                slope,
                                intercept
                            } if slope == 1.0 && intercept == 0.0
                        )
                };
                let nonzero: Vec<usize> = (0..6).filter(|&i| !zero(&axes[i])).collect();
                match nonzero.as_slice() {
                    // nothing moves: a weld (as before; its coordinates
                    // drive nothing)
                    [] => shape(JointKind::Weld, Vec::new()),
                    [i] if *i < 3 && identity(&axes[*i]) => JointShape {
                        axis: Some(axes[*i].axis),
                        ..shape(
                            JointKind::Hinge,
                            vec![axes[*i].coordinate.clone().expect("identity")],
                        )
                    },
                    _ => {
                        if let Some(t) = axes
                            .iter()
                            .find(|t| t.coordinate.is_none() && t.function.as_constant().is_none())
                        {
                            return Err(self.err(
                                j.line,
                                format!("{jwhat}/SpatialTransform"),
                                format!(
                                    "a function of no coordinate must be a constant ({:?})",
                                    t.function
                                ),
                            ));
                        }
                        let transform = axes
                            .iter()
                            .map(|t| TransformAxisSpec {
                                axis: t.axis,
                                coordinate: t.coordinate.clone(),
                                function: t.function.clone(),
                            })
                            .collect();
                        JointShape {
                            transform: Some(transform),
                            ..shape(JointKind::Custom, names.clone())
                        }
                    }
                }
            }
        })
    }

    /// The kept joints' coordinates that are locked or have a clamped
    /// range or a non-zero default, and the couplers between them.
    fn coordinates(
        &self,
        kept: &[Joint],
        problems: &mut Vec<FileError>,
    ) -> (Vec<CoordinateSpec>, Vec<CouplerSpec>) {
        let kept_names: Vec<&str> = kept
            .iter()
            .flat_map(|j| j.coordinates.get_ref().iter().map(String::as_str))
            .collect();
        let mut specs = Vec::new();
        for c in self.osim.joints.iter().flat_map(|j| &j.coordinates) {
            if !kept_names.contains(&c.name.as_str()) {
                continue;
            }
            if c.locked || c.clamped || c.default_value != 0.0 {
                specs.push(CoordinateSpec {
                    name: sp(c.name.clone()),
                    default: c.default_value,
                    locked: c.locked,
                    range: Some(c.range),
                    clamped: c.clamped,
                });
            }
        }
        let mut couplers = Vec::new();
        for k in &self.osim.couplers {
            let missing: Vec<&str> = [k.dependent.as_str(), k.independent.as_str()]
                .into_iter()
                .filter(|n| !kept_names.contains(n))
                .collect();
            if !missing.is_empty() {
                problems.push(self.err(
                    k.line,
                    format!("CoordinateCouplerConstraint `{}`", k.name),
                    format!("unknown coordinate `{}`", missing.join("`, `")),
                ));
                continue;
            }
            couplers.push(CouplerSpec {
                dependent: sp(k.dependent.clone()),
                independent: sp(k.independent.clone()),
                function: k.function.clone(),
                scale: k.scale,
            });
        }
        (specs, couplers)
    }

    /// A point constraint, its points on the kept bodies.
    fn point_constraint(&self, c: &OsimPointConstraint) -> Result<PointConstraintSpec, FileError> {
        let what = format!("PointConstraint `{}`", c.name);
        let (body_1, location_1) = self.placed(&c.body_1, c.location_1, c.line, &what)?;
        let (body_2, location_2) = self.placed(&c.body_2, c.location_2, c.line, &what)?;
        Ok(PointConstraintSpec {
            name: sp(c.name.clone()),
            body_1: sp(body_1),
            location_1: Num::Plain(location_1),
            body_2: sp(body_2),
            location_2: Num::Plain(location_2),
            source: self.src(&what),
        })
    }

    /// A direction `d` of `body`'s frame in the frame of the body it is
    /// merged into.
    fn placed_direction(&self, body: &str, d: [f64; 3]) -> [f64; 3] {
        match self.place.get(body).and_then(|p| p.rotation) {
            Some(r) => mat_vec(&r, d),
            None => d,
        }
    }

    /// An actuator on the kept bodies: a body-fixed point or direction of
    /// a merged body moved into the body it is merged into; global ones
    /// kept.
    fn actuator(&self, a: &OsimActuator) -> Result<ActuatorSpec, FileError> {
        let what = format!("actuator `{}`", a.name);
        let err = |field: &str, message: String| FileError {
            file: a.file.clone(),
            line: a.line,
            field: format!("{what}/{field}"),
            message,
        };
        let spec = actuator_spec(
            a,
            |_, body, x| {
                self.placed(body, x, a.line, &what)
                    .map_err(|e| err("body", e.message))
            },
            |body, d| self.placed_direction(body, d),
        )?;
        if let (Some(ta), Some(tb)) = (&spec.body_a, &spec.body_b) {
            if ta.get_ref() == tb.get_ref() {
                let OsimActuation::Torque { body_a, body_b, .. } = &a.actuation else {
                    unreachable!("only a torque actuator has two bodies")
                };
                return Err(err(
                    "bodyB",
                    format!("`{body_a}` and `{body_b}` are one rigid body here (welded): the couples cancel"),
                ));
            }
        }
        Ok(spec)
    }

    /// A weld constraint, its frames on the kept bodies.
    fn weld_constraint(&self, c: &OsimWeldConstraint) -> Result<WeldConstraintSpec, FileError> {
        let what = format!("WeldConstraint `{}`", c.name);
        let frame = |f: &OffsetFrame| -> Result<(String, [f64; 3], [f64; 3]), FileError> {
            let (body, location) = self.placed(&f.body, f.translation, c.line, &what)?;
            Ok((
                body,
                location,
                self.placed_orientation(&f.body, f.orientation),
            ))
        };
        let (body_1, location_1, orientation_1) = frame(&c.frame_1)?;
        let (body_2, location_2, orientation_2) = frame(&c.frame_2)?;
        Ok(WeldConstraintSpec {
            name: sp(c.name.clone()),
            body_1: sp(body_1),
            location_1: Num::Plain(location_1),
            orientation_1: Num::Plain(orientation_1),
            body_2: sp(body_2),
            location_2: Num::Plain(location_2),
            orientation_2: Num::Plain(orientation_2),
            source: self.src(&what),
        })
    }

    /// An OpenSim wrap object on its kept body.
    fn wrap_object(&self, w: &OsimWrapObject) -> Result<WrapObject, FileError> {
        let what = format!("WrapObject `{}`", w.name);
        let (body, translation) = self.placed(&w.body, w.translation, w.line, &what)?;
        let (kind, radius, length, radii) = match w.shape {
            WrapShape::Cylinder { radius, length } => {
                (WrapObjectKind::Cylinder, Some(radius), Some(length), None)
            }
            WrapShape::Ellipsoid { radii } => (WrapObjectKind::Ellipsoid, None, None, Some(radii)),
            WrapShape::Sphere { radius } => (WrapObjectKind::Sphere, Some(radius), None, None),
        };
        let quadrant = w.quadrant.map(|q| {
            format!(
                "{}{}",
                if q.sign < 0.0 { "-" } else { "+" },
                ["x", "y", "z"][q.axis]
            )
        });
        Ok(WrapObject {
            name: sp(w.name.clone()),
            kind,
            body: sp(body),
            translation: Num::Plain(translation),
            xyz_body_rotation_deg: Num::Plain(
                self.placed_orientation(&w.body, w.xyz_body_rotation)
                    .map(f64::to_degrees),
            ),
            radius: radius.map(|r| sp(Num::Plain(r))),
            length: length.map(|l| sp(Num::Plain(l))),
            radii: radii.map(|r| sp(Num::Plain(r))),
            quadrant: quadrant.map(sp),
            source: self.src(&what),
        })
    }

    /// A muscle as a muscle of one bundle (its class kept when it is not a
    /// `Thelen2003Muscle`, `Millard2012EquilibriumMuscle` or
    /// `DeGrooteFregly2016Muscle`: wmido does not model its force yet).
    fn ligament(&self, l: &OsimLigament) -> Result<LigamentSpec, FileError> {
        let what = format!("Ligament `{}`", l.name);
        let (points, path_wrap) = self.path((&l.points, &l.wraps), l.line, &what)?;
        Ok(LigamentSpec {
            name: sp(l.name.clone()),
            resting_length: sp(l.resting_length),
            pcsa_force: sp(l.pcsa_force),
            force_length_curve: l.curve.clone(),
            points: sp(points),
            path_wrap,
            source: self.src(&what),
        })
    }

    fn bushing(&self, b: &OsimBushing) -> Result<BushingSpec, FileError> {
        let what = format!("BushingForce `{}`", b.name);
        let frame = |f: &OffsetFrame| -> Result<(String, [f64; 3], [f64; 3]), FileError> {
            let (body, location) = self.placed(&f.body, f.translation, b.line, &what)?;
            Ok((
                body,
                location,
                self.placed_orientation(&f.body, f.orientation),
            ))
        };
        let (body_1, location_1, orientation_1) = frame(&b.frames[0])?;
        let (body_2, location_2, orientation_2) = frame(&b.frames[1])?;
        Ok(BushingSpec {
            name: sp(b.name.clone()),
            body_1: sp(body_1),
            location_1,
            orientation_1,
            body_2: sp(body_2),
            location_2,
            orientation_2,
            rotational_stiffness: b.stiffness[0],
            translational_stiffness: b.stiffness[1],
            rotational_damping: b.damping[0],
            translational_damping: b.damping[1],
            source: self.src(&what),
        })
    }

    fn point_spring(&self, p: &OsimPointSpring) -> Result<PointSpringSpec, FileError> {
        let what = format!("PointToPointSpring `{}`", p.name);
        let (body1, point1) = self.placed(&p.bodies[0], p.points[0], p.line, &what)?;
        let (body2, point2) = self.placed(&p.bodies[1], p.points[1], p.line, &what)?;
        Ok(PointSpringSpec {
            name: sp(p.name.clone()),
            body1: sp(body1),
            point1,
            body2: sp(body2),
            point2,
            stiffness: p.stiffness,
            rest_length: p.rest_length,
            source: self.src(&what),
        })
    }

    /// A `GeometryPath`'s points and wraps (of `what`, at `line`) as a
    /// bundle's or a ligament's `points` and `path_wrap`, on the bodies
    /// they are merged into.
    fn path(
        &self,
        (points, wraps): (&[OsimPathPoint], &[OsimPathWrap]),
        line: usize,
        what: &str,
    ) -> Result<(Vec<PathPointSpec>, Vec<PathWrapSpec>), FileError> {
        let mut specs = Vec::new();
        for point in points {
            specs.push(match point {
                OsimPathPoint::Fixed { body, location } => {
                    let (b, p) = self.placed(body, *location, line, what)?;
                    PathPointSpec {
                        body: sp(b),
                        position: Some(Num::Plain(p)),
                        active: None,
                        moving: None,
                    }
                }
                OsimPathPoint::Conditional {
                    body,
                    location,
                    coordinate,
                    range,
                } => {
                    let (b, p) = self.placed(body, *location, line, what)?;
                    PathPointSpec {
                        body: sp(b),
                        position: Some(Num::Plain(p)),
                        active: Some(ActiveRange {
                            coordinate: sp(coordinate.clone()),
                            range: *range,
                        }),
                        moving: None,
                    }
                }
                OsimPathPoint::Moving {
                    body,
                    coordinate,
                    functions,
                    clamp,
                } => {
                    let (b, offset) = self.placed(body, [0.0; 3], line, what)?;
                    let [x, y, z] = (**functions).clone();
                    match coordinate {
                        Some(c) if offset == [0.0; 3] => PathPointSpec {
                            body: sp(b),
                            position: None,
                            active: None,
                            moving: Some(MovingPoint {
                                coordinate: sp(c.clone()),
                                x,
                                y,
                                z,
                                clamp: *clamp,
                            }),
                        },
                        Some(_) => {
                            return Err(self.err(
                                line,
                                format!("{what}/MovingPathPoint"),
                                format!("a moving path point on `{body}`, which is merged into `{b}` at an offset, is not supported"),
                            ))
                        }
                        // no coordinate: fixed at the functions' values at 0
                        None => PathPointSpec {
                            body: sp(b),
                            position: Some(Num::Plain({
                                let v = [x, y, z].map(|f| f.eval(0.0)[0]);
                                [0, 1, 2].map(|k| offset[k] + v[k])
                            })),
                            active: None,
                            moving: None,
                        },
                    }
                }
            });
        }
        let n = specs.len();
        let mut path_wrap = Vec::new();
        for w in wraps {
            if !self.osim.wrap_objects.iter().any(|o| o.name == w.object) {
                return Err(self.err(
                    line,
                    format!("{what}/PathWrap"),
                    format!("unknown wrap object `{}`", w.object),
                ));
            }
            let first = if w.range[0] < 1 {
                0
            } else {
                (w.range[0] - 1) as usize
            };
            let last = if w.range[1] < 1 {
                n - 1
            } else {
                (w.range[1] - 1) as usize
            };
            let Some(method) = WrapMethod::parse(&w.method) else {
                return Err(self.err(
                    line,
                    format!("{what}/PathWrap/method"),
                    format!("unknown method `{}` (hybrid, midpoint or axial)", w.method),
                ));
            };
            path_wrap.push(PathWrapSpec {
                object: sp(w.object.clone()),
                first: Some(sp(first)),
                last: Some(sp(last)),
                method,
            });
        }
        Ok((specs, path_wrap))
    }

    fn muscle(&self, m: &OsimMuscle) -> Result<Muscle, FileError> {
        let what = format!("{} `{}`", m.class, m.name);
        let (points, path_wrap) = self.path((&m.points, &m.wraps), m.line, &what)?;
        let thelen = m.class == "Thelen2003Muscle";
        let modelled = thelen || m.millard.is_some() || m.degroote.is_some();
        let pcsa = m.max_isometric_force / SPECIFIC_TENSION_PA;
        let ours = "our choice: F0 / 0.25 MPa (PCSA), PCSA · l_opt (volume)".to_string();
        Ok(Muscle {
            name: sp(m.name.clone()),
            bundle: vec![crate::formats::model::Bundle {
                name: sp(m.name.clone()),
                f0: sp(Num::Plain(m.max_isometric_force)),
                optimal_fibre_length: sp(Num::Plain(m.optimal_fiber_length)),
                tendon_slack_length: sp(Num::Plain(m.tendon_slack_length)),
                pennation_deg: sp(Num::Plain(m.pennation_angle_at_optimal.to_degrees())),
                volume: sp(Num::Sourced {
                    value: pcsa * m.optimal_fiber_length,
                    source: ours.clone(),
                }),
                pcsa: sp(Num::Sourced {
                    value: pcsa,
                    source: ours,
                }),
                points: sp(points),
                wrap: Vec::new(),
                path_wrap,
                thelen: thelen.then_some(ThelenShape {
                    kshape_active: m.kshape_active,
                    af: m.af,
                    flen: m.flen,
                    max_contraction_velocity: m.max_contraction_velocity,
                }),
                millard: m.millard,
                degroote: m.degroote,
                opensim_muscle: (!modelled).then(|| sp(m.class.clone())),
                min_control: (m.controls[0] != 0.0).then(|| sp(m.controls[0])),
                max_control: (m.controls[1] != 1.0).then(|| sp(m.controls[1])),
                source: self.src(&what),
            }],
            source: None,
        })
    }
}

#[cfg(test)]
mod read_function_tests {
    use super::*;

    /// `read_function` on the one element of `xml` (owner `j/a`).
    fn read(xml: &str) -> Result<Function, FileError> {
        let doc = Document::parse(xml).unwrap();
        let r = Reader {
            file: "f.osim",
            doc: &doc,
            found: Default::default(),
        };
        read_function(&r, doc.root_element(), "j/a")
    }

    #[test]
    fn spline_tags_read_as_opensim_reads_them() {
        let knots = "<x>0 1 3</x><y>1 2 10</y>";
        for tag in ["SimmSpline", "NaturalCubicSpline", "natCubicSpline"] {
            let f = read(&format!("<{tag} name=\"s\">{knots}</{tag}>")).unwrap();
            let want = Function::simm_spline(vec![0.0, 1.0, 3.0], vec![1.0, 2.0, 10.0]).unwrap();
            assert_eq!(f, want, "{tag}");
        }
        let e = read("<SimmSpline>\n<x>0 2 1</x><y>1 2 3</y></SimmSpline>").unwrap_err();
        assert_eq!(
            e.to_string(),
            "f.osim:1: j/a/SimmSpline: SimmSpline: x must increase strictly, but x[1] = 2 and x[2] = 1"
        );
        let e = read("<SimmSpline><x>0 1</x></SimmSpline>").unwrap_err();
        assert_eq!(e.field, "SimmSpline/y");
    }

    #[test]
    fn piecewise_linear_and_gcv_spline_read_with_their_properties() {
        let f =
            read("<PiecewiseLinearFunction><x>0 1 3</x><y>1 2 10</y></PiecewiseLinearFunction>")
                .unwrap();
        assert_eq!(f.eval(2.0), [6.0, 4.0, 0.0]);
        let knots = "<x>0 0.5 1 1.5 2 2.5</x><y>0 1 4 9 16 25</y>";
        let f = read(&format!(
            "<GCVSpline><half_order>3</half_order><error_variance>0</error_variance>{knots}<weights>1 1 1 1 1 1</weights><coefficients>0 0 0 0 0 0</coefficients></GCVSpline>"
        ))
        .unwrap();
        let xs = vec![0.0, 0.5, 1.0, 1.5, 2.0, 2.5];
        let ys = vec![0.0, 1.0, 4.0, 9.0, 16.0, 25.0];
        assert_eq!(f, Function::gcv_spline(5, xs, ys).unwrap());
        let e = read(&format!("<GCVSpline>{knots}</GCVSpline>")).unwrap_err();
        assert_eq!(
            (e.field.as_str(), e.message.as_str()),
            (
                "j/a/GCVSpline/half_order",
                "half_order 0: expected 1, 2, 3 or 4 (degree 1, 3, 5 or 7)"
            )
        );
        let e = read(&format!(
            "<GCVSpline><half_order>3</half_order><error_variance>-1</error_variance>{knots}</GCVSpline>"
        ))
        .unwrap_err();
        assert!(
            e.message
                .starts_with("error_variance -1: a smoothing GCVSpline"),
            "{e}"
        );
        let e = read(&format!(
            "<GCVSpline><half_order>2</half_order>{knots}<weights>1 2 1 1 1 1</weights></GCVSpline>"
        ))
        .unwrap_err();
        assert!(e.message.starts_with("weights other than 1"), "{e}");
        // too few knots for the degree: the constructor's message, placed
        let e = read("<GCVSpline><half_order>3</half_order><x>0 1 2</x><y>0 1 2</y></GCVSpline>")
            .unwrap_err();
        assert_eq!(e.message, "GCVSpline: 3 knots, at least 6 needed");
    }
}
