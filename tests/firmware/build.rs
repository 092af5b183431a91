//! Puts memory.x where the linker finds it (cortex-m-rt's link.x includes
//! it); with `--features so` its RAM cut to 512 KiB, so that the link fails
//! if the SO firmware's data and workspace do not fit a 512 KiB part.
use std::{env, fs, path::PathBuf};

fn main() {
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("OUT_DIR"));
    let mut memory = fs::read_to_string("memory.x").expect("read memory.x");
    if env::var_os("CARGO_FEATURE_SO").is_some() {
        let full = "RAM   : ORIGIN = 0x20000000, LENGTH = 4M";
        assert!(memory.contains(full), "memory.x: no `{full}` line");
        memory = memory.replace(full, "RAM   : ORIGIN = 0x20000000, LENGTH = 512K");
    }
    fs::write(out.join("memory.x"), memory).expect("write memory.x");
    println!("cargo:rustc-link-search={}", out.display());
    if env::var_os("CARGO_FEATURE_DEFMT").is_some() {
        println!("cargo:rustc-link-arg=-Tdefmt.x");
    }
    println!("cargo:rerun-if-changed=memory.x");
    println!("cargo:rerun-if-changed=build.rs");
}
