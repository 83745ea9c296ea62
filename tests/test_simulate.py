"""The simulate runner: the paper's table, its output files, and bad input (exit status 2)."""
from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest

from footsim.model import params, simulation
from footsim.model.paper import TARGETS

ROOT = Path(__file__).resolve().parent.parent
SIMULATE = ROOT / "runners" / "simulate.py"
NOT_MET = "walk theta2 min"
"""The paper's number the default preset misses (README: plantar flexion needs a soft ankle)."""
PRESET_SUMMARIES = {
    "walk": {"peak_contact_force_N": 620.966887, "theta2_min_deg": -0.095813, "theta2_max_deg": 4.059115,
             "body_displacement_peak_mm": 5.147797, "foot_displacement_peak_mm": 3.428725},
    "impact": {"peak_contact_force_N": 628.306163, "theta2_min_deg": -0.526535, "theta2_max_deg": 4.073158,
               "body_displacement_peak_mm": 5.260881, "foot_displacement_peak_mm": 3.454899},
    "run": {"peak_contact_force_N": 1211.603566, "theta2_min_deg": -0.49052, "theta2_max_deg": 4.866024,
            "body_displacement_peak_mm": 9.554311, "foot_displacement_peak_mm": 5.367006},
}
"""The preset's summaries as calibrated (runners/calibrate.py), to 1e-6: a regression check."""


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(SIMULATE), *args], capture_output=True, text=True, cwd=ROOT)


@pytest.fixture(scope="module")
def summaries() -> dict[str, dict[str, float]]:
    values = params.load()
    return {c: simulation.simulate(c, values).summary for c in simulation.CASES}


@pytest.mark.parametrize("case", simulation.CASES)
def test_preset_regression(summaries, case):
    """A regression check of the preset, not a validation: the preset was calibrated to the paper's
    table, and these are the numbers it gave then (any change of the model or the preset moves
    them by far more than 1e-6; the physics is checked against the NumPy reference elsewhere)."""
    for key, value in PRESET_SUMMARIES[case].items():
        assert summaries[case][key] == pytest.approx(value, rel=1e-6, abs=1e-6), key


@pytest.mark.parametrize("target", [t for t in TARGETS if t.label != NOT_MET], ids=lambda t: t.label)
def test_preset_regression_within_the_papers_bands(summaries, target):
    """The calibrated preset's numbers within the paper's bands (a regression check of the
    calibration, see test_preset_regression)."""
    assert abs(target.ours(summaries) - target.paper) <= target.tolerance


@pytest.mark.xfail(strict=True, reason="the default preset's theta2 minimum is -0.10 deg, not -1.5 deg: plantar "
                   "flexion needs the contact well behind the ankle under load, and the rolling from there costs "
                   "more body displacement than the paper's 5 mm (README); footsim/presets/paper_all.toml meets it")
def test_preset_meets_the_papers_theta2_minimum(summaries):
    target = next(t for t in TARGETS if t.label == NOT_MET)
    assert abs(target.ours(summaries) - target.paper) <= target.tolerance


@pytest.mark.parametrize("target", TARGETS, ids=lambda t: t.label)
def test_the_paper_all_preset_meets_all_seven_numbers(target):
    values = params.load(params.PRESET.with_name("paper_all.toml"))
    ours = {c: simulation.simulate(c, values).summary for c in simulation.CASES}
    assert abs(target.ours(ours) - target.paper) <= target.tolerance


def test_impact_case_is_not_below_walk(summaries):
    assert summaries["impact"]["impact_factor_pct"] >= summaries["walk"]["impact_factor_pct"]


def test_output_files(tmp_path):
    out = tmp_path / "out"
    res = run("--case", "all", "--out", str(out))
    assert res.returncode == 0, res.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary) == set(simulation.CASES)
    for case in simulation.CASES:
        assert {"peak_contact_force_N", "impact_factor_pct", "theta2_min_deg", "theta2_max_deg",
                "body_displacement_peak_mm", "foot_displacement_peak_mm"} <= set(summary[case])
        with (out / f"{case}.csv").open() as fh:
            header = next(csv.reader(fh))
        assert header[:10] == ["time_s", "q1_m", "q2_m", "q3_m", "theta1_deg", "theta2_deg",
                               "contact_force_N", "contact_x_m", "active", "effective_mass_kg"]
    for fig in ("fig3a_contact_force", "fig3b_theta2", "fig4a_body_displacement",
                "fig4b_foot_displacement", "fig5_impact_contact_force", "fig6_run_contact_force"):
        assert (out / f"{fig}.png").stat().st_size > 1000
    assert "walk impact factor" in res.stdout


@pytest.mark.parametrize("args, names", [
    (["--set", "m_p=0"], "m_p"),
    (["--set", "K_T=-5"], "K_T"),
    (["--set", "nu=0.5"], "nu"),
    (["--set", "nu=-1"], "nu"),
    (["--set", "arc2_phi_b=-1.3", "--set", "arc3_phi_a=-1.3"], "do not meet"),
    (["--set", "arc2_phi_a=-1.0"], "arc2"),
    (["--set", "law=springy"], "law"),
    (["--set", "E=abc"], "E"),
    (["--set", "dt=0.005"], "diverged"),
    (["--set", "dt=1e-12"], "--set dt: T / dt = 0.75 s / 1e-12 s asks for 7.5e+11 RK4 steps, at most"),
    (["--set", "T=1e7"], "--set T: T / dt = 1e+07 s / 0.0001 s asks for 1e+11 RK4 steps, at most"),
    (["--set", "arc2_R=0.001"], "--set arc2_R: sole: arcs 1 and 2 do not meet"),
])
def test_bad_input_is_one_line_and_status_2(tmp_path, args, names):
    out = tmp_path / "out"
    res = run(*args, "--out", str(out))
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and names in lines[0] and "Traceback" not in res.stderr
    assert not out.exists()


def test_an_absurd_result_is_a_warning(tmp_path):
    """M_max = 1e30 kg: the run completes, and the displacements outside their plausible ranges are
    named on stderr."""
    res = run("--case", "walk", "--set", "M_max=1e30", "--out", str(tmp_path / "out"))
    assert res.returncode == 0
    assert "warning: case walk: body_displacement_peak_mm" in res.stderr and "plausible" in res.stderr


def test_divergence_names_the_time(tmp_path):
    res = run("--set", "dt=0.005")
    assert "t = " in res.stderr and "step" in res.stderr


@pytest.mark.parametrize("text, fragment", [
    ("m_p = [1\n", "not a valid TOML"),
    ("m_p = 'heavy'\n", "m_p"),
    ("[masses]\nm_p = 2.0\n", "missing"),
])
def test_malformed_preset(tmp_path, text, fragment):
    bad = tmp_path / "bad.toml"
    bad.write_text(text)
    res = run("--params", str(bad))
    assert res.returncode == 2 and fragment in res.stderr and str(bad) in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1


def test_ctrl_c_is_one_line_status_130_and_no_partial_output(tmp_path, capsys):
    """cli.run turns Ctrl-C into one line and exit status 130, and removes the folder the run made."""
    from footsim import cli
    out = tmp_path / "out"

    def interrupted() -> int:
        out.mkdir()
        (out / "half.csv").write_text("time_s\n")
        raise KeyboardInterrupt

    with pytest.raises(SystemExit) as exit_:
        cli.run(interrupted, out)
    assert exit_.value.code == 130 and not out.exists()
    assert capsys.readouterr().err.strip() == "interrupted"
