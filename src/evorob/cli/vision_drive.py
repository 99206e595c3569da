"""``evorob vision drive | compare | collect | live``: closed-loop and live driving.

Registered by ``evorob.cli.vision`` as ``app.command("drive")(drive)``,
``app.command("compare")(compare)``, ``app.command("collect")(collect)`` and
``app.command("live")(live)``.
"""

from __future__ import annotations

import json
import os
import shlex
import sys
from pathlib import Path
from typing import Annotated

import typer

from evorob.cli.common import (
    ConfigFileOpt,
    PresetOpt,
    SetOpt,
    check_count,
    check_number,
    check_out_dir,
    check_out_file,
    check_seed,
)

__all__ = ["collect", "compare", "drive", "live"]

ProgramOpt = Annotated[
    str,
    typer.Option(
        "--program",
        help="Perception: truth, seed, horswill, lorigo, or an evolved run directory.",
    ),
]
MinutesOpt = Annotated[
    float | None, typer.Option("--minutes", "-m", help="Simulated minutes per drive.")
]
ControllerOpt = Annotated[
    str | None,
    typer.Option(
        "--controller",
        help="martin (section 2.3's navigation, faithful) or ours (free-space steering); "
        "default: the config's (ours).",
    ),
]
BaseOpt = Annotated[
    str | None,
    typer.Option(
        "--base",
        help="dynamic (MuJoCo rigid body, a collision is a contact) or kinematic "
        "(footprint test); default: the config's (dynamic; the smoke preset: kinematic).",
    ),
]


def _config(
    preset: str,
    config_file: Path | None,
    overrides: list[str] | None,
    minutes,
    controller: str | None = None,
    base: str | None = None,
):
    from evorob.cli.common import build_config
    from evorob.vision.drive.loop import DriveConfig

    check_number(minutes, "--minutes")
    config = build_config(DriveConfig, preset, config_file, overrides)
    if minutes is not None:
        config = config.replace({"minutes": minutes})
    for option, key, value in (
        ("--controller", "controller", controller),
        ("--base", "base", base),
    ):
        if value is not None:
            config = _with_option(config, option, key, value)
    return config


def _with_option(config, option: str, key: str, value):
    """``config`` with ``key = value`` from ``option``; a refusal names the option."""
    from evorob.errors import ConfigError

    try:
        return config.replace({key: value})
    except ConfigError as exc:
        raise ConfigError(f"{option}: {str(exc).removeprefix(f'{key}: ')}") from None


def _check_serial(path: Path | None) -> None:
    """``--serial``: a device that is there and writable, or a file that can be made."""
    from evorob.errors import ConfigError

    if path is None:
        return
    if path.exists() and not path.is_dir():
        if not os.access(path, os.W_OK):
            raise ConfigError(f"--serial {path}: is not writable")
        return
    check_out_file(path, "--serial")


def trained_mount(scenes: dict) -> tuple[tuple[float, float], tuple[float, float]]:
    """The camera pitch and height ranges a run's rendered training images were taken with.

    ``scenes`` is the ``data.scenes`` table of the run's ``config.toml``. Plain
    renders use ``camera.pitch_deg`` and ``camera.height_m`` for every frame;
    randomised ones (``randomise = true``, the default) draw each frame's pitch
    from ``randomisation.pitch_deg`` and its height from ``camera.height_m`` +-
    ``randomisation.height_jitter_m``, and ignore ``camera.pitch_deg``.

    Returns:
        ``((pitch low, pitch high), (height low, height high))``, degrees and metres.
    """
    from evorob.vision.world.camera import Camera
    from evorob.vision.world.scenes import Randomisation

    cam = scenes.get("camera", {})
    pitch = float(cam.get("pitch_deg", Camera.pitch_deg))
    height = float(cam.get("height_m", Camera.height_m))
    if not scenes.get("randomise", True):
        return (pitch, pitch), (height, height)
    rand = scenes.get("randomisation", {})
    lo, hi = (float(v) for v in rand.get("pitch_deg", Randomisation.pitch_deg))
    jitter = float(rand.get("height_jitter_m", Randomisation.height_jitter_m))
    return (lo, hi), (max(height - jitter, 0.05), height + jitter)


def _check_mount(perception, config) -> None:
    """Warn when an evolved program was trained with another camera mount than the robot's.

    The driving camera (``robot.camera``) and the training camera (the
    ``data.scenes`` of the run's ``config.toml``, see :func:`trained_mount`)
    should share pitch and height: the program's estimates depend on both
    (section 2.4: "sensitive to the height of the camera"). Nothing is said
    when the robot's mount lies within what the training images covered.
    """
    import tomllib

    from evorob.cli.common import err_console

    source = getattr(perception, "source", None)
    if not source:
        return
    for folder in (Path(source).parent, Path(source).parent.parent):
        path = folder / "config.toml"
        if path.is_file():
            break
    else:
        return
    try:
        data = tomllib.loads(path.read_text())["data"]
        scenes = data["scenes"]
    except (OSError, KeyError, tomllib.TOMLDecodeError):
        return
    if (data.get("folders") or data.get("folder")) and not data.get("scene_cases"):
        return  # trained on labelled folders only: no rendered camera to compare
    (p_lo, p_hi), (h_lo, h_hi) = trained_mount(scenes)
    mine = config.robot.camera
    inside = p_lo <= mine.pitch_deg <= p_hi and h_lo - 1e-9 <= mine.height_m <= h_hi + 1e-9
    if not inside:

        def span(lo: float, hi: float, unit: str) -> str:
            return f"{lo:g} {unit}" if lo == hi else f"{lo:g}-{hi:g} {unit}"

        err_console.print(
            f"note: {perception.name} was trained with the camera at pitch "
            f"{span(p_lo, p_hi, 'deg')}, height {span(h_lo, h_hi, 'm')} ({path}); the robot's "
            f"is pitch {mine.pitch_deg:g} deg, height {mine.height_m:g} m (robot.camera)",
            highlight=False,
        )


def _default_video() -> str:
    try:
        import imageio_ffmpeg  # noqa: F401
    except ImportError:
        return "gif"
    return "mp4"


def drive(
    program: ProgramOpt = "truth",
    world: Annotated[int, typer.Option("--world", "-w", help="World seed.")] = 0,
    minutes: MinutesOpt = None,
    out: Annotated[
        Path,
        typer.Option("--out", "-o", help="Root folder; the drive goes to OUT/<name>-world<W>/."),
    ] = Path("runs/vision-drive"),
    video: Annotated[
        str, typer.Option(help="Camera-view video: mp4, gif or none (default mp4 if available).")
    ] = "",
    video_every: Annotated[int, typer.Option(help="Keep one video frame in N.")] = 1,
    seed: Annotated[int, typer.Option("--seed", help="Drive seed (sensor noise).")] = 0,
    controller: ControllerOpt = None,
    base: BaseOpt = None,
    preset: PresetOpt = "quick",
    config_file: ConfigFileOpt = None,
    overrides: SetOpt = None,
) -> None:
    """Drive the robot through one world: metrics, top-view plot and camera video."""
    import numpy as np
    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

    from evorob.cli.common import console
    from evorob.errors import ConfigError
    from evorob.io import atomic_write_text
    from evorob.vision.drive.loop import drive as run_drive
    from evorob.vision.drive.perception import load_perception
    from evorob.vision.drive.plots import plot_trajectory
    from evorob.vision.drive.video import CameraVideo
    from evorob.vision.drive.world import make_world

    check_seed(world, "--world")
    check_seed(seed)
    check_count(video_every, "--video-every")
    check_out_dir(out, "--out")
    video = (video or _default_video()).lower()
    if video not in ("mp4", "gif", "none"):
        raise ConfigError(f"--video: use mp4, gif or none, got {video!r}")
    config = _config(preset, config_file, overrides, minutes, controller, base)
    perception = load_perception(program)
    _check_mount(perception, config)
    name = "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in perception.name)
    folder = out / f"{config.controller}-{name}-world{world}"
    folder.mkdir(parents=True, exist_ok=True)
    hook = (
        None
        if video == "none"
        else CameraVideo(folder / f"camera.{video}", config.navigation, every=video_every)
    )
    if hook is not None and config.truth == "rays":
        # The video shows the rendered frame, so render the truth with it.
        config = config.replace({"truth": "render"})
    world_obj = make_world(world, config.world, config.robot.camera)
    rng = np.random.default_rng(np.random.SeedSequence([world, seed]))
    columns = [TextColumn("[bold]drive"), BarColumn(), TextColumn("{task.description}")]
    try:
        with Progress(*columns, TimeRemainingColumn(), console=console) as bar:
            task = bar.add_task("", total=config.minutes * 60.0)
            result = run_drive(
                world_obj,
                perception,
                config,
                rng,
                frame_hook=hook,
                progress=lambda done, total: bar.update(
                    task, completed=done, description=f"{done:.0f} / {total:.0f} s"
                ),
            )
    except BaseException:
        if hook is not None:
            hook.abort()
        raise
    if hook is not None:
        hook.close()
    plot_trajectory(result, folder / "trajectory.png")
    config.save(folder / "drive.toml")
    m = result.metrics
    summary = {"perception": result.perception, "world": world, "seed": seed, **m.to_json()}
    atomic_write_text(folder / "metrics.json", json.dumps(summary, indent=1) + "\n")
    trace = ["t,x,y,yaw,case,mode"]
    period = 1.0 / config.control_hz
    from evorob.vision.drive.controllers import ALL_CASES, MODES

    for k, (c, md) in enumerate(zip(result.cases, result.modes, strict=True)):
        x, y, yaw = result.poses[k + 1]
        trace.append(f"{(k + 1) * period:.2f},{x:.4f},{y:.4f},{yaw:.4f},{ALL_CASES[c]},{MODES[md]}")
    atomic_write_text(folder / "trace.csv", "\n".join(trace) + "\n")
    mdbc = m.mean_distance_between_collisions_m
    goal = (
        f", reached the end in {m.time_to_goal_s:.0f} s" if m.reached else ", did not reach the end"
    )
    console.print(
        f"{result.perception} ({config.controller}, {config.base} base) in world {world}: "
        f"{m.distance_m:.2f} m in {m.time_s:.0f} s, "
        f"{m.collisions} collisions (mean distance between "
        f"{'-' if mdbc == float('inf') else f'{mdbc:.2f} m'}), {m.halts} halts, "
        f"progress {m.progress_m:.2f} of {m.route_m:.2f} m{goal}",
        highlight=False,
    )
    console.print(f"wrote {folder}/ (trajectory.png, metrics.json, trace.csv"
                  + (f", camera.{video}" if hook is not None else "") + ")", highlight=False)  # fmt: skip


def collect(
    out: Annotated[Path, typer.Option("--out", "-o", help="Labelled folder to create.")],
    worlds: Annotated[int, typer.Option("--worlds", "-n", help="Number of worlds.")] = 4,
    first_world: Annotated[
        int,
        typer.Option(
            help="Seed of the first world (keep the worlds apart from those a program is "
            "judged on: evaluation 0-9, tuning 100-109)."
        ),
    ] = 200,
    per_world: Annotated[
        int, typer.Option("--per-world", help="Frames kept per world, evenly spaced in time.")
    ] = 25,
    minutes: MinutesOpt = None,
    seed: Annotated[int, typer.Option("--seed", help="Drive seed of every world.")] = 0,
    program: Annotated[
        str,
        typer.Option(
            "--program",
            help="Perception the robot drives by (labels are always exact): truth, seed, "
            "horswill, lorigo, or an evolved run directory.",
        ),
    ] = "truth",
    controller: ControllerOpt = None,
    base: BaseOpt = None,
    overwrite: Annotated[bool, typer.Option(help="Replace a non-empty --out folder.")] = False,
    preset: PresetOpt = "quick",
    config_file: ConfigFileOpt = None,
    overrides: SetOpt = None,
) -> None:
    """A data-collection run: the driving camera's frames, with exact labels, as a folder.

    The robot drives each world (with ground truth, or --program); from each
    drive, --per-world camera frames evenly spaced in time are kept with
    their exact labels (all columns) in a labelled folder (img_NNN.png,
    labels.csv) that data.folders trains on: Martin's 75 images from a run
    of the robot through the hallway, in simulation.
    """
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn

    from evorob.cli.common import console
    from evorob.vision.drive.collect import write_collection
    from evorob.vision.drive.perception import load_perception
    from evorob.vision.world.scenes import format_distribution

    check_count(worlds, "--worlds")
    check_count(per_world, "--per-world")
    check_seed(first_world, "--first-world")
    check_seed(seed)
    check_out_dir(out, "--out")
    config = _config(preset, config_file, overrides, minutes, controller, base)
    _check_mount(load_perception(program), config)  # fail early on a bad name or run directory
    world_seeds = list(range(first_world, first_world + worlds))
    with Progress(
        TextColumn("[bold]collect"), BarColumn(), MofNCompleteColumn(), console=console,
        transient=True,
    ) as bar:  # fmt: skip
        task = bar.add_task("", total=len(world_seeds))
        folder = write_collection(
            out,
            world_seeds,
            config,
            per_world,
            seed,
            progress=lambda done, total: bar.update(task, completed=done),
            overwrite=overwrite,
            perception=lambda: load_perception(program),
        )
    meta = json.loads((folder / "collect.json").read_text(encoding="utf-8"))
    console.print(
        f"{len(meta['images'])} frames from worlds {world_seeds[0]}-{world_seeds[-1]} "
        f"({meta['perception']} through {config.controller}, {config.base} base, "
        f"drive seed {seed}) -> {folder}"
    )
    h = config.robot.camera.height
    targets = meta["targets"]
    console.print(format_distribution(targets["fitness_columns"], h, "fitness-case columns"))
    console.print(format_distribution(targets["all_columns"], h, "all columns"))


def compare(
    programs: Annotated[
        list[str] | None,
        typer.Option(
            "--program",
            help="Perception to compare (repeatable; default truth, seed, horswill, lorigo).",
        ),
    ] = None,
    worlds: Annotated[int, typer.Option("--worlds", "-n", help="Number of worlds.")] = 10,
    first_world: Annotated[int, typer.Option(help="Seed of the first world.")] = 0,
    minutes: MinutesOpt = None,
    out: Annotated[Path, typer.Option("--out", "-o", help="Output folder.")] = Path(
        "runs/vision-compare"
    ),
    workers: Annotated[int, typer.Option("--workers", "-j", help="Processes.")] = 1,
    trajectories: Annotated[
        bool, typer.Option("--trajectories/--no-trajectories", help="One plot per drive.")
    ] = True,
    seed: Annotated[int, typer.Option("--seed", help="First drive seed (sensor noise).")] = 0,
    seeds: Annotated[
        int, typer.Option("--seeds", help="Drive seeds per world (start pose, noise, walkers).")
    ] = 3,
    controllers: Annotated[
        list[str] | None,
        typer.Option(
            "--controller",
            help="martin or ours (repeatable; default: the config's, ours).",
        ),
    ] = None,
    base: BaseOpt = None,
    tune: Annotated[
        bool,
        typer.Option(
            "--tune/--no-tune",
            help="Also drive the baselines re-tuned on a training run seen by the driving camera.",
        ),
    ] = False,
    tune_seed: Annotated[int, typer.Option(help="Seed of the --tune training run.")] = 0,
    fresh: Annotated[
        bool,
        typer.Option(
            "--fresh",
            help="Start over: by default a folder holding this study's finished drives "
            "resumes (only the missing drives run).",
        ),
    ] = False,
    preset: PresetOpt = "quick",
    config_file: ConfigFileOpt = None,
    overrides: SetOpt = None,
) -> None:
    """Drive each perception through the same worlds and tabulate the metrics.

    Rerun the same command to resume a study stopped midway: its finished drives
    are kept and only the missing ones run (--fresh starts over).
    """
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn
    from rich.table import Table

    from evorob.cli.common import console
    from evorob.vision.drive.compare import compare as run_compare
    from evorob.vision.drive.perception import load_perception

    check_count(worlds, "--worlds")
    check_count(seeds, "--seeds")
    check_count(workers, "--workers")
    check_seed(first_world, "--first-world")
    check_seed(seed)
    check_seed(tune_seed, "--tune-seed")
    check_out_dir(out, "--out")
    config = _config(preset, config_file, overrides, minutes, None, base)
    controllers = list(dict.fromkeys(controllers or [config.controller]))
    for c in controllers:
        _with_option(config, "--controller", "controller", c)  # fail early on a bad name
    programs = programs or ["truth", "seed", "horswill", "lorigo"]
    for p in programs:
        _check_mount(load_perception(p), config)  # fail early on a bad name or run directory
    if tune:
        from evorob.io import atomic_write_text
        from evorob.vision.drive.perception import baseline_spec, tune_for_camera

        with console.status("tuning the baselines for the driving camera (75 rendered images)"):
            tuned = tune_for_camera(config.robot.camera, seed=tune_seed)
        specs = {name: baseline_spec(b) for name, b in tuned.items()}
        out.mkdir(parents=True, exist_ok=True)
        atomic_write_text(
            out / "tuned.json", json.dumps({"seed": tune_seed, **specs}, indent=1) + "\n"
        )
        programs = programs + [specs[p] for p in programs if p in specs]
        console.print("tuned for the driving camera: " + ", ".join(specs.values()), highlight=False)
    world_seeds = list(range(first_world, first_world + worlds))
    with Progress(
        TextColumn("[bold]compare"), BarColumn(), MofNCompleteColumn(), TextColumn("{task.description}"),
        console=console,
    ) as bar:  # fmt: skip
        task = bar.add_task("", total=len(controllers) * len(programs) * len(world_seeds) * seeds)
        rows, summary = run_compare(
            programs,
            world_seeds,
            config,
            out,
            seeds=list(range(seed, seed + seeds)),
            controllers=controllers,
            workers=workers,
            trajectories=trajectories,
            fresh=fresh,
            command=shlex.join(["evorob", "vision", "compare", *sys.argv[3:]])
            if sys.argv[1:3] == ["vision", "compare"]
            else shlex.join(sys.argv),
            progress=lambda row: bar.update(
                task,
                advance=1,
                description=f"{row['controller']} {row['perception']} world {row['world']}",
            ),
        )
    table = Table(
        title=f"{len(world_seeds)} worlds x {seeds} seeds, up to {config.minutes:g} min each, "
        f"{config.base} base (95% intervals over worlds)"
    )
    for col in (
        "controller",
        "perception",
        "collisions / 100 m",
        "MDBC (m)",
        "collision-free worlds",
        "progress",
        "reached",
        "halted",
    ):
        table.add_column(col)
    from evorob.vision.drive.compare import _ci

    for s in summary:
        mdbc = (
            "inf"
            if s["mdbc_m"] == float("inf")
            else _ci(s["mdbc_m"], s["mdbc_m_lo"], s["mdbc_m_hi"], "{:.1f}")
        )
        table.add_row(
            s["controller"], s["perception"],
            _ci(s["collisions_per_100m"], s["collisions_per_100m_lo"], s["collisions_per_100m_hi"], "{:.1f}"),
            mdbc, f"{s['collision_free_worlds']}/{s['worlds']}",
            _ci(s["progress"], s["progress_lo"], s["progress_hi"], "{:.0f}%", 100),
            _ci(s["reached"], s["reached_lo"], s["reached_hi"], "{:.0f}%", 100),
            f"{100 * s['halted_share']:.0f}%",
        )  # fmt: skip
    console.print(table)
    for s in summary:
        mdbc = "no collision" if s["mdbc_m"] == float("inf") else f"{s['mdbc_m']:.1f} m"
        console.print(
            f"{s['perception']} through {s['controller']}: mean distance between collisions "
            f"{mdbc} ({s['collisions_total']} collisions in {s['distance_total_m']:.0f} m), "
            f"{s['collision_free_worlds']} of {s['worlds']} worlds collision-free",
            highlight=False,
        )
    failed = [r for r in rows if r.get("error")]
    for r in failed:
        console.print(f"[red]failed[/] {r['perception']} world {r['world']}: {r['error']}")
    console.print(f"wrote {out}/ (drives.csv, summary.md, comparison.png)", highlight=False)


def live(
    program: Annotated[
        str, typer.Option("--program", help="seed, horswill, lorigo, or an evolved run directory.")
    ] = "seed",
    camera: Annotated[
        int | None, typer.Option("--camera", help="OpenCV camera index (e.g. 0).")
    ] = None,
    frames: Annotated[
        Path | None, typer.Option("--frames", help="Folder of images played as a camera.")
    ] = None,
    fps: Annotated[
        float, typer.Option(help="Playback rate of --frames (0 = as fast as possible).")
    ] = 30.0,
    loop: Annotated[bool, typer.Option("--loop", help="Replay --frames from the start.")] = False,
    resize: Annotated[
        bool, typer.Option("--resize", help="Resize --frames images of another size.")
    ] = False,
    max_frames: Annotated[int | None, typer.Option(help="Stop after N frames.")] = None,
    display: Annotated[
        bool | None,
        typer.Option(
            "--display/--no-display", help="Show the estimates (default: if a display exists)."
        ),
    ] = None,
    controller: ControllerOpt = None,
    udp: Annotated[
        str | None,
        typer.Option(
            "--udp",
            help="Also send 'DRIVE seq v omega' / 'STOP seq' lines as UDP datagrams to "
            "HOST:PORT (PORT alone: 127.0.0.1).",
        ),
    ] = None,
    serial: Annotated[
        Path | None,
        typer.Option("--serial", help="Also write the command lines to this device or path."),
    ] = None,
    watchdog: Annotated[
        float,
        typer.Option(help="Send STOP when no frame came for this many seconds (0: never)."),
    ] = 0.5,
    preset: PresetOpt = "quick",
    config_file: ConfigFileOpt = None,
    overrides: SetOpt = None,
) -> None:
    """Print speed/turn commands as JSON lines, one per frame; optionally stream them to motors."""
    from evorob.cli.common import err_console
    from evorob.errors import ConfigError
    from evorob.vision.drive.live import (
        CameraFrames,
        CommandStream,
        FolderFrames,
        LineSink,
        UdpSink,
        parse_udp,
        run_live,
    )
    from evorob.vision.drive.navigate import Navigator
    from evorob.vision.drive.perception import load_perception

    if (camera is None) == (frames is None):
        raise ConfigError("give exactly one of --camera N or --frames DIR")
    check_count(camera, "--camera", low=0)
    if frames is not None and not frames.is_dir():
        raise ConfigError(f"--frames {frames}: no such folder")
    check_number(fps, "--fps", strict=False)
    check_count(max_frames, "--max-frames")
    check_number(watchdog, "--watchdog", strict=False, unit=" seconds")
    if udp is not None:
        parse_udp(udp)
    _check_serial(serial)
    config = _config(preset, config_file, overrides, None, controller)
    perception = load_perception(program)
    _check_mount(perception, config)
    if getattr(perception, "needs_ground", False):
        raise ConfigError("--program truth needs a simulator's ground truth; it cannot run live")
    cam = config.robot.camera
    size = (cam.width, cam.height)
    source = (
        CameraFrames(camera, size)
        if camera is not None
        else FolderFrames(frames, size, fps=fps, loop=loop, resize=resize)
    )
    if config.controller == "ours":
        from evorob.vision.drive.freespace import FreeSpaceNavigator

        navigator = FreeSpaceNavigator(cam, config.ours)
    else:
        navigator = Navigator(cam, config.navigation)
    sinks = []
    if udp is not None:
        sinks.append(UdpSink(*parse_udp(udp)))
    if serial is not None:
        sinks.append(LineSink(serial))
    stream = CommandStream(sinks, watchdog).start() if sinks else None

    def emit(line: str) -> None:
        sys.stdout.write(line + "\n")
        sys.stdout.flush()

    try:
        stats = run_live(
            source,
            perception,
            navigator,
            emit,
            max_frames=max_frames,
            display=display,
            stream=stream,
        )
    except KeyboardInterrupt:
        return
    finally:
        if stream is not None:
            stream.close()
    err_console.print(
        f"{stats.frames} frames in {stats.seconds:.2f} s: {stats.fps:.1f} frames/s "
        f"(perception {stats.perception_ms:.2f} ms, navigation {stats.navigation_ms:.2f} ms a frame)",
        highlight=False,
    )
