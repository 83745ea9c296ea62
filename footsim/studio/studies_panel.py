"""The studies' tabs of the page: identify, survey and design in background jobs
(footsim.studio.jobs running footsim.studio.studies), each with a start and a cancel button, a
progress bar and its result; the live path (the sliders' simulations) never waits for them.

    panel = StudiesPanel(page_session, on_result, scheduler=None)
    panel.tabs          # [("identify", ...), ("survey", ...), ("design", ...)] for the page's Tabs
    panel.close()       # the tab closed: its jobs cancelled

identify fits the uploaded recording (the names to fit, their bounds, the body mass's standard
uncertainty and the fixed parameters known only to a standard uncertainty) and offers *use these
values*; survey shows the Sobol' total and first-order indices of the peak force as bars and the
peak force against the first varied parameter; design pins its result as a new baseline.
"""
from __future__ import annotations

from html import escape
from typing import Callable

import panel as pn
from bokeh.models import ColumnDataSource, FactorRange
from bokeh.plotting import figure

from footsim.errors import InputError
from footsim.fitting.coordinates import parse_bounds
from footsim.studio import jobs, studies
from footsim.studio.session import Session

POLL_MS = 250
"""How often a running job's progress is read."""
METRIC = "peak_contact_force_N"


def _lines(text: str) -> list[str]:
    return [x.strip() for x in text.replace(",", "\n").splitlines() if x.strip()]


class Study:
    """One study's start and cancel buttons, progress bar, status line and result area."""

    def __init__(self, kind: str, fields: list, arguments: Callable[[], dict], show: Callable[[dict], None],
                 runner: "StudiesPanel") -> None:
        self.kind, self.arguments, self.show_result, self.runner = kind, arguments, show, runner
        self.job: str | None = None
        self.start = pn.widgets.Button(name=f"run the {kind}", button_type="primary", width=140,
                                       css_classes=[f"start-{kind}"])
        self.cancel = pn.widgets.Button(name="cancel", width=90, disabled=True, css_classes=[f"cancel-{kind}"])
        self.progress = pn.indicators.Progress(value=0, max=1000, width=300, bar_color="primary")
        self.status = pn.pane.HTML("", width=600, css_classes=[f"status-{kind}"])
        self.result = pn.Column()
        self.start.on_click(lambda e: self._start())
        self.cancel.on_click(lambda e: self._cancel())
        self.layout = pn.Column(*fields, pn.Row(self.start, self.cancel, self.progress), self.status, self.result)

    def _say(self, text: str, state: str) -> None:
        self.status.object = f'<div id="status-{self.kind}" data-state="{state}">{escape(text)}</div>'

    def _start(self) -> None:
        try:
            arguments = self.arguments()
            self.job = self.runner.jobs.start(self.kind, arguments)
        except (InputError, jobs.JobError) as exc:
            self._say(f"error: {exc.render() if isinstance(exc, InputError) else exc}", "error")
            return
        self.start.disabled, self.cancel.disabled, self.progress.value = True, False, 0
        self._say("starting", "running")
        self.runner.watch()

    def _cancel(self) -> None:
        if self.job is not None:
            self.runner.jobs.cancel(self.job)
            self.poll()

    def poll(self) -> bool:
        """Read the job's progress; show its result once done. Whether it still runs."""
        if self.job is None:
            return False
        st = self.runner.jobs.status(self.job)
        self.progress.value = int(1000 * st.fraction)
        if st.state == "running":
            self._say(f"{st.message} ({st.elapsed_s:.1f} s)", "running")
            return True
        self.start.disabled, self.cancel.disabled = False, True
        if st.state == "done":
            self._say(f"done in {st.elapsed_s:.1f} s", "done")
            self.show_result(self.runner.jobs.result(self.job))
        else:
            self._say(f"{st.state}: {st.error}" if st.error else st.state, st.state)
        self.job = None
        return False


class StudiesPanel:
    """The three studies of one tab, their jobs and the polling of their progress."""

    def __init__(self, session: Session, on_result: Callable[[], None], scheduler: str | None = None) -> None:
        self.session, self.on_result, self.scheduler = session, on_result, scheduler
        self.jobs = jobs.Jobs()
        self._callback = None
        self.studies: list[Study] = []       # each built when its tab is first shown
        builders = {"identify": self._identify, "survey": self._survey, "design": self._design}
        self.tabs = [(kind, pn.param.ParamFunction(lambda b=b: self._built(b), lazy=True))
                     for kind, b in builders.items()]

    def _built(self, builder: Callable[[], Study]) -> pn.viewable.Viewable:
        study = builder()
        self.studies.append(study)
        return study.layout

    def watch(self) -> None:
        """Poll the running jobs until none runs."""
        if self._callback is None:
            self._callback = pn.state.add_periodic_callback(self._poll, period=POLL_MS)

    def _poll(self) -> None:
        running = [s.poll() for s in self.studies]
        if not any(running) and self._callback is not None:
            self._callback.stop()
            self._callback = None

    def close(self) -> None:
        """Cancel every job of the tab."""
        self.jobs.close()

    def _base(self) -> dict:
        return {"params": dict(self.session.good)}

    def _recording(self) -> dict:
        o = self.session.options
        return {k: getattr(o, k) for k in ("stance", "mass", "side", "time_col", "force_col", "contra_col")
                if getattr(o, k) is not None}

    # --- identify ----------------------------------------------------------------------------------

    def _identify(self) -> Study:
        fit = pn.widgets.TextInput(name="parameters to fit", value="E, K_T, K_theta, zeta", width=300,
                                   css_classes=["identify-fit"])
        bounds = pn.widgets.TextInput(name="bounds NAME=LO:HI (SI; empty: the defaults)", value="", width=360)
        mass_sd = pn.widgets.TextInput(name="body mass's standard uncertainty [kg] (empty: 1 % of a given mass, "
                                            "2 % of an estimated one)", value="", width=300,
                                       css_classes=["identify-mass-sd"])
        uncertain = pn.widgets.TextInput(name="fixed parameters known to NAME=VALUE:SD (SI units, e.g. m_p=1.2:0.2)",
                                         value="", width=360, css_classes=["identify-uncertain"])
        area = pn.Column()

        def arguments() -> dict:
            b = parse_bounds(_lines(bounds.value))
            sd, known = studies.mass_sd(mass_sd.value), studies.uncertain(_lines(uncertain.value))
            if self.session.upload is None:
                raise InputError("identify: upload a recording first (the case 'file')")
            stance = self.session.options.stance
            return {**self._base(), **self._recording(), "recording": str(self.session.upload.path),
                    "fit": _lines(fit.value), "bounds": {k: list(v) for k, v in b.items()},
                    "stance": stance if stance is not None else "all",
                    **({"mass_sd": sd} if sd is not None else {}), **({"uncertain": known} if known else {})}

        def show(out: dict) -> None:
            rows = "".join(f"<tr><td>{escape(n)}</td><td>{v:.5g}</td><td>{escape(out['units'].get(n, ''))}</td>"
                           f"<td>{'' if not out['intervals'].get(n) else '%.4g to %.4g' % tuple(out['intervals'][n])}</td></tr>"
                           for n, v in out["values"].items())
            table = pn.pane.HTML(f'<table class="summary" id="identified"><tr><th>parameter</th><th>fitted</th>'
                                 f'<th>unit</th><th>95 % interval</th></tr>{rows}</table><p>R&sup2; = {out["r2"]:.4f}</p>'
                                 + "".join(f'<div class="studio-warning">warning: {escape(w)}</div>'
                                           for w in out["warnings"]))
            fig = figure(title="the fit", width=520, height=260, x_axis_label="time since heel strike [s]",
                         y_axis_label="vertical force [N]", tools="pan,wheel_zoom,reset,save")
            for k, c in enumerate(out["fit"]):
                fig.scatter(c["time_s"], c["measured_N"], size=3, color="#999",
                            legend_label="measured" if k == 0 else None)
                fig.line(c["model_time_s"], c["model_N"], color="#1f77b4", line_width=2,
                         legend_label="model" if k == 0 else None)
            use = pn.widgets.Button(name="use these values", button_type="success", css_classes=["use-identified"])
            use.on_click(lambda e: self._use(out["values"]))
            area.objects = [table, pn.pane.Bokeh(fig), use]

        return Study("identify", [pn.pane.Markdown("Fits the uploaded recording's stances (case *file*) with "
                                                   "its recording options; the other parameters are the design's."),
                                  pn.Row(fit, bounds), pn.Row(mass_sd, uncertain), area], arguments, show, self)

    def _use(self, values: dict) -> None:
        self.session.use(values)
        self.on_result()

    # --- survey ------------------------------------------------------------------------------------

    def _survey(self) -> Study:
        vary = pn.widgets.TextAreaInput(name="vary NAME=LO:HI[:log], one a line", value="E=1e6:1e7:log\nK_T=1e5:5e5",
                                        width=300, height=80, css_classes=["survey-vary"])
        samples = pn.widgets.IntInput(name="samples (saltelli: a power of 2)", value=64, start=1, width=200,
                                      css_classes=["survey-samples"])
        method = pn.widgets.Select(name="method", options=["saltelli", "sobol", "lhs", "grid"], value="saltelli",
                                   width=120)
        area = pn.Column()

        def arguments() -> dict:
            s = self.session
            where = ({"inputs": str(s.upload.path), **self._recording()} if s.case == "file" and s.upload
                     else {"case": s.case if s.case != "file" else "walk"})
            return {**self._base(), **where, "vary": _lines(vary.value), "samples": int(samples.value),
                    "method": method.value, **({"scheduler": self.scheduler} if self.scheduler else {})}

        def show(out: dict) -> None:
            children = [pn.pane.HTML(f"<pre>{escape(out['table'])}</pre>")]
            indices = (out.get("indices") or {}).get(METRIC)
            if indices:
                names = out["names"]
                factors = [(n, k) for n in names for k in ("S1", "ST")]
                src = ColumnDataSource({"x": factors, "top": [indices[k][n] for n, k in factors],
                                        "color": ["#1f77b4" if k == "S1" else "#ff7f0e" for _, k in factors]})
                bars = figure(title="Sobol' indices of the peak contact force (S1 first order, ST total)",
                              x_range=FactorRange(*factors), width=520, height=260, y_axis_label="index [-]",
                              tools="save", name="sobol")
                bars.vbar(x="x", top="top", color="color", width=0.8, source=src)
                children.append(pn.pane.Bokeh(bars))
            elif out.get("indices_error"):
                children.append(pn.pane.HTML(f"<p>no indices: {escape(out['indices_error'])}</p>"))
            first = out["names"][0]
            scatter = figure(title=f"peak contact force against {first}", width=520, height=260,
                             x_axis_label=f"{first} [{out['units'][first]}]", y_axis_label="peak contact force [N]",
                             x_axis_type="log" if out["log"][first] else "linear", tools="pan,wheel_zoom,reset,save")
            scatter.scatter(out["X"][first], out["metrics"][METRIC], size=4, alpha=0.6)
            children.append(pn.pane.Bokeh(scatter))
            area.objects = children

        return Study("survey", [pn.pane.Markdown("Surveys the case in view (or the uploaded stance) around the "
                                                "design, as `footsim survey`."),
                                pn.Row(vary, pn.Column(samples, method)), area], arguments, show, self)

    # --- design ------------------------------------------------------------------------------------

    def _design(self) -> Study:
        vary = pn.widgets.TextInput(name="design variables NAME[=LO:HI] (empty: the default)", value="", width=360,
                                    css_classes=["design-vary"])
        objective = pn.widgets.TextInput(name="objective", value="walk", width=160)
        constraints = pn.widgets.TextInput(name="constraints [CASE.]NAME=LO:HI|off (empty: the default)", value="",
                                           width=360)
        maxiter = pn.widgets.IntInput(name="generations at most", value=30, start=1, width=140,
                                      css_classes=["design-maxiter"])
        popsize = pn.widgets.IntInput(name="population per variable", value=8, start=1, width=160,
                                      css_classes=["design-popsize"])
        area = pn.Column()

        def arguments() -> dict:
            return {**self._base(), "vary": _lines(vary.value), "objective": objective.value.strip() or "walk",
                    "constraints": _lines(constraints.value), "maxiter": int(maxiter.value),
                    "popsize": int(popsize.value)}

        def show(out: dict) -> None:
            try:
                b = self.session.pin_values(f"design {len(self.session.baselines) + 1}", out["values"])
                pinned = f"pinned as {b.label}"
            except InputError as exc:
                pinned = f"not pinned: {exc}"
            active = ", ".join(out["active_constraints"]) or "none"
            area.objects = [pn.pane.HTML(f'<p id="design-result">{"feasible" if out["feasible"] else "NOT feasible"}'
                                         f' after {out["generations"]} generations; active constraints: '
                                         f'{escape(active)}; {escape(pinned)}</p>')]
            self.on_result()

        return Study("design", [pn.pane.Markdown("`footsim design`'s optimisation from the design in view; its "
                                                "result becomes a baseline."),
                                pn.Row(vary, objective), constraints, pn.Row(maxiter, popsize), area],
                     arguments, show, self)
