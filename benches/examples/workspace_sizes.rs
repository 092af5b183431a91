//! The marcher's workspace for the default upper-limb model's dimensions
//! (21 reactions, 74 bundles, 30 equations, GH rows) and for arm2d's, per
//! method and window: `Marcher::workspace_len` f64 and `Marcher::index_len`
//! u32, in bytes and against a 512 KiB and a 2 MiB part; then, per model,
//! what WMIDO with activation dynamics adds a frame of window and the
//! longest window (k, k / 2) that fits 512 KiB, 2 MiB and 4 MiB; then
//! EID_ac over 701 frames in memory and with a window store
//! (`Marcher::stored_sizes`).
//!
//! ```sh
//! cargo run --release -p wmido-benches --example workspace_sizes
//! ```

use wmido_core::{ActivationDynamics, Marcher, Method, MuscleDims};

fn main() {
    let tc = ActivationDynamics::default();
    let ad = Some(tc);
    let models = [
        (
            "upper-limb",
            MuscleDims {
                reactions: 21,
                bundles: 74,
                equations: 30,
                nonnegative: 2,
            },
            true,
        ),
        (
            "arm2d",
            MuscleDims {
                reactions: 10,
                bundles: 8,
                equations: 12,
                nonnegative: 0,
            },
            false,
        ),
    ];
    println!("| model | method | window | f64 | u32 | bytes | KiB | fits 512 KiB | fits 2 MiB |");
    println!("|---|---|---|---|---|---|---|---|---|");
    for &(name, dims, gh) in &models {
        for (label, method, k) in [
            ("SO", Method::so(), 1),
            ("MSO", Method::mso(tc), 1),
            ("WMIDO_c (10, 5)", Method::wmido(10, 5, None), 10),
            ("WMIDO_ac (10, 5)", Method::wmido(10, 5, ad), 10),
            ("WMIDO_ac (4, 2)", Method::wmido(4, 2, ad), 4),
            ("EID_c, 701 frames", Method::eid(701, None), 701),
            ("EID_ac, 701 frames", Method::eid(701, ad), 701),
        ] {
            let reals = Marcher::workspace_len(&dims, gh, &method, k);
            let indices = Marcher::index_len(&dims, gh, &method, k);
            let bytes = 8 * reals + 4 * indices;
            println!(
                "| {name} | {label} | {k} | {reals} | {indices} | {bytes} | {:.1} | {} | {} |",
                bytes as f64 / 1024.0,
                if bytes <= 512 << 10 { "yes" } else { "no" },
                if bytes <= 2 << 20 { "yes" } else { "no" },
            );
        }
    }
    println!();
    println!("| model | WMIDO_ac f64 a frame | u32 a frame | longest k in 512 KiB | in 2 MiB | in 4 MiB |");
    println!("|---|---|---|---|---|---|");
    for &(name, dims, gh) in &models {
        let size = |k: usize| {
            let method = Method::wmido(k, (k / 2).max(1), ad);
            (
                Marcher::workspace_len(&dims, gh, &method, k),
                Marcher::index_len(&dims, gh, &method, k),
            )
        };
        let ((r10, i10), (r11, i11)) = (size(10), size(11));
        let longest = |limit: usize| {
            (2..=200)
                .take_while(|&k| {
                    let (r, i) = size(k);
                    8 * r + 4 * i <= limit
                })
                .last()
                .map_or("none".to_string(), |k| k.to_string())
        };
        println!(
            "| {name} | {} | {} | {} | {} | {} |",
            r11 - r10,
            i11 - i10,
            longest(512 << 10),
            longest(2 << 20),
            longest(4 << 20),
        );
    }
    println!();
    println!("| model | EID_ac, 701 frames | workspace f64 | u32 | store f64 | workspace MiB | store MiB |");
    println!("|---|---|---|---|---|---|---|");
    let mib = |f64s: usize, u32s: usize| (8 * f64s + 4 * u32s) as f64 / f64::from(1 << 20);
    for &(name, dims, gh) in &models {
        let eid = Method::eid(701, ad);
        let (reals, indices) = (
            Marcher::workspace_len(&dims, gh, &eid, 701),
            Marcher::index_len(&dims, gh, &eid, 701),
        );
        let stored = Marcher::stored_sizes(&dims, gh, &eid, 701);
        println!(
            "| {name} | in memory | {reals} | {indices} | 0 | {:.1} | 0 |",
            mib(reals, indices)
        );
        println!(
            "| {name} | with a window store | {} | {} | {} | {:.1} | {:.1} |",
            stored.workspace,
            stored.indices,
            stored.store,
            mib(stored.workspace, stored.indices),
            mib(stored.store, 0)
        );
    }
}
