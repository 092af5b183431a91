//! The `wmido` command line.

use std::process::ExitCode;

use clap::{Parser, Subcommand};
use wmido::verify::verify_windows;

/// Muscle and joint reaction forces from recorded motion: WMIDO, SO and EID
/// on one allocation-free interior-point core.
#[derive(Parser)]
#[command(version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Solve seeded synthetic windows of paper size (21 reactions + 74
    /// activations, 30 equations, 6 inequalities per frame) with the core and
    /// with clarabel, and print the agreement and the time ratio. Exits with
    /// status 1 if they disagree.
    Verify {
        /// Seed of the synthetic windows.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Timed repeats per solver and window (the best is reported).
        #[arg(long, default_value_t = 3)]
        repeats: usize,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Verify { seed, repeats } => {
            let cases = [
                (1, false),
                (4, false),
                (4, true),
                (10, false),
                (10, true),
                (20, true),
            ];
            let rows = verify_windows(seed, &cases, repeats);
            println!("window   coupling  path     core it  clarabel it  |Δf|/|f|   max |Δx|/(1+|x|)  core ms  clarabel ms  ratio");
            let mut ok = true;
            for r in &rows {
                println!(
                    "k = {:<4} {:<9} {:<8} {:>7}  {:>11}  {:>9.1e}  {:>17.1e}  {:>7.2}  {:>11.2}  {:>5.1}x",
                    r.frames,
                    if r.coupled { "on" } else { "off" },
                    format!("{:?}", r.path),
                    r.iterations,
                    r.reference_iterations,
                    r.objective_rel,
                    r.x_diff,
                    r.core_s * 1e3,
                    r.reference_s * 1e3,
                    r.reference_s / r.core_s
                );
                ok &= r.agrees();
            }
            if ok {
                println!("core and clarabel agree on every window (objective to 1e-7)");
                ExitCode::SUCCESS
            } else {
                eprintln!("wmido verify: core and clarabel disagree (see the table)");
                ExitCode::from(1)
            }
        }
    }
}
