"""The identification model: the controller's model (fit.model) plus two truck effects it lacks, whose
parameters the fit estimates as nuisances and does not hand to the controller (docs/fit.md, "The
identification model"):

- tyre roll compliance: each axle j rolls on its tyres by phi_aj, with compliance c_j = 1 / k_tj
  (TruckPlant's `tyre_roll_compliance`, fmu-plant/src/loads.rs);
- tyre relaxation: each axle's side force lags its steady value C_j alpha_j by the relaxation length
  sigma_j (time constant sigma_j / v).
As c_j -> 0 and sigma_j -> 0 it is the controller's model (test_fit checks the limit).

States x = [beta, r, phi, p, psi_f, psi_r, F_yf, F_yr] with psi_j = phi_aj / c_j = k_tj phi_aj, the
axle's tyre roll moment (so a stiff tyre is a fast mode, not a huge coefficient). With
a_y = v (beta' + r), the unsprung axle's lateral moment A_j = r F_yj - (r - h_u) m_uj a_y and
k_tj,eff = k_tj - r W_sj - h_u m_uj g (W_sf = m_s g l_r / L, W_sr = m_s g l_f / L: the body's weight
share on the axle and the axle's own weight, which the rolled axle moves sideways):

  lateral   m a_y - m_s h p' = F_yf + F_yr + F_w
  yaw       I_zz r' - I_xz p' = l_f F_yf - l_r F_yr + l_w F_w + t_w/(2 R_w)(T_rl - T_rr)
  roll      (I_xx + m_s h^2) p' - I_xz r' - m_s h a_y = m_s g h phi - sum_j M_sj - (h_w - r) F_w,
            M_sj = k_tj,eff phi_aj - A_j  (the moment the suspension passes to the body)
  axle j    b_j phi_aj' = k_j (phi - phi_aj) + b_j p + A_j - k_tj,eff phi_aj      (loads.rs)
  tyre j    (sigma_j / v) F_yj' = C_j alpha_j - F_yj
  LTR       = 2/(m g t_w) sum_j k_tj phi_aj = 2/(m g t_w) (psi_f + psi_r)

(the axle row times c_j: b_j c_j psi_j' = k_j phi + b_j p + A_j - (k_j c_j + 1 - c_j (r W_sj +
h_u m_uj g)) psi_j). Sensors: gyro p, suspension roll phi - (phi_af + phi_ar)/2, yaw rate r,
specific force a_y + g phi.
"""

from __future__ import annotations

import numpy as np

from .model import G

#: nuisance parameters: name, start, lower and upper bound (absolute); the bounds are physical
#: limits (a rigid tyre, no relaxation), so a nuisance that ends on one is no failed fit
NUISANCE = (
    ("c_tf", 5e-7, 1e-11, 1e-5),  # front tyre roll compliance [rad/(N m)]
    ("c_tr", 5e-7, 1e-11, 1e-5),
    ("sigma_f", 0.3, 1e-4, 3.0),  # relaxation length [m]
    ("sigma_r", 0.3, 1e-4, 3.0),
)


def continuous(p: dict, v: float, e: dict):
    """(A, B, C, D) of the identification model at speed v; p the vehicle parameters, e the nuisances.
    Inputs [delta_f, delta_r, T_rl, T_rr, F_w], outputs fit.model.CHANNELS."""
    ms, muf, mur = p["m_s"], p["m_uf"], p["m_ur"]
    m = ms + muf + mur
    h, ra, hu = p["h"], p["r"], p["h_u"]
    cf, cr, lf, lr = p["C_f"], p["C_r"], p["l_f"], p["l_r"]
    ixx, ixz, izz = p["I_xx"], p["I_xz"], p["I_zz"]
    kj, bj = (p["k_f"], p["k_r"]), (p["b_f"], p["b_r"])
    L = lf + lr
    w_s = (ms * G * lr / L, ms * G * lf / L)
    mu = (muf, mur)
    c = (e["c_tf"], e["c_tr"])
    sg = (e["sigma_f"], e["sigma_r"])
    j = ixx + ms * h * h
    n = 8
    E = np.zeros((n, n))
    F = np.zeros((n, n))
    Gm = np.zeros((n, 5))
    # lateral: m v beta' - m_s h p' = -m v r + F_yf + F_yr + F_w
    E[0, 0], E[0, 3] = m * v, -ms * h
    F[0, 1], F[0, 6], F[0, 7] = -m * v, 1.0, 1.0
    Gm[0, 4] = 1.0
    # yaw
    E[1, 1], E[1, 3] = izz, -ixz
    F[1, 6], F[1, 7] = lf, -lr
    mz = p["t_w"] / (2 * p["R_w"])
    Gm[1, 2], Gm[1, 3], Gm[1, 4] = mz, -mz, p["l_w"]
    # phi' = p
    E[2, 2], F[2, 3] = 1.0, 1.0
    # roll: J p' - I_xz r' - m_s h a_y + sum_j (r - h_u) m_uj a_y
    #       = m_s g h phi - sum_j keff_j c_j psi_j + r (F_yf + F_yr) - (h_w - r) F_w
    du = (ra - hu) * (muf + mur)
    E[3, 0], E[3, 1], E[3, 3] = (-ms * h + du) * v, -ixz, j
    F[3, 1] = (ms * h - du) * v
    F[3, 2] = ms * G * h
    for a in range(2):
        F[3, 4 + a] = -(1.0 - c[a] * (ra * w_s[a] + hu * mu[a] * G))
    F[3, 6], F[3, 7] = ra, ra
    Gm[3, 4] = -(p["h_w"] - ra)
    # axle j: b_j c_j psi_j' + (r - h_u) m_uj v beta' = k_j phi + b_j p + r F_yj - (r - h_u) m_uj v r
    #         - (k_j c_j + 1 - c_j (r W_sj + h_u m_uj g)) psi_j
    for a in range(2):
        row = 4 + a
        E[row, row] = bj[a] * c[a]
        E[row, 0] = (ra - hu) * mu[a] * v
        F[row, 2], F[row, 3] = kj[a], bj[a]
        F[row, 6 + a] = ra
        F[row, 1] = -(ra - hu) * mu[a] * v
        F[row, row] = -(kj[a] * c[a] + 1.0 - c[a] * (ra * w_s[a] + hu * mu[a] * G))
    # tyres: (sigma_j / v) F_yj' = C_j (delta_j - beta -+ l_j r / v) - F_yj
    for a, (cc, arm, sgn) in enumerate(((cf, lf, -1.0), (cr, lr, 1.0))):
        row = 6 + a
        E[row, row] = sg[a] / v
        F[row, 0] = -cc
        F[row, 1] = sgn * cc * arm / v
        F[row, row] = -1.0
        Gm[row, a] = cc
    Ei = np.linalg.inv(E)
    A, B = Ei @ F, Ei @ Gm
    C = np.zeros((5, n))
    D = np.zeros((5, 5))
    C[0, 3] = 1.0
    C[1, 2], C[1, 4], C[1, 5] = 1.0, -0.5 * c[0], -0.5 * c[1]
    C[2, 1] = 1.0
    C[3] = v * A[0]
    C[3, 1] += v
    C[3, 2] += G
    D[3] = v * B[0]
    C[4, 4] = C[4, 5] = 2.0 / (m * G * p["t_w"])
    return A, B, C, D
