"""Independent oracles (scipy) for the controller's hand-written numerics.

- Disturbance observer: the Rust pole placement (fmu-controller/src/observer/place.rs, KNV-type)
  gives eig(A - L C) equal to the requested poles, and scipy.signal.place_poles on the same pair
  gives the same eigenvalues (continuous design with Table 1's poles, and the discrete predictor
  observer of the 0.01 s communication step with poles exp(lambda h)); for the paper's 6-state
  observer (the default) and the optional one with the roll-rate bias state (extra pole -10).
- LQC: the Rust DARE solver (structured doubling, fmu-controller/src/dare.rs) agrees with
  scipy.linalg.solve_discrete_are to 1e-8 relative, and so does the gain K.

The dumps come from `cargo run --release -p rollover-tools --bin dob_dump` / `--bin lqc_dump`.
"""

from __future__ import annotations


import numpy as np
import pytest

scipy = pytest.importorskip("scipy")
from scipy.linalg import solve_discrete_are  # noqa: E402
from scipy.signal import place_poles  # noqa: E402




@pytest.fixture(scope="module")
def dob(controller_dump):
    return controller_dump("dob_dump")


@pytest.fixture(scope="module")
def lqc(controller_dump):
    return controller_dump("lqc_dump")


def _match(got, want):
    """Largest distance after pairing each wanted eigenvalue with its nearest unused one."""
    got = list(got)
    worst = 0.0
    for w in want:
        k = int(np.argmin([abs(g - w) for g in got]))
        worst = max(worst, abs(got.pop(k) - w))
    return worst


VARIANTS = [
    (v, f) for v in ("paper", "gyro_bias") for f in ("continuous", "discrete")
]


@pytest.mark.parametrize("variant,form", VARIANTS)
def test_observer_eigenvalues_equal_requested_poles(dob, variant, form):
    d = dob[variant]["design"][form]
    A, C, L = (np.array(d[k]) for k in ("A", "C", "L"))
    poles = np.array([complex(re, im) for re, im in d["poles"]])
    n = len(dob[variant]["state"])
    assert A.shape == (n, n) and C.shape == (4, n) and L.shape == (n, 4) and len(poles) == n
    # the pair is observable (rank on the scaled pair: A / ||A|| keeps the powers in range)
    As = A / np.linalg.norm(A, 2)
    obs = np.vstack([C @ np.linalg.matrix_power(As, k) for k in range(n)])
    assert np.linalg.matrix_rank(obs) == n
    eig = np.linalg.eigvals(A - L @ C)
    scale = np.abs(poles).max()
    assert _match(eig, poles) <= 1e-6 * scale, (eig, poles)


@pytest.mark.parametrize("variant,form", VARIANTS)
def test_scipy_place_poles_gives_the_same_eigenvalues(dob, variant, form):
    d = dob[variant]["design"][form]
    A, C, L = (np.array(d[k]) for k in ("A", "C", "L"))
    poles = np.array([complex(re, im) for re, im in d["poles"]])
    res = place_poles(A.T, C.T, poles, method="YT", maxiter=100)
    Ls = res.gain_matrix.T
    eig_scipy = np.linalg.eigvals(A - Ls @ C)
    eig_ours = np.linalg.eigvals(A - L @ C)
    scale = np.abs(poles).max()
    assert _match(eig_scipy, poles) <= 1e-6 * scale
    assert _match(eig_ours, eig_scipy) <= 2e-6 * scale


def test_dare_solution_matches_scipy(lqc):
    A, B, Q, R, S, P, K = (np.array(lqc[k]) for k in ("A", "B", "Q", "R", "S", "P", "K"))
    Ps = solve_discrete_are(A, B, Q, R, s=S)
    assert np.abs(P - Ps).max() <= 1e-8 * np.abs(Ps).max(), np.abs(P - Ps).max()
    Ks = np.linalg.solve(R + B.T @ Ps @ B, B.T @ Ps @ A + S.T)
    assert np.abs(K - Ks).max() <= 1e-8 * np.abs(Ks).max()
    # closed loop stable
    assert np.abs(np.linalg.eigvals(A - B @ K)).max() < 1.0
