//! Passive forces along paths: OpenSim's `Ligament` (`[[ligament]]`) and
//! `PointToPointSpring` (`[[point_spring]]`).
//!
//! Each is a tension `T` (N) along a path whose length `L` (m) the pose
//! fixes: a ligament's path has points and wrap objects as a bundle's
//! ([`crate::biomech::path`], [`crate::biomech::path_wrap`]), a point
//! spring's is the straight line between its two points. Its force on the
//! bodies is `T` times the path's unit point forces (plus, for a moving
//! path point, `T d·R f'(q)` on its coordinate), as OpenSim's
//! `GeometryPath::produceForces` and Simbody's `TwoPointLinearSpring`
//! apply it. Known at every frame, it goes on the right-hand side of the
//! equations of motion (as OpenSim's static optimization counts the model's
//! non-actuator forces) and into inverse dynamics as an applied load.

use std::fmt;

use crate::biomech::assembly::{
    point_spec, wrap_object_specs, PathGeometry, PointSpec, WrapObjectSpec,
};
use crate::biomech::dynamics::BodyLoad;
use crate::biomech::geometry::scale;
use crate::biomech::kinematics::{BodyState, KinematicsError, Skeleton};
use crate::biomech::path::PathError;
use crate::biomech::path_wrap::PathWrap;
use crate::formats::function::Function;
use crate::formats::model::ModelFile;

/// A path force's tension as a function of its path's length.
#[derive(Clone, Debug, PartialEq)]
pub enum TensionLaw {
    /// OpenSim's `Ligament::getTension`: `T = pcsa_force ·
    /// curve(L / resting_length)` for `L > resting_length`, else 0.
    Ligament {
        /// m, > 0.
        resting_length: f64,
        /// N.
        pcsa_force: f64,
        /// Normalized tension of the normalized length.
        curve: Function,
    },
    /// A linear spring: `T = stiffness · (L − rest_length)`, negative when
    /// compressed (pushing).
    Spring {
        /// N/m.
        stiffness: f64,
        /// m.
        rest_length: f64,
    },
}

impl TensionLaw {
    /// `T(L)`, N, at path length `length` (m).
    pub fn tension(&self, length: f64) -> f64 {
        match self {
            TensionLaw::Ligament {
                resting_length,
                pcsa_force,
                curve,
            } => {
                if length <= *resting_length {
                    0.0
                } else {
                    curve.eval(length / resting_length)[0] * pcsa_force
                }
            }
            TensionLaw::Spring {
                stiffness,
                rest_length,
            } => stiffness * (length - rest_length),
        }
    }
}

/// One path force on the skeleton.
struct PathForceSpec {
    name: String,
    points: Vec<PointSpec>,
    path_wraps: Vec<PathWrap>,
    law: TensionLaw,
}

/// A path force's path could not be computed (a point inside a wrap
/// object, …).
#[derive(Clone, Debug, PartialEq)]
pub struct PathForceError {
    /// The ligament or spring.
    pub force: String,
    /// Why.
    pub error: PathError,
}

impl fmt::Display for PathForceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "`{}`: path: {:?}", self.force, self.error)
    }
}

impl std::error::Error for PathForceError {}

/// A path force at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathForceState {
    /// Path length, m.
    pub length: f64,
    /// Lengthening speed, m/s.
    pub speed: f64,
    /// Tension, N (negative: a spring pushing).
    pub tension: f64,
}

/// What the path forces apply at one instant: loads on the bodies (ground
/// points, ground axes) and generalized forces on coordinates from moving
/// path points, with each force's state.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PathLoads {
    /// Point forces on the skeleton's bodies (none on the ground).
    pub loads: Vec<BodyLoad>,
    /// `(coordinate, Q)`: a generalized force, N·m or N, on the
    /// skeleton's coordinate.
    pub generalized: Vec<(usize, f64)>,
    /// Per force, in model order (ligaments, then point springs).
    pub states: Vec<PathForceState>,
}

/// The model's ligaments and point springs on a skeleton.
pub struct PathForces {
    forces: Vec<PathForceSpec>,
    wrap_objects: Vec<WrapObjectSpec>,
}

impl PathForces {
    /// The `[[ligament]]` and `[[point_spring]]` tables of `model` on
    /// `skeleton`.
    ///
    /// # Errors
    /// A body, coordinate or wrap object the skeleton does not have.
    pub fn new(model: &ModelFile, skeleton: &Skeleton) -> Result<Self, KinematicsError> {
        let (wrap_objects, index) = wrap_object_specs(model, skeleton)?;
        let mut forces = Vec::new();
        for l in &model.ligament {
            let name = l.name.get_ref().clone();
            let mut points = Vec::new();
            for (k, p) in l.points.get_ref().iter().enumerate() {
                points.push(point_spec(p, skeleton, || {
                    format!("ligament `{name}` point {k}")
                })?);
            }
            let n = points.len();
            let path_wraps = l
                .path_wrap
                .iter()
                .map(|w| PathWrap {
                    object: index[w.object.get_ref()],
                    first: w.first.as_ref().map_or(0, |f| *f.get_ref()),
                    last: w.last.as_ref().map_or(n - 1, |f| *f.get_ref()),
                    method: w.method,
                })
                .collect();
            forces.push(PathForceSpec {
                law: TensionLaw::Ligament {
                    resting_length: *l.resting_length.get_ref(),
                    pcsa_force: *l.pcsa_force.get_ref(),
                    curve: l.curve(),
                },
                name,
                points,
                path_wraps,
            });
        }
        for s in &model.point_spring {
            let end = |body: &toml::Spanned<String>, local: [f64; 3]| {
                Ok::<_, KinematicsError>(PointSpec::Fixed {
                    body: skeleton.resolve_body(body.get_ref())?,
                    local,
                })
            };
            forces.push(PathForceSpec {
                name: s.name.get_ref().clone(),
                points: vec![end(&s.body1, s.point1)?, end(&s.body2, s.point2)?],
                path_wraps: Vec::new(),
                law: TensionLaw::Spring {
                    stiffness: s.stiffness,
                    rest_length: s.rest_length,
                },
            });
        }
        Ok(PathForces {
            forces,
            wrap_objects,
        })
    }

    /// The coordinates that move a path point of theirs (each needs its
    /// generalized-force row).
    pub fn moving_coordinates(&self) -> impl Iterator<Item = usize> + '_ {
        self.forces.iter().flat_map(|f| {
            f.points.iter().filter_map(|p| match p {
                PointSpec::Moving { coordinate, .. } => Some(*coordinate),
                _ => None,
            })
        })
    }

    /// How many there are.
    pub fn len(&self) -> usize {
        self.forces.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.forces.is_empty()
    }

    /// Their names, in model order.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.forces.iter().map(|f| f.name.as_str())
    }

    /// Their loads at the bodies' `states`, coordinates `q` (rad or m)
    /// and rates `qd`.
    ///
    /// # Errors
    /// [`PathForceError`] for a path that cannot be computed.
    pub fn at(
        &self,
        states: &[BodyState],
        q: &[f64],
        qd: &[f64],
    ) -> Result<PathLoads, PathForceError> {
        let mut out = PathLoads::default();
        for f in &self.forces {
            let geometry = PathGeometry {
                points: &f.points,
                path_wraps: &f.path_wraps,
                wraps: &[],
                wrap_objects: &self.wrap_objects,
                obstacles: &[],
            };
            let path = geometry
                .path(states, q, qd)
                .map_err(|error| PathForceError {
                    force: f.name.clone(),
                    error,
                })?;
            let tension = f.law.tension(path.length);
            for pf in path.forces.iter().filter(|pf| pf.body > 0) {
                out.loads.push(BodyLoad {
                    body: pf.body - 1,
                    point: pf.point,
                    force: scale(tension, pf.direction),
                    torque: [0.0; 3],
                });
            }
            for (c, g) in geometry.moving_point_terms(&path, states, q, qd) {
                out.generalized.push((c, tension * g));
            }
            out.states.push(PathForceState {
                length: path.length,
                speed: path.speed,
                tension,
            });
        }
        Ok(out)
    }
}
