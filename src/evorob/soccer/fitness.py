"""Fitness measures f1..f4 (section 4.3) and their combination f_c = sum_i w_i f_i (Eq. 6).

The four measures of an individual over its T trials (logged raw, as the
paper defines them):

- f1 ``goals``: goals scored;
- f2 ``own_goals``: goals lost (the ball in the robot's own goal);
- f3 ``steps``: steps until all trials ended (trials end at a goal or after S steps);
- f4 ``kicks``: kicker shots that hit the ball (the robot touching the ball
  is not a kick; touches are logged apart, see :class:`~evorob.soccer.rollout.TrialResults`).

Eq. 6 sums them with weights; to make the weights comparable the sum uses the
measures normalised to [0, 1] (:func:`normalised_measures`):

- g1 = f1 / T, the goal rate;
- g2 = f2 / T, the own-goal rate (weighted negatively);
- g3 = mean over trials of ``goal * (1 - steps / S)``: the time saved by the
  trials that ended in a goal. f3 enters only through goals so that an own
  goal, which also ends a trial early, is never rewarded for it;
- g4 = mean over trials of ``min(kicks, kick_cap) / kick_cap``, a bounded
  shaping term.

``f_c = w1 g1 - w2 g2 + w3 g3 + w4 g4`` with ``w >= 0``, ``sum w = 1``.

**Adaptive rule (ours).** The paper uses "the adaptive fitness function [10]"
in which "the weights are modified considering the relationships among the
changes of the four evaluations through the evolution process", without the
formula. Ours moves weight from the measures that are improving to those
that are not, so that the search keeps pressure on what is not yet learned.
After generation g, with population means mu_i(g) of the signed measures
``s_i g_i`` (s = +1, -1, +1, +1):

1. progress ``d_i = mu_i(g) - mu_i(g - 1)`` (no update after generation 0);
2. ``w_i <- w_i * exp(-eta * d_i / (max_k |d_k| + 1e-3))``: the fastest
   improving measure loses a factor up to ``e^-eta``, a regressing one gains;
   the ``1e-3`` keeps the step small when nothing changes;
3. ``w_i <- max(w_i, 0.02)``, renormalise to sum 1, then lift the goal weight
   to at least ``min_goal_share`` (taking the difference from the others in
   proportion) so that scoring always dominates the shaping terms.

Generation g's fitness uses the weights made after generation g - 1. The
weights are written into every row of the run's ``generations.csv``
(``mean_w_goals`` ...) and kept in the problem's checkpointed state, so a
resumed run continues with exactly the same weights. ``fitness.adaptive =
false`` keeps the starting weights: the fixed-weight alternative.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from evorob.soccer.config import FitnessConfig

__all__ = ["MEASURES", "WEIGHT_NAMES", "AdaptiveWeights", "combined_fitness", "normalised_measures"]

#: Raw measures f1..f4, in order.
MEASURES: tuple[str, ...] = ("goals", "own_goals", "steps", "kicks")
#: Names of the weights w1..w4 in the logged measures.
WEIGHT_NAMES: tuple[str, ...] = ("w_goals", "w_own_goals", "w_speed", "w_kicks")
SIGNS = np.array([1.0, -1.0, 1.0, 1.0])
_FLOOR = 0.02


def normalised_measures(
    goals: np.ndarray,
    own_goals: np.ndarray,
    steps: np.ndarray,
    kicks: np.ndarray,
    trial_steps: int,
    kick_cap: int,
) -> np.ndarray:
    """g1..g4 of every individual from its per-trial outcomes.

    Args:
        goals, own_goals, steps, kicks: ``(G, T)`` per-trial outcomes.
        trial_steps: S, the length of a trial in steps.
        kick_cap: kicks counted per trial at most.

    Returns:
        ``(G, 4)`` float64 in [0, 1].
    """
    goals = np.asarray(goals, dtype=np.float64)
    out = np.empty((len(goals), 4))
    out[:, 0] = goals.mean(axis=1)
    out[:, 1] = np.asarray(own_goals, dtype=np.float64).mean(axis=1)
    out[:, 2] = (goals * (1.0 - np.asarray(steps) / trial_steps)).mean(axis=1)
    out[:, 3] = (np.minimum(kicks, kick_cap) / kick_cap).mean(axis=1)
    return out


def combined_fitness(normalised: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Eq. 6 on normalised measures: ``(G, 4), (4,) -> (G,)``."""
    return normalised @ (SIGNS * np.asarray(weights, dtype=np.float64))


def _normalise(weights: np.ndarray, min_goal_share: float) -> np.ndarray:
    w = np.maximum(np.asarray(weights, dtype=np.float64), _FLOOR)
    w = w / w.sum()
    if w[0] < min_goal_share:
        rest = w[1:] / w[1:].sum()
        w = np.concatenate([[min_goal_share], rest * (1.0 - min_goal_share)])
    return w


class AdaptiveWeights:
    """The weights of Eq. 6 and their per-generation update (module docstring).

    Args:
        config: the fitness settings (starting weights, eta, goal share).
    """

    def __init__(self, config: FitnessConfig) -> None:
        self.config = config
        self.weights = _normalise(np.array(config.weights), config.min_goal_share)
        self.previous: np.ndarray | None = None
        self.generation = -1
        self.used = self.weights.copy()

    def weights_for(self, normalised: np.ndarray, generation: int) -> np.ndarray:
        """The weights of ``generation``; then update for the next one.

        Calling it again for the same generation returns the same weights and
        changes nothing.

        Args:
            normalised: ``(G, 4)`` normalised measures of the whole population.
            generation: the generation's index.
        """
        if generation == self.generation:
            return self.used.copy()
        used = self.weights.copy()
        means = (np.asarray(normalised, dtype=np.float64) * SIGNS).mean(axis=0)
        if self.config.adaptive and self.previous is not None:
            d = means - self.previous
            scale = np.abs(d).max() + 1e-3
            w = used * np.exp(-self.config.rate * d / scale)
            self.weights = _normalise(w, self.config.min_goal_share)
        self.previous = means
        self.generation = generation
        self.used = used
        return used.copy()

    def state(self) -> dict[str, Any]:
        return {
            "weights": self.weights.tolist(),
            "previous": None if self.previous is None else self.previous.tolist(),
            "generation": self.generation,
            "used": self.used.tolist(),
        }

    def set_state(self, state: Mapping[str, Any]) -> None:
        self.weights = np.array(state["weights"], dtype=np.float64)
        prev = state["previous"]
        self.previous = None if prev is None else np.array(prev, dtype=np.float64)
        self.generation = int(state["generation"])
        self.used = np.array(state["used"], dtype=np.float64)
