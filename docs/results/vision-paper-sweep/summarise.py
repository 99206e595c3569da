"""Summarise a vision paper-preset sweep as the paper reports it (section 2.4).

    python docs/results/vision-paper-sweep/summarise.py SWEEP_DIR docs/results/vision-paper-sweep

Writes runs.csv (one row per finished run: the last generation's best -- the
paper's figure -- and the best-of-run, on the training and the test renders,
and the seed individual) and summary.json (means over the finished runs, the
best run, and how many of the paper's 20 runs are in). Reads only each run's
summary.json and program.json; unfinished runs are counted, not used.
"""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

import numpy as np

FIELDS = ("last", "best", "seed", "horswill", "lorigo", "constant")


def main(sweep: Path, out: Path) -> None:
    rows, unfinished = [], []
    for run in sorted(sweep.glob("seed*"), key=lambda p: int(p.name[4:])):
        summary = run / "summary.json"
        if not summary.is_file() or not json.loads(summary.read_text()).get("complete"):
            unfinished.append(run.name)
            continue
        scores = json.loads((run / "program.json").read_text())["scores"]
        row = {"seed": int(run.name[4:])}
        for split in ("train", "test"):
            for name in FIELDS:
                if name in scores[split]:
                    row[f"{split}_{name}_mean_error"] = round(scores[split][name]["mean_error"], 4)
                    row[f"{split}_{name}_hits"] = scores[split][name]["hits"]
        rows.append(row)
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "runs.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    result = {"finished_runs": len(rows), "paper_runs": 20, "unfinished": unfinished}
    for split in ("train", "test"):
        for name in FIELDS:
            key = f"{split}_{name}_mean_error"
            if all(key in r for r in rows):
                errors = np.array([r[key] for r in rows])
                hits = np.array([r[f"{split}_{name}_hits"] for r in rows])
                result[f"{split}_{name}"] = {
                    "mean_error": round(float(errors.mean()), 3),
                    "sd_error": round(float(errors.std(ddof=1)), 3) if len(rows) > 1 else None,
                    "mean_hits": round(float(hits.mean()), 1),
                    "best_run_error": round(float(errors.min()), 3),
                    "best_run_hits": int(hits[int(np.argmin(errors))]),
                }
    result["last_better_than_seed"] = sum(
        r["train_last_mean_error"] < r["train_seed_mean_error"] for r in rows
    )
    (out / "summary.json").write_text(json.dumps(result, indent=1) + "\n")
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main(Path(sys.argv[1]), Path(sys.argv[2]))
