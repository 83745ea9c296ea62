"""Equations of motion, Eqs. 1-6: two vertical degrees of freedom and the passive ankle angle.

State ``x = (q1, q3, u1, u3)``: foot-base and body displacements [m] and velocities [m/s], positive
downwards. Inputs ``u = (w, theta1)``: the share of body weight on the prosthesis [-] (the effective
mass is ``M = max(M_max w, M_min)``) and the leg angle [rad]. ``theta2`` is the unknown of Eq. 6.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import sympy as sp

from derive import contact, parameters, sole

Q1, Q3, U1, U3 = sp.symbols("q1 q3 u1 u3", real=True)
W, THETA1, THETA2 = sp.symbols("w theta1 theta2", real=True)
SIN, COS = sp.symbols("sin_theta cos_theta", real=True)
"""sin and cos of theta1 + theta2, where ``build(..., trig=True)`` takes them as given."""
DQ2 = sp.Symbol("Delta_q2", real=True)
"""Delta q2 held over a step by the incremental rolling of Eqs. 10-12 (``rolling="incremental"``)."""
HEEL_SIDE = tuple(sp.Symbol(f"heel_side_{j}", real=True) for j in range(1, parameters.N_ARCS))
"""Per arc junction: 1 if the contact lies on its heel side, 0 if it has passed it. ``build(...,
sides=True)`` takes the arc from these (Eq. 6's solver chooses them), else from the foot angle."""
ROLLING = ("exact", "incremental")
STATE = (Q1, Q3, U1, U3)
INPUTS = (W, THETA1)


@dataclass(frozen=True)
class Model:
    """Every expression of the model, in the symbols STATE, INPUTS, THETA2 and the parameters."""

    residual: sp.Expr        # Eq. 6 as K_theta theta2 - F_C e = 0 [N m]
    residual_dtheta2: sp.Expr
    residual_at_junctions: tuple[sp.Expr, ...]   # the same at each junction's foot angle, on the arc before it
    rhs: tuple[sp.Expr, ...]  # dx/dt
    outputs: dict[str, sp.Expr]


def effective_mass() -> sp.Expr:
    """M(t) = max(M_max w(t), M_min): zero-to-full body mass as weight passes onto the foot (Sec. 2)."""
    s = parameters.SYMBOLS
    return sp.Max(s["M_max"] * W, s["M_min"])


def sqrtm_2x2(A: sp.Matrix) -> sp.Matrix:
    """Principal square root of a symmetric positive semi-definite 2x2 matrix, in closed form:
    sqrt(A) = (A + s I) / t with s = sqrt(det A), t = sqrt(tr A + 2 s)."""
    s = sp.sqrt(A.det())
    return (A + s * sp.eye(2)) / sp.sqrt(A.trace() + 2 * s)


def ankle_damping_matrix(M: sp.Expr) -> sp.Matrix:
    """Eq. 5 for the ankle element, c = 2 zeta sqrt(m k), with the matrix square root taken as
    m^(1/2) sqrtm(m^(-1/2) k m^(-1/2)) m^(1/2): symmetric, and every undamped mode gets the ratio
    zeta."""
    s = parameters.SYMBOLS
    half = sp.diag(sp.sqrt(s["m_p"]), sp.sqrt(M))
    k = s["K_T"] * sp.Matrix([[1, -1], [-1, 1]])
    inner = half.inv() * k * half.inv()
    return (2 * s["zeta"] * half * sqrtm_2x2(inner) * half).applyfunc(sp.simplify)


def ankle_damper(M: sp.Expr) -> sp.Expr:
    """C_T of the ankle: the matrix of Eq. 5 (:func:`ankle_damping_matrix`) is C_T [[1, -1], [-1, 1]]
    for the ankle spring (k of rank one), a single damper C_T = 2 zeta sqrt(mu K_T) with
    mu = m_p M / (m_p + M) the reduced mass (:func:`_check_single_damper` proves it)."""
    _check_single_damper()
    return _single_damper(M)


def _single_damper(M: sp.Expr) -> sp.Expr:
    """2 zeta sqrt(mu K_T), mu = m_p M / (m_p + M)."""
    s = parameters.SYMBOLS
    return 2 * s["zeta"] * sp.sqrt(s["K_T"] * s["m_p"] * M / (s["m_p"] + M))


@cache
def _check_single_damper() -> None:
    """Refuse to derive if Eq. 5's matrix differs from the single damper (symbolically)."""
    s = parameters.SYMBOLS
    pos = {s[n]: sp.Symbol(n, positive=True) for n in ("zeta", "K_T", "m_p")}
    M = sp.Symbol("M", positive=True)
    c = _single_damper(M).subs(pos)
    if sp.simplify(ankle_damping_matrix(M).subs(pos) - c * sp.Matrix([[1, -1], [-1, 1]])) != sp.zeros(2, 2):
        raise AssertionError("Eq. 5: the ankle damping matrix is not a single damper")


def build(mode: str = "tangent", rolling: str = "exact", sides: bool = False, trig: bool = False) -> Model:
    """Assemble Eqs. 1-6 with the contact geometry of :mod:`derive.sole` in the given contact mode.

    ``rolling="exact"``: Delta q2 from the support function; ``"incremental"``: Delta q2 is the
    symbol :data:`DQ2`, accumulated step by step with Eq. 12 by the code generator. ``sides``
    (modes tangent and smooth): the arc is chosen by the symbols :data:`HEEL_SIDE`. ``trig``:
    sin and cos of the foot angle are the symbols :data:`SIN`, :data:`COS` (the solver updates
    them as it turns the foot, derive.codegen), theta2 enters otherwise only linearly.
    """
    s = parameters.SYMBOLS
    theta = THETA1 + THETA2
    heel_side = tuple(h > sp.Rational(1, 2) for h in HEEL_SIDE) if sides and mode != "spheres" else None
    c = sole.contact(theta, mode, heel_side)
    force, residual = eq6(theta, THETA2, c)
    dq2 = sole.delta_q2(theta, c) if rolling == "exact" else DQ2
    q2 = Q1 + dq2                                           # Eq. 1
    M = effective_mass()
    damping = ankle_damper(M) * (U1 - U3)
    spring = s["K_T"] * (Q3 - q2)
    a1 = (s["m_p"] * s["g"] + spring - force - damping) / s["m_p"]   # Eq. 2
    a3 = (M * s["g"] - spring + damping) / M                          # Eq. 3
    outputs = {
        "q1_m": Q1, "q2_m": q2, "q3_m": Q3, "u1_m_s": U1, "u3_m_s": U3,
        "theta1_rad": THETA1, "theta2_rad": THETA2, "contact_force_N": force,
        "contact_x_m": c.x, "lever_arm_m": sole.lever_arm(c, theta), "active": c.index, "effective_mass_kg": M,
        "eq6_residual_Nm": residual, "delta_q2_m": dq2,
    }
    model = Model(residual, sp.diff(residual, THETA2), junction_residuals(mode) if heel_side else (),
                  (U1, U3, a1, a3), outputs)
    return _given_trig(model, theta) if trig else model


def _given_trig(model: Model, theta: sp.Expr) -> Model:
    """The model with sin(theta), cos(theta) replaced by SIN, COS; refuses any other transcendental
    function of theta2 (but of the sphere index, which is piecewise constant in it)."""
    def sub(e: sp.Expr) -> sp.Expr:
        out = e.subs({sp.sin(theta): SIN, sp.cos(theta): COS})
        steps = out.xreplace({f: sp.Dummy() for f in out.atoms(sp.floor)})   # sphere indices: piecewise constant
        left = [f for f in steps.atoms(sp.sin, sp.cos, sp.tan, sp.atan, sp.exp, sp.log, sp.tanh)
                if THETA2 in f.free_symbols]
        if left:
            raise AssertionError(f"theta2 still inside {left[:3]}")
        return out
    return Model(sub(model.residual), sub(model.residual_dtheta2), model.residual_at_junctions,
                 tuple(sub(e) for e in model.rhs), {k: sub(v) for k, v in model.outputs.items()})


def junction_residuals(mode: str) -> tuple[sp.Expr, ...]:
    """Eq. 6's residual at the foot angle of each junction, theta_j = -pi/2 - b_j, on the arc before
    it (Eq. 6's solver compares its sign, derive.codegen.Builder.sides); theta_j in closed form, so
    that everything of the sole alone in it is a constant of the parameters."""
    out = []
    n = len(HEEL_SIDE)
    for j, b in enumerate(sole.junction_angles()):
        theta = -sp.pi / 2 - b
        on_arc = tuple(sp.true if k >= j else sp.false for k in range(n))
        out.append(eq6(theta, theta - THETA1, sole.contact(theta, mode, on_arc))[1])
    return tuple(out)


def eq6(theta: sp.Expr, theta2: sp.Expr, c: sole.Contact) -> tuple[sp.Expr, sp.Expr]:
    """The contact force F_C and Eq. 6 as a residual, K_theta theta2 - F_C e(theta) [N m]
    (the paper's K_H q1 is F_C, the Hertz force with its damping)."""
    force = contact.active_contact_force(Q1, U1, c)
    return force, parameters.SYMBOLS["K_theta"] * theta2 - force * sole.lever_arm(c, theta)
