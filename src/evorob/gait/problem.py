"""The gait pipeline's problems: what the engine's executors evaluate.

Parker's method runs many small evolutions (two per leg, then a length sweep
per leg, then several gait populations). The pipeline runs the evolutions of
a stage in lockstep and evaluates all their genomes of one generation as one
batch through an :class:`~evorob.evolve.executors.Executor`, so a stage
spreads over local processes or a Dask cluster like any other experiment:

- :class:`LegStageProblem` scores a :class:`LegBatch`: leg-cycle chromosomes,
  each tagged with its leg and its desired length (0: free length), on the
  leg models of the whole robot. One problem serves the leg stage and every
  sweep step, so an executor ships it to its workers once;
- :class:`~evorob.gait.robot_model.GaitProblem` scores gait chromosomes on the
  robot model (one model serves every gait population);
- :class:`PhysicsCheckProblem` walks gait chromosomes on the physics hexapod
  (section 4.4's real-robot test): fitness is the speed;
- :class:`PipelineProblem` is all of them in one object, so that an executor
  ships it to its workers (starts its process pool) once per run: a
  :class:`GaitBatch` carries the leg-cycle library its gaits index, since the
  library exists only once the leg stages are done.

:class:`PipelineProblem` also runs whole blocks of generations of the
pipeline's evolutions where the executor puts them: an :class:`EvolutionBatch`
holds :class:`EvolutionTask` s (an evolution's state and the generation to run
it to), and its "evaluation" carries each task's new state in the measure
``outcome``. So selection, variation and the CGA's gene-by-gene evaluation run
in the workers too, and the main process only hands states around.

Each genome's score depends only on the genome and its tag (no seed is
used), and a task's outcome only on the task (every draw of generation ``g``
comes from the evolution's seed and ``g``), which is the engine's determinism
contract: the result of a run does not depend on the executor or on how the
batch was split.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from evorob.evolve.loop import Evolution
from evorob.evolve.problem import Evaluation, Problem
from evorob.evolve.select import Roulette
from evorob.gait.calibration import HexapodCalibration
from evorob.gait.cga import CGARates, LegCycleProblem, LegCycleRepresentation, LegModel
from evorob.gait.chromosome import LegCycleLayout
from evorob.gait.gait_chromosome import GaitRates, GaitRepresentation
from evorob.gait.leg_fitness import MEASURES, LegFitness
from evorob.gait.library import LegCycleLibrary
from evorob.gait.physics import PhysicsConfig, PhysicsHexapod
from evorob.gait.robot_model import GaitFitness, GaitModel, GaitProblem

__all__ = [
    "PHYSICS_MEASURES",
    "EvolutionBatch",
    "EvolutionTask",
    "GaitBatch",
    "LegBatch",
    "LegStageProblem",
    "PhysicsCheckProblem",
    "PipelineProblem",
    "heading_degrees",
    "physics_rows",
]

# Side measures of a physics walk, after the speed (the fitness).
PHYSICS_MEASURES = (
    "distance",
    "slip",
    "stable",
    "fallen",
    "lateral",
    "heading",
    "contacts_agree",
)


@dataclass(frozen=True)
class LegBatch:
    """Leg-cycle chromosomes tagged with the leg and desired length that score them.

    Slicing a batch slices all three arrays, which is how executors split it.

    Attributes:
        genomes: ``(n, genes, 3)`` int64 chromosomes.
        legs: ``(n,)`` leg indices (0..5, :data:`~evorob.gait.calibration.LEG_NAMES`).
        lengths: ``(n,)`` desired lengths in pulses; 0 scores the free length.
    """

    genomes: np.ndarray
    legs: np.ndarray
    lengths: np.ndarray

    @classmethod
    def of(cls, parts: Sequence[tuple[np.ndarray, int, int]]) -> LegBatch:
        """One batch from ``(population, leg, desired length)`` parts, in order."""
        genomes = np.concatenate([np.asarray(p, dtype=np.int64) for p, _, _ in parts], axis=0)
        legs = np.concatenate([np.full(len(p), leg, dtype=np.int64) for p, leg, _ in parts])
        lengths = np.concatenate([np.full(len(p), n, dtype=np.int64) for p, _, n in parts])
        return cls(genomes, legs, lengths)

    def __len__(self) -> int:
        return len(self.genomes)

    def __getitem__(self, index: Any) -> LegBatch:
        return LegBatch(self.genomes[index], self.legs[index], self.lengths[index])


class LegStageProblem(Problem):
    """Leg fitness of tagged leg-cycle chromosomes, for all six legs and all lengths.

    Args:
        legs: the six leg models.
        fitness: the leg fitness; its ``desired_length`` is replaced by each
            genome's tag.
        layout: chromosome shape.
        lengths: the desired lengths the batches may ask for (0: free).

    Measures (as :class:`~evorob.gait.cga.LegCycleProblem`): ``forward``,
    ``down``, ``roughness``, ``length``.
    """

    maximize = True

    def __init__(
        self,
        legs: Sequence[LegModel],
        fitness: LegFitness,
        layout: LegCycleLayout,
        lengths: Sequence[int],
    ) -> None:
        self.layout = layout
        self.problems = {
            (i, int(n)): LegCycleProblem(leg, replace(fitness, desired_length=int(n)), layout)
            for i, leg in enumerate(legs)
            for n in lengths
        }

    def problem(self, leg: int, length: int) -> LegCycleProblem:
        """The single-leg problem of ``leg`` at desired length ``length`` (0: free).

        Raises:
            KeyError: a leg or length this problem was not built for.
        """
        return self.problems[(int(leg), int(length))]

    def evaluate(self, genomes: LegBatch, seeds: np.ndarray) -> Evaluation:
        n = len(genomes)
        fitness = np.empty(n)
        measures = {name: np.empty(n) for name in MEASURES[1:]}
        keys = np.stack([genomes.legs, genomes.lengths], axis=1)
        for leg, length in np.unique(keys, axis=0) if n else ():
            index = np.flatnonzero((genomes.legs == leg) & (genomes.lengths == length))
            part = self.problem(leg, length).evaluate(genomes.genomes[index], seeds[index])
            fitness[index] = part.fitness
            for name, values in part.measures.items():
                measures[name][index] = values
        return Evaluation(fitness, measures)


class PhysicsCheckProblem(Problem):
    """Speed of gait chromosomes walked on the physics hexapod (mm per pulse, maximised).

    Every genome gets a fresh :class:`~evorob.gait.physics.PhysicsHexapod`,
    so its walk does not depend on the others in the batch.

    Args:
        calibration: the robot.
        library: the leg-cycle library the gaits index.
        gait_fitness: the robot model's settings (for the pulse commands).
        physics: the physics hexapod's settings.
        pulses: pulses per walk.

    Measures: :data:`PHYSICS_MEASURES` (``fallen`` as 0/1).
    """

    maximize = True

    def __init__(
        self,
        calibration: HexapodCalibration,
        library: LegCycleLibrary,
        gait_fitness: GaitFitness,
        physics: PhysicsConfig,
        pulses: int,
    ) -> None:
        self.calibration = calibration
        self.library = library
        self.gait_fitness = gait_fitness
        self.physics = physics
        self.pulses = pulses

    def walk(self, genome: np.ndarray) -> dict[str, Any]:
        """One gait on a fresh physics hexapod.

        Returns plain data: ``speed`` (mm per pulse forward), ``distance``
        (mm), ``slip``, ``stable``, ``fallen`` (see
        :class:`~evorob.gait.physics.PhysicsResult`), ``lateral`` (mm of
        sideways travel at the end, + left), ``heading`` (degrees the body
        turned by the end, + left), and ``contacts_agree``: the fraction of
        (pulse, foot) pairs where the robot model's foot contact (bearing
        load, or tipped or fallen onto) is the physics foot's contact, over
        the pulses both ran.
        """
        model = GaitModel(self.calibration, self.library, self.gait_fitness)
        robot = PhysicsHexapod(self.calibration, self.physics)
        result = robot.run(model.commands(genome, self.pulses))
        touch = model.trace(genome)["touch"]
        n = min(len(touch), len(result.contacts))
        agree = float((touch[:n] == result.contacts[:n]).mean()) if n else float("nan")
        return {
            "speed": float(result.speed),
            "distance": float(result.distance),
            "slip": float(result.slip),
            "stable": float(result.stable),
            "fallen": bool(result.fallen),
            "lateral": float(result.body[-1, 1]) if len(result.body) else 0.0,
            "heading": heading_degrees(robot),
            "contacts_agree": agree,
        }

    def evaluate(self, genomes, seeds) -> Evaluation:
        walks = [self.walk(g) for g in np.asarray(genomes, dtype=np.int64)]
        return Evaluation(
            np.array([w["speed"] for w in walks], dtype=np.float64),
            {
                name: np.array([float(w[name]) for w in walks], dtype=np.float64)
                for name in PHYSICS_MEASURES
            },
        )


def heading_degrees(robot: PhysicsHexapod) -> float:
    """Yaw of the robot's body now (degrees, + left of the start's forward)."""
    mujoco = robot._mj
    torso = mujoco.mj_name2id(robot.model, mujoco.mjtObj.mjOBJ_BODY, "torso")
    m = robot.data.xmat[torso]
    return float(np.degrees(np.arctan2(m[3], m[0])))


def physics_rows(evaluation: Evaluation) -> list[dict[str, Any]]:
    """The per-gait dicts of a :class:`PhysicsCheckProblem` evaluation (plain data)."""
    rows = []
    for i, speed in enumerate(evaluation.fitness):
        row: dict[str, Any] = {"speed": float(speed)}
        for name in PHYSICS_MEASURES:
            value = float(evaluation.measures[name][i])
            row[name] = bool(value) if name == "fallen" else value
        rows.append(row)
    return rows


@dataclass(frozen=True)
class GaitBatch:
    """Gait chromosomes with the library they index; slicing slices the chromosomes.

    Attributes:
        genomes: ``(n, 7, 2)`` int64 gait chromosomes.
        library: the leg-cycle library.
        physics: walk them on the physics hexapod instead of the robot model.
    """

    genomes: np.ndarray
    library: LegCycleLibrary
    physics: bool = False

    def __len__(self) -> int:
        return len(self.genomes)

    def __getitem__(self, index: Any) -> GaitBatch:
        return GaitBatch(self.genomes[index], self.library, self.physics)


@dataclass(frozen=True)
class EvolutionTask:
    """Generations of one of the pipeline's evolutions, to run where an executor puts it.

    Attributes:
        kind: ``"leg"`` (a leg-cycle run of leg ``leg`` at desired length
            ``length``, 0 for the free length) or ``"gait"`` (a gait
            population on the robot model of ``library``).
        seed: the evolution's seed.
        population: genomes per generation.
        elitism: best genomes kept unchanged.
        rates: :class:`~evorob.gait.cga.CGARates` (leg) or
            :class:`~evorob.gait.gait_chromosome.GaitRates` (gait).
        leg: leg index (leg tasks).
        length: desired length in pulses, 0 free (leg tasks).
        library: the leg-cycle library the gaits index (gait tasks).
        initial: hand-made genomes of generation 0 (a sweep step's start), or None.
        state: :meth:`~evorob.evolve.loop.Evolution.state` to continue from
            (its ``history`` may be cut: the outcome's holds the new rows
            only), or None to start at generation 0.
        until: run until this many generations are told (generation 0 counts).
        snapshots: generations after which the outcome records the best so far.
    """

    kind: str
    seed: int
    population: int
    elitism: int
    rates: CGARates | GaitRates
    leg: int = -1
    length: int = 0
    library: LegCycleLibrary | None = None
    initial: np.ndarray | None = None
    state: dict[str, Any] | None = None
    until: int = 0
    snapshots: tuple[int, ...] = field(default=())

    def __post_init__(self) -> None:
        if self.kind not in ("leg", "gait"):
            raise ValueError(f"EvolutionTask.kind: {self.kind!r} is not 'leg' or 'gait'")
        if self.kind == "gait" and self.library is None:
            raise ValueError("EvolutionTask.library: a gait task needs the leg-cycle library")


@dataclass(frozen=True)
class EvolutionBatch:
    """Bundles of :class:`EvolutionTask` s; slicing slices the bundles.

    An executor splits a batch between its workers by bundles, so the
    pipeline chooses how evolutions are grouped (see
    :meth:`PipelineProblem.evaluate`).

    Attributes:
        bundles: tuples of tasks, each run in order by one call.
    """

    bundles: tuple[tuple[EvolutionTask, ...], ...]

    def __len__(self) -> int:
        return len(self.bundles)

    def __getitem__(self, index: Any) -> EvolutionBatch:
        if isinstance(index, slice):
            return EvolutionBatch(self.bundles[index])
        return EvolutionBatch(tuple(self.bundles[i] for i in np.asarray(index).reshape(-1)))


class PipelineProblem(Problem):
    """Every evaluation of the pipeline: :class:`LegBatch`, :class:`GaitBatch`, or
    blocks of generations of an :class:`EvolutionBatch`.

    Args:
        legs: the leg stages' problem.
        calibration: the robot.
        gait_fitness: the robot model's settings.
        physics: the physics hexapod's settings.
        pulses: pulses per physics walk.
    """

    maximize = True

    def __init__(
        self,
        legs: LegStageProblem,
        calibration: HexapodCalibration,
        gait_fitness: GaitFitness,
        physics: PhysicsConfig,
        pulses: int,
    ) -> None:
        self.legs = legs
        self.calibration = calibration
        self.gait_fitness = gait_fitness
        self.physics = physics
        self.pulses = pulses
        # A worker builds the model of a library once, not once per chunk; the
        # cache never changes a score.
        self._models: dict[bytes, GaitProblem] = {}

    def gait_problem(self, library: LegCycleLibrary) -> GaitProblem:
        """The robot-model problem of ``library``."""
        key = np.asarray(library.lengths).tobytes() + np.asarray(library.genomes).tobytes()
        if key not in self._models:
            self._models.clear()
            self._models[key] = GaitProblem(GaitModel(self.calibration, library, self.gait_fitness))
        return self._models[key]

    def evolution(self, task: EvolutionTask) -> Evolution:
        """The evolution ``task`` describes, at its ``state`` (or not started).

        Raises:
            CheckpointError: ``task.state`` does not fit the evolution.
        """
        if task.kind == "leg":
            problem: Problem = self.legs.problem(task.leg, task.length)
            assert isinstance(problem, LegCycleProblem) and isinstance(task.rates, CGARates)
            rep: LegCycleRepresentation | GaitRepresentation = LegCycleRepresentation(
                problem.leg, problem.fitness, problem.layout, task.rates
            )
        else:
            assert task.library is not None and isinstance(task.rates, GaitRates)
            problem = self.gait_problem(task.library)
            rep = GaitRepresentation(problem.model.layout, task.rates)
        evo = Evolution(
            problem,
            rep,
            Roulette(),
            task.population,
            seed=task.seed,
            elitism=task.elitism,
            initial=task.initial,
        )
        if task.state is not None:
            evo.restore(task.state)
        return evo

    def evolve(self, task: EvolutionTask) -> dict[str, Any]:
        """Run ``task``: its evolution's generations up to ``task.until``, here.

        Returns:
            ``state``: the evolution's state after them, its ``history`` the
            new rows only; ``snapshots``: generation -> (best chromosome,
            fitness, measures) of the best so far, at ``task.snapshots``.
        """
        evo = self.evolution(task)
        told = len(evo.history)
        marks = set(task.snapshots)
        snapshots = {}
        while evo.generation + 1 < task.until:
            record = evo.step()
            if record.generation in marks:
                snapshots[record.generation] = (
                    np.array(evo.best),
                    float(evo.best_fitness),
                    dict(evo.best_measures),
                )
        state = evo.state()
        state["history"] = state["history"][told:]
        return {"state": state, "snapshots": snapshots}

    def evaluate(
        self, genomes: LegBatch | GaitBatch | EvolutionBatch, seeds: np.ndarray
    ) -> Evaluation:
        """Scores of a :class:`LegBatch` or :class:`GaitBatch`; or the outcomes of an
        :class:`EvolutionBatch`'s tasks.

        For an :class:`EvolutionBatch`, the measure ``outcome`` holds per
        bundle the list of its tasks' :meth:`evolve` results, and the fitness
        is the best fitness so far of the bundle's evolutions (``seeds`` are
        not used: each evolution draws from its own seed).
        """
        if isinstance(genomes, EvolutionBatch):
            outcomes = np.empty(len(genomes), dtype=object)
            fitness = np.empty(len(genomes))
            for i, bundle in enumerate(genomes.bundles):
                outcomes[i] = [self.evolve(task) for task in bundle]
                fitness[i] = max((o["state"]["best_fitness"] for o in outcomes[i]), default=np.nan)
            return Evaluation(fitness, {"outcome": outcomes})
        if isinstance(genomes, LegBatch):
            return self.legs.evaluate(genomes, seeds)
        if genomes.physics:
            walker = PhysicsCheckProblem(
                self.calibration, genomes.library, self.gait_fitness, self.physics, self.pulses
            )
            return walker.evaluate(genomes.genomes, seeds)
        return self.gait_problem(genomes.library).evaluate(genomes.genomes, seeds)
