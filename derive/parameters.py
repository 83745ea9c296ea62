"""The model's parameters: one list, in the order of the parameter vector ``p`` of the generated C.

Every equation in ``derive/`` takes its parameters from :data:`SYMBOLS`; the code generator writes
this list (name, unit, description) into ``generated/manifest.json`` and the runtime reads it from
there, so the order is defined once, here.
"""
from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

N_ARCS = 3
"""Number of circular arcs of the sole (heel, mid-foot, toe). Structural: change it, run make derive."""

DAMPING_LAWS = ("viscous", "hunt-crossley", "lankarani-nikravesh", "flores")
"""Contact damping laws, selected at run time by the parameter ``law`` (its index in this tuple)."""
JUNCTIONS = ("patch", "sharp")
"""Contact stiffness at an arc junction, the runners' setting ``junction``: ``patch`` blends the
arcs' Hertz stiffness while the contact patch spans the junction (derive.contact.patch_share; contact
modes tangent and smooth), ``sharp`` switches it with the arc (the paper's model; contact mode sharp)."""


@dataclass(frozen=True)
class Parameter:
    name: str
    unit: str
    description: str
    differentiable: bool = True


def _arc_parameters(i: int) -> list[Parameter]:
    return [
        Parameter(f"arc{i}_cx", "m", f"arc {i}: centre x in the foot frame (ankle at the origin, x forward)", False),
        Parameter(f"arc{i}_cy", "m", f"arc {i}: centre y in the foot frame (y up)", False),
        Parameter(f"arc{i}_R", "m", f"arc {i}: radius", False),
        Parameter(f"arc{i}_phi_a", "rad", f"arc {i}: outward-normal angle where the arc starts (heel side)", False),
        Parameter(f"arc{i}_phi_b", "rad", f"arc {i}: outward-normal angle where the arc ends (toe side)", False),
    ]


PARAMETERS: tuple[Parameter, ...] = (
    Parameter("m_p", "kg", "mass of the prosthetic foot (Eq. 2)"),
    Parameter("M_max", "kg", "full effective body mass, M(t) = max(M_max w(t), M_min) (Eq. 3)"),
    Parameter("M_min", "kg", "floor of the effective mass, keeps the mass matrix invertible at heel strike"),
    Parameter("g", "m/s^2", "gravitational acceleration", False),
    Parameter("E", "Pa", "elastic modulus of the sole material (Hertz, Sec. 2)"),
    Parameter("nu", "-", "Poisson ratio of the sole material"),
    Parameter("E_ground", "Pa", "elastic modulus of the ground (inf: rigid ground)", False),
    Parameter("nu_ground", "-", "Poisson ratio of the ground", False),
    Parameter("K_T", "N/m", "vertical ankle spring stiffness (Eqs. 2-4)"),
    Parameter("K_theta", "N m/rad", "rotational ankle spring stiffness (Eq. 6)"),
    Parameter("zeta", "-", "damping factor of Eq. 5, c = 2 zeta sqrt(m k)"),
    Parameter("restitution", "-", "coefficient of restitution of the hysteresis damping laws"),
    Parameter("v_impact", "m/s", "initial impact velocity of the hysteresis damping laws"),
    Parameter("law", "-", "contact damping law: 0 viscous, 1 Hunt-Crossley, 2 Lankarani-Nikravesh, 3 Flores", False),
    Parameter("n_spheres", "-", "spheres per arc discretizing the sole; 0: continuous tangent point", False),
    Parameter("H_ref", "m", "ankle height above the ground at touchdown, where Delta q2 = 0 (Eq. 12)", False),
    *[q for i in range(1, N_ARCS + 1) for q in _arc_parameters(i)],
)

NAMES: tuple[str, ...] = tuple(q.name for q in PARAMETERS)
SYMBOLS: dict[str, sp.Symbol] = {q.name: sp.Symbol(q.name, real=True) for q in PARAMETERS}


def vector() -> list[sp.Symbol]:
    """The parameter symbols in the order of the generated parameter vector ``p``."""
    return [SYMBOLS[n] for n in NAMES]


def arcs() -> list[tuple[sp.Symbol, sp.Symbol, sp.Symbol, sp.Symbol, sp.Symbol]]:
    """Per arc: (cx, cy, R, phi_a, phi_b) symbols, heel first."""
    s = SYMBOLS
    return [tuple(s[f"arc{i}_{k}"] for k in ("cx", "cy", "R", "phi_a", "phi_b")) for i in range(1, N_ARCS + 1)]
