//! The firmware's frames and the host side of its bit-identity check
//! (issue #9): `tests/firmware/src/frames.rs` (models/arm2d, 60 frames,
//! k = 10) and `tests/firmware/src/frames_upper_limb.rs` (the default
//! upper-limb model, 15 frames, k = 10: the paper's window, whose workspace
//! fits the boards' 4 MiB of RAM; its size: README, "Running on a
//! microcontroller") are what
//! `wmido::pipeline::export::export_frames_rust` writes, byte for byte
//! (`WMIDO_REGENERATE=1` rewrites them), and the native WMIDO run of the
//! same frames gives one stable hash each, printed as `host hash <set>
//! 0x…` for `tests/firmware/run.sh` to compare with the firmware's on QEMU
//! (and `upper-limb-so`: SO over the upper-limb frames, the firmware's
//! `--features so` build in 512 KiB of RAM).

use std::path::PathBuf;

use wmido::pipeline::export::{
    export_frames_rust, fnv1a_f64, march_bits, march_bits_with, FNV_OFFSET,
};
use wmido::pipeline::input::prepare_default;
use wmido::pipeline::prepare::Prepared;

/// A frame set the firmware runs.
struct Set {
    /// Name in `run.sh`'s `host hash <name>` line.
    name: &'static str,
    /// Model folder (`None`: the embedded default).
    model: Option<&'static str>,
    /// The generated file under tests/firmware/src.
    file: &'static str,
    first: usize,
    count: usize,
    window: usize,
}

const SETS: [Set; 2] = [
    Set {
        name: "arm2d",
        model: Some("models/arm2d"),
        file: "frames.rs",
        first: 0,
        count: 60,
        window: 10,
    },
    // 190 frames in: the arm at about 85° of elevation, GH stability active
    Set {
        name: "upper-limb",
        model: None,
        file: "frames_upper_limb.rs",
        first: 190,
        count: 15,
        window: 10,
    },
];

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn prepared(set: &Set) -> Prepared {
    let dir = set.model.map(|m| root().join(m));
    prepare_default(dir.as_deref()).expect("the model prepares")
}

#[test]
fn frames_files_are_up_to_date() {
    for set in &SETS {
        let text = export_frames_rust(&prepared(set), set.first, set.count, set.window);
        let path = root().join("tests/firmware/src").join(set.file);
        if std::env::var_os("WMIDO_REGENERATE").is_some_and(|v| v == "1") {
            std::fs::write(&path, &text).expect("write the frames file");
            println!("wrote {}", path.display());
            continue;
        }
        let on_disk = std::fs::read_to_string(&path).unwrap_or_default();
        assert!(
            on_disk == text,
            "{} is stale: regenerate with `WMIDO_REGENERATE=1 cargo test -p wmido --test firmware_bits`",
            path.display()
        );
    }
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
fn host_hashes_are_stable() {
    for set in &SETS {
        let p = prepared(set);
        let a = march_bits(&p, set.first, set.count, set.window).expect("march");
        let b = march_bits(&p, set.first, set.count, set.window).expect("march");
        assert_eq!(a, b, "{}: two native runs differ", set.name);
        assert_eq!(a.frames, set.count);
        assert!(
            a.all_solved(),
            "{}: a window did not solve: {:?}",
            set.name,
            a.windows
        );
        for w in &a.windows {
            println!(
                "host {} window {} {:?} {} iterations",
                set.name, w.index, w.status, w.iterations
            );
        }
        println!(
            "host {}: {} windows solved, {} frames",
            set.name,
            a.windows.len(),
            a.frames
        );
        println!("host hash {} 0x{:016x}", set.name, a.hash);
    }
    // the firmware's `--features so` build: SO over the upper-limb frames,
    // in 512 KiB of RAM
    // (cold, and with `--features warm` the warm start)
    let set = &SETS[1];
    let p = prepared(set);
    let so = wmido_core::Method::so();
    for (name, warm_start) in [("upper-limb-so", false), ("upper-limb-so-warm", true)] {
        let settings = wmido_core::Settings {
            warm_start,
            ..Default::default()
        };
        let a = march_bits_with(&p, so, settings, set.first, set.count).expect("march");
        let b = march_bits_with(&p, so, settings, set.first, set.count).expect("march");
        assert_eq!(a, b, "{name}: two native runs differ");
        assert_eq!((a.frames, a.windows.len()), (set.count, set.count));
        assert!(a.all_solved(), "{name}: {:?}", a.windows);
        let iterations: usize = a.windows.iter().map(|w| w.iterations).sum();
        println!(
            "host {name}: {iterations} iterations over {} frames",
            a.frames
        );
        println!("host hash {name} 0x{:016x}", a.hash);
    }
}
