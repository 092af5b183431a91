//! A run's input: the model (a TOML file, a folder holding one, an OpenSim
//! `.osim`, or the embedded default) and its motion, read and checked.

use std::path::{Path, PathBuf};

use crate::formats::model::{read_model, ModelFile};
use crate::formats::motion::{open_motion, read_motion, Motion, MotionReader};
use crate::formats::spool::Storage;
use crate::pipeline::prepare::{prepare, FrameStream, PrepareError, PrepareOptions, Problem};

/// The model file `path` names: the file itself, or the one `.toml` in
/// the folder.
fn model_file(path: &Path) -> Result<PathBuf, String> {
    if path.is_dir() {
        let mut tomls: Vec<PathBuf> = std::fs::read_dir(path)
            .map_err(|e| format!("{}: {e}", path.display()))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .collect();
        tomls.sort();
        match tomls.len() {
            1 => Ok(tomls.remove(0)),
            0 => Err(format!("{}: no .toml model in the folder", path.display())),
            _ => Err(format!(
                "{}: more than one .toml model in the folder",
                path.display()
            )),
        }
    } else if path.exists() {
        Ok(path.to_path_buf())
    } else {
        Err(format!("{}: no such model file or folder", path.display()))
    }
}

/// A model and a motion, read.
pub struct Input {
    /// The model.
    pub model: ModelFile,
    /// The motion.
    pub motion: Motion,
    /// The model's file, for messages and the summary.
    pub model_name: String,
    /// The motion's file, for messages and the summary.
    pub motion_name: String,
}

/// A model read, and where its motion is: a file, or (`None`) the
/// embedded default, unless `text` holds it.
pub(crate) struct Located {
    pub(crate) model: ModelFile,
    pub(crate) motion: Option<PathBuf>,
    /// The motion as the text of a `.mot`/`.sto`/CSV file, named
    /// `motion_name` in messages; read instead of `motion` when given.
    pub(crate) text: Option<String>,
    pub(crate) model_name: String,
    pub(crate) motion_name: String,
}

/// Reads the model (`None`: the embedded default) and finds its motion;
/// `skeleton_only`: an `.osim` model's skeleton alone
/// ([`crate::formats::osim::read_osim_skeleton`], forces and constraints
/// other than couplers listed as ignored).
pub(crate) fn locate(
    model: Option<&Path>,
    motion: Option<&Path>,
    skeleton_only: bool,
) -> Result<Located, String> {
    let Some(model) = model else {
        let (m, _) = crate::formats::default_model::load()?;
        return Ok(Located {
            model: m,
            motion: motion.map(Path::to_path_buf),
            text: None,
            model_name: crate::formats::default_model::MODEL_NAME.to_string(),
            motion_name: match motion {
                Some(p) => p.display().to_string(),
                None => crate::formats::default_model::MOTION_NAME.to_string(),
            },
        });
    };
    let osim = model
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("osim"));
    let model_path = if osim {
        model.to_path_buf()
    } else {
        model_file(model)?
    };
    let m = if osim {
        let file = model_path.display().to_string();
        let o = if skeleton_only {
            crate::formats::osim::read_osim_skeleton(&model_path)
        } else {
            crate::formats::osim::read_osim(&model_path)
        }
        .map_err(|e| e.to_string())?;
        // what is not read, and why (each note says: no mechanical effect,
        // or not read by this command)
        let why = if skeleton_only {
            "not used by this command"
        } else {
            "no effect on inverse methods"
        };
        for note in &o.ignored {
            crate::note!("{file}: ignored ({why}): {note}");
        }
        crate::formats::osim::to_model_file(&o, &file).map_err(|e| e.to_string())?
    } else {
        read_model(&model_path).map_err(|e| e.to_string())?
    };
    let motion_path = match (motion, &m.model.default_motion) {
        (Some(p), _) => p.to_path_buf(),
        (None, Some(d)) => model_path.parent().unwrap_or(Path::new(".")).join(d),
        (None, None) => {
            return Err(format!(
                "{}: no --motion and no default_motion in the model",
                model_path.display()
            ))
        }
    };
    Ok(Located {
        model: m,
        motion_name: motion_path.display().to_string(),
        motion: Some(motion_path),
        text: None,
        model_name: model_path.display().to_string(),
    })
}

/// The located model's motion streamed into a [`FrameStream`] (spools in
/// temporary files): the rows of its text, of the motion file, or of the
/// embedded default.
///
/// # Errors
/// The motion's own error (file, line, field), or the preparation's,
/// naming the motion.
pub(crate) fn frame_stream(
    input: &Located,
    options: &PrepareOptions,
) -> Result<(Problem, FrameStream), String> {
    let streamed = match (&input.text, &input.motion) {
        (Some(text), _) => {
            let rows =
                MotionReader::from_text(text, &input.motion_name).map_err(|e| e.to_string())?;
            FrameStream::new(&input.model, rows, options, Storage::TEMP_FILE)
        }
        (None, Some(p)) => {
            let rows = open_motion(p).map_err(|e| e.to_string())?;
            FrameStream::new(&input.model, rows, options, Storage::TEMP_FILE)
        }
        (None, None) => FrameStream::new(
            &input.model,
            crate::formats::default_model::motion_reader()?,
            options,
            Storage::TEMP_FILE,
        ),
    };
    streamed.map_err(|e| prepare_message(e, &input.motion_name))
}

/// A preprocessing error as one line: the motion file's own (file, line,
/// field), or the motion's name and the problem.
pub(crate) fn prepare_message(e: PrepareError, motion_name: &str) -> String {
    match e {
        PrepareError::Motion(e) => e.to_string(),
        e @ PrepareError::MissingCoordinate { .. } if e.to_string().starts_with(motion_name) => {
            e.to_string()
        }
        e => format!("{motion_name}: {e}"),
    }
}

/// Reads a model (a file or folder; `None`: the embedded default) and a
/// motion (`None`: the model's `default_motion`, next to the model file),
/// the whole motion in memory.
///
/// # Errors
/// A one-line message naming the file and the problem.
pub fn load(model: Option<&Path>, motion: Option<&Path>) -> Result<Input, String> {
    load_with(model, motion, false)
}

/// [`load`] with an `.osim` model's skeleton alone (for inverse dynamics:
/// its muscles and other forces are not read).
///
/// # Errors
/// As [`load`].
pub fn load_skeleton(model: Option<&Path>, motion: Option<&Path>) -> Result<Input, String> {
    load_with(model, motion, true)
}

fn load_with(
    model: Option<&Path>,
    motion: Option<&Path>,
    skeleton_only: bool,
) -> Result<Input, String> {
    let l = locate(model, motion, skeleton_only)?;
    let motion = match &l.motion {
        Some(p) => read_motion(p).map_err(|e| e.to_string())?,
        None => crate::formats::default_model::load()?.1,
    };
    Ok(Input {
        model: l.model,
        motion,
        model_name: l.model_name,
        motion_name: l.motion_name,
    })
}

/// Reads a model (`None`: the embedded default) and its default motion and
/// prepares them.
///
/// # Errors
/// A one-line message naming the file and the problem.
pub fn prepare_default(model: Option<&Path>) -> Result<crate::pipeline::prepare::Prepared, String> {
    let input = load(model, None)?;
    prepare(&input.model, &input.motion, &PrepareOptions::default())
        .map_err(|e| format!("{}: {e}", input.motion_name))
}
