"""Code generation: generated/ is reproducible byte for byte whatever the hash seed, a stale
generated/ is refused with a message that says what to run, and a library is used only for the C
it was compiled from."""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from derive import parameters
from footsim.model import artifacts
from footsim.model.library import Library, StaleBuildError

ROOT = artifacts.ROOT
FILES = ("footsim_model.c", "footsim_model.h", "footsim_lanes.c", "footsim_lanes.h", "manifest.json")


def derive_into(out: Path, seed: str | None) -> subprocess.Popen:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONHASHSEED"}
    if seed is not None:
        env["PYTHONHASHSEED"] = seed
    return subprocess.Popen([sys.executable, "-m", "derive", "--out", str(out), "--force", "--no-compile"],
                            cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def test_derive_reproduces_generated_byte_for_byte(tmp_path):
    """A derivation in a fresh interpreter with a random hash seed (PYTHONHASHSEED unset, whereas
    the Makefile pins it to 0, with which the committed generated/ was written) writes exactly the
    committed generated/: the SymPy -> CasADi -> C path depends neither on set or dict order nor on
    anything but derive/."""
    assert artifacts.stale_reason() is None, "generated/ is stale: run `make derive` before this test"
    out = tmp_path / "generated"
    stdout, stderr = (proc := derive_into(out, None)).communicate(timeout=300)
    assert proc.returncode == 0, stderr
    assert "derive: wrote" in stdout
    for name in FILES:
        assert (out / name).read_bytes() == (artifacts.GENERATED_DIR / name).read_bytes(), \
            f"{name} differs from generated/{name} (a random PYTHONHASHSEED)"
    assert sorted(p.name for p in out.iterdir()) == sorted(FILES)


def copy_generated(tmp_path: Path) -> Path:
    gen = tmp_path / "generated"
    shutil.copytree(artifacts.GENERATED_DIR, gen)
    return gen


def test_the_current_build_loads(tmp_path):
    gen = copy_generated(tmp_path)
    lib = Library(generated=gen, build=artifacts.BUILD_DIR)
    assert lib.manifest.parameters == parameters.NAMES
    assert lib.path == artifacts.library_path()


def test_a_stale_manifest_is_refused(tmp_path):
    gen = copy_generated(tmp_path)
    data = json.loads((gen / "manifest.json").read_text())
    data["derive_sources_sha256"] = "0" * 64
    (gen / "manifest.json").write_text(json.dumps(data, indent=2) + "\n")
    with pytest.raises(StaleBuildError, match="derive/ changed.*run `make derive`"):
        Library(generated=gen, build=artifacts.BUILD_DIR)


def test_other_tool_versions_are_refused(tmp_path):
    gen = copy_generated(tmp_path)
    data = json.loads((gen / "manifest.json").read_text())
    data["versions"]["sympy"] = "0.0.1"
    (gen / "manifest.json").write_text(json.dumps(data, indent=2) + "\n")
    with pytest.raises(StaleBuildError, match="sympy .* installed, generated/ was written with 0.0.1.*make derive"):
        Library(generated=gen, build=artifacts.BUILD_DIR)


def test_a_missing_manifest_is_refused(tmp_path):
    gen = copy_generated(tmp_path)
    (gen / "manifest.json").unlink()
    with pytest.raises(StaleBuildError, match=r"manifest\.json is missing\).*run `make derive`"):
        Library(generated=gen, build=artifacts.BUILD_DIR)


def test_a_library_is_named_after_its_sources(tmp_path):
    """Edited C (or a library compiled from other sources): the library's name carries the hash of
    the C, the header, the driver and the flags, so the unedited sources' library is never loaded
    for it (a missing library is compiled, footsim.model.artifacts.compile_library)."""
    gen = copy_generated(tmp_path)
    assert artifacts.library_path(gen) == artifacts.library_path()
    with (gen / "footsim_model.c").open("a") as fh:
        fh.write("\n/* edited */\n")
    assert artifacts.library_path(gen) != artifacts.library_path()


def test_derivation_hash_covers_the_derive_sources(tmp_path):
    src = tmp_path / "derive"
    shutil.copytree(artifacts.DERIVE_DIR, src, ignore=shutil.ignore_patterns("__pycache__"))
    assert artifacts.sources_hash(src) == artifacts.sources_hash()
    with (src / "contact.py").open("a") as fh:
        fh.write("\n# a comment changes the derivation hash too\n")
    assert artifacts.sources_hash(src) != artifacts.sources_hash()
    assert artifacts.stale_reason(artifacts.GENERATED_DIR, src) is not None


def test_manifest_describes_the_library(lib):
    """The parameter order is derive.parameters'; the sensitivity parameters are the differentiable
    ones; every function of the manifest is in the header with the manifest's sizes, and in the
    library (its batch entry evaluates with those sizes)."""
    data = artifacts.manifest()
    assert [q["name"] for q in data["parameters"]] == list(parameters.NAMES)
    assert data["sensitivity_parameters"] == [q.name for q in parameters.PARAMETERS if q.differentiable]
    header = (artifacts.GENERATED_DIR / "footsim_model.h").read_text()
    for name, sig in data["functions"].items():
        for label, rows, cols in sig["inputs"] + sig["outputs"]:
            assert f"#define {name.upper()}_NNZ_{label.upper()} {rows * cols}\n" in header
        outs = lib.evaluate(name.removeprefix("footsim_"), *[np.zeros(r * c) for _, r, c in sig["inputs"]])
        assert [o.shape for o in outs] == [(1, r * c) for _, r, c in sig["outputs"]]
