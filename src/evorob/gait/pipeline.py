"""The whole incremental pipeline of the paper, staged, on the engine's executors, resumable.

Phases, in order:

1. ``legs`` (section 3.3): per leg, a free-length run and a desired-length
   run (36), each ``legs.generations`` generations of 64 chromosomes: twelve
   evolutions.
2. ``sweep`` steps ``k = 1, 2, ...`` (section 4.1): per leg, length
   ``36 - k`` from step ``k - 1``'s population going down (to ``sweep.low``)
   and ``36 + k`` going up (to ``sweep.high``), ``sweep.generations`` per
   step; step 0 is the desired-length run's final population. The best of
   every length goes into the :class:`LegCycleLibrary`.
3. ``gaits`` (section 4.3): ``gaits.populations`` gait populations on the
   robot model, with the best saved at generations 0, 10, 25, 60, 100, 200,
   300, 400, 500.
4. ``physics`` (section 4.4, Figures 7 and 8): the saved gaits of the first
   population and the final gait of every population on the physics hexapod.

The evolutions of a phase advance together in blocks of at most
:data:`BLOCK` generations (cut at the checkpoints): each block sends every
evolution's state to the executor as an
:class:`~evorob.gait.problem.EvolutionBatch`, the workers run the block's
generations of their evolutions whole (selection, variation with the CGA's
gene-by-gene evaluation, evaluation), and the new states come back. The main
process only hands states around, so the phase spreads over the workers with
no serial part between generations.

Seeds: every evolution has its own seed from the run seed, the same as when
each leg and each population ran as a separate job (``spawn_seeds(seed, 6,
1)`` for the legs, then per leg ``spawn_seeds(leg_seed, 3 + lengths)``: free,
desired, unused, then one per sweep length; ``spawn_seeds(seed, populations,
2)`` for the gait populations), and every draw of generation ``g`` comes from
``(evolution seed, g)``. So the result depends on the run seed and the config
only: not on the executor, the number of workers, or a resume.

Checkpoints (``checkpoint/`` of the run directory): ``state.pkl`` holds the
phase and the state of its evolutions, saved every ``checkpoint_every``
generations of the phase and when a phase ends; a finished phase's results
go once into ``phase<i>.pkl`` before ``state.pkl`` moves past it. Both are
written atomically, so a run killed at any moment resumes from its last
checkpoint and ends exactly as the uninterrupted run. A stage of ``G``
generations is ``G + 1`` engine generations: generation 0, the initial
population, then ``G`` of variation.
"""

from __future__ import annotations

import math
import pickle
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from evorob.errors import CheckpointError, ConfigError
from evorob.evolve.checkpoint import load_checkpoint, save_checkpoint
from evorob.evolve.executors import Executor, SerialExecutor
from evorob.evolve.loop import Evolution, Result
from evorob.evolve.rng import spawn_seeds
from evorob.gait.calibration import LEG_NAMES, HexapodCalibration, load_calibration
from evorob.gait.cga import LegModel
from evorob.gait.config import SNAPSHOTS, GaitConfig
from evorob.gait.gait_chromosome import decode_gait
from evorob.gait.library import LegCycleLibrary
from evorob.gait.problem import (
    EvolutionBatch,
    EvolutionTask,
    GaitBatch,
    LegStageProblem,
    PhysicsCheckProblem,
    PipelineProblem,
    physics_rows,
)
from evorob.gait.robot_model import GaitModel, GaitProblem
from evorob.gait.tripod import tripod_report
from evorob.io import atomic_write_pickle

__all__ = [
    "BLOCK",
    "GaitPopulationResult",
    "GaitRun",
    "LegResult",
    "Phase",
    "PipelineResult",
    "build_calibration",
    "phases",
    "physics_check",
    "run_pipeline",
    "snapshot_generations",
]

# Branches of the seed tree under the run seed.
_LEGS, _GAITS = 1, 2
# Version of the checkpoint layout below.
_FORMAT = 1
#: Most generations a phase's evolutions run per round trip to the executor.
#: Ours (the paper is silent, and the result does not depend on it): long
#: enough that shipping the states costs little next to the generations,
#: short enough that a block of a 12-evolution leg phase takes well under a
#: second on two cores, so progress and ``wall_time`` stops stay prompt.
BLOCK = 50


def build_calibration(config: GaitConfig) -> HexapodCalibration:
    """The robot of ``config.robot``: measured tables, or a seeded spread.

    Raises:
        DataError: the calibration file is missing or malformed.
    """
    robot = config.robot
    if robot.calibration_file:
        return load_calibration(robot.calibration_file)
    return HexapodCalibration.generate(
        np.random.default_rng(robot.calibration_seed), spread=robot.spread
    )


# A library entry must be this close to its desired length (pulses).
LENGTH_TOLERANCE = 1


def library_entry(evo: Evolution, desired: int) -> tuple[np.ndarray, float]:
    """The library's chromosome for ``desired``: the best so far if its cycle is
    within :data:`LENGTH_TOLERANCE` pulses of ``desired``, else the fittest of the
    final population that is, else (none is) the best so far."""
    if abs(evo.best_measures["length"] - desired) <= LENGTH_TOLERANCE:
        return np.array(evo.best), float(evo.best_fitness)
    ev = evo.evaluation
    ok = np.flatnonzero(np.abs(np.asarray(ev.measures["length"]) - desired) <= LENGTH_TOLERANCE)
    if len(ok) == 0:
        return np.array(evo.best), float(evo.best_fitness)
    i = int(ok[np.argmax(np.asarray(ev.fitness)[ok])])
    return np.array(evo.population[i]), float(ev.fitness[i])


def snapshot_generations(generations: int) -> list[int]:
    """The paper's snapshot generations that a run of ``generations`` reaches."""
    return sorted({g for g in SNAPSHOTS if g <= generations} | {generations})


@dataclass
class LegResult:
    """What one leg's experiments produced.

    Attributes:
        leg: leg name.
        free: per-generation rows of the free-length run.
        free_best: its best chromosome; ``free_fitness``, ``free_length``.
        desired: rows of the desired-length run; ``desired_best`` etc. alike.
        sweep: rows of the sweep, with a ``desired_length`` column.
        entries: library entries ``desired length -> (chromosome, fitness)``.
    """

    leg: str
    free: list[dict[str, float]]
    free_best: np.ndarray
    free_fitness: float
    free_length: int
    desired: list[dict[str, float]]
    desired_best: np.ndarray
    desired_fitness: float
    desired_length: int
    sweep: list[dict[str, float]]
    entries: dict[int, tuple[np.ndarray, float]]


@dataclass
class GaitPopulationResult:
    """One gait population's run.

    Attributes:
        population: index (0-based).
        history: per-generation rows.
        best: best gait chromosome; ``fitness`` and ``measures`` its model scores.
        snapshots: generation -> (chromosome, fitness, measures) of the best so far.
    """

    population: int
    history: list[dict[str, float]]
    best: np.ndarray
    fitness: float
    measures: dict[str, float]
    snapshots: dict[int, tuple[np.ndarray, float, dict[str, float]]]


@dataclass
class PipelineResult:
    """Everything the pipeline produced (:func:`evorob.gait.output.write_run` writes it)."""

    config: GaitConfig
    calibration: HexapodCalibration
    legs: list[LegResult]
    library: LegCycleLibrary
    gaits: list[GaitPopulationResult]
    tripods: list[dict[str, Any]]
    physics_snapshots: dict[int, dict[str, Any]]
    physics_final: list[dict[str, Any]]


def physics_check(
    config: GaitConfig,
    calibration: HexapodCalibration,
    library: LegCycleLibrary,
    genome: np.ndarray,
) -> dict[str, Any]:
    """Run one gait on the physics hexapod: speed, distance, slip, stability (plain data)."""
    problem = PhysicsCheckProblem(
        calibration, library, config.gait_fitness, config.physics, config.physics_pulses
    )
    return problem.walk(genome)


@dataclass(frozen=True)
class Phase:
    """One phase of the pipeline.

    Attributes:
        kind: ``legs``, ``sweep``, ``gaits`` or ``physics``.
        step: the sweep step (1, 2, ...); 0 for the other phases.
        generations: engine generations of its evolutions (1 for ``physics``).
    """

    kind: str
    step: int
    generations: int

    @property
    def name(self) -> str:
        return f"sweep {self.step}" if self.kind == "sweep" else self.kind


def phases(config: GaitConfig) -> list[Phase]:
    """The phases of ``config``'s pipeline, in order."""
    d = config.legs.desired_length
    steps = max(d - config.sweep.low, config.sweep.high - d)
    return [
        Phase("legs", 0, config.legs.generations + 1),
        *(Phase("sweep", k, config.sweep.generations + 1) for k in range(1, steps + 1)),
        Phase("gaits", 0, config.gaits.generations + 1),
        Phase("physics", 0, 1),
    ]


# A phase's evolutions: (evolution, leg, desired length) for legs and sweep
# steps; (evolution, population, -1) for gaits.
_Member = tuple[Evolution, int, int]
# The same with the task that builds the evolution.
_Spec = tuple[EvolutionTask, int, int]


class GaitRun:
    """One seed's pipeline: runs its phases, checkpoints, resumes.

    Args:
        config: the pipeline's settings.
        seed: run seed.
        executor: where evaluations run (default: in this process).
        checkpoint_dir: where checkpoints go (None: no checkpoints).
        checkpoint_every: save the running phase every this many generations.
        progress: called as ``progress(phase name, done, total)`` after each
            block of generations (:data:`BLOCK` at most), where ``done`` and
            ``total`` count generations over the whole pipeline.

    Raises:
        ConfigError: ``checkpoint_every`` below 1.
    """

    def __init__(
        self,
        config: GaitConfig,
        seed: int,
        *,
        executor: Executor | None = None,
        checkpoint_dir: str | Path | None = None,
        checkpoint_every: int = 1,
        progress: Callable[[str, int, int], None] | None = None,
    ) -> None:
        if checkpoint_every < 1:
            raise ConfigError(f"checkpoint_every: must be >= 1, got {checkpoint_every}")
        self.config = config
        self.seed = int(seed)
        self.executor = executor or SerialExecutor()
        self.checkpoint_dir = Path(checkpoint_dir) if checkpoint_dir is not None else None
        self.checkpoint_every = checkpoint_every
        self.report = progress or (lambda name, done, total: None)
        self.phases = phases(config)
        self.total = sum(p.generations for p in self.phases)
        self.calibration = build_calibration(config)
        self.legs = [LegModel.from_calibration(self.calibration, i) for i in range(6)]
        self.leg_seeds = [
            spawn_seeds(s, 3 + len(config.lengths)) for s in spawn_seeds(self.seed, 6, _LEGS)
        ]
        self.gait_seeds = spawn_seeds(self.seed, config.gaits.populations, _GAITS)
        self.leg_problem = LegStageProblem(
            self.legs, config.leg_fitness, config.layout, (0, *config.lengths)
        )
        # One problem for every phase: the executor starts its workers once.
        self.problem = PipelineProblem(
            self.leg_problem,
            self.calibration,
            config.gait_fitness,
            config.physics,
            config.physics_pulses,
        )
        self._gait_problem: GaitProblem | None = None
        self.phase = 0  # index of the running (or next) phase
        self.results: list[Any] = []  # results of the finished phases
        self.members: list[_Member] | None = None
        self.tasks: list[EvolutionTask] = []  # what builds each member, in order
        self.snapshots: list[dict[int, tuple[np.ndarray, float, dict[str, float]]]] = []
        self.evaluations = 0  # of the finished phases

    # status ------------------------------------------------------------------------

    @property
    def done(self) -> int:
        """Generations done over the whole pipeline."""
        done = sum(p.generations for p in self.phases[: self.phase])
        if self.members:
            done += self.members[0][0].generation + 1
        return done

    @property
    def complete(self) -> bool:
        return self.phase == len(self.phases)

    def _evaluations(self) -> int:
        return self.evaluations + sum(e.evaluations for e, _, _ in self.members or ())

    # phases ------------------------------------------------------------------------

    def _leg_task(self, leg: int, length: int, seed: int, initial=None) -> EvolutionTask:
        cfg = self.config
        return EvolutionTask(
            "leg",
            int(seed),
            cfg.legs.population,
            cfg.legs.elitism,
            cfg.cga,
            leg=leg,
            length=length,
            initial=initial,
        )

    def _sweep_lengths(self, step: int) -> list[tuple[int, int]]:
        """``(direction, length)`` of sweep step ``step``: down first, then up."""
        cfg = self.config
        d = cfg.legs.desired_length
        out = []
        if d - step >= cfg.sweep.low:
            out.append((-1, d - step))
        if d + step <= cfg.sweep.high:
            out.append((1, d + step))
        return out

    def _start_population(self, leg: int, direction: int, step: int) -> np.ndarray:
        """The population a sweep step starts from: the previous step's, or the desired run's."""
        if step == 1:
            return self.results[0]["populations"][leg]
        return self.results[step - 1][(leg, direction)]["population"]

    def _specs(self, phase: Phase) -> list[_Spec]:
        cfg = self.config
        if phase.kind == "legs":
            d = cfg.legs.desired_length
            return [
                (self._leg_task(leg, length, self.leg_seeds[leg][k]), leg, length)
                for leg in range(6)
                for k, length in ((0, 0), (1, d))
            ]
        if phase.kind == "sweep":
            return [
                (
                    self._leg_task(
                        leg,
                        length,
                        self.leg_seeds[leg][3 + cfg.lengths.index(length)],
                        initial=self._start_population(leg, direction, phase.step),
                    ),
                    leg,
                    length,
                )
                for leg in range(6)
                for direction, length in self._sweep_lengths(phase.step)
            ]
        library = self.gait_problem().model.library
        return [
            (
                EvolutionTask(
                    "gait",
                    int(self.gait_seeds[p]),
                    cfg.gaits.population,
                    cfg.gaits.elitism,
                    cfg.gait_rates,
                    library=library,
                    snapshots=tuple(snapshot_generations(cfg.gaits.generations)),
                ),
                p,
                -1,
            )
            for p in range(cfg.gaits.populations)
        ]

    def _start(self, phase: Phase) -> None:
        """Build the evolutions of ``phase``, none of them started."""
        specs = self._specs(phase)
        self.tasks = [task for task, _, _ in specs]
        self.members = [(self.problem.evolution(task), p, n) for task, p, n in specs]

    def library(self) -> LegCycleLibrary:
        """The leg-cycle library of the finished leg and sweep phases."""
        return LegCycleLibrary.from_entries(
            [self._leg_result(leg).entries for leg in range(6)], self.config.layout
        )

    def gait_problem(self) -> GaitProblem:
        if self._gait_problem is None:
            model = GaitModel(self.calibration, self.library(), self.config.gait_fitness)
            self._gait_problem = GaitProblem(model)
        return self._gait_problem

    def _block(self, phase: Phase, until: int) -> None:
        """Run the phase's evolutions on the executor until ``until`` generations are told.

        The evolutions go in ``2 x workers`` bundles of near-equal size (one
        per executor chunk, two rounds per worker), each run whole by one
        worker; the new states replace the old ones here. Each evolution
        draws only from its own seed, so the bundling changes nothing.
        """
        assert self.members is not None
        tasks = []
        for task, (evo, _, _) in zip(self.tasks, self.members, strict=True):
            # The history stays here: the workers return the new rows only.
            fresh = evo.generation < 0
            state = None if fresh else {**evo.state(), "history": []}
            tasks.append(
                replace(task, state=state, initial=task.initial if fresh else None, until=until)
            )
        groups = np.array_split(np.arange(len(tasks)), min(len(tasks), 2 * self.executor.workers))
        batch = EvolutionBatch(tuple(tuple(tasks[i] for i in g) for g in groups))
        seeds = np.zeros(len(batch), dtype=np.uint64)  # each evolution draws from its own seed
        evaluation = self.executor.evaluate(self.problem, batch, seeds)
        outcomes = [o for bundle in evaluation.measures["outcome"] for o in bundle]
        for (evo, p, _), outcome in zip(self.members, outcomes, strict=True):
            state = outcome["state"]
            evo.restore({**state, "history": evo.history + state["history"]})
            if phase.kind == "gaits":
                self.snapshots[p].update(outcome["snapshots"])

    def _block_end(self, phase: Phase, done: int) -> int:
        """Where the block starting after ``done`` generations ends: :data:`BLOCK`
        later, at the next checkpoint, or at the phase's end, whichever comes first."""
        end = min(phase.generations, done + BLOCK)
        if self.checkpoint_dir is not None:
            end = min(end, (done // self.checkpoint_every + 1) * self.checkpoint_every)
        return end

    def _phase_result(self, phase: Phase) -> Any:
        assert self.members is not None
        if phase.kind == "legs":
            return {
                "free": [evo.result() for evo, _, n in self.members if n == 0],
                "desired": [evo.result() for evo, _, n in self.members if n != 0],
                "populations": [evo.population for evo, _, n in self.members if n != 0],
                "entries": [library_entry(evo, n) for evo, _, n in self.members if n != 0],
            }
        if phase.kind == "sweep":
            d = self.config.legs.desired_length
            return {
                (leg, 1 if n > d else -1): {
                    "length": n,
                    "result": evo.result(),
                    "population": evo.population,
                    "entry": library_entry(evo, n),
                }
                for evo, leg, n in self.members
            }
        return [
            GaitPopulationResult(
                p, r.history, r.best, r.best_fitness, r.best_measures, self.snapshots[p]
            )
            for p, r in ((p, evo.result()) for evo, p, _ in self.members)
        ]

    def _physics(self) -> dict[str, Any]:
        gaits = self.results[self._index("gaits")]
        snap_gens = sorted(gaits[0].snapshots)
        jobs = [gaits[0].snapshots[g][0] for g in snap_gens] + [gp.best for gp in gaits]
        genomes = np.array([np.asarray(g, dtype=np.int64) for g in jobs])
        batch = GaitBatch(genomes, self.gait_problem().model.library, physics=True)
        seeds = np.zeros(len(jobs), dtype=np.uint64)  # the walks draw nothing
        rows = physics_rows(self.executor.evaluate(self.problem, batch, seeds))
        return {
            "snapshots": dict(zip(snap_gens, rows[: len(snap_gens)], strict=True)),
            "final": rows[len(snap_gens) :],
        }

    def _index(self, kind: str) -> int:
        return next(i for i, p in enumerate(self.phases) if p.kind == kind)

    # running -----------------------------------------------------------------------

    def run(self, wall_time: float | None = None) -> bool:
        """Run the remaining phases; True when the pipeline is complete.

        Args:
            wall_time: stop at the first block boundary (see :data:`BLOCK`)
                after this many seconds (a checkpoint is saved; :meth:`resume`
                continues).
        """
        return self._run(time.perf_counter(), wall_time)

    def _run(self, start: float, wall_time: float | None) -> bool:
        while not self.complete:
            phase = self.phases[self.phase]
            if phase.kind == "physics":
                if self._out_of_time(start, wall_time):
                    return False
                # The walks are not evolution evaluations: they do not count.
                self._finish_phase(self._physics(), 0)
                continue
            if self.members is None:
                self._start(phase)
                assert self.members is not None
                self.snapshots = [{} for _ in self.members] if phase.kind == "gaits" else []
            evo = self.members[0][0]
            while evo.generation + 1 < phase.generations:
                if self._out_of_time(start, wall_time):
                    return False
                done = self._block_end(phase, evo.generation + 1)
                self._block(phase, done)
                self.report(phase.name, self.done, self.total)
                if done < phase.generations and done % self.checkpoint_every == 0:
                    self.save()
            self._finish_phase(self._phase_result(phase), self._evaluations() - self.evaluations)
        return True

    def _out_of_time(self, start: float, wall_time: float | None) -> bool:
        if wall_time is None or time.perf_counter() - start < wall_time:
            return False
        self.save()
        return True

    def _finish_phase(self, result: Any, evaluations: int) -> None:
        if self.checkpoint_dir is not None:
            atomic_write_pickle(self.checkpoint_dir / f"phase{self.phase}.pkl", result)
        self.results.append(result)
        self.evaluations += evaluations
        self.members = None
        self.tasks = []
        self.snapshots = []
        self.phase += 1
        self.report(self.phases[self.phase - 1].name, self.done, self.total)
        self.save()

    # checkpoints -------------------------------------------------------------------

    def state(self) -> dict[str, Any]:
        """The running phase and its evolutions (finished phases are in their own files)."""
        return {
            "format": _FORMAT,
            "system": "gait",
            "seed": self.seed,
            "config": self.config.to_dict(),
            "phase": self.phase,
            "generation": self.done,  # over the whole pipeline (meta.json shows it)
            "total": self.total,
            "evaluations": self._evaluations(),
            "finished_evaluations": self.evaluations,
            "evolutions": [evo.state() for evo, _, _ in self.members] if self.members else None,
            "snapshots": self.snapshots,
        }

    def save(self) -> None:
        """Save :meth:`state` to ``checkpoint_dir`` (no-op without one)."""
        if self.checkpoint_dir is not None:
            save_checkpoint(self.checkpoint_dir, self.state())

    def restore(self, state: dict[str, Any]) -> None:
        """Continue from what :meth:`state` saved (and the phase files beside it).

        Raises:
            CheckpointError: another seed or config, another layout, or a
                phase file missing.
        """
        where = self.checkpoint_dir or Path(".")
        if state.get("format") != _FORMAT or state.get("system") != "gait":
            raise CheckpointError(f"{where}: not a gait checkpoint (format {state.get('format')})")
        if int(state["seed"]) != self.seed:
            raise CheckpointError(f"{where}: checkpoint seed {state['seed']} is not {self.seed}")
        if state["config"] != self.config.to_dict():
            raise CheckpointError(f"{where}: the checkpoint was made with another config")
        self.results = []
        for i in range(int(state["phase"])):
            path = where / f"phase{i}.pkl"
            try:
                with open(path, "rb") as f:
                    self.results.append(pickle.load(f))
            except (OSError, pickle.UnpicklingError, EOFError) as exc:
                raise CheckpointError(f"{path}: cannot read ({exc})") from exc
        self.phase = int(state["phase"])
        self.evaluations = int(state["finished_evaluations"])
        self._gait_problem = None
        self.members = None
        self.tasks = []
        self.snapshots = []
        if state["evolutions"] is not None:
            self._start(self.phases[self.phase])
            assert self.members is not None
            for (evo, _, _), evo_state in zip(self.members, state["evolutions"], strict=True):
                evo.restore(evo_state)
            self.snapshots = [dict(s) for s in state["snapshots"]]

    def resume(self) -> bool:
        """Restore the checkpoint in ``checkpoint_dir`` if there is one; True if there was.

        Raises:
            CheckpointError: the checkpoint cannot be read or belongs to another run.
        """
        if self.checkpoint_dir is None:
            return False
        state = load_checkpoint(self.checkpoint_dir)
        if state is None:
            return False
        self.restore(state)
        return True

    # results -----------------------------------------------------------------------

    def _leg_result(self, leg: int) -> LegResult:
        cfg = self.config
        legs = self.results[0]
        free: Result = legs["free"][leg]
        desired: Result = legs["desired"][leg]
        d = cfg.legs.desired_length
        entries = {d: legs["entries"][leg]}
        rows: list[dict[str, float]] = []
        for direction in (-1, 1):
            for step in range(1, len(self.phases) - 2):
                found = (
                    self.results[step].get((leg, direction)) if step < len(self.results) else None
                )
                if found is None:
                    continue
                res: Result = found["result"]
                entries[found["length"]] = found["entry"]
                rows.extend({"desired_length": found["length"], **row} for row in res.history)
        return LegResult(
            LEG_NAMES[leg],
            free.history,
            free.best,
            free.best_fitness,
            int(free.best_measures["length"]),
            desired.history,
            desired.best,
            desired.best_fitness,
            int(desired.best_measures["length"]),
            rows,
            entries,
        )

    def result(self) -> PipelineResult:
        """Everything the finished pipeline produced.

        Raises:
            RuntimeError: the pipeline is not complete.
        """
        if not self.complete:
            raise RuntimeError(f"the pipeline stopped in phase {self.phases[self.phase].name}")
        cfg = self.config
        library = self.library()
        gaits: list[GaitPopulationResult] = self.results[self._index("gaits")]
        physics = self.results[self._index("physics")]
        model = GaitModel(self.calibration, library, cfg.gait_fitness)
        tripods = []
        for gp in gaits:
            gcl = decode_gait(gp.best, model.layout)["gcl"]
            rep = tripod_report(model.trace(gp.best)["down"], gcl)
            tripods.append(
                {
                    "population": gp.population + 1,
                    "tripod": rep.tripod,
                    "gcl": gcl,
                    "phases": rep.phases.tolist(),
                    "duty": rep.duty.tolist(),
                    "spread": rep.spread,
                    "offset": rep.offset,
                }
            )
        return PipelineResult(
            cfg,
            self.calibration,
            [self._leg_result(leg) for leg in range(6)],
            library,
            gaits,
            tripods,
            physics["snapshots"],
            physics["final"],
        )

    def best(self) -> Result:
        """The engine's view of the finished run: the best gait population's result.

        ``generations`` counts generations over the whole pipeline and
        ``evaluations`` all evaluations; before the end, ``best`` is None and
        ``best_fitness`` NaN.
        """
        if not self.complete:
            return Result(None, math.nan, {}, -1, self.done, self._evaluations(), [], "wall_time")
        gaits: list[GaitPopulationResult] = self.results[self._index("gaits")]
        best = gaits[int(np.argmax([gp.fitness for gp in gaits]))]
        generation = int(
            next(r["generation"] for r in best.history if r["best_so_far"] == best.fitness)
        )
        return Result(
            best.best,
            best.fitness,
            dict(best.measures),
            generation,
            self.done,
            self._evaluations(),
            list(best.history),
        )


def run_pipeline(
    config: GaitConfig,
    seed: int,
    progress: Callable[[str, int, int], None] | None = None,
    *,
    executor: Executor | None = None,
) -> PipelineResult:
    """Run the legs, the sweep, the gait populations and the physics check, in memory.

    Args:
        config: the pipeline's settings.
        seed: run seed.
        progress: called as ``progress(phase, done, total)`` (generations over
            the whole pipeline).
        executor: where evaluations run (default: ``config.workers`` local
            processes, serial for 1).
    """
    from evorob.evolve.executors import make_executor

    own = executor is None
    executor = executor or make_executor(config.workers)
    try:
        run = GaitRun(config, seed, executor=executor, progress=progress)
        run.run()
        return run.result()
    finally:
        if own:
            executor.close()
