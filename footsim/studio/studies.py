"""The studio's studies: identify, survey and design, called on the library (not the command line),
each reporting its progress from its own work and returning plain data for the page.

    from footsim.studio import studies
    out = studies.survey({"case": "walk", "vary": ["E=1e6:1e7:log", "K_T=1e5:5e5"], "samples": 8},
                         progress=lambda fraction, message: print(f"{fraction:.0%} {message}"))
    out["indices"]["peak_contact_force_N"]["ST"]["K_T"]       # Sobol' total index
    out = studies.design({"vary": ["K_T", "E"], "maxiter": 10}, progress=print)
    out["values"]                                             # the design: a full parameter set to pin
    out = studies.identify({"recording": "/tmp/upload/trial.csv", "fit": ["E", "K_T"], "mass": 72.6}, print)
    out["values"], out["intervals"], out["fit"]               # the fitted values, 95 % intervals, the plot's data

Each study is ``study(arguments, progress) -> dict``: ``arguments`` a dict of plain values (what
the page's fields hold; each study lists its keys), ``progress(fraction, message)`` called as the work
advances (fraction 0 to 1), the result a dict of numbers, strings and lists (and None). Bad
arguments raise :class:`footsim.errors.InputError` (one line, naming the argument) before the
work starts. :mod:`footsim.studio.jobs` runs them in background processes; :data:`KINDS` maps a
job's kind to its study.

Every study also takes ``params``, the parameter set to start from (a complete dict, the page's
current design, or a preset's path; default the embedded paper.toml), and ``set``, a list of
``NAME=VALUE`` overrides applied to it (SI units).

Progress comes from the work itself: the survey reports after each chunk of stances (``chunk 3
of 8: 384 of 1024 stances``), the design after each generation of differential evolution
(``generation 12 of at most 300: best objective 571.2 N, 4368 stances``; it may end before
``maxiter``, converged), the identification after each of its stages (the recording read, the
fit, the result assembled: the fit itself, seconds, is one step, as footsim.fitting reports no
progress within it).
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Callable

import numpy as np

from footsim.errors import InputError

Progress = Callable[[float, str], None]
"""``progress(fraction, message)``: fraction of the work done (0 to 1) and what it is doing."""

SURVEY_PROGRESS_STEPS = 20
"""A survey is split into about this many chunks (at least chunks.ALIGN stances each), so that
its progress moves; more stances than chunks.chunk_size's per chunk never."""


def base_values(arguments: dict) -> dict[str, float]:
    """The study's parameter set: ``params`` (dict or preset path; default paper.toml) with ``set``."""
    from footsim.model import params
    given = arguments.get("params")
    overrides = list(arguments.get("set") or [])
    if isinstance(given, dict):
        return params.apply(given, overrides, "params (the page's design)")
    return params.load(Path(given) if given else None, overrides)


def _unknown(arguments: dict, known: set[str], study: str) -> None:
    extra = sorted(set(arguments) - known - {"params", "set"})
    if extra:
        raise InputError(f"${extra[0]}: not an argument of the {study} study (arguments: "
                         f"{', '.join(sorted(known | {'params', 'set'}))})")


def _finite(values: np.ndarray) -> list[float | None]:
    """Numbers as a list, NaN as None (JSON has no NaN)."""
    return [float(v) if math.isfinite(v) else None for v in np.asarray(values, dtype=float)]


# --- survey ---------------------------------------------------------------------------------------

SURVEY_ARGUMENTS = {"case", "inputs", "vary", "samples", "method", "seed", "scheduler", "threads",
                    "stance", "mass", "side", "time_col", "force_col", "contra_col"}


def survey(arguments: dict, progress: Progress) -> dict:
    """A parameter survey of one stance, with Sobol' indices (footsim.studies.survey).

    Parameters
    ----------
    arguments : dict
        ``case`` (walk, impact, run; default walk) or ``inputs`` (an uploaded inputs table's or
        recording's path, with ``stance``, ``mass``, ``side``, ``time_col``, ``force_col``,
        ``contra_col`` as simulate --inputs takes them); ``vary``: list of ``NAME=LO:HI[:log]``
        (as ``footsim survey --vary``); ``samples``: base samples (saltelli: a power of 2, the
        survey runs samples x (2 d + 2) stances); ``method``: saltelli (default: gives the
        indices), sobol, lhs or grid; ``seed`` (default 0); ``scheduler``: a Dask scheduler's
        address (``tcp://host:port``), default this machine; ``threads`` of a local run (default
        every core); and ``params``, ``set``.
    progress : callable
        ``progress(fraction, message)``, called after each chunk of stances.

    Returns
    -------
    dict
        ``names`` (the varied parameters), ``units`` {name: unit}, ``log`` {name: bool},
        ``X`` {name: values per stance}, ``metrics`` {summary key: value per stance, None where
        the stance has none}, ``status`` (ok, diverged or refused per stance), ``counts``
        {status: n}, ``indices`` ({metric: {"S1", "ST", "S1_conf", "ST_conf": {name: value}}}:
        sensitivity.json's dict; None for a method other than saltelli or if a stance is not ok),
        ``indices_error`` (why there are none, one line, or None), ``table`` (the command's
        printed table), ``runs``, ``method``, ``seed``.

    Raises
    ------
    footsim.errors.InputError
        A bad argument (unknown or fixed parameter, malformed range, a sample count the method
        cannot use, an unreadable file, a scheduler not reached).
    """
    from footsim.model import params
    from footsim.recordings.options import RecordingOptions
    from footsim.studies.survey import chunks, cluster, report, sampling
    from footsim.studies.survey import stance as stance_mod

    _unknown(arguments, SURVEY_ARGUMENTS, "survey")
    values = base_values(arguments)
    method = arguments.get("method") or "saltelli"
    if method not in sampling.METHODS:
        raise InputError(f"$method {method!r}: one of {', '.join(sampling.METHODS)}")
    seed = int(arguments.get("seed") or 0)
    samples = int(arguments.get("samples") or 0)
    threads = arguments.get("threads")
    options = RecordingOptions(*(arguments.get(k) for k in ("stance", "mass", "side", "time_col", "force_col",
                                                           "contra_col"))).checked()
    if arguments.get("inputs"):
        stance, values = stance_mod.of_file(Path(arguments["inputs"]), values, options)
    else:
        case = arguments.get("case") or "walk"
        options.refuse_without_recording(f"the survey of the {case} case")
        from footsim.model.simulation import CASES
        if case not in CASES:
            raise InputError(f"$case {case!r}: one of {', '.join(CASES)}")
        stance = stance_mod.of_case(case)
    varies = sampling.parse_vary(list(arguments.get("vary") or []))
    for v in varies:
        stance_mod.check_variable(v.name, stance)
    sampling.check_samples(method, samples, len(varies))
    runs = sampling.runs(method, samples, len(varies))
    X = sampling.points(method, varies, samples, seed)
    size = max(chunks.ALIGN, min(chunks.chunk_size(values, varies),
                                 math.ceil(runs / SURVEY_PROGRESS_STEPS / chunks.ALIGN) * chunks.ALIGN))
    jobs = chunks.split(stance, values, varies, X, size)
    progress(0.0, f"{runs} stances in {len(jobs)} chunks")
    executor = cluster.Dask(scheduler=arguments["scheduler"]) if arguments.get("scheduler") \
        else cluster.Local(threads=threads)
    rows: list[list[dict] | None] = [None] * len(jobs)
    done = 0
    try:
        for job, results in executor.run(jobs):
            rows[job.index] = results
            done += len(results)
            progress(done / runs, f"chunk {sum(r is not None for r in rows)} of {len(jobs)}: "
                                  f"{done} of {runs} stances")
    finally:
        executor.close()
    flat = [r for chunk in rows for r in chunk]
    names = [v.name for v in varies]
    s = report.Samples(names, X, {m: np.array([float(r[m]) for r in flat]) for m in chunks.METRICS},
                       np.array([r["status"] for r in flat]), [r["message"] for r in flat])
    indices, why = None, None
    if method == "saltelli":
        try:
            indices = report.sensitivity(s, seed)
        except report.IndicesError as exc:
            why = str(exc)
    else:
        why = f"Sobol' indices need the saltelli method, not {method}"
    units = params.units()
    return {"names": names, "units": {n: units.get(n, "-") for n in names}, "log": {v.name: v.log for v in varies},
            "X": {n: _finite(X[:, j]) for j, n in enumerate(names)},
            "metrics": {m: _finite(y) for m, y in s.Y.items()}, "status": [str(x) for x in s.status],
            "counts": s.counts(), "indices": indices, "indices_error": why, "table": report.table(s),
            "runs": runs, "method": method, "seed": seed}


# --- design ---------------------------------------------------------------------------------------

DESIGN_ARGUMENTS = {"vary", "objective", "constraints", "maxiter", "popsize", "seed"}
DESIGN_DEFAULTS = {"objective": "walk", "maxiter": 300, "popsize": 15, "seed": 1}
"""footsim design's defaults."""


def design(arguments: dict, progress: Progress) -> dict:
    """design.py's optimisation of the foot (footsim.studies.design), with its constraints.

    Parameters
    ----------
    arguments : dict
        ``vary``: list of ``NAME[=LO:HI]`` (default the sole's radii and offset, E, K_T,
        K_theta); ``objective``: ``walk``, ``run``, ``impact`` or weights ``"walk=0.5,run=0.5"``
        (default walk); ``constraints``: list of ``[CASE.]NAME=LO:HI|off`` changes to the default
        constraints (footsim.studies.design_goals: theta2, body, foot, on_sole, eq6, peak,
        sole_length); ``maxiter`` (default 300), ``popsize`` (15), ``seed`` (1); and ``params``,
        ``set`` (the design starts from them).
    progress : callable
        ``progress(fraction, message)``, called after each generation (fraction: generations
        over ``maxiter``; 1 at the end, which may come earlier).

    Returns
    -------
    dict
        ``values``: the design, a complete parameter set (the page pins it as a candidate; it
        is what design.toml holds); ``report``: design.json's dict (``before`` and ``after``
        summaries of every case, ``objective``, ``variables``, ``constraints`` with value,
        ``satisfied`` and ``active``, ``active_constraints``, ``feasible``, the cost);
        ``feasible``; ``active_constraints``; ``generations``.

    Raises
    ------
    footsim.errors.InputError
        A bad argument (design variable, bounds, objective, constraint, counts), or a starting
        foot that does not simulate.
    """
    from footsim.studies import design as design_mod
    from footsim.studies import design_goals, design_space

    _unknown(arguments, DESIGN_ARGUMENTS, "design")
    a = {**DESIGN_DEFAULTS, **{k: v for k, v in arguments.items() if v is not None}}
    for name in ("maxiter", "popsize"):
        if int(a[name]) < 1:
            raise InputError(f"${name} {a[name]}: must be at least 1")
    maxiter, popsize, seed = int(a["maxiter"]), int(a["popsize"]), int(a["seed"])
    base = base_values(arguments)
    objective = design_goals.parse_objective(str(a["objective"]))
    space = design_space.parse_vary(list(a.get("vary") or []), base)
    constraints = design_goals.parse_constraints(list(a.get("constraints") or []), objective,
                                                 design_space.sole_length(base))
    before = design_mod.simulate_all(base)
    problem = design_mod.DesignProblem(space, objective, constraints)
    generation = 0

    def step(intermediate_result) -> None:
        nonlocal generation
        generation += 1
        progress(generation / maxiter, f"generation {generation} of at most {maxiter}: best objective "
                                       f"{intermediate_result.fun:.1f} N, {problem.stances} stances")

    progress(0.0, f"{len(space.names)} design variables, {len(problem.cases)} cases")
    outcome = design_mod.optimise(problem, maxiter, popsize, seed, callback=step)
    after = design_mod.simulate_all(outcome.values)
    settings = {"maxiter": maxiter, "popsize": popsize, "seed": seed, "tol": design_mod.TOL}
    rep = design_mod.report(problem, outcome, {"before": base, "after": outcome.values},
                            {"before": before, "after": after}, settings)
    return {"values": dict(outcome.values), "report": rep, "feasible": outcome.feasible,
            "active_constraints": rep["active_constraints"], "generations": outcome.iterations}


# --- identify -------------------------------------------------------------------------------------

def mass_sd(text: str) -> float | None:
    """The identify form's body mass uncertainty: a standard uncertainty [kg] >= 0 (None: empty, the
    fit's default).

    Raises
    ------
    footsim.errors.InputError
        Not a number, not finite or negative.

    Examples
    --------
    >>> mass_sd(" 0.5 "), mass_sd("")
    (0.5, None)
    """
    if not text.strip():
        return None
    try:
        sd = float(text)
    except ValueError:
        raise InputError(f"$mass_sd {text.strip()!r}: not a number (a standard uncertainty in kg)") from None
    if not (math.isfinite(sd) and sd >= 0):
        raise InputError(f"$mass_sd {text.strip()}: give a standard uncertainty >= 0 kg")
    return sd


def uncertain(items: list[str]) -> dict[str, list[float]]:
    """The identify form's fixed parameters known only so far: ``NAME=VALUE:SD`` items (SI units, as
    ``footsim identify --uncertain``) as {name: [value, standard uncertainty]}.

    Raises
    ------
    footsim.errors.InputError
        An item not NAME=VALUE:SD with finite numbers and SD >= 0, or a name given twice.

    Examples
    --------
    >>> uncertain(["m_p=1.2:0.2"])
    {'m_p': [1.2, 0.2]}
    """
    out: dict[str, list[float]] = {}
    for item in items:
        name, _, rest = item.partition("=")
        value, _, sd = rest.partition(":")
        try:
            pair = [float(value), float(sd)]
        except ValueError:
            raise InputError(f"$uncertain {item!r}: give NAME=VALUE:SD (SI units)") from None
        if not name.strip() or not all(math.isfinite(x) for x in pair) or pair[1] < 0:
            raise InputError(f"$uncertain {item!r}: give NAME=VALUE:SD, finite numbers, SD >= 0 (SI units)")
        if name.strip() in out:
            raise InputError(f"$uncertain {name.strip()}: given twice")
        out[name.strip()] = pair
    return out


IDENTIFY_ARGUMENTS = {"recording", "fit", "bounds", "mass", "side", "stance", "time_col", "force_col",
                      "contra_col", "zero", "lowpass", "contra_lowpass", "resample", "end_fraction", "intervals",
                      "com", "leg_angle", "mass_sd", "uncertain"}


def identify(arguments: dict, progress: Progress) -> dict:
    """Identify the foot from an uploaded recording (footsim.fitting.from_files, as footsim.identify).

    Parameters
    ----------
    arguments : dict
        ``recording``: the uploaded file's path (CSV, .mot/.sto, C3D); ``fit``: the names to fit
        (list, default E, K_T, K_theta, zeta); ``bounds``: {name: [lower, upper]} (SI) in place of
        the default search ranges; ``mass`` [kg], ``side``, ``stance`` (1-based or "all", the
        default), ``time_col``, ``force_col``, ``contra_col``, ``zero``, ``lowpass``,
        ``contra_lowpass``, ``resample``, ``end_fraction``, ``intervals``, ``com``, ``leg_angle``
        as :func:`footsim.identify` takes them; ``mass_sd`` [kg] the body mass's standard
        uncertainty (the mass is fitted with it as a prior) and ``uncertain`` {name: [value,
        standard uncertainty]} the fixed parameters known only so far, whose refits widen the
        intervals (:mod:`footsim.fitting.fixed_inputs`);
        and ``params``, ``set`` (the fixed parameters and the starts).
    progress : callable
        ``progress(fraction, message)``, after reading the recording and after the fit.

    Returns
    -------
    dict
        ``values`` {name: fitted value, SI}; ``units`` {name: unit}; ``intervals`` {name: [lower,
        upper] (95 %) or None where the data do not determine it}; ``r2``; ``candidate``: the
        starting parameter set with the fitted values ("use these values"); ``fit``: per stance
        {``recording``, ``stance``, ``time_s`` (since its heel strike), ``measured_N``,
        ``simulated_N``, ``model_time_s``, ``model_N`` (the dense model curve)}; ``warnings``;
        ``report``: identified.json's dict.

    Raises
    ------
    footsim.errors.InputError
        A missing or malformed recording, a bad option or name, too few samples, no usable stance.
    """
    from footsim.fitting import from_files
    from footsim.recordings.options import RecordingOptions

    _unknown(arguments, IDENTIFY_ARGUMENTS, "identify")
    if not arguments.get("recording"):
        raise InputError("$recording: upload a recording to identify the foot from")
    path = str(arguments["recording"])
    base = base_values(arguments)
    fit = arguments.get("fit") or list(from_files.coordinates.FIT_DEFAULT)
    names = [n.strip() for n in fit.split(",")] if isinstance(fit, str) else [str(n) for n in fit]
    bounds = {k: (float(lo), float(hi)) for k, (lo, hi) in (arguments.get("bounds") or {}).items()}
    options = RecordingOptions(
        stance=arguments.get("stance"), mass=arguments.get("mass"), side=arguments.get("side"),
        time_col=arguments.get("time_col"), force_col=arguments.get("force_col"),
        contra_col=arguments.get("contra_col"),
        zero=None if arguments.get("zero", True) is True else arguments.get("zero"),
        lowpass=arguments.get("lowpass"), contra_lowpass=arguments.get("contra_lowpass"),
        resample=arguments.get("resample"), mass_sd=arguments.get("mass_sd")).checked()
    uncertain = {str(k): (float(v), float(sd)) for k, (v, sd) in (arguments.get("uncertain") or {}).items()}
    progress(0.0, f"reading {Path(path).name}")
    job = from_files.prepare({path: options}, base, names, bounds or None, arguments.get("end_fraction"),
                             arguments.get("intervals") or "auto", arguments.get("com") or 0,
                             arguments.get("leg_angle") or "fit", uncertain or None)
    progress(0.1, f"fitting {', '.join(names)} to {len(job.stances)} stance{'s' * (len(job.stances) != 1)}")
    done = from_files.fit(job)
    progress(0.95, "fitted; assembling the result")
    res = done.result
    curves = []
    for k, (s, sl) in enumerate(zip(res.stances, res.slices())):
        t_dense, f_dense = res.dense[k]
        curves.append({"recording": s.source, "stance": s.number, "time_s": _finite(s.tau),
                       "measured_N": _finite(res.measured[sl]), "simulated_N": _finite(res.simulated[sl]),
                       "model_time_s": _finite(np.asarray(t_dense) - s.heel_strike_s), "model_N": _finite(f_dense)})
    values = done.values
    return {"values": values, "units": dict(zip(res.names, res.units)),
            "intervals": {n: list(ci) if ci else None for n, ci in done.intervals.items()},
            "r2": float(done.r2), "candidate": {**base, **{n: v for n, v in values.items() if n in base}},
            "fit": curves, "warnings": list(res.warnings), "report": done.to_dict()}


KINDS: dict[str, Callable[[dict, Progress], dict]] = {"identify": identify, "survey": survey, "design": design}
"""The studies by the kind a job names."""
