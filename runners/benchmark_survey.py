"""Benchmark of the surveys: 10 000 walk stances with two varied parameters (E, K_T), as whole processes.

    python runners/benchmark_survey.py [--samples N] [--json FILE]

In one run, side by side:

* ``survey``: ``runners/survey.py`` as a user runs it (local threads, every core), wall time of the
  whole process: imports, sampling, the chunks, samples.csv, survey_scatter.png, the table.
* ``loop``: a Python loop over ``footsim.model.simulation.simulate()`` on the first ``LOOP`` samples of
  the same survey (one compiled call per stance, its 7501 x 14 outputs back in Python), per stance.
* ``cluster``: the same survey with ``--workers 2`` (a Dask LocalCluster of 2 processes, one thread
  each), whole process, and whether its samples.csv equals the local one byte for byte.
* ``batch``: the lane-batched kernel alone (footsim.model.batch.summaries), ns per RK4 step per
  stance, for the patch (tangent) and sharp junctions, on one thread and on every core.

The ``run`` times are the runner's own "ran N stances in S s" (the chunks alone). Targets: the
local survey under 10 s; the cluster within 1.5 times the local survey (whole processes).
``run() -> dict`` returns the numbers, ``table(dict)`` prints them.
"""
from __future__ import annotations

import argparse
import csv
import json
import math
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

SURVEY = ROOT / "runners" / "survey.py"
SAMPLES = 10_000
LOOP = 100
VARY = ["--case", "walk", "--vary", "E=1e6:1e7:log", "--vary", "K_T=1e5:5e5", "--method", "lhs"]
TARGET_S = 10.0
CLUSTER_RATIO = 1.5


def _survey(out: Path, samples: int, *extra: str) -> dict:
    """One survey.py process: its wall time and the runner's time for the chunks."""
    start = time.perf_counter()
    proc = subprocess.run([sys.executable, str(SURVEY), *VARY, "--samples", str(samples), "--out", str(out), *extra],
                          capture_output=True, text=True, cwd=ROOT)
    wall = time.perf_counter() - start
    if proc.returncode != 0:
        raise RuntimeError(f"survey.py {' '.join(extra)} failed: {proc.stderr.strip()}")
    found = re.search(r"ran (\d+) stances in (\d+) chunks in ([\d.]+) s", proc.stdout)
    return {"wall_s": wall, "run_s": float(found.group(3)), "chunks": int(found.group(2))}


def _loop(samples_csv: Path, n: int) -> float:
    """Seconds per stance of simulate() over the first ``n`` rows' values."""
    from footsim.model import params, simulation
    from footsim.model.library import load

    load()
    with samples_csv.open(newline="") as fh:
        rows = [r for _, r in zip(range(n), csv.DictReader(fh))]
    values = [params.load(None, [f"E={r['E']}", f"K_T={r['K_T']}"]) for r in rows]
    simulation.simulate("walk", values[0])
    start = time.perf_counter()
    for v in values:
        simulation.simulate("walk", v)
    return (time.perf_counter() - start) / len(values)


BATCH_STANCES = 256
"""Walk stances per batch call when the lane kernel's time per RK4 step per stance is measured."""


def _batch_ns(junction: str, threads: int, repeats: int = 5) -> float:
    """The batch runner's best wall time [ns] per RK4 step per stance over ``repeats`` calls of
    :data:`BATCH_STANCES` walk stances (E varied) in one contact mode, on ``threads`` threads."""
    from footsim.model import batch, params
    values = [params.load(None, [f"E={4e6 + 2e6 * k / (BATCH_STANCES - 1)!r}", f"junction={junction}"])
              for k in range(BATCH_STANCES)]
    steps = int(round(values[0]["T"] / values[0]["dt"]))
    batch.summaries("walk", values[:8], threads=threads)
    best = math.inf
    for _ in range(repeats):
        start = time.perf_counter()
        batch.summaries("walk", values, threads=threads)
        best = min(best, time.perf_counter() - start)
    return 1e9 * best / (steps * BATCH_STANCES)


def run(samples: int = SAMPLES) -> dict:
    with tempfile.TemporaryDirectory(prefix="footsim-bench-survey-") as tmp:
        local = _survey(Path(tmp) / "local", samples)
        cluster = _survey(Path(tmp) / "cluster", samples, "--workers", "2")
        rows = {name: (Path(tmp) / name / "samples.csv") for name in ("local", "cluster")}
        same = rows["local"].read_bytes() == rows["cluster"].read_bytes()
        per_stance = _loop(rows["local"], min(LOOP, samples))
    threads = os.cpu_count() or 1
    batch_ns = {f"{junction}, {n} thread{'s' * (n > 1)}": _batch_ns(junction, n)
                for junction in ("patch", "sharp") for n in sorted({1, threads})}
    return {
        "survey_batch_stances": BATCH_STANCES,
        "survey_batch_ns_per_step_per_stance": batch_ns,
        "survey_stances": samples,
        "survey_wall_s": local["wall_s"],
        "survey_run_s": local["run_s"],
        "survey_chunks": local["chunks"],
        "survey_loop_stances": min(LOOP, samples),
        "survey_loop_per_stance_s": per_stance,
        "survey_speedup_vs_simulate_loop": per_stance * samples / local["wall_s"],
        "survey_target_met": local["wall_s"] < TARGET_S,
        "survey_cluster_wall_s": cluster["wall_s"],
        "survey_cluster_run_s": cluster["run_s"],
        "survey_cluster_ratio": cluster["wall_s"] / local["wall_s"],
        "survey_cluster_run_ratio": cluster["run_s"] / local["run_s"],
        "survey_cluster_identical": same,
        "survey_cluster_target_met": cluster["wall_s"] <= CLUSTER_RATIO * local["wall_s"],
    }


def table(r: dict) -> str:
    n = r["survey_stances"]
    yes = {True: "met", False: "NOT met"}
    return "\n".join([
        f"survey, {n} walk stances (E, K_T), whole survey.py process:",
        f"  local threads       {r['survey_wall_s']:7.2f} s wall ({r['survey_run_s']:.2f} s in "
        f"{r['survey_chunks']} chunks)"
        f"   target < {TARGET_S:g} s: {yes[r['survey_target_met']]}",
        f"  simulate() loop     {1e3 * r['survey_loop_per_stance_s']:7.2f} ms per stance (timed on "
        f"{r['survey_loop_stances']}): {n} would take {r['survey_loop_per_stance_s'] * n:.1f} s, "
        f"{r['survey_speedup_vs_simulate_loop']:.1f} times the survey's wall time",
        f"  LocalCluster, 2     {r['survey_cluster_wall_s']:7.2f} s wall ({r['survey_cluster_run_s']:.2f} s in the "
        "chunks)"
        f"   {r['survey_cluster_ratio']:.2f}x local (chunks {r['survey_cluster_run_ratio']:.2f}x), target <= "
        f"{CLUSTER_RATIO:g}x: {yes[r['survey_cluster_target_met']]}; rows identical: {r['survey_cluster_identical']}",
        f"  batch kernel        ns per RK4 step per stance ({r['survey_batch_stances']} walk stances a call, "
        "best of 5): " + ", ".join(f"{k} {v:.0f}" for k, v in r["survey_batch_ns_per_step_per_stance"].items()),
    ])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--samples", type=int, default=SAMPLES)
    ap.add_argument("--json", type=Path, help="write the results to this JSON file")
    args = ap.parse_args()
    result = run(args.samples)
    print(table(result))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(result, indent=2) + "\n")
    return 0 if result["survey_cluster_identical"] else 1


if __name__ == "__main__":
    sys.exit(main())
