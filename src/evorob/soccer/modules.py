"""The 11 modules of section 4.2: behaviours, activation and termination constraints.

A module m_i is a behaviour pi_i (features -> wheel commands and kick), an
activation constraint I_i (Eq. 1: is m_i executable in this state?) and a
termination constraint T_i (Eq. 2: 0 when m_i's goal is achieved or it has run
``t_p`` steps, else the sustain probability p_i). Modules are numbered 0..10
here for m1..m11.

Decisions where the paper is silent or unclear (ours):

- m6 (search the ball) turns towards the side where the omnidirectional camera
  sees the ball, left when it does not; it is executable while the forward
  camera does not see the ball, and its goal is that the forward camera sees it.
- m7 (avoid collisions) reads a proximity sensor (gap to the nearest wall and
  its bearing, :func:`evorob.soccer.physics.nearest_wall`): a wall in front
  makes it back off while turning away, otherwise (and when no wall is
  detected) it drives forward as the paper says. Executable when the gap is
  below ``robot.near_wall``; its goal is a gap at or above it.
- m8 (kick) stops the wheels and fires the kicker; its goal is a kick that
  hits the ball (events of the last step).
- m9 (shoot) drives forward (as m1, section 4.2.2); its goal is a goal.
- m10 and m11 run Eq. 5 on omni image coordinates, where the robot sits at the
  image centre looking up the image, so ``x_d`` is the place to drive to and it
  is reached when ``||x_d|| <= epsilon``. The paper's printed I_i reads
  ``||x - x_d|| <= epsilon`` but its text says the modules "can be executed
  when the desired state is not achieved"; we follow the text: executable while
  ``||x_d|| > epsilon`` and the objects x_d needs are seen; goal reached at
  ``||x_d|| <= epsilon`` or when an object needed is lost. Their gains (a, b,
  K) are chosen by the rules stated in :class:`~evorob.soccer.config.ModuleConfig`
  (b = 1: the offensive position lies clear of the ball; K = 1/sqrt(2): Eq. 5
  stays linear over the omni image), so that m11 positions the robot and
  does not dribble; :mod:`evorob.soccer.baselines` measures that no module
  alone scores.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from evorob.soccer.cameras import (
    O_BALL,
    O_OPP,
    O_OWN,
    V_F_BALL,
    V_F_OPP,
    V_O_BALL,
    V_O_OPP,
    V_O_OWN,
)
from evorob.soccer.config import SoccerConfig
from evorob.soccer.physics import EV_GOAL, EV_KICK

__all__ = [
    "MODULE_KINDS",
    "MODULE_NAMES",
    "N_MODULES",
    "activation",
    "behaviour",
    "default_sustain",
    "goal_achieved",
    "module_params",
]

N_MODULES = 11
FORWARD, BACKWARD, STOP, TURN_LEFT, TURN_RIGHT = 0, 1, 2, 3, 4
SEARCH, AVOID, KICK, SHOOT, DEFENSIVE, OFFENSIVE = 5, 6, 7, 8, 9, 10

MODULE_NAMES: tuple[str, ...] = (
    "m1 forward",
    "m2 backward",
    "m3 stop",
    "m4 turn left",
    "m5 turn right",
    "m6 search ball",
    "m7 avoid collisions",
    "m8 kick",
    "m9 shoot",
    "m10 defensive position",
    "m11 offensive position",
)
MODULE_KINDS: tuple[str, ...] = ("basic",) * 5 + ("reactive",) * 4 + ("complex",) * 2

M_A, M_B, M_EPS, M_GAIN, M_SEARCH, M_NEAR = range(6)
MODULE_PARAMS_SIZE = 6


def module_params(config: SoccerConfig) -> np.ndarray:
    """The ``(MODULE_PARAMS_SIZE,)`` float64 module vector of ``config``."""
    m = config.modules
    p = np.zeros(MODULE_PARAMS_SIZE)
    p[M_A] = m.defensive_a
    p[M_B] = m.offensive_b
    p[M_EPS] = m.epsilon
    p[M_GAIN] = m.gain
    p[M_SEARCH] = m.search_turn
    p[M_NEAR] = config.robot.near_wall
    return p


def default_sustain(config: SoccerConfig) -> np.ndarray:
    """The fixed p_i of section 4.2: ``(11,)`` (0.4 basic, 0.8 reactive and complex)."""
    m = config.modules
    by_kind = {"basic": m.basic_p, "reactive": m.reactive_p, "complex": m.complex_p}
    return np.array([by_kind[k] for k in MODULE_KINDS])


@njit(cache=True, inline="always")
def _desired(i: int, x: np.ndarray, mp: np.ndarray) -> tuple[float, float]:
    """x_d of m10 / m11 (section 4.2.3) in omni image coordinates."""
    if i == DEFENSIVE:
        a = mp[M_A]
        return (
            (1.0 - a) * x[O_BALL] + a * x[O_OWN],
            (1.0 - a) * x[O_BALL + 1] + a * x[O_OWN + 1],
        )
    b = mp[M_B]
    return (
        (b + 1.0) * x[O_BALL] - b * x[O_OPP],
        (b + 1.0) * x[O_BALL + 1] - b * x[O_OPP + 1],
    )


@njit(cache=True, inline="always")
def _sees_target(i: int, vis: np.ndarray) -> bool:
    other = V_O_OWN if i == DEFENSIVE else V_O_OPP
    return vis[V_O_BALL] and vis[other]


@njit(cache=True)
def behaviour(
    i: int, x: np.ndarray, vis: np.ndarray, wall_gap: float, wall_bearing: float, mp: np.ndarray
) -> tuple[float, float, bool]:
    """pi_i: the action of module ``i`` in the current state.

    Args:
        i: module index 0..10 (m1..m11).
        x: ``(12,)`` features; vis: ``(6,)`` visibility.
        wall_gap, wall_bearing: the proximity sensor (metres, radians).
        mp: module parameters from :func:`module_params`.

    Returns:
        ``(u_l, u_r, kick)``: wheel commands in [-1, 1] and whether to kick.
    """
    if i == FORWARD or i == SHOOT:
        return 1.0, 1.0, False
    if i == BACKWARD:
        return -1.0, -1.0, False
    if i == STOP:
        return 0.0, 0.0, False
    if i == TURN_LEFT:
        return -1.0, 1.0, False
    if i == TURN_RIGHT:
        return 1.0, -1.0, False
    if i == SEARCH:
        t = mp[M_SEARCH]
        if vis[V_O_BALL] and x[O_BALL] > 0.0:
            return t, -t, False
        return -t, t, False
    if i == AVOID:
        if wall_gap < mp[M_NEAR] and abs(wall_bearing) < 0.5 * math.pi:
            # Back off, swinging the front away from the wall.
            if wall_bearing > 0.0:
                return -0.2, -1.0, False
            return -1.0, -0.2, False
        return 1.0, 1.0, False
    if i == KICK:
        return 0.0, 0.0, True
    # m10, m11: Eq. 5, u_r = K(-x_d + y_d), u_l = K(x_d + y_d).
    if not _sees_target(i, vis):
        return 0.0, 0.0, False
    xd, yd = _desired(i, x, mp)
    k = mp[M_GAIN]
    ur = min(max(k * (-xd + yd), -1.0), 1.0)
    ul = min(max(k * (xd + yd), -1.0), 1.0)
    return ul, ur, False


@njit(cache=True)
def activation(i: int, x: np.ndarray, vis: np.ndarray, wall_gap: float, mp: np.ndarray) -> bool:
    """I_i(x) of Eq. 1: is module ``i`` executable in this state?"""
    if i <= TURN_RIGHT:
        return True  # section 4.2.1: basic modules are always executable
    if i == SEARCH:
        return not vis[V_F_BALL]
    if i == AVOID:
        return wall_gap < mp[M_NEAR]
    if i == KICK:
        return vis[V_F_BALL]
    if i == SHOOT:
        return vis[V_F_BALL] and vis[V_F_OPP]
    if not _sees_target(i, vis):
        return False
    xd, yd = _desired(i, x, mp)
    return math.sqrt(xd * xd + yd * yd) > mp[M_EPS]


@njit(cache=True)
def goal_achieved(
    i: int, x: np.ndarray, vis: np.ndarray, wall_gap: float, events: int, mp: np.ndarray
) -> bool:
    """The first case of Eq. 2: has module ``i`` reached its goal?

    Args:
        events: event flags of the last physics step.
    """
    if i <= TURN_RIGHT:
        return False  # section 4.2.1: no explicit purpose
    if i == SEARCH:
        return vis[V_F_BALL]
    if i == AVOID:
        return wall_gap >= mp[M_NEAR]
    if i == KICK:
        return (events & EV_KICK) != 0
    if i == SHOOT:
        return (events & EV_GOAL) != 0
    if not _sees_target(i, vis):
        return True
    xd, yd = _desired(i, x, mp)
    return math.sqrt(xd * xd + yd * yd) <= mp[M_EPS]
