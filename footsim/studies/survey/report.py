"""What a finished survey shows, from samples.csv alone: the summary table, the scatter figure and,
for a Saltelli design, the Sobol' indices (SALib) with their bar chart.

    samples = report.read(out / "samples.csv", ["E", "K_T"])
    print(report.table(samples))
    report.scatter(out / "survey_scatter.png", samples, varies)
    indices = report.sensitivity(samples, seed=0)      # IndicesError unless every sample is ok
    report.write_sensitivity(out, indices)             # sensitivity.json and sensitivity.png

Sobol' indices need every run of the Saltelli design (each base sample's 2 d + 2 runs are
combined), so a survey with diverged or refused samples gets none: :class:`IndicesError` names
the counts. A metric that does not change over the samples has null indices and a note.
contact_left_sole counts as 0/1.
"""
from __future__ import annotations

import csv
import json
import math
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from footsim.model import params
from footsim.studies.survey.chunks import METRICS
from footsim.studies.survey.sampling import Vary, unit_problem

STATUSES = ("ok", "diverged", "refused")


class IndicesError(Exception):
    """The samples cannot give Sobol' indices (some are not ok)."""


@dataclass(frozen=True)
class Samples:
    """samples.csv as arrays: varied values, metrics (NaN where a sample has none), statuses."""

    names: list[str]
    X: np.ndarray                 # (n, d)
    Y: dict[str, np.ndarray]      # metric: (n,)
    status: np.ndarray            # (n,) of str
    message: list[str]

    def counts(self) -> dict[str, int]:
        return {s: int(np.sum(self.status == s)) for s in STATUSES}


_WORDS = {"": math.nan, "true": 1.0, "false": 0.0}


def _float(text: str) -> float:
    return _WORDS[text] if text in _WORDS else float(text)


def read(path: Path, names: list[str]) -> Samples:
    """samples.csv of a survey that varied ``names``."""
    with path.open(newline="") as fh:
        reader = csv.reader(fh)
        header = next(reader)
        rows = list(reader)
    cols = dict(zip(header, zip(*rows))) if rows else dict.fromkeys(header, ())
    X = np.array([list(map(float, cols[n])) for n in names]).T.reshape(len(rows), len(names))
    Y = {m: np.array(list(map(_float, cols[m]))) for m in METRICS}
    return Samples(list(names), X, Y, np.array(cols["status"]), list(cols["message"]))


def table(s: Samples) -> str:
    """Per metric: min, median and max over the ok samples; the counts of each status."""
    c = s.counts()
    ok = s.status == "ok"
    lines = [f"{len(s.status)} samples: {c['ok']} ok, {c['diverged']} diverged, {c['refused']} refused",
             f"{'metric':28s} {'min':>12s} {'median':>12s} {'max':>12s}"]
    for m in METRICS:
        y = s.Y[m][ok]
        stats = (np.min(y), np.median(y), np.max(y)) if y.size else (math.nan,) * 3
        lines.append(f"{m:28s} " + " ".join(f"{v:12.5g}" for v in stats))
    return "\n".join(lines)


def _figure(width_in: float, height_in: float):
    """A matplotlib Figure on the Agg canvas: no pyplot (its import and figure manager are not
    needed to write a PNG)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width_in, height_in))
    FigureCanvasAgg(fig)
    return fig


def _log_x(ax) -> None:
    """A log x axis with matplotlib's ticks, its locators returning only those in view: matplotlib
    makes a tick (two lines and a label) for every location a locator returns, and LogLocator
    returns a decade beyond each end (about half of the scatter's drawing)."""
    from matplotlib.ticker import LogLocator

    class InView(LogLocator):
        def __call__(self):
            lo, hi = sorted(self.axis.get_view_interval())
            locs = super().__call__()
            return locs[(locs >= lo * (1 - 1e-9)) & (locs <= hi * (1 + 1e-9))]

    ax.set_xscale("log")
    ax.xaxis.set_major_locator(InView(10.0))
    ax.xaxis.set_minor_locator(InView(10.0, "auto"))


def scatter(path: Path, s: Samples, varies: list[Vary]) -> None:
    """survey_scatter.png: each metric against each varied parameter (ok samples)."""
    units = params.units()
    d = len(varies)
    ncols = d * max(1, 4 // d)
    nrows = math.ceil(len(METRICS) * d / ncols)
    fig = _figure(3.0 * ncols, 2.4 * nrows)
    axes = fig.subplots(nrows, ncols, squeeze=False)
    ok = s.status == "ok"
    marker = dict(ms=2.0 if ok.sum() < 2000 else 0.8, alpha=0.6 if ok.sum() < 2000 else 0.3, rasterized=True)
    for k, ax in enumerate(axes.flat):
        if k >= len(METRICS) * d:
            ax.set_visible(False)
            continue
        m, j = METRICS[k // d], k % d
        ax.plot(s.X[ok, j], s.Y[m][ok], ".", color=f"C{k // d % 10}", **marker)
        if varies[j].log:
            _log_x(ax)
        ax.set_xlabel(f"{varies[j].name} [{units.get(varies[j].name, '-')}]", fontsize=8)
        ax.set_ylabel(m, fontsize=8)
        ax.tick_params(labelsize=7)
    c = s.counts()
    fig.suptitle(f"{c['ok']} ok samples" + (f" ({c['diverged']} diverged, {c['refused']} refused: not shown)"
                                             if c["diverged"] + c["refused"] else ""), fontsize=10)
    fig.subplots_adjust(left=0.3 / ncols + 0.03, right=0.98, bottom=0.35 / nrows + 0.02, top=1 - 0.3 / nrows,
                        wspace=0.45, hspace=0.45)
    fig.savefig(path, dpi=100)


SALIB_SEED_ZERO = 2**32
"""What seed 0 is passed to SALib as: its sobol.analyze takes a seed of 0 for none (``if seed:``) and
bootstraps the confidence intervals from NumPy's unseeded global generator, so that two runs of one
survey with --seed 0 (the default) gave different intervals."""


def sensitivity(s: Samples, seed: int) -> dict[str, dict]:
    """First-order and total Sobol' indices of every metric, with 95 % confidence half-widths."""
    c = s.counts()
    if c["ok"] < len(s.status):
        first = next(i for i, st in enumerate(s.status) if st != "ok")
        raise IndicesError(f"{c['diverged']} diverged and {c['refused']} refused of {len(s.status)} samples "
                           f"(first: sample {first}, {s.status[first]}: {s.message[first]}): Sobol' indices need "
                           "every sample of the Saltelli design; narrow the --vary ranges (samples.csv has the rows)")
    from SALib.analyze import sobol

    problem = unit_problem(len(s.names), s.names)
    out: dict[str, dict] = {}
    for m in METRICS:
        y = s.Y[m]
        if np.ptp(y) == 0.0:
            out[m] = {**{k: dict.fromkeys(s.names) for k in ("S1", "ST", "S1_conf", "ST_conf")},
                      "note": f"constant over the samples ({y[0]!r}): no variance to apportion"}
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            r = sobol.analyze(problem, y, calc_second_order=True, seed=seed or SALIB_SEED_ZERO)
        out[m] = {k: {n: float(v) for n, v in zip(s.names, r[k])} for k in ("S1", "ST", "S1_conf", "ST_conf")}
    return out


def write_sensitivity(out: Path, indices: dict[str, dict]) -> None:
    """sensitivity.json and sensitivity.png (S1 and ST per metric, bars with their 95 % intervals)."""
    (out / "sensitivity.json").write_text(json.dumps(indices, indent=2) + "\n")
    names = list(next(iter(indices.values()))["S1"])
    ncols = 4
    nrows = math.ceil(len(indices) / ncols)
    fig = _figure(max(3.2, 0.8 * len(names) + 1.6) * ncols, 2.8 * nrows)
    axes = fig.subplots(nrows, ncols, squeeze=False)
    x = np.arange(len(names))
    for ax, (m, r) in zip(axes.flat, indices.items()):
        ax.set_title(m, fontsize=9)
        ax.set_xticks(x, names, fontsize=8, rotation=30 if len(names) > 3 else 0)
        ax.tick_params(axis="y", labelsize=7)
        ax.axhline(0.0, color="k", lw=0.5)
        if "note" in r:
            ax.text(0.5, 0.5, "constant", transform=ax.transAxes, ha="center", va="center", color="0.4")
            continue
        for off, key, color in ((-0.2, "S1", "C0"), (0.2, "ST", "C1")):
            ax.bar(x + off, [r[key][n] for n in names], 0.4, yerr=[r[f"{key}_conf"][n] for n in names],
                   color=color, label=key, capsize=2, error_kw={"lw": 0.8})
        ax.set_ylim(min(-0.05, ax.get_ylim()[0]), max(1.05, ax.get_ylim()[1]))
    for ax in list(axes.flat)[len(indices):]:
        ax.set_visible(False)
    axes.flat[0].legend(fontsize=8)
    fig.suptitle("Sobol' indices: first order S1 and total ST (95 % intervals)", fontsize=10)
    fig.tight_layout()
    fig.savefig(out / "sensitivity.png", dpi=100)
