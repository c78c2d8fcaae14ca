//! Clarabel's own heap allocations per solve, measured on a bare problem (shared by the
//! allocation tests: the only allocations a controller step may make are these).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT};
use fmi2::allocator::count_allocations;

/// The allocations Clarabel itself makes in its first `solve()` and in each later one (a
/// two-variable QP with the controller's settings: presolve off, data updated between solves).
pub fn clarabel_allocations_per_solve() -> (usize, usize) {
    let p = CscMatrix::new(2, 2, vec![0, 1, 2], vec![0, 1], vec![2.0, 2.0]);
    let a = CscMatrix::new(2, 2, vec![0, 1, 2], vec![0, 1], vec![1.0, 1.0]);
    let (q, b) = (vec![1.0, -1.0], vec![1.0, 1.0]);
    let settings = DefaultSettingsBuilder::<f64>::default()
        .verbose(false)
        .presolve_enable(false)
        .build()
        .unwrap();
    let mut s = DefaultSolver::new(&p, &q, &a, &b, &[NonnegativeConeT(2)], settings).unwrap();
    let first = count_allocations(|| s.solve()).1;
    let counts: Vec<usize> = (0..3)
        .map(|_| {
            s.update_q(&q).unwrap();
            s.update_b(&b).unwrap();
            count_allocations(|| s.solve()).1
        })
        .collect();
    assert!(counts.iter().all(|&n| n == counts[0]), "{counts:?}");
    (first, counts[0])
}
