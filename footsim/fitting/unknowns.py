"""The layout of the fit's unknowns ``z``: which entries are the fitted parameters and which each
stance's nuisances.

    layout = Unknowns.of(names, stances, nuisance=True, com_harmonics=1)
    z[layout.index(k, SHIFT)], z[layout.com_index(k, 0)]        # stance k's shift, first CoM amplitude
    shifts_s, changes_s = layout.nuisance_s(z)

``z`` holds the fitted parameters' coordinates (:mod:`footsim.fitting.coordinates`), then per stance
the shift of the model's start and the change of its duration (both in ms: :data:`NUISANCE_UNIT_S`),
its touchdown velocity ``v0`` (in 0.1 m/s: :data:`V0_UNIT`; unless ``v0`` is a fitted parameter,
shared by all stances), then, with ``fit_leg``, its leg angle at touchdown and at toe-off (in
degrees: :data:`LEG_UNIT_RAD`, within :data:`LEG_TOUCHDOWN_DEG` and :data:`LEG_TOE_OFF_DEG`;
theta1 linear between them), then, with K > 0 harmonics, its 2 K amplitudes of the centre-of-mass
extension (m/s^2, :mod:`footsim.fitting.com`), and last each recording's body mass fitted with its
stated uncertainty as a prior (in units of that uncertainty from the value given: :data:`MASS_SDS`).
Without nuisances (``nuisance=False``, or a stance without room for them) a stance has only its
amplitudes.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from footsim.fitting.stance_windows import StanceWindow

NUISANCE_UNIT_S = 1e-3
"""The heel-strike shifts and duration changes are fitted in milliseconds."""
V0_UNIT = 0.1
"""[m/s] the touchdown velocities are fitted in units of 0.1 m/s ..."""
V0_MAX = 1.0
"""[m/s] ... within [0, 1 m/s] (walking heels touch down at 0.05-0.5 m/s)."""
LEG_UNIT_RAD = np.pi / 180.0
"""[rad] the leg angles at touchdown and toe-off are fitted in degrees ..."""
LEG_TOUCHDOWN_DEG = (0.0, 30.0)
LEG_TOE_OFF_DEG = (-35.0, -10.0)
"""... within these physical ranges [deg] (the shank to the vertical, the model's sign)."""
MASS_SDS = 8.0
"""A fitted body mass lies within 8 of its standard uncertainties of the value given (a prior pull
beyond 3 is already a warning) and above halfway from the foot's mass m_p to that value."""
SHIFT, DURATION, TOUCHDOWN = 0, 1, 2
"""The nuisances of a stance, in their order in ``z``."""


@dataclass(frozen=True)
class Unknowns:
    """Where the parameters and each stance's nuisances are in ``z`` (module docstring).

    Parameters
    ----------
    n_params : int
        The fitted parameters' coordinates, first in ``z``.
    n_stances : int
        The stances, each with its block of nuisances after the parameters.
    nuisance : bool
        Each stance has a shift and a duration change.
    fit_v0 : bool
        Each stance has its touchdown velocity too (only with ``nuisance``).
    com_terms : int
        Centre-of-mass amplitudes per stance (2 per harmonic).
    fit_leg : bool
        Each stance has its leg angle at touchdown and at toe-off.
    mass_of : tuple of int
        Per stance, which fitted body mass it runs with (-1: none, its mass as given); the masses
        are the last entries of ``z``.
    """

    n_params: int
    n_stances: int
    nuisance: bool
    fit_v0: bool
    com_terms: int
    fit_leg: bool = False
    mass_of: tuple[int, ...] = ()

    @classmethod
    def of(cls, names: list[str], stances: list[StanceWindow], nuisance: bool, com_harmonics: int,
           fit_leg: bool = False) -> Unknowns:
        """The layout of a fit of ``names`` to ``stances``: nuisances when asked for and every stance
        has room for them (positive shift and duration bounds), touchdown velocities per stance
        unless ``v0`` is among ``names``, leg angles per stance with ``fit_leg``, a body mass per
        recording whose stances state its uncertainty (``StanceWindow.mass_sd_kg`` > 0; not with
        M_max fitted)."""
        nuisance = nuisance and all(s.shift_bound_s > 0 and s.duration_bound_s > 0 for s in stances)
        sources: list[str] = []
        mass_of = []
        for s in stances:
            fitted = s.body_mass_kg is not None and s.mass_sd_kg > 0 and "M_max" not in names
            if fitted and s.source not in sources:
                sources.append(s.source)
            mass_of.append(sources.index(s.source) if fitted else -1)
        return cls(len(names), len(stances), nuisance, nuisance and "v0" not in names, 2 * int(com_harmonics),
                   bool(fit_leg), tuple(mass_of))

    @property
    def leg_offset(self) -> int:
        """The position of the leg angle at touchdown in a stance's block (toe-off: the next)."""
        return (3 if self.fit_v0 else 2) if self.nuisance else 0

    @property
    def com_offset(self) -> int:
        """The position of the first centre-of-mass amplitude in a stance's block."""
        return self.leg_offset + (2 if self.fit_leg else 0)

    @property
    def per_stance(self) -> int:
        """The entries of one stance's block."""
        return self.com_offset + self.com_terms

    @property
    def n_masses(self) -> int:
        """The fitted body masses (one per recording that states its uncertainty)."""
        return max(self.mass_of, default=-1) + 1

    @property
    def mass_offset(self) -> int:
        """The z index of the first fitted body mass."""
        return self.n_params + self.per_stance * self.n_stances

    @property
    def n_z(self) -> int:
        """The length of ``z``."""
        return self.mass_offset + self.n_masses

    def mass_index(self, k: int) -> int | None:
        """The z index of the body mass stance k runs with (None: its mass as given)."""
        j = self.mass_of[k] if self.mass_of else -1
        return None if j < 0 else self.mass_offset + j

    def index(self, k: int, what: int) -> int:
        """The z index of stance k's :data:`SHIFT`, :data:`DURATION` or :data:`TOUCHDOWN`."""
        return self.n_params + self.per_stance * k + what

    def leg_index(self, k: int, end: int) -> int:
        """The z index of stance k's leg angle at touchdown (``end`` 0) or toe-off (1)."""
        return self.n_params + self.per_stance * k + self.leg_offset + end

    def leg_angles_rad(self, z: np.ndarray) -> np.ndarray:
        """(stances, 2): each stance's leg angle at touchdown and toe-off [rad] at ``z`` (with ``fit_leg``)."""
        return self.leg_entries(z) * LEG_UNIT_RAD

    def leg_entries(self, z: np.ndarray) -> np.ndarray:
        """(stances, 2): the leg-angle entries of ``z`` (or of anything laid out like it) in degrees."""
        return self._blocks(z)[:, self.leg_offset:self.leg_offset + 2]

    def _blocks(self, z: np.ndarray) -> np.ndarray:
        """(stances, per_stance): the stances' blocks of ``z``."""
        return np.asarray(z[self.n_params:self.mass_offset], dtype=float).reshape(self.n_stances, self.per_stance)

    def com_index(self, k: int, j: int) -> int:
        """The z index of stance k's centre-of-mass amplitude j (0-based)."""
        return self.n_params + self.per_stance * k + self.com_offset + j

    def entries(self, z: np.ndarray, what: int) -> np.ndarray:
        """Every stance's :data:`SHIFT`, :data:`DURATION` or :data:`TOUCHDOWN` entry of ``z`` (or of
        anything laid out like it, e.g. the standard deviations), in its fitted unit."""
        return np.asarray(z[self.n_params + what:self.mass_offset:self.per_stance], dtype=float)

    def nuisance_s(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Heel-strike shifts and duration changes [s] of the stances at ``z`` (zero without nuisances)."""
        if not self.nuisance:
            zero = np.zeros(self.n_stances)
            return zero, zero
        return self.entries(z, SHIFT) * NUISANCE_UNIT_S, self.entries(z, DURATION) * NUISANCE_UNIT_S

    def touchdown_m_s(self, z: np.ndarray) -> np.ndarray:
        """The stances' touchdown velocities [m/s] at ``z`` (only with ``fit_v0``)."""
        return self.entries(z, TOUCHDOWN) * V0_UNIT

    def com_amplitudes(self, z: np.ndarray) -> np.ndarray:
        """(stances, com_terms): each stance's centre-of-mass amplitudes [m/s^2] at ``z``."""
        return self._blocks(z)[:, self.com_offset:]

    def bounds(self, params: list[tuple[float, float]], stances: list[StanceWindow],
               com: list[tuple[np.ndarray, np.ndarray]], m_p: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bounds of ``z`` from the parameters' bounds (in their coordinates), the
        stances' shift and duration bounds, the amplitudes' ranges ``com`` (per stance) and the
        fitted body masses' (:data:`MASS_SDS`, above halfway from the foot's mass ``m_p`` [kg])."""
        b = list(params)
        u = NUISANCE_UNIT_S
        for s, (lo, hi) in zip(stances, com):
            if self.nuisance:
                up = s.duration_bound_s if s.duration_upper_s is None else s.duration_upper_s
                b += [(-s.shift_bound_s / u, s.shift_bound_s / u), (-s.duration_bound_s / u, up / u)]
                if self.fit_v0:
                    b.append((0.0, V0_MAX / V0_UNIT))
            if self.fit_leg:
                b += [LEG_TOUCHDOWN_DEG, LEG_TOE_OFF_DEG]
            b += list(zip(lo, hi))
        for j in range(self.n_masses):
            s = stances[self.mass_of.index(j)]
            b.append((max(-MASS_SDS, -0.5 * (s.body_mass_kg - m_p) / s.mass_sd_kg), MASS_SDS))
        arr = np.array(b)
        return arr[:, 0], arr[:, 1]

    def start(self, z_params: np.ndarray, v0: float, com: np.ndarray,
              leg_rad: tuple[float, float] = (0.0, 0.0)) -> np.ndarray:
        """A full ``z`` from the parameters' coordinates: no shift, no duration change, touchdown
        at ``v0`` [m/s] (at most :data:`V0_MAX`), the leg angles ``leg_rad`` (touchdown, toe-off
        [rad], clipped to their ranges), the amplitudes ``com`` (stances, com_terms)."""
        rest = np.zeros((self.n_stances, self.per_stance))
        if self.fit_v0:
            rest[:, TOUCHDOWN] = min(v0, V0_MAX) / V0_UNIT
        if self.fit_leg:
            for j, (lo, hi) in enumerate((LEG_TOUCHDOWN_DEG, LEG_TOE_OFF_DEG)):
                rest[:, self.leg_offset + j] = np.clip(leg_rad[j] / LEG_UNIT_RAD, lo + 0.5, hi - 0.5)
        rest[:, self.com_offset:] = com
        return np.concatenate((np.asarray(z_params, dtype=float), rest.ravel(), np.zeros(self.n_masses)))

    def masses_kg(self, z: np.ndarray, stances: list[StanceWindow]) -> list[float | None]:
        """Each stance's body mass [kg] at ``z``: a fitted one's, else as given (None: none given)."""
        out = []
        for k, s in enumerate(stances):
            i = self.mass_index(k)
            out.append(s.body_mass_kg if i is None else s.body_mass_kg + float(z[i]) * s.mass_sd_kg)
        return out
