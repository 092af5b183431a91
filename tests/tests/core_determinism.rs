//! Determinism (issue #2): the same data give bit-identical solutions,
//! whatever the workspace held before.

use wmido_core::{Settings, Solver};
use wmido_tests::{random_window, Shape};

fn bits(s: &Solver<'_>, frames: usize) -> Vec<u64> {
    (0..frames)
        .flat_map(|t| {
            s.x(t)
                .iter()
                .chain(s.y(t))
                .chain(s.z_coupling(t))
                .map(|v| v.to_bits())
                .collect::<Vec<_>>()
        })
        .collect()
}

#[test]
fn same_data_same_bits() {
    same_bits(Shape::PAPER);
    same_bits(Shape {
        reaction_cost: true,
        ..Shape::PAPER
    });
}

fn same_bits(shape: Shape) {
    let dims = shape.dims(10);
    let a = random_window(11, shape, 10, true, true);
    let b = random_window(12, shape, 7, false, false);
    let mut ws1 = vec![0.0; dims.workspace_len()];
    let mut ws1_idx = vec![0; dims.index_len()];
    let mut s1 = Solver::new(dims, Settings::default(), &mut ws1, &mut ws1_idx).unwrap();
    let i1 = s1.solve(&a.qp()).unwrap();
    let first = bits(&s1, 10);
    // a different window in between, then the first again
    s1.solve(&b.qp()).unwrap();
    let i2 = s1.solve(&a.qp()).unwrap();
    assert_eq!(bits(&s1, 10), first, "reused workspace");
    assert_eq!(i1.objective.to_bits(), i2.objective.to_bits());
    // a fresh solver in a workspace full of garbage
    let mut ws2 = vec![f64::NAN; dims.workspace_len() + 17];
    let mut ws2_idx = vec![0; dims.index_len()];
    let mut s2 = Solver::new(dims, Settings::default(), &mut ws2, &mut ws2_idx).unwrap();
    s2.solve(&a.qp()).unwrap();
    assert_eq!(bits(&s2, 10), first, "fresh workspace");
}
