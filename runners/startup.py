"""Start-up of the footsim command: four whole processes, each timed from the parent, best of N.

    python runners/startup.py [--repeats 5]
    run() -> {"startup_help_s": ..., "startup_simulate_walk_s": ..., "startup_identify_s": ...,
              "startup_survey_10000_s": ..., "startup_targets_s": {...}, "startup_times_s": {...}, ...}

The processes (``python -m footsim.cli``, as the installed ``footsim`` script runs it, from this
checkout): ``--help`` (no NumPy), ``simulate --case walk`` (one walking stance of 7501 RK4 steps
and its table), ``identify`` of a synthetic one-stance recording of 1000 samples
(footsim.fitting.synthetic, written as CSV to a temporary folder) and ``survey`` of 10 000 walks
(sobol samples of E; the batch itself is about 3.5 s of it on the 2-core development machine).
Each time holds the interpreter's start, the imports, loading the compiled library, the work and
the printed output. runners/benchmark.py (``make bench``) reports them with the targets.
"""
from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

TARGETS_S = {"startup_help_s": 0.2, "startup_simulate_walk_s": 0.3, "startup_identify_s": 1.0,
             "startup_survey_10000_s": 4.0}
"""[s] The most each process may take."""
SURVEY_SAMPLES = 10_000
SURVEY_REPEATS = 3
"""The survey runs fewer times than the others (about 4 s each)."""


def recording_csv(folder: Path) -> tuple[Path, float]:
    """A synthetic recording of one stance in 1000 samples (time_s, force_N), and the body mass [kg]."""
    from footsim.fitting.synthetic import synthetic_recording
    from footsim.model import params

    truth = params.load()
    rec, _ = synthetic_recording(truth, samples=1000, stances=1)
    path = folder / "one_stance.csv"
    rows = "".join(f"{t:.6f},{f:.4f}\n" for t, f in zip(rec.time, rec.force))
    path.write_text("time_s,force_N\n" + rows)
    return path, truth["M_max"] + truth["m_p"]


def commands(folder: Path) -> dict[str, list[str]]:
    """The arguments of ``footsim`` of each measurement; the survey's ``--out`` is added per run."""
    data, mass = recording_csv(folder)
    return {"startup_help_s": ["--help"],
            "startup_simulate_walk_s": ["simulate", "--case", "walk"],
            "startup_identify_s": ["identify", str(data), "--mass", f"{mass:g}", "--out", str(folder / "identify")],
            "startup_survey_10000_s": ["survey", "--case", "walk", "--vary", "E=1e6:1e7:log",
                                       "--samples", str(SURVEY_SAMPLES)]}


def timed(command: list[str]) -> float:
    """Wall time [s] of one process run from the checkout (its footsim first on sys.path)."""
    t0 = time.perf_counter()
    subprocess.run(command, cwd=ROOT, check=True, capture_output=True)
    return time.perf_counter() - t0


def run(repeats: int = 5, python: str = sys.executable) -> dict:
    """Best wall time [s] of each process (``repeats`` runs; the survey :data:`SURVEY_REPEATS`)."""
    times: dict[str, list[float]] = {}
    with tempfile.TemporaryDirectory(prefix="footsim-startup-") as tmp:
        folder = Path(tmp)
        for key, args in commands(folder).items():
            base = [python, "-m", "footsim.cli", *args]
            if key == "startup_survey_10000_s":
                times[key] = [timed([*base, "--out", str(folder / f"survey{k}")]) for k in range(SURVEY_REPEATS)]
            else:
                times[key] = [timed(base) for _ in range(repeats)]
    best = {key: min(t) for key, t in times.items()}
    return {**best, "startup_targets_s": TARGETS_S, "startup_times_s": times}


def table(r: dict) -> str:
    """The four figures against their targets."""
    lines = ["start-up of footsim (whole processes, best of the runs):"]
    for key, target in r["startup_targets_s"].items():
        verdict = "met" if r[key] < target else "MISSED"
        lines.append(f"  {key.removeprefix('startup_'):22s} {r[key]:6.2f} s  (< {target:g} s, "
                     f"{len(r['startup_times_s'][key])} runs)  {verdict}")
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=5, help="runs of each process but the survey (best is kept)")
    args = ap.parse_args()
    result = run(max(1, args.repeats))
    print(table(result))
    return 0 if all(result[k] < target for k, target in TARGETS_S.items()) else 1


if __name__ == "__main__":
    sys.exit(main())
