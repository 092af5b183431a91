//! The default model, `models/upper-limb` with its generated 701-frame
//! abduction, compiled into the binary so that `wmido solve` with no
//! arguments works from any directory.

use crate::formats::model::{parse_model, ModelFile};
use crate::formats::motion::{parse_motion, Motion, MotionReader};

/// The name errors give the embedded model file.
pub const MODEL_NAME: &str = "<embedded> models/upper-limb/model.toml";
/// The name errors give the embedded motion file.
pub const MOTION_NAME: &str = "<embedded> models/upper-limb/abduction.mot";

const MODEL_TOML: &str = include_str!("../../../models/upper-limb/model.toml");
const MOTION: &str = include_str!("../../../models/upper-limb/abduction.mot");

/// The embedded default motion, to be read row by row.
///
/// # Errors
/// Only if the file compiled in is broken, which the tests rule out.
pub fn motion_reader() -> Result<MotionReader<&'static [u8]>, String> {
    MotionReader::from_text(MOTION, MOTION_NAME).map_err(|e| e.to_string())
}

/// The embedded model and its default motion, parsed.
///
/// # Errors
/// Only if the files compiled in are broken, which the tests rule out; the
/// message names the embedded file.
pub fn load() -> Result<(ModelFile, Motion), String> {
    let model = parse_model(MODEL_TOML, MODEL_NAME).map_err(|e| e.to_string())?;
    let motion = parse_motion(MOTION, MOTION_NAME).map_err(|e| e.to_string())?;
    Ok((model, motion))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The binary carries the committed files, byte for byte.
    #[test]
    fn embedded_files_are_the_committed_ones() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/upper-limb");
        assert_eq!(
            std::fs::read_to_string(dir.join("model.toml")).unwrap(),
            MODEL_TOML
        );
        assert_eq!(
            std::fs::read_to_string(dir.join("abduction.mot")).unwrap(),
            MOTION
        );
        let (model, motion) = load().unwrap();
        assert_eq!(model.model.default_motion.as_deref(), Some("abduction.mot"));
        assert_eq!(motion.frames(), 701);
    }
}
