"""The summary table: a stance's numbers (simulate's summary) and, for the paper's cases, the
paper's values with their bands (footsim.model.paper), for the design and each baseline.

    rows = summary.rows(result, walk)          # Row(label, unit, fmt, values=[...])
    checks = summary.checks(case, [(result, walk), ...])   # Check(label, unit, paper, band, values, within)
"""
from __future__ import annotations

from dataclasses import dataclass

from footsim.model.paper import PEAK_FORCES_N, TARGETS
from footsim.model.simulation import SUMMARY_ROWS, Result


@dataclass(frozen=True)
class Check:
    """One of the paper's numbers against ours (``band`` None: the paper gives no tolerance)."""

    label: str
    unit: str
    paper: float
    band: float | None
    values: tuple[float | None, ...]   # the design's, then each baseline's (None: no result)

    def within(self, value: float) -> bool | None:
        """Whether ``value`` lies within the band (None without a band)."""
        return None if self.band is None else abs(value - self.paper) <= self.band


def rows(results: list[Result | None]) -> list[tuple[str, str, list[str]]]:
    """(label, unit, formatted values) of :data:`footsim.model.simulation.SUMMARY_ROWS` for each result ('' where there is none)."""
    return [(label, unit, [format(r.summary[key], fmt) if r is not None else "" for r in results])
            for key, label, unit, fmt in SUMMARY_ROWS]


def checks(case: str, runs: list[tuple[Result | None, Result | None]]) -> list[Check]:
    """The paper's numbers of ``case`` (none for a file) against each run's (result, its walk when
    the case is impact: the paper compares the two)."""
    if case not in PEAK_FORCES_N:
        return []
    summaries = [None if r is None else {case: r.summary, **({"walk": w.summary} if w is not None else {})}
                 for r, w in runs]
    out = [Check(f"{case} peak contact force", "N", PEAK_FORCES_N[case], None,
                 tuple(None if s is None else s[case]["peak_contact_force_N"] for s in summaries))]
    for t in TARGETS:
        if not _needs(t, case):
            continue
        out.append(Check(t.label, t.unit, t.paper, t.tolerance,
                         tuple(None if s is None else t.ours(s) for s in summaries)))
    return out


def _needs(target, case: str) -> bool:
    """Whether the paper's number ``target`` is about ``case``: it reads that case's summary and no
    other than the walk's of the impact case."""
    available = {case, "walk"} if case == "impact" else {case}
    return _reads(target, available) and not _reads(target, available - {case})


def _reads(target, cases: set[str]) -> bool:
    """Whether ``target`` can be computed from the summaries of ``cases`` alone."""
    try:
        target.ours({c: _Any() for c in cases})
    except KeyError:
        return False
    return True


class _Any(dict):
    """A summary every key of which is 0 (to see which cases a target reads)."""

    def __missing__(self, key: str) -> float:
        return 0.0
