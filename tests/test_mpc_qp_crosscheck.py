"""Cross-check of the Rust MPC QP (fmu-controller/src/mpc, Clarabel, input formulation) against an
independent numpy formulation of the same MPC problem in the *delta-u* form, solved by quadprog
(Goldfarb-Idnani active set, through qpsolvers).

`cargo run --release -p rollover-tools --bin mpc_dump` prints the prediction models (x+ = A x + B u + E w,
y = C x + D u + F w), the settings, the per-step data and our solutions (default tuning and tight
tolerances). Here the prediction is rebuilt by plain simulation of the model, the decision variable is
[du(k), .., du(k+Hc-1), eps] with u(k+j) = u_prev + sum_{i<=j} du(k+i), held from Hc to Hp, and the
problem is eqs. 41-42 of the paper plus the slack penalty:

    min  sum_{i=1..Hp} ||y(k+i) - y_ref||^2_Sq + sum_{j<Hc} ||du(k+j)||^2_Sr + rho2 eps^2 + rho1 eps
    s.t. u_min <= u + u_offset <= u_max,  |du| <= du_max Ts,  |y_s(k+i)| <= lim + eps,  eps >= 0.

Tolerances. The QP is strictly convex (Sr > 0, rho2 > 0), so its minimizer z* is unique, and quadprog's
active-set solution is exact up to rounding. For a feasible z, J(z) - J(z*) >= 1/2 (z - z*)' H (z - z*),
hence |u0 - u0*| <= sqrt(2 (J(z) - J(z*)) (H^-1)_00): a solution within delta of the optimal cost is that
close in its first move (the test prints this bound). Clarabel stops at a duality gap of tol (absolute)
or tol * |objective| (relative), which bounds delta. So we assert
  - J(ours) - J* <= 10 tol max(1, |J*|) (the factor 10 covers the projection of our solution onto the
    constraints it meets within Clarabel's feasibility tolerance, also tol), evaluated as
    d'(H z* + g) + 1/2 d'H d (no cancellation of the large constant when the slack is active);
  - first move within 1e-6 (rad, or kN m for the brakes) for the tight solve (tol 1e-10) and within
    1e-4 rad = 0.006 deg for the default tuning (tol 1e-8): bench_mpc measures the default's first move
    against a 1e-10 reference along 2000 closed-loop steps at max 1.5e-5 (AFS) / 4.3e-5 (ARS+DBC), and
    1e-4 rad is far below anything the steering actuator resolves;
  - the slack (the largest of them where the QP has one per horizon point, `per_point_slack`, as
    in the controller's default; the AFS cases are dumped both ways) within the same first-move tolerance.
The dump must exercise active rate/input bounds, an active slack and a soft limit that binds with zero
slack; the test checks that in the reference solutions.
"""

from __future__ import annotations

import json
import shutil
import subprocess

import numpy as np
import pytest

qpsolvers = pytest.importorskip("qpsolvers")


@pytest.fixture(scope="module")
def dump(repo_root):
    if shutil.which("cargo") is None:
        pytest.fail("cargo not found", pytrace=False)
    cmd = ["cargo", "run", "--release", "-q", "-p", "rollover-tools", "--bin", "mpc_dump"]
    proc = subprocess.run(cmd, cwd=repo_root, capture_output=True, text=True)
    if proc.returncode != 0:
        pytest.fail(f"{' '.join(cmd)} failed:\n{proc.stderr[-4000:]}", pytrace=False)
    return json.loads(proc.stdout)


def prediction(model, hp, hc, x0, w, u_prev):
    """Affine map of the stacked outputs in the moves: Y = Y0 + M dU (by simulation, superposition)."""
    A, B, E, C, D, F = (np.array(model[k], dtype=float) for k in "abecdf")
    nu = B.shape[1]

    def outputs(du):
        u = u_prev + np.cumsum(du.reshape(hc, nu), axis=0)  # u(k+j), j < Hc
        held = lambda j: u[min(j, hc - 1)]
        x = np.array(x0, dtype=float)
        ys = []
        for i in range(hp):
            x = A @ x + B @ held(i) + E @ w
            ys.append(C @ x + D @ held(i + 1) + F @ w)
        return np.concatenate(ys)

    y0 = outputs(np.zeros(hc * nu))
    M = np.column_stack([outputs(e) - y0 for e in np.eye(hc * nu)])
    return y0, M


def build_qp(model, s, case):
    hp, hc, ts = s["hp"], s["hc"], s["ts"]
    x0, w = np.array(case["x0"]), np.array(case["w"])
    u_prev, y_ref, off = (np.array(case[k]) for k in ("u_prev", "y_ref", "u_offset"))
    nu = len(u_prev)
    ny = len(y_ref)
    n = hc * nu
    y0, M = prediction(model, hp, hc, x0, w, u_prev)
    qy = np.tile(np.array(s["q_y"]), hp)
    rdu = np.tile(np.array(s["r_du"]), hc)
    r = y0 - np.tile(y_ref, hp)
    # J = (M v + r)' Qy (M v + r) + v' Rdu v + sum_e (rho2 eps_e^2 + rho1 eps_e)  ->  1/2 z'Hz + g'z + const,
    # with one slack for the horizon, or one per horizon point (per_point_slack)
    ne = hp if s.get("per_point_slack", False) else 1
    H = np.zeros((n + ne, n + ne))
    H[:n, :n] = 2 * (M.T @ (qy[:, None] * M) + np.diag(rdu))
    H[n:, n:] = 2 * s["slack_quadratic"] * np.eye(ne)
    g = np.zeros(n + ne)
    g[:n] = 2 * M.T @ (qy * r)
    g[n:] = s["slack_linear"]
    const = float(r @ (qy * r))
    # inequality rows G z <= h
    T = np.kron(np.tril(np.ones((hc, hc))), np.eye(nu))  # u = u_prev + T du
    lo = np.tile(np.array(s["u_min"]) - off, hc) - np.tile(u_prev, hc)
    hi = np.tile(np.array(s["u_max"]) - off, hc) - np.tile(u_prev, hc)
    rate = np.tile(np.array(s["du_max"]) * ts, hc)
    Gs, hs = [], []
    zcol = np.zeros((n, ne))
    Gs += [np.hstack([T, zcol]), np.hstack([-T, zcol])]
    hs += [hi, -lo]
    for i in range(hp):
        e = -np.eye(ne)[i if ne > 1 else 0]
        for idx, lim in s["soft_limits"]:
            row = i * ny + idx
            Gs.append(np.hstack([M[row], e])[None, :])
            hs.append([lim - y0[row]])
            Gs.append(np.hstack([-M[row], e])[None, :])
            hs.append([lim + y0[row]])
    G = np.vstack(Gs)
    h = np.concatenate([np.ravel(x) for x in hs])
    lb = np.concatenate([-rate, np.zeros(ne)])
    ub = np.concatenate([rate, np.full(ne, 1e6)])
    return dict(H=H, g=g, const=const, G=G, h=h, lb=lb, ub=ub, n=n, nu=nu, ne=ne, u_prev=u_prev)


def objective(qp, z):
    return 0.5 * z @ qp["H"] @ z + qp["g"] @ z + qp["const"]


def ours_as_z(qp, sol):
    """Our (u sequence, slack) in the delta-u variables, projected onto the bounds it meets within
    Clarabel's feasibility tolerance (so the objective comparison is between feasible points)."""
    u = np.array(sol["u_sequence"]).reshape(-1, qp["nu"])
    du = np.diff(np.vstack([qp["u_prev"], u]), axis=0).ravel()
    n, ne = qp["n"], qp["ne"]
    z = np.concatenate([du, np.zeros(ne)])
    z = np.clip(z, qp["lb"], qp["ub"])
    if ne == 1:
        z[n] = sol["slack"]
    else:
        # each point's slack is its own violation (the optimum for any u: the slack costs are increasing)
        soft = qp["G"][2 * n:, :n] @ z[:n] - qp["h"][2 * n:]
        for k, v in enumerate(soft):
            e = int(np.argmin(qp["G"][2 * n + k, n:]))
            z[n + e] = max(z[n + e], v)
    viol = qp["G"] @ z - qp["h"]
    if viol.max() > 0:
        # raise the slacks (cheap, keeps the soft rows feasible) for the residual violation
        z[n:] += max(0.0, viol.max())
    return z, viol.max()


def solve_reference(qp):
    z = qpsolvers.solve_qp(qp["H"], qp["g"], qp["G"], qp["h"], lb=qp["lb"], ub=qp["ub"], solver="quadprog")
    assert z is not None, "quadprog failed"
    assert (qp["G"] @ z - qp["h"]).max() < 1e-9
    return z


def suboptimality(qp, z, z_ref):
    """J(z) - J(z_ref), evaluated without cancellation: d'(H z_ref + g) + 1/2 d'H d with d = z - z_ref."""
    d = z - z_ref
    return float(d @ (qp["H"] @ z_ref + qp["g"]) + 0.5 * d @ qp["H"] @ d)


# (first-move tolerance, relative suboptimality tolerance) per tuning; see the module docstring
TOLERANCES = {"tight": (1e-6, 1e-9), "default": (1e-4, 1e-7)}  # (first move, 10 x Clarabel tol)


@pytest.mark.parametrize("variant", ["tight", "default"])
def test_first_move_matches_independent_qp(dump, variant):
    tol_u, tol_j = TOLERANCES[variant]
    checked = 0
    active = {"rate/bound": 0, "slack": 0, "soft binding": 0}
    report = []
    for p in dump["problems"]:
        s = p["settings"]
        for c in p["cases"]:
            ours = c[variant]
            name = f"{p['name']}/{c['name']}"
            assert ours["status"] in ("Solved", "AlmostSolved"), (name, ours)
            qp = build_qp(p["model"], s, c)
            z_ref = solve_reference(qp)
            z_ours, viol = ours_as_z(qp, ours)
            assert viol < 1e-6, f"{name}: our solution violates a constraint by {viol}"
            j_ref = objective(qp, z_ref)
            delta = suboptimality(qp, z_ours, z_ref)
            hinv = np.linalg.inv(qp["H"])
            bound = np.sqrt(2 * max(delta, 0.0) * hinv[: qp["nu"], : qp["nu"]].diagonal())
            u0_ref = qp["u_prev"] + z_ref[: qp["nu"]]
            u0_ours = np.array(ours["u_first"])
            err = np.abs(u0_ours - u0_ref)
            report.append(f"{variant} {name}: |u0 err| {err.max():.2e}, J - J* {delta:.2e} (J* {j_ref:.3e}), "
                          f"convexity bound {bound.max():.2e}, slack {ours['slack']:.3e} vs {z_ref[qp['n']:].max():.3e}")
            assert delta <= tol_j * max(1.0, abs(j_ref)), f"{name}: suboptimal by {delta} (J* {j_ref})"
            assert np.all(err <= tol_u), f"{name}: first move {u0_ours} vs quadprog {u0_ref} (|err| {err})"
            eps_ref = float(z_ref[qp["n"]:].max())  # the MPC reports its largest slack
            assert abs(ours["slack"] - eps_ref) <= max(tol_u, 1e-9), (name, ours["slack"], eps_ref)
            # what is active in the reference solution (the dump must exercise the constraints)
            n = qp["n"]
            eps_ref = float(z_ref[n:].max())
            rate_act = np.any(np.abs(np.abs(z_ref[:n]) - qp["ub"][:n]) < 1e-9)
            bound_act = np.any(qp["G"][: 2 * n] @ z_ref - qp["h"][: 2 * n] > -1e-9)
            soft_act = np.any(qp["G"][2 * n:] @ z_ref - qp["h"][2 * n:] > -1e-9)
            active["rate/bound"] += int(rate_act or bound_act)
            active["slack"] += int(eps_ref > 1e-6)
            active["soft binding"] += int(soft_act and eps_ref <= 1e-9)
            checked += 1
    print("\n" + "\n".join(report))
    assert checked >= 6
    assert active["rate/bound"] >= 2 and active["slack"] >= 1 and active["soft binding"] >= 1, active


def test_inputs_respect_hard_constraints(dump):
    """Our whole sequences meet the input and rate bounds (independently of the solver comparison)."""
    for p in dump["problems"]:
        s = p["settings"]
        for c in p["cases"]:
            for variant in ("default", "tight"):
                u = np.array(c[variant]["u_sequence"]).reshape(s["hc"], -1)
                off = np.array(c["u_offset"])
                assert np.all(u + off <= np.array(s["u_max"]) + 1e-9)
                assert np.all(u + off >= np.array(s["u_min"]) - 1e-9)
                du = np.diff(np.vstack([c["u_prev"], u]), axis=0)
                assert np.all(np.abs(du) <= np.array(s["du_max"]) * s["ts"] + 1e-7)
