"""The documentation builds with warnings as errors (as `make docs`), and its gallery runs: every
example's page and figure exist. The build runs on a copy of docs/ in a temporary folder, with
the gallery's small sample counts (FOOTSIM_GALLERY_QUICK)."""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
PAGES = ("index", "model", "commands", "identification", "design", "embedding", "api")


def test_docs_build_without_warnings_and_the_gallery_runs(tmp_path):
    source = tmp_path / "docs"
    shutil.copytree(DOCS, source, ignore=shutil.ignore_patterns("gallery", "sg_execution_times.rst", "_build"))
    html = tmp_path / "html"
    env = {**os.environ, "FOOTSIM_GALLERY_QUICK": "1", "MPLBACKEND": "agg"}
    done = subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html",
                           str(source), str(html)], capture_output=True, text=True, env=env, cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-4000:]
    for page in PAGES:
        assert (html / f"{page}.html").is_file(), page
    examples = sorted(p.stem for p in (DOCS / "examples").glob("plot_*.py"))
    assert len(examples) >= 6, examples
    for name in examples:
        assert (html / "gallery" / f"{name}.html").is_file(), name
        assert list((html / "_images").glob(f"sphx_glr_{name}_*.png")), f"{name}: no figure"
    api = (html / "api.html").read_text()
    for name in ("footsim.simulate", "footsim.identify", "footsim.load_params",
                 "footsim.model.simulation.Result", "footsim.model.prescribed.Inputs"):
        assert f'id="{name}"' in api, name
