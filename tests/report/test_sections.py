"""The per-paper report sections: soccer's four conditions, vision's table."""

from __future__ import annotations

import json
from pathlib import Path

from evorob.gait.report import report_extra as _gait_extra
from evorob.report.model import Section
from evorob.report.sections import judged, paper_of
from evorob.soccer.report import _soccer_verdict
from evorob.soccer.report import report_extra as _soccer_extra
from evorob.vision.report import report_extra as _vision_extra


def _soccer_run(root: Path, condition: str, seed: int, curve: list[float]) -> dict:
    run = root / f"{condition}-{seed}"
    run.mkdir(parents=True)
    (run / "config.toml").write_text(f'condition = "{condition}"\n[trial]\ntrials = 30\n')
    rows = [{"best_goals": min(30, g + 2), "mean_goals": g} for g in curve]
    return {"path": run, "summary": {"seed": seed}, "rows": rows}


def test_soccer_section_compares_conditions_in_order(tmp_path):
    records = [
        _soccer_run(tmp_path, "proposed", 0, [2, 16, 28]),
        _soccer_run(tmp_path, "proposed", 1, [4, 20, 26]),
        _soccer_run(tmp_path, "none", 0, [0, 1, 2]),
        _soccer_run(tmp_path, "none", 1, [0, 0, 1]),
        _soccer_run(tmp_path, "termination", 0, [1, 5, 18]),
    ]
    sec = Section("soccer")
    _soccer_extra(sec, records, tmp_path / "fig")
    _, rows = sec.tables[-1]
    assert [r[0] for r in rows] == ["none", "termination", "proposed"]
    assert rows[2][1] == "27.0 (range 26.0–28.0, n=2)"  # two seeds: a range, no CI
    assert rows[0][3] == "0 of 2"
    assert rows[2][3].startswith("2 of 2, generation 1")
    assert sec.figures[0].path.stat().st_size > 1000
    # One or two seeds per condition, the paper ran ten: no verdict.
    assert sec.verdict.startswith("Too few seeds to judge (1 of 10 per condition)")
    assert "as in the paper" not in sec.verdict


def test_soccer_verdict_from_the_papers_ten_seeds(tmp_path):
    records = []
    for seed in range(10):
        records.append(_soccer_run(tmp_path, "proposed", seed, [2, 16 + seed % 3, 28]))
        records.append(_soccer_run(tmp_path, "none", seed, [0, 1, seed % 3]))
    sec = Section("soccer")
    _soccer_extra(sec, records, tmp_path / "fig")
    _, rows = sec.tables[-1]
    assert rows[1][1].startswith("28.0 ± 0.0 [28.0, 28.0] (n=10)")
    assert "does not learn to shoot, as in the paper" in sec.verdict
    assert "scores best; learns fastest" in sec.verdict


def test_soccer_verdict_names_disagreements():
    text = _soccer_verdict(
        {"none": 20.0, "proposed": 10.0}, {"none": (3, 5.0), "proposed": (1, 9.0)}, 30
    )
    assert "unlike the paper, it learns to shoot" in text
    assert "does not score best (none does)" in text
    assert "is not the fastest learner (none is)" in text
    assert text[0].isupper()


def _vision_records(tmp_path: Path, errors: list[float]) -> list[dict]:
    records = []
    for seed, err in enumerate(errors):
        run = tmp_path / f"run{seed}"
        run.mkdir()
        score = {"cases": 450, "mean_error": err, "hits": 90, "hit_rate": 0.2}
        seed_score = {"cases": 450, "mean_error": 14.5, "hits": 3, "hit_rate": 3 / 450}
        scores = {
            "train": {"best": score, "seed": seed_score},
            "test": {"best": {**score, "mean_error": err + 1}, "seed": seed_score},
        }
        (run / "program.json").write_text(json.dumps({"scores": scores}))
        rows = [{"best_hits": h} for h in (3, 50, 90)]
        records.append({"path": run, "summary": {"seed": seed}, "rows": rows})
    return records


def test_vision_section_puts_paper_numbers_beside_ours(tmp_path):
    sec = Section("vision")
    _vision_extra(sec, _vision_records(tmp_path, [6.0, 8.0]), tmp_path / "fig")
    _, rows = sec.tables[-1]
    table = {r[0]: r for r in rows}
    mean = "evolved, best-of-run, mean over runs (training)"
    assert table[mean][1] == "7.00 (range 6.00–8.00, n=2)"
    assert table[mean][3] == "7.43 px, 24.7%"
    assert table["evolved, best-of-run, best run (training)"][1] == "6.00"
    assert table["seed (training)"][3] == "14 px, 0.4%"
    assert table["evolved, best-of-run, mean over runs (new (test))"][1].startswith("8.00")
    assert sec.verdict.startswith("Too few seeds to judge (2 of 20)")
    assert sec.figures[0].path.name == "vision-hits.png"


def test_vision_section_reports_the_last_generation_as_the_paper_does(tmp_path):
    records = _vision_records(tmp_path, [6.0, 8.0])
    for rec, last_error in zip(records, (9.0, 11.0), strict=True):
        path = rec["path"] / "program.json"
        data = json.loads(path.read_text())
        data["scores"]["train"]["last"] = {
            **data["scores"]["train"]["best"],
            "mean_error": last_error,
        }
        path.write_text(json.dumps(data))
    sec = Section("vision")
    _vision_extra(sec, records, tmp_path / "fig")
    _, rows = sec.tables[-1]
    table = {r[0]: r for r in rows}
    last = table["evolved, last generation's best, mean over runs (training)"]
    assert last[1].startswith("10.00") and last[3] == "7.43 px, 24.7%"
    best = table["evolved, best-of-run, mean over runs (training)"]
    assert best[1].startswith("7.00") and best[3] == "–"
    assert sec.verdict.startswith("Too few seeds to judge (2 of 20)")


def test_vision_verdict_from_the_papers_twenty_runs(tmp_path):
    sec = Section("vision")
    _vision_extra(sec, _vision_records(tmp_path, [6.0, 8.0] * 10), tmp_path / "fig")
    assert "7.00 px per case against the seed individual's 14.50 px" in sec.verdict
    assert "Too few" not in sec.verdict


def _gait_summary(seed: int) -> dict:
    population = {"tripod": True, "model_speed": 2.0, "physics": {"speed": 1.0}}
    lengths = {f"L{i}": 30 + i for i in range(1, 4)} | {f"R{i}": 31 + i for i in range(1, 4)}
    return {"seed": seed, "free_lengths": lengths, "tripods": 1, "populations": [population]}


def test_gait_verdict_needs_the_papers_five_runs(tmp_path):
    few, enough = Section("gait"), Section("gait")
    _gait_extra(few, [{"summary": _gait_summary(s)} for s in range(4)], tmp_path)
    _gait_extra(enough, [{"summary": _gait_summary(s)} for s in range(5)], tmp_path)
    assert few.verdict.startswith("Too few seeds to judge (4 of 5)")
    assert "29-36 pulses for 30 of 30 legs" in enough.verdict


def test_judged_uses_the_papers_seed_counts():
    assert {s: paper_of(s)["seeds"] for s in ("vision", "gait", "soccer")} == {
        "vision": 20,
        "gait": 5,
        "soccer": 10,
    }
    assert judged("vision", 20, "Agrees.") == "Agrees."
    assert judged("vision", 19, "Agrees.").startswith("Too few seeds to judge (19 of 20)")
