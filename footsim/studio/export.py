"""What the page downloads: the design as a preset TOML, the stance as CSV, the plots as PNG or SVG.

    text = export.preset_toml(session)       # loads in footsim simulate --params, same numbers
    text = export.stance_csv(session.result)  # footsim simulate --out's CSV columns
    data = export.figure(session, "svg")      # the four plots with the baselines dashed
"""
from __future__ import annotations

import io
import tempfile
from pathlib import Path

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from footsim.model import output, preset_file
from footsim.model.simulation import Result
from footsim.studio import plots
from footsim.studio.session import Session


def preset_toml(session: Session) -> str:
    """The design of the last good result as a complete preset (every number as Python's repr: it
    reads back to the same floats)."""
    values = session.good
    changed = ", ".join(sorted(session.overrides)) or "none"
    return preset_file.dumps(values, [f"designed in footsim studio from {session.preset_name}",
                                      f"changed: {changed}"])


def stance_csv(result: Result) -> str:
    """The stance as footsim simulate --out writes it (one row per step, the unit in each column's name)."""
    with tempfile.TemporaryDirectory(prefix="footsim-studio-") as tmp:
        path = Path(tmp) / "stance.csv"
        output.write_csv(path, result)
        return path.read_text()


def figure(session: Session, fmt: str) -> bytes:
    """The plots of the page (:data:`footsim.studio.plots.PANELS`, the points it draws) as one PNG or
    SVG, baselines dashed."""
    fig = Figure(figsize=(10.0, 7.0), dpi=110)
    FigureCanvasAgg(fig)
    axes = fig.subplots(2, 2, sharex=True).ravel()
    runs = [("design", session.result, "-")] + [(b.label, b.result, "--") for b in session.baselines]
    drawn = [(label, plots.columns(r), ls) for label, r, ls in runs if r is not None]
    for ax, panel in zip(axes, plots.PANELS):
        for i, (label, cols, ls) in enumerate(drawn):
            for channel, _, name in panel.lines:
                ax.plot(cols["t"], cols[channel], ls=ls, lw=1.4, color=f"C{i}",
                        label=f"{label}: {name}" if len(panel.lines) > 1 else label)
        ax.set_ylabel(panel.ylabel)
        ax.set_title(panel.title, fontsize=10)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    for ax in axes[2:]:
        ax.set_xlabel(plots.TIME_LABEL)
    fig.suptitle(f"{session.case if session.case != 'file' else session.upload.name if session.upload else ''}"
                 f" ({session.preset_name} with the page's changes)")
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format=fmt)
    return buffer.getvalue()
