"""footsim.model.sobol: the very points of scipy.stats.qmc.Sobol (scrambled), for both ways of seeding
it, and the survey's and the identification's start scan drawing them."""
from __future__ import annotations

import warnings

import numpy as np
import pytest
from scipy.stats import qmc

from footsim.model import sobol
from footsim.studies.survey import sampling


def _qmc(d: int, n: int, **seeding) -> np.ndarray:
    with warnings.catch_warnings():   # n not a power of 2
        warnings.simplefilter("ignore", UserWarning)
        return qmc.Sobol(d, scramble=True, **seeding).random(n)


@pytest.mark.parametrize("d", [1, 2, 3, 4, 7, 40])
@pytest.mark.parametrize("n", [0, 1, 2, 3, 32, 100, 1024, 10_000])
def test_points_equal_qmc(d, n):
    for seed in (0, 1, 12345):
        assert np.array_equal(sobol.scrambled(d, n, sobol.spawned(seed)), _qmc(d, n, rng=seed))
        assert np.array_equal(sobol.scrambled(d, n, np.random.default_rng(seed)), _qmc(d, n, seed=seed))


def test_direction_numbers_equal_qmc():
    assert np.array_equal(sobol.direction_numbers(50), qmc.Sobol(50, scramble=False)._sv)


def test_survey_points_are_qmc_sobol():
    assert np.array_equal(sampling.unit_points("sobol", 1000, 3, 7), _qmc(3, 1000, rng=7))


def test_limits():
    with pytest.raises(ValueError, match="2\\*\\*30"):
        sobol.scrambled(1, 2**30 + 1, sobol.spawned(0))
    with pytest.raises(ValueError, match="dimensions"):
        sobol.direction_numbers(10**6)
