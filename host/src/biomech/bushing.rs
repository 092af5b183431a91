//! OpenSim's `BushingForce` (`[[bushing]]`): a linear six-axis spring and
//! damper between a frame F on one body and a frame M on another
//! (Simbody's `Force::LinearBushing`, which OpenSim's class builds).
//!
//! The deflection `q` is M's pose in F: its rotation as body-fixed X-Y-Z
//! angles `θ` (rad) and its origin `p` (m, F's axes); its rate `q̇` is
//! `θ̇ = N(θ) ω` with `ω` M's angular velocity in F expressed in M, and
//! `ṗ` the origin's velocity taken in F. The generalized force in those
//! coordinates is `f = −(k ∘ q + c ∘ q̇)` (per axis: rotational stiffness
//! N·m/rad and damping N·m·s/rad, translational N/m and N·s/m). Its real
//! forces follow from the power `f · q̇`: on M the moment `Nᵀ f_θ`
//! (expressed in M) and the force `f_p` (in F's axes) at M's origin, on F
//! the opposite of both at the same point. Known at each frame from the
//! pose and the speeds, it is a load on the right-hand side, as the
//! ligaments are ([`crate::biomech::path_force`]).

use std::fmt;

use crate::biomech::dynamics::BodyLoad;
use crate::biomech::geometry::{
    cross, mat_mul, mat_t_vec, mat_vec, scale, sub, transpose, xyz_body_rotation, M3,
};
use crate::biomech::kinematics::{BodyState, KinematicsError, Skeleton};
use crate::formats::model::ModelFile;

/// A frame fixed to a body: its body (skeleton index, `None` the ground),
/// origin in the body (m) and frame-to-body rotation.
#[derive(Clone, Copy, Debug, PartialEq)]
struct FrameSpec {
    body: Option<usize>,
    location: [f64; 3],
    rotation: M3,
}

/// One bushing on the skeleton.
#[derive(Clone, Debug, PartialEq)]
struct Bushing {
    name: String,
    /// F (frame 1) and M (frame 2).
    frames: [FrameSpec; 2],
    /// `[rotational x y z, translational x y z]`.
    stiffness: [f64; 6],
    /// As `stiffness`.
    damping: [f64; 6],
}

/// A bushing whose rotation is where body-fixed X-Y-Z angles are singular
/// (90° about the middle axis: `cos θ_y = 0`, where `N(θ)` is unbounded,
/// in OpenSim's bushing too).
#[derive(Clone, Debug, PartialEq)]
pub struct BushingError {
    /// The bushing.
    pub bushing: String,
    /// Its middle angle, rad.
    pub theta_y: f64,
}

impl fmt::Display for BushingError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "bushing `{}`: frame 2 is turned {} rad about frame 1's y axis, where its X-Y-Z deflection angles are singular",
            self.bushing, self.theta_y
        )
    }
}

impl std::error::Error for BushingError {}

/// A bushing at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BushingState {
    /// `[θx, θy, θz (rad), px, py, pz (m)]`.
    pub deflection: [f64; 6],
    /// Its rate, rad/s and m/s.
    pub rate: [f64; 6],
    /// `f = −(k ∘ q + c ∘ q̇)`, N·m and N.
    pub force: [f64; 6],
}

/// The model's bushings on a skeleton.
#[derive(Clone, Debug, PartialEq)]
pub struct Bushings {
    specs: Vec<Bushing>,
}

/// The body-fixed X-Y-Z angles of `r` (`r = R_x R_y R_z`), the middle one
/// in [−π/2, π/2] from all four elements that carry it (as Simbody takes
/// them, well conditioned near ±π/2).
fn xyz_angles(r: &M3) -> [f64; 3] {
    let rest = ((r[0][0] * r[0][0] + r[0][1] * r[0][1] + r[1][2] * r[1][2] + r[2][2] * r[2][2])
        / 2.0)
        .sqrt();
    [
        (-r[1][2]).atan2(r[2][2]),
        r[0][2].atan2(rest),
        (-r[0][1]).atan2(r[0][0]),
    ]
}

/// `N(θ)` with `θ̇ = N ω_M` for body-fixed X-Y-Z angles `θ`, `ω_M` the
/// angular velocity expressed in the rotated frame (the inverse of `ω_M =
/// [[c_y c_z, s_z, 0], [−c_y s_z, c_z, 0], [s_y, 0, 1]] θ̇`).
fn n_matrix(theta: [f64; 3]) -> M3 {
    let (s1, c1) = theta[1].sin_cos();
    let (s2, c2) = theta[2].sin_cos();
    [
        [c2 / c1, -s2 / c1, 0.0],
        [s2, c2, 0.0],
        [-s1 * c2 / c1, s1 * s2 / c1, 1.0],
    ]
}

impl Bushings {
    /// The `[[bushing]]` tables of `model` on `skeleton`.
    ///
    /// # Errors
    /// A body the skeleton does not have.
    pub fn new(model: &ModelFile, skeleton: &Skeleton) -> Result<Self, KinematicsError> {
        let mut specs = Vec::new();
        for b in &model.bushing {
            let frame = |body: &toml::Spanned<String>, location: [f64; 3], o: [f64; 3]| {
                Ok::<_, KinematicsError>(FrameSpec {
                    body: skeleton.resolve_body(body.get_ref())?,
                    location,
                    rotation: xyz_body_rotation(o),
                })
            };
            let [kr, kt, cr, ct] = [
                b.rotational_stiffness,
                b.translational_stiffness,
                b.rotational_damping,
                b.translational_damping,
            ];
            specs.push(Bushing {
                name: b.name.get_ref().clone(),
                frames: [
                    frame(&b.body_1, b.location_1, b.orientation_1)?,
                    frame(&b.body_2, b.location_2, b.orientation_2)?,
                ],
                stiffness: [kr[0], kr[1], kr[2], kt[0], kt[1], kt[2]],
                damping: [cr[0], cr[1], cr[2], ct[0], ct[1], ct[2]],
            });
        }
        Ok(Bushings { specs })
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.specs.is_empty()
    }

    /// Their names, in model order.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.specs.iter().map(|b| b.name.as_str())
    }

    /// Their loads at the bodies' `states` (positions and velocities):
    /// two per bushing, on frame 2's body and frame 1's (none on the
    /// ground), with each bushing's state.
    ///
    /// # Errors
    /// [`BushingError`] at a singular rotation.
    pub fn at(
        &self,
        states: &[BodyState],
    ) -> Result<(Vec<BodyLoad>, Vec<BushingState>), BushingError> {
        let mut loads = Vec::new();
        let mut out = Vec::with_capacity(self.specs.len());
        for b in &self.specs {
            // each frame in ground: rotation, origin, the body's angular
            // velocity and the origin's velocity
            let [f, m] = b.frames.map(|fr| {
                let s = fr.body.map_or(BodyState::GROUND, |i| states[i]);
                let origin = s.to_ground(fr.location);
                (
                    mat_mul(&s.rotation, &fr.rotation),
                    origin,
                    s.omega,
                    s.velocity_of(origin),
                )
            });
            let (r_gf, o_f, w_f, v_f) = f;
            let (r_gm, o_m, w_m, v_m) = m;
            let r_fm = mat_mul(&transpose(&r_gf), &r_gm);
            let p_fm_g = sub(o_m, o_f);
            let theta = xyz_angles(&r_fm);
            if theta[1].cos().abs() < 1e-12 {
                return Err(BushingError {
                    bushing: b.name.clone(),
                    theta_y: theta[1],
                });
            }
            let p = mat_t_vec(&r_gf, p_fm_g);
            // M's motion relative to F: angular velocity, and the origin's
            // velocity with the derivative taken in F
            let w_fm_g = sub(w_m, w_f);
            let v_fm_g = sub(sub(v_m, v_f), cross(w_f, p_fm_g));
            let w_fm_m = mat_t_vec(&r_gm, w_fm_g);
            let n = n_matrix(theta);
            let theta_dot = mat_vec(&n, w_fm_m);
            let p_dot = mat_t_vec(&r_gf, v_fm_g);
            let q = [theta[0], theta[1], theta[2], p[0], p[1], p[2]];
            let qd = [
                theta_dot[0],
                theta_dot[1],
                theta_dot[2],
                p_dot[0],
                p_dot[1],
                p_dot[2],
            ];
            let force: [f64; 6] =
                std::array::from_fn(|k| -(b.stiffness[k] * q[k] + b.damping[k] * qd[k]));
            // power f·q̇ = (Nᵀ f_θ)·ω_M + f_p·ṗ: the moment on M in M's
            // axes, the force at M's origin in F's axes
            let moment = mat_vec(&r_gm, mat_t_vec(&n, [force[0], force[1], force[2]]));
            let push = mat_vec(&r_gf, [force[3], force[4], force[5]]);
            for (body, sign) in [(b.frames[1].body, 1.0), (b.frames[0].body, -1.0)] {
                if let Some(i) = body {
                    loads.push(BodyLoad {
                        body: i,
                        point: o_m,
                        force: scale(sign, push),
                        torque: scale(sign, moment),
                    });
                }
            }
            out.push(BushingState {
                deflection: q,
                rate: qd,
                force,
            });
        }
        Ok((loads, out))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `N(θ)` inverts the map from angle rates to the rotated frame's
    /// angular velocity, checked by differentiating `R(θ)` numerically.
    #[test]
    fn n_matrix_maps_angular_velocity_to_angle_rates() {
        let theta = [0.3, -0.7, 1.1];
        let rate = [0.4, -1.3, 0.9];
        let h = 1e-7;
        let plus = xyz_body_rotation(std::array::from_fn(|k| theta[k] + h * rate[k]));
        let minus = xyz_body_rotation(std::array::from_fn(|k| theta[k] - h * rate[k]));
        let r = xyz_body_rotation(theta);
        // Rᵀ Ṙ = [ω_M]×
        let rd: M3 = std::array::from_fn(|i| {
            std::array::from_fn(|j| (plus[i][j] - minus[i][j]) / (2.0 * h))
        });
        let w = mat_mul(&transpose(&r), &rd);
        let omega = [w[2][1], w[0][2], w[1][0]];
        let back = mat_vec(&n_matrix(theta), omega);
        for k in 0..3 {
            assert!((back[k] - rate[k]).abs() < 1e-7, "{back:?} vs {rate:?}");
        }
        let angles = xyz_angles(&r);
        for k in 0..3 {
            assert!((angles[k] - theta[k]).abs() < 1e-15, "{angles:?}");
        }
    }
}
