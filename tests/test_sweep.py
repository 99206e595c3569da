from __future__ import annotations

import json

import pytest

from evorob.errors import ConfigError
from evorob.evolve.runlog import RunDir, read_csv_rows
from evorob.evolve.runner import run_experiment
from evorob.evolve.testproblems import DemoConfig, DemoExperiment
from evorob.sweep import parse_seeds, run_sweep
from run_helpers import cli as _cli
from run_helpers import fail_seed as _fail_seed


def _config():
    return DemoConfig.from_preset("smoke")


def _outcome(rows):
    return {r["seed"]: (r["status"], r["best_fitness"], r["generations"]) for r in rows}


def test_parse_seeds():
    assert parse_seeds("0..3") == [0, 1, 2, 3]
    # docs/reproduce.md: a bare N is a count, seeds 0..N-1
    assert parse_seeds("5") == [0, 1, 2, 3, 4]
    assert parse_seeds("7..7") == [7]
    assert parse_seeds("0..1,7") == [0, 1, 7]
    assert parse_seeds("3,5") == [3, 5]
    for bad in ("x", "3..1", "1,1", "-1", "0", ""):
        with pytest.raises(ConfigError, match="--seeds"):
            parse_seeds(bad)


def test_dask_local_cluster_equals_serial(tmp_path):
    serial = run_sweep("demo", _config(), range(3), tmp_path / "serial", progress=False)
    dasked = run_sweep(
        "demo", _config(), range(3), tmp_path / "dask", local_cluster=2, progress=False
    )
    assert _outcome(serial.rows) == _outcome(dasked.rows)
    for s in range(3):
        a = (tmp_path / "serial" / f"seed{s}" / "generations.csv").read_text()
        b = (tmp_path / "dask" / f"seed{s}" / "generations.csv").read_text()
        assert a == b


def test_restart_skips_finished_and_resumes_unfinished(tmp_path):
    path = tmp_path / "sweep"
    first = run_sweep("demo", _config(), range(2), path, progress=False)
    assert [r["action"] for r in first.rows] == ["ran", "ran"]
    stamp = (path / "seed0" / "generations.csv").stat().st_mtime_ns
    # seed 2 was interrupted: a run directory with a checkpoint but no finished summary
    unfinished = RunDir(path / "seed2")
    (unfinished.path / "figures").mkdir(parents=True)
    run_experiment(
        DemoExperiment(), _config(), 2, run_dir=unfinished, progress=False, wall_time=0.0
    )
    assert not unfinished.summary["complete"]
    again = run_sweep("demo", _config(), range(4), path, progress=False)
    assert [r["action"] for r in again.rows] == ["skipped", "skipped", "resumed", "ran"]
    assert (path / "seed0" / "generations.csv").stat().st_mtime_ns == stamp
    reference = run_sweep("demo", _config(), range(4), tmp_path / "ref", progress=False)
    assert _outcome(again.rows) == _outcome(reference.rows)


def test_failed_run_is_recorded_and_sweep_completes(tmp_path):
    path = tmp_path / "sweep"
    path.mkdir()
    (path / "seed1").write_text("not a directory")  # the run of seed 1 cannot start
    result = run_sweep("demo", _config(), range(3), path, progress=False)
    status = {r["seed"]: r["status"] for r in result.rows}
    assert status == {0: "done", 1: "failed", 2: "done"}
    assert result.failed[0]["error"]
    table = (path / "sweep.csv").read_text()
    assert "failed" in table and table.count("\n") == 4


def test_config_change_in_same_sweep_dir_is_refused(tmp_path):
    run_sweep("demo", _config(), [0], tmp_path, progress=False)
    with pytest.raises(ConfigError, match="another config"):
        run_sweep(
            "demo", _config().with_overrides(["generations=3"]), [0], tmp_path, progress=False
        )


def test_unknown_system(tmp_path):
    with pytest.raises(ConfigError, match="unknown system"):
        from evorob import registry

        registry.load("chess")


def test_failures_name_system_seed_and_error(tmp_path, monkeypatch):
    _fail_seed(monkeypatch, 1)
    result = run_sweep("demo", _config(), range(3), tmp_path, progress=False)
    [failure] = result.failures
    assert (failure.system, failure.seed) == ("demo", 1)
    assert failure.error == "RuntimeError: injected failure at seed 1"
    assert failure.run_dir == tmp_path / "seed1"
    info = json.loads((tmp_path / "sweep.json").read_text())
    assert info["done"] == [0, 2]
    assert info["failed"] == [{"seed": 1, "error": "RuntimeError: injected failure at seed 1"}]
    # A later sweep of other seeds is not blamed for seed 1's old failure.
    assert run_sweep("demo", _config(), [3], tmp_path, progress=False).failures == []


def test_sweep_command_exits_1_naming_the_failed_seed_and_keeps_the_others(
    tmp_path, monkeypatch, capsys
):
    _fail_seed(monkeypatch, 1)
    path = tmp_path / "sweep"
    args = ["sweep", "demo", "--seeds", "0..2", "--preset", "smoke"]
    args += ["--dir", str(path), "--no-progress"]
    code, _, err = _cli(args, capsys)
    assert code == 1
    assert "1 run(s) failed" in err
    assert "demo seed 1: RuntimeError: injected failure at seed 1" in err
    assert "seed 0" not in err and "seed 2" not in err
    rows = {r["seed"]: r for r in read_csv_rows(path / "sweep.csv")}
    assert {s: r["status"] for s, r in rows.items()} == {0: "done", 1: "failed", 2: "done"}
    assert "injected failure at seed 1" in rows[1]["error"]
    for s in (0, 2):
        assert json.loads((path / f"seed{s}" / "summary.json").read_text())["complete"]
    # Without the fault the same command retries seed 1 only, and succeeds.
    monkeypatch.undo()
    code, _, err = _cli(args, capsys)
    assert code in (0, None), err
    rows = {r["seed"]: r for r in read_csv_rows(path / "sweep.csv")}
    assert [rows[s]["action"] for s in range(3)] == ["skipped", "ran", "skipped"]


def test_sweep_on_worker_processes_exits_1_from_the_shell(tmp_path):
    import subprocess
    import sys

    (tmp_path / "seed1").write_text("not a directory")  # seed 1 fails in its worker
    args = [sys.executable, "-m", "evorob", "sweep", "demo", "--seeds", "0..2"]
    args += ["--preset", "smoke", "--dir", str(tmp_path), "-j", "2", "--no-progress"]
    proc = subprocess.run(args, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 1, proc.stderr
    assert "demo seed 1: NotADirectoryError" in proc.stderr
    rows = {r["seed"]: r["status"] for r in read_csv_rows(tmp_path / "sweep.csv")}
    assert rows == {0: "done", 1: "failed", 2: "done"}
