"""``footsim survey``: check the arguments, run the chunks (here or on Dask), write the folder.

    footsim survey --case walk --vary E=1e6:1e7:log --vary K_T=1e5:5e5 --samples 1024 --out out/survey
    footsim survey --vary E=1e6:1e7:log --vary zeta=0.2:1 --samples 256 --sensitivity --out out/sobol
    footsim survey ... --workers 4                      # a Dask LocalCluster of 4 processes
    footsim survey ... --scheduler tcp://10.0.0.5:8786  # a running Dask cluster
    footsim survey ... --resume                         # continue an interrupted survey

    from footsim.cli import survey
    code = survey.main(["--case", "walk", "--vary", "E=1e6:1e7:log", "--samples", "1024", "--out", "out/s"])

Every argument is checked, and a cluster reached, before anything is written; bad input raises
InputError naming the flags (the command prints it as one line, exit status 2). Exit status 0:
done; 1: the survey ran but has no Sobol' indices (report.IndicesError); 130: interrupted (the
finished chunks are kept: run the same command with --resume). The survey itself (sampling, the
stance, chunks, cluster, store, report) is footsim.studies.survey. Its parser keeps the name
survey.py in its messages (tests/test_survey.py asserts them).
"""
from __future__ import annotations

import argparse
import hashlib
import sys
import time
from pathlib import Path

from footsim.cli.common import Parser, add_recording_options, flags, recording_options
from footsim.errors import InputError
from footsim.model import params, simulation
from footsim.recordings.options import RecordingOptions
from footsim.studies.survey import chunks, cluster, report, sampling, store
from footsim.studies.survey import stance as stance_mod

RECORDING = ("stance", "mass", "side", "time_col", "force_col", "contra_col", "zero", "lowpass", "contra_lowpass",
             "resample", "leg_angle_col", "leg_angle_unit", "shank_markers")
"""The options of a force-plate recording (RecordingOptions)."""
DESCRIPTION = """Survey a stance over ranges of parameters: one row per sample in DIR/samples.csv,
the figure survey_scatter.png and, with --sensitivity, Sobol' indices (sensitivity.json, .png)."""


def parser() -> argparse.ArgumentParser:
    ap = Parser(prog="survey.py", description=DESCRIPTION)
    which = ap.add_mutually_exclusive_group()
    which.add_argument("--case", choices=simulation.CASES, help="a case of the paper (default: walk)")
    which.add_argument("--inputs", type=Path, metavar="FILE",
                       help="a stance of its own: an inputs table (CSV: time_s, weight_share or effective_mass_kg, "
                            "theta1_deg) or a force-plate recording (footsim simulate --inputs)")
    ap.add_argument("--params", type=Path, metavar="FILE",
                    help="preset file (TOML, SI units); default: the embedded paper.toml")
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                    help="override one parameter (SI units)")
    ap.add_argument("--vary", action="append", default=[], metavar="NAME=LO:HI[:log]",
                    help="a parameter to vary over [LO, HI], SI units (log: uniformly in log space); repeatable")
    ap.add_argument("--samples", type=int, default=1024,
                    help=f"sample points (saltelli: base samples, N (2d+2) runs; grid: k^d in all); at most "
                         f"{sampling.MAX_RUNS} runs")
    ap.add_argument("--method", choices=sampling.METHODS, help="sobol (default; scrambled), lhs, grid or saltelli")
    ap.add_argument("--sensitivity", action="store_true", help="Sobol' indices (implies --method saltelli)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the sampler and of the indices' bootstrap")
    ap.add_argument("--out", type=Path, default=Path("out/survey"), metavar="DIR", help="the survey's folder (default out/survey)")
    ap.add_argument("--resume", action="store_true", help="continue an interrupted survey in --out")
    ap.add_argument("--chunk", type=int, help="samples per task (default: about 8 million RK4 steps)")
    ap.add_argument("--threads", type=int, help="threads of a local run (default: every core)")
    add_recording_options(ap, "footsim simulate and footsim identify")
    where = ap.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, help="run on a Dask LocalCluster of N processes")
    where.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="run on the Dask cluster of this scheduler")
    return ap


def _method(args: argparse.Namespace) -> str:
    """The method; refuse counts and combinations that cannot work."""
    method = args.method or ("saltelli" if args.sensitivity else "sobol")
    if args.sensitivity and method != "saltelli":
        raise InputError(f"--sensitivity: Sobol' indices need --method saltelli, not {method}")
    for name in ("chunk", "threads", "workers"):
        value = getattr(args, name)
        if value is not None and value < 1:
            raise InputError(f"--{name} {value}: give at least 1")
    if args.threads is not None and (args.workers or args.scheduler):
        raise InputError("--threads: for a local run; Dask runs each task on one of a worker's threads")
    return method


def _stance(args: argparse.Namespace, values: dict[str, float]) -> tuple[stance_mod.SurveyStance, dict[str, float]]:
    options = recording_options(args)
    if args.inputs is not None:
        return stance_mod.of_file(args.inputs, values, options)
    options.refuse_without_recording("footsim survey (a case)")
    return stance_mod.of_case(args.case or "walk"), values


def meta(args: argparse.Namespace, method: str, stance: stance_mod.SurveyStance, values: dict[str, float],
         varies: list[sampling.Vary], runs: int, size: int, points_sha256: str) -> dict:
    """survey.json: what decides the rows (a --resume must match all of it)."""
    return {
        "arguments": {"case": stance.case, "inputs": str(args.inputs) if args.inputs else None,
                      **{k: getattr(args, k) for k in RECORDING},
                      "params": str(args.params) if args.params else None, "set": list(args.set),
                      "vary": [v.spec() for v in varies], "samples": args.samples, "method": method,
                      "seed": args.seed, "chunk": size},
        "inputs_sha256": stance.sha256,
        "stance_sha256": store.stance_sha256(stance, values),
        "leg_angle": stance.leg_angle,
        "values": values,
        "library": cluster.library_name(),
        "runs": runs,
        "columns": store.columns([v.name for v in varies]),
        "points_sha256": points_sha256,
    }


def main(argv: list[str] | None = None) -> int:
    """``footsim survey ARGV``: the exit status (0, 1 or 130, above); bad input raises InputError
    naming the flags."""
    with flags():
        return _main(argv)


def _main(argv: list[str] | None) -> int:
    args = parser().parse_args(argv)
    method = _method(args)
    varies = sampling.parse_vary(args.vary)
    sampling.check_samples(method, args.samples, len(varies))
    values = params.load(args.params, args.set)
    stance, values = _stance(args, values)
    given = {item.partition("=")[0].strip() for item in args.set}
    for v in varies:
        stance_mod.check_variable(v.name, stance)
        if v.name in given:
            raise InputError(f"--vary {v.name}: also given with --set; give it once")
    store.check_folder(args.out, args.resume)
    executor = (cluster.Dask(args.workers, args.scheduler) if args.workers or args.scheduler
                else cluster.Local(args.threads))
    try:
        return _survey(args, method, stance, values, varies, executor)
    finally:
        executor.close()


def _survey(args: argparse.Namespace, method: str, stance: stance_mod.SurveyStance, values: dict[str, float],
            varies: list[sampling.Vary], executor: cluster.Local | cluster.Dask) -> int:
    """The checked survey: its points, folder, chunks and report."""
    runs = sampling.runs(method, args.samples, len(varies))
    size = args.chunk or chunks.chunk_size(values, varies)
    X = sampling.points(method, varies, args.samples, args.seed)
    info = meta(args, method, stance, values, varies, runs, size, hashlib.sha256(X.tobytes()).hexdigest())
    if args.resume:
        store.check_resume(args.out, info)
    if method == "sobol" and args.samples & (args.samples - 1):
        print(f"note: --samples {args.samples} is not a power of 2: the Sobol' points lose some of their balance",
              file=sys.stderr)
    jobs = chunks.split(stance, values, varies, X, size)
    folder = store.Folder.create(args.out, info)
    if not folder.samples.exists():
        try:
            ran, count, seconds = _run(folder, executor, jobs, runs)
        except KeyboardInterrupt:
            print(f"\ninterrupted: {len(folder.done())} of {len(jobs)} chunks are saved in {args.out}; run the "
                  "same command with --resume to continue", file=sys.stderr)
            return 130
        folder.assemble(jobs)
        print(f"ran {ran} stances in {count} chunks in {seconds:.2f} s ({ran / max(seconds, 1e-9):.0f} per s)")
    return _report(args.out, varies, method, args.seed)


def _run(folder: store.Folder, executor: cluster.Local | cluster.Dask, jobs: list[chunks.Chunk],
         runs: int) -> tuple[int, int, float]:
    """The chunks not yet in the folder, each written as it finishes; a progress bar after 1 s.
    Returns the stances and chunks run and the seconds it took."""
    from tqdm import tqdm

    done = folder.done()
    todo = [j for j in jobs if j.index not in done]
    ran = sum(len(j.X) for j in todo)
    start = time.perf_counter()
    with tqdm(total=runs, initial=runs - ran, unit="stance", delay=1.0, file=sys.stderr, dynamic_ncols=True) as bar:
        for job, results in executor.run(todo):
            folder.write_chunk(job, results)
            bar.update(len(job.X))
    return ran, len(todo), time.perf_counter() - start


def _report(out: Path, varies: list[sampling.Vary], method: str, seed: int) -> int:
    """The figures (and indices) from samples.csv, and the printed table."""
    samples = report.read(out / store.SAMPLES, [v.name for v in varies])
    report.scatter(out / "survey_scatter.png", samples, varies)
    written = [store.SAMPLES, "survey_scatter.png"]
    code = 0
    if method == "saltelli":
        try:
            report.write_sensitivity(out, report.sensitivity(samples, seed))
            written += ["sensitivity.json", "sensitivity.png"]
        except report.IndicesError as exc:
            print(f"error: sensitivity: {exc}", file=sys.stderr)
            code = 1
    print(report.table(samples))
    print(f"wrote {out}/: {', '.join(written)}")
    return code
