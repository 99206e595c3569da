from __future__ import annotations

import pickle

import numpy as np

from evorob.evolve.loop import Evolution
from evorob.evolve.runner import run_experiment
from evorob.evolve.select import Tournament
from evorob.soccer.config import SoccerConfig
from evorob.soccer.experiment import SoccerExperiment
from evorob.soccer.fitness import WEIGHT_NAMES
from evorob.soccer.problem import SoccerProblem
from evorob.soccer.representation import SelectorRepresentation


def _evolution(cfg, seed=0):
    return Evolution(
        SoccerProblem(cfg),
        SelectorRepresentation(cfg),
        Tournament(cfg.evolution.tournament),
        cfg.evolution.population,
        seed=seed,
        elitism=cfg.evolution.elitism,
    )


def test_resume_continues_exactly_with_the_adaptive_weights():
    # A long kicker reach, so that random selectors kick and the kick rate moves.
    cfg = SoccerConfig.from_preset("smoke").with_overrides(
        ["evolution.generations=4", "trial.trials=6", "robot.kick_reach=1.5"]
    )
    full = _evolution(cfg)
    full.run(4)
    half = _evolution(cfg)
    half.run(2)
    state = pickle.loads(pickle.dumps(half.state()))
    resumed = _evolution(cfg)
    resumed.restore(state)
    resumed.run(4)
    assert resumed.history == full.history
    assert resumed.best == full.best
    weights = [[row[f"mean_{w}"] for w in WEIGHT_NAMES] for row in full.history]
    assert all(np.isclose(sum(w), 1.0) for w in weights)
    assert weights[0] != weights[-1]  # they adapted


def test_smoke_run_writes_the_run_directory(tmp_path):
    cfg = SoccerConfig.from_preset("smoke").replace({"condition": "activation"})
    run, result = run_experiment(SoccerExperiment(), cfg, 3, root=tmp_path, progress=False)
    for name in ("config.toml", "generations.csv", "best.json", "best.pkl", "showcase.json"):
        assert (run.path / name).is_file(), name
    for fig in ("fitness.png", "scores.png", "modules.png", "trajectories.png", "best.gif"):
        assert (run.path / "figures" / fig).stat().st_size > 1000, fig
    rows = run.generations()
    assert len(rows) == cfg.evolution.generations
    assert {"mean_goals", "best_goals", "mean_w_goals", "mean_w_kicks"} <= set(rows[0])
    assert SoccerConfig.load(run.path / "config.toml") == cfg
    assert result.generations == cfg.evolution.generations
    summary = run.summary
    assert summary["complete"] and summary["condition"] == "activation"
    assert summary["trials"] == cfg.trial.trials
    assert summary["final_mean_goals"] == rows[-1]["mean_goals"]
    assert summary["final_best_goals"] == rows[-1]["best_goals"]
    assert summary["final_mean_goal_rate"] == rows[-1]["mean_goals"] / cfg.trial.trials
    assert summary["best_goals"] == result.best_measures["goals"]
    assert summary["showcase_trials"] == cfg.showcase.trials


def test_learning_happens_in_a_short_run():
    # A few generations with both constraints already shoot more than the random
    # start (which scores almost never: no single module solves the task alone).
    # Judged over two seeds and the last three generations, not on one seed's bits.
    cfg = SoccerConfig.from_preset("paper").with_overrides(
        [
            "evolution.population=20",
            "evolution.tournament=5",
            "trial.trials=10",
            "condition='activation'",
        ]
    )
    start, end = [], []
    for seed in (1, 2):
        evo = _evolution(cfg, seed=seed)
        evo.run(7)
        start.append(evo.history[0]["mean_goals"])
        end.extend(row["mean_goals"] for row in evo.history[-3:])
    assert np.mean(end) > np.mean(start) + 0.2
