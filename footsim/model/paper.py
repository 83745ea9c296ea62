"""The paper's reported results (Secs. 4 and 5) and the tolerances the reproduction must meet."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable


@dataclass(frozen=True)
class Target:
    label: str
    unit: str
    paper: float
    tolerance: float
    ours: Callable[[dict[str, dict[str, float]]], float]


def _get(case: str, key: str) -> Callable[[dict[str, dict[str, float]]], float]:
    return lambda s: s[case][key]


TARGETS: tuple[Target, ...] = (
    Target("walk impact factor", "%", 113.0, 2.0, _get("walk", "impact_factor_pct")),
    Target("impact case minus walk", "points", 1.5, 1.5,
           lambda s: s["impact"]["impact_factor_pct"] - s["walk"]["impact_factor_pct"]),
    Target("run impact factor", "%", 220.0, 5.0, _get("run", "impact_factor_pct")),
    Target("walk theta2 min", "deg", -1.5, 0.75, _get("walk", "theta2_min_deg")),
    Target("walk theta2 max", "deg", 4.0, 1.0, _get("walk", "theta2_max_deg")),
    Target("walk body displacement peak", "mm", 5.0, 1.0, _get("walk", "body_displacement_peak_mm")),
    Target("walk foot displacement peak", "mm", 3.5, 0.7, _get("walk", "foot_displacement_peak_mm")),
)
"""Paper: walk 620 N / 113 %, impact 624 N / 114 % (within +0 to +3 points of walk), run 1206 N /
220 %, theta2 from -1.5 to +4 deg, body 5 mm, foot 3.5 mm (Figs. 3-6)."""

PEAK_FORCES_N = {"walk": 620.0, "impact": 624.0, "run": 1206.0}
