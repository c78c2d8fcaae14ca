//! Clarabel wrapper: the interior-point solver is built once for the fixed `P` and `A`; every step only
//! `q` and `b` are overwritten through Clarabel's data-updating API (`update_q`, `update_b`).
//!
//! Determinism: Clarabel scales the cost at setup with `1/max(mean col norm P, |q|_inf)` (its
//! equilibration), so a solver built from a different `q` would give bitwise different iterates. The
//! solver is therefore always built from the same canonical data ([`canonical_q`]: zero input part, the
//! slack weight) and the real step data is written with `update_*` before every solve, whether the solver
//! is fresh (after a clone or a deserialization) or reused. Clarabel has no warm start: every solve starts
//! from its own initial point, so a fresh and a reused solver give identical results.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT,
    SolverStatus,
};
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// Clarabel settings that matter for speed (defaults measured by `bench_mpc`, see the module docs of
/// [`super`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SolverTuning {
    /// `tol_gap_abs`, `tol_gap_rel` and `tol_feas` (Clarabel default 1e-8)
    pub tol: f64,
    /// iteration limit (Clarabel default 200)
    pub max_iter: u32,
    /// Clarabel's iterative refinement of each KKT solve (default on)
    pub iterative_refinement: bool,
    /// Clarabel's static KKT regularization (default on)
    pub static_regularization: bool,
    /// Ruiz equilibration of the data (default on)
    pub equilibration: bool,
    /// The certified shortcuts (see [`super`]'s "Shortcuts"): the unconstrained optimum where it
    /// satisfies every row, else the last active set (with repairs) where it passes the KKT check,
    /// each the QP's exact optimum, without a Clarabel call; off: Clarabel solves every step (the
    /// benchmark's pure-Clarabel variants and the reference)
    #[serde(default)]
    pub unconstrained_shortcut: bool,
    /// With the shortcut: how many changes of the last active set (one row in or out each) the
    /// certificate may try before Clarabel solves the step
    #[serde(default)]
    pub active_set_repairs: u32,
}

impl Default for SolverTuning {
    /// The tuned settings (the control design "Clarabel speed", re-measured with `bench_mpc`).
    fn default() -> Self {
        SolverTuning {
            tol: 1e-8,
            max_iter: 100,
            iterative_refinement: false,
            static_regularization: false,
            equilibration: true,
            unconstrained_shortcut: true,
            active_set_repairs: 8,
        }
    }
}

impl SolverTuning {
    /// Clarabel's own defaults (for comparison in the benchmark), with verbose output off.
    pub fn clarabel_defaults() -> Self {
        SolverTuning {
            tol: 1e-8,
            max_iter: 200,
            iterative_refinement: true,
            static_regularization: true,
            equilibration: true,
            unconstrained_shortcut: false,
            active_set_repairs: 0,
        }
    }

    /// The Clarabel settings of this tuning (presolve off, so that data updates are allowed).
    pub fn settings(&self) -> Result<DefaultSettings<f64>, String> {
        DefaultSettingsBuilder::<f64>::default()
            .verbose(false)
            .presolve_enable(false)
            .input_sparse_dropzeros(false)
            .max_iter(self.max_iter)
            .tol_gap_abs(self.tol)
            .tol_gap_rel(self.tol)
            .tol_feas(self.tol)
            .iterative_refinement_enable(self.iterative_refinement)
            .static_regularization_enable(self.static_regularization)
            .equilibrate_enable(self.equilibration)
            .build()
            .map_err(|e| format!("Clarabel settings: {e}"))
    }
}

/// Raw result of one Clarabel solve.
pub(crate) struct RawSolution<'a> {
    pub status: SolverStatus,
    pub x: &'a [f64],
    /// the constraint slacks `s = b - A x` and their multipliers `z`
    pub s: &'a [f64],
    pub z: &'a [f64],
    pub iterations: u32,
}

/// The Clarabel solver with the fixed QP structure.
pub(crate) struct ClarabelQp {
    solver: DefaultSolver<f64>,
    /// per-step `q` and `b`, written by the caller through [`ClarabelQp::data_mut`]
    q: Vec<f64>,
    b: Vec<f64>,
}

/// The canonical `q` every solver is built from (see the module docs).
pub(crate) fn canonical_q(n_u: usize, n_eps: usize, slack_linear: f64) -> Vec<f64> {
    let mut q = vec![0.0; n_u + n_eps];
    q[n_u..].fill(slack_linear);
    q
}

/// Dense to CSC, keeping only the nonzeros (of the upper triangle if `upper`). The pattern never changes
/// afterwards, since `P` and `A` are never updated.
pub fn to_csc(m: &DMatrix<f64>, upper: bool) -> CscMatrix<f64> {
    let (nr, nc) = m.shape();
    let mut colptr = Vec::with_capacity(nc + 1);
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    colptr.push(0);
    for j in 0..nc {
        let rmax = if upper { (j + 1).min(nr) } else { nr };
        for i in 0..rmax {
            let v = m[(i, j)];
            if v != 0.0 {
                rowval.push(i);
                nzval.push(v);
            }
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(nr, nc, colptr, rowval, nzval)
}

impl ClarabelQp {
    /// Builds the solver for `min 1/2 z'Pz + q'z, A z <= b` (all rows in one nonnegative cone).
    pub fn new(
        p: &DMatrix<f64>,
        a: &DMatrix<f64>,
        q0: &[f64],
        b0: &[f64],
        tuning: &SolverTuning,
    ) -> Result<ClarabelQp, String> {
        let pc = to_csc(p, true);
        let ac = to_csc(a, false);
        let cones = [NonnegativeConeT(a.nrows())];
        let solver = DefaultSolver::new(&pc, q0, &ac, b0, &cones, tuning.settings()?)
            .map_err(|e| format!("Clarabel setup: {e}"))?;
        if !solver.is_data_update_allowed() {
            return Err("Clarabel refuses data updates for this problem".into());
        }
        Ok(ClarabelQp {
            solver,
            q: q0.to_vec(),
            b: b0.to_vec(),
        })
    }

    /// Prints Clarabel's timers of the last solve.
    pub fn print_timers(&self) {
        if let Some(t) = &self.solver.timers {
            t.print();
        }
    }

    /// The buffers for the next `q` and `b` (no allocation per step).
    pub fn data_mut(&mut self) -> (&mut [f64], &mut [f64]) {
        (&mut self.q, &mut self.b)
    }

    /// Writes the buffered `q` and `b` into the solver (`update_q`, `update_b`) and solves.
    pub fn solve(&mut self) -> Result<RawSolution<'_>, String> {
        self.solver
            .update_q(&self.q)
            .map_err(|e| format!("Clarabel update_q: {e}"))?;
        self.solver
            .update_b(&self.b)
            .map_err(|e| format!("Clarabel update_b: {e}"))?;
        self.solver.solve();
        let sol = &self.solver.solution;
        Ok(RawSolution {
            status: sol.status,
            x: &sol.x,
            s: &sol.s,
            z: &sol.z,
            iterations: sol.iterations,
        })
    }
}
