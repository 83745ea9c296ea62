"""The stance as an animation: the sole outline turned by the foot angle theta1 + theta2 and
sunk by the sole's deformation q1, the shank at the leg angle theta1, the contact point and the
contact force as a vector, the ankle angle theta2 written beside it.

    a = animation.Animation()
    a.show(result, k)          # frame k of FRAMES (the step k * (n - 1) / (FRAMES - 1))
    a.time(result, k)          # [s] the time of frame k, for the plots' cursor
    a.layout                   # the Panel component (a canvas the browser draws the frame on)

Ground frame: the ground is y = 0, the ankle at its height H(theta) - q1 (H the sole's support
function: the rigid sole's depth below the ankle at that foot angle, whose change is the rolling's
Delta q2). The sole rolls on the ground without slipping: the contact point on the ground moves
forward by the length of sole rolled over since heel strike, and the ankle with it (it starts
above x = 0).
"""
from __future__ import annotations

import math

import numpy as np
import param

from footsim.model.simulation import Result
from footsim.studies.design_figures import sole_outline
from footsim.studio import component
from footsim.studio.plots import HELPERS

FRAMES = 121
OUTLINE_POINTS = 400
"""Points per arc of the outline the rolled length is measured on (about 0.5 mm apart)."""
SHANK_M = 0.25
"""[m] The drawn length of the shank above the ankle."""
FORCE_SCALE = 1e-4
"""[m/N] The force vector's drawn length: 0.1 m per 1000 N."""


def step(r: Result, k: int) -> int:
    """The RK4 step of frame ``k``."""
    return round(k * (len(r.time) - 1) / (FRAMES - 1))


def _turned(x: np.ndarray, y: np.ndarray, theta: float) -> tuple[np.ndarray, np.ndarray]:
    """Foot-frame points in the ground frame, turned by the foot angle ``theta`` about the ankle."""
    cos, sin = math.cos(theta), math.sin(theta)
    return x * cos - y * sin, x * sin + y * cos


def rolled(x: np.ndarray, y: np.ndarray, r: Result, i: int) -> float:
    """[m] The length along the outline (x, y) [m] from the contact point at heel strike to the one
    of step ``i``: how far the sole has rolled on the ground."""
    along = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))])

    def at(j: int) -> float:
        theta = float(r.channels["theta1_rad"][j] + r.channels["theta2_rad"][j])
        gx, gy = _turned(x, y, theta)
        lowest = float(np.min(gy))
        lever = float(r.channels["lever_arm_m"][j])
        return float(along[np.argmin((gx - lever) ** 2 + (gy - lowest) ** 2)])

    return at(i) - at(0)


def frame(r: Result, k: int) -> dict[str, dict]:
    """The drawn geometry [mm] of frame ``k``: sole, shank, ankle, contact point, force vector."""
    i = step(r, k)
    c = r.channels
    th1, th2, q1, force = (float(c[n][i]) for n in ("theta1_rad", "theta2_rad", "q1_m", "contact_force_N"))
    x, y = sole_outline(r.values)
    gx, gy = _turned(x, y, th1 + th2)
    ankle_y = -float(np.min(gy)) - q1
    contact = float(c["lever_arm_m"][0]) + rolled(*sole_outline(r.values, OUTLINE_POINTS), r, i)   # from heel strike's ankle
    ankle_x = contact - float(c["lever_arm_m"][i])
    mm = 1e3
    return {
        "sole": {"x": mm * (gx + ankle_x), "y": mm * (gy + ankle_y)},
        "shank": {"x": [mm * ankle_x, mm * (ankle_x - SHANK_M * math.sin(th1))],
                  "y": [mm * ankle_y, mm * (ankle_y + SHANK_M * math.cos(th1))]},
        "ankle": {"x": [mm * ankle_x], "y": [mm * ankle_y]},
        "contact": {"x": [mm * contact], "y": [-mm * q1]},
        "force": {"x0": [mm * contact], "y0": [-mm * q1], "x1": [mm * contact], "y1": [mm * (FORCE_SCALE * force - q1)]},
        "text": {"t": [r.time[i]], "theta2": [math.degrees(th2)], "force": [force]},
    }


def _same(drawn: dict, data: dict) -> bool:
    return drawn.keys() == data.keys() and all(
        np.array_equal(drawn[c], data[c]) if not isinstance(data[c], dict) else _same(drawn[c], data[c]) for c in data)


X_RANGE = (-110.0, 250.0)
Y_RANGE = (-30.0, 300.0)
"""[mm] The ground frame drawn (one scale for both: the sole keeps its shape)."""

ESM = HELPERS + r"""
const M = {l: 64, r: 14, t: 26, b: 40};

export function render({ model }) {
  const W = model.width, H = model.height, [canvas, ctx, dpr] = canvas_of(W, H);
  canvas.className = "footsim-animation";
  let scheduled = false;

  function draw() {
    scheduled = false;
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.clearRect(0, 0, W, H);
    // the frame at one scale for x and y (the wider range kept, the other centred)
    const [x0, x1] = model.x_range, [y0, y1] = model.y_range;
    const fw = W - M.l - M.r, fh = H - M.t - M.b, scale = Math.min(fw / (x1 - x0), fh / (y1 - y0));
    const f = {x: M.l, y: M.t, w: fw, h: fh};
    const cx = (x0 + x1) / 2, cy = (y0 + y1) / 2, hx = fw / scale / 2, hy = fh / scale / 2;
    const xs = [cx - hx, cx + hx], ys = [cy - hy, cy + hy];
    axes(ctx, f, xs[0], xs[1], ys[0], ys[1], 6, 6);
    labels(ctx, f, model.title, "x [mm] (forward)", "y [mm] (up)");
    const X = x => f.x + (x - xs[0]) * scale, Y = y => f.y + f.h - (y - ys[0]) * scale;
    ctx.save(); ctx.beginPath(); ctx.rect(f.x, f.y, f.w, f.h); ctx.clip();
    const path = (x, y, color, width, cap) => {
      ctx.beginPath();
      for (let i = 0; i < x.length; i++) { if (i) ctx.lineTo(X(x[i]), Y(y[i])); else ctx.moveTo(X(x[i]), Y(y[i])); }
      ctx.strokeStyle = color; ctx.lineWidth = width; ctx.lineCap = cap; ctx.setLineDash([]); ctx.stroke();
    };
    const dot = (x, y, r, color) => { ctx.beginPath(); ctx.arc(X(x), Y(y), r, 0, 2 * Math.PI); ctx.fillStyle = color; ctx.fill(); };
    path([-500, 500], [0, 0], "#333", 1.5, "butt");
    const fr = model.frame, part = name => fr instanceof Map ? fr.get(name) : fr[name];
    if (part("sole")) {
      const sole = part("sole"), shank = part("shank"), ankle = part("ankle"), contact = part("contact"), force = part("force");
      path(get(sole, "x"), get(sole, "y"), "#1f77b4", 2.5, "butt");
      path(get(shank, "x"), get(shank, "y"), "#999", 6, "round");
      dot(get(ankle, "x")[0], get(ankle, "y")[0], 5, "#333");
      dot(get(contact, "x")[0], get(contact, "y")[0], 4, "#d62728");
      path([get(force, "x0")[0], get(force, "x1")[0]], [get(force, "y0")[0], get(force, "y1")[0]], "#d62728", 3, "butt");
    }
    ctx.restore();
  }
  const redraw = () => { if (!scheduled) { scheduled = true; requestAnimationFrame(draw); } };
  model.on(["frame", "title"], redraw);
  redraw();
  return canvas;
}
"""
"""The browser's side of :class:`Canvas`: the frame drawn in one animation frame."""


class Canvas(component.Component):
    """The animation's canvas: the browser draws the frame's geometry (:func:`frame`, in mm)."""

    frame = param.Dict(default={}, doc="the drawn geometry [mm]: sole, shank, ankle, contact, force")
    title = param.String(default="the stance")
    x_range = param.List(default=list(X_RANGE), constant=True, doc="[mm] the ground's x drawn at least")
    y_range = param.List(default=list(Y_RANGE), constant=True, doc="[mm] the height drawn at least")

    _esm = ESM


class Animation:
    """The animation's canvas and the frame it shows."""

    def __init__(self, width: int = 380, height: int = 300) -> None:
        self.layout = Canvas(width=width, height=height, margin=(5, 10))
        self.drawn: dict = {}

    def show(self, r: Result | None, k: int) -> None:
        """Draw frame ``k`` of the stance (nothing for None); a frame that is the one drawn is not
        sent again (at heel strike a change of most parameters leaves the frame as it is, and the
        browser need not paint it)."""
        if r is None:
            return
        f = frame(r, k)
        t = f.pop("text")
        title = f"t = {t['t'][0]:.3f} s   theta2 = {t['theta2'][0]:+.2f} deg   F_C = {t['force'][0]:.0f} N"
        changes = {}
        if not _same(self.drawn, f):
            self.drawn = f
            changes["frame"] = {name: {c: np.asarray(v, dtype=float) for c, v in part.items()} for name, part in f.items()}
        if title != self.layout.title:
            changes["title"] = title
        if changes:
            self.layout.param.update(**changes)

    @staticmethod
    def time(r: Result | None, k: int) -> float:
        """[s] The time of frame ``k``."""
        return 0.0 if r is None else float(r.time[step(r, k)])
