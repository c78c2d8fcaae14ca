"""An oracle that lives in the repository for the controller's linear model and LQ gain: the
single-track roll model of fmu-controller/src/linear_model.rs written again here in numpy, from its
equations (the module doc there) and the controller's declared parameter start values (its
modelDescription), then discretized (scipy expm, zero-order hold) and the LQ problem of lqc.rs
solved with scipy's solve_discrete_are. Compared with what the Rust side dumps:
`--bin lqc_dump` (the augmented discrete problem A, B, Q, R, S and the gain K; default truck at
55 km/h, Ts 0.05 s, Table 2 weights Q1 10, Q2 5, R 2) and `--bin dob_dump` (the observer's
continuous augmented model, whose first four columns are A and whose F_w / theta columns are B_w).
"""

from __future__ import annotations


import numpy as np
import pytest

scipy = pytest.importorskip("scipy")
from scipy.linalg import expm, solve_discrete_are  # noqa: E402

from harness.cosim import fmu_defaults  # noqa: E402

G = 9.81
VX = 55.0 / 3.6
TS, Q1, Q2, R = 0.05, 10.0, 5.0, 2.0  # what lqc_dump designs with



@pytest.fixture(scope="module")
def lqc(controller_dump):
    return controller_dump("lqc_dump")


@pytest.fixture(scope="module")
def dob(controller_dump):
    return controller_dump("dob_dump")


@pytest.fixture(scope="module")
def model(controller_fmu):
    """(A, B, B_w, C_ltr, D_ltr, D_w,ltr) from the equations, states [beta, r, phi, p], inputs
    [delta_f, delta_r, T_rl, T_rr], disturbances [F_w, theta, P_b]."""
    p = fmu_defaults(controller_fmu)
    ms, muf, mur = p["m_s"], p["m_uf"], p["m_ur"]
    mu = muf + mur
    m = ms + mu
    ixx, ixz, izz = p["I_xx"], p["I_xz"], p["I_zz"]
    h, ra, hu = p["h"], p["r"], p["h_u"]
    lf, lr, tw = p["l_f"], p["l_r"], p["t_w"]
    cf, cr = p["C_f"], p["C_r"]
    k, b = p["k_f"] + p["k_r"], p["b_f"] + p["b_r"]
    rw, lw, hw = p["R_w"], p["l_w"], p["h_w"]
    v = VX
    j = ixx + ms * h * h
    # Newton-Euler, E x' = F x + G u + W w, rows: lateral (a_y = v (beta' + r)), yaw, roll, phi' = p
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
    mz = tw / (2 * rw)
    Gu = np.array([[cf, cr, 0, 0], [cf * lf, -cr * lr, mz, -mz], [0, 0, 0, 0], [0, 0, 0, 0]], float)
    W = np.array([[1, m * G, 0], [lw, 0, 0], [-(hw - ra), -ms * G * h, j], [0, 0, 0]], float)
    Ei = np.linalg.inv(E)
    A, B, Bw = Ei @ F, Ei @ Gu, Ei @ W
    # LTR = 2/(m g t_w) [k phi + b p + r m_s (a_y - h p') + h_u m_u a_y - r F_w - (m_s r + m_u h_u) g theta]
    c = 2 / (m * G * tw)
    ay_x, ay_u, ay_w = v * A[0] + np.array([0, v, 0, 0]), v * B[0], v * Bw[0]
    hay = ra * ms + hu * mu
    C = c * (hay * ay_x - ra * ms * h * A[3] + np.array([0, 0, k, b]))
    D = c * (hay * ay_u - ra * ms * h * B[3])
    Dw = c * (hay * ay_w - ra * ms * h * Bw[3] - np.array([ra, (ms * ra + mu * hu) * G, 0]))
    return A, B, Bw, C, D, Dw


def _zoh(A, B, ts):
    n, nu = B.shape
    M = np.zeros((n + nu, n + nu))
    M[:n, :n], M[:n, n:] = A, B
    Md = expm(M * ts)
    return Md[:n, :n], Md[:n, n:]


def _rel(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


def test_continuous_model_equals_the_observers(model, dob):
    """dob_dump's continuous augmented model: A in the first four columns, the wind force (in kN)
    and bank columns B_w; the open-loop eigenvalues follow."""
    A, _, Bw, *_ = model
    Aa = np.array(dob["paper"]["design"]["continuous"]["A"])
    assert _rel(Aa[:4, :4], A) < 1e-10, (Aa[:4, :4], A)
    assert _rel(Aa[:4, 4], 1e3 * Bw[:, 0]) < 1e-10
    assert _rel(Aa[:4, 5], Bw[:, 1]) < 1e-10
    ev = np.sort_complex(np.linalg.eigvals(A))
    print("open-loop eigenvalues at 55 km/h:", ev)
    assert np.all(ev.real < 0)


def test_discrete_lq_problem_and_gain_from_the_parameters(model, lqc):
    A, B, _, C, D, _ = model
    ad, bd = _zoh(A, B[:, :1], TS)
    n = 4
    Aa = np.zeros((n + 1, n + 1))
    Aa[:n, :n], Aa[n, :n], Aa[n, n] = ad, C * TS, 1.0
    Ba = np.zeros((n + 1, 1))
    Ba[:n], Ba[n, 0] = bd, TS * D[0]
    cz = np.concatenate([C, [0.0]])[None, :]
    Q = Q1 * cz.T @ cz
    Q[n, n] += Q2
    S = cz.T * (Q1 * D[0])
    Rm = np.array([[R + Q1 * D[0] ** 2]])
    assert lqc["ts"] == TS
    for name, ours in (("A", Aa), ("B", Ba), ("Q", Q), ("R", Rm), ("S", S)):
        assert _rel(lqc[name], ours) < 1e-9, (name, np.array(lqc[name]), ours)
    P = solve_discrete_are(Aa, Ba, Q, Rm, s=S)
    K = np.linalg.solve(Rm + Ba.T @ P @ Ba, Ba.T @ P @ Aa + S.T)
    print("K from the parameters:", K)
    assert _rel(lqc["K"], K) < 1e-7, (np.array(lqc["K"]), K)
    assert _rel(lqc["P"], P) < 1e-7


def test_dc_gains_against_the_steady_state(model):
    """The numpy model's own steady state (solve A x = -B u) agrees with the C (-A)^-1 B + D form;
    a sanity check of the oracle, independent of the Rust side."""
    A, B, Bw, C, D, Dw = model
    gu = C @ np.linalg.solve(-A, B) + D
    gw = C @ np.linalg.solve(-A, Bw) + Dw
    assert gu[0] > 0 and gw[0] < 0 and gw[1] < 0  # the README's sign convention
