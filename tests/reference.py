"""An independent NumPy re-implementation of the footsim model, for cross-checks in the tests.

Written from the paper (Eqs. 1-12) and the frame conventions of ``derive/sole.py``'s docstring, not
from the SymPy expressions: geometry by rotating foot-frame points, the sphere mode by an argmin
over every sphere of the sole, Eq. 6 by bisection. Everything is vectorized over a leading sample
axis where that is cheap. Parameter vectors are indexed by name through :data:`NAMES`.

Also: a generic RK4 step and the generated step's warm-started Eq. 6 solver written out from its
documentation (stage guesses from the carry, clipped Newton steps), random physical samples of
states, inputs and parameters, a builder of tangent-continuous soles, and the mechanical energy of
the undamped model.
"""
from __future__ import annotations

import math

import numpy as np

from derive.parameters import NAMES

IDX = {n: i for i, n in enumerate(NAMES)}
LAWS = ("viscous", "hunt-crossley", "lankarani-nikravesh", "flores")
DELTA_REG = 1e-24  # the generated viscous law's regularization of delta^(1/4) (derive/contact.py)


def get(p: np.ndarray, name: str) -> np.ndarray:
    """Parameter ``name`` of one vector (31,) or of many (N, 31)."""
    return np.asarray(p)[..., IDX[name]]


def with_values(p: np.ndarray, **values: float) -> np.ndarray:
    q = np.array(p, dtype=float, copy=True)
    for k, v in values.items():
        q[..., IDX[k]] = v
    return q


# ----------------------------------------------------------------------------------------------
# sole geometry
# ----------------------------------------------------------------------------------------------

ARC_COLUMNS = np.array([[IDX[f"arc{i}_{k}"] for k in ("cx", "cy", "R", "phi_a", "phi_b")] for i in (1, 2, 3)])
"""Indices in the parameter vector of each arc's (cx, cy, R, phi_a, phi_b), (3, 5)."""


def arcs(p: np.ndarray) -> np.ndarray:
    """(..., 3, 5) per arc (cx, cy, R, phi_a, phi_b)."""
    return np.asarray(p)[..., ARC_COLUMNS]


def make_sole(R, phis, lowest) -> dict:
    """Arc parameters of a tangent-continuous convex sole of three arcs: radii heel/mid/toe, the
    normal angles [deg] of heel end, the two junctions and toe end, and the lowest point of the
    mid-foot arc (normal -90 deg) in the foot frame."""
    R1, R2, R3 = R
    a, j12, j23, b = np.radians(phis)
    c2 = np.array([lowest[0], lowest[1] + R2])
    n = lambda phi: np.array([math.cos(phi), math.sin(phi)])  # noqa: E731
    c1 = c2 + (R2 - R1) * n(j12)
    c3 = c2 + (R2 - R3) * n(j23)
    out = {}
    for i, (c, r, pa, pb) in enumerate(((c1, R1, a, j12), (c2, R2, j12, j23), (c3, R3, j23, b)), start=1):
        out.update({f"arc{i}_cx": float(c[0]), f"arc{i}_cy": float(c[1]), f"arc{i}_R": float(r),
                    f"arc{i}_phi_a": float(pa), f"arc{i}_phi_b": float(pb)})
    return out


def concentric_sole(R: float = 0.075) -> dict:
    """Three arcs sharing the centre (0, 0) and the radius R: e = 0, theta2 = 0, Delta q2 = 0."""
    phis = np.radians([-160.0, -110.0, -70.0, -20.0])
    out = {}
    for i in range(3):
        out.update({f"arc{i + 1}_cx": 0.0, f"arc{i + 1}_cy": 0.0, f"arc{i + 1}_R": R,
                    f"arc{i + 1}_phi_a": float(phis[i]), f"arc{i + 1}_phi_b": float(phis[i + 1])})
    return out


def sample_sole(p: np.ndarray, per_arc: int) -> tuple[np.ndarray, np.ndarray]:
    """Dense points of the sole in the foot frame, (N, 2), and their normal angles (N,)."""
    pts, phis = [], []
    for cx, cy, R, pa, pb in arcs(p):
        phi = np.linspace(pa, pb, per_arc)
        pts.append(np.stack([cx + R * np.cos(phi), cy + R * np.sin(phi)], axis=1))
        phis.append(phi)
    return np.concatenate(pts), np.concatenate(phis)


def rotate(x, y, theta):
    """Ground-frame offsets from the ankle of the foot-frame point (x, y), foot turned by theta (CCW)."""
    c, s = np.cos(theta), np.sin(theta)
    return x * c - y * s, x * s + y * c


def tangent_contact(theta, p, arc=None):
    """Tangent point: the arc whose normal span holds the ground normal -pi/2 - theta (end arcs
    extended beyond the sole), or the given ``arc`` (0-based) extended; its point with that normal.
    Returns x, y, R, index (1-based arc)."""
    theta = np.asarray(theta, dtype=float)
    A = arcs(p)
    shape = np.broadcast_shapes(theta.shape, A.shape[:-2])
    theta, A = np.broadcast_to(theta, shape), np.broadcast_to(A, shape + (3, 5))
    phi = -np.pi / 2 - theta
    k = np.where(phi < A[..., 0, 4], 0, np.where(phi < A[..., 1, 4], 1, 2)) if arc is None else \
        np.broadcast_to(np.asarray(arc, dtype=int), shape)
    pick = lambda j: np.take_along_axis(A[..., j], k[..., None], axis=-1)[..., 0]  # noqa: E731
    cx, cy, R = pick(0), pick(1), pick(2)
    return cx + R * np.cos(phi), cy + R * np.sin(phi), R, k + 1.0


def sphere_contact(theta, p, n: int):
    """Sphere mode: n spheres per arc at the normal angles phi_a + (k + 1/2) span / n; the lowest
    of all 3 n in the ground frame is the active one (the first on a tie). Vectorized over theta
    (and p rows); n is shared. Returns x, y, R, index (1-based over the 3 n spheres)."""
    theta = np.asarray(theta, dtype=float)
    A = arcs(p)                                                        # (..., 3, 5)
    k = (np.arange(n) + 0.5) / n
    phi = A[..., :, 3:4] + k * (A[..., :, 4:5] - A[..., :, 3:4])       # (..., 3, n)
    x = A[..., :, 0:1] + A[..., :, 2:3] * np.cos(phi)
    y = A[..., :, 1:2] + A[..., :, 2:3] * np.sin(phi)
    shape = np.broadcast_shapes(theta.shape, x.shape[:-2])
    x = np.broadcast_to(x, shape + (3, n)).reshape(shape + (3 * n,))
    y = np.broadcast_to(y, shape + (3, n)).reshape(shape + (3 * n,))
    R = np.broadcast_to(np.repeat(A[..., :, 2], n, axis=-1), shape + (3 * n,))
    h = rotate(x, y, np.asarray(theta)[..., None])[1]
    j = np.argmin(h, axis=-1)[..., None]
    pick = lambda a: np.take_along_axis(a, j, axis=-1)[..., 0]  # noqa: E731
    return pick(x), pick(y), pick(R), j[..., 0] + 1.0


def contact_point(theta, p, mode, n: int = 0, arc=None):
    """Contact modes tangent and smooth (the patch stiffness at the junctions) and sharp (the arc's)
    share the tangent point (on the given ``arc``, if any); spheres: the lowest of n per arc.
    ``mode``: one name, or one per row (the spheres rows' point the lowest sphere's, whatever ``arc``)."""
    if isinstance(mode, str):
        return sphere_contact(theta, p, n) if mode == "spheres" else tangent_contact(theta, p, arc)
    spheres = np.asarray(mode) == "spheres"
    if not spheres.any():
        return tangent_contact(theta, p, arc)
    return tuple(np.where(spheres, s, t) for t, s in zip(tangent_contact(theta, p, arc), sphere_contact(theta, p, n)))


def lever_arm(x, y, theta):
    """e: horizontal ground-frame distance from the ankle to the contact point (forward positive)."""
    return rotate(x, y, theta)[0]


def ankle_height(x, y, theta):
    return -rotate(x, y, theta)[1]


def support_exact(theta, p):
    """Ankle height above the lowest point of the three (extended) circles for the tangent mode:
    H = R - (cx sin theta + cy cos theta) of the active arc."""
    x, y, R, _ = tangent_contact(theta, p)
    return ankle_height(x, y, theta)


# ----------------------------------------------------------------------------------------------
# contact law
# ----------------------------------------------------------------------------------------------

def effective_modulus(p):
    E, nu, Eg, nug = (get(p, k) for k in ("E", "nu", "E_ground", "nu_ground"))
    return 1.0 / ((1 - nu**2) / E + (1 - nug**2) / Eg)


def hertz_K(R, p):
    return 4.0 / 3.0 * effective_modulus(p) * np.sqrt(R)


def hysteresis_chi(p):
    e, law = get(p, "restitution"), np.rint(get(p, "law"))
    return np.where(law == 1, 1.5 * (1 - e), np.where(law == 2, 0.75 * (1 - e**2),
                                                      np.where(law == 3, 1.6 * (1 - e) / e, 0.0)))


def smootherstep(u):
    c = np.clip(u, 0.0, 1.0)
    return c**3 * (6 * c**2 - 15 * c + 10)


def viscous_c(K, p):
    """c_H / d^(1/4) of the viscous law for the Hertz stiffness K: 2 zeta sqrt(m_p 3/2 K)."""
    return 2 * get(p, "zeta") * np.sqrt(get(p, "m_p") * 1.5 * K)


def patch_shares(theta, delta, p):
    """The shares of the contact patch beyond each junction at the foot angle theta (tangent mode):
    junction b_j between arcs j and j + 1 is crossed by the patch of half-width sqrt(R delta) from
    the normal angle b_j - sqrt(delta / R_j) to b_j + sqrt(delta / R_(j+1)) (delta at least 1 um);
    over that span the share goes from 0 to 1 along the quintic smoothstep."""
    A = arcs(p)
    phi = -np.pi / 2 - np.asarray(theta, dtype=float)
    reach = np.sqrt(np.maximum(np.asarray(delta, dtype=float), 1e-6))
    out = []
    for j in range(2):
        start = A[..., j, 4] - reach / np.sqrt(A[..., j, 2])
        end = A[..., j, 4] + reach / np.sqrt(A[..., j + 1, 2])
        out.append(smootherstep((phi - start) / (end - start)))
    return out


def patch_blend(shares, per_arc):
    """A per-arc quantity of the contact patch: from arc j's value to arc j + 1's by the share
    beyond junction j (:func:`patch_shares`); ``per_arc`` the three arcs' values."""
    return per_arc[0] + shares[0] * (per_arc[1] - per_arc[0]) + shares[1] * (per_arc[2] - per_arc[1])


SMOOTH_DELTA, SMOOTH_FORCE = 1e-13, 0.01
"""[m], [N]: the widths of the smooth maxima of the smooth mode (derive/contact.py)."""


def smooth_max0(x, eps):
    return 0.5 * (x + np.sqrt(x * x + eps * eps))


def contact_force(delta, ddelta, R, p, K=None, C=None, smooth=False):
    """F_C = max(K_H d^(3/2) (1 + chi ddelta / v_impact) + c_H ddelta, 0), d = max(delta, 0);
    c_H = C d^(1/4) for the viscous law (regularized as the generated code), C = 2 zeta
    sqrt(m_p 3/2 K_H); K_H and C those of a sphere of radius R unless given. ``smooth``: both
    maxima as (x + sqrt(x^2 + eps^2)) / 2."""
    d = smooth_max0(delta, SMOOTH_DELTA) if smooth else np.maximum(delta, 0.0)
    K = hertz_K(R, p) if K is None else K
    C = viscous_c(K, p) if C is None else C
    law = np.rint(get(p, "law"))
    hyst = K * d**1.5 * (1 + hysteresis_chi(p) * ddelta / get(p, "v_impact"))
    c = C * ((d + DELTA_REG) ** 0.25 - DELTA_REG ** 0.25)
    damped = hyst + np.where(law == 0, c, 0.0) * ddelta
    return smooth_max0(damped, SMOOTH_FORCE) if smooth else np.maximum(damped, 0.0)


# ----------------------------------------------------------------------------------------------
# equations of motion (tangent mode vectorized; sphere mode through contact_point per sample)
# ----------------------------------------------------------------------------------------------

def _geometry(theta, p, mode, n, arc=None):
    x, y, R, idx = contact_point(theta, p, mode, n, arc)
    return x, y, R, idx, lever_arm(x, y, theta), ankle_height(x, y, theta)


def force(theta, x, p, mode, n, R):
    """The contact force at the state x with the foot at theta: K_H of the patch (tangent and
    smooth modes; smooth: with smooth maxima), else of the active arc (sharp mode) or sphere of
    radius R. ``mode``: one name, or one per row."""
    modes = np.asarray(mode)
    smooth = modes == "smooth"
    patch = smooth | (modes == "tangent")
    delta = np.where(smooth, smooth_max0(x[..., 0], SMOOTH_DELTA), x[..., 0])
    shares = patch_shares(theta, delta, p)
    per_sqrt_R = 4.0 / 3.0 * effective_modulus(p)  # hertz_K(R) = per_sqrt_R sqrt(R)
    Ks = [per_sqrt_R * np.sqrt(arcs(p)[..., i, 2]) for i in range(3)]
    KR = per_sqrt_R * np.sqrt(R)
    K = np.where(patch, patch_blend(shares, Ks), KR)
    C = np.where(patch, patch_blend(shares, [viscous_c(k, p) for k in Ks]), viscous_c(KR, p))
    F = contact_force(x[..., 0], x[..., 2], R, p, K, C, False)
    return np.where(smooth, contact_force(x[..., 0], x[..., 2], R, p, K, C, True), F) if smooth.any() else F


def residual(theta2, x, u, p, mode="tangent", n=0, arc=None):
    """Eq. 6 as K_theta theta2 - F_C e (N m); x (N, 4), u (N, 2), p (N, 31) or broadcastable; on
    the given ``arc`` (0-based), else the arc of the foot angle."""
    theta = u[..., 1] + theta2
    _, _, R, _, e, _ = _geometry(theta, p, mode, n, arc)
    return get(p, "K_theta") * theta2 - force(theta, x, p, mode, n, R) * e


def bisect(fun, lo, hi, iters: int = 200):
    """Vectorized bisection of fun (theta2 (N,) -> residual (N,)) on [lo, hi] to adjacent doubles.
    Returns (root, the larger |residual| at the two final ends, bracketed): where the residual jumps
    across zero instead of crossing it (a change of active arc or sphere: no root), the bracket
    closes on the jump and that residual stays finite; rows without a sign change at the ends are
    not bracketed."""
    a, b = np.array(lo, dtype=float), np.array(hi, dtype=float)
    fa, fb = fun(a), fun(b)
    ok = (fa < 0) & (fb >= 0) | (fa > 0) & (fb <= 0)
    rising = fa < 0
    for _ in range(iters):
        m = 0.5 * (a + b)
        done = (m == a) | (m == b)
        if done.all():
            break
        fm = fun(m)
        to_a = (fm < 0) == rising
        a = np.where(to_a & ~done, m, a)
        b = np.where(~to_a & ~done, m, b)
    fa, fb = np.abs(fun(a)), np.abs(fun(b))
    return np.where(fa <= fb, a, b), np.maximum(fa, fb), ok


def residual_scale(theta2, x, u, p, mode="tangent", n=0):
    """Magnitude of the terms of Eq. 6, K_theta |theta2| + F_C |e| (+ K_theta 1e-12 rad), [N m]."""
    theta = u[..., 1] + theta2
    _, _, R, _, e, _ = _geometry(theta, p, mode, n)
    return get(p, "K_theta") * (np.abs(theta2) + 1e-12) + force(theta, x, p, mode, n, R) * np.abs(e)


def solve_theta2(x, u, p, mode="tangent", n=0, lo=-1.0, hi=1.0):
    """A root of Eq. 6 in [lo, hi] by bisection. Returns (theta2, |residual|, residual scale);
    |residual| > 1e-10 scale means there is no root there (the residual jumps across zero)."""
    x, u = np.atleast_2d(x), np.atleast_2d(u)
    N = len(x)
    t, f, ok = bisect(lambda t: residual(t, x, u, p, mode, n), np.full(N, lo), np.full(N, hi))
    assert ok.all(), "Eq. 6 not bracketed"
    return t, f, residual_scale(t, x, u, p, mode, n)


def effective_mass(w, p):
    return np.maximum(get(p, "M_max") * w, get(p, "M_min"))


def rhs(x, u, theta2, p, mode="tangent", n=0, terms=False):
    """dx/dt of Eqs. 1-5 for a given theta2. With ``terms``: also the magnitude scale of the
    accelerations (sum of the absolute forces over the mass), for tolerances."""
    q1, q3, u1, u3 = (x[..., i] for i in range(4))
    theta = u[..., 1] + theta2
    _, _, R, _, _, H = _geometry(theta, p, mode, n)
    m_p, K_T, zeta, g = (get(p, k) for k in ("m_p", "K_T", "zeta", "g"))
    M = effective_mass(u[..., 0], p)
    q2 = q1 + get(p, "H_ref") - H                      # Eq. 1 with the exact Delta q2
    spring = K_T * (q3 - q2)
    F = force(theta, x, p, mode, n, R)
    C_T = 2 * zeta * np.sqrt(m_p * M / (m_p + M) * K_T)
    damper = C_T * (u1 - u3)
    a1 = (m_p * g + spring - F - damper) / m_p
    a3 = (M * g - spring + damper) / M
    out = np.stack([u1, u3, a1, a3], axis=-1)
    if not terms:
        return out
    s1 = (m_p * g + np.abs(spring) + F + np.abs(damper)) / m_p
    s3 = (M * g + np.abs(spring) + np.abs(damper)) / M
    return out, np.stack([np.abs(u1), np.abs(u3), s1, s3], axis=-1)


def outputs(x, u, theta2, p, mode="tangent", n=0):
    """The 14 output channels of the manifest, in its order."""
    q1, q3, u1, u3 = (x[..., i] for i in range(4))
    theta = u[..., 1] + theta2
    xc, _, R, idx, e, H = _geometry(theta, p, mode, n)
    F = force(theta, x, p, mode, n, R)
    dq2 = get(p, "H_ref") - H
    res = get(p, "K_theta") * theta2 - F * e
    return np.stack(np.broadcast_arrays(q1, q1 + dq2, q3, u1, u3, u[..., 1], theta2, F, xc, e, idx,
                                        effective_mass(u[..., 0], p), res, dq2), axis=-1)


STAGE_TIMES = (0.0, 0.5, 0.5, 1.0)
"""Times of the four RK4 stages within a step, in units of dt."""


def rk4(x, stages, dt, rhs_fn, root_fn):
    """One classical RK4 step, vectorized over rows: x (N, 4), stages (N, 6) = (w, theta1) at t,
    t + dt/2, t + dt; rhs_fn(x, u, theta2) -> (N, 4); root_fn(i, x, u, t2s) -> (theta2, ok), Eq. 6
    at stage i (0-3) given the theta2 of the stages before it (``t2s``). Returns (x_next, [theta2
    per stage], ok)."""
    us = (stages[:, 0:2], stages[:, 2:4], stages[:, 2:4], stages[:, 4:6])
    k, t2s, ok = [], [], np.ones(len(x), dtype=bool)
    for i, (u, c) in enumerate(zip(us, STAGE_TIMES)):
        xs = x if i == 0 else x + c * dt * k[-1]
        t, good = root_fn(i, xs, u, list(t2s))
        ok &= good
        t2s.append(t)
        k.append(rhs_fn(xs, u, t))
    return x + dt / 6 * (k[0] + 2 * k[1] + 2 * k[2] + k[3]), t2s, ok


# The generated step's Eq. 6 solver (derive/codegen.py, Builder.rk4 and Builder.theta2), written
# out here from its documentation: test_consistency checks these constants against codegen's.
WARM_NEWTON_STEPS = (2, 1, 1, 1)
"""Newton steps on Eq. 6 at each RK4 stage."""
MAX_NEWTON_STEP = 0.05
"""[rad] each warm Newton step is clipped to +-this."""
MAX_EXTRAPOLATION = 0.2
"""[rad] the extrapolated guesses of stages 2 and 4 move at most this far from stage 1's solution."""


def stage_guess(i, t2s, carry):
    """Start of Newton at RK4 stage i. carry = (guess for stage 1, theta2 at the first stage of the
    step before, and of the step before that), (N, 3); t2s: theta2 of the stages before i. Stage 1
    from carry[0]; stage 3 from stage 2; stages 2 and 4 from the quadratic through the first-stage
    solutions of this step and the two before, at t + dt/2 and t + dt, its change clipped to
    +-MAX_EXTRAPOLATION."""
    carry = np.asarray(carry, dtype=float)
    if i == 0:
        return carry[:, 0]
    t1, c1, c2 = t2s[0], carry[:, 1], carry[:, 2]
    slope, curve = (3 * t1 - 4 * c1 + c2) / 2, (t1 - 2 * c1 + c2) / 2
    if i == 1:
        return t1 + np.clip(slope / 2 + curve / 4, -MAX_EXTRAPOLATION, MAX_EXTRAPOLATION)
    if i == 2:
        return t2s[1]
    return t1 + np.clip(slope + curve, -MAX_EXTRAPOLATION, MAX_EXTRAPOLATION)


def warm_newton(residual_and_slope, guess, steps, limit=MAX_NEWTON_STEP):
    """``steps`` Newton steps on a residual from ``guess``, each clipped to +-limit;
    residual_and_slope(t) -> (residual, its derivative in t) at t."""
    t = np.asarray(guess, dtype=float)
    for _ in range(steps):
        r, dr = residual_and_slope(t)
        t = t - np.clip(r / dr, -limit, limit)
    return t


def next_carry(t2s, carry):
    """The carry the step hands on: (theta2 at its last stage, at its first, carry[1])."""
    return np.stack([t2s[3], t2s[0], np.asarray(carry, dtype=float)[:, 1]], axis=1)


def energy(X, w, p):
    """Mechanical energy of the undamped model with a constant mass M = max(M_max w, M_min) and
    Delta q2 = 0 (a concentric sole): kinetic + gravity (q down) + ankle spring + Hertz, over the
    rows of X (N, 4). The Hertz energy uses the heel arc's radius (all radii equal)."""
    q1, q3, u1, u3 = X.T
    m_p, K_T, g = get(p, "m_p"), get(p, "K_T"), get(p, "g")
    M = float(effective_mass(w, p))
    K_H = hertz_K(get(p, "arc1_R"), p)
    d = np.maximum(q1, 0.0)
    return (0.5 * m_p * u1**2 + 0.5 * M * u3**2 - m_p * g * q1 - M * g * q3
            + 0.5 * K_T * (q3 - q1) ** 2 + 0.4 * K_H * d**2.5)


# ----------------------------------------------------------------------------------------------
# random physical samples
# ----------------------------------------------------------------------------------------------

def random_parameters(rng: np.random.Generator, base: np.ndarray, mode: str) -> np.ndarray:
    """One parameter vector: the preset's positive parameters times factors 0.5-2 (log-uniform),
    a random law, a random valid sole near the preset's, H_ref the ankle height at a random leg angle."""
    p = np.array(base, dtype=float, copy=True)
    factor = lambda: float(np.exp(rng.uniform(np.log(0.5), np.log(2.0))))  # noqa: E731
    for k in ("m_p", "M_max", "E", "K_T", "K_theta", "zeta", "v_impact"):
        p[IDX[k]] *= factor()
    p[IDX["M_min"]] = min(p[IDX["M_min"]] * factor(), 0.5 * p[IDX["M_max"]])
    p[IDX["nu"]] = rng.uniform(0.3, 0.49)
    p[IDX["E_ground"]] = np.inf if rng.random() < 0.7 else 10 ** rng.uniform(7, 11)
    p[IDX["nu_ground"]] = rng.uniform(0.2, 0.45)
    p[IDX["restitution"]] = rng.uniform(0.3, 0.99)
    p[IDX["law"]] = float(rng.integers(0, 4))
    p[IDX["n_spheres"]] = float(rng.choice([3, 8])) if mode == "spheres" else 0.0
    A = arcs(base)
    radii = tuple(float(r) * factor() for r in A[:, 2])
    phis = tuple(float(np.degrees(a)) + rng.uniform(-10, 10) for a in (*A[:, 3], A[2, 4]))
    lowest = (A[1, 0] + rng.uniform(-0.02, 0.02), (A[1, 1] - A[1, 2]) * factor() ** 0.3)
    sole = make_sole(radii, phis, lowest)
    for k, v in sole.items():
        p[IDX[k]] = v
    th_ref = np.radians(rng.uniform(-30, 30))
    p[IDX["H_ref"]] = float(support_exact(th_ref, p))
    return p


def random_states(rng: np.random.Generator, P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """States and inputs for the parameter rows of P: penetration 0-5 mm (15 % of them -1-0 mm),
    velocities within +-0.5 m/s (the foot's within +-v_impact for the hysteresis laws, whose
    v_impact is the largest penetration rate), w in [0, 1], theta1 within +-30 deg, the ankle spring compressed
    -3-10 mm about the ankle's rolled position."""
    N = len(P)
    q1 = np.where(rng.random(N) < 0.85, rng.uniform(0, 5e-3, N), rng.uniform(-1e-3, 0, N))
    w = rng.uniform(0, 1, N)
    w[rng.random(N) < 0.1] = 0.0
    th1 = np.radians(rng.uniform(-30, 30, N))
    dq2 = get(P, "H_ref") - support_exact(th1, P)
    q3 = q1 + dq2 + rng.uniform(-3e-3, 10e-3, N)
    u1, u3 = rng.uniform(-0.5, 0.5, N), rng.uniform(-0.5, 0.5, N)
    hysteresis = get(P, "law") > 0         # the impact velocity bounds the penetration rate
    u1 = np.where(hysteresis, get(P, "v_impact") * rng.uniform(-1, 1, N), u1)
    return np.stack([q1, q3, u1, u3], axis=1), np.stack([w, th1], axis=1)


# ----------------------------------------------------------------------------------------------
# the generated step's scheme, written out over this model (tests/test_reference_walk.py)
# ----------------------------------------------------------------------------------------------

def stacked_residual(x, u, p, mode, n, k):
    """Eq. 6's residual at k theta2 per row in one evaluation: fun(theta2s (k, N), arc (k, N) or
    None) -> (k, N), the rows of x (N, 4), u (N, 2), p (N, 31) or (31,) and ``mode`` (one name or
    one per row) repeated k times (one NumPy call for k residuals: the walk's loop is bound by the
    calls, not by the rows)."""
    N = len(x)
    X, U = np.tile(x, (k, 1)), np.tile(u, (k, 1))
    P = np.tile(np.broadcast_to(p, (N, np.shape(p)[-1])), (k, 1))
    modes = mode if isinstance(mode, str) else list(mode) * k
    return lambda t, arc=None: residual(np.ravel(t), X, U, P, modes, n,
                                        None if arc is None else np.ravel(arc)).reshape(k, N)


def solver_arc(x, u, p, mode, n=0):
    """The arc Eq. 6's solver works on (tangent, sharp and smooth modes), 0-based: junction j is
    passed when the residual at its foot angle -pi/2 - b_j, on arc j, is not negative. None in
    sphere mode (the arc from the foot angle); per-row modes: the spheres rows' arc is computed
    alike and not used (:func:`contact_point`)."""
    if mode == "spheres":
        return None
    A, N = arcs(p), len(x)
    junctions = [np.broadcast_to(-np.pi / 2 - A[..., j, 4] - u[..., 1], (N,)) for j in (0, 1)]
    before = stacked_residual(x, u, p, mode, n, 2)(junctions, np.repeat([[0], [1]], N, axis=1)) < 0
    return np.where(before[0], 0, np.where(before[1], 1, 2))


def warm_step(x, carry, stages, dt, p, mode, n=0, h=1e-7):
    """One RK4 step of the generated scheme (derive/codegen.py Builder.rk4): Eq. 6 at every stage by
    WARM_NEWTON_STEPS Newton steps from stage_guess, each clipped to +-MAX_NEWTON_STEP, on the
    solver's arc (the derivative by central differences of step h); the right-hand side on the
    arc of the foot angle. Returns x_next, carry_next, theta2 at the first stage."""
    def root(i, xs, u, t2s):
        arc = solver_arc(xs, u, p, mode, n)
        r = stacked_residual(xs, u, p, mode, n, 3)
        arcs3 = None if arc is None else np.tile(arc, (3, 1))

        def residual_and_slope(t):
            at, up, down = r([t, t + h, t - h], arcs3)
            return at, (up - down) / (2 * h)
        return warm_newton(residual_and_slope, stage_guess(i, t2s, carry), WARM_NEWTON_STEPS[i]), True
    x_next, t2s, _ = rk4(x, stages, dt, lambda xs, u, t: rhs(xs, u, t, p, mode, n), root)
    return x_next, next_carry(t2s, carry), t2s[0]


def walk(x0, stages, dt, p, mode, n=0):
    """The stance chained from x0 (rows: independent stances) with the first carry zero (at heel
    strike without force theta2 = 0, as footsim_seed gives): states (steps + 1, N, 4), theta2 at
    the first stage of each step (steps, N) and the active arc or sphere there (1-based; steps, N).
    ``mode``: one name, or one per row (n spheres per arc in the spheres rows): the loop's NumPy
    calls are its cost, whatever the rows."""
    x, carry = np.atleast_2d(np.asarray(x0, dtype=float)), np.zeros((np.atleast_2d(x0).shape[0], 3))
    X, T2, ARC = [x], [], []
    for s in stages:
        st = np.tile(s, (len(x), 1))
        x, carry, t1 = warm_step(x, carry, st, dt, p, mode, n)
        ARC.append(contact_point(st[:, 1] + t1, p, mode, n)[3])
        X.append(x)
        T2.append(t1)
    return np.array(X), np.array(T2), np.array(ARC)
