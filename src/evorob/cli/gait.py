"""``evorob gait``: run Parker's incremental gait pipeline, simulate a run's best gait."""

from __future__ import annotations

import json
import os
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
    build_config,
    console,
)

__all__ = ["app"]

app = typer.Typer(
    help="Parker: cyclic-GA leg cycles, then a GA that coordinates them into a gait.",
    no_args_is_help=True,
)


@app.command()
def evolve(
    preset: PresetOpt = "quick",
    config: ConfigFileOpt = None,
    set_: SetOpt = None,
    seed: SeedOpt = 0,
    out: OutOpt = Path("runs"),
    workers: Annotated[
        int | None,
        typer.Option("--workers", "-j", help="Local worker processes (default: the config's)."),
    ] = None,
    cluster: ClusterOpt = None,
    local_cluster: LocalClusterOpt = None,
    cluster_timeout: ClusterTimeoutOpt = None,
    checkpoint_every: Annotated[
        int,
        typer.Option(
            help="Checkpoint every N generations of a stage (each checkpoint also ends a "
            "block of generations in the workers, so small N costs speed)."
        ),
    ] = 50,
    wall_time: Annotated[
        float | None, typer.Option(help="Stop after this many seconds (resume continues).")
    ] = None,
    progress: Annotated[bool, typer.Option(help="Show a progress bar.")] = True,
) -> None:
    """Legs, length sweep, gait populations and physics check in runs/gait/<time>-seed<N>/."""
    from evorob.cli.common import check_run_options, discard_unstarted_run
    from evorob.evolve.runlog import RunDir
    from evorob.gait.config import GaitConfig
    from evorob.gait.experiment import GaitExperiment

    cfg = build_config(GaitConfig, preset, config, set_)
    check_run_options(
        seed=seed,
        workers=workers,
        checkpoint_every=checkpoint_every,
        wall_time=wall_time,
        local_cluster=local_cluster,
        cluster=cluster,
        cluster_timeout=cluster_timeout,
        dirs={"--out": out / "gait"},
    )
    with discard_unstarted_run(out / "gait", seed):
        run = RunDir.create(out, "gait", seed)
        summary = GaitExperiment().run_seed(
            cfg,
            seed,
            run,
            preset=preset,
            progress=progress,
            workers=workers,
            cluster=cluster,
            local_cluster=local_cluster,
            cluster_timeout=cluster_timeout,
            checkpoint_every=checkpoint_every,
            wall_time=wall_time,
        )
    print_summary(run, summary, cfg)


def print_summary(run, summary: dict, cfg) -> None:
    """The lines ``gait evolve`` prints: where the run is and what it found."""
    wall = summary["wall_time_s"]
    if not summary["complete"]:
        console.print(
            f"[bold]gait[/] seed {summary['seed']} stopped by --wall-time after {wall:.1f} s "
            f"in phase {summary['phase']} ({summary['generations']} of "
            f"{summary['total_generations']} generations) -> {run.path}\n"
            f"  continue with: evorob resume {run.path}"
        )
        return
    free = " ".join(f"{k}:{v}" for k, v in summary["free_lengths"].items())
    console.print(
        f"[bold]gait[/] seed {summary['seed']} ({summary['preset']}) in {wall:.1f} s -> {run.path}"
    )
    console.print(f"  free-length optima (pulses): {free}")
    console.print(
        f"  tripods: {summary['tripods']} of {cfg.gaits.populations} populations; best gait "
        f"model fitness {summary['best']['fitness']:.3f}, physics speed "
        f"{summary['best']['physics']['speed']:.2f} mm/pulse"
    )


@app.command()
def simulate(
    run_dir: Annotated[Path, typer.Argument(help="A gait run directory.")],
    video: Annotated[
        Path | None, typer.Option("--video", help="Clip path (.mp4 or .gif; default in the run).")
    ] = None,
    pulses: Annotated[int, typer.Option(help="Pulses to simulate (25 ms each).")] = 240,
    render: Annotated[bool, typer.Option(help="Render a clip.")] = True,
) -> None:
    """Walk the run's best gait on the physics hexapod; print speed, slip and stability."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    from evorob.cli.common import check_out_file
    from evorob.errors import ConfigError
    from evorob.gait.output import load_run
    from evorob.gait.physics import PhysicsHexapod
    from evorob.gait.render import render_walk, video_suffix
    from evorob.gait.robot_model import GaitModel

    if pulses < 1:
        raise ConfigError(f"--pulses: must be >= 1, got {pulses}")
    if render:
        check_out_file(video or run_dir / "walk.mp4", "--video")
    cfg, calibration, library, genome = load_run(run_dir)
    model = GaitModel(calibration, library, cfg.gait_fitness)
    commands = model.commands(genome, pulses)
    robot = PhysicsHexapod(calibration, cfg.physics)
    result = robot.run(commands)
    console.print(
        f"speed {result.speed:.2f} mm/pulse ({result.speed * 40:.0f} mm/s), "
        f"slip {result.slip:.3f} mm per mm, statically stable {100 * result.stable:.0f}% "
        f"of pulses{', FELL' if result.fallen else ''}"
    )
    if render:
        path = video or (run_dir / f"walk{video_suffix()}")
        render_walk(robot, commands, path)
        console.print(f"clip: {path}")


@app.command()
def export(
    run_dir: Annotated[Path, typer.Argument(help="A gait run directory.")],
    out: Annotated[
        Path | None, typer.Option("--out", help="Folder for the files (default: RUN/export).")
    ] = None,
    pulses: Annotated[
        int | None,
        typer.Option(help="Rows of the per-pulse CSV/JSON (default: the model's run, 500)."),
    ] = None,
) -> None:
    """Write the best gait's per-pulse servo commands and positions: CSV, JSON and a C header."""
    from evorob.cli.common import check_out_dir
    from evorob.errors import ConfigError
    from evorob.gait.export import PULSE_PERIOD_US, gait_export, write_export
    from evorob.gait.output import load_run
    from evorob.gait.robot_model import GaitModel

    if pulses is not None and pulses < 1:
        raise ConfigError(f"--pulses: must be >= 1, got {pulses}")
    folder = out or run_dir / "export"
    check_out_dir(folder, "--out")
    cfg, calibration, library, genome = load_run(run_dir)
    model = GaitModel(calibration, library, cfg.gait_fitness)
    ex = gait_export(model, genome, pulses)
    paths = write_export(ex, folder, source=str(run_dir))
    console.print(
        f"gait GCL {ex.cycle}: {ex.pulses} pulses of {PULSE_PERIOD_US / 1000:g} ms; the controller "
        f"table has {ex.loop_from + ex.cycle} rows and loops from row {ex.loop_from}"
    )
    for p in paths:
        console.print(f"  {p}")


@app.command()
def qd(
    run_dirs: Annotated[list[Path], typer.Argument(help="Gait run directories (one per seed).")],
    evaluations: Annotated[
        int | None,
        typer.Option(
            help="Model evaluations per method (default: the run's gait stage, "
            "populations x population x (generations + 1))."
        ),
    ] = None,
    bins: Annotated[int, typer.Option(help="Archive cells per descriptor.")] = 20,
    out: Annotated[
        Path | None,
        typer.Option("--out", help="Also write the summary over all runs into this folder."),
    ] = None,
    stem: Annotated[str, typer.Option(help="File-name stem of the summary files.")] = "gait_qd",
) -> None:
    """MAP-Elites (pyribs) against Parker's gait GA on each run's library, at equal evaluations.

    Writes RUN/qd-<evaluations>/ per run: summary.json, the two archives as
    CSV and archives.png (duty factor x tripod coordination); with --out, the
    table over the runs (<stem>_summary.csv/.md) and the first run's heatmap.
    """
    import re
    import shlex
    import sys

    from evorob.cli.common import check_out_dir
    from evorob.errors import ConfigError
    from evorob.gait.output import load_run
    from evorob.gait.qd import QDSettings, run_comparison, write_comparison, write_summary

    if bins < 1:
        raise ConfigError(f"--bins: must be >= 1, got {bins}")
    if not re.fullmatch(r"[A-Za-z0-9_.-]+", stem):
        raise ConfigError(f"--stem: letters, digits, '_', '-' and '.' only, got {stem!r}")
    check_out_dir(out, "--out")
    loaded = []
    for run_dir in run_dirs:
        cfg, calibration, library, _ = load_run(run_dir)
        seed = int(json.loads((run_dir / "run.json").read_text())["seed"])
        g = cfg.gaits
        n = (
            evaluations
            if evaluations is not None
            else g.populations * g.population * (g.generations + 1)
        )
        try:
            settings = QDSettings(n, g.populations, g.population, (bins, bins))
        except ValueError as exc:
            raise ConfigError(f"--evaluations: {exc}") from None
        loaded.append((run_dir, cfg, calibration, library, seed, settings))
    results = []
    for run_dir, cfg, calibration, library, seed, settings in loaded:
        comparison = run_comparison(cfg, calibration, library, seed, settings)
        meta = {"run": str(run_dir), "seed": seed, "title": f"seed {seed}", "bins": bins}
        folder = run_dir / f"qd-{settings.used}"
        write_comparison(folder, comparison, meta)
        results.append((meta, comparison))
        for method, s in comparison.summary.items():
            console.print(
                f"seed {seed} {method:10s} {s['evaluations']} evaluations: best fitness "
                f"{s['best_fitness']:.3f}, model {s['best_model_speed']:.2f} / physics "
                f"{s['best_physics']['speed']:.2f} mm/pulse, coverage {s['coverage']:.3f}, "
                f"QD score {s['qd_score']:.0f}, {s['tripod_elites']} tripod elites"
            )
        console.print(f"  -> {folder}")
    if out is not None:
        command = "evorob gait qd " + " ".join(shlex.quote(a) for a in sys.argv[3:])
        for p in write_summary(out, stem, results, command):
            console.print(f"  {p}")


@app.command("physics-ga")
def physics_ga(
    run_dirs: Annotated[list[Path], typer.Argument(help="Gait run directories (one per seed).")],
    population: Annotated[int, typer.Option(help="Chromosomes per generation.")] = 24,
    generations: Annotated[int, typer.Option(help="Generations, counting generation 0.")] = 15,
    pulses: Annotated[int, typer.Option(help="Pulses of each walk while evolving.")] = 200,
    heading: Annotated[
        float | None,
        typer.Option(help="Evolve a turning gait: target turn per walk (degrees, + left)."),
    ] = None,
    out: Annotated[
        Path | None,
        typer.Option("--out", help="Also write the table over all runs into this folder."),
    ] = None,
    stem: Annotated[str, typer.Option(help="File-name stem of the summary.")] = "gait_physics_ga",
) -> None:
    """Evolve the gait on the physics hexapod itself and compare with the run's model-evolved gait.

    Writes RUN/physics-ga/summary.json per run; with --out, <stem>_summary.md
    and <stem>_summary.json over the runs.
    """
    import re
    import shlex
    import sys

    from evorob.cli.common import check_out_dir
    from evorob.errors import ConfigError
    from evorob.gait.output import load_run
    from evorob.gait.physics_ga import PhysicsGASettings, evolve_in_physics, summary_markdown
    from evorob.io import atomic_write_text

    try:
        settings = PhysicsGASettings(population, generations, pulses, heading)
    except ValueError as exc:
        raise ConfigError(f"--{exc}") from None
    if not re.fullmatch(r"[A-Za-z0-9_.-]+", stem):
        raise ConfigError(f"--stem: letters, digits, '_', '-' and '.' only, got {stem!r}")
    check_out_dir(out, "--out")
    loaded = [(run_dir, *load_run(run_dir)) for run_dir in run_dirs]
    results = []
    for run_dir, cfg, calibration, library, genome in loaded:
        seed = int(json.loads((run_dir / "run.json").read_text())["seed"])
        r = evolve_in_physics(cfg, calibration, library, genome, seed, settings)
        r["run"] = str(run_dir)
        folder = run_dir / ("physics-ga" if heading is None else f"physics-ga-turn{heading:g}")
        folder.mkdir(exist_ok=True)
        atomic_write_text(folder / "summary.json", json.dumps(r, indent=1) + "\n")
        results.append(r)
        p, m = r["physics_ga"], r["model_ga"]
        console.print(
            f"seed {seed}: physics GA ({r['walks']} walks) {p['physics_speed']:.2f} mm/pulse in "
            f"physics ({p['model_speed']:.2f} in the model); model GA {m['physics_speed']:.2f} "
            f"in physics ({m['model_speed']:.2f} in the model); turns {p['turn_deg']:.0f} and "
            f"{m['turn_deg']:.0f} degrees"
        )
    if out is not None:
        command = "evorob gait physics-ga " + " ".join(shlex.quote(a) for a in sys.argv[3:])
        out.mkdir(parents=True, exist_ok=True)
        atomic_write_text(out / f"{stem}_summary.md", summary_markdown(results, command))
        atomic_write_text(
            out / f"{stem}_summary.json",
            json.dumps({"command": command, "runs": results}, indent=1) + "\n",
        )
        console.print(f"  {out / f'{stem}_summary.md'}")


@app.command()
def terrain(
    run_dirs: Annotated[list[Path], typer.Argument(help="Gait run directories.")],
    heights: Annotated[
        str, typer.Option(help="Terrain heights (mm, 4 sd of the bumps), comma-separated.")
    ] = "0,10,20,30,40",
    terrains: Annotated[int, typer.Option(help="Random terrains per height above 0.")] = 3,
    pulses: Annotated[int | None, typer.Option(help="Pulses per walk (default: config's).")] = None,
    out: Annotated[Path, typer.Option("--out", help="Folder for the table and figure.")] = Path(
        "."
    ),
    stem: Annotated[str, typer.Option(help="File-name stem.")] = "gait_terrain",
    gaits: Annotated[
        str,
        typer.Option(
            help="Which gaits: model-ga (the run's best), physics-ga (RUN/physics-ga's best), "
            "or both."
        ),
    ] = "model-ga",
) -> None:
    """Walk each run's best gait on rough terrain (a MuJoCo height field): speed, stability, falls."""
    import csv
    import io
    import re
    import shlex
    import sys

    from evorob.cli.common import check_out_dir
    from evorob.errors import ConfigError
    from evorob.gait.output import load_run
    from evorob.gait.robot_model import GaitModel
    from evorob.gait.terrain import plot_speed, summary_markdown, terrain_walks
    from evorob.io import atomic_write_text

    try:
        hs = [float(h) for h in heights.split(",")]
    except ValueError:
        raise ConfigError(f"--heights: comma-separated numbers (mm), got {heights!r}") from None
    if not hs or min(hs) < 0:
        raise ConfigError(f"--heights: numbers >= 0, got {heights!r}")
    if terrains < 1:
        raise ConfigError(f"--terrains: must be >= 1, got {terrains}")
    if pulses is not None and pulses < 1:
        raise ConfigError(f"--pulses: must be >= 1, got {pulses}")
    if not re.fullmatch(r"[A-Za-z0-9_.-]+", stem):
        raise ConfigError(f"--stem: letters, digits, '_', '-' and '.' only, got {stem!r}")
    kinds = {
        "model-ga": ["model_ga"],
        "physics-ga": ["physics_ga"],
        "both": ["model_ga", "physics_ga"],
    }
    if gaits not in kinds:
        raise ConfigError(f"--gaits: model-ga, physics-ga or both, got {gaits!r}")
    check_out_dir(out, "--out")
    for run_dir in run_dirs:
        if "physics_ga" in kinds[gaits] and not (run_dir / "physics-ga" / "summary.json").is_file():
            raise ConfigError(
                f"--gaits {gaits}: {run_dir} has no physics-ga/summary.json "
                "(run evorob gait physics-ga RUN first)"
            )
    rows = []
    for run_dir in run_dirs:
        cfg, calibration, library, genome = load_run(run_dir)
        model = GaitModel(calibration, library, cfg.gait_fitness)
        seed = json.loads((run_dir / "run.json").read_text())["seed"]
        commands = {}
        for kind in kinds[gaits]:
            g = genome
            if kind == "physics_ga":
                d = json.loads((run_dir / "physics-ga" / "summary.json").read_text())
                gait = d["physics_ga"]["gait"]
                g = model.layout.encode(
                    gait["gcl"], [(leg["lcl"], leg["start"]) for leg in gait["legs"].values()]
                )
            commands[kind] = model.commands(g, pulses or cfg.physics_pulses)
        walks = terrain_walks(calibration, cfg.physics, commands, hs, list(range(terrains)))
        walks = [{"seed": seed, **w} for w in walks]
        rows.extend(walks)
        console.print(
            f"seed {seed}: "
            + ", ".join(f"{w['gait']} {w['height_mm']:g} mm {w['speed']:.2f}" for w in walks)
            + " mm/pulse"
        )
    out.mkdir(parents=True, exist_ok=True)
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
    w.writeheader()
    w.writerows(rows)
    atomic_write_text(out / f"{stem}.csv", buf.getvalue())
    command = "evorob gait terrain " + " ".join(shlex.quote(a) for a in sys.argv[3:])
    atomic_write_text(out / f"{stem}_summary.md", summary_markdown(rows, command))
    plot_speed(rows, out / f"{stem}.png")
    console.print(f"  {out / f'{stem}_summary.md'}")
