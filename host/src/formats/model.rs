//! The model file: a human-editable TOML description of a musculoskeletal
//! model in which every number can carry its source.
//!
//! Units are SI throughout (m, kg, kg·m², N, s, m³, m²); angles in model
//! files are in degrees and say so in their field names (`_deg`). A number is
//! written either plainly (`mass = 2.0`) or with its source
//! (`mass = { value = 2.0, source = "de Leva 1996, Table 4" }`); a table may
//! also carry a `source` that applies to all its plain numbers. What is our
//! own choice says so in its source (`"our choice"`).
//!
//! ```toml
//! [model]
//! name = "arm2d"
//! gravity = { value = [0.0, -9.81, 0.0], source = "standard gravity" }
//!
//! [[body]]
//! name = "humerus"
//! mass = 2.0
//! com = [0.0, -0.15, 0.0]            # m, body frame
//! inertia = [0.015, 0.002, 0.015]    # kg·m², principal, about the COM
//! source = "our choice (round adult figures)"
//!
//! [[joint]]
//! name = "shoulder"
//! kind = "hinge"                      # spherical | hinge | weld | custom | ball | free | scapulothoracic
//! parent = "ground"
//! child = "humerus"
//! parent_location = [0.0, 0.0, 0.0]  # m, parent frame
//! child_location = [0.0, 0.0, 0.0]   # m, child frame
//! axis = [0.0, 0.0, 1.0]             # hinge only
//! coordinates = ["shoulder_elevation"]
//!
//! [[obstacle]]
//! name = "humeral_head"
//! kind = "sphere"                     # sphere | cylinder
//! body = "humerus"
//! centre = [0.0, 0.0, 0.0]
//! radius = 0.025
//!
//! [[muscle]]
//! name = "deltoid"
//! [[muscle.bundle]]
//! name = "deltoid_middle"
//! f0 = 900.0                          # N
//! optimal_fibre_length = 0.10         # m
//! tendon_slack_length = 0.05          # m
//! pennation_deg = 15.0
//! volume = 3.0e-4                     # m³
//! pcsa = 3.0e-3                       # m²
//! min_control = 0.0                   # activation bounds (OpenSim's
//! max_control = 1.0                   # min/max_control), default 0 and 1
//! points = [
//!   { body = "ground", position = [0.03, 0.06, 0.0] },
//!   { body = "humerus", position = [0.02, -0.12, 0.0] },
//! ]
//! wrap = [{ obstacle = "humeral_head", segment = 0 }]
//! ```
//!
//! Models imported from OpenSim ([`crate::formats::osim`]) use wrap objects with
//! OpenSim's rules ([`crate::biomech::path_wrap`]) instead of obstacles:
//!
//! ```toml
//! [[wrap_object]]
//! name = "TRI"
//! kind = "cylinder"                   # cylinder | ellipsoid | sphere
//! body = "r_humerus"
//! translation = [0.0028, -0.2919, -0.0069]
//! xyz_body_rotation_deg = [-8.03, -0.36, 8.88]
//! radius = 0.016
//! length = 0.05
//! quadrant = "all"                    # or "+x", "-y", …
//!
//! # in a bundle: the object may wrap any segment from point 0 to point 4
//! # (method: hybrid, the default, midpoint or axial; ellipsoids only)
//! path_wrap = [{ object = "TRI", first = 0, last = 4, method = "hybrid" }]
//! thelen = { kshape_active = 0.5, af = 0.3, flen = 1.8, max_contraction_velocity = 10.0 }
//! # or, for an OpenSim Millard2012EquilibriumMuscle (every field optional,
//! # OpenSim's defaults otherwise; see `MillardShape`):
//! # millard = { fiber_damping = 0.1, ignore_tendon_compliance = false,
//! #   active_force_length = { minimum_value = 0.0 },
//! #   force_velocity = { max_eccentric_velocity_force_multiplier = 1.4 } }
//! ```
//!
//! OpenSim's joints ([`JointKind`]) state the orientation of the joint
//! frames beside their locations, and `custom` joints their spatial
//! transform, six axes in OpenSim's order (rotation1..3, translation1..3),
//! each a unit-free axis of the parent joint frame, at most one coordinate
//! and a [`Function`] of it (rad or m); the coordinates and their
//! couplers may have metadata:
//!
//! ```toml
//! [[body]]                            # products of inertia, OpenSim's order
//! products = [0.0, 0.0, 0.0]          # [Ixy, Ixz, Iyz], kg·m², tensor entries
//!
//! [[joint]]
//! name = "knee_r"
//! kind = "custom"
//! parent = "femur_r"
//! child = "tibia_r"
//! parent_location = [0.0, 0.0, 0.0]
//! child_location = [0.0, 0.0, 0.0]
//! parent_orientation = [0.0, 0.0, 0.0]   # rad, body-fixed X-Y-Z
//! child_orientation = [0.0, 0.0, 0.0]    # rad, body-fixed X-Y-Z
//! coordinates = ["knee_angle_r"]         # in order of first use by the axes
//! transform = [
//!   { axis = [0.0, 0.0, 1.0], coordinate = "knee_angle_r", function = { linear = [1.0, 0.0] } },
//!   { axis = [1.0, 0.0, 0.0], function = { constant = 0.0 } },
//!   { axis = [0.0, 1.0, 0.0], function = { constant = 0.0 } },
//!   { axis = [1.0, 0.0, 0.0], coordinate = "knee_angle_r", function = { polynomial = [0.01, 0.0] } },
//!   { axis = [0.0, 1.0, 0.0], function = { constant = 0.0 } },
//!   { axis = [0.0, 0.0, 1.0], function = { constant = 0.0 } },
//! ]
//!
//! [[joint]]                           # OpenSim's ScapulothoracicJoint
//! kind = "scapulothoracic"            # coordinates: abduction, elevation, upward rotation, winging
//! scapulothoracic = { radii = [0.083, 0.2, 0.083], winging_origin = [0.0, 0.0], winging_direction = 0.0 }
//!
//! [[coordinate]]                      # optional, per coordinate
//! name = "knee_angle_r"
//! default = 0.0                       # rad or m
//! locked = false                      # true: held at `default`
//! range = [-2.0, 0.1]
//! clamped = true                      # a motion outside `range` is warned about
//!
//! [[coupler]]                         # q_dependent = scale · f(q_independent)
//! dependent = "knee_angle_r_beta"
//! independent = "knee_angle_r"
//! function = { linear = [1.0, 0.0] }
//! scale = 1.0
//!
//! [[point_constraint]]                # OpenSim's PointConstraint (Simbody's Ball)
//! name = "AC"
//! body_1 = "clavicle"
//! location_1 = [-0.02924, 0.02024, 0.12005]   # m, body_1's frame
//! body_2 = "scapula"
//! location_2 = [-0.01357, 0.00011, -0.01523]  # m, body_2's frame
//!
//! [[weld_constraint]]                 # OpenSim's WeldConstraint (Simbody's Weld)
//! name = "weld"
//! body_1 = "ground"
//! location_1 = [0.0, 0.0, 0.0]        # m, frame 1's origin in body_1
//! orientation_1 = [0.0, 0.0, 0.0]     # rad, body-fixed X-Y-Z, frame 1 in body_1
//! body_2 = "block"
//! location_2 = [0.0, 0.0, 0.0]
//! orientation_2 = [0.0, 0.0, 0.0]
//!
//! [[actuator]]                        # OpenSim's CoordinateActuator
//! name = "elbow_reserve"
//! kind = "coordinate"
//! coordinate = "r_elbow_flex"
//! optimal_force = 10.0                # N·m (or N) per unit control
//! min_control = -1.0                  # default -inf, as OpenSim's actuators
//! max_control = 1.0                   # default inf
//!
//! [[actuator]]                        # OpenSim's TorqueActuator
//! name = "shoulder_torque"
//! kind = "torque"
//! body_a = "r_humerus"                # the couple +T acts on body_a
//! body_b = "ground"                   # and −T on body_b (default ground)
//! axis = [0.0, 0.0, 1.0]              # unit after normalizing
//! torque_is_global = true             # axis in ground (true) or body_a
//! optimal_force = 10.0
//!
//! [[actuator]]                        # OpenSim's PointActuator
//! name = "push"
//! kind = "point"
//! body = "r_ulna_radius_hand"
//! point = [0.0, -0.2, 0.0]            # m, in body (or ground when point_is_global)
//! point_is_global = false
//! direction = [1.0, 0.0, 0.0]         # in body (or ground when force_is_global)
//! force_is_global = false
//! optimal_force = 50.0                # N per unit control
//! ```
//!
//! A constraint's force is an unknown of the equations of motion (see
//! [`crate::biomech::assembly`]); the motion must satisfy the constraint
//! (as an OpenSim motion does), wmido does not assemble it.
//!
//! Errors name the file, the line and the field, and say what was expected.

use std::collections::BTreeMap;
use std::ops::Range;
use std::path::Path;

use serde::Deserialize;

use crate::formats::expression::{Expression, ExpressionError};
use crate::formats::file_error::read_text;
pub use crate::formats::file_error::FileError;
pub use crate::formats::function::Function;
use toml::Spanned;

/// A number, or a number with its source.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(untagged)]
pub enum Num<T> {
    /// A plain value (its source is the enclosing table's `source`).
    Plain(T),
    /// A value with its source.
    Sourced {
        /// The value.
        value: T,
        /// Where it comes from (paper, dataset), or "our choice".
        source: String,
    },
}

impl<T: Copy> Num<T> {
    /// The value.
    pub fn value(&self) -> T {
        match self {
            Num::Plain(v) | Num::Sourced { value: v, .. } => *v,
        }
    }
    /// The number's own source, if it has one.
    pub fn source(&self) -> Option<&str> {
        match self {
            Num::Plain(_) => None,
            Num::Sourced { source, .. } => Some(source),
        }
    }
}

/// `[model]`: name and global constants.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelHeader {
    /// Model name.
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// Gravity in the ground frame, m/s².
    pub gravity: Num<[f64; 3]>,
    /// The model's default motion, relative to the model file.
    #[serde(default)]
    pub default_motion: Option<String>,
    /// Source of the table's plain numbers.
    #[serde(default)]
    pub source: Option<String>,
}

/// `[[body]]`: a rigid segment.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Body {
    /// Unique name (`ground` is reserved for the fixed frame).
    pub name: Spanned<String>,
    /// kg, > 0.
    pub mass: Spanned<Num<f64>>,
    /// Centre of mass in the body frame, m.
    pub com: Num<[f64; 3]>,
    /// Principal moments of inertia about the COM, body axes, kg·m², > 0
    /// (the diagonal `[Ixx, Iyy, Izz]` of the tensor when `products` is
    /// given).
    pub inertia: Spanned<Num<[f64; 3]>>,
    /// Products of inertia `[Ixy, Ixz, Iyz]` (OpenSim's order), the
    /// off-diagonal entries of the inertia tensor about the COM in body
    /// axes, kg·m²; none: zero.
    #[serde(default)]
    pub products: Option<Num<[f64; 3]>>,
    /// Source of the table's plain numbers.
    #[serde(default)]
    pub source: Option<String>,
}

/// The kind of a joint.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum JointKind {
    /// Three rotations, three reaction forces.
    Spherical,
    /// One rotation about `axis`, three forces and two moments.
    Hinge,
    /// No motion.
    Weld,
    /// OpenSim's `CustomJoint` (and every joint it can express: Pin,
    /// Slider, Universal, Gimbal, Planar): six transform axes (`transform`),
    /// `u = q̇`.
    Custom,
    /// OpenSim's `BallJoint`: body-fixed X-Y-Z angles; its speeds are the
    /// angular velocity of the child frame in the parent frame, in parent
    /// frame axes (not the angle rates).
    Ball,
    /// OpenSim's `FreeJoint`: body-fixed X-Y-Z angles then the translation
    /// in the parent frame; speeds: angular velocity then linear velocity,
    /// both in the parent frame's axes.
    Free,
    /// OpenSim's `ScapulothoracicJoint` (`scapulothoracic` parameters):
    /// abduction, elevation, upward rotation (speeds: angular velocity in
    /// the ellipsoid frame) and winging (speed: its rate).
    Scapulothoracic,
}

impl JointKind {
    /// The number of coordinates of a kind; `None` for `custom`, which has
    /// as many as its transform uses.
    pub fn n_coordinates(self) -> Option<usize> {
        match self {
            Self::Spherical | Self::Ball => Some(3),
            Self::Hinge => Some(1),
            Self::Weld => Some(0),
            Self::Free => Some(6),
            Self::Scapulothoracic => Some(4),
            Self::Custom => None,
        }
    }
}

/// One axis of a `custom` joint's spatial transform: the value
/// `function(q)` (rad for a rotation, m for a translation) of `coordinate`
/// (or of nothing: then the function is evaluated at 0 and is a constant).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TransformAxisSpec {
    /// The axis, parent joint frame, any non-zero length (normalized).
    pub axis: [f64; 3],
    /// The coordinate driving it.
    #[serde(default)]
    pub coordinate: Option<String>,
    /// The function of the coordinate.
    pub function: Function,
}

/// The parameters of a `scapulothoracic` joint (OpenSim's property names).
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ScapulothoracicSpec {
    /// `thoracic_ellipsoid_radii_x_y_z`, parent joint frame, m, > 0.
    pub radii: [f64; 3],
    /// `scapula_winging_axis_origin`, m.
    pub winging_origin: [f64; 2],
    /// `scapula_winging_axis_direction`, rad.
    pub winging_direction: f64,
}

/// `[[coordinate]]`: what kinematics needs to know of a coordinate beside
/// its joint (any coordinate without one: default 0, free, unbounded).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CoordinateSpec {
    /// A joint's coordinate.
    pub name: Spanned<String>,
    /// Default value, rad or m.
    #[serde(default)]
    pub default: f64,
    /// Held at `default` whatever the motion says.
    #[serde(default)]
    pub locked: bool,
    /// `[min, max]`, rad or m.
    #[serde(default)]
    pub range: Option<[f64; 2]>,
    /// A motion leaving `range` is reported (a warning).
    #[serde(default)]
    pub clamped: bool,
}

/// `[[coupler]]`: OpenSim's `CoordinateCouplerConstraint`,
/// `q_dependent = scale · function(q_independent)`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CouplerSpec {
    /// The coordinate it sets.
    pub dependent: Spanned<String>,
    /// The coordinate it reads.
    pub independent: Spanned<String>,
    /// The function.
    pub function: Function,
    /// The factor (default 1).
    #[serde(default = "one")]
    pub scale: f64,
}

fn one() -> f64 {
    1.0
}

/// `[[point_constraint]]`: OpenSim's `PointConstraint` (Simbody's
/// `Constraint::Ball`): point `location_1` of `body_1` and point
/// `location_2` of `body_2` coincide. Its force is three unknowns: `f`
/// (N, ground axes) on `body_2` at its point, `−f` on `body_1` at the same
/// place (Simbody's: `body_1`'s material point there, its own point while
/// the constraint holds).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PointConstraintSpec {
    /// Unique name among the constraints.
    pub name: Spanned<String>,
    /// The first body (or `ground`).
    pub body_1: Spanned<String>,
    /// The point in `body_1`'s frame, m.
    pub location_1: Num<[f64; 3]>,
    /// The second body (or `ground`), not `body_1`.
    pub body_2: Spanned<String>,
    /// The point in `body_2`'s frame, m.
    pub location_2: Num<[f64; 3]>,
    /// Source of the table's plain numbers.
    #[serde(default)]
    pub source: Option<String>,
}

/// `[[weld_constraint]]`: OpenSim's `WeldConstraint` (Simbody's
/// `Constraint::Weld`): frame 1 (origin `location_1`, orientation
/// `orientation_1` in `body_1`) and frame 2 (likewise in `body_2`)
/// coincide in all six degrees of freedom. Its force is six unknowns: the
/// force `f` (N, ground axes) at frame 2's origin and the couple `m` (N·m,
/// ground axes) on `body_2`, the opposite wrench on `body_1` at the same
/// place.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct WeldConstraintSpec {
    /// Unique name among the constraints.
    pub name: Spanned<String>,
    /// The first body (or `ground`).
    pub body_1: Spanned<String>,
    /// Frame 1's origin in `body_1`'s frame, m.
    pub location_1: Num<[f64; 3]>,
    /// Frame 1's orientation in `body_1`, rad, body-fixed X-Y-Z (default 0).
    #[serde(default = "zero_rotation")]
    pub orientation_1: Num<[f64; 3]>,
    /// The second body (or `ground`), not `body_1`.
    pub body_2: Spanned<String>,
    /// Frame 2's origin in `body_2`'s frame, m.
    pub location_2: Num<[f64; 3]>,
    /// Frame 2's orientation in `body_2`, rad, body-fixed X-Y-Z (default 0).
    #[serde(default = "zero_rotation")]
    pub orientation_2: Num<[f64; 3]>,
    /// Source of the table's plain numbers.
    #[serde(default)]
    pub source: Option<String>,
}

/// `[[joint]]`: connects a child body to its parent.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Joint {
    /// Unique name.
    pub name: Spanned<String>,
    /// Spherical, hinge or weld.
    pub kind: JointKind,
    /// Parent body (or `ground`).
    pub parent: Spanned<String>,
    /// Child body.
    pub child: Spanned<String>,
    /// Joint centre in the parent frame, m.
    pub parent_location: Num<[f64; 3]>,
    /// Joint centre in the child frame, m.
    pub child_location: Num<[f64; 3]>,
    /// Rotation axis in the parent frame (hinge), unit after normalization.
    #[serde(default)]
    pub axis: Option<Spanned<[f64; 3]>>,
    /// Names of its generalized coordinates (radians): 1 for a hinge, 3 for
    /// a spherical joint: body-fixed (intrinsic) rotations in `sequence`
    /// order, `R = R_a(q0) R_b(q1) R_c(q2)` for `sequence = "abc"`
    /// (see `wmido::biomech::kinematics`).
    #[serde(default = "no_coordinates")]
    pub coordinates: Spanned<Vec<String>>,
    /// Axis order of a spherical joint's rotations, e.g. `"zxy"`.
    #[serde(default)]
    pub sequence: Option<Spanned<String>>,
    /// Orientation of the parent joint frame in the parent body,
    /// body-fixed X-Y-Z angles, rad (none: aligned with the body).
    #[serde(default)]
    pub parent_orientation: Option<Num<[f64; 3]>>,
    /// Orientation of the child joint frame in the child body, as
    /// `parent_orientation`.
    #[serde(default)]
    pub child_orientation: Option<Num<[f64; 3]>>,
    /// A `custom` joint's six axes: rotation1..3 then translation1..3.
    #[serde(default)]
    pub transform: Option<Spanned<Vec<TransformAxisSpec>>>,
    /// A `scapulothoracic` joint's parameters.
    #[serde(default)]
    pub scapulothoracic: Option<ScapulothoracicSpec>,
}

/// The kind of a wrapping obstacle.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum ObstacleKind {
    /// A sphere.
    Sphere,
    /// An infinite cylinder along `axis`.
    Cylinder,
}

/// `[[obstacle]]`: a wrapping surface fixed to a body.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Obstacle {
    /// Unique name.
    pub name: Spanned<String>,
    /// Sphere or cylinder.
    pub kind: ObstacleKind,
    /// The body it is fixed to.
    pub body: Spanned<String>,
    /// Centre in the body frame, m.
    pub centre: Num<[f64; 3]>,
    /// Radius, m, > 0.
    pub radius: Spanned<Num<f64>>,
    /// Cylinder axis in the body frame.
    #[serde(default)]
    pub axis: Option<Spanned<[f64; 3]>>,
    /// Cylinder: the side (a direction in the body frame, ⊥ axis) the path
    /// passes on.
    #[serde(default)]
    pub side: Option<[f64; 3]>,
    /// Source of the table's plain numbers.
    #[serde(default)]
    pub source: Option<String>,
}

/// A path point of a bundle: fixed on its body (`position`), fixed and in
/// the path only while a coordinate is within a range (`position` and
/// `active`, OpenSim's `ConditionalPathPoint`), or moving on its body as
/// functions of a coordinate (`moving`, OpenSim's `MovingPathPoint`).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PathPointSpec {
    /// The body it is on.
    pub body: Spanned<String>,
    /// Position in the body frame, m (every point but a moving one).
    #[serde(default)]
    pub position: Option<Num<[f64; 3]>>,
    /// In the path only while `coordinate` is in `range` (inclusive, with
    /// OpenSim's margin of 1e-5 at each end).
    #[serde(default)]
    pub active: Option<ActiveRange>,
    /// The point's body-frame position as functions of a coordinate.
    #[serde(default)]
    pub moving: Option<MovingPoint>,
}

/// `active = { coordinate = "knee_angle_r", range = [-2.0, -1.4] }`: when a
/// conditional path point is in its path.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActiveRange {
    /// The coordinate.
    pub coordinate: Spanned<String>,
    /// Its least and largest value with the point in the path (rad or m).
    pub range: [f64; 2],
}

/// `moving = { coordinate = "knee_angle_r", x = { … }, y = { … }, z = { … },
/// clamp = [lo, hi] }`: a point whose body-frame coordinates (m) are
/// functions ([`Function`]) of one coordinate, evaluated at the coordinate
/// clamped to `clamp` (OpenSim clamps to the coordinate's range whatever
/// its `clamped` flag; the importer copies that range here); its velocity
/// on the body is `f'(q) q̇` with `q` not clamped, as OpenSim's.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MovingPoint {
    /// The coordinate.
    pub coordinate: Spanned<String>,
    /// Body-frame x, m, of the coordinate.
    pub x: Function,
    /// Body-frame y, m.
    pub y: Function,
    /// Body-frame z, m.
    pub z: Function,
    /// The coordinate's range the functions are evaluated in.
    pub clamp: [f64; 2],
}

/// A wrapping assignment: obstacle `obstacle` on the segment from path point
/// `segment` to `segment + 1`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WrapSpec {
    /// Obstacle name.
    pub obstacle: Spanned<String>,
    /// Segment index.
    pub segment: Spanned<usize>,
}

/// The shape of a `[[wrap_object]]`.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum WrapObjectKind {
    /// A cylinder along the object's z axis (`radius`, `length`).
    Cylinder,
    /// An ellipsoid with semi-axes `radii` along the object's axes.
    Ellipsoid,
    /// A sphere (`radius`).
    Sphere,
}

/// `[[wrap_object]]`: a wrapping surface with OpenSim's rules (see
/// `wmido::biomech::path_wrap`): it acts on whichever segment of a bundle's path
/// (within the `path_wrap` range) the straight path crosses, and a
/// `quadrant` restricts the side the path may pass on.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WrapObject {
    /// Unique name.
    pub name: Spanned<String>,
    /// Cylinder, ellipsoid or sphere.
    pub kind: WrapObjectKind,
    /// The body it is fixed to (or `ground`).
    pub body: Spanned<String>,
    /// Origin of the object's frame in the body frame, m.
    pub translation: Num<[f64; 3]>,
    /// Body-fixed x-y-z rotation of the object's frame in the body, degrees.
    #[serde(default = "zero_rotation")]
    pub xyz_body_rotation_deg: Num<[f64; 3]>,
    /// Cylinder or sphere radius, m, > 0.
    #[serde(default)]
    pub radius: Option<Spanned<Num<f64>>>,
    /// Cylinder length along its axis, m, > 0.
    #[serde(default)]
    pub length: Option<Spanned<Num<f64>>>,
    /// Ellipsoid semi-axes, m, > 0.
    #[serde(default)]
    pub radii: Option<Spanned<Num<[f64; 3]>>>,
    /// `all` (default) or the side the path must pass on: `+x`, `-x`, `+y`,
    /// `-y`, `+z`, `-z` (in the object's frame; `x` means `+x`).
    #[serde(default)]
    pub quadrant: Option<Spanned<String>>,
    /// Source of the table's plain numbers.
    #[serde(default)]
    pub source: Option<String>,
}

/// A bundle's use of a `[[wrap_object]]`: the object may wrap any segment
/// between path points `first` and `last` (0-based, default the whole path).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PathWrapSpec {
    /// The wrap object's name.
    pub object: Spanned<String>,
    /// First path point of the range.
    #[serde(default)]
    pub first: Option<Spanned<usize>>,
    /// Last path point of the range.
    #[serde(default)]
    pub last: Option<Spanned<usize>>,
    /// Plane choice of an ellipsoid wrap (default `hybrid`).
    #[serde(default)]
    pub method: WrapMethod,
}

/// How a path wrap chooses the plane of an ellipsoid wrap (OpenSim's
/// `PathWrap::method`; it does not matter for other shapes).
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum WrapMethod {
    /// OpenSim's default: Frans' axis technique and the fan, blended by how
    /// parallel the segment is to the ellipsoid's nearest axis.
    #[default]
    Hybrid,
    /// The surface point nearest to the middle of the chord inside the
    /// ellipsoid.
    Midpoint,
    /// Frans' technique alone.
    Axial,
}

impl WrapMethod {
    /// OpenSim's spellings (`hybrid`, `Hybrid`, `HYBRID`, …; `Unassigned`:
    /// hybrid); `None` for any other text.
    pub fn parse(s: &str) -> Option<WrapMethod> {
        match s {
            "hybrid" | "Hybrid" | "HYBRID" | "Unassigned" => Some(WrapMethod::Hybrid),
            "midpoint" | "Midpoint" | "MIDPOINT" => Some(WrapMethod::Midpoint),
            "axial" | "Axial" | "AXIAL" => Some(WrapMethod::Axial),
            _ => None,
        }
    }
}

/// Thelen 2003 curve shape of one bundle (OpenSim `Thelen2003Muscle`
/// properties), used by the OpenSim-style physiological force model.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ThelenShape {
    /// `KshapeActive`: variance of the active force–length Gaussian.
    pub kshape_active: f64,
    /// `Af`: force–velocity shape factor.
    pub af: f64,
    /// `Flen`: largest normalized lengthening force.
    pub flen: f64,
    /// Maximal contraction speed, optimal fibre lengths per second.
    pub max_contraction_velocity: f64,
}

/// Millard 2012 (OpenSim `Millard2012EquilibriumMuscle`) settings of one
/// bundle: the properties of its four curves and the muscle properties
/// that change them or its pennation. Every field defaults to OpenSim
/// 4.6's class default (the `.osim` importer writes the file's values).
/// The curves are built by [`crate::biomech::millard::MillardCurves`].
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct MillardShape {
    /// `ActiveForceLengthCurve`.
    pub active_force_length: MillardActive,
    /// `ForceVelocityCurve`.
    pub force_velocity: MillardVelocity,
    /// `FiberForceLengthCurve` (passive fibre force).
    pub fiber_force_length: MillardFiber,
    /// `TendonForceLengthCurve`.
    pub tendon_force_length: MillardTendon,
    /// `ignore_tendon_compliance` (default false). With `fiber_damping`
    /// it decides how OpenSim adjusts the curves (see
    /// [`crate::biomech::millard::adjusted`]); wmido's tendon is rigid
    /// either way.
    pub ignore_tendon_compliance: bool,
    /// `fiber_damping` (dimensionless, default 0.1; below 0.001 OpenSim
    /// treats it as 0). Only its effect on the curves is modelled.
    pub fiber_damping: f64,
    /// `maximum_pennation_angle` (rad, default acos 0.1).
    pub maximum_pennation_angle: f64,
    /// `max_contraction_velocity`, optimal fibre lengths per second
    /// (default 10).
    pub max_contraction_velocity: f64,
    /// `default_activation` (dimensionless, default 0.05): the activation
    /// at which `--tendon equilibrium` puts a compliant tendon in
    /// equilibrium ([`crate::biomech::millard::equilibrium_state`]).
    pub default_activation: f64,
}

impl Default for MillardShape {
    fn default() -> Self {
        MillardShape {
            active_force_length: MillardActive::default(),
            force_velocity: MillardVelocity::default(),
            fiber_force_length: MillardFiber::default(),
            tendon_force_length: MillardTendon::default(),
            ignore_tendon_compliance: false,
            fiber_damping: 0.1,
            maximum_pennation_angle: 0.1f64.acos(),
            max_contraction_velocity: 10.0,
            default_activation: 0.05,
        }
    }
}

/// `ActiveForceLengthCurve` properties (normalized fibre lengths,
/// dimensionless); defaults as OpenSim 4.6's `ActiveForceLengthCurve`.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct MillardActive {
    /// Where the curve leaves its minimum (default 0.4441).
    pub min_norm_active_fiber_length: f64,
    /// End of the steep ascending limb (default 0.73).
    pub transition_norm_fiber_length: f64,
    /// Where the curve reaches its minimum again (default 1.8123).
    pub max_norm_active_fiber_length: f64,
    /// Slope of the shallow ascending limb (default 0.8616).
    pub shallow_ascending_slope: f64,
    /// Value outside the active range (default 0.1; OpenSim forces it to
    /// 0 for a rigid-tendon or damped muscle).
    pub minimum_value: f64,
}

impl Default for MillardActive {
    fn default() -> Self {
        MillardActive {
            min_norm_active_fiber_length: 0.47 - 0.0259,
            transition_norm_fiber_length: 0.73,
            max_norm_active_fiber_length: 1.8123,
            shallow_ascending_slope: 0.8616,
            minimum_value: 0.1,
        }
    }
}

/// `ForceVelocityCurve` properties (slopes in normalized force per
/// normalized velocity); defaults as OpenSim 4.6's `ForceVelocityCurve`.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct MillardVelocity {
    /// Slope at `ṽ = −1` (default 0).
    pub concentric_slope_at_vmax: f64,
    /// Slope at `ṽ = −0.9` (default 0.25).
    pub concentric_slope_near_vmax: f64,
    /// Slope at `ṽ = 0` (default 5).
    pub isometric_slope: f64,
    /// Slope at `ṽ = 1` (default 0).
    pub eccentric_slope_at_vmax: f64,
    /// Slope at `ṽ = 0.9` (default 0.15).
    pub eccentric_slope_near_vmax: f64,
    /// Value at `ṽ = 1` (default 1.4).
    pub max_eccentric_velocity_force_multiplier: f64,
    /// Concentric curviness in `[0, 1]` (default 0.6).
    pub concentric_curviness: f64,
    /// Eccentric curviness in `[0, 1]` (default 0.9).
    pub eccentric_curviness: f64,
}

impl Default for MillardVelocity {
    fn default() -> Self {
        MillardVelocity {
            concentric_slope_at_vmax: 0.0,
            concentric_slope_near_vmax: 0.25,
            isometric_slope: 5.0,
            eccentric_slope_at_vmax: 0.0,
            eccentric_slope_near_vmax: 0.15,
            max_eccentric_velocity_force_multiplier: 1.4,
            concentric_curviness: 0.6,
            eccentric_curviness: 0.9,
        }
    }
}

/// `FiberForceLengthCurve` properties (strains dimensionless); the three
/// optional ones are all given or all absent (then OpenSim's fit: 0.2,
/// `2/(e1 − e0)`, 0.75).
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct MillardFiber {
    /// Strain where the passive force starts (default 0).
    pub strain_at_zero_force: f64,
    /// Strain at one normalized force (default 0.7).
    pub strain_at_one_norm_force: f64,
    /// Slope at low force.
    pub stiffness_at_low_force: Option<f64>,
    /// Slope at one normalized force.
    pub stiffness_at_one_norm_force: Option<f64>,
    /// Curviness in `[0, 1]`.
    pub curviness: Option<f64>,
}

impl Default for MillardFiber {
    fn default() -> Self {
        MillardFiber {
            strain_at_zero_force: 0.0,
            strain_at_one_norm_force: 0.7,
            stiffness_at_low_force: None,
            stiffness_at_one_norm_force: None,
            curviness: None,
        }
    }
}

/// `TendonForceLengthCurve` properties; the three optional ones are all
/// given or all absent (then OpenSim's fit: `1.375/e0`, 2/3, 0.5).
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct MillardTendon {
    /// Tendon strain at one normalized force (default 0.049).
    pub strain_at_one_norm_force: f64,
    /// Slope of the linear part.
    pub stiffness_at_one_norm_force: Option<f64>,
    /// Normalized force where the toe region ends.
    pub norm_force_at_toe_end: Option<f64>,
    /// Curviness in `[0, 1]`.
    pub curviness: Option<f64>,
}

impl Default for MillardTendon {
    fn default() -> Self {
        MillardTendon {
            strain_at_one_norm_force: 0.049,
            stiffness_at_one_norm_force: None,
            norm_force_at_toe_end: None,
            curviness: None,
        }
    }
}

/// De Groote–Fregly 2016 (OpenSim `DeGrooteFregly2016Muscle`) settings of
/// one bundle; every field defaults to OpenSim 4.6's class default. The
/// curves are [`crate::biomech::degroote`]'s.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct DeGrooteShape {
    /// `active_force_width_scale` (≥ 1, default 1).
    pub active_force_width_scale: f64,
    /// `passive_fiber_strain_at_one_norm_force` (> 0, default 0.6).
    pub passive_fiber_strain_at_one_norm_force: f64,
    /// `ignore_passive_fiber_force` (default false).
    pub ignore_passive_fiber_force: bool,
    /// `max_contraction_velocity`, optimal fibre lengths per second
    /// (default 10).
    pub max_contraction_velocity: f64,
}

impl Default for DeGrooteShape {
    fn default() -> Self {
        DeGrooteShape {
            active_force_width_scale: 1.0,
            passive_fiber_strain_at_one_norm_force: 0.6,
            ignore_passive_fiber_force: false,
            max_contraction_velocity: 10.0,
        }
    }
}

/// `[[muscle.bundle]]`: one line of action with its Hill parameters.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bundle {
    /// Unique name.
    pub name: Spanned<String>,
    /// Maximal isometric force, N, > 0.
    pub f0: Spanned<Num<f64>>,
    /// Optimal fibre length, m, > 0.
    pub optimal_fibre_length: Spanned<Num<f64>>,
    /// Tendon slack length, m, >= 0.
    pub tendon_slack_length: Spanned<Num<f64>>,
    /// Pennation at optimal fibre length, degrees, in [0, 90).
    #[serde(default = "zero_angle")]
    pub pennation_deg: Spanned<Num<f64>>,
    /// Muscle volume, m³, > 0.
    pub volume: Spanned<Num<f64>>,
    /// Physiological cross-sectional area, m², > 0.
    pub pcsa: Spanned<Num<f64>>,
    /// Origin, via points, insertion (at least two).
    pub points: Spanned<Vec<PathPointSpec>>,
    /// Wrapping obstacles.
    #[serde(default)]
    pub wrap: Vec<WrapSpec>,
    /// OpenSim-style wrap objects (`[[wrap_object]]`), applied in order;
    /// not together with `wrap`.
    #[serde(default)]
    pub path_wrap: Vec<PathWrapSpec>,
    /// Thelen curve shape (OpenSim import); Thelen's defaults without.
    #[serde(default)]
    pub thelen: Option<ThelenShape>,
    /// Millard 2012 curves and pennation limit (OpenSim
    /// `Millard2012EquilibriumMuscle`); not together with `thelen`.
    #[serde(default)]
    pub millard: Option<MillardShape>,
    /// De Groote–Fregly 2016 settings (OpenSim
    /// `DeGrooteFregly2016Muscle`); not together with `thelen` or
    /// `millard`.
    #[serde(default)]
    pub degroote: Option<DeGrooteShape>,
    /// The OpenSim muscle class it was imported from, when its force is
    /// not one wmido models (anything but `Thelen2003Muscle`,
    /// `Millard2012EquilibriumMuscle` and `DeGrooteFregly2016Muscle`, e.g.
    /// `RigidTendonMuscle`):
    /// its path is used (muscle-analysis);
    /// `solve` and `inverse-dynamics` refuse it.
    #[serde(default)]
    pub opensim_muscle: Option<Spanned<String>>,
    /// Lower bound of the bundle's activation (OpenSim's `min_control`),
    /// dimensionless, `0 <= min_control <= max_control`; 0 without.
    #[serde(default)]
    pub min_control: Option<Spanned<f64>>,
    /// Upper bound of the bundle's activation (OpenSim's `max_control`),
    /// dimensionless, finite; 1 without.
    #[serde(default)]
    pub max_control: Option<Spanned<f64>>,
    /// Source of the table's plain numbers.
    #[serde(default)]
    pub source: Option<String>,
}

impl Bundle {
    /// The activation bounds `[min_control, max_control]` (0 and 1 by
    /// default, as OpenSim's muscles and static optimization).
    pub fn control_bounds(&self) -> (f64, f64) {
        (
            self.min_control.as_ref().map_or(0.0, |v| *v.get_ref()),
            self.max_control.as_ref().map_or(1.0, |v| *v.get_ref()),
        )
    }
}

fn no_coordinates() -> Spanned<Vec<String>> {
    Spanned::new(0..0, Vec::new())
}

fn zero_rotation() -> Num<[f64; 3]> {
    Num::Plain([0.0; 3])
}

fn zero_angle() -> Spanned<Num<f64>> {
    Spanned::new(0..0, Num::Plain(0.0))
}

/// `[[muscle]]`: a named group of bundles.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Muscle {
    /// Unique name.
    pub name: Spanned<String>,
    /// Its bundles.
    pub bundle: Vec<Bundle>,
    /// Source of the plain numbers of its bundles.
    #[serde(default)]
    pub source: Option<String>,
}

/// `[[contact]]`: points of a body that press on an ellipsoid fixed to
/// another body (the scapulothoracic contact). Each point gets one unknown
/// normal force, `>= 0`, along the ellipsoid's outward normal.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Contact {
    /// Unique name.
    pub name: Spanned<String>,
    /// The body whose points press (e.g. the scapula).
    pub body: Spanned<String>,
    /// The body the ellipsoid is fixed to (e.g. `ground` for a fixed thorax).
    pub ellipsoid_body: Spanned<String>,
    /// Ellipsoid centre in its body's frame, m.
    pub centre: Num<[f64; 3]>,
    /// Semi-axes along its body's axes, m, > 0.
    pub radii: Spanned<Num<[f64; 3]>>,
    /// The contact points in `body`'s frame, m (one or more).
    pub points: Spanned<Vec<Num<[f64; 3]>>>,
    /// Source of the table's plain numbers.
    #[serde(default)]
    pub source: Option<String>,
}

/// GH stability limits: largest shear/compression ratio towards each rim.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GhThresholds {
    /// Anterior.
    pub anterior: Num<f64>,
    /// Posterior.
    pub posterior: Num<f64>,
    /// Superior.
    pub superior: Num<f64>,
    /// Inferior.
    pub inferior: Num<f64>,
}

impl GhThresholds {
    /// The first limit that is not a ratio `>= 0` (or `inf`): its name
    /// (`anterior`, …) and value; `None` when all four are.
    pub fn first_invalid(&self) -> Option<(&'static str, f64)> {
        [
            ("anterior", &self.anterior),
            ("posterior", &self.posterior),
            ("superior", &self.superior),
            ("inferior", &self.inferior),
        ]
        .into_iter()
        .map(|(name, v)| (name, v.value()))
        .find(|(_, x)| x.is_nan() || *x < 0.0)
    }
}

/// A side constraint: the path must pass where coordinate `axis` of the
/// object's frame has the sign `sign`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quadrant {
    /// 0 = x, 1 = y, 2 = z.
    pub axis: usize,
    /// +1 or −1.
    pub sign: f64,
}

impl Quadrant {
    /// `"all"` → `Some(None)`; `"x"`, `"+x"` → +x; `"-y"` → −y; anything
    /// else `None`.
    pub fn parse(s: &str) -> Option<Option<Quadrant>> {
        let s = s.trim().to_ascii_lowercase();
        if s == "all" {
            return Some(None);
        }
        let (sign, rest) = match s.as_bytes().first()? {
            b'-' => (-1.0, &s[1..]),
            b'+' => (1.0, &s[1..]),
            _ => (1.0, &s[..]),
        };
        let axis = match rest {
            "x" => 0,
            "y" => 1,
            "z" => 2,
            _ => return None,
        };
        Some(Some(Quadrant { axis, sign }))
    }
}

/// `[glenoid]`: the glenoid frame and the GH stability model (the GH force
/// inside a cone over the glenoid, Dickerson et al. 2007).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GlenoidSpec {
    /// The joint whose reaction (its first three components, the force on
    /// the child) is the GH force; its parent carries the glenoid.
    pub joint: Spanned<String>,
    /// Compression axis in the parent body's frame: from the glenoid centre
    /// towards the humeral-head centre.
    pub normal: Spanned<[f64; 3]>,
    /// Towards the superior rim, parent frame (made ⊥ `normal`).
    pub superior: Spanned<[f64; 3]>,
    /// Towards the anterior rim, parent frame (made ⊥ both).
    pub anterior: Spanned<[f64; 3]>,
    /// The four limits (`inf` for none).
    pub thresholds: GhThresholds,
    /// How the humeral elevation of the outputs is measured (none: the
    /// line from the GH centre to the next joint's centre against gravity).
    #[serde(default)]
    pub elevation: Option<ElevationSpec>,
    /// Source of the table's plain numbers.
    #[serde(default)]
    pub source: Option<String>,
}

/// `[glenoid.elevation]`: humeral elevation as the angle between the
/// humerus' long axis and a reference body's downward axis (e.g. the
/// thorax's `-y`: thoracohumeral elevation), 0 with the arm hanging along it.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ElevationSpec {
    /// The reference body (or `ground`).
    pub body: Spanned<String>,
    /// The reference direction in that body's frame (elevation 0 along it).
    pub down: Spanned<[f64; 3]>,
    /// The humerus' long axis in the frame of the body the glenoid's joint
    /// moves, pointing distally (none: from the GH centre to the next
    /// joint's centre).
    #[serde(default)]
    pub humerus_axis: Option<Spanned<[f64; 3]>>,
}

/// `[criterion]`: the default criterion of the model.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CriterionSpec {
    /// `j1`, `j2` or `sumsq`.
    pub kind: CriterionKind,
    /// J1 weights (required for `j1`).
    #[serde(default)]
    pub c1: Option<Num<f64>>,
    /// J1 weight of the activation term.
    #[serde(default)]
    pub c2: Option<Num<f64>>,
    /// J1 weight of the activation-squared term.
    #[serde(default)]
    pub c3: Option<Num<f64>>,
    /// Source of the weights.
    #[serde(default)]
    pub source: Option<String>,
}

/// The criterion kinds.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum CriterionKind {
    /// Praagman-type energy.
    J1,
    /// Integral effort.
    J2,
    /// Sum of squared activations.
    Sumsq,
}

/// A whole model file.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelFile {
    /// `[model]`.
    pub model: ModelHeader,
    /// `[[body]]`.
    #[serde(default)]
    pub body: Vec<Body>,
    /// `[[joint]]`.
    #[serde(default)]
    pub joint: Vec<Joint>,
    /// `[[obstacle]]`.
    #[serde(default)]
    pub obstacle: Vec<Obstacle>,
    /// `[[wrap_object]]`.
    #[serde(default)]
    pub wrap_object: Vec<WrapObject>,
    /// `[[muscle]]`.
    #[serde(default)]
    pub muscle: Vec<Muscle>,
    /// `[[contact]]`.
    #[serde(default)]
    pub contact: Vec<Contact>,
    /// `[glenoid]`.
    #[serde(default)]
    pub glenoid: Option<GlenoidSpec>,
    /// `[criterion]`.
    #[serde(default)]
    pub criterion: Option<CriterionSpec>,
    /// `[[coordinate]]`.
    #[serde(default)]
    pub coordinate: Vec<CoordinateSpec>,
    /// `[[coupler]]`.
    #[serde(default)]
    pub coupler: Vec<CouplerSpec>,
    /// `[[point_constraint]]`.
    #[serde(default)]
    pub point_constraint: Vec<PointConstraintSpec>,
    /// `[[weld_constraint]]`.
    #[serde(default)]
    pub weld_constraint: Vec<WeldConstraintSpec>,
    /// `[[actuator]]`.
    #[serde(default)]
    pub actuator: Vec<ActuatorSpec>,
    /// `[[coordinate_force]]`.
    #[serde(default)]
    pub coordinate_force: Vec<CoordinateForceSpec>,
    /// `[[ligament]]`.
    #[serde(default)]
    pub ligament: Vec<LigamentSpec>,
    /// `[[point_spring]]`.
    #[serde(default)]
    pub point_spring: Vec<PointSpringSpec>,
    /// `[[bushing]]`.
    #[serde(default)]
    pub bushing: Vec<BushingSpec>,
}

/// `[[bushing]]`: OpenSim's `BushingForce`, a linear spring and damper on
/// the six deflections of frame 2 (on `body_2`) in frame 1 (on `body_1`):
/// the body-fixed X-Y-Z angles of its rotation and its origin's position
/// in frame 1 (see [`crate::biomech::bushing`]). Known at each frame from
/// the pose and the speeds, on the right-hand side as a ligament. Every
/// stiffness and damping defaults to 0 (OpenSim's).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BushingSpec {
    /// Unique name (among ligaments, point springs and bushings).
    pub name: Spanned<String>,
    /// Frame 1's body (or `ground`).
    pub body_1: Spanned<String>,
    /// Frame 1's origin in `body_1`'s frame, m.
    pub location_1: [f64; 3],
    /// Frame 1's orientation in `body_1`, rad, body-fixed X-Y-Z.
    #[serde(default)]
    pub orientation_1: [f64; 3],
    /// Frame 2's body (or `ground`).
    pub body_2: Spanned<String>,
    /// Frame 2's origin in `body_2`'s frame, m.
    pub location_2: [f64; 3],
    /// Frame 2's orientation in `body_2`, rad, body-fixed X-Y-Z.
    #[serde(default)]
    pub orientation_2: [f64; 3],
    /// About frame 1's x, y, z deflection angles, N·m/rad.
    #[serde(default)]
    pub rotational_stiffness: [f64; 3],
    /// Along frame 1's axes, N/m.
    #[serde(default)]
    pub translational_stiffness: [f64; 3],
    /// N·m·s/rad.
    #[serde(default)]
    pub rotational_damping: [f64; 3],
    /// N·s/m.
    #[serde(default)]
    pub translational_damping: [f64; 3],
    /// Where its numbers come from.
    #[serde(default)]
    pub source: Option<String>,
}

/// `[[ligament]]`: OpenSim's `Ligament`, a passive tension along a path
/// (points and wrap objects as a bundle's): `T = pcsa_force ·
/// force_length_curve(L / resting_length)` while the path's length `L`
/// exceeds `resting_length`, 0 otherwise (OpenSim's `Ligament::getTension`).
/// Known at each frame from the pose alone, so it goes on the right-hand
/// side of the equations of motion as OpenSim's SO and inverse dynamics
/// count it.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LigamentSpec {
    /// Unique name (among ligaments and point springs).
    pub name: Spanned<String>,
    /// Length below which it is slack, m, > 0.
    pub resting_length: Spanned<f64>,
    /// Tension at a normalized force of 1, N, >= 0.
    pub pcsa_force: Spanned<f64>,
    /// Normalized tension (dimensionless) of the normalized length `L /
    /// resting_length`; without it, OpenSim's default `SimmSpline`
    /// ([`LigamentSpec::DEFAULT_CURVE`]).
    #[serde(default)]
    pub force_length_curve: Option<Function>,
    /// Origin, via points, insertion (at least two), as a bundle's.
    pub points: Spanned<Vec<PathPointSpec>>,
    /// OpenSim-style wrap objects (`[[wrap_object]]`), applied in order.
    #[serde(default)]
    pub path_wrap: Vec<PathWrapSpec>,
    /// Where its numbers come from.
    #[serde(default)]
    pub source: Option<String>,
}

impl LigamentSpec {
    /// OpenSim's default force–length curve of a `Ligament` (a
    /// `SimmSpline` through these points, `Ligament::constructProperties`,
    /// OpenSim 4.6): normalized length, normalized tension.
    pub const DEFAULT_CURVE: ([f64; 13], [f64; 13]) = (
        [
            -5.0, 0.998, 0.999, 1.0, 1.1, 1.2, 1.3, 1.4, 1.5, 1.6, 1.601, 1.602, 5.0,
        ],
        [
            0.0, 0.0, 0.0, 0.0, 0.035, 0.12, 0.26, 0.55, 1.17, 2.0, 2.0, 2.0, 2.0,
        ],
    );

    /// Its force–length curve: the given one or [`Self::DEFAULT_CURVE`].
    pub fn curve(&self) -> Function {
        self.force_length_curve.clone().unwrap_or_else(|| {
            let (x, y) = Self::DEFAULT_CURVE;
            Function::simm_spline(x.to_vec(), y.to_vec())
                .expect("the default ligament curve is a valid spline")
        })
    }
}

/// `[[point_spring]]`: OpenSim's `PointToPointSpring`, a linear spring
/// between a point of one body and a point of another: tension `T =
/// stiffness · (L − rest_length)` along the line from one point to the
/// other (`T < 0` pushes them apart), `L` their distance (Simbody's
/// `TwoPointLinearSpring`). Known at each frame from the pose, so on the
/// right-hand side as a ligament.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointSpringSpec {
    /// Unique name (among ligaments and point springs).
    pub name: Spanned<String>,
    /// The first point's body (or `ground`).
    pub body1: Spanned<String>,
    /// The first point in `body1`'s frame, m.
    pub point1: [f64; 3],
    /// The second point's body (or `ground`).
    pub body2: Spanned<String>,
    /// The second point in `body2`'s frame, m.
    pub point2: [f64; 3],
    /// N/m, finite.
    pub stiffness: f64,
    /// m, >= 0.
    pub rest_length: f64,
    /// Where its numbers come from.
    #[serde(default)]
    pub source: Option<String>,
}

/// The kind of a `[[coordinate_force]]`.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum CoordinateForceKind {
    /// OpenSim's `CoordinateLimitForce`: stiffnesses beyond the upper and
    /// lower limits, each blended in over `transition` by a quintic step,
    /// and a damping that acts where they do.
    Limit,
    /// OpenSim's `SpringGeneralizedForce`: `−stiffness (q − rest_length) −
    /// viscosity q̇`.
    Spring,
    /// OpenSim's `ExpressionBasedCoordinateForce`: `expression`, a Lepton
    /// expression in `q` and `qdot` (see [`crate::formats::expression`]).
    Expression,
}

/// `[[coordinate_force]]`: a passive generalized force (N·m or N) on one
/// coordinate, a function of its value `q` and rate `q̇`, known at each
/// frame and so put on the right-hand side of that coordinate's row (as
/// OpenSim's SO and inverse dynamics count the model's non-actuator
/// forces). The fields are OpenSim's properties of the class, with its
/// defaults and its units: for `limit` on a rotational coordinate the
/// limits and transition in degrees, stiffnesses in N·m/deg, damping in
/// N·m/(deg/s) (m, N/m, N/(m/s) on a translational one); for `spring`
/// rad or m, N·m/rad or N/m, N·m·s/rad or N·s/m; for `expression` SI
/// throughout, `q` in rad or m, `qdot` in rad/s or m/s and the value in
/// N·m or N (OpenSim converts no degrees for that class). The fields a
/// kind does not use must be absent.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CoordinateForceSpec {
    /// Its name.
    pub name: Spanned<String>,
    /// `limit`, `spring` or `expression`.
    pub kind: Spanned<CoordinateForceKind>,
    /// The coordinate it acts on.
    pub coordinate: Spanned<String>,
    /// `limit`: stiffness above `upper_limit` (default 1), nonzero.
    #[serde(default)]
    pub upper_stiffness: Option<f64>,
    /// `limit`: where the upper stiffness starts (default 0).
    #[serde(default)]
    pub upper_limit: Option<f64>,
    /// `limit`: stiffness below `lower_limit` (default 1), nonzero.
    #[serde(default)]
    pub lower_stiffness: Option<f64>,
    /// `limit`: where the lower stiffness starts (default 0),
    /// `<= upper_limit`.
    #[serde(default)]
    pub lower_limit: Option<f64>,
    /// `limit`: damping at full stiffness (default 0.001), >= 0.
    #[serde(default)]
    pub damping: Option<f64>,
    /// `limit`: the width of the stiffnesses' quintic onset (default 0.1),
    /// > 0.
    #[serde(default)]
    pub transition: Option<f64>,
    /// `spring`: stiffness (default 0).
    #[serde(default)]
    pub stiffness: Option<f64>,
    /// `spring`: rest value of the coordinate (default 0).
    #[serde(default)]
    pub rest_length: Option<f64>,
    /// `spring`: viscosity (default 0).
    #[serde(default)]
    pub viscosity: Option<f64>,
    /// `expression`: `Q(q, qdot)` as OpenSim's Lepton writes it, e.g.
    /// `-10*(q-0.5) - 0.1*qdot` (default `0.0`, OpenSim's); `q` in rad or
    /// m, `qdot` in rad/s or m/s, the value in N·m or N.
    #[serde(default)]
    pub expression: Option<String>,
    /// Where it came from.
    #[serde(default)]
    pub source: Option<String>,
}

impl CoordinateForceSpec {
    /// What is wrong with it, if anything: the field and why. The fields
    /// of its kind and no other, finite; for `limit` nonzero stiffnesses
    /// (OpenSim divides its damping by them), `lower_limit <=
    /// upper_limit`, a positive transition and a damping >= 0; for
    /// `expression` an expression that parses (the parser's message).
    pub fn problem(&self) -> Option<(&'static str, String)> {
        use CoordinateForceKind::{Expression, Limit, Spring};
        let kind = *self.kind.get_ref();
        let limit = kind == Limit;
        for (field, given, of) in [
            ("upper_stiffness", self.upper_stiffness.is_some(), Limit),
            ("upper_limit", self.upper_limit.is_some(), Limit),
            ("lower_stiffness", self.lower_stiffness.is_some(), Limit),
            ("lower_limit", self.lower_limit.is_some(), Limit),
            ("damping", self.damping.is_some(), Limit),
            ("transition", self.transition.is_some(), Limit),
            ("stiffness", self.stiffness.is_some(), Spring),
            ("rest_length", self.rest_length.is_some(), Spring),
            ("viscosity", self.viscosity.is_some(), Spring),
            ("expression", self.expression.is_some(), Expression),
        ] {
            if given && of != kind {
                return Some((
                    field,
                    format!("`{field}` is not a field of a {kind:?} coordinate force"),
                ));
            }
        }
        if kind == Expression {
            return self
                .parsed_expression()
                .err()
                .map(|e| ("expression", format!("`{}`: {e}", self.expression_text())));
        }
        let v = self.values();
        if let Some((field, x)) = v.iter().find(|(_, x)| !x.is_finite()) {
            return Some((field, format!("expected a finite number, got {x}")));
        }
        if !limit {
            return None;
        }
        let (field, message) = if v[0].1 == 0.0 {
            (
                "upper_stiffness",
                "must be nonzero (OpenSim divides the damping by it)",
            )
        } else if v[2].1 == 0.0 {
            (
                "lower_stiffness",
                "must be nonzero (OpenSim divides the damping by it)",
            )
        } else if v[3].1 > v[1].1 {
            ("lower_limit", "must be <= upper_limit")
        } else if !(v[5].1 > 0.0) {
            ("transition", "must be positive")
        } else if v[4].1 < 0.0 {
            ("damping", "must be >= 0")
        } else {
            return None;
        };
        Some((field, message.to_string()))
    }

    /// The numeric fields of its kind, in order, each with OpenSim's
    /// default when absent: `limit` `[upper_stiffness, upper_limit,
    /// lower_stiffness, lower_limit, damping, transition]`, `spring`
    /// `[stiffness, rest_length, viscosity]`, `expression` none.
    pub fn values(&self) -> Vec<(&'static str, f64)> {
        let v = |x: Option<f64>, d: f64| x.unwrap_or(d);
        match self.kind.get_ref() {
            CoordinateForceKind::Limit => vec![
                ("upper_stiffness", v(self.upper_stiffness, 1.0)),
                ("upper_limit", v(self.upper_limit, 0.0)),
                ("lower_stiffness", v(self.lower_stiffness, 1.0)),
                ("lower_limit", v(self.lower_limit, 0.0)),
                ("damping", v(self.damping, 0.001)),
                ("transition", v(self.transition, 0.1)),
            ],
            CoordinateForceKind::Spring => vec![
                ("stiffness", v(self.stiffness, 0.0)),
                ("rest_length", v(self.rest_length, 0.0)),
                ("viscosity", v(self.viscosity, 0.0)),
            ],
            CoordinateForceKind::Expression => Vec::new(),
        }
    }

    /// `expression`'s text, OpenSim's default `0.0` when absent.
    pub fn expression_text(&self) -> &str {
        self.expression.as_deref().unwrap_or("0.0")
    }

    /// [`CoordinateForceSpec::expression_text`] parsed.
    ///
    /// # Errors
    /// The parser's, when it does not parse.
    pub fn parsed_expression(&self) -> Result<Expression, ExpressionError> {
        Expression::parse(self.expression_text())
    }
}

/// The kind of an `[[actuator]]`.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum ActuatorKind {
    /// OpenSim's `CoordinateActuator`: a generalized force
    /// `a · optimal_force` (N·m or N) on `coordinate`.
    Coordinate,
    /// OpenSim's `TorqueActuator`: the couple `a · optimal_force · axis`
    /// (N·m) on `body_a`, its opposite on `body_b`.
    Torque,
    /// OpenSim's `PointActuator`: the force `a · optimal_force · direction`
    /// (N) on `body` at `point`.
    Point,
}

/// `[[actuator]]`: an actuator of OpenSim's SO, one column of the
/// equations of motion whose control `a` (dimensionless) is bounded to
/// `[min_control, max_control]` and enters `Σ a²` as a muscle's
/// activation; its force or torque is `a · optimal_force`. The fields a
/// kind does not use must be absent.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ActuatorSpec {
    /// Unique name among the actuators and bundles.
    pub name: Spanned<String>,
    /// `coordinate`, `torque` or `point`.
    pub kind: Spanned<ActuatorKind>,
    /// N·m or N per unit control, > 0 (default 1, as OpenSim).
    #[serde(default)]
    pub optimal_force: Option<Spanned<f64>>,
    /// Lower control bound (default −∞, as OpenSim's actuators).
    #[serde(default)]
    pub min_control: Option<Spanned<f64>>,
    /// Upper control bound (default +∞), `>= min_control`.
    #[serde(default)]
    pub max_control: Option<Spanned<f64>>,
    /// `coordinate`: the coordinate it drives.
    #[serde(default)]
    pub coordinate: Option<Spanned<String>>,
    /// `torque`: the body the couple acts on.
    #[serde(default)]
    pub body_a: Option<Spanned<String>>,
    /// `torque`: the body the opposite couple acts on (default `ground`).
    #[serde(default)]
    pub body_b: Option<Spanned<String>>,
    /// `torque`: the axis (normalized here; default `[0, 0, 1]`).
    #[serde(default)]
    pub axis: Option<Spanned<[f64; 3]>>,
    /// `torque`: `axis` in ground (default true) or in `body_a`'s frame.
    #[serde(default)]
    pub torque_is_global: Option<bool>,
    /// `point`: the body the force acts on.
    #[serde(default)]
    pub body: Option<Spanned<String>>,
    /// `point`: the point of application, m (default the origin).
    #[serde(default)]
    pub point: Option<Spanned<[f64; 3]>>,
    /// `point`: `point` in ground (true) or in `body`'s frame (default).
    #[serde(default)]
    pub point_is_global: Option<bool>,
    /// `point`: the force's direction (normalized here; default `[1, 0, 0]`).
    #[serde(default)]
    pub direction: Option<Spanned<[f64; 3]>>,
    /// `point`: `direction` in ground (true) or in `body`'s frame (default).
    #[serde(default)]
    pub force_is_global: Option<bool>,
    /// Where it came from.
    #[serde(default)]
    pub source: Option<String>,
}

impl ActuatorSpec {
    /// `optimal_force`, 1 by default.
    pub fn optimal_force(&self) -> f64 {
        self.optimal_force.as_ref().map_or(1.0, |v| *v.get_ref())
    }

    /// `[min_control, max_control]`, `±∞` by default.
    pub fn control_bounds(&self) -> (f64, f64) {
        (
            self.min_control
                .as_ref()
                .map_or(f64::NEG_INFINITY, |v| *v.get_ref()),
            self.max_control
                .as_ref()
                .map_or(f64::INFINITY, |v| *v.get_ref()),
        )
    }
}

/// A model file that could not be read: where and why (see [`FileError`]).
pub type ModelError = FileError;

/// The `key` of a `key = value` line holding byte offset `at`.
fn key_at(text: &str, at: usize) -> Option<String> {
    let at = at.min(text.len());
    let start = text[..at].rfind('\n').map_or(0, |i| i + 1);
    let line = text[start..].lines().next()?;
    let (key, _) = line.split_once('=')?;
    let key = key.trim().trim_start_matches(['{', '[', ' ']);
    (!key.is_empty()).then(|| key.to_string())
}

/// 1-based line of byte offset `at` in `text`.
fn line_of(text: &str, at: usize) -> usize {
    text.as_bytes()[..at.min(text.len())]
        .iter()
        .filter(|b| **b == b'\n')
        .count()
        + 1
}

struct Checker<'a> {
    file: &'a str,
    text: &'a str,
}

impl Checker<'_> {
    fn err(
        &self,
        span: Range<usize>,
        field: impl Into<String>,
        message: impl Into<String>,
    ) -> ModelError {
        ModelError {
            file: self.file.to_string(),
            line: if span.end > 0 {
                line_of(self.text, span.start)
            } else {
                0
            },
            field: field.into(),
            message: message.into(),
        }
    }

    fn positive(&self, v: &Spanned<Num<f64>>, field: String) -> Result<(), ModelError> {
        let x = v.get_ref().value();
        if x.is_finite() && x > 0.0 {
            Ok(())
        } else {
            Err(self.err(
                v.span(),
                field,
                format!("expected a positive finite number, got {x}"),
            ))
        }
    }
}

/// Parses a model from text; `file` names it in errors.
///
/// # Errors
/// A [`ModelError`] naming the file, line and field: TOML syntax, missing
/// or unknown fields, wrong types, references to unknown bodies, joints or
/// obstacles, duplicate names, non-positive masses, inertias, forces,
/// lengths, volumes or areas, angles out of range, paths with fewer than two
/// points, joints with the wrong number of coordinates.
pub fn parse_model(text: &str, file: &str) -> Result<ModelFile, ModelError> {
    let ck = Checker { file, text };
    let model: ModelFile = toml::from_str(text).map_err(|e| {
        let span = e.span().unwrap_or(0..0);
        let mut msg = e.message().to_string();
        if msg.contains("untagged enum Num") {
            msg = "expected a number (or { value = <number>, source = \"…\" })".to_string();
        }
        // serde names a missing or unknown field in its message; otherwise
        // the key is the one written at the error's position
        let names_field = msg.starts_with("missing field") || msg.starts_with("unknown field");
        let field = msg
            .split('`')
            .nth(1)
            .filter(|_| names_field)
            .map(str::to_string)
            .or_else(|| key_at(text, span.start))
            .unwrap_or_else(|| "toml".to_string());
        ck.err(span, field, msg)
    })?;
    validate(&ck, &model)?;
    Ok(model)
}

/// Reads and parses a model file.
///
/// # Errors
/// As [`parse_model`], or the file cannot be read.
pub fn read_model(path: &Path) -> Result<ModelFile, ModelError> {
    let (file, text) = read_text(path, |e| format!("cannot read: {e}"))?;
    parse_model(&text, &file)
}

/// Checks a model built in memory (an import) with the rules of
/// [`parse_model`]; errors name `file` and the field, line 0.
///
/// # Errors
/// As [`parse_model`].
pub fn validate_model(m: &ModelFile, file: &str) -> Result<(), ModelError> {
    validate(&Checker { file, text: "" }, m)
}

/// The names a model defines, each with its index, for the references
/// between sections.
struct Names<'m> {
    bodies: BTreeMap<&'m str, usize>,
    joints: BTreeMap<&'m str, usize>,
    obstacles: BTreeMap<&'m str, usize>,
    wrap_objects: BTreeMap<&'m str, usize>,
}

impl Names<'_> {
    /// `s` names the ground or a body.
    fn body_ref(
        &self,
        ck: &Checker<'_>,
        s: &Spanned<String>,
        field: String,
    ) -> Result<(), ModelError> {
        let n = s.get_ref().as_str();
        if n == "ground" || self.bodies.contains_key(n) {
            Ok(())
        } else {
            Err(ck.err(s.span(), field, format!("unknown body `{n}`")))
        }
    }
}

/// Every check of [`validate_model`], section by section in file order;
/// the first violation is the error.
fn validate(ck: &Checker<'_>, m: &ModelFile) -> Result<(), ModelError> {
    let g = m.model.gravity.value();
    if !g.iter().all(|v| v.is_finite()) {
        return Err(ck.err(0..0, "model.gravity", "expected three finite numbers"));
    }
    let mut names = Names {
        bodies: bodies(ck, m)?,
        joints: BTreeMap::new(),
        obstacles: BTreeMap::new(),
        wrap_objects: BTreeMap::new(),
    };
    names.joints = joints(ck, m, &names)?;
    names.obstacles = obstacles(ck, m, &names)?;
    names.wrap_objects = wrap_objects(ck, m, &names)?;
    coordinate_specs(ck, m)?;
    constraints(ck, m, &names)?;
    muscles(ck, m, &names)?;
    actuators(ck, m, &names)?;
    coordinate_forces(ck, m)?;
    path_forces(ck, m, &names)?;
    contacts(ck, m, &names)?;
    glenoid(ck, m, &names)?;
    if let Some(c) = &m.criterion {
        if c.kind == CriterionKind::J1 && (c.c1.is_none() || c.c2.is_none() || c.c3.is_none()) {
            return Err(ck.err(0..0, "criterion", "j1 needs c1, c2 and c3"));
        }
    }
    Ok(())
}

/// `[[body]]`: unique names other than `ground`, positive mass and
/// principal moments, a finite centre of mass.
fn bodies<'m>(ck: &Checker<'_>, m: &'m ModelFile) -> Result<BTreeMap<&'m str, usize>, ModelError> {
    let mut bodies: BTreeMap<&str, usize> = BTreeMap::new();
    for (i, b) in m.body.iter().enumerate() {
        let name = b.name.get_ref().as_str();
        if name == "ground" {
            return Err(ck.err(
                b.name.span(),
                format!("body[{i}].name"),
                "`ground` is the fixed frame, not a body",
            ));
        }
        if bodies.insert(name, i).is_some() {
            return Err(ck.err(
                b.name.span(),
                format!("body[{i}].name"),
                format!("duplicate body `{name}`"),
            ));
        }
        ck.positive(&b.mass, format!("body[{i}].mass"))?;
        let inertia = b.inertia.get_ref().value();
        if !inertia.iter().all(|v| v.is_finite() && *v > 0.0) {
            return Err(ck.err(
                b.inertia.span(),
                format!("body[{i}].inertia"),
                "expected three positive principal moments",
            ));
        }
        if !b
            .products
            .as_ref()
            .is_none_or(|p| p.value().iter().all(|v| v.is_finite()))
        {
            return Err(ck.err(
                b.name.span(),
                format!("body[{i}].products"),
                "expected three finite numbers",
            ));
        }
        if !b.com.value().iter().all(|v| v.is_finite()) {
            return Err(ck.err(
                b.name.span(),
                format!("body[{i}].com"),
                "expected three finite numbers",
            ));
        }
    }
    Ok(bodies)
}

/// A `custom` joint's number of coordinates: its six transform axes, each
/// non-zero and finite, naming only its own coordinates, which must all be
/// used, listed in order of first use (OpenSim's order).
fn custom_coordinates(ck: &Checker<'_>, j: &Joint, i: usize) -> Result<usize, ModelError> {
    let field = format!("joint[{i}].transform");
    let Some(t) = &j.transform else {
        return Err(ck.err(
            j.name.span(),
            field,
            "a custom joint needs a transform of six axes",
        ));
    };
    let axes = t.get_ref();
    if axes.len() != 6 {
        return Err(ck.err(
            t.span(),
            field,
            format!(
                "expected six axes (rotation1..3, translation1..3), got {}",
                axes.len()
            ),
        ));
    }
    let mut used: Vec<&str> = Vec::new();
    for (k, a) in axes.iter().enumerate() {
        if !a.axis.iter().all(|v| v.is_finite()) || a.axis.iter().all(|v| *v == 0.0) {
            return Err(ck.err(
                t.span(),
                format!("{field}[{k}].axis"),
                "expected a non-zero finite vector",
            ));
        }
        if let Some(c) = &a.coordinate {
            if !j.coordinates.get_ref().contains(c) {
                return Err(ck.err(
                    t.span(),
                    format!("{field}[{k}].coordinate"),
                    format!("`{c}` is not one of the joint's coordinates"),
                ));
            }
            if !used.contains(&c.as_str()) {
                used.push(c);
            }
        }
    }
    let listed: Vec<&str> = j.coordinates.get_ref().iter().map(String::as_str).collect();
    if listed != used {
        return Err(ck.err(
            j.coordinates.span(),
            format!("joint[{i}].coordinates"),
            format!(
                "a custom joint lists the coordinates its axes use in order of first use: {used:?}"
            ),
        ));
    }
    Ok(used.len())
}

/// `[[coordinate]]` and `[[coupler]]`: known coordinates, each described
/// once, finite numbers, a range `min <= max`; a coupler's coordinates
/// differ and no coordinate is set by two couplers.
fn coordinate_specs(ck: &Checker<'_>, m: &ModelFile) -> Result<(), ModelError> {
    let known: BTreeMap<&str, ()> = m
        .joint
        .iter()
        .flat_map(|j| j.coordinates.get_ref().iter().map(|c| (c.as_str(), ())))
        .collect();
    let mut seen: BTreeMap<&str, ()> = BTreeMap::new();
    for (i, c) in m.coordinate.iter().enumerate() {
        let n = c.name.get_ref().as_str();
        let field = format!("coordinate[{i}]");
        if !known.contains_key(n) {
            return Err(ck.err(c.name.span(), field, format!("unknown coordinate `{n}`")));
        }
        if seen.insert(n, ()).is_some() {
            return Err(ck.err(
                c.name.span(),
                field,
                format!("coordinate `{n}` described twice"),
            ));
        }
        let range_ok = c
            .range
            .is_none_or(|[lo, hi]| lo.is_finite() && hi.is_finite() && lo <= hi);
        if !c.default.is_finite() || !range_ok {
            return Err(ck.err(
                c.name.span(),
                field,
                "expected a finite default and a finite range [min, max] with min <= max",
            ));
        }
    }
    let mut set: BTreeMap<&str, ()> = BTreeMap::new();
    for (i, c) in m.coupler.iter().enumerate() {
        let field = format!("coupler[{i}]");
        for s in [&c.dependent, &c.independent] {
            if !known.contains_key(s.get_ref().as_str()) {
                return Err(ck.err(
                    s.span(),
                    field,
                    format!("unknown coordinate `{}`", s.get_ref()),
                ));
            }
        }
        let d = c.dependent.get_ref().as_str();
        if d == c.independent.get_ref() || !c.scale.is_finite() || set.insert(d, ()).is_some() {
            return Err(ck.err(
                c.dependent.span(),
                field,
                format!("`{d}` must differ from the independent coordinate, be set by one coupler only, with a finite scale"),
            ));
        }
    }
    Ok(())
}

/// `[[joint]]`: unique names, known parent and child, one parent joint per
/// body, the coordinates and axis or rotation sequence the kind needs, and
/// every body reached by a joint.
fn joints<'m>(
    ck: &Checker<'_>,
    m: &'m ModelFile,
    names: &Names<'m>,
) -> Result<BTreeMap<&'m str, usize>, ModelError> {
    let mut joints: BTreeMap<&str, usize> = BTreeMap::new();
    let mut children: BTreeMap<&str, usize> = BTreeMap::new();
    let mut coords: BTreeMap<&str, usize> = BTreeMap::new();
    for (i, j) in m.joint.iter().enumerate() {
        let name = j.name.get_ref().as_str();
        if joints.insert(name, i).is_some() {
            return Err(ck.err(
                j.name.span(),
                format!("joint[{i}].name"),
                format!("duplicate joint `{name}`"),
            ));
        }
        names.body_ref(ck, &j.parent, format!("joint[{i}].parent"))?;
        names.body_ref(ck, &j.child, format!("joint[{i}].child"))?;
        let child = j.child.get_ref().as_str();
        if child == "ground" {
            return Err(ck.err(
                j.child.span(),
                format!("joint[{i}].child"),
                "the ground cannot be a child",
            ));
        }
        if children.insert(child, i).is_some() {
            return Err(ck.err(
                j.child.span(),
                format!("joint[{i}].child"),
                format!("body `{child}` has two parent joints"),
            ));
        }
        let want = match j.kind.n_coordinates() {
            Some(n) => n,
            None => custom_coordinates(ck, j, i)?,
        };
        if j.kind == JointKind::Scapulothoracic {
            let ok = j.scapulothoracic.is_some_and(|p| {
                p.radii.iter().all(|r| r.is_finite() && *r > 0.0)
                    && p.winging_origin.iter().all(|v| v.is_finite())
                    && p.winging_direction.is_finite()
            });
            if !ok {
                return Err(ck.err(
                    j.name.span(),
                    format!("joint[{i}].scapulothoracic"),
                    "a scapulothoracic joint needs positive finite radii and a finite winging origin and direction",
                ));
            }
        }
        let got = j.coordinates.get_ref().len();
        if got != want {
            return Err(ck.err(
                j.coordinates.span(),
                format!("joint[{i}].coordinates"),
                format!("a {:?} joint has {want} coordinates, got {got}", j.kind),
            ));
        }
        for c in j.coordinates.get_ref() {
            if coords.insert(c.as_str(), i).is_some() {
                return Err(ck.err(
                    j.coordinates.span(),
                    format!("joint[{i}].coordinates"),
                    format!("duplicate coordinate `{c}`"),
                ));
            }
        }
        if j.kind == JointKind::Hinge {
            match &j.axis {
                Some(a)
                    if a.get_ref().iter().all(|v| v.is_finite())
                        && a.get_ref().iter().any(|v| *v != 0.0) => {}
                Some(a) => {
                    return Err(ck.err(
                        a.span(),
                        format!("joint[{i}].axis"),
                        "expected a non-zero finite vector",
                    ))
                }
                None => {
                    return Err(ck.err(
                        j.name.span(),
                        format!("joint[{i}].axis"),
                        "a hinge needs an axis",
                    ))
                }
            }
        }
        if j.kind == JointKind::Spherical {
            match &j.sequence {
                Some(s) => {
                    let seq = s.get_ref();
                    let ok = seq.len() == 3 && seq.chars().all(|c| "xyz".contains(c)) && {
                        let b = seq.as_bytes();
                        b[0] != b[1] && b[1] != b[2]
                    };
                    if !ok {
                        return Err(ck.err(
                            s.span(),
                            format!("joint[{i}].sequence"),
                            format!("expected three axes of x, y, z with consecutive ones different (e.g. \"yzx\" or \"yzy\"), got \"{seq}\""),
                        ));
                    }
                }
                None => {
                    return Err(ck.err(
                        j.name.span(),
                        format!("joint[{i}].sequence"),
                        "a spherical joint needs a rotation sequence",
                    ))
                }
            }
        }
    }
    for (name, _) in names.bodies.iter() {
        if !children.contains_key(name) {
            let i = names.bodies[name];
            return Err(ck.err(
                m.body[i].name.span(),
                format!("body[{i}].name"),
                format!("body `{name}` has no joint to a parent"),
            ));
        }
    }
    Ok(joints)
}

/// `[[obstacle]]`: unique names, a known body, a positive radius, a
/// cylinder's axis.
fn obstacles<'m>(
    ck: &Checker<'_>,
    m: &'m ModelFile,
    names: &Names<'m>,
) -> Result<BTreeMap<&'m str, usize>, ModelError> {
    let mut obstacles: BTreeMap<&str, usize> = BTreeMap::new();
    for (i, o) in m.obstacle.iter().enumerate() {
        let name = o.name.get_ref().as_str();
        if obstacles.insert(name, i).is_some() {
            return Err(ck.err(
                o.name.span(),
                format!("obstacle[{i}].name"),
                format!("duplicate obstacle `{name}`"),
            ));
        }
        names.body_ref(ck, &o.body, format!("obstacle[{i}].body"))?;
        ck.positive(&o.radius, format!("obstacle[{i}].radius"))?;
        if o.kind == ObstacleKind::Cylinder && o.axis.is_none() {
            return Err(ck.err(
                o.name.span(),
                format!("obstacle[{i}].axis"),
                "a cylinder needs an axis",
            ));
        }
    }
    Ok(obstacles)
}

/// `[[wrap_object]]`: names unique among obstacles and wrap objects, a
/// known body, a finite pose, the dimensions the shape needs, a valid
/// quadrant.
fn wrap_objects<'m>(
    ck: &Checker<'_>,
    m: &'m ModelFile,
    names: &Names<'m>,
) -> Result<BTreeMap<&'m str, usize>, ModelError> {
    let mut wrap_objects: BTreeMap<&str, usize> = BTreeMap::new();
    for (i, w) in m.wrap_object.iter().enumerate() {
        let name = w.name.get_ref().as_str();
        let at = |f: &str| format!("wrap_object[{i}].{f}");
        if names.obstacles.contains_key(name) || wrap_objects.insert(name, i).is_some() {
            return Err(ck.err(
                w.name.span(),
                at("name"),
                format!("duplicate obstacle or wrap object `{name}`"),
            ));
        }
        names.body_ref(ck, &w.body, at("body"))?;
        let finite3 = |v: [f64; 3]| v.iter().all(|x| x.is_finite());
        if !finite3(w.translation.value()) || !finite3(w.xyz_body_rotation_deg.value()) {
            return Err(ck.err(
                w.name.span(),
                at("translation"),
                "expected three finite numbers (translation, xyz_body_rotation_deg)",
            ));
        }
        let need = |v: &Option<Spanned<Num<f64>>>, f: &str| -> Result<(), ModelError> {
            match v {
                Some(x) => ck.positive(x, at(f)),
                None => Err(ck.err(
                    w.name.span(),
                    at(f),
                    format!("a {:?} wrap object needs `{f}`", w.kind),
                )),
            }
        };
        match w.kind {
            WrapObjectKind::Cylinder => {
                need(&w.radius, "radius")?;
                need(&w.length, "length")?;
            }
            WrapObjectKind::Sphere => need(&w.radius, "radius")?,
            WrapObjectKind::Ellipsoid => match &w.radii {
                Some(r)
                    if r.get_ref()
                        .value()
                        .iter()
                        .all(|x| x.is_finite() && *x > 0.0) => {}
                Some(r) => {
                    return Err(ck.err(r.span(), at("radii"), "expected three positive semi-axes"))
                }
                None => {
                    return Err(ck.err(
                        w.name.span(),
                        at("radii"),
                        "an ellipsoid wrap object needs `radii`",
                    ))
                }
            },
        }
        if let Some(q) = &w.quadrant {
            if Quadrant::parse(q.get_ref()).is_none() {
                return Err(ck.err(
                    q.span(),
                    at("quadrant"),
                    format!(
                        "expected all, x, y, z, +x, -x, +y, -y, +z or -z, got \"{}\"",
                        q.get_ref()
                    ),
                ));
            }
        }
    }
    Ok(wrap_objects)
}

/// `[[point_constraint]]` and `[[weld_constraint]]`: names unique among
/// them, known bodies, two different bodies, finite locations and
/// orientations.
fn constraints(ck: &Checker<'_>, m: &ModelFile, names: &Names<'_>) -> Result<(), ModelError> {
    let mut seen: BTreeMap<&str, ()> = BTreeMap::new();
    let point = m.point_constraint.iter().map(|c| {
        (
            "point_constraint",
            &c.name,
            [&c.body_1, &c.body_2],
            [
                c.location_1.value(),
                c.location_2.value(),
                [0.0; 3],
                [0.0; 3],
            ],
        )
    });
    let weld = m.weld_constraint.iter().map(|c| {
        (
            "weld_constraint",
            &c.name,
            [&c.body_1, &c.body_2],
            [
                c.location_1.value(),
                c.location_2.value(),
                c.orientation_1.value(),
                c.orientation_2.value(),
            ],
        )
    });
    let mut index: BTreeMap<&str, usize> = BTreeMap::new();
    for (section, name, bodies, numbers) in point.chain(weld) {
        let i = index.entry(section).or_default();
        let at = |f: &str| format!("{section}[{i}].{f}");
        let n = name.get_ref().as_str();
        if seen.insert(n, ()).is_some() {
            return Err(ck.err(
                name.span(),
                at("name"),
                format!("duplicate constraint `{n}`"),
            ));
        }
        names.body_ref(ck, bodies[0], at("body_1"))?;
        names.body_ref(ck, bodies[1], at("body_2"))?;
        if bodies[0].get_ref() == bodies[1].get_ref() {
            return Err(ck.err(
                bodies[1].span(),
                at("body_2"),
                format!(
                    "`{}` is also body_1: a constraint joins two bodies",
                    bodies[1].get_ref()
                ),
            ));
        }
        if !numbers.iter().flatten().all(|x| x.is_finite()) {
            return Err(ck.err(
                name.span(),
                at("location_1"),
                "expected finite locations and orientations",
            ));
        }
        *i += 1;
    }
    Ok(())
}

/// `[[coordinate_force]]`: each [`CoordinateForceSpec::problem`]-free.
/// The coordinate is resolved by the assembly.
fn coordinate_forces(ck: &Checker<'_>, m: &ModelFile) -> Result<(), ModelError> {
    for (i, c) in m.coordinate_force.iter().enumerate() {
        if let Some((field, message)) = c.problem() {
            return Err(ck.err(
                c.name.span(),
                format!("coordinate_force[{i}].{field}"),
                message,
            ));
        }
    }
    Ok(())
}

/// `[[actuator]]`: unique names (among the actuators and the bundles),
/// the fields of its kind and no other, known bodies, a positive finite
/// optimal force, `min_control <= max_control` (not NaN, not both the same
/// infinity), finite non-zero axis and direction, finite point.
fn actuators(ck: &Checker<'_>, m: &ModelFile, names: &Names<'_>) -> Result<(), ModelError> {
    let mut seen: BTreeMap<&str, ()> = m
        .muscle
        .iter()
        .flat_map(|mu| &mu.bundle)
        .map(|b| (b.name.get_ref().as_str(), ()))
        .collect();
    for (i, a) in m.actuator.iter().enumerate() {
        let at = |f: &str| format!("actuator[{i}].{f}");
        let n = a.name.get_ref().as_str();
        if seen.insert(n, ()).is_some() {
            return Err(ck.err(
                a.name.span(),
                at("name"),
                format!("duplicate name `{n}` (actuators and bundles share the columns' names)"),
            ));
        }
        let f = a.optimal_force();
        if !(f.is_finite() && f > 0.0) {
            let span = a.optimal_force.as_ref().map_or(a.name.span(), |v| v.span());
            return Err(ck.err(
                span,
                at("optimal_force"),
                format!("expected a positive finite number, got {f}"),
            ));
        }
        let (lo, hi) = a.control_bounds();
        if lo.is_nan() || hi.is_nan() || lo > hi || lo == f64::INFINITY || hi == f64::NEG_INFINITY {
            return Err(ck.err(
                a.name.span(),
                at("min_control"),
                format!("expected min_control <= max_control, got [{lo}, {hi}]"),
            ));
        }
        let kind = *a.kind.get_ref();
        let uses = |field: &str| match kind {
            ActuatorKind::Coordinate => field == "coordinate",
            ActuatorKind::Torque => {
                ["body_a", "body_b", "axis", "torque_is_global"].contains(&field)
            }
            ActuatorKind::Point => [
                "body",
                "point",
                "point_is_global",
                "direction",
                "force_is_global",
            ]
            .contains(&field),
        };
        for (field, given) in [
            ("coordinate", a.coordinate.is_some()),
            ("body_a", a.body_a.is_some()),
            ("body_b", a.body_b.is_some()),
            ("axis", a.axis.is_some()),
            ("torque_is_global", a.torque_is_global.is_some()),
            ("body", a.body.is_some()),
            ("point", a.point.is_some()),
            ("point_is_global", a.point_is_global.is_some()),
            ("direction", a.direction.is_some()),
            ("force_is_global", a.force_is_global.is_some()),
        ] {
            if given && !uses(field) {
                return Err(ck.err(
                    a.kind.span(),
                    at(field),
                    format!("`{field}` is not a field of a {kind:?} actuator"),
                ));
            }
        }
        let required = match kind {
            ActuatorKind::Coordinate => ("coordinate", a.coordinate.as_ref()),
            ActuatorKind::Torque => ("body_a", a.body_a.as_ref()),
            ActuatorKind::Point => ("body", a.body.as_ref()),
        };
        let Some(name) = required.1 else {
            return Err(ck.err(
                a.name.span(),
                at(required.0),
                format!("a {kind:?} actuator needs `{}`", required.0),
            ));
        };
        if kind != ActuatorKind::Coordinate {
            names.body_ref(ck, name, at(required.0))?;
        }
        if let Some(b) = &a.body_b {
            names.body_ref(ck, b, at("body_b"))?;
        }
        for (field, v) in [("axis", &a.axis), ("direction", &a.direction)] {
            if let Some(v) = v {
                let x = v.get_ref();
                let norm = x.iter().map(|c| c * c).sum::<f64>().sqrt();
                if !(norm.is_finite() && norm > 0.0) {
                    return Err(ck.err(v.span(), at(field), "expected a finite non-zero vector"));
                }
            }
        }
        if let Some(p) = &a.point {
            if !p.get_ref().iter().all(|c| c.is_finite()) {
                return Err(ck.err(p.span(), at("point"), "expected three finite numbers"));
            }
        }
    }
    Ok(())
}

/// `[[muscle]]`: unique muscle and bundle names, at least one bundle each,
/// and every bundle as [`check_bundle`] says.
fn muscles(ck: &Checker<'_>, m: &ModelFile, names: &Names<'_>) -> Result<(), ModelError> {
    let mut bundle_names: BTreeMap<&str, ()> = BTreeMap::new();
    let mut muscle_names: BTreeMap<&str, ()> = BTreeMap::new();
    for (mi, mu) in m.muscle.iter().enumerate() {
        let mname = mu.name.get_ref().as_str();
        if muscle_names.insert(mname, ()).is_some() {
            return Err(ck.err(
                mu.name.span(),
                format!("muscle[{mi}].name"),
                format!("duplicate muscle `{mname}`"),
            ));
        }
        if mu.bundle.is_empty() {
            return Err(ck.err(
                mu.name.span(),
                format!("muscle[{mi}].bundle"),
                "a muscle needs at least one bundle",
            ));
        }
        for (bi, b) in mu.bundle.iter().enumerate() {
            let at = |f: &str| format!("muscle[{mi}].bundle[{bi}].{f}");
            let bname = b.name.get_ref().as_str();
            if bundle_names.insert(bname, ()).is_some() {
                return Err(ck.err(
                    b.name.span(),
                    at("name"),
                    format!("duplicate bundle `{bname}`"),
                ));
            }
            check_bundle(ck, names, b, &at)?;
        }
    }
    Ok(())
}

/// One bundle: positive parameters, slack length and pennation in range, a
/// path of at least two points on known bodies, wraps over known obstacles
/// or wrap objects (not both) on existing segments, valid Thelen curves.
fn check_bundle(
    ck: &Checker<'_>,
    names: &Names<'_>,
    b: &Bundle,
    at: &dyn Fn(&str) -> String,
) -> Result<(), ModelError> {
    ck.positive(&b.f0, at("f0"))?;
    ck.positive(&b.optimal_fibre_length, at("optimal_fibre_length"))?;
    ck.positive(&b.volume, at("volume"))?;
    ck.positive(&b.pcsa, at("pcsa"))?;
    let (lo, hi) = b.control_bounds();
    if !(lo.is_finite() && hi.is_finite() && 0.0 <= lo && lo <= hi) {
        let span = b
            .min_control
            .as_ref()
            .or(b.max_control.as_ref())
            .map_or(0..0, |s| s.span());
        return Err(ck.err(
            span,
            at("min_control"),
            format!(
                "expected finite bounds with 0 <= min_control <= max_control, got [{lo}, {hi}]"
            ),
        ));
    }
    let slack = b.tendon_slack_length.get_ref().value();
    if !(slack.is_finite() && slack >= 0.0) {
        return Err(ck.err(
            b.tendon_slack_length.span(),
            at("tendon_slack_length"),
            format!("expected a finite number >= 0, got {slack}"),
        ));
    }
    let pen = b.pennation_deg.get_ref().value();
    if !(pen.is_finite() && (0.0..90.0).contains(&pen)) {
        return Err(ck.err(
            b.pennation_deg.span(),
            at("pennation_deg"),
            format!("expected degrees in [0, 90), got {pen} (radians given as degrees?)"),
        ));
    }
    check_path(ck, names, (&b.points, &b.wrap, &b.path_wrap), at)?;
    if !b.wrap.is_empty() && !b.path_wrap.is_empty() {
        return Err(ck.err(
            b.name.span(),
            at("path_wrap"),
            "a bundle uses either `wrap` (obstacles) or `path_wrap` (wrap objects), not both",
        ));
    }
    if let Some(m) = &b.millard {
        let a = &m.active_force_length;
        let v = &m.force_velocity;
        let f = &m.fiber_force_length;
        let t = &m.tendon_force_length;
        let numbers = [
            a.min_norm_active_fiber_length,
            a.transition_norm_fiber_length,
            a.max_norm_active_fiber_length,
            a.shallow_ascending_slope,
            a.minimum_value,
            v.concentric_slope_at_vmax,
            v.concentric_slope_near_vmax,
            v.isometric_slope,
            v.eccentric_slope_at_vmax,
            v.eccentric_slope_near_vmax,
            v.max_eccentric_velocity_force_multiplier,
            v.concentric_curviness,
            v.eccentric_curviness,
            f.strain_at_zero_force,
            f.strain_at_one_norm_force,
            t.strain_at_one_norm_force,
            m.fiber_damping,
        ];
        let optional = [
            f.stiffness_at_low_force,
            f.stiffness_at_one_norm_force,
            f.curviness,
            t.stiffness_at_one_norm_force,
            t.norm_force_at_toe_end,
            t.curviness,
        ];
        let triple =
            |o: &[Option<f64>]| o.iter().all(Option::is_some) || o.iter().all(Option::is_none);
        let ok = numbers
            .iter()
            .chain(optional.iter().flatten())
            .all(|x| x.is_finite())
            && m.maximum_pennation_angle > 0.0
            && m.maximum_pennation_angle <= std::f64::consts::FRAC_PI_2
            && m.max_contraction_velocity.is_finite()
            && m.max_contraction_velocity > 0.0
            && (0.0..=1.0).contains(&m.default_activation)
            && triple(&optional[..3])
            && triple(&optional[3..]);
        if !ok || b.thelen.is_some() {
            return Err(ck.err(
                b.name.span(),
                at("millard"),
                "expected finite numbers, maximum_pennation_angle in (0, π/2] rad, positive max_contraction_velocity, default_activation in [0, 1], each curve's optional stiffness/curviness all given or all absent, and no `thelen` beside it",
            ));
        }
    }
    if let Some(d) = &b.degroote {
        let ok = d.active_force_width_scale >= 1.0
            && d.active_force_width_scale.is_finite()
            && d.passive_fiber_strain_at_one_norm_force > 0.0
            && d.passive_fiber_strain_at_one_norm_force.is_finite()
            && d.max_contraction_velocity > 0.0
            && d.max_contraction_velocity.is_finite();
        if !ok || b.thelen.is_some() || b.millard.is_some() {
            return Err(ck.err(
                b.name.span(),
                at("degroote"),
                "expected finite active_force_width_scale ≥ 1, positive passive_fiber_strain_at_one_norm_force and max_contraction_velocity, and no `thelen` or `millard` beside it",
            ));
        }
    }
    if let Some(t) = &b.thelen {
        let ok = [t.kshape_active, t.af, t.max_contraction_velocity]
            .iter()
            .all(|x| x.is_finite() && *x > 0.0)
            && t.flen.is_finite()
            && t.flen > 1.0;
        if !ok {
            return Err(ck.err(
                b.name.span(),
                at("thelen"),
                "expected positive kshape_active, af, max_contraction_velocity and flen > 1",
            ));
        }
    }
    Ok(())
}

/// A path: at least two points on known bodies, each either fixed (finite
/// `position`), moving or conditional as [`PathPointSpec`] allows, wraps
/// over known obstacles on existing segments and over known wrap objects
/// on point ranges within it.
fn check_path(
    ck: &Checker<'_>,
    names: &Names<'_>,
    (points, wrap, path_wrap): (&Spanned<Vec<PathPointSpec>>, &[WrapSpec], &[PathWrapSpec]),
    at: &dyn Fn(&str) -> String,
) -> Result<(), ModelError> {
    let pts = points.get_ref();
    if pts.len() < 2 {
        return Err(ck.err(
            points.span(),
            at("points"),
            format!("a path needs at least two points, got {}", pts.len()),
        ));
    }
    for (pi, p) in pts.iter().enumerate() {
        names.body_ref(ck, &p.body, at(&format!("points[{pi}].body")))?;
        let problem = match (&p.position, &p.moving, &p.active) {
            (None, None, _) => Some("a point needs `position` (or `moving`)"),
            (Some(_), Some(_), _) => Some("`position` and `moving` exclude each other"),
            (None, Some(_), Some(_)) => Some("a moving point cannot also be conditional"),
            (Some(x), None, _) if !x.value().iter().all(|v| v.is_finite()) => {
                Some("`position`: expected three finite numbers")
            }
            (None, Some(m), None) if !(m.clamp[0] <= m.clamp[1]) => {
                Some("`moving.clamp`: expected [least, largest]")
            }
            (_, _, Some(a)) if !(a.range[0] <= a.range[1]) => {
                Some("`active.range`: expected [least, largest]")
            }
            _ => None,
        };
        if let Some(message) = problem {
            return Err(ck.err(p.body.span(), at(&format!("points[{pi}]")), message));
        }
    }
    for (wi, w) in wrap.iter().enumerate() {
        let o = w.obstacle.get_ref().as_str();
        if !names.obstacles.contains_key(o) {
            return Err(ck.err(
                w.obstacle.span(),
                at(&format!("wrap[{wi}].obstacle")),
                format!("unknown obstacle `{o}`"),
            ));
        }
        let s = *w.segment.get_ref();
        if s + 1 >= pts.len() {
            return Err(ck.err(
                w.segment.span(),
                at(&format!("wrap[{wi}].segment")),
                format!(
                    "segment {s} does not exist: the path has {} segments",
                    pts.len() - 1
                ),
            ));
        }
    }
    for (wi, w) in path_wrap.iter().enumerate() {
        let o = w.object.get_ref().as_str();
        if !names.wrap_objects.contains_key(o) {
            return Err(ck.err(
                w.object.span(),
                at(&format!("path_wrap[{wi}].object")),
                format!("unknown wrap object `{o}`"),
            ));
        }
        let first = w.first.as_ref().map_or(0, |f| *f.get_ref());
        let last = w.last.as_ref().map_or(pts.len() - 1, |l| *l.get_ref());
        if !(first < last && last < pts.len()) {
            return Err(ck.err(
                w.object.span(),
                at(&format!("path_wrap[{wi}].first")),
                format!(
                    "range {first}..={last} is not within the {} path points (first < last)",
                    pts.len()
                ),
            ));
        }
    }
    Ok(())
}

/// `[[ligament]]`, `[[point_spring]]` and `[[bushing]]`: unique names
/// among them; a positive finite resting length, a finite pcsa force >= 0
/// and a valid path ([`check_path`]); known bodies, finite points, a
/// finite stiffness and a finite rest length >= 0; known bodies and finite
/// frames, stiffnesses and dampings.
fn path_forces(ck: &Checker<'_>, m: &ModelFile, names: &Names<'_>) -> Result<(), ModelError> {
    let mut seen: BTreeMap<String, ()> = BTreeMap::new();
    let mut unique = |s: &Spanned<String>, field: String| {
        let name = s.get_ref();
        if seen.insert(name.clone(), ()).is_some() {
            Err(ck.err(s.span(), field, format!("duplicate name `{name}`")))
        } else {
            Ok(())
        }
    };
    for (i, l) in m.ligament.iter().enumerate() {
        let at = |f: &str| format!("ligament[{i}].{f}");
        unique(&l.name, at("name"))?;
        let rest = *l.resting_length.get_ref();
        if !(rest.is_finite() && rest > 0.0) {
            return Err(ck.err(
                l.resting_length.span(),
                at("resting_length"),
                format!("expected a positive finite length (m), got {rest}"),
            ));
        }
        let force = *l.pcsa_force.get_ref();
        if !(force.is_finite() && force >= 0.0) {
            return Err(ck.err(
                l.pcsa_force.span(),
                at("pcsa_force"),
                format!("expected a finite force >= 0 (N), got {force}"),
            ));
        }
        check_path(ck, names, (&l.points, &[], &l.path_wrap), &at)?;
    }
    for (i, p) in m.point_spring.iter().enumerate() {
        let at = |f: &str| format!("point_spring[{i}].{f}");
        unique(&p.name, at("name"))?;
        names.body_ref(ck, &p.body1, at("body1"))?;
        names.body_ref(ck, &p.body2, at("body2"))?;
        let problem = if !p.point1.iter().chain(&p.point2).all(|x| x.is_finite()) {
            Some((
                "point1",
                "expected three finite numbers per point".to_string(),
            ))
        } else if !p.stiffness.is_finite() {
            Some((
                "stiffness",
                format!("expected a finite number, got {}", p.stiffness),
            ))
        } else if !(p.rest_length.is_finite() && p.rest_length >= 0.0) {
            Some((
                "rest_length",
                format!("expected a finite length >= 0 (m), got {}", p.rest_length),
            ))
        } else {
            None
        };
        if let Some((field, message)) = problem {
            return Err(ck.err(p.name.span(), at(field), message));
        }
    }
    for (i, b) in m.bushing.iter().enumerate() {
        let at = |f: &str| format!("bushing[{i}].{f}");
        unique(&b.name, at("name"))?;
        names.body_ref(ck, &b.body_1, at("body_1"))?;
        names.body_ref(ck, &b.body_2, at("body_2"))?;
        for (field, v) in [
            ("location_1", b.location_1),
            ("orientation_1", b.orientation_1),
            ("location_2", b.location_2),
            ("orientation_2", b.orientation_2),
            ("rotational_stiffness", b.rotational_stiffness),
            ("translational_stiffness", b.translational_stiffness),
            ("rotational_damping", b.rotational_damping),
            ("translational_damping", b.translational_damping),
        ] {
            if !v.iter().all(|x| x.is_finite()) {
                return Err(ck.err(
                    b.name.span(),
                    at(field),
                    format!("expected three finite numbers, got {v:?}"),
                ));
            }
        }
    }
    Ok(())
}

/// `[[contact]]`: known bodies, positive semi-axes, at least one point.
fn contacts(ck: &Checker<'_>, m: &ModelFile, names: &Names<'_>) -> Result<(), ModelError> {
    for (i, c) in m.contact.iter().enumerate() {
        names.body_ref(ck, &c.body, format!("contact[{i}].body"))?;
        names.body_ref(
            ck,
            &c.ellipsoid_body,
            format!("contact[{i}].ellipsoid_body"),
        )?;
        if !c
            .radii
            .get_ref()
            .value()
            .iter()
            .all(|r| r.is_finite() && *r > 0.0)
        {
            return Err(ck.err(
                c.radii.span(),
                format!("contact[{i}].radii"),
                "expected three positive semi-axes",
            ));
        }
        if c.points.get_ref().is_empty() {
            return Err(ck.err(
                c.points.span(),
                format!("contact[{i}].points"),
                "expected at least one point",
            ));
        }
    }
    Ok(())
}

/// `[glenoid]`: a known non-weld joint, non-zero finite directions,
/// thresholds >= 0.
fn glenoid(ck: &Checker<'_>, m: &ModelFile, names: &Names<'_>) -> Result<(), ModelError> {
    if let Some(g) = &m.glenoid {
        let jn = g.joint.get_ref().as_str();
        if !names.joints.contains_key(jn) {
            return Err(ck.err(
                g.joint.span(),
                "glenoid.joint",
                format!("unknown joint `{jn}`"),
            ));
        }
        if m.joint[names.joints[jn]].kind == JointKind::Weld {
            return Err(ck.err(
                g.joint.span(),
                "glenoid.joint",
                "a weld has no GH force to limit",
            ));
        }
        for (name, v) in [
            ("normal", &g.normal),
            ("superior", &g.superior),
            ("anterior", &g.anterior),
        ] {
            let x = v.get_ref();
            if !(x.iter().all(|c| c.is_finite()) && x.iter().any(|c| *c != 0.0)) {
                return Err(ck.err(
                    v.span(),
                    format!("glenoid.{name}"),
                    "expected a non-zero finite vector",
                ));
            }
        }
        if let Some(e) = &g.elevation {
            names.body_ref(ck, &e.body, "glenoid.elevation.body".into())?;
            for (name, v) in [
                ("down", Some(&e.down)),
                ("humerus_axis", e.humerus_axis.as_ref()),
            ] {
                let Some(v) = v else { continue };
                let x = v.get_ref();
                if !(x.iter().all(|c| c.is_finite()) && x.iter().any(|c| *c != 0.0)) {
                    return Err(ck.err(
                        v.span(),
                        format!("glenoid.elevation.{name}"),
                        "expected a non-zero finite vector",
                    ));
                }
            }
        }
        if let Some((name, x)) = g.thresholds.first_invalid() {
            return Err(ck.err(
                g.joint.span(),
                format!("glenoid.thresholds.{name}"),
                format!("expected a ratio >= 0 (or inf), got {x}"),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
pub(crate) mod tests_support {
    /// A valid model (one hinge, one bundle wrapped over a sphere), the
    /// fixture of every unit test that needs a small model file.
    pub const GOOD: &str = r#"
[model]
name = "test"
gravity = { value = [0.0, -9.81, 0.0], source = "standard gravity" }

[[body]]
name = "humerus"
mass = { value = 2.0, source = "our choice" }
com = [0.0, -0.15, 0.0]
inertia = [0.015, 0.002, 0.015]

[[joint]]
name = "shoulder"
kind = "hinge"
parent = "ground"
child = "humerus"
parent_location = [0.0, 0.0, 0.0]
child_location = [0.0, 0.0, 0.0]
axis = [0.0, 0.0, 1.0]
coordinates = ["shoulder_elevation"]

[[obstacle]]
name = "head"
kind = "sphere"
body = "humerus"
centre = [0.0, 0.0, 0.0]
radius = 0.025

[[muscle]]
name = "deltoid"
[[muscle.bundle]]
name = "deltoid_middle"
f0 = 900.0
optimal_fibre_length = 0.10
tendon_slack_length = 0.05
pennation_deg = 15.0
volume = 3.0e-4
pcsa = 3.0e-3
points = [
  { body = "ground", position = [0.03, 0.06, 0.0] },
  { body = "humerus", position = [0.02, -0.12, 0.0] },
]
wrap = [{ obstacle = "head", segment = 0 }]
"#;
}

#[cfg(test)]
mod tests {
    use super::*;

    use super::tests_support::GOOD;

    fn error_of(edit: &str, with: &str) -> ModelError {
        assert!(GOOD.contains(edit), "test edit `{edit}` not in the model");
        let text = GOOD.replacen(edit, with, 1);
        parse_model(&text, "m.toml").expect_err("the edited model must be rejected")
    }

    fn line_with(text: &str, needle: &str) -> usize {
        text.lines().position(|l| l.contains(needle)).unwrap() + 1
    }

    #[test]
    fn the_good_model_parses_with_its_sources() {
        let m = parse_model(GOOD, "m.toml").unwrap();
        assert_eq!(m.body[0].mass.get_ref().value(), 2.0);
        assert_eq!(m.body[0].mass.get_ref().source(), Some("our choice"));
        assert_eq!(m.model.gravity.source(), Some("standard gravity"));
        assert_eq!(m.muscle[0].bundle[0].f0.get_ref().value(), 900.0);
        assert_eq!(m.muscle[0].bundle[0].points.get_ref().len(), 2);
    }

    #[test]
    fn every_error_names_file_line_and_field() {
        let cases: [(&str, &str, &str, &str); 14] = [
            ("f0 = 900.0", "f0 = -900.0", "f0", "positive"),
            ("volume = 3.0e-4", "volume = 0.0", "volume", "positive"),
            (
                "optimal_fibre_length = 0.10",
                "optimal_fibre_length = \"x\"",
                "optimal_fibre_length",
                "",
            ),
            (
                "pennation_deg = 15.0",
                "pennation_deg = 120.0",
                "pennation_deg",
                "degrees",
            ),
            (
                "mass = { value = 2.0, source = \"our choice\" }",
                "mass = 0.0",
                "mass",
                "positive",
            ),
            (
                "child = \"humerus\"",
                "child = \"femur\"",
                "child",
                "unknown body",
            ),
            (
                "{ body = \"humerus\", position",
                "{ body = \"ulna\", position",
                "points[1].body",
                "unknown body",
            ),
            (
                "obstacle = \"head\"",
                "obstacle = \"tail\"",
                "obstacle",
                "unknown obstacle",
            ),
            ("segment = 0", "segment = 1", "segment", "does not exist"),
            (
                "coordinates = [\"shoulder_elevation\"]",
                "coordinates = [\"a\", \"b\"]",
                "coordinates",
                "1 coordinates",
            ),
            ("radius = 0.025", "radius = -1.0", "radius", "positive"),
            ("kind = \"hinge\"", "kind = \"socket\"", "kind", "variant"),
            (
                "name = \"deltoid_middle\"",
                "name = \"deltoid_middle\"\nbogus = 3",
                "bogus",
                "unknown field",
            ),
            ("pcsa = 3.0e-3\n", "", "pcsa", "missing"),
        ];
        for (edit, with, field, msg) in cases {
            let e = error_of(edit, with);
            assert_eq!(e.file, "m.toml");
            assert!(
                e.field.contains(field),
                "`{with}`: field `{}` should name `{field}` ({e})",
                e.field
            );
            assert!(
                e.message.contains(msg),
                "`{with}`: message `{}` should say `{msg}`",
                e.message
            );
            assert!(e.line > 0, "`{with}`: no line ({e})");
            // the line points at the edit, or (missing fields) at its table
            let text = GOOD.replacen(edit, with, 1);
            if !with.is_empty() {
                let want = line_with(&text, with.lines().last().unwrap().trim());
                assert!(
                    e.line == want || e.line + 1 == want || e.line == want + 1,
                    "`{with}`: line {} but the edit is on line {want}",
                    e.line
                );
            }
        }
    }

    /// GOOD's hinge as an OpenSim custom joint with oriented frames, a
    /// coordinate description and a coupler.
    fn custom_model() -> String {
        let lin = "function = { linear = [1.0, 0.0] }";
        let zero = "function = { constant = 0.0 }";
        GOOD.replacen(
            "kind = \"hinge\"",
            "kind = \"custom\"",
            1,
        )
        .replacen(
            "axis = [0.0, 0.0, 1.0]\ncoordinates = [\"shoulder_elevation\"]",
            &format!(
                "parent_orientation = [0.1, 0.0, 0.0]\ncoordinates = [\"shoulder_elevation\", \"shoulder_slide\"]\ntransform = [\n  {{ axis = [0.0, 0.0, 1.0], coordinate = \"shoulder_elevation\", {lin} }},\n  {{ axis = [1.0, 0.0, 0.0], {zero} }},\n  {{ axis = [0.0, 1.0, 0.0], {zero} }},\n  {{ axis = [1.0, 0.0, 0.0], coordinate = \"shoulder_slide\", function = {{ polynomial = [0.01, 0.0] }} }},\n  {{ axis = [0.0, 1.0, 0.0], {zero} }},\n  {{ axis = [0.0, 0.0, 1.0], {zero} }},\n]\n\n[[coordinate]]\nname = \"shoulder_elevation\"\ndefault = 0.2\nrange = [-1.0, 2.0]\nclamped = true\n\n[[coupler]]\ndependent = \"shoulder_slide\"\nindependent = \"shoulder_elevation\"\nfunction = {{ linear = [0.5, 0.0] }}\n"
            ),
            1,
        )
    }

    #[test]
    fn custom_joints_coordinates_and_couplers_parse_and_are_checked() {
        let text = custom_model();
        let m = parse_model(&text, "m.toml").unwrap();
        assert_eq!(m.joint[0].kind, JointKind::Custom);
        assert_eq!(m.joint[0].transform.as_ref().unwrap().get_ref().len(), 6);
        assert_eq!(m.coordinate[0].default, 0.2);
        assert_eq!(m.coupler[0].scale, 1.0);
        let bad = |from: &str, to: &str, field: &str, says: &str| {
            assert!(text.contains(from), "{from}");
            let t = text.replacen(from, to, 1);
            let e = parse_model(&t, "m.toml").expect_err(to);
            assert!(
                e.field.contains(field) && e.message.contains(says) && e.line > 0,
                "{to}: {e}"
            );
        };
        bad(
            "  { axis = [0.0, 0.0, 1.0], function = { constant = 0.0 } },\n]",
            "]",
            "joint[0].transform",
            "six axes",
        );
        bad(
            "coordinate = \"shoulder_slide\", function",
            "coordinate = \"elbow\", function",
            "transform[3].coordinate",
            "not one of the joint's coordinates",
        );
        bad(
            "coordinates = [\"shoulder_elevation\", \"shoulder_slide\"]",
            "coordinates = [\"shoulder_slide\", \"shoulder_elevation\"]",
            "joint[0].coordinates",
            "order of first use",
        );
        bad(
            "axis = [1.0, 0.0, 0.0], coordinate",
            "axis = [0.0, 0.0, 0.0], coordinate",
            "transform[3].axis",
            "non-zero",
        );
        bad(
            "name = \"shoulder_elevation\"\ndefault",
            "name = \"shoulder_rotation\"\ndefault",
            "coordinate[0]",
            "unknown coordinate",
        );
        bad(
            "range = [-1.0, 2.0]",
            "range = [2.0, -1.0]",
            "coordinate[0]",
            "min <= max",
        );
        bad(
            "independent = \"shoulder_elevation\"",
            "independent = \"shoulder_slide\"",
            "coupler[0]",
            "must differ",
        );
        bad(
            "kind = \"custom\"",
            "kind = \"scapulothoracic\"",
            "joint[0].scapulothoracic",
            "positive finite radii",
        );
    }

    #[test]
    fn structure_errors() {
        let dup = GOOD.replacen("[[obstacle]]", "[[body]]\nname = \"humerus\"\nmass = 1.0\ncom = [0.0, 0.0, 0.0]\ninertia = [1.0, 1.0, 1.0]\n\n[[obstacle]]", 1);
        let e = parse_model(&dup, "m.toml").unwrap_err();
        assert!(e.message.contains("duplicate body"), "{e}");
        let orphan = GOOD.replacen("[[obstacle]]", "[[body]]\nname = \"scapula\"\nmass = 1.0\ncom = [0.0, 0.0, 0.0]\ninertia = [1.0, 1.0, 1.0]\n\n[[obstacle]]", 1);
        let e = parse_model(&orphan, "m.toml").unwrap_err();
        assert!(e.message.contains("no joint"), "{e}");
        let e = parse_model("[model\nname = 1", "bad.toml").unwrap_err();
        assert_eq!(e.line, 1, "{e}");
        let e = parse_model("", "empty.toml").unwrap_err();
        assert!(e.message.contains("model"), "{e}");
        for garbage in [
            "\u{0}",
            "[[muscle]]\nname = \"x\"",
            "model = 3",
            "[model]\nname = \"a\"\ngravity = [1, 2]",
        ] {
            assert!(parse_model(garbage, "g.toml").is_err());
        }
    }
}

#[cfg(test)]
mod section_tests {
    use super::tests_support::GOOD;
    use super::*;

    fn glenoid(body: &str) -> String {
        format!("{GOOD}\n[glenoid]\n{body}\n")
    }
    const AXES: &str =
        "normal = [1.0, 0.0, 0.0]\nsuperior = [0.0, 1.0, 0.0]\nanterior = [0.0, 0.0, 1.0]";
    const TH: &str =
        "thresholds = { anterior = 0.3, posterior = 0.3, superior = 0.55, inferior = 0.55 }";

    #[test]
    fn glenoid_criterion_and_contact_sections_are_checked() {
        assert!(parse_model(
            &glenoid(&format!("joint = \"shoulder\"\n{AXES}\n{TH}")),
            "m.toml"
        )
        .is_ok());
        let e = parse_model(
            &glenoid(&format!("joint = \"hip\"\n{AXES}\n{TH}")),
            "m.toml",
        )
        .unwrap_err();
        assert!(
            e.field == "glenoid.joint" && e.message.contains("unknown joint") && e.line > 0,
            "{e}"
        );
        let bad_th =
            "thresholds = { anterior = -1.0, posterior = 0.3, superior = 0.5, inferior = 0.5 }";
        let e = parse_model(
            &glenoid(&format!("joint = \"shoulder\"\n{AXES}\n{bad_th}")),
            "m.toml",
        )
        .unwrap_err();
        assert!(e.field.contains("thresholds.anterior"), "{e}");
        let zero =
            "normal = [0.0, 0.0, 0.0]\nsuperior = [0.0, 1.0, 0.0]\nanterior = [0.0, 0.0, 1.0]";
        let e = parse_model(
            &glenoid(&format!("joint = \"shoulder\"\n{zero}\n{TH}")),
            "m.toml",
        )
        .unwrap_err();
        assert!(e.field == "glenoid.normal" && e.line > 0, "{e}");
        let e = parse_model(
            &format!("{GOOD}\n[criterion]\nkind = \"j1\"\nc1 = 1.0\n"),
            "m.toml",
        )
        .unwrap_err();
        assert!(e.message.contains("c1, c2 and c3"), "{e}");
        let contact = |radii: &str| {
            format!("{GOOD}\n[[contact]]\nname = \"st\"\nbody = \"humerus\"\nellipsoid_body = \"ground\"\ncentre = [0.0, 0.0, 0.0]\nradii = {radii}\npoints = [[0.0, 0.0, 0.0]]\n")
        };
        let e = parse_model(&contact("[0.1, 0.0, 0.1]"), "m.toml").unwrap_err();
        assert!(e.field == "contact[0].radii" && e.line > 0, "{e}");
        assert!(parse_model(&contact("[0.1, 0.2, 0.1]"), "m.toml").is_ok());
    }

    /// A bundle's `millard` table: OpenSim's defaults for what it leaves
    /// out; its mistakes are named with line and field.
    #[test]
    fn millard_table_parses_and_is_checked() {
        let with = |table: &str| {
            GOOD.replace(
                "wrap = [{ obstacle = \"head\", segment = 0 }]",
                &format!("wrap = [{{ obstacle = \"head\", segment = 0 }}]\nmillard = {table}"),
            )
        };
        let m = parse_model(
            &with("{ fiber_damping = 0.0, active_force_length = { minimum_value = 0.2 }, tendon_force_length = { strain_at_one_norm_force = 0.04 } }"),
            "m.toml",
        )
        .unwrap();
        let s = m.muscle[0].bundle[0].millard.unwrap();
        assert_eq!(s.fiber_damping, 0.0);
        assert_eq!(s.active_force_length.minimum_value, 0.2);
        assert_eq!(s.active_force_length.transition_norm_fiber_length, 0.73);
        assert_eq!(s.tendon_force_length.strain_at_one_norm_force, 0.04);
        assert_eq!(s.force_velocity, MillardVelocity::default());
        assert_eq!(s.maximum_pennation_angle, 0.1f64.acos());
        for (table, says) in [
            (
                "{ fiber_force_length = { curviness = 0.5 } }",
                "all given or all absent",
            ),
            (
                "{ maximum_pennation_angle = 0.0 }",
                "maximum_pennation_angle",
            ),
            ("{ force_velocity = { isometric_slope = nan } }", "finite"),
        ] {
            let e = parse_model(&with(table), "m.toml").unwrap_err();
            assert!(e.line > 0 && e.field.ends_with("millard"), "{e}");
            assert!(e.message.contains(says), "{e}");
        }
        let e = parse_model(&with("{ fibre_damping = 0.1 }"), "m.toml").unwrap_err();
        assert!(e.message.contains("unknown field `fibre_damping`"), "{e}");
        // the De Groote table likewise
        let de_groote =
            |table: &str| with("{}").replace("millard = {}", &format!("degroote = {table}"));
        let m = parse_model(&de_groote("{ active_force_width_scale = 1.5 }"), "m.toml").unwrap();
        let d = m.muscle[0].bundle[0].degroote.unwrap();
        assert_eq!(d.active_force_width_scale, 1.5);
        assert_eq!(d.passive_fiber_strain_at_one_norm_force, 0.6);
        let e =
            parse_model(&de_groote("{ active_force_width_scale = 0.5 }"), "m.toml").unwrap_err();
        assert!(e.line > 0 && e.field.ends_with("degroote"), "{e}");
    }

    /// `[[wrap_object]]` and `path_wrap` parse, and their mistakes are
    /// named with line and field.
    #[test]
    fn wrap_objects_parse_and_are_checked() {
        let with = |object: &str, bundle: &str| {
            GOOD.replace(
                "[[muscle]]",
                &format!("[[wrap_object]]\n{object}\n\n[[muscle]]"),
            )
            .replace("wrap = [{ obstacle = \"head\", segment = 0 }]", bundle)
        };
        let ok = with(
            "name = \"cyl\"\nkind = \"cylinder\"\nbody = \"humerus\"\ntranslation = [0.0, -0.1, 0.0]\nradius = 0.01\nlength = 0.05\nquadrant = \"-y\"",
            "path_wrap = [{ object = \"cyl\" }]\nthelen = { kshape_active = 0.5, af = 0.3, flen = 1.8, max_contraction_velocity = 10.0 }",
        );
        let m = parse_model(&ok, "m.toml").unwrap();
        assert_eq!(m.wrap_object.len(), 1);
        assert_eq!(m.muscle[0].bundle[0].path_wrap.len(), 1);
        assert_eq!(m.muscle[0].bundle[0].thelen.unwrap().flen, 1.8);
        // the ellipsoid method: OpenSim's default, or as written
        assert_eq!(
            m.muscle[0].bundle[0].path_wrap[0].method,
            WrapMethod::Hybrid
        );
        let axial = ok.replace(
            "{ object = \"cyl\" }",
            "{ object = \"cyl\", method = \"axial\" }",
        );
        let m = parse_model(&axial, "m.toml").unwrap();
        assert_eq!(m.muscle[0].bundle[0].path_wrap[0].method, WrapMethod::Axial);
        let e = parse_model(&axial.replace("\"axial\"", "\"fan\""), "m.toml").unwrap_err();
        assert!(e.line > 0 && e.field == "path_wrap", "{e}");
        assert!(e.message.contains("unknown variant `fan`"), "{e}");
        let bad = |object: &str, bundle: &str, field: &str, says: &str| {
            let text = with(object, bundle);
            let e = parse_model(&text, "m.toml").unwrap_err();
            assert_eq!(e.field, field, "{e}");
            assert!(e.message.contains(says), "{e}");
            assert!(e.line > 0, "{e}");
        };
        let cyl = "name = \"cyl\"\nkind = \"cylinder\"\nbody = \"humerus\"\ntranslation = [0.0, 0.0, 0.0]\nradius = 0.01\nlength = 0.05";
        bad(
            &format!("{cyl}\nquadrant = \"up\""),
            "path_wrap = [{ object = \"cyl\" }]",
            "wrap_object[0].quadrant",
            "expected all",
        );
        bad(
            cyl,
            "path_wrap = [{ object = \"nope\" }]",
            "muscle[0].bundle[0].path_wrap[0].object",
            "unknown wrap object",
        );
        bad(
            cyl,
            "path_wrap = [{ object = \"cyl\", first = 1, last = 1 }]",
            "muscle[0].bundle[0].path_wrap[0].first",
            "range 1..=1",
        );
        bad(
            "name = \"e\"\nkind = \"ellipsoid\"\nbody = \"humerus\"\ntranslation = [0.0, 0.0, 0.0]\nradii = [0.01, 0.0, 0.01]",
            "path_wrap = [{ object = \"e\" }]",
            "wrap_object[0].radii",
            "positive semi-axes",
        );
        bad(
            cyl,
            "path_wrap = [{ object = \"cyl\" }]\nwrap = [{ obstacle = \"head\", segment = 0 }]",
            "muscle[0].bundle[0].path_wrap",
            "not both",
        );
    }
}
