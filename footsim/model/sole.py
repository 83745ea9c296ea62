"""The sole as numbers: checks of a preset's arcs, the foot-angle range they cover, tangent joining.

The arcs are those of derive/sole.py (centre, radius, outward-normal span in the foot frame: ankle
at the origin, x forward, y up); the number of arcs comes from generated/manifest.json.
"""
from __future__ import annotations

import math

from footsim.model import artifacts

N_ARCS: int = artifacts.manifest()["n_arcs"]


def arc_point(cx: float, cy: float, R: float, phi: float) -> tuple[float, float]:
    """The point of an arc with outward-normal angle ``phi``."""
    return cx + R * math.cos(phi), cy + R * math.sin(phi)


def check_sole(values: dict[str, float], tol: float = 1e-6) -> list[str]:
    """Problems of a numeric sole (empty list: valid): radii, spans, tangent continuity, convexity."""
    problems = []
    arcs = [[values[f"arc{i}_{k}"] for k in ("cx", "cy", "R", "phi_a", "phi_b")]
            for i in range(1, N_ARCS + 1)]
    for i, (cx, cy, R, pa, pb) in enumerate(arcs, start=1):
        if not R > 0:
            problems.append(f"arc{i}_R = {R} m: the radius must be positive")
        if not pb > pa:
            problems.append(f"arc{i}_phi_b must exceed arc{i}_phi_a (normal angles increase heel to toe; "
                            "a reversed span makes the sole concave)")
    if arcs[-1][4] - arcs[0][3] >= 2 * math.pi:
        problems.append("the sole's normals span a full turn or more")
    for i in range(len(arcs) - 1):
        (cx, cy, R, _, pb), (cx2, cy2, R2, pa2, _) = arcs[i], arcs[i + 1]
        if abs(pb - pa2) > tol:
            problems.append(f"arc{i + 1}_phi_b != arc{i + 2}_phi_a: the sole is not tangent-continuous "
                            f"(a kink of {math.degrees(pa2 - pb):.3g} deg)")
            continue
        a, b = arc_point(cx, cy, R, pb), arc_point(cx2, cy2, R2, pa2)
        gap = math.hypot(a[0] - b[0], a[1] - b[1])
        if gap > tol:
            problems.append(f"arcs {i + 1} and {i + 2} do not meet: gap of {gap:.3g} m at their junction")
    return problems


def foot_angle_range(values: dict[str, float]) -> tuple[float, float]:
    """[rad] Foot angles theta for which the contact lies on the sole (toe end, heel end)."""
    arcs = N_ARCS
    return -math.pi / 2 - values[f"arc{arcs}_phi_b"], -math.pi / 2 - values["arc1_phi_a"]


def join_tangent(values: dict[str, float]) -> dict[str, float]:
    """The heel and toe arcs moved (radii and spans kept) to meet the mid-foot arc tangentially."""
    v = dict(values)
    mid = [v[f"arc2_{k}"] for k in ("cx", "cy", "R")]
    for i, phi in ((1, v["arc2_phi_a"]), (N_ARCS, v["arc2_phi_b"])):
        px, py = arc_point(*mid, phi)
        R = v[f"arc{i}_R"]
        v[f"arc{i}_cx"], v[f"arc{i}_cy"] = px - R * math.cos(phi), py - R * math.sin(phi)
    return v
