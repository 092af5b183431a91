use wmido_core::*;
use wmido_tests::*;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let seed: u64 = args[1].parse().unwrap();
    let k: usize = args[2].parse().unwrap();
    let coupled = args[3] == "1";
    let shape = match args[4].as_str() { "paper" => Shape::PAPER, "mid" => Shape { nu: 10, nc: 40, m: 16, p: 4 }, _ => Shape { nu: 3, nc: 8, m: 5, p: 2 } };
    let dims = shape.dims(k);
    let win = random_window(seed, shape, k, coupled, true);
    let qp = win.qp();
    let mut ws = vec![0.0; dims.workspace_len()];
    for it in 1..=50 {
        let st = Settings { max_iter: it, tol_feas: 1e-8, tol_gap_abs: 1e-8, tol_gap_rel: 1e-8, refine_steps: std::env::var("RS").map(|v| v.parse().unwrap()).unwrap_or(2), static_reg: std::env::var("SR").map(|v| v.parse().unwrap()).unwrap_or(1e-12), ..Settings::default() };
        let mut solver = Solver::new(dims, st, &mut ws).unwrap();
        let info = solver.solve(&qp).unwrap();
        println!("{it} {:?} rp {:.2e} rd {:.2e} gap {:.2e} obj {:.10} kkt {:.1e}", info.status, info.r_prim, info.r_dual, info.gap, info.objective, info.kkt_error);
        if info.status != SolveStatus::MaxIterations { break; }
    }
    let r = wmido::reference::solve_reference(&dims, &qp, 1e-8).unwrap();
    println!("ref {:?} obj {} it {}", r.status, r.objective, r.iterations);
}
