"""Many stances of one case at once, each reduced in C to the numbers of its summary.

    from footsim import batch, params
    values = [params.load(overrides=[f"E={e}"]) for e in (2e6, 4e6)]
    rows = batch.summaries("walk", values)      # [{"status": "ok", "peak_contact_force_N": ...}, ...]

Each row equals ``simulation.simulate(case, values).summary`` (plus ``status`` and ``message``), to
rounding: the same generated step (on SIMD lanes for the tangent and sharp contact modes), the same
inputs, the same reductions (footsim/csrc/batch.c). No stance's outputs come back to Python.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np

from footsim import inputs as inputs_mod
from footsim import simulation
from footsim.library import Library, load
from footsim.sole import foot_angle_range

SETTINGS = ("T", "dt", "v0", "w_scale", "theta_a", "theta_b", "theta_lo", "theta_hi")
"""Per stance, in the order footsim_batch reads them (footsim/csrc/batch.c)."""


@dataclass(frozen=True)
class Table:
    """The inputs over the stance fraction s in [0, 1]: w = w_scale tw(s), theta1 = a + b tth(s)."""

    s: np.ndarray
    w: np.ndarray
    theta: np.ndarray


def case_table(case: str) -> Table:
    """The walking template (walk, impact) or a constant share (run); theta1 linear in s."""
    if case in ("walk", "impact"):
        s, w = inputs_mod.walk_weight_share()
        return Table(np.asarray(s, dtype=float), np.asarray(w, dtype=float), np.asarray(s, dtype=float))
    if case == "run":
        return Table(np.array([0.0, 1.0]), np.array([1.0, 1.0]), np.array([0.0, 1.0]))
    raise ValueError(f"unknown case {case!r}; cases: {', '.join(simulation.CASES)}")


def inputs_table(inp: inputs_mod.Inputs) -> Table:
    """A stance's own inputs (a file's): w and theta1 [rad] tabulated over t / T."""
    t = np.asarray(inp.time, dtype=float)
    return Table((t - t[0]) / (t[-1] - t[0]), np.asarray(inp.weight_share, dtype=float),
                 np.asarray(inp.theta1, dtype=float))


def settings_row(case: str | None, values: dict[str, float], T: float | None = None) -> tuple[dict, list[float]]:
    """The values a stance runs with (simulation.case_setup's) and its settings row. ``case`` None:
    a stance of its own inputs (inputs_table) lasting ``T``, w and theta1 as tabulated."""
    if case is None:
        v = dict(values)
        v.setdefault("v_impact", v["v0"])
        w_scale, a, b, span = 1.0, 0.0, 1.0, T
    else:
        v, _ = simulation.case_setup(case, values)
        w_scale = v["M_run"] / v["M_max"] if case == "run" else 1.0
        a, b, span = v["theta1_start"], v["theta1_end"] - v["theta1_start"], v["T"]
    lo, hi = foot_angle_range(v)
    return v, [span, v["dt"], v["v0"], w_scale, a, b, lo, hi]


def summaries(case: str | None, values: list[dict[str, float]], table: Table | None = None,
              T: float | None = None, threads: int | None = None, lib: Library | None = None) -> list[dict]:
    """The summary of each stance (``values[i]`` its parameters), with ``status`` (ok or diverged)
    and ``message``; stances of one contact mode and rolling run together, on ``threads`` threads
    (default: every core)."""
    lib = lib or load()
    table = table or case_table(case)
    threads = threads or os.cpu_count() or 1
    rows: list[dict | None] = [None] * len(values)
    prepared = [settings_row(case, v, T) for v in values]
    groups: dict[tuple[str, str], list[int]] = {}
    for i, (v, _) in enumerate(prepared):
        key = (simulation.mode(v), lib.manifest.rolling[int(v["rolling"])])
        groups.setdefault(key, []).append(i)
    for (mode, rolling), idx in groups.items():
        P = np.array([simulation.model_vector(prepared[i][0], lib) for i in idx])
        S = np.array([prepared[i][1] for i in idx])
        M = lib.batch(mode, rolling, P, S, (table.s, table.w, table.theta), simulation.BOUND,
                      simulation.THETA2_BOUND, threads)
        for i, m in zip(idx, M):
            rows[i] = _summary(case or "inputs", prepared[i][0], prepared[i][1], m)
    return rows


def _summary(case: str, v: dict[str, float], s: list[float], m: np.ndarray) -> dict:
    """One row: simulation.summarize's numbers from footsim_batch's, and the status."""
    peak, t2_min, t2_max, q3, q1, residual, left, done, bad = m
    n = int(round(s[0] / s[1])) + 1
    row = {
        "peak_contact_force_N": float(peak),
        "impact_factor_pct": 100.0 * float(peak) / simulation.body_weight(v),
        "theta2_min_deg": math.degrees(t2_min),
        "theta2_max_deg": math.degrees(t2_max),
        "body_displacement_peak_mm": 1e3 * float(q3),
        "foot_displacement_peak_mm": 1e3 * float(q1),
        "eq6_residual_max_Nm": float(residual),
        "contact_left_sole": bool(left),
    }
    if done < n or bad >= 0:
        step = int(min(done, bad if bad >= 0 else n))
        message = (f"case {case}: the simulation diverged at step {step + 1} "
                   f"(t = {step * v['dt']:.6g} s, dt = {v['dt']:g} s): reduce dt")
        return {**dict.fromkeys(row, math.nan), "status": "diverged", "message": message}
    return {**row, "status": "ok", "message": ""}
