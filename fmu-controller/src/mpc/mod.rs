//! Linear MPC of the paper's sec. 3.4 / 3.6 (eqs. 39-42, 44-47), solved by Clarabel.
//!
//! - [`condense`]: output prediction over `Hp` with the input held from `Hc` on.
//! - [`qp`]: the condensed QP (decision variable: the inputs over `Hc` plus the slacks of the soft LTR limit, one per horizon point or one shared) and its constraints.
//! - [`solver`]: the Clarabel solver, built once, data updated per step.
//! - `active_set`: the optimality certificate of the shortcuts below.
//!
//! Shortcuts ([`SolverTuning::unconstrained_shortcut`], on by default): most samples of a drive need no
//! interior-point solve, because the QP's optimum is known and can be proved optimal for less:
//! 1. the unconstrained optimum `z_c` (the shift of [`qp`]) satisfies every row: then it is the QP's
//!    optimum exactly (`Qp::shift_is_optimal` gives the KKT argument);
//! 2. else the rows active at the last solution, changed by at most
//!    [`SolverTuning::active_set_repairs`] single-row steps (the most violated row in, the most negative
//!    multiplier out), give a point whose KKT conditions hold to rounding: then it is the optimum
//!    (unique: `P` is positive definite), see `active_set`;
//! 3. else Clarabel solves the step, and the rows whose multiplier exceeds their slack become the next
//!    guess.
//!
//! The reported iterations are 0 for a certified step. The active rows are part of the MPC's state (cloned and
//! serialized), so a restored state continues bit for bit. Measured with `bench_controller` (the FMU's
//! own loop over S1-S3, shipped defaults), the share of samples certified without Clarabel is 300 of 301
//! in S1, 301 in S2 (AFS) and 275 in S3 (ARS+DBC); the certified moves agree with quadprog's exact
//! optimum to 1e-15 of the input range (`bench_qp_solvers`), the Clarabel ones to its 1e-8 tolerance.
//!
//! Input convention: `u` (the output of [`Mpc::solve`] and `MpcInput::u_prev`) is the MPC part of the
//! command; the applied command is `u + u_offset` (the additive DRC of eq. 40, zero in the offset-free
//! form). The prediction uses `u` only; the bounds `u_min <= u + u_offset <= u_max` apply to the total
//! and the move bounds `|du| <= du_max ts` to `u`.
//!
//! Clarabel settings ([`SolverTuning::default`]), measured with `bench_mpc` (2000 closed-loop solves per
//! variant on the fixture models of the tools crate, 2-vCPU machine shared with other builds, load about 3; ranges over
//! three runs):
//!
//! | | AFS (n 10, m 77) | ARS+DBC (n 28, m 149) |
//! |---|---|---|
//! | Clarabel defaults (tol 1e-8, IR on, static reg on) | 171-225 us, 9 it | 886-956 us, 12 it |
//! | iterative refinement off | 110-118 us | 587-657 us |
//! | + static regularization off, tol 1e-8 (default) | 98-113 us, p99 200-290 us | 527-618 us |
//! | tol 1e-6 instead | 98-104 us, 8 it | 530-610 us, 11 it |
//! | equilibration off | +25-40 % (2-3 more iterations) | +25 % |
//! | setup (condense + Clarabel), a rebuild after a clone | 50-60 us | 135-190 us |
//!
//! (Measured before the shortcuts below. The certificate's fixed matrices add about 90-100 us to a
//! build: `bench_mpc` on 2026-12-21, per-point slack, AFS 88 -> 181 us, ARS+DBC 2 inputs 241 -> 337 us.
//! The controller builds at initialization and after a gain-scheduling redesign or a restored state.)
//!
//! The controller's ARS+DBC form (rear steer plus one signed brake differential, n 19, m 113) takes
//! 327-350 us median (12 iterations, 27 us each), 298 us at tol 1e-6; setup 100-106 us.
//!
//! Iterative refinement off saves 35-40 % for the same solution; static regularization off is kept
//! (the difference is within the noise here, and P is positive definite; it is switched back on when
//! P is not); equilibration stays on. The tolerance is 1e-8, not 1e-6: at 1e-6 a weakly active
//! rate bound leaves the first move up to 4e-4 rad from the exact optimum (complementarity
//! `s z <= tol`), at 1e-8 the first move is within 1.5e-5 rad (AFS) / 4.6e-5 (ARS+DBC, mixed units) of
//! a 1e-10 reference over 2000 steps, for about one more iteration. Time per iteration is about 12.5 us
//! (AFS) and 50 us (ARS+DBC); Clarabel's timers put 45 % / 65 % of it in the KKT update
//! (refactorization) and 20 % in the KKT solves, and the dense soft-constraint rows (2 Hp rows coupled
//! to every input) are 60 % of the ARS+DBC iteration (18 us without them). Writing the soft limits as
//! 2-dimensional second-order cones halves those dense rows (ARS+DBC 37 us per iteration) but costs
//! 1-3 more iterations and some `AlmostSolved` at tol 1e-8: AFS +40 %, ARS+DBC -10 %, so it was not
//! kept. p99 values above 1 ms are preemption by the other processes (the minimum of three repeated
//! solves of the same QP has p99 near 1 ms for ARS+DBC).
//!
//! Failure handling: a non-finite or mis-sized input, a failed solver setup, any Clarabel status other than
//! `Solved`/`AlmostSolved`, or a non-finite solution gives [`SolveStatus::Failed`] with
//! `u = clamp(u_prev)` into the input bounds (0 replaces a non-finite `u_prev`, 0 a non-finite offset):
//! never NaN.

mod active_set;
pub mod condense;
pub mod qp;
pub mod solver;

use std::sync::Arc;
use std::time::Instant;

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use active_set::Certificate;
use qp::{Qp, QpWork, StepData};
pub use solver::SolverTuning;
use solver::{canonical_q, ClarabelQp};

/// Discrete prediction model at Ts: x+ = a x + b u + e w ;  y = c x + d u + f w.
/// w (measured or estimated disturbances) is held constant over the horizon.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PredictionModel {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub e: DMatrix<f64>,
    pub c: DMatrix<f64>,
    pub d: DMatrix<f64>,
    pub f: DMatrix<f64>,
}

/// MPC weights, horizons and limits (eqs. 41-42, Tables 2-3).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct MpcSettings {
    /// prediction horizon Hp (steps)
    pub hp: usize,
    /// control horizon Hc (steps, 1 <= Hc <= Hp)
    pub hc: usize,
    /// sample time [s]
    pub ts: f64,
    /// weight per output (tracking y - y_ref), eq. 41 S_q
    pub q_y: Vec<f64>,
    /// weight per input move, eq. 41 S_r
    pub r_du: Vec<f64>,
    /// bounds on the TOTAL input u + u_offset
    pub u_min: Vec<f64>,
    pub u_max: Vec<f64>,
    /// max |u(k) - u(k-1)| per second (multiplied by ts inside)
    pub du_max: Vec<f64>,
    /// (output index, |y_i| <= limit) softened by a slack >= 0
    pub soft_limits: Vec<(usize, f64)>,
    /// slack cost `slack_quadratic eps^2 + slack_linear eps` (per slack)
    pub slack_quadratic: f64,
    pub slack_linear: f64,
    /// one slack per horizon point instead of one shared by the horizon (paper eq. 42); see
    /// [`qp`] for why a shared slack leaves the limit inert after an unavoidable early violation
    pub per_point_slack: bool,
}

/// Per-step data of one solve.
pub struct MpcInput<'a> {
    pub x0: &'a DVector<f64>,
    pub w: &'a DVector<f64>,
    /// the previous MPC input `u` (without `u_offset`)
    pub u_prev: &'a DVector<f64>,
    /// constant over the horizon
    pub y_ref: &'a DVector<f64>,
    /// additive DRC (paper form); bounds apply to u + u_offset
    pub u_offset: &'a DVector<f64>,
}

/// Outcome of a solve (mapped from Clarabel's status).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum SolveStatus {
    Solved,
    AlmostSolved,
    Failed,
}

/// Result of one solve: the first move `u` (MPC part, add `u_offset` to apply it).
#[derive(Clone, Debug)]
pub struct MpcOutput {
    pub u: DVector<f64>,
    pub status: SolveStatus,
    pub iterations: u32,
    pub solve_time_s: f64,
    /// the slack of the soft output limits (0 when they hold)
    pub slack: f64,
}

/// What [`Mpc::solve_into`] reports besides the moves (the fields of [`MpcOutput`] but `u`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolveReport {
    pub status: SolveStatus,
    pub iterations: u32,
    pub solve_time_s: f64,
    pub slack: f64,
}

/// Everything derived from the model and settings; rebuilt lazily, never serialized or cloned.
struct Built {
    qp: Qp,
    solver: ClarabelQp,
    /// Buffers of the per-step fill and of the result (no heap allocation per solve).
    work: QpWork,
    u_ref: Vec<f64>,
    /// the active-set certificate (None where it does not apply) and its result buffer
    cert: Option<Certificate>,
    d: Vec<f64>,
}

/// The derived cache: `Clone` gives an empty cache, `Default` too (serde skip).
#[derive(Default)]
struct Cache(Option<Box<Built>>);

impl Clone for Cache {
    fn clone(&self) -> Self {
        Cache(None)
    }
}

/// The model, settings and tuning of an [`Mpc`]: immutable, shared by its clones.
#[derive(Debug, Serialize, Deserialize)]
struct MpcData {
    model: PredictionModel,
    settings: MpcSettings,
    tuning: SolverTuning,
}

/// Clone + Serialize: the Clarabel solver is a cache (#[serde(skip)], dropped on clone, rebuilt lazily),
/// so the controller's FMU state can be saved, restored and serialized; results are identical. The
/// model and settings are shared (`Arc`); the last solution's active rows are state (they decide
/// whether the next step is certified or solved by Clarabel), kept at their full length so that
/// `clone_from` into an existing copy allocates nothing (the FMI layer's step backup).
#[derive(Serialize, Deserialize)]
pub struct Mpc {
    data: Arc<MpcData>,
    /// one flag per constraint row: active at the last solution (all false: no guess yet)
    active: Vec<bool>,
    #[serde(skip)]
    cache: Cache,
}

impl Clone for Mpc {
    fn clone(&self) -> Self {
        Mpc {
            data: Arc::clone(&self.data),
            active: self.active.clone(),
            cache: Cache(None),
        }
    }

    fn clone_from(&mut self, source: &Self) {
        self.data = Arc::clone(&source.data);
        self.active.clone_from(&source.active);
        self.cache = Cache(None);
    }
}

impl std::fmt::Debug for Mpc {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Mpc")
            .field("model", &self.data.model)
            .field("settings", &self.data.settings)
            .field("tuning", &self.data.tuning)
            .field("solver_built", &self.cache.0.is_some())
            .finish()
    }
}

fn all_finite(m: &DMatrix<f64>) -> bool {
    m.iter().all(|v| v.is_finite())
}

fn check_model(m: &PredictionModel) -> Result<(), String> {
    let nx = m.a.nrows();
    let nu = m.b.ncols();
    let nw = m.e.ncols();
    let ny = m.c.nrows();
    if nx == 0 || nu == 0 || ny == 0 {
        return Err("prediction model: need at least one state, input and output".into());
    }
    let shapes = [
        ("a", m.a.shape(), (nx, nx)),
        ("b", m.b.shape(), (nx, nu)),
        ("e", m.e.shape(), (nx, nw)),
        ("c", m.c.shape(), (ny, nx)),
        ("d", m.d.shape(), (ny, nu)),
        ("f", m.f.shape(), (ny, nw)),
    ];
    for (name, got, want) in shapes {
        if got != want {
            return Err(format!(
                "prediction model: {name} is {got:?}, expected {want:?}"
            ));
        }
    }
    for (name, mat) in [
        ("a", &m.a),
        ("b", &m.b),
        ("e", &m.e),
        ("c", &m.c),
        ("d", &m.d),
        ("f", &m.f),
    ] {
        if !all_finite(mat) {
            return Err(format!("prediction model: {name} has a non-finite entry"));
        }
    }
    Ok(())
}

fn check_vec(name: &str, v: &[f64], n: usize, min: f64) -> Result<(), String> {
    if v.len() != n {
        return Err(format!(
            "MPC settings: {name} has {} entries, expected {n}",
            v.len()
        ));
    }
    if let Some(x) = v.iter().find(|x| !x.is_finite() || **x < min) {
        return Err(format!(
            "MPC settings: {name} entry {x} must be finite and >= {min}"
        ));
    }
    Ok(())
}

fn check_settings(s: &MpcSettings, nu: usize, ny: usize) -> Result<(), String> {
    if s.hc == 0 || s.hc > s.hp {
        return Err(format!(
            "MPC settings: need 1 <= Hc <= Hp, got Hc {} Hp {}",
            s.hc, s.hp
        ));
    }
    if !(s.ts.is_finite() && s.ts > 0.0) {
        return Err(format!("MPC settings: ts {} must be positive", s.ts));
    }
    check_vec("q_y", &s.q_y, ny, 0.0)?;
    check_vec("r_du", &s.r_du, nu, 0.0)?;
    check_vec("u_min", &s.u_min, nu, f64::NEG_INFINITY)?;
    check_vec("u_max", &s.u_max, nu, f64::NEG_INFINITY)?;
    check_vec("du_max", &s.du_max, nu, 0.0)?;
    if s.du_max.iter().any(|d| *d <= 0.0) {
        return Err("MPC settings: du_max must be positive".into());
    }
    if s.u_min.iter().zip(&s.u_max).any(|(lo, hi)| lo > hi) {
        return Err("MPC settings: u_min > u_max".into());
    }
    for &(idx, lim) in &s.soft_limits {
        if idx >= ny || !lim.is_finite() || lim < 0.0 {
            return Err(format!(
                "MPC settings: soft limit ({idx}, {lim}) needs an output index < {ny} and a finite limit >= 0"
            ));
        }
    }
    let slack_ok = |v: f64| v.is_finite() && v >= 0.0;
    if !slack_ok(s.slack_quadratic)
        || !slack_ok(s.slack_linear)
        || s.slack_quadratic + s.slack_linear <= 0.0
    {
        return Err("MPC settings: slack weights must be >= 0 and not both zero".into());
    }
    Ok(())
}

impl Mpc {
    /// Validates the model and settings and builds the QP and the Clarabel solver (tuned defaults).
    pub fn new(model: PredictionModel, settings: MpcSettings) -> Result<Mpc, String> {
        Mpc::with_tuning(model, settings, SolverTuning::default())
    }

    /// As [`Mpc::new`] with explicit Clarabel settings (used by the benchmark).
    pub fn with_tuning(
        model: PredictionModel,
        settings: MpcSettings,
        tuning: SolverTuning,
    ) -> Result<Mpc, String> {
        check_model(&model)?;
        check_settings(&settings, model.b.ncols(), model.c.nrows())?;
        let mut mpc = Mpc {
            data: Arc::new(MpcData {
                model,
                settings,
                tuning,
            }),
            active: Vec::new(),
            cache: Cache(None),
        };
        let built = mpc.build()?;
        // no guess yet (no row active); allocated here at its full length, so steps never do
        mpc.active = vec![false; built.qp.m()];
        mpc.cache.0 = Some(Box::new(built));
        Ok(mpc)
    }

    pub fn settings(&self) -> &MpcSettings {
        &self.data.settings
    }

    pub fn model(&self) -> &PredictionModel {
        &self.data.model
    }

    pub fn tuning(&self) -> &SolverTuning {
        &self.data.tuning
    }

    /// Condenses the QP and builds the solver from the canonical data (see [`solver`]).
    fn build(&self) -> Result<Built, String> {
        let (model, settings) = (self.model(), self.settings());
        let qp = Qp::new(model, settings);
        let q0 = canonical_q(qp.n_u, qp.n_eps, settings.slack_linear);
        let mut b0 = vec![0.0; qp.m()];
        let nu = qp.nu;
        let zeros_x = DVector::zeros(model.a.nrows());
        let zeros_w = DVector::zeros(model.e.ncols());
        let zeros_u = DVector::zeros(nu);
        let u_ref = DVector::from_fn(nu, |j, _| qp.rate_reference(j, 0.0, 0.0));
        qp.fill_b(&zeros_x, &zeros_w, &u_ref, &zeros_u, &mut b0);
        // static regularization off only where P is positive definite (a singular P, e.g. a zero S_r,
        // leaves the KKT matrix without it only quasi-definite through Clarabel's dynamic regularization)
        let mut tuning = self.tuning().clone();
        tuning.static_regularization |= !qp.p_definite();
        let solver = ClarabelQp::new(&qp.p, &qp.a, &q0, &b0, &tuning)?;
        let work = QpWork::new(&qp);
        // the certificate's fixed matrices only where the shortcuts are on
        let cert = if tuning.unconstrained_shortcut {
            Certificate::new(&qp, &q0)
        } else {
            None
        };
        let d = vec![0.0; qp.n_u + qp.n_eps];
        Ok(Built {
            qp,
            solver,
            work,
            u_ref: vec![0.0; nu],
            cert,
            d,
        })
    }

    /// Time (s) to condense the QP and set up Clarabel (what a rebuild after a clone costs).
    pub fn setup_time(&self) -> Result<f64, String> {
        let t = Instant::now();
        self.build()?;
        Ok(t.elapsed().as_secs_f64())
    }

    /// Prints Clarabel's timer tree of the last solve (setup, IP iterations, KKT update/solve) to
    /// stdout, nothing before the first solve: a diagnostic (the `bench_mpc` tool prints it; the
    /// split quoted in the module docs comes from it). Not for a controller step: it allocates and
    /// writes to stdout.
    pub fn print_last_solve_timers(&self) {
        if let Some(b) = self.cache.0.as_deref() {
            b.solver.print_timers();
        }
    }

    /// One MPC step: the first input `u(k)` of the optimal sequence (MPC part, without `u_offset`).
    pub fn solve(&mut self, input: &MpcInput) -> MpcOutput {
        self.solve_sequence(input).0
    }

    /// As [`Mpc::solve`], also returning the whole optimal input sequence `[u(k); ..; u(k+Hc-1)]`
    /// (on failure: the fallback input repeated).
    pub fn solve_sequence(&mut self, input: &MpcInput) -> (MpcOutput, DVector<f64>) {
        let nu = self.model().b.ncols();
        let mut seq = DVector::zeros(self.settings().hc * nu);
        let r = self.solve_into(input, seq.as_mut_slice());
        let out = MpcOutput {
            u: seq.rows(0, nu).into_owned(),
            status: r.status,
            iterations: r.iterations,
            solve_time_s: r.solve_time_s,
            slack: r.slack,
        };
        (out, seq)
    }

    /// [`Mpc::solve_sequence`] into `seq` (`Hc * nu` values: the first move is `seq[..nu]`), without
    /// heap allocation in this crate once the solver is built (Clarabel's own timers allocate, see
    /// the report of tools/tests/no_alloc.rs).
    pub fn solve_into(&mut self, input: &MpcInput, seq: &mut [f64]) -> SolveReport {
        let t0 = Instant::now();
        let nu = self.model().b.ncols();
        let fail = |iterations: u32, mpc: &Mpc, seq: &mut [f64]| {
            let s = mpc.settings();
            let get = |v: &DVector<f64>, j: usize| match v.get(j) {
                Some(x) if x.is_finite() => *x,
                _ => 0.0,
            };
            // `u_prev` clamped into the input bounds (non-finite or missing entries read as 0)
            for (k, x) in seq.iter_mut().enumerate() {
                let j = k % nu;
                let off = get(input.u_offset, j);
                *x = get(input.u_prev, j).clamp(s.u_min[j] - off, s.u_max[j] - off);
            }
            SolveReport {
                status: SolveStatus::Failed,
                iterations,
                solve_time_s: t0.elapsed().as_secs_f64(),
                slack: 0.0,
            }
        };
        if !self.input_ok(input) {
            return fail(0, self, seq);
        }
        if self.cache.0.is_none() {
            match self.build() {
                Ok(b) => self.cache.0 = Some(Box::new(b)),
                Err(_) => return fail(0, self, seq),
            }
        }
        let Some(built) = self.cache.0.as_deref_mut() else {
            return fail(0, self, seq);
        };
        let Built {
            qp,
            solver,
            work,
            u_ref,
            cert,
            d,
        } = built;
        for (j, r) in u_ref.iter_mut().enumerate() {
            *r = qp.rate_reference(j, input.u_prev[j], input.u_offset[j]);
        }
        {
            let (q, b) = solver.data_mut();
            let data = StepData {
                x0: input.x0.as_slice(),
                w: input.w.as_slice(),
                y_ref: input.y_ref.as_slice(),
                u_prev: input.u_prev.as_slice(),
                u_ref,
                u_off: input.u_offset.as_slice(),
            };
            qp.fill_with(&data, q, b, work);
        }
        let zc = &work.zc;
        let active = &mut self.active;
        if self.data.tuning.unconstrained_shortcut {
            // module docs, "Shortcuts": the unconstrained optimum, or the last active set, certified
            let b = solver.data_mut().1;
            let certified = if qp.shift_is_optimal(b) {
                d.fill(0.0);
                active.clear();
                active.resize(b.len(), false);
                active[b.len() - qp.n_eps..].fill(true);
                true
            } else {
                cert.as_mut().is_some_and(|c| {
                    c.try_solve(active, b, d, self.data.tuning.active_set_repairs as usize)
                })
            };
            if certified {
                let slack = qp.solution_into(zc, d, input.u_offset.as_slice(), seq);
                return SolveReport {
                    status: SolveStatus::Solved,
                    iterations: 0,
                    solve_time_s: t0.elapsed().as_secs_f64(),
                    slack,
                };
            }
        }
        let raw = match solver.solve() {
            Ok(r) => r,
            Err(_) => return fail(0, self, seq),
        };
        use clarabel::solver::SolverStatus as S;
        let status = match raw.status {
            S::Solved => SolveStatus::Solved,
            S::AlmostSolved => SolveStatus::AlmostSolved,
            _ => SolveStatus::Failed,
        };
        let iterations = raw.iterations;
        if status == SolveStatus::Failed || raw.x.iter().any(|v| !v.is_finite()) {
            return fail(iterations, self, seq);
        }
        // the (interior-point, tolerance-level) solution clamped onto the hard input bounds
        let slack = qp.solution_into(zc, raw.x, input.u_offset.as_slice(), seq);
        // the working set for the next step's certificate: the rows whose multiplier dominates
        // their slack (the interior point's complementarity split)
        active.clear();
        active.extend(raw.z.iter().zip(raw.s).map(|(z, s)| z > s));
        SolveReport {
            status,
            iterations,
            solve_time_s: t0.elapsed().as_secs_f64(),
            slack,
        }
    }

    /// All per-step data present with the right sizes and finite.
    fn input_ok(&self, i: &MpcInput) -> bool {
        let m = self.model();
        let sized = [
            (i.x0, m.a.nrows()),
            (i.w, m.e.ncols()),
            (i.u_prev, m.b.ncols()),
            (i.y_ref, m.c.nrows()),
            (i.u_offset, m.b.ncols()),
        ];
        sized
            .iter()
            .all(|(v, n)| v.len() == *n && v.iter().all(|x| x.is_finite()))
    }
}
