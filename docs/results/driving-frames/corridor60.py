"""The 20 runs trained on the driving camera's frames, on the real photographs (corridor60).

    nice .venv/bin/python docs/results/driving-frames/corridor60.py EVAL.json OUT [SELECTED [TRAINED_ON]]

(OUT: docs/results/driving-frames, SELECTED seed16, for the first collection;
docs/results/driving-dagger for the second round, with its selected run and
its training data named)

EVAL.json is the ``--json`` of
``evorob vision evaluate SWEEP/seed0 ... SWEEP/seed19 horswill lorigo seed constant:239
--data ../shared/data/corridor60 --no-per-image --json EVAL.json``; writes
``corridor60.csv`` (every estimator) and ``corridor60.json`` (the last
generation's programs summarised beside the baselines) into the folder.
"""

from __future__ import annotations

import csv
import io
import json
import statistics
import sys
from pathlib import Path

from evorob.io import atomic_write_text

src, out = Path(sys.argv[1]), Path(sys.argv[2])
selected = sys.argv[3] if len(sys.argv) > 3 else "seed16"
trained_on = (
    sys.argv[4]
    if len(sys.argv) > 4
    else "the driving camera's frames in simulated worlds 200-203 (evorob vision collect)"
)
scores = json.loads(src.read_text(encoding="utf-8"))["estimators"]
buf = io.StringIO()
w = csv.writer(buf, lineterminator="\n")
w.writerow(["estimator", "mean_error", "ci_low", "ci_high", "hits", "cases"])
for s in scores:
    lo, hi = s["mean_error_ci95"]
    w.writerow(
        [s["estimator"], f"{s['mean_error']:.2f}", f"{lo:.2f}", f"{hi:.2f}", s["hits"], s["cases"]]
    )
atomic_write_text(out / "corridor60.csv", buf.getvalue())
by = {s["estimator"]: s for s in scores}
last = {k.split("/")[0]: v["mean_error"] for k, v in by.items() if k.endswith("/last-gen")}
errs = list(last.values())
summary = {
    "data": "corridor60 (60 real photographs, 360 cases), never seen in training",
    "trained_on": trained_on,
    "runs": len(errs),
    "last_gen_mean_error": round(statistics.mean(errs), 3),
    "last_gen_sd": round(statistics.stdev(errs), 3),
    "last_gen_best_run": round(min(errs), 2),
    "last_gen_worst_run": round(max(errs), 2),
    f"selected_{selected}_last_gen": round(last.get(selected, float("nan")), 2),
    "runs_beating_horswill": sum(e < by["horswill"]["mean_error"] for e in errs),
    "runs_beating_constant239": sum(e < by["constant:239"]["mean_error"] for e in errs),
    **{b: round(by[b]["mean_error"], 2) for b in ("horswill", "lorigo", "seed", "constant:239")},
    "command": "evorob vision evaluate SWEEP/seed0 ... SWEEP/seed19 horswill lorigo seed "
    "constant:239 --data ../shared/data/corridor60 --no-per-image --json EVAL.json",
}
atomic_write_text(out / "corridor60.json", json.dumps(summary, indent=1) + "\n")
print(json.dumps(summary, indent=1))
