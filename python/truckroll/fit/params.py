"""Which of the controller's internal-model parameters the fit estimates, from which experiment, and
which keep their value (docs/fit.md, "Identifiability").

The model's responses to steer are unchanged when every mass, inertia, stiffness and damping is
scaled by one factor (all its equations are homogeneous in them), so the steer runs fix ratios only;
the absolute scale needs an input of known size in newtons: the differential rear brake (a yaw
moment t_w/(2 R_w)(T_rl - T_rr)). Only sums enter the model (k_phi = k_f + k_r, b_phi = b_f + b_r,
m_u = m_uf + m_ur); the fit keeps the default front/rear split of each sum and the default m_u/m_s.
"""

from __future__ import annotations

from dataclasses import dataclass

#: the controller's vehicle parameters the model uses (fmu-controller/src/vehicle.rs)
MODEL_PARAMS = (
    "m_s", "m_uf", "m_ur", "I_xx", "I_xz", "I_zz", "h", "r", "h_u",
    "l_f", "l_r", "t_w", "C_f", "C_r", "k_f", "k_r", "b_f", "b_r", "R_w", "l_w", "h_w",
)

#: geometry a user knows from the drawing: taken from the truck FMU's parameters of the same name
#: (its start values, then PLANT_PARAMS) when it has them, else the controller's defaults; never fitted
KNOWN = ("l_f", "l_r", "t_w", "R_w", "h_u")


@dataclass(frozen=True)
class Fitted:
    """One fitted quantity: its controller name(s) and the experiment kind that makes it identifiable."""

    name: str  # the controller parameter (for a sum: the name reported, e.g. "k_phi")
    needs: str  # "steer", "brake" (absolute scale), "wind", "ltr" (a truck LTR output)
    lo: float  # bounds, as factors of the starting value
    hi: float
    log: bool = True  # searched in log(value / start); False: in value / start - 1 (may cross zero)


#: in this order; "needs" says which experiment must have run for it to be fitted
FITTED = (
    Fitted("C_f", "steer", 0.2, 5.0),
    Fitted("C_r", "steer", 0.2, 5.0),
    Fitted("I_zz", "steer", 0.2, 5.0),
    Fitted("k_phi", "steer", 0.2, 5.0),
    Fitted("b_phi", "steer", 0.1, 10.0),
    Fitted("J_roll", "steer", 0.2, 5.0),  # I_xx + m_s h^2, the roll inertia about the roll axis
    Fitted("m_s_h", "steer", 0.2, 5.0),  # m_s h
    Fitted("I_xz", "steer", -3.0, 5.0, log=False),  # a product of inertia: any sign
    Fitted("m_s", "brake", 0.3, 3.0),
    Fitted("r", "ltr", 0.3, 3.0),
    Fitted("l_w", "wind", 0.05, 20.0),
    Fitted("h_w", "wind", 0.3, 3.0),
)


def derived(p: dict) -> dict:
    """The fitted quantities of a controller parameter set (k_phi, b_phi, J_roll, m_s_h and the rest)."""
    q = {n: p[n] for n in MODEL_PARAMS}
    q["k_phi"] = p["k_f"] + p["k_r"]
    q["b_phi"] = p["b_f"] + p["b_r"]
    q["J_roll"] = p["I_xx"] + p["m_s"] * p["h"] ** 2
    q["m_s_h"] = p["m_s"] * p["h"]
    return q


def apply(base: dict, values: dict) -> dict:
    """The controller parameter set `base` with the fitted quantities `values` put in: a sum keeps
    base's front/rear split, m_s moves m_uf, m_ur with it (base's ratio), h = m_s_h / m_s and
    I_xx = J_roll - m_s h^2 follow from the lumped roll quantities."""
    p = dict(base)
    q = derived(base)
    q.update(values)
    for n in ("C_f", "C_r", "I_zz", "I_xz", "r", "l_w", "h_w"):
        p[n] = q[n]
    if "m_s" in values:
        s = q["m_s"] / base["m_s"]
        p["m_s"], p["m_uf"], p["m_ur"] = q["m_s"], base["m_uf"] * s, base["m_ur"] * s
    for total, (a, b) in (("k_phi", ("k_f", "k_r")), ("b_phi", ("b_f", "b_r"))):
        f = base[a] / (base[a] + base[b])
        p[a], p[b] = q[total] * f, q[total] * (1 - f)
    p["h"] = q["m_s_h"] / p["m_s"]
    p["I_xx"] = q["J_roll"] - p["m_s"] * p["h"] ** 2
    return p


def fitted_for(kinds: set[str]) -> list[Fitted]:
    """The quantities fitted when the experiment kinds `kinds` ran (and "ltr" if the truck has LTR)."""
    return [f for f in FITTED if f.needs in kinds]


def truck_plant_truth(plant: dict) -> dict:
    """TruckPlant's parameters (fmu-plant/src/params.rs names, after PLANT_PARAMS) in the controller's
    terms: the controller's vehicle parameters have the plant's names and meanings, so each is the
    plant's value of that name. What the linear model cannot hold (tyre roll compliance, the Magic
    Formula's curvature, the steering servo) has no controller parameter; docs/fit.md says how it
    shows up in the fitted values."""
    return {n: float(plant[n]) for n in MODEL_PARAMS}
