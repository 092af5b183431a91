//! Issue #18: EID with activation dynamics keeps its Riccati factors and
//! its window's data in a temporary file (`--store disk`, the default):
//! the same files as with them in memory, byte for byte, and a peak heap
//! smaller by what the file holds. A global allocator tracks the peak of
//! live heap bytes (this binary holds this one test, so nothing else runs
//! beside it).

use std::alloc::{GlobalAlloc, Layout, System};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use wmido::pipeline::solve::{run, MethodKind, SolveOptions, StoreKind};
use wmido_core::{ActivationDynamics, Marcher, Method, MuscleDims};

/// Forwards to the system allocator and keeps the live and the peak byte
/// counts.
struct Peak;

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

fn grew(by: usize) {
    let live = LIVE.fetch_add(by, Ordering::Relaxed) + by;
    PEAK.fetch_max(live, Ordering::Relaxed);
}

// SAFETY: every call goes to the system allocator unchanged; the counters
// are updated on the side.
unsafe impl GlobalAlloc for Peak {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        grew(layout.size());
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if new_size >= layout.size() {
            grew(new_size - layout.size());
        } else {
            LIVE.fetch_sub(layout.size() - new_size, Ordering::Relaxed);
        }
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Peak = Peak;

fn arm2d() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/arm2d")
}

/// The files of a folder, sorted; summary.json without its wall-time lines.
fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let p = e.unwrap().path();
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            let mut bytes = std::fs::read(&p).unwrap();
            if name == "summary.json" {
                let text = String::from_utf8(bytes).unwrap();
                bytes = text
                    .lines()
                    .filter(|l| !l.contains("wall_seconds") && !l.contains("realtime_factor"))
                    .collect::<Vec<_>>()
                    .join("\n")
                    .into_bytes();
            }
            (name, bytes)
        })
        .collect();
    v.sort();
    v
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
    let start = LIVE.load(Ordering::Relaxed);
    PEAK.store(start, Ordering::Relaxed);
    let s = run(&opts).unwrap();
    assert_eq!((s.windows, s.infeasible_frames), (1, 0));
    PEAK.load(Ordering::Relaxed) - start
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
