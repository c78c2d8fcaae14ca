"""The controller's internal model (fmu-controller/src/linear_model.rs), written again in numpy from its
equations, and its response to logged inputs. Derivation and the sensor rows: docs/fit.md, "Model".

States x = [beta, r, phi, p]; inputs u = [delta_f, delta_r, T_rl, T_rr]; disturbance F_w (flat road:
the bank and P_b are zero in the identification runs). Outputs, the truck's IMU and suspension
sensors as the controller's default observer (obs_model 2) reads them on a flat road:
y = [p, phi, r, a_y + g phi] (gyro, suspension roll, yaw gyro, lateral specific force), plus LTR.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import expm
from scipy.signal import lfilter

G = 9.81

#: output channels of the fit, in this order (the truck's output names)
CHANNELS = ("roll_rate_meas", "roll_angle_meas", "yaw_rate_meas", "lateral_acceleration_meas", "LTR")


def newton_euler(p: dict, v: float):
    """(A, B, B_w, C_ltr, D_ltr, D_w,ltr) of the controller's linear model at speed v: states
    [beta, r, phi, p], inputs [delta_f, delta_r, T_rl, T_rr], disturbances w = [F_w, theta, P_b];
    x' = A x + B u + B_w w and LTR = C_ltr x + D_ltr u + D_w,ltr w.

    Newton-Euler about the roll axis (linear_model.rs, module doc): E x' = F x + G u + W w with
      lateral  m v (beta' + r) - m_s h p' = F_yf + F_yr + F_w + m g theta
      yaw      I_zz r' - I_xz p' = l_f F_yf - l_r F_yr + l_w F_w + t_w/(2 R_w)(T_rl - T_rr)
      roll     (I_xx + m_s h^2) p' - I_xz r' - m_s h v (beta' + r) = (m_s g h - k_phi) phi - b_phi p
               - (h_w - r) F_w - m_s g h theta + (I_xx + m_s h^2) P_b
    and the LTR of the suspension form
      LTR = 2/(m g t_w) [k_phi phi + b_phi p + r m_s (a_y - h p') + h_u m_u a_y - r F_w
                         - (m_s r + m_u h_u) g theta].
    tests/test_oracle_linear_model.py checks it against the controller's own matrices."""
    ms, mu = p["m_s"], p["m_uf"] + p["m_ur"]
    m = ms + mu
    h, ra, hu = p["h"], p["r"], p["h_u"]
    cf, cr, lf, lr = p["C_f"], p["C_r"], p["l_f"], p["l_r"]
    ixx, ixz, izz = p["I_xx"], p["I_xz"], p["I_zz"]
    k, b = p["k_f"] + p["k_r"], p["b_f"] + p["b_r"]
    j = ixx + ms * h * h
    E = np.array([[m * v, 0, 0, -ms * h], [0, izz, 0, -ixz], [-ms * h * v, -ixz, 0, j], [0, 0, 1, 0]], float)
    F = np.array(
        [
            [-(cf + cr), -m * v + (cr * lr - cf * lf) / v, 0, 0],
            [cr * lr - cf * lf, -(cf * lf**2 + cr * lr**2) / v, 0, 0],
            [0, ms * h * v, ms * G * h - k, -b],
            [0, 0, 0, 1],
        ],
        float,
    )
    mz = p["t_w"] / (2 * p["R_w"])
    Gu = np.array([[cf, cr, 0, 0], [cf * lf, -cr * lr, mz, -mz], [0, 0, 0, 0], [0, 0, 0, 0]], float)
    W = np.array([[1, m * G, 0], [p["l_w"], 0, 0], [-(p["h_w"] - ra), -ms * G * h, j], [0, 0, 0]], float)
    Ei = np.linalg.inv(E)
    A, B, Bw = Ei @ F, Ei @ Gu, Ei @ W
    c = 2 / (m * G * p["t_w"])
    ay_x, ay_u, ay_w = v * A[0] + np.array([0, v, 0, 0]), v * B[0], v * Bw[0]  # a_y = v (beta' + r)
    hay = ra * ms + hu * mu
    C = c * (hay * ay_x - ra * ms * h * A[3] + np.array([0, 0, k, b]))
    D = c * (hay * ay_u - ra * ms * h * B[3])
    Dw = c * (hay * ay_w - ra * ms * h * Bw[3] - np.array([ra, (ms * ra + mu * hu) * G, 0]))
    return A, B, Bw, C, D, Dw


def continuous(p: dict, v: float):
    """(A, B, C, D) of the model at speed v on a flat road: x' = A x + B [u; F_w], y = C x + D [u; F_w]
    with the five CHANNELS as rows ([`newton_euler`]'s model with the wind column; the IMU rows
    gyro p, suspension roll phi, yaw gyro r, specific force a_y + g phi, and LTR)."""
    A, Bu, Bw, C_ltr, D_ltr, Dw_ltr = newton_euler(p, v)
    B = np.hstack([Bu, Bw[:, :1]])
    ay_x = v * A[0] + np.array([0, v, 0, 0])  # a_y = v (beta' + r)
    ay_u = v * B[0]
    C = np.zeros((5, 4))
    D = np.zeros((5, 5))
    C[0, 3] = C[1, 2] = C[2, 1] = 1.0
    C[3] = ay_x + np.array([0, 0, G, 0])  # specific force a_y + g phi
    D[3] = ay_u
    C[4] = C_ltr
    D[4, :4] = D_ltr
    D[4, 4] = Dw_ltr[0]
    return A, B, C, D


def discrete(A, B, dt: float):
    """Zero-order-hold discretization: expm of the block matrix [[A, B], [0, 0]] dt."""
    n, nu = B.shape
    M = np.zeros((n + nu, n + nu))
    M[:n, :n], M[:n, n:] = A, B
    Md = expm(M * dt)
    return Md[:n, :n], Md[:n, n:]


def simulate(p: dict, v: float, u: np.ndarray, dt: float, nuisance: dict | None = None) -> np.ndarray:
    """The five CHANNELS (N x 5) for the logged inputs u (N x 5: delta_f, delta_r, T_rl, T_rr, F_w),
    u[k] applied over [t_k, t_k+1] from rest at t_0.

    Timing of a co-simulation log (harness.cosim): the outputs of row k are computed after the step
    that used u[k-1], so y_k = C x_k + D u_{k-1} with x_k = A_d x_{k-1} + B_d u_{k-1}. In the state
    s_k = x_{k-1} that is the standard form s_{k+1} = A_d s_k + B_d w_k, y_k = C A_d s_k + (C B_d + D) w_k
    with w_k = u_{k-1} (w_0 = 0). It runs in the modal coordinates of A (A = V diag(lambda) V^-1): each
    mode is the first-order recursion z_{k+1} = lambda z_k + (V^-1 B_d w_k), which scipy.signal.lfilter
    runs exactly (a transfer-function form of the whole model loses digits: its numerator is a
    difference of nearly equal polynomials for the small brake-torque and force columns).

    nuisance: the identification model's tyre roll compliances and relaxation lengths
    (fit.truck_model); None: the controller's model itself."""
    if nuisance is None:
        A, B, C, D = continuous(p, v)
    else:
        from . import truck_model

        A, B, C, D = truck_model.continuous(p, v, nuisance)
    w = np.vstack([np.zeros((1, u.shape[1])), u[:-1]])
    # zero-order hold through A's eigendecomposition A = V diag(lambda) V^-1 (the same as expm of the
    # block matrix in `discrete`, without its cost on the fast tyre modes):
    # A_d = V diag(e^{lambda dt}) V^-1, B_d = V diag((e^{lambda dt} - 1) / lambda) V^-1 B
    lam_c, V = np.linalg.eig(A)
    ld = lam_c * dt
    lam = np.exp(ld)
    small = np.abs(ld) < 1e-8
    phi = np.where(small, dt * (1 + ld / 2), (lam - 1) / np.where(small, 1.0, lam_c))
    Bm = phi[:, None] * np.linalg.solve(V, B)  # B_d in modal coordinates
    src = Bm @ w.T  # modes x N
    z = np.empty_like(src)
    for i, li in enumerate(lam):
        z[i] = lfilter([0.0, 1.0], [1.0, -li], src[i])
    # y_k = C A_d s_k + (C B_d + D) w_k with s = V z
    CV = C @ V
    y = (CV * lam[None, :]) @ z + (CV @ Bm) @ w.T
    return y.real.T + w @ D.T


def ltr_dc_gain_steer(p: dict, v: float) -> float:
    """Steady LTR per rad of front steer, C (-A)^-1 B + D (a safe-amplitude estimate)."""
    A, B, C, D = continuous(p, v)
    return float(C[4] @ np.linalg.solve(-A, B[:, 0]) + D[4, 0])
