"""The Jacobian of the fit's model force in ``z``: one stance's rows at a time.

    J_k = jacobian.stance_rows(problem, at, run, f, z)   # inside FitProblem.simulate

The columns (the layout of ``z``: :mod:`footsim.fitting.unknowns`):

- a fitted parameter among the manifest's sensitivity parameters: exact, the sensitivities of
  ``footsim_run_sens`` averaged over each sample's interval (:func:`exact_columns`; with the body
  mass given, M_max = body mass - m_p moves with m_p);
- any other parameter, and every parameter of a stance whose sensitivities blew up: forward
  differences of the plain runner (:func:`parameter_column`);
- the heel-strike shift: exact, the difference of the force at the ends of each sample's
  interval; with a measured weight share, which keeps to the recording's clock, forward
  differences (:func:`shift_column`);
- the duration change, the touchdown velocity, the leg angles at touchdown and toe-off, the
  centre-of-mass amplitudes and the fitted body mass: forward differences (:func:`duration_column`,
  :func:`touchdown_column`, :func:`leg_column`, :func:`com_column`, :func:`mass_column`; the leg
  angle is a stage input of the runner, not a parameter, so ``footsim_run_sens`` has no column for
  it, and the body mass moves the measured weight share as well as M_max).
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from footsim.fitting.unknowns import DURATION, LEG_UNIT_RAD, NUISANCE_UNIT_S, SHIFT, TOUCHDOWN, V0_UNIT

if TYPE_CHECKING:
    from footsim.fitting.problem import FitProblem, StanceAt, StanceRun

FD_STEP = 1e-6
"""Forward-difference step of the parameters' coordinates and of the touchdown velocities (in z)."""
DURATION_FD_S = 5e-5
"""[s] forward-difference step of the duration columns."""
SHIFT_FD_S = 5e-6
"""[s] forward-difference step of the shift column of a stance with a measured weight share."""
LEG_FD_DEG = 1e-4
"""[deg] forward-difference step of the leg angles' columns."""
COM_FD = 1e-4
"""[m/s^2] forward-difference step of the centre-of-mass amplitudes' columns."""
MASS_FD = 1e-5
"""Forward-difference step of a fitted body mass's column (in its standard uncertainties)."""


def stance_rows(problem: FitProblem, at: StanceAt, run: StanceRun, f: np.ndarray, z: np.ndarray) -> np.ndarray:
    """(samples of the stance, n_z): the Jacobian of the stance's interval means ``f`` at ``z``,
    from its run ``run`` (with sensitivities where the problem has them)."""
    layout = problem.unknowns
    J = np.zeros((f.size, layout.n_z))
    exact = problem.exact_columns if run.dF is not None else []
    if exact:
        J[:, exact] = exact_columns(problem, at, run, z, exact)
    for i in range(layout.n_params):
        if i not in exact:
            J[:, i] = parameter_column(problem, at, run, f, z, i)
    k = at.k
    if layout.nuisance:
        J[:, layout.index(k, SHIFT)] = shift_column(problem, at, run, f)
        J[:, layout.index(k, DURATION)] = duration_column(problem, at, f)
    if layout.fit_v0:
        J[:, layout.index(k, TOUCHDOWN)] = touchdown_column(problem, at, run, f)
    if layout.fit_leg:
        for end in (0, 1):
            J[:, layout.leg_index(k, end)] = leg_column(problem, at, run, f, end)
    for j in range(layout.com_terms):
        J[:, layout.com_index(k, j)] = com_column(problem, at, run, f, j)
    i = layout.mass_index(k)
    if i is not None:
        J[:, i] = mass_column(problem, at, run, f)
    return J


def exact_columns(problem: FitProblem, at: StanceAt, run: StanceRun, z: np.ndarray, exact: list[int]) -> np.ndarray:
    """The columns of the parameters ``exact`` from the run's sensitivities, in z."""
    coords = problem.coords
    cols = [problem.sens.index(coords[i].name) for i in exact]
    scale = np.array([coords[i].dvalue_dz(float(z[i])) for i in exact])
    dF = run.dF[:, cols]
    if problem.mass_given(at.stance) and "m_p" in problem.names and "M_max" in problem.sens:
        # the body mass is given: M_max = body mass - m_p moves with m_p
        j = [coords[i].name for i in exact].index("m_p")
        dF = dF.copy()
        dF[:, j] -= run.dF[:, problem.sens.index("M_max")]
    return run.grid.mean(dF) * scale


def parameter_column(problem: FitProblem, at: StanceAt, run: StanceRun, f: np.ndarray, z: np.ndarray,
                     i: int) -> np.ndarray:
    """Parameter i's column by a forward difference of the plain runner (the stance's own
    touchdown velocity and leg angles kept)."""
    zp = z.copy()
    zp[i] += FD_STEP
    values = problem.own(problem.parameters(zp), at)
    fp = run.grid.mean(problem.run(at.moved(values=values)).F)
    return (fp - f) / FD_STEP


def shift_column(problem: FitProblem, at: StanceAt, run: StanceRun, f: np.ndarray) -> np.ndarray:
    """The heel-strike shift's column (per ms): d/ds of the mean of F over [a - s, b - s] is
    -(F(b - s) - F(a - s)) / width; a measured weight share stays put, so then differences."""
    if at.stance.share is None:
        return -run.grid.end_difference(run.F) / run.grid.width * NUISANCE_UNIT_S
    moved = problem.run(at.moved(shift_s=at.shift_s + SHIFT_FD_S))
    return (moved.grid.mean(moved.F) - f) / SHIFT_FD_S * NUISANCE_UNIT_S


def duration_column(problem: FitProblem, at: StanceAt, f: np.ndarray) -> np.ndarray:
    """The duration change's column (per ms), by a forward difference."""
    longer = problem.run(at.moved(dT_s=at.dT_s + DURATION_FD_S))
    return (longer.grid.mean(longer.F) - f) / DURATION_FD_S * NUISANCE_UNIT_S


def touchdown_column(problem: FitProblem, at: StanceAt, run: StanceRun, f: np.ndarray) -> np.ndarray:
    """The stance's touchdown velocity's column (per 0.1 m/s), by a forward difference."""
    faster = problem.with_v0(at.values, at.values["v0"] + FD_STEP * V0_UNIT)
    return (run.grid.mean(problem.run(at.moved(values=faster)).F) - f) / FD_STEP


def leg_column(problem: FitProblem, at: StanceAt, run: StanceRun, f: np.ndarray, end: int) -> np.ndarray:
    """The column of the stance's leg angle at touchdown (``end`` 0) or toe-off (1), per degree,
    by a forward difference."""
    name = ("theta1_start", "theta1_end")[end]
    turned = dict(at.values, **{name: at.values[name] + LEG_FD_DEG * LEG_UNIT_RAD})
    return (run.grid.mean(problem.run(at.moved(values=turned)).F) - f) / LEG_FD_DEG


def com_column(problem: FitProblem, at: StanceAt, run: StanceRun, f: np.ndarray, j: int) -> np.ndarray:
    """The column of the stance's centre-of-mass amplitude j (per m/s^2), by a forward difference."""
    com = at.com.copy()
    com[j] += COM_FD
    return (run.grid.mean(problem.run(at.moved(com=com)).F) - f) / COM_FD


def mass_column(problem: FitProblem, at: StanceAt, run: StanceRun, f: np.ndarray) -> np.ndarray:
    """The column of the stance's fitted body mass (per standard uncertainty), by a forward
    difference: M_max and the measured weight share follow it (:meth:`StanceWindow.at_mass`)."""
    s = at.stance
    heavier = problem.run(at.moved(stance=s.at_mass(s.body_mass_kg + MASS_FD * s.mass_sd_kg)))
    return (run.grid.mean(heavier.F) - f) / MASS_FD
