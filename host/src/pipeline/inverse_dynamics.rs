//! Inverse dynamics: the generalized force of every coordinate (N·m for an
//! angle, N for a length) that reproduces the motion without muscles,
//! OpenSim's `InverseDynamicsTool` output: `τ = M(q) q̈ + C(q, q̇) −
//! τ_applied` with gravity and the external loads applied and **constraint
//! forces left out** ([`crate::biomech::dynamics`]). The speeds are the
//! coordinates' rates, as OpenSim's tool feeds them in (for a spherical
//! joint's Euler angles, `τ` is conjugate to the angles' rates).

use std::path::Path;

use crate::biomech::dynamics::{generalized_forces, AppliedLoads};
use crate::biomech::kinematics::{JointMotion, Skeleton};
use crate::formats::external_loads::{read_external_loads, ExternalLoads};
use crate::formats::model::ModelFile;
use crate::formats::motion::Motion;
use crate::formats::spool::Storage;
use crate::pipeline::prepare::{FrameStream, PrepareOptions};

/// The header line of the outputs: what the numbers leave out.
pub const NOTE: &str = "generalized forces conjugate to the coordinates' rates (Euler-angle rates for a spherical joint); constraint forces left out as in OpenSim's InverseDynamicsSolver (locked and coupled coordinates each get their own residual)";

/// Generalized forces over a recording.
#[derive(Clone, Debug, PartialEq)]
pub struct JointMoments {
    /// The coordinates, in multibody-tree order (the skeleton's bodies,
    /// parents first, each joint's coordinates in its order), as OpenSim's
    /// inverse dynamics writes them.
    pub coordinates: Vec<String>,
    /// Whether each is an angle (`<coordinate>_moment`, N·m) rather than a
    /// length (`<coordinate>_force`, N).
    pub rotational: Vec<bool>,
    /// Frame times, s.
    pub time: Vec<f64>,
    /// `moments[t][j]`: generalized force of coordinate `j` at frame `t`
    /// (N·m or N).
    pub moments: Vec<Vec<f64>>,
}

/// The skeleton's coordinates in multibody-tree order: their indices
/// and whether each is rotational.
fn tree_order(skeleton: &Skeleton) -> Vec<(usize, bool)> {
    let mut out = Vec::with_capacity(skeleton.n_q());
    for b in skeleton.bodies() {
        let rotational = match b.joint.motion {
            JointMotion::Hinge { .. } | JointMotion::Spherical { .. } => true,
            JointMotion::Weld => false,
        };
        out.extend(b.joint.coordinates.clone().map(|i| (i, rotational)));
    }
    out
}

/// [`inverse_dynamics`] without external loads.
///
/// # Errors
/// As [`inverse_dynamics`].
pub fn joint_moments(
    model: &ModelFile,
    motion: &Motion,
    preprocessing: &PrepareOptions,
) -> Result<JointMoments, String> {
    inverse_dynamics(model, motion, preprocessing, None)
}

/// The generalized forces of `model` along `motion` with gravity and
/// `loads`, the coordinates smoothed and differentiated as `preprocessing`
/// says (its reserves and force model are not used).
///
/// # Errors
/// A one-line message: the preparation's errors (a missing coordinate, a
/// smoothing check, the model), a load on a body the model does not have.
pub fn inverse_dynamics(
    model: &ModelFile,
    motion: &Motion,
    preprocessing: &PrepareOptions,
    loads: Option<&ExternalLoads>,
) -> Result<JointMoments, String> {
    let options = PrepareOptions {
        reserves: None,
        ..*preprocessing
    };
    let (_, mut stream) = FrameStream::new(model, motion.rows(), &options, Storage::MEMORY)
        .map_err(|e| e.to_string())?;
    let skeleton = stream.skeleton().clone();
    let applied = loads
        .map(|l| AppliedLoads::new(&skeleton, l))
        .transpose()
        .map_err(|e| e.to_string())?;
    let order = tree_order(&skeleton);
    let gravity = model.model.gravity.value();
    let (mut time, mut moments) = (Vec::new(), Vec::new());
    while let Some((t, q, qd, qdd)) = stream.next_coordinates().map_err(|e| e.to_string())? {
        let tau = generalized_forces(&skeleton, gravity, q, qd, qdd, |states| {
            applied.as_ref().map_or_else(Vec::new, |a| a.at(t, states))
        })
        .map_err(|e| format!("frame {} (t = {t} s): {e}", time.len()))?;
        time.push(t);
        moments.push(order.iter().map(|&(i, _)| tau[i]).collect());
    }
    let names = skeleton.coordinate_names();
    Ok(JointMoments {
        coordinates: order.iter().map(|&(i, _)| names[i].clone()).collect(),
        rotational: order.iter().map(|&(_, r)| r).collect(),
        time,
        moments,
    })
}

impl JointMoments {
    /// The generalized forces as a table with OpenSim's column names
    /// (`<coordinate>_moment` for an angle, `<coordinate>_force`
    /// otherwise).
    pub fn table(&self) -> crate::formats::output::Table {
        crate::formats::output::Table {
            name: "Inverse Dynamics Generalized Forces".into(),
            labels: self
                .coordinates
                .iter()
                .zip(&self.rotational)
                .map(|(c, &r)| format!("{c}_{}", if r { "moment" } else { "force" }))
                .collect(),
            time: self.time.clone(),
            rows: self.moments.clone(),
        }
    }
}

/// `wmido inverse-dynamics`: reads the model (`None`: the embedded default)
/// and motion as [`crate::pipeline::input::load`] does, and the external
/// loads file if given (its notes printed to stderr), computes the
/// generalized forces and writes `inverse_dynamics.sto` and `.csv` into
/// `out` (each complete or not at all; both say in their header that
/// constraint forces are left out).
///
/// # Errors
/// A one-line message naming the file or frame and the problem.
pub fn run(
    model: Option<&Path>,
    motion: Option<&Path>,
    external_loads: Option<&Path>,
    preprocessing: &PrepareOptions,
    out: &Path,
) -> Result<JointMoments, String> {
    let input = crate::pipeline::input::load(model, motion)?;
    let loads = external_loads
        .map(read_external_loads)
        .transpose()
        .map_err(|e| e.to_string())?;
    for n in loads.iter().flat_map(|l| &l.notes) {
        eprintln!("{n}");
    }
    let id = inverse_dynamics(&input.model, &input.motion, preprocessing, loads.as_ref())
        .map_err(|e| format!("{}: {e}", input.model_name))?;
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let table = id.table();
    crate::formats::output::write_atomic(
        &out.join("inverse_dynamics.sto"),
        &table.to_sto_with_note(NOTE),
    )?;
    crate::formats::output::write_atomic(
        &out.join("inverse_dynamics.csv"),
        &table.to_csv_with_note(NOTE),
    )?;
    Ok(id)
}
