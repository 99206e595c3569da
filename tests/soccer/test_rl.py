"""The PPO baseline (skrl, JAX): it learns, it is seeded, it is scored on the study's trials."""

from __future__ import annotations

import json
import pickle

import numpy as np
import pytest

# The rl extra is not in `all` (617 MiB): without it these tests are skipped.
pytest.importorskip("skrl")
pytest.importorskip("jax")

import jax

from evorob.cli.main import main
from evorob.errors import ConfigError
from evorob.soccer import rl
from evorob.soccer.physics import BX, BY, RTH, RX, RY
from evorob.soccer.rollout import draw_trials
from evorob.soccer.study import TEST_SEED

# One update of 4 copies x 32 steps (the defaults otherwise): a few CPU-seconds,
# most of them JAX compiling the agent.
TINY = rl.PPOSettings(steps=128, num_envs=4, rollouts=32)


@pytest.fixture(scope="module")
def tiny_run(config):
    return rl.train_ppo(config, TINY, 0)


def test_training_moves_the_policy(tiny_run):
    trained = jax.tree.leaves(tiny_run.agent.policy.state_dict.params)
    initial = jax.tree.leaves(tiny_run.initial_params)
    assert max(float(np.abs(np.asarray(a) - b).max()) for a, b in zip(trained, initial)) > 1e-5
    (row,) = tiny_run.curve
    assert row["update"] == 1 and row["env_steps"] == 128
    assert row["physics_steps"] >= 128
    assert np.isfinite(row["policy_loss"]) and row["value_loss"] > 0


def test_evaluation_plays_the_study_test_trials(config):
    starts, streams = draw_trials(np.random.default_rng(TEST_SEED), 4, config.trial)
    env = rl._TrialEnv(config)
    obs = env.start(starts[2], streams[2])
    s = env._state
    assert np.allclose([s[RX], s[RY], s[RTH], s[BX], s[BY]], starts[2])
    assert obs.shape == (18,) and obs.dtype == np.float32
    first = rl.evaluate_policy(rl.random_policy(np.random.default_rng(1)), config, trials=4)
    second = rl.evaluate_policy(rl.random_policy(np.random.default_rng(1)), config, trials=4)
    assert first == second and first["trials"] == 4 and first["seed"] == TEST_SEED
    assert first["physics_steps"] <= 4 * config.trial.steps
    with pytest.raises(ValueError, match="module 11"):
        rl.evaluate_policy(lambda obs: np.full(len(obs), 11), config, trials=2)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"steps": 10}, "less than one update"),
        ({"num_envs": 0}, "num_envs: 0"),
        ({"discount_factor": 1.5}, "discount_factor"),
        ({"hidden": (8,)}, "hidden"),
    ],
)
def test_bad_settings_name_the_key(kwargs, message):
    with pytest.raises(ConfigError, match=message):
        rl.PPOSettings(**kwargs)


def test_summarise_seeds_compares_with_a_study(tmp_path):
    summaries = [
        {
            "seed": s,
            "test": {"goal_rate": rate, "trials": 100, "module_choices_per_trial": 50.0},
            "test_sampled": {
                "goal_rate": rate + 0.1,
                "own_goal_rate": 0.0,
                "trials": 100,
                "module_choices_per_trial": 60.0,
            },
            "physics_steps": 1000,
            "env_steps": 400,
            "train_cpu_s": 1.0,
        }
        for s, rate in ((0, 0.2), (1, 0.4))
    ]
    curve = [{"physics_steps": 1000.0, "goal_rate": 0.3}]
    study = tmp_path / "results.json"
    row = {"label": "(2) termination", "seeds": 10, "test_goal_rate": 0.27}
    study.write_text(json.dumps({"test_trials": 100, "conditions": {"termination": row}}))
    with pytest.raises(ConfigError, match=r"results\.json"):
        rl.summarise_seeds(summaries, {"seed 0": curve}, tmp_path, study_results=study)
    row["test_goal_rate_sd"] = 0.1
    study.write_text(json.dumps({"test_trials": 100, "conditions": {"termination": row}}))
    result = rl.summarise_seeds(summaries, {"seed 0": curve}, tmp_path, study_results=study)
    assert result["table"]["ppo"]["test_goal_rate"] == pytest.approx(0.3)
    assert result["table"]["ppo"]["test_goal_rate_sd"] == pytest.approx(np.std([0.2, 0.4], ddof=1))
    assert result["table"]["ppo_sampled"]["test_goal_rate"] == pytest.approx(0.4)
    assert result["table"]["termination"]["test_goal_rate"] == 0.27
    assert (tmp_path / "curves.png").is_file()
    study.write_text(json.dumps({"test_trials": 30, "conditions": {"termination": row}}))
    with pytest.raises(ConfigError, match="30 trials"):
        rl.summarise_seeds(summaries, {}, tmp_path, study_results=study)


def _cli(args, capsys):
    with pytest.raises(SystemExit) as exc:
        main(args)
    out = capsys.readouterr()
    return exc.value.code, out.out + out.err


def test_cli_refuses_bad_options_before_writing(tmp_path, capsys):
    code, text = _cli(["soccer", "rl", "--steps", "10", "--out", str(tmp_path / "x")], capsys)
    assert code == 2 and "less than one update" in text
    code, text = _cli(["soccer", "rl", "--seed", "-1", "--out", str(tmp_path / "x")], capsys)
    assert code == 2 and "--seed" in text
    missing = tmp_path / "nope.json"
    code, text = _cli(["soccer", "rl", "--study", str(missing), "--out", str(tmp_path)], capsys)
    assert code == 2 and "no such file" in text
    assert not (tmp_path / "x").exists()


def test_cli_run_writes_the_summary_and_repeats_the_seeded_curve(
    config, tiny_run, tmp_path, capsys
):
    args = ["soccer", "rl", "--steps", "128", "--num-envs", "4", "--rollouts", "32"]
    args += ["--test-trials", "5"]
    code, text = _cli([*args, "--seed", "0", "--out", str(tmp_path)], capsys)
    assert code in (0, None), text
    run = tmp_path / "seed0"
    summary = json.loads((run / "summary.json").read_text())
    assert summary["seed"] == 0 and summary["updates"] == 1 and summary["env_steps"] == 128
    for key in ("physics_steps", "episodes", "train_cpu_s", "final_train_goal_rate", "settings"):
        assert key in summary
    test = summary["test"]
    assert test["trials"] == 5 and test["seed"] == TEST_SEED
    assert 0 <= test["goals"] <= 5 and test["goal_rate"] == test["goals"] / 5
    assert (run / "curve.png").stat().st_size > 0 and (tmp_path / "curves.png").is_file()
    table = json.loads((tmp_path / "summary.json").read_text())["table"]
    assert table["ppo"]["seeds"] == [0]
    # The same seed, trained again by the CLI: the same curve (CPU times aside).
    rows = (run / "curve.csv").read_text().splitlines()
    assert rows[0].split(",") == list(rl.CURVE_FIELDS)
    expected = rl.curve_csv(tiny_run.curve).splitlines()
    assert [r.rsplit(",", 1)[0] for r in rows] == [r.rsplit(",", 1)[0] for r in expected]
    # and the same greedy test result as the fixture's policy
    again = rl.evaluate_policy(rl.greedy_policy(tiny_run.agent), config, trials=5)
    assert again == test
    drawn = rl.sampled_policy(tiny_run.agent, np.random.default_rng(0))
    assert rl.evaluate_policy(drawn, config, trials=5) == summary["test_sampled"]
    with open(run / "policy.pkl", "rb") as f:
        saved = pickle.load(f)
    assert saved["settings"].rollouts == 32
    for a, b in zip(
        jax.tree.leaves(saved["params"]), jax.tree.leaves(tiny_run.agent.policy.state_dict.params)
    ):
        assert np.array_equal(a, np.asarray(b))
