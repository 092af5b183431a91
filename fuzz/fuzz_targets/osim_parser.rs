//! Arbitrary bytes as an OpenSim `.osim` file: the reader, and for a model
//! it accepts the conversion to a wmido model, the skeleton, the assembler
//! and one frame at the zero pose, must return errors, never panic; an
//! error names the file, a line and a field. Seed it with real models
//! (`cargo fuzz run osim_parser corpus/osim_parser ../../shared/opensim/arm26`).
#![no_main]

use libfuzzer_sys::fuzz_target;
use wmido::biomech::assembly::Assembler;
use wmido::biomech::kinematics::Skeleton;
use wmido::formats::file_error::FileError;
use wmido::formats::osim::{parse_osim, to_model_file};

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let osim = match parse_osim(&text, "fuzz.osim") {
        Ok(o) => o,
        Err(e) => return check_error(&e, &text),
    };
    let model = match to_model_file(&osim, "fuzz.osim") {
        Ok(m) => m,
        Err(e) => return check_error(&e, &text),
    };
    let _ = Skeleton::new(&model);
    let Ok(asm) = Assembler::new(&model, Default::default()) else {
        return;
    };
    let nq = asm.skeleton().n_q();
    let zeros = vec![0.0; nq];
    let _ = asm.frame(&zeros, &zeros, &zeros);
});

/// An error names the file, a line of it (or 0) and a field, and says what is
/// wrong.
fn check_error(e: &FileError, text: &str) {
    assert_eq!(e.file, "fuzz.osim", "{e:?}");
    assert!(!e.field.is_empty(), "error without a field: {e:?}");
    assert!(!e.message.is_empty(), "error without a message: {e:?}");
    let lines = text.split('\n').count();
    assert!(
        e.line <= lines,
        "line {} of a {lines}-line file: {e:?}",
        e.line
    );
    let _ = e.to_string();
}
