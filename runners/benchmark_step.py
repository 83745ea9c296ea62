"""The generated RK4 step against the same step written by hand (runners/reference/), side by side.

    python runners/benchmark_step.py [--repeats N]

Compiles runners/reference/bench_step.c with the hand-written steps and the generated C (the
library's own flags) and runs the preset's walk through both, for the contact modes tangent (the
default) and sharp: in one process, interleaved, best of N each, ns per step; and, where valgrind
is installed, the instructions per step of each under callgrind (stable under load, unlike the
time). Prints both, their ratios (generated / hand-written: at most 1.0 is the target) and the
largest output difference. ``run() -> dict`` is what runners/benchmark.py calls; the keys without a
mode (``step_generated_ns``, ...) are the tangent mode's.
"""
from __future__ import annotations

import argparse
import re
import shutil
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
MODES = ("tangent", "sharp")
REPEATS = 300
"""Runs of each step per mode, the best kept: a run is 2 ms, and on a shared machine a best of 30
was seen 10 % off (the instruction counts do not care)."""


def _stance(mode: str) -> np.ndarray:
    """The walk in contact mode ``mode`` as bench_step.c reads it: n, p, x0, dt, carry0, stages."""
    lib = load()
    v, inp = simulation.case_setup("walk", params.load())
    n, stages, _, x0 = simulation.setup(v, inp, lib)
    p = simulation.parameter_vector(v, float(stages[0, 1]), lib, mode)
    carry = lib.evaluate(f"seed_{mode}", x0, p, stages[0], v["dt"])[0].ravel()
    return np.concatenate([[n], p, x0, [v["dt"]], carry, stages.ravel()])


def _instructions(exe: Path, data: Path, mode: str, which: str, steps: int, tmp: Path) -> float:
    """Instructions per step of one step function under callgrind (its calls alone collected)."""
    function = f"footsim_step_{mode}_fast" if which == "generated" else f"hand_step_{mode}"
    out = tmp / f"callgrind.{mode}.{which}"
    subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", f"--toggle-collect={function}",
                    str(exe), str(data), "1", mode, which], capture_output=True, check=True)
    total = re.search(r"^(?:summary|totals):\s+(\d+)", out.read_text(), re.M)
    return int(total.group(1)) / steps


def run(repeats: int = REPEATS) -> dict:
    """Per mode: ns and (with valgrind) instructions per step of both, their ratios and the largest
    output difference [N]."""
    counted = shutil.which("valgrind") is not None
    modes = {}
    with tempfile.TemporaryDirectory(prefix="footsim-step-") as tmp:
        tmp = Path(tmp)
        exe = tmp / "bench_step"
        subprocess.run(["gcc", *[f for f in artifacts.CFLAGS if f != "-fPIC"], f"-I{artifacts.GENERATED_DIR}",
                        f"-I{artifacts.CSRC}", str(REFERENCE / "bench_step.c"), str(REFERENCE / "handwritten_step.c"),
                        str(artifacts.GENERATED_DIR / f"{artifacts.C_NAME}.c"), "-o", str(exe), "-lm"], check=True)
        for mode in MODES:
            data = tmp / f"walk_{mode}.bin"
            stance = _stance(mode)
            stance.tofile(data)
            out = subprocess.run([str(exe), str(data), str(repeats), mode], capture_output=True, text=True,
                                 check=True).stdout
            generated, hand, diff, peak = (float(x) for x in out.split())
            m = {"generated_ns": generated, "handwritten_ns": hand, "ratio": generated / hand,
                 "outputs_max_abs_difference": diff, "peak_force_N": peak}
            if counted:
                steps = int(stance[0])
                m["generated_instructions"] = _instructions(exe, data, mode, "generated", steps, tmp)
                m["handwritten_instructions"] = _instructions(exe, data, mode, "handwritten", steps, tmp)
                m["instruction_ratio"] = m["generated_instructions"] / m["handwritten_instructions"]
            modes[mode] = m
    t = modes["tangent"]
    return {"step_generated_ns": t["generated_ns"], "step_handwritten_ns": t["handwritten_ns"],
            "step_ratio": t["ratio"], "step_ratio_target": TARGET_RATIO,
            "step_outputs_max_abs_difference": t["outputs_max_abs_difference"], "step_peak_force_N": t["peak_force_N"],
            "step_modes": modes, "step_instructions_note": None if counted else "valgrind not found: not counted",
            "step_compiler_flags": " ".join(artifacts.CFLAGS), "step_repeats": repeats}


def _verdict(ratio: float, target: float) -> str:
    return "met" if ratio <= target else "MISSED"


def table(r: dict) -> str:
    lines = [f"RK4 step, walk stance, gcc {r['step_compiler_flags']} (best of {r['step_repeats']}, interleaved; "
             "hand-written: runners/reference/handwritten_step.c):",
             f"  {'mode':8s} {'generated':>10s} {'hand-written':>13s} {'ratio':>7s}   per step"]
    target = r["step_ratio_target"]
    for mode, m in r["step_modes"].items():
        lines.append(f"  {mode:8s} {m['generated_ns']:10.1f} {m['handwritten_ns']:13.1f} {m['ratio']:7.3f}   ns "
                     f"(target <= {target:g}: {_verdict(m['ratio'], target)})")
        if "instruction_ratio" in m:
            lines.append(f"  {'':8s} {m['generated_instructions']:10.1f} {m['handwritten_instructions']:13.1f} "
                         f"{m['instruction_ratio']:7.3f}   instructions, callgrind "
                         f"(target <= {target:g}: {_verdict(m['instruction_ratio'], target)})")
        lines.append(f"  {'':8s} outputs agree to {m['outputs_max_abs_difference']:.2g} N "
                     f"(peak force {m['peak_force_N']:.1f} N)")
    if r["step_instructions_note"]:
        lines.append(f"  instructions: {r['step_instructions_note']}")
    return "\n".join(lines)


def markdown(r: dict) -> list[str]:
    """The step's section of docs/performance.md."""
    rows = []
    for mode, m in r["step_modes"].items():
        counted = "instruction_ratio" in m
        rows.append(f"| {mode} | {m['generated_ns']:.0f} | {m['handwritten_ns']:.0f} | {m['ratio']:.3f} | "
                    + (f"{m['generated_instructions']:.0f} | {m['handwritten_instructions']:.0f} | "
                       f"{m['instruction_ratio']:.3f} |" if counted else "- | - | - |"))
    worst = max(m["outputs_max_abs_difference"] / m["peak_force_N"] for m in r["step_modes"].values())
    return ["## The generated RK4 step against a hand-written one", "",
            f"The preset's walk through both steps in one process, interleaved, best of {r['step_repeats']} each, "
            f"and the instructions per step under callgrind (`runners/benchmark_step.py`; gcc "
            f"{r['step_compiler_flags']}; the hand-written steps: `runners/reference/handwritten_step.c`):", "",
            "| mode | generated ns/step | hand-written ns/step | ratio | generated instructions/step | "
            "hand-written instructions/step | ratio |",
            "| --- | --- | --- | --- | --- | --- | --- |", *rows, "",
            f"Target: ratios <= {r['step_ratio_target']:g}. The outputs of the two agree to {worst:.1g} of the peak "
            "contact force." + (f" Instructions: {r['step_instructions_note']}." if r["step_instructions_note"] else ""),
            "",
            "The step's speed comes from the translation (`derive/`): parameter-only expressions (K_H per arc, E*, "
            "the damping coefficients, the damping law's switches) hoisted into a per-run vector, an arc's constants "
            "read from a table row chosen once per geometry point by a branch that the processor predicts (not a "
            "select: the junction residuals stay off the path of Newton's data), the contact force of each arc (or "
            "of each stiffness step of the patch blend) once per stage and shared by Newton's steps and the junction "
            "residuals, the blended force written A + C u1 per stiffness step (A and C of the penetration alone: the "
            "stage's velocity waits on two multiplications and an addition), the slope of the force kept from pulling by a predicted branch, a sum's "
            "terms free of Eq. 6's unknown computed outside Newton's loop, the tangent point's lever arm and height "
            "in closed form, sin and cos of the foot angle advanced by Taylor rotations, one division per divisor."]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=REPEATS)
    print(table(run(ap.parse_args().repeats)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
