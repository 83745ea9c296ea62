"""
The model as an FMU, run in fmpy
================================

``footsim fmu`` (or ``make fmu``) writes the model as an FMI 2.0 Co-Simulation FMU: the
parameters with the preset's start values, the inputs ``w`` (the weight share [-]) and
``theta1`` (the leg angle [rad]), the output channels in SI units, a linux64 binary and the C
sources (:doc:`../embedding`). Any FMI importer runs it; here fmpy, driven by three points of
the inputs, which fmpy interpolates at its communication points.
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
# The inputs: the weight passes onto the foot in 0.15 s and leaves by 0.75 s, while the leg
# turns from the preset's start angle to its end angle.
signals = np.array([(0.0, 0.0, 0.3301), (0.15, 1.0, 0.19), (0.75, 0.0, -0.3884)],
                   dtype=[("time", float), ("w", float), ("theta1", float)])
result = fmpy.simulate_fmu(path, input=signals, stop_time=0.75)
print(f"peak contact force {result['contact_force_N'].max():.1f} N")

# %%
# The FMU's contact force, and footsim's walk (its weight share from the walking template).
walk = footsim.simulate("walk")
fig, ax = plt.subplots(figsize=(7, 4), layout="constrained")
ax.plot(result["time"], result["contact_force_N"], label="FMU in fmpy, piecewise-linear inputs")
ax.plot(walk.time, walk["contact_force_N"], "--", label="footsim.simulate('walk')")
ax.set_xlabel("time [s]")
ax.set_ylabel("contact force [N]")
ax.legend()
plt.show()
