"""docs/performance.md from the results of one ``make bench`` run (runners/benchmark.py calls it).

    page = render(parts, machine)    # parts: section name -> its run() dict, or the error it raised

``parts`` holds "benchmark" (runners/benchmark.py's own summary) and the sections of
``benchmark.SECTIONS``; a section that failed is its error message, one that is missing is left
out. The start-up section is rendered generically, a row per figure it returns (``*_target*``
keys beside the figure they belong to), so that runners/startup.py can measure more without a
change here. The page holds today's figures only: no dates, commit hashes or earlier figures.
"""
from __future__ import annotations

from typing import Any

COMMAND = "make bench"
UNITS = {"_s": "s", "_ns": "ns", "_N": "N", "_pct": "%"}


def _g(x: float | None) -> str:
    """Three significant digits (thousands grouped from 1000 on); "-" for None."""
    if x is None:
        return "-"
    return f"{x:,.0f}" if abs(x) >= 1000 else f"{x:.3g}"


def _x(ratio: float) -> str:
    return f"{ratio:,.0f}x" if ratio >= 100 else f"{ratio:.2g}x" if ratio < 10 else f"{ratio:.0f}x"


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    return ["| " + " | ".join(header) + " |", "| " + " | ".join("---" for _ in header) + " |",
            *("| " + " | ".join(r) + " |" for r in rows)]


def _machine(m: dict) -> str:
    return (f"Measured on {m['cores']} cores ({m['machine']}), gcc {m['gcc']}, Python {m['python']}; "
            f"the load average was {m['load']:.1f} when the run began. Other work on the cores slows "
            "every figure, by up to 2x when both cores are busy elsewhere.")


def _targets(parts: dict[str, Any]) -> list[str]:
    rows = []
    b = parts.get("benchmark")
    if isinstance(b, dict):
        names = {"speedup_vs_solve_ivp": "whole walk, compiled runner against solve_ivp",
                 "step_ns": "RK4 step of lib.run", "derive_cold_s": "make derive from scratch",
                 "derive_noop_s": "make derive when up to date"}
        for key, t in b["targets"].items():
            shown = "-" if t["measured"] is None else f"{_g(t['measured'])} {t['unit']}"
            rows.append([names.get(key, key), f"{t['op']} {t['target']:g} {t['unit']}", shown,
                         {True: "met", False: "**missed**", None: "not measured"}[t["met"]]])
    s = parts.get("benchmark_step")
    if isinstance(s, dict):
        for mode, m in s["step_modes"].items():
            for what, key in (("time", "ratio"), ("instructions", "instruction_ratio")):
                if key in m:
                    rows.append([f"generated / hand-written {mode} step, {what}", f"<= {s['step_ratio_target']:g}",
                                 f"{m[key]:.3f}", "met" if m[key] <= s["step_ratio_target"] else "**missed**"])
    i = parts.get("benchmark_identify")
    if isinstance(i, dict):
        rows.append([f"identification, 4 parameters, {i['samples']} samples", f"< {i['identify_target_s']:g} s",
                     f"{_g(i['identify_s'])} s", "met" if i["identify_s"] < i["identify_target_s"] else "**missed**"])
    v = parts.get("benchmark_survey")
    if isinstance(v, dict):
        rows.append([f"survey of {v['survey_stances']} stances, whole process", "< 10 s", f"{_g(v['survey_wall_s'])} s",
                     "met" if v["survey_target_met"] else "**missed**"])
        rows.append(["the same on a LocalCluster of 2, against local", "<= 1.5x", f"{v['survey_cluster_ratio']:.2f}x",
                     "met" if v["survey_cluster_target_met"] else "**missed**"])
    u = parts.get("startup")
    if isinstance(u, dict):
        for name, value, unit, target in _figures(u):
            if target is not None:
                rows.append([f"start-up: {name}", f"< {_value(target, unit)}", _value(value, unit), _met(value, target)])
    return ["## Targets", "", *_table(["figure", "target", "measured", ""], rows)] if rows else []


def _step(s: dict) -> list[str]:
    import benchmark_step   # runners/ is on the path of runners/benchmark.py, which renders this page
    return benchmark_step.markdown(s)


def _stance(b: dict) -> list[str]:
    n = b["rk4_steps"]
    rows = [[f"(a) compiled `lib.run` (best of {len(b['compiled_times_s'])})", _g(b["compiled_s"]),
             f"{n} RK4 steps", f"{b['step_ns']:.0f}", "1x"],
            ["(b) NumPy RK4 loop over the lambdified SymPy model", _g(b["numpy_rk4_s"]), f"{n} RK4 steps",
             _g(b["step_ns_numpy_rk4"]), _x(b["speedup_vs_numpy_rk4"])],
            ["(c) SciPy `solve_ivp` (RK45) over the lambdified SymPy model", _g(b["solve_ivp_s"]),
             f"{b['solve_ivp_rhs_evaluations']} rhs evaluations", "-", _x(b["speedup_vs_solve_ivp"])]]
    st = b["solve_ivp_settings"]
    peaks = ", ".join(f"{k} {v:.3f} N" for k, v in b["peak_contact_force_N"].items())
    worst = max(b["peak_rel_diff"].values())
    return ["## A whole stance: the compiled runner against SciPy and NumPy", "",
            f"The {b['case']} stance ({b['mode']} contact, dt = {b['dt_s']:g} s), what a user would write "
            "without footsim beside it: (b) and (c) evaluate `derive/lambdified.py`, theta2 by scalar Newton "
            f"at every right-hand-side evaluation; (c) with rtol {st['rtol']:g}, atol {st['atol']:g}, "
            f"max_step {st['max_step_s']:g} s ({b['solve_ivp_steps']} accepted steps).", "",
            *_table(["method", "wall [s]", "work", "ns per step", "compiled faster"], rows), "",
            f"Peak contact forces: {peaks}; largest relative difference {worst:.2g} "
            f"({'within' if b['peaks_agree'] else '**outside**'} the 0.5 % the benchmark requires)."]


def _derive(b: dict) -> list[str]:
    noop = b.get("derive_noop_s")
    rows = [["from scratch, in a temporary folder", _g(b["derive_cold_s"])],
            ["of which generation (SymPy, CasADi, the C printer)", _g(b["derive_generate_s"])],
            ["of which compilation (gcc, the translation units side by side)", _g(b["derive_compile_s"])],
            ["up to date (best of 3)", _g(noop) if noop is not None else b.get("derive_noop_note", "-")]]
    same = "is" if b["derive_cold_c_matches_generated"] else "is **not**"
    return ["## `make derive`", "", *_table(["run", "s"], rows), "",
            f"The C written from scratch {same} byte for byte the C in `generated/`."]


def _unit(key: str) -> str:
    return next((u for suffix, u in UNITS.items() if key.endswith(suffix)), "")


def _value(v: Any, unit: str = "") -> str:
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, (int, float)):
        return f"{_g(float(v))} {unit}".strip()
    if isinstance(v, (list, tuple)) and v and all(isinstance(x, (int, float)) for x in v):
        return f"{_g(min(v))}-{_g(max(v))} {unit} over {len(v)} runs".strip()
    if isinstance(v, dict):
        return "; ".join(f"{_name(k)}: {_value(x, unit)}" for k, x in v.items())
    return f"`{v}`"


def _name(key: str) -> str:
    """A results key as words: no section prefix, no unit suffix, spaces."""
    unit = _unit(key)
    stem = key[: -len(unit) - 1] if unit else key
    return stem.removeprefix("startup_").replace("_", " ")


def _figures(r: dict) -> list[tuple[str, Any, str, Any]]:
    """(name, value, unit, target or None) of every key of a section's results. A key holding
    "target" goes beside the figure it names (``X_target_s`` or ``X_target`` for ``X_s``, or a dict
    of targets by the figures' keys), else on its own row; "before" keys are left out (the page
    holds today's figures only)."""
    targets = {k: v for k, v in r.items() if "target" in k and not isinstance(v, bool)}
    by_key = {fk: tv for v in targets.values() if isinstance(v, dict) for fk, tv in v.items()}
    used: set[str] = set()
    rows = []
    for key, v in r.items():
        if key in targets or "before" in key or (isinstance(v, bool) and "target" in key):
            continue
        unit = _unit(key)
        stem = key[: -len(unit) - 1] if unit else key
        names = [t for t in (f"{stem}_target_{unit}", f"{stem}_target", f"{key}_target") if t in targets]
        used.update(names)
        target = targets[names[0]] if names else by_key.get(key)
        rows.append((_name(key), v, unit, target))
    for key, v in targets.items():
        if key not in used and not isinstance(v, dict):
            rows.append((_name(key), v, _unit(key), None))
    return rows


def _met(value: Any, target: Any) -> str:
    """A time against its target (less than it): met or missed; "" where either is not a number."""
    numbers = all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in (value, target))
    return ("met" if value < target else "**missed**") if numbers else ""


def _startup(r: dict) -> list[str]:
    rows = [[name, _value(value, unit), "" if target is None else f"< {_value(target, unit)}"]
            for name, value, unit, target in _figures(r)]
    return ["## Start-up", "", "Whole processes timed from the parent (`runners/startup.py`): interpreter start, "
            "imports, loading the compiled library, the work, the printed output.", "",
            *_table(["figure", "measured", "target"], rows)]


def _identify(r: dict) -> list[str]:
    extrap = " (extrapolated)" if r["scipy_fd_extrapolated"] else ""
    rows = [["`identify`, exact Jacobian, robust start", _g(r["identify_s"]), str(r["identify_simulations"]), "1x"],
            ["`identify`, 2-point differences, robust start", _g(r["identify_fd_s"]),
             str(r["identify_fd_simulations"]), _x(r["identify_exact_vs_fd"])],
            ["`least_squares` 2-point over the compiled runner, from the preset", _g(r["compiled_fd_s"]),
             str(r["compiled_fd_simulations"]), _x(r["compiled_fd_s"] / r["identify_s"])],
            [f"`least_squares` 2-point over `solve_ivp` of the SymPy model{extrap}", _g(r["scipy_fd_s"]),
             str(r["scipy_fd_simulations_needed"]), _x(r["identify_speedup_vs_scipy_fd"])]]
    errors = ", ".join(f"{n} {e:+.1f} %" for n, e in r["identify_error_pct"].items())
    held = sum(r["identify_ci_holds_truth"].values())
    lines = ["## Identification", "",
             f"4 parameters (E, K_T, K_theta, zeta) of one synthetic stance, {r['samples']} samples, 1 % noise, "
             "from the preset (`runners/benchmark_identify.py`; why the optimiser is SciPy's `trf`: "
             "[identification_optimizer.md](identification_optimizer.md)):", "",
             *_table(["method", "wall [s]", "simulations", "slower than identify"], rows), "",
             f"Identified minus truth: {errors}; the 95 % intervals hold the truth for {held} of 4."]
    if r["scipy_fd_extrapolated"]:
        lines += ["", f"The `solve_ivp` row is extrapolated: {r['scipy_fd_simulations_measured']:.2g} simulations "
                  f"ran in the {r['scipy_fd_measured_s']:.0f} s budget ({r['scipy_fd_s_per_simulation']:.0f} s each), "
                  f"times the {r['scipy_fd_simulations_needed']} simulations the same least squares needed over the "
                  "compiled runner."]
    return lines


def _survey(r: dict) -> list[str]:
    n = r["survey_stances"]
    rows = [["`survey.py`, local threads", _g(r["survey_wall_s"]), f"{_g(r['survey_run_s'])} in {r['survey_chunks']} chunks"],
            [f"a Python loop over `simulate()` (timed on {r['survey_loop_stances']}, scaled to {n})",
             _g(r["survey_loop_per_stance_s"] * n), f"{1e3 * r['survey_loop_per_stance_s']:.2f} ms per stance"],
            ["`survey.py --workers 2`, a Dask LocalCluster", _g(r["survey_cluster_wall_s"]),
             f"{_g(r['survey_cluster_run_s'])} in the chunks"]]
    same = "identical" if r["survey_cluster_identical"] else "**not identical**"
    return ["## Survey", "", f"{n} walk stances, E and K_T varied (Latin hypercube), whole `survey.py` processes "
            "(`runners/benchmark_survey.py`):", "", *_table(["run", "wall [s]", "of which"], rows), "",
            f"The survey is {r['survey_speedup_vs_simulate_loop']:.1f}x faster than the loop; the cluster's rows "
            f"are {same} to the local ones.", "",
            f"The lane-batched kernel alone ({r['survey_batch_stances']} walk stances a call, best of 5), ns per RK4 "
            "step per stance:", "",
            *_table(["junction, threads", "ns per step per stance"],
                    [[k, f"{v:.0f}"] for k, v in r["survey_batch_ns_per_step_per_stance"].items()])]


def _coverage(r: dict) -> list[str]:
    import benchmark_coverage   # runners/ is on the path of runners/benchmark.py, which renders this page
    return ["## Coverage of the identification's intervals", "",
            "Also written into docs/identification.md's \"Coverage, checked\" section "
            "(`runners/benchmark_coverage.py`):", "", benchmark_coverage.markdown(r)]


def render(parts: dict[str, Any], machine: dict) -> str:
    """The Markdown page of one run: the targets, then every section measured (the error where one failed)."""
    drawn = {"benchmark_step": _step, "benchmark": lambda r: _stance(r) + [""] + _derive(r), "startup": _startup,
             "benchmark_identify": _identify, "benchmark_survey": _survey, "benchmark_coverage": _coverage}
    lines = ["# Performance", "",
             f"`{COMMAND}` (`runners/benchmark.py`) measured every figure on this page and rewrites the page at "
             "every run; the numbers in full go to `out/benchmark.json`. No test is timed. " + _machine(machine), ""]
    lines += _targets(parts)
    for name in [n for n in parts if n not in drawn]:   # a section this page has no layout for: a row per figure
        drawn[name] = lambda r, name=name: [f"## {name}", "", *_table(
            ["figure", "measured", "target"],
            [[n, _value(v, u), "" if t is None else f"< {_value(t, u)}"] for n, v, u, t in _figures(r)])]
    for name, draw in drawn.items():
        if isinstance(parts.get(name), str):
            lines += ["", f"## {name}", "", f"Not measured: the section failed ({parts[name]})."]
        elif isinstance(parts.get(name), dict):
            lines += ["", *draw(parts[name])]
    return "\n".join(lines) + "\n"
