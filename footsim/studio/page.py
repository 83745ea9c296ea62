"""One tab's page: the panels of the studio wired to its :class:`~footsim.studio.session.Session`.

    page = Page(preset=None)        # a new session on the embedded preset (built before its tab exists)
    page.serve(pn.state.curdoc)     # the Panel layout the server sends to this tab

Every change re-simulates at once (one compiled call) and redraws the plots, the table, the
animation's frame and, when the sole changed, its drawing, in one batch of the Bokeh document.
"""
from __future__ import annotations

import io
from contextlib import nullcontext
from html import escape
from pathlib import Path

import panel as pn

from footsim.errors import InputError
from footsim.model.sole import check_sole
from footsim.studio import export, knobs, markup, table, uploads
from footsim.studio.animation import FRAMES, Animation
from footsim.studio.parameters_panel import Control, ParametersPanel, text
from footsim.studio.plots import Plots
from footsim.studio.session import ARCS, CASES, Session
from footsim.studio.sole_drawing import SoleDrawing, dragged, handle_points

CSS = """
.studio-error {color: #8a1010; background: #fbe3e3; padding: 4px 8px; border-radius: 4px; font-family: monospace}
.studio-warning {color: #6b4a00; background: #fff4d6; padding: 2px 8px; border-radius: 4px; font-size: 12px}
"""


class Page:
    """The widgets, figures and callbacks of one tab."""

    def __init__(self, preset: Path | None = None, scheduler: str | None = None) -> None:
        self.session = Session(preset)
        self.scheduler = scheduler
        self.doc = None                               # the tab's Bokeh document, once served
        self.frame = 0
        self._drawn_sole: dict[str, float] = {}
        self._pending: dict[str, float | str] = {}
        self._scheduled = False
        s = self.session
        self.plots = Plots()
        self.animation = Animation()
        self.sole: SoleDrawing | None = None          # the sole tab, built when first shown
        self.parameters = ParametersPanel(s.candidate, self._set, self._reset)
        self.message = markup.HTML("", width=900, margin=(0, 10))
        self.table = markup.HTML("", width=480)
        self.case = pn.widgets.RadioButtonGroup(name="case", options=list(CASES), value=s.case,
                                                button_type="primary", css_classes=["case"])
        self.case.param.watch(lambda e: self._run(lambda: s.set_case(e.new)), "value")
        self.sole_controls: dict[str, Control] = {}
        self.arcs: dict[str, pn.widgets.TextInput] = {}
        self.player = pn.widgets.Player(name="time", start=0, end=FRAMES - 1, value=0, interval=60, loop_policy="loop",
                                        width=380, show_loop_controls=False, css_classes=["player"])
        self.player.param.watch(self._frame, "value")
        self.layout = self._layout()
        self.refresh()

    def serve(self, doc) -> pn.viewable.Viewable:
        """The layout for the tab of the Bokeh document ``doc`` (None: no tab), whose end cancels
        the page's jobs and removes its upload."""
        self.doc = doc
        if doc is not None:
            doc.on_session_destroyed(lambda context: self.close())
        return self.layout

    def _hold(self):
        """One batch of the tab's document for the changes inside (nothing before it is served: a
        page built ahead, in another thread, must not hold the document of a tab in view)."""
        return pn.io.hold(self.doc) if self.doc is not None else nullcontext()

    def close(self) -> None:
        """The tab closed: its jobs cancelled, its upload removed."""
        self.studies.close()
        self.session.close()

    # --- the layout ------------------------------------------------------------------------------

    def _layout(self) -> pn.viewable.Viewable:
        s = self.session
        pin = pn.widgets.Button(name="pin as baseline", button_type="success", width=150, css_classes=["pin"])
        pin.on_click(lambda e: self._pin())
        clear = pn.widgets.Button(name="clear baselines", width=130)
        clear.on_click(lambda e: self._clear())
        upload = pn.widgets.FileInput(accept=",".join(uploads.KINDS), multiple=False, css_classes=["upload"])
        upload.param.watch(lambda e: self._upload(upload.filename, e.new), "value")
        options = self._recording_options()
        downloads = pn.Row(
            pn.widgets.FileDownload(callback=lambda: io.StringIO(export.preset_toml(s)), filename="design.toml",
                                    label="preset TOML", button_type="primary", css_classes=["download-toml"], width=130),
            pn.widgets.FileDownload(callback=lambda: io.StringIO(export.stance_csv(s.result)), filename="stance.csv",
                                    label="stance CSV", css_classes=["download-csv"], width=120),
            pn.widgets.FileDownload(callback=lambda: io.BytesIO(export.figure(s, "png")), filename="plots.png",
                                    label="plots PNG", css_classes=["download-png"], width=110),
            pn.widgets.FileDownload(callback=lambda: io.BytesIO(export.figure(s, "svg")), filename="plots.svg",
                                    label="plots SVG", css_classes=["download-svg"], width=110))
        header = pn.Column(
            pn.pane.HTML(f"<h2 style='margin:4px 0'>footsim studio</h2><span>preset {escape(s.preset_name)}: "
                         "every change re-simulates the stance</span>"),
            pn.Row(self.case, pn.Column("**or upload** a recording / inputs table (CSV, .mot, .sto, C3D; "
                                        f"at most {uploads.LIMIT_BYTES // 2**20} MiB)", upload, width=420)),
            self.message)
        compare = pn.Row(pin, clear)
        studies = self._studies()
        main = pn.Column(self.plots.layout, pn.Row(self.table, pn.Column(self.animation.layout, self.player)),
                         compare, downloads)
        recording = pn.Column("The options of the uploaded recording, as `footsim simulate --inputs` takes them "
                              "(empty: the default).", options)
        tabs = pn.Tabs(("results", main), ("sole", pn.param.ParamFunction(lambda: self._sole_tab(), lazy=True)),
                       ("recording options", recording), *studies, dynamic=True)
        return pn.Column(header, pn.Row(self.parameters.layout, tabs), stylesheets=[CSS])

    def _sole_tab(self) -> pn.viewable.Viewable:
        """The sole's drawing, its design variables and the arcs as numbers (built when first shown)."""
        s = self.session
        self.sole = SoleDrawing()
        self.sole.handles.on_change("data", self._dragged)
        self.sole_controls = {n: Control(knobs.knob(n), s.candidate()[n], self._set_sole) for n in knobs.SOLE}
        self.arcs = {n: pn.widgets.TextInput(name=n, value="", width=92, css_classes=[f"arc-{n}"]) for n in ARCS}
        for n, w in self.arcs.items():
            w.param.watch(lambda e, n=n: self._set_arc(n, e.new), "value")
        rejoin = pn.widgets.Button(name="re-join tangentially", width=160)
        rejoin.on_click(lambda e: self._run(lambda: s.set_sole({}, rejoin=True)))
        self._drawn_sole = {}
        self._draw_sole()
        arcs = pn.Column("**the arcs as numbers** [m, rad], not re-joined: a sole that does not meet or is not "
                         "convex is shown with the reason and not simulated", pn.GridBox(*self.arcs.values(), ncols=5),
                         rejoin, width=520)
        return pn.Row(pn.Column(pn.pane.Bokeh(self.sole.figure), *(c.layout for c in self.sole_controls.values())),
                      arcs)

    def _recording_options(self) -> pn.viewable.Viewable:
        widgets = {
            "stance": pn.widgets.IntInput(name="stance (1-based)", value=None, start=1, width=120),
            "mass": pn.widgets.FloatInput(name="body mass [kg]", value=None, start=0.0, width=120),
            "side": pn.widgets.Select(name="side", options=["", "left", "right"], value="", width=100),
            "time_col": pn.widgets.TextInput(name="time column", value="", width=120),
            "force_col": pn.widgets.TextInput(name="force column", value="", width=120),
            "contra_col": pn.widgets.TextInput(name="other side's column", value="", width=140),
        }
        for name, w in widgets.items():
            w.param.watch(lambda e, n=name: self._run(lambda: self.session.set_options(**{n: e.new or None})), "value")
        return pn.Row(*widgets.values())

    def _studies(self) -> list[tuple[str, pn.viewable.Viewable]]:
        """The studies' tabs (identify, survey, design: footsim.studio.studies_panel)."""
        from footsim.studio.studies_panel import StudiesPanel
        self.studies = StudiesPanel(self.session, self.refresh, self.scheduler)
        return self.studies.tabs

    # --- changes ---------------------------------------------------------------------------------

    def _run(self, change) -> None:
        change()
        self.refresh()

    def _set(self, name: str, value: float | str) -> None:
        """A parameter's change; the changes that arrive together (a dragged slider's) are simulated
        once, with the latest values, at the document's next tick."""
        self._pending[name] = value
        doc = self.doc
        if doc is None or doc.session_context is None:
            self._flush()
        elif not self._scheduled:
            self._scheduled = True
            doc.add_next_tick_callback(self._flush)

    def _flush(self) -> None:
        self._scheduled = False
        pending, self._pending = self._pending, {}
        if pending:
            self.session.overrides.update(pending)
            self._run(self.session.update)

    def _set_sole(self, name: str, value: float | str) -> None:
        if isinstance(value, str):
            self._run(lambda: self.session.set(name, value))
        else:
            self._run(lambda: self.session.set_sole({name: value}))

    def _set_arc(self, name: str, raw: str) -> None:
        if self._drawn_sole.get(name) is not None and raw == text(self._drawn_sole[name]):
            return
        try:
            value = float(raw)
        except ValueError:
            self._run(lambda: self.session.set(name, raw.strip()))
            return
        self._run(lambda: self.session.set_sole({name: value}, rejoin=False))

    def _reset(self) -> None:
        self.session.reset()
        self.parameters.show(self.session.candidate())
        self.refresh()

    def _pin(self) -> None:
        try:
            self.session.pin()
        except InputError as exc:
            self.session.error = exc.render()
        self.refresh()

    def _clear(self) -> None:
        self.session.baselines.clear()
        self.refresh()

    def _upload(self, filename: str | None, data: bytes | None) -> None:
        if not data:
            return
        try:
            upload = uploads.save(filename or "upload", data)
        except InputError as exc:
            self.session.error = exc.render()
            self.refresh()
            return
        self.session.use_upload(upload)
        self.case.value = "file"
        self.refresh()

    def _dragged(self, attr, old, new) -> None:
        values = self.session.candidate()
        drawn = handle_points(values)
        for i, name in enumerate(new.get("name", [])):
            if i < len(drawn["x"]) and (abs(new["x"][i] - drawn["x"][i]) > 1e-9 or abs(new["y"][i] - drawn["y"][i]) > 1e-9):
                self._run(lambda: self.session.set_sole(dragged(values, name, new["x"][i], new["y"][i])))
                return

    def _frame(self, event) -> None:
        self.frame = int(event.new)
        r = self.session.result
        with self._hold():
            self.animation.show(r, self.frame)
            self.plots.cursor(self.animation.time(r, self.frame))

    # --- drawing ---------------------------------------------------------------------------------

    def refresh(self) -> None:
        """Redraw from the session: result, baselines, table, message, sole, animation frame."""
        s = self.session
        with self._hold():
            self.plots.show(s.result)
            self.plots.show_baselines([b.result for b in s.baselines])
            self.table.object = table.html(s)
            self.animation.show(s.result, self.frame)
            self.message.object = self._message()
            self._draw_sole()

    def _draw_sole(self) -> None:
        """Redraw the sole and its numbers if it changed (and its tab was built)."""
        candidate = self.session.candidate()
        arcs = {n: candidate[n] for n in ARCS}
        if self.sole is None or arcs == self._drawn_sole:
            return
        self._drawn_sole = arcs
        self.sole.show(candidate, check_sole(candidate))
        for n, w in self.arcs.items():
            w.value = text(arcs[n])
        for n, c in self.sole_controls.items():
            c.show(candidate[n])

    def _message(self) -> str:
        s = self.session
        lines = []
        if s.error:
            lines.append(f'<div class="studio-error" id="studio-error">error: {escape(s.error)}'
                         f'{" (the plots show the last good result)" if s.result is not None else ""}</div>')
        problems = s.sole_problems()
        if problems:
            lines.append(f'<div class="studio-error" id="sole-problem">not a sole, not simulated: '
                         f'{escape(problems[0])}</div>')
        lines += [f'<div class="studio-warning">warning: {escape(w)}</div>' for w in s.warnings]
        for b in s.baselines:
            if b.error:
                lines.append(f'<div class="studio-warning">{escape(b.label)}: {escape(b.error)}</div>')
        if not lines:
            lines.append('<div id="studio-ok" style="color:#125c12">simulated</div>')
        return "".join(lines)
