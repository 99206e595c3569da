"""Evolve a behaviour selector with the engine's ask/tell loop and replay the best.

Uchibe, Yanase and Asada's proposed method (activation and termination
constraints, learned p_i): population, trials and tournament from the paper,
fewer generations. Prints the score (goals in 30 trials) per generation.

    python examples/soccer_evolve.py --generations 15 --condition proposed
"""

from __future__ import annotations

import argparse

import numpy as np

from evorob.evolve import Evolution, Tournament
from evorob.soccer.config import CONDITIONS, SoccerConfig
from evorob.soccer.problem import SoccerProblem
from evorob.soccer.representation import SelectorRepresentation


def run(condition: str = "proposed", generations: int = 15, seed: int = 0, preset: str = "paper"):
    """Evolve; return the per-generation rows and the best individual's replay."""
    config = SoccerConfig.from_preset(preset).replace({"condition": condition})
    problem = SoccerProblem(config)
    evolution = Evolution(
        problem,
        SelectorRepresentation(config),
        Tournament(config.evolution.tournament),
        config.evolution.population,
        seed=seed,
        elitism=config.evolution.elitism,
    )
    for _ in range(generations):
        evolution.step()
    replay = problem.play([evolution.best], np.array([12345], dtype=np.uint64), trials=50)
    return evolution.history, replay


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--condition", choices=CONDITIONS, default="proposed")
    parser.add_argument("--generations", type=int, default=15)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--preset", default="paper")
    args = parser.parse_args()
    history, replay = run(args.condition, args.generations, args.seed, args.preset)
    for row in history:
        print(
            f"generation {row['generation']:3d}: mean score {row['mean_goals']:5.2f}, "
            f"best {row['best_goals']:3.0f}"
        )
    print(f"best individual on 50 new trials: {replay.goals.sum()} goals")


if __name__ == "__main__":
    main()
