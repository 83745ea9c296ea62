"""
Simulate a case of the paper
============================

``footsim.simulate("walk")`` runs the paper's walking case with the default preset
(``footsim/presets/paper.toml``) and returns a :class:`~footsim.model.simulation.Result`: every
output channel in SI units, the time, and the numbers of ``summary.json``. Keyword arguments
override parameters by name, checked as ``footsim simulate --set NAME=VALUE`` checks them.
"""
import matplotlib.pyplot as plt
import numpy as np

import footsim

walk = footsim.simulate("walk")
print(walk)
for name, value in walk.summary.items():
    print(f"{name:28s} {value}")

# %%
# The same walk with a softer pylon (``K_T`` [N/m]) and the Flores contact damping law.
soft = footsim.simulate("walk", K_T=1.5e5, law="flores")
print(soft)

# %%
# The contact force (the paper's Fig. 3a) and the ankle angle theta2 (Fig. 3b).
fig, (ax_f, ax_t) = plt.subplots(2, 1, sharex=True, figsize=(7, 5.5), layout="constrained")
for r, label in ((walk, "paper.toml"), (soft, "K_T = 150 kN/m, Flores")):
    ax_f.plot(r.time, r["contact_force_N"], label=label)
    ax_t.plot(r.time, np.degrees(r["theta2_rad"]), label=label)
ax_f.set_ylabel("contact force [N]")
ax_t.set_ylabel("ankle angle theta2 [deg]")
ax_t.set_xlabel("time [s]")
ax_f.legend()
plt.show()
