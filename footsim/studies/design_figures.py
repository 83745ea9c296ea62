"""The figures of runners/design.py: the sole before and after (design_sole.png) and the walk's
contact force before and after (design_force.png)."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from footsim.model.simulation import Result  # noqa: E402
from footsim.model.sole import N_ARCS  # noqa: E402
from footsim.studies.design_space import ankle_height, sole_ends, sole_length  # noqa: E402

STYLES = {"before": dict(color="0.45", ls="--"), "after": dict(color="C0", ls="-")}


def sole_outline(values: dict[str, float], points: int = 60) -> tuple[np.ndarray, np.ndarray]:
    """[m] The sole's outline in the foot frame, heel end to toe end."""
    xs, ys = [], []
    for i in range(1, N_ARCS + 1):
        cx, cy, R, pa, pb = (values[f"arc{i}_{k}"] for k in ("cx", "cy", "R", "phi_a", "phi_b"))
        phi = np.linspace(pa, pb, points)
        xs.append(cx + R * np.cos(phi))
        ys.append(cy + R * np.sin(phi))
    return np.concatenate(xs), np.concatenate(ys)


def write_sole(path: Path, designs: dict[str, dict[str, float]]) -> None:
    """The outlines [mm] of the ``before`` and ``after`` soles, the ankle and the ground (the foot flat)."""
    fig, ax = plt.subplots(figsize=(7.0, 4.2), dpi=120)
    for label, v in designs.items():
        x, y = sole_outline(v)
        radii = ", ".join(f"{1e3 * v[name]:.0f}" for name in (f"arc{i}_R" for i in range(1, N_ARCS + 1)))
        ax.plot(1e3 * x, 1e3 * y, lw=2, label=f"{label}: length {1e3 * sole_length(v):.1f} mm, radii {radii} mm",
                **STYLES[label])
        ends = np.array(sole_ends(v))
        ax.plot(1e3 * ends[:, 0], 1e3 * ends[:, 1], "o", ms=4, color=STYLES[label]["color"])
    ax.plot([0], [0], "k^", ms=9, label="ankle (foot-frame origin)")
    ax.axhline(-1e3 * ankle_height(next(iter(designs.values()))), color="0.2", lw=0.8, label="ground, foot flat")
    ax.set_aspect("equal")
    ax.set_ylim(top=15.0)
    ax.set_xlabel("x [mm] (forward)")
    ax.set_ylabel("y [mm] (up)")
    ax.set_title("Sole before and after the design (foot frame)")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.22), ncol=2, fontsize=7)
    fig.tight_layout()
    fig.savefig(path, bbox_inches="tight")
    plt.close(fig)


def write_force(path: Path, walks: dict[str, Result]) -> None:
    """The walk's contact force [N] against time, ``before`` and ``after``."""
    fig, ax = plt.subplots(figsize=(6.4, 4.0), dpi=120)
    for label, r in walks.items():
        force = r.channels["contact_force_N"]
        ax.plot(r.time, force, lw=1.5, label=f"{label}: peak {force.max():.1f} N", **STYLES[label])
    ax.set_xlabel("time since heel strike [s]")
    ax.set_ylabel("contact force F_C [N]")
    ax.set_title("Walk: contact force before and after the design")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
