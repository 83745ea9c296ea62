"""Turn the SymPy model into CasADi functions (``make derive`` prints them as C, derive.c_printer).

Functions written to ``generated/footsim_model.c`` (plain C: pointer arguments, the inputs then the
outputs, sizes in the header), for each contact mode MODE of ``derive.sole.MODES`` (``tangent``,
``spheres``, ``smooth``):

* ``footsim_theta2_MODE(x, w_theta1, p) -> (theta2, residual)``: Eq. 6 by unrolled Newton steps.
* ``footsim_rhs_MODE(x, w_theta1, p) -> dx/dt`` and ``footsim_outputs_MODE(x, w_theta1, p) -> y``.
* ``footsim_geometry_MODE(theta, p) -> (x_c, y_c, R, active, e, ankle height, Delta q2)``.
* ``footsim_step_MODE(x, carry, p, stages, dt) -> (x_next, carry_next, y)``: one RK4 step;
  ``stages`` holds (w, theta1) at t, t + dt/2 and t + dt; ``y`` are the outputs at t; ``carry``
  (three values of theta2, first from ``footsim_seed_MODE``) warm-starts Eq. 6 and goes from step
  to step. Also as ``_prepare(p, dt, d)`` (the expressions of p and dt alone, once per run) and
  ``_fast(x, carry, stages, d, ...)``, which the stance driver calls.
* ``footsim_seed_MODE(x0, p, stages, dt) -> carry``: the first carry (theta2 at t = 0, -dt, -2 dt).
* ``footsim_step_dir_MODE(x, carry, dz, p, dp, stages, dt) -> (x_next, carry_next, dz_next, y, dy)``:
  the same step with one forward directional derivative: ``dz`` the derivative of (x, carry) along
  the direction ``dp`` of the parameters (modes ``tangent`` and ``smooth``): exact derivatives of
  the very map that ``footsim_step_MODE`` applies; the driver runs it on lanes, one direction per
  lane (the primal the same in every lane), and starts dz at zero (exact when the seed does not
  depend on p, as at a heel strike without force, where theta2 = 0).
* ``footsim_step_incremental_MODE(x, carry, p, stages, dt) -> (x_next, carry_next, y)``: the
  paper's incremental rolling, Eq. 12 applied once per step; ``carry`` also holds Delta q2
  (modes ``tangent`` and ``spheres``).
* ``footsim_contact_force(delta, ddelta, R, p) -> F_C``.

``footsim/csrc/run.c`` chains the step ``n`` times in C (``n`` is known only at run time, which
``mapaccum`` cannot express), so a whole stance is one compiled call.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import casadi as ca
import sympy as sp

from derive import contact, dynamics, parameters, sole
from derive.to_casadi import Translator

NEWTON_STEPS = 3
"""Newton iterations on Eq. 6 from a cold start (one fixed-point step from theta2 = 0)."""
WARM_NEWTON_STEPS = (2, 1, 1, 1)
"""Newton iterations on Eq. 6 at the first RK4 stage and at the later ones, each from a guess
with an O(dt^2) error (see rk4): the error left is O(dt^4), of RK4's order."""
MAX_NEWTON_STEP = 0.05
"""[rad] Largest change of theta2 in one Newton iteration: where Eq. 6 has no root (sphere mode,
e jumps between spheres) the iteration stays near the jump instead of running away."""
MAX_EXTRAPOLATION = 0.2
"""[rad] Largest change of the extrapolated Eq. 6 guesses of the later RK4 stages from the first
stage's solution (where Eq. 6 has no root the history alternates; unlimited extrapolation would
amplify it)."""
PREFIX = "footsim_"
SENSITIVITY_MODES = ("tangent", "smooth")
"""Contact modes with a directional-derivative step ``footsim_step_dir_MODE``."""
INCREMENTAL_MODES = ("tangent", "spheres", "sharp")
"""Contact modes generated with the incremental rolling too (the smooth mode serves the
identification, which uses the exact rolling)."""


@dataclass(frozen=True)
class Symbols:
    x: ca.SX
    u: ca.SX
    p: ca.SX


def _symbols() -> Symbols:
    return Symbols(ca.SX.sym("x", 4), ca.SX.sym("w_theta1", 2), ca.SX.sym("p", len(parameters.NAMES)))


def _translator(s: Symbols, theta2: ca.SX) -> Translator:
    mapping = {sym: s.x[i] for i, sym in enumerate(dynamics.STATE)}
    mapping.update({sym: s.u[i] for i, sym in enumerate(dynamics.INPUTS)})
    mapping.update({sym: s.p[i] for i, sym in enumerate(parameters.vector())})
    mapping[dynamics.THETA2] = theta2
    return Translator(mapping, frozenset(parameters.vector()), frozenset({dynamics.THETA2, dynamics.SIN, dynamics.COS}))


def _limit(step: ca.SX, bound: float = MAX_NEWTON_STEP) -> ca.SX:
    return ca.fmin(ca.fmax(step, -bound), bound)


def dense(f: ca.Function) -> ca.Function:
    """Check that every output of ``f`` is dense: the C driver and the callers read plain arrays."""
    for i in range(f.n_out()):
        if not f.sparsity_out(i).is_dense():
            raise ValueError(f"{f.name()}: output {f.name_out(i)} is sparse; wrap it in casadi.densify")
    return f


def differentiable_indices() -> list[int]:
    """Positions in ``p`` of the parameters that the sensitivities are taken for."""
    return [i for i, q in enumerate(parameters.PARAMETERS) if q.differentiable]


class Solved(NamedTuple):
    """Eq. 6 solved at one state: theta2, the model's residual there (its arc from the foot
    angle), the arc Newton worked on (sides) and sin, cos of theta."""

    theta2: ca.SX
    residual: ca.SX
    sides: ca.SX
    sin: ca.SX
    cos: ca.SX


def _taylor(x2: ca.SX, terms: int, power: int) -> ca.SX:
    """sum_k (-1)^k x^(2k + power) / (2k + power)!, k < terms, in Horner form over x2 = x^2
    (without the factor x^power)."""
    out = ca.SX(0)
    for k in reversed(range(terms)):
        out = (-1) ** k / math.factorial(2 * k + power) + x2 * out
    return out


def rotate(sin: ca.SX, cos: ca.SX, delta: ca.SX, terms: int) -> tuple[ca.SX, ca.SX]:
    """sin and cos of (angle + delta) from those of angle, with Taylor polynomials of sin of delta
    to the power 2 terms - 1 and of cos of delta to the power 2 terms: to rounding for
    |delta| <= 0.05 with 4 terms (a limited Newton step; the remainders 0.05^9/9! = 5e-18 and
    0.05^10/10! = 3e-20) and |delta| <= 1 with 9 (1/19! = 8e-18 and 1/20! = 4e-19), below half an
    ulp of 1 (1.1e-16): a few multiplications where sin and cos of the angle itself cost a
    library call each."""
    d2 = delta * delta
    s, c = delta * _taylor(d2, terms, 1), _taylor(d2, terms + 1, 0)
    return sin * c + cos * s, cos * c - sin * s


NEWTON_TERMS, STAGE_TERMS = 4, 9
"""Taylor terms of :func:`rotate` for a Newton step (|delta| <= MAX_NEWTON_STEP) and from one RK4
stage's foot angle to the next (|delta| <= MAX_EXTRAPOLATION plus the leg angle's change over
half a step; the runners refuse leg angles that change by more than 0.5 rad in that time)."""


class Builder:
    """CasADi functions of the model, built once from :func:`derive.dynamics.build`."""

    def __init__(self, mode: str, rolling: str = "exact") -> None:
        self.mode, self.rolling = mode, rolling
        self.sided = mode != "spheres"
        # Newton works on the arc the junction residuals choose (solver); the equations of motion
        # and the outputs take the arc from the foot angle, the model's own definition (model): the
        # same where the root lies on its arc; elsewhere the residual output says Eq. 6 is not met
        solver = dynamics.build(mode, rolling, sides=self.sided, trig=True)
        model = dynamics.build(mode, rolling, trig=True) if self.sided else solver   # spheres: one and the same
        s, t2, dq2 = _symbols(), ca.SX.sym("theta2"), ca.SX.sym("dq2")
        sides = ca.SX.sym("heel_side", len(dynamics.HEEL_SIDE))
        sin, cos = ca.SX.sym("sin_theta"), ca.SX.sym("cos_theta")
        tr = _translator(s, t2)
        tr.bind(dynamics.DQ2, dq2)
        tr.bind(dynamics.SIN, sin)
        tr.bind(dynamics.COS, cos)
        for h, v in zip(dynamics.HEEL_SIDE, ca.vertsplit(sides)):
            tr.bind(h, v)
        args = [s.x, s.u, s.p, t2, dq2, sides, sin, cos]
        self.output_names = list(model.outputs)
        self._residual = ca.Function("residual", args, [tr(solver.residual), tr(solver.residual_dtheta2)])
        self._model_residual = ca.Function("model_residual", args, [tr(model.residual)])
        self._at_junctions = ca.Function("at_junctions", [s.x, s.u, s.p],
                                         [ca.vertcat(*[tr(r) for r in solver.residual_at_junctions])])
        self._rhs = ca.Function("rhs_at", args, [ca.vertcat(*[tr(r) for r in model.rhs])])
        self._outputs = ca.Function("outputs_at", args, [ca.vertcat(*[tr(v) for v in model.outputs.values()])])
        self.s = s
        th, dth = sp.symbols("theta dtheta", real=True)
        c_th, c_dth = ca.SX.sym("theta"), ca.SX.sym("dtheta")
        tr_inc = Translator({sym: s.p[i] for i, sym in enumerate(parameters.vector())})
        tr_inc.bind(th, c_th)
        tr_inc.bind(dth, c_dth)
        self._increment = ca.Function("increment", [c_th, c_dth, s.p],
                                      [tr_inc(sole.delta_q2_increment(th, dth, mode))])

    def sides(self, x, u, p):
        """Per arc junction, whether Eq. 6 has its root on the heel side: its residual at the
        junction's foot angle -pi/2 - b_j, on the arc before it, is negative (the residual grows with
        theta2, and theta2 grows towards the heel). A junction is passed only when the arc before it
        has no root left, so that Newton's method below works on one arc's smooth extension (the
        lever arm has a kink at a junction, where the sole's curvature jumps). Sphere mode: unused."""
        if not self.sided:
            return ca.DM.zeros(len(dynamics.HEEL_SIDE))
        return self._at_junctions(x, u, p) < 0

    def theta2(self, x, u, p, guess=None, stage=0, trig=None, dq2=0) -> Solved:
        """Eq. 6 solved by Newton's method on the arc chosen by :meth:`sides`, unrolled in the
        expression graph (code-generatable); cold-started by a fixed-point step from theta2 = 0, or
        warm-started from ``guess`` (each step then limited to MAX_NEWTON_STEP, and sin, cos of the
        foot angle turned along by :func:`rotate` from ``trig``, those at the guess)."""
        sides = self.sides(x, u, p)
        if guess is None:
            angle = lambda t: (ca.sin(u[1] + t), ca.cos(u[1] + t))  # noqa: E731
            r0 = self._residual(x, u, p, 0, dq2, sides, *angle(0))[0]
            t = -r0 / p[parameters.NAMES.index("K_theta")]
            sin, cos = angle(t)
            for _ in range(NEWTON_STEPS):
                r, dr = self._residual(x, u, p, t, dq2, sides, sin, cos)
                t = t - r / dr
                sin, cos = angle(t)
        else:
            t = guess
            sin, cos = trig if trig is not None else (ca.sin(u[1] + t), ca.cos(u[1] + t))
            for _ in range(WARM_NEWTON_STEPS[stage]):
                r, dr = self._residual(x, u, p, t, dq2, sides, sin, cos)
                step = -_limit(r / dr)
                t = t + step
                sin, cos = rotate(sin, cos, step, NEWTON_TERMS)
        return Solved(t, self._model_residual(x, u, p, t, dq2, sides, sin, cos), sides, sin, cos)

    def rhs(self, x, u, p, solved: Solved | None = None, dq2=0):
        q = self.theta2(x, u, p, dq2=dq2) if solved is None else solved
        return self._rhs(x, u, p, q.theta2, dq2, q.sides, q.sin, q.cos)

    def outputs(self, x, u, p, solved: Solved | None = None, dq2=0):
        q = self.theta2(x, u, p, dq2=dq2) if solved is None else solved
        return self._outputs(x, u, p, q.theta2, dq2, q.sides, q.sin, q.cos)

    def rk4(self, x, p, stages, dt, carry, dq2=0):
        """One classical Runge-Kutta step: (x_next, carry_next, outputs at the start of the step, and
        Eq. 6 solved at its first stage).

        ``carry = (theta2 at the last stage of the step before, theta2 at the first stage of the
        two steps before)``. Each stage takes WARM_NEWTON_STEPS Newton steps on Eq. 6 from a guess:
        the last step's final stage, the previous stage, or the first stage's solution extrapolated
        (quadratically) in time from the two steps before, by at most MAX_EXTRAPOLATION; the
        residual at the first stage is an output. sin and cos of the foot angle are taken once,
        at the first guess, and turned along (:func:`rotate`) from stage to stage.
        """
        u0, uh, u1 = stages[0:2], stages[2:4], stages[4:6]
        q1 = self.theta2(x, u0, p, carry[0], 0, dq2=dq2)
        t1 = q1.theta2
        slope, curve = (3 * t1 - 4 * carry[1] + carry[2]) / 2, (t1 - 2 * carry[1] + carry[2]) / 2
        k1 = self.rhs(x, u0, p, q1, dq2)
        x2 = x + dt / 2 * k1
        jump = _limit(slope / 2 + curve / 4, MAX_EXTRAPOLATION)
        q2 = self.theta2(x2, uh, p, t1 + jump, 1, rotate(q1.sin, q1.cos, uh[1] - u0[1] + jump, STAGE_TERMS), dq2)
        k2 = self.rhs(x2, uh, p, q2, dq2)
        x3 = x + dt / 2 * k2
        q3 = self.theta2(x3, uh, p, q2.theta2, 2, (q2.sin, q2.cos), dq2)
        k3 = self.rhs(x3, uh, p, q3, dq2)
        x4 = x + dt * k3
        jump = _limit(slope + curve, MAX_EXTRAPOLATION)
        q4 = self.theta2(x4, u1, p, t1 + jump, 3, rotate(q1.sin, q1.cos, u1[1] - u0[1] + jump, STAGE_TERMS), dq2)
        k4 = self.rhs(x4, u1, p, q4, dq2)
        x_next = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        return x_next, ca.vertcat(q4.theta2, t1, carry[1]), self.outputs(x, u0, p, q1, dq2)

    def seed(self, x, p, stages, dt):
        """The first carry of :meth:`rk4`: theta2 at t = 0, -dt, -2 dt, Eq. 6 cold-solved along the
        initial velocity (inputs extrapolated linearly), so that the first step extrapolates well."""
        u0, u1 = stages[0:2], stages[4:6]
        slope = self.rhs(x, u0, p)
        return ca.vertcat(*[self.theta2(x - k * dt * slope, u0 - k * (u1 - u0), p).theta2 for k in (0, 1, 2)])

    def incremental_step(self, x, carry, p, stages, dt):
        """RK4 step with Delta q2 held, then advanced by Eq. 12 over the step's angle increment (Eq. 8).

        ``carry = (the carry of :meth:`rk4`, Delta q2)``.
        """
        x_next, warm, y = self.rk4(x, p, stages, dt, carry[0:3], carry[3])
        theta_n = y[self.output_names.index("theta1_rad")] + y[self.output_names.index("theta2_rad")]
        t_next = self.theta2(x_next, stages[4:6], p, warm[0], dq2=carry[3]).theta2
        dtheta = stages[5] + t_next - theta_n
        return x_next, ca.vertcat(t_next, warm[1:], carry[3] + self._increment(theta_n, dtheta, p)), y

    def functions(self) -> list[ca.Function]:
        """Every function of this contact mode (and rolling) that is written to C."""
        s, m = self.s, self.mode
        if self.rolling == "incremental":
            carry, stages, dt = ca.SX.sym("carry", 4), ca.SX.sym("stages", 6), ca.SX.sym("dt")
            # (the seed of the carry is footsim_seed_MODE; Delta q2 starts at zero)
            return [dense(ca.Function(f"{PREFIX}step_incremental_{m}", [s.x, carry, s.p, stages, dt],
                                      list(self.incremental_step(s.x, carry, s.p, stages, dt)),
                                      ["x", "carry", "p", "stages", "dt"], ["x_next", "carry_next", "y"],
                                      {"cse": True}))]
        theta, stages, dt, carry = ca.SX.sym("theta"), ca.SX.sym("stages", 6), ca.SX.sym("dt"), ca.SX.sym("carry", 3)
        t2, res = self.theta2(s.x, s.u, s.p)[:2]
        x_next, carry_next, y = self.rk4(s.x, s.p, stages, dt, carry)
        ins, names = [s.x, s.u, s.p], ["x", "w_theta1", "p"]
        opts = {"cse": True}
        out = [
            ca.Function(f"{PREFIX}theta2_{m}", ins, [t2, res], names, ["theta2", "residual"], opts),
            ca.Function(f"{PREFIX}rhs_{m}", ins, [self.rhs(s.x, s.u, s.p)], names, ["xdot"], opts),
            ca.Function(f"{PREFIX}outputs_{m}", ins, [self.outputs(s.x, s.u, s.p)], names, ["y"], opts),
            ca.Function(f"{PREFIX}geometry_{m}", [theta, s.p], self._geometry(theta, s.p, m), ["theta", "p"],
                        ["x_c", "y_c", "R", "active", "e", "ankle_height", "delta_q2"], opts),
            ca.Function(f"{PREFIX}step_{m}", [s.x, carry, s.p, stages, dt], [x_next, carry_next, y],
                        ["x", "carry", "p", "stages", "dt"], ["x_next", "carry_next", "y"], opts),
            ca.Function(f"{PREFIX}seed_{m}", [s.x, s.p, stages, dt], [self.seed(s.x, s.p, stages, dt)],
                        ["x", "p", "stages", "dt"], ["carry"], opts),
        ]
        if m in SENSITIVITY_MODES:
            z, z_next = ca.vertcat(s.x, carry), ca.vertcat(x_next, carry_next)
            dz, dp = ca.SX.sym("dz", z.numel()), ca.SX.sym("dp", s.p.numel())
            seed = ca.vertcat(dz, dp)
            dz_next = ca.densify(ca.jtimes(z_next, ca.vertcat(z, s.p), seed))
            dy = ca.densify(ca.jtimes(y, ca.vertcat(z, s.p), seed))
            out.append(ca.Function(f"{PREFIX}step_dir_{m}", [s.x, carry, dz, s.p, dp, stages, dt],
                                   [x_next, carry_next, dz_next, y, dy],
                                   ["x", "carry", "dz", "p", "dp", "stages", "dt"],
                                   ["x_next", "carry_next", "dz_next", "y", "dy"], opts))
        return [dense(f) for f in out]

    @staticmethod
    def _geometry(theta: ca.SX, p: ca.SX, mode: str) -> list[ca.SX]:
        th = dynamics.THETA1
        c = sole.contact(th, mode)
        exprs = [c.x, c.y, c.R, c.index, sole.lever_arm(c, th), sole.ankle_height(c, th), sole.delta_q2(th, c)]
        mapping = {sym: p[i] for i, sym in enumerate(parameters.vector())}
        mapping[dynamics.THETA1] = theta
        tr = Translator(mapping)
        return [tr(e) for e in exprs]


def contact_force_function() -> ca.Function:
    """``footsim_contact_force(delta, ddelta, R, p) -> F_C``: the contact law alone."""
    delta, ddelta, radius = (ca.SX.sym(n) for n in ("delta", "ddelta", "R"))
    p = ca.SX.sym("p", len(parameters.NAMES))
    d, dd, r = sp.symbols("delta ddelta R", real=True)
    mapping = {sym: p[i] for i, sym in enumerate(parameters.vector())}
    mapping.update({d: delta, dd: ddelta, r: radius})
    K_H = contact.hertz_stiffness(r)
    pos, root = contact.penetration(d)
    force = Translator(mapping)(contact.contact_force(pos, root, dd, K_H, contact.viscous_coefficient(K_H)))
    return dense(ca.Function(PREFIX + "contact_force", [delta, ddelta, radius, p], [force],
                             ["delta", "ddelta", "R", "p"], ["F_C"], {"cse": True}))


LANES_FUNCTIONS = (f"{PREFIX}step_tangent", f"{PREFIX}step_sharp",
                   *(f"{PREFIX}step_dir_{m}" for m in SENSITIVITY_MODES))
"""Steps also printed on lanes: many stances at once (footsim/csrc/batch.c), many directions of
one stance at once (footsim/csrc/run.c's footsim_run_sens)."""


def invariant_inputs(f: ca.Function) -> tuple[str, ...]:
    """Inputs whose values stay fixed over a run: the steps' expressions of them alone are
    computed once per run (derive.c_printer's ``_prepare``)."""
    if "_step_dir" in f.name():
        return ("p", "dp", "dt")
    return ("p", "dt") if "_step" in f.name() else ()


def all_functions() -> tuple[list[ca.Function], list[str]]:
    """Every generated function, and the names of the output channels."""
    builders = [Builder(mode, rolling) for rolling in dynamics.ROLLING for mode in sole.MODES
                if rolling == "exact" or mode in INCREMENTAL_MODES]
    functions = [f for b in builders for f in b.functions()] + [contact_force_function()]
    return functions, builders[0].output_names
