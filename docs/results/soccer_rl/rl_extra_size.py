"""What the ``rl`` extra adds to an install: the packages in requirements-rl.lock not in requirements.lock.

    .venv/bin/python docs/results/soccer_rl/rl_extra_size.py   # after `make rl`

Sums the installed files (their RECORD) of those packages in the running
environment and writes ``rl_extra_size.json`` next to this file.
"""

from __future__ import annotations

import importlib.metadata as md
import json
import re
from pathlib import Path

root = Path(__file__).resolve().parents[3]


def locked(name: str) -> set[str]:
    text = (root / name).read_text()
    return {m.lower().replace("_", "-") for m in re.findall(r"^([A-Za-z0-9_.-]+)==", text, re.M)}


added = locked("requirements-rl.lock") - locked("requirements.lock")
sizes = {}
for dist in md.distributions():
    name = dist.metadata["Name"].lower().replace("_", "-")
    if name in added:
        files = [dist.locate_file(f) for f in dist.files or []]
        sizes[name] = sum(p.stat().st_size for p in files if Path(p).is_file())
missing = sorted(added - set(sizes))
total = sum(sizes.values())
result = {
    "packages_added": len(added),
    "installed_here": len(sizes),
    "not_installed_here": missing,
    "total_mib": round(total / 2**20, 1),
    "largest_mib": {
        k: round(v / 2**20, 1) for k, v in sorted(sizes.items(), key=lambda kv: -kv[1])[:6]
    },
}
Path(__file__).with_name("rl_extra_size.json").write_text(json.dumps(result, indent=2) + "\n")
print(json.dumps(result, indent=2))
