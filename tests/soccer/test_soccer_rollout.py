from __future__ import annotations

import numpy as np

from evorob.soccer.config import SoccerConfig
from evorob.soccer.physics import EV_GOAL, EV_OWN_GOAL, initial_state, step
from evorob.soccer.problem import SoccerProblem
from evorob.soccer.representation import SelectorRepresentation
from evorob.soccer.rollout import draw_trials
from evorob.soccer.scripted import shoot_policy


def _config(condition="proposed", **trial):
    cfg = SoccerConfig.from_preset("paper").replace({"condition": condition})
    return cfg.replace({"trial": trial}) if trial else cfg


def test_scripted_drive_and_shoot_scores_from_the_start_region(config, pp):
    starts, _ = draw_trials(np.random.default_rng(11), 20, config.trial)
    goals = 0
    for start in starts:
        s = initial_state(start[None])[0]
        for _ in range(config.trial.steps):
            events = step(s, pp, *shoot_policy(s, pp))
            if events & (EV_GOAL | EV_OWN_GOAL):
                break
        goals += bool(events & EV_GOAL)
    assert goals >= 18


def test_batched_trials_equal_one_at_a_time():
    cfg = _config(steps=300)
    problem = SoccerProblem(cfg)
    genomes = SelectorRepresentation(cfg).initial(3, np.random.default_rng(2))
    seeds = np.array([5, 6, 7], dtype=np.uint64)
    together = problem.play(genomes, seeds, trials=4, record=12)
    for i, g in enumerate(genomes):
        alone = problem.play([g], seeds[i : i + 1], trials=4, record=4)
        rows = slice(4 * i, 4 * i + 4)
        for name in ("goals", "own_goals", "steps", "kicks", "selections", "usage"):
            np.testing.assert_array_equal(getattr(alone, name), getattr(together, name)[rows])
        np.testing.assert_array_equal(alone.trajectories, together.trajectories[rows])


def test_evaluation_is_independent_of_the_batch_and_deterministic():
    cfg = _config(trials=5, steps=300)
    problem = SoccerProblem(cfg)
    genomes = SelectorRepresentation(cfg).initial(4, np.random.default_rng(3))
    seeds = np.array([1, 2, 3, 4], dtype=np.uint64)
    full = problem.evaluate(genomes, seeds)
    part = problem.evaluate(genomes[2:], seeds[2:])
    np.testing.assert_array_equal(full.fitness[2:], part.fitness)
    for name, values in part.measures.items():
        np.testing.assert_array_equal(full.measures[name][2:], values)
    again = problem.evaluate(genomes, seeds)
    np.testing.assert_array_equal(full.fitness, again.fitness)


def test_without_termination_constraints_a_module_is_chosen_every_step():
    cfg = _config("none", trials=4, steps=200)
    genomes = SelectorRepresentation(cfg).initial(2, np.random.default_rng(4))
    res = SoccerProblem(cfg).play(genomes, np.array([1, 2], dtype=np.uint64))
    np.testing.assert_array_equal(res.selections, res.steps)
    cfg = _config("termination", trials=4, steps=200)
    res = SoccerProblem(cfg).play(genomes, np.array([1, 2], dtype=np.uint64))
    assert np.all(res.selections < res.steps)


def test_activation_constraints_keep_modules_to_their_situations():
    cfg = _config("activation", trials=6, steps=300)
    genomes = SelectorRepresentation(cfg).initial(6, np.random.default_rng(5))
    res = SoccerProblem(cfg).play(genomes, np.arange(6, dtype=np.uint64), record=36)
    # Whenever m9 (shoot) runs it was chosen with ball and opponent goal in the forward view;
    # m7 (avoid) only starts near a wall: in the open field it never runs.
    tr = res.trajectories
    ran_avoid = tr[..., 5] == 6
    hw = cfg.field.width / 2 - cfg.robot.radius
    hl = cfg.field.length / 2 - cfg.robot.radius
    gap = np.minimum(hl - np.abs(tr[..., 0]), hw - np.abs(tr[..., 1]))
    near = cfg.robot.near_wall + 0.6  # within a few steps of being near the wall
    assert np.all(gap[ran_avoid] < near)
    assert res.usage[:, 5:].sum() > 0  # some reactive/complex modules did run
