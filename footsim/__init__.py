"""footsim: the stance of a transtibial prosthetic foot, simulated by the compiled model, and the
foot identified from force-plate recordings.

    import footsim
    r = footsim.simulate("walk", K_T=4e5)        # a case, an inputs CSV, a recording or an Inputs table
    r["contact_force_N"], r.time, r.summary      # channels (SI), time [s], summary.json's numbers
    report = footsim.identify("trial.mot", mass=72.6, fit=["E", "K_T"])   # identified.json's dict
    values = footsim.load_params("my_foot.toml", zeta=0.3)

``import footsim`` loads nothing else: each function imports what it needs when called (the
pieces are footsim.model.simulation, footsim.recordings.stance_file, footsim.fitting.from_files, ...).
"""
from __future__ import annotations

import numbers
import warnings
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from footsim.model.prescribed import Inputs
    from footsim.model.simulation import Result

__all__ = ["simulate", "identify", "load_params"]


def load_params(path: str | Path | None = None, **overrides: Any) -> dict[str, float]:
    """A preset's parameters (default: the embedded paper.toml) with ``NAME=VALUE`` overrides,
    checked like ``--set`` (SI units; choices such as ``law="flores"`` by name)."""
    from footsim.model import params
    return params.load(Path(path) if path else None, _as_set(overrides))


def simulate(source: str | Path | Inputs, params: str | Path | dict | None = None, *, stance: int | None = None,
             mass: float | None = None, side: str | None = None, time_col: str | None = None,
             force_col: str | None = None, contra_col: str | None = None, **overrides: Any) -> Result:
    """Simulate one stance and return its :class:`~footsim.model.simulation.Result`.

    ``source``: a case (``"walk"``, ``"impact"``, ``"run"``), the path of an inputs table or of a
    force-plate recording (``stance``, ``mass``, ``side`` and the columns as in simulate.py
    --inputs), or an :class:`~footsim.model.prescribed.Inputs` table (w [-], theta1 [rad]; its span is the
    stance). ``params``: a preset's path or a complete parameter dict (:func:`load_params`);
    ``overrides``: parameters by name, checked like ``--set``. What simulate.py would warn about is
    a UserWarning. Bad input raises footsim.errors.InputError.
    """
    from footsim.errors import InputError
    from footsim.model import simulation
    from footsim.model.prescribed import Inputs
    from footsim.recordings import stance_file
    from footsim.recordings.options import RecordingOptions
    values = _values(params, overrides)
    options = RecordingOptions(stance, mass, side, time_col, force_col, contra_col).checked()
    if isinstance(source, Inputs) or (isinstance(source, str) and source in simulation.CASES):
        options.refuse_without_recording(f"{source!r}" if isinstance(source, str) else "an Inputs table")
        if isinstance(source, str):
            return _warned(simulation.simulate(source, values), ())
        st = stance_file.from_inputs(source, values)
    elif Path(source).is_file():
        st = stance_file.load(source, values, options)
    else:
        raise InputError(f"{source}: neither a case ({', '.join(simulation.CASES)}) nor a file")
    return _warned(simulation.simulate_stance(st.name, st.values, st.inputs), st.notes)


def identify(recordings: str | Path | list, params: str | Path | dict | None = None, *,
             fit: str | list[str] | None = None, mass: Any = None, side: Any = None,
             stance: Any = "all", time_col: Any = None, force_col: Any = None, contra_col: Any = None,
             bounds: dict[str, tuple[float, float]] | None = None, end_fraction: float | None = None,
             intervals: str = "auto", com: int = 0, out: str | Path | None = None) -> dict:
    """Fit ``fit`` (names, or "E,K_T"; default E, K_T, K_theta, zeta) to one recording or several (fitted jointly) and return
    the dict identified.json holds; with ``out`` also write identified.json, fit.csv and fit.png
    there. The per-recording options (``mass`` [kg], ``side``, ``stance``, the columns) take one
    value for all recordings or a dict {path: value}; ``bounds`` replaces search ranges
    ({name: (lo, hi)}, SI); ``com`` K > 0 fits the centre-of-mass extension (K harmonics of the
    body's vertical acceleration per stance, footsim.fitting.com; 0, the paper's model, by default). As
    runners/identify.py, which shares the implementation (footsim.fitting.from_files)."""
    from footsim.fitting import from_files
    paths = [str(recordings)] if isinstance(recordings, (str, Path)) else [str(r) for r in recordings]
    per = {"mass": mass, "side": side, "stance": stance, "time_col": time_col, "force_col": force_col,
           "contra_col": contra_col}
    from footsim.recordings.options import RecordingOptions
    files = {f: RecordingOptions(**{k: _for_file(v, f, None) for k, v in per.items()}).checked() for f in paths}
    fit = from_files.coordinates.FIT_DEFAULT if fit is None else fit
    names = [n.strip() for n in fit.split(",")] if isinstance(fit, str) else list(fit)
    job = from_files.prepare(files, params, names, bounds, end_fraction, intervals, com)
    done = from_files.fit(job)
    if out is not None:
        from_files.write(Path(out), done)
    return done.report


def _for_file(value: Any, path: str, default: Any) -> Any:
    """One recording's value of a per-recording option: from a dict by path or file name (else
    ``default``), or the value itself."""
    if not isinstance(value, dict):
        return value
    return value.get(path, value.get(Path(path).name, default))


def _values(params: str | Path | dict | None, overrides: dict[str, Any]) -> dict[str, float]:
    from footsim.model import params as params_mod
    if isinstance(params, dict):
        return params_mod.apply(params, _as_set(overrides), "params (a dict)")
    return params_mod.load(Path(params) if params else None, _as_set(overrides))


def _as_set(overrides: dict[str, Any]) -> list[str]:
    """Keyword overrides as ``--set`` items (numbers in full precision, names as given)."""
    return [f"{name}={repr(float(v)) if isinstance(v, numbers.Real) and not isinstance(v, bool) else v}"
            for name, v in overrides.items()]


def _warned(result: Result, notes: tuple[str, ...]) -> Result:
    from footsim.model.simulation import warnings as result_warnings
    for line in (*notes, *result_warnings(result)):
        warnings.warn(f"{result.case}: {line}", stacklevel=3)
    return result
