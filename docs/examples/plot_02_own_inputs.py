"""
A stance of your own: an inputs table
=====================================

Any stance can be simulated from an **inputs table**: a CSV with ``time_s``, the share of body
weight on the prosthesis ``weight_share`` (0-1; or the effective mass ``effective_mass_kg``) and
optionally the leg angle ``theta1_deg``. The stance lasts the span of ``time_s``; the columns are
interpolated linearly to the RK4 stages. ``footsim simulate --inputs FILE`` reads the same file
(:doc:`../commands`).
"""
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import footsim
from footsim.model.prescribed import Inputs

# %%
# A slow stance of 0.9 s: the weight passes onto the foot in 0.2 s, stays, and leaves in 0.25 s,
# while the leg turns from 20 deg to -25 deg.
t = np.linspace(0.0, 0.9, 91)
share = np.interp(t, [0.0, 0.2, 0.65, 0.9], [0.0, 1.0, 1.0, 0.0])
leg = np.linspace(20.0, -25.0, t.size)
folder = Path(tempfile.mkdtemp())
table = folder / "slow_stance.csv"
np.savetxt(table, np.column_stack([t, share, leg]), delimiter=",", fmt="%.6g",
           header="time_s,weight_share,theta1_deg", comments="")
print(table.read_text().splitlines()[:3])

slow = footsim.simulate(table)
print(slow)

# %%
# The same stance as an :class:`~footsim.model.prescribed.Inputs` table in Python (time [s],
# weight share [-], leg angle [rad]) gives the same force, to rounding.
same = footsim.simulate(Inputs(t, share, np.radians(leg)))
print(f"largest difference of the contact force: "
      f"{np.max(np.abs(same['contact_force_N'] - slow['contact_force_N'])):.3g} N")

# %%
# The contact force and the effective mass M(t) = max(M_max w(t), M_min).
fig, ax = plt.subplots(figsize=(7, 4), layout="constrained")
ax.plot(slow.time, slow["contact_force_N"], label="contact force [N]")
ax.plot(slow.time, slow.values["g"] * slow["effective_mass_kg"], "--", label="effective weight g M(t) [N]")
ax.set_xlabel("time [s]")
ax.set_ylabel("force [N]")
ax.legend()
plt.show()
