"""Benchmark of the identification: 4 parameters (E, K_T, K_theta, zeta) on one stance of 1000 samples.

    python runners/benchmark_identify.py [--budget S] [--json FILE]

The stance is simulated with parameters away from the preset (E x0.5, K_T x0.7, K_theta x1.3,
zeta x0.6), sampled at 1000 points, given 1 % Gaussian noise and identified from the preset. Wall
times start at the call; loading the compiled library and building the SymPy model are excluded.
Side by side, in the same run:

* ``identify``: footsim.fitting.identification.identify, as ``runners/identify.py`` runs it (robust start,
  exact Jacobian from footsim_run_sens, heel-strike shift and duration fitted too), and the same
  with 2-point differences (``exact=False``).
* ``compiled_fd``: scipy.optimize.least_squares (trf, 2-point finite differences) over the compiled
  runner without sensitivities (footsim_run), the 4 parameters only, from the preset.
* ``scipy_fd``: what a user would write without footsim: least_squares (trf, 2-point finite
  differences) over scipy.integrate.solve_ivp (RK45, rtol 1e-6) of the lambdified SymPy model
  (derive/lambdified.py, tangent contact), Eq. 6 solved for theta2 in every right-hand-side call by
  a warm-started scalar Newton iteration. One such simulation takes tens of seconds, so this
  alternative runs only for ``--budget`` seconds: the time per simulation is measured on the
  simulations (or the part of one) that fit in the budget, and the total is extrapolated to the
  number of simulations the same least squares needed over the compiled runner (``compiled_fd``:
  same algorithm, same data). The output says that it is extrapolated.

Why the optimiser is SciPy's ``trf`` and not IPOPT: docs/identification_optimizer.md.
``run() -> dict`` returns the numbers (``identify_s``, ``identify_speedup_vs_scipy_fd`` and the
intermediate timings); run as a script it prints them side by side.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from footsim.fitting import stance_windows, identification, synthetic  # noqa: E402
from footsim.model import params, simulation
from footsim.model.library import load  # noqa: E402
from footsim.recordings.readers import Recording  # noqa: E402

if TYPE_CHECKING:
    from derive.lambdified import Lambdified

NAMES = ("E", "K_T", "K_theta", "zeta")
FACTORS = {"E": 0.5, "K_T": 0.7, "K_theta": 1.3, "zeta": 0.6}
SAMPLES = 1100
"""Samples per stance duration: the fitted 90 % of the stance (plus the swing before it) hold 1000."""
NOISE = 0.01
SEED = 1
BUDGET_S = 20.0


class _Budget(Exception):
    """The solve_ivp alternative ran out of its time budget."""


def _setup(lib):
    values = params.load()
    truth = dict(values, **{n: values[n] * f for n, f in FACTORS.items()})
    rec, strikes = synthetic.synthetic_recording(truth, SAMPLES, NOISE, SEED, lib=lib)
    mass = truth["M_max"] + truth["m_p"]
    return values, truth, rec, strikes[0], mass


def _known_stance(rec: Recording, hs: float, T: float) -> stance_windows.StanceWindow:
    """The stance with the true heel strike and duration (for the alternatives without nuisances)."""
    inside = np.flatnonzero((rec.time >= hs) & (rec.time <= hs + stance_windows.END_FRACTION * T))
    force = np.array(rec.force[inside])
    return stance_windows.StanceWindow(1, hs, T, inside, rec.time[inside] - hs, force, stance_windows.noise_sigma(force),
                             None, None)


def _compiled_fd(stance, values, lib) -> dict:
    """least_squares with 2-point differences over the compiled runner, 4 parameters, from the preset."""
    from scipy.optimize import least_squares
    problem = identification.FitProblem([stance], values, list(NAMES), lib, nuisance=False)
    calls = [0]

    def fun(z):
        calls[0] += 1
        f, _ = problem.simulate(z, sens=False)
        return (f - problem.measured) * problem.weights

    lo, hi = problem.z_bounds()
    t0 = time.perf_counter()
    res = least_squares(fun, np.zeros(len(NAMES)), jac="2-point", bounds=(lo, hi), method="trf",
                        ftol=identification.FTOL, xtol=identification.XTOL, max_nfev=200)
    wall = time.perf_counter() - t0
    return {"s": wall, "simulations": calls[0], "iterations": int(res.njev), "cost": float(res.cost),
            "values": {c.name: c.value(z) for c, z in zip(problem.coords, res.x)}}


def _scipy_simulation(model: Lambdified, p: np.ndarray, v0: float, inputs, T: float, tau: np.ndarray,
                      deadline: float) -> tuple[np.ndarray, float]:
    """Force at ``tau`` by solve_ivp; raises _Budget past ``deadline`` with the stance time reached."""
    from scipy.integrate import solve_ivp
    state = {"theta2": 0.0, "t": 0.0}

    def fun(t, x):
        if time.perf_counter() > deadline:
            raise _Budget(state["t"])
        state["t"] = max(state["t"], t)
        u = inputs.at(np.array([t]))
        u = (float(u[0][0]), float(u[1][0]))
        th = model.theta2(x, u, p, state["theta2"])
        state["theta2"] = th
        return model.rhs_at(*x, *u, th, *p)

    sol = solve_ivp(fun, (0.0, T), [0.0, 0.0, v0, v0], method="RK45", rtol=1e-6, atol=1e-9,
                    dense_output=True)
    return model.contact_force(sol.sol(tau).T, np.column_stack(inputs.at(tau)), p), T


def _scipy_fd(stance, values, lib, needed: int, budget_s: float) -> dict:
    """least_squares (2-point) over solve_ivp, run for ``budget_s``; extrapolated to ``needed`` sims."""
    from scipy.optimize import least_squares

    from derive.lambdified import lambdified
    t_build = time.perf_counter()
    model = lambdified("tangent")
    build_s = time.perf_counter() - t_build
    problem = identification.FitProblem([stance], values, list(NAMES), lib, nuisance=False)
    inputs = stance.inputs(stance.duration_s, values["theta1_start"], values["theta1_end"])
    T = float(np.max(stance.tau))
    done = {"sims": 0, "time": 0.0, "partial": 0.0}
    deadline = time.perf_counter() + budget_s
    check = {}

    def fun(z):
        v = problem.parameters(z)
        p = simulation.parameter_vector(v, float(inputs.theta1[0]), lib)
        t0 = time.perf_counter()
        f, _ = _scipy_simulation(model, p, v["v0"], inputs, T, stance.tau, deadline)
        done["sims"] += 1
        done["time"] += time.perf_counter() - t0
        if "force" not in check:
            check["force"] = f
        return (f - problem.measured) * problem.weights

    t0 = time.perf_counter()
    try:
        least_squares(fun, np.zeros(len(NAMES)), jac="2-point", bounds=problem.z_bounds(), method="trf")
        finished = True
    except _Budget as stop:
        finished = False
        done["partial"] = float(stop.args[0]) / T
    wall = time.perf_counter() - t0
    sims = done["sims"] + done["partial"]
    per_sim = wall / sims if sims > 0 else float("inf")
    out = {"s": per_sim * needed if not finished else wall, "extrapolated": not finished,
           "measured_s": wall, "simulations_measured": sims, "s_per_simulation": per_sim,
           "simulations_needed": needed, "sympy_build_s": build_s}
    if "force" in check:
        compiled = problem.simulate(np.zeros(len(NAMES)), sens=False)[0]
        out["max_force_difference_to_compiled_N"] = float(np.max(np.abs(check["force"] - compiled)))
    return out


def run(budget_s: float = BUDGET_S) -> dict:
    """All timings; see the module docstring."""
    lib = load()
    values, truth, rec, hs, mass = _setup(lib)
    fit_values = dict(values, M_max=mass - values["m_p"])
    identification.identify(*_warmup(rec, fit_values, mass), lib=lib)   # first calls (ctypes, threads)
    t0 = time.perf_counter()
    stances, _ = stance_windows.build(rec, fit_values, mass, "all", len(NAMES))
    result = identification.identify(stances, fit_values, list(NAMES), lib)
    identify_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    fd_result = identification.identify(stances, fit_values, list(NAMES), lib, exact=False)
    identify_fd_s = time.perf_counter() - t0
    errors = {n: float(result.value[k] / truth[n] - 1.0) for k, n in enumerate(result.names)}

    stance = _known_stance(rec, hs, truth["T"])
    compiled = _compiled_fd(stance, fit_values, lib)
    scipy_fd = _scipy_fd(stance, fit_values, lib, compiled["simulations"], budget_s)
    out = {
        "identify_s": identify_s,
        "identify_fd_s": identify_fd_s,
        "identify_fd_simulations": fd_result.evaluations,
        "identify_exact_vs_fd": identify_fd_s / identify_s,
        "identify_target_s": 0.5,
        "identify_speedup_vs_scipy_fd": scipy_fd["s"] / identify_s,
        "identify_speedup_vs_compiled_fd": compiled["s"] / identify_s,
        "identify_iterations": result.iterations,
        "identify_simulations": result.evaluations,
        "identify_converged": result.converged,
        "identify_max_abs_error_pct": 100.0 * max(abs(e) for e in errors.values()),
        "identify_error_pct": {n: 100.0 * e for n, e in errors.items()},
        "identify_ci_holds_truth": {n: bool(result.ci_low[k] <= truth[n] <= result.ci_high[k])
                                    for k, n in enumerate(result.names)},
        "samples": result.samples,
        "compiled_fd_s": compiled["s"],
        "compiled_fd_simulations": compiled["simulations"],
        "compiled_fd_iterations": compiled["iterations"],
        "scipy_fd_s": scipy_fd["s"],
        "scipy_fd_extrapolated": scipy_fd["extrapolated"],
        "scipy_fd_measured_s": scipy_fd["measured_s"],
        "scipy_fd_simulations_measured": scipy_fd["simulations_measured"],
        "scipy_fd_s_per_simulation": scipy_fd["s_per_simulation"],
        "scipy_fd_simulations_needed": scipy_fd["simulations_needed"],
        "scipy_fd_max_force_difference_to_compiled_N": scipy_fd.get("max_force_difference_to_compiled_N"),
    }
    return out


def _warmup(rec, values, mass):
    stances, _ = stance_windows.build(rec, values, mass, "all", len(NAMES))
    return stances, values, list(NAMES)


def table(r: dict) -> str:
    """The numbers side by side."""
    extrap = " (extrapolated)" if r["scipy_fd_extrapolated"] else ""
    rows = [
        ("footsim identify (exact Jacobian, robust start)", r["identify_s"], r["identify_simulations"], 1.0),
        ("footsim identify (2-point differences, robust start)", r["identify_fd_s"], r["identify_fd_simulations"],
         r["identify_exact_vs_fd"]),
        ("least_squares 2-point over compiled runner", r["compiled_fd_s"], r["compiled_fd_simulations"],
         r["compiled_fd_s"] / r["identify_s"]),
        ("least_squares 2-point over solve_ivp + SymPy" + extrap, r["scipy_fd_s"],
         r["scipy_fd_simulations_needed"], r["identify_speedup_vs_scipy_fd"]),
    ]
    errs = ", ".join(f"{n} {e:+.1f} %" for n, e in r["identify_error_pct"].items())
    lines = [f"identification, 4 parameters, {r['samples']} samples, 1 stance, 1 % noise "
             f"(identified - truth: {errs}; 95 % CI hold the truth: "
             f"{sum(r['identify_ci_holds_truth'].values())}/4)",
             f"{'method':<58} {'wall [s]':>10} {'simulations':>12} {'x identify':>11}"]
    lines += [f"{name:<58} {s:>10.3f} {sims:>12.0f} {x:>11.1f}" for name, s, sims, x in rows]
    met = "met" if r["identify_s"] < r["identify_target_s"] else "MISSED"
    lines.append(f"  exact Jacobian {r['identify_exact_vs_fd']:.2f}x faster than differences; identify "
                 f"{r['identify_s']:.3f} s (target < {r['identify_target_s']:g} s: {met})")
    if r["scipy_fd_extrapolated"]:
        lines.append(f"  solve_ivp: {r['scipy_fd_simulations_measured']:.2f} simulations in "
                     f"{r['scipy_fd_measured_s']:.1f} s measured ({r['scipy_fd_s_per_simulation']:.1f} s each), "
                     f"extrapolated to the {r['scipy_fd_simulations_needed']} the compiled 2-point run needed")
    if r.get("scipy_fd_max_force_difference_to_compiled_N") is not None:
        lines.append(f"  solve_ivp force vs compiled runner at the start: max difference "
                     f"{r['scipy_fd_max_force_difference_to_compiled_N']:.3g} N")
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description="Benchmark of the identification.")
    ap.add_argument("--budget", type=float, default=BUDGET_S, help="seconds for the solve_ivp alternative")
    ap.add_argument("--json", help="also write the numbers to this JSON file")
    args = ap.parse_args()
    r = run(args.budget)
    print(table(r))
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(r, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
