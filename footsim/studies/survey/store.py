"""The survey's folder: what was asked (survey.json), the finished chunks, and samples.csv.

    store.check_folder(out, resume)               # InputError, nothing written: not empty, no survey
    store.check_resume(out, meta)                 # (--resume) InputError unless survey.json equals meta
    folder = store.Folder.create(out, meta)       # survey.json first (kept as it is on --resume)
    folder.write_chunk(job, results)              # chunks/NNNNNN.csv: written aside, fsynced, renamed
    folder.assemble(n_chunks, n_rows)             # samples.csv from the chunks (atomically), chunks/ removed

Nothing is lost: a chunk is in chunks/ complete or not at all (each file is written under a
temporary name, fsynced and renamed), so after an interruption ``--resume`` runs only the chunks
that are missing. samples.csv appears once, complete. Values are written as ``repr`` (full
precision); a metric a sample has none of (diverged, refused) is empty; contact_left_sole is
``true``/``false``.
"""
from __future__ import annotations

import csv
import io
import json
import math
import os
import shutil
from pathlib import Path

import numpy as np

from footsim.errors import InputError
from footsim.studies.survey.chunks import METRICS, Chunk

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
    """Refuse to resume a survey whose survey.json differs from ``meta`` in any entry."""
    stored = out / META
    try:
        old = json.loads(stored.read_text())
    except (OSError, ValueError) as exc:
        raise InputError(f"$resume: {stored} cannot be read ({exc})") from None
    new = _normal(meta)
    for key in new:
        if old.get(key) == new[key]:
            continue
        if isinstance(new[key], dict) and isinstance(old.get(key), dict):
            name = next(k for k in sorted(set(new[key]) | set(old[key])) if old[key].get(k) != new[key].get(k))
            what = f"--{name}" if key == "arguments" else f"parameter {name}"
            raise InputError(f"$resume: {what} is {new[key].get(name)!r}, the interrupted survey's "
                             f"{old[key].get(name)!r} ({stored}); give the same arguments")
        raise InputError(f"$resume: {_CHANGED.get(key, key)}: {new[key]!r}, the interrupted survey's "
                         f"{old.get(key)!r} ({stored})")


_CHANGED = {"inputs_sha256": "the inputs file changed (SHA-256)",
            "library": "the model library changed (its rows would differ)",
            "points_sha256": "the sampler gives other points (another SciPy or SALib?)"}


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

    def assemble(self, n_chunks: int, n_rows: int) -> None:
        """samples.csv from the chunks in order (checked complete), then chunks/ removed."""
        parts = [self.header]
        for k in range(n_chunks):
            with self._chunk(k).open(newline="") as fh:
                reader = csv.reader(fh)
                if next(reader) != self.header:
                    raise RuntimeError(f"{self._chunk(k)}: another survey's header")
                parts.extend(reader)
        if len(parts) - 1 != n_rows:
            raise RuntimeError(f"{self.chunks}: {len(parts) - 1} rows, expected {n_rows}")
        buf = io.StringIO()
        csv.writer(buf, lineterminator="\n").writerows(parts)
        write_atomically(self.samples, buf.getvalue())
        shutil.rmtree(self.chunks)
