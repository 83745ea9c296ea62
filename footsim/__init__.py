"""footsim: the stance of a transtibial prosthetic foot, simulated by the compiled model, and the
foot identified from force-plate recordings.

    import footsim
    r = footsim.simulate("walk", K_T=4e5)        # a case, an inputs CSV, a recording or an Inputs table
    r["contact_force_N"], r.time, r.summary      # channels (SI), time [s], summary.json's numbers
    ident = footsim.identify("trial.mot", mass=72.6, fit=["E", "K_T"])    # an Identification
    ident.values, ident.intervals, ident.r2, ident.to_dict()   # SI values, 95 % intervals, identified.json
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
    from footsim.fitting.from_files import Identification
    from footsim.model.prescribed import Inputs
    from footsim.model.simulation import Result

__all__ = ["simulate", "identify", "identify_each", "load_params"]


def load_params(path: str | Path | None = None, **overrides: Any) -> dict[str, float]:
    """A preset's parameters with overrides by name.

    Parameters
    ----------
    path : str or Path, optional
        A preset TOML file; default the embedded paper.toml (the paper's foot).
    **overrides
        Parameters by name, SI units; choices such as ``law="flores"`` by name. Checked like the
        preset's own values (range, type, known name).

    Returns
    -------
    dict of str to float
        Every parameter of the model, SI units (a choice as its index).

    Raises
    ------
    footsim.errors.InputError
        A missing or malformed preset, an unknown name, a value outside its range.

    Examples
    --------
    >>> values = footsim.load_params(zeta=0.3, law="flores")
    >>> values["zeta"]
    0.3
    """
    from footsim.model import params
    return params.load(Path(path) if path else None, _as_set(overrides))


def simulate(source: str | Path | Inputs, params: str | Path | dict | None = None, *, stance: int | None = None,
             mass: float | None = None, side: str | None = None, time_col: str | None = None,
             force_col: str | None = None, contra_col: str | None = None, zero: bool = True,
             lowpass: float | None = None, contra_lowpass: float | None = None,
             resample: float | None = None, leg_angle_col: str | None = None,
             leg_angle_unit: str | None = None, shank_markers: str | None = None,
             **overrides: Any) -> Result:
    """Simulate one stance of the foot.

    Parameters
    ----------
    source : str, Path or Inputs
        A case (``"walk"``, ``"impact"``, ``"run"``), the path of an inputs table (a CSV of
        ``time_s``, ``weight_share`` or ``effective_mass_kg``, optionally ``theta1_deg``) or of a
        force-plate recording (CSV, OpenSim .mot/.sto, C3D), or an
        :class:`~footsim.model.prescribed.Inputs` table (its span is the stance).
    params : str, Path or dict, optional
        A preset's path or a complete parameter dict (:func:`load_params`); default the paper's.
    stance : int, optional
        Of a recording: the stance to simulate (1-based; needed when it holds several).
    mass : float, optional
        Of a recording: the body mass [kg]; default estimated from whole strides.
    side : {"left", "right"}, optional
        Of a recording: the prosthetic side (default right, the first plate).
    time_col, force_col, contra_col : str, optional
        Of a recording: the time, vertical force and other side's force columns (name or 0-based
        index; C3D: platform number).
    zero, lowpass, contra_lowpass, resample : optional
        Of a recording, what is done to it before its stance is detected
        (:mod:`footsim.recordings.conditioning`): subtract each plate's zero offset (default True);
        the cut-off [Hz] of a zero-lag 4th-order Butterworth low-pass of the fitted force (default
        None: none) and of the other plate's force (default None: none); resample a time
        column with gaps or varying steps onto this rate [Hz] (default None: refuse it).
    leg_angle_col, leg_angle_unit, shank_markers : str, optional
        Of a recording: the leg angle theta1 from a column (CSV / OpenSim; its unit "deg" or
        "rad", default by the column's name) or from a C3D file's shank markers ``"KNEE,ANKLE"``;
        default the preset's linear theta1.
    **overrides
        Parameters by name (SI units), checked as in :func:`load_params`.

    Returns
    -------
    Result
        The simulated stance (:class:`~footsim.model.simulation.Result`): its channels, time and
        summary.

    Raises
    ------
    footsim.errors.InputError
        Bad input: an unknown case or missing file, a malformed table or recording, a bad
        parameter, a recording option without a recording.
    footsim.errors.DivergenceError
        The integration left the physical range.

    Warns
    -----
    UserWarning
        What the command line would warn about (e.g. a stance's completed effective mass).

    Examples
    --------
    >>> r = footsim.simulate("walk", K_T=4e5)
    >>> r["contact_force_N"].max() > 0, r.time[-1]                    # doctest: +SKIP
    (True, 0.75)
    >>> footsim.simulate("trial.mot", stance=2, mass=72.6)           # doctest: +SKIP
    """
    from footsim.errors import InputError
    from footsim.model import simulation
    from footsim.model.prescribed import Inputs
    from footsim.recordings import stance_file
    from footsim.recordings.options import RecordingOptions
    values = _values(params, overrides)
    options = RecordingOptions(stance, mass, side, time_col, force_col, contra_col,
                               leg_angle_col=leg_angle_col, leg_angle_unit=leg_angle_unit,
                               shank_markers=shank_markers,
                               **_conditioning(zero, lowpass, contra_lowpass, resample)).checked()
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
             zero: Any = True, lowpass: Any = None, contra_lowpass: Any = None, resample: Any = None,
             bounds: dict[str, tuple[float, float]] | None = None, end_fraction: float | None = None,
             intervals: str = "auto", com: int = 0, leg_angle_col: Any = None, leg_angle_unit: Any = None,
             shank_markers: Any = None, leg_angle: str = "fit", uncertain: dict[str, tuple[float, float]] | None = None,
             out: str | Path | None = None) -> Identification:
    """Identify the foot's parameters from force-plate recordings.

    Fits the simulated contact force to the measured vertical ground reaction force of every
    stance of the recordings (fitted jointly: shared parameters, each stance with its own
    heel-strike shift, duration change and touchdown velocity), as the identify command does
    (both run footsim.fitting.from_files; docs/identification.md).

    Parameters
    ----------
    recordings : str, Path or list of them
        One recording or several of one foot (CSV, OpenSim .mot/.sto, C3D).
    params : str, Path or dict, optional
        A preset's path or a complete parameter dict (:func:`load_params`): the fixed parameters
        and the fitted ones' starts; default the paper's.
    fit : str or list of str, optional
        The parameters to fit: names, or one string ``"E,K_T"``; default E, K_T, K_theta, zeta.
    mass, side, stance, time_col, force_col, contra_col : optional
        Per recording, one value for all or a dict {path or file name: value}: body mass [kg]
        (default estimated from whole strides; ``(kg, standard uncertainty kg)`` states its
        uncertainty, default 1 % of a given mass, 2 % of an estimated one; the mass is fitted with
        it as a prior, and 0 holds it exactly), prosthetic side ("left" or "right"), stance
        (1-based number or "all", the default), the time, force and other side's force columns.
    zero, lowpass, contra_lowpass, resample : optional
        Per recording as above, what is done to it before fitting
        (:mod:`footsim.recordings.conditioning`): subtract each plate's zero offset (default True);
        the cut-off [Hz] of a zero-lag 4th-order Butterworth low-pass of the fitted force (default
        None: none) and of the other plate's force (default None: none); resample a time
        column with gaps or varying steps onto this rate [Hz] (default None: refuse it).
    bounds : dict, optional
        Search ranges {name: (lower, upper)} (SI) in place of the defaults
        (footsim.fitting.coordinates).
    end_fraction : float, optional
        Fit each stance up to this fraction of it (default 0.9: the toe roll-off is left out).
    intervals : {"auto", "profile", "wald"}
        The 95 % intervals: Wald where the chi-square is quadratic enough, else profile likelihood
        ("auto"); always profile; always Wald.
    com : int
        K > 0 fits the centre-of-mass extension: K (1-3) harmonics of the body's vertical
        acceleration per stance (footsim.fitting.com); 0, the paper's model, by default.
    leg_angle_col, leg_angle_unit : optional
        Per recording as above: the column of the leg angle theta1 (CSV / OpenSim) and its unit
        ("deg" or "rad"; default by the column's name, ``_deg`` or ``_rad``).
    shank_markers : optional
        Per recording as above: a C3D file's knee and ankle markers ``"KNEE,ANKLE"``, the leg
        angle as the shank's sagittal angle to the vertical (footsim.recordings.c3d).
    leg_angle : {"fit", "preset"}
        Without a leg-angle column or shank markers: fit each stance's leg angle at touchdown (0 to 30 deg) and at
        toe-off (-35 to -10 deg), theta1 linear between them (default), or assume the preset's.
    uncertain : dict, optional
        {parameter: (value, standard uncertainty)} (SI) of fixed parameters known only that well,
        e.g. ``{"m_p": (1.2, 0.2)}``: their uncertainty widens the intervals (identified.json's
        ``fixed_inputs`` says how much of each interval each one makes).
    out : str or Path, optional
        A folder to write identified.json, fit.csv and fit.png into.

    Returns
    -------
    Identification
        The identified foot (:class:`~footsim.fitting.from_files.Identification`): ``values``
        (SI), ``intervals`` (95 %), ``r2``, the fit ``result`` and ``to_dict()``, identified.json's dict.

    Raises
    ------
    footsim.errors.InputError
        A missing or malformed recording, a bad option (the message names the argument), too
        few samples, no usable stance; raised before the fit starts.

    Examples
    --------
    >>> ident = footsim.identify("trial.mot", fit="E,zeta", mass=72.6)   # doctest: +SKIP
    >>> ident.values["zeta"], ident.intervals["zeta"]
    (0.5, (0.49, 0.51))
    >>> footsim.identify(["a.mot", "b.csv"], mass={"a.mot": 72.6, "b.csv": 72.1}, side={"a.mot": "left"},
    ...                  out="out/identify")                               # doctest: +SKIP
    """
    from footsim.fitting import from_files
    paths = [str(recordings)] if isinstance(recordings, (str, Path)) else [str(r) for r in recordings]
    per = {"mass": mass, "side": side, "stance": stance, "time_col": time_col, "force_col": force_col,
           "contra_col": contra_col, "leg_angle_col": leg_angle_col, "leg_angle_unit": leg_angle_unit,
           "shank_markers": shank_markers}
    from footsim.recordings.options import RecordingOptions
    cond = {"zero": zero, "lowpass": lowpass, "contra_lowpass": contra_lowpass, "resample": resample}
    defaults = {"zero": True, "lowpass": None, "contra_lowpass": None, "resample": None}
    files = {f: RecordingOptions(**_with_mass_sd({k: _for_file(v, f, None) for k, v in per.items()}),
                                 **_conditioning(**{k: _for_file(v, f, defaults[k]) for k, v in cond.items()})
                                 ).checked() for f in paths}
    fit = from_files.coordinates.FIT_DEFAULT if fit is None else fit
    names = [n.strip() for n in fit.split(",")] if isinstance(fit, str) else list(fit)
    job = from_files.prepare(files, params, names, bounds, end_fraction, intervals, com, leg_angle, uncertain)
    done = from_files.fit(job)
    if out is not None:
        from_files.write(Path(out), done)
    return done


def identify_each(recordings: list, out: str | Path, options: Any = None, **kwargs: Any) -> list[dict]:
    """Identify each recording on its own (many subjects at once), in parallel, as
    ``footsim identify --each`` does (:func:`footsim.studies.population.identify_each`).

    Parameters
    ----------
    recordings : list of str or Path
        The recordings, each fitted alone (its own stances jointly).
    out : str or Path
        The folder of population.csv, population.png and the per-recording results (fits/).
    options : RecordingOptions or dict of str to RecordingOptions, optional
        How to read the recordings (:class:`footsim.recordings.options.RecordingOptions`): one for
        all, or one per recording.
    **kwargs
        ``processes``, ``workers`` or ``scheduler`` (where the fits run: default one process per
        core), ``resume``, ``progress``, and the fit's arguments as in :func:`identify` (``params``,
        ``fit``, ``bounds``, ``end_fraction``, ``intervals``, ``com``, ...).

    Returns
    -------
    list of dict
        population.csv's rows, one per recording and stance (a failed recording: one row, its error).

    Raises
    ------
    footsim.errors.InputError
        A bad argument, or a resume with other recordings or options than the interrupted run's.

    Examples
    --------
    >>> from footsim.recordings.options import RecordingOptions
    >>> rows = footsim.identify_each(["s01.csv", "s02.csv"], "out/pop", RecordingOptions(mass=72.6),
    ...                              fit=["E", "zeta"], workers=2)                    # doctest: +SKIP
    >>> rows[0]["zeta_1"], rows[0]["zeta_lo_1"], rows[0]["status"]                    # doctest: +SKIP
    ('0.43', '0.39', 'ok')
    """
    from footsim.studies import population
    return population.identify_each(recordings, out, options, **kwargs)


def _with_mass_sd(options: dict[str, Any]) -> dict[str, Any]:
    """A recording's options with a mass given as (kg, standard uncertainty kg) split in two."""
    from footsim.errors import InputError
    mass = options.get("mass")
    if isinstance(mass, (tuple, list)):
        if len(mass) != 2:
            raise InputError(f"$mass {mass!r}: give kg or (kg, standard uncertainty kg)")
        options = dict(options, mass=mass[0], mass_sd=mass[1])
    return options


def _conditioning(zero: Any, lowpass: Any, contra_lowpass: Any, resample: Any) -> dict[str, Any]:
    """RecordingOptions' conditioning fields from the API's keyword arguments: zero=True (the default)
    as None, not given (a case refuses given options)."""
    return {"zero": None if zero is True else zero, "lowpass": lowpass, "resample": resample,
            "contra_lowpass": contra_lowpass}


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
    from footsim.errors import plain
    from footsim.model.simulation import warnings as result_warnings
    for line in (*notes, *result_warnings(result)):
        warnings.warn(f"{result.case}: {plain(line)}", stacklevel=3)
    return result
