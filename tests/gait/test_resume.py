"""Checkpoints and resume of the gait pipeline: killed, stopped, resumed, it ends as one run."""

from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from evorob.errors import CheckpointError
from evorob.evolve.executors import ProcessExecutor, SerialExecutor
from evorob.evolve.runlog import RunDir
from evorob.evolve.runner import resume
from evorob.gait.config import GaitConfig
from evorob.gait.experiment import GaitExperiment
from evorob.gait.pipeline import GaitRun, phases

# A smoke run with longer stages, so that kills land inside the phases.
SET = ["legs.generations=16", "gaits.generations=16", "sweep.generations=4"]
SEED = 5
# Files that must be identical, byte for byte, to the uninterrupted run's.
OUTPUTS = (
    "generations.csv",
    "generations/free_L1.csv",
    "generations/desired_R2.csv",
    "generations/sweep_L3.csv",
    "generations/gait_pop2.csv",
    "best.json",
    "best.txt",
    "gaits/pop1.json",
    "gaits/pop2.json",
    "legs/free.json",
    "legs/desired.json",
    "library/L1.json",
    "library/R3.json",
)


def _config() -> GaitConfig:
    return GaitConfig.from_preset("smoke").with_overrides(SET)


def _run(tmp: Path, executor, **options) -> RunDir:
    run = RunDir.create(tmp, "gait", SEED)
    GaitExperiment().run_seed(_config(), SEED, run, executor=executor, **options)
    return run


def _same_outputs(a: Path, b: Path) -> None:
    for name in OUTPUTS:
        assert (a / name).read_bytes() == (b / name).read_bytes(), name


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> Path:
    """The uninterrupted run, serial."""
    return _run(tmp_path_factory.mktemp("ref"), SerialExecutor()).path


def _cli(*args: str) -> subprocess.Popen:
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    return subprocess.Popen(
        [sys.executable, "-m", "evorob", *args],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        env=env,
    )


def _progress(run: Path) -> int:
    try:
        return json.loads((run / "checkpoint" / "meta.json").read_text())["generation"]
    except (FileNotFoundError, json.JSONDecodeError):
        return -1


def test_killed_five_times_and_resumed_ends_as_the_uninterrupted_run(reference, tmp_path):
    """SIGKILL at five random points (the last one while the outputs are written).

    The first session is serial; the resumed ones alternate between 2 processes
    and serial, and the last one (to the end) uses 2 processes.
    """
    total = sum(p.generations for p in phases(_config()))
    rng = random.Random(14)
    targets = [*sorted(rng.sample(range(1, total), 4)), total]
    sets = [a for s in SET for a in ("--set", s)]
    start = [
        *("gait", "evolve", "--preset", "smoke", "--seed", str(SEED), "--out", str(tmp_path)),
        *("--no-progress", "-j", "1", "--checkpoint-every", "3", *sets),
    ]
    run: Path | None = None
    seen = []
    for k, target in enumerate(targets):
        # The sessions alternate between serial and 2 processes.
        again = ("resume", str(run), "--no-progress", "-j", str(1 + k % 2))
        proc = _cli(*start) if run is None else _cli(*again)
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and proc.poll() is None:
            if run is None and (tmp_path / "gait").is_dir():
                found = list((tmp_path / "gait").iterdir())
                run = found[0] if found else None
            if run is not None and _progress(run) >= target:
                break
            time.sleep(0.002)
        assert proc.poll() is None, f"finished before the kill at {target}: {proc.stderr.read()}"
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        assert run is not None
        seen.append(_progress(run))
        assert not (run / "summary.json").is_file() or not json.loads(
            (run / "summary.json").read_text()
        ).get("complete")
    # Every kill left a checkpoint at or past its target, inside the pipeline or at its end.
    assert all(s >= t for s, t in zip(seen, targets, strict=True)), (seen, targets)
    proc = _cli("resume", str(run), "--no-progress", "-j", "2")
    assert proc.wait(timeout=180) == 0, proc.stderr.read()
    assert json.loads((run / "summary.json").read_text())["complete"] is True
    _same_outputs(run, reference)


def test_serial_and_two_processes_give_identical_files(reference, tmp_path):
    with ProcessExecutor(2) as executor:
        run = _run(tmp_path, executor)
    _same_outputs(run.path, reference)


def test_wall_time_stops_with_a_checkpoint_and_resume_finishes_identically(reference, tmp_path):
    run = RunDir.create(tmp_path, "gait", SEED)
    summary = GaitExperiment().run_seed(
        _config(), SEED, run, executor=SerialExecutor(), checkpoint_every=4, wall_time=1e-9
    )
    assert summary["complete"] is False and summary["stopped_by"] == "wall_time"
    assert summary["generations"] < summary["total_generations"]
    assert (run.path / "checkpoint" / "state.pkl").is_file()
    # Several short sessions in a row, then one to the end.
    for _ in range(3):
        _, result = resume(run.path, progress=False, wall_time=0.05)
    _, result = resume(run.path, progress=False)
    assert result.stopped_by == "generations"
    assert result.best_fitness == json.loads((reference / "best.json").read_text())["fitness"]
    _same_outputs(run.path, reference)


def test_resuming_a_finished_run_rewrites_the_same_files(reference, tmp_path):
    run = _run(tmp_path, SerialExecutor())
    (run.path / "best.json").unlink()
    _, result = resume(run.path, progress=False)
    assert result.generations == sum(p.generations for p in phases(_config()))
    _same_outputs(run.path, reference)


def test_a_checkpoint_of_another_config_or_seed_is_refused(tmp_path):
    cfg = GaitConfig.from_preset("smoke")
    run = GaitRun(cfg, 1, checkpoint_dir=tmp_path, checkpoint_every=2)
    assert run.run(wall_time=1e-9) is False
    other = GaitRun(cfg.with_overrides(["legs.generations=3"]), 1, checkpoint_dir=tmp_path)
    with pytest.raises(CheckpointError, match="another config"):
        other.resume()
    with pytest.raises(CheckpointError, match="seed"):
        GaitRun(cfg, 2, checkpoint_dir=tmp_path).resume()


def test_a_sweep_run_continues_from_its_checkpoint(reference, tmp_path):
    """run_seed on a directory with this run's checkpoint continues it (what a sweep does)."""
    run = RunDir.create(tmp_path, "gait", SEED)
    GaitExperiment().run_seed(_config(), SEED, run, executor=SerialExecutor(), wall_time=1e-9)
    state = json.loads((run.path / "checkpoint" / "meta.json").read_text())
    summary = GaitExperiment().run_seed(_config(), SEED, run, executor=SerialExecutor())
    assert summary["complete"] is True and state["generation"] >= 0
    _same_outputs(run.path, reference)


def test_lockstep_phases_match_the_paper_stage_sizes():
    cfg = GaitConfig.from_preset("paper")
    ps = phases(cfg)
    # 36 -> 21 is 15 steps down, 36 -> 52 is 16 up: 16 lockstep sweep steps.
    assert [p.kind for p in ps].count("sweep") == 16
    assert ps[0].generations == 501 and ps[-2].generations == 501
    run = GaitRun(GaitConfig.from_preset("smoke"), 0)
    assert run._sweep_lengths(1) == [(-1, 35), (1, 37)]
    assert run._sweep_lengths(2) == []


class _Killed(Exception):
    pass


def _kill_at(generation: int):
    # Progress comes after each block of generations: the first report at or
    # past ``generation`` kills, before that block's checkpoint is saved.
    def report(phase: str, done: int, total: int) -> None:
        if done >= generation:
            raise _Killed(phase)

    return report


@pytest.mark.parametrize("kill_at", [7, 19, 30])  # in the legs, a sweep step, the gaits
def test_resume_continues_from_the_checkpoint_not_from_the_start(reference, tmp_path, kill_at):
    cfg = _config()
    run = GaitRun(
        cfg, SEED, checkpoint_dir=tmp_path, checkpoint_every=2, progress=_kill_at(kill_at)
    )
    with pytest.raises(_Killed):
        run.run()
    resumed = GaitRun(cfg, SEED, checkpoint_dir=tmp_path, checkpoint_every=2)
    assert resumed.resume() is True
    # The last checkpoint before the kill: every 2 generations of a phase, and at its end.
    assert kill_at - 2 <= resumed.done < kill_at
    assert resumed.run() is True
    best = resumed.best()
    ref = json.loads((reference / "best.json").read_text())
    assert best.best_fitness == ref["fitness"]
    assert best.best.tolist() == ref["genome"]["codes"]
