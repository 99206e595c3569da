"""The vision run end to end (smoke preset) and the vision CLI."""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np
import pytest

from evorob.evolve.runner import run_experiment
from evorob.vision.config import VisionConfig
from evorob.vision.data.labels import read_labels
from evorob.vision.data.results import paper_table
from evorob.vision.experiment import VisionExperiment


@pytest.fixture(autouse=True)
def cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("EVOROB_CACHE", str(tmp_path_factory.getbasetemp() / "evorob-cache"))


@dataclass
class Outcome:
    exit_code: int
    output: str


@pytest.fixture
def cli(capsys):
    """Run ``evorob vision ...`` as the entry point does (errors become status 2)."""
    from evorob.cli.main import main

    def run(*args: str) -> Outcome:
        try:
            main(["vision", *args])
            code = 0
        except SystemExit as exc:
            code = int(exc.code or 0)
        out = capsys.readouterr()
        return Outcome(code, out.out + out.err)

    return run


def test_smoke_run_writes_program_scores_and_figures(tmp_path):
    config = VisionConfig.from_preset("smoke")
    run, result = run_experiment(VisionExperiment(), config, 3, root=tmp_path, progress=False)
    files = {p.name for p in run.path.iterdir()} | {p.name for p in run.figures.iterdir()}
    assert {
        "best.txt",
        "best.json",
        "best_simplified.txt",
        "program.json",
        "generations.csv",
    } <= files
    assert {"fitness_hits.png", "train_overlay.png", "test_overlay.png"} <= files
    report = json.loads((run.path / "program.json").read_text())
    assert report["simplification_exact"] and report["simplified_nodes"] <= report["nodes"]
    train = report["scores"]["train"]
    assert train["best"]["fitness"] == pytest.approx(result.best_fitness)
    # The seed individual is in generation 0: the best can only be as good or better.
    assert train["best"]["fitness"] <= train["seed"]["fitness"]
    assert set(train) == {
        "best",
        "last",
        "seed",
        "seed-tuned",
        "horswill",
        "horswill-polly",
        "lorigo",
        "constant",
    }
    # No elitism (the paper's setting): the last generation's best is recorded beside
    # the best of the run, and can be no better than it on the training cases.
    assert train["last"]["fitness"] >= train["best"]["fitness"]
    assert report["programs"]["last"]["generation"] == config.gp.generations - 1
    assert (run.path / "last.json").exists()
    rows = run.generations()
    assert len(rows) == config.gp.generations and "best_hits" in rows[0]
    # summary.json carries ours and the seed's numbers on the same cases, and the paper's.
    summary = json.loads((run.path / "summary.json").read_text())
    assert summary["best_fitness"] == pytest.approx(result.best_fitness)
    n = summary["cases"]["train"]
    assert n == train["best"]["cases"] == config.data.scenes.n_images * config.data.columns
    assert summary["train_mean_error_px"] == pytest.approx(result.best_fitness / n)
    assert summary["train_hits"] == result.best_measures["hits"] == train["best"]["hits"]
    assert summary["seed_train_hits"] == train["seed"]["hits"]
    assert summary["seed_test_mean_error_px"] == report["scores"]["test"]["seed"]["mean_error"]
    assert summary["scores"] == report["scores"] and summary["paper"]["cases"] == 450
    assert summary["last_train_mean_error_px"] == train["last"]["mean_error"]
    assert summary["programs"]["last"]["name"] == "last-gen"
    assert summary["image_size"] == [80, 60]
    header, table = paper_table([summary, summary])
    assert len(header) == 4 and [r[0] for r in table][:3] == [
        "seed (Figure 1)",
        "Horswill",
        "Lorigo",
    ]
    assert table[3][0] == "evolved, last generation's best, mean of 2 run(s)"
    assert table[3][3].startswith("7.43 px / 111")
    assert table[4][0] == "evolved, best-of-run, mean of 2 run(s)"
    assert (
        table[5][1] == f"{summary['train_mean_error_px']:.2f} px / {summary['train_hits']} of {n}"
    )
    # Same seed, same run.
    again, _ = run_experiment(VisionExperiment(), config, 3, root=tmp_path / "b", progress=False)
    assert (again.path / "best.txt").read_text() == (run.path / "best.txt").read_text()


def test_cli_scenes_evaluate_and_evolve(tmp_path, cli):
    out = tmp_path / "scenes"
    res = cli("scenes", "--preset", "smoke", "--n", "3", "--out", str(out), "--seed", "2")
    assert res.exit_code == 0, res.output
    assert len(read_labels(out / "labels.csv")) == 3
    fig = tmp_path / "fig.png"
    res = cli(
        "evaluate",
        "seed",
        "--data",
        str(out),
        "--figure",
        str(fig),
        "--json",
        str(tmp_path / "s.json"),
    )
    assert res.exit_code == 0, res.output
    assert "mean error" in res.output and fig.exists()
    scores = json.loads((tmp_path / "s.json").read_text())["estimators"][0]
    assert scores["cases"] == 18 and 0 <= scores["mean_error"] <= 20
    lo, hi = scores["mean_error_ci95"]
    assert lo <= scores["mean_error"] <= hi
    res = cli(
        "evaluate", "horswill", "--data", str(out), "--tune-on", str(out), "--figure", str(fig)
    )
    assert res.exit_code == 0 and "tuned on" in res.output
    res = cli(
        "evolve",
        "--preset",
        "smoke",
        "--data",
        str(out),
        "--test-fraction",
        "0.34",
        "--out",
        str(tmp_path / "runs"),
        "--no-progress",
    )
    assert res.exit_code == 0, res.output
    run_dir = next((tmp_path / "runs" / "vision").iterdir())
    report = json.loads((run_dir / "program.json").read_text())
    (source,) = report["data"]["sources"]
    assert source["source"] == "folder" and len(source["test_images"]) == 1
    res = cli("evaluate", str(run_dir), "--data", str(out))
    assert res.exit_code == 0, res.output
    assert f"{run_dir.name}/best-of-run" in res.output and f"{run_dir.name}/last-gen" in res.output
    assert (run_dir / "figures" / "eval-scenes.png").exists()
    assert (run_dir / "figures" / "eval-scenes-last-gen.png").exists()


def test_cli_bad_input_is_one_line_and_status_two(tmp_path, cli):
    (tmp_path / "empty").mkdir()
    res = cli("evaluate", "lorigo", "--data", str(tmp_path / "empty"))
    assert res.exit_code == 2 and "labels.csv: label file not found" in res.output
    res = cli("evaluate", "nonsense", "--data", str(tmp_path / "empty"))
    assert res.exit_code == 2 and "not an estimator" in res.output
    res = cli("evolve", "--preset", "smoke", "--resize", "big", "--no-progress")
    assert res.exit_code == 2 and "--resize" in res.output
    res = cli("evolve", "--preset", "smoke", "--set", "gp.tournament=0", "--no-progress")
    assert res.exit_code == 2 and "gp.tournament" in res.output


def test_presets_follow_table_two():
    paper = VisionConfig.from_preset("paper")
    gp = paper.gp
    assert (gp.population, gp.generations, gp.tournament) == (2000, 101, 7)
    assert (gp.min_depth, gp.max_depth, gp.crossover, gp.reproduction) == (6, 9, 0.9, 0.1)
    assert paper.data.columns == 6 and paper.data.scenes.n_images == 75
    cam = paper.data.scenes.camera
    assert (cam.width, cam.height, cam.hfov_deg, cam.pitch_deg) == (320, 240, 83.0, 31.0)
    assert VisionConfig.from_dict(paper.to_dict()) == paper
    assert np.isfinite(gp.seed_threshold)


def test_folders_beside_scenes_with_validation_report_the_validated_program(
    tmp_path, square_folder
):
    from evorob.vision.config import DataConfig
    from evorob.vision.data.sources import run_data

    real = square_folder("real", n=6, size=(80, 60), seed=1)
    held = square_folder("held", n=3, size=(80, 60), seed=2, prefix="v")
    smoke = VisionConfig.from_preset("smoke")
    data = DataConfig(
        folders=(str(real),),
        folder_cases=(20,),
        scene_cases=10,
        validate=(str(held),),
        test_fraction=0.34,
        scenes=smoke.data.scenes,
    )
    mixed = run_data(data)
    # 20 cases of the folder's 4 training images (24), 10 of the 4 rendered images (24).
    names = np.array(mixed.train.names)[mixed.train_cases.image]
    assert sum(n.startswith("real/") for n in names) == 20 and len(names) == 30
    assert set(mixed.parts) == {"test", "test-scenes", "validate"}
    config = VisionConfig(data=data, gp=smoke.gp, overlay_images=2)
    run, _ = run_experiment(VisionExperiment(), config, 1, root=tmp_path, progress=False)
    report = json.loads((run.path / "program.json").read_text())
    assert set(report["scores"]) == {"train", "test", "test-scenes", "validate"}
    assert (run.path / "validated.json").exists()
    validate = report["scores"]["validate"]
    # The validated program is the best on the validation images of those it chose from.
    assert validate["validated"]["fitness"] <= validate["best"]["fitness"]
    assert validate["validated"]["fitness"] <= validate["last"]["fitness"]
    summary = json.loads((run.path / "summary.json").read_text())
    assert summary["validated_validate_mean_error_px"] == validate["validated"]["mean_error"]
    assert summary["cases"]["train"] == 30


def test_seed_horswill_puts_the_tuned_horswill_detector_in_generation_zero():
    from evorob.vision.data.evaluate import load_estimator, tune_estimator

    config = VisionConfig.from_preset("smoke").with_overrides(["gp.seed_horswill=true"])
    experiment = VisionExperiment()
    setup = experiment.build(config)
    assert len(setup.initial) == 2  # Figure 1's seed, then Horswill's detector
    data, feats = experiment.data(config)
    _, scores = tune_estimator(load_estimator("horswill"), data.train, feats["train"])
    ev = setup.problem.evaluate([setup.initial[1]], np.zeros(1, np.uint64))
    # The program scores exactly as the horswill baseline tuned on the same training cases.
    assert ev.fitness[0] == pytest.approx(scores.fitness, abs=1e-9)
    assert ev.measures["hits"][0] == scores.n_hits
    assert len(experiment.build(VisionConfig.from_preset("smoke")).initial) == 1


def test_cli_data_specs_take_a_case_count_per_folder_and_scenes():
    from evorob.cli.vision import _data_specs
    from evorob.errors import ConfigError

    assert _data_specs(["a:300", "b", "scenes:50"]) == (["a", "b"], [300, -1], 50)
    assert _data_specs(["scenes"]) == ([], [], -1)
    with pytest.raises(ConfigError, match="at least 1"):
        _data_specs(["a:0"])
