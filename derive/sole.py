r"""Sole geometry: the tangent contact point, the lever arm ``e`` and the rolling of the ankle.

Frames and signs (used everywhere in footsim)::

        y (up)                         foot frame: origin at the ankle pin A,
        ^                              x forward (towards the toe), y up, fixed to the foot.
        |    shank                     theta = theta1 + theta2 rotates the foot frame
        |   /                          counter-clockwise with respect to the ground:
        A ---------> x (forward)        theta > 0  toe up   (dorsiflexion side)
       / \                              theta < 0  toe down (plantar flexion, as in the paper)
  heel(    arcs    )toe                 arcs are given by the angle phi of their outward normal
       \__________/                     in the foot frame: heel ~ -150 deg, sole -90, toe ~ -30.
  ======= C =========== ground         C: contact point, where the ground line is tangent to
                                        the sole; its outward normal points straight down.

The outward normal that faces the ground has the foot-frame angle ``phi_g = -pi/2 - theta``;
the arc whose span ``[phi_a, phi_b]`` contains ``phi_g`` touches the ground at
``c + R (cos phi_g, sin phi_g)``. The vertical generalized displacements q1, q2, q3 of the paper are
positive downwards; ``Delta q2 > 0`` lowers the ankle.
"""
from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from derive import parameters


class floor(sp.floor):
    """floor with the derivative zero (almost everywhere), so that Eq. 6 can be differentiated."""

    def fdiff(self, argindex: int = 1) -> sp.Expr:
        return sp.S.Zero


@dataclass(frozen=True)
class Contact:
    """Contact point in the foot frame, the radius that enters Hertz, and the active arc/sphere.

    ``conditions`` are in Piecewise order: arc i (0-based) is the active one when conditions[i] is
    the first that holds; :meth:`select` picks a per-arc value with them. ``smooth`` (smooth contact mode): the contact law uses smooth maxima.
    ``normal_angle`` is phi_g, the foot-frame angle of the outward normal at the contact.
    """

    x: sp.Expr
    y: sp.Expr
    R: sp.Expr
    index: sp.Expr
    conditions: tuple[sp.Basic, ...]
    normal_angle: sp.Expr
    smooth: bool = False
    arcs: bool = True    # False: sphere mode (no junctions to blend over)
    sharp: bool = False  # the Hertz stiffness switches with the arc at a junction (mode sharp)
    angle: sp.Expr | None = None   # the foot angle of the tangent point, which ``lever`` and ``height`` are of
    lever: sp.Expr | None = None   # the lever arm e in closed form (tangent point: cx cos - cy sin)
    height: sp.Expr | None = None  # the ankle height in closed form (tangent point: R - cx sin - cy cos)

    def select(self, per_arc: list[sp.Expr]) -> sp.Expr:
        """The value of the active arc out of one value per arc."""
        return sp.Piecewise(*zip(per_arc, self.conditions))


def ground_normal_angle(theta: sp.Expr) -> sp.Expr:
    """Foot-frame angle of the outward sole normal that points at the ground."""
    return -sp.pi / 2 - theta


def arc_point(cx: sp.Expr, cy: sp.Expr, R: sp.Expr, phi: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
    """Point of an arc with outward-normal angle ``phi``."""
    return cx + R * sp.cos(phi), cy + R * sp.sin(phi)


def to_ground(x: sp.Expr, y: sp.Expr, theta: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
    """Ground-frame offsets from the ankle of the foot-frame point (x, y)."""
    return x * sp.cos(theta) - y * sp.sin(theta), x * sp.sin(theta) + y * sp.cos(theta)


def _clamp(v: sp.Expr, lo: sp.Expr, hi: sp.Expr) -> sp.Expr:
    return sp.Min(sp.Max(v, lo), hi)


def junction_angles() -> list[sp.Symbol]:
    """Normal angles b_j of the junctions between arc j and arc j + 1 (phi_b of arc j)."""
    return [a[4] for a in parameters.arcs()[:-1]]


def heel_side_conditions(theta: sp.Expr) -> tuple[sp.Basic, ...]:
    """Per junction: the contact lies on its heel side, phi_g < b_j."""
    phi = ground_normal_angle(theta)
    return tuple(phi < b for b in junction_angles())


def tangent_contact(theta: sp.Expr, heel_side: tuple[sp.Basic, ...] | None = None,
                    smooth: bool = False, sharp: bool = False) -> Contact:
    """Continuous mode: the tangent point, one expression per arc, the arc chosen piecewise.

    On arc i the point with outward normal phi_g is c_i + R_i (cos phi_g, sin phi_g)
    = c_i - R_i (sin theta, cos theta): the arc's centre and radius are chosen piecewise, then the
    one formula applies. ``heel_side`` (one condition per junction, default
    :func:`heel_side_conditions`) chooses the arc: the first whose junction the contact has not
    passed; Eq. 6's solver passes its own (derive.codegen), so that Newton's method works on one
    arc's smooth extension. Beyond the sole's ends the end arcs are extended; the runners report a
    contact that leaves the sole.
    """
    arcs = parameters.arcs()
    conds = (*(heel_side_conditions(theta) if heel_side is None else heel_side), sp.true)
    cx, cy, R, index = (sp.Piecewise(*zip(column, conds))
                        for column in zip(*[(a[0], a[1], a[2], sp.Integer(i)) for i, a in enumerate(arcs, start=1)]))
    sin, cos = sp.sin(theta), sp.cos(theta)
    # e = x cos - y sin and the height -(x sin + y cos) of the point (cx - R sin, cy - R cos), with
    # R (sin^2 + cos^2) = R applied: the radius drops out of e, and enters the height alone
    return Contact(cx - R * sin, cy - R * cos, R, index, conds, ground_normal_angle(theta), smooth, sharp=sharp,
                   angle=theta, lever=cx * cos - cy * sin, height=R - cx * sin - cy * cos)


def sphere_contact(theta: sp.Expr, n: sp.Expr) -> Contact:
    """Sphere mode: ``n`` spheres per arc, evenly spaced in normal angle; the lowest is activated.

    On a circle the lowest sample is the one whose normal is nearest the ground normal, so each arc
    offers one candidate (index by ``floor``, clamped to the arc); the lowest candidate wins.
    """
    phi = ground_normal_angle(theta)
    n = sp.Max(n, 1)
    candidates = []
    for i, (cx, cy, R, pa, pb) in enumerate(parameters.arcs()):
        step = (pb - pa) / n
        k = _clamp(floor((phi - pa) / step), 0, n - 1)
        x, y = arc_point(cx, cy, R, pa + (k + sp.Rational(1, 2)) * step)
        height = to_ground(x, y, theta)[1]
        candidates.append((x, y, R, i * n + k + 1, height))
    conds = tuple(sp.And(*[h <= other[4] for other in candidates[j + 1:]])
                  for j, (_, _, _, _, h) in enumerate(candidates))
    return Contact(*(sp.Piecewise(*[(cand[m], c) for cand, c in zip(candidates, conds)]) for m in range(4)), conds,
                   phi, arcs=False)


MODES = ("tangent", "spheres", "smooth", "sharp")
"""Contact modes; each is generated as its own set of C functions (``smooth`` with the exact
rolling only). ``tangent``: the tangent point, the Hertz stiffness blended over the contact patch at
the arc junctions; ``smooth``: the same with smooth maxima in the contact law (for the
identification's gradients at touchdown and lift-off); ``sharp``: the tangent point with the
paper's stiffness switched with the arc. New modes go at the end: the driver numbers them by their
position here."""


def contact(theta: sp.Expr, mode: str, heel_side: tuple[sp.Basic, ...] | None = None) -> Contact:
    """The active contact: the continuous tangent point (``tangent``, ``smooth``; on the arcs
    chosen by ``heel_side``, see :func:`tangent_contact`) or the activated one of n spheres per arc."""
    if mode in ("tangent", "smooth", "sharp"):
        return tangent_contact(theta, heel_side, smooth=mode == "smooth", sharp=mode == "sharp")
    return sphere_contact(theta, parameters.SYMBOLS["n_spheres"])


def lever_arm(c: Contact, theta: sp.Expr) -> sp.Expr:
    """Eq. 7: e = (x_c - y_c tan(theta)) cos(theta), the horizontal ankle-to-contact distance,
    written x_c cos(theta) - y_c sin(theta) (tan(theta) cos(theta) = sin(theta), also defined at
    theta = 90 deg)."""
    if c.lever is not None and theta == c.angle:
        return c.lever
    return c.x * sp.cos(theta) - c.y * sp.sin(theta)


def ankle_height(c: Contact, theta: sp.Expr) -> sp.Expr:
    """Height of the ankle above the ground: the sole's support function at ``theta``."""
    if c.height is not None and theta == c.angle:
        return c.height
    return -to_ground(c.x, c.y, theta)[1]


def distance(c: Contact) -> sp.Expr:
    """d of Fig. 2a: distance from the ankle (origin) to the contact point."""
    return sp.sqrt(c.x**2 + c.y**2)


def gamma(c: Contact, theta: sp.Expr) -> sp.Expr:
    """Eq. 9: gamma = atan(x_c / y_c), with x_c, y_c the horizontal (e) and vertical (ankle height)
    distances from the contact point to the ankle in the ground frame, so that y of Eq. 10 is the
    ankle height."""
    return sp.atan(lever_arm(c, theta) / ankle_height(c, theta))


def y_before(c: Contact, theta: sp.Expr) -> sp.Expr:
    """Eq. 10: y = d cos(gamma), the ankle height before the increment."""
    return distance(c) * sp.cos(gamma(c, theta))


def y_after(c: Contact, theta: sp.Expr, dtheta: sp.Expr) -> sp.Expr:
    """Eq. 11: y' = d cos(gamma + Delta theta), after turning by Delta theta about the contact point."""
    return distance(c) * sp.cos(gamma(c, theta) + dtheta)


def delta_q2_increment(theta: sp.Expr, dtheta: sp.Expr, mode: str) -> sp.Expr:
    """Eq. 12: the paper's incremental ankle drop Delta q2 = y - y' for the increment Delta theta (Eq. 8)."""
    c = contact(theta, mode)
    return y_before(c, theta) - y_after(c, theta, dtheta)


def delta_q2(theta: sp.Expr, c: Contact) -> sp.Expr:
    """Exact rolling drop of the ankle since touchdown: H_ref - H(theta), H the support function and
    H_ref its value at the foot angle of touchdown (parameter ``H_ref``, set by the runners from
    ``footsim_geometry``). d(Delta q2)/d(theta) = e, so Eq. 12 agrees with it to first order in
    Delta theta; the simulation uses this exact form: it depends on theta alone, not on the path,
    and does not accumulate the second-order error of Eq. 12 step after step."""
    return parameters.SYMBOLS["H_ref"] - ankle_height(c, theta)
