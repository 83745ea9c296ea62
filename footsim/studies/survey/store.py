"""The survey's folder: what was asked (survey.json), the finished chunks, and samples.csv.

    store.check_folder(out, resume)               # InputError, nothing written: not empty, no survey
    store.check_resume(out, meta)                 # (--resume) InputError naming each entry that differs
    folder = store.Folder.create(out, meta)       # survey.json first (kept as it is on --resume)
    folder.write_chunk(job, results)              # chunks/NNNNNN.csv: written aside, fsynced, renamed
    folder.assemble(jobs)                         # samples.csv from the chunks, each checked; chunks/ removed

Nothing is lost: a chunk is in chunks/ complete or not at all (each file is written under a
temporary name, fsynced and renamed), so after an interruption ``--resume`` runs only the chunks
that are missing. survey.json is the fingerprint of everything that decides the rows (the
arguments, the parameter values, the inputs file's SHA-256 and that of the stance's inputs as
read, the library, the points): a resume
whose survey.json would differ in any entry is refused, naming each difference, so that one
samples.csv never holds rows of two surveys. samples.csv appears once, complete: each chunk must
hold its samples' rows, numbered, with their parameter values, and nothing else (a damaged chunk
is refused by name). Values are written as ``repr`` (full precision); a metric a sample has none
of (diverged, refused) is empty; contact_left_sole is ``true``/``false``.
"""
from __future__ import annotations

import csv
import hashlib
import io
import json
import math
import os
import shutil
from pathlib import Path

import numpy as np

from footsim.errors import InputError
from footsim.model import simulation
from footsim.studies.survey.chunks import METRICS, Chunk
from footsim.studies.survey.stance import SurveyStance

META = "survey.json"
SAMPLES = "samples.csv"
CHUNKS = "chunks"


def columns(names: tuple[str, ...] | list[str]) -> list[str]:
    """samples.csv's header."""
    return ["sample", *names, *METRICS, "status", "message"]


def _cell(value: object) -> str:
    if type(value) is float:   # most cells
        return "" if math.isnan(value) else repr(value)
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, str):
        return value
    value = float(value)
    return "" if math.isnan(value) else repr(value)


def rows(job: Chunk, results: list[dict]) -> list[list[str]]:
    """A chunk's rows of samples.csv."""
    return [[str(job.start + i), *map(_cell, x), *(_cell(r[k]) for k in METRICS), r["status"], r["message"]]
            for i, (x, r) in enumerate(zip(job.X.tolist(), results))]


def stance_sha256(stance: SurveyStance, values: dict[str, float]) -> str:
    """SHA-256 of the inputs every sample runs (a file's tables as read, or the case's at ``values``):
    the same file read by another footsim (another stance detection or conditioning) differs here."""
    inputs = stance.inputs if stance.case is None else simulation.case_setup(stance.case, values)[1]
    h = hashlib.sha256()
    for table in (inputs.time, inputs.weight_share, inputs.theta1):
        h.update(np.ascontiguousarray(table, dtype=np.float64).tobytes())
    return h.hexdigest()


def write_atomically(path: Path, text: str) -> None:
    """``path`` holds ``text`` entirely or is untouched (a crash leaves at most a hidden .tmp file)."""
    tmp = path.with_name(f".{path.name}.tmp")
    try:
        with tmp.open("w", newline="") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    fd = os.open(path.parent, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _normal(meta: dict) -> dict:
    return json.loads(json.dumps(meta))


def check_folder(out: Path, resume: bool) -> None:
    """Refuse a folder that cannot take the survey: a new survey needs an empty or missing folder,
    ``--resume`` a survey's folder."""
    if out.exists() and not out.is_dir():
        raise InputError(f"$out {out}: exists and is not a folder")
    stored = out / META
    if resume and not stored.exists():
        raise InputError(f"$resume: {out} holds no survey ({META} is missing)")
    if not resume and stored.exists():
        raise InputError(f"$out {out}: holds a survey already; continue it with $resume or choose another $out")
    if not resume and out.exists() and any(out.iterdir()):
        raise InputError(f"$out {out}: is not empty; choose another $out")


def check_resume(out: Path, meta: dict) -> None:
    """Refuse to resume a survey whose survey.json differs from ``meta``: one line naming every
    entry that changed (:func:`changes`)."""
    stored = out / META
    try:
        old = json.loads(stored.read_text())
    except (OSError, ValueError) as exc:
        raise InputError(f"$resume: {stored} cannot be read ({exc})") from None
    changed = changes(old, _normal(meta))
    if changed:
        raise InputError(f"$resume: {'; '.join(changed)} ({stored}); give the same arguments and files to "
                         "continue it, or choose another $out")


_CHANGED = {"inputs_sha256": "the inputs file changed (SHA-256)",
            "library": "the model library changed (its rows would differ)",
            "points_sha256": "the sampler gives other points (another SciPy or SALib?)",
            "stance_sha256": "the stance's inputs differ (the file read otherwise: another footsim?)"}
_DERIVED = ("runs", "columns", "points_sha256", "stance_sha256")
"""Entries that follow from the others: named only when nothing else explains them."""


def _item(key: str, name: str) -> str:
    """How :func:`changes` names an entry of a survey.json dictionary."""
    return {"arguments": f"${name}", "values": f"parameter {name}"}.get(key, f"{key} {name}")


def changes(old: dict, new: dict) -> list[str]:
    """What differs between a stored survey.json ``old`` and this run's ``new``, entry by entry (an
    argument or parameter by name): "X is NEW, the interrupted survey's OLD"."""
    out: list[str] = []
    keys = list(dict.fromkeys([*new, *old]))
    for key in [k for k in keys if k not in _DERIVED] + [k for k in _DERIVED if k in keys]:
        a, b = old.get(key), new.get(key)
        if a == b or (key in _DERIVED and out):
            continue
        if isinstance(a, dict) and isinstance(b, dict):
            out += [f"{_item(key, n)} is {b.get(n)!r}, the interrupted survey's {a.get(n)!r}"
                    for n in dict.fromkeys([*b, *a]) if a.get(n) != b.get(n)]
        else:
            out.append(f"{_CHANGED.get(key, key)}: {b!r}, the interrupted survey's {a!r}")
    return out


class Folder:
    """A survey's folder on disk (checked by :func:`check_folder` first)."""

    def __init__(self, path: Path, header: list[str]):
        self.path = path
        self.header = header
        self.chunks = path / CHUNKS
        self.samples = path / SAMPLES

    @classmethod
    def create(cls, path: Path, meta: dict) -> "Folder":
        """Open the folder, writing survey.json if it is a new survey."""
        (path / CHUNKS).mkdir(parents=True, exist_ok=True)
        if not (path / META).exists():
            write_atomically(path / META, json.dumps(meta, indent=2) + "\n")
        return cls(path, list(meta["columns"]))

    def done(self) -> set[int]:
        """Indices of the chunks already written."""
        if not self.chunks.is_dir():
            return set()
        return {int(p.stem) for p in self.chunks.glob("[0-9]*.csv")}

    def _chunk(self, index: int) -> Path:
        return self.chunks / f"{index:06d}.csv"

    def write_chunk(self, job: Chunk, results: list[dict]) -> None:
        """Write one chunk's rows (with the header) atomically."""
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(self.header)
        w.writerows(rows(job, results))
        write_atomically(self._chunk(job.index), buf.getvalue())

    def assemble(self, jobs: list[Chunk]) -> None:
        """samples.csv from the chunks of ``jobs`` in order, then chunks/ removed. Each chunk must
        hold exactly its samples' rows (:meth:`check_chunk`); InputError naming the first that does not."""
        parts = [self.header]
        for job in jobs:
            parts.extend(self.check_chunk(job))
        buf = io.StringIO()
        csv.writer(buf, lineterminator="\n").writerows(parts)
        write_atomically(self.samples, buf.getvalue())
        shutil.rmtree(self.chunks)

    def check_chunk(self, job: Chunk) -> list[list[str]]:
        """The rows of ``job``'s chunk file, refused (InputError naming the file) unless it has this
        survey's header and one complete row per sample of ``job``, numbered, with its parameter values."""
        path = self._chunk(job.index)
        try:
            with path.open(newline="") as fh:
                table = list(csv.reader(fh))
        except (OSError, csv.Error, UnicodeDecodeError) as exc:
            raise InputError(f"$out {self.path}: {CHUNKS}/{path.name} cannot be read ({exc}); delete it and "
                             "continue with $resume") from None
        why = None
        if not table or table[0] != self.header:
            why = "another survey's header"
        elif len(table) - 1 != len(job.X):
            why = f"{len(table) - 1} rows, expected {len(job.X)} (samples {job.start} to {job.start + len(job.X) - 1})"
        else:
            for i, (row, x) in enumerate(zip(table[1:], job.X.tolist())):
                if len(row) != len(self.header) or row[0] != str(job.start + i) or \
                        row[1:1 + len(x)] != [_cell(v) for v in x]:
                    why = f"line {i + 2} is not sample {job.start + i} of this survey"
                    break
        if why:
            raise InputError(f"$out {self.path}: {CHUNKS}/{path.name} is damaged ({why}); delete it and "
                             "continue with $resume")
        return table[1:]
