"""The GP examples run end to end and reach their known solutions."""

from __future__ import annotations

import runpy
import sys
from pathlib import Path

EXAMPLES = Path(__file__).resolve().parents[3] / "examples"


def load(name: str) -> dict:
    return runpy.run_path(str(EXAMPLES / name), run_name="example")


def test_quartic_solves_at_a_koza_like_rate():
    # A success *rate*, not one seeded run: the target and the programs go
    # through numpy's CPU-dispatched sin/cos/exp/log, so whether one given seed
    # solves turns on the last bit of a float and differs between CPUs. Koza's
    # settings solve about a third of runs (7 of 20 here); 2 of 20 or fewer
    # would happen with probability < 0.3% at a true rate of 35%.
    run = load("gp_quartic.py")["run"]
    outcomes = [run(seed=seed, generations=51) for seed in range(1, 21)]
    solved = [text for ok, _, text in outcomes if ok]
    assert len(solved) >= 2
    assert all(text.count("x") >= 4 for text in solved)


def test_multiplexer_finds_the_solution(capsys, monkeypatch):
    # Boolean cases and integer hits: exact on every CPU, so one seed may be asserted.
    module = load("gp_multiplexer.py")
    monkeypatch.setattr(sys, "argv", ["gp_multiplexer.py", "--seed", "3", "--generations", "20"])
    module["main"]()
    assert "solved: True" in capsys.readouterr().out
