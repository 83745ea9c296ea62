"""Benchmark of ``identify --each``: 100 synthetic recordings of one stance each, every one fitted on its own.

    python runners/benchmark_population.py [--recordings N] [--json FILE]

The recordings (footsim.fitting.synthetic, 200 samples per stance, 1 % noise, the other foot's
force too) differ in E and zeta (x0.5-1.5 of the preset's); each fit is E and zeta with Wald
intervals, the body mass given. In one run, side by side, wall times from the call to the rows:

* ``processes``: footsim.studies.population.identify_each with 2 worker processes (their start
  included);
* ``cluster``: the same on a Dask LocalCluster of 2 workers (its start included), and whether its
  population.csv equals the processes' byte for byte;
* ``loop``: a Python loop of single fits (population.fit_file, one after the other in this process)
  over the first ``LOOP`` recordings, scaled to all of them.

``run() -> dict`` returns the numbers, ``table(dict)`` prints them.
"""
from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

RECORDINGS = 100
LOOP = 20
SAMPLES = 200
FIT = {"fit": ["E", "zeta"], "intervals": "wald"}


def recordings(folder: Path, count: int) -> tuple[list[str], float]:
    """``count`` CSV recordings of one stance each in ``folder``, and their body mass [kg]."""
    from footsim.fitting.synthetic import synthetic_recording
    from footsim.model import params
    from footsim.model.library import load
    v = params.load()
    rng = np.random.default_rng(0)
    paths = []
    for k in range(count):
        e, z = rng.uniform(0.5, 1.5, 2)
        rec, _ = synthetic_recording(dict(v, E=v["E"] * e, zeta=v["zeta"] * z), SAMPLES, 0.01, k, 1,
                                     contra=True, lib=load())
        path = folder / f"r{k:03d}.csv"
        np.savetxt(path, np.column_stack([rec.time, rec.force, rec.contra]), delimiter=",",
                   header="time,force_R,force_L", comments="", fmt="%.6f")
        paths.append(str(path))
    return paths, v["M_max"] + v["m_p"]


def _each(paths: list[str], out: Path, mass: float, **where) -> tuple[float, list[dict]]:
    from footsim.recordings.options import RecordingOptions
    from footsim.studies import population
    start = time.perf_counter()
    rows = population.identify_each(paths, out, RecordingOptions(mass=mass), progress=False, **where, **FIT)
    return time.perf_counter() - start, rows


def _loop(paths: list[str], mass: float) -> float:
    """Seconds per recording of single fits one after the other."""
    from footsim.recordings.options import RecordingOptions
    from footsim.studies import population
    start = time.perf_counter()
    for path in paths:
        population.fit_file(path, RecordingOptions(mass=mass).checked(), FIT)
    return (time.perf_counter() - start) / len(paths)


def run(count: int = RECORDINGS) -> dict:
    from footsim.model.library import load
    load()
    with tempfile.TemporaryDirectory(prefix="footsim-bench-population-") as tmp:
        paths, mass = recordings(Path(tmp), count)
        processes_s, rows = _each(paths, Path(tmp) / "processes", mass, processes=2)
        cluster_s, _ = _each(paths, Path(tmp) / "cluster", mass, workers=2)
        same = ((Path(tmp) / "processes" / "population.csv").read_bytes()
                == (Path(tmp) / "cluster" / "population.csv").read_bytes())
        per_fit = _loop(paths[:min(LOOP, count)], mass)
    return {
        "population_recordings": count,
        "population_fitted": sum(r["status"] == "ok" for r in rows),
        "population_processes_2_s": processes_s,
        "population_cluster_2_s": cluster_s,
        "population_cluster_identical": same,
        "population_loop_recordings": min(LOOP, count),
        "population_loop_per_fit_s": per_fit,
        "population_loop_s": per_fit * count,
        "population_speedup_processes": per_fit * count / processes_s,
        "population_speedup_cluster": per_fit * count / cluster_s,
    }


def table(r: dict) -> str:
    n = r["population_recordings"]
    return "\n".join([
        f"identify --each, {n} recordings of one stance ({SAMPLES} samples, E and zeta, Wald intervals), "
        f"{r['population_fitted']} fitted:",
        f"  2 processes          {r['population_processes_2_s']:7.1f} s wall   "
        f"{r['population_speedup_processes']:.2f}x the loop",
        f"  LocalCluster, 2      {r['population_cluster_2_s']:7.1f} s wall   "
        f"{r['population_speedup_cluster']:.2f}x the loop; population.csv identical: "
        f"{r['population_cluster_identical']}",
        f"  loop of single fits  {r['population_loop_s']:7.1f} s ({r['population_loop_per_fit_s']:.2f} s per fit, "
        f"timed on {r['population_loop_recordings']}, scaled to {n})",
    ])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--recordings", type=int, default=RECORDINGS)
    ap.add_argument("--json", type=Path, help="write the results to this JSON file")
    args = ap.parse_args()
    result = run(args.recordings)
    print(table(result))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(result, indent=2) + "\n")
    return 0 if result["population_cluster_identical"] else 1


if __name__ == "__main__":
    sys.exit(main())
