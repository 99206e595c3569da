"""One evolutionary run of the soccer task, for the engine's runner.

``SoccerExperiment`` builds the problem, the selector representation and
tournament selection (section 4.3) from a :class:`SoccerConfig`; when the run
ends it replays the best individual on a fixed set of showcase trials and
writes, in the run directory:

- ``figures/fitness.png``: fitness per generation (the engine's curve);
- ``figures/scores.png``: goals per individual per generation (mean and best);
- ``figures/modules.png``: the module sequence of each showcase trial (Figure 10);
- ``figures/trajectories.png``: robot and ball paths (Figure 11);
- ``figures/best.gif``: an animation of the showcase trials;
- ``showcase.json``: their outcomes and the steps each module ran
  (``showcase.figures = false`` leaves out the four PNGs, for sweeps whose
  figures are drawn by the study);

and adds to the engine's ``summary.json`` the soccer keys a report needs:
``condition``, ``trials`` (per individual), ``final_mean_goals`` and
``final_best_goals`` (population-mean and best goals of the last generation,
out of ``trials``), ``final_mean_goal_rate`` (``final_mean_goals / trials``),
``best_goals`` (the best individual's goals when it was evaluated) and
``showcase_goals`` / ``showcase_trials``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from evorob.evolve.loop import Result
from evorob.evolve.runlog import RunDir
from evorob.evolve.runner import Experiment, Setup
from evorob.evolve.select import Tournament
from evorob.soccer.animation import animate_trials
from evorob.soccer.config import SoccerConfig
from evorob.soccer.figures import (
    plot_module_sequences,
    plot_scores,
    plot_trajectories,
)
from evorob.soccer.genome import SelectorGenome
from evorob.soccer.modules import MODULE_NAMES
from evorob.soccer.problem import SoccerProblem
from evorob.soccer.representation import SelectorRepresentation
from evorob.soccer.rollout import TrialResults

__all__ = ["SoccerExperiment", "outcome_text", "replay", "write_showcase"]


class SoccerExperiment(Experiment):
    """Behaviour selection for shooting, under one of the four conditions of section 5."""

    name = "soccer"
    config_class = SoccerConfig

    def build(self, config: SoccerConfig) -> Setup:
        evo = config.evolution
        return Setup(
            problem=SoccerProblem(config),
            representation=SelectorRepresentation(config),
            selection=Tournament(evo.tournament),
            population_size=evo.population,
            generations=evo.generations,
            elitism=evo.elitism,
        )

    def finish(self, run_dir: RunDir, config: SoccerConfig, setup: Setup, result: Result) -> None:
        rows = run_dir.generations()
        if config.showcase.figures:
            super().finish(run_dir, config, setup, result)
        if config.showcase.figures and rows and "mean_goals" in rows[0]:
            plot_scores(
                {
                    "mean of population": np.array([[r["mean_goals"] for r in rows]]),
                    "best of generation": np.array([[r["best_goals"] for r in rows]]),
                },
                run_dir.figures / "scores.png",
                maximum=config.trial.trials,
                title=f"soccer ({config.condition}): goals per individual",
            )
        showcase = write_showcase(run_dir, config, result.best)
        summary = run_dir.summary or {}
        trials = config.trial.trials
        last = rows[-1] if rows and "mean_goals" in rows[-1] else None
        summary.update(
            {
                "condition": config.condition,
                "trials": trials,
                "final_mean_goals": float(last["mean_goals"]) if last else None,
                "final_best_goals": float(last["best_goals"]) if last else None,
                "final_mean_goal_rate": float(last["mean_goals"]) / trials if last else None,
                "best_goals": float(result.best_measures.get("goals", float("nan"))),
                "showcase_goals": sum(t["goal"] for t in showcase["trials"]),
                "showcase_trials": len(showcase["trials"]),
            }
        )
        run_dir.write_json("summary.json", summary)


def replay(config: SoccerConfig, genome: SelectorGenome, trials: int, seed: int) -> TrialResults:
    """Play ``trials`` recorded trials of ``genome``, start positions drawn from ``seed``."""
    problem = SoccerProblem(config)
    return problem.play([genome], np.array([seed], dtype=np.uint64), trials=trials, record=trials)


def outcome_text(results: TrialResults, k: int, dt: float) -> str:
    """``"goal at 7.3 s"``, ``"own goal at ..."`` or ``"no goal in 19.8 s"`` for trial k."""
    t = results.steps[k] * dt
    if results.goals[k]:
        return f"goal at {t:.1f} s"
    if results.own_goals[k]:
        return f"own goal at {t:.1f} s"
    return f"no goal in {t:.1f} s"


def write_showcase(run_dir: RunDir, config: SoccerConfig, genome: SelectorGenome) -> dict[str, Any]:
    """Replay ``genome`` on the showcase trials; write figures, animation, showcase.json.

    Returns:
        The content of ``showcase.json``.
    """
    show = config.showcase
    res = replay(config, genome, show.trials, show.seed)
    dt = config.trial.dt
    labels = [f"trial {k + 1}: {outcome_text(res, k, dt)}" for k in range(show.trials)]
    if show.figures:
        _showcase_figures(run_dir, config, res, labels)
    if show.animation:
        animate_trials(
            res.trajectories,
            config,
            run_dir.figures / "best.gif",
            stride=show.frame_stride,
            captions=[f"{config.condition} trial {k + 1}" for k in range(show.trials)],
        )
    data = {
        "condition": config.condition,
        "seed": show.seed,
        "trials": [
            {
                "outcome": outcome_text(res, k, dt),
                "goal": bool(res.goals[k]),
                "own_goal": bool(res.own_goals[k]),
                "steps": int(res.steps[k]),
                "kicks": int(res.kicks[k]),
                "touches": int(res.touches[k]),
                "selections": int(res.selections[k]),
                "module_steps": {
                    MODULE_NAMES[i]: int(res.usage[k, i]) for i in np.flatnonzero(res.usage[k])
                },
            }
            for k in range(show.trials)
        ],
    }
    run_dir.write_json("showcase.json", data)
    return data


def _showcase_figures(
    run_dir: RunDir, config: SoccerConfig, res: TrialResults, labels: list[str]
) -> None:
    dt = config.trial.dt
    plot_module_sequences(
        {labels[k]: res.trajectories[k, :, 5] for k in range(len(labels))},
        run_dir.figures / "modules.png",
        dt=dt,
        title=f"modules selected by the best individual ({config.condition})",
    )
    plot_trajectories(
        res.trajectories,
        run_dir.figures / "trajectories.png",
        field=config.field,
        dt=dt,
        robot_radius=config.robot.radius,
        ball_radius=config.ball.radius,
        labels=labels,
        title=f"robot and ball of the best individual ({config.condition})",
    )
