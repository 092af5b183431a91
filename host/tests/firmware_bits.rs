//! The firmware's frames and the host side of its bit-identity check
//! (issue #9): `tests/firmware/src/frames.rs` is what
//! `wmido::export::export_frames_rust` writes for models/arm2d, byte for
//! byte (`WMIDO_REGENERATE=1` rewrites it), and the native WMIDO run of the
//! same frames gives one stable hash, printed as `host hash 0x…` for
//! `tests/firmware/run.sh` to compare with the firmware's on QEMU.

use std::path::PathBuf;

use wmido::export::{export_frames_rust, fnv1a_f64, march_bits, FNV_OFFSET};
use wmido::prepare::Prepared;
use wmido::solve::prepare_default;

/// The frames the firmware runs: the first 60 of arm2d's default motion.
const FIRST: usize = 0;
const COUNT: usize = 60;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn arm2d() -> Prepared {
    prepare_default(Some(&root().join("models/arm2d"))).expect("arm2d prepares")
}

#[test]
fn frames_rs_is_up_to_date() {
    let text = export_frames_rust(&arm2d(), FIRST, COUNT);
    let path = root().join("tests/firmware/src/frames.rs");
    if std::env::var_os("WMIDO_REGENERATE").is_some_and(|v| v == "1") {
        std::fs::write(&path, &text).expect("write frames.rs");
        println!("wrote {}", path.display());
        return;
    }
    let on_disk = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        on_disk == text,
        "{} is stale: regenerate with `WMIDO_REGENERATE=1 cargo test -p wmido --test firmware_bits`",
        path.display()
    );
}

#[test]
fn fnv1a_matches_reference_values() {
    // FNV-1a 64 of no bytes is the offset basis; of the eight bytes of
    // 0.0 (all zero) and of 1.0 (0x3ff0000000000000, little-endian).
    assert_eq!(fnv1a_f64(FNV_OFFSET, &[]), 0xcbf2_9ce4_8422_2325);
    let bytes = |b: [u8; 8]| {
        let mut h = FNV_OFFSET;
        for x in b {
            h = (h ^ u64::from(x)).wrapping_mul(0x100_0000_01b3);
        }
        h
    };
    assert_eq!(fnv1a_f64(FNV_OFFSET, &[0.0]), bytes([0; 8]));
    assert_eq!(
        fnv1a_f64(FNV_OFFSET, &[1.0]),
        bytes(1.0f64.to_bits().to_le_bytes())
    );
    assert_ne!(
        fnv1a_f64(FNV_OFFSET, &[0.0]),
        fnv1a_f64(FNV_OFFSET, &[-0.0])
    );
}

#[test]
fn host_hash_is_stable() {
    let prepared = arm2d();
    let a = march_bits(&prepared, FIRST, COUNT).expect("march");
    let b = march_bits(&prepared, FIRST, COUNT).expect("march");
    assert_eq!(a, b, "two native runs differ");
    assert_eq!(a.frames, COUNT);
    assert!(a.all_solved(), "a window did not solve: {:?}", a.windows);
    for w in &a.windows {
        println!(
            "host window {} {:?} {} iterations",
            w.index, w.status, w.iterations
        );
    }
    println!(
        "host: {} windows solved, {} frames",
        a.windows.len(),
        a.frames
    );
    println!("host hash 0x{:016x}", a.hash);
}
