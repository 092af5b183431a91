//! Muscle analysis: every muscle's muscle–tendon length and its moment arm
//! about every coordinate along a motion, as OpenSim's `MuscleAnalysis`
//! writes them (its `Length` and `MomentArm_<coordinate>` tables; the
//! fibre, tendon and force tables need a muscle state and are not
//! written).
//!
//! The moment arm of a path about coordinate `q_j` is `−∂l/∂q_j`, the
//! generalized force of a unit tension: `Σ_k d_k · ∂x_k/∂q_j` over the
//! path's force points `x_k` (each on its body, `d_k` the unit direction
//! of the tension on it), with `∂x_k/∂q_j` the point's velocity at
//! `q̇ = e_j`. It is what the equations of motion use, and OpenSim's
//! `computeMomentArm` is the same quantity.

use std::path::Path;

use crate::biomech::assembly::Assembler;
use crate::formats::output::TableWriter;
use crate::pipeline::prepare::PrepareOptions;

/// The lengths (m) and moment arms (m, or dimensionless about a
/// translational coordinate) of every bundle of `asm` at coordinates `q`:
/// `lengths[b]`, `arms[b * n_q + j]` about coordinate `j` in the
/// skeleton's order. The caller owns both (lengths of `n_bundles` and
/// `n_bundles · n_q`).
///
/// # Errors
/// A one-line message: the kinematics or a path failed.
pub fn lengths_and_moment_arms(
    asm: &Assembler,
    q: &[f64],
    lengths: &mut [f64],
    arms: &mut [f64],
) -> Result<(), String> {
    let sk = asm.skeleton();
    let n_q = sk.n_q();
    let zero = vec![0.0; n_q];
    let states = sk.state(q, &zero, &zero).map_err(|e| e.to_string())?;
    // the point velocities at q̇ = e_j: ∂x/∂q_j
    let mut unit = zero.clone();
    let mut partial = Vec::with_capacity(n_q);
    for j in 0..n_q {
        unit[j] = 1.0;
        partial.push(sk.state(q, &unit, &zero).map_err(|e| e.to_string())?);
        unit[j] = 0.0;
    }
    for (b, length) in lengths.iter_mut().enumerate() {
        let path = asm
            .bundle_path(&states, b)
            .map_err(|e| format!("muscle {b}: {e}"))?;
        *length = path.length;
        for (j, s) in partial.iter().enumerate() {
            arms[b * n_q + j] = path
                .forces
                .iter()
                .filter(|f| f.body != 0)
                .map(|f| {
                    let v = s[f.body - 1].velocity_of(f.point);
                    v[0] * f.direction[0] + v[1] * f.direction[1] + v[2] * f.direction[2]
                })
                .sum();
        }
    }
    Ok(())
}

/// What [`run`] wrote: the coordinates and muscles, and the frames.
#[derive(Clone, Debug, PartialEq)]
pub struct Written {
    /// The coordinates, one `MomentArm` table each, in the skeleton's order.
    pub coordinates: Vec<String>,
    /// The muscles, the columns of every table.
    pub muscles: Vec<String>,
    /// Frames analysed.
    pub frames: usize,
    /// The file names written (`.sto` and `.csv` of each table), in order.
    pub files: Vec<String>,
}

/// `wmido muscle-analysis`: reads the model (`None`: the embedded default)
/// and motion as [`crate::pipeline::input::load`] does, smooths the
/// coordinates as `preprocessing` says (its cut-off; derivatives are not
/// needed), and streams `MuscleAnalysis_Length.{sto,csv}` and
/// `MuscleAnalysis_MomentArm_<coordinate>.{sto,csv}` into `out`, columns
/// `time` and the muscles, in memory that does not grow with the
/// recording; each file is complete or not there.
///
/// # Errors
/// A one-line message naming the file or frame and the problem.
pub fn run(
    model: Option<&Path>,
    motion: Option<&Path>,
    preprocessing: &PrepareOptions,
    out: &Path,
) -> Result<Written, String> {
    let located = crate::pipeline::input::locate(model, motion)?;
    let options = PrepareOptions {
        reserves: None,
        ..*preprocessing
    };
    let (_, mut stream) = crate::pipeline::input::frame_stream(&located, &options)?;
    let asm = stream.assembler();
    let coordinates = asm.skeleton().coordinate_names().to_vec();
    let muscles: Vec<String> = asm.bundles().into_iter().map(|(n, _, _)| n).collect();
    let (n_q, n_m) = (coordinates.len(), muscles.len());
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let names: Vec<String> = std::iter::once("MuscleAnalysis_Length".to_string())
        .chain(
            coordinates
                .iter()
                .map(|c| format!("MuscleAnalysis_MomentArm_{c}")),
        )
        .collect();
    let mut tables = names
        .iter()
        .map(|n| TableWriter::create(out, n, muscles.clone(), stream.len()))
        .collect::<Result<Vec<_>, _>>()?;
    let (mut lengths, mut arms) = (vec![0.0; n_m], vec![0.0; n_m * n_q]);
    let mut row = vec![0.0; n_m];
    let mut frames = 0;
    while let Some(t) = stream
        .next_coordinates()
        .map_err(|e| format!("{}: {e}", located.motion_name))?
    {
        let q = stream.coordinates().0.to_vec();
        lengths_and_moment_arms(stream.assembler(), &q, &mut lengths, &mut arms)
            .map_err(|e| format!("frame {frames} (t = {t} s): {e}"))?;
        tables[0].push(t, &lengths)?;
        for (j, table) in tables.iter_mut().skip(1).enumerate() {
            for (b, x) in row.iter_mut().enumerate() {
                *x = arms[b * n_q + j];
            }
            table.push(t, &row)?;
        }
        frames += 1;
    }
    for t in tables {
        t.commit()?;
    }
    Ok(Written {
        coordinates,
        muscles,
        frames,
        files: names
            .iter()
            .flat_map(|n| [format!("{n}.sto"), format!("{n}.csv")])
            .collect(),
    })
}
