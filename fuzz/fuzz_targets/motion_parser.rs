//! Arbitrary bytes as a motion file (OpenSim storage or CSV, chosen by the
//! content): the parser must never panic; an error names the file, a line
//! and a field; an accepted motion keeps the promises of `wmido::formats::motion`.
#![no_main]

use libfuzzer_sys::fuzz_target;
use wmido::formats::file_error::FileError;
use wmido::formats::motion::parse_motion;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let mut motion = match parse_motion(&text, "fuzz.mot") {
        Ok(motion) => motion,
        Err(e) => return check_error(&e, &text),
    };
    // what the parser promises for an accepted motion
    assert_eq!(motion.values.len(), motion.names.len());
    for col in &motion.values {
        assert_eq!(col.len(), motion.frames());
    }
    assert!(motion.time.windows(2).all(|w| w[0] < w[1]));
    assert!(motion.time.iter().all(|t| t.is_finite()));
    assert!(motion.values.iter().flatten().all(|v| v.is_finite()));
    motion.to_radians();
    assert!(motion.values.iter().flatten().all(|v| v.is_finite()));
});

/// An error names the file, a line of it (or 0) and a field, and says what is
/// wrong.
fn check_error(e: &FileError, text: &str) {
    assert_eq!(e.file, "fuzz.mot", "{e:?}");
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
