"""Built-in test problems for the engine (no robots): OneMax and Rastrigin.

They back ``evorob demo``, the engine's tests and ``benchmarks/engine.py``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from evorob.errors import ConfigError
from evorob.evolve.config import Config, preset
from evorob.evolve.genomes import BitString, RealVector
from evorob.evolve.problem import Evaluation, Problem
from evorob.evolve.runner import Experiment, Setup
from evorob.evolve.select import (
    Roulette,
    StochasticUniversal,
    Tournament,
    Truncation,
)

__all__ = ["DemoConfig", "DemoExperiment", "OneMax", "Rastrigin", "SelectionConfig"]


@dataclass(frozen=True)
class OneMax(Problem):
    """Count of ones in a bit string (maximise); ``noise`` adds seeded N(0, noise^2).

    ``delay`` sleeps that many seconds per batch (for kill-and-resume tests).
    """

    noise: float = 0.0
    delay: float = 0.0
    maximize: bool = True

    def evaluate(self, genomes, seeds):
        genomes = np.asarray(genomes)
        fitness = genomes.sum(axis=1).astype(np.float64)
        if self.noise:
            fitness += self.noise * np.array([np.random.default_rng(s).normal() for s in seeds])
        if self.delay:
            time.sleep(self.delay)
        return Evaluation(fitness, {"ones": genomes.sum(axis=1)})


@dataclass(frozen=True)
class Rastrigin(Problem):
    """Rastrigin's function on ``[-5.12, 5.12]^n`` (minimise; optimum 0 at the origin)."""

    delay: float = 0.0
    maximize: bool = False

    def evaluate(self, genomes, seeds):
        x = np.asarray(genomes, dtype=np.float64)
        f = 10.0 * x.shape[1] + (x * x - 10.0 * np.cos(2 * np.pi * x)).sum(axis=1)
        if self.delay:
            time.sleep(self.delay)
        return Evaluation(f, {"distance": np.sqrt((x * x).sum(axis=1))})


@dataclass(frozen=True)
class SelectionConfig:
    """Parent selection settings."""

    scheme: Literal["tournament", "roulette", "sus", "truncation"] = "tournament"
    tournament_size: int = field(default=3, metadata={"ge": 1})
    truncation_fraction: float = field(default=0.5, metadata={"gt": 0, "le": 1})

    def build(self):
        if self.scheme == "tournament":
            return Tournament(self.tournament_size)
        if self.scheme == "roulette":
            return Roulette()
        if self.scheme == "sus":
            return StochasticUniversal()
        return Truncation(self.truncation_fraction)


@dataclass(frozen=True)
class DemoConfig(Config):
    """A small GA on a built-in test problem."""

    problem: Literal["rastrigin", "onemax"] = "rastrigin"
    dimensions: int = field(default=10, metadata={"ge": 1})
    population_size: int = field(default=200, metadata={"ge": 2})
    generations: int = field(default=60, metadata={"ge": 1})
    elitism: int = field(default=2, metadata={"ge": 0})
    p_crossover: float = field(default=0.9, metadata={"ge": 0, "le": 1})
    p_mutation: float = field(default=0.1, metadata={"ge": 0, "le": 1})
    sigma: float = field(default=0.05, metadata={"gt": 0, "finite": True})
    selection: SelectionConfig = field(default_factory=SelectionConfig)
    target: float | None = field(default=None, metadata={"finite": True})
    delay: float = field(default=0.0, metadata={"ge": 0, "finite": True})

    def validate(self) -> None:
        if self.elitism >= self.population_size:
            raise ConfigError(
                f"elitism: {self.elitism} is out of range (accepted: 0 to "
                f"population_size - 1 = {self.population_size - 1})"
            )

    @preset
    def paper(cls) -> DemoConfig:
        return cls(dimensions=20, population_size=500, generations=200)

    @preset
    def quick(cls) -> DemoConfig:
        return cls()

    @preset
    def smoke(cls) -> DemoConfig:
        return cls(population_size=40, generations=8)


class DemoExperiment(Experiment):
    """The engine demo: Rastrigin with BLX-alpha, or OneMax with two-point crossover."""

    name = "demo"
    config_class = DemoConfig

    def build(self, config: DemoConfig) -> Setup:
        if config.problem == "rastrigin":
            problem: Problem = Rastrigin(delay=config.delay)
            rep = RealVector(
                config.dimensions,
                -5.12,
                5.12,
                p_crossover=config.p_crossover,
                p_mutation=config.p_mutation,
                sigma=config.sigma,
            )
        else:
            problem = OneMax(delay=config.delay)
            rep = BitString(config.dimensions, p_crossover=config.p_crossover)
        return Setup(
            problem=problem,
            representation=rep,
            selection=config.selection.build(),
            population_size=config.population_size,
            generations=config.generations,
            elitism=config.elitism,
            target=config.target,
        )


# The report's entry for the demo (see evorob.registry.REPORTS): no paper.
PAPER = {
    "title": "Engine demo: a GA on Rastrigin's function",
    "claims": [],
    "seeds": 0,
    "verdict": "The engine demo has no paper; it checks the engine end to end "
    "(Rastrigin's optimum is 0).",
}
