"""The studio without a browser: a tab's session (changes, bad input, the sole, baselines, uploads),
the summary table and the exports (the preset TOML re-simulates to the same numbers)."""
from __future__ import annotations

import csv
import math
from pathlib import Path

import pytest

import footsim
from footsim.cli import simulate as simulate_cli
from footsim.errors import InputError
from footsim.model import params, simulation
from footsim.model.sole import check_sole
from footsim.recordings.options import RecordingOptions
from footsim.studies.design_space import ankle_height
from footsim.studio import animation, export, plots, summary, uploads
from footsim.studio.session import MAX_BASELINES, Session
from footsim.studio.sole_drawing import dragged, handle_points

ROOT = Path(__file__).resolve().parent.parent
TEMPLATE = ROOT / "footsim" / "data" / "walk_template.csv"


def cli_error(*argv: str) -> str:
    """The one line footsim simulate prints for ARGV (without its ``error: ``)."""
    with pytest.raises(InputError) as info:
        simulate_cli.main(list(argv))
    return str(info.value)


def inputs_table() -> bytes:
    """An inputs table (time_s, weight_share) of the walk template over 0.75 s."""
    with TEMPLATE.open(newline="") as fh:
        rows = [(0.75 * float(r["stance_fraction"]), r["weight_share"]) for r in csv.DictReader(fh)]
    return ("time_s,weight_share\n" + "".join(f"{t!r},{w}\n" for t, w in rows)).encode()


@pytest.fixture(scope="module")
def walk() -> simulation.Result:
    return footsim.simulate("walk")


def test_a_change_resimulates_as_footsim_simulate(walk):
    s = Session()
    assert s.error is None and s.result.summary == walk.summary
    assert s.set("K_T", 4.1e5)
    assert s.result.summary == footsim.simulate("walk", K_T=4.1e5).summary
    assert s.set("law", "flores") and s.values()["law"] == params.CHOICES["law"].index("flores")


@pytest.mark.parametrize("name, value, argv", [
    ("K_T", -1.0, ["--set", "K_T=-1.0"]),
    ("zeta", "lots", ["--set", "zeta=lots"]),
    ("law", "springy", ["--set", "law=springy"]),
])
def test_bad_input_is_the_command_lines_line_and_the_last_result_stays(name, value, argv):
    s = Session()
    s.set("E", 4e6)
    good = s.result
    assert not s.set(name, value)
    assert s.error == cli_error(*argv)
    assert s.result is good and s.good["E"] == 4e6
    assert s.set(name, s.preset[name]) and s.error is None


def test_a_diverging_stance_is_a_message():
    s = Session()
    good = s.result
    assert not s.set("dt", 4e-3)
    assert "diverged" in s.error and s.result is good


def test_a_sole_that_does_not_meet_is_not_simulated():
    s = Session()
    good = s.result
    assert not s.set_sole({"arc1_cx": 0.0}, rejoin=False)
    assert s.sole_problems() == check_sole(s.candidate()) and "do not meet" in s.sole_problems()[0]
    assert s.error.startswith("--set arc1_cx: sole: arcs 1 and 2 do not meet") and s.result is good
    assert s.set_sole({}, rejoin=True) and s.sole_problems() == []


def test_dragging_a_handle_sets_the_variable_and_rejoins_the_sole():
    s = Session()
    v = s.candidate()
    points = handle_points(v)
    i = points["name"].index("arc2_cx")
    change = dragged(v, "arc2_cx", points["x"][i] + 10.0, points["y"][i])
    assert change == {"arc2_cx": pytest.approx(v["arc2_cx"] + 0.010)}
    assert s.set_sole(change)
    after = s.values()
    assert check_sole(after) == [] and ankle_height(after) == pytest.approx(ankle_height(s.preset))
    j = points["name"].index("arc3_R")
    grown = dragged(after, "arc3_R", points["x"][j] * 1.0, points["y"][j] - 5.0)
    assert grown["arc3_R"] != pytest.approx(after["arc3_R"])
    assert s.set_sole(grown) and s.values()["arc3_R"] == pytest.approx(grown["arc3_R"])


def test_the_mid_foot_handle_bends_the_arc_through_it():
    v = params.load(None)
    points = handle_points(v)
    i = points["name"].index("arc2_R")
    x, y = points["x"][i], points["y"][i]
    assert dragged(v, "arc2_R", x, y)["arc2_R"] == pytest.approx(v["arc2_R"])
    flatter, rounder = dragged(v, "arc2_R", x, y - 5.0)["arc2_R"], dragged(v, "arc2_R", x, y + 5.0)["arc2_R"]
    assert flatter > 1.1 * v["arc2_R"] and rounder < 0.9 * v["arc2_R"]    # 5 mm: a tenth of the radius
    assert dragged(v, "arc2_R", x, y - 100.0)["arc2_R"] == 0.5             # beyond the tangent: the flattest


def test_the_animation_rolls_the_sole_and_the_ankle_forward():
    r = footsim.simulate("walk")
    frames = [animation.frame(r, k) for k in (0, animation.FRAMES // 2, animation.FRAMES - 1)]
    ankle = [f["ankle"]["x"][0] for f in frames]
    contact = [f["contact"]["x"][0] for f in frames]
    assert ankle[0] == 0.0 and ankle[0] < ankle[1] < ankle[2] and ankle[2] > 30.0      # [mm]
    assert contact[0] < contact[1] < contact[2]
    for f, k in zip(frames, (0, animation.FRAMES // 2, animation.FRAMES - 1)):       # the sole touches at the contact
        q1 = 1e3 * r.channels["q1_m"][animation.step(r, k)]
        assert min(f["sole"]["y"]) == pytest.approx(-q1, abs=1e-6)


def test_the_plots_ranges_hold_the_design_and_the_baselines():
    walk, impact = footsim.simulate("walk"), footsim.simulate("impact")
    p = plots.Plots()
    p.show(walk)
    time, force = p.ranges[0], p.ranges[1]          # one time range for the four plots, then each plot's
    assert len(p.ranges) == 1 + len(plots.PANELS) and p.layout.ranges == p.ranges   # sent with the data
    assert force[0] < 0.0 < walk.summary["peak_contact_force_N"] < force[1]
    p.show_baselines([impact])
    force = p.ranges[1]
    assert force[1] > impact.summary["peak_contact_force_N"] > walk.summary["peak_contact_force_N"]
    assert p.ranges[0][1] >= walk.time[-1] and p.ranges[0][0] <= 0.0
    assert len(p.layout.baselines) == 1 and p.layout.baselines[0]["contact_force_N"].max() == pytest.approx(
        impact.summary["peak_contact_force_N"], rel=0.05)


def test_baselines_follow_the_case_and_are_limited():
    s = Session()
    s.pin()
    s.set("K_T", 2e5)
    assert s.baselines[0].result.summary["peak_contact_force_N"] != s.result.summary["peak_contact_force_N"]
    s.set_case("run")
    assert s.baselines[0].result.case == "run" and s.baselines[0].values["K_T"] == s.preset["K_T"]
    for _ in range(MAX_BASELINES - 1):
        s.pin()
    with pytest.raises(InputError, match="at most"):
        s.pin()


def test_two_sessions_do_not_share_state():
    a, b = Session(), Session()
    a.set("K_T", 2e5)
    a.pin()
    assert b.overrides == {} and b.baselines == [] and b.values()["K_T"] == b.preset["K_T"]


def test_the_summary_checks_the_papers_bands():
    s = Session()
    checks = {c.label: c for c in summary.checks("walk", [(s.result, None)])}
    band = checks["walk impact factor"]
    assert band.within(band.values[0]) == (abs(band.values[0] - 113.0) <= 2.0)
    assert checks["walk peak contact force"].band is None
    s.set_case("impact")
    labels = [c.label for c in summary.checks("impact", [(s.result, s.walk)])]
    assert labels == ["impact peak contact force", "impact case minus walk"]
    assert summary.checks("file", [(s.result, None)]) == []


def test_the_exported_preset_resimulates_to_the_same_numbers(tmp_path, capsys):
    s = Session()
    s.set("K_T", 3.3e5)
    s.set_sole({"arc2_R": 0.3})
    s.set("zeta", -1.0)                     # bad: the last good design is exported
    path = tmp_path / "design.toml"
    path.write_text(export.preset_toml(s))
    assert params.load(path) == s.good
    assert simulate_cli.main(["--params", str(path), "--case", "walk"]) == 0
    line = next(x for x in capsys.readouterr().out.splitlines() if x.startswith("walk peak contact force"))
    assert float(line.split()[-2]) == round(s.result.summary["peak_contact_force_N"], 1)
    assert footsim.simulate("walk", params=path).summary == s.result.summary


def test_the_stance_csv_and_the_figures():
    s = Session()
    s.pin()
    rows = export.stance_csv(s.result).splitlines()
    assert rows[0].startswith("time_s,q1_m") and len(rows) == len(s.result.time) + 1
    svg = export.figure(s, "svg").decode()    # (PNG: the same figure through matplotlib's Agg)
    assert "<svg" in svg[:400] and "contact force F_C [N]" in svg and "baseline 1" in svg


def test_an_upload_is_simulated_and_removed(tmp_path):
    s = Session()
    upload = uploads.save("../../share.csv", inputs_table())
    assert upload.path.name == "share.csv" and upload.path.parent.name.startswith("footsim-studio-")
    assert s.use_upload(upload) and s.case == "file" and s.result.case == "share"
    assert s.result.summary["peak_contact_force_N"] > 0
    s.close()
    assert not upload.path.parent.exists() and s.upload is None


def test_a_malformed_upload_is_the_command_lines_line(tmp_path):
    s = Session()
    good = s.result
    bad = b"time_s,weight_share\n0,0\n0.1,half\n0.2,1\n"
    upload = uploads.save("bad.csv", bad)
    assert not s.use_upload(upload)
    local = tmp_path / "bad.csv"
    local.write_bytes(bad)
    expected = cli_error("--inputs", str(local)).replace(str(local), str(upload.path))
    assert s.error == expected and s.result is good
    s.close()


def test_uploads_are_limited_in_size_and_kind(monkeypatch):
    with pytest.raises(InputError, match="not a recording"):
        uploads.save("notes.txt", b"x")
    with pytest.raises(InputError, match="empty"):
        uploads.save("walk.mot", b"")
    monkeypatch.setattr(uploads, "LIMIT_BYTES", 10)
    with pytest.raises(InputError, match="larger than the upload limit"):
        uploads.save("walk.csv", b"x" * 11)


def test_recording_options_are_checked_as_simulate_inputs():
    s = Session()
    assert not s.set_options(side="middle")
    with pytest.raises(InputError) as info:
        RecordingOptions(side="middle").checked()
    assert s.error == info.value.render({}) and s.error.startswith("--side")
    assert s.options == RecordingOptions() and math.isfinite(s.result.summary["peak_contact_force_N"])


def test_a_studys_values_are_used_or_pinned():
    s = Session()
    assert s.use({"K_T": 2.5e5, "E": 5e6}) and s.values()["K_T"] == 2.5e5 and s.values()["E"] == 5e6
    design = footsim.load_params(K_theta=600.0)
    b = s.pin_values("design 1", design)
    assert b.values == design and b.result.summary == footsim.simulate("walk", params=design).summary


def test_serve_refuses_a_bad_preset_before_it_listens(tmp_path):
    from footsim.cli import serve
    with pytest.raises(InputError, match="no such parameter file"):
        serve.main(["--params", str(tmp_path / "nope.toml")])


def test_reset_goes_back_to_the_preset(walk):
    s = Session()
    s.set("K_T", 2e5)
    s.set_sole({"arc2_R": 0.3})
    assert s.reset() and s.overrides == {} and s.result.summary == walk.summary


def test_serve_binds_the_loopback_and_warns_for_another_interface(monkeypatch, capsys):
    from footsim.cli import serve
    from footsim.studio import server
    calls = []
    monkeypatch.setattr(server, "serve", lambda *args, **kwargs: calls.append(args))
    assert serve.main([]) == 0 and calls[-1][:2] == (8050, "127.0.0.1")
    assert "no login" not in capsys.readouterr().err
    assert serve.main(["--host", "0.0.0.0", "--port", "8060"]) == 0 and calls[-1][:2] == (8060, "0.0.0.0")
    assert "no login" in capsys.readouterr().err
