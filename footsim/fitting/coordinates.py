"""The fitted parameters' search ranges and coordinates.

:data:`BOUNDS` holds each fittable parameter's physically plausible range (with its source) and
whether it is fitted in log space; ``--bounds NAME=LO:HI`` replaces a range
(:func:`parse_bounds`, :func:`with_overrides`); :func:`coordinates` checks ``--fit`` and maps
each parameter to the coordinate ``z`` the optimiser sees (``ln(theta / theta_ref)`` or
``(theta - theta_ref) / s``). Ranges matter twice: they limit the search, and a result at a
bound is flagged (the data would go beyond it).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from footsim.errors import InputError
from footsim.model import ranges

FIT_DEFAULT = ("E", "K_T", "K_theta", "zeta")
"""What is fitted unless told otherwise: the sole, the pylon, the ankle and the damping."""

BOUNDS: dict[str, tuple[float, float, bool]] = {
    # name: (lower, upper, log space), SI units. The ranges of the stiffnesses and the damping are what
    # a prosthetic foot can plausibly have, each with a factor of 2-3 of margin beyond the measured values:
    # [a] Frontiers in Rehabilitation Sciences 2024, doi:10.3389/fresc.2024.1290092 (axial and torsional
    #     stiffness of 33 categories and sizes of a low-profile carbon foot, with and without shoe);
    # [b] PLOS ONE 2022, doi:10.1371/journal.pone.0268136 (heel and forefoot stiffness of 56 commercial feet);
    # [c] Klute et al., J Rehabil Res Dev 41(4) 2004 (heel region: 34-53 % of the impact energy dissipated,
    #     63-82 % with a shoe).
    "m_p": (0.2, 5.0, True),          # [kg] foot, adapter and pylon below the ankle spring: 0.4-1.5 kg; 5 with a
                                      #      heavy shoe and an ankle unit
    "M_max": (10.0, 300.0, True),     # [kg] body mass less m_p, children to heavy adults
    "M_min": (0.01, 20.0, True),      # [kg] the floor of M(t): numerical, kept wide
    "g": (9.78, 9.84, False),         # [m/s^2] gravity at sea level, equator to poles
    "E": (5e5, 5e7, True),            # [Pa] sole elastomers: polyurethane foams 0.5-10 MPa (the preset's SACH
                                      #      sole), solid rubbers and cast PU soles up to some 50 MPa
    "nu": (0.0, 0.499, False),        # [-] thermodynamic range; foams 0-0.3, solid elastomers 0.45-0.499
    "E_ground": (1e7, 1e12, True),    # [Pa] gym mats (10 MPa) to steel force plates (200 GPa)
    "nu_ground": (0.0, 0.499, False),
    "K_T": (3e4, 2e6, True),          # [N/m] vertical stiffness in series with the sole: shock-absorbing pylons
                                      #      50-500 kN/m (the preset's source), the axial stiffness of carbon feet
                                      #      tens to hundreds of kN/m [a, b]; 2000 kN/m is a rigid pylon
    "K_theta": (30.0, 3000.0, True),  # [N m/rad] torsional stiffness of prosthetic ankles and keels 300-1000 N m/rad
                                      #      (the preset's source) and of the same order in [a]; at 30 N m/rad, 700 N
                                      #      on 3 cm of lever arm already turn the ankle by 40 deg
    "zeta": (0.02, 2.0, True),        # [-] damping ratio: 34-82 % of the heel's impact energy dissipated [c] is
                                      #      zeta ~ 0.07-0.3; carbon keels lower (0.02), viscous ankle units and
                                      #      soft foams to critical (1); 2 leaves room for overdamping
    "restitution": (0.05, 1.0, False),  # [-] dead foams to elastic rebound
    "v_impact": (0.01, 2.0, True),    # [m/s] impact velocity of the hysteresis laws, as v0
    "v0": (0.01, 2.0, True),          # [m/s] heel vertical velocity at heel strike: walking about 0.05-0.5,
                                      #      running faster
    "theta1_start": (0.0, 0.8, False),  # [rad] leg angle at heel strike, 0-46 deg
    "theta1_end": (-0.9, 0.0, False),   # [rad] leg angle at toe-off, 0 to -52 deg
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
        """The parameter's value at coordinate ``z``."""
        return self.ref * math.exp(z) if self.log else self.ref + self.scale * z

    def z(self, value: float) -> float:
        """The coordinate of a value."""
        return math.log(value / self.ref) if self.log else (value - self.ref) / self.scale

    def dvalue_dz(self, z: float) -> float:
        """d value / d z at ``z``."""
        return self.value(z) if self.log else self.scale

    def z_bounds(self) -> tuple[float, float]:
        """The bounds in z."""
        return self.z(self.lower), self.z(self.upper)


def parse_bounds(items: list[str]) -> dict[str, tuple[float, float]]:
    """``NAME=LO:HI`` items of ``--bounds`` as ``{name: (lo, hi)}``; one-line InputErrors for a
    malformed item, an unknown name, LO >= HI, or LO <= 0 for a log-space parameter."""
    out: dict[str, tuple[float, float]] = {}
    for item in items:
        name, sep, rng = item.partition("=")
        name = name.strip()
        lo_s, colon, hi_s = rng.partition(":")
        if not sep or not colon or not name:
            raise InputError(f"$bounds {item!r}: give NAME=LO:HI, e.g. K_T=5e4:1e6")
        _check_name(name, "bounds")
        lo, hi = ranges.number_range("bounds", item, lo_s, hi_s)
        if BOUNDS[name][2] and lo <= 0:
            raise InputError(f"$bounds {item!r}: {name} is fitted in log space, LO must be positive")
        if name in out:
            raise InputError(f"$bounds {name}: given twice")
        out[name] = (lo, hi)
    return out


def with_overrides(overrides: dict[str, tuple[float, float]] | None) -> dict[str, tuple[float, float, bool]]:
    """:data:`BOUNDS` with the ``--bounds`` ranges in place of the defaults."""
    out = dict(BOUNDS)
    for name, (lo, hi) in (overrides or {}).items():
        out[name] = (lo, hi, BOUNDS[name][2])
    return out


def _check_name(name: str, argument: str) -> None:
    """Refuse a name of ``argument`` (``fit``, ``bounds``) that cannot be fitted, with the reason."""
    if name in NOT_FITTABLE:
        raise InputError(f"${argument} {name}: cannot be fitted ({NOT_FITTABLE[name]})")
    if name.startswith("arc"):
        raise InputError(f"${argument} {name}: the sole's arcs must stay tangent-continuous; they cannot be "
                         "fitted one at a time (edit the preset instead)")
    if name not in BOUNDS:
        raise InputError(f"${argument} {name}: unknown parameter (fittable: {', '.join(sorted(BOUNDS))})")


def coordinates(names: list[str], values: dict[str, float],
                bounds: dict[str, tuple[float, float, bool]] | None = None) -> list[Coordinate]:
    """Check the names of ``--fit`` and build their coordinates around the preset's values
    (clipped into the range: a preset outside it starts at the nearest bound)."""
    if not names:
        raise InputError("$fit: give at least one parameter name")
    if len(set(names)) != len(names):
        raise InputError(f"$fit {','.join(names)}: a parameter is named twice")
    from footsim.model.params import (
        units as param_units,  # (SymPy: not needed to check --bounds)
    )
    table = bounds or BOUNDS
    units = param_units()
    out = []
    for name in names:
        _check_name(name, "fit")
        lo, hi, log = table[name]
        v = values.get(name, values["v0"] if name == "v_impact" else None)
        if v is None or not math.isfinite(v):
            raise InputError(f"$fit {name}: the preset's value {v} is not finite; set one with $params")
        margin = 1e-9 * (hi - lo) if not log else 0.0
        ref = min(max(v, lo * (1 + 1e-9) if log else lo + margin), hi * (1 - 1e-9) if log else hi - margin)
        out.append(Coordinate(name, units.get(name, "-"), log, lo, hi, ref, (hi - lo) / 4.0))
    return out
