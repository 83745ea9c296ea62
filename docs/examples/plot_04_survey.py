"""
A Sobol' survey: which parameter moves the peak force?
======================================================

``footsim survey`` (in Python: :func:`footsim.cli.survey.main`, its argument list) runs one stance many times over ranges of parameters, in chunks that survive
an interruption, locally or on a Dask cluster (:doc:`../design`). With ``--sensitivity`` it draws
Saltelli's points (N base samples, N (2d + 2) stances) and computes the first-order (S1) and
total (ST) Sobol' indices of every summary number with SALib. Here: the walk over the sole's
modulus E, the pylon's K_T and the ankle's K_theta, with few samples (a real survey takes 512 or
more).
"""
import json
import os
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from footsim.cli import survey

base_samples = 16 if os.environ.get("FOOTSIM_GALLERY_QUICK") else 64
out = Path(tempfile.mkdtemp()) / "sobol"
status = survey.main(["--case", "walk", "--vary", "E=1e6:1e7:log", "--vary", "K_T=1e5:1e6:log",
                      "--vary", "K_theta=400:1000:log", "--samples", str(base_samples), "--sensitivity",
                      "--out", str(out)])
print("exit status", status, "; wrote", sorted(p.name for p in out.iterdir()))

# %%
# ``samples.csv`` holds one row per stance: the varied parameters, every number of
# ``summary.json``, and the stance's status.
rows = np.genfromtxt(out / "samples.csv", delimiter=",", names=True, dtype=None, encoding="utf-8")
print(f"{rows.size} stances; peak contact force {rows['peak_contact_force_N'].min():.0f} to "
      f"{rows['peak_contact_force_N'].max():.0f} N")

# %%
# ``sensitivity.json``: the indices with their 95 % half-widths, per summary number.
indices = json.loads((out / "sensitivity.json").read_text())
metrics = {"peak_contact_force_N": "peak contact force", "theta2_max_deg": "largest ankle angle",
           "body_displacement_peak_mm": "peak body displacement"}
names = ["E", "K_T", "K_theta"]
fig, axes = plt.subplots(1, len(metrics), sharey=True, figsize=(9, 3.5), layout="constrained")
x = np.arange(len(names))
for ax, (metric, title) in zip(axes, metrics.items()):
    for k, (index, label) in enumerate((("S1", "first order S1"), ("ST", "total ST"))):
        ax.bar(x + (k - 0.5) * 0.38, [indices[metric][index][n] for n in names], 0.38,
               yerr=[indices[metric][f"{index}_conf"][n] for n in names], label=label, capsize=2)
    ax.set_xticks(x, names)
    ax.set_title(title)
axes[0].set_ylabel("Sobol' index [-]")
axes[0].legend()
plt.show()
