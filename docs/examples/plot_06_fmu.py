"""
The model as an FMU, run in fmpy
================================

``footsim fmu`` (or ``make fmu``) writes the model as an FMI 2.0 Co-Simulation FMU: the
parameters with the preset's start values, the inputs ``w`` (the weight share [-]) and
``theta1`` (the leg angle [rad]), the output channels in SI units, a linux64 binary and the C
sources (:doc:`../embedding`). Any FMI importer runs it; here fmpy, driven by the inputs of the
paper's walk.
"""
import tempfile
from pathlib import Path

import fmpy
import matplotlib.pyplot as plt
import numpy as np

import footsim
from footsim.embed import fmu

path = fmu.build(Path(tempfile.mkdtemp()) / "footsim.fmu")
description = fmpy.read_model_description(path)
print(f"{path.name}: FMI {description.fmiVersion}, {len(description.modelVariables)} variables")

# %%
# The inputs: the walk's own weight share ``w = M(t) / M_max`` and leg angle, as footsim ran them,
# at every RK4 step (fmpy holds them over each communication step of ``dt``).
walk = footsim.simulate("walk")
w = walk["effective_mass_kg"] / walk.values["M_max"]
signals = np.rec.fromarrays([walk.time, w, walk["theta1_rad"]], names="time,w,theta1")
result = fmpy.simulate_fmu(path, input=signals, stop_time=walk.time[-1], output_interval=walk.values["dt"])
print(f"peak contact force: FMU {result['contact_force_N'].max():.2f} N, "
      f"footsim.simulate('walk') {walk.summary['peak_contact_force_N']:.2f} N")

# %%
# The FMU's contact force and footsim's.
fig, ax = plt.subplots(figsize=(7, 4), layout="constrained")
ax.plot(result["time"], result["contact_force_N"], label="FMU in fmpy")
ax.plot(walk.time, walk["contact_force_N"], "--", label="footsim.simulate('walk')")
ax.set_xlabel("time [s]")
ax.set_ylabel("contact force [N]")
ax.legend()
plt.show()
