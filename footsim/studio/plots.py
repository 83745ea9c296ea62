"""The live plots against time: contact force, ankle angle theta2, displacements q1 and q3,
effective mass; the design solid, each baseline dashed, a time cursor linked to the animation.

    p = plots.Plots()
    p.show(result)                          # the design in view
    p.show_baselines([r1, None, r3])        # pinned designs (None: no result for this case)
    p.cursor(0.2)                           # [s] the time cursor on every plot
    p.layout                                # the Panel component, to lay out

The four plots are one canvas that the browser draws from the arrays (:class:`Canvas`, a Panel
``JSComponent``): a change sends the columns that changed and the ranges, and the page paints one
canvas, with no Bokeh figure, axis, grid or tool models behind it (docs/studio.md: four Bokeh
figures took most of a change's painting and a third of a new tab's models). The ranges are set
with the data, one time range for the four. In the browser a drag pans (the time of the four and
the values of the plot under the mouse), a drag with shift held zooms to the box drawn, a double
click returns to the ranges of the data.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import param
from bokeh.palettes import Category10_10

from footsim.model.simulation import Result
from footsim.studio import component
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


HELPERS = r"""
function ticks(lo, hi, n) {
  const raw = (hi - lo) / n, mag = Math.pow(10, Math.floor(Math.log10(raw))), f = raw / mag;
  const step = (f < 1.5 ? 1 : f < 3.5 ? 2 : f < 7.5 ? 5 : 10) * mag, out = [];
  for (let i = Math.ceil(lo / step); i * step <= hi + 1e-9 * step && out.length < 50; i++)   // 50: a range zoomed
    out.push(Math.abs(i * step) < 1e-9 * step ? 0 : i * step);                        // below the numbers' precision
  const digits = Math.max(0, -Math.floor(Math.log10(step) + 1e-9));
  return out.map(v => [v, Math.abs(v) >= 1e5 ? v.toExponential(1) : v.toFixed(digits)]);
}

const get = (o, key) => o instanceof Map ? o.get(key) : o[key];

function axes(ctx, f, x0, x1, y0, y1, nx, ny) {
  ctx.setLineDash([]); ctx.font = "11px sans-serif"; ctx.lineWidth = 1;
  ctx.strokeStyle = "#e5e5e5"; ctx.fillStyle = "#444";
  ctx.textAlign = "center"; ctx.textBaseline = "top";
  for (const [v, s] of ticks(x0, x1, nx)) {
    const X = f.x + (v - x0) / (x1 - x0) * f.w;
    ctx.beginPath(); ctx.moveTo(X, f.y); ctx.lineTo(X, f.y + f.h); ctx.stroke();
    ctx.fillText(s, X, f.y + f.h + 3);
  }
  ctx.textAlign = "right"; ctx.textBaseline = "middle";
  for (const [v, s] of ticks(y0, y1, ny)) {
    const Y = f.y + f.h - (v - y0) / (y1 - y0) * f.h;
    ctx.beginPath(); ctx.moveTo(f.x, Y); ctx.lineTo(f.x + f.w, Y); ctx.stroke();
    ctx.fillText(s, f.x - 4, Y);
  }
  ctx.strokeStyle = "#888"; ctx.strokeRect(f.x, f.y, f.w, f.h);
}

function labels(ctx, f, title, xlabel, ylabel) {
  ctx.font = "11px sans-serif"; ctx.fillStyle = "#444";
  ctx.textAlign = "center"; ctx.textBaseline = "bottom"; ctx.fillText(xlabel, f.x + f.w / 2, f.y + f.h + 34);
  ctx.save(); ctx.translate(f.x - 50, f.y + f.h / 2); ctx.rotate(-Math.PI / 2); ctx.textBaseline = "middle";
  ctx.fillText(ylabel, 0, 0); ctx.restore();
  ctx.font = "bold 12px sans-serif"; ctx.textAlign = "left"; ctx.textBaseline = "bottom"; ctx.fillStyle = "#222";
  ctx.fillText(title, f.x, f.y - 6);
}

function canvas_of(width, height) {
  const dpr = window.devicePixelRatio || 1, canvas = document.createElement("canvas");
  canvas.width = width * dpr; canvas.height = height * dpr;
  canvas.style.width = `${width}px`; canvas.style.height = `${height}px`; canvas.style.display = "block";
  const ctx = canvas.getContext("2d");
  return [canvas, ctx, dpr];
}
"""
"""The JavaScript the canvases share (:class:`Canvas`, :class:`footsim.studio.animation.Canvas`):
ticks at 1, 2 or 5 times a power of ten, the axes with their grid, the labels, a canvas of a CSS
size at the screen's pixel ratio."""

ESM = HELPERS + r"""
const M = {l: 64, r: 14, t: 26, b: 40};

export function render({ model }) {
  const W = model.panel_width, H = model.panel_height, box = document.createElement("div");
  const [canvas, ctx, dpr] = canvas_of(2 * W, 2 * H);
  canvas.className = "footsim-plots";
  const hint = document.createElement("div");
  hint.textContent = "drag: pan \u00b7 shift + drag: zoom to a box \u00b7 double click: the data's ranges";
  hint.style.cssText = "font: 11px sans-serif; color: #777; margin-left: 8px";
  box.append(canvas, hint);
  let view = null, drag = null, scheduled = false;

  const frame = k => ({x: (k % 2) * W + M.l, y: Math.floor(k / 2) * H + M.t, w: W - M.l - M.r, h: H - M.t - M.b});
  const ranges = () => view ?? {t: model.ranges[0], y: model.ranges.slice(1)};

  function lines(k, f, r, series, color, width, dashes) {
    const [t0, t1] = r.t, [y0, y1] = r.y[k], t = get(series, "t");
    const sx = f.w / (t1 - t0), sy = f.h / (y1 - y0);
    model.panels[k].lines.forEach(([channel], j) => {
      const y = get(series, channel);
      if (!t || !y || !t.length) return;
      ctx.beginPath();
      for (let i = 0; i < t.length; i++) {
        const X = f.x + (t[i] - t0) * sx, Y = f.y + f.h - (y[i] - y0) * sy;
        if (i) ctx.lineTo(X, Y); else ctx.moveTo(X, Y);
      }
      ctx.strokeStyle = color; ctx.lineWidth = width; ctx.setLineDash(dashes[j] ?? dashes[0]); ctx.stroke();
    });
  }

  function draw() {
    scheduled = false;
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.clearRect(0, 0, 2 * W, 2 * H);
    if (!model.ranges.length) return;
    const r = ranges(), design = {t: model.t};
    for (const p of model.panels) for (const [channel] of p.lines) design[channel] = model[channel];
    model.panels.forEach((p, k) => {
      const f = frame(k), [t0, t1] = r.t;
      axes(ctx, f, t0, t1, r.y[k][0], r.y[k][1], 6, 5);
      labels(ctx, f, p.title, model.time_label, p.ylabel);
      ctx.save(); ctx.beginPath(); ctx.rect(f.x, f.y, f.w, f.h); ctx.clip();
      model.baselines.forEach((b, i) => { if (b) lines(k, f, r, b, model.colors[(i + 1) % 10], 1.5, [[6, 4]]); });
      lines(k, f, r, design, model.colors[0], 2, [[], [7, 3, 2, 3]]);
      const X = f.x + (model.cursor - t0) / (t1 - t0) * f.w;
      ctx.beginPath(); ctx.moveTo(X, f.y); ctx.lineTo(X, f.y + f.h);
      ctx.strokeStyle = "#555"; ctx.lineWidth = 1; ctx.setLineDash([2, 3]); ctx.stroke();
      if (drag && drag.zoom && drag.k === k && drag.to) {
        ctx.setLineDash([4, 3]); ctx.strokeStyle = "#333";
        ctx.strokeRect(drag.x, drag.y, drag.to[0] - drag.x, drag.to[1] - drag.y);
      }
      ctx.restore();
      if (p.lines.length > 1) {
        ctx.font = "10px sans-serif"; ctx.textBaseline = "middle"; ctx.textAlign = "left";
        p.lines.forEach(([, name], j) => {
          const Y = f.y + 12 + 14 * j, X = f.x + f.w - 78;
          ctx.beginPath(); ctx.moveTo(X, Y); ctx.lineTo(X + 22, Y);
          ctx.strokeStyle = model.colors[0]; ctx.lineWidth = 2; ctx.setLineDash(j ? [7, 3, 2, 3] : []); ctx.stroke();
          ctx.fillStyle = "#222"; ctx.fillText(name, X + 27, Y);
        });
      }
    });
  }

  const redraw = () => { if (!scheduled) { scheduled = true; requestAnimationFrame(draw); } };
  model.on(["ranges"], () => { view = null; redraw(); });
  model.on(["t", "baselines", "cursor", ...model.panels.flatMap(p => p.lines.map(([c]) => c))], redraw);

  const at = e => {
    const b = canvas.getBoundingClientRect(), x = e.clientX - b.left, y = e.clientY - b.top;
    for (let k = 0; k < model.panels.length; k++) {
      const f = frame(k);
      if (x >= f.x && x <= f.x + f.w && y >= f.y && y <= f.y + f.h) return {k, x, y, f};
    }
    return null;
  };
  canvas.addEventListener("pointerdown", e => {
    const p = at(e);
    if (!p || !model.ranges.length) return;
    const r = ranges();
    drag = {...p, zoom: e.shiftKey, t: [...r.t], ys: r.y.map(y => [...y])};
    canvas.setPointerCapture(e.pointerId);
  });
  canvas.addEventListener("pointermove", e => {
    if (!drag) return;
    const b = canvas.getBoundingClientRect(), x = e.clientX - b.left, y = e.clientY - b.top, f = drag.f;
    if (drag.zoom) {
      drag.to = [Math.min(Math.max(x, f.x), f.x + f.w), Math.min(Math.max(y, f.y), f.y + f.h)];
    } else {
      const dt = (x - drag.x) / f.w * (drag.t[1] - drag.t[0]), y0 = drag.ys[drag.k];
      const dy = (y - drag.y) / f.h * (y0[1] - y0[0]);
      const ys = drag.ys.map((v, k) => k === drag.k ? [v[0] + dy, v[1] + dy] : v);
      view = {t: [drag.t[0] - dt, drag.t[1] - dt], y: ys};
    }
    redraw();
  });
  canvas.addEventListener("pointerup", () => {
    if (drag && drag.zoom && drag.to && Math.abs(drag.to[0] - drag.x) > 3 && Math.abs(drag.to[1] - drag.y) > 3) {
      const f = drag.f, [t0, t1] = drag.t, [y0, y1] = drag.ys[drag.k];
      const tx = x => t0 + (x - f.x) / f.w * (t1 - t0), vy = y => y0 + (f.y + f.h - y) / f.h * (y1 - y0);
      const ys = drag.ys.map((v, k) => k === drag.k ? [vy(Math.max(drag.y, drag.to[1])), vy(Math.min(drag.y, drag.to[1]))] : v);
      view = {t: [tx(Math.min(drag.x, drag.to[0])), tx(Math.max(drag.x, drag.to[0]))], y: ys};
    }
    drag = null;
    redraw();
  });
  canvas.addEventListener("dblclick", () => { view = null; redraw(); });
  redraw();
  return box;
}
"""
"""The browser's side of :class:`Canvas`: the four plots drawn from the arrays in one animation frame."""


class Canvas(component.Component):
    """The four plots as one canvas the browser draws from the arrays (module docstring).

    Its Bokeh model is named ``design`` (the browser tests read the drawn force from it)."""

    t = param.Array(default=np.empty(0), doc="[s] the time of the design's drawn points")
    contact_force_N = param.Array(default=np.empty(0), doc="[N] the design's contact force")
    theta2_rad = param.Array(default=np.empty(0), doc="[deg] the design's ankle angle (drawn in degrees)")
    q1_m = param.Array(default=np.empty(0), doc="[mm] the design's foot displacement (drawn in mm)")
    q3_m = param.Array(default=np.empty(0), doc="[mm] the design's body displacement (drawn in mm)")
    effective_mass_kg = param.Array(default=np.empty(0), doc="[kg] the design's effective mass")
    baselines = param.List(default=[], doc="each baseline's columns (None: not drawn)")
    ranges = param.List(default=[], doc="[lo, hi] of the time, then of each plot's values")
    cursor = param.Number(default=0.0, doc="[s] the time cursor")
    panels = param.List(default=[], constant=True, doc="each plot's title, y label and lines")
    colors = param.List(default=list(COLORS), constant=True)
    time_label = param.String(default=TIME_LABEL, constant=True)
    panel_width = param.Integer(default=430, constant=True, doc="[px] one plot's width")
    panel_height = param.Integer(default=250, constant=True, doc="[px] one plot's height")

    _esm = ESM

    def _get_model(self, doc, root=None, parent=None, comm=None):
        model = super()._get_model(doc, root, parent, comm)
        model.name = "design"
        return model


class Plots:
    """The four plots (one :class:`Canvas`): the design's columns, :data:`MAX_BASELINES` baselines,
    the ranges and the cursor.

    A change sends only the columns that changed, and the ranges when they moved. The ranges hold
    the design and the baselines drawn (:func:`span`), one time range for the four:
    ``ranges[0]`` the time's, ``ranges[1 + k]`` the values' of :data:`PANELS` ``[k]``."""

    def __init__(self, width: int = 430, height: int = 250) -> None:
        panels = [{"title": p.title, "ylabel": p.ylabel, "lines": [[ch, name] for ch, _, name in p.lines]}
                  for p in PANELS]
        self.layout = Canvas(panels=panels, panel_width=width, panel_height=height,
                             width=2 * width, height=2 * height + 16, margin=(0, 0))
        self.design = columns(None)
        self.baselines: list[dict[str, np.ndarray] | None] = []
        self._shown: list[int] = []

    @property
    def ranges(self) -> list[list[float]]:
        """[lo, hi] of the time, then of each plot's values (empty before any result)."""
        return self.layout.ranges

    def show(self, r: Result | None) -> None:
        """Draw the design's result (the columns that changed)."""
        new = columns(r)
        changed = {c: new[c] for c in new if not np.array_equal(self.design[c], new[c])}
        self.design.update(changed)
        self._fit(changed)

    def _fit(self, changed: dict) -> None:
        """Send the changed columns with the ranges of the drawn lines (the design and the
        baselines shown), where a double click returns to."""
        drawn = [self.design, *(b for b in self.baselines if b is not None)]
        ranges = [span([d["t"] for d in drawn])]
        ranges += [span([d[ch] for d in drawn for ch, _, _ in p.lines]) for p in PANELS]
        ranges = [] if any(b is None for b in ranges) else [list(b) for b in ranges]
        if ranges != self.layout.ranges:
            changed = {**changed, "ranges": ranges}
        if changed:
            self.layout.param.update(**changed)

    def show_baselines(self, results: list[Result | None]) -> None:
        """Draw the baselines (at most :data:`MAX_BASELINES`; None: not drawn); nothing is sent when
        they are those drawn."""
        shown = [id(r) for r in results[:MAX_BASELINES]]
        if shown == self._shown:
            return
        self._shown = shown
        self.baselines = [None if r is None else columns(r) for r in results[:MAX_BASELINES]]
        self._fit({"baselines": list(self.baselines)})

    def cursor(self, t: float) -> None:
        """Move the time cursor [s] on every plot."""
        self.layout.cursor = t
