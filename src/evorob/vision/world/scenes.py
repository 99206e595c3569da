"""Rendered training sets: a camera run through generated hallways.

Martin collected "75 images ... each 320 by 240 pixels, during a 7.5 m data
collection run. ... The run was through a hallway and included two turns"
(section 2.3), then assigned ground truth by hand. :func:`write_scenes` does
the same in a MuJoCo hallway, with exact ground truth from the segmentation
rendering: ``n_images`` poses at equal steps along the route (at the middle of
each of ``n_images`` equal stretches, so 75 images over 7.5 m are 10 cm apart),
with a small heading jitter (the robot's wobble).

By default a set is *randomised* (:class:`Randomisation`, issue 12): its
images are split over several hallways, each with its own floor (carpet,
tile, glossy linoleum, patterned vinyl), walls, skirting, signs and lamp
colour; every frame draws its camera pitch and height, stands 0 to 2
obstacles close in front of the camera (so that a real share of columns has
no ground at the bottom, the paper's hard case), bends the image with lens
distortion and passes it through a camera drawn from
:class:`~evorob.vision.world.sensor.SensorRanges`. The lens warp is applied to the
segmentation mask as well, so the labels stay exact. ``randomise = False``
renders the plain hallway of the paper, as before. docs/vision.md
("Rendered scenes") gives the ranges and the rule they were chosen by.

A dataset folder holds ``img_NNN.png`` (8-bit greyscale), ``labels.csv``
(DESIGN.md format), ``scenes.toml`` (the config), ``scenes.json`` (seed,
poses and per-frame draws, obstacles, the distribution of the targets, the
render time) and ``hallway/`` (``hallway1/``, ... for further hallways: the
MJCF model and its textures, to open in MuJoCo's viewer). The folder is
written under a temporary name and renamed when complete, so an interrupted
run leaves nothing half-written.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np

from evorob.errors import ConfigError
from evorob.evolve.config import Config, preset
from evorob.io import atomic_write_bytes, atomic_write_text
from evorob.vision.data.dataset import even_columns
from evorob.vision.data.labels import LabelTable, write_labels
from evorob.vision.world.camera import Camera, LensDistortion
from evorob.vision.world.hallway import Hallway, HallwayConfig, make_hallway
from evorob.vision.world.render import HallwayRenderer
from evorob.vision.world.sensor import SensorModel, SensorRanges
from evorob.vision.world.textures import FLOOR_KINDS, png_bytes
from evorob.vision.world.truth import column_truth

__all__ = [
    "Randomisation",
    "RenderedRun",
    "SceneConfig",
    "check_new_folder",
    "format_distribution",
    "place_near_obstacles",
    "render_frames",
    "render_run",
    "target_distribution",
    "write_labelled_folder",
    "write_scenes",
]


@dataclass(frozen=True)
class Randomisation:
    """Domain randomisation of a rendered set (see the module docstring).

    Attributes:
        hallways: hallways the set's images are split over (each its own
            layout and look; at most one per image).
        pitch_deg: range of the camera pitch per frame, degrees down.
        height_jitter_m: the camera height varies by up to this, metres, per frame.
        roaming: roaming obstacles per hallway (people, chairs, boxes, bins in turn).
        near: probabilities of 0, 1 and 2 obstacles placed close in front of
            the camera in a frame.
        near_gap_m: range of the gap between the camera and a near
            obstacle's footprint, metres (drawn with a bias to small gaps;
            at least 6 cm, past the renderer's 5 cm near clipping plane).
        near_bearing_deg: near obstacles stand within this bearing of the heading.
        distortion: share of frames with lens distortion.
        distortion_k: range of the distortion strength (:class:`LensDistortion`).
        sensor: per-frame camera electronics.
    """

    hallways: int = 4
    pitch_deg: tuple[float, float] = (25.0, 45.0)
    height_jitter_m: float = 0.1
    roaming: int = 5
    near: tuple[float, float, float] = (0.35, 0.45, 0.2)
    near_gap_m: tuple[float, float] = (0.08, 0.8)
    near_bearing_deg: float = 35.0
    distortion: float = 0.7
    distortion_k: tuple[float, float] = (0.0, 0.25)
    sensor: SensorRanges = field(default_factory=SensorRanges)

    def __post_init__(self) -> None:
        if self.hallways < 1:
            raise ConfigError(f"randomisation.hallways: need at least 1, got {self.hallways}")
        lo, hi = self.pitch_deg
        if not -89.0 <= lo <= hi <= 89.0:
            raise ConfigError(
                f"randomisation.pitch_deg: need -89 <= low <= high <= 89, got {(lo, hi)}"
            )
        if self.height_jitter_m < 0:
            raise ConfigError(
                f"randomisation.height_jitter_m: must be >= 0, got {self.height_jitter_m}"
            )
        if self.roaming < 0:
            raise ConfigError(f"randomisation.roaming: must be >= 0, got {self.roaming}")
        if min(self.near) < 0 or not math.isclose(sum(self.near), 1.0, abs_tol=1e-6):
            raise ConfigError(
                f"randomisation.near: three probabilities summing to 1, got {self.near}"
            )
        if (self.near[2] > 0 and self.roaming < 2) or (self.near[1] > 0 and self.roaming < 1):
            raise ConfigError(
                f"randomisation.near: {self.near} asks for more near obstacles than "
                f"roaming = {self.roaming}"
            )
        if not 0.06 <= self.near_gap_m[0] <= self.near_gap_m[1]:
            # Nearer than the 5 cm clipping plane the render would see through it.
            raise ConfigError(
                f"randomisation.near_gap_m: need 0.06 <= low <= high, got {self.near_gap_m}"
            )
        if not 0.0 <= self.distortion <= 1.0:
            raise ConfigError(f"randomisation.distortion: a share in [0, 1], got {self.distortion}")
        if not 0.0 <= self.distortion_k[0] <= self.distortion_k[1] <= 1.0:
            raise ConfigError(
                f"randomisation.distortion_k: need 0 <= low <= high <= 1, got {self.distortion_k}"
            )


@dataclass(frozen=True)
class SceneConfig(Config):
    """How a rendered dataset is made.

    Attributes:
        n_images: images along the run (paper: 75).
        hallway: how the hallway is drawn (paper: a 7.5 m run with two turns).
        camera: the camera (paper: 320 x 240, 83 degrees, pitched 31 degrees down).
        sensor: greyscale, gain and noise (of the plain renders).
        shadow_size: shadow map side in texels.
        shadow_lights: lamps casting shadows per frame.
        active_lights: lamps switched on per frame.
        yaw_jitter_deg: standard deviation of the heading wobble, degrees.
        randomise: domain randomisation (``randomisation``); False for the
            plain renders (one hallway, carpet, grey walls, the fixed camera,
            obstacles off the route).
        randomisation: what a randomised set varies.
    """

    n_images: int = 75
    hallway: HallwayConfig = field(default_factory=HallwayConfig)
    camera: Camera = field(default_factory=Camera)
    sensor: SensorModel = field(default_factory=SensorModel)
    shadow_size: int = 1024
    shadow_lights: int = 1
    active_lights: int = 6
    yaw_jitter_deg: float = 2.0
    randomise: bool = True
    randomisation: Randomisation = field(default_factory=Randomisation)

    def __post_init__(self) -> None:
        if self.n_images < 1:
            raise ConfigError(f"n_images: need at least 1, got {self.n_images}")
        if self.shadow_size < 16:
            raise ConfigError(f"shadow_size: need at least 16 texels, got {self.shadow_size}")

    @preset
    def paper(cls) -> SceneConfig:
        """Section 2.3: 75 images over a 7.5 m run with two turns (randomised)."""
        return cls()

    @preset
    def quick(cls) -> SceneConfig:
        return cls()

    @preset
    def plain(cls) -> SceneConfig:
        """The paper's run without domain randomisation."""
        return cls(randomise=False)

    @preset
    def smoke(cls) -> SceneConfig:
        """A few small frames, for tests."""
        return cls(
            n_images=4,
            camera=Camera(width=80, height=60),
            shadow_size=256,
            randomisation=Randomisation(hallways=2),
        )


def render_run(
    config: SceneConfig,
    seed: int,
    progress: Callable[[int, int], None] | None = None,
) -> tuple[Hallway, list[np.ndarray], np.ndarray, np.ndarray]:
    """Render a run through a freshly drawn hallway (several when randomised).

    Args:
        config: how to draw and render.
        seed: the dataset seed (hallways, poses and sensor noise depend only on it and ``config``).
        progress: called as ``progress(done, total)`` after each image.

    Returns:
        ``(hallway, images, labels, poses)``: the (first) hallway, ``n`` ``(H, W)``
        uint8 images, ``(n, W)`` int16 labels and ``(n, 3)`` poses ``(x, y, yaw)``.

    Raises:
        ConfigError: the hallway config is impossible (named).
    """
    run = render_frames(config, seed, progress)
    return run.hallways[0], run.images, run.labels, run.poses


@dataclass(frozen=True)
class RenderedRun:
    """A rendered set and how each frame was taken.

    Attributes:
        hallways: the hallways (one unless randomised).
        images: ``n`` ``(H, W)`` uint8 images.
        labels: ``(n, W)`` int16 exact labels.
        poses: ``(n, 3)`` camera poses ``(x, y, yaw)``, metres and radians.
        frames: per image: hallway index, pitch, height, lens ``k``, near obstacles.
        seconds: wall time of the rendering, seconds.
    """

    hallways: list[Hallway]
    images: list[np.ndarray]
    labels: np.ndarray
    poses: np.ndarray
    frames: list[dict]
    seconds: float


def _hallway(config: SceneConfig, layout_ss, style_ss, floor: str | None) -> Hallway:
    try:
        return make_hallway(
            np.random.default_rng(layout_ss),
            config.hallway,
            config.camera,
            shadow_size=config.shadow_size,
            style_rng=None if style_ss is None else np.random.default_rng(style_ss),
            roaming=config.randomisation.roaming if style_ss is not None else 0,
            floor=floor,
        )
    except ValueError as exc:
        raise ConfigError(f"hallway: {exc}") from exc


def render_frames(
    config: SceneConfig,
    seed: int,
    progress: Callable[[int, int], None] | None = None,
) -> RenderedRun:
    """Render a set, plain or randomised (see :func:`render_run`).

    Raises:
        ConfigError: the hallway config is impossible (named).
    """
    t0 = time.perf_counter()
    hall_ss, pose_ss, sensor_ss, style_ss = np.random.SeedSequence(seed).spawn(4)
    rand = config.randomisation
    n_halls = min(rand.hallways, config.n_images) if config.randomise else 1
    # Hallway 0 has the plain set's layout; the others get layouts of their own.
    layouts = [hall_ss, *hall_ss.spawn(n_halls - 1)]
    styles = style_ss.spawn(n_halls) if config.randomise else [None]
    # Floors in a shuffled round of the kinds, so that a set of four hallways has each.
    floors = list(np.random.default_rng(style_ss).permutation(FLOOR_KINDS))
    counts = [config.n_images // n_halls + (h < config.n_images % n_halls) for h in range(n_halls)]
    pose_rng = np.random.default_rng(pose_ss)
    sensor_rng = np.random.default_rng(sensor_ss)
    hallways, images, labels, poses, frames = [], [], [], [], []
    done = 0
    for h in range(n_halls):
        floor = str(floors[h % len(floors)]) if config.randomise else None
        hallway = _hallway(config, layouts[h], styles[h], floor)
        hallways.append(hallway)
        route = hallway.plan.route
        n = counts[h]
        s = (np.arange(n) + 0.5) * route.length / n
        hall_poses = route.poses(s)
        hall_poses[:, 2] += np.radians(config.yaw_jitter_deg) * pose_rng.standard_normal(n)
        dist = hallway.plan.wall_distance()
        renderer = HallwayRenderer(
            hallway, active_lights=config.active_lights, shadow_lights=config.shadow_lights
        )
        try:
            for x, y, yaw in hall_poses:
                if config.randomise:
                    image, rows, frame = _randomised_frame(
                        renderer, config, (x, y, yaw), pose_rng, sensor_rng, dist
                    )
                else:
                    image = config.sensor(renderer.render(x, y, yaw), sensor_rng)
                    rows = column_truth(renderer.ground_mask(x, y, yaw))
                    frame = {}
                images.append(image)
                labels.append(rows)
                frames.append({"hallway": h, **frame})
                done += 1
                if progress is not None:
                    progress(done, config.n_images)
        finally:
            renderer.close()
        poses.append(hall_poses)
    return RenderedRun(
        hallways,
        images,
        np.array(labels, dtype=np.int16),
        np.concatenate(poses),
        frames,
        time.perf_counter() - t0,
    )


def _randomised_frame(
    renderer: HallwayRenderer,
    config: SceneConfig,
    pose: tuple[float, float, float],
    pose_rng: np.random.Generator,
    sensor_rng: np.random.Generator,
    wall_distance: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, dict]:
    """One randomised frame: camera jitter, near obstacles, render, lens, sensor."""
    rand = config.randomisation
    x, y, yaw = pose
    cam = config.camera
    pitch = float(pose_rng.uniform(*rand.pitch_deg))
    height = cam.height_m + float(pose_rng.uniform(-1.0, 1.0)) * rand.height_jitter_m
    renderer.set_camera(replace(cam, pitch_deg=pitch, height_m=max(height, 0.05)))
    near = place_near_obstacles(renderer, pose, pose_rng, rand, wall_distance=wall_distance)
    lens = LensDistortion(0.0)
    if sensor_rng.random() < rand.distortion:
        lens = LensDistortion(float(sensor_rng.uniform(*rand.distortion_k)))
    sensor = rand.sensor.draw(sensor_rng)
    rgb = lens.apply(renderer.render(x, y, yaw))
    # The same warp on the segmentation keeps the labels exact.
    mask = lens.apply(renderer.ground_mask(x, y, yaw), nearest=True)
    image = sensor(rgb, sensor_rng)
    frame = {
        "pitch_deg": pitch,
        "height_m": height,
        "lens_k": lens.k,
        "near": near,
        "jpeg_quality": sensor.jpeg_quality,
    }
    return image, column_truth(mask), frame


def place_near_obstacles(
    renderer: HallwayRenderer,
    pose: tuple[float, float, float],
    rng: np.random.Generator,
    rand: Randomisation,
    attempts: int = 12,
    wall_distance: np.ndarray | None = None,
) -> list[dict]:
    """Stand 0, 1 or 2 roaming obstacles close in front of the camera; park the rest.

    A near obstacle's footprint starts ``near_gap_m`` ahead of the camera
    (a gap near 0 hides the ground at the bottom of the image: the paper's
    hard case), within ``near_bearing_deg`` of the heading, clear of the
    walls, of the hallway's obstacles and of the other near one.

    Args:
        renderer: the hallway's renderer (its roaming obstacles are moved).
        pose: camera pose ``(x, y, yaw)``, metres and radians.
        rng: random source of the count and the placements.
        rand: the randomisation settings.
        attempts: placements tried per obstacle before it stays parked.
        wall_distance: the floor plan's :meth:`~evorob.vision.world.layout.FloorPlan.wall_distance`
            (computed when None; pass it to save the work per frame).

    Returns:
        Per placed obstacle ``{"index", "kind", "x", "y", "gap_m"}`` (index
        into the hallway's roaming obstacles, centre in metres, gap).
    """
    hallway = renderer.hallway
    roaming = hallway.furnished.roaming
    renderer.park_roaming()
    # Normalised here: the config accepts sums within 1e-6 of 1, numpy only 1e-8.
    near = np.asarray(rand.near, dtype=np.float64)
    count = int(rng.choice(3, p=near / near.sum()))
    if not roaming or count == 0:
        return []
    plan = hallway.plan
    dist = plan.wall_distance() if wall_distance is None else wall_distance
    x, y, yaw = pose
    chosen = rng.choice(len(roaming), size=min(count, len(roaming)), replace=False)
    taken = [(o.x, o.y, o.radius) for o in hallway.furnished.obstacles if o.kind != "clutter"]
    out = []
    for k in chosen:
        obst = roaming[int(k)]
        for _ in range(attempts):
            lo, hi = rand.near_gap_m
            # Squared uniform: seven gaps in ten fall in the nearer half of the range.
            gap = lo + (hi - lo) * float(rng.random()) ** 2
            bearing = yaw + math.radians(rand.near_bearing_deg) * float(rng.uniform(-1, 1))
            turn = float(rng.uniform(0, 2 * math.pi))
            r = gap + obst.radius
            ox, oy = x + r * math.cos(bearing), y + r * math.sin(bearing)
            iy, ix = plan.to_cell(np.array([ox, oy]))[0]
            if not (0 <= iy < dist.shape[0] and 0 <= ix < dist.shape[1]):
                continue
            if dist[iy, ix] < obst.radius + 0.02:
                continue
            if any(math.hypot(ox - tx, oy - ty) < tr + obst.radius + 0.05 for tx, ty, tr in taken):
                continue
            renderer.place_roaming(int(k), ox, oy, turn)
            taken.append((ox, oy, obst.radius))
            out.append({"index": int(k), "kind": obst.kind, "x": ox, "y": oy, "gap_m": gap})
            break
    return out


def target_distribution(labels: np.ndarray, height: int, columns: np.ndarray | None = None) -> dict:
    """What a labelled set teaches: where its targets lie.

    Args:
        labels: ``(n, W)`` label rows (``-1``: ground to the top).
        height: image height in pixels.
        columns: only these columns (the fitness-case columns); all when None.

    Returns:
        ``{"targets", "bottom_fifth", "bottom_row", "ground_to_top", "histogram"}``:
        the number of targets, the shares with the target in the bottom fifth
        of the image (the paper's hard case: little or no ground below the
        obstacle), in the bottom row (no ground at all) and at ``-1``, and
        the shares per fifth of the image from the top (``-1`` counted in the
        top fifth, as a fitness case's target row 0).
    """
    labels = np.asarray(labels)
    if columns is not None:
        labels = labels[:, np.asarray(columns)]
    values = labels.reshape(-1)
    values = values[values >= -1]
    rows = np.where(values < 0, 0, values)
    fifth = np.minimum(rows * 5 // height, 4)
    total = max(len(values), 1)
    return {
        "targets": int(len(values)),
        "bottom_fifth": float(np.mean(rows >= height - height // 5)) if len(values) else 0.0,
        "bottom_row": float(np.mean(rows == height - 1)) if len(values) else 0.0,
        "ground_to_top": float(np.mean(values == -1)) if len(values) else 0.0,
        "histogram": [float(np.sum(fifth == i)) / total for i in range(5)],
    }


def format_distribution(dist: dict, height: int, title: str) -> str:
    """A few lines for the terminal: the shares and a small histogram."""
    lines = [
        f"{title}: {dist['targets']} targets, {100 * dist['bottom_fifth']:.1f}% in the bottom "
        f"fifth, {100 * dist['bottom_row']:.1f}% in the bottom row (no ground), "
        f"{100 * dist['ground_to_top']:.1f}% at -1 (ground to the top)"
    ]
    for i, share in enumerate(dist["histogram"]):
        lo, hi = i * height // 5, (i + 1) * height // 5 - 1
        lines.append(f"  rows {lo:3d}-{hi:3d} {100 * share:5.1f}% {'#' * round(40 * share)}")
    return "\n".join(lines)


def write_scenes(
    out: str | Path,
    config: SceneConfig,
    seed: int,
    progress: Callable[[int, int], None] | None = None,
    overwrite: bool = False,
) -> Path:
    """Render a dataset into folder ``out`` (images, ``labels.csv``, metadata).

    Args:
        out: the dataset folder; must not exist or be empty unless ``overwrite``.
        config: how to draw and render.
        seed: the dataset seed.
        progress: called as ``progress(done, total)`` after each image.
        overwrite: replace an existing non-empty folder.

    Returns:
        The folder.

    Raises:
        ConfigError: ``out`` exists and is not an empty folder (and not
            ``overwrite``), or the config is impossible.
    """
    out = Path(out)
    check_new_folder(out, overwrite)
    run = render_frames(config, seed, progress)

    def extra(tmp: Path, names: list[str]) -> None:
        config.save(tmp / "scenes.toml")
        height = config.camera.height
        meta = {
            "seed": seed,
            "images": names,
            "poses": [
                {"x": float(x), "y": float(y), "yaw": float(t), **frame}
                for (x, y, t), frame in zip(run.poses, run.frames, strict=True)
            ],
            "route_length_m": run.hallways[0].plan.route.length,
            "camera": asdict(config.camera),
            "randomised": config.randomise,
            "render_ms_per_image": 1000.0 * run.seconds / len(names),
            "targets": {
                "all_columns": target_distribution(run.labels, height),
                "fitness_columns": target_distribution(
                    run.labels, height, even_columns(config.camera.width)
                ),
            },
            "hallways": [
                {
                    "folder": _hallway_folder(h),
                    "floor": hallway.furnished.floor,
                    "obstacles": [
                        {"kind": o.kind, "x": o.x, "y": o.y, "radius": o.radius, "height": o.height}
                        for o in hallway.furnished.obstacles
                    ],
                    "roaming": [o.kind for o in hallway.furnished.roaming],
                }
                for h, hallway in enumerate(run.hallways)
            ],
            "obstacles": [
                {"kind": o.kind, "x": o.x, "y": o.y, "radius": o.radius, "height": o.height}
                for o in run.hallways[0].furnished.obstacles
            ],
        }
        atomic_write_text(tmp / "scenes.json", json.dumps(meta, indent=1) + "\n")
        for h, hallway in enumerate(run.hallways):
            folder = tmp / _hallway_folder(h)
            atomic_write_text(folder / "hallway.xml", hallway.xml)
            for name, data in hallway.assets.items():
                atomic_write_bytes(folder / name, data)

    return write_labelled_folder(out, run.images, run.labels, config.camera.width, extra)


def check_new_folder(out: Path, overwrite: bool = False) -> None:
    """Refuse an output folder that exists and is not empty, unless ``overwrite``.

    Raises:
        ConfigError: ``out`` is a file, or a non-empty folder (and not ``overwrite``).
    """
    if out.exists():
        if not out.is_dir():
            raise ConfigError(f"--out {out}: exists and is not a folder")
        if any(out.iterdir()) and not overwrite:
            raise ConfigError(f"--out {out}: folder is not empty (use --overwrite to replace it)")


def write_labelled_folder(
    out: Path,
    images: Sequence[np.ndarray],
    labels: np.ndarray,
    width: int,
    extra: Callable[[Path, list[str]], None],
) -> Path:
    """Write a labelled folder whole or not at all (DESIGN.md format).

    The images go to ``img_NNN.png`` and their labels to ``labels.csv`` in a
    temporary folder beside ``out``; ``extra(tmp, names)`` adds the rest
    (config, metadata); then the folder replaces ``out``. On any error the
    temporary folder is removed and ``out`` is left as it was.

    Args:
        out: the folder (checked beforehand with :func:`check_new_folder`).
        images: ``(H, W)`` uint8 images.
        labels: ``(n, W)`` label rows, one per image.
        width: the image width (columns of ``labels.csv``).
        extra: writes the other files into the temporary folder, given the image names.

    Returns:
        ``out``.
    """
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".tmp", dir=out.parent))
    try:
        table = LabelTable(width)
        names = []
        for i, (image, rows) in enumerate(zip(images, labels, strict=True)):
            name = f"img_{i:03d}.png"
            atomic_write_bytes(tmp / name, png_bytes(image))
            table.set(name, rows)
            names.append(name)
        write_labels(tmp / "labels.csv", table)
        extra(tmp, names)
        if out.exists():
            shutil.rmtree(out)
        os.replace(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return out


def _hallway_folder(h: int) -> str:
    return "hallway" if h == 0 else f"hallway{h}"


def route_turn_degrees(poses: np.ndarray) -> float:
    """Total heading change along a run, degrees (unwrapped; a check on the turns)."""
    return math.degrees(float(np.sum(np.abs(np.diff(np.unwrap(poses[:, 2]))))))
