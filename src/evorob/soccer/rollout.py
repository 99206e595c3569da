"""Whole trials, many at once: cameras, constraints, selector and physics in one kernel.

:func:`run_trials` runs a batch of trials of several selectors in a numba
``prange`` loop; each trial carries its own start position and random stream
(:func:`draw_trials`), so its outcome is the same whether it runs alone or in a
batch of thousands, on one thread or many.

One step of a trial (33 ms):

1. observe: the 12 features and the visibility mask (:mod:`~evorob.soccer.cameras`);
2. if a module is running, ask its termination constraint (Eq. 2) whether it
   ends; without termination constraints it always ends, so a new module is
   chosen every step (section 5, condition 1);
3. if none is running, choose one by Eq. 3 among the executable modules
   (with activation constraints) or among all 11 (without);
4. run its behaviour for one physics step; count kicks (kicker shots that
   hit the ball, f4) and, apart from them, touches (the robot touching the
   ball after not touching it);
5. stop at a goal or an own goal, or after ``trial.steps`` steps.

Note for developers: numba's on-disk cache does not notice edits in the
modules this kernel calls (physics, cameras, modules, selector). After editing
them, delete ``src/evorob/soccer/__pycache__/*.nbi`` (or touch this file).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from evorob.soccer.cameras import N_FEATURES, N_OBJECTS, observe
from evorob.soccer.config import SoccerConfig, TrialConfig
from evorob.soccer.modules import N_MODULES, activation, behaviour, goal_achieved
from evorob.soccer.physics import (
    BX,
    BY,
    EV_GOAL,
    EV_KICK,
    EV_OWN_GOAL,
    EV_TOUCH,
    RC,
    RS,
    RTH,
    RX,
    RY,
    STATE_SIZE,
    nearest_wall,
    step,
)
from evorob.soccer.selector import (
    PHI_SIZE,
    quadratic_features,
    select_module,
    terminates,
    value_coefficients,
)

__all__ = ["RECORD_FIELDS", "TrialResults", "draw_trials", "run_theta", "run_trials"]

#: Columns of a recorded trajectory.
RECORD_FIELDS: tuple[str, ...] = ("robot_x", "robot_y", "heading", "ball_x", "ball_y", "module")


def draw_trials(
    rng: np.random.Generator, n: int, trial: TrialConfig
) -> tuple[np.ndarray, np.ndarray]:
    """Start positions (section 4.3) and stream seeds of ``n`` trials.

    Args:
        rng: the individual's generator.
        n: number of trials.
        trial: the trial settings (start regions).

    Returns:
        ``(starts, seeds)``: ``(n, 5)`` float64 rows ``(robot x, robot y,
        heading, ball x, ball y)`` and ``(n,)`` uint64 stream seeds.
    """
    rx0, rx1, ry0, ry1 = trial.robot_region
    bx0, bx1, by0, by1 = trial.ball_region
    starts = np.empty((n, 5))
    starts[:, 0] = rng.uniform(rx0, rx1, n)
    starts[:, 1] = rng.uniform(ry0, ry1, n)
    starts[:, 2] = rng.uniform(-np.pi, np.pi, n)
    starts[:, 3] = rng.uniform(bx0, bx1, n)
    starts[:, 4] = rng.uniform(by0, by1, n)
    seeds = rng.integers(0, 2**64, size=n, dtype=np.uint64)
    return starts, seeds


@dataclass(frozen=True)
class TrialResults:
    """Outcome of a batch of trials.

    Attributes:
        goals: ``(B,)`` int64, 1 where the trial ended with a goal.
        own_goals: ``(B,)`` int64, 1 where it ended with an own goal.
        steps: ``(B,)`` int64, steps until the trial ended.
        kicks: ``(B,)`` int64, kicker shots that hit the ball (f4).
        touches: ``(B,)`` int64, onsets of robot-ball contact (not kicks).
        selections: ``(B,)`` int64, how many times a module was chosen (Eq. 3).
        usage: ``(B, 11)`` int64, steps each module ran.
        trajectories: ``(R, steps, 6)`` float32 records of the first R trials
            (columns :data:`RECORD_FIELDS`; NaN after the trial ended).
    """

    goals: np.ndarray
    own_goals: np.ndarray
    steps: np.ndarray
    kicks: np.ndarray
    touches: np.ndarray
    selections: np.ndarray
    usage: np.ndarray
    trajectories: np.ndarray


@njit(cache=True, parallel=True)
def _run(
    starts: np.ndarray,
    seeds: np.ndarray,
    owner: np.ndarray,
    sustain: np.ndarray,
    theta: np.ndarray,
    max_steps: np.ndarray,
    pp: np.ndarray,
    cp: np.ndarray,
    mp: np.ndarray,
    use_activation: bool,
    use_termination: bool,
    n_steps: int,
    out: np.ndarray,
    usage: np.ndarray,
    record: np.ndarray,
) -> None:
    n_trials = starts.shape[0]
    n_centres = theta.shape[2]
    for b in prange(n_trials):
        g = owner[b]
        th = theta[g]
        s = np.zeros(STATE_SIZE)
        s[RX], s[RY], s[RTH] = starts[b, 0], starts[b, 1], starts[b, 2]
        s[RC], s[RS] = math.cos(starts[b, 2]), math.sin(starts[b, 2])
        s[BX], s[BY] = starts[b, 3], starts[b, 4]
        rng = np.empty(1, dtype=np.uint64)
        rng[0] = seeds[b]
        x = np.empty(N_FEATURES)
        vis = np.zeros(N_OBJECTS, dtype=np.bool_)
        active = np.ones(N_MODULES, dtype=np.bool_)
        q = np.empty((N_MODULES, n_centres))
        phi = np.empty(PHI_SIZE)
        current = -1
        elapsed = 0
        events = 0
        kicks = 0
        touches = 0
        chosen = 0
        taken = 0
        for t in range(n_steps):
            observe(s, pp, cp, rng, x, vis)
            gap, bearing = nearest_wall(s, pp)
            if current >= 0:
                if not use_termination:
                    current = -1
                elif terminates(
                    goal_achieved(current, x, vis, gap, events, mp),
                    elapsed,
                    max_steps[current],
                    sustain[g, current],
                    rng,
                ):
                    current = -1
            if current < 0:
                if use_activation:
                    for i in range(N_MODULES):
                        active[i] = activation(i, x, vis, gap, mp)
                quadratic_features(x, phi)
                current = select_module(phi, th, active, q)
                elapsed = 0
                chosen += 1
            ul, ur, kick = behaviour(current, x, vis, gap, bearing, mp)
            events = step(s, pp, ul, ur, kick)
            elapsed += 1
            taken = t + 1
            usage[b, current] += 1
            if events & EV_KICK:
                kicks += 1
            if events & EV_TOUCH:
                touches += 1
            if b < record.shape[0]:
                record[b, t, 0] = s[RX]
                record[b, t, 1] = s[RY]
                record[b, t, 2] = s[RTH]
                record[b, t, 3] = s[BX]
                record[b, t, 4] = s[BY]
                record[b, t, 5] = current
            if events & (EV_GOAL | EV_OWN_GOAL):
                break
        out[b, 0] = 1 if events & EV_GOAL else 0
        out[b, 1] = 1 if events & EV_OWN_GOAL else 0
        out[b, 2] = taken
        out[b, 3] = kicks
        out[b, 4] = chosen
        out[b, 5] = touches


def run_trials(
    config: SoccerConfig,
    pp: np.ndarray,
    cp: np.ndarray,
    mp: np.ndarray,
    sustain: np.ndarray,
    centres: np.ndarray,
    matrices: np.ndarray,
    starts: np.ndarray,
    seeds: np.ndarray,
    owner: np.ndarray,
    *,
    use_activation: bool,
    use_termination: bool,
    record: int = 0,
) -> TrialResults:
    """Run a batch of trials of several selectors.

    Args:
        config: supplies ``trial.steps`` and ``modules.max_steps``.
        pp, cp, mp: physics, camera and module parameter vectors.
        sustain: ``(G, 11)`` p_i of each selector.
        centres: ``(G, 11, N, 12)`` c_ij.
        matrices: ``(G, 11, N, 12, 12)`` symmetric W_ij.
        starts: ``(B, 5)`` start positions; seeds: ``(B,)`` uint64 stream seeds.
        owner: ``(B,)`` index of the selector that plays each trial.
        use_activation: apply the activation constraints I_i (else all are 1).
        use_termination: apply the termination constraints T_i (else a module
            runs one step and a new one is chosen).
        record: keep the trajectories of the first ``record`` trials.

    Returns:
        The batch's :class:`TrialResults`.

    Raises:
        ValueError: shapes disagree or an owner index is out of range.
    """
    centres = np.asarray(centres, dtype=np.float64)
    matrices = np.asarray(matrices, dtype=np.float64)
    g = len(np.atleast_1d(sustain))
    if centres.shape[:2] != (g, N_MODULES) or centres.shape[3] != N_FEATURES:
        raise ValueError(f"centres must be (G, {N_MODULES}, N, {N_FEATURES})")
    if matrices.shape != (*centres.shape, N_FEATURES):
        raise ValueError("matrices must be (G, 11, N, 12, 12) matching centres")
    return run_theta(
        config,
        pp,
        cp,
        mp,
        sustain,
        value_coefficients(centres, matrices),
        starts,
        seeds,
        owner,
        use_activation=use_activation,
        use_termination=use_termination,
        record=record,
    )


def run_theta(
    config: SoccerConfig,
    pp: np.ndarray,
    cp: np.ndarray,
    mp: np.ndarray,
    sustain: np.ndarray,
    theta: np.ndarray,
    starts: np.ndarray,
    seeds: np.ndarray,
    owner: np.ndarray,
    *,
    use_activation: bool,
    use_termination: bool,
    record: int = 0,
) -> TrialResults:
    """:func:`run_trials` with the selectors given as value coefficients.

    Args:
        theta: ``(G, 11, N, PHI_SIZE)`` from
            :func:`evorob.soccer.selector.value_coefficients`, or made by hand
            (:mod:`evorob.soccer.baselines` builds fixed-priority selectors so).

    The other arguments and the result are those of :func:`run_trials`.
    """
    starts = np.ascontiguousarray(starts, dtype=np.float64)
    seeds = np.ascontiguousarray(seeds, dtype=np.uint64)
    owner = np.ascontiguousarray(owner, dtype=np.int64)
    sustain = np.ascontiguousarray(sustain, dtype=np.float64)
    theta = np.ascontiguousarray(theta, dtype=np.float64)
    n = len(starts)
    g = len(sustain)
    if starts.shape != (n, 5) or seeds.shape != (n,) or owner.shape != (n,):
        raise ValueError("starts (B, 5), seeds (B,) and owner (B,) must agree")
    if theta.ndim != 4 or theta.shape[:2] != (g, N_MODULES) or theta.shape[3] != PHI_SIZE:
        raise ValueError(f"theta must be (G, {N_MODULES}, N, {PHI_SIZE})")
    if n and (owner.min() < 0 or owner.max() >= g):
        raise ValueError("owner index out of range")
    n_steps = config.trial.steps
    max_steps = np.full(N_MODULES, config.modules.max_steps, dtype=np.int64)
    out = np.zeros((n, 6), dtype=np.int64)
    usage = np.zeros((n, N_MODULES), dtype=np.int64)
    rec = np.full((min(record, n), n_steps, len(RECORD_FIELDS)), np.nan, dtype=np.float32)
    _run(
        starts,
        seeds,
        owner,
        sustain,
        theta,
        max_steps,
        pp,
        cp,
        mp,
        use_activation,
        use_termination,
        n_steps,
        out,
        usage,
        rec,
    )
    return TrialResults(
        out[:, 0], out[:, 1], out[:, 2], out[:, 3], out[:, 5], out[:, 4], usage, rec
    )
