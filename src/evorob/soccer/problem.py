"""The soccer problem: a batch of selectors, 30 trials each, in one compiled run.

``evaluate`` draws each individual's trials (start positions as section 4.3,
and a random stream per trial) from the generator of that individual's seed,
runs all trials of the batch in :func:`evorob.soccer.rollout.run_trials`, and
sums the outcomes into f1..f4 (:mod:`evorob.soccer.fitness`). An individual's
result depends only on its genome, its seed and the config.

The four conditions of section 5 differ only in how the trials run:

=============  ===========  ===========  ===============
condition      activation   termination  p_i
=============  ===========  ===========  ===============
none           no           no           (unused)
termination    no           yes          fixed (4.2)
activation     yes          yes          fixed (4.2)
proposed       yes          yes          learned by the GA
=============  ===========  ===========  ===============
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numba
import numpy as np

from evorob.errors import ConfigError
from evorob.evolve.problem import Evaluation, Problem
from evorob.soccer.cameras import camera_params
from evorob.soccer.config import SoccerConfig
from evorob.soccer.fitness import (
    WEIGHT_NAMES,
    AdaptiveWeights,
    combined_fitness,
    normalised_measures,
)
from evorob.soccer.genome import SelectorGenome, stack, unpack
from evorob.soccer.modules import default_sustain, module_params
from evorob.soccer.physics import physics_params
from evorob.soccer.rollout import TrialResults, draw_trials, run_trials

__all__ = ["CONSTRAINTS", "SoccerProblem"]

#: condition -> (activation constraints, termination constraints, learned p_i)
CONSTRAINTS: dict[str, tuple[bool, bool, bool]] = {
    "none": (False, False, False),
    "termination": (False, True, False),
    "activation": (True, True, False),
    "proposed": (True, True, True),
}

NORMALISED = ("goal_rate", "own_goal_rate", "speed", "kick_rate")


class SoccerProblem(Problem):
    """Shooting task of section 4: maximise the combined fitness f_c (Eq. 6).

    Measures of every individual: ``goals``, ``own_goals``, ``steps``, ``kicks``
    (f1..f4 summed over its trials), ``touches`` (robot-ball contacts, not
    kicks), their normalised forms ``goal_rate``,
    ``own_goal_rate``, ``speed``, ``kick_rate``, ``selections`` (module choices
    per trial) and, after :meth:`combine`, the weights ``w_goals`` ...

    Args:
        config: the soccer config.
    """

    maximize = True

    def __init__(self, config: SoccerConfig) -> None:
        self.config = config
        self.use_activation, self.use_termination, self.learn_sustain = CONSTRAINTS[
            config.condition
        ]
        self.pp = physics_params(config)
        self.cp = camera_params(config)
        self.mp = module_params(config)
        self.default_sustain = default_sustain(config)
        self.weights = AdaptiveWeights(config.fitness)
        self.start_weights = self.weights.weights.copy()

    def _set_threads(self) -> None:
        threads = self.config.threads
        if threads:
            if threads > numba.config.NUMBA_NUM_THREADS:
                raise ConfigError(
                    f"threads: {threads} exceeds numba's {numba.config.NUMBA_NUM_THREADS}"
                )
            numba.set_num_threads(threads)

    def play(
        self,
        genomes: Sequence[SelectorGenome],
        seeds: np.ndarray,
        trials: int | None = None,
        record: int = 0,
    ) -> TrialResults:
        """Run ``trials`` trials of every genome (all in one batch).

        Args:
            genomes: the selectors.
            seeds: ``(G,)`` one seed per genome; its generator draws the trials.
            trials: trials per genome (default ``trial.trials``).
            record: keep the trajectories of the first ``record`` trials of the batch.

        Returns:
            Per-trial results, genome after genome (``G * trials`` rows).
        """
        genomes = list(genomes)
        trials = self.config.trial.trials if trials is None else trials
        if len(seeds) != len(genomes):
            raise ValueError(f"{len(seeds)} seeds for {len(genomes)} genomes")
        sustain, centres, weights = stack(genomes)
        if not self.learn_sustain:
            sustain = np.broadcast_to(self.default_sustain, sustain.shape)
        starts = np.empty((len(genomes) * trials, 5))
        stream = np.empty(len(genomes) * trials, dtype=np.uint64)
        for i, seed in enumerate(seeds):
            rng = np.random.default_rng(int(seed))
            rows = slice(i * trials, (i + 1) * trials)
            starts[rows], stream[rows] = draw_trials(rng, trials, self.config.trial)
        self._set_threads()
        return run_trials(
            self.config,
            self.pp,
            self.cp,
            self.mp,
            sustain,
            centres,
            unpack(weights),
            starts,
            stream,
            np.repeat(np.arange(len(genomes)), trials),
            use_activation=self.use_activation,
            use_termination=self.use_termination,
            record=record,
        )

    def evaluate(self, genomes: Sequence[SelectorGenome], seeds: np.ndarray) -> Evaluation:
        """f1..f4 of each genome over its trials; fitness with the starting weights."""
        genomes = list(genomes)
        n = len(genomes)
        if n == 0:
            return Evaluation(np.empty(0), {k: np.empty(0) for k in self._measure_names()})
        t = self.config.trial.trials
        res = self.play(genomes, np.asarray(seeds, dtype=np.uint64))

        def per(values: np.ndarray) -> np.ndarray:
            return values.reshape(n, t)

        norm = normalised_measures(
            per(res.goals),
            per(res.own_goals),
            per(res.steps),
            per(res.kicks),
            self.config.trial.steps,
            self.config.fitness.kick_cap,
        )
        measures = {
            "goals": per(res.goals).sum(axis=1),
            "own_goals": per(res.own_goals).sum(axis=1),
            "steps": per(res.steps).sum(axis=1),
            "kicks": per(res.kicks).sum(axis=1),
            "touches": per(res.touches).sum(axis=1),
            "selections": per(res.selections).mean(axis=1),
        }
        for k, name in enumerate(NORMALISED):
            measures[name] = norm[:, k]
        fitness = combined_fitness(norm, self.start_weights)
        return Evaluation(fitness, measures)

    @staticmethod
    def _measure_names() -> list[str]:
        return ["goals", "own_goals", "steps", "kicks", "touches", "selections", *NORMALISED]

    def combine(self, evaluation: Evaluation, generation: int) -> Evaluation:
        """Eq. 6 with this generation's weights (adaptive or fixed); logs the weights."""
        norm = np.stack([np.asarray(evaluation.measures[k], np.float64) for k in NORMALISED], 1)
        weights = self.weights.weights_for(norm, generation)
        measures = dict(evaluation.measures)
        for name, w in zip(WEIGHT_NAMES, weights):
            measures[name] = np.full(len(evaluation), w)
        return Evaluation(combined_fitness(norm, weights), measures)

    def state(self) -> dict[str, Any]:
        return {"weights": self.weights.state()}

    def set_state(self, state: Mapping[str, Any]) -> None:
        if state:
            self.weights.set_state(state["weights"])
