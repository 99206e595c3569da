"""Per run of a `vision cv` folder: last-gen best against the fold's tuned Horswill, train and held-out.

Usage: python runs_table.py CV_OUT > runs_train_vs_heldout.csv
(CV_OUT is the `--out` folder of `evorob vision cv`; reads every run's program.json.)
"""

import json
import sys
from pathlib import Path

print("fold,seed,train_last_px,train_horswill_px,heldout_last_px,heldout_horswill_px,last_nodes")
for run in sorted(Path(sys.argv[1]).glob("runs/fold*/vision/*")):
    report = json.loads((run / "program.json").read_text())
    train, test = report["scores"]["train"], report["scores"]["test"]
    fold = run.parent.parent.name.removeprefix("fold")
    seed = run.name.rsplit("seed", 1)[1]
    print(
        f"{fold},{seed},{train['last']['mean_error']:.4f},{train['horswill']['mean_error']:.4f},"
        f"{test['last']['mean_error']:.4f},{test['horswill']['mean_error']:.4f},"
        f"{report['programs']['last']['nodes']}"
    )
