//! The muscle-force distribution problem: what the core needs to know about
//! the model (once) and about each frame of a recording.
//!
//! Unknowns of a frame: `x = [λ; a]`, `nr` joint-reaction components
//! (Lagrange multipliers of the kinematic joints, N or N·m) then `na`
//! muscle-bundle activations (dimensionless, in `[0, 1]`).

use crate::qp::Error;

/// Sizes of the muscle problem, fixed per model.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct MuscleDims {
    /// Joint-reaction components `nr`.
    pub reactions: usize,
    /// Muscle bundles `na`.
    pub bundles: usize,
    /// Rows of the equations of motion `m` (6 per moving body in 3D); the
    /// reaction columns must have full column rank (`nr <= m`).
    pub equations: usize,
    /// Reaction components bounded below (`Model::nonnegative`, the
    /// contact normal forces); the others are free. The workspace is sized
    /// for this many bound rows of the reactions.
    pub nonnegative: usize,
}

impl MuscleDims {
    /// Variables per frame, `nr + na`.
    pub const fn n(&self) -> usize {
        self.reactions + self.bundles
    }
}

/// The glenohumeral stability model: which reaction components are the GH
/// joint force and how far it may lean. With `f = λ[index]` expressed in the
/// frame's glenoid axes, the rows are `τ_dᵀ f <= threshold_d · nᵀ f` for the
/// four directions and `nᵀ f >= 0` (compression).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct GhModel {
    /// Indices of the three GH force components in `λ`: the force the
    /// scapula exerts on the humerus, N.
    pub index: [usize; 3],
    /// Largest shear/compression ratio (tan of the lean angle) towards the
    /// anterior, posterior, superior and inferior rim; `f64::INFINITY` for
    /// no limit.
    pub threshold: [f64; 4],
}

/// Everything about the model that does not change between frames.
/// Slices are per bundle (`na`).
#[derive(Clone, Copy, Debug)]
pub struct Model<'a> {
    /// Problem sizes.
    pub dims: MuscleDims,
    /// Muscle volume, m³.
    pub volume: &'a [f64],
    /// Physiological cross-sectional area, m².
    pub pcsa: &'a [f64],
    /// Weights of the sum-of-squares criterion (1 for OpenSim's plain `Σ a²`).
    pub weight: &'a [f64],
    /// Reaction components that must be `>= 0` (scapulothoracic contact
    /// normal forces), indices into `λ`.
    pub nonnegative: &'a [usize],
    /// The glenohumeral stability rows, if any.
    pub gh: Option<GhModel>,
}

impl Model<'_> {
    /// Checks lengths, indices and values.
    ///
    /// # Errors
    /// [`Error::DataLength`] or [`Error::InvalidModel`] naming the field.
    pub fn check(&self) -> Result<(), Error> {
        let d = self.dims;
        if d.bundles == 0 || d.reactions > d.equations {
            return Err(Error::InvalidModel { field: "dims" });
        }
        for (field, s) in [
            ("volume", self.volume),
            ("pcsa", self.pcsa),
            ("weight", self.weight),
        ] {
            if s.len() != d.bundles {
                return Err(Error::DataLength { field });
            }
        }
        if !self
            .volume
            .iter()
            .chain(self.pcsa)
            .all(|v| v.is_finite() && *v > 0.0)
        {
            return Err(Error::InvalidModel {
                field: "volume/pcsa",
            });
        }
        if !self.weight.iter().all(|v| v.is_finite() && *v >= 0.0) {
            return Err(Error::InvalidModel { field: "weight" });
        }
        if self.nonnegative.len() != d.nonnegative
            || self.nonnegative.iter().any(|i| *i >= d.reactions)
        {
            return Err(Error::InvalidModel {
                field: "nonnegative",
            });
        }
        if let Some(gh) = self.gh {
            if gh.index.iter().any(|i| *i >= d.reactions) {
                return Err(Error::InvalidModel { field: "gh.index" });
            }
            if gh.threshold.iter().any(|t| t.is_nan() || *t < 0.0) {
                return Err(Error::InvalidModel {
                    field: "gh.threshold",
                });
            }
        }
        Ok(())
    }
}

/// The glenoid axes of one frame, unit vectors in the coordinates of the GH
/// force components: `normal` from the glenoid centre to the humeral-head
/// centre, `directions` towards the anterior, posterior, superior and
/// inferior rim (perpendicular to `normal`).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Glenoid {
    /// Compression axis.
    pub normal: [f64; 3],
    /// Anterior, posterior, superior, inferior.
    pub directions: [[f64; 3]; 4],
}

/// One frame of a recording, produced by the host (or read from flash).
#[derive(Clone, Copy, Debug)]
pub struct Frame<'a> {
    /// Time stamp, s; strictly increasing along a recording.
    pub time: f64,
    /// Equations of motion `A = [C_λ | C_a]`, `m × (nr + na)` row-major:
    /// column `nr + b` is the wrench bundle `b` applies per unit activation.
    pub eom_mat: &'a [f64],
    /// Right-hand side `b` (`M q̈` − gravity − passive muscle forces), `m`.
    pub eom_rhs: &'a [f64],
    /// Active force per unit activation `F0·f_L·f_V`, N, `na`.
    pub active_force: &'a [f64],
    /// Passive fibre force `F0·f_PE`, N, `na` (already in `eom_rhs`).
    pub passive_force: &'a [f64],
    /// The glenoid axes (used when the model has GH rows).
    pub glenoid: Glenoid,
}

impl Frame<'_> {
    /// Checks the slice lengths against `dims`.
    ///
    /// # Errors
    /// [`Error::DataLength`] naming the first bad slice.
    pub fn check(&self, dims: &MuscleDims) -> Result<(), Error> {
        let (m, n, na) = (dims.equations, dims.n(), dims.bundles);
        for (field, got, want) in [
            ("eom_mat", self.eom_mat.len(), m * n),
            ("eom_rhs", self.eom_rhs.len(), m),
            ("active_force", self.active_force.len(), na),
            ("passive_force", self.passive_force.len(), na),
        ] {
            if got != want {
                return Err(Error::DataLength { field });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The workspace is sized by `dims.nonnegative`: a list of another
    /// length is refused, not solved in storage sized for fewer rows.
    #[test]
    fn nonnegative_count_must_match_the_dims() {
        let model = |count: usize, list: &'static [usize]| Model {
            dims: MuscleDims {
                reactions: 2,
                bundles: 1,
                equations: 3,
                nonnegative: count,
            },
            volume: &[1e-4],
            pcsa: &[1e-3],
            weight: &[1.0],
            nonnegative: list,
            gh: None,
        };
        assert_eq!(model(1, &[1]).check(), Ok(()));
        assert_eq!(model(0, &[]).check(), Ok(()));
        let refused = Err(Error::InvalidModel {
            field: "nonnegative",
        });
        assert_eq!(model(0, &[1]).check(), refused);
        assert_eq!(model(2, &[1]).check(), refused);
        assert_eq!(model(1, &[2]).check(), refused);
    }
}
