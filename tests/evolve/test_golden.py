"""Golden result: a seeded OneMax run must keep producing the stored table.

A change here means the random stream of the engine changed (seed tree,
selection or operators): old results would no longer reproduce. Update the
golden file only on purpose, and say so in the changelog.

The golden file's ``.meta.json`` records the build and CPU it was made on, its
tolerance (0 here) and why that tolerance holds on any x86-64 CPU.
"""

from __future__ import annotations

import json
from pathlib import Path

from evorob.evolve import BitString, Evolution, Tournament
from evorob.evolve.runlog import write_csv_rows
from evorob.evolve.testproblems import OneMax

GOLDEN = Path(__file__).parent / "golden" / "onemax_seed2026.csv"
META = json.loads(GOLDEN.with_suffix(".meta.json").read_text())
BEST = "111111111111111110111101111111110111111111111111"


def test_seeded_run_matches_golden_table(tmp_path):
    evo = Evolution(OneMax(), BitString(48), Tournament(3), 30, seed=2026, elitism=1)
    result = evo.run(15)
    out = tmp_path / "run.csv"
    write_csv_rows(out, result.history)
    assert META["tolerance"] == 0 and META["exact_because"]
    assert out.read_text() == GOLDEN.read_text(), f"made with {META['made_with']}"
    assert "".join(map(str, result.best)) == BEST
