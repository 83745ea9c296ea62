"""The generated RK4 step against the same step written by hand (runners/reference/), side by side.

    python runners/benchmark_step.py [--repeats N]

Compiles runners/reference/bench_step.c with the hand-written steps and the generated C (the
library's own flags) and runs the preset's walk through both, for the contact modes tangent (the
default) and sharp: in one process, interleaved, best of N each, ns per step; and, where valgrind
is installed, the instructions per step of each under callgrind (stable under load, unlike the
time). Prints both, their ratios (generated / hand-written: at most 1.0 is the target) and the
largest output difference. Then the sensitivity runner (``footsim_run_sens``, what identify's
Jacobian calls) over the same walk in the default mode with the manifest's sensitivity columns,
interleaved with the plain runner (``footsim_run``), best of N each, CPU ns per step (a call is
30 ms: on a shared machine its wall time is seldom free of other work) and their ratio.
``run() -> dict`` is what runners/benchmark.py calls; the keys without a mode
(``step_generated_ns``, ...) are the tangent mode's.
"""
from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
import tempfile
import time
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
SENS_REPEATS = 30
"""Calls of the sensitivity runner (and of the plain runner between them), the best kept: a call of
the sensitivity runner over the walk is about 30 ms, so the pair takes about 1 s."""

BEFORE_AFTER = [
    "A one-off measurement, not repeated by `make bench` (the page keeps this table as it was measured): the "
    "sensitivity runner and the survey's lane-batched kernel (`footsim.model.batch.summaries`, 256 walk stances "
    "a call, E varied, one thread, as `runners/benchmark_survey.py` times it) before and after issue 16's "
    "translation work. Each commit's library was built from its own tree (a git worktree with its own "
    "`generated/`); the three trees ran in turn as separate processes, 16 processes each, each process the best "
    "of 12 calls of the runners and of 4 calls of the batch kernel; the process's CPU time, best over all; "
    "21:19-21:21 UTC on 2 cores at a load average of 5.3-6.0. 368d109 is the start of this round of the work, "
    "8fba0a7 the commit measured after it; efb1f2f, the commit before the first of the translation's changes "
    "(40224ea, arc tables), is shown too:", "",
    "| CPU ns per RK4 step (per stance) | efb1f2f | 368d109 (before) | 8fba0a7 (after) | after / before | "
    "after / efb1f2f |",
    "| --- | --- | --- | --- | --- | --- |",
    "| plain runner `footsim_run`, tangent | 282 | 242 | 216 | 0.89 | 0.77 |",
    "| sensitivity runner `footsim_run_sens`, tangent, 10 columns | 3115 | 2720 | 2770 | 1.02 | 0.89 |",
    "| lane-batched survey kernel, patch (tangent) | 67.0 | 57.7 | 58.1 | 1.01 | 0.87 |",
    "| lane-batched survey kernel, sharp | 49.3 | 43.8 | 41.9 | 0.96 | 0.85 |", "",
    "Since 368d109 the translation's changes (predicted branches, the A + C u1 force) made the plain runner "
    "11 % faster; the sensitivity runner and the batch kernel did not measurably change: their bests moved by "
    "-4 % to +2 %, less than the spread between processes on this loaded machine (their medians over the 16 "
    "processes were 5-13 % higher after). Since efb1f2f all four are 11-23 % faster. Callgrind cannot "
    "count them here: the lane code is built with -march=native, and valgrind stops at its AVX-512 "
    "instructions."]
"""docs/performance.md's one-off table of the sensitivity runner and the batch kernel before and after the
translation work of issue 16 (measured once: the older trees are not part of this checkout)."""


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


def sensitivity(repeats: int = SENS_REPEATS) -> dict:
    """ns per RK4 step of the sensitivity runner over the preset's walk in its default mode with the
    manifest's sensitivity columns, and of the plain runner, called in turn, best of ``repeats``
    (the process's CPU time: both run on the calling thread)."""
    lib = load()
    v, inp = simulation.case_setup("walk", params.load())
    n, stages, p, x0 = simulation.setup(v, inp, lib)
    mode, dt = simulation.mode(v), v["dt"]
    plain = sens = float("inf")
    for _ in range(repeats):
        start = time.process_time()
        lib.run(x0, p, stages, dt, simulation.BOUND, mode)
        plain = min(plain, time.process_time() - start)
        start = time.process_time()
        lib.run_sens(x0, p, stages, dt, simulation.BOUND, mode)
        sens = min(sens, time.process_time() - start)
    return {"mode": mode, "columns": len(lib.manifest.sensitivity_parameters), "steps": n,
            "sens_ns": 1e9 * sens / n, "run_ns": 1e9 * plain / n, "ratio": sens / plain, "repeats": repeats}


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
            "step_compiler_flags": " ".join(artifacts.CFLAGS), "step_repeats": repeats,
            "step_sensitivity": sensitivity()}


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
    s = r["step_sensitivity"]
    lines.append(f"sensitivity runner (footsim_run_sens), walk, {s['mode']}, {s['columns']} columns: "
                 f"{s['sens_ns']:.0f} ns per step, {s['ratio']:.1f} times the plain runner's "
                 f"{s['run_ns']:.0f} (CPU time, best of {s['repeats']}, interleaved)")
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
    s = r["step_sensitivity"]
    return ["## The generated RK4 step against a hand-written one", "",
            f"The preset's walk through both steps in one process, interleaved, best of {r['step_repeats']} each, "
            f"and the instructions per step under callgrind (`runners/benchmark_step.py`; gcc "
            f"{r['step_compiler_flags']}; the hand-written steps: `runners/reference/handwritten_step.c`):", "",
            "| mode | generated ns/step | hand-written ns/step | ratio | generated instructions/step | "
            "hand-written instructions/step | ratio |",
            "| --- | --- | --- | --- | --- | --- | --- |", *rows, "",
            f"Target: ratios <= {r['step_ratio_target']:g}. The outputs of the two agree to {worst:.1g} of the peak "
            "contact force." + (f" Instructions: {r['step_instructions_note']}." if r["step_instructions_note"] else ""),
            "", f"The sensitivity runner (`footsim_run_sens`, the exact Jacobian of identify) over the same walk "
            f"in the default mode ({s['mode']}) with the manifest's {s['columns']} sensitivity columns "
            f"(one direction per SIMD lane), called in turn with the plain runner (`footsim_run`), the "
            f"process's CPU time, best of {s['repeats']} each:", "",
            "| runner | CPU ns/step | ratio to the plain runner |", "| --- | --- | --- |",
            f"| plain (`footsim_run`) | {s['run_ns']:.0f} | 1 |",
            f"| sensitivities, {s['columns']} columns | {s['sens_ns']:.0f} | {s['ratio']:.1f} |",
            "", *BEFORE_AFTER, "",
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
