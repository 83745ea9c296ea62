"""Measure the search methods for runners/design.py on its default problem (docs/design.md).

    .venv/bin/python scripts/design_methods.py [--seeds 3] [--starts 10]

Prints, per method, the objective (the walk's peak contact force [N]) at the point it returns,
whether that point meets every constraint, the stances simulated and the wall time:
differential evolution as design.py runs it (constraints by feasibility rules; its tolerance,
tighter, or a fixed number of generations), with the constraints as penalties instead, polished by
SLSQP, and SciPy's local methods from the preset and from random starts (SLSQP with forward
differences, each gradient one batch call of N + 1 stances; COBYLA one stance per call).
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Callable

import numpy as np
from scipy.optimize import differential_evolution, minimize

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from footsim.model import params
from footsim.studies import design, design_goals, design_space  # noqa: E402

PENALTY = 100.0
"""[N per unit of violation: deg, mm, N m] the penalty variant's weight."""
FD_STEP = 1e-4
"""Forward-difference step in the search coordinates (log space for E, K_T, K_theta)."""


def problem() -> design.DesignProblem:
    base = params.load()
    objective = {"walk": 1.0}
    constraints = design_goals.parse_constraints([], objective, design_space.sole_length(base))
    return design.DesignProblem(design_space.default_space(base), objective, constraints)


def bounds(p: design.DesignProblem) -> list[tuple[float, float]]:
    return [v.z_bounds() for v in p.space.variables]


def penalised(p: design.DesignProblem, Z: np.ndarray) -> np.ndarray:
    return np.array([f + PENALTY * np.sum(np.maximum(g, 0)) for f, g in p.evaluate(Z)])


def slsqp(p: design.DesignProblem, z0: np.ndarray) -> np.ndarray:
    """SLSQP with the objective's and the margins' gradients by forward differences, one batch call each."""
    n = len(z0)

    def values(z):
        rows = p.evaluate(np.vstack([z, z + FD_STEP * np.eye(n)]))
        f = np.array([r[0] for r in rows])
        g = np.array([r[1] for r in rows])
        with np.errstate(invalid="ignore"):
            return f[0], (f[1:] - f[0]) / FD_STEP, g[0], (g[1:] - g[0]).T / FD_STEP

    cons = {"type": "ineq", "fun": lambda z: -values(z)[2], "jac": lambda z: -values(z)[3]}
    return minimize(lambda z: values(z)[0], z0, jac=lambda z: values(z)[1], method="SLSQP",
                    bounds=bounds(p), constraints=[cons], options={"maxiter": 100}).x


def cobyla(p: design.DesignProblem, z0: np.ndarray) -> np.ndarray:
    def one(z):
        return p.evaluate(np.atleast_2d(z))[0]
    return minimize(lambda z: one(z)[0], z0, method="COBYLA", bounds=bounds(p),
                    constraints=[{"type": "ineq", "fun": lambda z: -one(z)[1]}], options={"maxiter": 3000}).x


def penalty_de(p: design.DesignProblem, seed: int) -> np.ndarray:
    return differential_evolution(lambda X: penalised(p, np.atleast_2d(X.T)), bounds(p), x0=p.space.start(),
                                  maxiter=300, popsize=15, tol=design.TOL, rng=seed, polish=False,
                                  vectorized=True, updating="deferred").x


def measure(label: str, method: Callable[[design.DesignProblem], np.ndarray]) -> None:
    p = problem()
    start = time.perf_counter()
    z = method(p)
    wall = time.perf_counter() - start
    f, g = p.evaluate(np.atleast_2d(z))[0]
    print(f"{label:46s} {f:9.2f} {'yes' if np.all(g <= 0) else 'NO':>8s} {p.stances:9d} {wall:8.1f}", flush=True)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=3, help="seeds of each global search")
    ap.add_argument("--starts", type=int, default=10, help="random starts of the local methods")
    args = ap.parse_args()
    print(f"{'method':46s} {'force_N':>9s} {'feasible':>8s} {'stances':>9s} {'wall_s':>8s}")
    measure("preset", lambda p: p.space.start())
    for seed in range(1, args.seeds + 1):
        measure(f"DE as design.py (tol {design.TOL:g}), seed {seed}", lambda p: design.optimise(p, 300, seed=seed).z)
        measure(f"DE, tol 1e-4, seed {seed}", lambda p: design.optimise(p, 300, seed=seed, tol=1e-4).z)
        measure(f"DE, 25 generations, seed {seed}", lambda p: design.optimise(p, 25, seed=seed, tol=0).z)
        measure(f"DE, penalties, seed {seed}", lambda p: penalty_de(p, seed))
        measure(f"DE + SLSQP, seed {seed}", lambda p: slsqp(p, design.optimise(p, 300, seed=seed).z))
    measure("SLSQP from the preset", lambda p: slsqp(p, p.space.start()))
    measure("COBYLA from the preset", lambda p: cobyla(p, p.space.start()))
    rng = np.random.default_rng(0)
    lo, hi = np.array(bounds(problem())).T
    for k in range(args.starts):
        z0 = lo + (hi - lo) * rng.random(len(lo))
        measure(f"SLSQP from random start {k + 1}", lambda p: slsqp(p, z0))
    return 0


if __name__ == "__main__":
    sys.exit(main())
