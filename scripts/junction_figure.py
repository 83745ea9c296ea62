"""The walk's contact force with the default junction (patch) and the paper's sharp one, around the
roll onto the toe arc: docs/junction.png.

    .venv/bin/python scripts/junction_figure.py [--out docs/junction.png]
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from footsim.model import params, simulation  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("docs/junction.png"))
    args = ap.parse_args()
    fig, (full, zoom) = plt.subplots(1, 2, figsize=(10, 3.6))
    for junction, style in (("patch", "-"), ("sharp", "--")):
        r = simulation.simulate("walk", params.load(overrides=[f"junction={junction}"]))
        switch = r.time[np.argmax(r["active"] == 3)]
        residual = np.abs(r["eq6_residual_Nm"]).max()
        label = f"{junction}: max |Eq. 6 residual| {residual:.1e} N m"
        for ax in (full, zoom):
            ax.plot(r.time, r["contact_force_N"], style, label=label)
        zoom.axvline(switch, color="grey", lw=0.5)
    zoom.set_xlim(switch - 0.03, switch + 0.03)
    zoom.set_ylim(0, 200)
    for ax, title in ((full, "walk"), (zoom, "the roll onto the toe arc")):
        ax.set_xlabel("time [s]")
        ax.set_ylabel("contact force [N]")
        ax.set_title(title)
    full.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
