"""One browser tab's state: the design (a preset with the page's changes), the case, the last good
result, the message of the last bad input, and the pinned baselines. No web framework here.

    s = Session()                        # the embedded preset; Session(Path("my_foot.toml"))
    s.set("K_T", 4e5)                    # re-simulates; s.result, s.error, s.warnings
    s.set("K_T", -1.0)                   # s.error: the command line's line; s.result stays
    s.set_sole({"arc2_R": 0.3})          # re-joined tangentially as footsim design does
    s.pin()                              # a baseline: s.baselines[-1].result
    s.values()                           # the checked parameters (InputError when bad)

Errors are the command line's one line (``--set K_T: parameter K_T = -1 N/m must be positive``):
every change is a ``--set NAME=VALUE`` on the preset, checked by footsim.model.params.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from footsim.errors import DivergenceError, InputError
from footsim.model import params, simulation
from footsim.model.simulation import Result
from footsim.model.sole import check_sole
from footsim.recordings import stance_file
from footsim.recordings.options import RecordingOptions
from footsim.studies.design_space import place_sole
from footsim.studio.uploads import Upload

CASES = (*simulation.CASES, "file")
"""The paper's cases, or ``file``: the uploaded recording or inputs table."""
MAX_BASELINES = 5
"""Baselines a page holds at once (each is a dashed line on every plot and a column of the table)."""
ARCS = tuple(f"arc{i}_{k}" for i in range(1, 4) for k in ("cx", "cy", "R", "phi_a", "phi_b"))


@dataclass
class Baseline:
    """A pinned design: its parameters and its results for the case in view (``walk``: the walk's,
    kept for the impact case's comparison with the paper)."""

    label: str
    values: dict[str, float]
    result: Result | None = None
    walk: Result | None = None
    error: str | None = None
    context: tuple = ()


@dataclass
class Session:
    """The state of one page: see the module's docstring."""

    preset_path: Path | None = None
    overrides: dict[str, float | str] = field(default_factory=dict)
    case: str = "walk"
    upload: Upload | None = None
    options: RecordingOptions = field(default_factory=RecordingOptions)
    result: Result | None = None
    walk: Result | None = None
    error: str | None = None
    warnings: list[str] = field(default_factory=list)
    baselines: list[Baseline] = field(default_factory=list)
    good: dict[str, float] = field(default_factory=dict)
    """The checked parameters of the last good result (what the page exports)."""

    def __post_init__(self) -> None:
        self.preset = params.load(self.preset_path)
        self.update()

    @property
    def preset_name(self) -> str:
        return self.preset_path.name if self.preset_path else "paper.toml"

    def candidate(self) -> dict[str, float]:
        """The preset with the page's changes, unchecked (what the page shows, even when it is bad)."""
        out = dict(self.preset)
        for name, v in self.overrides.items():
            try:
                out[name] = float(params.CHOICES[name].index(v)) if name in params.CHOICES and isinstance(v, str) \
                    else float(v)
            except ValueError:
                pass    # a text that is no number: shown in the message, the preset's value drawn
        return out

    def values(self) -> dict[str, float]:
        """The checked parameters: the preset with every change applied as ``--set NAME=VALUE``.

        Raises
        ------
        InputError
            The first bad change, as footsim simulate names it.
        """
        sets = [f"{n}={v if isinstance(v, str) else repr(float(v))}" for n, v in self.overrides.items()]
        return params.apply(self.preset, sets, str(self.preset_path or params.PRESET))

    def sole_problems(self) -> list[str]:
        """Why the sole in view is not one (empty: it is convex and continuous): footsim.model.sole.check_sole."""
        return check_sole(self.candidate())

    # --- changes: each re-simulates and returns whether the result is new -------------------------

    def set(self, name: str, value: float | str) -> bool:
        """One parameter [SI] (a choice by name)."""
        self.overrides[name] = value
        return self.update()

    def set_sole(self, changes: dict[str, float], rejoin: bool = True) -> bool:
        """Arc numbers [m, rad]; ``rejoin``: the mid-foot arc at the preset's ankle height and the heel
        and toe arcs moved to meet it tangentially (footsim.studies.design_space.place_sole)."""
        v = dict(self.candidate(), **changes)
        if rejoin:
            v = place_sole(v, self.preset)
        self.overrides.update({n: v[n] for n in ARCS if v[n] != self.preset[n] or n in self.overrides})
        return self.update()

    def reset(self) -> bool:
        """Back to the preset (the case, the upload and the baselines stay)."""
        self.overrides.clear()
        return self.update()

    def set_case(self, case: str) -> bool:
        """A case of :data:`CASES` (``file`` needs an upload)."""
        if case not in CASES:
            raise ValueError(f"unknown case {case!r}")
        self.case = case
        return self.update()

    def use_upload(self, upload: Upload) -> bool:
        """Simulate the stance of an uploaded file (the previous upload removed)."""
        self.drop_upload()
        self.upload, self.case = upload, "file"
        return self.update()

    def drop_upload(self) -> None:
        """Remove the uploaded file, if any."""
        if self.upload is not None:
            self.upload.remove()
            self.upload = None

    def set_options(self, **options) -> bool:
        """The recording's options (stance, mass, side, time_col, force_col, contra_col), as simulate --inputs."""
        try:
            self.options = RecordingOptions(**{**self.options.__dict__, **options}).checked()
        except InputError as exc:
            self.error = exc.render()
            return False
        return self.update()

    def pin(self) -> Baseline:
        """The current design as a new baseline (refused while the design is bad)."""
        if self.error is not None or self.result is None:
            raise InputError(f"nothing to pin: {self.error or 'no result yet'}")
        if len(self.baselines) >= MAX_BASELINES:
            raise InputError(f"at most {MAX_BASELINES} baselines: clear them to pin more")
        b = Baseline(f"baseline {len(self.baselines) + 1}", dict(self.good), self.result, self.walk,
                     context=self._context())
        self.baselines.append(b)
        return b

    def pin_values(self, label: str, values: dict[str, float]) -> Baseline:
        """A complete parameter set (e.g. a design study's result) as a new baseline, simulated for
        the case in view.

        Raises
        ------
        InputError
            :data:`MAX_BASELINES` baselines already, or the values are not a valid preset.
        """
        if len(self.baselines) >= MAX_BASELINES:
            raise InputError(f"at most {MAX_BASELINES} baselines: clear them to pin more")
        b = Baseline(label, params.apply(values, [], label))
        self.baselines.append(b)
        self._update_baselines()
        return b

    def use(self, values: dict[str, float]) -> bool:
        """Set several parameters at once (e.g. an identification's fitted values) [SI]."""
        self.overrides.update({n: float(v) for n, v in values.items()})
        return self.update()

    def close(self) -> None:
        """The page closed: its upload removed."""
        self.drop_upload()

    # --- simulation ------------------------------------------------------------------------------

    def update(self) -> bool:
        """Simulate the design in view; on bad input keep the last good result and set :attr:`error`."""
        try:
            values = self.values()
            self.result, self.walk, self.warnings = self._simulate(values)
        except (InputError, DivergenceError) as exc:
            self.error = exc.render() if isinstance(exc, InputError) else str(exc)
            return False
        self.error, self.good = None, values
        self._update_baselines()
        return True

    def _context(self) -> tuple:
        return self.case, self.upload.path if self.upload else None, self.options

    def _simulate(self, values: dict[str, float]) -> tuple[Result, Result | None, list[str]]:
        if self.case != "file":
            r = simulation.simulate(self.case, values)
            walk = simulation.simulate("walk", values) if self.case == "impact" else None
            return r, walk, simulation.warnings(r)
        if self.upload is None:
            raise InputError("upload a recording or an inputs table to simulate its stance")
        st = stance_file.load(self.upload.path, values, self.options)
        r = simulation.simulate_stance(st.name, st.values, st.inputs)
        return r, None, [*st.notes, *simulation.warnings(r)]

    def _update_baselines(self) -> None:
        context = self._context()
        for b in self.baselines:
            if b.context != context:
                b.context = context
                try:
                    b.result, b.walk, _ = self._simulate(b.values)
                    b.error = None
                except (InputError, DivergenceError) as exc:
                    b.result, b.walk, b.error = None, None, str(exc)


