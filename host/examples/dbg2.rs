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
    let r = wmido::reference::solve_reference(&dims, &qp, 1e-12).unwrap();
    println!("ref {:?} obj {} it {}", r.status, r.objective, r.iterations);
    for tol in [1e-8, 1e-9, 1e-10, 1e-11] {
        let st = Settings { tol_feas: tol, tol_gap_abs: tol, tol_gap_rel: tol, ..Settings::default() };
        let mut solver = Solver::new(dims, st, &mut ws).unwrap();
        let info = solver.solve(&qp).unwrap();
        let n = dims.n();
        let (mut wu, mut wc) = (0.0f64, 0.0f64);
        for t in 0..k { for j in 0..n { let d = (solver.x(t)[j] - r.x[t*n+j]).abs() / (1.0 + r.x[t*n+j].abs()); if j < shape.nu { wu = wu.max(d) } else { wc = wc.max(d) } } }
        println!("tol {tol:e}: {:?} it {} gap {:.2e} obj {:.12} du {wu:.2e} dc {wc:.2e}", info.status, info.iterations, info.gap, info.objective);
    }
}
