"""Many recordings identified one by one (not jointly), in parallel: population.csv and population.png.

    rows = population.identify_each(["s01.csv", "s02.mot"], "out/pop", fit=["E", "zeta"])  # processes
    rows = population.identify_each(paths, "out/pop", workers=2)            # a Dask LocalCluster
    rows = population.identify_each(paths, "out/pop", scheduler="tcp://10.0.0.5:8786")
    rows = population.identify_each(paths, "out/pop", resume=True)          # after an interruption

Each recording is fitted on its own (:func:`fit_file`: footsim.fitting.from_files prepare and fit,
its stances jointly), in worker processes (default one per core) or on the survey's Dask cluster
(footsim.studies.survey.cluster). Each result is written to ``OUT/fits/NNNNN.json`` atomically as
it arrives, so an interrupted run resumes (``resume``) without refitting what is done; OUT/population.json
holds what decides the rows (the recordings, their options, the fit's arguments, the model library),
and a resume with anything else is refused naming what changed. A recording that fails is a row
with its one-line error (status ``failed``), never an exception. population.csv has one row per
recording and stance, SI units with the unit in each column's name (``_1``: dimensionless);
population.png each fitted parameter's estimates with their 95 % intervals over the recordings.
"""
from __future__ import annotations

import csv
import dataclasses
import hashlib
import inspect
import io
import json
import math
import os
import re
import signal
import sys
import warnings
from collections.abc import Callable, Iterable, Iterator, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from footsim.errors import InputError
from footsim.recordings.options import RecordingOptions
from footsim.studies.survey.store import write_atomically

if TYPE_CHECKING:
    from footsim.studies.survey.cluster import Dask

META = "population.json"
TABLE = "population.csv"
FIGURE = "population.png"
FITS = "fits"


# --- one recording ----------------------------------------------------------------------------


def fit_file(path: str, options: RecordingOptions, fit: Mapping[str, Any]) -> dict:
    """Identify one recording on its own: the JSON-ready result of ``fits/NNNNN.json``.

    Parameters
    ----------
    path : str
        The recording (CSV, OpenSim .mot/.sto, C3D).
    options : RecordingOptions
        How to read it (stance, mass, side, columns, ...).
    fit : mapping
        Keyword arguments of :func:`footsim.fitting.from_files.prepare` (``params``, ``fit``,
        ``bounds``, ``end_fraction``, ``intervals``, ``com``, ...).

    Returns
    -------
    dict
        ``status`` "ok" with ``parameters`` (value, 95 % interval and unit of each), ``stances`` (fit
        quality and body mass of each), ``warnings``; or ``status`` "failed" with ``error``, the
        one-line message (an InputError's with its ``$name`` arguments), and ``error_kind``.
    """
    from footsim.fitting import from_files
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            job = from_files.prepare({path: options}, **fit)
            done = from_files.fit(job)
        except Exception as exc:  # a recording that fails is a row, whatever the reason
            return _failed(path, exc)
    report = done.to_dict()
    params = {name: {"value": value, "unit": unit, "ci95": list(done.intervals[name] or ()) or None}
              for (name, value), unit in zip(done.values.items(), done.result.units)}
    stances = [{"stance": s["number"], "r_squared": s["r_squared"], "rmse_N": s["rmse_N"],
                "samples": s["samples"], "body_mass_kg": s["body_mass_kg"]} for s in report["stances_used"]]
    mass = report["fixed_inputs"]["inputs"].get("body_mass", {})
    return {"file": path, "status": "ok", "parameters": params, "stances": stances,
            "body_mass_source": report["recordings"][0]["body_mass_source"],
            "body_mass_fitted_kg": mass.get("estimate", mass.get("value")),
            "converged": bool(report["converged"]),
            "warnings": [*report["warnings"], *(str(w.message) for w in caught)]}


def _failed(path: str, exc: Exception) -> dict:
    if isinstance(exc, InputError):
        message, kind = exc.template, "InputError"
    else:
        first = str(exc).splitlines()[0] if str(exc) else ""
        message, kind = f"{type(exc).__name__}: {first}".rstrip(": "), type(exc).__name__
    return {"file": path, "status": "failed", "error": message, "error_kind": kind}


# --- the run ------------------------------------------------------------------------------------


def identify_each(recordings: Iterable[str | Path], out: str | Path,
                  options: RecordingOptions | Mapping[str, RecordingOptions] | None = None, *,
                  processes: int | None = None, workers: int | None = None, scheduler: str | None = None,
                  resume: bool = False, progress: bool = True, flags: Mapping[str, str] | None = None,
                  **fit: Any) -> list[dict]:
    """Identify each recording on its own, in parallel, into ``out``/population.csv and population.png.

    Parameters
    ----------
    recordings : iterable of str or Path
        The recordings, each fitted alone (its own stances jointly).
    out : str or Path
        The output folder: population.json, fits/ (one JSON per recording, written as it
        finishes), population.csv, population.png.
    options : RecordingOptions or mapping of str to RecordingOptions, optional
        How to read the recordings: one for all, or one per recording (keyed as in
        ``recordings``); default RecordingOptions() (every stance, the mass from the file or
        estimated).
    processes : int, optional
        Worker processes on this machine (default: one per core; 1 fits here, one after the other).
    workers : int, optional
        Fit on a Dask LocalCluster of this many processes instead.
    scheduler : str, optional
        Fit on the Dask cluster of this scheduler (``tcp://HOST:PORT``) instead.
    resume : bool
        Continue an interrupted run in ``out``: only the recordings without a result are fitted.
    progress : bool
        A progress bar on stderr (tqdm).
    flags : mapping of str to str, optional
        The command line's flags: failed recordings' messages name them instead of the arguments
        (footsim.errors.InputError.render).
    **fit
        Keyword arguments of :func:`footsim.fitting.from_files.prepare` (``params``, ``fit``,
        ``bounds``, ``end_fraction``, ``intervals``, ``com``), the same for every recording.

    Returns
    -------
    list of dict
        population.csv's rows (column name to cell text), one per recording and stance, failed
        recordings one row each.

    Raises
    ------
    footsim.errors.InputError
        Bad arguments, a folder that holds another run (or none, with ``resume``), a resume with
        other recordings, options or fit arguments than the interrupted run's; raised before any fit.
    KeyboardInterrupt
        Interrupted: the results written so far stay in ``out``/fits (continue with ``resume``).

    Examples
    --------
    >>> rows = identify_each(["s01.csv", "s02.csv"], "out/pop", fit=["E", "zeta"], processes=2)  # doctest: +SKIP
    >>> rows[0]["E_Pa"], rows[0]["E_lo_Pa"], rows[0]["status"]                                   # doctest: +SKIP
    ('2299717.6', '2111866.3', 'ok')
    """
    paths = [str(p) for p in recordings]
    opts = per_recording(paths, options)
    if isinstance(fit.get("fit"), str):
        fit["fit"] = [n.strip() for n in fit["fit"].split(",") if n.strip()]
    _check_arguments(fit, processes, workers, scheduler)
    out = Path(out)
    info = meta(paths, opts, fit)
    _check_folder(out, info, resume)
    done = _done(out, len(paths)) if resume else set()
    todo = [k for k in range(len(paths)) if k not in done]
    from footsim.studies.survey.cluster import Dask
    cluster = Dask(workers, scheduler) if todo and (workers or scheduler) else None   # reached, or InputError
    try:
        if not resume:
            out.mkdir(parents=True, exist_ok=True)
            write_atomically(out / META, json.dumps(info, indent=2) + "\n")
        if todo:
            _run(out, [(k, paths[k], opts[paths[k]], dict(fit)) for k in todo], len(paths),
                 _on_dask(cluster) if cluster else _in_processes(processes or os.cpu_count() or 1), progress)
    finally:
        if cluster:
            cluster.close()
    return assemble(out, flags)


def per_recording(paths: list[str], options: RecordingOptions | Mapping[str, RecordingOptions] | None
                  ) -> dict[str, RecordingOptions]:
    """Each recording's checked options; an InputError for a recording given twice or options of none."""
    if not paths:
        raise InputError("$recordings: give at least one recording")
    if len(set(paths)) != len(paths):
        raise InputError(f"$recordings: {next(p for p in paths if paths.count(p) > 1)} is given twice")
    if options is None or isinstance(options, RecordingOptions):
        return {p: (options or RecordingOptions()).checked() for p in paths}
    unknown = [k for k in options if k not in paths]
    if unknown:
        raise InputError(f"$options {unknown[0]}: not one of $recordings")
    return {p: options.get(p, RecordingOptions()).checked() for p in paths}


def _check_arguments(fit: Mapping[str, Any], processes: int | None, workers: int | None,
                     scheduler: str | None) -> None:
    from footsim.fitting import from_files
    accepted = [n for n in inspect.signature(from_files.prepare).parameters if n != "files"]
    for name in fit:
        if name not in accepted:
            raise InputError(f"${name}: not an argument of the fit ({', '.join(accepted)})")
    for name, value in (("processes", processes), ("workers", workers)):
        if value is not None and (not isinstance(value, int) or value < 1):
            raise InputError(f"${name} {value}: give at least 1")
    given = [n for n, v in (("processes", processes), ("workers", workers), ("scheduler", scheduler)) if v]
    if len(given) > 1:
        raise InputError(f"{', '.join('$' + n for n in given)}: give one of them (where the fits run)")
    _check_fit(fit)


def _check_fit(fit: Mapping[str, Any]) -> None:
    """The fitted names, their search ranges, the intervals and the CoM harmonics, checked before any
    fit (else every recording would fail alike)."""
    from footsim.fitting import com, coordinates
    from footsim.model import params as params_mod
    given = fit.get("params")
    values = (params_mod.apply(given, source="params (a dict)") if isinstance(given, dict)
              else params_mod.load(Path(given) if given else None))
    bounds = fit.get("bounds") or {}
    items = [f"{n}={lo!r}:{hi!r}" for n, (lo, hi) in bounds.items()]
    ranges = coordinates.with_overrides(coordinates.parse_bounds(items))
    coordinates.coordinates(list(fit.get("fit", coordinates.FIT_DEFAULT)),
                            dict(values, v_impact=values.get("v_impact", values["v0"])), ranges)
    com.check_harmonics(fit.get("com", 0))
    if fit.get("intervals", "auto") not in ("auto", "profile", "wald"):
        raise InputError(f"$intervals {fit['intervals']!r}: choose auto, profile or wald")


def meta(paths: list[str], options: Mapping[str, RecordingOptions], fit: Mapping[str, Any]) -> dict:
    """population.json: what decides the rows (a resume must match all of it)."""
    from footsim.studies.survey.cluster import library_name
    fit = dict(fit)
    if isinstance(fit.get("params"), (str, Path)):
        fit["params_sha256"] = hashlib.sha256(Path(fit["params"]).read_bytes()).hexdigest() \
            if Path(fit["params"]).is_file() else None
    return json.loads(json.dumps({
        "recordings": paths,
        "options": {p: dataclasses.asdict(o) for p, o in options.items()},
        "fit": {k: list(v) if isinstance(v, tuple) else v for k, v in fit.items()},
        "library": library_name(),
    }, default=str))


def _check_folder(out: Path, info: dict, resume: bool) -> None:
    """A new run needs a folder without a population run (nor results); a resume the same run's folder."""
    if out.exists() and not out.is_dir():
        raise InputError(f"$out {out}: exists and is not a folder")
    stored = out / META
    if not resume:
        if stored.exists() or (out / FITS).exists():
            raise InputError(f"$out {out}: holds a run of identify_each already; continue it with $resume "
                             "or choose another $out")
        return
    if not stored.exists():
        raise InputError(f"$resume: {out} holds no run of identify_each ({META} is missing)")
    try:
        old = json.loads(stored.read_text())
    except (OSError, ValueError) as exc:
        raise InputError(f"$resume: {stored} cannot be read ({exc})") from None
    changed = _changed(old, info)
    if changed:
        raise InputError(f"$resume: {changed} ({stored}); give the interrupted run's arguments")


def _changed(old: dict, new: dict) -> str | None:
    """What differs between the interrupted run's population.json and this run's, in words."""
    if old.get("recordings") != new["recordings"]:
        added = [p for p in new["recordings"] if p not in old.get("recordings", [])]
        gone = [p for p in old.get("recordings", []) if p not in new["recordings"]]
        what = (f"{added[0]} is not one of them" if added else f"{gone[0]} is missing" if gone
                else "they are in another order")
        return f"the recordings differ from the interrupted run's: {what}"
    for path in new["recordings"]:
        a, b = old.get("options", {}).get(path, {}), new["options"][path]
        for name in sorted(set(a) | set(b)):
            if a.get(name) != b.get(name):
                return f"${name} of {path} is {b.get(name)!r}, the interrupted run's {a.get(name)!r}"
    a, b = old.get("fit", {}), new["fit"]
    for name in sorted(set(a) | set(b)):
        if a.get(name) != b.get(name):
            shown = "params (the file's content)" if name == "params_sha256" else name
            return f"${shown} is {b.get(name)!r}, the interrupted run's {a.get(name)!r}"
    if old.get("library") != new["library"]:
        return f"the model library is {new['library']}, the interrupted run's {old.get('library')}"
    return None


def _result_path(out: Path, index: int) -> Path:
    return out / FITS / f"{index:05d}.json"


def _done(out: Path, count: int) -> set[int]:
    """The recordings whose result is in ``out``/fits."""
    folder = out / FITS
    if not folder.is_dir():
        return set()
    return {int(p.stem) for p in folder.glob("[0-9]*.json") if int(p.stem) < count}


def _run(out: Path, tasks: list[tuple], total: int, where: Callable[[list[tuple]], Iterator[tuple[int, dict]]],
         progress: bool) -> None:
    """Run the tasks (index, path, options, fit arguments) ``where`` says, each result written as it arrives."""
    from tqdm import tqdm
    (out / FITS).mkdir(parents=True, exist_ok=True)
    results = where(tasks)
    try:
        with tqdm(total=total, initial=total - len(tasks), unit="file", file=sys.stderr, disable=not progress,
                  dynamic_ncols=True) as bar:
            for index, result in results:
                write_atomically(_result_path(out, index), json.dumps(result, indent=1, allow_nan=False) + "\n")
                bar.update(1)
    finally:
        results.close()   # stops the workers at once when interrupted


def _task(task: tuple[int, str, RecordingOptions, dict]) -> tuple[int, dict]:
    index, path, options, fit = task
    from footsim.fitting.results import json_safe
    return index, json_safe(fit_file(path, options, fit))


def _quiet_interrupts() -> None:
    """Worker processes leave Ctrl-C to the parent (which stops them)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _in_processes(processes: int) -> Callable[[list[tuple]], Iterator[tuple[int, dict]]]:
    """Run tasks here (one process) or in a pool of ``processes``, each result as it finishes."""
    def run(tasks: list[tuple]) -> Iterator[tuple[int, dict]]:
        if processes == 1 or len(tasks) == 1:
            yield from map(_task, tasks)
            return
        import multiprocessing
        pool = multiprocessing.get_context("spawn").Pool(min(processes, len(tasks)), initializer=_quiet_interrupts)
        try:
            yield from pool.imap_unordered(_task, tasks)
            pool.close()
        finally:
            pool.terminate()
            pool.join()
    return run


def _on_dask(cluster: Dask) -> Callable[[list[tuple]], Iterator[tuple[int, dict]]]:
    """Run tasks on the survey's Dask cluster (footsim.studies.survey.cluster), each result as it finishes."""
    def run(tasks: list[tuple]) -> Iterator[tuple[int, dict]]:
        from distributed import as_completed
        futures = [cluster.client.submit(_task, t, pure=False) for t in tasks]
        try:
            for future in as_completed(futures):
                yield future.result()
        finally:
            cluster.client.cancel(futures)
    return run


# --- population.csv and population.png ------------------------------------------------------------


def unit_slug(unit: str) -> str:
    """A unit as a column name's suffix: ``N/m`` -> ``N_per_m``, ``N m/rad`` -> ``Nm_per_rad``, ``-`` -> ``1``."""
    if unit in ("-", "", "1"):
        return "1"
    return re.sub(r"[^A-Za-z0-9_]", "", unit.replace("/", "_per_").replace(" ", ""))


def columns(names: list[str], units: list[str]) -> list[str]:
    """population.csv's header for the fitted ``names`` and their ``units``."""
    cells = [c for name, unit in zip(names, units) for c in _parameter_columns(name, unit)]
    return ["file", "stance", "status", *cells, "r_squared_1", "rmse_N", "samples", "body_mass_kg",
            "body_mass_fitted_kg", "body_mass_source", "converged", "warnings", "message"]


def _fitted(info: dict) -> tuple[list[str], list[str]]:
    """The fitted names and their units."""
    from footsim.fitting import coordinates
    from footsim.model.params import units
    fit = info["fit"].get("fit", coordinates.FIT_DEFAULT)
    names = [n.strip() for n in fit.split(",")] if isinstance(fit, str) else list(fit)
    table = units()
    return names, [table.get(n, "-") for n in names]


def _cell(value: Any) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    return repr(value) if isinstance(value, float) else str(value)


def rows(result: dict, names: list[str], flags: Mapping[str, str] | None = None) -> list[dict]:
    """One recording's rows of population.csv (one per stance; one for a failed recording).
    ``flags`` renders an InputError's arguments as the command line's flags (footsim.errors)."""
    if result["status"] != "ok":
        error = result["error"]
        if result.get("error_kind") == "InputError":
            error = InputError(error).render(flags) if flags is not None else str(InputError(error))
        return [{"file": result["file"], "status": "failed", "message": error}]
    out = []
    for s in result["stances"]:
        row = {"file": result["file"], "stance": s["stance"], "status": "ok"}
        for name in names:
            p = result["parameters"][name]
            ci = p["ci95"] or (None, None)
            row.update(zip(_parameter_columns(name, p["unit"]), (p["value"], *ci)))
        row.update({"r_squared_1": s["r_squared"], "rmse_N": s["rmse_N"], "samples": s["samples"],
                    "body_mass_kg": s["body_mass_kg"],
                    "body_mass_fitted_kg": result.get("body_mass_fitted_kg", s["body_mass_kg"]),
                    "body_mass_source": result["body_mass_source"],
                    "converged": result["converged"], "warnings": " | ".join(result["warnings"])})
        out.append(row)
    return out


def _parameter_columns(name: str, unit: str) -> list[str]:
    slug = unit_slug(unit)
    return [f"{name}_{slug}", f"{name}_lo_{slug}", f"{name}_hi_{slug}"]


def read_results(out: Path) -> tuple[dict, list[dict]]:
    """population.json and every recording's result, in the order of the recordings (all must be done)."""
    info = json.loads((Path(out) / META).read_text())
    results = []
    for k, path in enumerate(info["recordings"]):
        file = _result_path(Path(out), k)
        if not file.exists():
            raise InputError(f"$out {out}: {path} has no result yet ({file} is missing); continue with $resume")
        results.append(json.loads(file.read_text()))
    return info, results


def assemble(out: str | Path, flags: Mapping[str, str] | None = None) -> list[dict]:
    """population.csv and population.png from ``out``/fits; returns the rows (column to cell text).
    ``flags`` renders the failed recordings' messages with the command line's flags."""
    out = Path(out)
    info, results = read_results(out)
    names, units = _fitted(info)
    header = columns(names, units)
    table = [{k: _cell(row.get(k)) for k in header} for r in results for row in rows(r, names, flags)]
    buf = io.StringIO()
    writer = csv.DictWriter(buf, header, lineterminator="\n")
    writer.writeheader()
    writer.writerows(table)
    write_atomically(out / TABLE, buf.getvalue())
    plot(out / FIGURE, results, names, units)
    return table


def plot(path: Path, results: list[dict], names: list[str], units: list[str]) -> None:
    """Each parameter's estimates over the recordings, sorted, with their 95 % intervals: a panel each."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.ticker import MaxNLocator

    from footsim.fitting import coordinates
    ok = [r for r in results if r["status"] == "ok"]
    fig = Figure(figsize=(7.5, 2.6 * len(names) + 0.8))
    FigureCanvasAgg(fig)
    axes = fig.subplots(len(names), 1, squeeze=False)[:, 0]
    for ax, name, unit in zip(axes, names, units):
        found = sorted(((r["parameters"][name]["value"], r["parameters"][name]["ci95"]) for r in ok),
                       key=lambda p: p[0])
        x = list(range(1, len(found) + 1))
        for k, (value, ci) in zip(x, found):
            if ci:
                ax.plot([k, k], ci, "-", color="C0", lw=1.2)
        ax.plot(x, [v for v, _ in found], "o", color="C0", ms=4, label="estimate, 95 % interval")
        if found:
            middle = sorted(v for v, _ in found)[len(found) // 2]
            ax.axhline(middle, color="0.4", lw=0.8, ls="--",
                       label=f"median {middle:.4g}" + (f" {unit}" if unit != "-" else ""))
            ax.legend(loc="upper left", fontsize=8)
        if coordinates.BOUNDS.get(name, (0, 0, False))[2]:
            ax.set_yscale("log")
        ax.set_ylabel(f"{name} [{unit}]")
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.set_xlabel("recording, sorted by the estimate [-]")
    failed = len(results) - len(ok)
    fig.suptitle(f"{len(ok)} recording{'s' * (len(ok) != 1)} identified one by one"
                 + (f", {failed} failed" if failed else ""), fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
