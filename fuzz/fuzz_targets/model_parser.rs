//! Arbitrary bytes as a model file: the parser, and for a model it accepts
//! the skeleton, the assembler and one frame at the zero pose (without and
//! with reserve actuators), must return errors, never panic; a parse error
//! names the file, a line and a field.
#![no_main]

use libfuzzer_sys::fuzz_target;
use wmido::biomech::assembly::Assembler;
use wmido::biomech::kinematics::Skeleton;
use wmido::formats::file_error::FileError;
use wmido::formats::model::parse_model;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let model = match parse_model(&text, "fuzz.toml") {
        Ok(model) => model,
        Err(e) => return check_error(&e, &text),
    };
    let _ = Skeleton::new(&model);
    let Ok(asm) = Assembler::new(&model, Default::default()) else {
        return;
    };
    let nq = asm.skeleton().n_q();
    let zeros = vec![0.0; nq];
    let _ = asm.frame(&zeros, &zeros, &zeros);
    // and with reserve actuators (20 N·m, as in the tests)
    let _ = asm.with_reserves(20.0).frame(&zeros, &zeros, &zeros);
});

/// An error names the file, a line of it (or 0) and a field, and says what is
/// wrong.
fn check_error(e: &FileError, text: &str) {
    assert_eq!(e.file, "fuzz.toml", "{e:?}");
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
