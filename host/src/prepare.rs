//! Preprocessing: a model file and a motion become the per-frame equations
//! the core solves (design §6): coordinates by name → smoothing and
//! derivatives → kinematics → paths → Hill factors → Newton–Euler rows.

use std::fmt;

use wmido_core::{
    Criterion, Frame, GhModel, Glenoid, Marcher, Method, Model, MuscleDims, Settings,
};

use crate::assembly::{AssembledFrame, Assembler, AssemblyError, ForceModel};
use crate::hill::Curves;
use crate::kinematics::KinematicsError;
use crate::model::{CriterionKind, ModelFile};
use crate::motion::Motion;
use crate::smoothing::{smooth_and_differentiate_with, Derivatives, SmoothingError};

/// How to preprocess.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PrepareOptions {
    /// Low-pass cut-off of the coordinates before differentiation, Hz
    /// (`None`: differentiate the raw coordinates). Default 6 Hz, as in
    /// OpenSim's arm26 setup.
    pub cutoff_hz: Option<f64>,
    /// Hill curves. Default De Groote 2016.
    pub curves: Curves,
    /// Reserve actuators of this strength (N·m at full activation), one
    /// per rotational degree of freedom of each joint (see
    /// [`Assembler::with_reserves`]). Default none.
    pub reserves: Option<f64>,
    /// How bundle forces follow from activations (default Hill with the
    /// passive force; OpenSim's ideal or physiological SO models).
    pub force_model: ForceModel,
    /// How speeds and accelerations are taken (default finite differences;
    /// OpenSim's quintic splines).
    pub derivatives: Derivatives,
}

impl Default for PrepareOptions {
    fn default() -> Self {
        PrepareOptions {
            cutoff_hz: Some(6.0),
            curves: Curves::DeGroote2016,
            reserves: None,
            force_model: ForceModel::Hill,
            derivatives: Derivatives::Differences,
        }
    }
}

/// Why a recording could not be prepared.
#[derive(Debug)]
pub enum PrepareError {
    /// The model's joint tree.
    Kinematics(KinematicsError),
    /// A coordinate of the model is not a column of the motion.
    MissingCoordinate {
        /// Its name.
        name: String,
    },
    /// Smoothing or differentiation of a coordinate.
    Smoothing {
        /// The coordinate.
        name: String,
        /// Why.
        error: SmoothingError,
    },
    /// Assembling a frame.
    Assembly {
        /// The frame's index.
        frame: usize,
        /// Its time, s.
        time: f64,
        /// Why.
        error: AssemblyError,
    },
}

impl fmt::Display for PrepareError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PrepareError::Kinematics(e) => write!(f, "model: {e}"),
            PrepareError::MissingCoordinate { name } => {
                write!(f, "motion: no column for coordinate `{name}`")
            }
            PrepareError::Smoothing { name, error } => {
                write!(f, "motion: coordinate `{name}`: {error:?}")
            }
            PrepareError::Assembly { frame, time, error } => {
                write!(f, "frame {frame} (t = {time} s): {error}")
            }
        }
    }
}

impl std::error::Error for PrepareError {}

/// A prepared recording: the core model's constants and every frame.
pub struct Prepared {
    /// Problem sizes.
    pub dims: MuscleDims,
    /// Bundle names in column order.
    pub bundle_names: Vec<String>,
    /// m³.
    pub volume: Vec<f64>,
    /// m².
    pub pcsa: Vec<f64>,
    /// Σ a² weights (1).
    pub weight: Vec<f64>,
    /// Contact forces that must be `>= 0`.
    pub nonnegative: Vec<usize>,
    /// GH stability, when the model has a glenoid.
    pub gh: Option<GhModel>,
    /// The model's default criterion (Σ a² when it names none).
    pub criterion: Criterion,
    /// Frame times, s.
    pub time: Vec<f64>,
    /// The assembled frames.
    pub frames: Vec<AssembledFrame>,
    /// The last bundle columns that are reserve actuators (0 without).
    pub reserve_columns: usize,
}

impl Prepared {
    /// The core's view of the model constants.
    pub fn model(&self) -> Model<'_> {
        Model {
            dims: self.dims,
            volume: &self.volume,
            pcsa: &self.pcsa,
            weight: &self.weight,
            nonnegative: &self.nonnegative,
            gh: self.gh,
        }
    }

    /// A zeroed workspace for a marcher of this recording's shape with
    /// window capacity `method.window` (`Marcher::workspace_len` f64s).
    pub fn workspace(&self, method: &Method) -> Vec<f64> {
        vec![0.0; Marcher::workspace_len(&self.dims, self.gh.is_some(), method.window)]
    }

    /// A marcher over this recording (default settings, capacity
    /// `method.window`) in `ws`, from [`Prepared::workspace`].
    ///
    /// # Errors
    /// The core's message when it rejects the model, criterion, method or
    /// workspace.
    pub fn marcher<'m, 'w>(
        &'m self,
        criterion: Criterion,
        method: Method,
        ws: &'w mut [f64],
    ) -> Result<Marcher<'m, 'w>, String> {
        Marcher::new(
            self.model(),
            criterion,
            method,
            Settings::default(),
            method.window,
            ws,
        )
        .map_err(|e| e.to_string())
    }

    /// The core's view of frame `i`.
    pub fn frame(&self, i: usize) -> Frame<'_> {
        let f = &self.frames[i];
        Frame {
            time: self.time[i],
            eom_mat: &f.eom_mat,
            eom_rhs: &f.eom_rhs,
            active_force: &f.active_force,
            passive_force: &f.passive_force,
            glenoid: f.glenoid.unwrap_or(Glenoid {
                normal: [1.0, 0.0, 0.0],
                directions: [[0.0; 3]; 4],
            }),
        }
    }
}

/// Prepares every frame of `motion` for `model`.
///
/// # Errors
/// [`PrepareError`] naming the coordinate, or the frame and what failed.
pub fn prepare(
    model: &ModelFile,
    motion: &Motion,
    options: &PrepareOptions,
) -> Result<Prepared, PrepareError> {
    let mut asm = Assembler::new(model, options.curves)
        .map_err(PrepareError::Kinematics)?
        .with_force_model(options.force_model);
    if let Some(strength) = options.reserves {
        asm = asm.with_reserves(strength);
    }
    let mut motion = motion.clone();
    motion.to_radians();
    let names = asm.skeleton().coordinate_names().to_vec();
    let mut smoothed = Vec::with_capacity(names.len());
    for name in &names {
        let x = motion
            .column(name)
            .ok_or_else(|| PrepareError::MissingCoordinate { name: name.clone() })?;
        let s =
            smooth_and_differentiate_with(&motion.time, x, options.cutoff_hz, options.derivatives)
                .map_err(|error| PrepareError::Smoothing {
                    name: name.clone(),
                    error,
                })?;
        smoothed.push(s);
    }
    let nq = names.len();
    let mut frames = Vec::with_capacity(motion.frames());
    let (mut q, mut qd, mut qdd) = (vec![0.0; nq], vec![0.0; nq], vec![0.0; nq]);
    for t in 0..motion.frames() {
        for i in 0..nq {
            q[i] = smoothed[i].0[t];
            qd[i] = smoothed[i].1[t];
            qdd[i] = smoothed[i].2[t];
        }
        let f = asm
            .frame(&q, &qd, &qdd)
            .map_err(|error| PrepareError::Assembly {
                frame: t,
                time: motion.time[t],
                error,
            })?;
        frames.push(f);
    }
    let bundles = asm.bundles();
    let criterion = match &model.criterion {
        None => Criterion::SumSquares,
        Some(c) => match c.kind {
            CriterionKind::J1 => Criterion::J1 {
                c1: c.c1.as_ref().map_or(0.0, |v| v.value()),
                c2: c.c2.as_ref().map_or(0.0, |v| v.value()),
                c3: c.c3.as_ref().map_or(0.0, |v| v.value()),
            },
            CriterionKind::J2 => Criterion::J2,
            CriterionKind::Sumsq => Criterion::SumSquares,
        },
    };
    Ok(Prepared {
        dims: asm.dims(),
        bundle_names: bundles.iter().map(|b| b.0.clone()).collect(),
        volume: bundles.iter().map(|b| b.1).collect(),
        pcsa: bundles.iter().map(|b| b.2).collect(),
        weight: (0..bundles.len())
            .map(|b| {
                if b + asm.reserve_columns() >= bundles.len() {
                    crate::assembly::RESERVE_WEIGHT
                } else {
                    1.0
                }
            })
            .collect(),
        nonnegative: asm.nonnegative(),
        gh: asm.gh_model(),
        criterion,
        time: motion.time.clone(),
        frames,
        reserve_columns: asm.reserve_columns(),
    })
}
