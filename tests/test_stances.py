"""Tests of footsim.recordings.stances and of the walk template derived from the treadmill recording."""

from __future__ import annotations

import runpy
from pathlib import Path

import numpy as np
import pytest

from footsim.errors import InputError
from footsim.recordings.readers import read_recording
from footsim.recordings.stances import (
    contact_threshold,
    detect,
    detect_stances,
    estimate_body_mass,
    heel_strikes,
    onset_level,
    swing_noise,
    weight_share,
)

ROOT = Path(__file__).resolve().parents[1]
TREADMILL = ROOT / "footsim" / "data" / "treadmill_vertical_grf.csv"
TEMPLATE = ROOT / "footsim" / "data" / "walk_template.csv"
G = 9.81
STANCE_S, STRIDE_S, RATE_HZ = 0.7, 1.2, 200.0


def walk(mass_kg: float, duration_s: float, first_strike_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Time [s] and one foot's half-sine vertical GRF [N] whose mean over a stride is half the body weight."""
    time = np.arange(0.0, duration_s, 1.0 / RATE_HZ)
    peak = mass_kg * G / 2 * STRIDE_S / (STANCE_S * 2 / np.pi)
    phase = np.mod(time - first_strike_s, STRIDE_S)
    return time, np.where(phase < STANCE_S, peak * np.sin(np.pi * phase / STANCE_S), 0.0)


def test_detects_complete_stances() -> None:
    time, force = walk(70.0, 5.8, 0.5)
    stances = detect_stances(time, force)
    assert len(stances) == 4  # strikes at 0.5, 1.7, 2.9, 4.1, 5.3 s; the last stance is cut off at 5.8 s
    starts = time[[i0 for i0, _ in stances]]
    np.testing.assert_allclose(starts, 0.5 + STRIDE_S * np.arange(4), atol=0.03)
    durations = [time[i1] - time[i0] for i0, i1 in stances]
    np.testing.assert_allclose(durations, STANCE_S, atol=0.05)
    assert all(force[i0 - 1] <= force[i0] for i0, _ in stances)


def test_drops_stances_at_the_ends_and_short_ones() -> None:
    time, force = walk(70.0, 5.0, -0.3)  # starts in mid-stance
    force[(time > 1.1) & (time < 1.15)] = 400.0  # a 50 ms spike in swing
    stances = detect_stances(time, force)
    assert stances[0][0] > 0 and stances[-1][1] < len(force)
    assert [round(float(time[i0]), 1) for i0, _ in stances] == [0.9, 2.1, 3.3]


def test_explicit_threshold_and_minimum_duration() -> None:
    time, force = walk(70.0, 6.0, 0.5)
    low = detect_stances(time, force, threshold_N=1.0)
    high = detect_stances(time, force, threshold_N=0.9 * force.max())
    assert time[low[0][1]] - time[low[0][0]] > time[high[0][1]] - time[high[0][0]]
    with pytest.raises(InputError, match="walk.csv: no complete stance"):
        detect_stances(time, force, min_duration_s=0.8, source="walk.csv")


def test_no_stance_names_the_source() -> None:
    time = np.linspace(0.0, 2.0, 201)
    with pytest.raises(InputError, match=r"^x\.mot: no complete stance \(force above 20 N"):
        detect_stances(time, np.zeros_like(time), source="x.mot")


def test_heel_strikes_include_a_stance_cut_off_by_the_end() -> None:
    time, force = walk(70.0, 5.8, 0.5)
    np.testing.assert_allclose(time[heel_strikes(time, force)], [0.5, 1.7, 2.9, 4.1, 5.3], atol=0.03)


def test_body_mass_from_one_foot() -> None:
    time, force = walk(72.6, 8.0, 0.3)
    mass, method = estimate_body_mass(time, force)
    assert mass == pytest.approx(72.6, rel=0.005)
    assert "one foot" in method and "6 whole strides" in method and method.endswith(".")


def test_body_mass_from_both_feet() -> None:
    time, force = walk(60.0, 2.0, 0.3)  # a single whole stride
    _, contra = walk(60.0, 2.0, 0.3 + STRIDE_S / 2)
    mass, method = estimate_body_mass(time, force, contra)
    assert mass == pytest.approx(60.0, rel=0.005)
    assert "both feet" in method
    with pytest.raises(InputError, match="^a.csv: 1 whole stride .* need at least 2"):
        estimate_body_mass(time, force, source="a.csv")


def test_body_mass_of_the_treadmill_recording() -> None:
    """The subject's mass is not recorded: the estimate is checked against the definition computed
    here on its own (twice the mean force of the one foot from its first to its last heel strike,
    the rises through 5 % of the peak, over g), to 1 %, tight enough to catch a 10 % error."""
    rec = read_recording(TREADMILL)
    mass, _ = estimate_body_mass(rec.time, rec.force, source=rec.path)
    t, f = np.asarray(rec.time), np.asarray(rec.force)
    above = f > 0.05 * np.percentile(f, 99)
    rises = np.flatnonzero(above[1:] & ~above[:-1]) + 1
    span = slice(rises[0], rises[-1] + 1)
    expected = 2.0 * np.trapezoid(f[span], t[span]) / (t[rises[-1]] - t[rises[0]]) / 9.81
    assert mass == pytest.approx(expected, rel=0.01)
    assert 60.0 < mass < 130.0      # a person
    assert len(detect_stances(rec.time, rec.force, source=rec.path)) == 46


def test_weight_share() -> None:
    contra = np.array([800.0, 400.0, 0.0, -10.0, 700.0])
    np.testing.assert_allclose(weight_share(np.zeros(5), contra, 700.0), [0.0, 3 / 7, 1.0, 1.0, 0.0])
    with pytest.raises(InputError, match="body weight"):
        weight_share(np.zeros(5), contra, 0.0)
    with pytest.raises(ValueError):
        weight_share(np.zeros(4), contra, 700.0)


def test_template_is_reproduced_by_its_script() -> None:
    script = runpy.run_path(str(ROOT / "scripts" / "make_walk_template.py"), run_name="make_walk_template")
    rows, _ = script["template"](read_recording(TREADMILL))
    assert script["csv_text"](rows) == TEMPLATE.read_text()


def test_template_makes_sense() -> None:
    data = np.loadtxt(TEMPLATE, delimiter=",", skiprows=1)
    s, grf, contra, share = data.T
    assert TEMPLATE.read_text().splitlines()[0] == "stance_fraction,grf_bw,contra_grf_bw,weight_share"
    np.testing.assert_allclose(s, np.linspace(0.0, 1.0, 101))
    np.testing.assert_allclose(share, np.clip(1.0 - contra, 0.0, 1.0), atol=1e-4)
    assert share[0] < 0.1 and share[-1] < 0.15
    assert 0.15 <= s[np.argmax(share > 0.99)] <= 0.3
    assert np.all(share[(s >= 0.3) & (s <= 0.7)] > 0.99)
    assert 1.0 < grf[s < 0.5].max() < 1.2 and 1.0 < grf[s > 0.5].max() < 1.2
    assert 0.7 < grf[(s > 0.4) & (s < 0.6)].min() < 0.9


def impact_stance(seed: int, rate_hz: float = 500.0, noise_N: float = 13.5) -> tuple[np.ndarray, np.ndarray, float, float]:
    """A walking stance as a 500 Hz plate records it with 1.5 % noise: 60 N within the first sample of
    the heel strike (the impact), a rise to 900 N over 50 ms, a plateau, the unloading to 45 N and the
    drop at toe-off; time, force and the true heel strike and toe-off [s]."""
    rng = np.random.default_rng(seed)
    step = 1.0 / rate_hz
    time = np.arange(0.0, 1.6, step)
    hs = 0.4 + rng.uniform(0.0, step)
    to = hs + 0.75
    u = time - hs
    force = np.interp(u, [0.0, 1e-4, 0.05, 0.65, 0.75 - 1e-4, 0.75], [0.0, 60.0, 900.0, 900.0, 45.0, 0.0], 0.0, 0.0)
    return time, force + rng.normal(0.0, noise_N, time.size), hs, to


def test_the_edges_of_a_noisy_stance_are_not_moved_by_its_noise() -> None:
    """At 500 Hz with noise of 1.5 % of the peak, a level of 2 % of the peak let the 10 ms running median
    of the swing's noise cross it before some heel strikes (25 ms early) and after some toe-offs;
    at 3 sigma of the swing noise every edge of 20 draws is within a sample and a half."""
    step = 1.0 / 500.0
    for seed in range(20):
        time, force, hs, to = impact_stance(seed)
        (stance,) = detect(time, force)
        assert -1.5 * step <= stance.heel_strike_s - hs <= step, seed
        assert abs(stance.toe_off_s - to) <= 1.5 * step, seed


def test_the_dip_after_a_heel_strike_transient_is_not_the_swing() -> None:
    """The model's walking heel strike as a 1 kHz plate records it with 1.5 % noise: the foot's
    impact (75 N within 4 ms), then a dip at 18 N, below 3 sigma of the swing noise, for 20 ms
    before the loading rises. Judged quiet over 20 ms, the dip was the swing in 2 of 30 synthetic
    walks and the heel strike came 34 ms late (36 ms here); over 40 ms every heel strike of 20
    draws is within 3 samples (40 draws: -0.04 to +2.7 ms, the noise on the transient's rise)."""
    step = 1.0 / 1000.0
    for seed in range(20):
        rng = np.random.default_rng(seed)
        time = np.arange(0.0, 1.6, step)
        hs = 0.4 + rng.uniform(0.0, step)
        u = time - hs
        force = np.interp(u, [0.0, 0.004, 0.015, 0.035, 0.12, 0.6, 0.7 - 1e-4, 0.7],
                          [0.0, 75.0, 18.0, 18.0, 700.0, 700.0, 40.0, 0.0], 0.0, 0.0)
        (stance,) = detect(time, force + rng.normal(0.0, 10.5, time.size))
        assert -1.5 * step <= stance.heel_strike_s - hs <= 3.0 * step, seed


def test_a_toe_off_is_not_held_back_by_the_noise_after_it() -> None:
    """A walk of the coverage check (runners/benchmark_coverage.py, walk 26: 500 Hz, 1.5 % noise, a +4 N
    offset, the other foot off its plate before toe-off), zeroed as identify reads it: waiting for
    40 ms of quiet running median after the toe-off at its 2-sigma level put the toe-off 31 ms late;
    20 ms (stances.TOE_OFF_QUIET_S) finds it within 2 ms."""
    import math
    from footsim.fitting import synthetic
    from footsim.model import params
    from footsim.recordings import conditioning
    rng = np.random.default_rng(1026)
    mass, m_p = rng.normal(56.0, 0.56), rng.normal(2.0, 0.2)
    truth = dict(params.load(None), dt=2e-4, T=0.75, theta1_start=math.radians(24.0),
                 theta1_end=math.radians(-18.0), m_p=m_p, M_max=mass - m_p)
    rec, strikes = synthetic.two_plate_recording(truth, "walk", 500.0, 1, 0.015, 0.01, 4.0, 1026, contra_off_s=0.08,
                                                 share_stretch=float(rng.uniform(-0.03, 0.03)))
    rec = conditioning.condition(rec, conditioning.RecordingOptions().checked())
    (stance,) = [s for s in detect(rec.time, rec.force) if not s.fragment]
    assert abs(stance.toe_off_s - strikes[0] - 0.75) < 0.002, stance


def test_the_swing_noise_is_measured_below_the_contact_threshold() -> None:
    time, force, _, _ = impact_stance(3)
    assert swing_noise(force, contact_threshold(force)) == pytest.approx(13.5, rel=0.15)
    assert onset_level(900.0, 13.5) == pytest.approx(40.5) and onset_level(900.0, 1.0) == pytest.approx(18.0)
