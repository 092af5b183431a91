//! Muscle paths with OpenSim's wrapping rules (`GeometryPath` with
//! `PathWrap`s over `WrapCylinder`, `WrapEllipsoid` and `WrapSphere`), for
//! models imported from OpenSim (`[[wrap_object]]` and a bundle's
//! `path_wrap` in the model file).
//!
//! Unlike [`crate::biomech::path`], where each obstacle belongs to one fixed segment,
//! a wrap object here may act on any segment within its range, and the
//! wrap objects of a path see each other's tangent points:
//!
//! * **Path loop** (as `GeometryPath::applyWrapObjects`): the wraps are
//!   applied in order; each first removes its own tangent points, then tries
//!   every segment of the current path (path points and the other wraps'
//!   tangent points) between its range's first and last path point. A
//!   *mandatory* wrap (the straight segment crosses the object) is taken at
//!   once; otherwise, of the segments that wrap, the one whose length grows
//!   least. With two or more wraps the loop is repeated, up to 8 times, until
//!   the path length changes by less than 0.5 mm (OpenSim's rule); if after
//!   the first pass the first wrap did not wrap and the second had a point
//!   inside its object, their order is swapped.
//! * **Cylinder** (axis = the object's z, finite `length`): a point closer
//!   to the axis than the radius means no wrap. Without a quadrant the path
//!   wraps when the straight segment crosses the cylinder (the short way
//!   round). With a quadrant (`+x`: the path must pass where the object's
//!   `x > 0`) it also wraps when the segment misses the cylinder but passes
//!   on the wrong side, or when both ends lie on the wrong side — OpenSim's
//!   `WrapCylinder::wrapLine` conditions; the path then goes round the side
//!   of the quadrant. The tangent points and the helix between them are
//!   OpenSim's (not the geodesic's; see [`cylinder`]): 2-D tangents slid
//!   along the axis to a plane through both ends, corrected toward
//!   tangency only when the path has more than one PathWrap. No wrap if
//!   both tangent points lie beyond the ends.
//! * **Ellipsoid**: OpenSim's `WrapEllipsoid::wrapLine` (see
//!   [`ellipsoid`]): the path wraps only when the straight segment enters
//!   the surface; it lies in the plane through both ends and a surface
//!   point `c1` chosen by the PathWrap's method (`hybrid`, OpenSim's
//!   default, `midpoint` or `axial`); the tangent points come from
//!   OpenSim's damped iteration (tangent to its tolerance) and the surface
//!   length is OpenSim's 1 mm polyline, not the exact elliptic arc.
//! * **Sphere**: OpenSim's `WrapSphere::wrapLine` (see [`sphere`]): the
//!   great circle in the plane through both ends and the centre, the
//!   quadrant's rules, OpenSim's result codes (without a quadrant a
//!   `wrapped`, not mandatory, result) and its negative length for a
//!   far-side wrap.
//! * **Where the path sees its tangent points**: OpenSim caches a tangent
//!   point's ground position the first time the path asks for it at a pose
//!   and later passes of the loop do not refresh it, so with several wraps
//!   the straight parts (length, force directions) run between those first
//!   positions while the surface lengths and the forces' points of
//!   application are the last pass's ([`Seen`]). With one wrap there is
//!   one pass and no difference.
//!
//! Lengthening speed and force directions follow [`crate::biomech::path`]: straight
//! parts between consecutive polyline points, tangent points as material
//! points of the wrap object's body (as OpenSim's `GeometryPath`: the
//! surface part adds no speed and no force; nor does a straight part
//! between two points of one body). Where a construction is not a
//! geodesic (OpenSim's cylinder and ellipsoid wraps) the length is not
//! stationary in the tangent points, so the speed and the generalized
//! forces are OpenSim's, not exactly −∂l/∂q (`tests/opensim.rs` measures
//! the difference).

use std::f64::consts::PI;

use crate::biomech::geometry::{add, cross, dot, finite, norm, scale, sub};
use crate::biomech::path::{
    check_points, BundlePath, Contact, PathError, PathPoint, PointForce, RigidMotion, SegmentPath,
    MIN_LENGTH,
};
use crate::formats::model::{Quadrant, WrapMethod};

impl Quadrant {
    fn holds(&self, v: [f64; 3]) -> bool {
        dsign(v[self.axis]) == self.sign
    }
}

/// OpenSim's `DSIGN`: +1 for numbers ≥ 0, −1 otherwise (NaN included).
fn dsign(x: f64) -> f64 {
    if x >= 0.0 {
        1.0
    } else {
        -1.0
    }
}

/// The shape of a wrap object, in its own frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// Along z, centred on the origin: radius and length (m).
    Cylinder {
        /// m, > 0.
        radius: f64,
        /// m, > 0.
        length: f64,
    },
    /// Semi-axes along x, y, z (m, > 0).
    Ellipsoid {
        /// m.
        radii: [f64; 3],
    },
    /// Centred on the origin.
    Sphere {
        /// m, > 0.
        radius: f64,
    },
}

/// A wrap object at one instant, in ground coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WrapObject {
    /// Id of the body it is fixed to (as [`PathPoint::body`]).
    pub body: usize,
    /// Ground position of the object's frame origin (m).
    pub origin: [f64; 3],
    /// Object-to-ground rotation (`x_ground = origin + R x_object`).
    pub rotation: [[f64; 3]; 3],
    /// Shape and size.
    pub shape: Shape,
    /// Side constraint (`None`: any side).
    pub quadrant: Option<Quadrant>,
    /// Velocity field of its body about `origin`.
    pub motion: RigidMotion,
}

/// A path's use of wrap object `object` between path points `first` and
/// `last` (0-based, `first < last`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathWrap {
    /// Index into the objects slice.
    pub object: usize,
    /// First path point of the range.
    pub first: usize,
    /// Last path point of the range.
    pub last: usize,
    /// Plane choice of an ellipsoid wrap.
    pub method: WrapMethod,
}

/// Result of one wrap object on one straight segment (object frame).
#[derive(Clone, Copy, Debug, PartialEq)]
enum Outcome {
    NoWrap,
    Inside,
    Wrapped {
        t1: [f64; 3],
        t2: [f64; 3],
        arc: f64,
        mandatory: bool,
    },
}

#[derive(Clone, Copy, Debug)]
enum Kind {
    Point(usize),
    /// A wrap's first (`second == false`) or second tangent point.
    Tangent {
        wrap: usize,
        second: bool,
    },
}

#[derive(Clone, Copy, Debug)]
struct Node {
    kind: Kind,
    /// Ground position (for a tangent point: where the wrap put it last).
    x: [f64; 3],
    /// For the second tangent point: the arc length from the first (m).
    arc: f64,
}

impl Node {
    fn wrap(&self) -> Option<usize> {
        match self.kind {
            Kind::Tangent { wrap, .. } => Some(wrap),
            Kind::Point(_) => None,
        }
    }
}

/// The ground positions of the tangent points as OpenSim's `GeometryPath`
/// sees them: a `PathWrapPoint`'s ground location is cached the first time
/// it is asked for at a pose (`Point::getLocationInGround`) and moving the
/// point later (`setLocation`, by a later pass of the path loop) does not
/// refresh it. So lengths and directions use the position at the first
/// query (after the first pass, or when a `wrapped` result's length change
/// is measured), while forces act at the wrap's latest tangent point.
/// (Per wrap: first and second tangent point.)
struct Seen(Vec<[Option<[f64; 3]>; 2]>);

impl Seen {
    /// The position OpenSim uses for `n`, caching it at the first query.
    fn at(&mut self, n: &Node) -> [f64; 3] {
        match n.kind {
            Kind::Point(_) => n.x,
            Kind::Tangent { wrap, second } => *self.0[wrap][usize::from(second)].get_or_insert(n.x),
        }
    }
}

/// OpenSim's convergence tolerance of the path loop (m).
const LOOP_TOLERANCE: f64 = 0.0005;

/// A bundle's path at one pose with OpenSim's wrapping rules (module docs):
/// length, lengthening speed, forces per unit tension and, per path
/// segment, the first contact on it.
///
/// # Errors
/// [`PathError`] for fewer than two points, non-finite input, coincident
/// consecutive points, a wrap naming a missing object or a bad range, a
/// non-positive size, or an overflow.
pub fn wrapped_path(
    points: &[PathPoint],
    objects: &[WrapObject],
    wraps: &[PathWrap],
) -> Result<BundlePath, PathError> {
    check_wraps(points, objects, wraps)?;
    let mut path: Vec<Node> = points
        .iter()
        .enumerate()
        .map(|(i, p)| Node {
            kind: Kind::Point(i),
            x: p.position,
            arc: 0.0,
        })
        .collect();
    let mut order: Vec<usize> = (0..wraps.len()).collect();
    let max_iterations = if wraps.len() < 2 { 1 } else { 8 };
    let mut last_length = f64::INFINITY;
    let mut result = vec![Outcome::NoWrap; wraps.len()];
    let mut seen = Seen(vec![[None; 2]; wraps.len()]);
    for kk in 0..max_iterations {
        for slot in 0..order.len() {
            let wi = order[slot];
            let w = &wraps[wi];
            let o = &objects[w.object];
            result[slot] = wrap_over(&mut path, o, w, wi, wraps.len() == 1, &mut seen);
        }
        let length = polyline_length(&path, &mut seen);
        if (length - last_length).abs() < LOOP_TOLERANCE {
            break;
        }
        last_length = length;
        if kk == 0
            && wraps.len() > 1
            && result[0] == Outcome::NoWrap
            && result[1] == Outcome::Inside
        {
            order.swap(0, 1);
            let first = order[1];
            path.retain(|n| n.wrap() != Some(first));
        }
    }
    assemble(points, objects, wraps, &path, &mut seen)
}

/// Checks the points and the wraps: no coincident consecutive points, each
/// wrap on an existing object with a valid range, positive sizes and a
/// finite pose.
fn check_wraps(
    points: &[PathPoint],
    objects: &[WrapObject],
    wraps: &[PathWrap],
) -> Result<(), PathError> {
    check_points(points)?;
    for k in 0..points.len() - 1 {
        if norm(sub(points[k + 1].position, points[k].position)) <= MIN_LENGTH {
            return Err(PathError::CoincidentPoints { segment: k });
        }
    }
    for (j, w) in wraps.iter().enumerate() {
        let Some(o) = objects.get(w.object) else {
            return Err(PathError::NonFiniteObstacle { obstacle: j });
        };
        if !(w.first < w.last && w.last < points.len()) {
            return Err(PathError::SegmentOutOfRange {
                obstacle: j,
                segment: w.first,
            });
        }
        let sizes_ok = match o.shape {
            Shape::Cylinder { radius, length } => radius > 0.0 && length > 0.0,
            Shape::Ellipsoid { radii } => radii.iter().all(|&a| a > 0.0 && a.is_finite()),
            Shape::Sphere { radius } => radius > 0.0 && radius.is_finite(),
        };
        if !sizes_ok {
            return Err(PathError::InvalidRadius { obstacle: j });
        }
        let rot_ok = o.rotation.iter().all(|r| finite(*r));
        if !(finite(o.origin) && rot_ok && finite(o.motion.linear) && finite(o.motion.angular)) {
            return Err(PathError::NonFiniteObstacle { obstacle: j });
        }
    }
    Ok(())
}

/// One pass of wrap `wi` (on object `o`) over the current path: its
/// tangent points removed, then inserted again on the segment of its range
/// that it wraps (the first where wrapping is mandatory, else the one it
/// lengthens least). Returns the outcome on the last segment tried.
fn wrap_over(
    path: &mut Vec<Node>,
    o: &WrapObject,
    w: &PathWrap,
    wi: usize,
    single: bool,
    seen: &mut Seen,
) -> Outcome {
    path.retain(|n| n.wrap() != Some(wi));
    let pos = |i: usize| {
        path.iter()
            .position(|n| matches!(n.kind, Kind::Point(p) if p == i))
            .expect("path points stay in the path")
    };
    let (start, end) = (pos(w.first), pos(w.last));
    let mut best: Option<(usize, [f64; 3], [f64; 3], f64)> = None;
    let mut min_change = f64::INFINITY;
    let mut last_outcome = Outcome::NoWrap;
    for pt1 in start..end {
        let (a, b) = (path[pt1], path[pt1 + 1]);
        if a.wrap().is_some() && a.wrap() == b.wrap() {
            continue;
        }
        let p1 = to_object(o, a.x);
        let p2 = to_object(o, b.x);
        let outcome = wrap_line(o, p1, p2, single, w.method);
        last_outcome = outcome;
        if let Outcome::Wrapped {
            t1,
            t2,
            arc,
            mandatory,
        } = outcome
        {
            if mandatory {
                best = Some((pt1, t1, t2, arc));
                break;
            }
            // OpenSim's calcPathLengthChange, with the ends where the
            // path sees them
            let (sa, sb) = (seen.at(&a), seen.at(&b));
            let change = norm(sub(sa, to_ground(o, t1))) + arc + norm(sub(sb, to_ground(o, t2)))
                - norm(sub(sa, sb));
            if change < min_change {
                min_change = change;
                best = Some((pt1, t1, t2, arc));
            }
        }
    }
    if let Some((pt1, t1, t2, arc)) = best {
        let g1 = to_ground(o, t1);
        let g2 = to_ground(o, t2);
        path.insert(
            pt1 + 1,
            Node {
                kind: Kind::Tangent {
                    wrap: wi,
                    second: false,
                },
                x: g1,
                arc: 0.0,
            },
        );
        path.insert(
            pt1 + 2,
            Node {
                kind: Kind::Tangent {
                    wrap: wi,
                    second: true,
                },
                x: g2,
                arc,
            },
        );
    }
    last_outcome
}

/// OpenSim's `calcLengthAfterPathComputation`: the wraps' surface lengths
/// and the straight parts between the points where the path sees them.
fn polyline_length(path: &[Node], seen: &mut Seen) -> f64 {
    path.windows(2)
        .map(|w| {
            if w[0].wrap().is_some() && w[0].wrap() == w[1].wrap() {
                w[1].arc
            } else {
                norm(sub(seen.at(&w[1]), seen.at(&w[0])))
            }
        })
        .sum()
}

/// Length, speed, forces and segments of the final polyline.
fn assemble(
    points: &[PathPoint],
    objects: &[WrapObject],
    wraps: &[PathWrap],
    path: &[Node],
    seen: &mut Seen,
) -> Result<BundlePath, PathError> {
    let body_of = |n: &Node| match n.kind {
        Kind::Point(i) => points[i].body,
        Kind::Tangent { wrap, .. } => objects[wraps[wrap].object].body,
    };
    let velocity_of = |n: &Node| match n.kind {
        Kind::Point(i) => points[i].velocity,
        Kind::Tangent { wrap, .. } => {
            let o = &objects[wraps[wrap].object];
            o.motion.velocity_at(o.origin, n.x)
        }
    };
    let mut forces: Vec<PointForce> = path
        .iter()
        .map(|n| PointForce {
            body: body_of(n),
            point: n.x,
            direction: [0.0; 3],
        })
        .collect();
    let mut segments: Vec<SegmentPath> = (0..points.len() - 1)
        .map(|_| SegmentPath {
            length: 0.0,
            speed: 0.0,
            contact: None,
        })
        .collect();
    let (mut length, mut speed) = (0.0, 0.0);
    let mut seg = 0;
    for k in 0..path.len() - 1 {
        let (a, b) = (&path[k], &path[k + 1]);
        if let Kind::Point(i) = a.kind {
            seg = i;
        }
        let s = &mut segments[seg.min(points.len() - 2)];
        if a.wrap().is_some() && a.wrap() == b.wrap() {
            let wi = a.wrap().expect("tangent");
            s.length += b.arc;
            length += b.arc;
            if s.contact.is_none() {
                s.contact = Some(Contact {
                    obstacle: wraps[wi].object,
                    first: a.x,
                    last: b.x,
                    arc_length: b.arc,
                });
            }
            continue;
        }
        let d = sub(seen.at(b), seen.at(a));
        let len = norm(d);
        if len <= MIN_LENGTH {
            continue;
        }
        s.length += len;
        length += len;
        // as OpenSim's produceForces: no force between two points of one
        // body (where the path sees a tangent point away from where it is,
        // such a pair would not cancel); the speed matches the forces
        if body_of(a) == body_of(b) {
            continue;
        }
        let u = scale(1.0 / len, d);
        let sp = dot(sub(velocity_of(b), velocity_of(a)), u);
        s.speed += sp;
        speed += sp;
        forces[k].direction = add(forces[k].direction, u);
        forces[k + 1].direction = sub(forces[k + 1].direction, u);
    }
    BundlePath::checked(length, speed, forces, segments)
}

fn to_object(o: &WrapObject, x: [f64; 3]) -> [f64; 3] {
    let d = sub(x, o.origin);
    let r = &o.rotation;
    [
        r[0][0] * d[0] + r[1][0] * d[1] + r[2][0] * d[2],
        r[0][1] * d[0] + r[1][1] * d[1] + r[2][1] * d[2],
        r[0][2] * d[0] + r[1][2] * d[1] + r[2][2] * d[2],
    ]
}

fn to_ground(o: &WrapObject, x: [f64; 3]) -> [f64; 3] {
    let r = &o.rotation;
    add(
        o.origin,
        [
            r[0][0] * x[0] + r[0][1] * x[1] + r[0][2] * x[2],
            r[1][0] * x[0] + r[1][1] * x[1] + r[1][2] * x[2],
            r[2][0] * x[0] + r[2][1] * x[1] + r[2][2] * x[2],
        ],
    )
}

/// One wrap object on the segment `p1 → p2` (object frame); `single`: the
/// path has one PathWrap; `method`: the PathWrap's plane choice.
fn wrap_line(
    o: &WrapObject,
    p1: [f64; 3],
    p2: [f64; 3],
    single: bool,
    method: WrapMethod,
) -> Outcome {
    match o.shape {
        Shape::Cylinder { radius, length } => cylinder(p1, p2, radius, length, o.quadrant, single),
        Shape::Ellipsoid { radii } => ellipsoid(p1, p2, radii, o.quadrant, method),
        Shape::Sphere { radius } => sphere(p1, p2, radius, o.quadrant),
    }
}

/// OpenSim's tangency tolerance of the spiral correction (rad): 0.1°.
const TANGENCY: f64 = 0.1 * PI / 180.0;
/// OpenSim's limit on restarts of the spiral correction.
const MAX_RESTARTS: usize = 100;
/// OpenSim's sampling step along a spiral (m): the correction needs at
/// least two steps.
const SPIRAL_STEP: f64 = 0.002;
/// OpenSim's `ROUNDOFF_ERROR`: lines whose unit directions have a squared
/// cross product up to this are parallel.
const PARALLEL: f64 = 2e-13;
/// OpenSim's `LINE_EPSILON`.
const LINE_EPSILON: f64 = 1e-5;

/// The radial part (x, y, 0) of a point in a cylinder's frame.
fn radial(x: [f64; 3]) -> [f64; 3] {
    [x[0], x[1], 0.0]
}

/// `WrapCylinder::wrapLine` (OpenSim 4.6), written from its mathematics,
/// for the straight segment `p1 → p2` in the cylinder's frame (axis z
/// through the origin, radius `r`, length `length`, all m). `single`: the
/// path has one PathWrap (then OpenSim makes no tangency correction).
///
/// 1. A point within `r` of the axis: inside. Without a quadrant the path
///    wraps (mandatory) only when the segment's closest approach to the
///    axis is within `r` and strictly inside the segment; with one, the
///    quadrant's side tests decide (mandatory, wrapped or no wrap).
/// 2. First tangent points: the 2-D tangents from each point to the circle
///    at that point's own axial position; of the four pairs, the one whose
///    radial directions agree most (no quadrant) or the quadrant's choice.
/// 3. Each is slid along the axis to the plane through `p1`, `p2` and an
///    apex point (on the surface, at the axial position of the segment
///    point dividing it in the ratio of the points' distances to the axis),
///    if the slid point stays within the points' axial span.
/// 4. No wrap if both tangent points lie beyond `±length/2`.
/// 5. Surface length: the helix `√((r θ)² + Δz²)` between them, θ the
///    signed angle from the first radial direction to the second
///    (`2π − θ` for a wrap the long way round).
/// 6. With more than one PathWrap (`!single`) and a helix of at least two
///    2 mm steps: each tangent point is moved along the axis (by 1.5 times
///    the step to where the line from its path point through the helix
///    point one step in meets its generator) until the straight part and
///    the helix's first step make angles with the axis within 0.1°, at
///    most 100 restarts. This is not a geodesic: the length is not
///    stationary in the tangent points.
fn cylinder(
    p1: [f64; 3],
    p2: [f64; 3],
    r: f64,
    length: f64,
    quadrant: Option<Quadrant>,
    single: bool,
) -> Outcome {
    let r2 = r * r;
    let (rho1, rho2) = (p1[0].hypot(p1[1]), p2[0].hypot(p2[1]));
    if rho1 * rho1 < r2 || rho2 * rho2 < r2 {
        return Outcome::Inside;
    }
    // the segment's line point nearest to the axis, at parameter t (p1 at 0,
    // p2 at 1); none (NaN) when the line is parallel to the axis
    let d = sub(p2, p1);
    let dxy = d[0] * d[0] + d[1] * d[1];
    let (t, near) = if dxy <= PARALLEL * dot(d, d) {
        (f64::NAN, [f64::NAN; 3])
    } else {
        let t = -(p1[0] * d[0] + p1[1] * d[1]) / dxy;
        (t, add(p1, scale(t, d)))
    };
    let crosses = near[0] * near[0] + near[1] * near[1] < r2 && t > 0.0 && t < 1.0;
    let mandatory = match quadrant {
        None if crosses => true,
        None => return Outcome::NoWrap,
        Some(q) if q.holds(p1) || q.holds(p2) => {
            if crosses {
                true
            } else if dsign(p1[q.axis]) != dsign(p2[q.axis]) && !q.holds(near) {
                false
            } else {
                return Outcome::NoWrap;
            }
        }
        Some(_) => false,
    };
    // the two tangent candidates from p, at p's axial position
    let tangents = |p: [f64; 3], rho: f64| {
        let v = [p[0] / rho, p[1] / rho];
        let foot = r2 / rho;
        let h = (r2 - foot * foot).sqrt();
        let (x, y) = (foot * v[0], foot * v[1]);
        // ± h (e_z × v)
        (
            [x - h * v[1], y + h * v[0], p[2]],
            [x + h * v[1], y - h * v[0], p[2]],
        )
    };
    let (r1a, r1b) = tangents(p1, rho1);
    let (r2a, r2b) = tangents(p2, rho2);
    let (mut t1, mut t2, far_side, long_way) = match quadrant {
        None => {
            let (u1a, u1b, u2a, u2b) = (
                unit(radial(r1a)),
                unit(radial(r1b)),
                unit(radial(r2a)),
                unit(radial(r2b)),
            );
            let (aa, ab, ba, bb) = (dot(u1a, u2a), dot(u1a, u2b), dot(u1b, u2a), dot(u1b, u2b));
            let (t1, t2) = if aa > ab && aa > ba && aa > bb {
                (r1a, r2a)
            } else if ab > ba && ab > bb {
                (r1a, r2b)
            } else if ba > bb {
                (r1b, r2a)
            } else {
                (r1b, r2b)
            };
            (t1, t2, false, false)
        }
        Some(q) => {
            let angle = |a: [f64; 3], b: [f64; 3]| {
                let (a, b) = (radial(a), radial(b));
                (dot(a, b) / (norm(a) * norm(b))).acos()
            };
            // pair A = (r1a, r2b) spans alpha, pair B = (r1b, r2a) beta
            let (alpha, beta) = (angle(r1a, r2b), angle(r1b, r2a));
            let pair_a = (r1a, r2b, alpha > beta);
            let pair_b = (r1b, r2a, alpha <= beta);
            let (s1a, s1b, s2a, s2b) = (q.holds(r1a), q.holds(r1b), q.holds(r2a), q.holds(r2b));
            let (t1, t2, far) = match (s1a, s1b) {
                (true, false) => pair_a,
                (false, true) => pair_b,
                (true, true) if s2a => pair_b,
                (true, true) => pair_a,
                (false, false) if s2a => pair_b,
                (false, false) if s2b => pair_a,
                // no candidate on the quadrant's side
                (false, false) if alpha > beta => (r1a, r2b, true),
                (false, false) => (r1b, r2a, true),
            };
            let sum_path = add(sub(t1, p1), sub(t2, p2));
            let sum_radial = add(radial(t1), radial(t2));
            (t1, t2, far, dot(sum_radial, sum_path) < 0.0)
        }
    };
    // the apex: on the surface, in the plane through p1, p2 and the axis
    // point at the height of mpt, on mpt's side (the far side for a far-side
    // wrap)
    let mpt = add(p1, scale(rho1 / (rho1 + rho2), d));
    let axis_pt = [0.0, 0.0, mpt[2]];
    let n = unit(cross(unit(sub(p1, axis_pt)), unit(sub(p2, axis_pt))));
    let vert = unit([-n[1], n[0], 0.0]);
    let apex1 = add(axis_pt, scale(r, vert));
    let apex2 = sub(axis_pt, scale(r, vert));
    let dist2 = |a: [f64; 3], b: [f64; 3]| dot(sub(a, b), sub(a, b));
    let apex = if (dist2(mpt, apex1) < dist2(mpt, apex2)) != far_side {
        apex1
    } else {
        apex2
    };
    // slide each tangent point along the axis to the plane through p1, p2
    // and the apex, within 10 m and within the points' axial span
    let m = unit(cross(unit(sub(p1, apex)), unit(sub(p2, apex))));
    let span = (p1[2] - p2[2]).powi(2);
    let slide = |t: &mut [f64; 3], other_z: f64| {
        let along = 20.0 * m[2];
        if along.abs() < LINE_EPSILON {
            return;
        }
        let start = [t[0], t[1], t[2] - 10.0];
        let s = dot(m, sub(p1, start)) / along;
        if !(-LINE_EPSILON..=1.0 + LINE_EPSILON).contains(&s) {
            return;
        }
        let z = start[2] + 20.0 * s;
        if (z - other_z).powi(2) < span {
            t[2] = z;
        }
    };
    slide(&mut t1, p2[2]);
    slide(&mut t2, p1[2]);
    let half = 0.5 * length;
    if t1[2].abs() > half && t2[2].abs() > half {
        return Outcome::NoWrap;
    }
    let arc = spiral(p1, p2, &mut t1, &mut t2, r, long_way, single);
    Outcome::Wrapped {
        t1,
        t2,
        arc,
        mandatory,
    }
}

/// The helix length between tangent points `t1` and `t2` of a cylinder of
/// radius `r` (its frame), with OpenSim's tangency correction when the
/// path has several PathWraps (`!single`; see [`cylinder`], step 6), which
/// moves `t1` and `t2` along the axis. `long_way`: round the long side.
fn spiral(
    p1: [f64; 3],
    p2: [f64; 3],
    t1: &mut [f64; 3],
    t2: &mut [f64; 3],
    r: f64,
    long_way: bool,
    single: bool,
) -> f64 {
    let mut restarts = 0;
    loop {
        let dz = t2[2] - t1[2];
        let (u, v) = (radial(*t1), radial(*t2));
        let mut theta = cross(u, v)[2].atan2(dot(u, v));
        if long_way {
            theta = 2.0 * PI - theta;
        }
        let len = (r * theta).hypot(dz);
        let steps = (len / SPIRAL_STEP).floor();
        if single || steps < 2.0 || restarts >= MAX_RESTARTS {
            return len;
        }
        // the helix point at fraction f from t (as OpenSim, from the
        // current first tangent point: the point for t2 comes from t1
        // already moved, with this round's angle and axial distance)
        let sense = if long_way { -1.0 } else { 1.0 };
        let at = |t: [f64; 3], f: f64| {
            let (s, c) = (sense * f * theta).sin_cos();
            [c * t[0] - s * t[1], s * t[0] + c * t[1], t[2] + f * dz]
        };
        let moved1 = adjust_tangent(p1, t1, at(*t1, 1.0 / steps));
        let moved2 = adjust_tangent(p2, t2, at(*t1, 1.0 - 1.0 / steps));
        if !(moved1 || moved2) {
            return len;
        }
        restarts += 1;
    }
}

/// OpenSim's `_adjust_tangent_point`: if the line `p → t` and the helix
/// step `t → w` make angles with the axis differing by more than 0.1°,
/// moves `t` along the axis by 1.5 times the step to the point of its
/// generator nearest to the line `p → w`; returns whether it did.
fn adjust_tangent(p: [f64; 3], t: &mut [f64; 3], w: [f64; 3]) -> bool {
    let alpha = unit(sub(*t, p))[2].acos();
    let omega = unit(sub(w, *t))[2].acos();
    if !((alpha - omega).abs() > TANGENCY) {
        return false;
    }
    // the generator through t: (t_x, t_y, z); the line p + s u
    let u = unit(sub(w, p));
    let w0 = sub(p, [t[0], t[1], 0.0]);
    let den = 1.0 - u[2] * u[2];
    if den > PARALLEL {
        let z = (w0[2] - u[2] * dot(w0, u)) / den;
        t[2] += 1.5 * (z - t[2]);
    }
    true
}

/// OpenSim's WrapEllipsoid constants: μ at and below which the fan alone
/// chooses the plane, at and above which Frans' technique alone.
const MU_BLEND_MIN: f64 = 0.7073;
const MU_BLEND_MAX: f64 = 0.9;
/// Fan samples along the chord (the fan uses samples 1 … 298 of 300).
const FAN_SAMPLES: usize = 300;
/// Frans' point fades out within this fraction of the chord's ends.
const SV_BOUNDARY_BLEND: f64 = 0.3;
/// The tangent-point iteration stops below this squared residual.
const TANGENT_RESIDUAL: f64 = 1e-8;
/// Polyline step of the surface path (m).
const ELLIPSOID_STEP: f64 = 0.001;
/// At most this many polyline steps.
const ELLIPSOID_MAX_STEPS: usize = 499;
/// OpenSim's `ROUNDOFF_ERROR` for a coordinate "at zero".
const ROUNDOFF: f64 = 2e-13;

/// `WrapEllipsoid::wrapLine` (OpenSim 4.6), written from its mathematics,
/// for the segment `p1 → p2` in the ellipsoid's frame (semi-axes `dims`,
/// m). All coordinates are first scaled by `3 / Σ dims`.
///
/// 1. Inside if an end is inside (level < −1e-4); no wrap if the ends'
///    directions from the centre agree (|cos − 1| < 1e-4) or the segment
///    does not cut the surface twice strictly between its ends.
/// 2. The plane point `c1` ([`WrapMethod`]): midpoint — the surface point
///    nearest to the chord's midpoint; axial (Frans) — the chord point where
///    the coordinate of the axis most parallel to the segment is zero, and
///    its nearest surface point in that axis's cross-section; hybrid — Frans
///    when that axis is parallel enough (μ = |cos| ≥ 0.9, μ reduced when
///    Frans' point is outside the chord or within 0.3 of its ends), the fan
///    (the mean unit vector from 298 chord samples to their nearest surface
///    points, added to the chord midpoint and projected) when μ ≤ 0.7073,
///    linearly blended between.
/// 3. A quadrant: a `c1` on the wrong side has that coordinate negated (and,
///    when the fan took part, moved back toward zero by the fan's weight
///    and projected).
/// 4. The plane through `p1`, `p2`, `c1`; tangent points by OpenSim's damped
///    Gauss–Newton iteration from `c1` (in the plane, on the surface, the
///    tangent plane through the end; squared residual < 1e-8, so tangency
///    is approximate).
/// 5. The surface length: a polyline of ⌊chord / 1 mm⌋ steps (≤ 499; the
///    chord when under 1 mm), interior points on rays at equal angles from
///    where the plane meets its most normal coordinate axis; with a
///    quadrant, a polyline leaving backward toward an end is redone round
///    the far side.
fn ellipsoid(
    p1: [f64; 3],
    p2: [f64; 3],
    dims: [f64; 3],
    quadrant: Option<Quadrant>,
    method: WrapMethod,
) -> Outcome {
    let factor = 3.0 / (dims[0] + dims[1] + dims[2]);
    let (p1, p2, a) = (scale(factor, p1), scale(factor, p2), scale(factor, dims));
    let level = |p: [f64; 3]| (0..3).map(|i| (p[i] / a[i]).powi(2)).sum::<f64>() - 1.0;
    let (p1e, p2e) = (level(p1), level(p2));
    if p1e < -0.0001 || p2e < -0.0001 {
        return Outcome::Inside;
    }
    if (dot(unit(p1), unit(p2)) - 1.0).abs() < 0.0001 {
        return Outcome::NoWrap;
    }
    // the line p2 + λ (p1 − p2) meets the surface at λ = l1, l2
    let d = sub(p1, p2);
    let f1 = [d[0] / a[0], d[1] / a[1], d[2] / a[2]];
    let f2 = [p2[0] / a[0], p2[1] / a[1], p2[2] / a[2]];
    let (qa, qb, qc) = (dot(f1, f1), 2.0 * dot(f1, f2), dot(f2, f2) - 1.0);
    let disc = qb * qb - 4.0 * qa * qc;
    if disc < 0.0 {
        return Outcome::NoWrap;
    }
    let l1 = (-qb + disc.sqrt()) / (2.0 * qa);
    let l2 = (-qb - disc.sqrt()) / (2.0 * qa);
    if !(l1 > 0.0 && l1 < 1.0 && l2 > 0.0 && l2 < 1.0) {
        return Outcome::NoWrap;
    }
    let (x1, x2) = (add(p2, scale(l1, d)), add(p2, scale(l2, d)));
    let chord = sub(x2, x1);
    let along = |t: f64| add(x1, scale(t, chord));
    let closest = |x: [f64; 3], axis: Option<usize>| nearest_on_ellipsoid(a, dims, x, axis);
    // Frans: per axis, the chord point where that coordinate is zero
    let dir = unit(d);
    let mut mu = [dir[0].abs(), dir[1].abs(), dir[2].abs()];
    let t_axis: [f64; 3] = std::array::from_fn(|i| -x1[i] / chord[i]);
    let sv_axis: [[f64; 3]; 3] = std::array::from_fn(|i| along(t_axis[i]));
    let best = (1..3).fold(0, |b, i| if mu[i] > mu[b] { i } else { b });
    let tb = t_axis[best];
    let frans = || closest(sv_axis[best], Some(best));
    // c1, and the fan's weight in it (None: the fan took no part)
    let (c1, fan_weight) = match method {
        WrapMethod::Midpoint => (closest(along(0.5), None), None),
        WrapMethod::Axial => (frans(), None),
        WrapMethod::Hybrid => {
            if mu[best] > MU_BLEND_MIN {
                let s = if !(0.0..=1.0).contains(&tb) {
                    0.0
                } else if tb < SV_BOUNDARY_BLEND {
                    tb / SV_BOUNDARY_BLEND
                } else if tb > 1.0 - SV_BOUNDARY_BLEND {
                    (1.0 - tb) / SV_BOUNDARY_BLEND
                } else {
                    1.0
                };
                if s < 1.0 {
                    mu[best] = MU_BLEND_MIN + s * (mu[best] - MU_BLEND_MIN);
                }
            }
            if mu[best] >= MU_BLEND_MAX {
                (frans(), None)
            } else {
                let mut blades = [0.0; 3];
                for i in 1..FAN_SAMPLES - 1 {
                    let x = along(i as f64 / FAN_SAMPLES as f64);
                    blades = add(blades, unit(sub(closest(x, None), x)));
                }
                let fan = closest(add(along(0.5), unit(blades)), None);
                if mu[best] <= MU_BLEND_MIN {
                    (fan, Some(1.0))
                } else {
                    let t = (mu[best] - MU_BLEND_MIN) / (MU_BLEND_MAX - MU_BLEND_MIN);
                    let mixed = add(scale(t, frans()), scale(1.0 - t, fan));
                    (closest(mixed, None), Some(1.0 - t))
                }
            }
        }
    };
    // the tangent iterations start at c1, except for an axial wrap whose
    // Frans point lies outside the chord: at the chord's ends
    let from_c1 = method != WrapMethod::Axial || (tb > 0.0 && tb < 1.0);
    let (mut r1, mut r2) = if from_c1 { (c1, c1) } else { (x1, x2) };
    let mut c1 = c1;
    if let Some(q) = quadrant {
        if !q.holds(c1) {
            c1[q.axis] = -c1[q.axis];
            (r1, r2) = (c1, c1);
            if let Some(w) = fan_weight.filter(|&w| w > 0.0) {
                // toward the bisection of the two sides (zero)
                c1[q.axis] -= w.min(1.0) * c1[q.axis];
                c1 = closest(c1, None);
            }
        }
    }
    let vs = unit(cross(d, sub(p1, c1)));
    let vs4 = -dot(vs, c1);
    tangent_point(p1e, &mut r1, p1, a, vs, vs4);
    tangent_point(p2e, &mut r2, p2, a, vs, vs4);
    let mut far_side = false;
    let arc = loop {
        let (pts, arc) = ellipsoid_polyline(r1, r2, a, vs, vs4, far_side, factor);
        if quadrant.is_some() && pts.len() > 2 && !far_side {
            let (w1, w2) = (pts[1], pts[pts.len() - 2]);
            let back1 = dot(unit(sub(p1, r1)), unit(sub(w1, r1))) > 0.0;
            let back2 = dot(unit(sub(p2, r2)), unit(sub(w2, r2))) > 0.0;
            if back1 || back2 {
                far_side = true;
                continue;
            }
        }
        break arc;
    };
    Outcome::Wrapped {
        t1: scale(1.0 / factor, r1),
        t2: scale(1.0 / factor, r2),
        arc: arc / factor,
        mandatory: true,
    }
}

/// OpenSim's `calcTangentPoint` (scaled coordinates, centre at the
/// origin): moves `r` toward the point in the plane `vs·x + vs4 = 0`, on
/// the surface of semi-axes `a`, whose tangent plane holds `p` (`pe`: `p`'s
/// level, `p` itself when on the surface), by damped Gauss–Newton steps on
/// the four residuals (unknowns `r` and the tangent plane's offset).
fn tangent_point(pe: f64, r: &mut [f64; 3], p: [f64; 3], a: [f64; 3], vs: [f64; 3], vs4: f64) {
    if pe.abs() < 0.0001 {
        *r = p;
        return;
    }
    let a2 = [a[0] * a[0], a[1] * a[1], a[2] * a[2]];
    let normal = |r: [f64; 3]| [2.0 * r[0] / a2[0], 2.0 * r[1] / a2[1], 2.0 * r[2] / a2[2]];
    let residual = |r: [f64; 3], off: f64| {
        let n = normal(r);
        let lv = (0..3).map(|i| (r[i] / a[i]).powi(2)).sum::<f64>() - 1.0;
        let e = [dot(vs, r) + vs4, lv, dot(n, r) + off, dot(n, p) + off];
        (e, e.iter().map(|x| x * x).sum::<f64>())
    };
    let mut off = -dot(normal(*r), *r);
    let (mut e, mut ssq) = residual(*r, off);
    let mut ssq_old = ssq;
    let mut damping = 0.01;
    let step = |r: &mut [f64; 3], off: &mut f64, vt: [f64; 4], k: f64| {
        for i in 0..3 {
            r[i] += k * vt[i];
        }
        *off += k * vt[3];
    };
    for _ in 0..50 {
        if !(ssq > TANGENT_RESIDUAL) {
            break;
        }
        // jac[i][j] = ∂e_j/∂θ_i, θ = (r, off)
        let mut jac = [[0.0; 4]; 4];
        for i in 0..3 {
            jac[i] = [
                vs[i],
                2.0 * r[i] / a2[i],
                4.0 * r[i] / a2[i],
                2.0 * p[i] / a2[i],
            ];
        }
        jac[3] = [0.0, 0.0, 1.0, 1.0];
        let pcos = dot(unit(sub(p, *r)), unit(p));
        let dd = if pcos > 0.1 {
            1.0 - pcos.powi(100)
        } else {
            1.0
        };
        let v: [f64; 4] = std::array::from_fn(|i| -(0..4).map(|j| jac[i][j] * e[j]).sum::<f64>());
        let mut h = [[0.0; 4]; 4];
        for i in 0..4 {
            for j in 0..4 {
                h[i][j] = (0..4).map(|k| jac[i][k] * jac[j][k]).sum();
            }
        }
        let diag: [f64; 4] = std::array::from_fn(|i| h[i][i]);
        let mut vt = [0.0; 4];
        // more damping until the residual falls (steps accumulate)
        let mut tries = 0;
        while ssq >= ssq_old && tries < 1000 {
            for i in 0..4 {
                h[i][i] = diag[i] * (1.0 + damping);
            }
            let x = solve4(h, v);
            vt = std::array::from_fn(|i| dd * x[i] / 16.0);
            step(r, &mut off, vt, 1.0);
            ssq_old = ssq;
            ssq = residual(*r, off).1;
            damping *= 4.0;
            tries += 1;
        }
        damping /= 8.0;
        // then doubling steps along vt while it keeps falling, the last undone
        let mut k = 0.5;
        tries = 0;
        while ssq <= ssq_old && tries < 1000 {
            k *= 2.0;
            step(r, &mut off, vt, k);
            ssq_old = ssq;
            ssq = residual(*r, off).1;
            tries += 1;
        }
        step(r, &mut off, vt, -k);
        (e, ssq) = residual(*r, off);
        ssq_old = ssq;
    }
}

/// `h x = v` for a 4×4 `h` (Gaussian elimination, partial pivoting; a
/// singular `h` gives non-finite values, as an inverse would).
fn solve4(mut h: [[f64; 4]; 4], mut v: [f64; 4]) -> [f64; 4] {
    for c in 0..4 {
        let p = (c..4).fold(c, |b, i| if h[i][c].abs() > h[b][c].abs() { i } else { b });
        h.swap(c, p);
        v.swap(c, p);
        for i in c + 1..4 {
            let f = h[i][c] / h[c][c];
            for j in c..4 {
                h[i][j] -= f * h[c][j];
            }
            v[i] -= f * v[c];
        }
    }
    let mut x = [0.0; 4];
    for c in (0..4).rev() {
        let s: f64 = (c + 1..4).map(|j| h[c][j] * x[j]).sum();
        x[c] = (v[c] - s) / h[c][c];
    }
    x
}

/// OpenSim's `CalcDistanceOnEllipsoid` (scaled coordinates; `factor`
/// converts back to m): the polyline from `r1` to `r2` over the surface in
/// the plane `vs·x + vs4 = 0`, round the far side if `far_side`; returns
/// its points and length (scaled).
fn ellipsoid_polyline(
    r1: [f64; 3],
    r2: [f64; 3],
    a: [f64; 3],
    vs: [f64; 3],
    vs4: f64,
    far_side: bool,
    factor: f64,
) -> (Vec<[f64; 3]>, f64) {
    let chord = norm(sub(r1, r2)) / factor;
    if chord < ELLIPSOID_STEP {
        return (vec![r1, r2], chord * factor);
    }
    let n = ((chord / ELLIPSOID_STEP) as usize).min(ELLIPSOID_MAX_STEPS);
    // the rays start where the plane meets its most normal coordinate axis
    let k = (1..3).fold(0, |b, i| if vs[i].abs() > vs[b].abs() { i } else { b });
    let mut a0 = [0.0; 3];
    a0[k] = -vs4 / vs[k];
    let (u1, u2) = (unit(sub(r1, a0)), unit(sub(r2, a0)));
    let phi0 = dot(u1, u2).acos();
    let dphi = if far_side {
        -(2.0 * PI - phi0) / n as f64
    } else {
        phi0 / n as f64
    };
    let z = unit(cross(u1, u2));
    let y = cross(z, u1);
    let f2 = [a0[0] / a[0], a0[1] / a[1], a0[2] / a[2]];
    let mut pts = Vec::with_capacity(n + 1);
    pts.push(r1);
    for i in 1..n {
        let (s, c) = (i as f64 * dphi).sin_cos();
        let ray = add(scale(c, u1), scale(s, y));
        let f1 = [ray[0] / a[0], ray[1] / a[1], ray[2] / a[2]];
        let (qa, qb, qc) = (dot(f1, f1), 2.0 * dot(f1, f2), dot(f2, f2) - 1.0);
        let t = (-qb + (qb * qb - 4.0 * qa * qc).sqrt()) / (2.0 * qa);
        pts.push(add(a0, scale(t, ray)));
    }
    pts.push(r2);
    let len = pts.windows(2).map(|w| norm(sub(w[1], w[0]))).sum();
    (pts, len)
}

/// OpenSim's `findClosestPoint` (Eberly, Graphics Gems IV): the point of
/// the ellipsoid of semi-axes `a` (scaled) nearest to `x`, by Newton's
/// method on the Lagrange multiplier (stopping when the degree-6
/// polynomial is below 1e-9). With `axis` (or, without, when a coordinate
/// is within 2e-13 of zero: the one whose cross-section has the smallest
/// radii, judged on the unscaled `dims`), that coordinate is kept and the
/// problem solved in the cross-section's ellipse.
fn nearest_on_ellipsoid(a: [f64; 3], dims: [f64; 3], x: [f64; 3], axis: Option<usize>) -> [f64; 3] {
    let axis = axis.or_else(|| {
        let mut best: Option<(usize, f64)> = None;
        for i in 0..3 {
            if x[i].abs() <= ROUNDOFF {
                let sum: f64 = (0..3).filter(|&j| j != i).map(|j| dims[j]).sum();
                if best.is_none_or(|(_, s)| s > sum) {
                    best = Some((i, sum));
                }
            }
        }
        best.map(|b| b.0)
    });
    // the cross-section's two axes, in OpenSim's order
    if let Some(i) = axis {
        let (j, k) = [(1, 2), (2, 0), (0, 1)][i];
        let (y, z) = nearest_on_ellipse(a[j], a[k], x[j], x[k]);
        let mut out = x;
        out[j] = y;
        out[k] = z;
        return out;
    }
    let a2 = [a[0] * a[0], a[1] * a[1], a[2] * a[2]];
    let w = [
        a2[0] * x[0] * x[0],
        a2[1] * x[1] * x[1],
        a2[2] * x[2] * x[2],
    ];
    let inside = (0..3).map(|i| (x[i] / a[i]).powi(2)).sum::<f64>() < 1.0;
    let mut t = if inside {
        0.0
    } else {
        a.iter().fold(a[0], |m, &v| m.max(v)) * norm(x)
    };
    let mut out = x;
    for _ in 0..64 {
        let (p, q, r) = (t + a2[0], t + a2[1], t + a2[2]);
        let (p2, q2, r2) = (p * p, q * q, r * r);
        let f = p2 * q2 * r2 - w[0] * q2 * r2 - w[1] * p2 * r2 - w[2] * p2 * q2;
        out = [a2[0] * x[0] / p, a2[1] * x[1] / q, a2[2] * x[2] / r];
        if f.abs() < 1e-9 {
            break;
        }
        let (pq, pr, qr) = (p * q, p * r, q * r);
        let fp = 2.0
            * (p * q * r * (qr + pr + pq)
                - w[0] * qr * (q + r)
                - w[1] * pr * (p + r)
                - w[2] * pq * (p + q));
        t -= f / fp;
    }
    out
}

/// OpenSim's `closestPointToEllipse` (Eberly): the point of the ellipse
/// `(x/a)² + (y/b)² = 1` nearest to `(u, v)`, with its cases for points on
/// an axis.
fn nearest_on_ellipse(a: f64, b: f64, u: f64, v: f64) -> (f64, f64) {
    let (a2, b2) = (a * a, b * b);
    let (on_y_axis, on_x_axis) = (u.abs() <= ROUNDOFF, v.abs() <= ROUNDOFF);
    if on_y_axis && on_x_axis {
        return if a < b {
            (if u < 0.0 { -a } else { a }, v)
        } else {
            (u, if v < 0.0 { -b } else { b })
        };
    }
    if on_y_axis {
        if a >= b || v.abs() >= b - a2 / b {
            return (u, if v >= 0.0 { b } else { -b });
        }
        let y = b2 * v / (b2 - a2);
        return (a * (1.0 - (y / b).powi(2)).abs().sqrt(), y);
    }
    if on_x_axis {
        if b >= a || u.abs() >= a - b2 / a {
            return (if u >= 0.0 { a } else { -a }, v);
        }
        let x = a2 * u / (a2 - b2);
        return (x, b * (1.0 - (x / a).powi(2)).abs().sqrt());
    }
    let (wu, wv) = (a2 * u * u, b2 * v * v);
    let mut t = if (u / a).powi(2) + (v / b).powi(2) < 1.0 {
        0.0
    } else {
        a.max(b) * u.hypot(v)
    };
    let (mut p, mut q) = (t + a2, t + b2);
    for _ in 0..64 {
        (p, q) = (t + a2, t + b2);
        let f = p * p * q * q - wu * q * q - wv * p * p;
        if f.abs() < 1e-9 {
            break;
        }
        t -= f / (2.0 * (p * q * (p + q) - wu * q - wv * p));
    }
    (a2 * u / p, b2 * v / q)
}

/// `WrapSphere::wrapLine` (OpenSim 4.6), written from its mathematics,
/// for the segment `p1 → p2` in the sphere's frame (centre at the origin,
/// radius `r`, m).
///
/// 1. Inside if an end is within `r` of the centre; no wrap unless the
///    segment cuts the sphere twice strictly between its ends. Without a
///    quadrant the result is `wrapped`, not mandatory (so of several
///    segments the one lengthened least is taken).
/// 2. In the plane through both ends and the centre, the two tangents from
///    each end; the pair whose radial directions agree most.
/// 3. With a quadrant: if an end is on its side, mandatory when the line's
///    point nearest the centre is within `r` and its distance parameter
///    from `p1` toward `p2` lies in (0, 1) (OpenSim compares a length in m
///    with 1), else wrapped when the ends are on both sides and that point
///    is not on the quadrant's side, else no wrap; if an end is off its
///    side, each tangent point is the candidate facing the two ends' mean
///    direction to the centre, the pair swapped for the other two when the
///    path would then leave the quadrant's side, and a far-side wrap when
///    the tangent points' mean points away from the path's.
/// 4. Surface length: `r` times the great-circle angle; for a far-side wrap
///    OpenSim's `−(2π − angle)`, a negative length.
///
/// A segment passing within 1e-5 of the centre is not wrapped (OpenSim
/// reuses the previous pose's tangent points there, which a pose-by-pose
/// path does not have).
fn sphere(p1: [f64; 3], p2: [f64; 3], r: f64, quadrant: Option<Quadrant>) -> Outcome {
    let (n1, n2) = (norm(p1), norm(p2));
    if n1 < r || n2 < r {
        return Outcome::Inside;
    }
    let ri = sub(p1, p2);
    let mp = scale(-1.0, p2);
    let (qa, qb, qc) = (dot(ri, ri), -2.0 * dot(mp, ri), dot(mp, mp) - r * r);
    let disc = qb * qb - 4.0 * qa * qc;
    if disc < 0.0 {
        return Outcome::NoWrap;
    }
    let l1 = (-qb + disc.sqrt()) / (2.0 * qa);
    let l2 = (-qb - disc.sqrt()) / (2.0 * qa);
    if !(l1 > 0.0 && l1 < 1.0 && l2 > 0.0 && l2 < 1.0) || l1 < l2 {
        return Outcome::NoWrap;
    }
    let u = unit(ri);
    let hp2 = cross(u, unit(p2));
    if norm(hp2) < 0.00001 {
        return Outcome::NoWrap;
    }
    let n = unit(hp2);
    // the tangents from p: at angle ±asin(r/|p|) from the direction to the
    // centre, in the plane with normal n
    let tangents = |p: [f64; 3], np: f64| {
        let y = unit(scale(-1.0, p));
        let z = cross(n, y);
        let a = (r / np).asin();
        let l = np * a.cos();
        let (c, s) = (a.cos(), a.sin());
        (
            add(p, scale(l, sub(scale(c, y), scale(s, z)))),
            add(p, scale(l, add(scale(c, y), scale(s, z)))),
        )
    };
    let (r1a, r1b) = tangents(p1, n1);
    let (r2a, r2b) = tangents(p2, n2);
    let (u1a, u1b, u2a, u2b) = (unit(r1a), unit(r1b), unit(r2a), unit(r2b));
    let (j1, j2, j3, j4) = (dot(u1a, u2a), dot(u1a, u2b), dot(u1b, u2a), dot(u1b, u2b));
    let (mut t1, mut t2) = if j1 > j2 && j1 > j3 && j1 > j4 {
        (r1a, r2a)
    } else if j2 > j3 && j2 > j4 {
        (r1a, r2b)
    } else if j3 > j4 {
        (r1b, r2a)
    } else {
        (r1b, r2b)
    };
    let mut mandatory = false;
    let mut far_side = false;
    if let Some(q) = quadrant {
        if q.holds(p1) || q.holds(p2) {
            // OpenSim's parameter: a distance along p2 → p1, negated
            let tt = -dot(scale(-1.0, p1), u);
            let mm = add(p1, scale(dot(scale(-1.0, p1), u), u));
            if dot(mm, mm) < r * r && tt > 0.0 && tt < 1.0 {
                mandatory = true;
            } else if dsign(p1[q.axis]) == dsign(p2[q.axis]) || q.holds(mm) {
                return Outcome::NoWrap;
            }
        }
        if !q.holds(p1) || !q.holds(p2) {
            let mut axis = [0.0; 3];
            axis[q.axis] = q.sign;
            let toward = unit(add(scale(-1.0, p1), scale(-1.0, p2)));
            let o1;
            let o2;
            (t1, o1) = if dot(u1a, toward) > dot(u1b, toward) {
                (r1a, r1b)
            } else {
                (r1b, r1a)
            };
            (t2, o2) = if dot(u2a, toward) > dot(u2b, toward) {
                (r2a, r2b)
            } else {
                (r2b, r2a)
            };
            if dot(unit(add(sub(t1, p1), sub(t2, p2))), axis) < 0.0 {
                (t1, t2) = (o1, o2);
            }
            let sum_path = add(sub(t1, p1), sub(t2, p2));
            far_side = dot(add(t1, t2), sum_path) < 0.0;
        }
    }
    let mut angle = dot(unit(t1), unit(t2)).acos();
    if far_side {
        angle = -(2.0 * PI - angle);
    }
    Outcome::Wrapped {
        t1,
        t2,
        arc: r * angle,
        mandatory,
    }
}

fn unit(a: [f64; 3]) -> [f64; 3] {
    let n = norm(a);
    if n > 0.0 {
        scale(1.0 / n, a)
    } else {
        a
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::biomech::path::{bundle_path, Obstacle, Surface, WrapSide};

    const I3: [[f64; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

    fn point(x: [f64; 3]) -> PathPoint {
        PathPoint {
            body: 0,
            position: x,
            velocity: [0.0; 3],
        }
    }

    fn object(shape: Shape, quadrant: Option<&str>) -> WrapObject {
        WrapObject {
            body: 0,
            origin: [0.0; 3],
            rotation: I3,
            shape,
            quadrant: quadrant.and_then(|q| Quadrant::parse(q).unwrap()),
            motion: RigidMotion::STATIC,
        }
    }

    fn length(points: &[[f64; 3]], o: WrapObject) -> f64 {
        let pts: Vec<PathPoint> = points.iter().map(|&x| point(x)).collect();
        let w = PathWrap {
            object: 0,
            first: 0,
            last: pts.len() - 1,
            method: WrapMethod::Hybrid,
        };
        wrapped_path(&pts, &[o], &[w]).unwrap().length
    }

    #[test]
    fn quadrants_parse_as_opensim_writes_them() {
        assert_eq!(Quadrant::parse("all"), Some(None));
        assert_eq!(
            Quadrant::parse("x"),
            Some(Some(Quadrant { axis: 0, sign: 1.0 }))
        );
        assert_eq!(
            Quadrant::parse("-y"),
            Some(Some(Quadrant {
                axis: 1,
                sign: -1.0
            }))
        );
        assert_eq!(
            Quadrant::parse("+z"),
            Some(Some(Quadrant { axis: 2, sign: 1.0 }))
        );
        assert_eq!(Quadrant::parse("w"), None);
        assert_eq!(Quadrant::parse(""), None);
    }

    /// A segment crossing an unconstrained cylinder, both ends at one axial
    /// position, wraps the short way round in that plane: the straight
    /// tangents and the circular arc between them, in closed form.
    #[test]
    fn planar_cylinder_wrap_is_exact() {
        let (p, s) = ([-0.1, 0.01, 0.003], [0.08, 0.005, 0.003]);
        let r = 0.02;
        let cyl = Shape::Cylinder {
            radius: r,
            length: 1.0,
        };
        let ours = length(&[p, s], object(cyl, None));
        // over the +y side: from T1 at φ1 − β1 clockwise to T2 at φ2 + β2
        let (rho1, rho2) = (p[0].hypot(p[1]), s[0].hypot(s[1]));
        let (b1, b2) = ((r / rho1).acos(), (r / rho2).acos());
        let theta = (p[1].atan2(p[0]) - b1) - (s[1].atan2(s[0]) + b2);
        let exact = (rho1 * rho1 - r * r).sqrt() + r * theta + (rho2 * rho2 - r * r).sqrt();
        assert!((ours - exact).abs() < 1e-15, "{ours} vs {exact}");
    }

    /// Out of plane, OpenSim's WrapCylinder (which we follow) is not the
    /// geodesic (this test replaces one asserting the geodesic): its tangent
    /// points are the 2-D tangents slid along the axis to the plane through
    /// both ends and the apex, so the path is a little longer than the
    /// geodesic on that side, and the straight parts meet the helix at a
    /// kink. With a second PathWrap on the path (here one that never
    /// engages) OpenSim corrects the tangency to within 0.1°.
    #[test]
    fn crossing_cylinder_follows_opensim_construction() {
        let (p, s) = ([-0.1, 0.01, -0.02], [0.08, 0.005, 0.03]);
        let r = 0.02;
        let cyl = Shape::Cylinder {
            radius: r,
            length: 1.0,
        };
        let pts = [point(p), point(s)];
        let geodesic = bundle_path(
            &pts,
            &[Obstacle {
                segment: 0,
                surface: Surface::Cylinder {
                    body: 0,
                    centre: [0.0; 3],
                    axis: [0.0, 0.0, 1.0],
                    radius: r,
                    side: WrapSide::Toward([0.0, 1.0, 0.0]),
                },
                motion: RigidMotion::STATIC,
            }],
        )
        .unwrap()
        .length;
        let w = |object| PathWrap {
            object,
            first: 0,
            last: 1,
            method: WrapMethod::Hybrid,
        };
        let mut away = object(cyl, None);
        away.origin = [0.0, 1.0, 0.0];
        let objects = [object(cyl, None), away];
        // angle with the axis: straight part, helix
        let angles = |path: &BundlePath| {
            let c = path.segments[0].contact.unwrap();
            let (t1, t2) = (c.first, c.last);
            let (u, v) = ([t1[0], t1[1], 0.0], [t2[0], t2[1], 0.0]);
            let theta = cross(u, v)[2].atan2(dot(u, v));
            let helix = (r * theta.abs()).atan2(t2[2] - t1[2]);
            let line = |a: [f64; 3], b: [f64; 3]| unit(sub(b, a))[2].acos();
            (line(p, t1), line(t2, s), helix, t1, t2, c.arc_length)
        };
        let single = wrapped_path(&pts, &objects, &[w(0)]).unwrap();
        let (a1, a2, helix, t1, t2, arc) = angles(&single);
        // 2-D tangents: on the surface, the radius ⊥ the projected line
        for (t, e) in [(t1, p), (t2, s)] {
            assert!((t[0].hypot(t[1]) - r).abs() < 1e-15);
            let d = [e[0] - t[0], e[1] - t[1], 0.0];
            assert!(dot([t[0], t[1], 0.0], d).abs() < 1e-15);
        }
        // the length: straight parts and the helix between the points
        let sum = norm(sub(t1, p)) + arc + norm(sub(s, t2));
        assert!((single.length - sum).abs() < 1e-15);
        assert!(single.length > geodesic && single.length < geodesic + 1e-6);
        // a kink of more than 0.1° at a tangent point
        assert!((a1 - helix).abs().max((a2 - helix).abs()) > TANGENCY);
        let corrected = wrapped_path(&pts, &objects, &[w(0), w(1)]).unwrap();
        let (a1, a2, helix, ..) = angles(&corrected);
        // within 0.1° of the helix's first 2 mm chord, itself within 0.01°
        // of the helix
        let tol = TANGENCY + 0.01 * PI / 180.0;
        assert!((a1 - helix).abs() < tol && (a2 - helix).abs() < tol);
        assert!(corrected.length > geodesic);
        assert!(corrected.length - geodesic < single.length - geodesic);
    }

    /// OpenSim's quadrant rules: a segment that misses the cylinder on the
    /// allowed side stays straight; one that misses it on the other side,
    /// its ends on both sides, is forced round the allowed side; without a
    /// quadrant both stay straight. Both ends on the wrong side wrap too.
    #[test]
    fn quadrant_forces_the_far_side() {
        let cyl = Shape::Cylinder {
            radius: 0.02,
            length: 1.0,
        };
        let above = [[-0.1, 0.03, 0.0], [0.1, 0.03, 0.0]];
        let straight = norm(sub(above[1], above[0]));
        assert!((length(&above, object(cyl, Some("+y"))) - straight).abs() < 1e-15);
        assert!((length(&above, object(cyl, None)) - straight).abs() < 1e-15);
        // ends on both sides of y = 0 … the line passes above: not allowed
        let slanted = [[-0.1, -0.01, 0.0], [0.1, 0.05, 0.0]];
        let forced = length(&slanted, object(cyl, Some("-y")));
        let st = norm(sub(slanted[1], slanted[0]));
        assert!(forced > st + 0.01, "{forced} vs {st}");
        // both ends on the wrong side: wrapped round the allowed side
        let wrong = length(&above, object(cyl, Some("-y")));
        assert!(wrong > straight + 0.02, "{wrong} vs {straight}");
        // beyond the cylinder's length: straight
        let short = Shape::Cylinder {
            radius: 0.02,
            length: 0.01,
        };
        let far = [[-0.1, 0.01, 0.2], [0.1, 0.0, 0.3]];
        let st = norm(sub(far[1], far[0]));
        assert!((length(&far, object(short, None)) - st).abs() < 1e-15);
    }

    /// On a sphere the wrap is a great circle: the length equals
    /// `crate::biomech::path`'s sphere geodesic, and the tangent lines are
    /// tangent (⊥ the radius).
    #[test]
    fn sphere_wrap_is_the_great_circle() {
        let (p, s) = ([-0.1, 0.004, 0.01], [0.09, -0.002, -0.015]);
        let r = 0.025;
        let pts = [point(p), point(s)];
        let w = PathWrap {
            object: 0,
            first: 0,
            last: 1,
            method: WrapMethod::Hybrid,
        };
        let path = wrapped_path(&pts, &[object(Shape::Sphere { radius: r }, None)], &[w]).unwrap();
        let reference = bundle_path(
            &pts,
            &[Obstacle {
                segment: 0,
                surface: Surface::Sphere {
                    body: 0,
                    centre: [0.0; 3],
                    radius: r,
                },
                motion: RigidMotion::STATIC,
            }],
        )
        .unwrap()
        .length;
        assert!(
            (path.length - reference).abs() < 1e-9,
            "{} vs {reference}",
            path.length
        );
        let c = path.segments[0].contact.unwrap();
        for (t, end) in [(c.first, p), (c.last, s)] {
            assert!((norm(t) - r).abs() < 1e-12);
            assert!(dot(t, sub(end, t)).abs() < 1e-12 * norm(sub(end, t)));
        }
    }

    /// An ellipsoid with equal semi-axes is still OpenSim's WrapEllipsoid:
    /// the plane holds the centre (every method), and the surface length is
    /// the polyline of ⌊chord / 1 mm⌋ equal-angle steps on the great circle
    /// between the tangent points, n · 2R sin(φ / 2n), not the arc R φ.
    #[test]
    fn ellipsoid_arc_is_opensims_polyline() {
        let r = 0.005;
        let (p, s) = (
            scale(0.2, [-0.1, 0.004, 0.01]),
            scale(0.2, [0.09, -0.002, -0.015]),
        );
        let pts = [point(p), point(s)];
        for method in [WrapMethod::Hybrid, WrapMethod::Midpoint, WrapMethod::Axial] {
            let w = PathWrap {
                object: 0,
                first: 0,
                last: 1,
                method,
            };
            let o = object(Shape::Ellipsoid { radii: [r; 3] }, None);
            let path = wrapped_path(&pts, &[o], &[w]).unwrap();
            let c = path.segments[0].contact.expect("wraps");
            let (t1, t2) = (c.first, c.last);
            // in the plane through the centre and on the sphere, to the
            // tangent iteration's accuracy (1e-4 in coordinates scaled by
            // 3 / Σ semi-axes = 200 / m: 5e-7 m)
            let normal = cross(sub(s, p), sub(p, t1));
            assert!(dot(unit(normal), t1).abs() < 5e-7, "{method:?}");
            assert!((norm(t1) - r).abs() < 5e-7 && (norm(t2) - r).abs() < 5e-7);
            let phi = dot(unit(t1), unit(t2)).acos();
            let n = (norm(sub(t1, t2)) / 0.001).floor();
            let polyline = n * 2.0 * r * (phi / (2.0 * n)).sin();
            // the polyline (here 2 steps), short of the arc R φ (by 5.1e-6 m)
            assert!((c.arc_length - polyline).abs() < 1e-7, "{method:?}");
            assert!(r * phi - c.arc_length > 4e-6, "{method:?}");
            let total = norm(sub(t1, p)) + c.arc_length + norm(sub(s, t2));
            assert!((path.length - total).abs() < 1e-15, "{method:?}");
        }
    }

    /// An ellipsoid wraps only a segment that enters it; the tangent points
    /// lie on it and the tangent lines touch it (⊥ its normal there), to
    /// the accuracy of OpenSim's tangent iteration (which we follow; this
    /// test asserted exact tangency of the former construction).
    #[test]
    fn ellipsoid_wraps_only_an_entering_segment() {
        let a = [0.035, 0.02, 0.02];
        let e = Shape::Ellipsoid { radii: a };
        let miss = [[-0.1, 0.03, 0.0], [0.1, 0.025, 0.0]];
        let st = norm(sub(miss[1], miss[0]));
        assert!((length(&miss, object(e, Some("-y"))) - st).abs() < 1e-15);
        let (p, s) = ([-0.1, 0.01, 0.004], [0.08, 0.004, -0.01]);
        let pts = [point(p), point(s)];
        let w = PathWrap {
            object: 0,
            first: 0,
            last: 1,
            method: WrapMethod::Hybrid,
        };
        for q in [None, Some("+y"), Some("-y")] {
            let path = wrapped_path(&pts, &[object(e, q)], &[w]).unwrap();
            assert!(path.length > norm(sub(s, p)));
            let c = path.segments[0].contact.expect("wraps");
            for (t, end) in [(c.first, p), (c.last, s)] {
                let level: f64 = (0..3).map(|i| (t[i] / a[i]).powi(2)).sum();
                // OpenSim's tangent iteration stops at a squared residual
                // of 1e-8 (scaled coordinates)
                assert!((level - 1.0).abs() < 1e-4, "{level}");
                let n = [
                    t[0] / (a[0] * a[0]),
                    t[1] / (a[1] * a[1]),
                    t[2] / (a[2] * a[2]),
                ];
                let d = sub(end, t);
                assert!(dot(n, d).abs() < 1e-3 * norm(n) * norm(d), "{q:?}");
            }
            if let Some(q) = q {
                // the arc passes on the quadrant's side
                let mid = scale(0.5, add(c.first, c.last));
                assert_eq!(
                    dsign(mid[1]),
                    Quadrant::parse(q).unwrap().unwrap().sign,
                    "{q}"
                );
            }
        }
    }

    /// Two objects on one path: the loop settles (OpenSim's 0.5 mm) and
    /// each object's tangent points bracket its arc in path order.
    #[test]
    fn two_objects_share_a_path() {
        let cyl = Shape::Cylinder {
            radius: 0.01,
            length: 1.0,
        };
        let mut far = object(cyl, None);
        far.origin = [0.1, 0.0, 0.0];
        let near = object(cyl, None);
        let pts: Vec<PathPoint> = [[-0.1, 0.005, 0.0], [0.2, 0.005, 0.0]].map(point).to_vec();
        let wraps = [
            PathWrap {
                object: 0,
                first: 0,
                last: 1,
                method: WrapMethod::Hybrid,
            },
            PathWrap {
                object: 1,
                first: 0,
                last: 1,
                method: WrapMethod::Hybrid,
            },
        ];
        let path = wrapped_path(&pts, &[near, far], &wraps).unwrap();
        // two point ends and two tangent pairs
        assert_eq!(path.forces.len(), 6);
        let xs: Vec<f64> = path.forces.iter().map(|f| f.point[0]).collect();
        assert!(xs.windows(2).all(|w| w[0] <= w[1]), "{xs:?}");
        // not necessarily longer than straight (0.3 m): as OpenSim's, the
        // straight parts run between the tangent points where the path
        // first saw them (after the first pass, [`Seen`]) while the arcs are
        // the last pass's; here 0.29999987 m
        assert!((path.length - 0.3).abs() < 1e-3, "{}", path.length);
    }
}
