"""Tests of footsim.fitting.identification and footsim.fitting.stance_windows: round trips on simulated recordings.

Truth values are taken relative to the preset (which is being recalibrated): E x0.5, K_T x0.7,
K_theta x1.3, zeta x0.6. The recordings are simulated with the sensitivity runner (the function
the identification fits) and get Gaussian noise of 1 % of the peak force.
"""
from __future__ import annotations

from dataclasses import replace

import math
from functools import cache

import numpy as np
import pytest

from footsim.errors import InputError
from footsim.fitting import coordinates, stance_windows, identification, synthetic
from footsim.model import params
from footsim.model.library import load
from footsim.recordings.stances import body_mass
from footsim.recordings.recording import Recording

NAMES = list(identification.FIT_DEFAULT)
FACTORS = {"E": 0.5, "K_T": 0.7, "K_theta": 1.3, "zeta": 0.6}


@cache
def preset() -> dict[str, float]:
    """The preset with an RK4 step of 0.2 ms (0.1 ms in the preset) for truth and fit alike: half the
    model's cost, as tests/test_intervals.py."""
    return dict(params.load(), dt=2e-4)


def truth() -> dict[str, float]:
    v = preset()
    return dict(v, **{n: v[n] * f for n, f in FACTORS.items()})


def mass() -> float:
    t = truth()
    return t["M_max"] + t["m_p"]


def start_values(factor: float = 1.0) -> dict[str, float]:
    """The preset as the fit sees it (M_max from the body mass), stiffnesses times ``factor``."""
    v = dict(preset(), M_max=mass() - preset()["m_p"])
    for name in ("E", "K_T", "K_theta"):
        v[name] *= factor
    return v


@cache
def recording(samples: int, stances: int, seed: int) -> tuple[Recording, tuple[float, ...]]:
    rec, strikes = synthetic.synthetic_recording(truth(), samples, 0.01, seed, stances, lib=load())
    return rec, tuple(strikes)


def identify(rec: Recording, values: dict[str, float], **kw) -> identification.FitResult:
    stances, skipped = stance_windows.build(rec, values, mass(), "all", len(NAMES))
    assert not skipped
    return identification.identify(stances, values, NAMES, load(), **kw)


def errors(result: identification.FitResult) -> dict[str, float]:
    return {n: result.value[k] / truth()[n] - 1.0 for k, n in enumerate(result.names)}


# --- the round trip ------------------------------------------------------------------------


@cache
def rich_recording() -> Recording:
    """Three stances at 4 kHz: enough samples that 3 % is several standard errors for every parameter."""
    return recording(3000, 3, 7)[0]


def test_round_trip_within_3_percent() -> None:
    result = identify(rich_recording(), start_values())
    assert result.converged
    assert len(result.stances) == 3
    for name, err in errors(result).items():
        assert abs(err) < 0.03, f"{name}: {100 * err:+.2f} % off the truth"
    for k, name in enumerate(result.names):
        assert result.ci_low[k] < truth()[name] < result.ci_high[k]
    assert 0.8 < result.reduced_chi_square < 1.2
    assert result.r_squared > 0.99


@pytest.mark.parametrize("factor", [5.0, 0.2], ids=["5x too stiff", "5x too soft"])
def test_converges_from_a_wrong_preset(factor: float) -> None:
    result = identify(rich_recording(), start_values(factor))
    assert result.converged
    for name, err in errors(result).items():
        assert abs(err) < 0.03, f"start x{factor}: {name} {100 * err:+.2f} % off the truth"


# --- the pieces ----------------------------------------------------------------------------


def test_exact_jacobian_matches_central_differences() -> None:
    """Every column: the exact sensitivities (m_p with M_max = body mass - m_p), the heel-strike
    shift's (exact too), and the differences for the duration, the touchdown velocity and the body
    mass fitted with its prior (M_max follows it; the weight share's part: test_stance_windows)."""
    rec, _ = recording(1100, 1, 3)
    stances, _ = stance_windows.build(rec, start_values(), mass(), "1", len(NAMES))
    stances = [replace(s, mass_sd_kg=0.01 * mass()) for s in stances]
    problem = identification.FitProblem(stances, truth(), NAMES + ["m_p"], load())
    assert problem.unknowns.n_z == 5 + 3 + 1
    z = problem.start(np.zeros(5))
    z[5], z[6], z[8] = 0.3, -0.2, 0.4      # 0.3 ms later start, 0.2 ms shorter stance, 0.4 sd heavier
    _, J = problem.simulate(z)
    assert problem.residuals(z)[problem.samples] == pytest.approx(0.4)   # the mass's prior row, first of them
    labels = problem.names + ["shift", "duration", "v0", "body mass"]
    for i, name in enumerate(labels):
        h = 1e-6 if i < 5 else 1e-4
        zp, zm = z.copy(), z.copy()
        zp[i] += h
        zm[i] -= h
        fd = (problem.force(zp) - problem.force(zm)) / (2 * h)
        scale = np.max(np.abs(fd))
        assert scale > 0, name
        tol = 1e-5 if i < 5 else 2e-3   # forward-difference columns: O(h) off
        assert np.max(np.abs(J[:, i] - fd)) < tol * scale, name


def test_contact_opening_in_mid_stance_keeps_the_force() -> None:
    """With the other foot carrying the body at heel strike (w = 0, M = M_min) a stiff sole bounces
    off the ground; the sensitivities turn NaN where the contact opens. The force is the plain
    runner's all the same (it was zeroed from there on, a fit of the real walk to R^2 -13), and the
    stance's Jacobian falls back to differences."""
    v = dict(preset(), E=3e7, zeta=0.3)
    tau = np.arange(0.0, 0.45, 1e-3)
    share_t, share = np.array([-0.01, 0.08, 0.2, 0.51]), np.array([0.0, 0.0, 1.0, 1.0])
    s = stance_windows.StanceWindow(1, 0.0, 0.5, np.arange(tau.size), tau, np.zeros(tau.size), 1.0, share_t, share,
                          0.005, 0.005, None, 1e-3)
    problem = identification.FitProblem([s], v, NAMES, load())
    z = problem.start(np.zeros(len(NAMES)))
    z[-1] = 1.5                                     # touchdown at 0.15 m/s
    plain, _ = problem.simulate(z, sens=False)
    force, J = problem.simulate(z, sens=True)
    assert np.min(plain[5:15]) < 1.0 < 500.0 < np.max(plain[200:])   # the contact opens, then carries the body
    assert np.array_equal(force, plain)
    assert np.all(np.isfinite(J))
    h = 1e-5
    zp, zm = z.copy(), z.copy()
    zp[1] += h
    zm[1] -= h
    fd = (problem.force(zp) - problem.force(zm)) / (2 * h)
    after = slice(100, None)                        # the bounce itself is a kink in K_T
    assert np.linalg.norm(J[after, 1] - fd[after]) < 0.01 * np.linalg.norm(fd[after])


def test_samples_are_the_model_averaged_over_their_interval() -> None:
    """A rigid sole's impact transient lasts about a millisecond: point samples at 600 Hz catch it
    or miss it depending on where the heel strike falls between them (the 1300 N spike that
    identify.py drew at the first sample of a fit that no sample had seen). Each sample is the
    model's mean over its interval, so wherever the model's start falls the samples carry the
    transient's impulse, and they change continuously as the start moves."""
    rec, _ = recording(450, 1, 3)     # 600 Hz
    stances, _ = stance_windows.build(rec, start_values(), mass(), "1", len(NAMES))
    problem = identification.FitProblem(stances, dict(truth(), E=2e9), ["K_T"], load())   # the fit of the issue
    z = problem.start(np.zeros(1))
    s = stances[0]
    h = s.sample_interval_s
    t, F = problem.dense_force(z)[0]
    tau = t - s.heel_strike_s
    early = tau < 0.01
    assert float(np.max(F[early])) > 700.0     # the transient is there on the model grid (0.1 ms steps)
    model_t = tau - tau[0]
    cumulative = np.concatenate(([0.0], np.cumsum(0.5 * (F[1:] + F[:-1]) * np.diff(model_t))))
    first = (s.tau >= -h) & (s.tau < 0.01 - h / 2)
    window = (s.tau[first][0] - h / 2, s.tau[first][-1] + h / 2)
    means, exact, points, previous, steps = [], [], [], None, []
    for shift in np.linspace(0.0, 1e3 * h, 41):      # [ms] the model's start across one sample interval
        zs = z.copy()
        zs[1] = shift
        f = problem.simulate(zs, sens=False)[0][first]
        means.append(float(np.sum(f) * h))
        exact.append(float(np.diff(np.interp(np.array(window) - shift / 1e3, model_t, cumulative, left=0.0))[0]))
        points.append(float(np.sum(np.interp(s.tau[first] - shift / 1e3, model_t, F, left=0.0)) * h))
        if previous is not None:
            steps.append(float(np.max(np.abs(f - previous))))
        previous = f
    np.testing.assert_allclose(means, exact, rtol=1e-3)
    assert (max(points) - min(points)) > 0.3 * np.mean(exact)     # point samples alias the transient
    assert max(steps) < 0.1 * float(np.max(F[early])), "a sample jumps as the model's start moves"


def test_the_fit_does_not_invent_a_heel_strike_transient() -> None:
    """A recording whose force rises smoothly from heel strike (touchdown velocity 0.01 m/s, as
    low-pass filtered plate data look), at 2 kHz, fitted from the preset (v0 = 0.172 m/s): the
    fitted touchdown velocity comes down and the fitted force has no transient in the first
    20 ms that the data do not show."""
    smooth = dict(truth(), v0=0.01, E=2e7)
    rec, _ = synthetic.synthetic_recording(smooth, 1500, 0.01, 4, lib=load())
    stances, _ = stance_windows.build(rec, start_values(), mass(), "all", len(NAMES))
    start = np.array([np.log(smooth[n] / preset()[n]) for n in NAMES])
    result = identification.identify(stances, start_values(), NAMES, load(), starts=[start], threads=1)
    assert result.touchdown_m_s[0] < 0.05
    s, (t, F) = stances[0], result.dense[0]
    measured = s.force[s.tau < 0.02]
    noise = 0.01 * float(np.max(rec.force))
    assert float(np.max(F[t - s.heel_strike_s < 0.02])) < float(np.max(measured)) + 3 * noise
    assert result.r_squared > 0.99


def test_stances_heel_strikes_and_noise() -> None:
    rec, strikes = recording(1100, 3, 7)
    stances, skipped = stance_windows.build(rec, start_values(), mass(), "all")
    assert [s.number for s in stances] == [1, 2, 3] and skipped == []
    step = float(np.median(np.diff(rec.time)))
    for s, hs in zip(stances, strikes):
        assert abs(s.heel_strike_s - hs) < 1.5 * step
        assert abs(s.duration_s - truth()["T"]) < 3 * step
        assert s.mass_source == "walking template"
        noise = 0.01 * float(np.max(rec.force))
        assert 0.85 * noise < s.sigma < 1.3 * noise
    one, _ = stance_windows.build(rec, start_values(), mass(), "2")
    assert [s.number for s in one] == [2]
    with pytest.raises(InputError) as err:
        stance_windows.build(rec, start_values(), mass(), "4")
    assert "--stance 4: synthetic has 3 complete stances" in err.value.render({})   # as the command line shows it


def test_weight_share_from_the_contralateral_force() -> None:
    """The synthetic other foot carries (1 - w) of the body weight, w of the template."""
    from footsim.model.prescribed import walk
    rec, _ = synthetic.synthetic_recording(truth(), 1100, 0.005, 5, 1, contra=True, lib=load())
    stances, _ = stance_windows.build(rec, start_values(), mass(), "all")
    s = stances[0]
    assert s.mass_source == "contralateral force"
    th = preset()["theta1_start"], preset()["theta1_end"]
    measured, template = s.inputs(s.duration_s, *th), walk(s.duration_s, *th)
    t = np.linspace(0.0, 0.95 * s.duration_s, 50)
    np.testing.assert_allclose(measured.at(t)[0], template.at(t)[0], atol=0.03)
    np.testing.assert_allclose(measured.at(t)[1], template.at(t)[1], atol=1e-9)


def test_body_mass_given_or_estimated() -> None:
    """Given, or estimated from whole strides: with one foot, twice its mean force over strides is
    the body weight in a symmetric gait, so the synthetic stances are spaced as the other, identical
    foot would need (stride = 2 x the stance's impulse / body weight); with both feet, their mean."""
    body = truth()["M_max"] + truth()["m_p"]
    rec, _ = recording(1100, 1, 7)
    inside = rec.force > 0
    impulse = float(np.trapezoid(np.where(inside, rec.force, 0.0), rec.time))
    stride = 2.0 * impulse / (body * truth()["g"])
    rec, _ = synthetic.synthetic_recording(truth(), 1100, 0.01, 7, 3, swing=stride - truth()["T"], lib=load())
    assert body_mass(rec, 70.0, 9.81) == (70.0, "given ($mass)")
    with pytest.raises(InputError) as err:
        body_mass(rec, 3.0, 9.81)
    assert "--mass 3: a body mass" in err.value.render({})   # as the command line shows it
    estimate, how = body_mass(rec, None, 9.81)
    assert how.startswith("estimated: ")
    assert estimate == pytest.approx(body, rel=0.02)
    # the synthetic other foot carries (1 - w) BW while this foot's force also holds the prosthesis,
    # m_p g: the sum exceeds BW by up to m_p / (M_max + m_p) = 3.6 % (measured +2.8 %)
    both, _ = synthetic.synthetic_recording(truth(), 1100, 0.01, 7, 3, contra=True, lib=load())
    assert body_mass(both, None, 9.81)[0] == pytest.approx(body, rel=0.04)
    single = Recording("one.csv", rec.time[:1500], rec.force[:1500], None, "force", None)
    with pytest.raises(InputError) as err:
        body_mass(single, None, 9.81)
    assert "give the body mass with --mass KG" in err.value.render({})


@pytest.mark.parametrize("name, message", [
    ("law", "discrete"), ("arc2_R", "tangent-continuous"), ("H_ref", "derived"), ("stiffness", "unknown"),
])
def test_unfittable_names(name: str, message: str) -> None:
    with pytest.raises(InputError, match=message):
        coordinates.coordinates([name], dict(preset(), v_impact=0.1), load())


def test_an_undetermined_parameter_has_no_interval() -> None:
    """Fitting the sole modulus and Poisson's ratio together: only E / (1 - nu^2) is seen, so nu's
    profile stays flat across its whole range [0, 0.499]: no interval, a warning naming it."""
    rec, _ = recording(1100, 1, 3)
    stances, _ = stance_windows.build(rec, start_values(), mass(), "1", 2)
    result = identification.identify(stances, start_values(), ["E", "nu"], load(), scan_points=4, n_starts=1)
    assert any("nu is not determined by the data" in w for w in result.warnings), result.warnings
    k = result.names.index("nu")
    assert result.ci[k].json() is None and not result.ci[k].determined
    assert np.isnan(result.ci_low[k]) and np.isnan(result.ci_high[k])


def test_undetermined_numbers_are_null_in_json() -> None:
    """A nuisance whose variance is infinite (an undetermined direction) gets a null interval;
    no inf or nan reaches identified.json."""
    import json

    from footsim.fitting import results
    assert results._around(1.0, math.inf) is None and results._around(0.1, 0.3, 0.0) == [0.0, 0.4]
    out = results.json_safe({"a": [1.0, -math.inf], "b": np.float64(np.nan), "c": (np.int64(2), np.bool_(True))})
    assert out == {"a": [1.0, None], "b": None, "c": [2, True]}
    json.dumps(out, allow_nan=False)


def test_the_robust_start_finds_the_optimum_for_every_scan_seed():
    """This cost has a second basin (low K_theta, cost 916 against 540 with the tests' 0.2 ms step;
    902 with the preset's): the best-ranked scan points of 2 of 8 Sobol seeds lie in it and agreed
    there when the first two starts were both taken from the scan; the preset as the second start
    makes the fit independent of the seed."""
    rec, _ = recording(1100, 1, 1)   # the benchmark's recording (runners/benchmark_identify.py)
    values = start_values()
    stances, _ = stance_windows.build(rec, values, mass(), "all", len(NAMES))
    problem = identification.FitProblem(stances, values, NAMES, load())
    costs = [min(s["cost"] for s in identification.identify(
                 stances, values, NAMES, load(), intervals="wald",
                 starts=identification.scan_starts(problem, seed=seed)).starts)
             for seed in range(8)]
    assert max(costs) - min(costs) < 1e-6 * min(costs), costs
