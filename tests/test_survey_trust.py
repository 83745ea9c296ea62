"""What a survey's folder guarantees: --resume continues only the survey that was interrupted (any
change of its inputs is refused, naming it), and samples.csv is assembled only from chunks that hold
exactly their samples' rows (a damaged chunk is refused by name).

The interruption is a KeyboardInterrupt after the first chunk, in this process (the signal itself
is tested in test_survey.py); the surveys are 128 walk stances, 64 a chunk.
"""
from __future__ import annotations

import dataclasses
import shutil
from pathlib import Path

import pytest

from footsim.cli import survey as runner
from footsim.errors import InputError
from footsim.model import params, prescribed
from footsim.studies.survey import cluster
from footsim.studies.survey import stance as stance_mod

BASE = ["--vary", "E=1e6:1e7:log", "--vary", "K_T=1e5:5e5", "--samples", "128", "--chunk", "64", "--seed", "0"]


def interrupt_after_first_chunk(monkeypatch) -> None:
    """The local executor runs the first chunk, then the user presses Ctrl-C."""
    run = cluster.Local.run

    def first_then_interrupt(self, jobs):
        for k, item in enumerate(run(self, jobs)):
            if k:
                raise KeyboardInterrupt
            yield item

    monkeypatch.setattr(cluster.Local, "run", first_then_interrupt)


@pytest.fixture
def files(tmp_path) -> dict[str, Path]:
    """A preset file (the embedded one) and an inputs table (the walk's weight share, shortened)."""
    preset = tmp_path / "preset.toml"
    shutil.copy(params.PRESET, preset)
    table = tmp_path / "stance.csv"
    table.write_text("time_s,weight_share,theta1_deg\n0,0,20\n0.2,1,5\n0.4,0.8,-10\n0.5,0,-20\n")
    return {"preset": preset, "table": table}


def arguments(files: dict[str, Path]) -> list[str]:
    return ["--params", str(files["preset"]), "--inputs", str(files["table"]), *BASE]


@pytest.fixture
def interrupted(tmp_path, files, monkeypatch) -> Path:
    out = tmp_path / "s"
    with monkeypatch.context() as m:
        interrupt_after_first_chunk(m)
        assert runner.main([*arguments(files), "--out", str(out)]) == 130
    assert sorted(p.name for p in (out / "chunks").iterdir()) == ["000000.csv"]
    return out


def _edit(path: Path, old: str, new: str) -> None:
    text = path.read_text()
    assert text.count(old) == 1, old
    path.write_text(text.replace(old, new))


def _replace(args: list[str], old: str, new: str) -> list[str]:
    return [new if a == old else a for a in args]


CHANGES = {
    "the preset file edited": (lambda f: _edit(f["preset"], "K_theta = 738 ", "K_theta = 700 "), None,
                               "--resume: parameter K_theta is 700.0, the interrupted survey's 738.0"),
    "the inputs file edited": (lambda f: _edit(f["table"], "0.4,0.8,-10", "0.4,0.7,-10"), None,
                               "--resume: the inputs file changed (SHA-256)"),
    "a range": (None, lambda a: _replace(a, "K_T=1e5:5e5", "K_T=1e5:6e5"),
                "--resume: --vary is ['E=1000000.0:10000000.0:log', 'K_T=100000.0:600000.0'], the interrupted "
                "survey's ['E=1000000.0:10000000.0:log', 'K_T=100000.0:500000.0']"),
    "a name": (None, lambda a: _replace(a, "K_T=1e5:5e5", "zeta=0.5:0.9"), "--resume: --vary is"),
    "the seed": (None, lambda a: _replace(a, "0", "1"), "--resume: --seed is 1, the interrupted survey's 0"),
    "a --set": (None, lambda a: [*a, "--set", "zeta=0.6"],
                "--resume: --set is ['zeta=0.6'], the interrupted survey's []; parameter zeta is 0.6, the "
                "interrupted survey's 0.73"),
    "the chunk size": (None, lambda a: _replace(a, "64", "32"), "--resume: --chunk is 32, the interrupted survey's 64"),
    "the embedded preset": (None, lambda a: a[2:], "--resume: --params is None, the interrupted survey's '"),
    "a case instead of the file": (None, lambda a: [*a[:2], *a[4:], "--case", "walk"],
                                   "--resume: --case is 'walk', the interrupted survey's None; --inputs is None"),
}


@pytest.mark.parametrize("edit, change, expected", CHANGES.values(), ids=CHANGES.keys())
def test_resume_after_a_change_of_the_inputs_is_refused_naming_it(interrupted, files, edit, change, expected):
    """Rows of two surveys never meet in one samples.csv: the resume is refused in one line that says
    what changed, and the folder is left as it was."""
    args = arguments(files)
    if edit:
        edit(files)
    if change:
        args = change(args)
    kept = (interrupted / "chunks" / "000000.csv").read_bytes(), (interrupted / "survey.json").read_bytes()
    with pytest.raises(InputError) as exc:
        runner.main([*args, "--out", str(interrupted), "--resume"])
    message = str(exc.value)
    assert message.startswith(expected) and "\n" not in message
    assert message.endswith("give the same arguments and files to continue it, or choose another --out")
    assert sorted(p.name for p in interrupted.iterdir()) == ["chunks", "survey.json"]
    assert ((interrupted / "chunks" / "000000.csv").read_bytes(), (interrupted / "survey.json").read_bytes()) == kept


def test_resume_with_another_library_is_refused(interrupted, files, monkeypatch):
    monkeypatch.setattr(cluster, "library_name", lambda: "libfootsim-0000000000000000.so")
    with pytest.raises(InputError, match=r"--resume: the model library changed \(its rows would differ\): "
                                         r"'libfootsim-0000000000000000.so', the interrupted survey's 'libfootsim-"):
        runner.main([*arguments(files), "--out", str(interrupted), "--resume"])


def test_resume_with_the_file_read_otherwise_is_refused(interrupted, files, monkeypatch):
    """The same file, read by another footsim (here: a weight share 1 % lower): its stance's inputs differ."""
    of_file = stance_mod.of_file

    def read_otherwise(*args, **kwargs):
        st, values = of_file(*args, **kwargs)
        inputs = prescribed.Inputs(st.inputs.time, 0.99 * st.inputs.weight_share, st.inputs.theta1)
        return dataclasses.replace(st, inputs=inputs), values

    monkeypatch.setattr(stance_mod, "of_file", read_otherwise)
    with pytest.raises(InputError, match=r"--resume: the stance's inputs differ \(the file read otherwise: another "
                                         r"footsim\?\): '[0-9a-f]{64}', the interrupted survey's '[0-9a-f]{64}'"):
        runner.main([*arguments(files), "--out", str(interrupted), "--resume"])


def _drop_rows(path: Path) -> None:
    path.write_text("".join(path.read_text().splitlines(keepends=True)[:-3]))


def _cut_last_row(path: Path) -> None:
    text = path.read_text()
    last = text.rstrip("\n").rfind("\n")
    path.write_text(text[: last + (len(text) - last) // 2])


def _another_value(path: Path) -> None:
    lines = path.read_text().splitlines(keepends=True)
    cells = lines[5].split(",")
    cells[1] = repr(float(cells[1]) * 1.5)
    lines[5] = ",".join(cells)
    path.write_text("".join(lines))


def _renumbered(path: Path) -> None:
    lines = path.read_text().splitlines(keepends=True)
    lines[2], lines[3] = lines[3], lines[2]
    path.write_text("".join(lines))


DAMAGE = {
    "truncated at a line": (_drop_rows, "61 rows, expected 64 (samples 0 to 63)"),
    "cut within a row": (_cut_last_row, "line 65 is not sample 63 of this survey"),
    "a row of other parameter values": (_another_value, "line 6 is not sample 4 of this survey"),
    "two rows swapped": (_renumbered, "line 3 is not sample 1 of this survey"),
}


@pytest.mark.parametrize("damage, expected", DAMAGE.values(), ids=DAMAGE.keys())
def test_a_damaged_chunk_is_refused_on_assembly(interrupted, files, damage, expected):
    """The chunk is named, no samples.csv is written and the chunks are kept."""
    chunk = interrupted / "chunks" / "000000.csv"
    damage(chunk)
    with pytest.raises(InputError) as exc:
        runner.main([*arguments(files), "--out", str(interrupted), "--resume"])
    message = str(exc.value)
    assert message == (f"--out {interrupted}: chunks/000000.csv is damaged ({expected}); delete it and continue "
                       "with --resume")
    assert not (interrupted / "samples.csv").exists()
    assert sorted(p.name for p in (interrupted / "chunks").iterdir()) == ["000000.csv", "000001.csv"]


def test_deleting_a_damaged_chunk_and_resuming_gives_the_survey(interrupted, files):
    """As the message says: the chunk runs again, to the rows it held before the damage."""
    chunk = interrupted / "chunks" / "000000.csv"
    rows = chunk.read_text().splitlines()
    _drop_rows(chunk)
    with pytest.raises(InputError, match="000000.csv is damaged"):
        runner.main([*arguments(files), "--out", str(interrupted), "--resume"])
    chunk.unlink()
    assert runner.main([*arguments(files), "--out", str(interrupted), "--resume"]) == 0
    samples = (interrupted / "samples.csv").read_text().splitlines()
    assert len(samples) == 129 and samples[:65] == rows
