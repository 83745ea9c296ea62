"""runners/design.py: the design space, the goals, the search, its files (re-simulated through
simulate.py's CLI) and bad input (one line, exit status 2, nothing written).

The commands run in this process as their scripts run them (conftest's ``command``), but for a bad
preset file, whose one line on stderr is a real process's."""
from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from footsim.errors import InputError
from footsim.model import params, preset_file, simulation
from footsim.model.sole import check_sole
from footsim.studies import design, design_goals, design_space

ROOT = Path(__file__).resolve().parent.parent
DESIGN = ROOT / "runners" / "design.py"


def run(script: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(script), *args], capture_output=True, text=True, cwd=ROOT)


@pytest.fixture(scope="module")
def designed(tmp_path_factory, command) -> tuple[Path, subprocess.CompletedProcess]:
    out = tmp_path_factory.mktemp("design") / "out"
    return out, command("design", "--maxiter", "3", "--popsize", "4", "--out", out, cwd=ROOT)


def test_sole_stays_tangent_with_ankle_height_and_spans(preset):
    space = design_space.default_space(preset)
    lo, hi = np.array([v.z_bounds() for v in space.variables]).T
    rng = np.random.default_rng(3)
    for z in lo + (hi - lo) * rng.random((20, len(lo))):
        v = space.values(z)
        assert check_sole(v) == []
        assert design_space.ankle_height(v) == pytest.approx(design_space.ankle_height(preset), abs=1e-15)
        assert all(v[n] == preset[n] for n in v if "_phi_" in n)
        assert {n: v[n] for n in space.names} == pytest.approx(dict(zip(space.names, (var.value(x) for var, x in
                                                                                       zip(space.variables, z)))))


def test_sole_length_of_the_preset(preset):
    heel, toe = design_space.sole_ends(preset)
    assert design_space.sole_length(preset) == pytest.approx(0.2388, abs=1e-4) == toe[0] - heel[0]


def test_start_is_the_preset(preset):
    space = design_space.default_space(preset)
    v = space.values(space.start())
    assert {n: v[n] for n in space.names} == pytest.approx({n: preset[n] for n in space.names}, rel=1e-14)


@pytest.mark.parametrize("items, fragment", [
    (["foo"], "unknown parameter"),
    (["M_max"], "not a design variable"),
    (["arc1_cx"], "tangent joining"),
    (["arc2_phi_a"], "spans"),
    (["dt"], "not a design variable"),
    (["E=2e7:1e6"], "LO must be below HI"),
    (["E=1e6:1e6"], "LO must be below HI"),
    (["E=1e6"], "NAME=LO:HI"),
    (["E=a:b"], "numbers"),
    (["E=-1:1e6"], "log space"),
    (["arc2_R=-0.1:0.3"], "positive"),
    (["nu=0.2:0.6"], "nu"),
    (["E", "E"], "twice"),
])
def test_vary_refuses(preset, items, fragment):
    with pytest.raises(InputError, match=fragment):
        design_space.parse_vary(items, preset)


def test_vary_bounds_replace_the_physical_ones(preset):
    space = design_space.parse_vary(["E=1e6:2e7", "arc2_R"], preset)
    assert [(v.name, v.lower, v.upper, v.log) for v in space.variables] == [
        ("E", 1e6, 2e7, True), ("arc2_R", *design_space.BOUNDS["arc2_R"], False)]


def test_objective_parsing():
    assert design_goals.parse_objective("walk") == {"walk": 1.0}
    assert design_goals.parse_objective("walk=0.5, run=0.5") == {"walk": 0.5, "run": 0.5}
    for bad in ("jog", "walk=x", "walk=-1", "walk=0", "walk,walk", "walk=inf", ""):
        with pytest.raises(InputError, match="objective") as exc:
            design_goals.parse_objective(bad)
        assert exc.value.render({}).startswith("--objective")


def test_constraints_default_and_overrides():
    labels = lambda cs: {c.label: (c.lower, c.upper) for c in cs}  # noqa: E731
    default = labels(design_goals.parse_constraints([], {"walk": 1.0}, 0.24))
    assert default == {"walk.theta2": (-7.0, 10.0), "walk.body": (None, 10.0), "walk.foot": (None, 5.0),
                       **{f"{c}.on_sole": (None, 0.5) for c in design_goals.CASES},
                       **{f"{c}.eq6": (None, 1e-6) for c in design_goals.CASES}, "sole_length": (-10.0, 10.0),
                       "impact.peak": (None, 0.0), "run.peak": (None, 0.0)}
    both = labels(design_goals.parse_constraints(["theta2=-5:8", "run.foot=:6", "body=off", "impact.foot=1:"],
                                                 {"walk": 0.5, "run": 0.5}, 0.24))
    assert both["walk.theta2"] == both["run.theta2"] == (-5.0, 8.0)
    assert both["walk.foot"] == (None, 5.0) and both["run.foot"] == (None, 6.0) and both["impact.foot"] == (1.0, None)
    assert "walk.body" not in both and "run.body" not in both and "impact.theta2" not in both
    assert both["impact.peak"] == (None, 0.0) and "walk.peak" not in both and "run.peak" not in both
    everything = labels(design_goals.parse_constraints([], {"walk": 1.0, "impact": 1.0, "run": 1.0}, 0.24))
    assert not any(label.endswith(".peak") for label in everything)


@pytest.mark.parametrize("item, fragment", [
    ("theta2", "NAME=LO:HI"), ("theta2=-7", "LO:HI"), ("theta2=10:-7", "below"), ("theta2=:", "LO, HI"),
    ("theta2=a:b", "numbers"), ("speed=1:2", "unknown constraint"), ("jog.body=:10", "not a case"),
    ("walk.sole_length=-5:5", "the sole's"), ("on_sole=1:2", "on or off"), (".body=:1", "CASE.NAME"),
    ("body=:inf", "finite"),
])
def test_constraint_refuses(item, fragment):
    with pytest.raises(InputError, match=fragment):
        design_goals.parse_constraints([item], {"walk": 1.0}, 0.24)


def test_problem_matches_simulate(preset):
    """The search's objective and margins (batch runner) are simulate()'s."""
    space = design_space.default_space(preset)
    objective = {"walk": 0.5, "run": 0.5}
    constraints = design_goals.parse_constraints([], objective, design_space.sole_length(preset))
    problem = design.DesignProblem(space, objective, constraints)
    z = space.start() + 0.05 * np.sign(np.arange(len(space.names)) % 2 - 0.5) * (space.start() != 0)
    (f, g), = problem.evaluate(np.atleast_2d(z))
    v = space.values(z)
    s = {c: simulation.simulate(c, v).summary for c in simulation.CASES}
    assert f == pytest.approx(0.5 * s["walk"]["peak_contact_force_N"] + 0.5 * s["run"]["peak_contact_force_N"],
                              rel=1e-12)
    assert g == pytest.approx(problem.margins_of(v, s), rel=1e-9, abs=1e-9)
    assert problem.stances == 3 and problem.batch_calls == 3
    problem.evaluate(np.atleast_2d(z))
    assert problem.stances == 3   # the same rows again: not simulated twice


def test_search_does_not_lose_the_preset(preset):
    space = design_space.default_space(preset)
    objective = {"walk": 1.0}
    problem = design.DesignProblem(space, objective, design_goals.parse_constraints([], objective,
                                                                             design_space.sole_length(preset)))
    outcome = design.optimise(problem, maxiter=2, popsize=3)
    (f0, g0), = problem.evaluate(np.atleast_2d(space.start()))
    assert np.all(g0 <= 0) and outcome.feasible and outcome.objective_N <= f0
    assert outcome.iterations == 2 and outcome.stances > 0


WALK_ONLY_DESIGN = {"arc1_R": 0.0727, "arc2_R": 0.225, "arc3_R": 0.0549, "arc2_cx": 0.0302, "E": 25.2e6,
                    "K_T": 1.506e6, "K_theta": 300.0}
"""The walk-only optimum the default design found before the other cases were constrained
(docs/design.md): walk 555 N, impact 962 N (the preset's 628 N)."""


def test_a_design_that_raises_another_case_is_infeasible_by_default(preset):
    """The default objective (the walk) may not buy its peak with the impact case's or the run's."""
    space = design_space.default_space(preset)
    objective = {"walk": 1.0}
    problem = design.DesignProblem(space, objective, design_goals.parse_constraints(
        [], objective, design_space.sole_length(preset)))
    z = np.array([v.z(WALK_ONLY_DESIGN[v.name]) for v in space.variables])
    (f, g), = problem.evaluate(np.atleast_2d(z))
    s = {c: simulation.simulate(c, space.values(z)).summary for c in ("walk", "impact")}
    assert f == s["walk"]["peak_contact_force_N"] < problem.reference["walk"]["peak_contact_force_N"] - 50
    assert s["impact"]["peak_contact_force_N"] > problem.reference["impact"]["peak_contact_force_N"] + 100
    assert np.any(g > 0)
    impact = next(c for c in problem.constraints if c.label == "impact.peak")
    assert not impact.satisfied(space.values(z), s, problem.reference)
    assert impact.satisfied(preset, problem.reference, problem.reference)


def test_theta2_above_its_range_is_reported_infeasible(tmp_path):
    """The preset's walk turns the ankle from -0.1 to 4.1 deg: with theta2=-7:2 (and K_theta held
    near the preset's, which keeps that maximum) no design meets the range, on its HIGH side."""
    from footsim.cli import design as command
    out = tmp_path / "out"
    status = command.main(["--vary", "K_theta=735:740", "--constraint", "theta2=-7:2", "--maxiter", "1",
                           "--popsize", "2", "--out", str(out)])
    report = json.loads((out / "design.json").read_text())
    theta2 = next(c for c in report["constraints"] if (c["case"], c["name"]) == ("walk", "theta2"))
    low, high = theta2["after"]["value"]
    assert low > -7 and high > 2            # within on the low side, beyond on the high side
    assert status == 1 and report["feasible"] is False and theta2["after"]["satisfied"] is False
    assert "walk.theta2" in report["active_constraints"]


def test_preset_file_round_trip(tmp_path):
    values = params.load(overrides=["law=flores", "v_impact=0.3", "E_ground=1e9"])
    path = tmp_path / "p.toml"
    path.write_text(preset_file.dumps(values, ["a test"]))
    assert params.load(path) == values
    assert path.read_text().startswith("# a test\n\n[masses]")


def test_files_and_resimulation_through_the_cli(designed, tmp_path, command):
    out, res = designed
    assert res.returncode == 0, res.stderr
    assert "walk peak contact force" in res.stdout
    report = json.loads((out / "design.json").read_text())
    sim = tmp_path / "sim"
    again = command("simulate", "--case", "all", "--params", out / "design.toml", "--out", sim, cwd=ROOT)
    assert again.returncode == 0, again.stderr
    assert json.loads((sim / "summary.json").read_text()) == report["after"]
    assert report["before"] == {c: simulation.simulate(c, params.load()).summary for c in simulation.CASES}
    for name in ("design_sole.png", "design_force.png"):
        assert (out / name).stat().st_size > 1000


def test_report_is_consistent(designed):
    out, _ = designed
    report = json.loads((out / "design.json").read_text())
    after = params.load(out / "design.toml")
    assert report["objective"]["after"] == report["after"]["walk"]["peak_contact_force_N"]
    assert report["objective"]["after"] <= report["objective"]["before"]
    assert set(report["variables"]) == set(design_space.DEFAULT)
    for name, v in report["variables"].items():
        assert v["after"] == after[name] and v["before"] == params.load()[name]
        assert v["lower"] <= v["after"] <= v["upper"]
    for c in report["constraints"]:
        assert {"case", "name", "unit", "before", "after"} <= set(c) and {"value", "satisfied"} <= set(c["after"])
    assert report["feasible"] == all(c["after"]["satisfied"] for c in report["constraints"]) is True
    walk_theta2 = next(c for c in report["constraints"] if (c["case"], c["name"]) == ("walk", "theta2"))
    assert walk_theta2["after"]["value"] == [report["after"]["walk"]["theta2_min_deg"],
                                             report["after"]["walk"]["theta2_max_deg"]]
    sole = next(c for c in report["constraints"] if c["name"] == "sole_length")
    assert sole["after"]["value"] == pytest.approx(1e3 * (design_space.sole_length(after)
                                                          - design_space.sole_length(params.load())))
    assert report["iterations"] == 3 and report["evaluations"]["stances"] > 0
    assert set(report["active_constraints"]) == {
        f"{c['case']}.{c['name']}" if c["case"] else c["name"] for c in report["constraints"][:-1] if c["after"]["active"]}


def test_default_design_keeps_the_other_cases_at_or_below_the_preset(designed):
    out, _ = designed
    report = json.loads((out / "design.json").read_text())
    assert report["objective"]["after"] < report["objective"]["before"]
    for case in ("impact", "run"):
        assert report["after"][case]["peak_contact_force_N"] <= report["before"][case]["peak_contact_force_N"]
        peak = next(c for c in report["constraints"] if (c["case"], c["name"]) == (case, "peak"))
        assert peak["upper"] == 0.0 and peak["after"]["satisfied"] and peak["before"]["value"] == 0.0
    assert report["search_wall_time_s"] > 0 and math.isfinite(report["search_wall_time_s"])


def test_infeasible_constraints_write_the_least_violating_design(tmp_path, command):
    out = tmp_path / "out"
    res = command("design", "--maxiter", "1", "--popsize", "2", "--constraint", "body=:0.1", "--out", out, cwd=ROOT)
    assert res.returncode == 1 and "no design met every constraint" in res.stderr
    report = json.loads((out / "design.json").read_text())
    assert report["feasible"] is False


def test_other_objective_and_variables(tmp_path, command):
    out = tmp_path / "out"
    res = command("design", "--maxiter", "1", "--popsize", "3", "--objective", "walk=0.5,run=0.5",
                  "--vary", "zeta", "--vary", "K_T=1e5:1e6", "--constraint", "run.foot=:8", "--out", out, cwd=ROOT)
    assert res.returncode == 0, res.stderr
    report = json.loads((out / "design.json").read_text())
    assert set(report["variables"]) == {"zeta", "K_T"} and report["variables"]["K_T"]["upper"] == 1e6
    assert report["objective"]["after"] == pytest.approx(
        0.5 * report["after"]["walk"]["peak_contact_force_N"] + 0.5 * report["after"]["run"]["peak_contact_force_N"],
        rel=1e-15)
    assert any((c["case"], c["name"], c["upper"]) == ("run", "foot", 8.0) for c in report["constraints"])
    assert params.load(out / "design.toml")["arc2_R"] == params.load()["arc2_R"]


@pytest.mark.parametrize("args, fragment", [
    (["--vary", "foo"], "unknown parameter"),
    (["--vary", "M_max"], "not a design variable"),
    (["--vary", "K_T=2e6:1e5"], "LO must be below HI"),
    (["--vary", "E=1e6"], "NAME=LO:HI"),
    (["--constraint", "theta2=-7"], "LO:HI"),
    (["--constraint", "theta2"], "NAME=LO:HI"),
    (["--constraint", "jog.body=:5"], "not a case"),
    (["--objective", "jog"], "not a case"),
    (["--maxiter", "0"], "at least 1"),
    (["--maxiter", "x"], "invalid int"),
    (["--set", "K_T=-1"], "K_T"),
    (["--set", "arc2_phi_a=-1.0"], "sole"),
])
def test_bad_input_is_one_line_status_2_nothing_written(tmp_path, command, args, fragment):
    out = tmp_path / "out"
    res = command("design", *args, "--out", out, cwd=ROOT)
    lines = res.stderr.strip().splitlines()
    assert res.returncode == 2 and len(lines) == 1 and fragment in lines[0], res.stderr
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_bad_preset_file(tmp_path):
    """runners/design.py in a fresh interpreter: its whole stderr is the one line."""
    bad = tmp_path / "bad.toml"
    bad.write_text(preset_file.dumps(dict(params.load(), arc3_R=0.05), ["toe arc radius changed: a gap"]))
    out = tmp_path / "out"
    res = run(DESIGN, "--params", str(bad), "--out", str(out))
    assert res.returncode == 2 and len(res.stderr.strip().splitlines()) == 1 and "do not meet" in res.stderr
    assert str(bad) in res.stderr and not out.exists()
