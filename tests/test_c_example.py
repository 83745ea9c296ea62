"""examples/c/walk.c: compiled with gcc against the footsim library, it runs the walk from C and
prints the peak contact force of Python's simulate("walk")."""
from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

from footsim.model import artifacts, params, simulation

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "c"


def test_walk_c_prints_pythons_peak(tmp_path):
    stance, program = tmp_path / "walk_stance.txt", tmp_path / "walk"
    subprocess.run([sys.executable, str(EXAMPLE / "write_stance.py"), str(stance)], check=True, cwd=ROOT)
    lib = artifacts.compile_library()
    subprocess.run(["gcc", "-O2", "-std=c99", "-Wall", "-Wextra", "-Werror", f"-I{artifacts.GENERATED_DIR}",
                    str(EXAMPLE / "walk.c"), str(lib), f"-Wl,-rpath,{lib.parent}", "-lm", "-o", str(program)],
                   check=True)
    out = subprocess.run([str(program), str(stance)], capture_output=True, text=True, check=True).stdout
    peak = float(re.search(r"peak contact force (\S+) N", out).group(1))
    expected = simulation.simulate("walk", params.load()).summary["peak_contact_force_N"]
    assert abs(peak - expected) <= 1e-9 * expected


def test_walk_c_refuses_a_bad_file(tmp_path):
    program, bad = tmp_path / "walk", tmp_path / "bad.txt"
    lib = artifacts.compile_library()
    subprocess.run(["gcc", "-O2", "-std=c99", f"-I{artifacts.GENERATED_DIR}", str(EXAMPLE / "walk.c"), str(lib),
                    f"-Wl,-rpath,{lib.parent}", "-lm", "-o", str(program)], check=True)
    bad.write_text("footsim-stance 1\nmode 0\nsteps 10\n")
    res = subprocess.run([str(program), str(bad)], capture_output=True, text=True)
    assert res.returncode == 2 and res.stderr.count("\n") == 1 and "dt" in res.stderr
