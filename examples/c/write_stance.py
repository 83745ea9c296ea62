"""Write one case's stance for examples/c/walk.c: the driver's mode, the steps, dt, the state
bound, x0, the parameter vector p and the RK4 stage inputs, as text (numbers with 17 digits, so
that C reads back exactly the doubles Python runs with).

    python examples/c/write_stance.py build/walk_stance.txt [--case walk|impact|run]

The file, in order: ``footsim-stance 1``, then ``mode M``, ``steps N``, ``dt S``, ``bound B``,
``force_column K`` (the contact force among the outputs), ``x0 4 ...``, ``p NP ...``, and
``stages N 6`` followed by N lines of (w, theta1) at t, t + dt/2, t + dt.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from footsim.model import params, simulation  # noqa: E402
from footsim.model.library import load  # noqa: E402


def stance_text(case: str) -> str:
    """The stance of ``case`` with the embedded preset, set up exactly as simulation.simulate does."""
    lib = load()
    v, inp = simulation.case_setup(case, params.load())
    dt = v["dt"]
    n, stages, p, x0 = simulation.setup(v, inp, lib)
    code = lib.code(simulation.mode(v), lib.manifest.rolling[int(v["rolling"])])
    numbers = lambda a: " ".join(f"{x:.17g}" for x in a)  # noqa: E731
    lines = ["footsim-stance 1", f"mode {code}", f"steps {n}", f"dt {dt:.17g}", f"bound {simulation.BOUND:.17g}",
             f"force_column {lib.manifest.outputs.index('contact_force_N')}", f"x0 {len(x0)} {numbers(x0)}",
             f"p {len(p)} {numbers(p)}", f"stages {n} {stages.shape[1]}", *map(numbers, stages)]
    return "\n".join(lines) + "\n"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out", type=Path, help="the stance file to write")
    ap.add_argument("--case", default="walk", choices=simulation.CASES)
    args = ap.parse_args()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(stance_text(args.case))
    return 0


if __name__ == "__main__":
    sys.exit(main())
