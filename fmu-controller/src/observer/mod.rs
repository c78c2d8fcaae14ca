//! Disturbance observer (DOB), paper eqs. 25-30, with the design choices of the control design.
//!
//! Augmented model (eq. 26) with a constant disturbance model (eq. 25 with A_w = 0):
//! z = [beta, r, phi, p, F_w / S_F, theta], S_F = 1000 N (F_w in kN: with F_w in N the
//! observability matrix spans ten decades and the placement is ill-conditioned),
//!
//!   z' = A_a z + B_a u,   A_a = [[A, B_w,F S_F, B_w,theta], [0, 0]],   B_a = [B; 0]
//!   y  = C_a z + D_a u,   C_a = [C_m, D_w,m,F S_F, D_w,m,theta],       D_a = D_m
//!
//! with the measurements y = [p, phi, r, a_y] (roll rate, roll angle, yaw rate, lateral
//! acceleration; the pair is observable, checked by rank before any design) and u all four
//! actuator inputs [delta_f, delta_r, T_rl, T_rr] (so the same observer serves AFS and ARS+DBC;
//! in ARS+DBC delta_f is the driver's measured steer).
//!
//! Observer (eq. 28, written with the gain L = -M):
//! z_hat' = A_a z_hat + B_a u + L (y - C_a z_hat - D_a u), error dynamics e' = (A_a - L C_a) e
//! (eq. 30). L is placed at Table 1's six poles, -18 +- 6j, -15 +- 5j, -13 +- 4j (the table lists
//! five values; its missing conjugate -13 + 4j is added; 6 states, 6 poles, no extra pole
//! needed), by [`place::place`] on the dual pair.
//!
//! Discretization: the observer runs once per communication step h, as a discrete predictor
//! observer on the exact ZOH model of the step (u held over the step):
//! z_hat+ = A_d z_hat + B_d u + L_h (y - C_a z_hat - D_a u_y), (A_d, B_d) = c2d(A_a, B_a, h),
//! with L_h placed so that eig(A_d - L_h C_a) = exp(lambda_i h) for the Table 1 poles lambda_i:
//! the same continuous-time error dynamics whatever the importer's step size (gains are cached
//! per step size). `u_y` is the input in effect when y was measured (the previous command), since
//! a_y has a direct feedthrough from the steer.
//!
//! P_b = theta'' (eq. 6): not an observer state. It is formed outside as the filtered second
//! derivative of the bank estimate, P_b_hat = s^2 / (tau s + 1)^2 theta_hat ([`PbFilter`]), and
//! enters only the compensation (qf_pb_gain, eqs. 38/40). (Tried and dropped: theta as a triple
//! integrator theta''' = 0, which turns the sensors' constant biases into bank errors of tens of
//! degrees, and P_b as a Gauss-Markov state, which separated it from theta worse than no model.)
//!
//! Optional ([`ObsOptions::gyro_bias`], default off): a constant roll-rate sensor bias state
//! (p_meas = p + b_p; extra real pole obs_pole_bias). A roll-angle bias is not observable next
//! to F_w and theta with these sensors (rank 7 of 8), so the paper's 0.1 deg mean on the roll
//! angle remains in the estimates.

pub mod abs_roll;
pub mod kalman;
pub mod place;
mod states;

pub use states::{ObsOptions, FW_SCALE, NZ};

use crate::c2d::c2d;
use crate::inplace::{copy_vec, mul_into};
use crate::linear_model::{LinearModel, NU, NX, NY};
use kalman::{predictor_gain, KalmanNoise};
use nalgebra::{Complex, DMatrix, DVector};
use place::{controllability_matrix, controllability_rank, place};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Observability matrix [C; C A; ...; C A^{n-1}].
pub fn observability_matrix(a: &DMatrix<f64>, c: &DMatrix<f64>) -> DMatrix<f64> {
    controllability_matrix(&a.transpose(), &c.transpose()).transpose()
}

/// Communication steps shorter than this [s] only propagate the Kalman observer's estimate
/// (no measurement update; the next longer step uses the measurement). Below it the filter's
/// DARE is at the limit of double precision: its closed loop A_d - L C has eigenvalues within
/// 1e-10 of 1 and rounds to unstable from h = 1e-10 s on (fmi2DoStep then failed), while a
/// 10 ns step moves the estimate by about 1e-8 of its rate of change, so skipping the update
/// loses nothing.
pub const KALMAN_MIN_STEP: f64 = 1e-8;

/// The continuous observer design (eqs. 26-30).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObserverDesign {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub c: DMatrix<f64>,
    pub d: DMatrix<f64>,
    /// Observer gain L (NZ x NY): eig(A_a - L C_a) = the requested poles.
    pub l: DMatrix<f64>,
    /// The requested poles (re, im) (empty for a Kalman design).
    pub poles: Vec<(f64, f64)>,
    pub opts: ObsOptions,
    /// Kalman design ([`kalman`]): the gain of each step size comes from these noise
    /// intensities instead of the poles (`l` is then unused and zero).
    #[serde(default)]
    pub kalman: Option<KalmanNoise>,
}

impl ObserverDesign {
    /// The augmented pair of eqs. 26-27 for the model `lm` with the states of `opts` (the gyro
    /// bias: a constant b_p on the roll-rate measurement, p_meas = p + b_p).
    pub fn augmented(
        lm: &LinearModel,
        opts: ObsOptions,
    ) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
        if opts.abs_roll {
            return abs_roll::augmented(lm, opts);
        }
        let nz = opts.nz();
        let mut a = DMatrix::zeros(nz, nz);
        a.view_mut((0, 0), (NX, NX)).copy_from(&lm.a);
        a.view_mut((0, NX), (NX, 1))
            .copy_from(&(lm.bw.column(0) * FW_SCALE));
        a.view_mut((0, NX + 1), (NX, 1)).copy_from(&lm.bw.column(1));
        let mut b = DMatrix::zeros(nz, NU);
        b.view_mut((0, 0), (NX, NU)).copy_from(&lm.b);
        let mut c = DMatrix::zeros(NY, nz);
        c.view_mut((0, 0), (NY, NX)).copy_from(&lm.c_meas);
        c.view_mut((0, NX), (NY, 1))
            .copy_from(&(lm.dw_meas.column(0) * FW_SCALE));
        c.view_mut((0, NX + 1), (NY, 1))
            .copy_from(&lm.dw_meas.column(1));
        if let Some(i) = opts.i_bias() {
            c[(0, i)] = 1.0;
        }
        (a, b, c, lm.d_meas.clone())
    }

    /// Design the observer: observability check, then pole placement.
    /// `poles` must hold one pole per augmented state (`opts.nz()`).
    pub fn new(
        lm: &LinearModel,
        poles: &[(f64, f64)],
        opts: ObsOptions,
    ) -> Result<ObserverDesign, String> {
        let (a, b, c, d) = Self::augmented(lm, opts);
        let nz = a.nrows();
        let r = controllability_rank(&a.transpose(), &c.transpose());
        if r < nz {
            return Err(format!(
                "disturbance observer: the augmented pair (A_a, C_a) with measurements \
                 [p, phi, r, a_y] is not observable (rank {r} < {nz})"
            ));
        }
        let pc: Vec<Complex<f64>> = poles.iter().map(|&(re, im)| Complex::new(re, im)).collect();
        let k = place(&a.transpose(), &c.transpose(), &pc)
            .map_err(|e| format!("disturbance observer: {e}"))?;
        Ok(ObserverDesign {
            a,
            b,
            c,
            d,
            l: k.transpose(),
            poles: poles.to_vec(),
            opts,
            kalman: None,
        })
    }

    /// A Kalman design ([`kalman`]) of the absolute-roll model: observability check, the
    /// gains come per step size from [`Self::discretize`].
    pub fn with_kalman(
        lm: &LinearModel,
        opts: ObsOptions,
        noise: KalmanNoise,
    ) -> Result<ObserverDesign, String> {
        if !opts.abs_roll {
            return Err(
                "the Kalman observer needs the absolute-roll model (obs_model 1 or 2)".into(),
            );
        }
        noise.validate()?;
        let (a, b, c, d) = Self::augmented(lm, opts);
        let nz = a.nrows();
        let r = controllability_rank(&a.transpose(), &c.transpose());
        if r < nz {
            return Err(format!(
                "disturbance observer: the augmented pair (A_a, C_a) with measurements \
                 [p, phi, r, a_y] is not observable (rank {r} < {nz})"
            ));
        }
        Ok(ObserverDesign {
            l: DMatrix::zeros(nz, c.nrows()),
            a,
            b,
            c,
            d,
            poles: Vec::new(),
            opts,
            kalman: Some(noise),
        })
    }

    /// The continuous process-noise intensity W of the Kalman design (diagonal: beta, r, p_abs,
    /// F_w in kN, theta'' and the gyro bias, a slow random walk: a noise-free constant would get
    /// a gain that vanishes, and a mean of 0.1 deg/s then reads as 0.7-0.9 deg of bank).
    fn process_noise(&self, n: &KalmanNoise) -> DMatrix<f64> {
        let nz = self.a.nrows();
        let mut w = DMatrix::zeros(nz, nz);
        w[(0, 0)] = n.q_beta;
        w[(1, 1)] = n.q_yaw;
        w[(3, 3)] = n.q_roll;
        w[(NX, NX)] = n.q_wind;
        if let Some(i) = self.opts.i_bank_accel() {
            w[(i, i)] = n.q_bank;
        }
        if let Some(i) = self.opts.i_bias() {
            w[(i, i)] = n.q_gyro_bias;
        }
        w
    }

    /// The observer poles for `opts`: Table 1's three (re, im) pairs (re +- j im each), the
    /// real bank-rate and bank-acceleration poles (absolute-roll model) and the real gyro-bias
    /// pole if used, in the order of the states.
    pub fn pole_list(pairs: &[(f64, f64); 3], opts: ObsOptions, bias_pole: f64) -> Vec<(f64, f64)> {
        let mut v: Vec<(f64, f64)> = pairs
            .iter()
            .flat_map(|&(re, im)| [(re, im), (re, -im)])
            .collect();
        if opts.abs_roll {
            v.push((opts.bank_rate_pole, 0.0));
            v.push((opts.bank_accel_pole, 0.0));
        }
        if opts.gyro_bias {
            v.push((bias_pole, 0.0));
        }
        v
    }

    /// Discrete predictor observer for the step h: (A_d, B_d, L_h) with
    /// eig(A_d - L_h C_a) = exp(lambda_i h).
    pub fn discretize(&self, h: f64) -> Result<DiscreteObserver, String> {
        let (ad, bd) = c2d(&self.a, &self.b, h);
        if let Some(noise) = &self.kalman {
            if h < KALMAN_MIN_STEP {
                // propagate only: the measurement is used at the next longer step
                let l = DMatrix::zeros(self.a.nrows(), self.c.nrows());
                return Ok(DiscreteObserver {
                    h_bits: h.to_bits(),
                    ad,
                    bd,
                    l,
                });
            }
            let w = self.process_noise(noise);
            let r = DMatrix::from_diagonal(&DVector::from_iterator(
                noise.sigma.len(),
                noise.sigma.iter().map(|s| s * s),
            ));
            let l = predictor_gain(&self.a, &ad, &self.c, &w, &r, h)?;
            return Ok(DiscreteObserver {
                h_bits: h.to_bits(),
                ad,
                bd,
                l,
            });
        }
        // Placement in the delta-operator form: eig(A_d - L C) = z  <=>
        // eig((A_d - I)/h - (L/h) C) = (z - 1)/h. For small h the z's cluster near 1 and a direct
        // placement loses digits to that cluster; (A_d - I)/h = A_a (1/h) int_0^h e^{A_a s} ds is
        // close to A_a, as well conditioned as the continuous problem.
        let nz = self.a.nrows();
        let (_, gam) = c2d(&self.a, &DMatrix::identity(nz, nz), h);
        let a_delta = &self.a * gam / h;
        let pd: Vec<Complex<f64>> = self
            .poles
            .iter()
            .map(|&(re, im)| {
                let s = Complex::new(re, im) * h;
                // (e^s - 1)/h without cancellation: e^s - 1 = 2 e^{s/2} sinh(s/2)
                (s * 0.5).exp() * (s * 0.5).sinh() * 2.0 / h
            })
            .collect();
        let k = place(&a_delta.transpose(), &self.c.transpose(), &pd)
            .map_err(|e| format!("disturbance observer (step {h} s): {e}"))?;
        Ok(DiscreteObserver {
            h_bits: h.to_bits(),
            ad,
            bd,
            l: k.transpose() * h,
        })
    }
}

/// Discrete observers kept per instance (step sizes in use; the oldest is dropped).
pub const CACHE_SIZE: usize = 4;

/// The discrete observer for one step size.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DiscreteObserver {
    pub h_bits: u64,
    pub ad: DMatrix<f64>,
    pub bd: DMatrix<f64>,
    pub l: DMatrix<f64>,
}

/// Second-derivative filter P_b_hat = s^2 / (tau s + 1)^2 theta_hat.
/// Realisation (a = 1/tau): q1' = q2, q2' = -a^2 q1 - 2 a q2 + theta,
/// P_b = a^2 (theta - a^2 q1 - 2 a q2), since s^2/(s + a)^2 = 1 - (2 a s + a^2)/(s + a)^2.
/// Discretized exactly for an input linear between two steps (first-order hold: the direct
/// feedthrough a^2 theta would otherwise turn the ZOH staircase into spikes), by Van Loan's
/// exp([[A, B, 0], [0, 0, 1], [0, 0, 0]] h) = [[Phi, G0, G1], ...]:
/// q+ = Phi q + G0 theta_k + G1 (theta_{k+1} - theta_k) / h.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PbFilter {
    tau: f64,
    q: [f64; 2],
    theta_prev: f64,
    out: f64,
    cache: Option<PbCache>,
}

/// (step bits, Phi, G0, G1) of the P_b filter for one step size.
type PbCache = (u64, [f64; 4], [f64; 2], [f64; 2]);

impl PbFilter {
    pub fn new(tau: f64) -> PbFilter {
        PbFilter {
            tau,
            q: [0.0; 2],
            theta_prev: 0.0,
            out: 0.0,
            cache: None,
        }
    }

    /// Advance by h to the new input value `theta`; returns P_b_hat at the end of the step.
    pub fn step(&mut self, theta: f64, h: f64) -> f64 {
        let a = 1.0 / self.tau;
        let key = h.to_bits();
        let (phi, g0, g1) = match self.cache {
            Some((k, p, g0, g1)) if k == key => (p, g0, g1),
            _ => {
                // a fixed-size 4 x 4 (on the stack: a new step size does not allocate)
                let mut m = nalgebra::Matrix4::zeros();
                m[(0, 1)] = h;
                m[(1, 0)] = -a * a * h;
                m[(1, 1)] = -2.0 * a * h;
                m[(1, 2)] = h;
                m[(2, 3)] = h;
                let e = m.exp();
                let p = [e[(0, 0)], e[(0, 1)], e[(1, 0)], e[(1, 1)]];
                let g0 = [e[(0, 2)], e[(1, 2)]];
                // the (0..2, 3) block multiplies the input slope times h
                let g1 = [e[(0, 3)] / h, e[(1, 3)] / h];
                self.cache = Some((key, p, g0, g1));
                (p, g0, g1)
            }
        };
        let q = self.q;
        let t0 = self.theta_prev;
        let dth = theta - t0;
        self.q = [
            phi[0] * q[0] + phi[1] * q[1] + g0[0] * t0 + g1[0] * dth,
            phi[2] * q[0] + phi[3] * q[1] + g0[1] * t0 + g1[1] * dth,
        ];
        self.theta_prev = theta;
        self.out = a * a * (theta - a * a * self.q[0] - 2.0 * a * self.q[1]);
        self.out
    }

    pub fn value(&self) -> f64 {
        self.out
    }
}

/// Largest augmented state dimension ([`ObsOptions::nz`]: absolute roll and the gyro bias).
pub const NZ_MAX: usize = NZ + 3;

/// The running observer: design, state and the per-step-size cache. The design and the discrete
/// observers are immutable once made and shared (`Arc`) between the instance, its step backup
/// and saved FMU states, so copying a `Dob` ([`Clone::clone_from`]) does not allocate.
#[derive(Debug, PartialEq, Serialize, Deserialize)]
pub struct Dob {
    pub design: Arc<ObserverDesign>,
    z: DVector<f64>,
    cache: Vec<Arc<DiscreteObserver>>,
    pb: PbFilter,
}

impl Clone for Dob {
    fn clone(&self) -> Self {
        Dob {
            design: self.design.clone(),
            z: self.z.clone(),
            cache: self.cache.clone(),
            pb: self.pb.clone(),
        }
    }

    /// Into the existing buffers (the FMI layer's per-step backup): no allocation when the
    /// lengths agree.
    fn clone_from(&mut self, source: &Self) {
        let Dob {
            design,
            z,
            cache,
            pb,
        } = source;
        self.design.clone_from(design);
        copy_vec(&mut self.z, z);
        self.cache.clone_from(cache);
        self.pb.clone_from(pb);
    }
}

impl Dob {
    pub fn new(design: impl Into<Arc<ObserverDesign>>, pb_tau: f64) -> Dob {
        let design = design.into();
        let nz = design.a.nrows();
        Dob {
            design,
            z: DVector::zeros(nz),
            cache: Vec::with_capacity(CACHE_SIZE),
            pb: PbFilter::new(pb_tau),
        }
    }

    /// Replace the design (gain scheduling) and keep the estimate.
    pub fn redesign(&mut self, design: ObserverDesign) {
        if design.a.nrows() != self.z.len() {
            self.z = DVector::zeros(design.a.nrows());
        }
        self.design = Arc::new(design);
        self.cache.clear();
    }

    /// Restart the estimate from zero (the P_b filter too), keeping the design and the discrete
    /// observers already made: the same as a new `Dob` of the same design, without redesigning.
    pub fn restart(&mut self, pb_tau: f64) {
        self.z.fill(0.0);
        self.pb = PbFilter::new(pb_tau);
    }

    /// Estimated roll-rate sensor bias (0 without the bias state) [rad/s].
    pub fn gyro_bias(&self) -> f64 {
        self.design.opts.i_bias().map(|i| self.z[i]).unwrap_or(0.0)
    }

    /// The discrete observer for step h (designed on first use, then cached).
    pub fn discrete(&mut self, h: f64) -> Result<&DiscreteObserver, String> {
        let key = h.to_bits();
        let idx = match self.cache.iter().position(|d| d.h_bits == key) {
            Some(i) => i,
            None => {
                let d = self.design.discretize(h)?;
                if self.cache.len() >= CACHE_SIZE {
                    self.cache.remove(0);
                }
                self.cache.push(Arc::new(d));
                self.cache.len() - 1
            }
        };
        Ok(&self.cache[idx])
    }

    /// One communication step of length h: `u` (4) is applied over the step, `y` (4) was
    /// measured at its start while `u_y` was in effect.
    pub fn step(
        &mut self,
        u: &DVector<f64>,
        u_y: &DVector<f64>,
        y: &DVector<f64>,
        h: f64,
    ) -> Result<(), String> {
        let slice4 = |v: &DVector<f64>| -> [f64; 4] {
            let mut a = [0.0; 4];
            a.copy_from_slice(&v.as_slice()[..4]);
            a
        };
        self.step_with(&slice4(u), &slice4(u_y), &slice4(y), h)
    }

    /// [`Dob::step`] on arrays, without heap allocation once the discrete observer for `h` is
    /// made: z+ = A_d z + B_d u + L (y - C z - D u_y), in nalgebra's kernels on stack buffers
    /// (the same bits as the matrix expression).
    pub fn step_with(
        &mut self,
        u: &[f64; NU],
        u_y: &[f64; NU],
        y: &[f64; NY],
        h: f64,
    ) -> Result<(), String> {
        let nz = self.z.len();
        let innov = self.innovation_of(y, u_y);
        let mut z = [0.0; NZ_MAX];
        z[..nz].copy_from_slice(self.z.as_slice());
        let d = self.discrete(h)?;
        let (mut t1, mut t2, mut t3) = ([0.0; NZ_MAX], [0.0; NZ_MAX], [0.0; NZ_MAX]);
        mul_into(&d.ad, &z[..nz], &mut t1);
        mul_into(&d.bd, u, &mut t2);
        mul_into(&d.l, &innov, &mut t3);
        let mut znew = [0.0; NZ_MAX];
        for i in 0..nz {
            znew[i] = t1[i] + t2[i] + t3[i];
        }
        if znew[..nz].iter().all(|v| v.is_finite()) {
            self.z.as_mut_slice().copy_from_slice(&znew[..nz]);
        } else {
            return Err("disturbance observer diverged (non-finite estimate)".into());
        }
        let theta = self.z[NX + 1];
        self.pb.step(theta, h);
        Ok(())
    }

    /// The innovation y - C_a z_hat - D_a u_y of a measurement `y` taken while `u_y` was in
    /// effect (what [`Dob::step`] corrects with), per sensor [p, phi, r, a_y].
    pub fn innovation(&self, y: &DVector<f64>, u_y: &DVector<f64>) -> DVector<f64> {
        let mut a = [0.0; 4];
        let mut b = [0.0; 4];
        a.copy_from_slice(&y.as_slice()[..4]);
        b.copy_from_slice(&u_y.as_slice()[..4]);
        DVector::from_column_slice(&self.innovation_of(&a, &b))
    }

    /// [`Dob::innovation`] on arrays, without heap allocation.
    pub fn innovation_of(&self, y: &[f64; NY], u_y: &[f64; NU]) -> [f64; NY] {
        let (mut cz, mut du) = ([0.0; NY], [0.0; NY]);
        mul_into(&self.design.c, self.z.as_slice(), &mut cz);
        mul_into(&self.design.d, u_y, &mut du);
        let mut nu = [0.0; NY];
        for i in 0..NY {
            nu[i] = y[i] - cz[i] - du[i];
        }
        nu
    }

    /// Estimated vehicle state [beta, r, phi, p] (roll relative to the road).
    /// With the absolute-roll model (`obs_model` = 1) the roll states are returned relative to
    /// the road, phi = phi_abs + theta, p = p_abs + theta' (the coordinates of the linear model
    /// that LQC, MPC and the LTR formula use).
    pub fn x_hat(&self) -> DVector<f64> {
        DVector::from_column_slice(&self.x_hat_of())
    }

    /// [`Dob::x_hat`] as an array (no heap).
    pub fn x_hat_of(&self) -> [f64; NX] {
        let mut x = [0.0; NX];
        x.copy_from_slice(&self.z.as_slice()[..NX]);
        if let Some(i) = self.design.opts.i_bank_rate() {
            x[2] += self.z[NX + 1];
            x[3] += self.z[i];
        }
        x
    }

    /// Estimated bank rate theta' [rad/s] (absolute-roll model; 0 otherwise).
    pub fn bank_rate(&self) -> f64 {
        self.design
            .opts
            .i_bank_rate()
            .map(|i| self.z[i])
            .unwrap_or(0.0)
    }

    /// Estimated disturbances [F_w (N), theta (rad), P_b (rad/s^2)] (P_b: the filtered second
    /// derivative of theta_hat; with the absolute-roll model its own state theta'').
    pub fn w_hat(&self) -> DVector<f64> {
        DVector::from_column_slice(&self.w_hat_of())
    }

    /// [`Dob::w_hat`] as an array (no heap).
    pub fn w_hat_of(&self) -> [f64; 3] {
        let pb = match self.design.opts.i_bank_accel() {
            Some(i) => self.z[i],
            None => self.pb.value(),
        };
        [self.z[NX] * FW_SCALE, self.z[NX + 1], pb]
    }

    /// The raw augmented estimate.
    pub fn z(&self) -> &DVector<f64> {
        &self.z
    }
}

#[cfg(test)]
mod tests {
    use super::place::{eigenvalues, max_eig_mismatch, rank};
    use super::*;
    use crate::vehicle::Vehicle;

    const PAPER: ObsOptions = ObsOptions {
        gyro_bias: false,
        abs_roll: false,
        bank_rate_tau: 0.0,
        bank_rate_pole: -8.0,
        bank_accel_pole: -9.0,
        imu: false,
    };
    const ALL: [ObsOptions; 2] = [
        PAPER,
        ObsOptions {
            gyro_bias: true,
            ..PAPER
        },
    ];

    fn poles(o: ObsOptions) -> Vec<(f64, f64)> {
        ObserverDesign::pole_list(&[(-18.0, 6.0), (-15.0, 5.0), (-13.0, 4.0)], o, -10.0)
    }

    fn table1() -> Vec<(f64, f64)> {
        poles(PAPER)
    }

    fn lm() -> LinearModel {
        LinearModel::new(&Vehicle::default_truck(), 55.0 / 3.6).unwrap()
    }

    #[test]
    fn augmented_pair_is_observable_and_drops_rank_without_ay_and_yaw() {
        let (a, _, c, _) = ObserverDesign::augmented(&lm(), ObsOptions::default());
        assert_eq!(rank(&observability_matrix(&a, &c), 1e-10), NZ);
        // with the roll sensors only the constant wind and bank cannot be told apart
        let c2 = c.rows(0, 2).into_owned();
        assert!(rank(&observability_matrix(&a, &c2), 1e-10) < NZ);
        let bad = DMatrix::zeros(NY, NZ);
        assert!(rank(&observability_matrix(&a, &bad), 1e-10) < NZ);
    }

    #[test]
    fn unobservable_measurements_are_refused_with_a_clear_error() {
        let mut m = lm();
        // drop the yaw-rate and lateral-acceleration sensors
        m.c_meas.row_mut(2).fill(0.0);
        m.c_meas.row_mut(3).fill(0.0);
        m.d_meas.fill(0.0);
        m.dw_meas.fill(0.0);
        let err = ObserverDesign::new(&m, &table1(), PAPER).unwrap_err();
        assert!(err.contains("not observable"), "{err}");
    }

    #[test]
    fn observer_eigenvalues_equal_table1_poles() {
        for o in ALL {
            check_eigenvalues(&poles(o), o);
        }
    }

    fn check_eigenvalues(poles: &[(f64, f64)], o: ObsOptions) {
        let d = ObserverDesign::new(&lm(), poles, o).unwrap();
        assert_eq!(d.a.nrows(), poles.len());
        let want: Vec<Complex<f64>> = poles.iter().map(|&(r, i)| Complex::new(r, i)).collect();
        let eig = eigenvalues(&(&d.a - &d.l * &d.c));
        for w in &want {
            let best = eig
                .iter()
                .map(|e| (e - w).norm())
                .fold(f64::INFINITY, f64::min);
            eprintln!("continuous: pole {w}: off by {best:e}");
            assert!(
                best <= 1e-6 * w.norm(),
                "pole {w}: nearest eigenvalue off by {best:e}"
            );
        }
        // the discrete observer has exp(lambda h) for any step h, i.e. ln(z)/h = lambda
        for h in [0.01, 0.0037, 0.05] {
            let dd = d.discretize(h).unwrap();
            let eig = eigenvalues(&(&dd.ad - &dd.l * &d.c));
            let s: Vec<Complex<f64>> = eig.iter().map(|z| z.ln() / h).collect();
            for w in &want {
                let best = s
                    .iter()
                    .map(|e| (e - w).norm())
                    .fold(f64::INFINITY, f64::min);
                eprintln!("h {h}, pole {w}: ln(z)/h off by {best:e}");
                assert!(best <= 1e-6 * w.norm(), "h {h}, pole {w}: off by {best:e}");
            }
            let wz: Vec<Complex<f64>> = want.iter().map(|p| (p * h).exp()).collect();
            let mis = max_eig_mismatch(&eig, &wz);
            eprintln!("h {h}: max |z - exp(lambda h)| = {mis:e}");
            assert!(mis < 1e-7, "{mis:e}");
        }
    }

    /// The observer converges to a constant wind and bank on the linear model (a test of the
    /// whole chain: augmented model, gain, discretization, state update).
    #[test]
    fn converges_on_the_linear_model() {
        for o in ALL {
            converges(o);
        }
    }

    fn converges(o: ObsOptions) {
        let m = lm();
        let d = ObserverDesign::new(&m, &poles(o), o).unwrap();
        let mut dob = Dob::new(d, 0.05);
        let gyro = if o.gyro_bias {
            0.1f64.to_radians()
        } else {
            0.0
        };
        let h = 0.01;
        let (ad, bd) = c2d(&m.a, &m.bw, h);
        let (_, bu) = c2d(&m.a, &m.b, h);
        let w = DVector::from_column_slice(&[20_000.0, 0.03, 0.0]);
        let mut u_old: DVector<f64> = DVector::zeros(NU);
        let mut x = DVector::zeros(NX);
        for k in 0..300 {
            // y at t_k is measured with the input of the previous step in effect
            let mut y = &m.c_meas * &x + &m.d_meas * &u_old + &m.dw_meas * &w;
            y[0] += gyro;
            let mut u = DVector::zeros(NU);
            u[0] = 0.01 * ((k as f64) * 0.05).sin();
            dob.step(&u, &u_old, &y, h).unwrap();
            x = &ad * &x + &bd * &w + &bu * &u;
            u_old = u;
        }
        let wh = dob.w_hat();
        assert!(
            (wh[0] - w[0]).abs() < 1e-3 * w[0],
            "F_w {} vs {}",
            wh[0],
            w[0]
        );
        assert!((wh[1] - w[1]).abs() < 1e-5, "theta {} vs {}", wh[1], w[1]);
        assert!((dob.x_hat() - &x).norm() < 1e-6);
        assert!(
            (dob.gyro_bias() - gyro).abs() < 1e-8,
            "bias {}",
            dob.gyro_bias()
        );
    }

    /// P_b filter: for theta = c t^2 / 2 (theta'' = c) the output settles at c.
    #[test]
    fn pb_filter_recovers_second_derivative() {
        let mut f = PbFilter::new(0.05);
        let c = 0.3;
        let h = 0.001;
        let mut out = 0.0;
        for k in 0..3000 {
            let t = (k as f64 + 0.5) * h;
            out = f.step(c * t * t / 2.0, h);
        }
        assert!((out - c).abs() < 0.01 * c, "{out}");
    }

    /// The absolute-roll model ([`super::abs_roll`]) through the whole observer: design,
    /// discretization and state update.
    mod abs_roll_model {
        use super::super::abs_roll::augmented;
        use super::super::abs_roll::tests::{lm, opts};
        use super::super::place::{controllability_rank, eigenvalues};
        use super::super::*;
        use crate::c2d::c2d;
        use crate::vehicle::G;
        use nalgebra::{Complex, DMatrix, DVector};

        #[test]
        fn observable_and_poles_placed() {
            let m = lm();
            for o in [opts(0.0, false), opts(1.0, false), opts(1.0, true)] {
                let (a, _, c, _) = augmented(&m, o);
                // (scaled test of the design: A / |A|, unit-norm measurement rows)
                assert_eq!(controllability_rank(&a.transpose(), &c.transpose()), o.nz());
                // PBH at s = 0 (the disturbance modes): full column rank, smallest singular value
                let mut pbh = DMatrix::zeros(o.nz() + NY, o.nz());
                pbh.view_mut((0, 0), (o.nz(), o.nz())).copy_from(&a);
                pbh.view_mut((o.nz(), 0), (NY, o.nz())).copy_from(&c);
                let sv = pbh.svd(false, false).singular_values;
                eprintln!("{o:?}: PBH(0) singular values {:?}", sv.as_slice());
                assert!(sv.min() > 1e-6 * sv.max());
                let poles = ObserverDesign::pole_list(
                    &[(-18.0, 6.0), (-15.0, 5.0), (-13.0, 4.0)],
                    o,
                    -10.0,
                );
                assert_eq!(poles.len(), o.nz());
                let d = ObserverDesign::new(&m, &poles, o).unwrap();
                let eig = eigenvalues(&(&d.a - &d.l * &d.c));
                for &(re, im) in &poles {
                    let w = Complex::new(re, im);
                    let best = eig
                        .iter()
                        .map(|e| (e - w).norm())
                        .fold(f64::INFINITY, f64::min);
                    assert!(best <= 1e-6 * w.norm(), "{o:?}: pole {w} off by {best:e}");
                }
                let dd = d.discretize(0.01).unwrap();
                let eig = eigenvalues(&(&dd.ad - &dd.l * &d.c));
                for &(re, im) in &poles {
                    let w = (Complex::new(re, im) * 0.01).exp();
                    let best = eig
                        .iter()
                        .map(|e| (e - w).norm())
                        .fold(f64::INFINITY, f64::min);
                    assert!(best < 1e-7, "{o:?}: discrete pole {w} off by {best:e}");
                }
            }
        }

        /// The Kalman design (obs_model 2, obs_gain 1) with the default noise: a stable filter that
        /// converges on the linear truck with a truck's sensors to the true wind and bank.
        #[test]
        fn kalman_design_converges_on_the_linear_model() {
            let s = crate::settings::Settings::defaults().unwrap();
            let m = lm();
            let o = ObsOptions {
                imu: true,
                ..opts(s.obs_bank_rate_tau, s.obs_roll_rate_bias)
            };
            let d = ObserverDesign::with_kalman(&m, o, s.kalman).unwrap();
            let h = 0.01;
            let dd = d.discretize(h).unwrap();
            let rho = eigenvalues(&(&dd.ad - &dd.l * &d.c))
                .iter()
                .map(|z| z.norm())
                .fold(0.0, f64::max);
            eprintln!("Kalman: spectral radius {rho}, L = {}", dd.l);
            assert!(rho < 1.0);
            let mut dob = Dob::new(d, 0.05);
            let (ad, bw) = c2d(&m.a, &m.bw, h);
            let (_, bu) = c2d(&m.a, &m.b, h);
            let w = DVector::from_column_slice(&[20_000.0, 0.03, 0.0]);
            let mut x = DVector::zeros(NX);
            let mut u_old = DVector::zeros(NU);
            // a gyro with a bias of 0.1 deg/s, which the filter learns
            let gyro = 0.1f64.to_radians();
            for k in 0..3000 {
                let mut y = &m.c_meas * &x + &m.d_meas * &u_old + &m.dw_meas * &w;
                y[3] += G * (x[2] - w[1]);
                y[0] += gyro;
                let mut u = DVector::zeros(NU);
                u[0] = 0.01 * ((k as f64) * 0.05).sin();
                dob.step(&u, &u_old, &y, h).unwrap();
                x = &ad * &x + &bw * &w + &bu * &u;
                u_old = u;
            }
            let wh = dob.w_hat();
            eprintln!("w_hat {wh}, gyro bias {}", dob.gyro_bias());
            assert!((wh[0] - w[0]).abs() < 1e-3 * w[0], "F_w {}", wh[0]);
            // 30 s after a bank step at t = 0 (the filter's slowest mode has a time constant of
            // about 80 s: the split of a constant bank between theta and the gyro bias)
            assert!((wh[1] - w[1]).abs() < 2e-4, "theta {}", wh[1]);
            assert!(
                (dob.gyro_bias() - gyro).abs() < 0.05 * gyro,
                "{}",
                dob.gyro_bias()
            );
        }

        /// On the linear truck (plant-sign P_b) with a constant wind and bank the absolute-roll
        /// observer converges to the true disturbances and the relative state (whole chain: model,
        /// gain, discretization, state update, conversion back to relative coordinates).
        #[test]
        fn converges_on_the_linear_model() {
            let m = lm();
            let h = 0.01;
            let pairs = [(-18.0, 6.0), (-15.0, 5.0), (-13.0, 4.0)];
            let imu = ObsOptions {
                imu: true,
                ..opts(0.5, false)
            };
            for o in [opts(0.0, false), opts(0.5, false), opts(0.5, true), imu] {
                let d = ObserverDesign::new(&m, &ObserverDesign::pole_list(&pairs, o, -10.0), o)
                    .unwrap();
                let mut dob = Dob::new(d, 0.05);
                let (ad, bw) = c2d(&m.a, &m.bw, h);
                let (_, bu) = c2d(&m.a, &m.b, h);
                let w = DVector::from_column_slice(&[20_000.0, 0.03, 0.0]);
                let gyro = if o.gyro_bias { 0.002 } else { 0.0 };
                let mut x = DVector::zeros(NX);
                let mut u_old = DVector::zeros(NU);
                for k in 0..400 {
                    let mut y = &m.c_meas * &x + &m.d_meas * &u_old + &m.dw_meas * &w;
                    y[0] += gyro;
                    if o.imu {
                        // specific force: + g (phi - theta); the bank is constant, so the absolute
                        // roll rate equals the relative one
                        y[3] += G * (x[2] - w[1]);
                    }
                    let mut u = DVector::zeros(NU);
                    u[0] = 0.01 * ((k as f64) * 0.05).sin();
                    dob.step(&u, &u_old, &y, h).unwrap();
                    x = &ad * &x + &bw * &w + &bu * &u;
                    u_old = u;
                }
                let wh = dob.w_hat();
                assert!((wh[0] - w[0]).abs() < 1e-3 * w[0], "{o:?}: F_w {}", wh[0]);
                assert!((wh[1] - w[1]).abs() < 1e-6, "{o:?}: theta {}", wh[1]);
                assert!(wh[2].abs() < 1e-6 && dob.bank_rate().abs() < 1e-6, "{o:?}");
                assert!((dob.x_hat() - &x).norm() < 1e-6, "{o:?}");
            }
        }
    }
}
