"""The Python API (import footsim): the README's example, run as written, and the functions' contracts."""
from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import footsim
from footsim.errors import InputError
from footsim.fitting.from_files import Identification
from footsim.model import params, simulation
from footsim.model.output import write_csv

ROOT = Path(__file__).resolve().parents[1]


def readme_example() -> str:
    """The first Python block of README.md's "Use from Python" section."""
    text = (ROOT / "README.md").read_text()
    section = text.split("\n## Use from Python\n", 1)[1]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


def test_the_readme_example_runs(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    exec(compile(readme_example(), "README.md (Use from Python)", "exec"), namespace)
    assert namespace["walk"].summary == simulation.simulate("walk", params.load()).summary
    (identified,) = [v for v in namespace.values() if isinstance(v, Identification)]
    assert abs(identified.to_dict()["parameters"]["zeta"]["value"] - 0.5) < 0.01   # measured 0.50003
    assert "Result('walk'" in capsys.readouterr().out


def test_simulate_equals_the_runner_functions():
    values = params.load(None, ["zeta=0.3", "law=flores"])
    r = footsim.simulate("impact", zeta=0.3, law="flores")
    ref = simulation.simulate("impact", values)
    assert r.summary == ref.summary and np.array_equal(r["contact_force_N"], ref.channels["contact_force_N"])
    assert np.array_equal(r["time_s"], r.time)
    assert footsim.simulate("impact", values).summary == ref.summary                 # a parameter dict
    assert footsim.load_params(zeta=0.3, law="flores") == values


def test_bad_calls_raise_input_errors(tmp_path):
    with pytest.raises(InputError, match="zeta"):
        footsim.simulate("walk", zeta=-1)
    with pytest.raises(InputError, match="unknown parameter Kt"):
        footsim.simulate("walk", Kt=1e5)
    with pytest.raises(InputError, match="neither a case"):
        footsim.simulate("walking")
    with pytest.raises(InputError, match="only for a force-plate recording"):
        footsim.simulate("walk", stance=2)
    with pytest.raises(KeyError, match="contact_force_N"):
        footsim.simulate("walk")["force"]


def test_import_footsim_is_light():
    code = "import sys, footsim; print(sorted(m for m in sys.modules if m.startswith(('footsim', 'numpy'))))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "['footsim']"


def test_identify_returns_the_identification(tmp_path):
    """Values, 95 % intervals and R^2 as identified.json holds them, to_dict() that file's dict (the
    body mass known exactly, a standard uncertainty of 0 kg: not fitted)."""
    values = footsim.load_params(zeta=0.5)
    write_csv(tmp_path / "soft.csv", footsim.simulate("walk", values))
    ident = footsim.identify(tmp_path / "soft.csv", fit="zeta", mass=(values["M_max"] + values["m_p"], 0.0),
                             out=tmp_path / "out")
    report = json.loads((tmp_path / "out" / "identified.json").read_text())
    assert ident.to_dict() == report
    assert ident.values == {"zeta": report["parameters"]["zeta"]["value"]}
    assert ident.intervals == {"zeta": tuple(report["parameters"]["zeta"]["ci95"])}
    lo, hi = ident.intervals["zeta"]
    assert lo < 0.5 < hi and ident.r2 == report["r_squared"] > 0.99
    assert ident.result.names == ["zeta"] and ident.result.value[0] == ident.values["zeta"]
    assert re.search(r"zeta = 0\.\d+ -, 95 % \[0\.\d+, 0\.\d+\]", repr(ident)), repr(ident)
    ident.to_dict()["parameters"].clear()
    assert ident.to_dict() == report                      # a copy


def test_simulate_a_file(tmp_path):
    table = tmp_path / "mine.csv"
    table.write_text("time_s,weight_share\n2.0,0\n2.1,1\n2.5,1\n2.6,0\n")
    r = footsim.simulate(table)
    assert r.case == "mine" and r.time[-1] == pytest.approx(0.6)
    r = footsim.simulate(ROOT / "footsim" / "data" / "treadmill_vertical_grf.csv", stance=2)
    assert r.case == "treadmill_vertical_grf_stance2" and r.summary["peak_contact_force_N"] > 500
