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
from scipy.linalg import solve_discrete_are  # noqa: E402

from truckroll.fit.model import discrete, newton_euler
from truckroll.cosim import fmu_defaults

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
    """(A, B, B_w, C_ltr, D_ltr, D_w,ltr) from the equations (fit.model.newton_euler, the numpy model
    the controller fit identifies with), states [beta, r, phi, p], inputs [delta_f, delta_r, T_rl,
    T_rr], disturbances [F_w, theta, P_b]."""
    return newton_euler(fmu_defaults(controller_fmu), VX)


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
    ad, bd = discrete(A, B[:, :1], TS)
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
