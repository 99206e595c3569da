"""Shared fixtures of the soccer tests."""

from __future__ import annotations

import numpy as np
import pytest

from evorob.soccer.cameras import camera_params
from evorob.soccer.config import SoccerConfig
from evorob.soccer.modules import module_params
from evorob.soccer.physics import BSX, BSY, BVX, BVY, initial_state, physics_params


@pytest.fixture(scope="session")
def config() -> SoccerConfig:
    return SoccerConfig.from_preset("paper")


@pytest.fixture(scope="session")
def pp(config) -> np.ndarray:
    return physics_params(config)


@pytest.fixture(scope="session")
def cp_clean(config) -> np.ndarray:
    return camera_params(config, noise=False)


@pytest.fixture(scope="session")
def mp(config) -> np.ndarray:
    return module_params(config)


def _make_state(
    robot=(0.0, 0.0, 0.0), ball=(1.0, 0.0), ball_v=(0.0, 0.0), rolling=True
) -> np.ndarray:
    """A state row with the robot at (x, y, heading) and the ball at (x, y), moving.

    ``rolling``: the ball's spin matches its velocity (else it slides, no spin).
    """
    s = initial_state(np.array([[*robot, *ball]]))[0]
    s[BVX], s[BVY] = ball_v
    if rolling:
        s[BSX], s[BSY] = ball_v
    return s


@pytest.fixture(scope="session")
def make_state():
    return _make_state
