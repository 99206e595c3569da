"""Faults: the completion marker comes last, resume checks what it resumes, waits are bounded."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from evorob.errors import CheckpointError, ConfigError
from evorob.evolve.checkpoint import read_meta
from evorob.evolve.executors import check_cluster_address, connect_client, make_executor
from evorob.evolve.runlog import RunDir
from evorob.evolve.runner import check_engine_options, resume, run_experiment
from evorob.evolve.testproblems import DemoConfig, DemoExperiment
from evorob.io import LockHeldError, exclusive_lock


def _config(**overrides) -> DemoConfig:
    return DemoConfig.from_preset("smoke").replace(overrides)


def _run(tmp_path, config=None, **kwargs) -> RunDir:
    run, _ = run_experiment(
        DemoExperiment(), config or _config(), 0, root=tmp_path, progress=False, **kwargs
    )
    return run


def _outcome(run: RunDir) -> dict:
    summary = dict(run.summary)
    for key in ("wall_time_s", "evaluations_per_s"):
        summary.pop(key)
    return {
        "summary": summary,
        "generations": run.csv_path.read_text(),
        "best": (run.path / "best.json").read_text(),
    }


# the completion marker -------------------------------------------------------------


def test_complete_summary_is_written_after_the_experiments_files(tmp_path, monkeypatch):
    seen = {}

    def finish(self, run_dir, config, setup, result):
        # What a reader would see while the system writes its own files.
        seen["summary"] = run_dir.summary
        seen["incomplete"] = run_dir.incomplete()
        run_dir.write_json("extra.json", {"x": 1})
        run_dir.write_json("summary.json", {**run_dir.summary, "extra_key": 1})

    monkeypatch.setattr(DemoExperiment, "finish", finish)
    run = _run(tmp_path)
    assert seen["summary"]["complete"] is False
    assert seen["incomplete"] == "not marked complete (stopped by generations)"
    summary = run.summary
    assert summary["complete"] is True and summary["extra_key"] == 1
    assert "extra.json" in summary["files"] and "best.pkl" in summary["files"]
    assert not any(f.startswith("checkpoint/") or f.startswith(".") for f in summary["files"])
    assert run.finished


def test_a_run_killed_in_finish_is_unfinished_and_resume_completes_it(tmp_path, monkeypatch):
    reference = _run(tmp_path / "ref")

    def broken(self, run_dir, config, setup, result):
        raise RuntimeError("killed while drawing figures")

    with monkeypatch.context() as m:
        m.setattr(DemoExperiment, "finish", broken)
        with pytest.raises(RuntimeError):
            _run(tmp_path / "cut")
    [run] = [RunDir(p) for p in (tmp_path / "cut" / "demo").iterdir()]
    assert run.summary["complete"] is False and not run.finished
    resume(run.path, progress=False)
    assert run.finished
    assert (run.path / "figures" / "fitness.png").is_file()
    assert _outcome(run) == _outcome(reference)


def test_a_listed_file_that_is_missing_makes_the_run_incomplete(tmp_path):
    run = _run(tmp_path)
    (run.path / "figures" / "fitness.png").unlink()
    assert run.incomplete() == "missing figures/fitness.png"
    resume(run.path, progress=False)
    assert run.finished


def test_report_names_incomplete_runs_and_does_not_count_them(tmp_path):
    from evorob.report.sections import collect_incomplete, collect_runs

    sweep = tmp_path / "sweep"
    for seed in (0, 1):
        run_experiment(
            DemoExperiment(),
            _config(),
            seed,
            run_dir=RunDir.create(sweep, "x", seed),
            progress=False,
        )
    runs = sorted((sweep / "x").iterdir())
    (runs[1] / "figures" / "fitness.png").unlink()
    assert [r["path"] for r in collect_runs(sweep / "x")] == [runs[0]]
    assert collect_incomplete(sweep / "x") == [
        {"run": runs[1].name, "why": "missing figures/fitness.png"}
    ]


# resume checks what it resumes ---------------------------------------------------------


def test_resume_of_an_edited_config_is_an_error_naming_the_file_and_key(tmp_path):
    run = _run(tmp_path, _config(generations=20), wall_time=0.0)
    assert run.summary["complete"] is False
    assert read_meta(run.checkpoint_dir)["config_sha256"] == run.info["config_sha256"]
    text = (run.path / "config.toml").read_text()
    assert "population_size = 40" in text
    (run.path / "config.toml").write_text(
        text.replace("population_size = 40", "population_size = 60")
    )
    with pytest.raises(CheckpointError) as err:
        resume(run.path, progress=False)
    message = str(err.value)
    assert str(run.path / "config.toml") in message
    assert "population_size: 40 -> 60" in message and "--force" in message
    assert run.summary["complete"] is False  # nothing was written


def test_forced_resume_records_the_change_in_run_json(tmp_path):
    run = _run(tmp_path, _config(generations=20), wall_time=0.0)
    text = (run.path / "config.toml").read_text()
    (run.path / "config.toml").write_text(text.replace("generations = 20", "generations = 10"))
    resume(run.path, progress=False, force=True)
    [forced] = run.info["forced_resumes"]
    assert forced["changes"] == ["generations: 20 -> 10"]
    assert forced["config_sha256_before"] != forced["config_sha256_after"]
    assert run.summary["complete"] is True and run.summary["generations"] == 10
    # The recorded config is now the edited one: a later resume needs no force.
    resume(run.path, progress=False)


def test_a_comment_in_config_toml_is_not_an_edit(tmp_path):
    run = _run(tmp_path, _config(generations=20), wall_time=0.0)
    path = run.path / "config.toml"
    path.write_text("# a note\n" + path.read_text())
    resume(run.path, progress=False)
    assert run.finished


def test_resume_removes_stale_temp_files_and_ends_the_same(tmp_path):
    reference = _run(tmp_path / "ref")
    run = _run(tmp_path / "cut", wall_time=0.0)
    stale = [
        run.checkpoint_dir / ".meta.json.k1l2l3.tmp",
        run.path / ".summary.json.abc.tmp",
        run.path / "figures" / ".fitness.png.x.tmp",
    ]
    for p in stale:
        p.write_bytes(b"half a file")
    resume(run.path, progress=False)
    assert not any(p.exists() for p in stale)
    assert _outcome(run) == _outcome(reference)


def test_exclusive_lock_refuses_a_second_process_at_once(tmp_path):
    lock = tmp_path / ".lock"
    code = (
        "import sys, time\n"
        "from evorob.io import exclusive_lock\n"
        f"with exclusive_lock({str(lock)!r}):\n"
        "    print('held', flush=True)\n"
        "    time.sleep(30)\n"
    )
    child = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        assert child.stdout.readline().strip() == "held"
        t0 = time.monotonic()
        with pytest.raises(LockHeldError, match=f"pid {child.pid}"):
            with exclusive_lock(lock):
                pass
        assert time.monotonic() - t0 < 1.0  # refused, not waited for
    finally:
        child.kill()
        child.wait()
    with exclusive_lock(lock), exclusive_lock(lock):  # free again, and re-entrant
        pass


def test_two_concurrent_resumes_the_second_is_refused(tmp_path):
    run = _run(tmp_path, _config(generations=12), wall_time=0.0)
    signal_file = tmp_path / "paused"
    env = {
        **os.environ,
        "EVOROB_TEST_PAUSE_AT": "finish",
        "EVOROB_TEST_PAUSE_S": "20",
        "EVOROB_TEST_PAUSE_FILE": str(signal_file),
    }
    first = subprocess.Popen(
        [sys.executable, "-m", "evorob", "resume", str(run.path), "--no-progress"],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.monotonic() + 60
        while not signal_file.exists():
            assert first.poll() is None, first.stderr.read()
            assert time.monotonic() < deadline
            time.sleep(0.05)
        with pytest.raises(CheckpointError, match="in use by another evorob process") as err:
            resume(run.path, progress=False)
        assert f"pid {first.pid}" in str(err.value)
        second = subprocess.run(
            [sys.executable, "-m", "evorob", "resume", str(run.path), "--no-progress"],
            capture_output=True,
            text=True,
            timeout=60,
        )
        assert second.returncode == 2
        assert second.stderr.strip().count("\n") == 0, second.stderr
        assert "in use by another evorob process" in second.stderr
    finally:
        first.kill()
        first.wait()
    # The first was killed inside its final writes: the run is still resumable.
    assert not run.finished
    resume(run.path, progress=False)
    assert run.finished and run.summary["generations"] == 12


# bounded waits ----------------------------------------------------------------------


@pytest.fixture
def silent_server():
    """A 127.0.0.1 port that accepts connections and never says a word."""
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(16)
    held: list[socket.socket] = []
    stop = threading.Event()

    def accept():
        server.settimeout(0.2)
        while not stop.is_set():
            try:
                held.append(server.accept()[0])
            except OSError:
                continue

    thread = threading.Thread(target=accept, daemon=True)
    thread.start()
    yield f"tcp://127.0.0.1:{server.getsockname()[1]}"
    stop.set()
    thread.join()
    for conn in held:
        conn.close()
    server.close()


def test_a_silent_cluster_times_out_with_a_clear_message(silent_server):
    t0 = time.monotonic()
    with pytest.raises(ConfigError) as err:
        connect_client(silent_server, timeout=1.0)
    assert time.monotonic() - t0 < 10
    message = str(err.value)
    assert silent_server in message
    assert "no Dask scheduler answered within 1 s" in message


def test_cluster_timeout_from_the_environment(silent_server, monkeypatch):
    monkeypatch.setenv("EVOROB_CLUSTER_TIMEOUT", "0.5")
    t0 = time.monotonic()
    with pytest.raises(ConfigError, match=r"within 0\.5 s"):
        make_executor(cluster=silent_server)
    assert time.monotonic() - t0 < 10
    monkeypatch.setenv("EVOROB_CLUSTER_TIMEOUT", "soon")
    with pytest.raises(ConfigError, match="EVOROB_CLUSTER_TIMEOUT"):
        make_executor(cluster=silent_server)


@pytest.mark.parametrize(
    ("address", "why"),
    [
        ("foo:bar", "not a scheduler address"),
        ("tcp://host", "no port"),
        ("tcp://host:99999", "not in 1..65535"),
        ("http://host:8786", "unknown protocol 'http'"),
        ("tcp://two words:8786", "not a scheduler address"),
    ],
)
def test_a_malformed_cluster_address_is_refused_at_once(address, why):
    with pytest.raises(ConfigError, match=why):
        check_cluster_address(address)
    with pytest.raises(ConfigError, match=why):
        make_executor(cluster=address)


def test_good_cluster_addresses_pass():
    for address in ("tcp://scheduler:8786", "127.0.0.1:8786", "tls://[::1]:8786"):
        check_cluster_address(address)


@pytest.mark.parametrize("n", [0, -1])
def test_local_cluster_below_one_is_refused(n):
    with pytest.raises(ConfigError, match=f"--local-cluster: must be >= 1 workers, got {n}"):
        check_engine_options(local_cluster=n)
    with pytest.raises(ConfigError, match="--local-cluster"):
        make_executor(local_cluster=n)
    with pytest.raises(ConfigError, match="--cluster-timeout"):
        check_engine_options(cluster_timeout=0)


def test_pause_point_is_a_no_op_without_the_variable(tmp_path, monkeypatch):
    from evorob.evolve.runlog import pause_point

    monkeypatch.delenv("EVOROB_TEST_PAUSE_AT", raising=False)
    t0 = time.monotonic()
    pause_point("finish")
    assert time.monotonic() - t0 < 0.1
    monkeypatch.setenv("EVOROB_TEST_PAUSE_AT", "checkpoint,finish")
    monkeypatch.setenv("EVOROB_TEST_PAUSE_S", "0")
    monkeypatch.setenv("EVOROB_TEST_PAUSE_FILE", str(tmp_path / "f"))
    pause_point("finish")
    pause_point("complete")
    assert (tmp_path / "f").read_text() == f"finish {os.getpid()}\n"


def test_run_json_records_the_config_hash(tmp_path):
    run = _run(tmp_path)
    info = json.loads((run.path / "run.json").read_text())
    assert len(info["config_sha256"]) == 64
    assert (run.checkpoint_dir / "config.toml").read_text() == _config().to_toml()
    assert Path(run.path / ".lock").is_file()


def test_a_real_scheduler_connects_and_a_worker_address_is_named():
    from distributed import LocalCluster

    with LocalCluster(
        n_workers=1,
        threads_per_worker=1,
        processes=False,
        protocol="tcp://",
        dashboard_address=None,
    ) as cluster:
        client = connect_client(cluster.scheduler_address, timeout=10)
        try:
            assert client.submit(sum, [1, 2], pure=False).result() == 3
            [worker] = list(client.scheduler_info()["workers"])
        finally:
            client.close()
        with pytest.raises(ConfigError, match="that is a Dask Worker, not a scheduler"):
            connect_client(worker, timeout=10)
