"""``make bench``: every speed figure of footsim in one run, side by side, into docs/performance.md.

    python runners/benchmark.py [--json FILE] [--page FILE] [--repeats N] [--skip SECTION ...]

First one walking stance (case ``walk``, the preset's dt, steps(values) RK4 steps): (a) the
compiled runner ``lib.run`` (best of ``--repeats`` calls), (b) a plain NumPy RK4 loop over the
SymPy right-hand side lambdified with numpy (theta2 by scalar Newton at every rhs evaluation),
(c) SciPy ``solve_ivp`` (RK45, rtol 1e-8, atol 1e-9, max_step 1e-3 s) over the same: what a user
would write without footsim; their peak contact forces must agree within 0.5 % (else exit status
1). Then ``make derive``: cold generation and compilation in a temporary folder, and the no-op.
Then the sections of :data:`SECTIONS`, each a module of runners/: the generated step against the
hand-written one (benchmark_step), the start-up of the runners (startup), the identification
(benchmark_identify) and the survey (benchmark_survey). Every run prints the figures, rewrites
docs/performance.md with them (runners/benchmark_page.py; ``--page`` elsewhere) and, with
``--json``, writes them all to that file (``make bench``: out/benchmark.json).
"""
from __future__ import annotations

import argparse
import importlib.util
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path[:0] = [str(ROOT), str(ROOT / "runners")]   # footsim and derive; benchmark_page beside this file

import benchmark_page  # noqa: E402
from footsim import cli  # noqa: E402
from footsim.model import (
    artifacts,  # noqa: E402
    params,
    simulation,
)
from footsim.model.prescribed import Inputs  # noqa: E402
from footsim.model.library import Library, load  # noqa: E402

if TYPE_CHECKING:
    from derive.lambdified import Lambdified

PAGE = ROOT / "docs" / "performance.md"
"""The figures of the last run, as Markdown (runners/benchmark_page.py)."""
TOLERANCE = 0.005
"""Largest relative difference of the three peak contact forces."""
RTOL, ATOL, MAX_STEP = 1e-8, 1e-9, 1e-3
"""solve_ivp settings: relative, absolute [m, m/s] tolerance and largest step [s]."""
TARGETS = {
    "speedup_vs_solve_ivp": (">=", 100.0, "x"),
    "step_ns": ("<=", 300.0, "ns"),
    "derive_cold_s": ("<", 60.0, "s"),
    "derive_noop_s": ("<", 2.0, "s"),
}


@dataclass
class BenchCase:
    """One stance: the parameters, inputs and initial state it runs with."""

    case: str
    values: dict[str, float]
    inputs: Inputs
    p: np.ndarray
    x0: np.ndarray
    dt: float
    n: int
    mode: str
    lib: Library


def problem(values: dict[str, float] | None = None, case: str = "walk", n: int | None = None,
            lib: Library | None = None) -> BenchCase:
    """The stance of ``case`` as simulation.simulate sets it up; ``n`` RK4 steps (default: all of T)."""
    lib = lib or load()
    v, inp = simulation.case_setup(case, values if values is not None else params.load())
    steps, _, p, x0 = simulation.setup(v, inp, lib)
    return BenchCase(case, v, inp, p, x0, v["dt"], n or steps, simulation.mode(v), lib)


def compiled(pr: BenchCase, repeats: int = 20) -> dict:
    """(a) ``lib.run`` over the stance, best of ``repeats`` calls after one warm-up."""
    stages = pr.inputs.stages(pr.dt, pr.n)
    args = (pr.x0, pr.p, stages, pr.dt, simulation.BOUND, pr.mode)
    X, Y, done = pr.lib.run(*args)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        X, Y, done = pr.lib.run(*args)
        times.append(time.perf_counter() - t0)
    if done < pr.n:
        raise RuntimeError(f"the compiled run diverged at step {done + 1}")
    force = Y[:, pr.lib.manifest.outputs.index("contact_force_N")]
    return {"time_s": min(times), "times_s": times, "steps": pr.n, "peak_N": float(np.max(force)),
            "peak_t_s": float(np.argmax(force) * pr.dt)}


def numpy_rk4(pr: BenchCase, lam: Lambdified) -> dict:
    """(b) classical RK4 in a Python loop over the lambdified model, as the compiled step does it."""
    dt, n, p, inp = pr.dt, pr.n, pr.p, pr.inputs
    t0 = time.perf_counter()
    X = np.empty((n + 1, 4))
    T2 = np.empty(n)
    U = np.empty((n, 2))
    X[0] = pr.x0
    guess = 0.0
    rhs, solve = lam.rhs_at, lam.theta2
    for k in range(n):
        t = k * dt
        w, th = inp.at(np.array([t, t + dt / 2, t + dt]))
        u0, uh, u1 = (w[0], th[0]), (w[1], th[1]), (w[2], th[2])
        x = X[k]
        t1 = solve(x, u0, p, guess)
        k1 = np.array(rhs(*x, *u0, t1, *p))
        x2 = x + dt / 2 * k1
        t2 = solve(x2, uh, p, t1)
        k2 = np.array(rhs(*x2, *uh, t2, *p))
        x3 = x + dt / 2 * k2
        t3 = solve(x3, uh, p, t2)
        k3 = np.array(rhs(*x3, *uh, t3, *p))
        x4 = x + dt * k3
        guess = solve(x4, u1, p, t3)
        k4 = np.array(rhs(*x4, *u1, guess, *p))
        X[k + 1] = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        T2[k], U[k] = t1, u0
    force = lam.outputs(X[:n], U, T2, p)[:, lam.output_names.index("contact_force_N")]
    elapsed = time.perf_counter() - t0
    if not np.all(np.isfinite(X)):
        raise RuntimeError("the NumPy RK4 loop diverged")
    return {"time_s": elapsed, "steps": n, "rhs_evaluations": 4 * n, "peak_N": float(np.max(force)),
            "peak_t_s": float(np.argmax(force) * dt)}


def scipy_ivp(pr: BenchCase, lam: Lambdified) -> dict:
    """(c) ``solve_ivp`` RK45 over the lambdified model on [0, (n - 1) dt], the span of the step starts."""
    from scipy.integrate import solve_ivp

    p, inp = pr.p, pr.inputs
    guess = [0.0]

    def f(t, x):
        u = inp.at(t)
        guess[0] = lam.theta2(x, u, p, guess[0])
        return np.array(lam.rhs_at(*x, *u, guess[0], *p))

    t_end = (pr.n - 1) * pr.dt
    t0 = time.perf_counter()
    sol = solve_ivp(f, (0.0, t_end), pr.x0, method="RK45", rtol=RTOL, atol=ATOL, max_step=MAX_STEP,
                    dense_output=True)
    elapsed = time.perf_counter() - t0
    if not sol.success:
        raise RuntimeError(f"solve_ivp failed: {sol.message}")
    grid = np.arange(pr.n) * pr.dt
    peaks = {}
    for name, ts, X in (("steps", sol.t, sol.y), ("grid", grid, sol.sol(grid))):
        force = lam.contact_force(X.T, np.column_stack(inp.at(ts)), p)
        i = int(np.argmax(force))
        peaks[name] = (float(force[i]), float(ts[i]))
    best = max(peaks.values())
    return {"time_s": elapsed, "rhs_evaluations": int(sol.nfev), "solver_steps": len(sol.t) - 1,
            "peak_N": best[0], "peak_t_s": best[1], "peak_at_steps_N": peaks["steps"][0],
            "peak_on_grid_N": peaks["grid"][0]}


def compare(pr: BenchCase, lam: Lambdified | None = None, repeats: int = 20) -> dict:
    """Run (a), (b), (c) on the stance; the peaks and their pairwise relative differences."""
    if lam is None:
        from derive.lambdified import lambdified
        lam = lambdified(pr.mode)
    runs = {"compiled": compiled(pr, repeats), "numpy_rk4": numpy_rk4(pr, lam), "solve_ivp": scipy_ivp(pr, lam)}
    peaks = {k: r["peak_N"] for k, r in runs.items()}
    names = list(peaks)
    diffs = {f"{a}_vs_{b}": abs(peaks[a] - peaks[b]) / abs(peaks[b])
             for i, a in enumerate(names) for b in names[i + 1:]}
    return {"runs": runs, "peaks_N": peaks, "peak_rel_diff": diffs,
            "peaks_agree": max(diffs.values()) <= TOLERANCE}


def _env() -> dict[str, str]:
    return dict(os.environ, PYTHONHASHSEED="0")


def derive_cold() -> dict:
    """(d) generation in a subprocess, then compilation as compile_library does, both in temp dirs."""
    with tempfile.TemporaryDirectory(prefix="footsim-bench-") as tmp:
        gen, build = Path(tmp) / "generated", Path(tmp) / "build"
        build.mkdir()
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "derive", "--out", str(gen), "--force", "--no-compile"],
                       cwd=ROOT, env=_env(), check=True, stdout=subprocess.DEVNULL)
        t1 = time.perf_counter()
        artifacts.compile_library(gen, build, quiet=True)
        t2 = time.perf_counter()
        same = all((gen / name).read_bytes() == (artifacts.GENERATED_DIR / name).read_bytes()
                   for name in (f"{artifacts.C_NAME}.c", f"{artifacts.C_NAME}.h")
                   if (artifacts.GENERATED_DIR / name).exists())
    return {"derive_generate_s": t1 - t0, "derive_compile_s": t2 - t1, "derive_cold_s": t2 - t0,
            "derive_cold_c_matches_generated": same}


def derive_noop(repeats: int = 3) -> dict:
    """(e) ``python -m derive`` with everything up to date (best of ``repeats``); None when not up to date."""
    from derive.__main__ import is_current

    if not (is_current(artifacts.GENERATED_DIR) and artifacts.library_path().exists()):
        return {"derive_noop_s": None, "derive_noop_note": "generated/ or build/ not up to date: run make derive"}
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = subprocess.run([sys.executable, "-m", "derive"], cwd=ROOT, env=_env(), check=True,
                             capture_output=True, text=True).stdout
        times.append(time.perf_counter() - t0)
        if "up to date" not in out:
            return {"derive_noop_s": None, "derive_noop_note": f"python -m derive was not a no-op: {out.strip()}"}
    return {"derive_noop_s": min(times), "derive_noop_times_s": times}


def summary(pr: BenchCase, cmp: dict, derive: dict) -> dict:
    """The flat JSON of the benchmark."""
    r = cmp["runs"]
    a, b, c = r["compiled"], r["numpy_rk4"], r["solve_ivp"]
    out = {
        "case": pr.case, "mode": pr.mode, "dt_s": pr.dt, "rk4_steps": pr.n,
        "step_ns": 1e9 * a["time_s"] / pr.n,
        "step_ns_numpy_rk4": 1e9 * b["time_s"] / pr.n,
        "speedup_vs_solve_ivp": c["time_s"] / a["time_s"],
        "speedup_vs_numpy_rk4": b["time_s"] / a["time_s"],
        "compiled_s": a["time_s"], "compiled_times_s": a["times_s"],
        "numpy_rk4_s": b["time_s"], "numpy_rk4_rhs_evaluations": b["rhs_evaluations"],
        "solve_ivp_s": c["time_s"], "solve_ivp_rhs_evaluations": c["rhs_evaluations"],
        "solve_ivp_steps": c["solver_steps"],
        "solve_ivp_settings": {"method": "RK45", "rtol": RTOL, "atol": ATOL, "max_step_s": MAX_STEP},
        "peak_contact_force_N": cmp["peaks_N"],
        "peak_time_s": {k: v["peak_t_s"] for k, v in r.items()},
        "solve_ivp_peak_at_steps_N": c["peak_at_steps_N"], "solve_ivp_peak_on_grid_N": c["peak_on_grid_N"],
        "peak_rel_diff": cmp["peak_rel_diff"], "peaks_agree": cmp["peaks_agree"],
        **derive,
    }
    out["targets"] = {k: {"op": op, "target": t, "unit": unit, "measured": out.get(k), "met": _met(out.get(k), op, t)}
                      for k, (op, t, unit) in TARGETS.items()}
    return out


def _met(value, op: str, target: float) -> bool | None:
    if value is None:
        return None
    return {">=": value >= target, "<=": value <= target, "<": value < target}[op]


def table(s: dict) -> str:
    """The printed report of :func:`summary`."""
    n, repeats = s["rk4_steps"], len(s["compiled_times_s"])
    rows = [
        (f"(a) compiled lib.run (best of {repeats})", s["compiled_s"], f"{n} RK4 steps", f"{s['step_ns']:.0f}", 1.0),
        ("(b) NumPy RK4, lambdified", s["numpy_rk4_s"], f"{n} RK4 steps", f"{s['step_ns_numpy_rk4']:.0f}",
         s["speedup_vs_numpy_rk4"]),
        ("(c) solve_ivp RK45, lambdified", s["solve_ivp_s"], f"{s['solve_ivp_rhs_evaluations']} rhs evals", "-",
         s["speedup_vs_solve_ivp"]),
    ]
    lines = [f"footsim benchmark: {s['case']} stance, {s['mode']} contact, dt = {s['dt_s']:g} s, {n} RK4 steps",
             f"  (c): rtol {RTOL:g}, atol {ATOL:g} (m, m/s), max_step {MAX_STEP:g} s, "
             f"{s['solve_ivp_steps']} accepted steps",
             f"{'method':34s} {'wall [s]':>10s} {'work':>18s} {'ns/step':>12s} {'compiled faster':>16s}"]
    lines += [f"{m:34s} {t:10.4g} {w:>18s} {ns:>12s} {ratio:15.0f}x" for m, t, w, ns, ratio in rows]
    pk, d = s["peak_contact_force_N"], s["peak_rel_diff"]
    lines.append("peak contact force [N]: " + ", ".join(
        f"{k} {v:.3f} (t = {s['peak_time_s'][k]:.4f} s)" for k, v in pk.items()))
    lines.append(f"  solve_ivp: {s['solve_ivp_peak_at_steps_N']:.3f} at its steps, "
                 f"{s['solve_ivp_peak_on_grid_N']:.3f} on the dense grid")
    lines.append("  relative differences: " + ", ".join(f"{k} {100 * v:.2g} %" for k, v in d.items())
                 + f" -> {'agree' if s['peaks_agree'] else 'DISAGREE'} (tolerance {100 * TOLERANCE:g} %)")
    noop = s.get("derive_noop_s")
    lines.append(f"derive: cold {s['derive_cold_s']:.2f} s (generate {s['derive_generate_s']:.2f} s + "
                 f"compile {s['derive_compile_s']:.2f} s; C identical to generated/: "
                 f"{'yes' if s['derive_cold_c_matches_generated'] else 'no'}), no-op "
                 + (f"{noop:.2f} s" if noop is not None else f"skipped ({s.get('derive_noop_note')})"))
    lines.append("targets:")
    for k, t in s["targets"].items():
        m = t["measured"]
        shown = "-" if m is None else f"{m:.4g}"
        verdict = {True: "met", False: "MISSED", None: "not measured"}[t["met"]]
        lines.append(f"  {k:22s} {t['op'] + ' ' + format(t['target'], 'g') + ' ' + t['unit']:>10s}  "
                     f"measured {shown:>10s}  {verdict}")
    return "\n".join(lines)


SECTIONS = ("benchmark_step", "startup", "benchmark_identify", "benchmark_survey", "benchmark_population", "benchmark_coverage",
            "benchmark_studio")
"""Further benchmarks in runners/, each a module with ``run() -> dict`` and ``table(dict) -> str``;
a missing one is skipped."""


def section(name: str) -> tuple[dict, str] | None:
    """runners/NAME.py's results and their table, when that file exists."""
    path = ROOT / "runners" / f"{name}.py"
    if not path.exists():
        return None
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses and pickling look the module up by name
    spec.loader.exec_module(module)
    result = dict(module.run())
    text = module.table(result) if callable(getattr(module, "table", None)) else \
        "\n".join(f"{k:34s} {v}" for k, v in result.items())
    return result, text


def _json_default(o):
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"{type(o).__name__} is not JSON serializable")


def machine() -> dict:
    """What the figures were measured on (for the page): cores, architecture, gcc, Python, load."""
    gcc = subprocess.run(["gcc", "-dumpfullversion"], capture_output=True, text=True).stdout.strip()
    return {"cores": os.cpu_count(), "machine": platform.machine(), "gcc": gcc or "?",
            "python": platform.python_version(), "load": os.getloadavg()[0]}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--json", type=Path, help="write the results to this JSON file")
    ap.add_argument("--page", type=Path, default=PAGE, help="the Markdown page of the figures, rewritten at every run")
    ap.add_argument("--repeats", type=int, default=20, help="repeats of the compiled run (best is kept)")
    ap.add_argument("--skip", action="append", default=[], choices=SECTIONS, help="leave out a section")
    args = ap.parse_args()
    where = machine()
    pr = problem()
    cmp = compare(pr, repeats=max(1, args.repeats))
    result = summary(pr, cmp, {**derive_cold(), **derive_noop()})
    parts: dict[str, dict | str] = {"benchmark": dict(result)}
    print(table(result))
    code = 0 if result["peaks_agree"] else 1
    for name in (n for n in SECTIONS if n not in args.skip):
        try:
            found = section(name)
        except Exception as exc:  # report it, keep the results above
            print(f"{name}: failed: {type(exc).__name__}: {exc}", file=sys.stderr)
            result[f"{name}_error"] = parts[name] = f"{type(exc).__name__}: {exc}"
            code = 1
        else:
            if found:
                extra, text = found
                print()
                print(text)
                result.update(extra)
                parts[name] = extra
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(result, indent=2, default=_json_default) + "\n")
    args.page.parent.mkdir(parents=True, exist_ok=True)
    args.page.write_text(benchmark_page.render(parts, where))
    print(f"\nfigures written into {args.page}")
    if not result["peaks_agree"]:
        print(f"error: the peak contact forces disagree by more than {100 * TOLERANCE:g} %", file=sys.stderr)
    return code


if __name__ == "__main__":
    cli.run(main)
