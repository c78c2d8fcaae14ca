"""The fit tool: identification runs on a truck FMU, the least-squares fit, the closed-loop check and
the output files, all or nothing (docs/fit.md). `fit_truck(...)` from Python, python -m truckroll.fit
(`make fit`) from the shell.

Output directory (written in a temporary sibling directory, renamed into place when complete):
  RolloverController_fitted.ssv  the controller's vehicle parameters (SSP 1.0 parameter values)
  FittedLoop.ssp                 the S1 closed loop of the truck and the controller with them (fmpy)
  fit.json                       every fitted quantity: start, value, uncertainties, truth if known,
                                 the residuals, the identification runs, the check's figures
  fit.md                         the parameter table and the closed-loop table
  check.png                      LTR of the closed-loop check
"""

from __future__ import annotations

import json
import math
import shutil
import tempfile
import time
from pathlib import Path

from truckroll import cosim

from . import check, experiments, lsq, params, ssv, tasks
from .experiments import FitInputError

SEEDS = (1, 2)
SPEEDS_KMH = (45.0, 55.0, 65.0)


def _md_vars(fmu) -> tuple[dict, dict]:
    try:
        _, md = cosim.unpack(fmu)
    except Exception as e:  # not a zip, no modelDescription, ...
        raise FitInputError(f"cannot read the truck FMU {fmu}: {e}") from e
    if md.coSimulation is None:
        raise FitInputError(f"{fmu} has no co-simulation interface (FMI 2.0 CS needed)")
    return {v.name: v.causality for v in md.modelVariables}, {v.name: v for v in md.modelVariables}


def base_parameters(controller_fmu, truck_vars: dict, truck_values: dict) -> tuple[dict, dict]:
    """(start set, where each KNOWN value came from): the controller's defaults, with the known
    geometry (params.KNOWN) taken from the truck where it has a parameter of that name."""
    d = cosim.fmu_defaults(controller_fmu)
    base = {n: float(d[n]) for n in params.MODEL_PARAMS}
    source = {}
    for n in params.KNOWN:
        if truck_vars.get(n) == "parameter" and n in truck_values:
            base[n] = float(truck_values[n])
            source[n] = "truck"
        else:
            source[n] = "controller default"
    return base, source


def _client(workers: int, scheduler: str | None):
    if workers <= 0 and not scheduler:
        return None, None
    from distributed import Client, LocalCluster

    if scheduler:
        from truckroll.study import StudyInputError, connect

        try:
            return connect(scheduler, 5.0), None
        except StudyInputError as e:
            raise FitInputError(str(e)) from None
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None)
    return Client(cluster), cluster


def fit_truck(truck_fmu, controller_fmu, out_dir, plant_params_file=None, truth: dict | None = None,
              workers: int = 2, scheduler: str | None = None, seeds=SEEDS, speeds_kmh=SPEEDS_KMH,
              do_check: bool = True, amplitude_scale: float = 1.0, log=print) -> dict:
    """Run everything and write out_dir (see the module docstring); returns the summary written to
    fit.json. FitInputError (or a subclass) with a clear message on bad input; out_dir is then left
    as it was."""
    wall0 = time.perf_counter()
    truck_fmu, controller_fmu, out_dir = Path(truck_fmu), Path(controller_fmu), Path(out_dir)
    if not truck_fmu.is_file():
        raise FitInputError(f"truck FMU not found: {truck_fmu}")
    causality, _ = _md_vars(truck_fmu)
    caps = experiments.check_interface(causality)
    plant_params = ssv.read_ssv(plant_params_file) if plant_params_file else {}
    plant_params = {k.removeprefix("plant."): v for k, v in plant_params.items()}
    bad = [k for k in plant_params if causality.get(k) != "parameter"]
    if bad:
        raise FitInputError(f"PLANT_PARAMS names no parameter of the truck FMU: {', '.join(bad)}")
    truck_values = {**cosim.fmu_defaults(truck_fmu), **plant_params}
    base, known_source = base_parameters(controller_fmu, causality, truck_values)
    vx = float(truck_values.get("vx0", 55.0 * experiments.KMH))
    exps = experiments.design(caps, seeds, speeds_kmh, base, vx)
    if amplitude_scale != 1.0:
        exps = [experiments.Experiment(e.kind, e.seed, e.vx_kmh, e.amplitude * amplitude_scale) for e in exps]
    log(f"truck {truck_fmu.name}: inputs used {', '.join(k for k in ('brake', 'wind') if caps[k]) or 'steer only'}"
        f"{', LTR output used' if caps['ltr'] else ''}; {len(exps)} identification runs")
    client, cluster = _client(workers, scheduler)
    try:
        t_runs = time.perf_counter()
        jobs = [("truckroll.fit.experiments", "run", (str(truck_fmu.resolve()), e, plant_params, caps), {}, e.name) for e in exps]
        records = tasks.run_all(client, jobs, "identification", log)
        t_runs = time.perf_counter() - t_runs
        t_fit = time.perf_counter()
        result = lsq.fit(records, base, caps["ltr"])
        result = lsq.seed_spread(records, base, caps["ltr"], result)
        t_fit = time.perf_counter() - t_fit
        log(f"fit: {result.nfev} evaluations, normalized RMS residual {result.residual_rms:.3f}, {t_fit:.1f} s")
        checks = {}
        t_check = time.perf_counter()
        if do_check:
            scen = check.scenarios_for({k for k, c in causality.items() if c == "parameter"})
            own = set(scen) == set(check.SCENARIOS)  # the truck has TruckPlant's profiles
            scen_names = sorted(scen)
            sets = {"default": {}, "fitted": result.controller_params}
            if truth is not None:
                sets["true"] = {n: float(truth[n]) for n in params.MODEL_PARAMS}
            jobs, keys = [], []
            for sc in scen_names:
                for row in check.ROWS:
                    for s, veh in sets.items():
                        jobs.append(("truckroll.fit.check", "run_one",
                                     (str(truck_fmu.resolve()), str(controller_fmu.resolve()), sc, row, veh,
                                      plant_params, own), {}, f"{sc}-{row}-{s}"))
                        keys.append((sc, row, s))
            checks = dict(zip(keys, tasks.run_all(client, jobs, "closed loop", log)))
        t_check = time.perf_counter() - t_check
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()

    tq = params.derived(truth) if truth is not None else None
    summary = {
        "truck_fmu": truck_fmu.name,
        "plant_params": plant_params,
        "capabilities": caps,
        "known": {n: {"value": base[n], "from": known_source[n]} for n in params.KNOWN},
        "kept_default": [n for n in ("m_uf", "m_ur") if "m_s" not in result.names]
        + [n for n, f in (("r", "ltr"), ("l_w", "wind"), ("h_w", "wind")) if n not in result.names],
        "fitted": {
            n: {
                "start": result.start[n], "value": result.value[n], "sigma_jacobian": result.sigma_jac[n],
                "sigma_seeds": result.sigma_seeds.get(n), "truth": None if tq is None else float(tq[n]),
                "needs": next(f.needs for f in params.FITTED if f.name == n),
            }
            for n in result.names
        },
        "per_seed": {str(k): v for k, v in result.per_seed.items()},
        "wind_force_N": result.wind_force,
        "nuisance": result.nuisance,
        "residual_rms": result.residual_rms,
        "residual_by_channel": result.residual_by_channel,
        "controller_params": result.controller_params,
        "experiments": [{"name": r.experiment.name, "kind": r.experiment.kind, "amplitude": r.experiment.amplitude,
                         "vx": r.vx} for r in records],
        "check": {f"{k[0]}/{k[1]}/{k[2]}": {a: b for a, b in v.items() if a != "trace"} for k, v in checks.items()},
        "timing_s": {"identification_runs": t_runs, "fit": t_fit, "closed_loop_check": t_check,
                     "total": time.perf_counter() - wall0, "workers": workers if not scheduler else scheduler},
    }
    _write_all(out_dir, summary, result, checks, truck_fmu, controller_fmu, plant_params, caps)
    log(f"wrote {out_dir}")
    return summary


def report_md(summary: dict, checks: dict) -> str:
    lines = [f"# Controller fit for {summary['truck_fmu']}", "",
             f"Normalized RMS residual {summary['residual_rms']:.3f} "
             f"({', '.join(f'{k} {v:.3f}' for k, v in summary['residual_by_channel'].items())}).", "",
             "| quantity | from | start | fitted | sigma (Jacobian) | sigma (seeds) | truth | error |",
             "|---|---|---|---|---|---|---|---|"]
    for n, f in summary["fitted"].items():
        tr = f["truth"]
        err = f"{100 * (f['value'] / tr - 1):+.1f} %" if tr else "-"
        ss = f"{f['sigma_seeds']:.4g}" if f["sigma_seeds"] is not None else "-"
        lines.append(f"| {n} | {f['needs']} | {f['start']:.5g} | {f['value']:.5g} | {f['sigma_jacobian']:.3g} | "
                     f"{ss} | {tr:.5g} | {err} |" if tr else
                     f"| {n} | {f['needs']} | {f['start']:.5g} | {f['value']:.5g} | {f['sigma_jacobian']:.3g} | "
                     f"{ss} | - | - |")
    lines += ["", "Known (not fitted): " + ", ".join(f"{n} = {k['value']:g} ({k['from']})"
                                                    for n, k in summary["known"].items()),
              "Kept at the controller's default: " + (", ".join(summary["kept_default"]) or "none")
              + "; the front/rear splits of k_phi and b_phi and the ratio m_u/m_s always (only the sums enter).",
              "Identification-model nuisances (not given to the controller): "
              + ", ".join(f"{k} = {v:.4g}" for k, v in summary.get("nuisance", {}).items()), ""]
    if checks:
        lines += ["Closed loop (peak |LTR|, steady LTR of the last 3 s, wheel lift):", "", check.table(checks), ""]
    return "\n".join(lines)


def _write_all(out_dir: Path, summary, result, checks, truck_fmu, controller_fmu, plant_params, caps) -> None:
    """Write everything into a fresh sibling temporary directory, then swap it in for out_dir."""
    out_dir = out_dir.resolve()
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.part-", dir=out_dir.parent))
    try:
        (tmp / "RolloverController_fitted.ssv").write_bytes(
            ssv.ssv_bytes(result.controller_params, "RolloverController_fitted"))
        if all(math.isfinite(v) for v in result.controller_params.values()):
            loop_ctrl = {"controller": 2, **result.controller_params}
            ssv.write_closed_loop_ssp(tmp / "FittedLoop.ssp", truck_fmu, controller_fmu,
                                      _ssp_plant_params(plant_params, caps, truck_fmu), loop_ctrl)
        (tmp / "fit.json").write_text(json.dumps(summary, indent=1, default=float))
        (tmp / "fit.md").write_text(report_md(summary, checks))
        if checks:
            check.figure(checks, tmp / "check.png")
        old = None
        if out_dir.exists():
            old = out_dir.with_name(f".{out_dir.name}.old-{tmp.name[-8:]}")
            out_dir.rename(old)
        tmp.rename(out_dir)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def _ssp_plant_params(plant_params: dict, caps: dict, truck_fmu) -> dict:
    """The truck's parameters in the SSP: PLANT_PARAMS and, where the truck has TruckPlant's wind
    profile, S1's step wind (the package then runs S1); fmpy cannot bind a false Boolean, so those
    are left out (study/ssp.py)."""
    causality, _ = _md_vars(truck_fmu)
    out = {k: v for k, v in plant_params.items() if not (isinstance(v, bool) and not v)}
    s1 = check.SCENARIOS["S1"].plant_params
    if all(causality.get(k) == "parameter" for k in s1):
        out = {**s1, **out}
    return out
