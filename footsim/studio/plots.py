"""The live plots against time (Bokeh): contact force, ankle angle theta2, displacements q1 and q3,
effective mass; the design solid, each baseline dashed, a time cursor linked to the animation.

    p = plots.Plots()
    p.show(result)                          # the design in view
    p.show_baselines([r1, None, r3])        # pinned designs (None: no result for this case)
    p.cursor(0.2)                           # [s] the time cursor on every plot
    p.figures                               # the Bokeh figures, to lay out
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from bokeh.models import ColumnDataSource, Range1d, Span
from bokeh.palettes import Category10_10
from bokeh.plotting import figure

from footsim.model.simulation import Result
from footsim.studio.session import MAX_BASELINES

TIME_LABEL = "time since heel strike [s]"
EVERY = 10
"""Every 10th RK4 step is drawn (751 points of the paper's stance; the table has the exact numbers)."""
COLORS = Category10_10


@dataclass(frozen=True)
class PlotPanel:
    """One plot: its title, y label, and its lines (channel, scale from SI, name)."""

    title: str
    ylabel: str
    lines: tuple[tuple[str, float, str], ...]


PANELS = (
    PlotPanel("contact force", "contact force F_C [N]", (("contact_force_N", 1.0, "F_C"),)),
    PlotPanel("ankle angle", "ankle angle theta2 [deg]", (("theta2_rad", 180 / math.pi, "theta2"),)),
    PlotPanel("displacements (down positive)", "displacement [mm]",
              (("q1_m", 1e3, "foot q1"), ("q3_m", 1e3, "body q3"))),
    PlotPanel("effective mass", "effective mass M(t) [kg]", (("effective_mass_kg", 1.0, "M"),)),
)
CHANNELS = tuple(dict.fromkeys(ch for p in PANELS for ch, _, _ in p.lines))


def columns(r: Result | None) -> dict[str, np.ndarray]:
    """A result's drawn columns (``t`` and each channel in its plotted unit); empty for None."""
    if r is None:
        return {"t": np.empty(0), **{ch: np.empty(0) for ch in CHANNELS}}
    scales = {ch: s for p in PANELS for ch, s, _ in p.lines}
    return {"t": r.time[::EVERY], **{ch: r.channels[ch][::EVERY] * scales[ch] for ch in CHANNELS}}


TOOLS = "pan,box_zoom,reset"
"""Each plot's tools (the exports save the figures; fewer tools, a lighter page)."""
PAD = 0.05
"""The share of a range's span left free at each end."""


def span(values: list[np.ndarray]) -> tuple[float, float] | None:
    """The range [lo, hi] drawn for ``values`` (:data:`PAD` free at each end); None when empty."""
    v = np.concatenate(values) if values else np.empty(0)
    if not len(v):
        return None
    lo, hi = float(np.min(v)), float(np.max(v))
    pad = PAD * (hi - lo) or 1.0
    return lo - pad, hi + pad


class Plots:
    """The four figures, their sources (the design's, one per plot, and :data:`MAX_BASELINES`
    baselines) and cursors.

    A change sends only the columns that changed, so a plot whose lines stay (the effective mass
    under a new K_T) is not painted again. The ranges are set with the data (one time range for
    the four, linked), not found by Bokeh in the browser: that would paint each plot a second time
    per change. The contact force's source is named ``design`` (the browser tests read it)."""

    def __init__(self, width: int = 430, height: int = 250) -> None:
        empty = columns(None)
        self.designs = [ColumnDataSource({c: empty[c] for c in ("t", *(ch for ch, _, _ in p.lines))},
                                         name="design" if i == 0 else f"design {p.title}")
                        for i, p in enumerate(PANELS)]
        self.baselines: list[ColumnDataSource] = []    # drawn when pinned (a page loads faster without them)
        self.spans: list[Span] = []
        self.figures = []
        self._baseline_renderers: list[list] = []
        self._shown: list[int] = []
        self.time_range = Range1d(0.0, 1.0)
        for p, design in zip(PANELS, self.designs):
            fig = figure(title=p.title, width=width, height=height, x_axis_label=TIME_LABEL,
                         x_range=self.time_range, y_range=Range1d(0.0, 1.0), y_axis_label=p.ylabel, tools=TOOLS,
                         toolbar_location="above", name=f"plot {p.title}")
            for k, (ch, _, name) in enumerate(p.lines):
                dash = "solid" if k == 0 else "dotdash"
                fig.line("t", ch, source=design, color=COLORS[0], line_width=2, line_dash=dash,
                         **({"legend_label": name} if len(p.lines) > 1 else {}))
            if len(p.lines) > 1:
                fig.legend.location = "top_right"
                fig.legend.label_text_font_size = "8pt"
            span_ = Span(location=0.0, dimension="height", line_color="#555", line_dash="dotted", line_width=1)
            fig.add_layout(span_)
            self.spans.append(span_)
            self.figures.append(fig)

    def show(self, r: Result | None) -> None:
        """Draw the design's result (the columns that changed)."""
        new = columns(r)
        for design in self.designs:
            changed = {c: new[c] for c in design.data if not np.array_equal(design.data[c], new[c])}
            if changed:
                design.data.update(changed)
        self._fit()

    def _fit(self) -> None:
        """Set the ranges to the drawn lines (the design and the baselines shown), where the
        toolbar's reset returns to."""
        shown = [src for src, lines in zip(self.baselines, self._baseline_renderers) if lines[0].visible]
        ranges = [(self.time_range, [src.data["t"] for src in [self.designs[0], *shown]])]
        ranges += [(fig.y_range, [src.data[ch] for src in [design, *shown] for ch, _, _ in p.lines])
                   for fig, p, design in zip(self.figures, PANELS, self.designs)]
        for rng, values in ranges:
            bounds = span(values)
            if bounds is not None and (rng.start, rng.end) != bounds:
                rng.update(start=bounds[0], end=bounds[1], reset_start=bounds[0], reset_end=bounds[1])

    def _add_baseline(self) -> None:
        i = len(self.baselines)
        src = ColumnDataSource(columns(None))
        lines = [fig.line("t", ch, source=src, color=COLORS[(i + 1) % 10], line_dash="dashed", line_width=1.5)
                 for fig, p in zip(self.figures, PANELS) for ch, _, _ in p.lines]
        self.baselines.append(src)
        self._baseline_renderers.append(lines)

    def show_baselines(self, results: list[Result | None]) -> None:
        """Draw the baselines (at most :data:`MAX_BASELINES`), hide the unused ones (nothing sent when
        they are those drawn)."""
        shown = [id(r) for r in results]
        if shown == self._shown:
            return
        self._shown = shown
        while len(self.baselines) < min(len(results), MAX_BASELINES):
            self._add_baseline()
        for i, src in enumerate(self.baselines):
            r = results[i] if i < len(results) else None
            src.data = columns(r)
            for line in self._baseline_renderers[i]:
                line.visible = r is not None
        self._fit()

    def cursor(self, t: float) -> None:
        """Move the time cursor [s] on every plot."""
        for s in self.spans:
            s.location = t
