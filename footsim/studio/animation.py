"""The stance as an animation (Bokeh): the sole outline turned by the foot angle theta1 + theta2 and
sunk by the sole's deformation q1, the shank at the leg angle theta1, the contact point and the
contact force as a vector, the ankle angle theta2 written beside it.

    a = animation.Animation()
    a.show(result, k)          # frame k of FRAMES (the step k * (n - 1) / (FRAMES - 1))
    a.time(result, k)          # [s] the time of frame k, for the plots' cursor
    a.figure                   # the Bokeh figure

Ground frame: the ground is y = 0, the ankle at its height H(theta) - q1 (H the sole's support
function: the rigid sole's depth below the ankle at that foot angle, whose change is the rolling's
Delta q2). The sole rolls on the ground without slipping: the contact point on the ground moves
forward by the length of sole rolled over since heel strike, and the ankle with it (it starts
above x = 0).
"""
from __future__ import annotations

import math

import numpy as np
from bokeh.models import ColumnDataSource
from bokeh.plotting import figure

from footsim.model.simulation import Result
from footsim.studies.design_figures import sole_outline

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
    return drawn.keys() == data.keys() and all(np.array_equal(drawn[c], data[c]) for c in data)


class Animation:
    """The animated figure and its sources."""

    def __init__(self, width: int = 380, height: int = 300) -> None:
        self.sources = {name: ColumnDataSource({"x": [], "y": []}) for name in ("sole", "shank", "ankle", "contact")}
        self.sources["force"] = ColumnDataSource({"x0": [], "y0": [], "x1": [], "y1": []})
        fig = figure(title="the stance", width=width, height=height, x_range=(-110, 250), y_range=(-30, 300),
                     match_aspect=True, x_axis_label="x [mm] (forward)", y_axis_label="y [mm] (up)",
                     tools="", toolbar_location=None, name="animation")
        fig.line([-500, 500], [0, 0], color="#333", line_width=1.5)
        fig.line("x", "y", source=self.sources["sole"], line_width=2.5, color="#1f77b4")
        fig.line("x", "y", source=self.sources["shank"], line_width=6, color="#999", line_cap="round")
        fig.scatter("x", "y", source=self.sources["ankle"], marker="circle", size=10, color="#333")
        fig.scatter("x", "y", source=self.sources["contact"], marker="circle", size=8, color="#d62728")
        fig.segment("x0", "y0", "x1", "y1", source=self.sources["force"], line_width=3, color="#d62728")
        self.figure = fig

    def show(self, r: Result | None, k: int) -> None:
        """Draw frame ``k`` of the stance (nothing for None); a source whose data is that drawn is
        not sent again (at heel strike a change of most parameters leaves the frame as it is, and
        the browser need not paint it)."""
        if r is None:
            return
        f = frame(r, k)
        for name, data in f.items():
            if name in self.sources and not _same(self.sources[name].data, data):
                self.sources[name].data = data
        t = f["text"]
        self.figure.title.text = (f"t = {t['t'][0]:.3f} s   theta2 = {t['theta2'][0]:+.2f} deg   "
                                  f"F_C = {t['force'][0]:.0f} N")

    @staticmethod
    def time(r: Result | None, k: int) -> float:
        """[s] The time of frame ``k``."""
        return 0.0 if r is None else float(r.time[step(r, k)])
