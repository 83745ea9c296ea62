"""The parameters panel: a slider and a number field for every continuous parameter (its unit and
physical range, footsim.studio.knobs), a menu for each discrete choice, and a reset.

    panel = ParametersPanel(session.candidate, on_change, on_reset)   # on_change(name, value) after a change
    panel.layout                                     # the Panel column
    panel.show(session.candidate())                  # the widgets set to a design (no callbacks)

A group's widgets are built when its tab is first shown (a page loads faster).

A slider moves in the log of the value where the range spans decades; its value is rounded to four
significant digits, the number field shows it exactly (the number simulated). Whatever is typed in
a number field goes to the session as text, as ``--set NAME=TEXT`` would.
"""
from __future__ import annotations

import math
from typing import Callable

import panel as pn

from footsim.model import params
from footsim.model.preset_file import table_of
from footsim.studio import knobs
from footsim.studio.knobs import Knob

STEPS = 400
"""Positions of a slider over its range."""
FIRST = ("ankle", "contact", "masses", "stance")
"""The order of the preset's tables on the panel: the foot's own first."""


def text(v: float) -> str:
    """A value as the number field shows it (exactly, as Python reads it back)."""
    return repr(float(v))


def rounded(v: float) -> float:
    """A slider's value to four significant digits."""
    return float(f"{v:.4g}")


class Slider(pn.widgets.FloatSlider):
    """A slider whose changes the server handles at once: Panel waits 50 ms for more changes of a
    widget before it handles one (half the latency goal, docs/studio.md); the page gathers the
    changes that arrive together itself (:meth:`footsim.studio.page.Page._set`). Its
    ``value_throttled`` (the value once the handle is released, which the browser sends with each
    key press) is not followed on the server: the page uses ``value``, and each change is one event
    of Panel's instead of two."""

    _debounce = 0

    @property
    def _linked_properties(self) -> tuple[str, ...]:
        return tuple(p for p in super()._linked_properties if p != "value_throttled")


class Field(pn.widgets.TextInput):
    """A number field whose changes the server handles at once (as :class:`Slider`)."""

    _debounce = 0


class Control:
    """A slider and a number field for one :class:`Knob`."""

    def __init__(self, k: Knob, value: float, on_change: Callable[[str, float | str], None]) -> None:
        self.knob, self.on_change, self._quiet = k, on_change, False
        lo, hi = self._z(k.lower), self._z(k.upper)
        self.slider = Slider(name=f"{k.name} [{k.unit}]", start=lo, end=hi, step=(hi - lo) / STEPS,
                                             value=self._clip(value), show_value=False, width=190,
                                             css_classes=[f"slider-{k.name}"], margin=(2, 5))
        self.field = Field(value=text(value), width=105, css_classes=[f"field-{k.name}"],
                                          margin=(18, 5, 2, 5))
        self.slider.param.watch(self._slid, "value")
        self.field.param.watch(self._typed, "value")
        range_text = f"{k.lower:g} to {k.upper:g} {k.unit}"
        self.slider.description = f"{k.description}; range {range_text}"
        self.layout = pn.Row(self.slider, self.field)

    def _z(self, v: float) -> float:
        return math.log10(v) if self.knob.log else v

    def _clip(self, v: float) -> float:
        lo, hi = self._z(self.knob.lower), self._z(self.knob.upper)
        if math.isnan(v) or (self.knob.log and v <= 0):
            return lo
        return min(max(self._z(v) if math.isfinite(v) else hi, lo), hi)

    def show(self, v: float) -> None:
        """Set both widgets to ``v`` without a change."""
        self._quiet = True
        try:
            self.slider.value = self._clip(v)
            self.field.value = text(v)
        finally:
            self._quiet = False

    def _slid(self, event) -> None:
        if self._quiet:
            return
        v = rounded(10 ** event.new if self.knob.log else event.new)
        self._quiet = True
        try:
            self.field.value = text(v)
        finally:
            self._quiet = False
        self.on_change(self.knob.name, v)

    def _typed(self, event) -> None:
        if self._quiet:
            return
        raw = event.new.strip()
        try:
            v = float(raw)
        except ValueError:
            self.on_change(self.knob.name, raw)
            return
        self._quiet = True
        try:
            self.slider.value = self._clip(v)
        finally:
            self._quiet = False
        self.on_change(self.knob.name, v)


class ParametersPanel:
    """Every parameter of the preset but the sole's arcs, grouped by the preset's tables."""

    def __init__(self, current: Callable[[], dict[str, float]], on_change: Callable[[str, float | str], None],
                 on_reset: Callable[[], None]) -> None:
        self.current, self.on_change, self._quiet = current, on_change, False
        self.controls: dict[str, Control] = {}     # built with their tab, when it is first shown
        self.menus: dict[str, pn.widgets.Select] = {}
        self.spheres: pn.widgets.IntInput | None = None
        self.reset = pn.widgets.Button(name="reset to the preset", button_type="warning", width=160,
                                       css_classes=["reset"])
        self.reset.on_click(lambda e: on_reset())
        groups: dict[str, list[Knob]] = {}
        for k in knobs.continuous(list(current())):
            groups.setdefault(table_of(k.name), []).append(k)
        order = sorted(groups, key=lambda t: FIRST.index(t) if t in FIRST else len(FIRST))
        tabs = [(table, self._group(groups[table]) if i == 0 else
                 pn.param.ParamFunction(lambda ks=groups[table]: self._group(ks), lazy=True))
                for i, table in enumerate(order)]
        tabs.append(("choices", pn.param.ParamFunction(lambda: self._choices(), lazy=True)))
        self.layout = pn.Column(self.reset, pn.Tabs(*tabs, dynamic=True, width=330), width=340)

    def _group(self, group: list[Knob]) -> pn.Column:
        values = self.current()
        for k in group:
            self.controls[k.name] = Control(k, values[k.name], self.on_change)
        return pn.Column(*(self.controls[k.name].layout for k in group))

    def _choices(self) -> pn.Column:
        values = self.current()
        for name, names in knobs.CHOICES.items():
            menu = pn.widgets.Select(name=name, options=list(names), value=names[int(values[name])], width=150,
                                     css_classes=[f"menu-{name}"])
            menu.param.watch(lambda e, n=name: self._quiet or self.on_change(n, e.new), "value")
            self.menus[name] = menu
        self.spheres = pn.widgets.IntInput(name="n_spheres [-] (0: continuous)", value=int(values["n_spheres"]),
                                           start=0, end=50, width=150)
        self.spheres.param.watch(lambda e: self._quiet or self.on_change("n_spheres", float(e.new)), "value")
        return pn.Column(*self.menus.values(), self.spheres)

    def show(self, values: dict[str, float]) -> None:
        """Set the widgets built so far to ``values`` (after a reset); the others are built with them."""
        for name, c in self.controls.items():
            c.show(values[name])
        self._quiet = True
        try:
            for name, menu in self.menus.items():
                menu.value = params.CHOICES[name][int(values[name])]
            if self.spheres is not None:
                self.spheres.value = int(values["n_spheres"])
        finally:
            self._quiet = False
