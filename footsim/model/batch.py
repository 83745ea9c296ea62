"""Many stances at once, each reduced in C to the numbers of its summary.

    from footsim.model import batch, params
    values = [params.load(overrides=[f"E={e}"]) for e in (2e6, 4e6)]
    rows = batch.summaries("walk", values)      # [{"status": "ok", "peak_contact_force_N": ...}, ...]
    rows = batch.summaries(None, values, inputs=stance.inputs, name=stance.name)   # a file's stance

Each row equals ``simulation.simulate(case, values).summary`` (plus ``status`` and ``message``)
bit for bit: the same generated step (on SIMD lanes for the tangent and sharp contact modes, which
compute what the scalar step does), the same inputs (each stance's table from
simulation.case_setup, interpolated in C as numpy.interp does), the same reductions
(footsim/csrc/batch.c). No stance's outputs come back to Python.
"""
from __future__ import annotations

import math
import os

import numpy as np

from footsim.model import prescribed
from footsim.model import simulation
from footsim.model.library import Library, load
from footsim.model.sole import foot_angle_range

SETTINGS = ("steps", "dt", "v0", "table", "theta_lo", "theta_hi")
"""Per stance, in the order footsim_batch reads them (footsim/csrc/batch.c)."""


def stance(case: str | None, values: dict[str, float],
           inputs: prescribed.Inputs | None) -> tuple[dict[str, float], prescribed.Inputs]:
    """The values and inputs a stance runs with: simulation.case_setup's for a case, else
    ``inputs`` (a file's, lasting ``values["T"]``) as simulation.simulate_stance takes them."""
    if case is not None:
        return simulation.case_setup(case, values)
    v = dict(values)
    v.setdefault("v_impact", v["v0"])
    return v, inputs


def _tables(prepared: list[tuple[dict, prescribed.Inputs]]) -> tuple[np.ndarray, list[int]]:
    """The distinct input tables, (ntab, 3, nt), and each stance's index into them (the cases'
    inputs are cached, so stances of one T and leg angles share one object)."""
    by_object: dict[int, int] = {}
    by_content: dict[bytes, int] = {}
    rows, index = [], []
    for _, inp in prepared:
        if id(inp) not in by_object:
            table = np.stack([np.asarray(a, dtype=float) for a in (inp.time, inp.weight_share, inp.theta1)])
            by_object[id(inp)] = by_content.setdefault(table.tobytes(), len(rows))
            if by_object[id(inp)] == len(rows):
                rows.append(table)
        index.append(by_object[id(inp)])
    if len({r.shape for r in rows}) > 1:
        raise ValueError("the stances of one batch call need input tables of one length")
    return np.array(rows), index


def summaries(case: str | None, values: list[dict[str, float]], inputs: prescribed.Inputs | None = None,
              name: str | None = None, threads: int | None = None, lib: Library | None = None) -> list[dict]:
    """The summary of each stance (``values[i]`` its parameters) of ``case``, or (case None) of the
    stance ``inputs`` named ``name``, with ``status`` (ok or diverged) and ``message``; stances of
    one contact mode and rolling run together, on ``threads`` threads (default: every core)."""
    if (case is None) == (inputs is None):
        raise ValueError("batch.summaries: give a case or a stance's inputs")
    lib = lib or load()
    threads = threads or os.cpu_count() or 1
    name = name or case or "inputs"
    rows: list[dict | None] = [None] * len(values)
    prepared = [stance(case, v, inputs) for v in values]
    tables, index = _tables(prepared)
    groups: dict[tuple[str, str], list[int]] = {}
    for i, (v, _) in enumerate(prepared):
        key = (simulation.mode(v), lib.manifest.rolling[int(v["rolling"])])
        groups.setdefault(key, []).append(i)
    for (mode, rolling), idx in groups.items():
        P = np.array([simulation.model_vector(prepared[i][0], lib) for i in idx])
        S = np.array([settings_row(prepared[i][0], index[i]) for i in idx])
        M = lib.batch(mode, rolling, P, S, tables, simulation.BOUND, simulation.THETA2_BOUND, threads)
        for i, m in zip(idx, M):
            rows[i] = _summary(name, prepared[i][0], m)
    return rows


def settings_row(v: dict[str, float], table: int) -> list[float]:
    """A stance's row of :data:`SETTINGS`."""
    lo, hi = foot_angle_range(v)
    return [float(simulation.steps(v)), v["dt"], v["v0"], float(table), lo, hi]


def _summary(name: str, v: dict[str, float], m: np.ndarray) -> dict:
    """One row: simulation.summarize's numbers from footsim_batch's, and the status (the message
    of simulation.simulate_stance's DivergenceError)."""
    peak, t2_min, t2_max, q3, q1, residual, left, done, bad = m
    n = simulation.steps(v)
    row = simulation.summary(peak, t2_min, t2_max, q3, q1, residual, left, v)
    if done < n or bad >= 0:
        message = simulation.divergence(name, int(min(done, bad if bad >= 0 else n)), v["dt"])
        return {**dict.fromkeys(row, math.nan), "status": "diverged", "message": message}
    return {**row, "status": "ok", "message": ""}
