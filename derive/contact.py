"""Hertz contact of the activated sphere with the ground, and its damping laws (Sec. 2, Eq. 5)."""
from __future__ import annotations

import sympy as sp

from derive import parameters, sole

DELTA_REG = sp.Float(1e-24)
"""[m] Added to the penetration under its square root: keeps d(delta^(1/4))/d(delta) finite at
first touch (viscous law); changes the Hertz force by the relative DELTA_REG / (2 delta), 5e-19 at
1 um, and the damping force by less than 1e-5 relative at 1 mm of deformation."""


SMOOTH_DELTA = sp.Float(1e-13)
"""[m] Width of the smooth maximum of the penetration (smooth mode): (delta + sqrt(delta^2 + eps^2)) / 2
exceeds max(delta, 0) by at most eps / 2, at delta = 0. So small because the viscous damping of
Eq. 5 grows as delta^(1/4): at touchdown (delta = 0, ddelta = v0) it adds
c (eps/2)^(1/4) v0 ~ 0.35 N (preset; 11 N with eps = 1e-7 m), and the Hertz force K_H (eps/2)^(3/2)
is 1e-14 N. In a stance delta is zero only at the heel strike, where the state is given, so the
width does not need to be resolved by the time step."""
SMOOTH_FORCE = sp.Float(0.01)
"""[N] Width of the smooth maximum of the contact force (smooth mode): it adds at most 5 mN (where
the damped force crosses zero) and eps^2 / (4 F) elsewhere, below 1e-4 N above 0.25 N; force-plate
noise is newtons."""


def smooth_max0(x: sp.Expr, eps: sp.Expr) -> sp.Expr:
    """(x + sqrt(x^2 + eps^2)) / 2: a smooth max(x, 0), above it by at most eps / 2 (at x = 0)."""
    return (x + sp.sqrt(x**2 + eps**2)) / 2


class Step(sp.Function):
    """1 where x > 0, else 0: the slope of :class:`PositivePart` (its value at 0 exactly never
    matters here: the damped contact force is zero there only without contact, where its slope is
    zero too)."""

    nargs = 1

    @staticmethod
    def casadi(x):  # noqa: ANN001, ANN205 (a CasADi expression)
        return x > 0

    @staticmethod
    def _imp_(x):  # noqa: ANN001, ANN205 (NumPy arrays)
        import numpy as np
        return (np.asarray(x) > 0).astype(float)


class PositivePart(sp.Function):
    """max(x, 0), whose derivative is :class:`Step` (SymPy's Heaviside would be printed for NumPy as
    a Piecewise folded over the whole argument, exponentially many conditions)."""

    nargs = 1

    def fdiff(self, argindex: int = 1) -> sp.Expr:
        return Step(self.args[0])

    def translated(self) -> sp.Expr:
        return sp.Max(self.args[0], 0)

    @staticmethod
    def _imp_(x):  # noqa: ANN001, ANN205 (NumPy arrays)
        import numpy as np
        return np.maximum(x, 0.0)


def _positive(x: sp.Expr, eps: sp.Expr, smooth: bool) -> sp.Expr:
    return smooth_max0(x, eps) if smooth else PositivePart(x)


def effective_modulus() -> sp.Expr:
    """E* of Hertz theory for two materials, 1/E* = (1 - nu^2)/E + (1 - nu_g^2)/E_g.

    A rigid ground (E_g = inf) gives E* = E / (1 - nu^2) (Johnson, 1985).
    """
    s = parameters.SYMBOLS
    return 1 / ((1 - s["nu"] ** 2) / s["E"] + (1 - s["nu_ground"] ** 2) / s["E_ground"])


def hertz_stiffness(R: sp.Expr) -> sp.Expr:
    """K_H = 4/3 E* sqrt(R): sphere of radius R on a half-space [N/m^(3/2)]."""
    return sp.Rational(4, 3) * effective_modulus() * sp.sqrt(R)


def penetration(delta: sp.Expr, smooth: bool = False) -> tuple[sp.Expr, sp.Expr]:
    """The penetration where it is positive, max(delta, 0) (smooth: :func:`smooth_max0` with
    :data:`SMOOTH_DELTA`), and its square root, taken once for every power of it the law needs
    (regularised by :data:`DELTA_REG`)."""
    d = _positive(delta, SMOOTH_DELTA, smooth)
    return d, sp.sqrt(d + DELTA_REG)


def hertz_force(d: sp.Expr, root: sp.Expr, K_H: sp.Expr) -> sp.Expr:
    """F_H = K_H delta^(3/2), written K_H d sqrt(d) with d and sqrt(d) from :func:`penetration`."""
    return K_H * d * root


def viscous_coefficient(K_H: sp.Expr) -> sp.Expr:
    """c_H / delta^(1/4) of Eq. 5 on the contact element: c_H = 2 zeta sqrt(m_p k_H), with
    k_H = dF_H/d(delta) = 3/2 K_H delta^(1/2) the tangent stiffness."""
    s = parameters.SYMBOLS
    return 2 * s["zeta"] * sp.sqrt(s["m_p"] * sp.Rational(3, 2) * K_H)


def quarter_power(root: sp.Expr) -> sp.Expr:
    """delta^(1/4) of the viscous contact damping c_H = coefficient delta^(1/4) of Eq. 5, as the
    square root of :func:`penetration`'s root (less the regularisation's own: zero at delta = 0)."""
    return sp.sqrt(root) - DELTA_REG ** sp.Rational(1, 4)


PATCH_DELTA_MIN = sp.Float(1e-6)
"""[m] Smallest penetration whose patch sets the width of a junction's blend (at touchdown the
patch is a point; 1 um gives +-0.3 deg of normal angle on the toe arc)."""


def patch_extent(root: sp.Expr) -> sp.Expr:
    """sqrt(delta) with delta at least :data:`PATCH_DELTA_MIN`: the Hertz patch on an arc of radius R
    has the half-width a = sqrt(R delta) and so spans +-sqrt(delta / R) of normal angle."""
    return sp.Max(root, sp.sqrt(PATCH_DELTA_MIN))


def _clamp01(u: sp.Expr) -> sp.Expr:
    return sp.Min(sp.Max(u, 0), 1)


class Smootherstep(sp.Function):
    """6c^5 - 15c^4 + 10c^3 of c = u clamped to [0, 1]: from 0 to 1 with two continuous derivatives.

    Its derivative is 30 c^2 (1 - c)^2, zero where the clamp is active, so that the clamp's own
    derivative never appears; :meth:`translated` is the expression the code generator writes,
    ``_imp_`` the NumPy one that ``sympy.lambdify`` uses."""

    nargs = 1

    def fdiff(self, argindex: int = 1) -> sp.Expr:
        c = _clamp01(self.args[0])
        return 30 * c**2 * (1 - c) ** 2

    def translated(self) -> sp.Expr:
        c = _clamp01(self.args[0])
        return c**3 * (10 + c * (-15 + 6 * c))

    @staticmethod
    def _imp_(u):  # noqa: ANN001, ANN205 (NumPy arrays)
        import numpy as np
        c = np.clip(u, 0.0, 1.0)
        return c**3 * (10 + c * (-15 + 6 * c))


def patch_share(phi: sp.Expr, b: sp.Expr, inv_extent: sp.Expr, R_heel: sp.Expr, R_toe: sp.Expr) -> sp.Expr:
    """Share of the contact patch beyond the junction at normal angle b, for the contact at the
    normal angle phi: the patch (``inv_extent`` = 1 / :func:`patch_extent`) starts to cross the
    junction at phi = b - extent / sqrt(R_heel) and has crossed it at b + extent / sqrt(R_toe); in
    between the share follows :class:`Smootherstep` of the position, so the stiffness is twice
    continuously differentiable in the foot angle and Eq. 6 keeps a root (a real sole has no jump:
    near a tangent-continuous junction the patch presses on both radii). Written so that at phi = b
    the share depends on the radii alone, and with the one reciprocal of the extent."""
    heel, toe = 1 / sp.sqrt(R_heel), 1 / sp.sqrt(R_toe)
    return Smootherstep((phi - b) * inv_extent / (heel + toe) + heel / (heel + toe))


def arc_stiffnesses() -> tuple[list[sp.Expr], list[sp.Expr]]:
    """K_H and the viscous coefficient of each arc (of its spheres, sphere mode)."""
    K = [hertz_stiffness(a[2]) for a in parameters.arcs()]
    return K, [viscous_coefficient(k) for k in K]


def patch_shares(c: "sole.Contact", root: sp.Expr) -> list[sp.Expr]:
    """Per junction, the share of the contact patch beyond it (:func:`patch_share`): the stiffness
    of the blended modes is K_1 + sum_j share_j (K_(j+1) - K_j), the viscous coefficient alike."""
    radii = [a[2] for a in parameters.arcs()]
    inv_extent = 1 / patch_extent(root)
    return [patch_share(c.normal_angle, b, inv_extent, radii[j], radii[j + 1])
            for j, b in enumerate(sole.junction_angles())]


def hysteresis_factor() -> sp.Expr:
    """chi of F = K_H delta^(3/2) (1 + chi ddelta/v_impact), from the coefficient of restitution e,
    for the law selected by the parameter ``law`` (zero for the viscous law):
    Hunt and Crossley (1975): 3(1-e)/2; Lankarani and Nikravesh (1990): 3(1-e^2)/4;
    Flores et al. (2011): 8(1-e)/(5e).
    """
    s = parameters.SYMBOLS
    e, law = s["restitution"], s["law"]
    half = sp.Rational(1, 2)
    return sp.Piecewise((0, law < half), (3 * (1 - e) / 2, law < 1 + half),
                        (3 * (1 - e**2) / 4, law < 2 + half), (8 * (1 - e) / (5 * e), True))


def contact_force(d: sp.Expr, root: sp.Expr, ddelta: sp.Expr, K_H: sp.Expr, viscous: sp.Expr,
                  smooth: bool = False) -> sp.Expr:
    """Contact force F_C (Hertz plus the selected damping law), never pulling: F_C >= 0.

    ``d``, ``root`` from :func:`penetration`; ``K_H`` and ``viscous`` (the coefficient of
    :func:`viscous_coefficient`) of the contact (:func:`active_contact_force` writes the active
    contact's with :func:`damped_force` directly). With ``smooth``
    (smooth contact mode) the maximum is the smooth :func:`smooth_max0`.
    """
    return _positive(damped_force(d, root, ddelta, K_H, viscous), SMOOTH_FORCE, smooth)


def damped_force(d: sp.Expr, root: sp.Expr, ddelta: sp.Expr, K_H: sp.Expr, viscous: sp.Expr,
                 rate_last: bool = False) -> sp.Expr:
    """The Hertz force with the selected damping law, before :func:`contact_force` keeps it from
    pulling: linear in (``K_H``, ``viscous``).

    Written K_H d sqrt(d) (1 + chi ddelta / v_impact) + c_H ddelta: the factors of the penetration
    and its rate shared by every stiffness (three operations per stiffness). With ``rate_last``
    written A + C ddelta instead, A = F_H and C ddelta the law's coefficient (one constant per
    stiffness) times its penetration term times the rate (the term times the rate shared by every
    stiffness): c_H's delta^(1/4) for the viscous law, the Hertz force's d sqrt(d) times chi /
    v_impact for the others (one of the two is zero in every law; the term is chosen by a 0 or 1
    weight). The rate, the RK4 stage's velocity, is the value known last: it enters with two
    multiplications and an addition, not through the Hertz factor (1 + chi ddelta / v_impact)."""
    s = parameters.SYMBOLS
    is_viscous = s["law"] < sp.Rational(1, 2)
    if not rate_last:
        return (hertz_force(d, root, K_H) * (1 + hysteresis_factor() * ddelta / s["v_impact"])
                + sp.Piecewise((viscous, is_viscous), (0, True)) * quarter_power(root) * ddelta)
    coefficient = sp.Piecewise((viscous, is_viscous), (K_H * hysteresis_factor() / s["v_impact"], True))
    weight = Step(sp.Rational(1, 2) - s["law"])   # 1 for the viscous law, else 0: a weight, not a branch
    term = weight * quarter_power(root) + (1 - weight) * d * root
    return hertz_force(d, root, K_H) + coefficient * term * ddelta


def active_contact_force(delta: sp.Expr, ddelta: sp.Expr, c: "sole.Contact") -> sp.Expr:
    """F_C of the contact ``c`` at the penetration ``delta`` and its rate ``ddelta``.

    Written with the linearity of :func:`damped_force` in the stiffness: the force of each arc
    (sharp, spheres: the active one's chosen), or blended as that of the first arc plus each
    patch share times the damped force of the stiffness steps (K_(j+1) - K_j, ...): the forces of
    one penetration are computed once, for Eq. 6's every Newton step and every arc junction."""
    d, root = penetration(delta, c.smooth)
    K, visc = arc_stiffnesses()
    if not c.arcs or c.sharp:
        return c.select([_positive(damped_force(d, root, ddelta, k, v), SMOOTH_FORCE, c.smooth)
                         for k, v in zip(K, visc)])
    damped = damped_force(d, root, ddelta, K[0], visc[0], True) + sp.Add(*[
        f * damped_force(d, root, ddelta, K[j + 1] - K[j], visc[j + 1] - visc[j], True)
        for j, f in enumerate(patch_shares(c, root))])
    return _positive(damped, SMOOTH_FORCE, c.smooth)
