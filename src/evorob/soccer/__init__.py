"""Uchibe, Yanase and Asada: evolution for behaviour selection accelerated by
activation/termination constraints, on a batched robot-soccer simulator.

Nouns: a :class:`SoccerConfig`; the :class:`SelectorGenome` of section 3 and its
:class:`SelectorRepresentation`; the :class:`SoccerProblem` that plays whole
trials of a population at once (:func:`run_trials`); the engine
:class:`SoccerExperiment`; :func:`run_study` for the four conditions of section 5;
:func:`score_selectors` for modules alone and hand selectors without evolution,
:func:`run_ablation` for what makes the conditions fail or learn.
The Gymnasium environment lives in :mod:`evorob.soccer.env` (needs gymnasium).
"""

from __future__ import annotations

from evorob.soccer.ablation import run_ablation, summarise_ablation
from evorob.soccer.baselines import score_selectors
from evorob.soccer.config import CONDITIONS, SoccerConfig
from evorob.soccer.experiment import SoccerExperiment
from evorob.soccer.fitness import AdaptiveWeights
from evorob.soccer.genome import SelectorGenome
from evorob.soccer.modules import MODULE_NAMES
from evorob.soccer.problem import SoccerProblem
from evorob.soccer.representation import SelectorRepresentation
from evorob.soccer.rollout import TrialResults, run_trials
from evorob.soccer.study import run_study, summarise_study

__all__ = [
    "CONDITIONS",
    "MODULE_NAMES",
    "AdaptiveWeights",
    "SelectorGenome",
    "SelectorRepresentation",
    "SoccerConfig",
    "SoccerExperiment",
    "SoccerProblem",
    "TrialResults",
    "run_ablation",
    "run_study",
    "run_trials",
    "score_selectors",
    "summarise_ablation",
    "summarise_study",
]
