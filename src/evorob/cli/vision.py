"""``evorob vision``: rendered datasets, evolution, evaluation, labelling, driving.

Thin commands: parse, build the config, call :mod:`evorob.vision`.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from evorob.cli.common import (
    ClusterOpt,
    ConfigFileOpt,
    LocalClusterOpt,
    OutOpt,
    PresetOpt,
    SeedOpt,
    SetOpt,
    WorkersOpt,
    build_config,
    check_count,
    check_out_file,
    check_run_options,
    check_seed,
    console,
    discard_unstarted_run,
)
from evorob.cli.vision_drive import collect, compare, drive, live
from evorob.cli.vision_label import label
from evorob.errors import ConfigError

__all__ = ["app"]

app = typer.Typer(
    help="Martin: evolved visual obstacle detection.", no_args_is_help=True, add_completion=False
)
app.command("label")(label)
app.command("drive")(drive)
app.command("compare")(compare)
app.command("collect")(collect)
app.command("live")(live)

DataOpt = Annotated[
    Path | None, typer.Option("--data", "-d", help="Labelled image folder (with labels.csv).")
]
GreyOpt = Annotated[
    bool, typer.Option("--greyscale", help="Convert colour images to greyscale (else an error).")
]
ResizeOpt = Annotated[
    str | None,
    typer.Option(
        "--resize",
        help="Centre-crop images to the aspect W:H, then resize them and their labels to WxH "
        "(e.g. 320x240).",
    ),
]
ColumnsOpt = Annotated[int, typer.Option("--columns", help="Fitness-case columns per image.")]


def _size(text: str | None) -> tuple[int, int] | None:
    if text is None:
        return None
    w, sep, h = text.lower().partition("x")
    try:
        size = (int(w), int(h))
    except ValueError:
        size = (0, 0)
    if not sep or min(size) < 2:
        raise ConfigError(f"--resize: expected WxH such as 320x240, got {text!r}")
    return size


def _progress():
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeRemainingColumn

    return Progress(
        "[progress.description]{task.description}",
        BarColumn(),
        MofNCompleteColumn(),
        TimeRemainingColumn(),
        console=console,
        transient=True,
    )


@app.command()
def scenes(
    out: Annotated[Path, typer.Option("--out", "-o", help="Dataset folder to create.")],
    n: Annotated[int, typer.Option("--n", help="Images along the run (paper: 75).")] = 75,
    seed: SeedOpt = 0,
    preset: PresetOpt = "paper",
    config: ConfigFileOpt = None,
    set_: SetOpt = None,
    randomise: Annotated[
        bool | None,
        typer.Option(
            "--randomise/--no-randomise",
            help="Domain randomisation (default: the config's, on); --no-randomise "
            "renders the plain hallway of the paper.",
        ),
    ] = None,
    overwrite: Annotated[bool, typer.Option(help="Replace a non-empty --out folder.")] = False,
) -> None:
    """Render a hallway run: images, labels.csv (exact ground truth) and metadata.

    The default is the paper's training set, randomised: 75 images, 320 x 240,
    83 degree field of view, over 7.5 m runs with two turns through four
    hallways, with obstacles close in front of the camera. It prints where the
    targets lie (what the set teaches) and the render time.
    """
    from evorob.vision.world.scenes import SceneConfig, format_distribution, write_scenes

    check_count(n, "--n")
    check_run_options(seed=seed, dirs={"--out": out})
    overrides = [*(set_ or []), f"n_images={n}"]
    if randomise is not None:
        overrides.append(f"randomise={'true' if randomise else 'false'}")
    cfg = build_config(SceneConfig, preset, config, overrides)
    with _progress() as bar:
        task = bar.add_task("rendering", total=cfg.n_images)
        folder = write_scenes(
            out,
            cfg,
            seed,
            progress=lambda i, total: bar.update(task, completed=i),
            overwrite=overwrite,
        )
    meta = json.loads((folder / "scenes.json").read_text(encoding="utf-8"))
    kind = "randomised" if cfg.randomise else "plain"
    console.print(
        f"{cfg.n_images} {kind} images with labels -> {folder} "
        f"({meta['render_ms_per_image']:.0f} ms an image)"
    )
    targets = meta["targets"]
    h = cfg.camera.height
    console.print(format_distribution(targets["fitness_columns"], h, "fitness-case columns"))
    console.print(format_distribution(targets["all_columns"], h, "all columns"))


TrainDataOpt = Annotated[
    list[str] | None,
    typer.Option(
        "--data",
        "-d",
        help="Labelled training folder, DIR or DIR:N for N training cases (repeatable); "
        "'scenes' or 'scenes:N' adds the rendered hallway beside the folders.",
    ),
]

#: How the run's programs are named in reports.
PROGRAM_NAMES = {"best": "best-of-run", "last": "last-gen", "validated": "validated"}


def _data_specs(specs: list[str]) -> tuple[list[str], list[int], int | None]:
    """``--data`` values -> folders, their case counts (-1: all) and the scene cases."""
    folders: list[str] = []
    counts: list[int] = []
    scenes: int | None = None
    for spec in specs:
        head, sep, tail = spec.rpartition(":")
        count = -1
        if sep and tail.lstrip("-").isdigit():
            spec, count = head, int(tail)
            if count < 1:
                raise ConfigError(f"--data {spec}:{tail}: the case count must be at least 1")
        if spec == "scenes":
            scenes = count
            continue
        folders.append(spec)
        counts.append(count)
    return folders, counts, scenes


@app.command()
def evolve(
    preset: PresetOpt = "quick",
    data: TrainDataOpt = None,
    validate: Annotated[
        list[Path] | None,
        typer.Option(
            "--validate", help="Labelled folder that picks the reported program (repeatable)."
        ),
    ] = None,
    config: ConfigFileOpt = None,
    set_: SetOpt = None,
    seed: SeedOpt = 0,
    columns: Annotated[int | None, typer.Option(help="Fitness-case columns per image.")] = None,
    train_columns: Annotated[
        int | None,
        typer.Option(
            "--train-columns",
            help="Fitness-case columns per training image (default: --columns; test and "
            "validation images keep --columns).",
        ),
    ] = None,
    test_fraction: Annotated[
        float | None, typer.Option(help="With --data: share of images held out for testing.")
    ] = None,
    greyscale: GreyOpt = False,
    resize: ResizeOpt = None,
    workers: WorkersOpt = 1,
    cluster: ClusterOpt = None,
    local_cluster: LocalClusterOpt = None,
    out: OutOpt = Path("runs"),
    wall_time: Annotated[
        float | None, typer.Option(help="Stop after this many seconds (resume continues).")
    ] = None,
    progress: Annotated[bool, typer.Option(help="Show a progress bar.")] = True,
) -> None:
    """Evolve an obstacle detector (Table 2), seeded with Figure 1's individual.

    Trains on rendered hallways by default, or on labelled folders (--data,
    repeatable, DIR:N for N cases of that folder), each split at random into
    training and test images; --data scenes[:N] keeps the renders beside them.
    Reports the last generation's best (the paper's figure) and the best of
    the run; with --validate, also the program that does best on those images.
    """
    from evorob.evolve.runner import run_experiment
    from evorob.vision.config import VisionConfig
    from evorob.vision.experiment import VisionExperiment

    extra = list(set_ or [])
    if data:
        folders, counts, scenes = _data_specs(data)
        extra.append(f"data.folders={json.dumps(folders)}")
        extra.append(f"data.folder_cases={json.dumps(counts)}")
        if scenes is not None:
            extra.append(f"data.scene_cases={scenes}")
    if validate:
        extra.append(f"data.validate={json.dumps([str(v) for v in validate])}")
    if columns is not None:
        extra.append(f"data.columns={columns}")
    if train_columns is not None:
        check_count(train_columns, "--train-columns", low=1)
        extra.append(f"data.train_columns={train_columns}")
    if test_fraction is not None:
        extra.append(f"data.test_fraction={test_fraction}")
    if greyscale:
        extra.append("data.greyscale=true")
    size = _size(resize)
    if size is not None:
        extra.append(f"data.resize=[{size[0]}, {size[1]}]")
    cfg = build_config(VisionConfig, preset, config, extra)
    check_run_options(
        seed=seed,
        workers=workers,
        wall_time=wall_time,
        local_cluster=local_cluster,
        cluster=cluster,
        dirs={"--out": out / "vision"},
    )
    with discard_unstarted_run(out / "vision", seed):
        run, _ = run_experiment(
            VisionExperiment(),
            cfg,
            seed,
            root=out,
            workers=workers,
            cluster=cluster,
            local_cluster=local_cluster,
            progress=progress,
            wall_time=wall_time,
            preset=preset,
        )
    report = run.read_json("program.json")
    for source in report["data"]["sources"]:
        for note in source.get("conversions", []):
            console.print(f"{source.get('folder')}: {note}", highlight=False)
    console.print(f"best program: {report['nodes']} nodes, {report['simplified_nodes']} simplified")
    for facts in report["programs"].values():
        where = f"generation {facts['generation']}" if "generation" in facts else facts.get("from")
        console.print(f"  {facts['name']}: {where}, {facts['nodes']} nodes", highlight=False)
    for part, rows in report["scores"].items():
        cells = "   ".join(
            f"{PROGRAM_NAMES.get(name, name)} {r['mean_error']:.2f} px / {r['hits']} hits"
            for name, r in rows.items()
        )
        console.print(f"{part} ({rows['best']['cases']} cases): {cells}", highlight=False)
    console.print(f"run directory: {run.path}")


def _print_notes(dataset) -> None:
    for note in dataset.conversions:
        console.print(f"{dataset.root}: {note}", highlight=False)


@app.command()
def evaluate(
    estimators: Annotated[
        list[str],
        typer.Argument(
            help="Estimators: run directories (best-of-run, last-gen, validated), program "
            "files, or horswill / horswill-polly / lorigo / seed / seed-tuned / constant[:ROW] "
            "/ truth."
        ),
    ],
    data: Annotated[Path, typer.Option("--data", "-d", help="Labelled image folder.")],
    columns: ColumnsOpt = 6,
    greyscale: GreyOpt = False,
    resize: ResizeOpt = None,
    tune_on: Annotated[
        Path | None,
        typer.Option(
            "--tune-on", help="Tune the tunable estimators (baselines, constant) on this folder."
        ),
    ] = None,
    figure: Annotated[
        Path | None,
        typer.Option("--figure", help="Overlay figure to write (PNG; one per estimator)."),
    ] = None,
    json_out: Annotated[
        Path | None, typer.Option("--json", help="Write the scores as JSON.")
    ] = None,
    per_image: Annotated[bool, typer.Option(help="Print one line per image.")] = True,
    chunk: Annotated[
        int, typer.Option("--chunk", help="Images whose statistics are held at once.")
    ] = 16,
) -> None:
    """Mean error (with a 95% CI over images), hits and per-image scores of estimators.

    Several estimators are scored in one pass: each image's operator planes
    are computed once and images are streamed in chunks. --resize WxH keeps
    the aspect ratio (centre crop to W:H, then resize) and says what it did.
    """
    from dataclasses import asdict

    from evorob.io import atomic_write_text
    from evorob.vision.data.dataset import even_columns, load_dataset
    from evorob.vision.data.evaluate import (
        evaluate_many,
        format_scores,
        format_table,
        load_estimators,
        tune_estimator,
        warn_size,
    )
    from evorob.vision.data.metrics import image_bootstrap, score
    from evorob.vision.experiment import scores_dict
    from evorob.vision.figures import plot_overlay
    from evorob.vision.perception.features import precompute

    check_count(columns, "--columns")
    check_count(chunk, "--chunk")
    check_run_options(files={"--figure": figure, "--json": json_out})
    ests, origin = [], {}
    for spec in dict.fromkeys(estimators):
        for est in load_estimators(spec):
            if est.name in origin:
                raise ConfigError(f"{spec}: estimator {est.name} is named twice")
            origin[est.name] = spec
            ests.append(est)
    size = _size(resize)
    if tune_on is not None:
        if not any(e.tunable for e in ests):
            raise ConfigError(
                "--tune-on: only the baselines (not seed) and constant have parameters to tune"
            )
        train = load_dataset(tune_on, greyscale=greyscale, resize=size)
        _print_notes(train)
        train_feats = precompute(train, even_columns(train.width, columns))
        for k, est in enumerate(ests):
            tuned, train_scores = tune_estimator(est, train, train_feats)
            if train_scores is not None:
                ests[k] = tuned
                console.print(
                    f"tuned on {tune_on}: {tuned.describe()} (train "
                    f"{train_scores.mean_error:.2f} px, {train_scores.n_hits} hits)",
                    highlight=False,
                )
    dataset = load_dataset(data, greyscale=greyscale, resize=size)
    _print_notes(dataset)
    if columns > dataset.width:
        raise ConfigError(f"--columns: {columns} columns in images {dataset.width} wide")
    for est in ests:
        text = warn_size(est, dataset)
        if text:
            console.print(f"warning: {text}", highlight=False)
    with _progress() as bar:
        task = bar.add_task("image operators", total=len(dataset))
        cases, estimates = evaluate_many(
            ests,
            dataset,
            even_columns(dataset.width, columns),
            chunk=chunk,
            progress=lambda i, n: bar.update(task, completed=i),
        )
    scores = {e.name: score(estimates[e.name], cases.target, cases.image) for e in ests}
    cis = {name: image_bootstrap(s) for name, s in scores.items()}
    if len(ests) == 1:
        (name, s), ci = next(iter(scores.items())), next(iter(cis.values()))
        console.print(format_table(name, dataset, s, per_image), highlight=False, soft_wrap=True)
        console.print(
            f"  95% CI over images (bootstrap): mean error [{ci['mean_error'][0]:.2f}, "
            f"{ci['mean_error'][1]:.2f}] px",
            highlight=False,
        )
    else:
        console.print(
            f"{len(ests)} estimators on {dataset.root} ({len(dataset)} images, {len(cases)} cases)",
            highlight=False,
        )
        console.print(format_scores([(n, s, cis[n]) for n, s in scores.items()]), highlight=False)
        if per_image:
            names = list(scores)
            per = {n: s.per_image() for n, s in scores.items()}
            console.print(
                "  mean error per image: " + ", ".join(f"[{k}] {n}" for k, n in enumerate(names)),
                highlight=False,
            )
            images = per[names[0]][0]
            for row, i in enumerate(images):
                cells = " ".join(f"{per[n][1][row]:6.2f}" for n in names)
                console.print(f"  {dataset.names[i]:<28} {cells}", highlight=False)
    stem = f"eval-{dataset.root.resolve().name}"
    for est in ests:
        name, s = est.name, scores[est.name]
        spec_dir = Path(origin[name])
        label = name.rpartition("/")[2]
        if figure is not None:
            path = (
                figure
                if len(ests) == 1
                else figure.with_name(
                    f"{figure.stem}-{name.replace('/', '-')}{figure.suffix or '.png'}"
                )
            )
        elif spec_dir.is_dir():
            suffix = "" if label == "best-of-run" else f"-{label}"
            path = spec_dir / "figures" / f"{stem}{suffix}.png"
        elif len(ests) == 1:
            path = Path(f"vision-{name}-{stem}.png")
        else:
            continue
        plot_overlay(
            path,
            dataset,
            cases,
            estimates[name],
            title=f"{name} on {dataset.root.name}: {s.mean_error:.2f} px, {s.n_hits} hits",
        )
        console.print(f"overlay figure ({name}): {path}", highlight=False)
    if json_out is not None:
        payload = {
            "data": str(dataset.root),
            "images": len(dataset),
            "columns": columns,
            "conversions": list(dataset.conversions),
            "estimators": [
                {
                    "estimator": e.name,
                    **scores_dict(scores[e.name]),
                    "mean_error_ci95": list(cis[e.name]["mean_error"]),
                    "hit_rate_ci95": list(cis[e.name]["hit_rate"]),
                    "parameters": e.describe(),
                    "baseline": asdict(e.baseline) if e.baseline else None,
                }
                for e in ests
            ],
        }
        atomic_write_text(json_out, json.dumps(payload, indent=1) + "\n")


@app.command()
def cv(
    data: Annotated[Path, typer.Option("--data", "-d", help="Labelled image folder to fold.")],
    folds: Annotated[int, typer.Option("--folds", "-k", help="Number of folds (by image).")] = 5,
    preset: PresetOpt = "quick",
    config: ConfigFileOpt = None,
    set_: SetOpt = None,
    runs: Annotated[int, typer.Option("--runs", help="GP runs per fold (0: baselines only).")] = 1,
    seed: Annotated[int, typer.Option("--seed", help="First run seed.")] = 0,
    fold_seed: Annotated[int, typer.Option("--fold-seed", help="Seed of the folds.")] = 0,
    scene_cases: Annotated[
        int,
        typer.Option("--scene-cases", help="Rendered training cases beside the folds (-1: all)."),
    ] = 0,
    columns: Annotated[
        int | None, typer.Option(help="Fitness-case columns per held-out image (scoring).")
    ] = None,
    train_columns: Annotated[
        int | None,
        typer.Option(
            "--train-columns",
            help="Fitness-case columns per training image (default: --columns); needs labels there.",
        ),
    ] = None,
    inner_validate: Annotated[
        float | None,
        typer.Option(
            "--inner-validate",
            help="Share of each fold's training images held out of training to pick the "
            "'validated' program (never the held-out fold).",
        ),
    ] = None,
    greyscale: GreyOpt = False,
    resize: ResizeOpt = None,
    workers: WorkersOpt = 1,
    out: Annotated[
        Path | None, typer.Option("--out", "-o", help="Folder for the runs and summaries.")
    ] = None,
    results: Annotated[
        Path | None,
        typer.Option(
            "--results", help="Also write the small summary files here (docs/results/...)."
        ),
    ] = None,
    progress: Annotated[bool, typer.Option(help="Show each run's progress bar.")] = False,
) -> None:
    """K-fold cross-validation by image: GP runs and baselines tuned on K-1 folds, scored on the last.

    Writes cv_folds.csv (per fold and estimator: mean capped error, 95% bootstrap
    CI over images, hits), cv_pooled.csv (all held-out images together),
    cv_paired.csv (each program minus each baseline, paired bootstrap) and cv.json.
    Running the same command again reuses its finished runs.
    """
    import datetime

    from evorob.vision.config import VisionConfig
    from evorob.vision.data.cv import cross_validate, format_pooled, write_summaries

    check_count(folds, "--folds", low=2)
    check_count(runs, "--runs", low=0)
    check_seed(seed)
    check_seed(fold_seed, "--fold-seed")
    check_run_options(workers=workers, dirs={"--out": out, "--results": results})
    extra = list(set_ or [])
    extra.append(f"data.scene_cases={scene_cases}")
    if columns is not None:
        extra.append(f"data.columns={columns}")
    if train_columns is not None:
        check_count(train_columns, "--train-columns", low=1)
        extra.append(f"data.train_columns={train_columns}")
    if inner_validate is not None:
        if not 0.0 <= inner_validate < 1.0:
            raise ConfigError(f"--inner-validate: a share in [0, 1), got {inner_validate}")
        extra.append(f"data.validate_fraction={inner_validate}")
    if greyscale:
        extra.append("data.greyscale=true")
    size = _size(resize)
    if size is not None:
        extra.append(f"data.resize=[{size[0]}, {size[1]}]")
    cfg = build_config(VisionConfig, preset, config, extra)
    if out is None:
        stamp = datetime.datetime.now(datetime.UTC).strftime("%Y%m%dT%H%M%SZ")
        out = Path("runs") / "vision-cv" / f"{stamp}-{data.resolve().name}-k{folds}"
    report = cross_validate(
        data,
        folds,
        cfg,
        out,
        runs=runs,
        first_seed=seed,
        fold_seed=fold_seed,
        workers=workers,
        progress=progress,
        log=lambda line: console.print(line, highlight=False, soft_wrap=True),
    )
    for note in report["conversions"]:
        console.print(f"{data}: {note}", highlight=False)
    console.print(format_pooled(report), highlight=False, soft_wrap=True)
    console.print(f"summaries: {out}/cv_folds.csv, cv_pooled.csv, cv_paired.csv, cv.json")
    if results is not None:
        for path in write_summaries(results, report):
            console.print(f"  -> {path}")


@app.command("show-program")
def show_program(
    program: Annotated[
        str,
        typer.Argument(help="A run directory (RUN:last-gen for another of its programs) or file."),
    ],
    image: Annotated[
        Path | None,
        typer.Option("--image", help="Draw its estimate at every column of this image."),
    ] = None,
    out: Annotated[
        Path | None,
        typer.Option("--out", "-o", help="The PNG of --image (default: IMAGE-RUN.png)."),
    ] = None,
    greyscale: GreyOpt = False,
    columns: Annotated[
        int | None, typer.Option("--columns", help="With --image: this many even columns, not all.")
    ] = None,
    inline: Annotated[
        int, typer.Option("--inline", help="Subtrees up to this many characters stay on one line.")
    ] = 40,
) -> None:
    """Print a program, simplified, as an indented tree with its size; --image draws its estimates.

    The estimates are drawn in red over the image, and the labels in green
    when the image's folder has a labels.csv that lists it.
    """
    from evorob.vision.data.dataset import even_columns
    from evorob.vision.show import (
        column_estimates,
        image_labels,
        label_scores,
        load_program,
        plot_estimates,
        program_tree,
        read_image,
    )

    if image is not None:
        check_out_file(out, "--out")
    img = read_image(image, greyscale) if image is not None else None
    view = load_program(program, None if img is None else (img.shape[1], img.shape[0]))
    console.print(program_tree(view, inline))
    if view.trained_size and view.trained_size != (view.width, view.height):
        w, h = view.trained_size
        console.print(f"note: evolved on {w} x {h} images; shown for {view.width} x {view.height}")
    if img is None:
        return
    if columns is not None and not 1 <= columns <= view.width:
        raise ConfigError(f"--columns: 1 to {view.width} for this image, got {columns}")
    cols = None if columns is None else even_columns(view.width, columns)
    cols, est, same = column_estimates(view, img, cols)
    agree = "the same" if same else "DIFFERENT (showing the original's)"
    console.print(f"{len(cols)} columns: the simplified program's estimates are {agree}")
    labels = image_labels(image, view.width, view.height)
    title = f"{view.name} on {image.name}"
    if labels is not None:
        err, hits, n = label_scores(cols, est, labels)
        console.print(f"against labels.csv: {err:.2f} px mean error, {hits} hits of {n} columns")
        title += f": {err:.2f} px, {hits} of {n} hits"
    safe = view.name.replace("/", "-").replace(":", "-")
    figure = plot_estimates(out or Path(f"{image.stem}-{safe}.png"), img, cols, est, labels, title)
    console.print(f"figure: {figure}", highlight=False)
