"""The weighted least-squares problem of the identification: residuals and Jacobian in ``z``.

    problem = FitProblem(stances, values, ["E", "K_T"], lib)     # stances from footsim.fitting.stance_windows
    r, J = problem.residuals(z), problem.jacobian(z)          # z: coordinates, then nuisances

``z`` holds the fitted parameters' coordinates (:mod:`footsim.fitting.coordinates`), then per stance the
shift of the model's start and the change of its duration (both in ms) and its touchdown velocity
``v0`` (in 0.1 m/s; shared and fitted like a parameter with ``--fit v0``), then, with
``com_harmonics`` K > 0, its 2 K amplitudes of the centre-of-mass extension (m/s^2, :mod:`footsim.fitting.com`). Each measured sample is
compared with the model's mean over the sample's interval (docs/identification.md, "The heel strike"):
transients shorter than a sample cannot hide between samples, and the samples move continuously
with the model's start. Jacobian columns are exact (``footsim_run_sens``) for the manifest's
sensitivity parameters, forward differences of ``footsim_run`` otherwise and for the durations;
the shift's column is exact too (the difference of the force at the ends of each interval).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from footsim.fitting import com as com_mod
from footsim.fitting.coordinates import Coordinate, coordinates
from footsim.fitting.stance_windows import StanceWindow
from footsim.model import params, simulation
from footsim.model.library import Library, load

FORCE = "contact_force_N"
FD_STEP = 1e-6
SENSITIVITY_LIMIT = 1e15
"""[N per unit of a parameter] beyond this a sensitivity has blown up: the stance's Jacobian is then
taken by forward differences (the sensitivities turn NaN where the contact opens in mid-stance)."""
NUISANCE_UNIT_S = 1e-3
"""The heel-strike shifts and duration changes are fitted in milliseconds."""
V0_UNIT = 0.1
"""[m/s] the touchdown velocities are fitted in units of 0.1 m/s ..."""
V0_MAX = 1.0
"""[m/s] ... within [0, 1 m/s] (walking heels touch down at 0.05-0.5 m/s)."""
DURATION_FD_S = 5e-5
"""[s] forward-difference step of the duration columns."""
SHIFT_FD_S = 5e-6
"""[s] forward-difference step of the shift column of a stance with a measured weight share."""
COM_FD = 1e-4
"""[m/s^2] forward-difference step of the centre-of-mass amplitudes' columns."""


@dataclass
class _StanceModel:
    """One stance's simulation at given values and duration: stages and parameter vector."""

    stance: StanceWindow
    n: int
    T: float
    stages: np.ndarray
    p: np.ndarray


@dataclass(frozen=True)
class _Window:
    """Where each sample's interval [a, b] lies on the model grid (model time, s)."""

    ja: np.ndarray
    fa: np.ndarray
    jb: np.ndarray
    fb: np.ndarray
    a: np.ndarray
    b: np.ndarray
    width: np.ndarray


class FitProblem:
    """The weighted least-squares problem of one or several stances (module docstring)."""

    def __init__(self, stances: list[StanceWindow], values: dict[str, float], names,
                 lib: Library | None = None, nuisance: bool = True, smooth: bool = True,
                 bounds: dict[str, tuple[float, float, bool]] | None = None, exact: bool = True,
                 com_harmonics: int = 0) -> None:
        self.lib = lib or load()
        self.values = dict(values)
        self.values.setdefault("v_impact", self.values["v0"])
        self.v_impact_tracks_v0 = "v_impact" not in values
        self.coords: list[Coordinate] = coordinates(list(names), self.values, bounds)
        self.names = [c.name for c in self.coords]
        self.stances = stances
        self.nuisance = nuisance and all(s.shift_bound_s > 0 and s.duration_bound_s > 0 for s in stances)
        self.n_params = len(self.coords)
        self.fit_v0 = self.nuisance and "v0" not in self.names   # touchdown velocity of each stance
        self.com_terms = 2 * int(com_harmonics)   # amplitudes per stance
        self._com_offset = (3 if self.fit_v0 else 2) if self.nuisance else 0
        self.per_stance = self._com_offset + self.com_terms
        self.n_z = self.n_params + self.per_stance * len(stances)
        self.rolling = params.CHOICES["rolling"][int(self.values.get("rolling", 0))]
        self.sharp_mode = simulation.mode(self.values)
        # the fit runs the smooth contact (smooth maxima in the contact law) in place of the
        # tangent point with the exact rolling; ``smooth=False``: the contact law as simulated
        self.smooth = smooth and self.sharp_mode == "tangent" and self.rolling == "exact"
        self.mode = "smooth" if self.smooth else self.sharp_mode
        self.has_sens = self.mode in self.lib.manifest.sensitivity_modes and self.rolling == "exact"
        manifest = self.lib.manifest
        self.i_force = manifest.outputs.index(FORCE)
        # exact columns from run_sens; exact=False: forward differences for every column (the benchmark's)
        self.exact = [exact and self.has_sens and n in manifest.sensitivity_parameters for n in self.names]
        # the directions run_sens takes: the fitted parameters, and M_max with m_p (with the body mass
        # given, M_max = body mass - m_p moves with m_p)
        self.sens = [n for n, e in zip(self.names, self.exact) if e]
        if "m_p" in self.sens and "M_max" not in self.sens:
            self.sens.append("M_max")
        self.dt = self.values["dt"]
        self.weights = np.concatenate([np.full(s.tau.size, 1.0 / s.sigma) for s in stances])
        self.measured = np.concatenate([s.force for s in stances])
        self.widths = [_sample_width(s) for s in stances]
        self._p_index = [(i, n) for i, n in enumerate(manifest.parameters) if n in self.values and n != "H_ref"]
        self._geometry_fitted = any(n in ("theta1_start", "theta1_end") for n in self.names)
        self._base = [self._model(s, self.values, s.duration_s) for s in stances]
        self.com_start = np.array([self._com_static(s) for s in stances]).reshape(len(stances), self.com_terms)
        self._cache: tuple[bytes, np.ndarray, np.ndarray] | None = None
        self.evaluations = 0

    # --- the simulation ------------------------------------------------------------------

    def _mass_given(self, s: StanceWindow) -> bool:
        return s.body_mass_kg is not None and "M_max" not in self.names

    def stance_values(self, s: StanceWindow, v: dict[str, float]) -> dict[str, float]:
        """The values one stance runs with: its recording's body mass sets M_max (unless fitted)."""
        if not self._mass_given(s):
            return v
        return dict(v, M_max=s.body_mass_kg - v["m_p"])

    def _model(self, s: StanceWindow, v: dict[str, float], T: float, mode: str | None = None,
               shift: float = 0.0, com: np.ndarray | None = None) -> _StanceModel:
        v = self.stance_values(s, v)
        reach = float(np.max(s.tau)) + s.shift_bound_s + float(np.max(_sample_width(s)))
        n = int(math.floor(reach / self.dt)) + 3   # grid k dt covers every shifted sample interval
        inp = s.inputs(T, v["theta1_start"], v["theta1_end"], shift, com, v["g"])
        # H_ref at the touchdown angle (the table of a measured share starts before the model's start)
        p = simulation.parameter_vector(v, float(np.interp(0.0, inp.time, inp.theta1)), self.lib, mode or self.mode)
        return _StanceModel(s, n, T, inp.stages(self.dt, n), p)

    def _model_at(self, k: int, v: dict[str, float], dT: float, shift: float = 0.0,
                  com: np.ndarray | None = None) -> _StanceModel:
        """The stance's model; a weight share from the other plate keeps to the recording's clock,
        so it moves against the model when the model's start shifts."""
        base = self._base[k]
        moved = shift != 0.0 and base.stance.share is not None
        if dT == 0.0 and not self._geometry_fitted and not moved and (com is None or not np.any(com)):
            vs = self.stance_values(base.stance, v)
            p = base.p.copy()
            for i, name in self._p_index:
                p[i] = vs[name]
            return _StanceModel(base.stance, base.n, base.T, base.stages, p)
        return self._model(base.stance, v, base.T + dT, shift=shift, com=com)

    def parameters(self, z: np.ndarray) -> dict[str, float]:
        """All values with the fitted ones at ``z``."""
        v = dict(self.values)
        for c, zi in zip(self.coords, z):
            v[c.name] = c.value(float(zi))
        if self.v_impact_tracks_v0 and "v_impact" not in self.names:
            v["v_impact"] = v["v0"]
        return v

    def nuisance_s(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Heel-strike shifts and duration changes [s] of the stances at ``z``."""
        if not self.nuisance:
            zero = np.zeros(len(self.stances))
            return zero, zero
        rest = np.asarray(z[self.n_params:], dtype=float)
        return rest[0::self.per_stance] * NUISANCE_UNIT_S, rest[1::self.per_stance] * NUISANCE_UNIT_S

    def touchdown_velocities(self, z: np.ndarray) -> np.ndarray:
        """The v0 [m/s] each stance starts with at ``z``."""
        if not self.fit_v0:
            return np.full(len(self.stances), self.parameters(z)["v0"])
        return np.asarray(z[self.n_params + 2::self.per_stance], dtype=float) * V0_UNIT

    def stances_T(self, z: np.ndarray) -> np.ndarray:
        """Each stance's duration T [s] at ``z`` (the estimate plus the fitted change)."""
        return np.array([b.T for b in self._base]) + self.nuisance_s(z)[1]

    def com_amplitudes(self, z: np.ndarray) -> np.ndarray:
        """(stances, com_terms): each stance's centre-of-mass amplitudes [m/s^2] at ``z``."""
        rest = np.asarray(z[self.n_params:], dtype=float).reshape(len(self.stances), self.per_stance)
        return rest[:, self._com_offset:]

    def nuisance_index(self, k: int, what: int) -> int:
        """The z index of stance k's shift (0), duration change (1) or touchdown velocity (2)."""
        return self.n_params + self.per_stance * k + what

    def com_index(self, k: int, j: int) -> int:
        """The z index of stance k's centre-of-mass amplitude j (0-based)."""
        return self.n_params + self.per_stance * k + self._com_offset + j

    def _with_v0(self, v: dict[str, float], v0: float) -> dict[str, float]:
        out = dict(v, v0=v0)
        if self.v_impact_tracks_v0 and "v_impact" not in self.names:
            out["v_impact"] = v0
        return out

    def _run(self, model: _StanceModel, v: dict[str, float], sens: bool
             ) -> tuple[np.ndarray, np.ndarray | None]:
        """Force on the model grid (n,), zero after a divergence, and its sensitivities
        (n, n_sens), None where they are not finite (the caller then differences the plain runner:
        the force itself is the plain runner's, bit for bit)."""
        x0 = simulation.initial_state(v["v0"])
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
                return F, None
            dF = np.where(inside[:, None], dF, 0.0)
        return F, dF

    def _window(self, k: int, model: _StanceModel, shift: float) -> _Window:
        """Each sample's interval [tau - w/2, tau + w/2] in model time, located on the grid."""
        w = self.widths[k]
        a = model.stance.tau - shift - w / 2
        b = a + w
        top = (model.n - 1) * self.dt

        def locate(t):
            pos = np.clip(t, 0.0, top) / self.dt
            j = np.minimum(np.floor(pos).astype(int), model.n - 2)
            return j, pos - j

        ja, fa = locate(a)
        jb, fb = locate(b)
        return _Window(ja, fa, jb, fb, a, b, w)

    def _mean(self, F: np.ndarray, win: _Window) -> np.ndarray:
        """Mean over each sample's interval of the piecewise-linear model force (zero before its
        start); ``F`` (n,) or (n, k)."""
        F = np.asarray(F, dtype=float)
        C = np.concatenate([np.zeros((1,) + F.shape[1:]), np.cumsum(0.5 * (F[1:] + F[:-1]), axis=0)]) * self.dt

        def integral(j, f, t):
            f = f.reshape(f.shape + (1,) * (F.ndim - 1))
            val = C[j] + self.dt * (F[j] * f + (F[j + 1] - F[j]) * f * f / 2)
            return np.where((t >= 0.0).reshape(f.shape), val, 0.0)

        width = win.width.reshape(win.width.shape + (1,) * (F.ndim - 1))
        return (integral(win.jb, win.fb, win.b) - integral(win.ja, win.fa, win.a)) / width

    def _at(self, F: np.ndarray, j: np.ndarray, f: np.ndarray, t: np.ndarray) -> np.ndarray:
        """The piecewise-linear model force at model times ``t`` (zero before its start)."""
        return np.where(t >= 0.0, (1.0 - f) * F[j] + f * F[j + 1], 0.0)

    def _stance_force(self, k: int, v: dict[str, float], shift: float, dT: float, sens: bool,
                      com: np.ndarray | None = None):
        model = self._model_at(k, v, dT, shift, com)
        win = self._window(k, model, shift)
        F, dF = self._run(model, v, sens)
        return model, win, F, dF

    def simulate(self, z: np.ndarray, sens: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
        """Model force at all samples (m,) and, with ``sens``, its Jacobian in z (m, n_z)."""
        z = np.asarray(z, dtype=float)
        v_all = self.parameters(z)
        shifts, dTs = self.nuisance_s(z)
        v0s = self.touchdown_velocities(z)
        coms = self.com_amplitudes(z)
        use_sens = sens and self.has_sens
        forces, jacs = [], []
        fd = [i for i in range(self.n_params) if not self.exact[i]] if sens else []
        for k in range(len(self.stances)):
            v = self._with_v0(v_all, float(v0s[k]))
            com = coms[k]
            model, win, F, dF = self._stance_force(k, v, shifts[k], dTs[k], use_sens, com)
            f = self._mean(F, win)
            forces.append(f)
            if not sens:
                continue
            J = np.zeros((f.size, self.n_z))
            exact = [i for i in range(self.n_params) if self.exact[i]] if dF is not None else []
            fd_k = fd if dF is not None or not use_sens else list(range(self.n_params))
            if exact:
                cols = [self.sens.index(self.coords[i].name) for i in exact]
                scale = np.array([self.coords[i].dvalue_dz(float(z[i])) for i in exact])
                dFz = dF[:, cols]
                if self._mass_given(self.stances[k]) and "m_p" in self.names and "M_max" in self.sens:
                    # the body mass is given: M_max = body mass - m_p moves with m_p
                    j = [self.coords[i].name for i in exact].index("m_p")
                    dFz = dFz.copy()
                    dFz[:, j] -= dF[:, self.sens.index("M_max")]
                J[:, exact] = self._mean(dFz, win) * scale
            base = f   # the sensitivity runner's force is the fast runner's, bit for bit
            for i in fd_k:
                zp = z.copy()
                zp[i] += FD_STEP
                vp = self.parameters(zp)
                if self.fit_v0:
                    vp = self._with_v0(vp, v["v0"])
                fp = self._mean(self._stance_force(k, vp, shifts[k], dTs[k], False, com)[2], win)
                J[:, i] = (fp - base) / FD_STEP
            if self.nuisance and self.stances[k].share is None:
                # d/ds of the mean of F over [a - s, b - s] is -(F(b - s) - F(a - s)) / width
                ends = self._at(F, win.jb, win.fb, win.b) - self._at(F, win.ja, win.fa, win.a)
                J[:, self.nuisance_index(k, 0)] = -ends / win.width * NUISANCE_UNIT_S
            elif self.nuisance:   # the measured weight share stays put: differences
                _, w1, F1, _ = self._stance_force(k, v, shifts[k] + SHIFT_FD_S, dTs[k], False, com)
                J[:, self.nuisance_index(k, 0)] = (self._mean(F1, w1) - base) / SHIFT_FD_S * NUISANCE_UNIT_S
            if self.nuisance:
                _, w2, F2, _ = self._stance_force(k, v, shifts[k], dTs[k] + DURATION_FD_S, False, com)
                J[:, self.nuisance_index(k, 1)] = (self._mean(F2, w2) - base) / DURATION_FD_S * NUISANCE_UNIT_S
            if self.fit_v0:
                vh = self._with_v0(v, v["v0"] + FD_STEP * V0_UNIT)
                F3 = self._stance_force(k, vh, shifts[k], dTs[k], False, com)[2]
                J[:, self.nuisance_index(k, 2)] = (self._mean(F3, win) - base) / FD_STEP
            for j in range(self.com_terms):
                cp = com.copy()
                cp[j] += COM_FD
                F4 = self._stance_force(k, v, shifts[k], dTs[k], False, cp)[2]
                J[:, self.com_index(k, j)] = (self._mean(F4, win) - base) / COM_FD
            jacs.append(J)
        self.evaluations += 1
        f = np.concatenate(forces)
        return (f, np.vstack(jacs)) if sens else (f, None)

    def force(self, z: np.ndarray) -> np.ndarray:
        """The simulated force at the samples, from the runner the fit uses."""
        return self.simulate(z, sens=False)[0]

    def dense_force(self, z: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
        """Per stance: the model's time grid (absolute time of the recording [s]) and its force."""
        z = np.asarray(z, dtype=float)
        v_all = self.parameters(z)
        shifts, dTs = self.nuisance_s(z)
        v0s = self.touchdown_velocities(z)
        coms = self.com_amplitudes(z)
        out = []
        for k, s in enumerate(self.stances):
            v = self._with_v0(v_all, float(v0s[k]))
            model, _, F, _ = self._stance_force(k, v, shifts[k], dTs[k], False, coms[k])
            t = s.heel_strike_s + shifts[k] + np.arange(model.n) * self.dt
            keep = t <= s.heel_strike_s + float(np.max(s.tau))
            out.append((t[keep], F[keep]))
        return out

    def smoothing_difference(self, z: np.ndarray) -> dict:
        """Smooth against sharp (the paper's tangent mode) simulated force at ``z``, on the model
        grid over each fitted stance window: the largest difference [N] and in % of the peak."""
        z = np.asarray(z, dtype=float)
        v_all = self.parameters(z)
        shifts, dTs = self.nuisance_s(z)
        v0s = self.touchdown_velocities(z)
        coms = self.com_amplitudes(z)
        worst, peak, where = 0.0, 0.0, None
        for k, s in enumerate(self.stances):
            v = self._with_v0(v_all, float(v0s[k]))
            T = self._base[k].T + dTs[k]
            smooth = self._model(s, v, T, shift=float(shifts[k]), com=coms[k])
            sharp = self._model(s, v, T, self.sharp_mode, shift=float(shifts[k]), com=coms[k])
            x0 = simulation.initial_state(v["v0"])
            F_s = self.lib.run(x0, smooth.p, smooth.stages, self.dt, simulation.BOUND, self.mode)[1][:, self.i_force]
            F_t = self.lib.run(x0, sharp.p, sharp.stages, self.dt, simulation.BOUND, self.sharp_mode)[1][:, self.i_force]
            t = np.arange(smooth.n) * self.dt
            inside = (t >= float(np.min(s.tau)) - shifts[k]) & (t <= float(np.max(s.tau)) - shifts[k])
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
                Jw = None if J is None else np.nan_to_num(J * self.weights[:, None], nan=0.0, posinf=0.0, neginf=0.0)
                self._cache = (key, self._scaled(f), Jw)
        return self._cache[1], self._cache[2]

    def residuals(self, z: np.ndarray) -> np.ndarray:
        return self._evaluate(z, False)[0]

    def jacobian(self, z: np.ndarray) -> np.ndarray:
        return self._evaluate(z, True)[1]

    def fast_residuals(self, z: np.ndarray) -> np.ndarray:
        """The scaled residuals from the runner without sensitivities."""
        with np.errstate(over="ignore", invalid="ignore"):
            return self._scaled(self.simulate(np.asarray(z, dtype=float), sens=False)[0])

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
        """Bounds of every coordinate (the parameters', then the nuisances' in ms)."""
        b = [c.z_bounds() for c in self.coords]
        u = NUISANCE_UNIT_S
        for s in self.stances:
            if self.nuisance:
                up = s.duration_bound_s if s.duration_upper_s is None else s.duration_upper_s
                b += [(-s.shift_bound_s / u, s.shift_bound_s / u), (-s.duration_bound_s / u, up / u)]
                if self.fit_v0:
                    b.append((0.0, V0_MAX / V0_UNIT))
            b += list(zip(*self.com_bounds(s)))
        arr = np.array(b)
        return arr[:, 0], arr[:, 1]

    def _com_static(self, s: StanceWindow) -> np.ndarray:
        """A stance's centre-of-mass amplitudes of the quasi-static force (:func:`footsim.fitting.com.static_amplitudes`)."""
        if not self.com_terms:
            return np.zeros(0)
        v = self.stance_values(s, self.values)
        t, w = s.weight_share(s.duration_s, unclipped=True)
        weight = simulation.body_weight(v)
        return com_mod.static_amplitudes(s.tau, s.force, np.interp(s.tau, t, w), s.duration_s, weight, v["g"],
                                         self.com_terms)

    def com_bounds(self, s: StanceWindow) -> tuple[np.ndarray, np.ndarray]:
        """The ranges [m/s^2] of a stance's centre-of-mass amplitudes (:func:`footsim.fitting.com.bounds`)."""
        return com_mod.bounds(s.duration_s, self.com_terms, self.values["g"])

    def start(self, z_params: np.ndarray) -> np.ndarray:
        """A full z from the parameters' coordinates (no shift, no duration change, the preset's v0,
        the centre-of-mass amplitudes of the quasi-static force)."""
        rest = np.zeros((len(self.stances), self.per_stance))
        if self.fit_v0:
            rest[:, 2] = min(self.values["v0"], V0_MAX) / V0_UNIT
        rest[:, self._com_offset:] = self.com_start
        return np.concatenate((np.asarray(z_params, dtype=float), rest.ravel()))

    def copy(self) -> "FitProblem":
        """An independent problem (own cache and counters) for another thread."""
        other = object.__new__(FitProblem)
        other.__dict__.update(self.__dict__)
        other._cache = None
        other.evaluations = 0
        return other


def _sample_width(s: StanceWindow) -> np.ndarray:
    """The interval each sample stands for [s]: the stance's sampling interval, else the median
    spacing of its samples."""
    step = s.sample_interval_s
    if not step > 0:
        step = float(np.median(np.diff(s.tau))) if s.tau.size > 1 else 1e-3
    return np.full(s.tau.size, float(step))
