//! wmido-core on a Cortex-M4F / Cortex-M7 (QEMU mps2-an386 / mps2-an500):
//! WMIDO (activation dynamics on) over the frames of `frames.rs` (60 arm2d
//! frames, k = 10, l = 5) or, with `--features upper-limb`, of
//! `frames_upper_limb.rs` (15 frames of the default upper-limb model,
//! k = 10, l = 5: the paper's window, whose workspace fits the 4 MiB of
//! RAM; its size: README, "Running on a microcontroller"), one
//! semihosting line per window, then an FNV-1a 64 hash of the bits of
//! every saved frame's activations and reactions, which `run.sh` compares
//! with the host's (`host/tests/firmware_bits.rs`).
//! With `--features so`, SO (k = 1) over the upper-limb frames in 512 KiB
//! of RAM; with `--features warm` too, warm-started from each previous
//! frame.
//! Exits through semihosting: success only when every window is `Solved`.
//!
//! The target's FPU is single precision (fpv4-sp-d16), so every `f64`
//! operation is compiler-builtins' soft float: IEEE 754 correctly rounded,
//! hence the same bits as the host's SSE2 if the code path is the same.
#![no_std]
#![no_main]

// Generated (host/tests/firmware_bits.rs checks them byte for byte): not formatted.
#[cfg(not(feature = "upper-limb"))]
#[rustfmt::skip]
mod frames;
#[cfg(feature = "upper-limb")]
#[rustfmt::skip]
#[path = "frames_upper_limb.rs"]
mod frames;

use core::cell::UnsafeCell;
use core::sync::atomic::{AtomicBool, AtomicU32, Ordering};

use cortex_m::peripheral::syst::SystClkSource;
use cortex_m_rt::{entry, exception};
use cortex_m_semihosting::{debug, hprintln};
use wmido_core::{Frame, FrameResult, Marcher, Model, Settings, SolveStatus};

use frames::*;

// `--features so`: SO over the upper-limb frames (these shadow the frames
// file's WMIDO method and window)
#[cfg(feature = "so")]
const METHOD: wmido_core::Method = wmido_core::Method::so();
#[cfg(feature = "so")]
const WINDOW: usize = 1;

/// `f64`s the marcher needs (a compile-time constant).
const WS_LEN: usize = Marcher::workspace_len(&DIMS, GH.is_some(), &METHOD, WINDOW);
/// `u32`s the marcher needs (a compile-time constant).
const IDX_LEN: usize = Marcher::index_len(&DIMS, GH.is_some(), &METHOD, WINDOW);

/// The marcher's workspace, in `.bss` (zeroed by cortex-m-rt at reset, so
/// it is never built on the stack). Handed out once as `&'static mut` by
/// [`Workspace::take`]; the flag makes a second `&mut` impossible.
struct Workspace {
    taken: AtomicBool,
    data: UnsafeCell<[f64; WS_LEN]>,
    indices: UnsafeCell<[u32; IDX_LEN]>,
}

// SAFETY: the data are reached only through `take`, which returns the one
// reference at most once (an atomic swap), so sharing the static is sound.
unsafe impl Sync for Workspace {}

impl Workspace {
    #[allow(clippy::type_complexity)]
    fn take(&'static self) -> Option<(&'static mut [f64; WS_LEN], &'static mut [u32; IDX_LEN])> {
        if self.taken.swap(true, Ordering::AcqRel) {
            None
        } else {
            // SAFETY: first and only call that gets here (see above).
            Some(unsafe { (&mut *self.data.get(), &mut *self.indices.get()) })
        }
    }
}

static WORKSPACE: Workspace = Workspace {
    taken: AtomicBool::new(false),
    data: UnsafeCell::new([0.0; WS_LEN]),
    indices: UnsafeCell::new([0; IDX_LEN]),
};

/// SysTick wraps (every 2^24 core clocks).
static WRAPS: AtomicU32 = AtomicU32::new(0);
const RELOAD: u32 = 0x00ff_ffff;

#[exception]
fn SysTick() {
    WRAPS.fetch_add(1, Ordering::Relaxed);
}

/// Core clocks since SysTick started.
fn clocks() -> u64 {
    loop {
        let w0 = WRAPS.load(Ordering::Relaxed);
        let cur = cortex_m::peripheral::SYST::get_current();
        let w1 = WRAPS.load(Ordering::Relaxed);
        if w0 == w1 {
            return u64::from(w0) * (u64::from(RELOAD) + 1) + u64::from(RELOAD - cur);
        }
    }
}

const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
const FNV_PRIME: u64 = 0x0000_0100_0000_01b3;

/// The same fold as `wmido::pipeline::export::fnv1a_f64`.
fn fnv1a_f64(mut h: u64, values: &[f64]) -> u64 {
    for v in values {
        for byte in v.to_bits().to_le_bytes() {
            h ^= u64::from(byte);
            h = h.wrapping_mul(FNV_PRIME);
        }
    }
    h
}

fn fail(what: &str) -> ! {
    hprintln!("firmware: FAILED: {}", what);
    debug::exit(debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::bkpt();
    }
}

/// Bytes below `main`'s stack pointer painted with [`PAINT`] before the run
/// (the RAM has 4 MiB; .bss takes ~0.3 MiB for arm2d, ~3.7 MiB for the
/// upper-limb model, at its bottom; the stack starts at its top; the SO
/// build's RAM is 512 KiB, its .bss ~0.41 MiB, so it paints less).
const PAINTED: usize = if cfg!(feature = "so") { 64 } else { 128 } * 1024;
/// Bytes just below the stack pointer left alone while painting (the
/// frame of `paint_stack` itself).
const PAINT_GAP: usize = 256;
const PAINT: u32 = 0xdead_beef;

/// Fills `[sp - PAINTED, sp - PAINT_GAP)` with [`PAINT`]; returns `sp`.
#[inline(never)]
fn paint_stack() -> usize {
    let sp = cortex_m::register::msp::read() as usize;
    let mut a = sp - PAINTED;
    while a < sp - PAINT_GAP {
        // SAFETY: the words lie in the RAM below the live stack, above .bss
        // (the MEMORY map of memory.x), and nothing else uses them.
        unsafe { core::ptr::write_volatile(a as *mut u32, PAINT) };
        a += 4;
    }
    sp
}

/// Bytes below `sp` that the run wrote (the lowest word no longer painted).
fn stack_used(sp: usize) -> usize {
    let mut a = sp - PAINTED;
    // SAFETY: reads the words `paint_stack` wrote.
    while a < sp - PAINT_GAP && unsafe { core::ptr::read_volatile(a as *const u32) } == PAINT {
        a += 4;
    }
    sp - a
}

#[entry]
fn main() -> ! {
    let sp = paint_stack();
    let mut cp = match cortex_m::Peripherals::take() {
        Some(cp) => cp,
        None => fail("core peripherals taken twice"),
    };
    cp.SYST.set_clock_source(SystClkSource::Core);
    cp.SYST.set_reload(RELOAD);
    cp.SYST.clear_current();
    cp.SYST.enable_interrupt();
    cp.SYST.enable_counter();

    let (ws, idx) = match WORKSPACE.take() {
        Some(ws) => ws,
        None => fail("workspace taken twice"),
    };
    let model = Model {
        dims: DIMS,
        volume: &VOLUME,
        pcsa: &PCSA,
        weight: &WEIGHT,
        nonnegative: &NONNEGATIVE,
        gh: GH,
    };
    // `--features warm`: SO warm-started from the previous frame
    let settings = Settings {
        warm_start: cfg!(feature = "warm"),
        ..Settings::default()
    };
    let mut marcher = match Marcher::new(
        model,
        CRITERION,
        METHOD,
        settings,
        WINDOW,
        &mut ws[..],
        &mut idx[..],
    ) {
        Ok(m) => m,
        Err(_) => fail("Marcher::new"),
    };
    hprintln!(
        "firmware: {} frames of {} bundles, {} reactions; workspace {} f64 = {} bytes",
        FRAMES,
        NA,
        NR,
        WS_LEN,
        WS_LEN * 8
    );

    let mut hash = FNV_OFFSET;
    let mut saved = 0usize;
    let mut windows = 0usize;
    let mut unsolved = 0usize;
    let mut last_window = usize::MAX;
    let mut sink = |r: &FrameResult<'_>| {
        if r.window != last_window {
            last_window = r.window;
            windows += 1;
            if r.status != SolveStatus::Solved {
                unsolved += 1;
            }
            hprintln!(
                "window {} {:?} {} iterations",
                r.window,
                r.status,
                r.iterations
            );
        }
        hash = fnv1a_f64(hash, r.activations);
        hash = fnv1a_f64(hash, r.reactions);
        saved += 1;
    };
    let start = clocks();
    for t in 0..FRAMES {
        let frame = Frame {
            time: TIME[t],
            eom_mat: &EOM_MAT[t],
            eom_rhs: &EOM_RHS[t],
            active_force: &ACTIVE_FORCE[t],
            passive_force: &PASSIVE_FORCE[t],
            glenoid: GLENOID[t],
        };
        if marcher.push(&frame, &mut sink).is_err() {
            fail("Marcher::push rejected a frame");
        }
    }
    marcher.finish(&mut sink);
    let clocks = clocks() - start;
    let stack = stack_used(sp);
    if stack + 4096 >= PAINTED {
        fail("the stack grew into (or past) the bottom of the painted area");
    }

    hprintln!("firmware: {} frames saved in {} windows", saved, windows);
    hprintln!("firmware: core clocks {}", clocks);
    hprintln!("firmware: stack below main {} bytes", stack);
    hprintln!("firmware hash 0x{:016x}", hash);
    if saved != FRAMES || unsolved > 0 {
        fail("a window did not solve or a frame was not saved");
    }
    hprintln!("firmware: PASS");
    debug::exit(debug::EXIT_SUCCESS);
    loop {
        cortex_m::asm::bkpt();
    }
}

#[panic_handler]
fn panic(info: &core::panic::PanicInfo<'_>) -> ! {
    hprintln!("firmware: panic: {}", info);
    debug::exit(debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::bkpt();
    }
}

// The defmt build links the global logger (defmt frames go to semihosting
// stdout) and defmt's linker script (build.rs).
#[cfg(feature = "defmt")]
use defmt_semihosting as _;
