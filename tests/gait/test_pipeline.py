"""The pipeline's evolutions run in blocks on the executor: same result for 1 and 2 workers,
and the same as the lockstep pipeline that varied in the main process (golden digest, exact
on the build and CPU it was made on only)."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest

from evorob.evolve.executors import ProcessExecutor, SerialExecutor
from evorob.evolve.provenance import build_differences
from evorob.gait.config import GaitConfig
from evorob.gait.pipeline import BLOCK, GaitRun, PipelineResult, run_pipeline
from evorob.gait.problem import EvolutionBatch, EvolutionTask

# digest() of a small pipeline (two blocks per stage) made by the lockstep pipeline that varied in
# the main process (commit 669b27c), with the build and CPU it was made on: see the file's "why".
GOLDEN = json.loads(
    (Path(__file__).parent / "golden" / "pipeline_lockstep_smoke60.json").read_text()
)


def small() -> GaitConfig:
    """The golden file's config: the smoke preset with 60 leg and gait generations (> BLOCK)."""
    return GaitConfig.from_preset("smoke").replace(
        {"legs": {"generations": 60}, "gaits": {"generations": 60}}
    )


def digest(result: PipelineResult) -> str:
    """One hash over everything a run produced: rows, chromosomes, snapshots, walks."""
    h = hashlib.sha256()

    def add(value) -> None:
        if isinstance(value, np.ndarray):
            h.update(str(value.dtype).encode() + str(value.shape).encode() + value.tobytes())
        else:
            # repr() of a float is exact (shortest round trip), so is json's.
            h.update(json.dumps(value, sort_keys=True, default=float).encode())

    for leg in result.legs:
        for value in (leg.free, leg.desired, leg.sweep, leg.free_best, leg.desired_best):
            add(value)
        add([leg.free_fitness, leg.free_length, leg.desired_fitness, leg.desired_length])
        for n in sorted(leg.entries):
            add(n)
            add(leg.entries[n][0])
            add(leg.entries[n][1])
    add(np.asarray(result.library.genomes))
    for gp in result.gaits:
        add(gp.history)
        add(gp.best)
        add([gp.fitness, gp.measures])
        for g in sorted(gp.snapshots):
            best, fitness, measures = gp.snapshots[g]
            add([g, fitness, measures])
            add(best)
    add(result.tripods)
    add({str(g): row for g, row in result.physics_snapshots.items()})
    add(result.physics_final)
    return h.hexdigest()


@pytest.fixture(scope="module")
def small_serial() -> PipelineResult:
    return run_pipeline(small(), 0, executor=SerialExecutor())


def test_blocks_in_the_workers_give_the_lockstep_pipelines_result(small_serial):
    assert small().legs.generations > BLOCK and small().gaits.generations > BLOCK
    differences = build_differences(GOLDEN["made_with"])
    if differences:
        pytest.skip(
            "golden digest is exact on its own build and CPU only: " + "; ".join(differences)
        )
    best = max(gp.fitness for gp in small_serial.gaits)
    assert best == GOLDEN["best_model_fitness"]
    assert digest(small_serial) == GOLDEN["digest"]


def test_one_and_two_workers_give_the_same_run(small_serial):
    with ProcessExecutor(2) as executor:
        two = run_pipeline(small(), 0, executor=executor)
    assert digest(two) == digest(small_serial)


def test_blocks_stop_at_checkpoints_and_at_the_block_size(tmp_path):
    cfg = GaitConfig.from_preset("smoke")
    legs = GaitRun(cfg, 0).phases[0]
    assert GaitRun(cfg, 0)._block_end(legs, 0) == min(legs.generations, BLOCK)
    run = GaitRun(cfg, 0, checkpoint_dir=tmp_path, checkpoint_every=4)
    assert [run._block_end(legs, d) for d in (0, 3, 4, 8)] == [4, 4, 8, 9]


def test_a_task_runs_its_generations_and_hands_back_only_the_new_rows():
    run = GaitRun(GaitConfig.from_preset("smoke"), 3)
    task = run._leg_task(2, 36, 11)
    whole = run.problem.evolve(EvolutionTask(**{**vars(task), "until": 6}))
    first = run.problem.evolve(EvolutionTask(**{**vars(task), "until": 2}))
    state = {**first["state"], "history": []}
    rest = run.problem.evolve(EvolutionTask(**{**vars(task), "state": state, "until": 6}))
    assert len(first["state"]["history"]) == 2 and len(rest["state"]["history"]) == 4
    assert first["state"]["history"] + rest["state"]["history"] == whole["state"]["history"]
    assert np.array_equal(rest["state"]["population"], whole["state"]["population"])
    # A batch of bundles: one outcome list per bundle, in order.
    ev = run.problem.evaluate(EvolutionBatch(((task,), (task, task))), np.zeros(2, np.uint64))
    assert [len(o) for o in ev.measures["outcome"]] == [1, 2]


def test_a_gait_task_needs_its_library():
    with pytest.raises(ValueError, match="library"):
        EvolutionTask("gait", 0, 16, 1, GaitConfig().gait_rates)
    with pytest.raises(ValueError, match="kind"):
        EvolutionTask("legs", 0, 16, 1, GaitConfig().cga)
