"""The dynamic base (MuJoCo contacts) and the driving worlds (reachable, walkers)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from evorob.vision.drive.dynamic import DynamicBase, DynamicConfig
from evorob.vision.drive.loop import DriveConfig, drive
from evorob.vision.drive.perception import GroundTruth
from evorob.vision.drive.rays import RayTruth
from evorob.vision.drive.robot import RobotConfig
from evorob.vision.drive.world import (
    WorldConfig,
    add_box,
    make_world,
    reachable,
    straight_world,
)
from evorob.vision.world.render import HallwayRenderer
from evorob.vision.world.truth import column_truth

ROBOT = RobotConfig()


@pytest.fixture(scope="module")
def hall():
    # 4 m of run and 3 m past it: the end wall stands about 7 m ahead.
    return straight_world(ROBOT.camera, length=4.0, width=2.2)


def test_dynamic_base_drives_at_the_commanded_speed(hall):
    base = DynamicBase(hall, ROBOT, DynamicConfig(), 0.8)
    xs = []
    for _ in range(20):
        pose, _moved, touch = base.advance((0.3, 0.0), 0.1)
        assert touch is None
        xs.append(pose[0])
    # The last second at the commanded 0.3 m/s; no drift sideways.
    assert xs[-1] - xs[9] == pytest.approx(0.3, abs=0.01)
    assert 0.5 < xs[-1] < 0.65
    assert abs(pose[1]) < 0.01 and abs(pose[2]) < 0.01
    # Turning in place on the spot.
    for _ in range(20):
        pose, _, _ = base.advance((0.0, 0.5), 0.1)
    assert pose[2] > 0.6 and np.hypot(pose[0] - xs[-1], pose[1]) < 0.05


def test_driving_into_a_wall_is_a_contact_and_stops_progress(hall):
    """Full speed at the end wall: MuJoCo contacts, and the robot gets no farther."""
    base = DynamicBase(hall, ROBOT, DynamicConfig(), 0.8)
    wall_x = max(float(p.pos[0] + p.size[0]) for p in hall.hallway.furnished.parts
                 if p.role == "wall" and p.pos[0] > 4.0)  # fmt: skip
    touches, xs = [], []
    for _ in range(300):
        pose, _moved, touch = base.advance((0.5, 0.0), 0.1)
        xs.append(pose[0])
        if touch is not None:
            touches.append(touch)
    assert touches, "pressing into the wall must register contacts"
    assert len(base.contacts()) > 0  # still pressing: MuJoCo contacts right now
    # Contacts at the robot's front, and the front no farther than the wall's face.
    assert np.mean([t[0] for t in touches]) > ROBOT.length / 2 - 0.05
    first = next(i for i, x in enumerate(xs) if x > xs[-1] - 0.005)
    assert xs[-1] - xs[first] < 0.01  # no progress once against the wall
    assert xs[-1] + ROBOT.length / 2 < wall_x + 0.02


def test_dynamic_drive_counts_the_wall_collision(hall):
    config = DriveConfig.from_preset("smoke").replace(
        {"controller": "martin", "base": "dynamic", "minutes": 30 / 60, "start_jitter": 0.0,
         "navigation": {"speed_mps": 0.3}}
    )  # fmt: skip
    # A perception that never sees anything drives into a board across the corridor.
    blocked = add_box(hall, 2.0, 0.0, size=(0.05, 1.1, 0.4))
    blind = type(
        "Blind", (), {"name": "blind", "__call__": lambda s, im, c: np.full(len(c), -1.0)}
    )()
    result = drive(blocked, blind, config, np.random.default_rng(0))
    m = result.metrics
    assert m.collisions >= 1 and m.touched.get("box", 0) >= 1
    assert m.base == "dynamic" and m.recovering_s > 0 and not m.reached
    # The front never got past the board's near face.
    assert result.poses[:, 0].max() + ROBOT.length / 2 < 2.0 - 0.05 + 0.02


def test_ray_truth_equals_the_segmentation_rendering(hall):
    rays = RayTruth(hall)
    cols = np.linspace(5, 315, 12).astype(int)
    with HallwayRenderer(hall.hallway, shadow_lights=0) as r:
        for x, yaw in ((0.0, 0.0), (2.0, 0.3), (3.5, -0.5)):
            truth = column_truth(r.ground_mask(x, 0.1, yaw))[cols]
            np.testing.assert_allclose(rays.rows(x, 0.1, yaw, cols), truth, atol=1)


def test_generated_worlds_are_reachable_end_to_end_and_some_people_walk():
    config = WorldConfig()
    walkers = 0
    for seed in range(4):
        world = make_world(seed, config, ROBOT.camera)
        assert reachable(world, config.reach_radius).all()
        walkers += len(world.movers)
        route = world.hallway.plan.route
        for m in world.movers:
            x0, y0, _ = m.place(0.0, route)
            _x1, _y1, parts = m.place(1.0, route)
            assert math.hypot(x0 - m.centre[0], y0 - m.centre[1]) < 1e-6
            assert parts.shape == m.home.shape
    assert walkers >= 1


def test_walkers_keep_out_of_the_robots_way():
    config = DriveConfig.from_preset("smoke").replace({"minutes": 20 / 60})
    world = next(
        w for w in (make_world(s, config.world, ROBOT.camera) for s in range(1, 6)) if w.movers
    )
    m = drive(world, GroundTruth(), config, np.random.default_rng(0)).metrics
    assert m.touched.get("person", 0) == 0


def test_blind_spots_count_an_overhang_not_a_box_on_the_floor(hall):
    from evorob.vision.data.dataset import even_columns
    from evorob.vision.drive.blindspots import blind_spots

    cols = even_columns(ROBOT.camera.width, 12)
    on_floor = add_box(hall, 2.0, 0.0, size=(0.2, 0.3, 0.2))
    seat = add_box(hall, 2.0, 0.0, size=(0.2, 0.3, 0.03), lift=0.42)
    assert blind_spots(on_floor, ROBOT.camera, cols, spacing=0.5)["missed"] == 0
    r = blind_spots(seat, ROBOT.camera, cols, spacing=0.5)
    assert r["missed"] > 0 and set(r["missed_by_kind"]) == {"box"}


def test_the_dynamic_base_is_the_default_and_smoke_keeps_the_fast_one():
    # The robot is the rigid body; the kinematic base stays as the named
    # fast option (the smoke preset, for tests).
    assert DriveConfig().base == "dynamic"
    assert DriveConfig.from_preset("quick").base == "dynamic"
    assert DriveConfig.from_preset("paper").base == "dynamic"
    assert DriveConfig.from_preset("smoke").base == "kinematic"
