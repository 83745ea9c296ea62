"""Figures as PNG files (matplotlib's Agg canvas, no pyplot): the paper's Figs. 3a, 3b, 4a, 4b, 5 and 6 of the
cases, and those of any stance."""
from __future__ import annotations

import math
from pathlib import Path

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from footsim.model.paper import PEAK_FORCES_N
from footsim.model.simulation import Result

FIGURES = (
    # (file, case, channel, scale, y label, title, paper's reference values and their label)
    ("fig3a_contact_force.png", "walk", "contact_force_N", 1.0, "contact force F_C [N]",
     "Fig. 3a: contact force, walking", [PEAK_FORCES_N["walk"]], "paper: peak 620 N"),
    ("fig3b_theta2.png", "walk", "theta2_rad", 180 / math.pi, "ankle angle theta2 [deg]",
     "Fig. 3b: ankle angle (negative: plantar flexion)", [-1.5, 4.0], "paper: -1.5 to 4 deg"),
    ("fig4a_body_displacement.png", "walk", "q3_m", 1e3, "body displacement q3 [mm] (down positive)",
     "Fig. 4a: displacement of the body", [5.0], "paper: peak ~5 mm"),
    ("fig4b_foot_displacement.png", "walk", "q1_m", 1e3, "foot displacement q1 [mm] (down positive)",
     "Fig. 4b: displacement of the prosthetic foot", [3.5], "paper: peak ~3.5 mm"),
    ("fig5_impact_contact_force.png", "impact", "contact_force_N", 1.0, "contact force F_C [N]",
     "Fig. 5: contact force, five times the initial velocity", [PEAK_FORCES_N["impact"]], "paper: peak 624 N"),
    ("fig6_run_contact_force.png", "run", "contact_force_N", 1.0, "contact force F_C [N]",
     "Fig. 6: contact force, running (M = 54 kg)", [PEAK_FORCES_N["run"]], "paper: peak 1206 N"),
)


STANCE_FIGURES = (
    # (file suffix, channel, scale, y label, title)
    ("contact_force", "contact_force_N", 1.0, "contact force F_C [N]", "Contact force"),
    ("theta2", "theta2_rad", 180 / math.pi, "ankle angle theta2 [deg]", "Ankle angle (negative: plantar flexion)"),
    ("body_displacement", "q3_m", 1e3, "body displacement q3 [mm] (down positive)", "Displacement of the body"),
    ("foot_displacement", "q1_m", 1e3, "foot displacement q1 [mm] (down positive)", "Displacement of the prosthetic foot"),
)


def write_figures(folder: Path, results: dict[str, Result]) -> list[Path]:
    """One PNG per figure of the paper whose case was simulated."""
    written = []
    for name, case, channel, scale, ylabel, title, refs, ref_label in FIGURES:
        if case in results:
            r = results[case]
            written.append(_plot(folder / name, r.time, r.channels[channel] * scale, ylabel, title, "footsim",
                                 refs, ref_label))
    return written


def write_stance_figures(folder: Path, r: Result, label: str) -> list[Path]:
    """``NAME_contact_force.png``, ``NAME_theta2.png``, ``NAME_body_displacement.png`` and
    ``NAME_foot_displacement.png`` of one stance (NAME: ``r.case``), titled with ``label``."""
    return [_plot(folder / f"{r.case}_{suffix}.png", r.time, r.channels[channel] * scale, ylabel,
                  f"{title}: {label}", f"footsim: {label}")
            for suffix, channel, scale, ylabel, title in STANCE_FIGURES]


def _plot(path: Path, time, y, ylabel: str, title: str, label: str, refs=(), ref_label: str = "") -> Path:
    fig = Figure(figsize=(6.4, 4.0), dpi=120)   # on the Agg canvas, without pyplot
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    ax.plot(time, y, lw=1.5, label=label)
    for i, ref in enumerate(refs):
        ax.axhline(ref, ls="--", lw=1, color="0.4", label=ref_label if i == 0 else None)
    ax.set_xlabel("time since heel strike [s]")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    return path
