//! Inverse dynamics: the generalized force of every coordinate (N·m for an
//! angle, N for a length) that reproduces the motion without muscles,
//! OpenSim's `InverseDynamicsTool` output: `τ = M(q) q̈ + C(q, q̇) −
//! τ_applied` with gravity and the external loads applied and **constraint
//! forces left out** ([`crate::biomech::dynamics`]). The forces are those
//! of the skeleton's speeds `u` (coordinate rates for hinge, custom and
//! spherical joints, so for a spherical joint's Euler angles `τ` is
//! conjugate to the angles' rates; angular velocities for ball, free and
//! scapulothoracic joints), and `u`, `u̇` are the coordinates' first and
//! second derivatives for every kind, as OpenSim's tool feeds them in.

use std::path::Path;

use crate::biomech::bushing::Bushings;
use crate::biomech::dynamics::{
    coordinate_forces, generalized_forces, motion_types, AppliedLoads, MotionType,
};
use crate::biomech::kinematics::Skeleton;
use crate::biomech::path_force::{PathForces, PathLoads};
use crate::formats::external_loads::{read_external_loads, ExternalLoads};
use crate::formats::model::ModelFile;
use crate::formats::motion::Motion;
use crate::formats::spool::Storage;
use crate::pipeline::prepare::{CoordinateStream, PrepareError, PrepareOptions};

/// The header line of the outputs: what the numbers leave out.
pub const NOTE: &str = "generalized forces of the speeds u (coordinate rates, Euler-angle rates for a spherical joint; angular velocities for ball, free and scapulothoracic joints), u and its rate taken from the coordinates' derivatives as OpenSim's tool does; constraint forces left out as in OpenSim's InverseDynamicsSolver (locked and coupled coordinates each get their own residual)";

/// Generalized forces over a recording.
#[derive(Clone, Debug, PartialEq)]
pub struct JointMoments {
    /// The coordinates, in multibody-tree order as OpenSim 4's inverse
    /// dynamics writes them (see `tree_order`).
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

/// The skeleton's coordinates in Simbody's multibody-tree order, as
/// OpenSim 4's inverse dynamics writes them (the order of the state's
/// `u`): the bodies by level (the ground's children first, then theirs…),
/// within a level by their joints' order in the model file, each joint's
/// coordinates in its order (Simbody's `MultibodyGraphMaker::growTree`).
/// Their indices and whether each is rotational.
///
/// The levels are the skeleton's: a body the `.osim` import merged (welded
/// to the ground, or massless) no longer counts, which can reorder bodies
/// of different levels' branches against OpenSim's.
fn tree_order(skeleton: &Skeleton, model: &ModelFile) -> Vec<(usize, bool)> {
    let types = motion_types(skeleton);
    let bodies = skeleton.bodies();
    let mut level = vec![0usize; bodies.len()];
    for (i, b) in bodies.iter().enumerate() {
        // parents come first
        level[i] = b.joint.parent.map_or(1, |p| level[p] + 1);
    }
    let joint_index = |name: &str| model.joint.iter().position(|j| j.name.get_ref() == name);
    let mut order: Vec<usize> = (0..bodies.len()).collect();
    order.sort_by_key(|&i| (level[i], joint_index(&bodies[i].joint.name), i));
    order
        .into_iter()
        .flat_map(|i| bodies[i].joint.coordinates.clone())
        .map(|i| (i, types[i] == MotionType::Rotational))
        .collect()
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

/// The generalized forces of `model` along `motion` with gravity, `loads`
/// and the model's passive forces (`[[coordinate_force]]`, `[[ligament]]`,
/// `[[point_spring]]` and `[[bushing]]`, at the smoothed `q`, `q̇`, as OpenSim's ID
/// counts every force it does not exclude), the coordinates smoothed and differentiated as `preprocessing`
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
    // OpenSim's solver takes a locked coordinate's value as given
    let skeleton = Skeleton::new(model)
        .map_err(|e| PrepareError::Kinematics(e).to_string())?
        .unlocked();
    let mut stream =
        CoordinateStream::new(&skeleton, motion.rows(), preprocessing, Storage::MEMORY)
            .map_err(|e| e.to_string())?;
    let applied = loads
        .map(|l| AppliedLoads::new(&skeleton, l))
        .transpose()
        .map_err(|e| e.to_string())?;
    let order = tree_order(&skeleton, model);
    let gravity = model.model.gravity.value();
    // the model's passive generalized forces act as OpenSim's ID counts them
    let passive =
        coordinate_forces(model, &skeleton).map_err(|e| PrepareError::Kinematics(e).to_string())?;
    let path_forces =
        PathForces::new(model, &skeleton).map_err(|e| PrepareError::Kinematics(e).to_string())?;
    let bushings =
        Bushings::new(model, &skeleton).map_err(|e| PrepareError::Kinematics(e).to_string())?;
    let (mut time, mut moments) = (Vec::new(), Vec::new());
    let mut warned = vec![false; skeleton.n_q()];
    while let Some((t, q, qd, qdd)) = stream.next_frame().map_err(|e| e.to_string())? {
        // as solve does: one warning per coordinate leaving its clamped
        // range (neither OpenSim's inverse dynamics nor wmido clamps)
        for (i, x, [lo, hi]) in skeleton.range_violations(q) {
            if !std::mem::replace(&mut warned[i], true) {
                crate::note!(
                    "warning: coordinate `{}` leaves its clamped range [{lo}, {hi}] at frame {} (t = {t} s): {x}",
                    skeleton.coordinate_names()[i],
                    time.len()
                );
            }
        }
        // the ligaments and point springs: loads on the bodies, and on a
        // coordinate that moves a path point of theirs
        let mut along_paths = Ok(PathLoads::default());
        let mut tau = generalized_forces(&skeleton, gravity, q, qd, qdd, |states| {
            let mut loads = applied.as_ref().map_or_else(Vec::new, |a| a.at(t, states));
            if !path_forces.is_empty() {
                along_paths = path_forces
                    .at(states, q, qd)
                    .map_err(|e| format!("path force {e}"));
                if let Ok(p) = &along_paths {
                    loads.extend_from_slice(&p.loads);
                }
            }
            if !bushings.is_empty() {
                match bushings.at(states) {
                    Ok((b, _)) => loads.extend_from_slice(&b),
                    Err(e) => along_paths = Err(e.to_string()),
                }
            }
            loads
        })
        .map_err(|e| format!("frame {} (t = {t} s): {e}", time.len()))?;
        let along_paths =
            along_paths.map_err(|e| format!("frame {} (t = {t} s): {e}", time.len()))?;
        for (c, law) in &passive {
            tau[*c] -= law.value(q[*c], qd[*c]);
        }
        for &(c, value) in &along_paths.generalized {
            tau[c] -= value;
        }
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

/// `wmido inverse-dynamics`: reads the model (`None`: the embedded default;
/// an `.osim` file's skeleton alone) and motion as
/// [`crate::pipeline::input::load_skeleton`] does, and the external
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
    let input = crate::pipeline::input::load_skeleton(model, motion)?;
    let loads = external_loads
        .map(read_external_loads)
        .transpose()
        .map_err(|e| e.to_string())?;
    for n in loads.iter().flat_map(|l| &l.notes) {
        crate::note!("{n}");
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
