"""The survey's design: the varied parameters (``--vary NAME=LO:HI[:log]``) and their sample points.

    varies = sampling.parse_vary(["E=1e6:1e7:log", "K_T=1e5:5e5"])
    sampling.check_samples("sobol", 1024, len(varies))          # InputError if the count cannot work
    X = sampling.points("sobol", varies, 1024, seed=0)           # (1024, 2), values in SI units

Methods: ``sobol`` (scrambled Sobol' sequence, its first N points: a power of 2 keeps its balance),
``lhs`` (Latin hypercube), ``grid`` (N = k^d points in all: k per parameter, both ends included,
the first parameter varying slowest) and ``saltelli`` (SALib's Saltelli scheme for Sobol'
indices: N base points, N (2 d + 2) runs, N a power of 2). ``log`` ranges are sampled uniformly in
log space. Points are uniform in the unit cube first (:func:`unit_points`), then mapped.
"""
from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from footsim.errors import InputError
from footsim.model import ranges, sobol

METHODS = ("sobol", "lhs", "grid", "saltelli")
MAX_RUNS = 1_000_000
"""Most stances of one survey (about 5 minutes on 2 cores for the walk)."""


@dataclass(frozen=True)
class Vary:
    """One varied parameter: its range and whether it is sampled in log space."""

    name: str
    lo: float
    hi: float
    log: bool

    def values(self, u: np.ndarray) -> np.ndarray:
        """The values at unit coordinates ``u`` in [0, 1]."""
        if self.log:
            return np.exp(math.log(self.lo) + u * (math.log(self.hi) - math.log(self.lo)))
        return self.lo + u * (self.hi - self.lo)

    def spec(self) -> str:
        """As given to ``--vary``, full precision."""
        return f"{self.name}={self.lo!r}:{self.hi!r}" + (":log" if self.log else "")


def parse_vary(items: list[str]) -> list[Vary]:
    """``--vary`` items; one-line InputErrors for a malformed item, a name given twice, LO >= HI,
    or log with LO <= 0 (which names are allowed is :func:`footsim.studies.survey.stance.check_variable`'s)."""
    if not items:
        raise InputError("$vary: give at least one parameter to vary, e.g. $vary E=1e6:1e7:log")
    out: list[Vary] = []
    for item in items:
        name, sep, rng = item.partition("=")
        name, parts = name.strip(), rng.split(":")
        if not sep or not name or len(parts) not in (2, 3) or (len(parts) == 3 and parts[2].strip() != "log"):
            raise InputError(f"$vary {item!r}: give NAME=LO:HI or NAME=LO:HI:log, e.g. K_T=1e5:5e5")
        lo, hi = ranges.number_range("vary", item, parts[0], parts[1])
        log = len(parts) == 3
        if log and lo <= 0:
            raise InputError(f"$vary {item!r}: a log range needs LO > 0")
        if any(v.name == name for v in out):
            raise InputError(f"$vary {name}: given twice")
        out.append(Vary(name, lo, hi, log))
    return out


def runs(method: str, samples: int, d: int) -> int:
    """Stances a survey runs: ``samples``, or N (2 d + 2) for saltelli."""
    return samples * (2 * d + 2) if method == "saltelli" else samples


def check_samples(method: str, samples: int, d: int) -> None:
    """Refuse a sample count that cannot work for ``method`` or exceeds :data:`MAX_RUNS`."""
    if samples < 1:
        raise InputError(f"$samples {samples}: give at least 1")
    if method == "saltelli" and samples & (samples - 1):
        lower = 1 << (samples.bit_length() - 1)
        raise InputError(f"$samples {samples}: saltelli needs a power of 2 base samples (e.g. {lower} or "
                         f"{2 * lower}; it runs N (2 d + 2) stances)")
    if method == "grid":
        k = round(samples ** (1.0 / d))
        if k ** d != samples or k < 2:
            below = max(2, math.floor(samples ** (1.0 / d) + 1e-9))
            raise InputError(f"$samples {samples}: a grid over {d} parameter{'s' * (d > 1)} needs k^{d} points "
                             f"in all, k >= 2 per parameter (e.g. {below ** d} or {(below + 1) ** d})")
    n = runs(method, samples, d)
    if n > MAX_RUNS:
        raise InputError(f"$samples {samples}: {n} stances exceed the limit of {MAX_RUNS} per survey")


def unit_points(method: str, samples: int, d: int, seed: int) -> np.ndarray:
    """(runs, d) points in the unit cube, reproducible from ``seed``."""
    if method == "sobol":   # qmc.Sobol(d, rng=seed)'s points, without importing scipy.stats
        return sobol.scrambled(d, samples, sobol.spawned(seed))
    if method == "lhs":
        from scipy.stats import qmc
        return qmc.LatinHypercube(d, rng=seed).random(samples)
    if method == "grid":
        axis = np.linspace(0.0, 1.0, round(samples ** (1.0 / d)))
        return np.array(list(itertools.product(axis, repeat=d)), dtype=float)
    if method == "saltelli":
        from SALib.sample import sobol as saltelli
        return saltelli.sample(unit_problem(d), samples, calc_second_order=True, scramble=True, seed=seed)
    raise ValueError(f"unknown method {method!r}")


def unit_problem(d: int, names: list[str] | None = None) -> dict:
    """SALib's problem over the unit cube (the ranges are applied by :meth:`Vary.values`)."""
    return {"num_vars": d, "names": names or [f"x{i}" for i in range(d)], "bounds": [[0.0, 1.0]] * d}


def points(method: str, varies: list[Vary], samples: int, seed: int) -> np.ndarray:
    """(runs, d) parameter values of the survey, one column per varied parameter."""
    U = unit_points(method, samples, len(varies), seed)
    return np.column_stack([v.values(U[:, j]) for j, v in enumerate(varies)])
