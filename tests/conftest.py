"""Shared fixtures: robots, random generators, a small generated twist recording."""

from __future__ import annotations

import numpy as np
import pytest

from dextwist.robot import RobotHand
from dextwist.solvers import available

BUNDLED = ("allegro_right", "allegro_left", "leap_right")
SOLVERS = tuple(available())


@pytest.fixture(scope="session")
def allegro() -> RobotHand:
    return RobotHand.load("allegro_right")


@pytest.fixture(scope="session", params=BUNDLED)
def any_robot(request) -> RobotHand:
    return RobotHand.load(request.param)


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(1234)
