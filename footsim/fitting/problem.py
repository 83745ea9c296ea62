"""The weighted least-squares problem of the identification: residuals and Jacobian in ``z``.

    problem = FitProblem(stances, values, ["E", "K_T"], lib)   # stances from footsim.fitting.stance_windows
    r, J = problem.residuals(z), problem.jacobian(z)          # z: coordinates, nuisances, body masses

The pieces: the layout of ``z`` (the fitted parameters, then each stance's heel-strike shift,
duration change, touchdown velocity and centre-of-mass amplitudes, then each recording's body mass
where it states its uncertainty) is
:mod:`footsim.fitting.unknowns`; each measured sample is compared with the model's mean over the
sample's interval, :mod:`footsim.fitting.interval_means`; the Jacobian's columns are
:mod:`footsim.fitting.jacobian`. This module runs each stance's model (the compiled runner, with
sensitivities where the manifest has them) and scales the residuals by the stances' noise.
"""
from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, replace

import numpy as np

from footsim.errors import InputError
from footsim.fitting import com as com_mod
from footsim.fitting.coordinates import Coordinate, coordinates
from footsim.fitting.fixed_inputs import FittedInput, recording_label
from footsim.fitting.interval_means import SampleIntervals, sample_width
from footsim.fitting.jacobian import FD_STEP, stance_rows
from footsim.fitting.stance_windows import StanceWindow
from footsim.fitting.unknowns import DURATION, NUISANCE_UNIT_S, SHIFT, Unknowns
from footsim.model import params, simulation
from footsim.model.library import Library, load

FORCE = "contact_force_N"
SENSITIVITY_LIMIT = 1e15
"""[N per unit of a parameter] beyond this a sensitivity has blown up: the stance's Jacobian is then
taken by forward differences (the sensitivities turn NaN where the contact opens in mid-stance)."""


@dataclass
class _StanceModel:
    """One stance's simulation at given values and duration: stages and parameter vector."""

    stance: StanceWindow
    n: int
    T: float
    stages: np.ndarray
    p: np.ndarray


@dataclass(frozen=True)
class StanceAt:
    """One stance at a point ``z``: the values it runs with and its nuisances."""

    k: int                   # its position among the problem's stances
    stance: StanceWindow
    values: dict[str, float]
    shift_s: float           # the model's start after the detected heel strike [s]
    dT_s: float              # the change of its duration [s]
    com: np.ndarray          # its centre-of-mass amplitudes [m/s^2]

    def moved(self, **changes) -> StanceAt:
        """The same stance with some of its values or nuisances changed."""
        return replace(self, **changes)


@dataclass(frozen=True)
class StanceRun:
    """One stance's run: the model, its samples' intervals on the model grid, the force on the
    grid (n,) and its sensitivities (n, len(problem.sens)), None unless asked for and finite."""

    model: _StanceModel
    grid: SampleIntervals
    F: np.ndarray
    dF: np.ndarray | None


class FitProblem:
    """The weighted least-squares problem of one or several stances (module docstring).

    Parameters
    ----------
    stances : list of StanceWindow
        The measured stances (:func:`footsim.fitting.stance_windows.build`), fitted jointly.
    values : dict
        Every parameter (SI): the fixed ones' values, the fitted ones' presets. Without
        ``v_impact`` the impact velocity follows each stance's touchdown velocity ``v0``.
    names : list of str
        The fitted parameters (:func:`footsim.fitting.coordinates.coordinates` checks them).
    lib : Library, optional
        The compiled model (default :func:`footsim.model.library.load`).
    nuisance : bool
        Fit each stance's heel-strike shift, duration change and (unless ``v0`` is in ``names``)
        touchdown velocity; only where every stance has room for them.
    smooth : bool
        Run the smooth contact (smooth maxima in the contact law) in place of the tangent point
        with the exact rolling; False: the contact law as simulated.
    bounds : dict, optional
        Search ranges {name: (lower, upper, log)} (default
        :data:`footsim.fitting.coordinates.BOUNDS`, see :func:`~footsim.fitting.coordinates.with_overrides`).
    exact : bool
        Jacobian columns from the sensitivity runner where it has them; False: forward differences
        for every column (the benchmark's comparison).
    com_harmonics : int
        Harmonics K of the centre-of-mass extension (:mod:`footsim.fitting.com`): 2 K amplitudes per
        stance; 0, the paper's model, by default.
    fit_leg : bool
        Fit each stance's leg angle at touchdown and at toe-off (theta1 linear between them,
        :mod:`footsim.fitting.unknowns`) in place of the preset's ``theta1_start``, ``theta1_end``;
        stances with a measured leg angle (``StanceWindow.leg_time``) keep theirs.

    Raises
    ------
    footsim.errors.InputError
        A name that cannot be fitted, or a bound outside a parameter's physical range.

    Examples
    --------
    >>> problem = FitProblem(stances, values, ["E", "K_T"], com_harmonics=1)   # doctest: +SKIP
    >>> z = problem.start(np.zeros(2))          # the presets, no shift, quasi-static amplitudes
    >>> f, J = problem.simulate(z)              # model force at the samples [N], Jacobian in z
    """

    def __init__(self, stances: list[StanceWindow], values: dict[str, float], names: list[str],
                 lib: Library | None = None, *, nuisance: bool = True, smooth: bool = True,
                 bounds: dict[str, tuple[float, float, bool]] | None = None, exact: bool = True,
                 com_harmonics: int = 0, fit_leg: bool = False) -> None:
        self.lib = lib or load()
        self._options = dict(nuisance=nuisance, smooth=smooth, bounds=bounds, exact=exact,
                             com_harmonics=com_harmonics, fit_leg=fit_leg)
        self.values = dict(values)
        self.values.setdefault("v_impact", self.values["v0"])
        self.v_impact_tracks_v0 = "v_impact" not in values
        self.coords: list[Coordinate] = coordinates(list(names), self.values, bounds)
        self.names = [c.name for c in self.coords]
        self.stances = stances
        if fit_leg and any(n in ("theta1_start", "theta1_end") for n in self.names):
            raise InputError("$leg_angle 'fit' fits each stance's theta1_start and theta1_end: do not fit them "
                             "as shared parameters too")
        if fit_leg and any(s.leg_time is not None for s in stances):
            raise InputError("$leg_angle 'fit': the leg angle is measured (a leg-angle column); fit it or give it")
        self.unknowns = Unknowns.of(self.names, stances, nuisance, com_harmonics, fit_leg)
        self.rolling = params.CHOICES["rolling"][int(self.values.get("rolling", 0))]
        self.sharp_mode = simulation.mode(self.values)
        self.smooth = smooth and self.sharp_mode == "tangent" and self.rolling == "exact"
        self.mode = "smooth" if self.smooth else self.sharp_mode
        self.has_sens = self.mode in self.lib.manifest.sensitivity_modes and self.rolling == "exact"
        manifest = self.lib.manifest
        self.i_force = manifest.outputs.index(FORCE)
        # the parameters (indices into names) whose Jacobian columns come from run_sens
        self.exact_columns = [i for i, n in enumerate(self.names)
                              if exact and self.has_sens and n in manifest.sensitivity_parameters]
        # the directions run_sens takes: the fitted parameters, and M_max with m_p (with the body mass
        # given, M_max = body mass - m_p moves with m_p)
        self.sens = [self.names[i] for i in self.exact_columns]
        if "m_p" in self.sens and "M_max" not in self.sens:
            self.sens.append("M_max")
        self.dt = self.values["dt"]
        self.weights = np.concatenate([np.full(s.tau.size, 1.0 / s.sigma) for s in stances])
        self.measured = np.concatenate([s.force for s in stances])
        self.widths = [sample_width(s) for s in stances]
        self._p_index = [(i, n) for i, n in enumerate(manifest.parameters) if n in self.values and n != "H_ref"]
        self._geometry_fitted = self.unknowns.fit_leg or any(n in ("theta1_start", "theta1_end") for n in self.names)
        self._base = [self._model(s, self.values, s.duration_s) for s in stances]
        self.com_start = np.array([self._com_static(s) for s in stances]).reshape(len(stances),
                                                                                  self.unknowns.com_terms)
        self.prior_rows = self._prior_rows()
        self._cache: tuple[bytes, np.ndarray, np.ndarray] | None = None
        self.evaluations = 0

    # --- the values at z -----------------------------------------------------------------

    def parameters(self, z: np.ndarray) -> dict[str, float]:
        """All values with the fitted ones at ``z``."""
        v = dict(self.values)
        for c, zi in zip(self.coords, z):
            v[c.name] = c.value(float(zi))
        if self.v_impact_tracks_v0 and "v_impact" not in self.names:
            v["v_impact"] = v["v0"]
        return v

    def with_v0(self, v: dict[str, float], v0: float) -> dict[str, float]:
        """``v`` with the touchdown velocity ``v0`` [m/s] (and the impact velocity following it)."""
        out = dict(v, v0=v0)
        if self.v_impact_tracks_v0 and "v_impact" not in self.names:
            out["v_impact"] = v0
        return out

    def own(self, v: dict[str, float], at: StanceAt) -> dict[str, float]:
        """``v`` with what stance ``at`` has of its own: its touchdown velocity and leg angles."""
        if self.unknowns.fit_v0:
            v = self.with_v0(v, at.values["v0"])
        if self.unknowns.fit_leg:
            v = dict(v, theta1_start=at.values["theta1_start"], theta1_end=at.values["theta1_end"])
        return v

    def mass_given(self, s: StanceWindow) -> bool:
        """The stance's body mass is known and sets M_max (M_max not fitted)."""
        return s.body_mass_kg is not None and "M_max" not in self.names

    def stance_values(self, s: StanceWindow, v: dict[str, float]) -> dict[str, float]:
        """The values one stance runs with: its recording's body mass sets M_max (unless fitted)."""
        if not self.mass_given(s):
            return v
        return dict(v, M_max=s.body_mass_kg - v["m_p"])

    def touchdown_velocities(self, z: np.ndarray) -> np.ndarray:
        """The v0 [m/s] each stance starts with at ``z``."""
        if not self.unknowns.fit_v0:
            return np.full(len(self.stances), self.parameters(z)["v0"])
        return self.unknowns.touchdown_m_s(z)

    def stances_T(self, z: np.ndarray) -> np.ndarray:
        """Each stance's duration T [s] at ``z`` (the estimate plus the fitted change)."""
        return np.array([b.T for b in self._base]) + self.unknowns.nuisance_s(z)[1]

    def stances_at(self, z: np.ndarray) -> Iterator[StanceAt]:
        """Each stance with its values and nuisances at ``z``."""
        z = np.asarray(z, dtype=float)
        v = self.parameters(z)
        shifts, dTs = self.unknowns.nuisance_s(z)
        v0s = self.touchdown_velocities(z)
        coms = self.unknowns.com_amplitudes(z)
        legs = self.unknowns.leg_angles_rad(z) if self.unknowns.fit_leg else None
        masses = self.unknowns.masses_kg(z, self.stances)
        for k, s in enumerate(self.stances):
            vk = self.with_v0(v, float(v0s[k]))
            if legs is not None:
                vk.update(theta1_start=float(legs[k, 0]), theta1_end=float(legs[k, 1]))
            yield StanceAt(k, s.at_mass(masses[k]) if masses[k] is not None else s, vk, shifts[k], dTs[k], coms[k])

    # --- one stance's simulation ---------------------------------------------------------

    def _model(self, s: StanceWindow, v: dict[str, float], T: float, mode: str | None = None,
               shift: float = 0.0, com: np.ndarray | None = None) -> _StanceModel:
        v = self.stance_values(s, v)
        reach = float(np.max(s.tau)) + s.shift_bound_s + float(np.max(sample_width(s)))
        n = int(math.floor(reach / self.dt)) + 3   # grid k dt covers every shifted sample interval
        inp = s.inputs(T, v["theta1_start"], v["theta1_end"], shift, com, v["g"])
        # H_ref at the touchdown angle (the table of a measured share starts before the model's start)
        p = simulation.parameter_vector(v, float(np.interp(0.0, inp.time, inp.theta1)), self.lib, mode or self.mode)
        return _StanceModel(s, n, T, inp.stages(self.dt, n), p)

    def _model_at(self, at: StanceAt) -> _StanceModel:
        """The stance's model; a weight share from the other plate keeps to the recording's clock,
        so it moves against the model when the model's start shifts, and it changes with a fitted
        body mass (:meth:`StanceWindow.at_mass`)."""
        base = self._base[at.k]
        moved = (at.shift_s != 0.0 or at.stance is not base.stance) and base.stance.share is not None
        if at.dT_s == 0.0 and not self._geometry_fitted and not moved and not np.any(at.com):
            vs = self.stance_values(at.stance, at.values)
            p = base.p.copy()
            for i, name in self._p_index:
                p[i] = vs[name]
            return _StanceModel(base.stance, base.n, base.T, base.stages, p)
        return self._model(at.stance, at.values, base.T + at.dT_s, shift=at.shift_s, com=at.com)

    def run(self, at: StanceAt, sens: bool = False) -> StanceRun:
        """The stance's force on the model grid, zero after a divergence, and with ``sens`` its
        sensitivities, None where they are not finite (the caller then differences the plain
        runner: the force itself is the plain runner's, bit for bit)."""
        model = self._model_at(at)
        grid = SampleIntervals.locate(at.stance.tau - at.shift_s, self.widths[at.k], model.n, self.dt)
        x0 = simulation.initial_state(at.values["v0"])
        if sens:
            _, Y, dY, done = self.lib.run_sens(x0, model.p, model.stages, self.dt, simulation.BOUND, self.mode,
                                               columns=tuple(self.sens))
            dF = dY[:, self.i_force, :]
        else:
            _, Y, done = self.lib.run(x0, model.p, model.stages, self.dt, simulation.BOUND, self.mode,
                                      self.rolling)
            dF = None
        F = Y[:, self.i_force]
        bad = ~np.isfinite(F)
        stop = min(max(done, 0), int(np.argmax(bad)) if bad.any() else len(F))
        inside = np.arange(len(F)) < stop
        F = np.where(inside, F, 0.0)   # a diverged run contributes no force
        if dF is not None:
            if not np.all(np.isfinite(dF[inside]) & (np.abs(dF[inside]) < SENSITIVITY_LIMIT)):
                return StanceRun(model, grid, F, None)
            dF = np.where(inside[:, None], dF, 0.0)
        return StanceRun(model, grid, F, dF)

    # --- the model force -----------------------------------------------------------------

    def simulate(self, z: np.ndarray, sens: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
        """Model force at all samples (m,) and, with ``sens``, its Jacobian in z (m, n_z)."""
        z = np.asarray(z, dtype=float)
        use_sens = sens and self.has_sens
        forces, jacs = [], []
        for at in self.stances_at(z):
            run = self.run(at, use_sens)
            f = run.grid.mean(run.F)
            forces.append(f)
            if sens:
                jacs.append(stance_rows(self, at, run, f, z))
        self.evaluations += 1
        f = np.concatenate(forces)
        return (f, np.vstack(jacs)) if sens else (f, None)

    def force(self, z: np.ndarray) -> np.ndarray:
        """The simulated force at the samples, from the runner the fit uses."""
        return self.simulate(z, sens=False)[0]

    def dense_force(self, z: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
        """Per stance: the model's time grid (absolute time of the recording [s]) and its force."""
        out = []
        for at in self.stances_at(z):
            run = self.run(at)
            s = at.stance
            t = s.heel_strike_s + at.shift_s + np.arange(run.model.n) * self.dt
            keep = t <= s.heel_strike_s + float(np.max(s.tau))
            out.append((t[keep], run.F[keep]))
        return out

    def smoothing_difference(self, z: np.ndarray) -> dict:
        """Smooth against sharp (the paper's tangent mode) simulated force at ``z``, on the model
        grid over each fitted stance window: the largest difference [N] and in % of the peak."""
        worst, peak, where = 0.0, 0.0, None
        for at in self.stances_at(z):
            s, v, shift = at.stance, at.values, float(at.shift_s)
            T = self._base[at.k].T + at.dT_s
            smooth = self._model(s, v, T, shift=shift, com=at.com)
            sharp = self._model(s, v, T, self.sharp_mode, shift=shift, com=at.com)
            x0 = simulation.initial_state(v["v0"])
            F_s = self.lib.run(x0, smooth.p, smooth.stages, self.dt, simulation.BOUND, self.mode)[1][:, self.i_force]
            F_t = self.lib.run(x0, sharp.p, sharp.stages, self.dt, simulation.BOUND, self.sharp_mode)[1][:, self.i_force]
            t = np.arange(smooth.n) * self.dt
            inside = (t >= float(np.min(s.tau)) - at.shift_s) & (t <= float(np.max(s.tau)) - at.shift_s)
            d = np.abs(F_s - F_t)[inside]
            if not d.size:
                continue
            peak = max(peak, float(np.max(F_t[inside])))
            if float(np.max(d)) > worst:
                worst = float(np.max(d))
                where = {"stance": s.number, "file": s.source,
                         "time_after_heel_strike_s": float(t[inside][np.argmax(d)])}
        return {"max_abs_difference_N": worst, "max_difference_pct_of_peak": 100.0 * worst / peak if peak else 0.0,
                "where": where}

    # --- least squares -------------------------------------------------------------------

    def _evaluate(self, z: np.ndarray, jacobian: bool) -> tuple[np.ndarray, np.ndarray | None]:
        """The scaled residuals at z, and with ``jacobian`` their Jacobian: the residuals alone from
        the fast runner (trial points the optimizer rejects need no more), both from the
        sensitivity runner, whose outputs are the fast runner's bit for bit."""
        key = np.asarray(z, dtype=float).tobytes()
        if self._cache is None or self._cache[0] != key or (jacobian and self._cache[2] is None):
            with np.errstate(over="ignore", invalid="ignore"):
                f, J = self.simulate(np.asarray(z, dtype=float), sens=jacobian)
                Jw = None if J is None else np.vstack((
                    np.nan_to_num(J * self.weights[:, None], nan=0.0, posinf=0.0, neginf=0.0), self.prior_rows))
                self._cache = (key, self._with_prior(self._scaled(f), z), Jw)
        return self._cache[1], self._cache[2]

    def _prior_rows(self) -> np.ndarray:
        """(rows, n_z): the residual rows that hold each stance's fitted shift and duration change to
        the detected heel strike and toe-off, ``nuisance / sd`` (``StanceWindow.shift_sd_s``,
        ``duration_sd_s``; none where the sd is 0 or without nuisances), and each fitted body mass to
        the value given, ``(m - m_given) / sd``. They are measurements: the detector's, of the
        stance's edges, and the scale's."""
        layout = self.unknowns
        rows = [np.eye(layout.n_z)[layout.mass_offset + j] for j in range(layout.n_masses)]
        if layout.nuisance:
            for k, st in enumerate(self.stances):
                for what, sd in ((SHIFT, st.shift_sd_s), (DURATION, st.duration_sd_s)):
                    if sd > 0:
                        row = np.zeros(layout.n_z)
                        row[layout.index(k, what)] = NUISANCE_UNIT_S / sd
                        rows.append(row)
        return np.array(rows).reshape(len(rows), layout.n_z)

    def _with_prior(self, r: np.ndarray, z: np.ndarray) -> np.ndarray:
        """The samples' scaled residuals followed by the prior rows' (:meth:`_prior_rows`)."""
        return np.concatenate((r, self.prior_rows @ np.asarray(z, dtype=float)))

    @property
    def samples(self) -> int:
        """The measured samples (the residuals' first entries; the prior rows follow)."""
        return self.measured.size

    def residuals(self, z: np.ndarray) -> np.ndarray:
        """(f - measured) / sigma at ``z``, then the prior rows' (cached with the Jacobian of the same point)."""
        return self._evaluate(z, False)[0]

    def jacobian(self, z: np.ndarray) -> np.ndarray:
        """The Jacobian of :meth:`residuals` at ``z`` (m, n_z)."""
        return self._evaluate(z, True)[1]

    def fast_residuals(self, z: np.ndarray) -> np.ndarray:
        """The scaled residuals from the runner without sensitivities."""
        with np.errstate(over="ignore", invalid="ignore"):
            return self._with_prior(self._scaled(self.simulate(np.asarray(z, dtype=float), sens=False)[0]), z)

    def _scaled(self, f: np.ndarray) -> np.ndarray:
        """(f - measured) / sigma, a diverged run's NaN and inf as large finite residuals."""
        r = (f - self.measured) * self.weights
        return np.nan_to_num(r, nan=1e6, posinf=1e6, neginf=-1e6)

    def fast_cost(self, z: np.ndarray) -> float:
        """0.5 |r|^2 from the runner without sensitivities (ranking of starts, interval checks)."""
        r = self.fast_residuals(z)
        return 0.5 * float(r @ r)

    def fd_jacobian(self, z: np.ndarray, columns: np.ndarray, base: np.ndarray | None = None) -> np.ndarray:
        """Forward differences of :meth:`fast_residuals` in the given coordinates (profile
        likelihood: one plain run per column, cheaper than the sensitivity runner's 10 columns)."""
        z = np.asarray(z, dtype=float)
        r0 = self.fast_residuals(z) if base is None else base
        lo, hi = self.z_bounds()
        J = np.empty((r0.size, len(columns)))
        for j, c in enumerate(columns):
            h = FD_STEP if z[c] + FD_STEP <= hi[c] else -FD_STEP
            zp = z.copy()
            zp[c] += h
            J[:, j] = (self.fast_residuals(zp) - r0) / h
        return J

    def z_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Bounds of every coordinate (the parameters', then the nuisances' in their units, then the
        fitted body masses' in their standard uncertainties)."""
        return self.unknowns.bounds([c.z_bounds() for c in self.coords], self.stances,
                                    [self.com_bounds(s) for s in self.stances], self.values["m_p"])

    def fitted_inputs(self) -> list[FittedInput]:
        """The body masses fitted with their stated uncertainty as a prior (one per recording that
        states it; :class:`footsim.fitting.fixed_inputs.FittedInput`)."""
        layout, out = self.unknowns, []
        several = len({t.source for t in self.stances}) > 1
        for j in range(layout.n_masses):
            k = layout.mass_of.index(j)
            s = self.stances[k]
            out.append(FittedInput(recording_label("body_mass", s.source, several), float(s.body_mass_kg), float(s.mass_sd_kg), "kg", s.mass_sd_source,
                                   layout.mass_index(k)))
        return out

    def _com_static(self, s: StanceWindow) -> np.ndarray:
        """A stance's centre-of-mass amplitudes of the quasi-static force (:func:`footsim.fitting.com.static_amplitudes`)."""
        if not self.unknowns.com_terms:
            return np.zeros(0)
        v = self.stance_values(s, self.values)
        t, w = s.weight_share(s.duration_s, unclipped=True)
        weight = simulation.body_weight(v)
        return com_mod.static_amplitudes(s.tau, s.force, np.interp(s.tau, t, w), s.duration_s, weight, v["g"],
                                         self.unknowns.com_terms)

    def com_bounds(self, s: StanceWindow) -> tuple[np.ndarray, np.ndarray]:
        """The ranges [m/s^2] of a stance's centre-of-mass amplitudes (:func:`footsim.fitting.com.bounds`)."""
        return com_mod.bounds(s.duration_s, self.unknowns.com_terms, self.values["g"])

    def start(self, z_params: np.ndarray) -> np.ndarray:
        """A full z from the parameters' coordinates (no shift, no duration change, the preset's v0,
        the centre-of-mass amplitudes of the quasi-static force)."""
        return self.unknowns.start(z_params, self.values["v0"], self.com_start,
                                   (self.values["theta1_start"], self.values["theta1_end"]))

    def moved(self, stances: list[StanceWindow], values: dict[str, float]) -> FitProblem:
        """The same problem (names, options, layout of ``z``) over other stances and values: a
        fixed input moved (:mod:`footsim.fitting.fixed_inputs`)."""
        return FitProblem(stances, values, self.names, self.lib, **self._options)

    def copy(self) -> FitProblem:
        """An independent problem (own cache and counters) for another thread."""
        other = object.__new__(FitProblem)
        other.__dict__.update(self.__dict__)
        other._cache = None
        other.evaluations = 0
        return other
