"""Identify stiffness and damping of the foot from a measured vertical ground reaction force.

The simulated contact force of one or several stances (:mod:`footsim.fit_inputs` defines the stance
windows, the samples, the noise level and the inputs ``M(t)``, ``theta1(t)``) is fitted to the
measured one by weighted nonlinear least squares with shared parameters:

    minimise  sum over stances s, samples k of  ((F_model(t_k; theta) - F_k) / sigma_s)^2

Parametrisation. Positive parameters (stiffnesses, moduli, masses, zeta, v0) are fitted as
``z = ln(theta / theta_ref)``, the others (Poisson ratios, restitution, g, leg angles) as
``z = (theta - theta_ref) / s`` with ``s`` a quarter of their range; each within physical bounds
(:data:`BOUNDS`). ``theta_ref`` is the preset's value.

Jacobian. For the differentiable parameters of the manifest the Jacobian is exact: the forward
sensitivities of the whole RK4 chain from the compiled ``footsim_run_sens`` (one call per stance
gives the force and its derivatives), interpolated to the measured times like the force itself.
Residuals and exact columns come from the same call. The few other columns use forward
differences of the fast runner ``footsim_run``: parameters without sensitivities (v0, g,
E_ground, nu_ground, theta1_start/end) and the stance duration; the heel-strike shift's column
is the time derivative of the simulated force. (The two runners compute the same force in the
current build; in builds whose sensitivity step cold-started Eq. 6 they landed on different roots
past the toe-arc switch, tens of newtons apart, one more reason why that part is not fitted.)

Optimiser, chosen by measurement (``runners/benchmark_identify.py``: one stance, 1000 samples,
E, K_T, K_theta and zeta from the preset, truth E x0.5, K_T x0.7, K_theta x1.3, zeta x0.6, 1 %
noise): ``scipy.optimize.least_squares`` (trust-region reflective ``trf``, a Gauss-Newton trust
region) fed with the exact Jacobian reached the optimum in 10 model evaluations, 0.16-0.26 s.
IPOPT through ``casadi.nlpsol`` on the same objective, with the exact gradient ``J^T r`` through a
``casadi.Callback`` and a limited-memory Hessian (there are no second derivatives), needed 66-168
evaluations and 1.2-3.7 s (7-18x) for the same cost, in three builds of the model. A Gauss-Newton
trust region uses what a least-squares problem offers (``J^T J`` is an excellent Hessian near a
small-residual optimum), handles the box bounds natively and leaves the Jacobian at the optimum
for the confidence intervals; so: ``trf``. Measured too, and worth knowing: ``trf`` with 2-point
differences over the fast runner ``footsim_run`` needed the same iterations (46 runs for the same
cost) and was 1.5-4x faster in wall time, also on the real recordings, because
``footsim_run_sens`` propagates all 10 sensitivity columns (one call costs about 15 plain runs).
The issue asks for the exact derivatives of the generated code, which also keep the intervals
free of difference errors; a sensitivity runner restricted to the fitted columns would close the
gap.

Robust start. The preset and a scrambled Sobol set of :data:`SCAN_POINTS` points in a box of
``theta_ref / 20 .. theta_ref x 20`` (within the bounds) are ranked by their cost with the fast
runner (about 3 ms a stance); ``trf`` runs from the :data:`STARTS` best distinct ones, two at a
time on two threads (the compiled calls release the GIL), and the lowest optimum wins; when the
first two optima agree within one unit of chi-square the third is skipped. A preset 5x too stiff
or too soft still finds the truth (tests/test_identify.py).

Confidence intervals. With ``J`` the Jacobian of the scaled residuals at the optimum (all fitted
coordinates including the nuisance parameters), ``m`` samples and ``n`` coordinates,
``cov(z) = s^2 (J^T J)^-1`` with ``s^2 = |r|^2 / (m - n)`` the reduced chi-square, so the
intervals do not depend on the absolute level of the noise estimate; the parameters' block of it
is reported (covariance and correlation of ``ln theta`` for log coordinates). 95 % intervals are
``z +- t_0.975 sqrt(cov_ii)`` mapped back (asymmetric, in log space for stiffness). A real foot is
never the model: its residuals are strongly correlated, and intervals that assume ``m``
independent samples are too narrow. So ``ci95_correlated_residuals`` also widens them by the AR(1)
variance inflation ``sqrt((1 + rho) / (1 - rho))`` for the residuals' lag-1 autocorrelation
``rho`` (when significant, ``rho > 2 / sqrt(m)``; for white measurement noise it is 1), and a
warning says so. A parameter is flagged as poorly determined when it correlates with another one
above 0.95, when its interval is wider than its value, or when it ends at a bound.

Switches. The fit runs the ``smooth`` contact mode of derive/ (``Problem(smooth=True)``, the
default for the tangent point with the exact rolling): the arc's centre, radius and K_H blended
across each junction over ``smooth_angle`` (preset 0.01 rad) with tanh weights, and
``max(delta, 0)``, ``max(F, 0)`` replaced by smooth maxima (derive/contact.py, eps 1e-13 m and
0.01 N), so that the Jacobian sees the roll onto the toe arc. Measured at the preset walk
(tests/test_smoothing.py): the smooth force is within 0.3 % of the peak (1.8 N of 621 N) of the
sharp one more than 10 ms from the toe-arc switch, and within 9 % of the peak (53 N) at it, where
the sharp model's force jumps with K_H and chatters (Eq. 6 has no root there). ``identified.json``
reports the smoothing and the largest smooth-minus-sharp difference over the fitted windows at the
optimum (``contact_smoothing``). Smoothing does not make the last 10 % of the stance fittable
against data from the sharp model: round trips (3 stances, 3000 samples, truth simulated with the
sharp model) gave K_theta -1.3 % with ``end_fraction`` 0.9 but -4.2 % with 1.0 (sharp fit: -1.4 %
and -1.3 %), so the window keeps its default 0.9.
"""
from __future__ import annotations

import math
import time as _time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

import numpy as np
from scipy import optimize, stats
from scipy.stats import qmc

from footsim import simulation
from footsim.errors import InputError
from footsim.fit_inputs import Stance
from footsim.library import Library, load
from footsim import params as params_mod
from footsim.params import units as param_units
from footsim.readers import Recording

FIT_DEFAULT = ("E", "K_T", "K_theta", "zeta")
FORCE = "contact_force_N"

BOUNDS: dict[str, tuple[float, float, bool]] = {
    # name: (lower, upper, log space)
    "m_p": (0.2, 10.0, True),
    "M_max": (10.0, 300.0, True),
    "M_min": (0.01, 20.0, True),
    "g": (9.7, 9.9, False),
    "E": (1e5, 1e10, True),           # soft foam (0.1 MPa) to hard plastics (10 GPa)
    "nu": (0.0, 0.499, False),
    "E_ground": (1e6, 1e12, True),
    "nu_ground": (0.0, 0.499, False),
    "K_T": (1e4, 1e8, True),          # [N/m] very soft shock pylon to rigid
    "K_theta": (10.0, 1e5, True),     # [N m/rad]
    "zeta": (1e-3, 5.0, True),
    "restitution": (0.05, 1.0, False),
    "v_impact": (1e-3, 10.0, True),
    "v0": (1e-3, 2.0, True),          # [m/s] stance setting: initial velocity (FD column)
    "theta1_start": (0.0, 0.8, False),
    "theta1_end": (-0.9, 0.0, False),
}
NOT_FITTABLE = {
    "law": "a discrete choice of damping law",
    "n_spheres": "a discrete number",
    "H_ref": "derived from the sole and theta1_start",
    "T": "taken from the recording's stance",
    "dt": "the integration step",
    "rolling": "a choice of the rolling form",
    "junction": "a choice of the contact law at the arc junctions",
}
SCAN_POINTS = 32
SCAN_DECADE = math.log(20.0)
STARTS = 3
FD_STEP = 1e-6
MAX_NFEV = 100
FTOL = 1e-6
"""Relative change of the cost that ends a start; 1e-6 of a cost of m/2 is far below one unit of
chi-square, the scale on which optima differ statistically."""
XTOL = 1e-6
CORRELATION_WARN = 0.95
CORRELATION_INFLATION_WARN = 4.0
OPTIMIZER = "scipy.optimize.least_squares(method='trf') with the exact Jacobian of footsim_run_sens"


@dataclass(frozen=True)
class Coordinate:
    """One fitted parameter: its bounds and the map z <-> value."""

    name: str
    unit: str
    log: bool
    lower: float
    upper: float
    ref: float
    scale: float  # linear coordinates: value = ref + scale z

    def value(self, z: float) -> float:
        return self.ref * math.exp(z) if self.log else self.ref + self.scale * z

    def z(self, value: float) -> float:
        return math.log(value / self.ref) if self.log else (value - self.ref) / self.scale

    def dvalue_dz(self, z: float) -> float:
        return self.value(z) if self.log else self.scale

    def z_bounds(self) -> tuple[float, float]:
        return self.z(self.lower), self.z(self.upper)


def coordinates(names: list[str], values: dict[str, float], lib: Library | None = None) -> list[Coordinate]:
    """Check the names of ``--fit`` and build their coordinates around the preset's values."""
    if not names:
        raise InputError("--fit: give at least one parameter name")
    if len(set(names)) != len(names):
        raise InputError(f"--fit {','.join(names)}: a parameter is named twice")
    units = param_units()
    out = []
    for name in names:
        if name in NOT_FITTABLE:
            raise InputError(f"--fit {name}: cannot be fitted ({NOT_FITTABLE[name]})")
        if name.startswith("arc"):
            raise InputError(f"--fit {name}: the sole's arcs must stay tangent-continuous; they cannot be "
                             "fitted one at a time (edit the preset instead)")
        if name not in BOUNDS:
            known = ", ".join(sorted(BOUNDS))
            raise InputError(f"--fit {name}: unknown parameter (fittable: {known})")
        lo, hi, log = BOUNDS[name]
        v = values.get(name, values["v0"] if name == "v_impact" else None)
        if v is None or not math.isfinite(v):
            raise InputError(f"--fit {name}: the preset's value {v} is not finite; set one with --params")
        margin = 1e-9 * (hi - lo) if not log else 0.0
        ref = min(max(v, lo * (1 + 1e-9) if log else lo + margin), hi * (1 - 1e-9) if log else hi - margin)
        out.append(Coordinate(name, units.get(name, "-"), log, lo, hi, ref, (hi - lo) / 4.0))
    return out


@dataclass
class _StanceModel:
    """One stance's simulation at given values and duration: stages and parameter vector."""

    stance: Stance
    n: int
    T: float
    stages: np.ndarray
    p: np.ndarray


SENSITIVITY_LIMIT = 1e15
"""[N per unit of a parameter] beyond this a sensitivity has blown up with a diverging run."""
NUISANCE_UNIT_S = 1e-3
"""The heel-strike shifts and duration changes are fitted in milliseconds."""
DURATION_FD_S = 5e-5
"""[s] forward-difference step of the duration columns."""


class Problem:
    """The weighted least-squares problem of one recording: residuals and Jacobian in z.

    ``z`` holds the fitted parameters' coordinates, then (with ``nuisance``) per stance the shift
    ``s`` of the model's start and the change ``dT`` of its duration, both in ms. A sample at
    ``tau`` after the estimated heel strike sees the model at ``tau - s`` (zero force before its
    start); the inputs are those of the stance for a duration ``T + dT``.
    """

    def __init__(self, stances: list[Stance], values: dict[str, float], names,
                 lib: Library | None = None, nuisance: bool = True, smooth: bool = True) -> None:
        self.lib = lib or load()
        self.values = dict(values)
        self.values.setdefault("v_impact", self.values["v0"])
        self.v_impact_tracks_v0 = "v_impact" not in values
        self.coords = coordinates(list(names), self.values, self.lib)
        self.names = [c.name for c in self.coords]
        self.stances = stances
        self.nuisance = nuisance and all(s.shift_bound_s > 0 and s.duration_bound_s > 0 for s in stances)
        self.n_params = len(self.coords)
        self.n_z = self.n_params + (2 * len(stances) if self.nuisance else 0)
        self.rolling = _rolling(self.values)
        self.sharp_mode = simulation.mode(self.values)
        # the fit runs the smooth contact (blended arcs, smooth maxima) in place of the tangent
        # point with the exact rolling (see "Switches" above); ``smooth=False``: the paper's model
        self.smooth = smooth and self.sharp_mode == "tangent" and self.rolling == "exact"
        self.mode = "smooth" if self.smooth else self.sharp_mode
        # the sensitivity runners cover the tangent and smooth modes with the exact rolling; else differences
        self.has_sens = self.mode in self.lib.manifest.sensitivity_modes and self.rolling == "exact"
        manifest = self.lib.manifest
        self.i_force = manifest.outputs.index(FORCE)
        self.sens = list(manifest.sensitivity_parameters)
        self.exact = [self.has_sens and n in self.sens for n in self.names]
        self.dt = self.values["dt"]
        self.weights = np.concatenate([np.full(s.tau.size, 1.0 / s.sigma) for s in stances])
        self.measured = np.concatenate([s.force for s in stances])
        self._p_index = [(i, n) for i, n in enumerate(manifest.parameters) if n in self.values and n != "H_ref"]
        self._geometry_fitted = any(n in ("theta1_start", "theta1_end") for n in self.names)
        self._base = [self._model(s, self.values, s.duration_s) for s in stances]
        self._cache: tuple[bytes, np.ndarray, np.ndarray] | None = None
        self.evaluations = 0

    # --- the simulation ------------------------------------------------------------------

    def _model(self, s: Stance, v: dict[str, float], T: float, mode: str | None = None) -> _StanceModel:
        reach = float(np.max(s.tau)) + s.shift_bound_s
        n = int(math.floor(reach / self.dt)) + 2   # grid k dt covers every shifted sample
        inp = s.inputs(T, v["theta1_start"], v["theta1_end"])
        p = simulation.parameter_vector(v, float(inp.theta1[0]), self.lib, mode or self.mode)
        return _StanceModel(s, n, T, inp.stages(self.dt, n), p)

    def _model_at(self, k: int, v: dict[str, float], dT: float) -> _StanceModel:
        base = self._base[k]
        if dT == 0.0 and not self._geometry_fitted:
            p = base.p.copy()
            for i, name in self._p_index:
                p[i] = v[name]
            return _StanceModel(base.stance, base.n, base.T, base.stages, p)
        return self._model(base.stance, v, base.T + dT)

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
        rest = np.asarray(z[self.n_params:], dtype=float) * NUISANCE_UNIT_S
        return rest[0::2], rest[1::2]

    def _run(self, model: _StanceModel, v: dict[str, float], sens: bool
             ) -> tuple[np.ndarray, np.ndarray | None]:
        """Force on the model grid (n,) and its sensitivities (n, n_sens); zero after a divergence."""
        x0 = simulation.initial_state(v["v0"])
        if sens:
            _, Y, dY, done = self.lib.run_sens(x0, model.p, model.stages, self.dt, simulation.BOUND, self.mode)
            dF = dY[:, self.i_force, :]
        else:
            _, Y, done = self._fast(x0, model)
            dF = None
        F = Y[:, self.i_force]
        bad = ~np.isfinite(F)
        if dF is not None:
            bad |= ~np.all(np.isfinite(dF) & (np.abs(dF) < SENSITIVITY_LIMIT), axis=1)
        stop = min(max(done, 0), int(np.argmax(bad)) if bad.any() else len(F))
        F = np.where(np.arange(len(F)) < stop, F, 0.0)   # a diverged run contributes no force
        if dF is not None:
            dF = np.where((np.arange(len(F)) < stop)[:, None], dF, 0.0)
        return F, dF

    def _fast(self, x0: np.ndarray, model: _StanceModel):
        return self.lib.run(x0, model.p, model.stages, self.dt, simulation.BOUND, self.mode, self.rolling)

    def _grid(self, model: _StanceModel, shift: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Left grid index, weight of the right neighbour and 'model has started' of each sample."""
        pos = (model.stance.tau - shift) / self.dt
        started = pos >= 0.0
        pos = np.clip(pos, 0.0, model.n - 1.0)
        j = np.minimum(np.floor(pos).astype(int), model.n - 2)
        return j, pos - j, started

    @staticmethod
    def _interp(a: np.ndarray, grid) -> np.ndarray:
        j, frac, started = grid
        out = (1.0 - frac) * a[j].T + frac * a[j + 1].T
        return np.where(started, out, 0.0)

    def _stance_force(self, k: int, v: dict[str, float], shift: float, dT: float, sens: bool):
        model = self._model_at(k, v, dT)
        grid = self._grid(model, shift)
        F, dF = self._run(model, v, sens)
        return model, grid, F, dF

    def simulate(self, z: np.ndarray, sens: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
        """Model force at all samples (m,) and, with ``sens``, its Jacobian in z (m, n_z).

        Values and exact columns come from the sensitivity runner when ``sens`` (tangent mode),
        else from the fast runner. Forward-difference columns (parameters without sensitivities,
        the durations) use the fast runner on both sides of the difference.
        """
        z = np.asarray(z, dtype=float)
        v = self.parameters(z)
        shifts, dTs = self.nuisance_s(z)
        use_sens = sens and self.has_sens
        forces, jacs = [], []
        fd = [i for i in range(self.n_params) if not self.exact[i]] if sens else []
        for k in range(len(self.stances)):
            model, grid, F, dF = self._stance_force(k, v, shifts[k], dTs[k], use_sens)
            f = self._interp(F, grid)
            forces.append(f)
            if not sens:
                continue
            J = np.zeros((f.size, self.n_z))
            for i, c in enumerate(self.coords):
                if self.exact[i]:
                    J[:, i] = self._interp(dF[:, self.sens.index(c.name)], grid) * c.dvalue_dz(float(z[i]))
            base = self._interp(self._run(model, v, False)[0], grid) if (fd or self.nuisance) else None
            for i in fd:
                zp = z.copy()
                zp[i] += FD_STEP
                vp = self.parameters(zp)
                fp = self._interp(self._stance_force(k, vp, shifts[k], dTs[k], False)[2], grid)
                J[:, i] = (fp - base) / FD_STEP
            if self.nuisance:
                j, _, started = grid
                slope = (F[j + 1] - F[j]) / self.dt      # d F(tau - s) / d s = -dF/dtau
                J[:, self.n_params + 2 * k] = np.where(started, -slope, 0.0) * NUISANCE_UNIT_S
                _, g2, F2, _ = self._stance_force(k, v, shifts[k], dTs[k] + DURATION_FD_S, False)
                J[:, self.n_params + 2 * k + 1] = ((self._interp(F2, g2) - base) / DURATION_FD_S
                                                   * NUISANCE_UNIT_S)
            jacs.append(J)
        self.evaluations += 1
        f = np.concatenate(forces)
        return (f, np.vstack(jacs)) if sens else (f, None)

    def force(self, z: np.ndarray) -> np.ndarray:
        """The simulated force at the samples, from the runner the fit uses."""
        return self.simulate(z, sens=self.has_sens)[0]

    def dense_force(self, z: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
        """Per stance: the model's time grid (absolute time of the recording [s]) and its force."""
        z = np.asarray(z, dtype=float)
        v = self.parameters(z)
        shifts, dTs = self.nuisance_s(z)
        out = []
        for k, s in enumerate(self.stances):
            model, _, F, _ = self._stance_force(k, v, shifts[k], dTs[k], self.has_sens)
            t = s.heel_strike_s + shifts[k] + np.arange(model.n) * self.dt
            keep = t <= s.heel_strike_s + float(np.max(s.tau))
            out.append((t[keep], F[keep]))
        return out

    def smoothing_difference(self, z: np.ndarray) -> dict:
        """Smooth against sharp (the paper's tangent mode) simulated force at ``z``, on the model
        grid over each fitted stance window: the largest difference [N] and in % of the peak."""
        z = np.asarray(z, dtype=float)
        v = self.parameters(z)
        shifts, dTs = self.nuisance_s(z)
        worst, peak, where = 0.0, 0.0, None
        for k, s in enumerate(self.stances):
            T = self._base[k].T + dTs[k]
            smooth, sharp = self._model(s, v, T), self._model(s, v, T, self.sharp_mode)
            x0 = simulation.initial_state(v["v0"])
            F_s = self.lib.run(x0, smooth.p, smooth.stages, self.dt, simulation.BOUND, self.mode)[1][:, self.i_force]
            F_t = self.lib.run(x0, sharp.p, sharp.stages, self.dt, simulation.BOUND, self.sharp_mode)[1][:, self.i_force]
            t = np.arange(smooth.n) * self.dt
            inside = (t >= float(np.min(s.tau)) - shifts[k]) & (t <= float(np.max(s.tau)) - shifts[k])
            d = np.abs(F_s - F_t)[inside]
            peak = max(peak, float(np.max(F_t[inside])))
            if d.size and float(np.max(d)) > worst:
                worst = float(np.max(d))
                where = {"stance": s.number, "time_after_heel_strike_s": float(t[inside][np.argmax(d)])}
        return {"max_abs_difference_N": worst, "max_difference_pct_of_peak": 100.0 * worst / peak if peak else 0.0,
                "where": where}

    # --- least squares -------------------------------------------------------------------

    def _evaluate(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        key = np.asarray(z, dtype=float).tobytes()
        if self._cache is None or self._cache[0] != key:
            with np.errstate(over="ignore", invalid="ignore"):
                f, J = self.simulate(np.asarray(z, dtype=float))
                r = (f - self.measured) * self.weights
                Jw = J * self.weights[:, None]
            self._cache = (key, np.nan_to_num(r, nan=1e6, posinf=1e6, neginf=-1e6),
                           np.nan_to_num(Jw, nan=0.0, posinf=0.0, neginf=0.0))
        return self._cache[1], self._cache[2]

    def residuals(self, z: np.ndarray) -> np.ndarray:
        return self._evaluate(z)[0]

    def jacobian(self, z: np.ndarray) -> np.ndarray:
        return self._evaluate(z)[1]

    def fast_cost(self, z: np.ndarray) -> float:
        """0.5 |r|^2 from the runner without sensitivities (ranking of starts only)."""
        f, _ = self.simulate(np.asarray(z, dtype=float), sens=False)
        r = (f - self.measured) * self.weights
        return 0.5 * float(r @ r)

    def z_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        b = [c.z_bounds() for c in self.coords]
        if self.nuisance:
            for s in self.stances:
                b += [(-s.shift_bound_s / NUISANCE_UNIT_S, s.shift_bound_s / NUISANCE_UNIT_S),
                      (-s.duration_bound_s / NUISANCE_UNIT_S, s.duration_bound_s / NUISANCE_UNIT_S)]
        b = np.array(b)
        return b[:, 0], b[:, 1]

    def start(self, z_params: np.ndarray) -> np.ndarray:
        """A full z from the parameters' coordinates (nuisance parameters zero)."""
        return np.concatenate((np.asarray(z_params, dtype=float), np.zeros(self.n_z - self.n_params)))

    def copy(self) -> "Problem":
        """An independent problem (own cache and counters) for another thread."""
        other = object.__new__(Problem)
        other.__dict__.update(self.__dict__)
        other._cache = None
        other.evaluations = 0
        return other


def _rolling(values: dict[str, float]) -> str:
    return params_mod.CHOICES["rolling"][int(values.get("rolling", 0))]


# --- the identification ------------------------------------------------------------------


@dataclass
class Result:
    """Everything identified.json, fit.csv and the console table report."""

    names: list[str]
    units: list[str]
    log: list[bool]
    value: np.ndarray
    ci_low: np.ndarray
    ci_high: np.ndarray
    ci_corr_low: np.ndarray    # allowing for the residuals' autocorrelation (AR(1) inflation)
    ci_corr_high: np.ndarray
    start: np.ndarray
    bounds: list[tuple[float, float]]
    covariance: np.ndarray     # of z: ln(theta) for log coordinates, theta / scale otherwise
    correlation: np.ndarray
    std_z: np.ndarray
    rmse_N: float
    r_squared: float
    samples: int
    stances: list[Stance]
    simulated: np.ndarray      # model force at the samples [N]
    measured: np.ndarray
    iterations: int
    evaluations: int
    converged: bool
    message: str
    wall_s: float
    reduced_chi_square: float
    autocorrelation: float
    ci_inflation: float
    starts: list[dict] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    values: dict[str, float] = field(default_factory=dict)
    at_bound: list[str] = field(default_factory=list)
    shift_ms: np.ndarray | None = None     # fitted heel-strike shift of each stance [ms]
    shift_ci_ms: np.ndarray | None = None  # half width of its 95 % interval [ms]
    duration_change_ms: np.ndarray | None = None   # fitted change of each stance's duration [ms]
    duration_ci_ms: np.ndarray | None = None
    dense: list = field(default_factory=list)      # per stance: model time grid [s] and force [N]
    smoothing: dict = field(default_factory=dict)  # the contact mode fitted and its difference to the sharp one

    def table(self) -> str:
        """The short console table."""
        corr = self.ci_inflation > 1.0
        head = f"{'parameter':<12} {'value':>11}  {'95 % CI':<24}"
        if corr:
            head += f" {'95 % CI, correlated resid.':<26}"
        lines = [head + " unit"]
        for k, name in enumerate(self.names):
            line = f"{name:<12} {self.value[k]:>11.4g}  {_interval(self.ci_low[k], self.ci_high[k]):<24}"
            if corr:
                line += f" {_interval(self.ci_corr_low[k], self.ci_corr_high[k]):<26}"
            lines.append(f"{line} {self.units[k]}")
        status = "converged" if self.converged else f"NOT converged ({self.message})"
        n_st = len(self.stances)
        lines.append(f"RMSE {self.rmse_N:.3g} N, R^2 {self.r_squared:.4f}, {self.samples} samples in "
                     f"{n_st} stance{'s' * (n_st != 1)}, {self.iterations} iterations, {status}, "
                     f"{self.wall_s:.2f} s")
        return "\n".join(lines)

    def _stance_json(self, k: int) -> dict:
        s = self.stances[k]
        offset = sum(x.tau.size for x in self.stances[:k])
        sl = slice(offset, offset + s.tau.size)
        out = {"number": s.number, "heel_strike_s": s.heel_strike_s, "duration_s": s.duration_s,
               "samples": int(s.tau.size), "noise_sigma_N": s.sigma, "effective_mass_from": s.mass_source,
               "rmse_N": float(np.sqrt(np.mean((self.simulated[sl] - self.measured[sl]) ** 2))),
               "r_squared": _r2(self.measured[sl], self.simulated[sl])}
        if self.shift_ms is not None:
            sh, dT = float(self.shift_ms[k]), float(self.duration_change_ms[k])
            out["heel_strike_shift_ms"] = sh
            out["heel_strike_shift_ci95_ms"] = [sh - float(self.shift_ci_ms[k]), sh + float(self.shift_ci_ms[k])]
            out["duration_change_ms"] = dT
            out["duration_change_ci95_ms"] = [dT - float(self.duration_ci_ms[k]), dT + float(self.duration_ci_ms[k])]
            out["fitted_heel_strike_s"] = s.heel_strike_s + sh / 1e3
            out["fitted_duration_s"] = s.duration_s + dT / 1e3
        return out

    def to_json(self) -> dict:
        params = {}
        for k, name in enumerate(self.names):
            params[name] = {
                "value": float(self.value[k]), "unit": self.units[k],
                "ci95": [float(self.ci_low[k]), float(self.ci_high[k])],
                "ci95_correlated_residuals": [float(self.ci_corr_low[k]), float(self.ci_corr_high[k])],
                "space": "log" if self.log[k] else "linear",
                "std_z": float(self.std_z[k]), "start": float(self.start[k]),
                "bounds": [float(b) for b in self.bounds[k]],
            }
        coords = [f"ln({n})" if lg else n for n, lg in zip(self.names, self.log)]
        return {
            "parameters": params,
            "fitted_coordinates": coords,
            "covariance": _finite(self.covariance),
            "correlation": _finite(self.correlation),
            "rmse_N": self.rmse_N, "r_squared": self.r_squared,
            "samples_used": self.samples,
            "stances_used": [self._stance_json(k) for k in range(len(self.stances))],
            "iterations": self.iterations, "function_evaluations": self.evaluations,
            "converged": self.converged, "optimizer_message": self.message,
            "wall_time_s": self.wall_s,
            "reduced_chi_square": self.reduced_chi_square,
            "residual_autocorrelation_lag1": self.autocorrelation,
            "ci_inflation_factor": self.ci_inflation,
            "optimizer": OPTIMIZER,
            "contact_smoothing": self.smoothing,
            "starts": self.starts,
            "warnings": self.warnings,
        }


def _interval(lo: float, hi: float) -> str:
    return f"[{lo:.4g}, {hi:.4g}]"


def _finite(a: np.ndarray) -> list:
    """A matrix for JSON: non-finite entries (undetermined directions) become null."""
    return [[float(x) if np.isfinite(x) else None for x in row] for row in np.asarray(a)]


def _r2(measured: np.ndarray, simulated: np.ndarray) -> float:
    ss_tot = float(np.sum((measured - measured.mean()) ** 2))
    return 1.0 - float(np.sum((simulated - measured) ** 2)) / ss_tot if ss_tot > 0 else float("nan")


def scan_starts(problem: Problem, points: int = SCAN_POINTS, starts: int = STARTS,
                seed: int = 0) -> list[np.ndarray]:
    """The best distinct starts (parameters' coordinates only) among the preset and a Sobol scan."""
    lo, hi = (b[: problem.n_params] for b in problem.z_bounds())
    n = problem.n_params
    box_lo = np.array([max(l, -SCAN_DECADE) if c.log else l for l, c in zip(lo, problem.coords)])
    box_hi = np.array([min(h, SCAN_DECADE) if c.log else h for h, c in zip(hi, problem.coords)])
    cands = [np.clip(np.zeros(n), lo, hi)]
    if points > 0:
        sob = qmc.Sobol(n, scramble=True, seed=seed).random(points)
        cands += list(box_lo + sob * (box_hi - box_lo))
    costs = [problem.fast_cost(problem.start(z)) for z in cands]
    chosen: list[np.ndarray] = []
    width = np.maximum(box_hi - box_lo, 1e-12)
    for i in np.argsort(costs):
        if all(np.max(np.abs(cands[i] - c) / width) > 0.15 for c in chosen):
            chosen.append(cands[i])
        if len(chosen) == starts:
            break
    return chosen


def _solve(problem: Problem, z0: np.ndarray) -> optimize.OptimizeResult:
    lo, hi = problem.z_bounds()
    z0 = np.clip(problem.start(z0) if z0.size == problem.n_params else z0, lo + 1e-10, hi - 1e-10)
    res = optimize.least_squares(problem.residuals, z0, jac=problem.jacobian, bounds=(lo, hi),
                                 method="trf", x_scale=1.0, max_nfev=MAX_NFEV,
                                 ftol=FTOL, xtol=XTOL, gtol=1e-8)
    res.start = z0
    res.model_evaluations = problem.evaluations
    return res


def _same(a: optimize.OptimizeResult, b: optimize.OptimizeResult, n: int, dof: int) -> bool:
    """Two optima agree: costs within one unit of (reduced) chi-square, parameters within 5 %."""
    tol = max(a.cost, b.cost) / max(dof, 1)
    return abs(a.cost - b.cost) <= tol and np.max(np.abs(a.x[:n] - b.x[:n]), initial=0.0) < 0.05


def identify(stances: list[Stance], values: dict[str, float], names=FIT_DEFAULT,
             lib: Library | None = None, starts: list[np.ndarray] | None = None,
             scan_points: int = SCAN_POINTS, n_starts: int = STARTS, threads: int = 2,
             nuisance: bool = True) -> Result:
    """Fit ``names`` to the measured force of ``stances``; see the module docstring.

    ``starts`` (the parameters' coordinates: ln(theta / preset) for log coordinates) replaces
    the robust start; ``nuisance`` fits the heel-strike shift and the duration of each stance too.
    """
    t0 = _time.perf_counter()
    problem = Problem(stances, values, list(names), lib, nuisance)
    m = problem.measured.size
    if m <= problem.n_z:
        raise InputError(f"{m} samples cannot determine {problem.n_z} parameters")
    if starts is None:
        starts = scan_starts(problem, scan_points, n_starts)
    scan_evals = problem.evaluations
    results: list[optimize.OptimizeResult] = []
    pending = [np.asarray(s, dtype=float) for s in starts]
    workers = max(1, min(threads, len(pending)))
    with ThreadPoolExecutor(max_workers=workers) as pool:
        while pending:
            batch, pending = pending[:workers], pending[workers:]
            results += list(pool.map(lambda z: _solve(problem.copy(), z), batch))
            if len(results) >= 2 and _same(*sorted(results, key=lambda r: r.cost)[:2], problem.n_params, m - problem.n_z):
                break
    best = min(results, key=lambda r: r.cost)
    out = _summarize(problem, best, results, scan_evals)
    out.wall_s = _time.perf_counter() - t0
    return out


def _summarize(problem: Problem, best, results, scan_evals: int) -> Result:
    z = best.x
    r, Jw = problem.residuals(z), problem.jacobian(z)
    f = r / problem.weights + problem.measured
    m, nz, n = r.size, z.size, problem.n_params
    dof = max(m - nz, 1)
    s2 = float(r @ r) / dof
    rho = _lag1(r, [s.tau.size for s in problem.stances])
    inflation = (1 + rho) / (1 - rho) if rho > 2 / math.sqrt(m) else 1.0
    _, S, Vt = np.linalg.svd(Jw, full_matrices=False)
    keep = S > (S[0] if S.size else 0.0) * 1e-10
    full = s2 * ((Vt[keep].T / S[keep] ** 2) @ Vt[keep])
    if not np.all(keep):   # rank-deficient: the null-space directions are not determined at all
        null = np.any(np.abs(Vt[~keep]) > 1e-3, axis=0)
        full[np.ix_(null, null)] = np.inf
    std_full = np.sqrt(np.abs(np.diag(full)))
    cov = full[:n, :n]
    std = std_full[:n]
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(std, std)
    q = float(stats.t.ppf(0.975, dof))
    coords = problem.coords
    zp = z[:n]
    value = np.array([c.value(zi) for c, zi in zip(coords, zp)])
    lo = np.array([c.value(zi - q * si) for c, zi, si in zip(coords, zp, std)])
    hi = np.array([c.value(zi + q * si) for c, zi, si in zip(coords, zp, std)])
    wide = std * math.sqrt(inflation)
    lo_c = np.array([c.value(zi - q * si) for c, zi, si in zip(coords, zp, wide)])
    hi_c = np.array([c.value(zi + q * si) for c, zi, si in zip(coords, zp, wide)])
    zl, zh = problem.z_bounds()
    at_bound = [c.name for c, zi, a, b in zip(coords, zp, zl, zh) if zi - a < 1e-6 or b - zi < 1e-6]
    resid = f - problem.measured
    res = Result(
        names=problem.names, units=[c.unit for c in coords], log=[c.log for c in coords],
        value=value, ci_low=lo, ci_high=hi, ci_corr_low=lo_c, ci_corr_high=hi_c,
        start=np.array([c.value(zi) for c, zi in zip(coords, best.start[:n])]),
        bounds=[(c.lower, c.upper) for c in coords], covariance=cov, correlation=corr, std_z=std,
        rmse_N=float(np.sqrt(np.mean(resid**2))), r_squared=_r2(problem.measured, f), samples=m,
        stances=problem.stances, simulated=f, measured=problem.measured.copy(),
        iterations=int(best.njev), evaluations=int(scan_evals + sum(x.model_evaluations for x in results)),
        converged=bool(best.status > 0), message=str(best.message), wall_s=0.0,
        reduced_chi_square=s2, autocorrelation=rho, ci_inflation=inflation,
        values=problem.parameters(z), at_bound=at_bound)
    if problem.nuisance:
        unit = NUISANCE_UNIT_S * 1e3
        res.shift_ms, res.duration_change_ms = z[n::2] * unit, z[n + 1::2] * unit
        res.shift_ci_ms, res.duration_ci_ms = q * std_full[n::2] * unit, q * std_full[n + 1::2] * unit
    res.starts = [{"start": {c.name: c.value(zi) for c, zi in zip(coords, x.start[:n])},
                   "optimum": {c.name: c.value(zi) for c, zi in zip(coords, x.x[:n])},
                   "cost": float(x.cost), "iterations": int(x.njev), "status": int(x.status)}
                  for x in results]
    res.warnings = poorly_determined(res)
    res.dense = problem.dense_force(z)
    res.smoothing = smoothing_json(problem, z)
    return res


def smoothing_json(problem: Problem, z: np.ndarray) -> dict:
    """The smoothing the fit used and, at the optimum, its measured effect on the simulated force."""
    out = {"contact_mode": problem.mode, "smoothed": problem.smooth}
    if problem.smooth:
        out.update({
            "smooth_max": "max(x, 0) -> (x + sqrt(x^2 + eps^2)) / 2",
            **problem.lib.manifest.smooth_maxima,
            "versus": f"the sharp {problem.sharp_mode} mode at the optimum, model grid over the fitted windows",
            **problem.smoothing_difference(z)})
    return out


def _lag1(r: np.ndarray, sizes: list[int]) -> float:
    """Lag-1 autocorrelation of the residuals, pooled over stances."""
    num = den = 0.0
    offset = 0
    for size in sizes:
        x = r[offset: offset + size]
        x = x - x.mean()
        num += float(x[1:] @ x[:-1])
        den += float(x @ x)
        offset += size
    return num / den if den > 0 else 0.0


def poorly_determined(res: Result) -> list[str]:
    """Warnings for parameters that the data do not pin down."""
    out = []
    n = len(res.names)
    for i in range(n):
        for j in range(i + 1, n):
            c = res.correlation[i, j]
            if np.isfinite(c) and abs(c) > CORRELATION_WARN:
                out.append(f"{res.names[i]} and {res.names[j]} are poorly determined: "
                           f"correlation {c:+.3f} (above {CORRELATION_WARN})")
    for k, name in enumerate(res.names):
        width = res.ci_high[k] - res.ci_low[k]
        if not np.isfinite(width) or width > abs(res.value[k]):
            out.append(f"{name} is poorly determined: 95 % CI [{res.ci_low[k]:.4g}, {res.ci_high[k]:.4g}] "
                       f"{res.units[k]} is wider than the value {res.value[k]:.4g}")
    for name in res.at_bound:
        out.append(f"{name} ended at a bound of its physical range {BOUNDS[name][:2]}: "
                   "the fit would go beyond it")
    if res.shift_ms is not None:
        for k, s in enumerate(res.stances):
            for what, val, bound in (("heel-strike shift", res.shift_ms[k], s.shift_bound_s),
                                     ("duration change", res.duration_change_ms[k], s.duration_bound_s)):
                if abs(abs(val) - bound * 1e3) < 1e-3 * max(bound * 1e3, 1.0):
                    out.append(f"stance {s.number}: the {what} ended at its bound ({val:+.2f} ms)")
    if res.ci_inflation > CORRELATION_INFLATION_WARN:
        out.append(f"the residuals are strongly correlated (lag-1 autocorrelation {res.autocorrelation:.3f}): "
                   "the model does not describe this force within its noise; the 95 % CI assume independent "
                   f"residuals, allowing for the correlation widens them {math.sqrt(res.ci_inflation):.3g}x "
                   "(ci95_correlated_residuals)")
    if not res.converged:
        out.append(f"the optimizer did not converge: {res.message}")
    return out


# --- synthetic recordings (round trips, tests, benchmark) -------------------------------------


def synthetic_recording(truth: dict[str, float], samples: int = 1000, noise: float = 0.01, seed: int = 0,
                        stances: int = 1, swing: float = 0.3, contra: bool = False,
                        lib: Library | None = None) -> tuple[Recording, list[float]]:
    """A recording of ``stances`` simulated stances of ``truth`` with ``samples`` samples per stance
    duration, zero force in the swing phases between them, and Gaussian noise of ``noise`` x the
    peak force; and the true heel strikes [s].

    The force is that of the paper's sharp model (tangent mode, the sensitivity runner), not the
    smooth mode that the identification fits, so round trips include the smoothing's error; on the
    walking template; heel strikes fall between samples at random. With ``contra`` the recording
    also has the other foot's force ``(1 - w) x body weight``, w of the template.
    """
    from footsim.inputs import walk
    lib = lib or load()
    rng = np.random.default_rng(seed)
    T = truth["T"]
    step = T / samples
    t = np.arange(int((stances * (T + swing) + swing) / step)) * step
    force = np.zeros_like(t)
    other = np.full_like(t, np.nan)
    weight = (truth["M_max"] + truth["m_p"]) * truth["g"]
    strikes = []
    template = walk(T, truth["theta1_start"], truth["theta1_end"])
    for k in range(stances):
        hs = swing + k * (T + swing) + rng.uniform(0.0, step)
        strikes.append(hs)
        inside = (t >= hs) & (t <= hs + T)
        tau = t[inside] - hs
        st = Stance(k + 1, hs, T, np.flatnonzero(inside), tau, np.zeros(tau.size), 1.0, None, None)
        problem = Problem([st], truth, ["E"], lib, nuisance=False, smooth=False)
        force[inside] = problem.force(np.zeros(1))
        other[inside] = (1.0 - np.interp(tau, template.time, template.weight_share)) * weight
    force += rng.normal(0.0, noise * float(np.max(force)), force.size)
    if not contra:
        return Recording("synthetic", t, force, None, "force", None), strikes
    # the other foot carries the body in the swing of this one
    other = np.where(np.isnan(other), weight, other) + rng.normal(0.0, noise * weight, t.size)
    return Recording("synthetic", t, force, other, "force", "contra"), strikes
