"""Identify a foot from recording files: what the identify command and ``footsim.identify`` share.

    job = from_files.prepare({"walk.mot": RecordingOptions(mass=72.6, side="left")}, fit=["E", "K_T"])
    job = from_files.prepare({"walk.mot": RecordingOptions(mass=72.6)}, com=2)   # the CoM extension
    done = from_files.fit(job)                     # an Identification (seconds)
    done.values, done.intervals, done.to_dict()    # SI values, 95 % intervals, identified.json's dict
    from_files.write(Path("out/identify"), done)   # identified.json, fit.csv, fit.png

:func:`prepare` reads the recordings (footsim.recordings.readers), checks the options, the fitted names and
their search ranges, estimates each body mass and builds the stances (footsim.fitting.stance_windows); a bad
file or option is an InputError before the fit starts. ``com`` K > 0 adds the centre-of-mass
extension (footsim.fitting.com: K harmonics of the body's vertical acceleration per stance); 0, the
paper's model, is the default. :func:`fit` runs
:func:`footsim.fitting.identification.identify` and assembles the report (docs/identification.md).
"""
from __future__ import annotations

import copy
import csv
import json
import math
import statistics
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING

from footsim.errors import InputError
from footsim.fitting import com as com_mod
from footsim.fitting import coordinates
from footsim.recordings import conditioning
from footsim.recordings.options import RecordingOptions

if TYPE_CHECKING:
    from footsim.fitting.results import FitResult

LEG_SOURCES = {"column": "given column", "markers": "markers"}
"""identified.json's leg_angle_source of a measured leg angle, by :attr:`LegAngle.kind`."""


@dataclass
class FitJob:
    """Everything the fit needs, checked."""

    values: dict[str, float]
    names: list[str]
    bounds: dict[str, tuple[float, float, bool]]
    bound_overrides: dict[str, tuple[float, float]]
    stances: list
    files: list[dict]             # per recording: what identified.json says before the fit
    end_fraction: float
    intervals: str
    preset: str
    com_harmonics: int = 0
    leg_angle: str = "preset"     # "given column", "fitted" or "preset"
    fixed: list = field(default_factory=list)   # fixed inputs with an uncertainty (fitting.fixed_inputs)


class Identification:
    """A foot identified from recordings: what :func:`footsim.identify` and :func:`fit` return.

    Parameters
    ----------
    result : FitResult
        The fit (:class:`footsim.fitting.results.FitResult`): values, intervals, covariance,
        residuals per stance, warnings, the console table (``result.table()``).
    report : dict
        The dict identified.json holds (finite numbers or None).

    Attributes
    ----------
    values : dict of str to float
        The fitted parameters' values, SI units.
    intervals : dict of str to tuple of float, or None
        Each fitted parameter's 95 % interval (lower, upper), SI units, assuming independent
        residuals (identified.json's ``ci95``); None where the data do not determine it.
    r2 : float
        The coefficient of determination of the fitted force over all samples.
    result : FitResult
        The fit itself.

    Examples
    --------
    >>> ident = footsim.identify("trial.mot", fit="E,zeta", mass=72.6)   # doctest: +SKIP
    >>> ident.values["zeta"], ident.intervals["zeta"], ident.r2
    (0.5, (0.49, 0.51), 0.998)
    >>> ident.to_dict()["parameters"]["zeta"]["ci95_correlated_residuals"]
    [0.48, 0.52]
    """

    def __init__(self, result: FitResult, report: dict) -> None:
        self.result = result
        self._report = report

    @property
    def values(self) -> dict[str, float]:
        return {name: float(value) for name, value in zip(self.result.names, self.result.value)}

    @property
    def intervals(self) -> dict[str, tuple[float, float] | None]:
        return {name: (float(c.low), float(c.high)) if c.determined else None
                for name, c in zip(self.result.names, self.result.ci)}

    @property
    def r2(self) -> float:
        return self.result.r_squared

    def to_dict(self) -> dict:
        """The dict identified.json holds (a copy: JSON types, finite numbers or None)."""
        return copy.deepcopy(self._report)

    def __repr__(self) -> str:
        res = self.result
        n_st, n_rec = len(res.stances), len(res.files())
        lines = [f"Identification(R^2 {self.r2:.4f} over {n_st} stance{'s' * (n_st != 1)} in {n_rec} "
                 f"recording{'s' * (n_rec != 1)}:"]
        width = max(map(len, res.names), default=0)
        for (name, value), unit in zip(self.values.items(), res.units):
            ci = self.intervals[name]
            shown = f"[{ci[0]:.4g}, {ci[1]:.4g}]" if ci else "not determined"
            lines.append(f"  {name:<{width}} = {value:.4g} {unit}, 95 % {shown}")
        return "\n".join(lines) + ")"


def prepare(files: dict[str, RecordingOptions], params: str | Path | dict | None = None, fit: list[str] | tuple = coordinates.FIT_DEFAULT,
            bounds: dict[str, tuple[float, float]] | None = None, end_fraction: float | None = None,
            intervals: str = "auto", com: int | str = 0, leg_angle: str = "fit",
            uncertain: dict[str, tuple[float, float]] | None = None) -> FitJob:
    """Read and check the recordings and options (module docstring). ``leg_angle``: where no
    recording gives it (``RecordingOptions.leg_angle_col``), "fit" (each stance's leg angle at
    touchdown and toe-off fitted) or "preset" (the preset's theta1_start to theta1_end, assumed);
    ``uncertain``: {parameter: (value, standard uncertainty)} of fixed parameters known only that
    well (SI); each body mass has its own (``RecordingOptions.mass_sd``, else
    :data:`footsim.fitting.fixed_inputs.MASS_SD_FRACTION`)."""
    if not files:
        raise InputError("give at least one recording")
    if leg_angle not in ("fit", "preset"):
        raise InputError(f"$leg_angle {leg_angle!r}: fit or preset")
    com_harmonics = com_mod.check_harmonics(com)
    if intervals not in ("auto", "profile", "wald"):
        raise InputError(f"$intervals {intervals!r}: choose auto, profile or wald")
    opts = {str(f): o.checked() for f, o in files.items()}
    overrides = coordinates.parse_bounds([f"{n}={lo!r}:{hi!r}" for n, (lo, hi) in (bounds or {}).items()])
    ranges = coordinates.with_overrides(overrides)
    recs = {f: conditioning.read(f, o) for f, o in opts.items()}
    # the files first: a bad one is refused before the fitting modules load
    from footsim.fitting import stance_windows
    from footsim.model import params as params_mod
    from footsim.recordings.stances import body_mass, effective_mass_max, numbered, plateau_warning
    values = (params_mod.apply(params, source="params (a dict)") if isinstance(params, dict)
              else params_mod.load(Path(params) if params else None))
    from footsim.fitting.fixed_inputs import NORMAL_975
    names = list(fit)
    for name, (value, sd) in (uncertain or {}).items():
        if name not in values or name in names or name == "M_max":
            raise InputError(f"$uncertain {name}: not a fixed parameter of the preset"
                             + (" (it is fitted)" if name in names else ""))
        if not (math.isfinite(value) and math.isfinite(sd) and sd >= 0):
            raise InputError(f"$uncertain {name}={value}:{sd}: give a finite value and a standard uncertainty >= 0")
        if value > 0 and _unit(name) != "rad" and value - NORMAL_975 * sd <= 0:
            raise InputError(f"$uncertain {name}={value}:{sd}: its 95 % range reaches {value - NORMAL_975 * sd:.3g} "
                             f"{_unit(name)}, not positive (the refits run the model 1.96 standard uncertainties "
                             "below the value)")
        values[name] = float(value)
    coordinates.coordinates(names, dict(values, v_impact=values.get("v_impact", values["v0"])), ranges)
    end = stance_windows.END_FRACTION if end_fraction is None else end_fraction
    reports, stances, masses, groups = [], [], [], []
    for f, rec in recs.items():
        mass, mass_source = body_mass(rec, opts[f].mass, values["g"])
        effective_mass_max(mass, values, f)
        sd, why = _mass_sd(f, opts[f], mass, values)
        found, skipped = _stances(rec, opts[f], values, mass, len(names), end)
        found = [replace(s, mass_sd_kg=sd, mass_sd_source=why) for s in found]
        stances += found
        groups.append(found)
        masses.append(mass)
        plateau = plateau_warning(rec, numbered(rec.time, rec.force, rec.path)[0], mass, values["g"])
        reports.append(_file_report(rec, opts[f], mass, mass_source, found, skipped, plateau))
    values["M_max"] = reports[0]["body_mass_kg"] - values["m_p"]
    preset = "a dict" if isinstance(params, dict) else str(params) if params else "paper (embedded)"
    given = [s.leg_time is not None for s in stances]
    if any(given) and not all(given):
        raise InputError("$leg_angle_col: give the leg-angle column (or $shank_markers) for every recording or "
                         "for none")
    kinds = {recs[f].leg.kind for f in recs if recs[f].leg is not None}
    source = (" and ".join(LEG_SOURCES[k] for k in sorted(kinds)) if all(given) else
              "fitted" if leg_angle == "fit" else "preset")
    fixed = _fixed_inputs(recs, groups, values, masses, uncertain or {}, "M_max" in names)
    from footsim.fitting.fixed_inputs import assumed
    fixed += assumed(stances, values, source == "fitted", fixed)
    return FitJob(values, names, ranges, overrides, stances, reports, end, intervals, preset, com_harmonics,
                  source, fixed)


def _stances(rec, o: RecordingOptions, values: dict, mass: float, n_fitted: int, end: float):
    """The recording's stance windows (:func:`footsim.fitting.stance_windows.build`) with the
    measured leg angle where the recording has one (``rec.leg``: ``o.leg_angle_col`` or
    ``o.shank_markers``; a stance it does not cover is an InputError), and the stances left out."""
    from footsim.fitting import stance_windows
    found, skipped = stance_windows.build(rec, values, mass, str(o.stance or "all"), n_fitted, end)
    if rec.leg is None:
        return found, skipped
    out = []
    for s in found:
        t, theta = rec.leg.over(s.heel_strike_s - s.shift_bound_s, s.heel_strike_s + s.duration_s,
                                f"{rec.path}, stance {s.number}")
        out.append(replace(s, leg_time=t - s.heel_strike_s, leg_angle=theta, leg_source=LEG_SOURCES[rec.leg.kind]))
    return out, skipped


def _mass_sd(f: str, o: RecordingOptions, mass: float, values: dict) -> tuple[float, str]:
    """A recording's body mass's standard uncertainty [kg] and where it comes from: its ``mass_sd``,
    else 1 % of a given mass and 2 % of an estimated one; refused where its 95 % range reaches the
    foot's mass m_p."""
    from footsim.fitting.fixed_inputs import ESTIMATED_MASS_SD_FRACTION, MASS_SD_FRACTION, NORMAL_975
    if o.mass_sd is not None:
        sd, why = float(o.mass_sd), "given"
    elif o.mass is not None:
        sd, why = MASS_SD_FRACTION * mass, f"default: {100 * MASS_SD_FRACTION:g} % of a given mass"
    else:
        sd, why = (ESTIMATED_MASS_SD_FRACTION * mass,
                   f"default: {100 * ESTIMATED_MASS_SD_FRACTION:g} % of a mass estimated from the recording")
    if mass - NORMAL_975 * sd <= values["m_p"]:   # no body above the foot within its 95 % range
        raise InputError(f"{f}: $mass {mass:g}:{sd:g}: its 95 % range reaches {mass - NORMAL_975 * sd:.3g} "
                         f"kg, not above the foot's m_p {values['m_p']:g} kg")
    return sd, why


def _fixed_inputs(recs, groups, values, masses, uncertain, m_max_fitted: bool) -> list:
    """The fixed inputs with their uncertainty: a body mass known exactly (standard uncertainty 0),
    or with ``m_max_fitted`` refitted over its uncertainty through the weight share alone (else it
    is fitted with its prior, ``StanceWindow.mass_sd_kg``); the ``uncertain`` parameters and each
    recording's zero offset where it was subtracted (:class:`footsim.fitting.fixed_inputs.PlateOffset`);
    ``groups``: each recording's stances."""
    from footsim.fitting.fixed_inputs import FixedInput, PlateOffset, recording_label
    files = list(recs)
    several = len(files) > 1
    everything = [s for group in groups for s in group]
    out = []
    for j, f in enumerate(files):
        if not groups[j]:
            continue
        sd, why = groups[j][0].mass_sd_kg, groups[j][0].mass_sd_source
        if sd == 0:
            out.append(FixedInput(recording_label("body_mass", f, several), masses[j], 0.0, "kg", "given", None))
        elif m_max_fitted:
            def move(d: float, source=groups[j][0].source):
                return [s.at_mass(s.body_mass_kg + d) if s.source == source else s for s in everything], values
            out.append(FixedInput(recording_label("body_mass", f, several), masses[j], sd, "kg",
                                  f"{why}; M_max is fitted: the mass enters the weight share alone, refitted", move))
    for name, (value, sd) in uncertain.items():
        def move(d: float, name=name, value=value):
            return everything, dict(values, **{name: value + d})
        out.append(FixedInput(name, float(value), float(sd), _unit(name), "given", move))
    for j, f in enumerate(files):
        off = recs[f].conditioning.get("offsets", {}).get("force", {})
        if groups[j] and off.get("subtracted") and off.get("samples"):
            out.append(PlateOffset(groups[j][0].source, recording_label("force_offset", f, several),
                                   float(off["value_N"]), float(statistics.median(s.sigma for s in groups[j])),
                                   int(off["samples"])))
    return out


def _unit(name: str) -> str:
    """A parameter's SI unit (footsim.model.params)."""
    from footsim.model import params as params_mod
    return params_mod.units().get(name, "SI")


def fit(job: FitJob, lib=None) -> Identification:
    """Fit the job's stances (:func:`footsim.fitting.identification.identify`)."""
    from footsim.fitting import identification
    from footsim.fitting.results import json_safe
    from footsim.model.library import load
    result = identification.identify(job.stances, job.values, job.names, lib or load(), bounds=job.bounds,
                                     intervals=job.intervals, com_harmonics=job.com_harmonics,
                                     fit_leg=job.leg_angle == "fitted", fixed=job.fixed)
    return Identification(result, json_safe(_report(job, result)))


def write(out: Path, done: Identification) -> list[Path]:
    """identified.json, fit.csv and fit.png into ``out``, all or nothing."""
    from footsim.model.output import staged
    names = ("identified.json", "fit.csv", "fit.png")
    with staged(Path(out)) as tmp:
        (tmp / names[0]).write_text(json.dumps(done.to_dict(), indent=2, allow_nan=False) + "\n")
        _write_csv(tmp / names[1], done.result)
        _plot(tmp / names[2], done.result)
    return [Path(out) / n for n in names]


def _file_report(rec, o: RecordingOptions, mass: float, mass_source: str, stances, skipped,
                 plateau: str | None) -> dict:
    """What identified.json says about one recording before the fit."""
    contra = rec.contra is not None
    return {
        "conditioning": rec.conditioning,
        "warnings": [*rec.notes, *([plateau] if plateau else [])],
        "recording": rec.path, "force_column": rec.force_label, "contra_column": rec.contra_label,
        "side": o.side or "right (default)", "body_mass_kg": mass, "body_mass_source": mass_source,
        "leg_angle_from": rec.leg.source if rec.leg is not None else None,
        "stances": [s.number for s in stances], "skipped_stances": skipped,
        "effective_mass_from": ("contralateral force" if contra else "walking template")
        + (" (completed from the walking template where the other plate missed the foot)"
           if any(s.completion for s in stances) else ""),
        "effective_mass": ("M(t) = max(M_max w(t), M_min), M_max = body mass - m_p; w = max(1 - contra / "
                           "(body mass g), 0), completed from the walking template where the other plate reads "
                           "nothing although walking puts the other foot on the ground" if contra else
                           "M(t) = max(M_max w(t), M_min), M_max = body mass - m_p; w: walking template "
                           "scaled to the stance"),
    }


def _report(job: FitJob, result) -> dict:
    """identified.json."""
    files, names, bounds = job.files, job.names, job.bounds
    fits = {f["recording"]: f for f in result.per_file()}
    recordings = [dict(f, r_squared=fits[f["recording"]]["r_squared"], rmse_N=fits[f["recording"]]["rmse_N"],
                       samples=fits[f["recording"]]["samples"]) for f in files]
    single = {k: files[0][k] for k in ("recording", "force_column", "contra_column", "side", "body_mass_kg",
                                       "body_mass_source", "effective_mass")} if len(files) == 1 else {}
    ident = result.to_json()
    ident.pop("recordings", None)
    return {
        **single,
        "recordings": recordings,
        "preset": job.preset,
        "search_ranges": {n: {"bounds": list(bounds[n][:2]), "space": "log" if bounds[n][2] else "linear",
                              "source": "$bounds" if n in job.bound_overrides else "default"}
                          for n in names},
        "leg_angle": {"given column": "theta1 from the recording's leg-angle column, interpolated to the model's "
                                      "stages",
                      "markers": "theta1 from the C3D file's knee and ankle markers (the shank to the vertical in "
                                 "the sagittal plane), interpolated to the model's stages",
                      "given column and markers": "theta1 from each recording's leg-angle column or shank "
                                                  "markers, interpolated to the model's stages",
                      "fitted": "theta1 linear from touchdown to toe-off, both fitted per "
                      "stance within [0, 30] deg and [-35, -10] deg (stances_used: leg_angle)",
                      "preset": "theta1 linear from the preset's theta1_start at heel strike to theta1_end at "
                                "toe-off (assumed, known to 3 deg at each end: fixed_inputs theta1_start, theta1_end)"}[job.leg_angle],
        "leg_angle_source": job.leg_angle,
        "touchdown": ("each stance starts at its heel strike with foot and body at its own fitted touchdown "
                      "velocity v0 (touchdown_velocity_m_s)" if "v0" not in names else
                      "every stance starts with the fitted v0"),
        "sampling": "each sample is compared with the mean of the model force over the sample's interval "
                    "(the RK4 grid's piecewise-linear force integrated)",
        "fit_window": f"from the heel strike (less the shift bound) to {job.end_fraction:g} of the stance",
        "com_extension": ({"harmonics": job.com_harmonics, "shape": com_mod.SHAPE,
                           "effective_share": com_mod.DEFINITION,
                           "amplitudes": "fitted per stance (stances_used: com_acceleration)"}
                          if job.com_harmonics else "off (the paper's model)"),
        **ident,
        "fixed_parameters": {k: v for k, v in job.values.items() if k not in names and math.isfinite(v)},
    }


def _write_csv(path: Path, result) -> None:
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["time_s", "measured_N", "simulated_N", "residual_N", "stance", "recording"])
        for s, sl in zip(result.stances, result.slices()):
            for k, (sim, meas) in enumerate(zip(result.simulated[sl], result.measured[sl])):
                w.writerow([f"{s.heel_strike_s + s.tau[k]:.6f}", f"{meas:.4f}", f"{sim:.4f}",
                            f"{sim - meas:.4f}", s.number, s.source])


def _plot(path: Path, result) -> None:
    """One panel pair (force, residual) per recording, its stances overlaid."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    files = result.files()
    fig = Figure(figsize=(9, 5.2 * len(files) + 1.0))
    FigureCanvasAgg(fig)
    grid = fig.add_gridspec(3 * len(files) - 1, 1, height_ratios=([3, 1.3, 0.5] * len(files))[:-1], hspace=0.3)
    per = {f["recording"]: f for f in result.per_file()}
    for row, name in enumerate(files):
        top = fig.add_subplot(grid[3 * row])
        bottom = fig.add_subplot(grid[3 * row + 1], sharex=top)
        members = [k for k, s in enumerate(result.stances) if s.source == name]
        for j, k in enumerate(members):
            s, sl = result.stances[k], result.slices()[k]
            color = f"C{j % 10}"
            t_dense, f_dense = result.dense[k]
            top.plot(s.tau, result.measured[sl], ".", ms=2.5, color="0.5", alpha=0.6)
            top.plot(t_dense - s.heel_strike_s, f_dense, "-", lw=1.0, color=color, label=f"stance {s.number}")
            bottom.plot(s.tau, result.simulated[sl] - result.measured[sl], ".", ms=2, color=color)
        top.plot([], [], ".", color="0.5", label="measured")
        q = per[name]
        top.set_title(f"{Path(name).name}: R² = {q['r_squared']:.3f}, RMSE = {q['rmse_N']:.1f} N, "
                      f"{len(members)} stance{'s' * (len(members) != 1)}", fontsize=10)
        top.set_ylabel("vertical GRF [N]")
        top.legend(loc="upper right", fontsize=8)
        bottom.axhline(0.0, color="k", lw=0.6)
        bottom.set_ylabel("model - measured [N]")
        bottom.set_xlabel("time after heel strike [s]")
    fig.suptitle(f"R² = {result.r_squared:.3f} over {len(files)} recording{'s' * (len(files) != 1)}",
                 fontsize=10)
    fig.subplots_adjust(left=0.09, right=0.98)
    fig.savefig(path, dpi=110)
