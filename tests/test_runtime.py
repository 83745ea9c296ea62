"""The runtime stands on generated/ alone: simulating and identifying import neither SymPy, CasADi
nor derive/ (checked in one fresh interpreter; this test process has imported them for others). The
body mass is given exactly: fitting it is not the subject."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TOOLS = ("sympy", "casadi", "derive")

SCRIPT = """
import json, pkgutil, sys
from pathlib import Path
import footsim
from footsim.model import params
from footsim.fitting.synthetic import synthetic_recording

walk = footsim.simulate("walk")
values = params.load()
truth = dict(values, zeta=0.6 * values["zeta"])
rec, _ = synthetic_recording(truth, samples=300, noise=0.01, seed=1, contra=True)
Path("rec.csv").write_text("time,force_R,force_L\\n" + "".join(
    f"{t:.6f},{f:.4f},{c:.4f}\\n" for t, f, c in zip(rec.time, rec.force, rec.contra)))
report = footsim.identify("rec.csv", fit="zeta", mass=(values["M_max"] + values["m_p"], 0.0), intervals="wald")
for module in pkgutil.iter_modules(footsim.__path__):
    __import__(f"footsim.{module.name}")
print(json.dumps({"peak_N": walk.summary["peak_contact_force_N"], "zeta": report.values["zeta"],
                  "truth": truth["zeta"], "tools": sorted(m for m in sys.modules if m.split(".")[0] in %r)}))
""" % (TOOLS,)


def test_simulation_and_identification_import_no_derivation_tools(tmp_path):
    res = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout.strip().splitlines()[-1])
    assert out["tools"] == []
    assert out["peak_N"] > 500 and abs(out["zeta"] / out["truth"] - 1) < 0.2
