//! Muscle paths in 3D for one pose: lengths, lengthening speeds and force
//! directions of a bundle's path through via points, wrapping over spheres
//! and cylinders.
//!
//! Everything is in the **ground frame** at one instant. The caller has
//! already transformed every point to ground coordinates and knows its
//! ground-frame velocity; this module only does geometry.
//!
//! # Path and wrapping rule
//!
//! A bundle is an ordered list of [`PathPoint`]s (origin, via points,
//! insertion). Segment `k` joins point `k` to point `k + 1`. At most one
//! [`Obstacle`] may act on a segment: this is the single-obstacle version of
//! the obstacle-set method (Garner & Pandy 2000).
//!
//! * If the straight segment `P → S` does not enter the obstacle it stays
//!   straight. Sphere: the distance from the centre to the *segment* (not
//!   the infinite line) is `>= radius`. Cylinder (infinite, no end caps):
//!   the same test in the projection on the plane ⊥ axis (segment against
//!   circle).
//! * Otherwise the segment is the shortest path from `P` to `S` around the
//!   obstacle: a straight tangent line `P → T1`, a geodesic arc `T1 → T2` on
//!   the surface and a straight tangent line `T2 → S`.
//!   * Sphere: the great-circle arc in the plane through `P`, `S` and the
//!     centre (the short way round; a sphere has no side).
//!   * Cylinder: in the projection on the plane ⊥ axis the tangent–arc–
//!     tangent path around the circle in the rotation sense given by
//!     [`WrapSide`]; the axial coordinate is distributed linearly along the
//!     unrolled 2D length. Unrolling the cylinder (and its tangent planes)
//!     onto a plane is an isometry, so this is the exact shortest path in
//!     the chosen sense — a helix on the surface with straight tangent lines
//!     of the same slope — not an approximation.
//!
//! The length is continuous when a path lifts off the obstacle on the short
//! side (the arc shrinks to zero). Forcing the long way round (a cylinder
//! side that is not the short one) is discontinuous at lift-off, as in any
//! side-constrained wrap. Unlike OpenSim's constrained quadrant, a straight
//! line that *misses* the cylinder is never forced round the far side.
//!
//! # Speeds
//!
//! The lengthening speed is `dl/dt = Σ (v_end − v_start)·u` over the straight
//! parts, `u` the unit vector of the part in path direction. Tangent points
//! are taken as material points of the obstacle's body, with velocity
//! `v_c + ω × (T − c)` from the obstacle's [`RigidMotion`]. The arc adds
//! nothing: the wrapped length is stationary with respect to sliding the
//! tangent points over the surface, and the geodesic between two material
//! points of a rigid surface keeps its length (the tests prove the speed
//! against finite differences).
//!
//! # Force directions
//!
//! [`BundlePath::forces`] gives, per unit tension, the forces the bundle
//! applies to the bodies. Let the polyline be the path points with, for each
//! wrapped segment, its two tangent points `T1`, `T2` inserted in path order;
//! its straight parts are all consecutive pairs except the arcs `T1 → T2`.
//! The force at a polyline point `x` is the sum, over the straight parts that
//! touch `x`, of the unit vector from `x` towards the other end of that part:
//!
//! * origin: `u_1` (towards the next point); insertion: `−u_last`;
//! * interior via point: `u_next − u_prev`, where `u_prev`, `u_next` are the
//!   unit vectors of the incoming and outgoing parts in path direction (so
//!   the sum of the unit vectors pointing from the point to its neighbours);
//! * tangent points, applied to the obstacle's body at the tangent point:
//!   `−u_in` at `T1` (towards `P`) and `u_out` at `T2` (towards `S`).
//!
//! The two tangent-point forces are exactly the wrench the wrapped arc
//! exerts on the obstacle (net force `u_out − u_in`; for a frictionless
//! sphere their moment about the centre is zero). With these conventions
//! `Σ f·v = −dl/dt` for any motion, so the generalized force of a tension
//! `F` is `Q = −F ∂l/∂q`.

use std::f64::consts::PI;
use std::fmt;

use crate::biomech::geometry::{add, cross, dot, finite, norm, scale, sub};

/// Lengths (m) at or below this are treated as zero: consecutive points this
/// close are coincident, and a point this close to an obstacle's surface
/// (tangent length) counts as inside it.
pub const MIN_LENGTH: f64 = 1e-12;

/// A point of a bundle's path, in the ground frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathPoint {
    /// Id of the body the point is fixed to.
    pub body: usize,
    /// Ground-frame position (m).
    pub position: [f64; 3],
    /// Ground-frame velocity of this material point (m/s).
    pub velocity: [f64; 3],
}

/// Rigid-body velocity field of an obstacle's body: a material point at `x`
/// moves with `linear + angular × (x − centre)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidMotion {
    /// Ground-frame velocity of the obstacle's centre (m/s).
    pub linear: [f64; 3],
    /// Ground-frame angular velocity of the obstacle's body (rad/s).
    pub angular: [f64; 3],
}

impl RigidMotion {
    /// An obstacle at rest.
    pub const STATIC: RigidMotion = RigidMotion {
        linear: [0.0; 3],
        angular: [0.0; 3],
    };

    /// Velocity of the material point at `x` of a body whose point `centre`
    /// moves with `self.linear`.
    pub fn velocity_at(&self, centre: [f64; 3], x: [f64; 3]) -> [f64; 3] {
        add(self.linear, cross(self.angular, sub(x, centre)))
    }
}

/// Which way a path goes round a cylinder.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WrapSide {
    /// Travelling from `P` to `S`, the path turns positively (right-handed)
    /// about the cylinder's axis.
    Positive,
    /// Travelling from `P` to `S`, the path turns negatively about the axis.
    Negative,
    /// The path passes on the side this ground-frame vector points to (the
    /// OpenSim quadrant, e.g. the cylinder's `+x` transformed to ground): of
    /// the two senses, the one whose arc midpoint has the larger component
    /// along the vector's part ⊥ axis (ties: [`WrapSide::Positive`]).
    Toward([f64; 3]),
}

/// A wrapping surface fixed to a body, in ground coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Surface {
    /// A sphere.
    Sphere {
        /// Id of the body the sphere is fixed to.
        body: usize,
        /// Ground-frame centre (m).
        centre: [f64; 3],
        /// Radius (m), `> 0`.
        radius: f64,
    },
    /// An infinite circular cylinder.
    Cylinder {
        /// Id of the body the cylinder is fixed to.
        body: usize,
        /// A ground-frame point on the axis (m); the centre of its motion.
        centre: [f64; 3],
        /// Ground-frame axis direction (unit; normalized here).
        axis: [f64; 3],
        /// Radius (m), `> 0`.
        radius: f64,
        /// Which way the path goes round.
        side: WrapSide,
    },
}

impl Surface {
    /// Id of the body the surface is fixed to.
    pub fn body(&self) -> usize {
        match *self {
            Surface::Sphere { body, .. } | Surface::Cylinder { body, .. } => body,
        }
    }

    /// The surface's centre (the sphere's centre, the cylinder's axis point).
    pub fn centre(&self) -> [f64; 3] {
        match *self {
            Surface::Sphere { centre, .. } | Surface::Cylinder { centre, .. } => centre,
        }
    }
}

/// A wrapping obstacle acting on one segment of a path.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Obstacle {
    /// Segment index: the obstacle acts between path points `segment` and
    /// `segment + 1`.
    pub segment: usize,
    /// Shape, pose and body.
    pub surface: Surface,
    /// Velocity field of the obstacle's body (about the surface's centre).
    pub motion: RigidMotion,
}

/// Per unit tension, the force a bundle applies to one body at one point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointForce {
    /// Id of the body the force acts on.
    pub body: usize,
    /// Ground-frame point of application (m).
    pub point: [f64; 3],
    /// Ground-frame force per unit tension (a unit vector at the ends and
    /// tangent points, `u_next − u_prev` at interior via points).
    pub direction: [f64; 3],
}

/// Where a wrapped segment touches its obstacle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    /// Index of the obstacle in the slice given to [`bundle_path`].
    pub obstacle: usize,
    /// First tangent point `T1` (ground, m).
    pub first: [f64; 3],
    /// Second tangent point `T2` (ground, m).
    pub last: [f64; 3],
    /// Length of the geodesic arc `T1 → T2` on the surface (m).
    pub arc_length: f64,
}

/// One segment of a path.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SegmentPath {
    /// Length of the segment (m), arc included.
    pub length: f64,
    /// Lengthening speed of the segment (m/s).
    pub speed: f64,
    /// The contact, when the segment wraps.
    pub contact: Option<Contact>,
}

/// A bundle's path at one pose.
#[derive(Clone, Debug, PartialEq)]
pub struct BundlePath {
    /// Total length `l` (m).
    pub length: f64,
    /// Lengthening speed `dl/dt` (m/s).
    pub speed: f64,
    /// Per unit tension, the forces on the bodies, in path order: one entry
    /// per path point, and for a wrapped segment its two tangent-point
    /// entries (on the obstacle's body) between the segment's ends.
    /// `Σ direction·v(point) = −dl/dt`.
    pub forces: Vec<PointForce>,
    /// Per segment: length, speed and contact.
    pub segments: Vec<SegmentPath>,
}

/// Why a path could not be computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PathError {
    /// A path needs at least two points.
    TooFewPoints {
        /// Number of points given.
        count: usize,
    },
    /// A path point has a non-finite position or velocity.
    NonFinitePoint {
        /// Path point index.
        point: usize,
    },
    /// An obstacle has a non-finite centre, axis, side or motion.
    NonFiniteObstacle {
        /// Obstacle index.
        obstacle: usize,
    },
    /// Two consecutive path points coincide (closer than [`MIN_LENGTH`]).
    CoincidentPoints {
        /// Segment index.
        segment: usize,
    },
    /// An obstacle names a segment the path does not have.
    SegmentOutOfRange {
        /// Obstacle index.
        obstacle: usize,
        /// The segment it names.
        segment: usize,
    },
    /// Two obstacles act on one segment (only one per segment is supported).
    SharedSegment {
        /// Segment index.
        segment: usize,
    },
    /// An obstacle's radius is not finite and positive.
    InvalidRadius {
        /// Obstacle index.
        obstacle: usize,
    },
    /// A cylinder's axis has (nearly) zero length.
    InvalidAxis {
        /// Obstacle index.
        obstacle: usize,
    },
    /// A [`WrapSide::Toward`] vector has no part ⊥ the cylinder's axis.
    InvalidSide {
        /// Obstacle index.
        obstacle: usize,
    },
    /// An end of the obstacle's segment is inside the obstacle or on its
    /// surface (tangent length at most [`MIN_LENGTH`]).
    PointInsideObstacle {
        /// Obstacle index.
        obstacle: usize,
        /// Path point index.
        point: usize,
    },
    /// A sphere's centre lies on the segment, so the wrapping plane (and
    /// the shortest path) is not unique.
    AmbiguousWrap {
        /// Obstacle index.
        obstacle: usize,
    },
    /// The computation overflowed (inputs of absurd magnitude).
    NonFiniteResult,
}

impl fmt::Display for PathError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            PathError::TooFewPoints { count } => {
                write!(f, "a path needs at least 2 points, got {count}")
            }
            PathError::NonFinitePoint { point } => {
                write!(f, "path point {point} is not finite")
            }
            PathError::NonFiniteObstacle { obstacle } => {
                write!(f, "obstacle {obstacle} is not finite")
            }
            PathError::CoincidentPoints { segment } => {
                write!(f, "the ends of segment {segment} coincide")
            }
            PathError::SegmentOutOfRange { obstacle, segment } => {
                write!(
                    f,
                    "obstacle {obstacle} names segment {segment}, which the path does not have"
                )
            }
            PathError::SharedSegment { segment } => {
                write!(f, "more than one obstacle on segment {segment}")
            }
            PathError::InvalidRadius { obstacle } => {
                write!(f, "obstacle {obstacle} has a radius that is not positive")
            }
            PathError::InvalidAxis { obstacle } => {
                write!(f, "obstacle {obstacle} has a zero axis")
            }
            PathError::InvalidSide { obstacle } => {
                write!(f, "obstacle {obstacle} has a side vector along its axis")
            }
            PathError::PointInsideObstacle { obstacle, point } => {
                write!(f, "path point {point} is inside obstacle {obstacle}")
            }
            PathError::AmbiguousWrap { obstacle } => {
                write!(
                    f,
                    "the segment passes through the centre of obstacle {obstacle}"
                )
            }
            PathError::NonFiniteResult => write!(f, "the path computation overflowed"),
        }
    }
}

impl std::error::Error for PathError {}

/// Computes a bundle's path at one pose: length, lengthening speed, force
/// directions and per-segment contacts (see the module docs for the rules
/// and conventions).
///
/// `points` are the path points in order (origin first); each obstacle acts
/// on the segment it names, at most one per segment.
pub fn bundle_path(points: &[PathPoint], obstacles: &[Obstacle]) -> Result<BundlePath, PathError> {
    check_points(points)?;
    let nseg = points.len() - 1;
    let mut on_segment: Vec<Option<usize>> = vec![None; nseg];
    for (j, o) in obstacles.iter().enumerate() {
        validate(j, o)?;
        if o.segment >= nseg {
            return Err(PathError::SegmentOutOfRange {
                obstacle: j,
                segment: o.segment,
            });
        }
        if on_segment[o.segment].is_some() {
            return Err(PathError::SharedSegment { segment: o.segment });
        }
        on_segment[o.segment] = Some(j);
    }

    // Path-ordered polyline: path points with tangent points inserted.
    let mut nodes: Vec<Node> = Vec::with_capacity(points.len() + 2 * obstacles.len());
    nodes.push(Node::of(&points[0]));
    let mut segments = Vec::with_capacity(nseg);
    let (mut length, mut speed) = (0.0, 0.0);
    for k in 0..nseg {
        let (p, s) = (&points[k], &points[k + 1]);
        if norm(sub(s.position, p.position)) <= MIN_LENGTH {
            return Err(PathError::CoincidentPoints { segment: k });
        }
        let start = nodes.len() - 1;
        let (contact, mut seg_len) = match on_segment[k] {
            Some(j) => match wrap_segment(j, k, &obstacles[j], p.position, s.position)? {
                Some(w) => {
                    let o = &obstacles[j];
                    for t in [w.t1, w.t2] {
                        nodes.push(Node {
                            body: o.surface.body(),
                            x: t,
                            v: o.motion.velocity_at(o.surface.centre(), t),
                            f: [0.0; 3],
                        });
                    }
                    let contact = Contact {
                        obstacle: j,
                        first: w.t1,
                        last: w.t2,
                        arc_length: w.arc,
                    };
                    (Some(contact), w.arc)
                }
                None => (None, 0.0),
            },
            None => (None, 0.0),
        };
        nodes.push(Node::of(s));
        let end = nodes.len() - 1;
        // Straight parts: start → end, or start → T1 and T2 → end.
        let parts = if contact.is_some() {
            [(start, start + 1), (start + 2, end)]
        } else {
            [(start, end), (end, end)]
        };
        let mut seg_speed = 0.0;
        for (a, b) in parts {
            if a == b {
                continue;
            }
            let d = sub(nodes[b].x, nodes[a].x);
            let len = norm(d);
            let u = scale(1.0 / len, d);
            seg_len += len;
            seg_speed += dot(sub(nodes[b].v, nodes[a].v), u);
            nodes[a].f = add(nodes[a].f, u);
            nodes[b].f = sub(nodes[b].f, u);
        }
        segments.push(SegmentPath {
            length: seg_len,
            speed: seg_speed,
            contact,
        });
        length += seg_len;
        speed += seg_speed;
    }
    let forces: Vec<PointForce> = nodes
        .iter()
        .map(|n| PointForce {
            body: n.body,
            point: n.x,
            direction: n.f,
        })
        .collect();
    BundlePath::checked(length, speed, forces, segments)
}

/// At least two points, each with a finite position and velocity.
pub(crate) fn check_points(points: &[PathPoint]) -> Result<(), PathError> {
    if points.len() < 2 {
        return Err(PathError::TooFewPoints {
            count: points.len(),
        });
    }
    for (i, p) in points.iter().enumerate() {
        if !(finite(p.position) && finite(p.velocity)) {
            return Err(PathError::NonFinitePoint { point: i });
        }
    }
    Ok(())
}

impl BundlePath {
    /// The path from its parts, or [`PathError::NonFiniteResult`] if a
    /// length, speed, point or direction is not finite.
    pub(crate) fn checked(
        length: f64,
        speed: f64,
        forces: Vec<PointForce>,
        segments: Vec<SegmentPath>,
    ) -> Result<BundlePath, PathError> {
        let all_finite = length.is_finite()
            && speed.is_finite()
            && forces
                .iter()
                .all(|f| finite(f.direction) && finite(f.point));
        if !all_finite {
            return Err(PathError::NonFiniteResult);
        }
        Ok(BundlePath {
            length,
            speed,
            forces,
            segments,
        })
    }
}

/// A point of the polyline: body, position, velocity, accumulated force.
#[derive(Clone, Copy, Debug)]
struct Node {
    body: usize,
    x: [f64; 3],
    v: [f64; 3],
    f: [f64; 3],
}

impl Node {
    fn of(p: &PathPoint) -> Node {
        Node {
            body: p.body,
            x: p.position,
            v: p.velocity,
            f: [0.0; 3],
        }
    }
}

/// Tangent points and arc length of one wrapped segment.
#[derive(Clone, Copy, Debug)]
struct Wrap {
    t1: [f64; 3],
    t2: [f64; 3],
    arc: f64,
}

fn validate(j: usize, o: &Obstacle) -> Result<(), PathError> {
    let bad = Err(PathError::NonFiniteObstacle { obstacle: j });
    if !(finite(o.motion.linear) && finite(o.motion.angular)) {
        return bad;
    }
    let radius = match o.surface {
        Surface::Sphere { centre, radius, .. } => {
            if !finite(centre) {
                return bad;
            }
            radius
        }
        Surface::Cylinder {
            centre,
            axis,
            radius,
            side,
            ..
        } => {
            let side_ok = match side {
                WrapSide::Toward(d) => finite(d),
                _ => true,
            };
            if !(finite(centre) && finite(axis) && side_ok) {
                return bad;
            }
            let n = norm(axis);
            if !(n > 1e-12) {
                return Err(PathError::InvalidAxis { obstacle: j });
            }
            if let WrapSide::Toward(d) = side {
                let a = scale(1.0 / n, axis);
                if !(norm(reject(d, a)) > 1e-12 * norm(d)) {
                    return Err(PathError::InvalidSide { obstacle: j });
                }
            }
            radius
        }
    };
    if !(radius.is_finite() && radius > 0.0) {
        return Err(PathError::InvalidRadius { obstacle: j });
    }
    Ok(())
}

/// Tangent length and tangent angle (`acos(r/d)`) from a point at distance
/// `d` from a centre; errors when the point is inside or on the surface.
fn tangent(d: f64, r: f64, j: usize, point: usize) -> Result<(f64, f64), PathError> {
    let t = ((d - r) * (d + r)).max(0.0).sqrt();
    if !(d > r && t > MIN_LENGTH) {
        return Err(PathError::PointInsideObstacle { obstacle: j, point });
    }
    Ok((t, t.atan2(r)))
}

/// Distance from the origin to the segment `p → s`.
fn segment_distance(p: [f64; 3], s: [f64; 3]) -> f64 {
    let d = sub(s, p);
    let dd = dot(d, d);
    let t = if dd > 0.0 {
        (-dot(p, d) / dd).clamp(0.0, 1.0)
    } else {
        0.0
    };
    norm(add(p, scale(t, d)))
}

/// `r (cos θ e1 + sin θ e2)`.
fn on_circle(r: f64, theta: f64, e1: [f64; 3], e2: [f64; 3]) -> [f64; 3] {
    add(scale(r * theta.cos(), e1), scale(r * theta.sin(), e2))
}

/// Wraps segment `k` (from `p` to `s`) over obstacle `j`, or `None` when it
/// stays straight.
fn wrap_segment(
    j: usize,
    k: usize,
    o: &Obstacle,
    p: [f64; 3],
    s: [f64; 3],
) -> Result<Option<Wrap>, PathError> {
    match o.surface {
        Surface::Sphere { centre, radius, .. } => wrap_sphere(j, k, centre, radius, p, s),
        Surface::Cylinder {
            centre,
            axis,
            radius,
            side,
            ..
        } => wrap_cylinder(j, k, centre, axis, radius, side, p, s),
    }
}

fn wrap_sphere(
    j: usize,
    k: usize,
    c: [f64; 3],
    r: f64,
    p: [f64; 3],
    s: [f64; 3],
) -> Result<Option<Wrap>, PathError> {
    let (p, s) = (sub(p, c), sub(s, c));
    let (dp, ds) = (norm(p), norm(s));
    let (_, ap) = tangent(dp, r, j, k)?;
    let (_, as_) = tangent(ds, r, j, k + 1)?;
    if !(segment_distance(p, s) < r) {
        return Ok(None);
    }
    let n = cross(p, s);
    let nn = norm(n);
    if !(nn > 1e-12 * dp * ds) {
        return Err(PathError::AmbiguousWrap { obstacle: j });
    }
    let e1 = scale(1.0 / dp, p);
    let e2 = cross(scale(1.0 / nn, n), e1);
    let gamma = nn.atan2(dot(p, s));
    let theta = (gamma - ap - as_).max(0.0);
    Ok(Some(Wrap {
        t1: add(c, on_circle(r, ap, e1, e2)),
        t2: add(c, on_circle(r, gamma - as_, e1, e2)),
        arc: r * theta,
    }))
}

#[allow(clippy::too_many_arguments)]
fn wrap_cylinder(
    j: usize,
    k: usize,
    c: [f64; 3],
    axis: [f64; 3],
    r: f64,
    side: WrapSide,
    p: [f64; 3],
    s: [f64; 3],
) -> Result<Option<Wrap>, PathError> {
    let a = scale(1.0 / norm(axis), axis);
    let (p, s) = (sub(p, c), sub(s, c));
    let (zp, zs) = (dot(p, a), dot(s, a));
    let (pp, sp) = (reject(p, a), reject(s, a));
    let (dp, ds) = (norm(pp), norm(sp));
    let (tp, ap) = tangent(dp, r, j, k)?;
    let (ts, as_) = tangent(ds, r, j, k + 1)?;
    if !(segment_distance(pp, sp) < r) {
        return Ok(None);
    }
    let e1 = scale(1.0 / dp, pp);
    // Angle from pp to sp in sense σ, in [0, 2π).
    let sweep = |sigma: f64| {
        let mut phi = (sigma * dot(cross(pp, sp), a)).atan2(dot(pp, sp));
        if phi < 0.0 {
            phi += 2.0 * PI;
        }
        phi
    };
    let sigma = match side {
        WrapSide::Positive => 1.0,
        WrapSide::Negative => -1.0,
        WrapSide::Toward(d) => {
            let d = reject(d, a);
            let score = |sigma: f64| {
                let mid = 0.5 * (ap + sweep(sigma) - as_);
                dot(on_circle(1.0, mid, e1, scale(sigma, cross(a, e1))), d)
            };
            if score(1.0) >= score(-1.0) {
                1.0
            } else {
                -1.0
            }
        }
    };
    let e2 = scale(sigma, cross(a, e1));
    let phi = sweep(sigma);
    let theta = (phi - ap - as_).max(0.0);
    let arc2d = r * theta;
    let l2d = tp + arc2d + ts;
    let dz = zs - zp;
    let z1 = zp + dz * (tp / l2d);
    let z2 = zp + dz * ((tp + arc2d) / l2d);
    Ok(Some(Wrap {
        t1: add(c, add(scale(z1, a), on_circle(r, ap, e1, e2))),
        t2: add(c, add(scale(z2, a), on_circle(r, phi - as_, e1, e2))),
        arc: arc2d.hypot(dz * (arc2d / l2d)),
    }))
}

/// The part of `v` ⊥ the unit vector `a`.
fn reject(v: [f64; 3], a: [f64; 3]) -> [f64; 3] {
    sub(v, scale(dot(v, a), a))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// splitmix64, so the tests need no `rand`.
    struct Rng(u64);

    impl Rng {
        fn uniform(&mut self) -> f64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
        }
        fn range(&mut self, lo: f64, hi: f64) -> f64 {
            lo + (hi - lo) * self.uniform()
        }
        fn vec(&mut self, m: f64) -> [f64; 3] {
            [self.range(-m, m), self.range(-m, m), self.range(-m, m)]
        }
        fn unit(&mut self) -> [f64; 3] {
            loop {
                let v = self.vec(1.0);
                let n = norm(v);
                if n > 0.1 && n < 1.0 {
                    return scale(1.0 / n, v);
                }
            }
        }
    }

    fn pt(body: usize, position: [f64; 3], velocity: [f64; 3]) -> PathPoint {
        PathPoint {
            body,
            position,
            velocity,
        }
    }

    fn still(position: [f64; 3]) -> PathPoint {
        pt(0, position, [0.0; 3])
    }

    /// Rotates `v` by `angle` about the unit vector `k` (Rodrigues).
    fn rot(k: [f64; 3], angle: f64, v: [f64; 3]) -> [f64; 3] {
        let (s, c) = angle.sin_cos();
        add(
            add(scale(c, v), scale(s, cross(k, v))),
            scale(dot(k, v) * (1.0 - c), k),
        )
    }

    fn normalize(v: [f64; 3]) -> [f64; 3] {
        scale(1.0 / norm(v), v)
    }

    fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
        norm(sub(a, b))
    }

    /// `Σ f·v` over the force entries, with `vel(body, point)`.
    fn power(path: &BundlePath, vel: impl Fn(usize, [f64; 3]) -> [f64; 3]) -> f64 {
        path.forces
            .iter()
            .map(|f| dot(f.direction, vel(f.body, f.point)))
            .sum()
    }

    fn sphere(body: usize, centre: [f64; 3], radius: f64, segment: usize) -> Obstacle {
        Obstacle {
            segment,
            surface: Surface::Sphere {
                body,
                centre,
                radius,
            },
            motion: RigidMotion::STATIC,
        }
    }

    fn cylinder(
        centre: [f64; 3],
        axis: [f64; 3],
        radius: f64,
        side: WrapSide,
        segment: usize,
    ) -> Obstacle {
        Obstacle {
            segment,
            surface: Surface::Cylinder {
                body: 0,
                centre,
                axis,
                radius,
                side,
            },
            motion: RigidMotion::STATIC,
        }
    }

    /// Analytic length of the tangent–arc–tangent path round a circle of
    /// radius `r` at the origin from `p` to `s` (2D), the short or the long
    /// way: √(|p|²−r²) + √(|s|²−r²) + r (angle − acos(r/|p|) − acos(r/|s|)).
    fn circle_path(p: [f64; 2], s: [f64; 2], r: f64, long: bool) -> f64 {
        let (dp, ds) = (p[0].hypot(p[1]), s[0].hypot(s[1]));
        let gamma = ((p[0] * s[0] + p[1] * s[1]) / (dp * ds)).acos();
        let angle = if long { 2.0 * PI - gamma } else { gamma };
        (dp * dp - r * r).sqrt()
            + (ds * ds - r * r).sqrt()
            + r * (angle - (r / dp).acos() - (r / ds).acos())
    }

    // 1. Straight paths.

    #[test]
    fn straight_two_point_path_with_moving_ends() {
        let (p, vp) = ([0.1, 0.2, 0.3], [0.5, -0.2, 0.1]);
        let (s, vs) = ([0.4, -0.1, 0.9], [-0.3, 0.7, 0.2]);
        let path = bundle_path(&[pt(1, p, vp), pt(2, s, vs)], &[]).unwrap();
        let d = sub(s, p);
        let l = (0.3f64 * 0.3 + 0.3 * 0.3 + 0.6 * 0.6).sqrt();
        // d·(vs − vp) = 0.3·(−0.8) + (−0.3)·0.9 + 0.6·0.1 = −0.45
        let speed = -0.45 / l;
        assert!((path.length - l).abs() < 1e-12, "{}", path.length - l);
        assert!((path.speed - speed).abs() < 1e-12, "{}", path.speed - speed);
        assert_eq!(path.forces.len(), 2);
        let u = scale(1.0 / l, d);
        assert_eq!((path.forces[0].body, path.forces[1].body), (1, 2));
        assert!(dist(path.forces[0].direction, u) < 1e-15);
        assert!(dist(path.forces[1].direction, scale(-1.0, u)) < 1e-15);
        let vel = |b: usize, _x: [f64; 3]| if b == 1 { vp } else { vs };
        assert!((power(&path, vel) + path.speed).abs() < 1e-15);
    }

    #[test]
    fn via_point_force_is_u_next_minus_u_prev() {
        let pts = [
            pt(0, [0.0, 0.0, 0.0], [0.0; 3]),
            pt(1, [0.3, 0.1, 0.0], [0.2, -0.1, 0.3]),
            pt(2, [0.5, -0.2, 0.1], [-0.4, 0.2, 0.1]),
        ];
        let path = bundle_path(&pts, &[]).unwrap();
        let u1 = normalize(sub(pts[1].position, pts[0].position));
        let u2 = normalize(sub(pts[2].position, pts[1].position));
        let l = dist(pts[1].position, pts[0].position) + dist(pts[2].position, pts[1].position);
        assert!((path.length - l).abs() < 1e-15);
        assert!(dist(path.forces[1].direction, sub(u2, u1)) < 1e-15);
        let v = |b: usize, _x: [f64; 3]| pts[b].velocity;
        assert!((power(&path, v) + path.speed).abs() < 1e-15);
        // Speed by central differences along the velocities.
        let h = 1e-6;
        let moved = |t: f64| -> f64 {
            let q: Vec<PathPoint> = pts
                .iter()
                .map(|p| pt(p.body, add(p.position, scale(t, p.velocity)), p.velocity))
                .collect();
            bundle_path(&q, &[]).unwrap().length
        };
        let fd = (moved(h) - moved(-h)) / (2.0 * h);
        assert!((fd - path.speed).abs() < 1e-9, "{}", fd - path.speed);
    }

    // 2. Sphere.

    #[test]
    fn sphere_wrap_matches_the_analytic_geodesic() {
        let c = [0.1, 0.2, -0.1];
        let r = 1.0;
        let p = [-1.9, 0.7, 0.1];
        let s = [2.0, -0.1, 0.3];
        let path = bundle_path(&[still(p), still(s)], &[sphere(3, c, r, 0)]).unwrap();
        let (pc, sc) = (sub(p, c), sub(s, c));
        let (dp, ds) = (norm(pc), norm(sc));
        let angle = (dot(pc, sc) / (dp * ds)).acos();
        let arc = angle - (r / dp).acos() - (r / ds).acos();
        let l = (dp * dp - r * r).sqrt() + (ds * ds - r * r).sqrt() + r * arc;
        assert!(arc > 0.5);
        let err = (path.length - l).abs();
        assert!(err < 1e-9, "{err}");
        let contact = path.segments[0].contact.unwrap();
        assert!((contact.arc_length - r * arc).abs() < 1e-12);
        // Tangent points: on the sphere, tangent, in the plane (P, S, c).
        let n = normalize(cross(pc, sc));
        for (t, x) in [(contact.first, p), (contact.last, s)] {
            assert!((dist(t, c) - r).abs() < 1e-15);
            assert!(dot(sub(x, t), sub(t, c)).abs() < 1e-15);
            assert!(dot(sub(t, c), n).abs() < 1e-15);
        }
        // Forces: P, T1, T2, S; the tangent-point forces are on the sphere's
        // body, with zero moment about the centre (frictionless).
        assert_eq!(path.forces.len(), 4);
        assert_eq!(path.forces[1].body, 3);
        assert_eq!(path.forces[2].body, 3);
        let moment = path.forces[1..3]
            .iter()
            .fold([0.0; 3], |m, f| add(m, cross(sub(f.point, c), f.direction)));
        assert!(norm(moment) < 1e-15, "{moment:?}");
        println!("sphere geodesic: |Δl| = {err:.2e}");
    }

    #[test]
    fn sphere_missed_by_the_segment_is_straight() {
        let c = [0.0; 3];
        // The line misses the sphere.
        let (p, s) = ([-1.0, 0.6, 0.0], [1.0, 0.5, 0.2]);
        let path = bundle_path(&[still(p), still(s)], &[sphere(0, c, 0.5, 0)]).unwrap();
        assert!(path.segments[0].contact.is_none());
        assert_eq!(path.length, dist(p, s));
        assert_eq!(path.forces.len(), 2);
        // The line hits the sphere but the segment stops short of it.
        let (p, s) = ([-2.0, 0.1, 0.0], [-1.0, 0.1, 0.0]);
        let path = bundle_path(&[still(p), still(s)], &[sphere(0, c, 0.5, 0)]).unwrap();
        assert!(path.segments[0].contact.is_none());
        assert_eq!(path.length, dist(p, s));
    }

    #[test]
    fn sphere_lift_off_is_continuous() {
        // From P = (−3, 0, 0) the tangent to the unit sphere in z = 0 reaches
        // x = 3 at y* = 1.5·√2.
        let ystar = 1.5 * 2f64.sqrt();
        let len = |y: f64| {
            let path = bundle_path(
                &[still([-3.0, 0.0, 0.0]), still([3.0, y, 0.0])],
                &[sphere(0, [0.0; 3], 1.0, 0)],
            )
            .unwrap();
            (path.length, path.segments[0].contact.is_some())
        };
        let (below, wrapped) = len(ystar - 5e-11);
        let (above, straight) = len(ystar + 5e-11);
        assert!(wrapped && !straight);
        assert!((below - above).abs() < 1e-9, "{}", below - above);
        assert_eq!(above, dist([-3.0, 0.0, 0.0], [3.0, ystar + 5e-11, 0.0]));
        println!("sphere lift-off jump: {:.2e}", (below - above).abs());
    }

    // 3. Cylinder.

    /// The canonical scene (axis z through the origin, r = 1) moved by a
    /// rotation about `k` by `angle` and a translation `shift`.
    struct Frame {
        k: [f64; 3],
        angle: f64,
        shift: [f64; 3],
    }

    impl Frame {
        fn point(&self, x: [f64; 3]) -> [f64; 3] {
            add(rot(self.k, self.angle, x), self.shift)
        }
        fn dir(&self, x: [f64; 3]) -> [f64; 3] {
            rot(self.k, self.angle, x)
        }
    }

    fn cylinder_length(frame: &Frame, p: [f64; 3], s: [f64; 3], side: WrapSide) -> BundlePath {
        let side = match side {
            WrapSide::Toward(d) => WrapSide::Toward(frame.dir(d)),
            other => other,
        };
        let obstacle = cylinder(
            frame.point([0.0; 3]),
            frame.dir([0.0, 0.0, 1.0]),
            1.0,
            side,
            0,
        );
        bundle_path(&[still(frame.point(p)), still(frame.point(s))], &[obstacle]).unwrap()
    }

    #[test]
    fn cylinder_wrap_matches_the_unrolled_path_on_both_sides() {
        let p = [-2.0, 0.3, 0.1];
        let s = [1.5, 1.2, 0.9];
        // p × s (z) = −2.4 − 0.45 < 0: the short way is the negative sense.
        let short = circle_path([p[0], p[1]], [s[0], s[1]], 1.0, false);
        let long = circle_path([p[0], p[1]], [s[0], s[1]], 1.0, true);
        let dz = s[2] - p[2];
        let (short, long) = (short.hypot(dz), long.hypot(dz));
        assert!(long > short + 1.0);
        let mut worst: f64 = 0.0;
        let frames = [
            Frame {
                k: [0.0, 0.0, 1.0],
                angle: 0.0,
                shift: [0.0; 3],
            },
            Frame {
                k: normalize([0.3, -0.8, 0.5]),
                angle: 1.1,
                shift: [0.2, -0.4, 1.5],
            },
            Frame {
                k: normalize([-0.9, 0.1, 0.2]),
                angle: -2.5,
                shift: [-3.0, 0.1, 0.0],
            },
        ];
        for frame in &frames {
            let a = frame.dir([0.0, 0.0, 1.0]);
            for (side, want) in [(WrapSide::Negative, short), (WrapSide::Positive, long)] {
                let path = cylinder_length(frame, p, s, side);
                let err = (path.length - want).abs();
                worst = worst.max(err);
                assert!(err < 1e-9, "{side:?}: {err}");
                let c = path.segments[0].contact.unwrap();
                // Tangent points on the surface, tangent lines, one slope.
                let centre = frame.shift;
                for (t, x) in [(c.first, frame.point(p)), (c.last, frame.point(s))] {
                    let radial = reject(sub(t, centre), a);
                    assert!((norm(radial) - 1.0).abs() < 1e-14);
                    assert!(dot(sub(x, t), radial).abs() < 1e-14);
                }
                let u_in = path.forces[1].direction; // towards P
                let u_out = path.forces[2].direction; // towards S
                assert!((dot(u_in, a) + dot(u_out, a)).abs() < 1e-14);
            }
            // The side vector picks the sense whose arc passes that way.
            let plus_y = cylinder_length(frame, p, s, WrapSide::Toward([0.0, 1.0, 5.0]));
            let minus_y = cylinder_length(frame, p, s, WrapSide::Toward([0.0, -1.0, 0.0]));
            assert!((plus_y.length - short).abs() < 1e-9);
            assert!((minus_y.length - long).abs() < 1e-9);
        }
        println!("cylinder short/long: worst |Δl| = {worst:.2e}");
    }

    #[test]
    fn cylinder_lift_off_is_continuous_and_then_straight() {
        // From P = (−3, 0) the tangent to the unit circle reaches x = 3 at
        // y* = 1.5·√2; below y* the segment crosses the circle and goes round
        // over the top (negative sense, the short way).
        let ystar = 1.5 * 2f64.sqrt();
        let frame = Frame {
            k: normalize([0.2, 0.7, -0.4]),
            angle: 0.7,
            shift: [0.5, 0.0, -0.2],
        };
        let p = [-3.0, 0.0, 0.0];
        let at = |y: f64, side| cylinder_length(&frame, p, [3.0, y, 0.7], side);
        let mut worst: f64 = 0.0;
        for k in -5..5 {
            let y = ystar + (k as f64 + 0.5) * 1e-10;
            let (a, b) = (at(y, WrapSide::Negative), at(y + 1e-10, WrapSide::Negative));
            assert_eq!(a.segments[0].contact.is_some(), k < 0);
            worst = worst.max((a.length - b.length).abs());
        }
        assert!(worst < 1e-9, "{worst}");
        let y = ystar + 5e-11;
        let straight = at(y, WrapSide::Negative);
        assert!(straight.segments[0].contact.is_none());
        let want = dist([-3.0, 0.0, 0.0], [3.0, y, 0.7]);
        assert!((straight.length - want).abs() < 1e-14);
        // Away from the transition the wrapped length is the unrolled one.
        let y = ystar - 0.5;
        let path = at(y, WrapSide::Negative);
        let want = circle_path([-3.0, 0.0], [3.0, y], 1.0, false).hypot(0.7);
        assert!((path.length - want).abs() < 1e-9);
        // Forced the long way, the path stays wrapped up to lift-off and
        // jumps to straight after it (documented).
        let long = at(ystar - 5e-11, WrapSide::Positive);
        let want = circle_path([-3.0, 0.0], [3.0, ystar - 5e-11], 1.0, true).hypot(0.7);
        assert!((long.length - want).abs() < 1e-9);
        assert!(at(ystar + 5e-11, WrapSide::Positive).segments[0]
            .contact
            .is_none());
        println!("cylinder lift-off: worst jump over 1e-10 = {worst:.2e}");
    }

    // 4. Speed and virtual work.

    /// Ground (body 0); body 1 turns about the ground axis `k1` through
    /// `o1` by `q[0]`; body 2 turns about the body-1 axis `k2` through `o2`
    /// by `q[1]`. Local coordinates coincide with ground at `q = 0`.
    struct Chain {
        o1: [f64; 3],
        k1: [f64; 3],
        o2: [f64; 3],
        k2: [f64; 3],
    }

    impl Chain {
        fn pos(&self, q: [f64; 2], body: usize, x: [f64; 3]) -> [f64; 3] {
            match body {
                0 => x,
                1 => add(self.o1, rot(self.k1, q[0], sub(x, self.o1))),
                _ => {
                    let local = add(sub(self.o2, self.o1), rot(self.k2, q[1], sub(x, self.o2)));
                    add(self.o1, rot(self.k1, q[0], local))
                }
            }
        }
        fn omega(&self, q: [f64; 2], qd: [f64; 2], body: usize) -> [f64; 3] {
            match body {
                0 => [0.0; 3],
                1 => scale(qd[0], self.k1),
                _ => add(
                    scale(qd[0], self.k1),
                    scale(qd[1], rot(self.k1, q[0], self.k2)),
                ),
            }
        }
        /// Velocity of body `body`'s material point now at ground `x`.
        fn vel(&self, q: [f64; 2], qd: [f64; 2], body: usize, x: [f64; 3]) -> [f64; 3] {
            let w1 = self.omega(q, qd, 1);
            match body {
                0 => [0.0; 3],
                1 => cross(w1, sub(x, self.o1)),
                _ => {
                    let o2 = self.pos(q, 1, self.o2);
                    let w21 = sub(self.omega(q, qd, 2), w1);
                    add(cross(w1, sub(x, self.o1)), cross(w21, sub(x, o2)))
                }
            }
        }
    }

    /// A body-fixed obstacle given in local coordinates.
    struct Local {
        segment: usize,
        body: usize,
        centre: [f64; 3],
        radius: f64,
        /// `None`: a sphere; else the cylinder's axis and side.
        cylinder: Option<([f64; 3], WrapSide)>,
    }

    fn chain_path(
        chain: &Chain,
        points: &[(usize, [f64; 3])],
        locals: &[Local],
        q: [f64; 2],
        qd: [f64; 2],
    ) -> Result<BundlePath, PathError> {
        let pts: Vec<PathPoint> = points
            .iter()
            .map(|&(b, x)| {
                let g = chain.pos(q, b, x);
                pt(b, g, chain.vel(q, qd, b, g))
            })
            .collect();
        let obstacles: Vec<Obstacle> = locals
            .iter()
            .map(|o| {
                let centre = chain.pos(q, o.body, o.centre);
                let dir =
                    |d: [f64; 3]| sub(chain.pos(q, o.body, d), chain.pos(q, o.body, [0.0; 3]));
                let surface = match o.cylinder {
                    None => Surface::Sphere {
                        body: o.body,
                        centre,
                        radius: o.radius,
                    },
                    Some((axis, side)) => Surface::Cylinder {
                        body: o.body,
                        centre,
                        axis: dir(axis),
                        radius: o.radius,
                        side: match side {
                            WrapSide::Toward(d) => WrapSide::Toward(dir(d)),
                            other => other,
                        },
                    },
                };
                Obstacle {
                    segment: o.segment,
                    surface,
                    motion: RigidMotion {
                        linear: chain.vel(q, qd, o.body, centre),
                        angular: chain.omega(q, qd, o.body),
                    },
                }
            })
            .collect();
        bundle_path(&pts, &obstacles)
    }

    #[test]
    fn speed_matches_finite_differences_and_power_balances_on_a_chain() {
        let chain = Chain {
            o1: [0.0; 3],
            k1: normalize([0.15, -0.1, 1.0]),
            o2: [0.3, 0.0, 0.0],
            k2: normalize([0.05, 0.1, 1.0]),
        };
        let points = [
            (0, [-0.04, 0.05, 0.02]),
            (1, [0.12, -0.035, 0.005]),
            (2, [0.42, -0.03, 0.01]),
            (2, [0.25, 0.04, -0.01]),
            (0, [0.45, -0.25, 0.03]),
        ];
        let mut rng = Rng(7);
        let (mut worst_rel, mut worst_abs, mut worst_power): (f64, f64, f64) = (0.0, 0.0, 0.0);
        let (mut wraps, mut evaluated, mut skipped) = (vec![0usize; 4], 0usize, 0usize);
        for side in [
            WrapSide::Positive,
            WrapSide::Negative,
            WrapSide::Toward([0.0, -1.0, 0.0]),
        ] {
            let locals = [
                // Humeral-head-like sphere on body 1, origin on ground.
                Local {
                    segment: 0,
                    body: 1,
                    centre: [0.005, 0.0, 0.0],
                    radius: 0.03,
                    cylinder: None,
                },
                // Elbow cylinder on body 1 for the body 1 → body 2 segment.
                Local {
                    segment: 1,
                    body: 1,
                    centre: [0.3, 0.0, 0.0],
                    radius: 0.02,
                    cylinder: Some((chain.k2, side)),
                },
                // A sphere on body 1 under a segment within body 2.
                Local {
                    segment: 2,
                    body: 1,
                    centre: [0.33, 0.0, 0.0],
                    radius: 0.02,
                    cylinder: None,
                },
                // A tilted cylinder on body 2 for the body 2 → ground segment.
                Local {
                    segment: 3,
                    body: 2,
                    centre: [0.3, -0.05, 0.0],
                    radius: 0.025,
                    cylinder: Some((normalize([0.2, 0.1, 1.0]), side)),
                },
            ];
            for _ in 0..300 {
                let q = [rng.range(-0.6, 0.6), rng.range(0.0, 1.8)];
                let qd = [rng.range(-2.0, 2.0), rng.range(-2.0, 2.0)];
                let h = 1e-6;
                let at = |t: f64| {
                    let qt = [q[0] + t * qd[0], q[1] + t * qd[1]];
                    chain_path(&chain, &points, &locals, qt, qd)
                };
                let (Ok(path), Ok(plus), Ok(minus)) = (at(0.0), at(h), at(-h)) else {
                    skipped += 1;
                    continue;
                };
                let status = |p: &BundlePath| -> Vec<bool> {
                    p.segments.iter().map(|s| s.contact.is_some()).collect()
                };
                if status(&plus) != status(&path) || status(&minus) != status(&path) {
                    skipped += 1;
                    continue;
                }
                evaluated += 1;
                for (k, seg) in path.segments.iter().enumerate() {
                    wraps[k] += seg.contact.is_some() as usize;
                    let fd = (plus.segments[k].length - minus.segments[k].length) / (2.0 * h);
                    let err = (seg.speed - fd).abs();
                    worst_abs = worst_abs.max(err);
                    assert!(
                        err <= 1e-6 * fd.abs().max(1e-3),
                        "segment {k}: {err} of {fd}"
                    );
                }
                let fd = (plus.length - minus.length) / (2.0 * h);
                let err = (path.speed - fd).abs();
                if fd.abs() > 1e-3 {
                    worst_rel = worst_rel.max(err / fd.abs());
                }
                assert!(err <= 1e-6 * fd.abs().max(1e-3), "{err} of {fd}");
                let p = power(&path, |b, x| chain.vel(q, qd, b, x));
                worst_power = worst_power.max((p + path.speed).abs());
                assert!((p + path.speed).abs() < 1e-9, "{}", p + path.speed);
            }
        }
        println!(
            "chain: {evaluated} poses ({skipped} skipped), wraps per segment {wraps:?}, \
             worst speed error {worst_abs:.2e} m/s ({worst_rel:.2e} relative), \
             worst power error {worst_power:.2e}"
        );
        assert!(skipped * 20 < evaluated, "{skipped} of {evaluated}");
        for (k, &w) in wraps.iter().enumerate() {
            assert!(w * 5 > evaluated, "segment {k} wrapped only {w} times");
            assert!(w < evaluated, "segment {k} always wrapped");
        }
    }

    #[test]
    fn speed_matches_finite_differences_for_free_rigid_obstacles() {
        let mut rng = Rng(11);
        let mut worst: f64 = 0.0;
        let mut wrapped = 0;
        for trial in 0..400 {
            let cylinder_case = trial % 2 == 1;
            let r = rng.range(0.2, 1.0);
            let c = rng.vec(0.3);
            let axis = rng.unit();
            let dir = rng.unit();
            // Ends on opposite sides, 1.3 r to 3 r from the centre.
            let p = add(
                c,
                add(scale(-rng.range(1.3, 3.0) * r, dir), rng.vec(0.5 * r)),
            );
            let s = add(
                c,
                add(scale(rng.range(1.3, 3.0) * r, dir), rng.vec(0.5 * r)),
            );
            let (vp, vs) = (rng.vec(1.0), rng.vec(1.0));
            let motion = RigidMotion {
                linear: rng.vec(1.0),
                angular: rng.vec(2.0),
            };
            let side = if rng.uniform() < 0.5 {
                WrapSide::Positive
            } else {
                WrapSide::Negative
            };
            let at = |t: f64| {
                let w = norm(motion.angular);
                let turn = |v: [f64; 3]| rot(scale(1.0 / w, motion.angular), w * t, v);
                let centre = add(c, scale(t, motion.linear));
                let surface = if cylinder_case {
                    Surface::Cylinder {
                        body: 5,
                        centre,
                        axis: turn(axis),
                        radius: r,
                        side,
                    }
                } else {
                    Surface::Sphere {
                        body: 5,
                        centre,
                        radius: r,
                    }
                };
                let pts = [
                    pt(1, add(p, scale(t, vp)), vp),
                    pt(2, add(s, scale(t, vs)), vs),
                ];
                bundle_path(
                    &pts,
                    &[Obstacle {
                        segment: 0,
                        surface,
                        motion,
                    }],
                )
            };
            let h = 1e-6;
            let (Ok(path), Ok(plus), Ok(minus)) = (at(0.0), at(h), at(-h)) else {
                continue;
            };
            let wraps = |b: &BundlePath| b.segments[0].contact.is_some();
            if !(wraps(&path) && wraps(&plus) && wraps(&minus)) {
                continue;
            }
            wrapped += 1;
            let fd = (plus.length - minus.length) / (2.0 * h);
            let err = (path.speed - fd).abs() / fd.abs().max(1e-3);
            worst = worst.max(err);
            assert!(err < 1e-6, "trial {trial}: {} vs {fd}", path.speed);
            let vel = |b: usize, x: [f64; 3]| match b {
                1 => vp,
                2 => vs,
                _ => motion.velocity_at(c, x),
            };
            assert!((power(&path, vel) + path.speed).abs() < 1e-12);
        }
        println!("free obstacles: {wrapped} wrapped poses, worst relative speed error {worst:.2e}");
        assert!(wrapped > 200, "{wrapped}");
    }

    // 5. Degenerate inputs.

    #[test]
    fn degenerate_inputs_are_errors() {
        let p = still([-2.0, 0.1, 0.0]);
        let s = still([2.0, 0.0, 0.3]);
        let c = [0.0; 3];
        let z = [0.0, 0.0, 1.0];
        let run = |pts: &[PathPoint], obs: &[Obstacle]| bundle_path(pts, obs).unwrap_err();
        assert_eq!(run(&[p], &[]), PathError::TooFewPoints { count: 1 });
        assert_eq!(
            run(&[p, p], &[]),
            PathError::CoincidentPoints { segment: 0 }
        );
        let near = still(add(p.position, [1e-13, 0.0, 0.0]));
        assert_eq!(
            run(&[s, p, near], &[]),
            PathError::CoincidentPoints { segment: 1 }
        );
        let nan = still([f64::NAN, 0.0, 0.0]);
        assert_eq!(run(&[p, nan], &[]), PathError::NonFinitePoint { point: 1 });
        let inf_v = pt(0, [0.0; 3], [f64::INFINITY, 0.0, 0.0]);
        assert_eq!(
            run(&[inf_v, p], &[]),
            PathError::NonFinitePoint { point: 0 }
        );
        let huge = still([1e300, -1e300, 1e300]);
        assert_eq!(run(&[p, huge], &[]), PathError::NonFiniteResult);
        // Radii.
        for r in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert_eq!(
                run(&[p, s], &[sphere(0, c, r, 0)]),
                PathError::InvalidRadius { obstacle: 0 }
            );
            assert_eq!(
                run(&[p, s], &[cylinder(c, z, r, WrapSide::Positive, 0)]),
                PathError::InvalidRadius { obstacle: 0 }
            );
        }
        // Points inside or on the surface.
        let inside = still([0.1, 0.2, 0.0]);
        assert_eq!(
            run(&[p, inside], &[sphere(0, c, 0.5, 0)]),
            PathError::PointInsideObstacle {
                obstacle: 0,
                point: 1
            }
        );
        let on = still([0.5, 0.0, 0.0]);
        assert_eq!(
            run(&[on, s], &[sphere(0, c, 0.5, 0)]),
            PathError::PointInsideObstacle {
                obstacle: 0,
                point: 0
            }
        );
        let above_axis = still([0.0, 0.3, 5.0]);
        assert_eq!(
            run(
                &[p, s, above_axis],
                &[cylinder(c, z, 0.5, WrapSide::Negative, 1)]
            ),
            PathError::PointInsideObstacle {
                obstacle: 0,
                point: 2
            }
        );
        // Centre on the segment: no unique wrapping plane.
        let (a, b) = (still([-2.0, 0.0, 0.0]), still([3.0, 0.0, 0.0]));
        assert_eq!(
            run(&[a, b], &[sphere(0, c, 0.5, 0)]),
            PathError::AmbiguousWrap { obstacle: 0 }
        );
        // A cylinder has a side, so the same geometry is fine there.
        let through = bundle_path(&[a, b], &[cylinder(c, z, 0.5, WrapSide::Positive, 0)]).unwrap();
        let want = circle_path([-2.0, 0.0], [3.0, 0.0], 0.5, false);
        assert!((through.length - want).abs() < 1e-12);
        // Axis and side.
        assert_eq!(
            run(
                &[p, s],
                &[cylinder(c, [0.0; 3], 0.5, WrapSide::Positive, 0)]
            ),
            PathError::InvalidAxis { obstacle: 0 }
        );
        assert_eq!(
            run(
                &[p, s],
                &[cylinder(c, z, 0.5, WrapSide::Toward([0.0, 0.0, 2.0]), 0)]
            ),
            PathError::InvalidSide { obstacle: 0 }
        );
        assert_eq!(
            run(
                &[p, s],
                &[cylinder(c, z, 0.5, WrapSide::Toward([0.0; 3]), 0)]
            ),
            PathError::InvalidSide { obstacle: 0 }
        );
        assert_eq!(
            run(
                &[p, s],
                &[cylinder(
                    c,
                    [f64::NAN, 0.0, 1.0],
                    0.5,
                    WrapSide::Positive,
                    0
                )]
            ),
            PathError::NonFiniteObstacle { obstacle: 0 }
        );
        // Segments.
        assert_eq!(
            run(&[p, s], &[sphere(0, c, 0.5, 1)]),
            PathError::SegmentOutOfRange {
                obstacle: 0,
                segment: 1
            }
        );
        assert_eq!(
            run(&[p, s], &[sphere(0, c, 0.5, 0), sphere(0, c, 0.4, 0)]),
            PathError::SharedSegment { segment: 0 }
        );
        // Errors print.
        assert!(PathError::AmbiguousWrap { obstacle: 2 }
            .to_string()
            .contains('2'));
    }

    #[test]
    fn random_inputs_never_give_nan() {
        let mut rng = Rng(3);
        let (mut ok, mut err) = (0, 0);
        for _ in 0..20_000 {
            let n = 2 + (rng.uniform() * 3.0) as usize;
            let mut pts: Vec<PathPoint> =
                (0..n).map(|i| pt(i, rng.vec(1.0), rng.vec(1.0))).collect();
            if rng.uniform() < 0.1 {
                pts[1].position = pts[0].position;
            }
            let r = if rng.uniform() < 0.05 {
                0.0
            } else {
                rng.range(0.0, 0.6)
            };
            let c = if rng.uniform() < 0.1 {
                pts[0].position
            } else {
                rng.vec(0.5)
            };
            let segment = (rng.uniform() * (n - 1) as f64) as usize;
            let surface = if rng.uniform() < 0.5 {
                Surface::Sphere {
                    body: 9,
                    centre: c,
                    radius: r,
                }
            } else {
                let side = match (rng.uniform() * 3.0) as usize {
                    0 => WrapSide::Positive,
                    1 => WrapSide::Negative,
                    _ => WrapSide::Toward(rng.vec(1.0)),
                };
                Surface::Cylinder {
                    body: 9,
                    centre: c,
                    axis: rng.vec(1.0),
                    radius: r,
                    side,
                }
            };
            let obstacle = Obstacle {
                segment,
                surface,
                motion: RigidMotion {
                    linear: rng.vec(1.0),
                    angular: rng.vec(1.0),
                },
            };
            match bundle_path(&pts, &[obstacle]) {
                Ok(path) => {
                    ok += 1;
                    assert!(path.length.is_finite() && path.speed.is_finite());
                    assert!(path.forces.iter().all(|f| finite(f.direction)));
                    let straight: f64 = pts
                        .windows(2)
                        .map(|w| dist(w[0].position, w[1].position))
                        .sum();
                    assert!(path.length >= straight * (1.0 - 1e-12));
                }
                Err(_) => err += 1,
            }
        }
        println!("random inputs: {ok} paths, {err} errors");
        assert!(ok > 1000 && err > 1000);
    }
}
