"""What an identification reports: the :class:`FitResult` behind identified.json, fit.csv, fit.png
and the console table, and the warnings about what the data do not pin down.

    result.table()            # the console table, per file and per stance
    result.to_json()          # the identification's part of identified.json
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from footsim.errors import plain

from footsim.fitting import com as com_mod
from footsim.fitting import fixed_inputs as fixed_mod
from footsim.fitting.stance_windows import StanceWindow
from footsim.fitting.intervals import Interval, Intervals
from footsim.recordings import contralateral

CORRELATION_WARN = 0.95
CORRELATION_INFLATION_WARN = 4.0
WIDE_FACTOR = 10.0
"""A log-space parameter whose interval spans more than this factor is poorly determined."""
HOLD_MASS = "a standard uncertainty of 0 in $mass holds it at the value given"
SMOOTHING_WARN_PCT = 5.0
"""[% of the peak] the smooth contact law the fit runs differs from the sharp one by more than this
somewhere in the window: a warning (they agree to 0.03-0.04 % on synthetic walks and runs, 5e-5 % on a real
walk; 16 % on that walk with --com 1, where the fit had found a chattering contact: the Jacobian's columns of
E, K_T, K_theta and zeta were some 2.5e7 (per unit of their log coordinates, in noise units) where the same
walk's fit without the extension has 800-3700, and the intervals had zero width)."""


@dataclass
class FitResult:
    """Everything identified.json, fit.csv and the console table report."""

    names: list[str]
    units: list[str]
    log: list[bool]
    value: np.ndarray
    ci: list[Interval]                # 95 %, independent residuals
    ci_correlated: list[Interval]     # 95 %, allowing for the residuals' correlation
    start: np.ndarray
    bounds: list[tuple[float, float]]
    covariance: np.ndarray     # of z: ln(theta) for log coordinates, theta / scale otherwise
    correlation: np.ndarray
    std_z: np.ndarray
    rmse_N: float
    r_squared: float
    samples: int
    stances: list[StanceWindow]
    simulated: np.ndarray      # model force at the samples [N] (means over the sample intervals)
    measured: np.ndarray
    iterations: int
    evaluations: int
    converged: bool
    message: str
    wall_s: float
    intervals: Intervals
    starts: list[dict] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    values: dict[str, float] = field(default_factory=dict)
    at_bound: dict[str, str] = field(default_factory=dict)   # name -> "lower" / "upper"
    shift_ms: np.ndarray | None = None     # fitted heel-strike shift of each stance [ms]
    shift_ci_ms: np.ndarray | None = None  # half width of its 95 % interval [ms]
    duration_change_ms: np.ndarray | None = None   # fitted change of each stance's duration [ms]
    duration_ci_ms: np.ndarray | None = None
    nuisance_bounds: list = field(default_factory=list)   # a shift or duration change at its bound and what
                                                          # the bound did (identification.bound_effects)
    touchdown_m_s: np.ndarray | None = None     # fitted touchdown velocity v0 of each stance [m/s]
    touchdown_ci_m_s: np.ndarray | None = None  # half width of its 95 % interval [m/s]
    leg_angle_deg: np.ndarray | None = None     # (stances, 2) fitted leg angle at touchdown, toe-off [deg]
    leg_angle_ci_deg: np.ndarray | None = None  # half widths of their 95 % intervals [deg]
    leg_angle_bounds_deg: tuple = ()            # their ranges (touchdown, toe-off) [deg]
    com_m_s2: np.ndarray | None = None      # (stances, 2 K) centre-of-mass amplitudes [m/s^2] (footsim.fitting.com)
    com_ci_m_s2: np.ndarray | None = None   # half widths of their 95 % intervals [m/s^2]
    com_bounds_m_s2: list = field(default_factory=list)   # per stance: (lower, upper) arrays [m/s^2]
    com_T_s: np.ndarray | None = None       # the fitted stance durations the harmonics span [s]
    dense: list = field(default_factory=list)      # per stance: model time grid [s] and force [N]
    smoothing: dict = field(default_factory=dict)  # the contact mode fitted and its difference to the sharp one
    z: np.ndarray | None = None                    # the optimum in the problem's coordinates
    z_bounds: tuple | None = None                  # their bounds (lower, upper)

    # --- the numbers the tests and the benchmark read -------------------------------------

    @property
    def ci_low(self) -> np.ndarray:
        return np.array([c.low if c.determined else np.nan for c in self.ci])

    @property
    def ci_high(self) -> np.ndarray:
        return np.array([c.high if c.determined else np.nan for c in self.ci])

    @property
    def reduced_chi_square(self) -> float:
        return self.intervals.reduced_chi_square

    # --- per file and per stance ------------------------------------------------------------

    def slices(self) -> list[slice]:
        """The samples of each stance in ``simulated`` and ``measured``."""
        out, offset = [], 0
        for s in self.stances:
            out.append(slice(offset, offset + s.tau.size))
            offset += s.tau.size
        return out

    def files(self) -> list[str]:
        """The recordings, in the order of their first stance."""
        return list(dict.fromkeys(s.source for s in self.stances))

    def _fit_of(self, mask: np.ndarray) -> dict:
        meas, sim = self.measured[mask], self.simulated[mask]
        return {"samples": int(mask.sum()), "rmse_N": float(np.sqrt(np.mean((sim - meas) ** 2))),
                "r_squared": r_squared(meas, sim)}

    def per_file(self) -> list[dict]:
        """Fit quality of each recording."""
        out = []
        for f in self.files():
            mask = np.zeros(self.measured.size, dtype=bool)
            numbers = []
            for s, sl in zip(self.stances, self.slices()):
                if s.source == f:
                    mask[sl] = True
                    numbers.append(s.number)
            out.append({"recording": f, "stances": numbers, **self._fit_of(mask)})
        return out

    def table(self) -> str:
        """The short console table: parameters, then the fit per file and per stance."""
        lines = [f"{'parameter':<12} {'value':>11}  {'95 % CI':<26} {'95 % CI, correlated resid.':<28} unit"]
        for k, name in enumerate(self.names):
            flag = {"lower": " (at lower bound)", "upper": " (at upper bound)"}.get(self.at_bound.get(name), "")
            lines.append(f"{name:<12} {self.value[k]:>11.4g}  {_interval(self.ci[k]):<26} "
                         f"{_interval(self.ci_correlated[k]):<28} {self.units[k]}{flag}")
        status = "converged" if self.converged else f"NOT converged ({self.message})"
        n_st = len(self.stances)
        lines.append(f"RMSE {self.rmse_N:.3g} N, R^2 {self.r_squared:.4f}{_r2_flag(self.r_squared)}, "
                     f"{self.samples} samples in "
                     f"{n_st} stance{'s' * (n_st != 1)}, {self.iterations} iterations, {status}, "
                     f"{self.wall_s:.2f} s")
        for k, s in enumerate(self.stances):
            lg = self.leg_angle_json(k)
            if lg["source"] == "fitted":
                lines.append(f"  {s.label}: leg angle fitted, {lg['touchdown_deg']:+.1f} deg at touchdown to "
                             f"{lg['toe_off_deg']:+.1f} deg at toe-off (95 % +-{lg['touchdown_ci95_half_deg']:.1f}, "
                             f"+-{lg['toe_off_ci95_half_deg']:.1f} deg)")
            elif k == 0 or lg["source"] != self.leg_angle_json(k - 1)["source"]:
                lines.append(f"  {s.label}: leg angle {lg['source']}"
                             + (f" ({lg['touchdown_deg']:+.1f} deg at touchdown to {lg['toe_off_deg']:+.1f} deg at "
                                "toe-off, assumed, in the intervals as theta1_start and theta1_end)"
                                if lg["source"] == "preset" else ""))
        lines += self.fixed_table()
        if self.com_m_s2 is not None:
            for k, s in enumerate(self.stances):
                c = self._com_json(k)
                terms = ", ".join(f"{n} {a:+.3g} {com_mod.UNIT}" + (f" (at {b} bound)" if b else "")
                                  for n, a, b in zip(c["names"], c["amplitudes_m_s2"], c["at_bound"]))
                lines.append(f"  {s.label}: CoM acceleration {terms}; excursion "
                             f"{100 * c['excursion_peak_to_peak_m']:.2f} cm peak to peak, highest at "
                             f"{c['highest_after_start_s']:.3f} s")
        many = len(self.files()) > 1
        if many or n_st > 1:
            for f in self.per_file():
                if many:
                    lines.append(f"  {f['recording']}: R^2 {f['r_squared']:.4f}, RMSE {f['rmse_N']:.3g} N")
                for s, sl in zip(self.stances, self.slices()):
                    if s.source == f["recording"]:
                        m = np.zeros(self.measured.size, dtype=bool)
                        m[sl] = True
                        q = self._fit_of(m)
                        lines.append(f"  {'  ' if many else ''}stance {s.number}: R^2 {q['r_squared']:.4f}, "
                                     f"RMSE {q['rmse_N']:.3g} N, {q['samples']} samples")
        return "\n".join(lines)

    def leg_angle_json(self, k: int) -> dict:
        """Stance k's leg angle: where it comes from ("fitted", "given column", "markers" or "preset")
        and, unless measured, its values at touchdown and toe-off [deg]."""
        s = self.stances[k]
        if s.leg_time is not None:
            what = "knee and ankle markers (the shank to the vertical)" if s.leg_source == "markers" else \
                "leg-angle column"
            return {"source": s.leg_source or "given column",
                    "theta1": f"the recording's {what}, interpolated to the model's RK4 stages"}
        if self.leg_angle_deg is not None:
            td, to = (float(a) for a in self.leg_angle_deg[k])
            htd, hto = (float(a) for a in self.leg_angle_ci_deg[k])
            return {"source": "fitted", "theta1": "linear from touchdown to toe-off, both fitted per stance",
                    "touchdown_deg": td, "toe_off_deg": to, "touchdown_ci95_half_deg": htd,
                    "toe_off_ci95_half_deg": hto,
                    "bounds_deg": {"touchdown": list(self.leg_angle_bounds_deg[0]),
                                   "toe_off": list(self.leg_angle_bounds_deg[1])}}
        return {"source": "preset", "theta1": "linear from the preset's theta1_start to theta1_end (assumed)",
                "touchdown_deg": math.degrees(self.values["theta1_start"]),
                "toe_off_deg": math.degrees(self.values["theta1_end"])}

    def _input_json(self, k: int) -> dict:
        """Fixed input ``k``'s entry of identified.json: its value and uncertainty, and for one
        refitted, how much worse the data fit with it one standard uncertainty off."""
        f, rise = self.intervals.fixed[k], self.intervals.fixed_effects.rise
        out = f.json()
        if isinstance(f, fixed_mod.FittedInput):
            value, sd, pull = f.estimate(self.z, self.intervals.std_z)
            out.update(estimate=value, estimate_standard_uncertainty=sd, pull_sd=pull)
        elif rise is not None and np.all(np.isfinite(rise[k])):
            out["data_chi2_rise_at_1sd"] = {"lower": float(rise[k, 0]), "higher": float(rise[k, 1])}
        return out

    def fixed_contributions(self) -> dict:
        """identified.json's ``fixed_inputs``: each fixed input with its uncertainty, and per fitted
        parameter the shares of its squared 95 % half-width (Wald, in the fitting coordinate) from
        the residual noise and from each input (summing to 1), each input's effect on the estimate
        (the parameter's shift per standard uncertainty of the input, its unit) and the estimate's
        range while the input sweeps its own 95 % range (refits; :mod:`footsim.fitting.fixed_inputs`)."""
        iv = self.intervals
        n = len(self.names)
        half, share = iv.shares(n)
        table = {}
        for i, name in enumerate(self.names):
            scale = self.value[i] if self.log[i] else 1.0
            row = {"half_width_z_with_fixed": float(half[i]) if np.isfinite(half[i]) else None,
                   "share_residual_noise": _num(share[i, 0])}
            e = iv.fixed_effects
            for k, f in enumerate(iv.fixed):
                row[f"share_{f.name}"] = _num(share[i, 1 + k])
                row[f"effect_per_sd_{f.name}"] = float(e.per_sd[i, k] * scale)
                row[f"range95_{f.name}"] = [self._moved(i, -float(e.low[i, k])), self._moved(i, float(e.high[i, k]))]
            table[name] = row
        return {"inputs": {f.name: self._input_json(k) for k, f in enumerate(iv.fixed)}, "by_parameter": table,
                "data_chi2_rise_at_1sd": "how much worse the data fit (chi-square, in units of the optimum's "
                                         "reduced chi-square) with the input one standard uncertainty lower and "
                                         "higher (its refits): well above 1, the data know it better than stated "
                                         "and its part of the intervals is wider than they allow; below -1, they "
                                         "point to that side",
                "shares": "of each fitted parameter's squared 95 % half-width in its fitting coordinate: the "
                          "residual noise's (t quantile x standard error) and each fixed input's (the mean of "
                          "the squares of its reach below and above the estimate); they sum to 1",
                "effect_per_sd": "the estimate's shift when the input moves by one standard uncertainty (the "
                                 "secant of refits at -1 and +1; the other plate's noise: the root mean square "
                                 "of Monte Carlo draws through the linearised fit)",
                "range95": "the estimate over refits with the input at -1.96 ... +1.96 standard uncertainties "
                           "(lowest, highest; an input negligible against the noise: the parabola through its "
                           "refits at -1 and +1; the other plate's noise: +- 1.96 effect_per_sd)",
                "widening": "each input's reach below and above the estimate (range95) is added in quadrature to "
                            "that side's half-width of ci95 and ci95_correlated_residuals (Wald, or a profile "
                            "interval's end)",
                "fitted": "an input fitted with its value and standard uncertainty as a prior (a body mass): its "
                          "part of the intervals is in the joint fit (covariance and profiles) and widens them no "
                          "further; effect_per_sd is the estimate's shift when the value given moves by one "
                          "standard uncertainty (C[:, j] / s^2), its share t^2 C[:, j]^2 / s^2 of the squared "
                          "half-width, range95 +- t |C[:, j]| / s; pull_sd how far the data moved it from the "
                          "value given"}

    def _moved(self, i: int, dz: float) -> float:
        """Parameter ``i`` with its fitting coordinate moved by ``dz`` (relative for a log coordinate)."""
        return float(self.value[i] * math.exp(dz) if self.log[i] else self.value[i] + dz)

    def fixed_table(self) -> list[str]:
        """The console lines of :meth:`fixed_contributions` (none without fixed inputs)."""
        iv = self.intervals
        if not iv.fixed:
            return []
        _, share = iv.shares(len(self.names))
        heads = ["noise"] + [f.name for f in iv.fixed]
        lines = ["share of each 95 % interval (squared half-width): " + ", ".join(
            self._input_line(f) for f in iv.fixed)]
        lines.append(f"  {'parameter':<12} " + " ".join(f"{h:>12}" for h in heads))
        for i, name in enumerate(self.names):
            lines.append(f"  {name:<12} " + " ".join(f"{_pct(x):>12}" for x in share[i]))
        return lines

    def _input_line(self, f: fixed_mod.FixedInput | fixed_mod.FittedInput | fixed_mod.PlateNoise
                    | fixed_mod.PlateOffset) -> str:
        """How the console names a fixed input: value, uncertainty, where it comes from, and for a
        fitted one its estimate."""
        line = f"{f.name} {f.value:.4g} +- {f.sd:.3g} {f.unit} ({f.source})"
        if isinstance(f, fixed_mod.FittedInput):
            value, sd, pull = f.estimate(self.z, self.intervals.std_z)
            line += f" fitted with it as a prior: {value:.4g} +- {sd:.2g} {f.unit} ({pull:+.2f} sd)"
        return line

    def _stance_json(self, k: int) -> dict:
        s = self.stances[k]
        mask = np.zeros(self.measured.size, dtype=bool)
        mask[self.slices()[k]] = True
        out = {"recording": s.source, "number": s.number, "heel_strike_s": s.heel_strike_s,
               "duration_s": s.duration_s, "noise_sigma_N": s.sigma, "sample_interval_s": s.sample_interval_s,
               "body_mass_kg": s.body_mass_kg, "effective_mass_from": s.mass_source,
               "effective_mass_completed": list(s.completion), "assumptions": list(s.assumptions),
               **self._fit_of(mask)}
        if self.shift_ms is not None:
            sh, dT = float(self.shift_ms[k]), float(self.duration_change_ms[k])
            out["heel_strike_shift_ms"] = sh
            out["heel_strike_shift_ci95_ms"] = _around(sh, float(self.shift_ci_ms[k]))
            out["duration_change_ms"] = dT
            out["duration_change_ci95_ms"] = _around(dT, float(self.duration_ci_ms[k]))
            out["fitted_heel_strike_s"] = s.heel_strike_s + sh / 1e3
            out["fitted_duration_s"] = s.duration_s + dT / 1e3
            out["nuisances_at_bound"] = nuisance_bounds_json(self, k)
        if self.touchdown_m_s is not None:
            v0, h = float(self.touchdown_m_s[k]), float(self.touchdown_ci_m_s[k])
            out["touchdown_velocity_m_s"] = v0
            out["touchdown_velocity_ci95_m_s"] = _around(v0, h, 0.0)
        out["leg_angle"] = self.leg_angle_json(k)
        if self.com_m_s2 is not None:
            out["com_acceleration"] = self._com_json(k)
        return out

    def com_at_bound(self, k: int) -> list[str | None]:
        """Per amplitude of stance k: "lower", "upper" or None."""
        lo, hi = self.com_bounds_m_s2[k]
        tol = 1e-6 * np.maximum(hi - lo, 1.0)
        return [("lower" if a - l < t else "upper" if h - a < t else None)
                for a, l, h, t in zip(self.com_m_s2[k], lo, hi, tol)]

    def _com_json(self, k: int) -> dict:
        """The centre-of-mass extension of stance k: amplitudes, intervals, bounds, the excursion."""
        amps, T = [float(a) for a in self.com_m_s2[k]], float(self.com_T_s[k])
        lo, hi = self.com_bounds_m_s2[k]
        return {"shape": com_mod.SHAPE, "effective_share": com_mod.DEFINITION, "T_s": T,
                "names": com_mod.names(len(amps)), "amplitudes_m_s2": amps,
                "amplitudes_ci95_m_s2": [_around(a, float(h)) for a, h in zip(amps, self.com_ci_m_s2[k])],
                "bounds_m_s2": [[float(a), float(b)] for a, b in zip(lo, hi)],
                "at_bound": self.com_at_bound(k),
                "excursion_peak_to_peak_m": com_mod.excursion_m(amps, T),
                "highest_after_start_s": com_mod.highest_s(amps, T)}

    def to_json(self) -> dict:
        iv = self.intervals
        params = {}
        for k, name in enumerate(self.names):
            params[name] = {
                "value": float(self.value[k]), "unit": self.units[k],
                "determined": self.ci[k].determined,
                "ci95": self.ci[k].json(), "ci95_method": self.ci[k].method, "ci95_note": self.ci[k].note,
                "ci95_correlated_residuals": self.ci_correlated[k].json(),
                "ci95_correlated_residuals_method": self.ci_correlated[k].method,
                "ci95_correlated_residuals_note": self.ci_correlated[k].note,
                "variance_inflation_correlated_residuals": (float(iv.inflation[k]) if iv.inflation is not None
                                                            and np.isfinite(iv.inflation[k]) else None),
                "at_bound": self.at_bound.get(name),
                "space": "log" if self.log[k] else "linear",
                "std_z": float(self.std_z[k]) if np.isfinite(self.std_z[k]) else None,
                "start": float(self.start[k]),
                "bounds": [float(b) for b in self.bounds[k]],
            }
        coords = [f"ln({n})" if lg else n for n, lg in zip(self.names, self.log)]
        return {
            "parameters": params,
            "fitted_coordinates": coords,
            "covariance": _finite(self.covariance),
            "correlation": _finite(self.correlation),
            "rmse_N": self.rmse_N, "r_squared": self.r_squared,
            "r_squared_below_zero": bool(self.r_squared < 0),
            "samples_used": self.samples,
            "recordings": self.per_file(),
            "stances_used": [self._stance_json(k) for k in range(len(self.stances))],
            "iterations": self.iterations, "function_evaluations": self.evaluations,
            "converged": self.converged, "optimizer_message": self.message,
            "wall_time_s": self.wall_s,
            "reduced_chi_square": iv.reduced_chi_square,
            "residual_ar1_correlation": iv.lag1,
            "residual_variance_inflation_ar1": iv.correlation_time,
            "effective_samples": iv.effective_samples,
            "profiled_parameters": iv.profiled,
            "fixed_inputs": self.fixed_contributions(),
            "contact_smoothing": self.smoothing,
            "starts": self.starts,
            "warnings": self.warnings,
        }


def _around(x: float, half: float, floor: float = -math.inf) -> list[float] | None:
    """``[x - half, x + half]`` (not below ``floor``), or None when ``half`` is not finite (a
    direction the data do not determine)."""
    return [max(x - half, floor), x + half] if math.isfinite(half) else None


def json_safe(obj):
    """``obj`` with every non-finite float replaced by None (JSON has no inf or nan) and every text's
    ``$name`` by the argument's name (:func:`footsim.errors.plain`)."""
    if isinstance(obj, str):
        return plain(obj)
    if isinstance(obj, dict):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    if isinstance(obj, (float, np.floating)):
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj


def _num(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


def _pct(x: float) -> str:
    return f"{100 * x:.0f} %" if np.isfinite(x) else "-"


def _interval(c: Interval) -> str:
    if not c.determined:
        return "not determined"
    mark = "*" if c.note else ""
    return f"[{c.low:.4g}, {c.high:.4g}]{mark}"


def _finite(a: np.ndarray) -> list:
    """A matrix for JSON: non-finite entries (undetermined directions) become null."""
    return [[float(x) if np.isfinite(x) else None for x in row] for row in np.asarray(a)]


def r_squared(measured: np.ndarray, simulated: np.ndarray) -> float:
    """The coefficient of determination 1 - SS_res / SS_tot of ``simulated`` against ``measured``
    (NaN when the measured values do not vary)."""
    ss_tot = float(np.sum((measured - measured.mean()) ** 2))
    return 1.0 - float(np.sum((simulated - measured) ** 2)) / ss_tot if ss_tot > 0 else float("nan")


def _r2_flag(r2: float) -> str:
    """The table's mark of a fit worse than the measured force's mean."""
    return " (BELOW 0: worse than the mean force)" if r2 < 0 else ""


def r2_warning(r2: float) -> str | None:
    """The warning of a fit whose R^2 is below 0, else None."""
    if not r2 < 0:
        return None
    return (f"R^2 {r2:.3g} is below 0: the fitted force is further from the measured one than its mean is; the "
            "fit is not usable (check the body mass, the plates and their offsets, and the stances)")


def bound_warning(res: FitResult, b: dict) -> str:
    """A nuisance at its bound in words, with what the bound did to each fitted parameter
    (:func:`footsim.fitting.identification.bound_effects`)."""
    moved = ", ".join(f"{n} by {100 * d:+.1f} %" if b["relative"][n] else f"{n} by {d:+.3g} {res.units[i]}"
                      for i, (n, d) in enumerate(b["parameters_moved"].items()))
    return (f"{res.stances[b['stance']].label}: the {b['nuisance']} ended at its {b['side']} bound "
            f"({b['value_ms']:+.2f} ms); free, it would go to {b['free_ms']:+.2f} ms (linearised), and the "
            f"bound moved {moved} against that fit: the detected heel strike or toe-off is off by more "
            "than the bound allows (noise or a drift at the stance's edges?)")


def nuisance_bounds_json(res: FitResult, k: int) -> list[dict]:
    """Stance k's nuisances at their bounds (identified.json)."""
    return [{"nuisance": b["nuisance"], "side": b["side"], "value_ms": b["value_ms"], "free_ms": b["free_ms"],
             "parameters_moved_by_the_bound": {n: ({"relative": d} if b["relative"][n] else {"absolute": d})
                                               for n, d in b["parameters_moved"].items()}}
            for b in res.nuisance_bounds if b["stance"] == k]


def _pulled(res: FitResult) -> list[str]:
    """The warnings of the fitted inputs the data moved far from the value given
    (:data:`footsim.fitting.fixed_inputs.PULL_SDS`) or to a bound of their range."""
    out = []
    lo, hi = res.z_bounds if res.z_bounds is not None else (np.full(res.z.size, -np.inf), np.full(res.z.size, np.inf))
    for f in res.intervals.fixed:
        if not isinstance(f, fixed_mod.FittedInput):
            continue
        value, sd, pull = f.estimate(res.z, res.intervals.std_z)
        what = f"the {f.name} given, {f.value:.4g} +- {f.sd:.3g} {f.unit} ({f.source})"
        if min(res.z[f.index] - lo[f.index], hi[f.index] - res.z[f.index]) < 1e-6:
            out.append(f"{what}: the fit took it to the bound of its range, {value:.4g} {f.unit} ({pull:+.1f} "
                       f"standard uncertainties): the value given, or the model, is off (check it; {HOLD_MASS})")
        elif abs(pull) > fixed_mod.PULL_SDS:
            out.append(f"{what}: the data place it at {value:.4g} +- {sd:.2g} {f.unit}, {abs(pull):.1f} standard "
                       f"uncertainties {'below' if pull < 0 else 'above'} it: the value given may be off, or the "
                       f"model misses the force and the mass takes up part of the misfit (check it; {HOLD_MASS})")
    return out


def _data_knows(iv) -> list[str]:
    """The warnings of the fixed inputs the data know better than stated, or point away from
    (:data:`footsim.fitting.fixed_inputs.DATA_KNOWS_CHI2`; :attr:`~footsim.fitting.fixed_inputs.Effects.rise`)."""
    out = []
    rise, limit = iv.fixed_effects.rise, fixed_mod.DATA_KNOWS_CHI2
    for k, f in enumerate(iv.fixed):
        if rise is None or not np.all(np.isfinite(rise[k])):
            continue
        lo, hi = (float(x) for x in rise[k])
        what = f"the {f.name} ({f.value:.4g} +- {f.sd:.3g} {f.unit}, {f.source})"
        if min(lo, hi) < -limit:
            side = "lower" if lo < hi else "higher"
            out.append(f"{what}: the data fit better by {-min(lo, hi):.3g} in chi-square with it one standard "
                       f"uncertainty {side}: the value given may be off (check it)")
        elif min(lo, hi) > limit:
            out.append(f"{what}: the data fit worse by {lo:.3g} and {hi:.3g} in chi-square with it one standard "
                       f"uncertainty lower and higher: they know it to about {1.0 / math.sqrt(min(lo, hi)):.2g} of "
                       "that uncertainty, and its part of the intervals is wider than they allow")
    return out


def warnings_for(res: FitResult) -> list[str]:
    """Warnings for a fit worse than the mean, for parameters that the data do not pin down, and for
    what the inputs assumed."""
    out = [w for w in (r2_warning(res.r_squared),) if w]
    n = len(res.names)
    for i in range(n):
        for j in range(i + 1, n):
            c = res.correlation[i, j]
            if np.isfinite(c) and abs(c) > CORRELATION_WARN:
                out.append(f"{res.names[i]} and {res.names[j]} are poorly determined: "
                           f"correlation {c:+.3f} (above {CORRELATION_WARN})"
                           + ("; the leg angle was fitted, and on such a ridge its freedom can carry the "
                              "estimates far from the truth with intervals too narrow (docs/identification.md, "
                              "Coverage): give the recording's leg angle ($leg_angle_col, $shank_markers)"
                              if res.leg_angle_deg is not None else ""))
    notes: dict[str, list[str]] = {}   # an interval's note -> the parameters it is the note of
    for k, name in enumerate(res.names):
        c, unit = res.ci[k], res.units[k]
        if not c.determined:
            out.append(f"{name} is not determined by the data: {c.note}; no interval is reported")
            continue
        wide = (c.high / c.low > WIDE_FACTOR) if res.log[k] and c.low > 0 else (c.high - c.low > abs(res.value[k]))
        if wide:
            out.append(f"{name} is poorly determined: 95 % CI [{c.low:.4g}, {c.high:.4g}] {unit} "
                       f"({c.method})")
        if c.note:
            notes.setdefault(c.note, []).append(name)
        cc = res.ci_correlated[k]
        if not cc.determined and cc.method != "none":
            out.append(f"{name} is not determined once the correlation of the residuals is allowed for "
                       "(ci95_correlated_residuals is null)")
    out += [f"{', '.join(names)}: {note}" for note, names in notes.items()]
    for name, side in res.at_bound.items():
        k = res.names.index(name)
        out.append(f"{name} ended at the {side} bound of its physical range "
                   f"[{res.bounds[k][0]:.4g}, {res.bounds[k][1]:.4g}] {res.units[k]}: the fit would go beyond it "
                   "(widen it with $bounds if the range is wrong, else the model or the data are at fault)")
    out += [bound_warning(res, b) for b in res.nuisance_bounds]
    if res.smoothing.get("max_difference_pct_of_peak", 0.0) > SMOOTHING_WARN_PCT:
        sm = res.smoothing
        where = sm["where"] or {}
        out.append(f"the fitted foot's force with the smooth contact law, which the fit runs, differs from the paper's "
                   f"sharp one by {sm['max_abs_difference_N']:.3g} N ({sm['max_difference_pct_of_peak']:.2g} % of the "
                   f"peak) at {where.get('time_after_heel_strike_s', math.nan):.3f} s after the heel strike: there the "
                   "contact is near opening or chattering, the force depends on the parameters violently, and the "
                   "estimates and their intervals are not those of the paper's model")
    if res.leg_angle_deg is not None:
        short = [s for s in res.stances if s.duration_s < contralateral.WALK_MIN_STANCE_S]
        if short:
            out.append(f"{short[0].label} lasts {short[0].duration_s:.2f} s, a running stance, and its leg angle was "
                       "fitted: running so, the coverage check's intervals held the truth less often than 95 % (E, "
                       "K_T and K_theta can ride far along a ridge with the leg angle; docs/identification.md, "
                       "Coverage): give the recording's leg angle ($leg_angle_col, $shank_markers)")
        for k, s in enumerate(res.stances):
            for j, what in enumerate(("touchdown", "toe-off")):
                lo, hi = res.leg_angle_bounds_deg[j]
                val = float(res.leg_angle_deg[k, j])
                if min(val - lo, hi - val) < 1e-3:
                    out.append(f"{s.label}: the fitted leg angle at {what} ended at its bound ({val:+.1f} deg, "
                               f"range [{lo:g}, {hi:g}] deg): give the recording's leg angle ($leg_angle_col)")
    iv = res.intervals
    if iv.fixed:
        _, share = iv.shares(len(res.names))
        for i, name in enumerate(res.names):
            for k, f in enumerate(iv.fixed):
                if np.isfinite(share[i, 1 + k]) and share[i, 1 + k] > fixed_mod.DOMINANT_SHARE:
                    out.append(f"{name}: the {f.name} ({f.value:.4g} +- {f.sd:.3g} {f.unit}, {f.source}) makes "
                               f"{100 * share[i, 1 + k]:.0f} % of its 95 % interval: the estimate rests on it more "
                               f"than on the data ({f.advice})")
        for k, what in iv.fixed_effects.notes:
            out.append(f"the refit with the {iv.fixed[k].name} moved by {what}: the intervals' reach on that side "
                       "may be understated")
        out += _data_knows(iv) + _pulled(res)
    if res.com_m_s2 is not None:
        for k, s in enumerate(res.stances):
            lo, hi = res.com_bounds_m_s2[k]
            for j, side in enumerate(res.com_at_bound(k)):
                if side:
                    out.append(f"{s.label}: the CoM acceleration amplitude {com_mod.names(j + 1)[j]} ended at its "
                               f"{side} bound "
                               f"({res.com_m_s2[k][j]:+.3g} {com_mod.UNIT}, range [{lo[j]:.3g}, {hi[j]:.3g}]: "
                               f"{100 * com_mod.MAX_EXCURSION_M:.0f} cm of excursion or "
                               f"{com_mod.MAX_ACCELERATION_G:g} g per amplitude)")
    for s in res.stances:
        for c in s.completion:
            t0, t1 = c["span_s"]
            out.append(f"{s.label}: effective mass completed from the walking template over {t0:.3f}-{t1:.3f} s "
                       f"({c['where']}, {c['fitted_samples']} fitted samples): {c['reason']}")
        for a in s.assumptions:
            out.append(f"{s.label}: {a}")
    iv = res.intervals
    if iv.correlation_time > CORRELATION_INFLATION_WARN:
        none = all(c.method == "none" for c in res.ci_correlated)
        out.append(f"the residuals are strongly correlated (AR(1) correlation {iv.lag1:.3f} allowing for the fit: "
                   f"the {res.samples} samples count as {iv.effective_samples:.3g} independent ones): the model does not "
                   "describe this force within its noise; ci95 assumes independent residuals, ci95_correlated_residuals allows "
                   "for AR(1) residuals" + (f" and is null for every parameter ({iv.effective_samples:.3g} effective "
                                            f"samples for {res.covariance.shape[0]} parameters and the nuisances)"
                                            if none else ""))
    if not res.converged:
        out.append(f"the optimizer did not converge: {res.message}")
    return out
