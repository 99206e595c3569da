"""The data-collection run: the driving camera's frames as a labelled folder."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from evorob.errors import ConfigError
from evorob.vision.data.dataset import load_dataset
from evorob.vision.drive.collect import collect_frames, evenly_spaced, write_collection
from evorob.vision.drive.loop import DriveConfig
from evorob.vision.drive.perception import load_perception
from evorob.vision.drive.world import make_world
from evorob.vision.world.render import HallwayRenderer
from evorob.vision.world.truth import column_truth

# Three simulated seconds a world (30 control periods) on the fast base.
CONFIG = DriveConfig.from_preset("smoke").replace({"minutes": 0.05})


@given(st.integers(0, 500), st.integers(1, 60))
def test_evenly_spaced_indices_are_increasing_in_range_and_as_many_as_asked(n, k):
    idx = evenly_spaced(n, k)
    assert len(idx) == min(n, k)
    assert np.all(np.diff(idx) > 0)
    if n:
        assert idx.min() >= 0 and idx.max() < n


def test_evenly_spaced_takes_the_middle_of_each_stretch():
    assert evenly_spaced(100, 4).tolist() == [12, 37, 62, 87]


# Without walkers, so that a kept frame's pose alone renders it again.
STILL = CONFIG.replace({"world": {"movers": [0, 0]}})


@pytest.mark.parametrize("perception", ["truth", "horswill"])
def test_each_label_row_is_the_truth_of_the_pose_its_frame_was_taken_from(perception):
    # Whatever the robot drives by, the labels are the exact truth of each kept frame.
    got = collect_frames([200], STILL, per_world=4, perception=lambda: load_perception(perception))
    assert got.perception == perception
    assert len(got.images) == len(got.labels) == len(got.frames) == 4
    assert got.drives[0]["frames"] == 30
    # Evenly spaced in time over the drive's 30 periods of 0.1 s.
    assert [f["t"] for f in got.frames] == pytest.approx([0.3, 1.1, 1.8, 2.6])
    world = make_world(200, STILL.world, STILL.robot.camera)
    assert not world.movers
    with HallwayRenderer(
        world.hallway,
        active_lights=STILL.world.active_lights,
        shadow_lights=STILL.world.shadow_lights,
    ) as renderer:
        for rows, f in zip(got.labels, got.frames, strict=True):
            again = column_truth(renderer.ground_mask(f["x"], f["y"], f["yaw"]))
            np.testing.assert_array_equal(rows, again)
    # The robot moved between the kept frames: they are not one view repeated.
    xy = np.array([(f["x"], f["y"]) for f in got.frames])
    assert np.all(np.hypot(*np.diff(xy, axis=0).T) > 0.05)


def test_the_folder_loads_as_a_training_set_with_its_metadata(tmp_path):
    out = write_collection(tmp_path / "frames", [200, 201], CONFIG, per_world=3)
    data = load_dataset(out)
    assert len(data) == 6
    assert data.images.shape[1:] == (CONFIG.robot.camera.height, CONFIG.robot.camera.width)
    # Every column is labelled, so the six fitness-case columns give six cases an image.
    assert len(data.fitness_cases()) == 36
    meta = json.loads((out / "collect.json").read_text())
    assert meta["perception"] == "truth"
    assert [d["world"] for d in meta["drives"]] == [200, 201]
    assert [m["image"] for m in meta["images"]] == [f"img_{i:03d}.png" for i in range(6)]
    assert meta["camera"]["pitch_deg"] == CONFIG.robot.camera.pitch_deg
    assert DriveConfig.load(out / "collect.toml") == CONFIG.replace({"truth": "render"})
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temporary left


def test_a_non_empty_folder_is_refused_and_kept(tmp_path):
    (tmp_path / "keep.txt").write_text("mine")
    with pytest.raises(ConfigError, match="not empty"):
        write_collection(tmp_path, [200], CONFIG, per_world=1)
    assert (tmp_path / "keep.txt").read_text() == "mine"


def test_no_frames_or_no_worlds_is_a_clear_error():
    with pytest.raises(ConfigError, match="per_world"):
        collect_frames([200], CONFIG, per_world=0)
    with pytest.raises(ConfigError, match="worlds"):
        collect_frames([], CONFIG, per_world=1)
