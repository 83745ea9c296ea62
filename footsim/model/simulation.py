"""Run the paper's cases, or any stance, through the compiled model and summarize them (Secs. 4 and 5).

    result = simulate("walk", params.load())                      # a case
    result = simulate_stance(name, values, inputs)                # any stance: values["T"], Inputs from t = 0
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from footsim.errors import DivergenceError
from footsim.model import prescribed
from footsim.model import params as params_mod
from footsim.model.library import Library, load
from footsim.model.params import DEFAULTS as params_defaults
from footsim.model.sole import foot_angle_range

CASES = ("walk", "impact", "run")
BOUND = 10.0
"""[m, m/s] a state component beyond this has diverged (the foot is 0.1 m tall)."""
THETA2_BOUND = 1.0
"""[rad] an ankle angle beyond this (57 deg) has diverged."""
RESIDUAL_WARN = 1e-6
"""[N m] an Eq. 6 residual above this at some step is reported (no root: sphere mode)."""
PLAUSIBLE: dict[str, tuple[float, float, str]] = {
    "impact_factor_pct": (0.0, 500.0, "ground reaction forces of walking and running stay below 3 body weights"),
    "body_displacement_peak_mm": (-100.0, 50.0, "the body sinks a few millimetres on a prosthesis"),
    "foot_displacement_peak_mm": (-10.0, 20.0, "a sole deforms by a few millimetres"),
    "theta2_min_deg": (-30.0, 30.0, "prosthetic ankles turn by a few degrees (Perry 2005: -7 to +10 deg)"),
    "theta2_max_deg": (-30.0, 30.0, "prosthetic ankles turn by a few degrees (Perry 2005: -7 to +10 deg)"),
}
"""Ranges of the summary beyond which a result is reported as absurd (its parameters are likely wrong)."""


@dataclass
class Result:
    """One simulated stance, as :func:`footsim.simulate` returns it.

    ``r[name]`` is a channel (any output of the manifest, SI units, the unit in its name, or
    ``"time_s"``); a name it does not have raises KeyError listing the channels.

    Parameters
    ----------
    case : str
        The case, or the name of the stance (its file's stem, with the stance number).
    time : numpy.ndarray
        The RK4 grid [s], from 0 at the heel strike.
    channels : dict of str to numpy.ndarray
        The manifest's outputs on the grid, SI units (e.g. ``contact_force_N``).
    values : dict of str to float
        The parameters it ran with, SI units.
    summary : dict of str to float
        summary.json's numbers (peaks, impact factor, ...).

    Examples
    --------
    >>> r = footsim.simulate("walk")                 # doctest: +SKIP
    >>> r["contact_force_N"].max(), r.time[-1]
    (620.97, 0.75)
    >>> r
    Result('walk': 7501 steps of 0.0001 s, peak contact force 621.0 N)
    """

    case: str                         # the case, or the name of the stance (its file's stem)
    time: np.ndarray                  # [s]
    channels: dict[str, np.ndarray]   # outputs of the manifest, SI units
    values: dict[str, float]          # the parameters it ran with
    summary: dict[str, float] = field(default_factory=dict)

    def __getitem__(self, name: str) -> np.ndarray:
        if name == "time_s":
            return self.time
        try:
            return self.channels[name]
        except KeyError:
            raise KeyError(f"no channel {name!r} (channels: time_s, {', '.join(self.channels)})") from None

    def __repr__(self) -> str:
        peak = self.summary.get("peak_contact_force_N", math.nan)
        return (f"Result({self.case!r}: {len(self.time)} steps of {self.values.get('dt', math.nan):g} s, "
                f"peak contact force {peak:.1f} N)")


def case_setup(case: str, values: dict[str, float]) -> tuple[dict[str, float], prescribed.Inputs]:
    """Parameters and inputs of one case: walk, impact (v0 times the factor) or run (constant M)."""
    v = dict(values)
    th = (v["T"], v["theta1_start"], v["theta1_end"])
    if case == "walk":
        inp = prescribed.walk(*th)
    elif case == "impact":
        v["v0"] *= v["impact_velocity_factor"]
        inp = prescribed.walk(*th)
    elif case == "run":
        inp = prescribed.constant_share(v["T"], v["M_run"] / v["M_max"], v["theta1_start"], v["theta1_end"])
    else:
        raise ValueError(f"unknown case {case!r}; cases: {', '.join(CASES)}")
    v.setdefault("v_impact", v["v0"])
    return v, inp


def mode(values: dict[str, float]) -> str:
    """Contact mode: ``spheres`` when n_spheres > 0, else the continuous tangent point with the
    stiffness blended at the arc junctions (``tangent``) or switched there (``sharp``)."""
    if values["n_spheres"] > 0:
        return "spheres"
    return "sharp" if params_mod.CHOICES["junction"][int(values.get("junction", 0))] == "sharp" else "tangent"


def model_vector(values: dict[str, float], lib: Library) -> np.ndarray:
    """The model's p in the manifest's order, H_ref zero (the runners set it, :func:`parameter_vector`)."""
    v = dict(values, H_ref=0.0)
    for name, default in params_defaults.items():   # (value dicts built without params.load)
        v.setdefault(name, default)
    return np.array([v[name] for name in lib.manifest.parameters])


def parameter_vector(values: dict[str, float], theta_ref: float, lib: Library,
                     contact_mode: str | None = None) -> np.ndarray:
    """The model's p, with H_ref the ankle height at the touchdown foot angle ``theta_ref`` in the
    contact mode that will run (default :func:`mode`)."""
    p = model_vector(values, lib)
    height = lib.evaluate(f"geometry_{contact_mode or mode(values)}", theta_ref, p)[5]
    p[lib.manifest.parameters.index("H_ref")] = float(height[0, 0])
    return p


def steps(values: dict[str, float]) -> int:
    """Number of RK4 steps whose start times cover [0, T]."""
    return int(round(values["T"] / values["dt"])) + 1


def initial_state(v0: float) -> np.ndarray:
    """x0 = (q1, q3, u1, u3): foot and body touch down together at the downward velocity v0 [m/s]."""
    return np.array([0.0, 0.0, v0, v0])


def setup(values: dict[str, float], inp: prescribed.Inputs, lib: Library
          ) -> tuple[int, np.ndarray, np.ndarray, np.ndarray]:
    """A stance as the compiled runner takes it: its RK4 steps n, the stage inputs (n, 6), the
    model's p (H_ref at the leg angle of heel strike) and x0."""
    n = steps(values)
    stages = inp.stages(values["dt"], n)
    return n, stages, parameter_vector(values, float(stages[0, 1]), lib), initial_state(values["v0"])


def simulate(case: str, values: dict[str, float], lib: Library | None = None) -> Result:
    """Simulate one of the paper's :data:`CASES` in one compiled call."""
    v, inp = case_setup(case, values)
    return simulate_stance(case, v, inp, lib)


def simulate_stance(name: str, values: dict[str, float], inp: prescribed.Inputs,
                    lib: Library | None = None) -> Result:
    """Simulate a stance of duration ``values["T"]`` under the inputs ``inp`` (time from heel
    strike) in one compiled call; raise InputError for a leg angle that turns too fast for the
    generated step and DivergenceError with the time it diverged. ``name`` labels the Result."""
    lib = lib or load()
    v = dict(values)
    v.setdefault("v_impact", v["v0"])
    dt = v["dt"]
    n, stages, p, x0 = setup(v, inp, lib)
    prescribed.check_stages(stages, dt, name)
    X, Y, done = lib.run(x0, p, stages, dt, BOUND, mode(v), lib.manifest.rolling[int(v["rolling"])])
    theta2 = Y[:, lib.manifest.outputs.index("theta2_rad")]
    wrong = ~np.all(np.isfinite(Y), axis=1) | (np.abs(theta2) > THETA2_BOUND)
    if done < n or wrong.any():
        raise DivergenceError(divergence(name, min(done, int(np.argmax(wrong)) if wrong.any() else n), dt))
    channels = dict(zip(lib.manifest.outputs, Y.T))
    result = Result(name, np.arange(n) * dt, channels, v)
    result.summary = summarize(result)
    return result


def divergence(name: str, step: int, dt: float) -> str:
    """Where the stance ``name`` diverged: step ``step`` (0-based) of ``dt``."""
    what = f"case {name}" if name in CASES else name
    return f"{what}: the simulation diverged at step {step + 1} (t = {step * dt:.6g} s, dt = {dt:g} s): reduce dt"


def warnings(r: Result) -> list[str]:
    """What a runner should say about a result: implausible numbers, the contact beyond the
    sole's ends, an Eq. 6 residual left at a switch."""
    out = implausible(r.summary)
    if r.summary["contact_left_sole"]:
        out.append("the foot angle left the sole's range; the end arcs were extended")
    if r.summary["eq6_residual_max_Nm"] > RESIDUAL_WARN:
        out.append(f"Eq. 6 left a residual of {r.summary['eq6_residual_max_Nm']:.3g} N m (it has no root where "
                   "the contact stiffness or the lever arm jumps, between arcs or spheres; the contact chatters "
                   "there for a few steps)")
    return out


def implausible(summary: dict[str, float]) -> list[str]:
    """One line per summary number outside :data:`PLAUSIBLE`."""
    out = []
    for key, (lo, hi, why) in PLAUSIBLE.items():
        v = summary[key]
        if not lo <= v <= hi:
            out.append(f"{key} = {v:.4g} is outside the plausible {lo:g} to {hi:g} ({why}): check the parameters")
    return out


def body_weight(values: dict[str, float]) -> float:
    """(M_max + m_p) g [N]: the reference of the impact factor (549 N in the paper)."""
    return (values["M_max"] + values["m_p"]) * values["g"]


def summarize(r: Result) -> dict[str, float]:
    """The numbers the paper reports for a stance."""
    c = r.channels
    lo, hi = foot_angle_range(r.values)
    theta = c["theta1_rad"] + c["theta2_rad"]
    return summary(np.max(c["contact_force_N"]), np.min(c["theta2_rad"]), np.max(c["theta2_rad"]),
                   np.max(c["q3_m"]), np.max(c["q1_m"]), np.max(np.abs(c["eq6_residual_Nm"])),
                   np.any((theta < lo) | (theta > hi)), r.values)


SUMMARY_ROWS = (
    # (summary key, label, unit, format): the table of a stance that footsim simulate and the studio show
    ("peak_contact_force_N", "peak contact force", "N", ".1f"),
    ("impact_factor_pct", "impact factor", "%", ".1f"),
    ("theta2_min_deg", "theta2 minimum", "deg", ".2f"),
    ("theta2_max_deg", "theta2 maximum", "deg", ".2f"),
    ("body_displacement_peak_mm", "peak body displacement q3", "mm", ".2f"),
    ("foot_displacement_peak_mm", "peak foot displacement q1", "mm", ".2f"),
    ("eq6_residual_max_Nm", "largest Eq. 6 residual", "N m", ".3g"),
)
"""The rows of a stance's summary as the command line and the studio print them."""


def summary(peak: float, theta2_min: float, theta2_max: float, q3_max: float, q1_max: float,
            residual_max: float, left_sole: bool, values: dict[str, float]) -> dict[str, float]:
    """summary.json from a stance's extremes (SI: N, rad, m, N m), as :func:`summarize` and the
    batch runner's reductions give them."""
    peak = float(peak)
    return {
        "peak_contact_force_N": peak,
        "impact_factor_pct": 100.0 * peak / body_weight(values),
        "theta2_min_deg": math.degrees(float(theta2_min)),
        "theta2_max_deg": math.degrees(float(theta2_max)),
        "body_displacement_peak_mm": 1e3 * float(q3_max),
        "foot_displacement_peak_mm": 1e3 * float(q1_max),
        "eq6_residual_max_Nm": float(residual_max),
        "contact_left_sole": bool(left_sole),
    }
