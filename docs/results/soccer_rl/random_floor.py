"""The floor under the PPO baseline: uniformly random module choices on the study's test trials.

    PYTHONPATH=src python docs/results/soccer_rl/random_floor.py

Writes ``random_floor.json`` next to this file: the goal rate of the random
policy on the 100 trials of ``TEST_SEED`` (those PPO and the GA's best
individuals are tested on), for policy seeds 0..9.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from evorob.soccer.config import SoccerConfig
from evorob.soccer.rl import evaluate_policy, random_policy

config = SoccerConfig.from_preset("paper")
runs = [evaluate_policy(random_policy(np.random.default_rng(s)), config) for s in range(10)]
rates = np.array([r["goal_rate"] for r in runs])
result = {
    "policy": "uniformly random module, no activation constraints (as PPO)",
    "policy_seeds": list(range(10)),
    "test_trials": runs[0]["trials"],
    "test_seed": runs[0]["seed"],
    "goal_rate": float(rates.mean()),
    "goal_rate_sd": float(rates.std(ddof=1)),
    "goal_rates": rates.tolist(),
    "own_goal_rate": float(np.mean([r["own_goal_rate"] for r in runs])),
    "module_choices_per_trial": float(np.mean([r["module_choices_per_trial"] for r in runs])),
}
out = Path(__file__).with_name("random_floor.json")
out.write_text(json.dumps(result, indent=2) + "\n")
print(json.dumps(result, indent=2))
