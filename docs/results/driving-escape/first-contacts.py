"""How far the 2x goal is from the evolved program's first contacts alone.

    .venv/bin/python docs/results/driving-escape/first-contacts.py

Counts, over the three evaluation sets driven with the default controller
(worlds 0-9, 300-309, 400-409 x seeds 0-2 x 2 min), each perception's collisions
and its drives with at least one (the first contact of a drive: what a
controller that never touched the same thing twice would still have), and writes
docs/results/driving-escape/first-contacts.json.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

from evorob.io import atomic_write_text

HERE = Path(__file__).resolve().parent
SETS = {  # drives file, and the tag its default-controller drives carry
    "0-9": ("driving-perceptions-v3-drives.csv", ""),
    "300-309": ("driving-dagger-new-worlds-drives.csv", ""),
    "400-409": ("driving-persist-new-worlds-drives.csv", " k0"),
}
PERCEPTIONS = {"truth": "truth", "frames-seed16": "evolved:frames-seed16"}

out: dict = {"sets": {}, "pooled": {}}
pooled = {k: {"collisions": 0, "drives_with_contact": 0, "distance_m": 0.0} for k in PERCEPTIONS}
for name, (file, tag) in SETS.items():
    rows = list(csv.DictReader(open(HERE.parent / file)))
    out["sets"][name] = {}
    for key, perception in PERCEPTIONS.items():
        mine = [r for r in rows if r["perception"] == perception + tag]
        s = {
            "drives": len(mine),
            "collisions": sum(int(r["collisions"]) for r in mine),
            "drives_with_contact": sum(int(r["collisions"]) > 0 for r in mine),
            "distance_m": round(sum(float(r["distance_m"]) for r in mine), 1),
        }
        out["sets"][name][key] = s
        for k in ("collisions", "drives_with_contact", "distance_m"):
            pooled[key][k] += s[k]
for key, s in pooled.items():
    s["distance_m"] = round(s["distance_m"], 1)
    s["per_100m"] = round(100 * s["collisions"] / s["distance_m"], 2)
    s["first_contacts_per_100m"] = round(100 * s["drives_with_contact"] / s["distance_m"], 2)
    out["pooled"][key] = s
t, f = out["pooled"]["truth"], out["pooled"]["frames-seed16"]
out["ratio_all_contacts"] = round(f["per_100m"] / t["per_100m"], 2)
out["ratio_first_contacts"] = round(f["first_contacts_per_100m"] / t["first_contacts_per_100m"], 2)
atomic_write_text(HERE / "first-contacts.json", json.dumps(out, indent=1) + "\n")
print(json.dumps(out["pooled"], indent=1), out["ratio_all_contacts"], out["ratio_first_contacts"])
