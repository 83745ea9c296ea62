"""
Identify a foot from a recording
================================

``footsim.identify`` fits the model's parameters to a measured vertical ground reaction force
(CSV, OpenSim ``.mot``/``.sto`` or C3D; :doc:`../identification`). Here the recording is
synthetic: the walk of a foot whose pylon is 30 % softer and whose damping ratio is 0.5 instead
of the preset's, recorded with 1 % noise and written as a CSV of time [s], both feet's forces [N]
and the leg angle [deg], as a lab with markers on the shank has it. The fit starts from the preset
and finds that foot again, to within a few percent.
"""
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import footsim
from footsim.fitting.synthetic import synthetic_recording
from footsim.model.prescribed import linear_theta1

preset = footsim.load_params()
changed = {"K_T": 0.7 * preset["K_T"], "zeta": 0.5}
truth = footsim.load_params(**changed)

# %%
# :func:`footsim.fitting.synthetic.synthetic_recording` records the simulated stance as a plate
# would: each sample the mean force over its interval, with swing phases of zero force before and
# after, the other foot's plate, and Gaussian noise of 1 % of the peak force. The leg angle theta1
# is the walk's own, falling linearly from heel strike to toe-off (held before and after).
recording, heel_strikes = synthetic_recording(truth, samples=750, noise=0.01, seed=1, contra=True)
stance_time = np.clip(recording.time - heel_strikes[0], 0.0, truth["T"])
leg_angle_deg = np.degrees(linear_theta1(stance_time, truth["T"], truth["theta1_start"], truth["theta1_end"]))
path = Path(tempfile.mkdtemp()) / "synthetic_walk.csv"
np.savetxt(path, np.column_stack([recording.time, recording.force, recording.contra, leg_angle_deg]), delimiter=",",
           fmt="%.6f", header="time_s,force_N,contra_force_N,theta1_deg", comments="")
print(f"{path.name}: {recording.time.size} samples at {1 / (recording.time[1] - recording.time[0]):.0f} Hz, "
      f"heel strike at {heel_strikes[0]:.4f} s")

# %%
# The force, the other foot's force and the leg angle are the file's columns (``leg_angle_col``:
# degrees by its name); the body mass is given (``mass`` [kg], known to 1 % by default, and fitted
# within that: the force knows it better, here to 0.03 kg); without it footsim estimates it from
# whole strides, which this single stance does not have. Without a leg angle the fit fits one per
# stance, at touchdown and at toe-off, and K_T's interval widens from [211, 227] to [195, 238] kN/m
# here (:doc:`../identification`, "What is fitted, what is assumed").
result = footsim.identify(path, fit="K_T,zeta", force_col="force_N", contra_col="contra_force_N",
                          leg_angle_col="theta1_deg", mass=truth["M_max"] + truth["m_p"])
print(result)

# %%
# The identified values (``result.values``, SI units) against the truth, and the refitted force
# against the recording. ``result.to_dict()`` is what ``identified.json`` holds.
identified = result.values
for name, value in changed.items():
    print(f"{name:6s} truth {value:10.4g}   identified {identified[name]:10.4g}   "
          f"({100 * (identified[name] / value - 1):+.2f} %)")
refit = footsim.simulate("walk", **{name: identified[name] for name in changed})

fig, ax = plt.subplots(figsize=(7, 4), layout="constrained")
ax.plot(recording.time - heel_strikes[0], recording.force, ".", ms=2, color="0.6", label="synthetic recording (1 % noise)")
ax.plot(refit.time, refit["contact_force_N"], label="model with the identified K_T and zeta")
ax.set_xlabel("time after heel strike [s]")
ax.set_xlim(-0.05, truth["T"] + 0.05)
ax.set_ylabel("vertical force [N]")
ax.legend()
plt.show()
