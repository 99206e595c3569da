"""Failed runs in the report: named, counted, and "failed" is not "no runs yet"."""

from __future__ import annotations

import json

import pytest

from evorob.evolve.testproblems import DemoConfig
from evorob.report.html import build_report
from evorob.report.sections import collect_failures, collect_runs, section_for
from evorob.sweep import run_sweep


@pytest.fixture
def fail_seeds(monkeypatch):
    """Make the demo runs of the given seeds raise, in this process."""
    from evorob.evolve import runner

    real = runner.run_experiment
    bad: set[int] = set()

    def run_experiment(experiment, config, seed, **kwargs):
        if seed in bad:
            raise RuntimeError(f"injected failure at seed {seed}")
        return real(experiment, config, seed, **kwargs)

    monkeypatch.setattr(runner, "run_experiment", run_experiment)
    return bad.update


def _sweep(path, seeds):
    return run_sweep("demo", DemoConfig.from_preset("smoke"), seeds, path, progress=False)


def test_a_system_whose_runs_all_failed_is_failed_not_empty(tmp_path, fail_seeds):
    fail_seeds({0, 1})
    _sweep(tmp_path / "sweep", range(2))
    sec = section_for("demo", [tmp_path / "sweep"], tmp_path / "fig")
    assert sec.status == "failed" and sec.finished == 0
    assert sec.failures == [
        "demo seed 0 (sweep): RuntimeError: injected failure at seed 0",
        "demo seed 1 (sweep): RuntimeError: injected failure at seed 1",
    ]
    assert sec.status_line() == "Failed: all 2 run(s) failed, so there are no results."
    assert not any("no finished runs yet" in p for p in sec.paragraphs)
    assert sec.verdict == ""  # nothing to judge


def test_some_failed_runs_are_counted_and_left_out_of_the_numbers(tmp_path, fail_seeds):
    fail_seeds({1})
    _sweep(tmp_path / "sweep", range(4))
    assert [r["summary"]["seed"] for r in collect_runs(tmp_path / "sweep")] == [0, 2, 3]
    sec = section_for("demo", [tmp_path / "sweep"], tmp_path / "fig")
    assert sec.status == "some runs failed" and sec.finished == 3
    assert sec.status_line() == (
        "1 of 4 runs failed; the numbers below are from the 3 that finished."
    )
    assert "3 finished run(s), 1 failed (left out)" in sec.paragraphs[0]
    _, rows = sec.tables[-1]
    assert rows[0][1].endswith("(n=3)")


def test_a_run_that_fails_after_its_summary_is_not_counted(tmp_path):
    _sweep(tmp_path / "sweep", range(3))
    # seed 2 wrote summary.json, then failed (e.g. drawing its figures)
    table = (tmp_path / "sweep" / "sweep.csv").read_text().splitlines()
    header = table[0].split(",")
    cells = table[3].split(",")
    cells[header.index("status")] = "failed"
    cells[header.index("error")] = "OSError: disk full"
    table[3] = ",".join(cells)
    (tmp_path / "sweep" / "sweep.csv").write_text("\n".join(table) + "\n")
    assert json.loads((tmp_path / "sweep" / "seed2" / "summary.json").read_text())["complete"]
    assert collect_failures(tmp_path / "sweep") == [
        {"seed": 2, "error": "OSError: disk full", "run": "seed2"}
    ]
    assert len(collect_runs(tmp_path / "sweep")) == 2


def test_no_runs_yet_is_its_own_status(tmp_path):
    empty = tmp_path / "sweep"
    empty.mkdir()
    (empty / "sweep.json").write_text('{"system": "demo", "seeds": [0]}')
    sec = section_for("demo", [empty], tmp_path / "fig")
    assert sec.status == "no runs yet" and sec.failures == []
    assert sec.paragraphs == [f"{empty}: no finished runs yet."]


def test_report_marks_the_failed_system_in_its_status_table(tmp_path, fail_seeds):
    fail_seeds({0, 1})
    _sweep(tmp_path / "runs" / "failed", range(2))
    html_path, md_path = build_report([tmp_path / "runs"], tmp_path / "report")
    md = md_path.read_text()
    assert "| Engine demo: a GA on Rastrigin's function | 0 | 2 | failed |" in md
    assert "**Failed: all 2 run(s) failed, so there are no results.**" in md
    assert "- demo seed 1 (failed): RuntimeError: injected failure at seed 1" in md
    text = html_path.read_text()
    assert "<div class='failed'>" in text and "injected failure at seed 0" in text
