"""
Design a sole
=============

``footsim design`` searches the sole's arcs and the foot's stiffnesses for the lowest peak contact
force of the walk, within constraints on the ankle angle, the displacements, the sole's length,
the numerics and the impact and running cases' peaks (at most the preset's; :doc:`../design`):
differential evolution over the batch runner, a whole generation of designs in one compiled call
per case. The same search from Python, kept short here (a small population and few generations;
``footsim design`` runs up to 300 generations of 15 designs per variable, about 100 000 stances).
"""
import os

import matplotlib.pyplot as plt

import footsim
from footsim.studies import design, design_goals, design_space

generations = 3 if os.environ.get("FOOTSIM_GALLERY_QUICK") else 12
preset = footsim.load_params()
space = design_space.default_space(preset)               # arc1_R, arc2_R, arc3_R, arc2_cx, E, K_T, K_theta
objective = design_goals.parse_objective("walk")         # the walk's peak contact force
constraints = design_goals.parse_constraints([], objective, design_space.sole_length(preset))
problem = design.DesignProblem(space, objective, constraints)
outcome = design.optimise(problem, maxiter=generations, popsize=6, seed=1)
print(f"{outcome.iterations} generations, {outcome.stances} stances, {outcome.wall_s:.1f} s; "
      f"constraints met: {outcome.feasible}")
print(f"walk peak contact force {footsim.simulate('walk').summary['peak_contact_force_N']:.1f} N "
      f"-> {outcome.objective_N:.1f} N")
for name in space.names:
    print(f"  {name:8s} {preset[name]:12.5g} -> {outcome.values[name]:12.5g}")

# %%
# The walk's contact force with the preset and with the design (the design re-simulated by
# :func:`footsim.simulate`, as ``footsim simulate --params DIR/design.toml`` would).
before, after = footsim.simulate("walk"), footsim.simulate("walk", outcome.values)
fig, ax = plt.subplots(figsize=(7, 4), layout="constrained")
ax.plot(before.time, before["contact_force_N"], label="paper.toml")
ax.plot(after.time, after["contact_force_N"], label=f"design after {outcome.iterations} generations")
ax.set_xlabel("time [s]")
ax.set_ylabel("contact force [N]")
ax.legend()
plt.show()
