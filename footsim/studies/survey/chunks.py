"""Chunks of samples, the survey's unit of work: one footsim.model.batch.summaries call each.

    size = chunks.chunk_size(values, varies)                 # 0.1-1 s of work
    jobs = chunks.split(stance, values, varies, X, size)
    results = chunks.evaluate(jobs[0], threads=2)            # per sample: the summary keys, status, message

The same :func:`evaluate` runs in this process and on Dask workers. A sample whose parameters
params.check (or the stance, SurveyStance.check) refuses is ``refused`` with the reason; ``diverged``
and ``ok`` come from the batch runner; an ``ok`` sample's message holds simulate.py's warnings (simulation.warnings).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from footsim.errors import InputError
from footsim.model import batch, params, simulation
from footsim.studies.survey.sampling import Vary
from footsim.studies.survey.stance import SurveyStance

METRICS = ("peak_contact_force_N", "impact_factor_pct", "theta2_min_deg", "theta2_max_deg",
           "body_displacement_peak_mm", "foot_displacement_peak_mm", "eq6_residual_max_Nm", "contact_left_sole")
"""The keys of summary.json (simulation.summarize), in its order."""
STEPS_PER_CHUNK = 8_000_000
"""RK4 steps of work per chunk: 1024 walk stances (rounded to ALIGN), 0.3 s on 2 threads here, 0.6 s on one."""
MIN_CHUNK, MAX_CHUNK, ALIGN = 64, 4096, 64
"""Chunk sizes are multiples of ALIGN (SIMD lanes times threads, with room)."""


@dataclass(frozen=True)
class Chunk:
    """One chunk: samples ``start`` to ``start + len(X)`` of the survey."""

    index: int
    start: int
    stance: SurveyStance
    base: dict[str, float]
    names: tuple[str, ...]
    X: np.ndarray          # (m, d) the varied parameters' values


def chunk_size(values: dict[str, float], varies: list[Vary]) -> int:
    """Samples per chunk for about :data:`STEPS_PER_CHUNK` steps of the longest stance in the ranges."""
    rng = {v.name: (v.lo, v.hi) for v in varies}
    T = rng.get("T", (values["T"],) * 2)[1]
    dt = rng.get("dt", (values["dt"],) * 2)[0]
    steps = max(1.0, T / dt)
    size = int(STEPS_PER_CHUNK // steps) // ALIGN * ALIGN
    return min(MAX_CHUNK, max(MIN_CHUNK, size))


def split(stance: SurveyStance, values: dict[str, float], varies: list[Vary], X: np.ndarray, size: int) -> list[Chunk]:
    """The survey's samples ``X`` (runs, d) in chunks of ``size``."""
    names = tuple(v.name for v in varies)
    return [Chunk(k, start, stance, values, names, X[start:start + size])
            for k, start in enumerate(range(0, len(X), size))]


def evaluate(job: Chunk, threads: int | None = None) -> list[dict]:
    """Each sample's summary (:data:`METRICS`), ``status`` and ``message``, in order."""
    out: list[dict | None] = [None] * len(job.X)
    valid: list[tuple[int, dict[str, float]]] = []
    for i, x in enumerate(job.X):
        v = dict(job.base, **dict(zip(job.names, map(float, x))))
        try:
            params.check(v, "sample")
            job.stance.check(v)
        except InputError as exc:
            out[i] = {**dict.fromkeys(METRICS, math.nan), "status": "refused",
                      "message": str(exc).removeprefix("sample: ")}
        else:
            valid.append((i, v))
    if valid:
        rows = batch.summaries(job.stance.case, [v for _, v in valid], job.stance.inputs, job.stance.name, threads)
        for (i, v), row in zip(valid, rows):
            if row["status"] == "ok":
                result = simulation.Result(job.stance.name, np.empty(0), {}, v, row)
                row["message"] = "; ".join(simulation.warnings(result))
            out[i] = row
    return out

