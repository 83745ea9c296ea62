"""The design variables of runners/design.py: which parameters a design may change, their physical
bounds (with sources), and the sole a choice of values builds.

    space = design_space.parse_vary(["arc2_R", "E=1e6:2e7"], preset)   # or default_space(preset)
    values = space.values(space.start())    # the preset's parameters with the design variables set

The sole stays three tangent-continuous arcs: a design sets the radii and the mid-foot arc's offset
``arc2_cx`` (the x of its centre, which is the x of its lowest point, in the foot frame); the
ankle height (the lowest point's depth below the ankle, ``arc2_R - arc2_cy``) and every arc's span
of normal angles stay the preset's, and the heel and toe arcs are moved to meet the mid-foot arc
tangentially (footsim.model.sole.join_tangent), so the sole stays convex and continuous.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from footsim.errors import InputError
from footsim.model import ranges
from footsim.fitting import coordinates
from footsim.model.params import check
from footsim.model.sole import N_ARCS, arc_point, join_tangent

SOLE_BOUNDS: dict[str, tuple[float, float]] = {
    # [m] The arcs' radii and the mid-foot offset. Roll-over radius: 20 +- 7 % of stature in unimpaired
    # walking (A Study of the Rollover Shape in Unimpaired Persons, J Prosthet Orthot 25(3) 2013); about
    # 22 % in children (Hansen and Meier, Clin Biomech 25(3) 2010): 13-27 % of statures 1.15-1.85 m.
    "arc2_R": (0.15, 0.5),
    # Heel and toe: geometric limits, not measured ones. Below 15 mm Hertz's contact radius at the walking
    # peak approaches the arc's radius (a = sqrt(R delta), 12 mm at 600 N with the preset's elastomer):
    # beyond the contact law's validity. At 80 mm (heel) and 60 mm (toe) the end of an arc spanning the
    # preset's 50 deg of normal angles rises to 10 mm (heel) and 22 mm (toe) below the ankle (with the
    # preset's mid-foot arc; the sole-length constraint holds them closer).
    "arc1_R": (0.015, 0.08),
    "arc3_R": (0.015, 0.06),
    # The mid-foot arc's lowest point from the ankle to 80 mm ahead of it: under the midfoot, where
    # roll-over shapes are centred (runners/calibrate.py searched 0-60 mm; the sole is 240 mm long).
    "arc2_cx": (0.0, 0.08),
}
FOOT_BOUNDS: dict[str, tuple[float, float]] = {
    # The foot's own parameters: the ranges of feet that exist, from the sources of footsim.fitting.coordinates
    # ([a], [b], [c] there) without the margins its identification ranges add beyond measured values.
    "E": (5e5, 5e7),        # [Pa] polyurethane foams 0.5-10 MPa to solid rubbers and cast PU soles (~50 MPa)
    "nu": (0.0, 0.499),     # [-] foams 0-0.3, solid elastomers 0.45-0.499
    "zeta": (0.02, 1.0),    # [-] carbon keels (0.02) to critically damped viscous ankles and soft foams [c]
    "restitution": (0.05, 1.0),   # [-] dead foams to elastic rebound
    "m_p": (0.2, 5.0),      # [kg] foot, adapter and pylon 0.4-1.5 kg; to 5 kg with a heavy shoe and an ankle unit
    "K_T": (5e4, 2e6),      # [N/m] shock-absorbing pylons from 50 kN/m, carbon feet [a, b], to a rigid pylon
    "K_theta": (300.0, 1000.0),   # [N m/rad] prosthetic ankles and keels 300-1000 N m/rad (the preset's source, [a])
}
BOUNDS: dict[str, tuple[float, float]] = {**FOOT_BOUNDS, **SOLE_BOUNDS}
LOG = {n for n in FOOT_BOUNDS if coordinates.BOUNDS[n][2]}
"""Searched in log space: the positive quantities that span decades."""
DEFAULT = ("arc1_R", "arc2_R", "arc3_R", "arc2_cx", "E", "K_T", "K_theta")
NOT_DESIGN = {
    **coordinates.NOT_FITTABLE,
    "T": "the gait's stance duration",
    "M_max": "the wearer's body mass, not the foot's",
    "M_min": "a numerical floor of the effective mass",
    "M_run": "the run case's effective mass, the wearer's",
    "g": "gravity",
    "v0": "the gait's heel-strike velocity, not the foot's",
    "v_impact": "the gait's impact velocity, not the foot's",
    "impact_velocity_factor": "the impact case's definition",
    "theta1_start": "the gait's leg angle, not the foot's",
    "theta1_end": "the gait's leg angle, not the foot's",
    "E_ground": "the ground's, not the foot's",
    "nu_ground": "the ground's, not the foot's",
    "arc2_cy": "it follows arc2_R: the ankle height is kept",
    **{f"arc{i}_{k}": "placed by the tangent joining to the mid-foot arc"
       for i in (1, N_ARCS) for k in ("cx", "cy")},
    **{f"arc{i}_{k}": "the arcs' spans of normal angles are kept"
       for i in range(1, N_ARCS + 1) for k in ("phi_a", "phi_b")},
}
"""Parameters that are not design variables, and why."""


@dataclass(frozen=True)
class DesignVariable:
    """One design variable: its bounds [SI] and whether it is searched in log space."""

    name: str
    lower: float
    upper: float
    log: bool

    def value(self, z: float) -> float:
        """The parameter's value at the search coordinate ``z``, within the bounds (exp(log(x)) may
        differ from x by a rounding)."""
        return min(max(math.exp(z) if self.log else float(z), self.lower), self.upper)

    def z(self, value: float) -> float:
        """The search coordinate of a value."""
        return math.log(value) if self.log else value

    def z_bounds(self) -> tuple[float, float]:
        return self.z(self.lower), self.z(self.upper)


@dataclass(frozen=True)
class Space:
    """The design variables over a base preset."""

    base: dict[str, float]
    variables: tuple[DesignVariable, ...]

    @property
    def names(self) -> list[str]:
        return [v.name for v in self.variables]

    def start(self) -> np.ndarray:
        """The base preset's coordinates, clipped into the bounds."""
        z = [min(max(v.z(self.base[v.name]), v.z(v.lower)), v.z(v.upper)) for v in self.variables]
        return np.array(z)

    def values(self, z: np.ndarray) -> dict[str, float]:
        """The base preset with the design variables at ``z``, its sole re-joined."""
        out = dict(self.base)
        for var, zi in zip(self.variables, z):
            out[var.name] = var.value(float(zi))
        return place_sole(out, self.base) if set(self.names) & set(SOLE_BOUNDS) else out


def ankle_height(values: dict[str, float]) -> float:
    """[m] Depth of the mid-foot circle's lowest point below the ankle."""
    return values["arc2_R"] - values["arc2_cy"]


def place_sole(values: dict[str, float], base: dict[str, float]) -> dict[str, float]:
    """``values`` with the mid-foot arc at the base's ankle height and the end arcs joined to it."""
    return join_tangent(dict(values, arc2_cy=values["arc2_R"] - ankle_height(base)))


def sole_ends(values: dict[str, float]) -> tuple[tuple[float, float], tuple[float, float]]:
    """[m] The heel end (arc 1 at phi_a) and the toe end (the last arc at phi_b), foot frame."""
    heel = arc_point(*(values[f"arc1_{k}"] for k in ("cx", "cy", "R", "phi_a")))
    toe = arc_point(*(values[f"arc{N_ARCS}_{k}"] for k in ("cx", "cy", "R", "phi_b")))
    return heel, toe


def sole_length(values: dict[str, float]) -> float:
    """[m] The sole's length: from the heel end to the toe end along x (the foot's long axis)."""
    heel, toe = sole_ends(values)
    return toe[0] - heel[0]


def default_space(base: dict[str, float]) -> Space:
    return parse_vary(list(DEFAULT), base)


def parse_vary(items: list[str], base: dict[str, float]) -> Space:
    """``--vary NAME[=LO:HI]`` items (the default set when empty): one-line InputErrors for an
    unknown name, one that is no design variable, a malformed range, LO >= HI, a name twice, or a
    bound the model refuses (e.g. a negative stiffness)."""
    variables: dict[str, DesignVariable] = {}
    for item in items or DEFAULT:
        name, sep, rng = (s.strip() for s in item.partition("="))
        _check_name(name, item)
        lo, hi = _parse_range(item, rng) if sep else BOUNDS[name]
        if name in variables:
            raise InputError(f"$vary {name}: given twice")
        variables[name] = DesignVariable(name, lo, hi, name in LOG)
        if name in LOG and lo <= 0:
            raise InputError(f"$vary {item!r}: {name} is searched in log space, LO must be positive")
        for bound in (lo, hi):
            trial = dict(base, **{name: bound})
            try:
                check(place_sole(trial, base) if name in SOLE_BOUNDS else trial, f"$vary {item}")
            except InputError as exc:
                raise InputError(f"{exc.template} (at the bound {bound:g})") from None
    return Space(dict(base), tuple(variables.values()))


def _check_name(name: str, item: str) -> None:
    if name in NOT_DESIGN:
        raise InputError(f"$vary {item!r}: {name} is not a design variable ({NOT_DESIGN[name]})")
    if name not in BOUNDS:
        raise InputError(f"$vary {item!r}: unknown parameter {name!r} (design variables: {', '.join(BOUNDS)})")


def _parse_range(item: str, rng: str) -> tuple[float, float]:
    lo_s, colon, hi_s = rng.partition(":")
    if not colon:
        raise InputError(f"$vary {item!r}: give NAME or NAME=LO:HI, e.g. E=1e6:2e7")
    return ranges.number_range("vary", item, lo_s, hi_s)
