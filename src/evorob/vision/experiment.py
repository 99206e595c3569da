"""One run of Martin's experiment, for the engine's runner.

``VisionExperiment`` builds the problem (Table 2's fitness on the training
cases), the GP representation over Martin's architecture, tournament
selection, and generation 0 with the seed individual of Figure 1 ("All
genetic programming runs were seeded with the individual from Figure 1",
section 2.3). When the run ends it writes, beside the engine's files:

- ``best_simplified.txt``: the best program after simplification, checked to
  compute the same estimates on the training and test cases;
- ``program.json``: node counts before and after simplification, and the
  scores of the best program, the seed and the baselines on the training
  and test cases (mean error, hits, fitness);
- ``summary.json``: the engine's summary plus the best program's and the
  seed's mean error (pixels) and hits on the training and test cases, all
  the scores above and the paper's figures (keys in :mod:`evorob.vision.data.results`);
- ``figures/fitness_hits.png``: fitness and hits per generation;
- ``figures/train_overlay.png``, ``figures/test_overlay.png``: images with
  the truth and the best program's estimate at each fitness-case column.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from evorob.evolve.checkpoint import load_checkpoint
from evorob.evolve.gp import GPRepresentation, Program, Variation, parse_program, simplify
from evorob.evolve.gp.text import format_program
from evorob.evolve.loop import Result
from evorob.evolve.runlog import RunDir
from evorob.evolve.runner import Experiment, Setup
from evorob.evolve.select import Tournament
from evorob.vision.config import VisionConfig
from evorob.vision.data.evaluate import evaluate, load_estimator, tune_estimator
from evorob.vision.data.metrics import Scores
from evorob.vision.data.results import PAPER
from evorob.vision.data.sources import RunData, case_features, run_data
from evorob.vision.figures import plot_generations, plot_overlay
from evorob.vision.perception.features import CaseFeatures
from evorob.vision.perception.primitives import (
    horswill_program_text,
    seed_program_text,
    vision_architecture,
)
from evorob.vision.problem import VisionProblem

__all__ = ["RUN_BASELINES", "VisionExperiment", "scores_dict", "summary_keys"]

#: Baselines scored in every run, tuned on its training cases (``seed``: hand-set).
RUN_BASELINES = ("seed", "seed-tuned", "horswill", "horswill-polly", "lorigo", "constant")
#: The run's programs, in report order.
PROGRAMS = ("best", "last", "validated")


def scores_dict(s: Scores) -> dict[str, Any]:
    """The paper's measures as plain numbers."""
    return {
        "cases": len(s.errors),
        "fitness": s.fitness,
        "mean_error": s.mean_error,
        "hits": s.n_hits,
        "hit_rate": s.hit_rate,
    }


def summary_keys(report: dict[str, Any]) -> dict[str, Any]:
    """The keys a vision run adds to ``summary.json`` (see :mod:`evorob.vision.data.results`).

    Args:
        report: the contents of ``program.json``.
    """
    scores = report["scores"]
    out: dict[str, Any] = {"cases": {part: rows["best"]["cases"] for part, rows in scores.items()}}
    for prefix, key in (
        ("", "best"),
        ("last_", "last"),
        ("validated_", "validated"),
        ("seed_", "seed"),
    ):
        for part, rows in scores.items():
            if key in rows:
                out[f"{prefix}{part}_mean_error_px"] = rows[key]["mean_error"]
                out[f"{prefix}{part}_hits"] = rows[key]["hits"]
    out["programs"] = report["programs"]
    out["image_size"] = report["image_size"]
    out["scores"] = scores
    out["paper"] = PAPER
    return out


def _best_index(fitness: np.ndarray) -> int:
    """The engine's rule: least finite fitness, first on ties."""
    f = np.where(np.isfinite(fitness), fitness, np.inf)
    return int(np.argmin(f))


class VisionExperiment(Experiment):
    """Martin's GP run: evolve a program that finds the lowest non-ground pixel."""

    name = "vision"
    config_class = VisionConfig

    def __init__(self) -> None:
        self._data: RunData | None = None
        self._features: dict[str, CaseFeatures] = {}

    def data(self, config: VisionConfig) -> tuple[RunData, dict[str, CaseFeatures]]:
        """The run's images and the features of their fitness cases (computed once).

        Returns:
            The data and the features per part: ``train`` (the training
            cases) and every part of :attr:`RunData.parts`.
        """
        if self._data is None:
            self._data = run_data(config.data)
            cols = self._data.columns
            self._features = {"train": case_features(self._data.train, self._data.train_cases)}
            for name, part in self._data.parts.items():
                self._features[name] = case_features(part, part.fitness_cases(cols))
        return self._data, self._features

    def dataset(self, config: VisionConfig, part: str):
        """The images of one part (``train`` or a name of :attr:`RunData.parts`)."""
        data, _ = self.data(config)
        return data.train if part == "train" else data.parts[part]

    def seed_individual(self, config: VisionConfig, width: int, height: int) -> Program:
        """Figure 1's seed with the configured threshold."""
        arch = vision_architecture(width, height)
        return parse_program(arch, seed_program_text(config.gp.seed_threshold), "<seed>")

    def horswill_individual(self, dataset, features: CaseFeatures) -> Program:
        """Horswill's detector tuned on ``features`` (as the run's ``horswill`` baseline), as a program."""
        tuned, _ = tune_estimator(load_estimator("horswill"), dataset, features)
        arch = vision_architecture(dataset.width, dataset.height)
        text = horswill_program_text(tuned.baseline.rect, tuned.baseline.threshold)
        return parse_program(arch, text, "<horswill>")

    def build(self, config: VisionConfig) -> Setup:
        data, feats = self.data(config)
        gp = config.gp
        arch = vision_architecture(data.train.width, data.train.height)
        variation = Variation(
            crossover=gp.crossover,
            reproduction=gp.reproduction,
            subtree_mutation=gp.subtree_mutation,
            point_mutation=gp.point_mutation,
            max_depth=gp.depth_limit,
            max_nodes=gp.max_nodes,
        )
        initial = []
        if gp.seed_individual:
            initial.append(self.seed_individual(config, data.train.width, data.train.height))
        if gp.seed_horswill:
            initial.append(self.horswill_individual(data.train, feats["train"]))
        return Setup(
            problem=VisionProblem(feats["train"]),
            representation=GPRepresentation(arch, variation, gp.min_depth, gp.max_depth),
            selection=Tournament(gp.tournament),
            population_size=gp.population,
            generations=gp.generations,
            elitism=gp.elitism,
            initial=initial or None,
        )

    def _programs(
        self, run_dir: RunDir, config: VisionConfig, setup: Setup, result: Result
    ) -> tuple[dict[str, Program], dict[str, Any]]:
        """The run's programs (best-of-run, last generation's best, validated) and their facts."""
        programs: dict[str, Program] = {"best": result.best}
        facts: dict[str, Any] = {
            "best": {
                "name": "best-of-run",
                "generation": result.best_generation,
                "nodes": len(result.best),
            },
        }
        # The engine checkpoints at the end of every run: the last generation is there.
        state = load_checkpoint(run_dir.checkpoint_dir)
        if state is None or state.get("population") is None:
            return programs, facts
        population, evaluation = list(state["population"]), state["evaluation"]
        i = _best_index(evaluation.fitness)
        programs["last"] = population[i]
        facts["last"] = {
            "name": "last-gen",
            "generation": int(state["generation"]),
            "nodes": len(population[i]),
            "train_fitness": float(evaluation.fitness[i]),
        }
        rep = setup.representation
        run_dir.write_json(
            "last.json",
            {
                "fitness": float(evaluation.fitness[i]),
                "generation": int(state["generation"]),
                "measures": {k: float(np.asarray(v)[i]) for k, v in evaluation.measures.items()},
                "genome": rep.to_json(population[i]),
            },
        )
        _, feats = self.data(config)
        if "validate" in feats and len(feats["validate"]):
            candidates = [result.best, *population]
            train_fit = np.concatenate([[result.best_fitness], evaluation.fitness])
            val = VisionProblem(feats["validate"]).evaluate(candidates, np.zeros(len(candidates)))
            vf = np.where(np.isfinite(val.fitness), val.fitness, np.inf)
            tf = np.where(np.isfinite(train_fit), train_fit, np.inf)
            j = int(np.lexsort((tf, vf))[0])
            programs["validated"] = candidates[j]
            facts["validated"] = {
                "name": "validated",
                "candidates": len(candidates),
                "from": "best-of-run" if j == 0 else "last generation",
                "nodes": len(candidates[j]),
                "validate_fitness": float(vf[j]),
                "train_fitness": float(tf[j]) if math.isfinite(tf[j]) else None,
            }
            run_dir.write_json(
                "validated.json",
                {
                    "fitness": facts["validated"]["train_fitness"],
                    "validate_fitness": float(vf[j]),
                    "genome": rep.to_json(candidates[j]),
                },
            )
        return programs, facts

    def finish(self, run_dir: RunDir, config: VisionConfig, setup: Setup, result: Result) -> None:
        super().finish(run_dir, config, setup, result)
        data, feats = self.data(config)
        arch = vision_architecture(data.train.width, data.train.height)
        best: Program = result.best
        # The run's own problem already holds the training cases laid out; a second
        # copy would cost as much again (138 MB at the paper's 450 cases).
        problems = {
            name: setup.problem if name == "train" else VisionProblem(f)
            for name, f in feats.items()
        }
        simple = simplify(arch, best)
        # Keep the simplified form only if it computes the same estimates.
        same = all(
            np.array_equal(p.estimates([best])[0], p.estimates([simple])[0], equal_nan=True)
            for p in problems.values()
        )
        if not same:
            simple = best
        run_dir.write_text("best_simplified.txt", format_program(arch, simple) + "\n")
        programs, facts = self._programs(run_dir, config, setup, result)
        programs["seed"] = self.seed_individual(config, data.train.width, data.train.height)
        # Baselines tuned on this run's training cases only; "seed" keeps its hand-set threshold.
        baselines = {}
        for name in RUN_BASELINES:
            est = load_estimator(name)
            if name == "seed":
                continue  # scored as the seed individual itself, with the configured threshold
            baselines[name], _ = tune_estimator(est, data.train, feats["train"])
        report: dict[str, Any] = {
            "nodes": len(best),
            "simplified_nodes": len(simple),
            "simplification_exact": same,
            "programs": facts,
            "image_size": [data.train.width, data.train.height],
            "baselines": {n: b.describe() for n, b in baselines.items()},
            "data": data.description,
            "scores": {},
        }
        for name, problem in problems.items():
            f = feats[name]
            dataset = self.dataset(config, name)
            row = {key: scores_dict(problem.scores(p)) for key, p in programs.items()}
            for bname, est in baselines.items():
                s = evaluate(est, dataset, f)
                row[bname] = scores_dict(s)
            report["scores"][name] = row
            if len(f):
                plot_overlay(
                    run_dir.figures / f"{name}_overlay.png",
                    dataset,
                    f.cases,
                    problem.estimates([best])[0],
                    title=f"best program on the {name} cases",
                    n_images=config.overlay_images,
                )
        run_dir.write_json("program.json", report)
        run_dir.write_json("summary.json", {**(run_dir.summary or {}), **summary_keys(report)})
        rows = run_dir.generations()
        if rows:
            plot_generations(
                run_dir.figures / "fitness_hits.png",
                rows,
                n_cases=len(feats["train"]),
                title=f"vision: fitness and hits ({len(feats['train'])} fitness cases)",
            )
