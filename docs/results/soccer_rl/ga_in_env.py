"""Is the Gymnasium environment PPO trains in the task the GA solves? Its champions, replayed there.

    PYTHONPATH=src python docs/results/soccer_rl/ga_in_env.py \\
        runs/soccer-study/faithful-paper-10seeds-100gen

For each seed of the study's ``termination`` condition (the GA condition PPO
matches: fixed p_i, no activation constraints), the best individual plays the
100 test trials twice: in the compiled kernel (``SoccerProblem.play``, as the
study scores it) and in the environment's module mode through
``evorob.soccer.rl.evaluate_policy``, choosing by Eq. 3 from the
environment's float32 observations. Writes ``ga_in_env.json`` next to this file.
"""

from __future__ import annotations

import json
import pickle
import sys
from pathlib import Path

import numpy as np

from evorob.soccer.config import SoccerConfig
from evorob.soccer.genome import stack, unpack
from evorob.soccer.modules import N_MODULES
from evorob.soccer.problem import SoccerProblem
from evorob.soccer.rl import evaluate_policy
from evorob.soccer.selector import PHI_SIZE, quadratic_features, select_module, value_coefficients
from evorob.soccer.study import TEST_SEED

root = Path(sys.argv[1]) / "termination"
config = SoccerConfig.load(root / "config.toml")
problem = SoccerProblem(config)
rows = []
for run in sorted(root.glob("seed*"), key=lambda p: int(p.name[4:])):
    with open(run / "best.pkl", "rb") as f:
        genome = pickle.load(f)
    kernel = problem.play([genome], np.array([TEST_SEED], dtype=np.uint64), trials=100)
    _, centres, weights = stack([genome])
    theta = value_coefficients(centres, unpack(weights))[0]
    active = np.ones(N_MODULES, dtype=np.bool_)
    q = np.empty(theta.shape[:2])
    phi = np.empty(PHI_SIZE)

    def choose(obs: np.ndarray, theta=theta, phi=phi, active=active, q=q) -> np.ndarray:
        out = np.empty(len(obs), dtype=np.int64)
        for k, row in enumerate(obs):
            quadratic_features(row[:12].astype(np.float64), phi)
            out[k] = select_module(phi, theta, active, q)
        return out

    env = evaluate_policy(choose, config, trials=100)
    rows.append(
        {
            "seed": int(run.name[4:]),
            "kernel_goals": int(kernel.goals.sum()),
            "env_goals": env["goals"],
            "kernel_choices_per_trial": float(kernel.selections.mean()),
            "env_choices_per_trial": env["module_choices_per_trial"],
        }
    )
    print(rows[-1])
result = {
    "condition": "termination",
    "test_trials": 100,
    "test_seed": TEST_SEED,
    "kernel_goal_rate": float(np.mean([r["kernel_goals"] for r in rows]) / 100),
    "env_goal_rate": float(np.mean([r["env_goals"] for r in rows]) / 100),
    "runs": rows,
}
Path(__file__).with_name("ga_in_env.json").write_text(json.dumps(result, indent=2) + "\n")
print(json.dumps({k: v for k, v in result.items() if k != "runs"}, indent=2))
