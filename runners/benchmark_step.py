"""The generated RK4 step against the same step written by hand (runners/reference/), side by side.

    python runners/benchmark_step.py [--repeats N]

Compiles runners/reference/bench_step.c with the hand-written step and the generated C (the
library's own flags), runs the preset's walk through both in one process, interleaved, best of N
each, and prints ns per step, their ratio (generated / hand-written: at most 1.0 is the target)
and their largest output difference. ``run() -> dict`` is what runners/benchmark.py calls.
"""
from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from footsim.model import artifacts, params, simulation  # noqa: E402
from footsim.model.library import load  # noqa: E402

REFERENCE = Path(__file__).resolve().parent / "reference"
TARGET_RATIO = 1.0


def _stance() -> np.ndarray:
    """The walk as bench_step.c reads it: n, p, x0, dt, carry0, stages."""
    lib = load()
    v, inp = simulation.case_setup("walk", params.load())
    n, stages, p, x0 = simulation.setup(v, inp, lib)
    carry = lib.evaluate("seed_tangent", x0, p, stages[0], v["dt"])[0].ravel()
    return np.concatenate([[n], p, x0, [v["dt"]], carry, stages.ravel()])


def run(repeats: int = 30) -> dict:
    """ns per step of both, their ratio and the largest output difference [N]."""
    with tempfile.TemporaryDirectory(prefix="footsim-step-") as tmp:
        exe, data = Path(tmp) / "bench_step", Path(tmp) / "walk.bin"
        _stance().tofile(data)
        subprocess.run(["gcc", *[f for f in artifacts.CFLAGS if f != "-fPIC"], f"-I{artifacts.GENERATED_DIR}",
                        f"-I{artifacts.CSRC}", str(REFERENCE / "bench_step.c"), str(REFERENCE / "handwritten_step.c"),
                        str(artifacts.GENERATED_DIR / f"{artifacts.C_NAME}.c"), "-o", str(exe), "-lm"], check=True)
        out = subprocess.run([str(exe), str(data), str(repeats)], capture_output=True, text=True, check=True).stdout
    generated, hand, diff, peak = (float(x) for x in out.split())
    return {"step_generated_ns": generated, "step_handwritten_ns": hand, "step_ratio": generated / hand,
            "step_ratio_target": TARGET_RATIO, "step_outputs_max_abs_difference": diff,
            "step_peak_force_N": peak, "step_compiler_flags": " ".join(artifacts.CFLAGS), "step_repeats": repeats}


def table(r: dict) -> str:
    met = "met" if r["step_ratio"] <= r["step_ratio_target"] else "MISSED"
    return (f"RK4 step, walk stance, gcc {r['step_compiler_flags']} (best of {r['step_repeats']}, interleaved):\n"
            f"  generated   {r['step_generated_ns']:8.1f} ns/step\n"
            f"  hand-written {r['step_handwritten_ns']:7.1f} ns/step (runners/reference/handwritten_step.c)\n"
            f"  ratio generated / hand-written {r['step_ratio']:.3f} (target <= {r['step_ratio_target']:g}: {met}); "
            f"outputs agree to {r['step_outputs_max_abs_difference']:.2g} (peak force {r['step_peak_force_N']:.1f} N)")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=30)
    print(table(run(ap.parse_args().repeats)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
