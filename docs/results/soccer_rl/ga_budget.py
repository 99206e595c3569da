"""The GA's environment budget per run, to set beside PPO's.

    python docs/results/soccer_rl/ga_budget.py runs/soccer-study/faithful-paper-10seeds-100gen

Reads each condition's ``seed*/generations.csv`` of a study directory and
writes ``ga_budget.json`` next to this file: per run, the physics steps
(sum over generations of that generation's evaluations x ``mean_steps``, the steps of an
individual's 30 trials) and the module choices (evaluations x
``mean_selections`` x trials), mean over the seeds.
"""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

import numpy as np

root = Path(sys.argv[1])
TRIALS = 30  # the study's trials per individual (section 4.3)
result: dict = {"study": root.name, "trials_per_individual": TRIALS, "conditions": {}}
for condition in ("none", "termination", "activation", "proposed"):
    steps, choices, evaluations = [], [], []
    for path in sorted((root / condition).glob("seed*/generations.csv")):
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
        # "evaluations" is cumulative: the individuals evaluated in each generation
        n = np.diff([0.0, *(float(r["evaluations"]) for r in rows)])
        steps.append(float((n * np.array([float(r["mean_steps"]) for r in rows])).sum()))
        sel = np.array([float(r["mean_selections"]) for r in rows])
        choices.append(float((n * sel * TRIALS).sum()))
        evaluations.append(float(n.sum()))
    result["conditions"][condition] = {
        "runs": len(steps),
        "generations": len(rows),
        "evaluations_per_run": float(np.mean(evaluations)),
        "trials_per_run": float(np.mean(evaluations)) * TRIALS,
        "physics_steps_per_run": float(np.mean(steps)),
        "module_choices_per_run": float(np.mean(choices)),
    }
out = Path(__file__).with_name("ga_budget.json")
out.write_text(json.dumps(result, indent=2) + "\n")
print(json.dumps(result, indent=2))
