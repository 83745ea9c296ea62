"""Mutation check: does the test suite catch a wrong model, survey, design, interval or reader?

Each mutation is one deliberate bug, applied to a temporary copy of the project (the committed
HEAD; --worktree: the working tree as it is), never to the checkout itself; the copy is regenerated
(``python -m derive``, where the bug is in the derivation; a bug in footsim/csrc/ recompiles the
library there on first use) and the tests that should see it run there (files, or single tests
``file::name`` where the file is slow). A mutation is caught when at least one of them fails (or
the derivation refuses it). A control row runs the same tests on an unmutated copy first: they
must all pass. A mutation whose pattern is not in its file exactly once stops the run before it
starts.

    .venv/bin/python scripts/mutation_check.py                 # every mutation: docs/testing.md's table
    .venv/bin/python scripts/mutation_check.py --only rk4_weight --only e_star   # printed only
    .venv/bin/python scripts/mutation_check.py --all-tests     # the whole suite for every mutation
    .venv/bin/python scripts/mutation_check.py --page-from out/mutations.json out/only.json   # the page from runs

A run of every mutation with the control rewrites the mutation table of docs/testing.md (between
its two markers) after each mutation, "not run" for those still to come; the failing tests in full
go to out/mutations.json. Not part of ``make test``: a
full run takes about an hour on two cores (the derivations are most of it).
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

from tqdm import tqdm

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "testing.md"
BEGIN = "<!-- mutation table: written by scripts/mutation_check.py -->"
END = "<!-- end of the mutation table -->"
IGNORE = shutil.ignore_patterns(".venv", ".git", "out", "__pycache__", ".pytest_cache", "*.egg-info", ".ruff_cache")

MODEL = ("test_reference_walk.py", "test_physics.py", "test_geometry.py", "test_simulate.py",
         "test_smoothing.py", "test_consistency.py", "test_identify.py")
"""What a bug of the equations should trip: the independent reference, physics, the presets."""
FIT = ("test_intervals.py", "test_identify.py", "test_identify_cli.py")
PINNED = ("test_preset_regression", "test_the_paper_all_preset_meets_all_seven_numbers")
"""The tests that pin calibrated presets (the summaries, and the paper's bands that the calibration
was fitted to): regression checks, not validation. The table says whether a mutation is caught
without them too."""
DATA = ("test_stances.py", "test_stance_windows.py", "test_identify_cli.py", "test_c3d.py", "test_readers.py")
SURVEY_FOLDER = ("test_survey_trust.py",)
"""What a wrong survey folder (--resume, the chunks) should trip."""
BATCH = ("test_batch.py",)
"""The batch runner's rows against simulate(), bit for bit, in every runner mode."""


@dataclass(frozen=True)
class Mutation:
    name: str
    what: str
    path: str
    old: str
    new: str
    tests: tuple[str, ...] = MODEL

    @property
    def derives(self) -> bool:
        return self.path.startswith("derive/")


MUTATIONS = (
    Mutation("e_star", "E* x1.2", "derive/contact.py",
             'return 1 / ((1 - s["nu"] ** 2)', 'return 1.2 / ((1 - s["nu"] ** 2)'),
    Mutation("cold_newton", "cold Newton steps 3 -> 2", "derive/codegen.py",
             "NEWTON_STEPS = 3", "NEWTON_STEPS = 2"),
    Mutation("intervals_wide", "95 % intervals twice too wide", "footsim/fitting/intervals.py",
             "q = float(special.stdtrit(dof, 0.975))", "q = 2.0 * float(special.stdtrit(dof, 0.975))", FIT),
    Mutation("smooth_k", "contact stiffness x1.05 in the smooth mode only", "derive/contact.py",
             "    K, visc = arc_stiffnesses()\n",
             "    K, visc = arc_stiffnesses()\n    K = [k * (1.05 if c.smooth else 1) for k in K]\n"),
    Mutation("dq2_sign", "sign of Delta q2, the rolling drop", "derive/sole.py",
             'return parameters.SYMBOLS["H_ref"] - ankle_height(c, theta)',
             'return ankle_height(c, theta) - parameters.SYMBOLS["H_ref"]'),
    Mutation("eq12_sign", "sign of Eq. 12's increment, y' - y", "derive/sole.py",
             "return y_before(c, theta) - y_after(c, theta, dtheta)",
             "return y_after(c, theta, dtheta) - y_before(c, theta)"),
    Mutation("k_theta_eq6", "K_theta x0.9 in Eq. 6 only", "derive/dynamics.py",
             'return force, parameters.SYMBOLS["K_theta"] * theta2',
             'return force, 0.9 * parameters.SYMBOLS["K_theta"] * theta2'),
    Mutation("hunt_crossley", "Hunt-Crossley factor 3(1-e)/2 -> (1-e)", "derive/contact.py",
             "(3 * (1 - e) / 2, law < 1 + half)", "((1 - e), law < 1 + half)"),
    Mutation("rk4_weight", "RK4 weights 1 2 2 1 -> 1 3 1 1", "derive/codegen.py",
             "(k1 + 2 * k2 + 2 * k3 + k4)", "(k1 + 3 * k2 + 1 * k3 + k4)"),
    Mutation("m_min_floor", "M_min floor doubled, M = max(M_max w, 2 M_min)",
             "derive/dynamics.py", 'sp.Max(s["M_max"] * W, s["M_min"])', 'sp.Max(s["M_max"] * W, 2 * s["M_min"])'),
    Mutation("patch_width", "contact patch twice as wide at the junctions", "derive/contact.py",
             "return sp.Max(root, sp.sqrt(PATCH_DELTA_MIN))", "return 2 * sp.Max(root, sp.sqrt(PATCH_DELTA_MIN))"),
    Mutation("rotation_sign", "sign of sin in the rotation of cos", "derive/codegen.py",
             "return sin * c + cos * s, cos * c - sin * s", "return sin * c + cos * s, cos * c + sin * s"),
    Mutation("tangent_stiffness", "contact damping from K_H instead of 3/2 K_H",
             "derive/contact.py", 'sp.sqrt(s["m_p"] * sp.Rational(3, 2) * K_H)', 'sp.sqrt(s["m_p"] * K_H)'),
    Mutation("damper_sign", "ankle damper pushes the body the wrong way, Eq. 3",
             "derive/dynamics.py", "a3 = (M * s[\"g\"] - spring + damping) / M",
             "a3 = (M * s[\"g\"] - spring - damping) / M"),
    Mutation("body_mass", "body mass from one foot 10 % high", "footsim/recordings/stances.py",
             "return 2.0 * mean / g, method", "return 2.2 * mean / g, method", DATA),
    # the studies: the survey's report, folder and cluster, the design's constraints
    Mutation("sobol_s1_st", "S1 and ST swapped in sensitivity.json", "footsim/studies/survey/report.py",
             'zip(s.names, r[k])} for k in ("S1", "ST", "S1_conf", "ST_conf")}',
             'zip(s.names, r[j])} for k, j in zip(("S1", "ST", "S1_conf", "ST_conf"), ("ST", "S1", "ST_conf", "S1_conf"))}',
             ("test_survey.py::test_sensitivity_indices",)),
    Mutation("resume_unchecked", "--resume without checking survey.json", "footsim/cli/survey.py",
             "    if args.resume:\n        store.check_resume(args.out, info)\n", "", SURVEY_FOLDER),
    Mutation("resume_new_names_only", "--resume compares only the names of the parameters, not their values",
             "footsim/studies/survey/store.py", "for n in dict.fromkeys([*b, *a]) if a.get(n) != b.get(n)]",
             "for n in b if n not in a]", SURVEY_FOLDER),
    Mutation("chunk_rows", "a chunk with too few rows accepted (only too many refused)", "footsim/studies/survey/store.py",
             "elif len(table) - 1 != len(job.X):", "elif len(table) - 1 > len(job.X):", SURVEY_FOLDER),
    Mutation("sample_numbers", "samples.csv numbered from 1", "footsim/studies/survey/store.py",
             "return [[str(job.start + i), *map(_cell, x)", "return [[str(job.start + i + 1), *map(_cell, x)",
             ("test_survey.py::test_a_row_per_sample_with_every_status",)),
    Mutation("worker_library", "the workers' library looked up in this process", "footsim/studies/survey/cluster.py",
             "theirs = self.client.run(library_name)",
             'theirs = {w: library_name() for w in self.client.scheduler_info()["workers"]}',
             ("test_survey_cluster.py::test_a_worker_with_another_library_is_refused",)),
    Mutation("design_theta2_high", "the design's theta2 upper bound compared with theta2's minimum",
             "footsim/studies/design_goals.py", "out.append(high - (self.upper - slack))",
             "out.append(low - (self.upper - slack))", ("test_design.py",)),
    # the readers
    Mutation("c3d_first_frame", "a C3D file's times from frame 0, whatever its first frame",
             "footsim/recordings/c3d.py", "return start + np.arange(samples) / rate",
             "return np.arange(samples) / rate", ("test_c3d.py",)),
    Mutation("c3d_start_field", "TRIAL:ACTUAL_START_FIELD taken as 0-based (it is 1-based)",
             "footsim/recordings/c3d.py", "return start - 1\n", "return start\n", ("test_c3d.py",)),
    Mutation("c3d_decanewton", "daN read as decinewtons", "footsim/recordings/c3d.py",
             '"DAN": 10.0', '"DAN": 0.1', ("test_c3d.py",)),
    Mutation("force_sign", "a force on the plate (negative) not negated", "footsim/recordings/recording.py",
             'return -force, f"-{label}"', 'return force, f"-{label}"', ("test_readers.py", "test_c3d.py")),
    # the intervals' counts
    Mutation("n_eff_inverted", "AR(1) effective samples m (1 + rho) / (1 - rho)", "footsim/fitting/intervals.py",
             "tau = (1 + rho1) / (1 - rho1) if rho1 < 1", "tau = (1 - rho1) / (1 + rho1) if rho1 < 1",
             ("test_effective_samples.py",)),
    Mutation("t_dof", "Student's t of m - n_z + 1 degrees of freedom", "footsim/fitting/intervals.py",
             "special.stdtrit(dof, 0.975)", "special.stdtrit(dof + 1, 0.975)", ("test_effective_samples.py",)),
    Mutation("t_dof_correlated", "the correlated intervals' t of n_eff - n_z + 1 degrees of freedom",
             "footsim/fitting/intervals.py", "special.stdtrit(max(n_eff - nz, 1.0), 0.975)",
             "special.stdtrit(max(n_eff - nz + 1, 1.0), 0.975)", ("test_effective_samples.py",)),
    # the fixed inputs' refits
    Mutation("fixed_reach_one_sd", "a fixed input's reach from its refits at +-1 standard uncertainty only",
             "footsim/fitting/fixed_inputs.py", "both = np.vstack([dz for (j, _), dz in points.items() if j == k])",
             "both = np.vstack([points[(k, 1.0)], points[(k, -1.0)]])", ("test_trust.py",)),
    Mutation("fixed_sides_swapped", "a fixed input's reach below the estimate put above it",
             "footsim/fitting/fixed_inputs.py", "low[:, k] = np.maximum(-both.min(axis=0), 0.0)",
             "low[:, k] = np.maximum(both.max(axis=0), 0.0)", ("test_trust.py",)),
    # the body mass fitted with its prior
    Mutation("mass_share_fixed", "a fitted body mass that leaves the measured weight share as it was",
             "footsim/fitting/stance_windows.py", "* (self.body_mass_kg / mass_kg)", "* 1.0",
             ("test_stance_windows.py", "test_coverage.py")),
    Mutation("mass_no_prior", "a fitted body mass without its prior row (held to the value given by nothing)",
             "footsim/fitting/problem.py", "rows = [np.eye(layout.n_z)[layout.mass_offset + j] for j in range(layout.n_masses)]",
             "rows = []", ("test_identify.py",)),
    Mutation("mass_share_in_intervals_twice", "a fitted body mass's part added to the intervals again",
             "footsim/fitting/fixed_inputs.py", "widens = np.array([not isinstance(f, FittedInput) for f in fixed], bool)",
             "widens = np.ones(len(fixed), bool)", ("test_trust.py",)),
    # the recordings' edges and offsets, the minima
    Mutation("quiet_heel_strike_20ms", "the swing before a heel strike 20 ms of quiet (the dip after the transient passes)",
             "footsim/recordings/stances.py", "ONSET_QUIET_S = 0.04", "ONSET_QUIET_S = 0.02",
             ("test_stances.py",)),
    Mutation("quiet_toe_off_40ms", "40 ms of quiet after a toe-off", "footsim/recordings/stances.py",
             "TOE_OFF_QUIET_S = 0.02", "TOE_OFF_QUIET_S = 0.04", ("test_stances.py",)),
    Mutation("offset_no_passes", "the zero offset without its symmetric passes (the band above the lowest level only)",
             "footsim/recordings/conditioning.py", "OFFSET_PASSES = 3", "OFFSET_PASSES = 0", ("test_conditioning.py",)),
    Mutation("offset_first_band_narrow", "the zero offset's first band 2 % of the range or 10 N, not the noise's",
             "footsim/recordings/conditioning.py", "max(UNLOADED_BAND_FRACTION * (high - low), half)",
             "max(UNLOADED_BAND_FRACTION * (high - low), UNLOADED_BAND_MIN_N)", ("test_conditioning.py",)),
    Mutation("no_restart", "a point below the optimum found by the intervals' checks is ignored",
             "footsim/fitting/intervals.py", "if delta < -LOWER_CHI2:", "if delta < -1e9:", ("test_intervals.py",)),
    Mutation("no_minima_hull", "the other minima below the threshold do not widen the intervals",
             "footsim/fitting/intervals.py", "rise >= thr or", "rise >= 0.0 or", ("test_intervals.py",)),
    # the C drivers' reductions (the library is recompiled in the copy)
    Mutation("lanes_theta2", "the lanes' theta2 minimum and maximum swapped", "footsim/csrc/batch.c",
             "    m[M_THETA2_MIN] = t2min[l];\n    m[M_THETA2_MAX] = t2max[l];",
             "    m[M_THETA2_MIN] = t2max[l];\n    m[M_THETA2_MAX] = t2min[l];", BATCH),
    Mutation("lanes_peak_first", "the lanes' peak force the first value, not the largest", "footsim/csrc/batch.c",
             "fs_sel((fs_vl)(Y[ch[C_FORCE]] > peak), Y[ch[C_FORCE]], peak)",
             "fs_sel((fs_vl)(peak == FS_V(-INFINITY)), Y[ch[C_FORCE]], peak)", BATCH),
    Mutation("one_last_step", "one stance at a time: its last step left out", "footsim/csrc/batch.c",
             "  for (k = 0; k < n; ++k) {\n    if (k) stages_at", "  for (k = 0; k < n - 1; ++k) {\n    if (k) stages_at",
             BATCH),
    Mutation("run_diverged_late", "footsim_run checks the state before the step for divergence", "footsim/csrc/run.c",
             "if (diverged(X + (k + 1) * NX, bound)) break;", "if (diverged(X + k * NX, bound)) break;",
             ("test_batch.py", "test_survey.py::test_rows_equal_simulate_in_process")),
)


def copy_project(dest: Path, worktree: bool) -> Path:
    """A copy of the project: the committed HEAD (``git archive``), or the working tree without the
    venv, git and outputs; the compiled library is copied too (the copy recompiles when its
    derivation changes)."""
    if worktree:
        shutil.copytree(ROOT, dest, ignore=IGNORE)
        return dest
    dest.mkdir(parents=True)
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", "HEAD"], capture_output=True, check=True).stdout
    subprocess.run(["tar", "-x", "-C", str(dest)], input=archive, check=True)
    if (ROOT / "build").is_dir():
        shutil.copytree(ROOT / "build", dest / "build", ignore=IGNORE)
    return dest


def source(m: Mutation, worktree: bool) -> str:
    """The text ``m`` mutates: the committed HEAD's file, or the working tree's."""
    if worktree:
        return (ROOT / m.path).read_text()
    return subprocess.run(["git", "-C", str(ROOT), "show", f"HEAD:{m.path}"], capture_output=True, text=True,
                          check=True).stdout


def refuse_unmatched(chosen: list[Mutation], worktree: bool) -> None:
    """Stop before anything runs unless every mutation's pattern is in its file exactly once (a
    pattern the code has moved away from would test nothing)."""
    bad = [f"{m.name}: {m.path} holds {source(m, worktree).count(m.old)} copies of {m.old!r}, not one"
           for m in chosen if source(m, worktree).count(m.old) != 1]
    if bad:
        raise SystemExit("mutations that do not apply:\n" + "\n".join(bad))


class Unmatched(Exception):
    """The copy's file does not hold the mutation's pattern exactly once (it changed since the run began)."""


def apply(root: Path, m: Mutation) -> None:
    path = root / m.path
    text = path.read_text()
    if text.count(m.old) != 1:
        raise Unmatched(f"{m.path} holds {text.count(m.old)} copies of the pattern, not one")
    path.write_text(text.replace(m.old, m.new))


def environment(root: Path) -> dict[str, str]:
    env = dict(os.environ, PYTHONPATH=str(root), PYTHONHASHSEED="0")
    env.pop("PYTEST_ADDOPTS", None)
    return env


def failures(junit: Path) -> list[str]:
    """Names of the failed and errored tests of a JUnit XML report."""
    if not junit.exists():
        return []
    out = []
    for case in ET.parse(junit).iter("testcase"):
        if case.find("failure") is not None or case.find("error") is not None:
            out.append(f"{Path(case.get('classname', '').replace('.', '/')).name}::{case.get('name')}")
    return out


def check(m: Mutation | None, tests: tuple[str, ...], workers: int, worktree: bool) -> dict:
    """Apply ``m`` (None: the control) to a fresh copy, regenerate it, run ``tests`` there."""
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="footsim-mutant-") as tmp:
        root = copy_project(Path(tmp) / "footsim", worktree)
        env = environment(root)
        if m is not None:
            try:
                apply(root, m)
            except Unmatched as exc:   # the file changed during the run: a row that says so
                return dict(caught=False, by=[], tests=0, seconds=time.perf_counter() - start, unmatched=str(exc))
        if m is None or m.derives:
            derive = subprocess.run([sys.executable, "-m", "derive"], cwd=root, env=env, capture_output=True, text=True)
            if derive.returncode != 0:
                last = (derive.stderr.strip().splitlines() or ["(no message)"])[-1]
                return dict(caught=True, by=[f"the derivation refused it: {last}"], tests=0, seconds=time.perf_counter() - start)
        junit = Path(tmp) / "junit.xml"
        run = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-n", str(workers),
                              "--dist", "loadfile", f"--junitxml={junit}", *[f"tests/{t}" for t in tests]],
                             cwd=root, env=env, capture_output=True, text=True)
        failed = failures(junit)
        if run.returncode not in (0, 1) or (run.returncode == 1 and not failed):
            tail = "\n".join(run.stdout.strip().splitlines()[-15:])
            raise SystemExit(f"pytest could not run in the copy (status {run.returncode}):\n{tail}")
        count = len(list(ET.parse(junit).iter("testcase"))) if junit.exists() else 0
    return dict(caught=bool(failed), by=failed, tests=count, seconds=time.perf_counter() - start)


CONTROL = "none (control)"


def table(results: dict[str, dict]) -> str:
    """The Markdown table of ``results`` (by mutation name, :data:`CONTROL` for the control): the
    control, then every mutation of :data:`MUTATIONS`, "not run" where it has no result."""
    lines = ["| mutation | where | caught | without the pinned presets | by (failing tests) | tests run | s |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    if CONTROL in results:
        r = results[CONTROL]
        lines.append(f"| {CONTROL} | | every test passes | | - | {r['tests']} | {r['seconds']:.0f} |")
    for m in MUTATIONS:
        r = results.get(m.name)
        if r is None or "unmatched" in r:
            said = f"not run: {r['unmatched']}" if r else "not run"
            lines.append(f"| {m.what} | `{m.path}` | {said} | | | | |")
            continue
        unpinned = [b for b in r["by"] if not any(p in b for p in PINNED)]
        shown = ", ".join(f"`{b}`" if "::" in b else b for b in unpinned[:4])
        more = f" and {len(r['by']) - min(len(unpinned), 4)} more" if len(r["by"]) > min(len(unpinned), 4) else ""
        lines.append(f"| {m.what} | `{m.path}` | {'yes' if r['caught'] else '**no**'} | "
                     f"{'yes' if unpinned else '**no**'} | {shown or '-'}{more} | {r['tests']} | {r['seconds']:.0f} |")
    return "\n".join(lines)


def verdict(results: dict[str, dict]) -> str:
    """One sentence: how many mutations were caught, with and without the pinned presets."""
    mutants = [results[m.name] for m in MUTATIONS if m.name in results and "unmatched" not in results[m.name]]
    caught = sum(r["caught"] for r in mutants)
    unpinned = sum(any(not any(p in b for p in PINNED) for b in r["by"]) for r in mutants)
    said = f"{caught} of {len(mutants)} mutations caught, {unpinned} of them also without the pinned presets"
    missing = [m.name for m in MUTATIONS if m.name not in results or "unmatched" in results[m.name]]
    if missing:
        said += f" ({len(missing)} of {len(MUTATIONS)} not run: {', '.join(missing)})"
    control = results.get(CONTROL)
    return said + (f"; the control passes the {control['tests']} tests the mutations select." if control else ".")


def write_page(page: Path, results: dict[str, dict], all_tests: bool) -> None:
    """Replace the section between BEGIN and END of ``page`` with the verdict and the table."""
    text = page.read_text()
    if text.count(BEGIN) != 1 or text.count(END) != 1:
        raise SystemExit(f"{page}: needs one line {BEGIN!r} and one line {END!r} around the mutation table")
    head, rest = text.split(BEGIN)
    tail = rest.split(END)[1]
    selection = "the whole suite for every mutation" if all_tests else "the tests each mutation selects"
    body = (f"{verdict(results)} Tests run: {selection}; s: the seconds of each row, derivation included.\n\n"
            f"{table(results)}\n")
    page.write_text(f"{head}{BEGIN}\n{body}{END}{tail}")


def page_from(paths: list[Path], all_tests: bool) -> int:
    """Write the page from the results of earlier runs (``--json`` files), e.g. a full run that
    was stopped and ``--only`` runs of the rows it did not reach."""
    results: dict[str, dict] = {}
    for path in paths:
        for name, r in json.loads(path.read_text()).items():
            results.setdefault(name, r)
    if CONTROL not in results:
        raise SystemExit(f"none of {', '.join(map(str, paths))} holds the control row")
    write_page(PAGE, results, all_tests)
    print(f"{verdict(results)}\ntable written into {PAGE}")
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", action="append", choices=[m.name for m in MUTATIONS],
                    help="run this mutation (repeatable; the table is printed, the page left as it is)")
    ap.add_argument("--all-tests", action="store_true", help="run the whole suite for every mutation")
    ap.add_argument("--no-control", action="store_true", help="skip the unmutated control run (the page is left as it is)")
    ap.add_argument("--workers", type=int, default=2, help="pytest-xdist workers per run")
    ap.add_argument("--worktree", action="store_true", help="mutate a copy of the working tree as it is, not of HEAD")
    ap.add_argument("--json", type=Path, default=ROOT / "out" / "mutations.json",
                    help="the failing tests of every row in full, rewritten after each row")
    ap.add_argument("--page-from", type=Path, nargs="+", metavar="JSON",
                    help="run nothing: write the page's table from these --json files of earlier runs (a row "
                         "from the first file that has it; one of them must hold the control)")
    args = ap.parse_args(argv)
    if args.page_from:
        return page_from(args.page_from, args.all_tests)
    chosen = [m for m in MUTATIONS if not args.only or m.name in args.only]
    every = tuple(sorted(p.name for p in (ROOT / "tests").glob("test_*.py")))
    selection = lambda m: every if args.all_tests else m.tests  # noqa: E731
    full = not args.only and not args.no_control
    refuse_unmatched(chosen, args.worktree)
    results: dict[str, dict] = {}
    if not args.no_control:
        control = check(None, every if args.all_tests else tuple(sorted({t for m in chosen for t in m.tests})),
                        args.workers, args.worktree)
        if control["caught"]:
            raise SystemExit(f"the unmutated copy fails its tests: {', '.join(control['by'])}")
        results[CONTROL] = control
    args.json.parent.mkdir(parents=True, exist_ok=True)
    # those without a derivation first: minutes sooner, and an interrupted run has the most rows
    for m in tqdm(sorted(chosen, key=lambda m: m.derives), desc="mutations", unit="mutant"):
        results[m.name] = check(m, selection(m), args.workers, args.worktree)
        args.json.write_text(json.dumps(results, indent=1) + "\n")
        if full:   # after every row: an interrupted run leaves a page that says what was not run
            write_page(PAGE, results, args.all_tests)
    print(table(results))
    print(f"\n{verdict(results)}")
    if full:
        print(f"table written into {PAGE}")
    caught = sum(results[m.name]["caught"] for m in chosen)
    return 0 if caught == len(chosen) else 1


if __name__ == "__main__":
    sys.exit(main())
