"""The reproduction plans and their guards."""

from __future__ import annotations

import json

import pytest

from evorob.errors import ConfigError
from evorob.report.sections import paper_of
from evorob.reproduce import PLANS, SOCCER_CONDITIONS, SweepPlan, reproduce
from run_helpers import cli as _cli
from run_helpers import fail_seed as _fail_seed


def test_paper_scale_has_the_papers_seed_counts():
    seeds = {plan.name: len(plan.seeds) for plan in PLANS["paper"]}
    assert seeds["vision"] == 20  # Martin: 20 runs
    assert seeds["gait"] == 5  # Parker: 5 gait populations (per run)
    assert all(seeds[f"soccer-{c}"] == 10 for c in SOCCER_CONDITIONS)


def test_each_soccer_sweep_sets_its_condition():
    for scale, plans in PLANS.items():
        overrides = [p.overrides for p in plans if p.system == "soccer"]
        assert overrides == [(f"condition={c!r}",) for c in SOCCER_CONDITIONS], scale


def test_unknown_scale_or_system_is_an_error(tmp_path):
    with pytest.raises(ConfigError, match="huge"):
        reproduce("huge", tmp_path, progress=False)
    with pytest.raises(ConfigError, match="chess"):
        reproduce("smoke", tmp_path, progress=False, systems=["chess"])
    assert not any(tmp_path.iterdir())


def test_paper_scale_runs_the_seeds_the_report_asks_for():
    seeds = {plan.system: len(plan.seeds) for plan in PLANS["paper"]}
    for system in ("vision", "gait", "soccer"):
        assert seeds[system] == paper_of(system)["seeds"]


def test_smoke_reproduction_of_one_system_writes_its_sweep_and_report(tmp_path):
    result = reproduce("smoke", tmp_path, progress=False, systems=["demo"])
    assert (tmp_path / "sweeps" / "demo-smoke" / "sweep.csv").is_file()
    assert result.html.stat().st_size > 1000 and "Rastrigin" in result.markdown.read_text()
    assert result.failures == []


def test_reproduction_with_a_failing_seed_keeps_the_others_and_reports_it(tmp_path, monkeypatch):
    monkeypatch.setitem(PLANS, "smoke", [SweepPlan("demo", "demo", (0, 1, 2))])
    _fail_seed(monkeypatch, 1)
    result = reproduce("smoke", tmp_path, progress=False)
    [failure] = result.failures
    assert (failure.system, failure.seed) == ("demo", 1)
    assert "injected failure at seed 1" in failure.error
    sweep = tmp_path / "sweeps" / "demo-smoke"
    for s in (0, 2):
        assert json.loads((sweep / f"seed{s}" / "summary.json").read_text())["complete"]
    md = result.markdown.read_text()
    assert "1 of 3 runs failed; the numbers below are from the 2 that finished" in md
    assert "demo seed 1 (demo-smoke): RuntimeError: injected failure at seed 1" in md
    assert "| some runs failed |" in md


def test_reproduce_command_exits_1_and_names_the_failed_seed(tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(PLANS, "smoke", [SweepPlan("demo", "demo", (0, 1))])
    _fail_seed(monkeypatch, 0)
    args = ["reproduce", "--scale", "smoke", "--out", str(tmp_path), "--no-progress"]
    code, out, err = _cli(args, capsys)
    assert code == 1
    assert "demo seed 0: RuntimeError: injected failure at seed 0" in err
    assert "seed 1" not in err
    assert "report:" in out and (tmp_path / "report" / "report.html").is_file()


def test_demo_command_whose_runs_all_fail_exits_1_and_reports_failed(tmp_path, monkeypatch, capsys):
    _fail_seed(monkeypatch, 0)  # the smoke demo has one seed: every run fails
    args = ["demo", "--scale", "smoke", "--only", "demo", "--out", str(tmp_path)]
    code, out, err = _cli([*args, "--workers", "1", "--no-progress"], capsys)
    assert code == 1
    assert "demo ended with 1 failed run(s)" in out
    assert "demo seed 0: RuntimeError: injected failure at seed 0" in err
    md = (tmp_path / "report" / "report.md").read_text()
    assert "Failed: all 1 run(s) failed, so there are no results." in md
    assert "no finished runs yet" not in md.lower()
