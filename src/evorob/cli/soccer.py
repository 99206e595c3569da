"""``evorob soccer``: evolve a behaviour selector, run the four-condition study, replay a run."""

from __future__ import annotations

from datetime import UTC, datetime
from pathlib import Path
from typing import Annotated

import typer

from evorob.cli.common import (
    ClusterOpt,
    ClusterTimeoutOpt,
    ConfigFileOpt,
    LocalClusterOpt,
    OutOpt,
    PresetOpt,
    SeedOpt,
    SetOpt,
    WorkersOpt,
    build_config,
    check_count,
    check_out_dir,
    check_run_options,
    check_seed,
    console,
    interrupts,
)
from evorob.errors import ConfigError

__all__ = ["app"]

app = typer.Typer(
    help="Uchibe, Yanase and Asada: behaviour selection with activation/termination constraints.",
    no_args_is_help=True,
)

CONDITION_HELP = "Section 5 experiment: none, termination, activation or proposed."
ConditionOpt = Annotated[str, typer.Option("--condition", help=CONDITION_HELP)]


def _config(preset: str, config: Path | None, set_: list[str] | None, condition: str | None):
    from evorob.soccer.config import CONDITIONS, SoccerConfig

    cfg = build_config(SoccerConfig, preset, config, set_)
    if condition is not None:
        if condition not in CONDITIONS:
            raise ConfigError(f"--condition: {condition!r} is not one of {', '.join(CONDITIONS)}")
        cfg = cfg.replace({"condition": condition})
    return cfg


def _check_choices(values: list[str] | None, known, option: str) -> None:
    for value in values or ():
        if value not in known:
            raise ConfigError(f"{option}: {value!r} is not one of {', '.join(known)}")


def _check_run_dir(path: Path, option: str = "RUN_DIR") -> None:
    if not path.is_dir():
        raise ConfigError(f"{option} {path}: no such folder")
    check_out_dir(path, option)


def _sweep_interrupted(root: Path):
    """Ctrl-C in a study or an ablation: its one line, and how to continue (exit 130)."""

    return interrupts(
        lambda _: (
            f"interrupted: the finished runs are kept in {root}; "
            "the same command continues the others"
        )
    )


@app.command()
def evolve(
    condition: ConditionOpt = "proposed",
    preset: PresetOpt = "quick",
    config: ConfigFileOpt = None,
    set_: SetOpt = None,
    seed: SeedOpt = 0,
    out: OutOpt = Path("runs"),
    workers: WorkersOpt = 1,
    cluster: ClusterOpt = None,
    local_cluster: LocalClusterOpt = None,
    cluster_timeout: ClusterTimeoutOpt = None,
    progress: Annotated[bool, typer.Option(help="Show a progress bar.")] = True,
) -> None:
    """One seeded run in runs/soccer/<time>-seed<N>/ (figures, animation, best individual).

    ``--workers``, ``--cluster`` and ``--local-cluster`` spread each
    generation's evaluations; the result is the same on any of them. Ctrl-C
    stops it with one line (exit 130); ``evorob resume`` continues it.
    """
    from evorob.cli.common import discard_unstarted_run
    from evorob.evolve.runner import run_experiment
    from evorob.soccer.experiment import SoccerExperiment

    check_run_options(
        seed=seed,
        workers=workers,
        local_cluster=local_cluster,
        cluster=cluster,
        cluster_timeout=cluster_timeout,
        dirs={"--out": out / "soccer"},
    )
    cfg = _config(preset, config, set_, condition)
    base = out / "soccer"
    before = set(base.iterdir()) if base.is_dir() else set()

    def interrupted(_: KeyboardInterrupt) -> str:
        new = sorted(set(base.iterdir()) - before) if base.is_dir() else []
        if not new:
            return "interrupted before the run started; nothing was written"
        return (
            f"interrupted: {new[-1]} keeps its last checkpoint; "
            f"continue with: evorob resume {new[-1]}"
        )

    with interrupts(interrupted), discard_unstarted_run(base, seed):
        run, result = run_experiment(
            SoccerExperiment(),
            cfg,
            seed,
            root=out,
            workers=workers,
            cluster=cluster,
            local_cluster=local_cluster,
            progress=progress,
            preset=preset,
            cluster_timeout=cluster_timeout,
        )
    goals = result.best_measures.get("goals", float("nan"))
    console.print(
        f"soccer ({cfg.condition}): best individual scored {goals:.0f}/{cfg.trial.trials} "
        f"(fitness {result.best_fitness:.4g}, generation {result.best_generation}) -> {run.path}"
    )
    console.print(f"  figures: {run.path / 'figures'}")


@app.command()
def experiment(
    seeds: Annotated[int, typer.Option("--seeds", help="Seeds per condition (0..N-1).")] = 10,
    preset: PresetOpt = "paper",
    config: ConfigFileOpt = None,
    set_: SetOpt = None,
    out: OutOpt = Path("runs"),
    directory: Annotated[
        Path | None,
        typer.Option(
            "--dir",
            help="Study directory (default OUT/soccer-study/<UTC-time>); "
            "an existing one is resumed.",
        ),
    ] = None,
    workers: Annotated[
        int, typer.Option("--workers", "-j", help="Runs at once on local processes.")
    ] = 1,
    cluster: Annotated[
        str | None,
        typer.Option("--cluster", help="Dask scheduler address; each run is one task."),
    ] = None,
    local_cluster: Annotated[
        int | None,
        typer.Option(
            "--local-cluster", help="Start a Dask LocalCluster of N workers for the runs."
        ),
    ] = None,
    test_trials: Annotated[
        int, typer.Option(help="Fresh trials to re-test each run's best individual.")
    ] = 100,
    progress: Annotated[bool, typer.Option(help="Show progress bars.")] = True,
) -> None:
    """All four conditions of section 5 over N seeds: Figures 9-11, results table, animation."""
    from evorob.soccer.study import run_study

    check_count(seeds, "--seeds")
    check_count(test_trials, "--test-trials")
    check_run_options(
        workers=workers,
        local_cluster=local_cluster,
        cluster=cluster,
        dirs={"--dir" if directory else "--out": directory or out / "soccer-study"},
    )
    cfg = _config(preset, config, set_, None)
    stamp = datetime.now(UTC).strftime("%Y%m%dT%H%M%SZ")
    root = directory or out / "soccer-study" / stamp
    with _sweep_interrupted(root):
        results = run_study(
            cfg,
            list(range(seeds)),
            root,
            preset=preset,
            workers=workers,
            cluster=cluster,
            local_cluster=local_cluster,
            test_trials=test_trials,
            progress=progress,
            console=console,
        )
    console.print((root / "results.md").read_text(), highlight=False)
    console.print(f"study -> {root}  (Figure 9: {results['figure9']})")


@app.command()
def summarise(
    directory: Annotated[Path, typer.Argument(help="A study directory made by 'experiment'.")],
    test_trials: Annotated[int, typer.Option(help="Fresh trials per best individual.")] = 100,
) -> None:
    """Redraw the figures and the results table of a study directory."""
    from evorob.soccer.study import summarise_study

    check_count(test_trials, "--test-trials")
    _check_run_dir(directory, "DIRECTORY")
    summarise_study(directory, test_trials=test_trials)
    console.print((directory / "results.md").read_text(), highlight=False)


@app.command()
def baselines(
    trials: Annotated[int, typer.Option(help="Trials per selector and condition.")] = 300,
    seed: Annotated[int, typer.Option(help="Seed of the start positions.")] = 0,
    preset: PresetOpt = "paper",
    config: ConfigFileOpt = None,
    set_: SetOpt = None,
    stem: Annotated[Path, typer.Option("--stem", help="Write STEM.csv and STEM.json.")] = Path(
        "docs/results/soccer_baselines"
    ),
) -> None:
    """Score each module alone and the hand selectors, no evolution (docs/soccer.md)."""
    from evorob.soccer.baselines import score_selectors, single_and_hand_selectors, write_rows

    check_count(trials, "--trials")
    check_run_options(seed=seed, files={"--stem": stem.with_suffix(".csv")})
    cfg = _config(preset, config, set_, None)
    rows = score_selectors(cfg, single_and_hand_selectors(), trials=trials, seed=seed)
    meta = {"trials": trials, "seed": seed, "preset": preset, "set": list(set_ or [])}
    csv_path, _ = write_rows(rows, stem, meta)
    for r in rows:
        console.print(f"{r.selector:45s} {r.condition:12s} goal rate {r.goal_rate:.3f}")
    console.print(f"-> {csv_path}")


@app.command()
def ablate(
    seeds: Annotated[int, typer.Option("--seeds", help="Seeds per cell (0..N-1).")] = 10,
    generations: Annotated[int, typer.Option(help="Generations per run.")] = 15,
    cells: Annotated[
        list[str] | None, typer.Option("--cell", help="Cells to run (default: all).")
    ] = None,
    conditions: Annotated[
        list[str] | None,
        typer.Option("--condition", help="Only these of each cell's conditions (default: all)."),
    ] = None,
    preset: PresetOpt = "paper",
    config: ConfigFileOpt = None,
    set_: SetOpt = None,
    directory: Annotated[
        Path, typer.Option("--dir", help="Ablation directory; an existing one is resumed.")
    ] = Path("runs/soccer-ablation"),
    workers: Annotated[
        int, typer.Option("--workers", "-j", help="Runs at once on local processes.")
    ] = 1,
    test_trials: Annotated[int, typer.Option(help="Fresh trials per best individual.")] = 100,
    progress: Annotated[bool, typer.Option(help="Show progress bars.")] = True,
) -> None:
    """m11's gains, trial length, noise and the constraint set over seeds (ablation.md)."""
    from evorob.soccer.ablation import CELLS, run_ablation
    from evorob.soccer.config import CONDITIONS

    check_count(seeds, "--seeds")
    check_count(generations, "--generations")
    check_count(test_trials, "--test-trials")
    _check_choices(cells, list(CELLS), "--cell")
    _check_choices(conditions, CONDITIONS, "--condition")
    check_run_options(workers=workers, dirs={"--dir": directory})
    cfg = _config(preset, config, set_, None).replace({"evolution": {"generations": generations}})
    with _sweep_interrupted(directory):
        run_ablation(
            cfg,
            list(range(seeds)),
            directory,
            cells=cells,
            conditions=conditions,
            workers=workers,
            test_trials=test_trials,
            progress=progress,
            console=console,
        )
    console.print((directory / "ablation.md").read_text(), highlight=False)


@app.command()
def replay(
    run_dir: Annotated[Path, typer.Argument(help="A soccer run directory.")],
    trials: Annotated[int, typer.Option(help="Trials to replay.")] = 4,
    seed: Annotated[int, typer.Option(help="Seed of the start positions.")] = 2024,
) -> None:
    """Replay a run's best individual: figures/modules.png, trajectories.png and best.gif."""
    import pickle

    from evorob.errors import CheckpointError
    from evorob.evolve.runlog import RunDir
    from evorob.soccer.config import SoccerConfig
    from evorob.soccer.experiment import write_showcase

    check_count(trials, "--trials")
    check_seed(seed)
    run = RunDir.open(run_dir)
    check_out_dir(run.path / "figures", "RUN_DIR")
    system = run.info.get("system")
    if system != "soccer":
        raise ConfigError(f"RUN_DIR {run.path}: a {system or 'unknown'} run, not a soccer run")
    cfg = SoccerConfig.load(run.path / "config.toml")
    try:
        with open(run.path / "best.pkl", "rb") as f:
            best = pickle.load(f)
    except (OSError, pickle.UnpicklingError) as exc:
        raise CheckpointError(f"{run.path / 'best.pkl'}: cannot read the best individual") from exc
    cfg = cfg.replace(
        {"showcase": {"trials": trials, "seed": seed, "figures": True, "animation": True}}
    )
    data = write_showcase(run, cfg, best)
    for k, trial in enumerate(data["trials"]):
        console.print(f"trial {k + 1}: {trial['outcome']}, {trial['selections']} module choices")
    console.print(f"figures -> {run.figures}")


@app.command()
def rl(
    steps: Annotated[
        int, typer.Option("--steps", help="Module choices per run, summed over the copies.")
    ] = 1_000_000,
    seeds: Annotated[
        list[int] | None, typer.Option("--seed", help="Run seed; repeat for several runs.")
    ] = None,
    num_envs: Annotated[int, typer.Option("--num-envs", help="Environment copies.")] = 32,
    rollouts: Annotated[int, typer.Option(help="Steps per copy between PPO updates.")] = 128,
    discount: Annotated[float, typer.Option(help="PPO's discount factor gamma.")] = 0.999,
    gae_lambda: Annotated[float, typer.Option(help="PPO's GAE lambda.")] = 0.99,
    preset: PresetOpt = "paper",
    config: ConfigFileOpt = None,
    set_: SetOpt = None,
    out: Annotated[
        Path, typer.Option("--out", "-o", help="Folder for seed<N>/ runs and summary.json.")
    ] = Path("runs/soccer-rl"),
    test_trials: Annotated[
        int, typer.Option(help="Trials to test each trained policy on (the study's).")
    ] = 100,
    study: Annotated[
        Path | None,
        typer.Option("--study", help="A study's results.json to compare with."),
    ] = None,
) -> None:
    """PPO (skrl, JAX) choosing modules: the RL baseline of docs/soccer.md (the rl extra)."""
    import json

    try:
        from evorob.soccer.rl import PPOSettings, run_ppo, summarise_seeds
    except ImportError as exc:
        raise ConfigError(f"evorob soccer rl: {exc}") from exc

    seeds = seeds or [0]
    for s in seeds:
        check_seed(s)
    check_count(test_trials, "--test-trials")
    if study is not None and not study.is_file():
        raise ConfigError(f"--study {study}: no such file")
    check_out_dir(out, "--out")
    settings = PPOSettings(
        steps=steps,
        num_envs=num_envs,
        rollouts=rollouts,
        discount_factor=discount,
        gae_lambda=gae_lambda,
    )
    cfg = _config(preset, config, set_, None)
    summaries, curves = [], {}
    with interrupts(lambda _: f"interrupted: finished seeds are kept in {out}"):
        for s in seeds:
            run_dir = out / f"seed{s}"
            summary = run_ppo(cfg, settings, s, run_dir, test_trials=test_trials)
            summaries.append(summary)
            curves[f"seed {s}"] = _read_curve(run_dir / "curve.csv")
            test = summary["test"]
            console.print(
                f"seed {s}: {summary['env_steps']} module choices, "
                f"{summary['physics_steps']} physics steps, {summary['train_cpu_s']:.0f} CPU-s; "
                f"test {test['goals']}/{test['trials']} goals -> {run_dir}"
            )
            result = summarise_seeds(summaries, curves, out, study_results=study)
    console.print(json.dumps(result["table"], indent=1), highlight=False)


def _read_curve(path: Path) -> list[dict[str, float]]:
    import csv

    with open(path, newline="") as f:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]
