"""A data-collection run: the driving camera's own frames as a labelled folder.

Martin trained on "75 images ... taken during a 7.5 m data collection run"
of his robot through the hallway it then drove (section 2.3): the training
images came from the driving camera, at its mount, seeing what the robot
sees while it drives. :func:`collect_frames` does the same in simulation:
the robot drives each world through the configured controller (``ours`` by
default) and base, with ground truth or another perception (an evolved
program: the frames of the states that program drives into), and every
control period's camera
image (the driving sensor model) is kept with its exact labels from the
segmentation rendering (all columns; ``-1`` where the column is ground to
the top). From each drive, ``per_world`` frames evenly spaced in time are
kept, so the set sees what the robot sees in the proportions it sees it
(long clear views, people walking in, turns in place).

:func:`write_collection` writes them as a labelled folder (DESIGN.md format:
``img_NNN.png``, ``labels.csv``) that ``data.folders`` trains on, with
``collect.toml`` (the drive config) and ``collect.json`` (per image: world,
drive seed, time and camera pose; the distribution of the targets). The
folder is written under a temporary name and renamed when complete.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from evorob.errors import ConfigError
from evorob.io import atomic_write_text
from evorob.vision.data.dataset import even_columns
from evorob.vision.drive.loop import DriveConfig, Frame, drive
from evorob.vision.drive.perception import GroundTruth, Perception
from evorob.vision.drive.robot import camera_pose
from evorob.vision.drive.world import make_world
from evorob.vision.world.scenes import (
    check_new_folder,
    target_distribution,
    write_labelled_folder,
)
from evorob.vision.world.truth import column_truth

__all__ = ["Collected", "collect_frames", "evenly_spaced", "write_collection"]


class _Recording:
    """A perception that also keeps each frame's exact labels across the whole width.

    The loop hands it every frame's ground mask first (``needs_ground``); it
    keeps the labels and passes the mask on to ground truth, or passes the
    image to the perception that drives.
    """

    needs_ground = True

    def __init__(self, perception: Perception) -> None:
        self.perception = perception
        self.name = str(getattr(perception, "name", type(perception).__name__))
        self.labels: list[np.ndarray] = []

    def see_ground(self, ground: np.ndarray) -> None:
        self.labels.append(column_truth(ground).astype(np.int16))
        if getattr(self.perception, "needs_ground", False):
            self.perception.see_ground(ground)  # type: ignore[attr-defined]

    def __call__(self, image: np.ndarray, columns: np.ndarray) -> np.ndarray:
        return self.perception(image, columns)


@dataclass(frozen=True)
class Collected:
    """Frames kept from data-collection drives.

    Attributes:
        images: ``n`` ``(H, W)`` uint8 camera images.
        labels: ``(n, W)`` int16 exact labels (``-1``: ground to the top).
        frames: per image: ``world``, ``seed``, ``t`` (s), camera ``x``, ``y``, ``yaw``.
        drives: per drive: ``world``, ``seed``, ``frames`` (periods driven),
            ``distance_m``, ``collisions``, ``reached``.
        perception: the name of the perception the robot drove by.
    """

    images: list[np.ndarray]
    labels: np.ndarray
    frames: list[dict]
    drives: list[dict]
    perception: str = "truth"


def evenly_spaced(n: int, k: int) -> np.ndarray:
    """``min(k, n)`` indices into ``n`` items, evenly spaced: the middle of ``k`` equal stretches."""
    k = min(int(k), int(n))
    return (
        np.floor((np.arange(k) + 0.5) * n / k).astype(np.int64) if k > 0 else np.zeros(0, np.int64)
    )


def collect_frames(
    world_seeds: Sequence[int],
    config: DriveConfig,
    per_world: int,
    seed: int = 0,
    progress: Callable[[int, int], None] | None = None,
    perception: Callable[[], Perception] = GroundTruth,
) -> Collected:
    """Drive each world and keep ``per_world`` of its frames with their exact labels.

    Args:
        world_seeds: the worlds (keep them apart from the worlds a program is judged on).
        config: the drive (controller, base, minutes); the truth is rendered.
        per_world: frames kept per drive, evenly spaced in time (fewer if the
            drive had fewer periods).
        seed: the drive seed of every world (start pose, sensor noise, walkers).
        progress: called as ``progress(done, total)`` after each world.
        perception: makes the perception the robot drives by, fresh for each
            world (default ground truth; an evolved program collects the
            frames of the states that program drives into, still labelled
            exactly).

    Returns:
        The kept frames, world by world, in time order.

    Raises:
        ConfigError: ``per_world`` below 1 or no worlds.
    """
    if per_world < 1:
        raise ConfigError(f"per_world: need at least 1 frame per world, got {per_world}")
    if not world_seeds:
        raise ConfigError("worlds: need at least one world")
    config = config.replace({"truth": "render"})
    images: list[np.ndarray] = []
    labels: list[np.ndarray] = []
    frames: list[dict] = []
    drives: list[dict] = []
    for done, ws in enumerate(world_seeds, 1):
        world = make_world(int(ws), config.world, config.robot.camera)
        rng = np.random.default_rng(np.random.SeedSequence([int(ws), int(seed)]))
        rec = _Recording(perception())
        seen: list[Frame] = []
        result = drive(world, rec, config, rng, frame_hook=seen.append)
        # The pose of period k is the one its frame was taken from.
        for i in evenly_spaced(len(seen), per_world):
            frame = seen[int(i)]
            cx, cy, cyaw = camera_pose(result.poses[int(i)], config.robot)
            images.append(frame.image)
            labels.append(rec.labels[int(i)])
            frames.append(
                {"world": int(ws), "seed": int(seed), "t": round(frame.t, 2),
                 "x": float(cx), "y": float(cy), "yaw": float(cyaw)}
            )  # fmt: skip
        m = result.metrics
        drives.append(
            {"world": int(ws), "seed": int(seed), "frames": len(seen),
             "distance_m": round(m.distance_m, 3), "collisions": m.collisions,
             "reached": m.reached}
        )  # fmt: skip
        if progress is not None:
            progress(done, len(world_seeds))
    return Collected(images, np.array(labels, dtype=np.int16), frames, drives, rec.name)


def write_collection(
    out: str | Path,
    world_seeds: Sequence[int],
    config: DriveConfig,
    per_world: int,
    seed: int = 0,
    progress: Callable[[int, int], None] | None = None,
    overwrite: bool = False,
    perception: Callable[[], Perception] = GroundTruth,
) -> Path:
    """Collect frames (:func:`collect_frames`) into the labelled folder ``out``.

    Returns:
        The folder.

    Raises:
        ConfigError: ``out`` exists and is not an empty folder (and not
            ``overwrite``), or the arguments are impossible.
    """
    out = Path(out)
    check_new_folder(out, overwrite)
    config = config.replace({"truth": "render"})  # as driven, for collect.toml
    got = collect_frames(world_seeds, config, per_world, seed, progress, perception)
    camera = config.robot.camera

    def extra(tmp: Path, names: list[str]) -> None:
        config.save(tmp / "collect.toml")
        meta = {
            "worlds": [int(w) for w in world_seeds],
            "seed": int(seed),
            "per_world": int(per_world),
            "perception": got.perception,
            "controller": config.controller,
            "base": config.base,
            "minutes": config.minutes,
            "camera": {"pitch_deg": camera.pitch_deg, "height_m": camera.height_m,
                       "width": camera.width, "height": camera.height},
            "images": [{"image": n, **f} for n, f in zip(names, got.frames, strict=True)],
            "drives": got.drives,
            "targets": {
                "all_columns": target_distribution(got.labels, camera.height),
                "fitness_columns": target_distribution(
                    got.labels, camera.height, even_columns(camera.width)
                ),
            },
        }  # fmt: skip
        atomic_write_text(tmp / "collect.json", json.dumps(meta, indent=1) + "\n")

    return write_labelled_folder(out, got.images, got.labels, camera.width, extra)
