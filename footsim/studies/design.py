"""Optimise a foot: the design variables' values that minimise the objective within the constraints.

    space = design_space.default_space(preset)
    objective = {"walk": 1.0}
    problem = design.DesignProblem(space, objective, design_goals.parse_constraints([], objective, sole_length(preset)))
    outcome = design.optimise(problem, maxiter=60, seed=1)     # outcome.values: the design's parameters

A global search: SciPy's differential_evolution over the variables' boxes (log space for the
stiffnesses), ``vectorized`` so that a whole population is one footsim.model.batch.summaries call per
case, the constraints a vectorized NonlinearConstraint (a feasible member beats an infeasible
one; among infeasible ones the smaller violation wins). The preset is a member of the first
population. Why this method and not a local or gradient one: docs/design.md.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np
from scipy.optimize import NonlinearConstraint, OptimizeResult, differential_evolution

from footsim.errors import InputError
from footsim.model import batch, params, simulation
from footsim.model.simulation import Result
from footsim.studies.design_goals import Constraint, cases_to_run
from footsim.studies.design_space import Space, DesignVariable, ankle_height, sole_length

SLACK = 1e-9
"""[deg, mm, N m] The search keeps its constraints this far inside the bounds, so that simulate()'s
numbers (equal to the batch runner's to about 1e-14) satisfy them too."""
TOL = 1e-3
"""differential_evolution stops when the population's objectives scatter by less than this share."""
DIVERGED = 1e3
"""[deg, mm, N m] The violation of every constraint of a stance that diverged."""


@dataclass
class Outcome:
    """The best design and what it cost."""

    z: np.ndarray
    values: dict[str, float]
    objective_N: float
    feasible: bool
    iterations: int
    stances: int       # stances simulated (all cases)
    batch_calls: int
    wall_s: float
    message: str


class DesignProblem:
    """The objective and the constraint margins of whole populations, by the batch runner."""

    def __init__(self, space: Space, objective: dict[str, float], constraints: list[Constraint],
                 threads: int | None = None):
        self.space, self.objective, self.constraints, self.threads = space, objective, constraints, threads
        self.cases = cases_to_run(objective, constraints)
        self.reference = self._reference()
        self.stances = 0
        self.batch_calls = 0
        self._last: dict[bytes, tuple[float, np.ndarray]] = {}

    def _reference(self) -> dict[str, dict]:
        """The preset's (``space.base``) summaries of the cases run, which ``peak`` is relative to."""
        out = {c: batch.summaries(c, [self.space.base], threads=self.threads)[0] for c in self.cases}
        for case, s in out.items():
            if s["status"] != "ok":
                raise InputError(f"the preset's {case} case did not complete ({s['message']}): "
                                 "no design can be compared with it")
        return out

    def objective_of(self, summaries: dict[str, dict]) -> float:
        """[N] The weighted sum of the objective's peak contact forces."""
        return sum(w * summaries[c]["peak_contact_force_N"] for c, w in self.objective.items())

    def margins_of(self, values: dict[str, float], summaries: dict[str, dict]) -> np.ndarray:
        return np.array([m for c in self.constraints for m in c.margins(values, summaries, self.reference, SLACK)])

    def evaluate(self, Z: np.ndarray) -> list[tuple[float, np.ndarray]]:
        """(objective [N], margins) of each row of ``Z`` (S, N): one batch call per case for the
        rows not evaluated by the previous call (a generation's constraints, then its objective)."""
        keys = [np.ascontiguousarray(z).tobytes() for z in Z]
        todo = [i for i, k in enumerate(keys) if k not in self._last]
        fresh: dict[bytes, tuple[float, np.ndarray]] = {}
        if todo:
            values = [self.space.values(Z[i]) for i in todo]
            rows = {c: batch.summaries(c, values, threads=self.threads) for c in self.cases}
            self.stances += len(todo) * len(self.cases)
            self.batch_calls += len(self.cases)
            for j, i in enumerate(todo):
                summaries = {c: rows[c][j] for c in self.cases}
                if any(s["status"] != "ok" for s in summaries.values()):
                    fresh[keys[i]] = (math.inf, np.full(self._n_margins(), DIVERGED))
                else:
                    fresh[keys[i]] = (self.objective_of(summaries), self.margins_of(values[j], summaries))
        out = [fresh.get(k) or self._last[k] for k in keys]
        self._last = {**{k: self._last[k] for k in keys if k in self._last}, **fresh}
        return out

    def _n_margins(self) -> int:
        return sum((c.lower is not None) + (c.upper is not None) for c in self.constraints)

    def energies(self, X: np.ndarray) -> np.ndarray:
        """differential_evolution's vectorized objective: X (N, S) -> (S,)."""
        return np.array([f for f, _ in self.evaluate(np.atleast_2d(X.T))])

    def violations(self, X: np.ndarray) -> np.ndarray:
        """The vectorized constraint: X (N, S) -> margins (M, S), feasible at <= 0."""
        return np.array([g for _, g in self.evaluate(np.atleast_2d(X.T))]).T


def optimise(problem: DesignProblem, maxiter: int, popsize: int = 15, seed: int = 1, tol: float = TOL,
             callback: Callable[[OptimizeResult], None] | None = None) -> Outcome:
    """Differential evolution from the preset (a member of the first population); ``callback``
    is called after each generation with the best member so far (scipy's intermediate result,
    ``x`` and ``fun``: its parameter must be named ``intermediate_result``), and may raise
    StopIteration to end the search there."""
    space = problem.space
    bounds = [v.z_bounds() for v in space.variables]
    constraints = (NonlinearConstraint(problem.violations, -np.inf, 0.0),) if problem.constraints else ()
    start = time.perf_counter()
    res = differential_evolution(problem.energies, bounds, x0=space.start(), maxiter=maxiter, popsize=popsize,
                                 tol=tol, rng=seed, polish=False, vectorized=True, updating="deferred",
                                 constraints=constraints, callback=callback)
    wall = time.perf_counter() - start
    objective, margins = problem.evaluate(np.atleast_2d(res.x))[0]
    return Outcome(res.x, space.values(res.x), objective, bool(np.all(margins <= 0)), int(res.nit),
                   problem.stances, problem.batch_calls, wall, str(res.message))


def simulate_all(values: dict[str, float]) -> dict[str, Result]:
    """Every case, as simulate.py runs them (DivergenceError if one diverges)."""
    return {c: simulation.simulate(c, values) for c in simulation.CASES}


def report(problem: DesignProblem, outcome: Outcome, designs: dict[str, dict[str, float]],
           results: dict[str, dict[str, Result]], settings: dict) -> dict:
    """design.json: ``before`` and ``after`` as summary.json holds them, the objective, the design
    variables, the constraints (value, whether each holds and whether it binds), the labels of those
    active at the design (``active_constraints``), and what the search cost."""
    summaries = {k: {c: r.summary for c, r in res.items()} for k, res in results.items()}
    return {
        **summaries,
        "objective": {"cases": problem.objective, "quantity": "weighted sum of peak_contact_force_N", "unit": "N",
                      **{k: problem.objective_of(s) for k, s in summaries.items()}},
        "variables": {v.name: {"unit": params.units()[v.name], "lower": v.lower, "upper": v.upper,
                               "log_space": v.log, **{k: d[v.name] for k, d in designs.items()},
                               "at_bound": _at_bound(v, designs["after"][v.name])}
                      for v in problem.space.variables},
        "sole": {k: {"length_m": sole_length(d), "ankle_height_m": ankle_height(d),
                     **{n: d[n] for n in d if n.startswith("arc")}} for k, d in designs.items()},
        "constraints": [_constraint_record(c, designs, summaries, problem.reference) for c in problem.constraints]
                       + [_bounds_record(problem.space, designs)],
        "active_constraints": [c.label for c in problem.constraints
                               if c.active(designs["after"], summaries["after"], problem.reference)],
        "feasible": outcome.feasible,
        "method": {"name": "scipy.optimize.differential_evolution", "vectorized": True,
                   "constraints": "NonlinearConstraint (feasibility rules)", **settings, "message": outcome.message},
        "iterations": outcome.iterations,
        "evaluations": {"stances": outcome.stances, "batch_calls": outcome.batch_calls},
        "search_wall_time_s": outcome.wall_s,
    }


def _at_bound(v: DesignVariable, value: float) -> bool:
    lo, hi = v.z_bounds()
    return min(v.z(value) - lo, hi - v.z(value)) <= 1e-6 * (hi - lo)


def _constraint_record(c: Constraint, designs: dict[str, dict[str, float]], summaries: dict[str, dict],
                       reference: dict[str, dict]) -> dict:
    records = {k: c.record(designs[k], summaries[k], reference) for k in designs}
    first = next(iter(records.values()))
    return {**{k: first[k] for k in ("case", "name", "about", "unit", "lower", "upper")},
            **{k: {"value": r["value"], "satisfied": r["satisfied"], "active": r["active"]}
               for k, r in records.items()}}


def _bounds_record(space: Space, designs: dict[str, dict[str, float]]) -> dict:
    """Every design variable within its physical bounds (design_space.BOUNDS, or --vary's)."""
    def holds(d: dict[str, float]) -> bool:
        return all(v.lower <= d[v.name] <= v.upper for v in space.variables)
    return {"case": None, "name": "parameters", "about": "every design variable within its bounds "
            "(physical ones with sources in footsim/studies/design_space.py, or --vary's)", "unit": "SI",
            **{k: {"value": {v.name: d[v.name] for v in space.variables}, "satisfied": holds(d)}
               for k, d in designs.items()}}
