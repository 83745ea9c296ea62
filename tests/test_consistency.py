"""The compiled C (generated/, build/) against the SymPy model it was generated from.

At random physical states and parameters (reference.random_parameters / random_states: penetration
0-5 mm, 15 % of them -1-0 mm, velocities within +-0.5 m/s, w in [0, 1], theta1 within +-30 deg,
the preset's parameters times 0.5-2, a random law and a random tangent-continuous sole), for the
tangent mode and the sphere mode with 3 and 8 spheres per arc, the compiled theta2, rhs, outputs,
geometry and contact force agree with the SymPy expressions lambdified with NumPy; Eq. 6 is solved
here to full precision; one compiled RK4 step (with its carry: one clipped Newton step on Eq. 6 per
stage from extrapolated guesses) agrees with that scheme written here over the SymPy rhs; footsim_run
is that step chained from footsim_seed; and the forward sensitivities of the same map agree with
central differences, run_sens following run's trajectory bit for bit.

Tolerances: 1e-10 relative to the magnitude of the terms that make up each quantity (the sum of
the absolute values of the forces in an acceleration, K_theta |theta2| + F |e| for Eq. 6's
residual, the ankle height for the lengths formed as a difference of heights), which is the scale
of the rounding error of the sums; the measured agreement is ~1e-13.
"""
from __future__ import annotations

import numpy as np
import pytest
import reference as ref
from scipy.optimize import brentq

EPS = np.finfo(float).eps
CASES = [("tangent", 0, 1200), ("sharp", 0, 600), ("spheres", 3, 600), ("spheres", 8, 600)]
RTOL = 1e-10
CONVERGED = 1e-11
"""A compiled theta2 counts as converged when |residual| <= CONVERGED (K_theta |theta2| + F |e|)."""

class Sample:
    """Random states, inputs and parameters of one case, with the compiled theta2 and Eq. 6 solved
    from the SymPy residual to full precision next to it."""

    def __init__(self, lib, symbolic, walk, mode: str, n: int, size: int, seed: int):
        rng = np.random.default_rng(seed)
        self.mode, self.n, self.lib, self.sym = mode, n, lib, symbolic(mode)
        P = np.array([ref.random_parameters(rng, walk.p, mode) for _ in range(size)])
        P[:, ref.IDX["n_spheres"]] = n
        self.P = P
        self.X, self.U = ref.random_states(rng, P)
        self.t2c, self.resc = (a.ravel() for a in lib.evaluate(f"theta2_{mode}", self.X, self.U, P))
        self.scale = ref.residual_scale(self.t2c, self.X, self.U, P, mode, n)
        self.converged = np.abs(self.resc) <= CONVERGED * self.scale
        # the root of the SymPy residual next to the compiled value, to adjacent doubles
        self.root, self.root_ok = self.local_root(self.X, self.U, self.t2c, 1e-6)

    def residual(self, X, U, t2):
        return self.sym.residual(X, U, t2, self.P)

    def local_root(self, X, U, centre, half):
        """Root of the SymPy Eq. 6 within centre +- half, and whether there is one (a sign change
        that is a crossing, not a jump of the residual across zero)."""
        t, f, ok = ref.bisect(lambda t: self.sym.residual(X, U, t, self.P), centre - half, centre + half)
        scale = ref.residual_scale(t, X, U, self.P, self.mode, self.n)
        return t, ok & (f <= 1e-12 * scale)


@pytest.fixture(scope="module", params=CASES, ids=[f"{m}{n or ''}" for m, n, _ in CASES])
def sample(request, lib, symbolic, walk) -> Sample:
    mode, n, size = request.param
    return Sample(lib, symbolic, walk, mode, n, size, seed=1000 + n)


def rel_err(actual, desired, scale):
    return np.abs(np.asarray(actual) - np.asarray(desired)) / scale


# ----------------------------------------------------------------------------------------------
# Eq. 6
# ----------------------------------------------------------------------------------------------

def test_theta2_is_the_root_of_the_sympy_residual(sample):
    s = sample
    # the compiled residual output is the SymPy residual at the compiled theta2, converged or not
    r_sym = s.residual(s.X, s.U, s.t2c)
    err = rel_err(s.resc, r_sym, s.scale)
    print(f"\n[{s.mode}{s.n or ''}] residual compiled vs SymPy: max {err.max():.2e} of K|theta2| + F|e|")
    assert err.max() <= RTOL
    # where Newton converged, theta2 is the SymPy root to full precision
    c = s.converged
    assert s.root_ok[c].all()
    d = rel_err(s.t2c[c], s.root[c], np.abs(s.root[c]) + 1e-13 / RTOL)
    print(f"[{s.mode}{s.n or ''}] converged {c.sum()}/{len(c)}; theta2 compiled vs root: max rel {d.max():.2e}")
    assert d.max() <= RTOL


def test_theta2_against_scipy_brentq(sample):
    """Cross-check of the vectorized bisection with scipy's brentq on a subset."""
    s = sample
    idx = np.flatnonzero(s.converged)[:60]
    for i in idx:
        f = lambda t: float(s.sym.residual(s.X[i:i + 1], s.U[i:i + 1], t, s.P[i:i + 1])[0])  # noqa: E731
        r = brentq(f, s.t2c[i] - 1e-4, s.t2c[i] + 1e-4, xtol=1e-16, rtol=4 * EPS, maxiter=200)
        assert abs(r - s.t2c[i]) <= RTOL * abs(r) + 1e-13, (i, r, s.t2c[i])
        assert abs(r - s.root[i]) <= 4 * EPS * abs(r) + 1e-15


def test_newton_converges_where_eq6_has_a_root(sample):
    """How often the unrolled Newton of Eq. 6 (3 steps from a fixed-point start) reaches 1e-11 of
    the residual's terms. Tangent and sharp modes: nearly always (the misses are theta2 of 10-40 deg, a start on
    another arc, or no root at a change of arc, where K_H jumps with the radius). Sphere mode: the
    lever arm jumps from sphere to sphere, so at ~10 % of the states Eq. 6 has no root at all; the
    residual output then says so (test above)."""
    s = sample
    frac = s.converged.mean()
    exists = ref.solve_theta2(s.X, s.U, s.P, s.mode, s.n)
    has_root = exists[1] <= 1e-12 * exists[2]
    print(f"\n[{s.mode}{s.n or ''}] Newton converged at {frac:.1%}; Eq. 6 has no root at {1 - has_root.mean():.1%}; "
          f"converged where a root exists: {s.converged[has_root].mean():.1%}")
    if s.mode in ("tangent", "sharp"):
        assert frac >= 0.98
    else:   # measured 99.8 % (3 spheres per arc) and 95.9 % (8) with 3 steps
        assert s.converged[has_root].mean() >= 0.93


# ----------------------------------------------------------------------------------------------
# rhs, outputs, geometry, contact force
# ----------------------------------------------------------------------------------------------

def test_rhs_matches_sympy(sample):
    s = sample
    rc = s.lib.evaluate(f"rhs_{s.mode}", s.X, s.U, s.P)[0]
    # the SymPy rhs at the compiled theta2 (the rhs solves Eq. 6 with the same unrolled Newton)
    rs = s.sym.rhs(s.X, s.U, s.t2c, s.P)
    _, scale = ref.rhs(s.X, s.U, s.t2c, s.P, s.mode, s.n, terms=True)
    err = rel_err(rc, rs, scale + 1e-300)
    print(f"\n[{s.mode}{s.n or ''}] rhs compiled vs SymPy: max rel {err.max():.2e}")
    assert err.max() <= RTOL
    # and at the exact root where Newton converged
    c = s.converged
    rs = s.sym.rhs(s.X[c], s.U[c], s.root[c], s.P[c])
    assert rel_err(rc[c], rs, scale[c] + 1e-300).max() <= RTOL


def output_scales(Y, X, P, res_scale, names):
    """Per channel: the magnitude its rounding error is relative to."""
    H = np.abs(ref.get(P, "H_ref"))
    R = ref.arcs(P)[:, :, 2].max(axis=1)
    scale = np.abs(Y).astype(float)
    for j, name in enumerate(names):
        if name in ("q1_m", "q2_m", "q3_m", "delta_q2_m"):
            scale[:, j] = np.abs(Y[:, j]) + H + np.abs(X[:, 0]) + np.abs(X[:, 1])
        elif name in ("contact_x_m", "lever_arm_m"):
            scale[:, j] = np.abs(Y[:, j]) + R + np.abs(ref.arcs(P)[:, :, :2]).max(axis=(1, 2))
        elif name == "eq6_residual_Nm":
            scale[:, j] = res_scale
        elif name == "contact_force_N":
            scale[:, j] = np.abs(Y[:, j]) + 1e-6
        elif name == "theta2_rad":
            scale[:, j] = np.abs(Y[:, j]) + 1e-13 / RTOL
        else:
            scale[:, j] = np.abs(Y[:, j]) + 1e-300
    return scale


def test_outputs_match_sympy(sample):
    s = sample
    names = s.lib.manifest.outputs
    yc = s.lib.evaluate(f"outputs_{s.mode}", s.X, s.U, s.P)[0]
    ys = s.sym.outputs(s.X, s.U, s.t2c, s.P)
    err = rel_err(yc, ys, output_scales(ys, s.X, s.P, s.scale, names))
    worst = {n: f"{e:.1e}" for n, e in zip(names, err.max(axis=0))}
    print(f"\n[{s.mode}{s.n or ''}] outputs compiled vs SymPy, max rel per channel: {worst}")
    assert err.max() <= RTOL, worst


def test_independent_reference_matches_sympy(sample):
    """The NumPy re-implementation of tests/reference.py (from the paper and the frame conventions,
    not from the SymPy code) gives the same residual, rhs and outputs: the derivation implements
    the equations it documents."""
    s = sample
    t2 = s.t2c
    r = ref.residual(t2, s.X, s.U, s.P, s.mode, s.n)
    assert rel_err(r, s.residual(s.X, s.U, t2), s.scale).max() <= RTOL
    rr, scale = ref.rhs(s.X, s.U, t2, s.P, s.mode, s.n, terms=True)
    err = rel_err(rr, s.sym.rhs(s.X, s.U, t2, s.P), scale + 1e-300)
    assert err.max() <= RTOL
    names = s.lib.manifest.outputs
    yr, ys = ref.outputs(s.X, s.U, t2, s.P, s.mode, s.n), s.sym.outputs(s.X, s.U, t2, s.P)
    err = rel_err(yr, ys, output_scales(ys, s.X, s.P, s.scale, names))
    worst = {n: f"{e:.1e}" for n, e in zip(names, err.max(axis=0))}
    print(f"\n[{s.mode}{s.n or ''}] reference vs SymPy outputs: {worst}")
    assert err.max() <= RTOL, worst


def test_geometry_matches_sympy(sample):
    import sympy as sp

    from derive import dynamics, parameters, sole
    s = sample
    th = dynamics.THETA1
    c = sole.contact(th, s.mode)
    exprs = [c.x, c.y, c.R, c.index, sole.lever_arm(c, th), sole.ankle_height(c, th), sole.delta_q2(th, c)]
    f = sp.lambdify([th, *parameters.vector()], exprs, modules="numpy")
    theta = s.U[:, 1] + s.t2c
    gc = np.hstack(s.lib.evaluate(f"geometry_{s.mode}", theta[:, None], s.P))
    gs = np.stack(np.broadcast_arrays(*f(theta, *s.P.T)), axis=1).astype(float)
    L = np.abs(ref.get(s.P, "H_ref")) + np.abs(ref.arcs(s.P)[:, :, :3]).max(axis=(1, 2))
    err = np.abs(gc - gs) / (np.abs(gs) + L[:, None])
    print(f"\n[{s.mode}{s.n or ''}] geometry compiled vs SymPy: max rel {err.max():.2e}")
    assert err.max() <= RTOL
    # and the independent reference
    x, y, R, idx = ref.contact_point(theta, s.P, s.mode, s.n)
    gr = np.stack([x, y, R, idx, ref.lever_arm(x, y, theta), ref.ankle_height(x, y, theta),
                   ref.get(s.P, "H_ref") - ref.ankle_height(x, y, theta)], axis=1)
    assert (np.abs(gr - gs) / (np.abs(gs) + L[:, None])).max() <= RTOL


def test_contact_force_function_matches_sympy(lib, walk):
    import sympy as sp

    from derive import contact, parameters
    rng = np.random.default_rng(7)
    N = 2000
    P = np.array([ref.random_parameters(rng, walk.p, "tangent") for _ in range(N)])
    delta = np.where(rng.random(N) < 0.85, rng.uniform(0, 5e-3, N), rng.uniform(-1e-3, 0, N))
    ddelta = rng.uniform(-0.5, 0.5, N)
    R = np.exp(rng.uniform(np.log(0.01), np.log(0.5), N))
    d, dd, r = sp.symbols("delta ddelta R", real=True)
    K = contact.hertz_stiffness(r)
    f = sp.lambdify([d, dd, r, *parameters.vector()],
                    contact.contact_force(*contact.penetration(d), dd, K, contact.viscous_coefficient(K)), modules="numpy")
    Fc = lib.evaluate("contact_force", delta[:, None], ddelta[:, None], R[:, None], P)[0].ravel()
    Fs = np.asarray(f(delta, ddelta, R, *P.T), dtype=float)
    Fr = ref.contact_force(delta, ddelta, R, P)
    # scale: the Hertz term and the damping term, before they are added (and clipped at zero)
    scale = ref.hertz_K(R, P) * np.maximum(delta, 0) ** 1.5 * (1 + np.abs(ref.hysteresis_chi(P) * ddelta
                                                                          / ref.get(P, "v_impact"))) + 1e-6
    scale = scale + np.abs(ref.contact_force(delta, np.abs(ddelta), R, ref.with_values(P, law=0)))
    assert (np.abs(Fc - Fs) / scale).max() <= RTOL
    assert (np.abs(Fr - Fs) / scale).max() <= RTOL
    for law in range(4):
        assert (Fc[ref.get(P, "law") == law] > 0).any()


# ----------------------------------------------------------------------------------------------
# one RK4 step
# ----------------------------------------------------------------------------------------------

DT = 1e-4


def random_stages(rng, U):
    """(w, theta1) at t, t + dt/2, t + dt: linear in time, at rates |dw/dt| <= 100 /s and
    |dtheta1/dt| <= 10 rad/s (walking: ~10 /s and ~1 rad/s)."""
    d = np.stack([rng.uniform(-1e-2, 1e-2, len(U)), rng.uniform(-1e-3, 1e-3, len(U))], axis=1)
    u1 = U + d
    u1[:, 0] = np.clip(u1[:, 0], 0, 1)
    return np.hstack([U, 0.5 * (U + u1), u1])


def first_carry(lib, mode: str, x0, p, stages, dt) -> np.ndarray:
    """The first carry of a run, footsim_seed_MODE(x0, p, the first stages, dt)."""
    return lib.evaluate(f"seed_{mode}", x0, p, stages[0], dt)[0].ravel()


def chain(lib, name: str, x0, carry0, p, stages, dt):
    """footsim_step_MODE (or step_incremental_MODE) chained over ``stages`` here, one call per
    step, from the carry ``carry0``: the states (n + 1, 4), the carry at the start of every step
    (n + 1, nc) and the outputs (n, ny)."""
    X, C, Y = [np.asarray(x0, dtype=float)], [np.asarray(carry0, dtype=float)], []
    for u in stages:
        xn, cn, y = (a.ravel() for a in lib.evaluate(name, X[-1], C[-1], p, u, dt))
        X.append(xn)
        C.append(cn)
        Y.append(y)
    return np.array(X), np.array(C), np.array(Y)


def test_run_is_the_step_chained_from_the_seed(lib, walk):
    """footsim_run (csrc/run.c) is footsim_step applied n times from the carry footsim_seed_MODE
    gives (theta2 cold-solved at x0 - k dt f(x0), k = 0, 1, 2, the inputs extrapolated linearly;
    Delta q2 = 0 for the incremental rolling), bit for bit, in the tangent and sphere modes with
    either rolling; with the carry handed on as (theta2 at the last stage, theta2 at the first
    stage = the output, the first stage before)."""
    seed_err = 0.0
    for mode, n in (("tangent", 0), ("spheres", 3)):
        p = ref.with_values(walk.p, n_spheres=n)          # the preset (H_ref: the same in both modes)
        # from heel strike, and from a state in contact (where the seed is not zero)
        x_mid = lib.run(walk.x0, p, walk.stages, walk.dt, 10.0, mode)[0][2000]
        for x0 in (walk.x0, x_mid):
            c0 = first_carry(lib, mode, x0, p, walk.stages, walk.dt)
            u0, u1 = walk.stages[0, :2], walk.stages[0, 4:6]
            xdot = lib.evaluate(f"rhs_{mode}", x0, u0, p)[0].ravel()
            expect = np.array([float(lib.evaluate(f"theta2_{mode}", x0 - k * walk.dt * xdot, u0 - k * (u1 - u0), p)[0][0, 0])
                               for k in range(3)])
            seed_err = max(seed_err, float(np.abs(c0 - expect).max() / (np.abs(expect).max() + 1e-13 / RTOL)))
            assert np.abs(c0 - expect).max() <= RTOL * np.abs(expect).max() + 1e-13
            for rolling, name, carry0 in (("exact", f"step_{mode}", c0),
                                          ("incremental", f"step_incremental_{mode}", np.append(c0, 0.0))):
                X, Y, done = lib.run(x0, p, walk.stages, walk.dt, 10.0, mode, rolling)
                assert done >= 1000, (mode, rolling, done)     # (compared up to where it left the bound)
                Xc, C, Yc = chain(lib, name, x0, carry0, p, walk.stages, walk.dt)
                X, Y, Xc, C, Yc = X[:done + 1], Y[:done], Xc[:done + 1], C[:done + 1], Yc[:done]
                assert np.array_equal(X, Xc) and np.array_equal(Y, Yc), (mode, rolling)
                # the carry: the first-stage theta2 of this step and of the one before
                th = Y[:, lib.manifest.outputs.index("theta2_rad")]
                assert np.array_equal(C[1:, 1], th) and np.array_equal(C[2:, 2], th[:-1])
        assert c0[0] != 0.0                 # the in-contact start did seed a nonzero history
    print(f"\nfootsim_seed vs theta2_MODE at x0 - k dt rhs_MODE(x0): max rel {seed_err:.1e}")


def trajectory_states(lib, walk, mode: str, n: int, runs: int, per_run: int, seed: int):
    """States, carries and stages met in simulated walks: the walk's inputs with random parameters
    (reference.random_parameters, H_ref at heel strike), ``per_run`` random steps of each run (of
    the steps before a run diverged or theta2 left +-1 rad), each with the carry footsim_run had
    there (footsim_step_MODE chained from footsim_seed_MODE, which
    test_run_is_the_step_chained_from_the_seed shows is footsim_run). Random states are far from the quasi-static balance of the light foot
    (accelerations of hundreds of g), so theta2 moves by up to 1e-2 rad within a step; along a
    trajectory it moves by ~1e-4 rad. Returns X (N, 4), carry (N, 3), stages (N, 6), P (N, 31)."""
    rng = np.random.default_rng(seed)
    P = np.array([ref.random_parameters(rng, walk.p, mode) for _ in range(runs)])
    P[:, ref.IDX["n_spheres"]] = n
    P[:, ref.IDX["H_ref"]] = 0.0
    P[:, ref.IDX["H_ref"]] = lib.evaluate(f"geometry_{mode}", walk.stages[0, 1], P)[5][:, 0]
    # every run at once, one step at a time: the state and the carry at the start of each step
    Xs, Cs = [np.tile(walk.x0, (runs, 1))], [lib.evaluate(f"seed_{mode}", walk.x0, P, walk.stages[0], walk.dt)[0]]
    for u in walk.stages[:-1]:
        xn, cn, _ = lib.evaluate(f"step_{mode}", Xs[-1], Cs[-1], P, u, walk.dt)
        Xs.append(xn)
        Cs.append(cn)
    Xs, Cs = np.stack(Xs, axis=1), np.stack(Cs, axis=1)
    X, C, St, Ps = [], [], [], []
    for r in range(runs):
        _, Yr, done = lib.run(walk.x0, P[r], walk.stages, walk.dt, 10.0, mode)
        good = np.flatnonzero(np.abs(Yr[:done, lib.manifest.outputs.index("theta2_rad")]) < 1.0)
        pick = rng.choice(good, per_run, replace=False)
        X.append(Xs[r, pick])
        C.append(Cs[r, pick])
        St.append(walk.stages[pick])
        Ps.append(np.tile(P[r], (per_run, 1)))
    return np.concatenate(X), np.concatenate(C), np.concatenate(St), np.concatenate(Ps)


def arc_sides(sym, X, U, P):
    """The arc Eq. 6's solver works on (derive.codegen.Builder.sides), written out: junction j is
    passed (its side 0) when the residual at its foot angle -pi/2 - b_j, on the arc before it, is
    >= 0. Sphere mode: None (the arc from the foot angle)."""
    if sym.mode == "spheres":
        return None
    A = ref.arcs(P)
    n = A.shape[-2] - 1
    out = np.zeros((len(X), n))
    for j in range(n):
        on_arc = np.array([0.0] * j + [1.0] * (n - j))
        t2 = -np.pi / 2 - A[:, j, 4] - U[:, 1]
        out[:, j] = sym.residual(X, U, t2, P, np.tile(on_arc, (len(X), 1))) < 0
    return out


def residual_and_slope(sym, X, U, t2, P, sides):
    """Eq. 6's residual and its derivative in theta2 at the rows from one evaluation of the SymPy
    pair (Lambdified.newton; .sided on the arc the heel-side flags ``sides`` choose)."""
    args = [*X.T, *U.T, np.asarray(t2, dtype=float) + 0.0 * X[:, 0], *np.atleast_2d(P).T]
    pair = sym.newton(*args) if sides is None else sym.sided(*args, *np.atleast_2d(sides).T)
    return tuple(np.asarray(a, dtype=float) for a in pair)


def warm_newton_rk4(sym, mode, n, X, carry, stages, P, dt):
    """The generated step written here over the SymPy model: RK4 over its rhs, Eq. 6 at every
    stage by reference.WARM_NEWTON_STEPS Newton steps on its residual, each clipped to
    +-reference.MAX_NEWTON_STEP, from reference.stage_guess. Returns (x_next, carry_next, theta2
    per stage, clipped: some stage's Newton step was clipped, converged: |residual| <= 1e-9 of its
    terms at every stage)."""
    clipped = np.zeros(len(X), dtype=bool)

    def newton(i, xs, u, t2s):
        g = ref.stage_guess(i, t2s, carry)
        sides = arc_sides(sym, xs, u, P)
        pair = lambda t: residual_and_slope(sym, xs, u, t, P, sides)    # noqa: E731
        r, dr = pair(g)
        clipped[:] |= np.abs(r / dr) > ref.MAX_NEWTON_STEP
        t = ref.warm_newton(pair, g, ref.WARM_NEWTON_STEPS[i])
        return t, np.abs(pair(t)[0]) <= 1e-9 * ref.residual_scale(t, xs, u, P, mode, n)

    x_next, t2s, conv = ref.rk4(X, stages, dt, lambda xs, u, t: sym.rhs(xs, u, t, P), newton)
    return x_next, ref.next_carry(t2s, carry), t2s, clipped, conv


@pytest.fixture(scope="module", params=[("tangent", 0), ("sharp", 0), ("spheres", 3), ("spheres", 8)],
                ids=["tangent", "sharp", "spheres3", "spheres8"])
def steps(request, lib, symbolic, walk):
    """1200 walk states with their carries; the compiled step; Eq. 6 solved exactly at the first
    stage, the root within 2e-3 rad of carry[0] (the branch the run follows: next to a change of
    arc or sphere Eq. 6 can have several roots within +-1 rad, ~0.03 rad apart)."""
    mode, n = request.param
    sym = symbolic(mode)
    X, C, stages, P = trajectory_states(lib, walk, mode, n, runs=40, per_run=30, seed=21 + n)
    U = stages[:, :2]
    t, f, ok = ref.bisect(lambda t: sym.residual(X, U, t, P), C[:, 0] - 2e-3, C[:, 0] + 2e-3)
    ok &= f <= 1e-12 * ref.residual_scale(t, X, U, P, mode, n)
    xn, cn, y = lib.evaluate(f"step_{mode}", X, C, P, stages, np.array([walk.dt]))
    _, terms = ref.rhs(X, U, t, P, mode, n, terms=True)
    scale = np.abs(X) + walk.dt * terms + np.abs(xn)
    return dict(mode=mode, n=n, sym=sym, X=X, C=C, U=U, stages=stages, P=P, root=t, ok=ok, xn=xn,
                cn=cn, y=y, scale=scale, dt=walk.dt)


def test_reference_scheme_constants_are_codegens():
    """reference.py writes the step's Eq. 6 solver out; a change in derive/codegen.py shows here."""
    from derive import codegen
    assert ref.WARM_NEWTON_STEPS == codegen.WARM_NEWTON_STEPS
    assert ref.MAX_NEWTON_STEP == codegen.MAX_NEWTON_STEP
    assert ref.MAX_EXTRAPOLATION == codegen.MAX_EXTRAPOLATION


def compare_step(lib, s, xn, cn, y, X, C, stages, P, label):
    """Compiled (xn, cn, y) against warm_newton_rk4 at (X, C, stages, P); returns the report."""
    sym, mode, n = s["sym"], s["mode"], s["n"]
    U = stages[:, :2]
    x_ref, c_ref, t2s, clipped, conv = warm_newton_rk4(sym, mode, n, X, C, stages, P, s["dt"])
    _, terms = ref.rhs(X, U, t2s[0], P, mode, n, terms=True)
    err = rel_err(xn, x_ref, np.abs(X) + s["dt"] * terms + np.abs(xn))
    cerr = rel_err(cn, c_ref, np.abs(c_ref) + 1e-13 / RTOL)
    names = lib.manifest.outputs
    ys = sym.outputs(X, U, t2s[0], P)
    # theta2 = guess + the Newton steps: its rounding is eps at the scale of those terms
    steps = ref.MAX_NEWTON_STEP * ref.WARM_NEWTON_STEPS[0]
    res_scale = ref.residual_scale(t2s[0], X, U, P, mode, n) + ref.get(P, "K_theta") * (np.abs(C[:, 0]) + steps)
    yerr = rel_err(y, ys, output_scales(ys, X, P, res_scale, names))
    print(f"\n[{mode}{n or ''}] {label}: compiled step vs warm-Newton RK4 over SymPy at {len(X)} states "
          f"(a Newton step clipped at {clipped.sum()}, Newton within 1e-9 at every stage at {conv.mean():.1%}): "
          f"x_next max rel {err.max():.2e}, carry_next {cerr.max():.2e}, y {yerr.max():.2e}")
    assert err.max() <= RTOL
    assert cerr.max() <= RTOL
    worst = {n: f"{e:.1e}" for n, e in zip(names, yerr.max(axis=0))}
    assert yerr.max() <= RTOL, str(worst)
    return clipped


def test_rk4_step_is_rk4_over_the_sympy_rhs_with_warm_newton(lib, steps):
    """The compiled step against RK4 written here over the SymPy rhs, with Eq. 6 solved as the
    step documents (reference.stage_guess, warm_newton, next_carry): one Newton step on the SymPy
    residual per stage, clipped to +-0.05 rad, from carry[0] (stage 1), the quadratic extrapolation
    of the first-stage solutions (t1, carry[1], carry[2]) to t + dt/2 and t + dt (stages 2 and 4)
    and stage 2's solution (stage 3); carry_next = (t4, t1, carry[1]); y the outputs at t1. At the
    walk states with the carries footsim_run had there, every state, converged or not (a single
    Newton step per stage is not iterated, so its rounding is not amplified)."""
    s = steps
    compare_step(lib, s, s["xn"], s["cn"], s["y"], s["X"], s["C"], s["stages"], s["P"], "walk states")


def test_rk4_step_warm_newton_with_poor_guesses_is_clipped(lib, steps):
    """The same comparison where the guesses are poor, so that the clipping of the Newton step is
    exercised: the walk states with every carry entry moved by up to +-0.2 rad (uniform), and
    random stages (test-local random_stages). The compiled step clips exactly where the reference does."""
    s = steps
    rng = np.random.default_rng(31 + s["n"])
    N = len(s["X"])
    C = s["C"] + rng.uniform(-0.2, 0.2, (N, 3))
    stages = random_stages(rng, s["U"])
    xn, cn, y = lib.evaluate(f"step_{s['mode']}", s["X"], C, s["P"], stages,
                      np.array([s["dt"]]))
    clipped = compare_step(lib, s, xn, cn, y, s["X"], C, stages, s["P"], "carry moved by +-0.2 rad")
    assert clipped.mean() >= 0.2


def test_rk4_step_against_eq6_solved_exactly_at_every_stage(steps):
    """The compiled step against RK4 over the SymPy rhs with Eq. 6 solved to full precision at
    every stage, on the arc the solver's rule chooses (arc_sides), by bisection within 1e-4 rad of
    the compiled step's own theta2 at the first and last stages (carry_next[1], carry_next[0]) and
    within 2e-3 rad of the stage before at the middle ones. Over +-1 rad Eq. 6 can have several
    roots (e(theta) turns with the foot): bracketing the compiled values makes the branch the
    step's, deterministically, and the test one of precision. Along a walk the guesses of the
    Newton steps are off by O(dt^2) (the carry, the quadratic extrapolation), so the step lands on
    the root: agreement to 1e-10 where theta2 moves by less than 3e-6 rad per half step, and at
    the median state; beyond 1e-10 at most 1 % of them, where theta2 moves fast and one Newton step
    from the extrapolated guess of stage 2 or 4 leaves 1e-10-1e-6 rad. States without a root in a
    bracket are left out (at most 5 %). Sphere mode: Eq. 6 has several roots or none from sphere
    to sphere (the scheme itself is compared in test_rk4_step_is_rk4_over_the_sympy_rhs_with_warm_newton)."""
    s = steps
    if s["mode"] == "spheres":
        pytest.skip("Eq. 6 has several roots or none in sphere mode (see the docstring)")
    sym, P = s["sym"], s["P"]
    centres = {0: s["cn"][:, 1], 3: s["cn"][:, 0]}

    def exact(i, xs, u, t2s):
        sides = arc_sides(sym, xs, u, P)
        centre, half = (centres[i], 1e-4) if i in centres else (t2s[-1], 2e-3)
        t, f, ok = ref.bisect(lambda t: sym.residual(xs, u, t, P, sides), centre - half, centre + half)
        return t, ok & (f <= 1e-12 * ref.residual_scale(t, xs, u, P, s["mode"], s["n"]))

    x_ref, t2s, ok = ref.rk4(s["X"], s["stages"], s["dt"], lambda xs, u, t: sym.rhs(xs, u, t, P), exact)
    err = rel_err(s["xn"], x_ref, s["scale"]).max(axis=1)
    t2err = rel_err(s["cn"][:, 0], t2s[-1], np.abs(t2s[-1]) + 1e-13 / RTOL)
    t1err = rel_err(s["cn"][:, 1], t2s[0], np.abs(t2s[0]) + 1e-13 / RTOL)
    dth = np.maximum(np.abs(t2s[1] - t2s[0]), np.abs(t2s[3] - t2s[1]))
    slow = ok & (dth < 3e-6)
    far = ok & (err > RTOL)
    print(f"\n[{s['mode']}{s['n'] or ''}] compiled step vs RK4 with exact Eq. 6: a root at every stage at "
          f"{ok.mean():.1%} of {len(ok)} states; theta2 slow (<3e-6 rad per half step) at {slow.sum()}: "
          f"x_next max rel {err[slow].max():.2e}, theta2 first stage {t1err[slow].max():.2e}, last "
          f"{t2err[slow].max():.2e}; all with a root: x_next median {np.median(err[ok]):.1e}, beyond 1e-10 at "
          f"{far.sum()} (max {err[ok].max():.1e}; there theta2 moves by {dth[far].min() if far.any() else 0:.1e}-"
          f"{dth[far].max() if far.any() else 0:.1e} rad per half step)")
    assert ok.mean() >= 0.95
    assert err[slow].max() <= RTOL
    assert t2err[slow].max() <= RTOL
    assert t1err[slow].max() <= RTOL
    assert np.median(err[ok]) <= RTOL
    assert far.sum() <= 0.01 * ok.sum()


# ----------------------------------------------------------------------------------------------
# sensitivities
# ----------------------------------------------------------------------------------------------

def sens_indices(lib):
    return [lib.manifest.parameters.index(n) for n in lib.manifest.sensitivity_parameters]


def test_step_dir_matches_central_differences_of_step(lib, walk):
    """step_dir_tangent, one directional derivative per call, against central differences of
    step_tangent, at 150 states of simulated walks (in contact) with the carries footsim_run had
    there. Its primal outputs are step's, bit for bit. Column j of S = d(x, carry)/dp (7 x 10) is
    step_dir's dz with the direction dp = e_j of the j-th sensitivity parameter: with S = 0, S_next
    and dy_dp are the partial derivatives of (x_next, carry_next) and y in the parameters; with a
    random S, plus the Jacobian in (x, carry) times S. Richardson-extrapolated central differences with relative steps 1e-4 and 2e-4
    of each parameter: truncation O(h^4) ~ 1e-16, rounding ~ eps |.| / 1e-4. Tolerance: 1e-6 of
    the largest normalized sensitivity p_j d(.)/dp_j of that quantity, plus 100 eps (|.| + H_ref) /
    1e-4 of rounding (H_ref: q2 and delta_q2 are differences of heights; not for the carry)."""
    rng = np.random.default_rng(78)
    X, C, stages, P = trajectory_states(lib, walk, "tangent", 0, runs=15, per_run=10, seed=77)
    keep = X[:, 0] > 0
    X, C, P, stages = X[keep], C[keep], P[keep], stages[keep]
    idx = sens_indices(lib)
    N, nz, nd, ny = len(X), 7, len(idx), len(lib.manifest.outputs)
    dt = np.array([walk.dt])

    def run_sens(S):
        """step_dir at the N states, once per column of S (N, 7, nd): x_next, carry_next, S_next,
        y, dy_dp (N, ny, nd)."""
        Sn, dy = np.zeros((N, nz, nd)), np.zeros((N, ny, nd))
        for j, i in enumerate(idx):
            dp = np.zeros(P.shape[1])
            dp[i] = 1.0
            xs, cs, Sn[:, :, j], ys, dy[:, :, j] = lib.evaluate("step_dir_tangent", X, C, S[:, :, j], P, dp, stages, dt)
        return xs, cs, Sn, ys, dy

    def run_step(Pv, Xv=X, Cv=C):
        xn, cn, y = lib.evaluate("step_tangent", Xv, Cv, Pv, stages, dt)
        return np.hstack([xn, cn]), y

    S0 = np.zeros((N, nz, nd))
    xs, cs, Sn, ys, dy = run_sens(S0)
    zn, y = run_step(P)
    # one map: the primal of step_dir is step's
    assert np.array_equal(np.hstack([xs, cs]), zn) and np.array_equal(ys, y)
    assert np.array_equal(cs[:, 1], y[:, lib.manifest.outputs.index("theta2_rad")])

    rh = 1e-4
    H = np.abs(ref.get(P, "H_ref"))[:, None, None]
    Hz = H * np.array([1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0])[None, :, None]
    pj = P[:, idx][:, None, :]
    fd_z, fd_y = np.zeros_like(Sn), np.zeros_like(dy)
    for j, i in enumerate(idx):
        def cd(rel):
            h = rel * np.abs(P[:, i])
            Pp, Pm = P.copy(), P.copy()
            Pp[:, i] += h
            Pm[:, i] -= h
            (zp, yp), (zm, ym) = run_step(Pp), run_step(Pm)
            return (zp - zm) / (2 * h[:, None]), (yp - ym) / (2 * h[:, None])
        (z1, y1), (z2, y2) = cd(rh), cd(2 * rh)
        fd_z[:, :, j], fd_y[:, :, j] = (4 * z1 - z2) / 3, (4 * y1 - y2) / 3     # Richardson: O(h^4)
    report = []
    for name, A, B, val, Hv in (("S_next", Sn, fd_z, zn, Hz), ("dy_dp", dy, fd_y, y, H)):
        a, b = A * pj, B * pj                              # normalized: d(.)/d(log p_j)
        row = np.maximum(np.abs(a).max(axis=2, keepdims=True), np.abs(b).max(axis=2, keepdims=True))
        tol = 1e-6 * row + 100 * EPS * (np.abs(val)[:, :, None] + Hv) / rh
        assert np.isfinite(a).all(), f"{name}: compiled sensitivities not finite at {np.argwhere(~np.isfinite(a))[:3].tolist()}"
        assert np.isfinite(b).all(), f"{name}: differences not finite at {np.argwhere(~np.isfinite(b))[:3].tolist()}"
        err = np.abs(a - b)
        ratio = np.divide(err, tol, out=np.where(err > 0, np.inf, 0.0), where=tol > 0)  # 0/0: both exactly 0
        rel = err / (row + 1e-300)
        if name == "dy_dp":
            ratio[:, lib.manifest.outputs.index("eq6_residual_Nm")] = 0.0   # ~0: rounding only
            rel[:, lib.manifest.outputs.index("eq6_residual_Nm")] = 0.0
        report.append(f"{name}: max rel {rel.max():.1e} (|err|/tol {ratio.max():.2g})")
        assert ratio.max() <= 1.0, name
    # the carry's sensitivity is handed on: S_next of carry[2] is carry[1]'s (S = 0: zero)
    assert np.array_equal(Sn[:, 6], np.zeros((N, nd)))

    # a nonzero S adds the Jacobian in (x, carry) times S
    S = rng.normal(size=(N, nz, nd)) * np.array([1e-3, 1e-3, 1e-1, 1e-1, 1e-2, 1e-2, 1e-2])[None, :, None]
    _, _, Sn1, _, dy1 = run_sens(S)
    Z = np.hstack([X, C])
    Jz, Jy = np.zeros((N, nz, nz)), np.zeros((N, ny, nz))
    hz = np.array([1e-9, 1e-9, 1e-7, 1e-7, 1e-8, 1e-8, 1e-8])
    for k in range(nz):
        Zp, Zm = Z.copy(), Z.copy()
        Zp[:, k] += hz[k]
        Zm[:, k] -= hz[k]
        (zp, yp), (zm, ym) = run_step(P, Zp[:, :4], Zp[:, 4:]), run_step(P, Zm[:, :4], Zm[:, 4:])
        Jz[:, :, k], Jy[:, :, k] = (zp - zm) / (2 * hz[k]), (yp - ym) / (2 * hz[k])
    for name, A, J, val, Hv in (("S_next", Sn1 - Sn, Jz, zn, Hz), ("dy_dp", dy1 - dy, Jy, y, H)):
        expect = J @ S
        # rounding of the differences: eps (|value| + H_ref) / hz, times |S|
        noise = 1e3 * EPS * (np.abs(val)[:, :, None] + Hv) * (np.abs(S) / hz[None, :, None]).sum(axis=1)[:, None, :]
        # plus the compiled product's own rounding, eps at the scale of S (a quantity that is exactly
        # zero, theta2 on a concentric part of a stance, has J = 0 by differences but 1e-18 compiled)
        tol = 1e-6 * np.abs(expect).max(axis=2, keepdims=True) + noise + 100 * EPS * np.abs(S).max(axis=1)[:, None, :]
        err = np.abs(A - expect)
        ratio = np.divide(err, tol, out=np.where(err > 0, np.inf, 0.0), where=tol > 0)  # 0/0: both exactly 0
        if name == "dy_dp":
            ratio[:, lib.manifest.outputs.index("eq6_residual_Nm")] = 0.0
        report.append(f"J S in {name}: |err|/tol {ratio.max():.2g}")
        assert ratio.max() <= 1.0, name
    print(f"\nstep_dir vs Richardson central differences of step ({N} walk states): " + "; ".join(report))


SENS_STEPS = 300


def richardson_cd(lib, walk, p, i, h, n):
    def cd(hh):
        pp, pm = p.copy(), p.copy()
        pp[i] += hh
        pm[i] -= hh
        Yp = lib.run(walk.x0, pp, walk.stages[:n], walk.dt, 10.0)[1]
        Ym = lib.run(walk.x0, pm, walk.stages[:n], walk.dt, 10.0)[1]
        return (Yp - Ym) / (2 * hh)
    return (4 * cd(h) - cd(2 * h)) / 3


def check_sens_against_cd(lib, walk, p, dY, n):
    """dY (n, ny, nd) against Richardson-extrapolated central differences of run, relative step
    1e-4: truncation O(h^4) ~ 1e-16, rounding ~ eps |Y| / h. Tolerance: 1e-6 of the channel's largest
    |dY/dp| over the stance, plus 100 eps |Y| / h of rounding noise (|Y| including the ankle height
    for q2 and delta_q2, which are differences of heights ~H_ref). Eq. 6's residual (rounding only)
    is left out. Returns the worst error in units of the tolerance, per parameter."""
    names, outs = lib.manifest.sensitivity_parameters, list(lib.manifest.outputs)
    Y = lib.run(walk.x0, p, walk.stages[:n], walk.dt, 10.0)[1]
    H = abs(p[lib.manifest.parameters.index("H_ref")])
    Yscale = np.abs(Y).max(axis=0)
    for c in ("q2_m", "delta_q2_m"):
        Yscale[outs.index(c)] += H
    worst = {}
    for j, name in enumerate(names):
        i = lib.manifest.parameters.index(name)
        h = 1e-4 * abs(p[i])
        fd = richardson_cd(lib, walk, p, i, h, n)
        tol = 1e-6 * np.maximum(np.abs(fd).max(axis=0), np.abs(dY[:, :, j]).max(axis=0)) + 100 * EPS * Yscale / h
        ratio = np.abs(fd - dY[:, :, j]).max(axis=0) / tol
        ratio[outs.index("eq6_residual_Nm")] = 0.0
        worst[name] = float(ratio.max())
    return worst


@pytest.mark.parametrize("law", [0, 3], ids=["viscous", "flores"])
def test_run_sens_matches_central_differences_of_run(lib, walk, law):
    """footsim_run_sens over the first 300 steps of the walk against central differences of
    footsim_run, for each of the 10 sensitivity parameters. (This caught the sparse dy_dp output,
    read as dense by footsim/csrc/run.c and Library.run_sens; fixed in 8a6778e.)"""
    p = walk.p.copy()
    p[lib.manifest.parameters.index("law")] = law
    X, Y, dY, done = lib.run_sens(walk.x0, p, walk.stages[:SENS_STEPS], walk.dt, 10.0)
    assert done == SENS_STEPS
    worst = check_sens_against_cd(lib, walk, p, dY, SENS_STEPS)
    print(f"\nrun_sens ({ref.LAWS[law]}) vs central differences, worst error / tolerance: "
          + ", ".join(f"{k} {v:.2g}" for k, v in worst.items()))
    assert max(worst.values()) <= 1.0, worst


def test_run_sens_integrates_the_same_trajectory_as_run(lib, walk):
    """run_sens is "run, plus the sensitivities": over the whole preset walk (and with the Flores
    law, and with random parameters) its states and outputs are run's, bit for bit. Both runners
    chain the same warm-started map from the same seed (footsim_step_dir_tangent's primal is
    footsim_step_tangent, test_step_dir_matches_central_differences_of_step; on SIMD lanes without
    fused multiply-adds, the same operations as the scalar step). (Before, run_sens
    cold-started Eq. 6 at every stage and took the toe-arc root next to the junction of the
    mid-foot and toe arcs where run stayed on the mid-foot arc: they parted at t = 0.7136 s.)"""
    rng = np.random.default_rng(11)
    cases = [ref.with_values(walk.p, law=0.0), ref.with_values(walk.p, law=3.0)]
    cases += [ref.random_parameters(rng, walk.p, "tangent") for _ in range(3)]
    lengths = []
    for p in cases:
        p = p.copy()
        p[ref.IDX["H_ref"]] = 0.0
        p[ref.IDX["H_ref"]] = float(lib.evaluate("geometry_tangent", walk.stages[0, 1], p)[5][0, 0])
        X, Y, _, done = lib.run_sens(walk.x0, p, walk.stages, walk.dt, 10.0)
        X2, Y2, done2 = lib.run(walk.x0, p, walk.stages, walk.dt, 10.0)
        assert done == done2
        assert np.array_equal(X[:done + 1], X2[:done + 1]) and np.array_equal(Y[:done], Y2[:done])
        lengths.append(done)
    print(f"\nrun_sens == run bit for bit over {lengths} steps")
    assert lengths[:2] == [len(walk.stages)] * 2          # the preset walks run to their end
