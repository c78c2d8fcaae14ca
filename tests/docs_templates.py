"""Templates of the figures that docs/results.md and README.md quote (tests/gen_docs.py fills them).

Edit the wording here; the numbers come from metrics.json (and the crosswind study's JSON) and are
written between `<!-- generated:NAME -->` and `<!-- /generated -->` markers by
`python tests/gen_docs.py` (run by `make reproduce` and `make pin`). The prose that explains causes
stays hand-written in the documents, outside the markers.

A field `{S1.MPC.peak_abs_ltr:.3f}` is the figure `peak_abs_ltr` of the row scenario S1 x controller
MPC of metrics.json, with a Python format spec. `{d.NAME}` is a derived figure from DERIVED below
(a function of the rows `m`, where `m.S1.MPC.peak_abs_ltr` reads like the field). `{study.NAME}` is a
derived figure of the crosswind study from STUDY_DERIVED (a function of the study table
`t[criterion][controller][vx_kmh] -> v_crit_kmh`). A missing row or figure is an error that names
the template, never a silent blank.
"""

from __future__ import annotations


def rng(values, fmt: str, scale: float = 1.0) -> str:
    """'lo-hi' of the values in `fmt` ('lo to hi' if an end is negative), or one number when both
    ends print the same."""
    lo, hi = (format(scale * min(values), fmt), format(scale * max(values), fmt))
    if lo == hi:
        return lo
    return f"{lo} to {hi}" if lo.startswith("-") or hi.startswith("-") else f"{lo}-{hi}"


def _rel(a: float, b: float) -> float:
    """(a / b - 1) in percent."""
    return 100.0 * (a / b - 1.0)


#: derived figures of the metrics rows: name -> function of the rows accessor m
DERIVED = {
    "s2_mpc_vs_lqc": lambda m: _rel(m.S2.MPC.mean_abs_ltr, m.S2.LQC.mean_abs_ltr),
    "s2_absroll_mpc_vs_lqc": lambda m: _rel(m.S2.MPC_absroll.mean_abs_ltr, m.S2.LQC_absroll.mean_abs_ltr),
    # S3: where the MPC's lateral position peaks after the lane change (reference end + largest error)
    "s3_mpc_peak_y": lambda m: m.S3.y_ref_end + m.S3.MPC.max_y_err_after_lc_m,
    "s1_fw": lambda m: rng([m.S1.LQC.wind_force_est_rel_err, m.S1.MPC.wind_force_est_rel_err], ".1f", 100),
    "s2_fw": lambda m: rng([m.S2.LQC.wind_force_est_rel_err, m.S2.MPC.wind_force_est_rel_err], ".0f", 100),
    "s2_fw_absroll": lambda m: rng(
        [m.S2.LQC_absroll.wind_force_est_rel_err, m.S2.MPC_absroll.wind_force_est_rel_err], ".0f", 100
    ),
    "s1_bank": lambda m: rng([m.S1.LQC.bank_est_err_deg, m.S1.MPC.bank_est_err_deg], ".1f"),
    "s2_bank": lambda m: rng([m.S2.LQC.bank_est_err_deg, m.S2.MPC.bank_est_err_deg], ".1f"),
    "s2_bank_absroll": lambda m: rng([m.S2.LQC_absroll.bank_est_err_deg, m.S2.MPC_absroll.bank_est_err_deg], ".1f"),
}

#: README's headline paragraph (one template; wrapped at 100 columns)
HEADLINE = (
    "Headline (15 s at 55 km/h, both FMUs coupled through fmpy; `make reproduce`, details and every "
    "claim in [docs/results.md](docs/results.md)): a 220 km/h step crosswind lifts the uncontrolled "
    "truck's wheels (peak |LTR| {S1.OFF.peak_abs_ltr:.2f}, a wheel off the road for {S1.OFF.lift_s:.2f} s); "
    "LQC and MPC keep |LTR| at {S1.LQC.peak_abs_ltr:.2f} and {S1.MPC.peak_abs_ltr:.2f} and settle in "
    "{S1.LQC.settling_s:.1f} and {S1.MPC.settling_s:.1f} s. On the bumpy banked road with a sine wind (S2) "
    "the MPC halves the LQC's mean |LTR| ({S2.MPC.mean_abs_ltr:.2f} vs {S2.LQC.mean_abs_ltr:.2f}; "
    "OFF {S2.OFF.mean_abs_ltr:.2f}). Not every claim of the paper reproduces: see the table."
)

#: the claims table of docs/results.md: id -> (claim, result); the result's figures are fields
CLAIMS = {
    "1a": (
        "S1: the uncontrolled truck lifts its wheels",
        "**reproduced**: peak \\|LTR\\| {S1.OFF.peak_abs_ltr:.3f}, a wheel off for {S1.OFF.lift_s:.2f} s",
    ),
    "1b": (
        "S1: LQC and MPC keep \\|LTR\\| < 1 and bring it to zero",
        "**reproduced**: peaks {S1.LQC.peak_abs_ltr:.2f} / {S1.MPC.peak_abs_ltr:.2f}, settled after "
        "{S1.LQC.settling_s:.2f} / {S1.MPC.settling_s:.2f} s",
    ),
    "1c": (
        "S1: MPC settles faster than LQC",
        "**not reproduced** with Table 2's weights in SI units: {S1.MPC.settling_s:.2f} s vs "
        "{S1.LQC.settling_s:.2f} s. The MPC's steer rings at about 2 Hz until 8 s (figure, top right). "
        "With the move weight S_r at 1 or 10 instead of 0.1 the MPC settles in 1.6 / 1.1 s (measured "
        "while developing; not a default, because the paper's numbers are the spec). With the "
        "absolute-roll observer: MPC {S1.MPC_absroll.settling_s:.2f} s, LQC {S1.LQC_absroll.settling_s:.2f} s",
    ),
    "1d": (
        "S1: MPC overshoots less than LQC",
        "**not reproduced** in the wind direction (peak LTR MPC {S1.MPC.overshoot_ltr:.3f}, LQC "
        "{S1.LQC.overshoot_ltr:.3f}); reproduced for the rebound past zero (MPC {S1.MPC.undershoot_ltr:.3f}, "
        "LQC {S1.LQC.undershoot_ltr:.3f})",
    ),
    "2": (
        "S2: MPC's mean \\|LTR\\| at least 30 % below LQC's",
        "**reproduced**: {S2.MPC.mean_abs_ltr:.3f} vs {S2.LQC.mean_abs_ltr:.3f} ({d.s2_mpc_vs_lqc:.0f} %), "
        "but mostly because the LQC with the paper's bank and P_b Q-filters (eq. 50) does as badly as no "
        "control (OFF {S2.OFF.mean_abs_ltr:.3f}): it compensates a bank estimate that is "
        "{S2.LQC.bank_est_err_deg:.0f} deg wrong. With the absolute-roll observer: MPC "
        "{S2.MPC_absroll.mean_abs_ltr:.3f} vs LQC {S2.LQC_absroll.mean_abs_ltr:.3f} "
        "({d.s2_absroll_mpc_vs_lqc:.0f} %)",
    ),
    "3a": (
        "S3: without control the truck misses the lane",
        "**reproduced**: RMS lane error {S3.OFF.rms_y_err:.0f} m, {S3.OFF.final_y_err_m:.0f} m off at 15 s",
    ),
    "3b": (
        "S3: with ARS+DBC no wheel lifts",
        "**not reproduced**: LQC lifts a wheel for {S3.LQC.lift_s:.2f} s (peak {S3.LQC.peak_abs_ltr:.2f}), "
        "MPC for {S3.MPC.lift_s:.2f} s (peak {S3.MPC.peak_abs_ltr:.2f}); OFF peaks at "
        "{S3.OFF.peak_abs_ltr:.2f} without lifting. The 10 m lane change in 5 s on a 10 deg bank is what "
        "lifts it",
    ),
    "3c": (
        "S3: MPC tracks Y better than LQC",
        "**not reproduced** with Table 3's weights: RMS error {S3.MPC.rms_y_err:.2f} m vs "
        "{S3.LQC.rms_y_err:.2f} m; the LQC keeps the lane (final error {S3.LQC.final_y_err_m:.2f} m), the "
        "MPC overshoots to {d.s3_mpc_peak_y:.0f} m",
    ),
    "3d": (
        "S3: MPC limits LTR better than LQC",
        "**not reproduced**: peak \\|LTR\\| {S3.MPC.peak_abs_ltr:.2f} vs {S3.LQC.peak_abs_ltr:.2f}",
    ),
    "4a": (
        "the DOB's wind-force estimate converges",
        "**S1 reproduced**: {d.s1_fw} % mean error (bound 10 %); **S2 not**: {d.s2_fw} % "
        "({d.s2_fw_absroll} % with the absolute-roll observer)",
    ),
    "4b": (
        "the DOB's bank estimate converges",
        "**not reproduced**: S1 {d.s1_bank} deg with no bank at all, S2 {d.s2_bank} deg "
        "({d.s2_bank_absroll} deg with the absolute-roll observer); bound 0.5 deg",
    ),
}


#: the crosswind study (docs/results.md, "Beyond the paper"): criterion of the table and its rows
STUDY_CRITERION = "lift"
STUDY_CONTROLLERS = ("OFF", "LQC", "MPC")


def _gain(t, ctrl):
    """Critical wind of `ctrl` minus OFF's, per vehicle speed (km/h)."""
    c = t[STUDY_CRITERION]
    return [c[ctrl][v] - c["OFF"][v] for v in c["OFF"] if v in c[ctrl]]


def _below_off_from(t, ctrl):
    """The lowest vehicle speed from which `ctrl`'s critical wind stays below OFF's ('-' if never)."""
    c = t[STUDY_CRITERION]
    speeds = sorted(v for v in c["OFF"] if v in c[ctrl])
    start = None
    for v in speeds:
        if c[ctrl][v] < c["OFF"][v]:
            start = v if start is None else start
        else:
            start = None
    return "-" if start is None else f"{start:g}"


#: derived figures of the study: name -> function of the table t
STUDY_DERIVED = {
    "mpc_gain": lambda t: rng(_gain(t, "MPC"), ".0f"),
    "lqc_below_off_from": lambda t: _below_off_from(t, "LQC"),
}

#: the study's bullet list (the claims of "Beyond the paper"); causes stay hand-written below it
STUDY_CLAIMS = [
    "MPC raises the critical wind by {study.mpc_gain} km/h at every speed.",
    "**LQC is worse than no control from {study.lqc_below_off_from} km/h up** (its critical wind is "
    "below OFF's there; the cause is discussed below).",
]
