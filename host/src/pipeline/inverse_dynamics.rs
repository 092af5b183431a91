//! Inverse dynamics: the generalized force of every coordinate (N·m for a
//! hinge's angle) that reproduces the motion without muscles, OpenSim's
//! `InverseDynamicsTool` output.
//!
//! From the Newton–Euler rows of [`crate::biomech::assembly`] at each frame: with a
//! unit couple about each hinge axis (the reserve columns of
//! [`crate::biomech::assembly::Assembler::with_reserves`] at 1 N·m) next to the
//! reaction columns, `[A_λ  G] [λ; τ] = b` is square for a tree of hinges
//! and welds (six rows per body; five reactions and one couple per hinge,
//! six reactions per weld) and is solved by LU; `τ` is the moment the
//! parent applies to the child about the joint's axis, which for a hinge
//! is the generalized force of its angle.

use nalgebra::{DMatrix, DVector};

use crate::biomech::assembly::ForceModel;
use crate::biomech::kinematics::JointMotion;
use crate::formats::model::ModelFile;
use crate::formats::motion::Motion;
use crate::pipeline::prepare::{prepare, PrepareOptions};

/// Joint moments over a recording.
#[derive(Clone, Debug, PartialEq)]
pub struct JointMoments {
    /// The coordinates, in the skeleton's order.
    pub coordinates: Vec<String>,
    /// Frame times, s.
    pub time: Vec<f64>,
    /// `moments[t][j]`: generalized force of coordinate `j` at frame `t`
    /// (N·m).
    pub moments: Vec<Vec<f64>>,
}

/// The joint moments of `model` along `motion`, the coordinates smoothed
/// and differentiated as `preprocessing` says (its reserves and force
/// model are not used).
///
/// # Errors
/// A one-line message: a joint that is not a hinge or weld, the
/// preparation's errors, a singular frame.
pub fn joint_moments(
    model: &ModelFile,
    motion: &Motion,
    preprocessing: &PrepareOptions,
) -> Result<JointMoments, String> {
    let options = PrepareOptions {
        reserves: Some(1.0),
        force_model: ForceModel::Ideal,
        ..*preprocessing
    };
    let skeleton = crate::biomech::kinematics::Skeleton::new(model).map_err(|e| e.to_string())?;
    let mut coordinates = Vec::new();
    for b in skeleton.bodies() {
        match b.joint.motion {
            JointMotion::Hinge { .. } => {
                coordinates.push(skeleton.coordinate_names()[b.joint.coordinates.start].clone())
            }
            JointMotion::Weld => {}
            JointMotion::Spherical { .. } => {
                return Err(format!(
                    "joint `{}`: inverse dynamics reports hinge moments only (spherical joint)",
                    b.joint.name
                ))
            }
            _ => {
                return Err(format!(
                    "joint `{}`: {:?} joints are not yet supported by solve",
                    b.joint.name,
                    b.joint.motion.kind()
                ))
            }
        }
    }
    let prepared = prepare(model, motion, &options).map_err(|e| e.to_string())?;
    let dims = prepared.dims;
    let (m, nr, na) = (dims.equations, dims.reactions, dims.bundles);
    let muscles = na - prepared.reserve_columns;
    let nt = coordinates.len();
    if nr + nt != m {
        return Err(format!(
            "the equations ({m}) do not match the reactions and hinge moments ({nr} + {nt})"
        ));
    }
    let mut moments = Vec::with_capacity(prepared.frames.len());
    for (t, f) in prepared.frames.iter().enumerate() {
        let n = nr + na;
        let mut a = DMatrix::<f64>::zeros(m, m);
        for r in 0..m {
            for c in 0..nr {
                a[(r, c)] = f.eom_mat[r * n + c];
            }
            // the positive column of each reserve pair
            for j in 0..nt {
                a[(r, nr + j)] = f.eom_mat[r * n + nr + muscles + 2 * j];
            }
        }
        let b = DVector::from_column_slice(&f.eom_rhs);
        let x = a
            .lu()
            .solve(&b)
            .ok_or_else(|| format!("frame {t} (t = {} s): singular equations", prepared.time[t]))?;
        moments.push((0..nt).map(|j| x[nr + j]).collect());
    }
    Ok(JointMoments {
        coordinates,
        time: prepared.time,
        moments,
    })
}

impl JointMoments {
    /// The moments as a table with OpenSim's column names
    /// (`<coordinate>_moment`).
    pub fn table(&self) -> crate::formats::output::Table {
        crate::formats::output::Table {
            name: "Inverse Dynamics".into(),
            labels: self
                .coordinates
                .iter()
                .map(|c| format!("{c}_moment"))
                .collect(),
            time: self.time.clone(),
            rows: self.moments.clone(),
        }
    }
}

/// `wmido inverse-dynamics`: reads the model (`None`: the embedded default)
/// and motion as [`crate::pipeline::input::load`] does, computes the joint moments
/// and writes `inverse_dynamics.sto` and `.csv` into `out` (each complete
/// or not at all).
///
/// # Errors
/// A one-line message naming the file or frame and the problem.
pub fn run(
    model: Option<&std::path::Path>,
    motion: Option<&std::path::Path>,
    preprocessing: &PrepareOptions,
    out: &std::path::Path,
) -> Result<JointMoments, String> {
    let input = crate::pipeline::input::load(model, motion)?;
    let id = joint_moments(&input.model, &input.motion, preprocessing)
        .map_err(|e| format!("{}: {e}", input.model_name))?;
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let table = id.table();
    crate::formats::output::write_atomic(&out.join("inverse_dynamics.sto"), &table.to_sto())?;
    crate::formats::output::write_atomic(&out.join("inverse_dynamics.csv"), &table.to_csv())?;
    Ok(id)
}
