"""The footsim command (footsim/cli/): the subcommands in --help, their options with units, the
paper's table, one-line errors with exit status 2, and the wheel installed on its own."""
from __future__ import annotations

import importlib.util
import os
import shutil
import site
import subprocess
import sys
from importlib import metadata
from pathlib import Path

import pytest

from footsim.cli import COMMANDS
from footsim.cli import simulate as simulate_command
from footsim.errors import InputError

ROOT = Path(__file__).resolve().parent.parent
RUNTIME = ("footsim", "generated", "pyproject.toml", "README.md", "NOTICE")
"""What the wheel is built from (derive/, runners/ and tests/ stay in the checkout)."""


def footsim(*args: str | Path, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    """``footsim ARGS`` from the checkout (``python -m footsim.cli``, as the installed script runs it)."""
    return subprocess.run([sys.executable, "-m", "footsim.cli", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, timeout=300)


def one_line_error(proc: subprocess.CompletedProcess) -> str:
    """The message of a failed command: exit status 2, nothing on stdout, one line on stderr."""
    assert proc.returncode == 2, proc.stderr
    assert proc.stdout == "" and proc.stderr.count("\n") == 1 and proc.stderr.startswith("error: "), proc.stderr
    return proc.stderr


def test_help_lists_every_subcommand_with_its_line():
    proc = footsim("--help")
    assert proc.returncode == 0 and proc.stderr == ""
    assert proc.stdout.startswith("usage: footsim [-h] [--version] COMMAND ...")
    lines = proc.stdout.splitlines()
    for name, text in COMMANDS.items():
        assert f"    {name:8s}  {text}" in lines
    assert set(COMMANDS) == {"simulate", "identify", "survey", "design", "fmu", "bench", "serve"}


def test_the_top_level_parser_imports_neither_numpy_nor_the_model():
    code = ("import sys\nfrom footsim.cli import main\ntry:\n    main(['--help'])\nexcept SystemExit:\n    pass\n"
            "print(sorted(m for m in sys.modules if m.split('.')[0] in ('numpy', 'scipy', 'matplotlib')"
            " or m.startswith('footsim.model')))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.splitlines()[-1] == "[]"


def test_version():
    proc = footsim("--version")
    assert proc.returncode == 0 and proc.stdout == f"footsim {metadata.version('footsim')}\n"


@pytest.mark.parametrize("command, units", [
    ("simulate", ["[kg]", "SI units", "time [s]", "vertical force [N]"]),
    ("identify", ["[kg]", "SI units", "time [s] and vertical GRF [N]"]),
    ("survey", ["[kg]", "SI units"]),
    ("design", ["SI units"]),
    ("fmu", ["SI units"]),
])
def test_a_subcommands_help_shows_its_options_with_units(command, units):
    proc = footsim(command, "--help")
    assert proc.returncode == 0 and proc.stderr == "" and proc.stdout.startswith("usage: ")
    text = " ".join(proc.stdout.split())   # argparse wraps the lines
    for unit in units:
        assert unit in text, unit
    assert "--params" in text and "--out" in text


def test_simulate_walk_prints_the_paper_table():
    proc = footsim("simulate", "--case", "walk")
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert lines[0] == "preset paper.toml: the paper's numbers and ours"
    assert lines[2].split()[:5] == ["walk", "peak", "contact", "force", "620.0"]
    assert any(line.startswith("walk impact factor") for line in lines)


BAD = {
    "simulate": (["simulate", "--frob"], "error: footsim simulate: unrecognized arguments: --frob (see --help)"),
    "identify": (["identify", "a.csv", "--frob"], "error: footsim identify: unrecognized arguments: --frob"),
    "survey": (["survey", "--frob"], "unrecognized arguments: --frob (see --help)"),
    "design": (["design", "--frob"], "error: footsim design: unrecognized arguments: --frob"),
    "fmu": (["fmu", "--frob"], "error: footsim fmu: unrecognized arguments: --frob"),
    "a value of the wrong type": (["simulate", "--case", "stroll"], "argument --case: invalid choice: 'stroll'"),
    "no such command": (["frob"], "error: footsim: argument COMMAND: invalid choice: 'frob'"),
    "no command": ([], "error: footsim: the following arguments are required: COMMAND (see --help)"),
    "an option before the command": (["--frob", "simulate"], "error: footsim: unrecognized arguments: --frob"),
}


@pytest.mark.parametrize("args, expected", BAD.values(), ids=BAD.keys())
def test_a_bad_flag_is_one_line_and_exit_status_2(args, expected, tmp_path):
    assert expected in one_line_error(footsim(*args, cwd=tmp_path))
    assert list(tmp_path.iterdir()) == []


def test_the_errors_name_the_flags():
    """A library error names the argument (``source``); the command line renders its flag (``--inputs``),
    on stderr and for a caller of the subcommand's main()."""
    message = one_line_error(footsim("simulate", "--case", "walk", "--stance", "2"))
    assert message == ("error: footsim simulate (a case): --stance apply to --inputs FILE "
                       "(only for a force-plate recording)\n")
    with pytest.raises(InputError) as exc:
        simulate_command.main(["--case", "walk", "--stance", "2"])
    assert f"error: {exc.value}\n" == message


def _build_wheel(src: Path, dist: Path) -> Path:
    """The wheel of ``src``: with the venv's setuptools where it can build wheels (offline), else in
    an isolated build environment (pip fetches setuptools>=68 from the package index)."""
    can = importlib.util.find_spec("wheel") is not None or \
        tuple(int(x) for x in metadata.version("setuptools").split(".")[:2]) >= (70, 1)
    command = [sys.executable, "-m", "build", "--wheel", "--outdir", str(dist), *(["--no-isolation"] if can else []),
               str(src)]
    proc = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    (wheel,) = dist.glob("footsim-*.whl")
    return wheel


def test_the_wheel_installed_on_its_own(tmp_path, lib):
    """The wheel, built from a copy of the runtime's files (so that the build writes nothing into
    the checkout), installed with --no-deps into a fresh venv outside the checkout; its ``footsim``
    script run from an empty folder simulates the walk and identifies a recording.

    The fresh venv must not see the checkout: no PYTHONPATH, a cwd outside it, and the footsim it
    imports is asserted to be the venv's own. Its runtime dependencies (NumPy, SciPy, Matplotlib,
    ...) are not installed from the network: a .pth file puts the development venv's site-packages
    after the fresh venv's own. A .pth line is a plain sys.path entry (the .pth files inside that
    folder are not processed), so the editable install's finder, which maps ``footsim`` to the
    checkout, stays inert. ``--system-site-packages`` would not do: the development venv's packages
    are not the system's. XDG_CACHE_HOME is a temporary folder, seeded with the library this
    checkout compiled from the same C (the installed footsim finds it by the hash of its sources,
    footsim.model.artifacts), so the test does not spend 20 s compiling it again.
    """
    src, venv, work = tmp_path / "src", tmp_path / "venv", tmp_path / "work"
    for name in RUNTIME:
        copy = shutil.copytree if (ROOT / name).is_dir() else shutil.copy
        copy(ROOT / name, src / name, **({"ignore": shutil.ignore_patterns("__pycache__")}
                                         if (ROOT / name).is_dir() else {}))
    wheel = _build_wheel(src, tmp_path / "dist")
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True, timeout=120)
    python = venv / "bin" / "python"
    subprocess.run([sys.executable, "-m", "pip", "--python", str(python), "install", "--quiet", "--no-deps",
                    "--no-index", str(wheel)], check=True, timeout=300)
    purelib = subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                             capture_output=True, text=True, check=True).stdout.strip()
    (Path(purelib) / "footsim-dev-dependencies.pth").write_text("\n".join(site.getsitepackages()) + "\n")

    from footsim.model import artifacts
    cache = tmp_path / "cache"
    (cache / "footsim").mkdir(parents=True)
    built = artifacts.library_path()
    shutil.copy(built, cache / "footsim" / built.name)
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["XDG_CACHE_HOME"] = str(cache)
    work.mkdir()

    def installed(*args: str | Path, program: str = "footsim") -> subprocess.CompletedProcess:
        return subprocess.run([str(venv / "bin" / program), *map(str, args)], capture_output=True, text=True,
                              cwd=work, env=env, timeout=300)

    where = installed("-c", "import footsim.cli, pathlib, sys; print(footsim.cli.__file__); print(*(p for p in "
                      "sys.path if (pathlib.Path(p or '.') / 'footsim').is_dir()))", program="python")
    assert where.returncode == 0, where.stderr
    assert where.stdout.splitlines() == [f"{purelib}/footsim/cli/__init__.py", purelib]   # the checkout's unseen

    proc = installed("simulate", "--case", "walk", "--out", "walk")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("preset paper.toml: the paper's numbers and ours")
    assert (work / "walk" / "walk.csv").is_file() and (work / "walk" / "summary.json").is_file()
    assert sorted(p.name for p in (cache / "footsim").iterdir()) == [built.name]   # found, not compiled again

    from footsim.fitting.synthetic import synthetic_recording
    from footsim.model import params
    truth = params.load()
    rec, _ = synthetic_recording(truth, samples=400, stances=1, lib=lib)
    data = work / "one_stance.csv"
    data.write_text("time_s,force_N\n" + "".join(f"{t:.6f},{f:.4f}\n" for t, f in zip(rec.time, rec.force)))
    proc = installed("identify", data.name, "--mass", f"{truth['M_max'] + truth['m_p']:g}:0", "--fit", "E,K_T",
                     "--intervals", "wald", "--out", "fit")   # the mass known exactly: no refits for it
    assert proc.returncode == 0, proc.stderr
    assert "body mass 56.0 kg (given (--mass))" in proc.stdout
    assert all((work / "fit" / f).is_file() for f in ("identified.json", "fit.csv", "fit.png"))

    message = one_line_error(installed("bench"))
    assert "the benchmark needs a checkout of footsim (make bench there)" in message
