"""The least-squares fit of the controller's model to the identification runs (docs/fit.md, "Fit").

Unknowns: the logarithms of the fitted quantities (params.FITTED that the runs make identifiable)
relative to their starting values (I_xz, which may have either sign: its relative change), and per wind run the wind force's size F_0 (the force is
F_0 times the pulse shape: the truck's force law is not the controller's business). Residuals: for
every run and channel, (model - measured) / scale, the scale being that channel's RMS over all runs
of the same kind (so each channel of each kind weighs alike, whatever its units).

Uncertainty, two ways: (1) the Gauss-Newton covariance s^2 (J^T J)^-1 at the solution, s^2 the
residual variance (it assumes white residuals, so it is a lower bound); (2) the spread (sample
standard deviation) of the same fit run on each excitation seed's runs alone.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares
from scipy.signal import butter, sosfiltfilt

from . import model, params, truck_model
from .experiments import FitInputError


class FitNotConverged(FitInputError):
    """The least-squares fit did not converge or does not explain the responses."""


#: the residuals are compared through a zero-phase low-pass at the top of the excitation band (4th-order
#: Butterworth, forward and backward): what the single-track model cannot hold above it (a tyre's
#: relaxation lag, a steering servo, the sensors' noise) then does not bend the steady and roll-mode
#: parameters the controller relies on
LOWPASS_HZ = 1.0

#: channels left out of the residual (none: the identification model's tyre roll compliance tells
#: the suspension roll angle from the body's absolute roll that the gyro and accelerometer see)
UNFITTED_CHANNELS: tuple[str, ...] = ()

#: a fit whose normalized RMS residual is above this does not describe the truck
MAX_RESIDUAL = 0.5


@dataclass
class FitResult:
    names: list[str]
    start: dict[str, float]
    value: dict[str, float]
    sigma_jac: dict[str, float]
    controller_params: dict[str, float]  # the full vehicle set for the controller
    residual_rms: float  # normalized RMS residual (1 = as large as the signals)
    residual_by_channel: dict[str, float]
    wind_force: dict[str, float] = field(default_factory=dict)  # F_0 per wind run [N]
    nuisance: dict[str, float] = field(default_factory=dict)  # fit.truck_model.NUISANCE values
    nfev: int = 0
    message: str = ""
    sigma_seeds: dict[str, float] = field(default_factory=dict)
    per_seed: dict[int, dict[str, float]] = field(default_factory=dict)


def _scales(records) -> dict:
    """Per (kind, channel): RMS of the measured channel over all runs of that kind."""
    out = {}
    for kind in {r.experiment.kind for r in records}:
        ys = np.vstack([r.y for r in records if r.experiment.kind == kind])
        with np.errstate(invalid="ignore"):
            s = np.sqrt(np.nanmean(ys**2, axis=0))
        out[kind] = np.where(np.isfinite(s) & (s > 0), s, np.inf)
    return out


def fit(records, base: dict, has_ltr: bool, max_residual: float = MAX_RESIDUAL) -> FitResult:
    """Fit the quantities the runs make identifiable; FitNotConverged with the reason otherwise."""
    kinds = {r.experiment.kind for r in records}
    if "steer" not in kinds:
        raise FitInputError("no steer run: nothing is identifiable")
    kinds |= {"ltr"} if has_ltr else set()
    fitted = params.fitted_for(kinds)
    names = [f.name for f in fitted]
    q0 = params.derived(base)
    start = {n: float(q0[n]) for n in names}
    wind_runs = [r for r in records if r.experiment.kind == "wind"]
    # starting force of a wind run: the lateral balance m a_y ~ F_0 at the pulse's middle
    m = base["m_s"] + base["m_uf"] + base["m_ur"]
    f_start = []
    for r in wind_runs:
        on = r.u[:, 4] > 0.5
        f_start.append(max(1e3, abs(float(np.nanmean(r.y[on, 3]))) * m))
    n_p = len(names)
    nz = truck_model.NUISANCE
    n_w = len(wind_runs)
    theta0 = np.concatenate([np.zeros(n_p + n_w), np.log([z[1] for z in nz])])
    lo = np.concatenate([[np.log(f.lo) if f.log else f.lo - 1 for f in fitted], np.full(n_w, np.log(0.05)),
                         np.log([z[2] for z in nz])])
    hi = np.concatenate([[np.log(f.hi) if f.log else f.hi - 1 for f in fitted], np.full(n_w, np.log(20.0)),
                         np.log([z[3] for z in nz])])
    logs = [f.log for f in fitted]

    def value_of(i, t):
        """The quantity names[i] at search coordinate t (log(v / start), or v / start - 1)."""
        return start[names[i]] * (float(np.exp(t)) if logs[i] else 1.0 + float(t))

    scales = _scales(records)
    channels = [j for j in range(5) if (j < 4 or has_ltr) and model.CHANNELS[j] not in UNFITTED_CHANNELS]

    def unpack(theta):
        vals = {n: value_of(i, theta[i]) for i, n in enumerate(names)}
        forces = [f * float(np.exp(t)) for f, t in zip(f_start, theta[n_p:n_p + n_w])]
        nuis = {z[0]: float(np.exp(t)) for z, t in zip(nz, theta[n_p + n_w:])}
        return params.apply(base, vals), forces, nuis

    def residual(theta):
        p, forces, nuis = unpack(theta)
        if p["I_xx"] <= 0 or p["h"] <= 0:
            return np.full(n_res, 1e3)
        out = []
        wi = 0
        for r in records:
            u = r.u.copy()
            if r.experiment.kind == "wind":
                u[:, 4] *= forces[wi]
                wi += 1
            y = model.simulate(p, r.vx, u, r.t_dt, nuis)
            d = (y[:, channels] - r.y[:, channels]) / scales[r.experiment.kind][channels]
            out.append(sosfiltfilt(sos, d, axis=0).ravel())
        return np.concatenate(out)

    for r in records:
        r.t_dt = float(r.time[1] - r.time[0])
    sos = butter(4, LOWPASS_HZ, fs=1.0 / records[0].t_dt, output="sos")
    n_res = sum(r.y.shape[0] for r in records) * len(channels)
    try:
        sol = least_squares(residual, theta0, bounds=(lo, hi), method="trf", x_scale=1.0,
                            diff_step=1e-5, max_nfev=200 * (len(theta0) + 1))
    except (ValueError, np.linalg.LinAlgError) as e:
        raise FitNotConverged(f"the least-squares fit failed: {e}") from e
    if sol.status <= 0:
        raise FitNotConverged(f"the least-squares fit did not converge: {sol.message} ({sol.nfev} evaluations)")
    # a nuisance on a bound is a physical limit (rigid tyres, no relaxation), not a failed search
    at_bound = [n for n, a in zip(names + [f"F_0[{r.experiment.name}]" for r in wind_runs], sol.active_mask) if a]
    if at_bound:
        raise FitNotConverged(
            "the least-squares fit did not converge to a truck: " + ", ".join(at_bound)
            + " ended at the bound of its search range (a model far from this truck, or an input that "
            "does not excite it)"
        )
    res = sol.fun
    rms = float(np.sqrt(np.mean(res**2)))
    if not np.isfinite(rms) or rms > max_residual:
        raise FitNotConverged(
            f"the fitted model does not explain the truck's responses: normalized RMS residual {rms:.3f} "
            f"> {max_residual} (the truck may not be a single-track roll vehicle, or it responds nonlinearly "
            "at these amplitudes)"
        )
    J = sol.jac
    dof = max(1, res.size - J.shape[1])
    s2 = float(res @ res) / dof
    try:
        cov = s2 * np.linalg.inv(J.T @ J)
    except np.linalg.LinAlgError:
        cov = np.full((J.shape[1],) * 2, np.inf)
    p, forces, nuis = unpack(sol.x)
    value = {n: value_of(i, sol.x[i]) for i, n in enumerate(names)}
    # first order: sigma_v = |dv/dt| sigma_t, dv/dt = v (log) or start (linear)
    sig = {n: (abs(value[n]) if logs[i] else abs(start[n])) * float(np.sqrt(max(cov[i, i], 0.0)))
           for i, n in enumerate(names)}
    per_ch = {}
    blocks = res.reshape(-1, len(channels))
    for j, c in enumerate(channels):
        per_ch[model.CHANNELS[c]] = float(np.sqrt(np.mean(blocks[:, j] ** 2)))
    return FitResult(
        names=names,
        start=start,
        value=value,
        sigma_jac=sig,
        controller_params={n: float(p[n]) for n in params.MODEL_PARAMS},
        residual_rms=rms,
        residual_by_channel=per_ch,
        wind_force={r.experiment.name: f for r, f in zip(wind_runs, forces)},
        nuisance=nuis,
        nfev=int(sol.nfev),
        message=str(sol.message),
    )


def seed_spread(records, base: dict, has_ltr: bool, full: FitResult) -> FitResult:
    """full with sigma_seeds: the standard deviation of the per-seed fits (needs >= 2 seeds)."""
    seeds = sorted({r.experiment.seed for r in records})
    if len(seeds) < 2:
        return full
    for s in seeds:
        sub = [r for r in records if r.experiment.seed == s]
        full.per_seed[s] = fit(sub, base, has_ltr).value
    for n in full.names:
        v = np.array([full.per_seed[s][n] for s in seeds])
        full.sigma_seeds[n] = float(np.std(v, ddof=1))
    return full
