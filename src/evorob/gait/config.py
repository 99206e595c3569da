"""Configuration of the gait pipeline, with the paper's values as the ``paper`` preset."""

from __future__ import annotations

from dataclasses import dataclass, field

from evorob.errors import ConfigError
from evorob.evolve.config import Config, preset
from evorob.gait.cga import CGARates
from evorob.gait.chromosome import LegCycleLayout
from evorob.gait.gait_chromosome import GaitRates
from evorob.gait.leg_fitness import LegFitness
from evorob.gait.physics import PhysicsConfig
from evorob.gait.robot_model import GaitFitness

__all__ = ["GaitConfig", "GaitStage", "LegStage", "RobotConfig", "SweepStage"]

# Section 3.3 and 4.4: the fittest individual saved at these generations.
SNAPSHOTS = (0, 10, 25, 60, 100, 200, 300, 400, 500)


@dataclass(frozen=True)
class RobotConfig:
    """Which robot: a seeded spread of servos, or measured tables.

    Attributes:
        calibration_seed: seed of :meth:`HexapodCalibration.generate`.
        spread: scale of the servo spread (0 = identical servos).
        calibration_file: CSV of measured tables (overrides the two above).
    """

    calibration_seed: int = field(default=1, metadata={"ge": 0})
    spread: float = field(default=1.0, metadata={"ge": 0, "finite": True})
    calibration_file: str = ""


@dataclass(frozen=True)
class LegStage:
    """The single-leg experiments (section 3.2-3.3).

    Attributes:
        population: chromosomes per population (64).
        generations: generations of the free-length and desired-length runs (500).
        elitism: best kept unchanged (the paper is silent; 1).
        desired_length: the desired length of the second experiment (36).
    """

    population: int = field(default=64, metadata={"ge": 2})
    generations: int = field(default=500, metadata={"ge": 1})
    elitism: int = field(default=1, metadata={"ge": 0})
    desired_length: int = field(default=36, metadata={"ge": 1})


@dataclass(frozen=True)
class SweepStage:
    """The length sweep (section 4.1): from ``desired_length`` down to ``low`` and up to ``high``.

    Attributes:
        low, high: end lengths (21, 52).
        generations: generations per length step (200).
    """

    low: int = field(default=21, metadata={"ge": 1})
    high: int = field(default=52, metadata={"ge": 1})
    generations: int = field(default=200, metadata={"ge": 1})


@dataclass(frozen=True)
class GaitStage:
    """The gait GA (section 4.3).

    Attributes:
        populations: independent populations (5).
        population: chromosomes per population (64).
        generations: generations (500).
        elitism: best kept unchanged (1).
    """

    populations: int = field(default=5, metadata={"ge": 1})
    population: int = field(default=64, metadata={"ge": 2})
    generations: int = field(default=500, metadata={"ge": 1})
    elitism: int = field(default=1, metadata={"ge": 0})


@dataclass(frozen=True)
class GaitConfig(Config):
    """The whole incremental pipeline: legs, sweep, gaits, physics check.

    Attributes:
        robot: which robot.
        layout: leg-cycle chromosome shape.
        legs: single-leg experiments.
        leg_fitness: weights of the leg fitness (its ``desired_length`` is
            set per experiment).
        cga: cyclic GA operator rates.
        sweep: the length sweep.
        gaits: the gait GA.
        gait_fitness: weights of the gait fitness.
        gait_rates: gait GA operator rates.
        physics: the physics hexapod.
        physics_pulses: pulses of each physics run.
        workers: local worker processes for the evaluations when the caller
            names no executor (``gait evolve`` without ``--workers``, sweeps);
            the results do not depend on it.
    """

    robot: RobotConfig = field(default_factory=RobotConfig)
    layout: LegCycleLayout = field(default_factory=LegCycleLayout)
    legs: LegStage = field(default_factory=LegStage)
    leg_fitness: LegFitness = field(default_factory=LegFitness)
    cga: CGARates = field(default_factory=CGARates)
    sweep: SweepStage = field(default_factory=SweepStage)
    gaits: GaitStage = field(default_factory=GaitStage)
    gait_fitness: GaitFitness = field(default_factory=GaitFitness)
    gait_rates: GaitRates = field(default_factory=GaitRates)
    physics: PhysicsConfig = field(default_factory=PhysicsConfig)
    physics_pulses: int = field(default=500, metadata={"ge": 1})
    workers: int = field(default=2, metadata={"ge": 1})

    def validate(self) -> None:
        d = self.legs.desired_length
        if not self.sweep.low <= d <= self.sweep.high:
            raise ConfigError(
                f"sweep.low, sweep.high: the sweep must contain the desired length "
                f"(legs.desired_length = {d}), got {self.sweep.low}..{self.sweep.high}"
            )
        for stage in ("legs", "gaits"):
            s = getattr(self, stage)
            if s.elitism >= s.population:
                raise ConfigError(
                    f"{stage}.elitism: {s.elitism} is out of range (accepted: 0 to "
                    f"{stage}.population - 1 = {s.population - 1})"
                )

    @property
    def lengths(self) -> tuple[int, ...]:
        """The library's desired lengths, ascending."""
        return tuple(range(self.sweep.low, self.sweep.high + 1))

    @preset
    def paper(cls) -> GaitConfig:
        """Section 3.2-4.3: 64 x 500 per leg, sweep 21..52 at 200 per step, 5 x 64 x 500 gaits."""
        return cls()

    @preset
    def quick(cls) -> GaitConfig:
        """Well under a minute on two cores: shorter runs, sweep 30..42."""
        return cls(
            legs=LegStage(generations=250),
            sweep=SweepStage(low=30, high=42, generations=60),
            gaits=GaitStage(generations=300),
        )

    @preset
    def smoke(cls) -> GaitConfig:
        """Seconds, for tests."""
        return cls(
            legs=LegStage(population=16, generations=8),
            sweep=SweepStage(low=35, high=37, generations=3),
            gaits=GaitStage(populations=2, population=16, generations=8),
            leg_fitness=LegFitness(pulses=200),
            gait_fitness=GaitFitness(pulses=200),
            physics_pulses=80,
            workers=1,
        )
