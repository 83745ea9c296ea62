"""Calibrate the preset's unknown parameters to the paper's reported results (Secs. 4 and 5).

    python runners/calibrate.py [--params FILE] [--free E,K_T,...] [--weight "LABEL=W" ...]
                                [--generations N] [--seed S]

A global search (SciPy differential_evolution within plausible bounds), polished by least squares
(log-scaled positive parameters, finite differences), on the residuals (ours - paper) / tolerance
of the issue's table; prints the values to write into the preset.
The paper's own parameters (Silva, 2018) are not published, hence this calibration.
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np
from scipy.optimize import differential_evolution, least_squares

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from footsim import cli  # noqa: E402
from footsim.errors import DivergenceError, InputError  # noqa: E402
from footsim.model import params, simulation
from footsim.model.paper import TARGETS  # noqa: E402
from footsim.model.sole import join_tangent  # noqa: E402

POSITIVE_FREE = ("E", "K_T", "K_theta", "zeta", "v0")
BOUNDS = {"theta1_start": (0.2, 0.45), "theta1_end": (-0.6, -0.2), "arc2_cx": (0.0, 0.06),
          "arc2_R": (0.2, 0.4), "arc1_R": (0.02, 0.08), "v0": (0.05, 0.5)}
"""Plausible ranges [rad, m, m/s]: shank angle at heel strike and toe-off, roll-over centre ahead of
the ankle, roll-over radius (0.3 leg length for legs of 0.7-1.3 m), heel radius, heel-strike
velocity; the others within a factor of 12 of the preset."""
ANKLE_HEIGHT = 0.075
"""[m] kept while arc2_R moves: the mid-foot arc's lowest point stays this far below the ankle."""


def _bounds(name: str, value: float) -> tuple[float, float]:
    """Search interval of one parameter, in log space for the positive ones."""
    lo, hi = BOUNDS.get(name, (value / 12, value * 12))
    return (math.log(lo), math.log(hi)) if name in POSITIVE_FREE else (lo, hi)


def tangent_sole(values: dict[str, float]) -> dict[str, float]:
    """Keep the ankle height while arc2 moves, and re-join the heel and toe arcs to it."""
    return join_tangent(dict(values, arc2_cy=values["arc2_R"] - ANKLE_HEIGHT))


def residuals(values: dict[str, float]) -> np.ndarray:
    """(ours - paper) / tolerance for every number of the paper's table."""
    ours = {case: simulation.simulate(case, values).summary for case in simulation.CASES}
    return np.array([(t.ours(ours) - t.paper) / t.tolerance for t in TARGETS])


def weights(items: list[str]) -> np.ndarray:
    """Weights of the table's numbers in the cost, 1 unless ``LABEL=W`` (a TARGETS label) says otherwise."""
    labels = [t.label for t in TARGETS]
    out = np.ones(len(TARGETS))
    for item in items:
        label, _, w = item.rpartition("=")
        if label not in labels:
            raise InputError(f"--weight {item!r}: no number {label!r} in the table ({', '.join(labels)})")
        try:
            out[labels.index(label)] = float(w)
        except ValueError:
            raise InputError(f"--weight {item!r}: {w!r} is not a number") from None
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--params", type=Path, help="preset to start from (default: the embedded one)")
    ap.add_argument("--free", default="E,K_T,K_theta,zeta,v0,theta1_start,theta1_end",
                    help="comma-separated parameters to calibrate")
    ap.add_argument("--weight", action="append", default=[], metavar="LABEL=W",
                    help='weight of one number of the table, e.g. "walk theta2 min=4"')
    ap.add_argument("--generations", type=int, default=40, help="generations of the global search")
    ap.add_argument("--seed", type=int, default=1, help="seed of the global search")
    args = ap.parse_args()
    base = params.load(args.params)
    free = args.free.split(",")
    w = weights(args.weight)
    to_x = [math.log(base[n]) if n in POSITIVE_FREE else base[n] for n in free]

    def values_of(x: np.ndarray) -> dict[str, float]:
        v = dict(base)
        for n, xi in zip(free, x):
            v[n] = math.exp(xi) if n in POSITIVE_FREE else float(xi)
        return tangent_sole(v)

    def fun(x: np.ndarray) -> np.ndarray:
        try:
            return w * residuals(values_of(x))
        except DivergenceError:
            return np.full(len(TARGETS), 1e3)

    lo, hi = zip(*[_bounds(n, base[n]) for n in free])
    glob = differential_evolution(lambda x: float(np.sum(fun(x) ** 2)), list(zip(lo, hi)), x0=np.clip(to_x, lo, hi),
                                  seed=args.seed, maxiter=args.generations, popsize=12, tol=1e-8, polish=False)
    print(f"# global search: {glob.nfev} evaluations, cost {glob.fun / 2:.4g}")
    sol = least_squares(fun, glob.x, diff_step=1e-3, bounds=(lo, hi))
    print(f"# {sol.nfev} evaluations, cost {sol.cost:.4g}: {sol.message}")
    best = values_of(sol.x)
    for n in free + ["arc2_cy"] + [f"arc{i}_{k}" for i in (1, 3) for k in ("cx", "cy")]:
        print(f"{n} = {best[n]:.9g}")
    for t, r in zip(TARGETS, sol.fun / w):
        print(f"  {t.label}: {r:+.2f} tolerances")
    return 0


if __name__ == "__main__":
    cli.run(main)
