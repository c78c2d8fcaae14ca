//! Condensed output prediction over the horizon (the "condensing" step of a linear MPC).
//!
//! With the discrete model of the paper's eq. 39 (extended by the disturbance terms of eq. 44),
//!
//! ```text
//! x(k+1) = A x(k) + B u(k) + E w,      y(k) = C x(k) + D u(k) + F w,
//! ```
//!
//! and `w` held constant over the horizon, induction on `i` gives for `i = 1..Hp`
//!
//! ```text
//! x(k+i) = A^i x0 + sum_{j=0}^{i-1} A^{i-1-j} (B u(k+j) + E w)
//! y(k+i) = C A^i x0 + sum_{j=0}^{i-1} C A^{i-1-j} B u(k+j) + D u(k+i)
//!          + (sum_{m=0}^{i-1} C A^m E + F) w.
//! ```
//!
//! The decision variable holds the inputs `u(k) .. u(k+Hc-1)`; from `Hc` to `Hp` the input is held at its
//! last move, `u(k+j) = u(k+min(j, Hc-1))`. Stacking `Y = [y(k+1); ..; y(k+Hp)]` and
//! `U = [u(k); ..; u(k+Hc-1)]` gives the affine map
//!
//! ```text
//! Y = Phi x0 + G U + Psi w
//! ```
//!
//! where block `(i, min(j, Hc-1))` of `G` accumulates `C A^{i-1-j} B` for every `j < i`, plus the direct
//! feedthrough `D` in block `(i, min(i, Hc-1))`.

use nalgebra::DMatrix;

use super::PredictionModel;

/// Stacked prediction `Y = phi x0 + g U + psi w` over `hp` steps (row block `i-1` is `y(k+i)`).
#[derive(Clone, Debug)]
pub struct Prediction {
    /// `(hp*ny) x nx`: block `i-1` is `C A^i`.
    pub phi: DMatrix<f64>,
    /// `(hp*ny) x (hc*nu)`: the input-to-output map with the hold from `Hc` to `Hp`.
    pub g: DMatrix<f64>,
    /// `(hp*ny) x nw`: block `i-1` is `sum_{m<i} C A^m E + F`.
    pub psi: DMatrix<f64>,
}

impl Prediction {
    /// Condenses `model` over `hp` prediction steps with `hc` free moves (`1 <= hc <= hp`, checked by the caller).
    pub fn new(model: &PredictionModel, hp: usize, hc: usize) -> Prediction {
        let nx = model.a.nrows();
        let nu = model.b.ncols();
        let nw = model.e.ncols();
        let ny = model.c.nrows();
        // ca[m] = C A^m for m = 0..=hp
        let mut ca = Vec::with_capacity(hp + 1);
        ca.push(model.c.clone());
        for m in 1..=hp {
            let next = &ca[m - 1] * &model.a;
            ca.push(next);
        }
        let cab: Vec<DMatrix<f64>> = ca.iter().map(|m| m * &model.b).collect();
        let cae: Vec<DMatrix<f64>> = ca.iter().map(|m| m * &model.e).collect();

        let mut phi = DMatrix::zeros(hp * ny, nx);
        let mut g = DMatrix::zeros(hp * ny, hc * nu);
        let mut psi = DMatrix::zeros(hp * ny, nw);
        for i in 1..=hp {
            let r0 = (i - 1) * ny;
            phi.view_mut((r0, 0), (ny, nx)).copy_from(&ca[i]);
            let mut psi_i = model.f.clone();
            for j in 0..i {
                let col = j.min(hc - 1) * nu;
                let mut blk = g.view_mut((r0, col), (ny, nu));
                blk += &cab[i - 1 - j];
                psi_i += &cae[j];
            }
            let col = i.min(hc - 1) * nu;
            let mut blk = g.view_mut((r0, col), (ny, nu));
            blk += &model.d;
            psi.view_mut((r0, 0), (ny, nw)).copy_from(&psi_i);
        }
        Prediction { phi, g, psi }
    }
}
