//! Issue #18: EID with activation dynamics keeps its Riccati factors and
//! its window's data in a temporary file (`--store disk`, the default):
//! the same files as with them in memory, byte for byte, and a peak heap
//! smaller by what the file holds. A global allocator tracks the peak of
//! live heap bytes (this binary holds this one test, so nothing else runs
//! beside it).

use std::path::{Path, PathBuf};

use common::files;
use common::peak::{peak_of, Peak};
use wmido::pipeline::solve::{run, MethodKind, SolveOptions, StoreKind};
use wmido_core::{ActivationDynamics, Marcher, Method, MuscleDims};

mod common;

#[global_allocator]
static GLOBAL: Peak = Peak;

fn arm2d() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/arm2d")
}

/// Runs EID_ac on arm2d with the store `kind`; its peak heap, bytes.
fn eid_peak(out: &Path, kind: StoreKind) -> usize {
    let opts = SolveOptions {
        model: Some(arm2d()),
        method: MethodKind::Eid,
        quiet: true,
        plots: false,
        store: kind,
        ..SolveOptions::new(out.to_path_buf())
    };
    peak_of(|| {
        let s = run(&opts).unwrap();
        assert_eq!((s.windows, s.infeasible_frames), (1, 0));
    })
}

#[test]
fn eid_on_disk_writes_the_same_files_in_less_memory() {
    let base = std::env::temp_dir().join(format!("wmido-eid-store-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&base);
    let (disk, memory) = (base.join("disk"), base.join("memory"));
    let on_disk = eid_peak(&disk, StoreKind::Disk);
    let in_memory = eid_peak(&memory, StoreKind::Memory);
    let (a, b) = (files(&disk), files(&memory));
    assert_eq!(a.len(), b.len());
    for ((na, fa), (nb, fb)) in a.iter().zip(&b) {
        assert_eq!(na, nb);
        assert!(fa == fb, "{na} differs");
    }
    // what the file held instead of the heap, from the core's sizes
    let frames = files(&disk)
        .iter()
        .find(|(n, _)| n == "activations.csv")
        .map(|(_, f)| f.iter().filter(|c| **c == b'\n').count() - 1)
        .unwrap();
    // arm2d's shape (as in benches/examples/workspace_sizes.rs)
    let dims = MuscleDims {
        reactions: 10,
        bundles: 8,
        equations: 12,
        nonnegative: 0,
    };
    let method = Method::eid(frames, Some(ActivationDynamics::default()));
    let sizes = Marcher::stored_sizes(&dims, false, &method, frames);
    let full = Marcher::workspace_len(&dims, false, &method, frames);
    let saved = 8 * (full - sizes.workspace);
    println!(
        "{frames} frames: peak heap {} KiB on disk, {} KiB in memory; the workspace {} KiB smaller, the store {} KiB",
        on_disk / 1024,
        in_memory / 1024,
        saved / 1024,
        8 * sizes.store / 1024
    );
    assert!(saved > 8 * sizes.store / 2);
    assert!(
        on_disk + saved <= in_memory + 64 * 1024,
        "the heap fell by {} KiB, not {} KiB",
        (in_memory - on_disk) / 1024,
        saved / 1024
    );
    let _ = std::fs::remove_dir_all(&base);
}
