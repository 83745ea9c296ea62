"""Start-up time of the runtime: the whole process ``python runners/simulate.py --case walk``.

    python runners/startup.py [--repeats 5] [--root CHECKOUT]
    run() -> {"startup_simulate_walk_s": best of 5 [s], "startup_times_s": [...], ...}

The process is timed from the parent (interpreter start, imports, loading the compiled library,
one walking stance of 7501 RK4 steps, the printed table), best of ``repeats``. ``root`` times
another checkout with this interpreter (its runner puts its own footsim first on sys.path).
:data:`BEFORE_REWRITE_S` is the same measurement of commit 0696e6a, before the runtime stood on
generated/ alone, when every run imported SymPy and CasADi through derive/.
"""
from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BEFORE_REWRITE_S = 0.80
"""[s] run(root=<a checkout of 0696e6a>), best of 5, on the 2-core development machine, run
alternately with run() of this checkout (0.16-0.18 s)."""


def run(repeats: int = 5, root: Path = ROOT, python: str = sys.executable) -> dict:
    """Best wall time [s] of ``repeats`` runs of ``simulate.py --case walk`` in ``root``."""
    command = [python, str(Path(root) / "runners" / "simulate.py"), "--case", "walk"]
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        subprocess.run(command, cwd=root, check=True, capture_output=True)
        times.append(time.perf_counter() - t0)
    return {"startup_simulate_walk_s": min(times), "startup_times_s": times,
            "startup_before_rewrite_s": BEFORE_REWRITE_S, "startup_command": " ".join(command[1:])}


def table(r: dict) -> str:
    return (f"start-up of {r['startup_command']} (whole process, best of {len(r['startup_times_s'])}): "
            f"{r['startup_simulate_walk_s']:.2f} s; before the runtime stood on generated/ alone "
            f"(commit 0696e6a): {r['startup_before_rewrite_s']:.2f} s, "
            f"{r['startup_before_rewrite_s'] / r['startup_simulate_walk_s']:.1f}x")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--root", type=Path, default=ROOT, help="the checkout to time (default: this one)")
    args = ap.parse_args()
    print(table(run(args.repeats, args.root)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
