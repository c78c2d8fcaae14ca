#!/usr/bin/env python3
"""Robustness of the rows beyond the paper's three runs: the packaged FMUs through fmpy on

- S2 with 10 bank seeds x 2 sensor-noise seeds (`S2seeds`),
- S1 at vehicle speeds of 40-90 km/h (`S1speeds`),
- S3 with driver pulses of 0.3-0.7 s (`S3pulses`), and with a faster lane change (10 m in 3 s, a raised
  cosine: `S3fast`),
- S1 and S2 on a truck the controller was not tuned for: plant sprung mass +20 %, CG height above the
  roll axis +10 %, cornering stiffness -15 %, the controller's internal model unchanged (`truck`).

A run that the FMUs end with an error (the truck leaves the models' range: it rolls over or spins, and
the plant or the controller refuses to go on) counts as a lift and is listed as "run ended"; the figures
of the table are the worst of the runs that reached the end.

For each set and row: how many runs lifted a wheel (plant `wheel_lift`), the largest peak |LTR| and
lift time, and the worst observer errors. Writes results/robustness.json (one object per run, and the
summary) and prints the summary table.

    python truckroll.robustness --out results [--sets S2seeds,S1speeds,S3pulses,truck] [--rows OFF,MPC]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from truckroll import cosim, metrics
from truckroll.contract import CONTRACT, Profile
from truckroll.scenarios import CONTROLLER_BY_NAME, CONTROLLERS, KMH, SCENARIOS

#: The truck the controller was not tuned for: these plant parameters scaled from the plant FMU's
#: declared defaults (the controller keeps its own defaults).
OTHER_TRUCK_SCALE = {"m_s": 1.2, "h": 1.1, "C_f": 0.85, "C_r": 0.85}


def other_truck(plant_fmu) -> dict[str, float]:
    """Plant-parameter overrides of the other truck: OTHER_TRUCK_SCALE applied to the start values the
    plant FMU declares (so the truck's numbers are written once, in the model description)."""
    d = cosim.fmu_defaults(plant_fmu)
    return {name: float(d[name]) * k for name, k in OTHER_TRUCK_SCALE.items()}

SETS = ("S2seeds", "S1speeds", "S3pulses", "S3fast", "truck")


#: S3's 10 m lane change as a raised cosine over 0.5-3.5 s (peak lateral acceleration 5.5 m/s^2,
#: against 2.3 m/s^2 of the 5 s minimum-jerk one): more than the truck can follow on S3's 10 deg
#: bank without lifting, so a controller has to lag the reference (the contract's
#: `scenarios.S3.y_ref_variants.fast`).
fast_lane_change: Profile = CONTRACT.scenarios["S3"].y_ref_variants["fast"]


DEFAULT_ROWS = ("OFF", "LQC", "MPC", "LQC_paper", "MPC_paper")


def variants(set_name: str, plant_fmu=None) -> list[tuple[str, str, dict]]:
    """(scenario, variant label, plant-parameter overrides) of one set (`truck` needs the plant FMU)."""
    if set_name == "S2seeds":
        return [
            ("S2", f"bank seed {b}, noise seed {n}", {"bank_seed": b, "seed": n}) for b in range(1, 11) for n in (1, 2)
        ]
    if set_name == "S1speeds":
        return [("S1", f"{v} km/h", {"vx0": v * KMH}) for v in (40, 50, 60, 70, 80, 90)]
    if set_name == "S3pulses":
        return [("S3", f"pulse {d} s", {"driver_duration": d}) for d in (0.3, 0.4, 0.5, 0.6, 0.7)]
    if set_name == "S3fast":
        return [("S3", "lane change in 3 s", {"_y_ref": "fast"})]
    if set_name == "truck":
        return [(s, "m_s +20 %, h +10 %, C -15 %", other_truck(plant_fmu)) for s in ("S1", "S2")]
    raise ValueError(f"unknown set {set_name!r} (known: {', '.join(SETS)})")


def _one(job):
    plant, ctrl, set_name, scen_name, label, overrides, row = job
    scen = SCENARIOS[scen_name]
    overrides = dict(overrides)
    if overrides.pop("_y_ref", None) == "fast":
        scen = dataclasses.replace(scen, y_ref=fast_lane_change, lane_change_end=fast_lane_change.end)
    scen = dataclasses.replace(scen, plant_params={**scen.plant_params, **overrides})
    head = {"set": set_name, "scenario": scen_name, "variant": label, "controller": row}
    try:
        run = cosim.run_closed_loop(plant, ctrl, scen, CONTROLLER_BY_NAME[row], logging_on=False)
    except cosim.CosimError as e:
        # the truck left the range of the models (rolled over, spun: the plant or the controller
        # refuses to go on): counted as a lift, with the reason
        return {**head, "failed": str(e)[:300]}
    m = metrics.compute(run, scen, row)
    keep = (
        "peak_abs_ltr",
        "mean_abs_ltr",
        "lift_s",
        "wind_force_est_rel_err",
        "bank_est_err_deg",
        "final_y_err_m",
        "y_err_end_m",
    )
    return {**head, **{k: m[k] for k in keep if k in m}}


def summarize(runs: list[dict]) -> list[dict]:
    """One row per (set, controller): lifted runs, worst peak |LTR| and lift time, worst observer errors."""
    out = []
    keys = sorted({(r["set"], r["controller"]) for r in runs}, key=lambda k: (SETS.index(k[0]), k[1]))
    order = {c.name: i for i, c in enumerate(CONTROLLERS)}
    keys.sort(key=lambda k: (SETS.index(k[0]), order.get(k[1], 99)))
    for s, c in keys:
        rr = [r for r in runs if r["set"] == s and r["controller"] == c]
        ok = [r for r in rr if "failed" not in r]
        lifted = [r for r in rr if "failed" in r or r["lift_s"] > 0]

        def worst(key):
            return max((r[key] for r in ok), default=0.0)

        row = {
            "set": s,
            "controller": c,
            "runs": len(rr),
            "lifted": len(lifted),
            "failed": len(rr) - len(ok),
            "max_peak_abs_ltr": worst("peak_abs_ltr"),
            "max_lift_s": worst("lift_s"),
            "max_bank_est_err_deg": worst("bank_est_err_deg"),
            "max_wind_force_est_rel_err": worst("wind_force_est_rel_err"),
            "lifted_in": [
                (r["variant"] if r["set"] != "truck" else r["scenario"]) + (" (run ended)" if "failed" in r else "")
                for r in lifted
            ],
        }
        ends = [r["y_err_end_m"] for r in rr if "y_err_end_m" in r]
        if ends:
            row["max_y_err_end_m"] = max(ends)
        out.append(row)
    return out


def format_summary(rows: list[dict]) -> str:
    head = f"{'set':9} {'controller':10} {'runs':>4} {'lifted':>6} {'max|LTR|':>8} {'max lift s':>10} " \
           f"{'bank err':>8} {'F_w err':>7} {'Y err end':>9}  lifted in"
    lines = [head, "-" * len(head)]
    for r in rows:
        ye = f"{r['max_y_err_end_m']:.2f}" if "max_y_err_end_m" in r else "-"
        lines.append(
            f"{r['set']:9} {r['controller']:10} {r['runs']:4d} {r['lifted']:6d} {r['max_peak_abs_ltr']:8.3f} "
            f"{r['max_lift_s']:10.2f} {r['max_bank_est_err_deg']:8.2f} {r['max_wind_force_est_rel_err']:7.1%} "
            f"{ye:>9}  {', '.join(r['lifted_in'])[:70]}"
        )
    return "\n".join(lines)


def run_sets(plant, ctrl, sets, rows, jobs=2, progress=True) -> list[dict]:
    work = [
        (str(plant), str(ctrl), s, scen, label, ov, row)
        for s in sets
        for scen, label, ov in variants(s, plant)
        for row in rows
    ]
    out = []
    t0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        for i, r in enumerate(pool.map(_one, work), 1):
            out.append(r)
            if progress and (i % 20 == 0 or i == len(work)):
                print(f"  robustness: {i}/{len(work)} runs, {time.perf_counter() - t0:.0f} s", flush=True)
    return out


def main(argv=None) -> int:
    fmu_dir = cosim.default_fmu_dir()
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="results")
    ap.add_argument("--sets", default=",".join(SETS))
    ap.add_argument("--rows", default=",".join(DEFAULT_ROWS))
    ap.add_argument("--plant", default=str(fmu_dir / "TruckPlant.fmu"))
    ap.add_argument("--controller", default=str(fmu_dir / "RolloverController.fmu"))
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args(argv)
    sets = [s for s in args.sets.split(",") if s]
    rows = [r for r in args.rows.split(",") if r]
    for r in rows:
        if r not in CONTROLLER_BY_NAME:
            ap.error(f"unknown row {r!r}")
    runs = run_sets(args.plant, args.controller, sets, rows, args.jobs)
    summary = summarize(runs)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "robustness.json").write_text(json.dumps({"summary": summary, "runs": runs}, indent=1))
    print()
    print(format_summary(summary))
    print(f"wrote {out / 'robustness.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
