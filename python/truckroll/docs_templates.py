"""Templates of the figures that docs/results.md and README.md quote (truckroll.gen_docs fills them).

Edit the wording here; the numbers come from metrics.json (and the crosswind study's JSON) and are
written between `<!-- generated:NAME -->` and `<!-- /generated -->` markers by
`python -m truckroll.gen_docs` (run by `make reproduce` and `make pin`). The prose that explains causes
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


def holds(ok: bool) -> str:
    return "**holds**" if ok else "**does not hold**"


def _settles_faster(m, a, b):
    ra, rb = getattr(m.S1, a), getattr(m.S1, b)
    return ra.settled and (not rb.settled or ra.settling_s < rb.settling_s)


#: derived figures of the metrics rows: name -> function of the rows accessor m. `ok_*`: whether a
#: claim holds for the defaults (LQC, MPC) or the paper's configuration (LQC_paper, MPC_paper); the
#: same predicates as tests/test_closed_loop.py.
DERIVED = {
    "s2_mpc_vs_lqc": lambda m: _rel(m.S2.MPC.mean_abs_ltr, m.S2.LQC.mean_abs_ltr),
    "s2_paper_mpc_vs_lqc": lambda m: _rel(m.S2.MPC_paper.mean_abs_ltr, m.S2.LQC_paper.mean_abs_ltr),
    "s1_fw": lambda m: rng([m.S1.LQC.wind_force_est_rel_err, m.S1.MPC.wind_force_est_rel_err], ".1f", 100),
    "s2_fw": lambda m: rng([m.S2.LQC.wind_force_est_rel_err, m.S2.MPC.wind_force_est_rel_err], ".1f", 100),
    "s1_fw_paper": lambda m: rng(
        [m.S1.LQC_paper.wind_force_est_rel_err, m.S1.MPC_paper.wind_force_est_rel_err], ".1f", 100
    ),
    "s2_fw_paper": lambda m: rng(
        [m.S2.LQC_paper.wind_force_est_rel_err, m.S2.MPC_paper.wind_force_est_rel_err], ".0f", 100
    ),
    "s1_bank": lambda m: rng([m.S1.LQC.bank_est_err_deg, m.S1.MPC.bank_est_err_deg], ".2f"),
    "s2_bank": lambda m: rng([m.S2.LQC.bank_est_err_deg, m.S2.MPC.bank_est_err_deg], ".2f"),
    "s1_bank_paper": lambda m: rng([m.S1.LQC_paper.bank_est_err_deg, m.S1.MPC_paper.bank_est_err_deg], ".1f"),
    "s2_bank_paper": lambda m: rng([m.S2.LQC_paper.bank_est_err_deg, m.S2.MPC_paper.bank_est_err_deg], ".1f"),
    "ok_1b": lambda m: holds(all(
        getattr(m.S1, c).peak_abs_ltr < 1 and getattr(m.S1, c).lift_s == 0 and getattr(m.S1, c).settled
        for c in ("LQC", "MPC"))),
    "ok_1b_paper": lambda m: holds(all(
        getattr(m.S1, c).peak_abs_ltr < 1 and getattr(m.S1, c).lift_s == 0 and getattr(m.S1, c).settled
        for c in ("LQC_paper", "MPC_paper"))),
    "ok_1c": lambda m: holds(_settles_faster(m, "MPC", "LQC")),
    "ok_1c_paper": lambda m: holds(_settles_faster(m, "MPC_paper", "LQC_paper")),
    "ok_1d": lambda m: holds(m.S1.MPC.overshoot_ltr < m.S1.LQC.overshoot_ltr),
    "ok_1d_paper": lambda m: holds(m.S1.MPC_paper.overshoot_ltr < m.S1.LQC_paper.overshoot_ltr),
    "ok_2": lambda m: holds(m.S2.MPC.mean_abs_ltr <= 0.7 * m.S2.LQC.mean_abs_ltr),
    "ok_2_paper": lambda m: holds(m.S2.MPC_paper.mean_abs_ltr <= 0.7 * m.S2.LQC_paper.mean_abs_ltr),
    "ok_3b": lambda m: holds(m.S3.LQC.lift_s == 0 and m.S3.MPC.lift_s == 0),
    "ok_3b_paper": lambda m: holds(m.S3.LQC_paper.lift_s == 0 and m.S3.MPC_paper.lift_s == 0),
    "ok_3c": lambda m: holds(m.S3.MPC.rms_y_err < m.S3.LQC.rms_y_err),
    "ok_3c_paper": lambda m: holds(m.S3.MPC_paper.rms_y_err < m.S3.LQC_paper.rms_y_err),
    "ok_3d": lambda m: holds(m.S3.MPC.peak_abs_ltr < m.S3.LQC.peak_abs_ltr),
    "ok_3d_paper": lambda m: holds(m.S3.MPC_paper.peak_abs_ltr < m.S3.LQC_paper.peak_abs_ltr),
}

#: README's headline paragraph (one template; wrapped at 100 columns)
HEADLINE = (
    "Headline (15 s at 55 km/h, both FMUs coupled through fmpy; `make reproduce`, details and every "
    "claim in [docs/results.md](docs/results.md)): a 220 km/h step crosswind lifts the uncontrolled "
    "truck's wheels (peak |LTR| {S1.OFF.peak_abs_ltr:.2f}, a wheel off the road for {S1.OFF.lift_s:.2f} s); "
    "with the shipped defaults LQC and MPC keep |LTR| at {S1.LQC.peak_abs_ltr:.2f} and "
    "{S1.MPC.peak_abs_ltr:.2f} and no wheel lifts. On the bumpy banked road with a sine wind (S2) OFF lifts "
    "for {S2.OFF.lift_s:.1f} s, LQC and MPC peak at {S2.LQC.peak_abs_ltr:.2f} and {S2.MPC.peak_abs_ltr:.2f}; "
    "in the ARS+DBC lane change (S3) the MPC ends {S3.MPC.y_err_end_m:.2f} m from the lane's centre without "
    "a lift. The paper's own configuration (rows `*_paper`) lifts in S2 and S3: see the tables."
)

#: the claims table of docs/results.md: id -> (claim, result); the result's figures are fields.
#: Each claim is judged for the defaults (LQC, MPC) and the paper's configuration (LQC_paper,
#: MPC_paper); the causes are discussed in the prose below the table.
CLAIMS = {
    "1a": (
        "S1: the uncontrolled truck lifts its wheels",
        "{d.ok_1a}: peak \\|LTR\\| {S1.OFF.peak_abs_ltr:.3f}, a wheel off for {S1.OFF.lift_s:.2f} s",
    ),
    "1b": (
        "S1: LQC and MPC keep \\|LTR\\| < 1 and bring it to zero",
        "defaults {d.ok_1b}: peaks {S1.LQC.peak_abs_ltr:.2f} / {S1.MPC.peak_abs_ltr:.2f}, settled after "
        "{S1.LQC.settling_s:.2f} / {S1.MPC.settling_s:.2f} s; paper {d.ok_1b_paper}: peaks "
        "{S1.LQC_paper.peak_abs_ltr:.2f} / {S1.MPC_paper.peak_abs_ltr:.2f}, settled "
        "{S1.LQC_paper.settled} / {S1.MPC_paper.settled} ({S1.LQC_paper.settling_s:.2f} / "
        "{S1.MPC_paper.settling_s:.2f} s)",
    ),
    "1c": (
        "S1: MPC settles faster than LQC",
        "defaults {d.ok_1c}: MPC {S1.MPC.settling_s:.2f} s vs LQC {S1.LQC.settling_s:.2f} s; paper "
        "{d.ok_1c_paper}: MPC {S1.MPC_paper.settling_s:.2f} s (settled {S1.MPC_paper.settled}) vs LQC "
        "{S1.LQC_paper.settling_s:.2f} s (settled {S1.LQC_paper.settled})",
    ),
    "1d": (
        "S1: MPC overshoots less than LQC",
        "defaults {d.ok_1d}: peak LTR in the wind direction MPC {S1.MPC.overshoot_ltr:.3f}, LQC "
        "{S1.LQC.overshoot_ltr:.3f}; paper {d.ok_1d_paper}: MPC {S1.MPC_paper.overshoot_ltr:.3f}, LQC "
        "{S1.LQC_paper.overshoot_ltr:.3f}",
    ),
    "2": (
        "S2: MPC's mean \\|LTR\\| at least 30 % below LQC's",
        "defaults {d.ok_2}: {S2.MPC.mean_abs_ltr:.3f} vs {S2.LQC.mean_abs_ltr:.3f} ({d.s2_mpc_vs_lqc:+.0f} %; "
        "both far below OFF's {S2.OFF.mean_abs_ltr:.3f}); paper {d.ok_2_paper}: {S2.MPC_paper.mean_abs_ltr:.3f} "
        "vs {S2.LQC_paper.mean_abs_ltr:.3f} ({d.s2_paper_mpc_vs_lqc:+.0f} %)",
    ),
    "3a": (
        "S3: without control the truck misses the lane",
        "{d.ok_3a}: RMS lane error {S3.OFF.rms_y_err:.0f} m, {S3.OFF.final_y_err_m:.0f} m off at 15 s",
    ),
    "3b": (
        "S3: with ARS+DBC no wheel lifts",
        "defaults {d.ok_3b}: LQC and MPC peak at {S3.LQC.peak_abs_ltr:.2f} and {S3.MPC.peak_abs_ltr:.2f}, "
        "lift {S3.LQC.lift_s:.2f} / {S3.MPC.lift_s:.2f} s; paper {d.ok_3b_paper}: LQC lifts for "
        "{S3.LQC_paper.lift_s:.2f} s (peak {S3.LQC_paper.peak_abs_ltr:.2f}), MPC for {S3.MPC_paper.lift_s:.2f} s "
        "(peak {S3.MPC_paper.peak_abs_ltr:.2f}); OFF peaks at {S3.OFF.peak_abs_ltr:.2f}",
    ),
    "3c": (
        "S3: MPC tracks Y better than LQC",
        "defaults {d.ok_3c}: RMS error {S3.MPC.rms_y_err:.2f} m vs {S3.LQC.rms_y_err:.2f} m, at 15 s "
        "{S3.MPC.y_err_end_m:.2f} m vs {S3.LQC.y_err_end_m:.2f} m; paper {d.ok_3c_paper}: "
        "{S3.MPC_paper.rms_y_err:.2f} m vs {S3.LQC_paper.rms_y_err:.2f} m",
    ),
    "3d": (
        "S3: MPC limits LTR better than LQC",
        "defaults {d.ok_3d}: peak \\|LTR\\| {S3.MPC.peak_abs_ltr:.2f} vs {S3.LQC.peak_abs_ltr:.2f}; paper "
        "{d.ok_3d_paper}: {S3.MPC_paper.peak_abs_ltr:.2f} vs {S3.LQC_paper.peak_abs_ltr:.2f}",
    ),
    "4a": (
        "the DOB's wind-force estimate converges (mean error within 10 %)",
        "defaults {d.ok_4a}: S1 {d.s1_fw} %, S2 {d.s2_fw} %; paper {d.ok_4a_paper}: S1 {d.s1_fw_paper} %, "
        "S2 {d.s2_fw_paper} %",
    ),
    "4b": (
        "the DOB's bank estimate converges (mean error within 0.5 deg)",
        "defaults {d.ok_4b}: S1 {d.s1_bank} deg (no bank), S2 {d.s2_bank} deg; paper {d.ok_4b_paper}: "
        "S1 {d.s1_bank_paper} deg, S2 {d.s2_bank_paper} deg",
    ),
}

DERIVED.update(
    {
        "ok_1a": lambda m: holds(m.S1.OFF.peak_abs_ltr > 1 and m.S1.OFF.lift_s > 0),
        "ok_3a": lambda m: holds(not m.S3.OFF.lane_kept),
        "ok_4a": lambda m: holds(all(
            getattr(getattr(m, s), c).wind_force_est_rel_err <= 0.10 for s in ("S1", "S2") for c in ("LQC", "MPC"))),
        "ok_4a_paper": lambda m: holds(all(
            getattr(getattr(m, s), c).wind_force_est_rel_err <= 0.10
            for s in ("S1", "S2") for c in ("LQC_paper", "MPC_paper"))),
        "ok_4b": lambda m: holds(all(
            getattr(getattr(m, s), c).bank_est_err_deg <= 0.5 for s in ("S1", "S2") for c in ("LQC", "MPC"))),
        "ok_4b_paper": lambda m: holds(all(
            getattr(getattr(m, s), c).bank_est_err_deg <= 0.5
            for s in ("S1", "S2") for c in ("LQC_paper", "MPC_paper"))),
    }
)


#: the crosswind study (docs/results.md, "Beyond the paper"): criterion of the table and its rows
STUDY_CRITERION = "lift"
STUDY_CONTROLLERS = ("OFF", "LQC", "MPC", "LQC_paper", "MPC_paper")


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


def _gain_text(t, ctrl):
    """The range of `ctrl`'s gain over OFF where both are in the bracket, and at how many speeds
    `ctrl` held the whole bracket (no lift up to its upper end)."""
    g = _gain(t, ctrl)
    finite = [x for x in g if x != float("inf")]
    n_inf = len(g) - len(finite)
    text = rng(finite, "+.0f") if finite else "-"
    if n_inf:
        text += f" (and no lift within the bracket at {n_inf} of {len(g)} speeds)"
    return text


#: derived figures of the study: name -> function of the table t
STUDY_DERIVED = {
    "mpc_gain": lambda t: _gain_text(t, "MPC"),
    "lqc_gain": lambda t: _gain_text(t, "LQC"),
    "mpc_paper_gain": lambda t: _gain_text(t, "MPC_paper"),
    "lqc_paper_gain": lambda t: _gain_text(t, "LQC_paper"),
    "lqc_below_off_from": lambda t: _below_off_from(t, "LQC"),
    "lqc_paper_below_off_from": lambda t: _below_off_from(t, "LQC_paper"),
}

#: the study's bullet list (the claims of "Beyond the paper"); causes stay hand-written below it
STUDY_CLAIMS = [
    "With the defaults the MPC raises the critical wind over OFF by {study.mpc_gain} km/h and the LQC by "
    "{study.lqc_gain} km/h.",
    "The paper's configuration: MPC_paper {study.mpc_paper_gain} km/h, LQC_paper {study.lqc_paper_gain} km/h; "
    "the paper's LQC is below OFF from {study.lqc_paper_below_off_from} km/h up ('-': at no speed).",
]
