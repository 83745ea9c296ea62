"""The sole and the ankle in the foot frame (Bokeh, as design_sole.png), with draggable handles:
one per arc on the arc (its radius) and one at the mid-foot arc's lowest point (its offset arc2_cx).
The handles are the small circles; the ground line is the foot laid flat.

    d = sole_drawing.SoleDrawing()
    d.show(values, problems)       # the outline (red with the reason when it is not a sole)
    d.handles                      # the handles' source: x, y [mm] and the variable each sets
    sole_drawing.dragged(values, name, x_mm, y_mm)   # {variable: new value} of a dragged handle

Dragging the heel's or the toe's handle sets that arc's radius to the handle's distance from the
arc's centre. The mid-foot arc is long and flat (a radius of about 0.3 m over 40 degrees), so the
distance from its far centre barely changes under a drag; its handle bends it instead: the new
arc keeps its heel-side end and tangent and passes through the handle (10 mm down from the preset's
arc: a radius of about 0.39 m; 10 mm up: 0.23 m), within the design's range. The offset handle moves
the mid-foot arc forward or back. The page re-joins the arcs tangentially
(footsim.studies.design_space.place_sole, as footsim design does).
"""
from __future__ import annotations

import math

from bokeh.models import ColumnDataSource, PointDrawTool
from bokeh.plotting import figure

from footsim.model.sole import N_ARCS, arc_point
from footsim.studies.design_figures import sole_outline
from footsim.studies.design_space import BOUNDS, ankle_height

HANDLES = ("arc1_R", "arc2_R", "arc3_R", "arc2_cx")


def _arc(values: dict[str, float], i: int) -> tuple[float, float, float, float, float]:
    return tuple(values[f"arc{i}_{k}"] for k in ("cx", "cy", "R", "phi_a", "phi_b"))


def handle_points(values: dict[str, float]) -> dict[str, list]:
    """The handles [mm]: each arc's point at the middle of its span (the mid-foot arc's three
    quarters into it from the heel), the mid-foot arc's lowest point."""
    xs, ys = [], []
    for i in range(1, N_ARCS + 1):
        cx, cy, R, pa, pb = _arc(values, i)
        x, y = arc_point(cx, cy, R, pa + (0.75 if i == 2 else 0.5) * (pb - pa))
        xs.append(1e3 * x)
        ys.append(1e3 * y)
    xs.append(1e3 * values["arc2_cx"])
    ys.append(1e3 * (values["arc2_cy"] - values["arc2_R"]))
    return {"x": xs, "y": ys, "name": list(HANDLES)}


def dragged(values: dict[str, float], name: str, x_mm: float, y_mm: float) -> dict[str, float]:
    """The design variable a handle dragged to (x, y) [mm] sets: {name: value [m]}."""
    x, y = 1e-3 * x_mm, 1e-3 * y_mm
    if name == "arc2_cx":
        return {"arc2_cx": x}
    if name == "arc2_R":
        return {name: bent(values, x, y)}
    i = int(name[3])
    cx, cy = values[f"arc{i}_cx"], values[f"arc{i}_cy"]
    return {name: math.hypot(x - cx, y - cy)}


def bent(values: dict[str, float], x: float, y: float) -> float:
    """[m] The radius of the mid-foot arc that keeps its heel-side end and tangent there and passes
    through (x, y) [m], within the design's range (``design_space.BOUNDS``)."""
    cx, cy, R, pa, _ = _arc(values, 2)
    ax, ay = arc_point(cx, cy, R, pa)
    nx, ny = (cx - ax) / R, (cy - ay) / R            # towards the centre
    dx, dy = x - ax, y - ay
    towards = nx * dx + ny * dy
    lo, hi = BOUNDS["arc2_R"]
    if towards <= 0:                                  # on or beyond the tangent: as flat as allowed
        return hi
    return min(max((dx * dx + dy * dy) / (2 * towards), lo), hi)


class SoleDrawing:
    """The figure, the outline's source and the handles' source."""

    def __init__(self, width: int = 430, height: int = 300) -> None:
        self.line = ColumnDataSource({"x": [], "y": []})
        self.handles = ColumnDataSource({"x": [], "y": [], "name": []}, name="sole_handles")
        self.ground = ColumnDataSource({"x": [-200, 250], "y": [0, 0]})
        fig = figure(title="the sole (foot frame): drag the handles", width=width, height=height,
                     x_range=(-110, 200), y_range=(-120, 40), match_aspect=True, x_axis_label="x [mm] (forward)",
                     y_axis_label="y [mm] (up)", tools="", toolbar_location="above", name="sole")
        self.outline = fig.line("x", "y", source=self.line, line_width=2.5, color="#1f77b4")
        fig.line("x", "y", source=self.ground, color="#333", line_width=1, line_dash="dashed")
        fig.scatter([0], [0], marker="triangle", size=12, color="#333")
        points = fig.scatter("x", "y", source=self.handles, size=13, color="#ff7f0e", line_color="#333")
        tool = PointDrawTool(renderers=[points], add=False, drag=True)
        fig.add_tools(tool)
        fig.toolbar.active_tap = tool
        fig.toolbar.active_drag = tool
        self.figure = fig

    def show(self, values: dict[str, float], problems: list[str]) -> None:
        """Draw the sole of ``values`` (red when ``problems`` says it is not a sole)."""
        x, y = sole_outline(values)
        self.line.data = {"x": list(1e3 * x), "y": list(1e3 * y)}
        self.outline.glyph.line_color = "#d62728" if problems else "#1f77b4"
        self.handles.data = handle_points(values)
        depth = -1e3 * ankle_height(values)
        self.ground.data = {"x": [-200, 250], "y": [depth, depth]}
