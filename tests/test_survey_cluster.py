"""Surveys on Dask: a real LocalCluster, a real `dask scheduler` with a `dask worker` on loopback
(random free ports), a worker with another model library, and an unreachable scheduler. The rows
equal the local run's byte for byte."""
from __future__ import annotations

import contextlib
import json
import re
import socket
import subprocess
import sys
import time
from pathlib import Path
from typing import Iterator

import pytest

from footsim.cli import survey as runner
from footsim.errors import InputError
from footsim.studies.survey import cluster

ROOT = Path(__file__).resolve().parent.parent
DASK = Path(sys.executable).with_name("dask")
ARGS = ["--vary", "E=1e6:1e7:log", "--vary", "K_T=1e5:5e5", "--samples", "256", "--chunk", "64"]
"""Four tasks of 64 stances."""


@pytest.fixture(scope="module")
def local_rows(tmp_path_factory) -> bytes:
    out = tmp_path_factory.mktemp("local") / "s"
    assert runner.main([*ARGS, "--out", str(out)]) == 0
    return (out / "samples.csv").read_bytes()


def test_local_cluster_rows_equal_the_local_run(tmp_path, local_rows):
    out = tmp_path / "s"
    assert runner.main([*ARGS, "--workers", "2", "--out", str(out)]) == 0
    assert (out / "samples.csv").read_bytes() == local_rows


@contextlib.contextmanager
def dask_cluster(tmp_path: Path, *worker_args: str) -> Iterator[str]:
    """`dask scheduler` on 127.0.0.1 (port 0: a free one) and a `dask worker` of two threads (one
    process: no nanny) started with ``worker_args``; the scheduler's address once the worker is there."""
    info = tmp_path / "scheduler.json"
    quiet = dict(stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    procs = [subprocess.Popen([str(DASK), "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                               "--scheduler-file", str(info)], **quiet)]
    try:
        deadline = time.monotonic() + 60
        while not info.exists() or not info.read_text().strip():
            assert time.monotonic() < deadline and procs[0].poll() is None, "the scheduler did not start"
            time.sleep(0.05)
        address = json.loads(info.read_text())["address"]
        procs.append(subprocess.Popen([str(DASK), "worker", address, "--host", "127.0.0.1", "--nthreads", "2",
                                       "--no-nanny", "--no-dashboard", *worker_args], cwd=tmp_path, **quiet))
        from distributed import Client
        with Client(address, timeout=30) as client:
            client.wait_for_workers(1, timeout=60)
        yield address
    finally:   # the worker first, while its scheduler is still there to hear it leave
        for p in reversed(procs):
            p.terminate()
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()


@pytest.fixture
def scheduler(tmp_path):
    with dask_cluster(tmp_path) as address:
        yield address


OTHER_LIBRARY = '''"""`dask worker --preload` this file: the worker's footsim loads another build of the model
library, a copy of this one's under another hash, as a worker with other sources or flags would."""
import shutil
from pathlib import Path

from footsim.model import artifacts

OTHER = Path(__file__).with_name("libfootsim-0000000000000000.so")
if not OTHER.exists():
    shutil.copy(artifacts.library_path(), OTHER)
artifacts.compile_library = lambda *args, **kwargs: OTHER
'''


def test_a_worker_with_another_library_is_refused(tmp_path):
    """Its rows would not be this process's: refused in one line naming the worker and both
    libraries, before anything is written."""
    preload = tmp_path / "other_library.py"
    preload.write_text(OTHER_LIBRARY)
    out = tmp_path / "s"
    with dask_cluster(tmp_path, "--preload", str(preload)) as address:
        with pytest.raises(InputError) as exc:
            runner.main([*ARGS, "--scheduler", address, "--out", str(out)])
    message = str(exc.value)
    here = cluster.library_name()
    assert re.fullmatch(f"--scheduler {address}: worker tcp://127.0.0.1:[0-9]+ runs libfootsim-0000000000000000.so, "
                        f"this process {here}: install the same footsim there \\(its rows would differ\\)", message)
    assert here != "libfootsim-0000000000000000.so"
    assert (tmp_path / "libfootsim-0000000000000000.so").exists()   # the worker loaded its own library
    assert not out.exists()


def test_dask_scheduler_and_worker_rows_equal_the_local_run(tmp_path, scheduler, local_rows, command):
    """The survey command in this process (as runners/survey.py runs it), its client of the scheduler."""
    out = tmp_path / "s"
    proc = command("survey", *ARGS, "--scheduler", scheduler, "--out", out, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    assert (out / "samples.csv").read_bytes() == local_rows


def test_unreachable_scheduler_is_one_line_and_exit_2(tmp_path):
    with socket.socket() as s:      # a free port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    out = tmp_path / "s"
    proc = subprocess.run([sys.executable, str(ROOT / "runners" / "survey.py"), *ARGS, "--scheduler",
                           f"tcp://127.0.0.1:{port}", "--out", str(out)], capture_output=True, text=True, cwd=ROOT,
                          timeout=60)
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr.startswith(f"error: --scheduler tcp://127.0.0.1:{port}: cannot reach the scheduler")
    assert proc.stderr.count("\n") == 1
    assert not out.exists()


def test_a_plain_install_ships_what_workers_compile():
    """Workers elsewhere `pip install` footsim and compile the library on first use: the wheel's
    package data holds every C source and header of footsim.model.artifacts.units (checked on the
    pyproject globs; the wheel itself was checked by hand)."""
    import fnmatch
    import tomllib

    from footsim.model import artifacts

    tool = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    assert "footsim.studies.survey" in tool["packages"]
    data = tool["package-data"]
    needed = [src for src, _ in artifacts.units(ROOT / "generated")]
    needed += [*(ROOT / "generated").glob("*.h"), *(ROOT / "footsim" / "csrc").glob("*.h")]
    for path in needed:
        package, folder = ("footsim.generated", ROOT / "generated") if path.parent.name == "generated" else \
            ("footsim", ROOT / "footsim")
        rel = path.relative_to(folder).as_posix()
        assert any(fnmatch.fnmatch(rel, g) for g in data[package]), f"{rel} is not in {package}'s package data"
