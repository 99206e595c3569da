"""Driving worlds (occupancy, footprints) and the differential-drive base."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from evorob.errors import ConfigError
from evorob.vision.drive.robot import (
    RobotConfig,
    advance,
    camera_pose,
    collides,
    contact,
    footprint_points,
    wheel_speeds,
)
from evorob.vision.drive.world import (
    WorldConfig,
    add_box,
    dead_ends,
    fixed_blocked,
    make_world,
    part_footprint,
    reachable,
    start_dead_ends,
    straight_world,
)
from evorob.vision.world.furnish import Part

ROBOT = RobotConfig()


@pytest.fixture(scope="module")
def hall():
    return straight_world(ROBOT.camera, length=6.0, width=2.2)


def test_driving_camera_is_pitched_as_in_the_paper():
    # Section 2.3: "tilted further down, to 39.5 degrees from horizontal".
    assert ROBOT.camera.pitch_deg == 39.5
    assert (ROBOT.camera.width, ROBOT.camera.height, ROBOT.camera.hfov_deg) == (320, 240, 83.0)


def test_box_footprint_is_its_rotated_rectangle():
    part = Part("box", (1.0, 2.0, 0.3), (0.4, 0.1, 0.3), math.pi / 2, "m", "obstacle")
    poly, z0, z1 = part_footprint(part)
    assert (z0, z1) == pytest.approx((0.0, 0.6))
    lo, hi = poly.min(axis=0), poly.max(axis=0)
    np.testing.assert_allclose(lo, [0.9, 1.6], atol=1e-12)
    np.testing.assert_allclose(hi, [1.1, 2.4], atol=1e-12)


def test_lying_capsule_footprint_spans_its_length():
    part = Part("capsule", (0.0, 0.0, 0.05), (0.05, 0.3), 0.0, "m", "obstacle", tilt=math.pi / 2)
    poly, z0, z1 = part_footprint(part)
    assert z0 == pytest.approx(0.0, abs=1e-9) and z1 == pytest.approx(0.1)
    assert poly[:, 1].max() - poly[:, 1].min() == pytest.approx(0.7, abs=1e-9)
    assert poly[:, 0].max() - poly[:, 0].min() == pytest.approx(0.1, abs=1e-3)


def test_occupancy_blocks_walls_not_the_corridor(hall):
    occ = hall.occupancy
    route = hall.hallway.plan.route
    on_route = route.poses(np.linspace(0.5, route.length - 0.5, 20))[:, :2]
    assert not occ.hits(on_route).any()
    # 1.1 m to either side of the centre line is the wall (corridor 2.2 m wide).
    walls = np.array([[2.0, 1.15], [2.0, -1.15], [-1.7, 0.0]])
    assert occ.hits(walls).all()
    assert occ.hits(np.array([[1e4, 0.0]])).all()  # outside the map


def test_added_box_blocks_its_footprint_and_is_rendered(hall):
    world = add_box(hall, 2.0, 0.3, size=(0.2, 0.15, 0.25))
    occ = world.occupancy
    assert occ.hits(np.array([[2.0, 0.3], [1.82, 0.17], [2.18, 0.43]])).all()
    assert not occ.hits(np.array([[1.75, 0.3], [2.0, 0.5], [2.25, 0.3]])).any()
    assert any(n.startswith("obstacle") for n in world.hallway.geom_names[-1:])
    assert len(world.hallway.geom_names) == len(hall.hallway.geom_names) + 1


def test_obstacles_of_generated_worlds_are_in_the_occupancy():
    world = make_world(3, WorldConfig(), ROBOT.camera)
    standing = [o for o in world.hallway.furnished.obstacles if o.kind != "clutter"]
    assert standing
    centres = np.array([[o.x, o.y] for o in standing if o.kind in ("box", "bin")])
    if len(centres):
        assert world.occupancy.hits(centres).all()
    again = make_world(3, WorldConfig(), ROBOT.camera)
    assert np.array_equal(world.occupancy.blocked, again.occupancy.blocked)
    assert again.hallway.xml == world.hallway.xml


def test_generated_worlds_start_free():
    # World 0's first hallway puts a chair on the start pose; it is drawn again.
    body = footprint_points(ROBOT)
    for seed in (0, 1):
        world = make_world(seed, WorldConfig(), ROBOT.camera)
        assert not collides(np.array(world.start), body, world.occupancy)
    with pytest.raises(ConfigError, match="start was blocked"):
        make_world(0, WorldConfig(start_clear=1.2, max_draws=1), ROBOT.camera)


def test_wheel_speeds_respect_speed_and_acceleration_limits():
    left, right = wheel_speeds(10.0, 0.0, (0.0, 0.0), 0.1, ROBOT)
    assert left == right == pytest.approx(ROBOT.max_wheel_accel * 0.1)
    left, right = wheel_speeds(10.0, 1.0, (0.6, 0.6), 1.0, ROBOT)
    assert max(abs(left), abs(right)) == pytest.approx(ROBOT.max_wheel_speed)
    assert right > left  # the turn survives the saturation


def test_advance_drives_straight_and_along_arcs(hall):
    body = footprint_points(ROBOT)
    pose = np.array([0.0, 0.0, 0.0])
    wheels = (0.3, 0.3)
    new, _, dist, touch = advance(pose, wheels, (0.3, 0.0), 1.0, 50, ROBOT, body, hall.occupancy)
    assert touch is None
    np.testing.assert_allclose(new, [0.3, 0.0, 0.0], atol=1e-12)
    assert dist == pytest.approx(0.3)
    # A steady turn: a quarter circle of radius v / omega.
    v, w = 0.2, 0.5
    wl, wr = v - w * ROBOT.wheel_base / 2, v + w * ROBOT.wheel_base / 2
    new, _, dist, _ = advance(pose, (wl, wr), (v, w), math.pi, 40, ROBOT, body, hall.occupancy)
    np.testing.assert_allclose(new, [0.4, 0.4, math.pi / 2], atol=1e-9)
    assert dist == pytest.approx(v * math.pi)


def test_advance_stops_at_contact_and_reports_the_side(hall):
    body = footprint_points(ROBOT)
    # Facing the left wall (y = 1.1) from 0.6 m away: the front reaches it after 0.225 m.
    pose = np.array([2.0, 0.5, math.pi / 2])
    new, wheels, _, touch = advance(
        pose, (0.3, 0.3), (0.3, 0.0), 2.0, 200, ROBOT, body, hall.occupancy
    )
    assert touch is not None and wheels == (0.0, 0.0)
    assert touch[0] > 0.3  # touched at the front
    front = new[1] + ROBOT.length / 2
    assert 1.1 - 0.05 < front <= 1.1 + 1e-9
    assert not collides(new, body, hall.occupancy)
    assert len(contact(new + np.array([0.0, 0.05, 0.0]), body, hall.occupancy))


def test_camera_sits_ahead_of_the_axle():
    x, y, yaw = camera_pose(np.array([1.0, 2.0, math.pi / 2]), ROBOT)
    assert (x, y, yaw) == pytest.approx((1.0, 2.0 + ROBOT.camera_forward, math.pi / 2))


def test_bad_robot_config_names_the_key():
    with pytest.raises(ConfigError, match=r"robot\.width"):
        RobotConfig(width=0.0)


def test_dead_ends_are_pockets_with_one_mouth_not_passages(hall):
    # A long box down the middle of a 2.2 m hallway leaves a 1.0 m channel on each
    # side: the 0.75 m square passes (0.84 m with margin) but cannot turn round (1.24 m).
    config = WorldConfig()
    radii = (config.reach_radius, config.turn_radius, config.dead_end_depth)
    split = add_box(hall, 3.0, 0.0, size=(1.0, 0.1, 0.3))
    assert dead_ends(split, *radii) == []
    # Closing the left channel's far end makes it a dead end (one mouth); the right
    # channel stays a passage.
    closed = add_box(split, 4.0, 0.6, size=(0.1, 0.5, 0.3))
    found = dead_ends(closed, *radii)
    assert len(found) == 1
    pts, reach = found[0]
    assert (pts[:, 1] > 0.1).all() and (pts[:, 0] < 4.0).all()
    assert reach > 1.0
    near = start_dead_ends(closed, config)
    assert len(near) == 1 and np.array_equal(near[0][0], pts)
    assert start_dead_ends(closed, replace(config, dead_end_start_m=0.5)) == []
    # The walls alone make none.
    assert dead_ends(closed, *radii, fixed_blocked(closed)) == []


def test_generated_worlds_have_no_dead_end_by_their_walls_or_at_the_start():
    # World 4's first hallway has a 1.2 m alcove beside the start (the robot could
    # drive in and not turn round): that hallway is drawn again.
    config = WorldConfig()
    radii = (config.reach_radius, config.turn_radius, config.dead_end_depth)
    world = make_world(4, config, ROBOT.camera)
    assert reachable(world, config.reach_radius).all()
    assert dead_ends(world, *radii, fixed_blocked(world)) == []
    assert start_dead_ends(world, config) == []
    # Kept (no redraw, no check at the start), the first hallway's alcove is found.
    old = make_world(4, replace(config, dead_end_draws=False, dead_end_start_m=0.0), ROBOT.camera)
    (pts, reach), *_ = dead_ends(old, *radii, fixed_blocked(old))
    assert reach > 1.0 and np.hypot(*(pts.mean(axis=0) - old.start[:2])) < 3.0


def test_bad_dead_end_config_names_the_key():
    with pytest.raises(ConfigError, match=r"world\.turn_radius"):
        WorldConfig(turn_radius=0.3)
    with pytest.raises(ConfigError, match=r"world\.dead_end_depth"):
        WorldConfig(dead_end_depth=0.0)
