"""Our controller (``ours``): arcs, memory, velocity limit, committed recovery; and in the loop."""

from __future__ import annotations

import math

import numpy as np
import pytest

from evorob.errors import ConfigError
from evorob.vision.drive.controllers import CONTROLLERS, make_controller
from evorob.vision.drive.freespace import (
    OURS_CASES,
    FreeSpaceConfig,
    FreeSpaceNavigator,
    arc_free_lengths,
)
from evorob.vision.drive.loop import DriveConfig, drive
from evorob.vision.drive.navigate import NavigationConfig
from evorob.vision.drive.perception import GroundTruth
from evorob.vision.drive.world import add_box, straight_world
from evorob.vision.world.camera import Camera

CAMERA = Camera(pitch_deg=39.5)
H = CAMERA.height
CONFIG = DriveConfig.from_preset("smoke").replace({"controller": "ours", "start_jitter": 0.0})


def rows_of(inside, nav: FreeSpaceNavigator) -> np.ndarray:
    """Estimates of a flat world: per column the lowest row whose floor point is ``inside``.

    ``inside(x, y)`` takes camera-frame floor points (x ahead of the camera, y left).
    """
    rows = np.full(len(nav.columns), -1.0)
    r = np.arange(H - 1, -1, -1)
    for i, c in enumerate(nav.columns):
        pts = CAMERA.floor_points(r, np.full(len(r), c))
        ok = np.isfinite(pts[:, 0])
        hit = np.zeros(len(r), bool)
        hit[ok] = inside(pts[ok, 0], pts[ok, 1])
        if hit.any():
            rows[i] = r[np.argmax(hit)]
    return rows


def test_straight_arc_is_blocked_by_a_point_ahead_and_not_by_one_beside():
    k = np.array([0.0])
    ahead = arc_free_lengths(np.array([[2.0, 0.1]]), k, 0.475, 0.75, 3.0)
    assert ahead[0] == pytest.approx(2.0 - 0.375)
    beside = arc_free_lengths(np.array([[2.0, 0.6]]), k, 0.475, 0.75, 3.0)
    assert beside[0] == pytest.approx(3.0)
    # A point beside the body leaves no room at all on an arc through it.
    assert arc_free_lengths(np.array([[0.0, 0.3]]), k, 0.475, 0.75, 3.0)[0] == 0.0


def test_left_arc_passes_a_point_on_the_right():
    pts = np.array([[1.5, -0.2]])
    free = arc_free_lengths(pts, np.array([-0.6, 0.0, 0.6]), 0.475, 0.75, 3.0)
    assert free[2] > free[1]  # the left arc swerves away from it
    assert free[0] < free[1]  # the right arc runs into it sooner


def test_empty_view_cruises_straight_at_full_speed():
    nav = FreeSpaceNavigator(CAMERA)
    d = nav.step(np.full(12, -1.0), np.zeros(3), 0.1)
    assert d.case == "cruise" and d.speed == pytest.approx(nav.config.max_speed)
    assert d.turn == pytest.approx(0.0)


def test_wall_ahead_slows_then_blocks_then_turns_one_way():
    nav = FreeSpaceNavigator(CAMERA)
    far = nav.step(rows_of(lambda x, y: x > 2.5, nav), np.zeros(3), 0.1)
    nav.reset()
    near = nav.step(rows_of(lambda x, y: x > 0.6, nav), np.zeros(3), 0.1)
    assert near.speed < far.speed  # the velocity limit falls with the obstacle's distance
    nav.reset()
    wall = rows_of(lambda x, y: x > 0.15, nav)
    cases = [nav.step(wall, np.zeros(3), 0.1) for _ in range(40)]
    assert cases[0].case == "halt" and cases[0].speed == 0.0
    turns = [d.turn for d in cases if d.case == "turn"]
    assert turns, "a blocked robot turns in place after blocked_s"
    # Committed: every turn-in-place command of the recovery has the same sign.
    assert len({math.copysign(1, t) for t in turns}) == 1


def test_turns_towards_the_free_side():
    nav = FreeSpaceNavigator(CAMERA)
    # A wall ahead that leaves the left open.
    d = nav.step(rows_of(lambda x, y: (x > 1.2) & (y < 0.3), nav), np.zeros(3), 0.1)
    assert d.turn > 0


def test_keeps_the_wider_clearance_where_there_is_room():
    # A wall on the right 0.6 m off the centre line: outside the hard band
    # (half width 0.375 + margin 0.1) but inside the wider one (0.375 + 0.3).
    wall = lambda x, y: (y < -0.6) & (x > 0.5)  # noqa: E731
    nav = FreeSpaceNavigator(CAMERA)
    d = nav.step(rows_of(wall, nav), np.zeros(3), 0.1)
    assert d.case in ("cruise", "slow") and d.turn > 0  # bends away, to the left
    narrow = FreeSpaceNavigator(CAMERA, FreeSpaceConfig(clear_m=0.0))
    d = narrow.step(rows_of(wall, narrow), np.zeros(3), 0.1)
    assert d.turn == pytest.approx(0.0)  # without the wider band it stays straight


def test_a_gap_wider_than_the_hard_band_stays_open():
    # Walls 0.5 m either side: the hard band (0.475) fits, the wider one does not.
    nav = FreeSpaceNavigator(CAMERA)
    d = nav.step(rows_of(lambda x, y: (np.abs(y) > 0.5) & (x > 0.5), nav), np.zeros(3), 0.1)
    assert d.case in ("cruise", "slow") and d.speed > 0
    assert d.turn == pytest.approx(0.0, abs=1e-9)


def test_memory_keeps_what_left_the_view_and_forgets_it_later():
    cfg = FreeSpaceConfig(memory_s=1.0)
    nav = FreeSpaceNavigator(CAMERA, cfg)
    # A box ahead on the right, seen from the start.
    box = rows_of(lambda x, y: (np.abs(x - 1.0) < 0.1) & (np.abs(y + 0.6) < 0.1), nav)
    nav.step(box, np.zeros(3), 0.1)
    assert len(nav.memory)
    # Drive 1 m on: the box is now beside the robot, out of the camera's view.
    beside = nav.step(np.full(12, -1.0), np.array([1.0, 0.0, 0.0]), 0.1)
    assert len(nav.memory)
    mem_y = nav.memory[:, 1]
    assert np.all(mem_y < 0)
    assert beside.case in OURS_CASES
    for _ in range(12):
        nav.step(np.full(12, -1.0), np.array([1.0, 0.0, 0.0]), 0.1)
    assert len(nav.memory) == 0  # remembered for memory_s only


def test_point_back_in_view_is_replaced_by_what_is_seen():
    nav = FreeSpaceNavigator(CAMERA)
    nav.step(
        rows_of(lambda x, y: (np.abs(x - 1.5) < 0.1) & (np.abs(y) < 0.1), nav), np.zeros(3), 0.1
    )
    # The object went away (a person walked off): it is in view and no longer seen.
    nav.step(np.full(12, -1.0), np.zeros(3), 0.1)
    d = nav.step(np.full(12, -1.0), np.zeros(3), 0.1)
    assert len(nav.memory) == 0 and d.case == "cruise"


def test_with_clear_frames_one_missed_reading_does_not_erase_a_point_in_view():
    nav = FreeSpaceNavigator(CAMERA, FreeSpaceConfig(clear_frames=3, filter_frames=1))
    box = rows_of(lambda x, y: (np.abs(x - 1.0) < 0.1) & (np.abs(y) < 0.1), nav)

    def ahead() -> float:
        """Free length straight ahead by the points the controller steered by."""
        return float(arc_free_lengths(nav.last_points, np.zeros(1), 0.475, 0.75, 3.0)[0])

    nav.step(box, np.zeros(3), 0.1)
    assert ahead() < 1.0
    # Two frames read floor where the box stands: it is still remembered and still blocks.
    for _ in range(2):
        nav.step(np.full(12, -1.0), np.zeros(3), 0.1)
        assert ahead() < 1.0
    # A frame that reads the box again restarts the count.
    nav.step(box, np.zeros(3), 0.1)
    for _ in range(2):
        nav.step(np.full(12, -1.0), np.zeros(3), 0.1)
    assert ahead() < 1.0
    # The third consecutive frame of floor clears it.
    d = nav.step(np.full(12, -1.0), np.zeros(3), 0.1)
    assert len(nav.memory) == 0 and ahead() == 3.0 and d.case == "cruise"
    # Without clear_frames the first missed frame erases it (filter_frames=1: no filter).
    nav = FreeSpaceNavigator(CAMERA, FreeSpaceConfig(filter_frames=1))
    nav.step(box, np.zeros(3), 0.1)
    nav.step(np.full(12, -1.0), np.zeros(3), 0.1)
    assert ahead() == 3.0


def test_with_clear_frames_a_point_behind_a_nearer_reading_is_kept():
    nav = FreeSpaceNavigator(CAMERA, FreeSpaceConfig(clear_frames=1, filter_frames=1))
    far = rows_of(lambda x, y: (np.abs(x - 1.8) < 0.1) & (np.abs(y) < 0.3), nav)
    nav.step(far, np.zeros(3), 0.1)
    n = len(nav.memory)
    # Something nearer now hides it: the floor at the far box was not seen, so it stays.
    near = rows_of(lambda x, y: (np.abs(x - 0.9) < 0.1) & (np.abs(y) < 0.6), nav)
    nav.step(near, np.zeros(3), 0.1)
    far_left = nav.memory[nav.memory[:, 0] > 1.8 + 0.3 - 0.2]
    assert n and len(far_left)


def drive_on(nav: FreeSpaceNavigator, metres: float) -> np.ndarray:
    """Step an open view while the pose moves straight ahead; the last pose."""
    for x in np.arange(0.0, metres + 1e-9, 0.05):
        nav.step(np.full(12, -1.0), np.array([x, 0.0, 0.0]), 0.1)
    return np.array([x, 0.0, 0.0])


def test_bump_backs_off_then_turns_away_from_the_touched_side():
    nav = FreeSpaceNavigator(CAMERA)
    pose = drive_on(nav, 1.0)  # the floor behind is where the body has been
    nav.bump(np.array([0.37, 0.3]))  # touched front left
    d = nav.step(np.full(12, -1.0), pose, 0.1)
    assert d.case == "backoff" and d.speed < 0
    wall = rows_of(lambda x, y: x > 0.5, nav)
    later = [nav.step(wall, pose, 0.1) for _ in range(30)]
    turns = [x.turn for x in later if x.case == "turn"]
    assert turns and all(t < 0 for t in turns)  # away from the left: to the right


def test_no_backing_off_or_turning_into_floor_never_seen():
    # At the start the robot has seen nothing behind or beside it: a bump does not
    # back it off (the wall behind may be there), and with known_free off it does.
    for known, case in ((True, "turn"), (False, "backoff")):
        nav = FreeSpaceNavigator(CAMERA, FreeSpaceConfig(known_free=known))
        nav.step(np.full(12, -1.0), np.zeros(3), 0.1)
        nav.bump(np.array([0.37, 0.0]))
        assert nav.step(np.full(12, -1.0), np.zeros(3), 0.1).case == case
    # After driving 1 m the swept circle's rear half is known (the trail) and its front
    # half was seen as floor; beside the body, a turn sweeps floor the camera saw.
    nav = FreeSpaceNavigator(CAMERA)
    assert nav._turn_known(0.25) < 0.5
    drive_on(nav, 1.5)
    assert nav._turn_known(0.25) >= 0.95 and nav._turn_known(-0.25) >= 0.95
    assert nav._rear_known()


def test_a_long_turn_settles_for_a_short_arc_only_with_creep_after_s():
    # Blocked (a wall 0.25 m ahead of the camera, in view) into a turn in place; then the view
    # opens to 0.6 m: an arc with about 0.5 m free, short of resume_m (1 m). No memory:
    # the pose stands still, so the view's edges would otherwise be remembered as a ring.
    for creep_after, creeps in ((0.0, False), (2.0, True)):
        config = FreeSpaceConfig(creep_after_s=creep_after, memory_s=0.0)
        nav = FreeSpaceNavigator(CAMERA, config)
        wall, short = rows_of(lambda x, y: x > 0.25, nav), rows_of(lambda x, y: x > 0.6, nav)
        cases = [nav.step(wall, np.zeros(3), 0.1).case for _ in range(15)]
        assert cases[-1] == "turn"
        after = [nav.step(short, np.zeros(3), 0.1) for _ in range(40)]
        moving = [d for d in after if d.case in ("slow", "cruise")]
        if creeps:
            assert moving and all(0 < d.speed < nav.config.max_speed for d in moving)
            # Not before creep_after_s of turning.
            assert all(d.case == "turn" for d in after[:15])
        else:
            assert not moving
    with pytest.raises(ConfigError, match=r"ours\.creep_m"):
        FreeSpaceConfig(creep_after_s=5.0, creep_m=0.1)


def test_a_person_walking_in_gets_the_wider_clearance():
    # Floor seen clear, then a reading 1.2 m ahead where floor was: it moved in.
    nav = FreeSpaceNavigator(CAMERA)
    for _ in range(3):
        nav.step(np.full(12, -1.0), np.zeros(3), 0.1)
    person = rows_of(lambda x, y: (np.abs(x - 1.2) < 0.2) & (np.abs(y - 0.56) < 0.04), nav)
    nav.step(person, np.zeros(3), 0.1)  # the minimum filter holds it back one frame
    nav.step(person, np.zeros(3), 0.1)
    assert len(nav._moving) >= 1
    # A box standing there from the first frame is not moving.
    box = FreeSpaceNavigator(CAMERA)
    for _ in range(4):
        box.step(person, np.zeros(3), 0.1)
    assert len(box._moving) == 0
    straight = len(nav.curvatures) // 2
    pts = nav._moving
    c = nav.config
    half = c.width / 2 + c.margin_m
    # The person 0.52-0.6 m to the left leaves the straight arc free for the body's band,
    # not for the band the wider clearance adds.
    plain = arc_free_lengths(pts, nav.curvatures, half, c.length, c.horizon_m)
    wide = arc_free_lengths(pts, nav.curvatures, half + c.person_margin_m, c.length, c.horizon_m)
    assert plain[straight] == c.horizon_m and wide[straight] < 1.0


def test_a_reading_that_flickers_onto_seen_floor_is_not_a_person_with_moving_frames():
    config = FreeSpaceConfig(moving_frames=2)

    def seen_floor_then(frames):
        nav = FreeSpaceNavigator(CAMERA, config)
        for _ in range(3):
            nav.step(np.full(12, -1.0), np.zeros(3), 0.1)
        for rows in frames:
            nav.step(rows, np.zeros(3), 0.1)
        return nav

    nav = FreeSpaceNavigator(CAMERA, config)
    person = rows_of(lambda x, y: (np.abs(x - 1.2) < 0.2) & (np.abs(y - 0.56) < 0.04), nav)
    empty = np.full(12, -1.0)
    # One frame, then gone: not confirmed.
    assert len(seen_floor_then([person, empty])._moving) == 0
    # Two consecutive frames at the same place: a person.
    assert len(seen_floor_then([person, person])._moving) >= 1
    with pytest.raises(ConfigError, match=r"ours\.moving_frames"):
        FreeSpaceConfig(moving_frames=0)


def test_controllers_by_name_and_bad_config():
    assert CONTROLLERS == ("martin", "ours")
    for name in CONTROLLERS:
        c = make_controller(name, CAMERA, NavigationConfig(), CONFIG.recovery, FreeSpaceConfig())
        assert c.name == name and len(c.columns) == 12
    with pytest.raises(ConfigError, match="controller"):
        make_controller("nope", CAMERA, NavigationConfig(), CONFIG.recovery, FreeSpaceConfig())
    with pytest.raises(ConfigError, match="arcs"):
        FreeSpaceConfig(arcs=4)
    with pytest.raises(ConfigError, match=r"ours\.clear_frames"):
        FreeSpaceConfig(clear_frames=-1)
    for name in ("margin_m", "clear_m", "turn_margin_m"):
        with pytest.raises(ConfigError, match=f"ours.{name}"):
            FreeSpaceConfig(**{name: -0.1})
    with pytest.raises(ConfigError, match="controller"):
        CONFIG.replace({"controller": "nope"})


@pytest.fixture(scope="module")
def hall():
    return straight_world(CONFIG.robot.camera, length=8.0, width=2.6)


def test_ours_drives_an_empty_hallway_to_the_end_without_collision(hall):
    config = CONFIG.replace({"minutes": 40 / 60})
    m = drive(hall, GroundTruth(), config, np.random.default_rng(0)).metrics
    assert m.collisions == 0
    assert m.reached and m.time_to_goal_s < 40
    assert m.time_s == pytest.approx(m.time_to_goal_s)  # the drive ends at the goal


def test_ours_swerves_round_a_box_in_its_path(hall):
    world = add_box(hall, 2.5, 0.0, size=(0.2, 0.2, 0.25))
    config = CONFIG.replace({"minutes": 30 / 60})
    result = drive(world, GroundTruth(), config, np.random.default_rng(0))
    assert result.metrics.collisions == 0
    xy = result.poses[:, :2]
    assert xy[-1, 0] - config.robot.length / 2 > 2.7  # past the box
    assert np.abs(xy[:, 1]).max() > 0.2 + config.robot.width / 2 - 0.05  # it went round


def _dead_end_drive(config: FreeSpaceConfig, seconds: float = 60.0) -> tuple[np.ndarray, float]:
    """Drive ``ours`` (kinematic, exact rows) into a dead end too narrow to turn in.

    The floor: a room (x < -1, |y| < 3) and, from it, a corridor 1.0 m wide (|y| < 0.5) to a
    wall at x = 1.5. The square body (0.75 m) sweeps a circle 1.06 m across when it
    turns in place, so in the corridor it cannot turn round.
    Returns the poses and the deepest a body corner went into a wall, metres.
    """

    def free(x, y):
        return (x < -1.0) & (np.abs(y) < 3.0) | (x < 1.5) & (np.abs(y) < 0.5)

    nav = FreeSpaceNavigator(CAMERA, config)
    c = nav.config
    pose, dt, poses, worst = np.array([-2.5, 0.0, 0.0]), 0.1, [], 0.0
    corners = np.array([[1, 1], [1, -1], [-1, 1], [-1, -1]]) * (c.length / 2)
    for _ in range(int(seconds / dt)):
        cy, sy = math.cos(pose[2]), math.sin(pose[2])

        def inside(x, y, cy=cy, sy=sy, pose=pose):  # camera-frame floor point: not floor
            xr = x + c.camera_forward
            return ~free(pose[0] + cy * xr - sy * y, pose[1] + sy * xr + cy * y)

        d = nav.step(rows_of(inside, nav), pose.copy(), dt)
        pose = pose + dt * np.array([d.speed * cy, d.speed * sy, d.turn])
        world = corners @ np.array([[cy, sy], [-sy, cy]]) + pose[:2]
        out = ~free(world[:, 0], world[:, 1])
        if out.any():
            corridor = np.maximum(np.abs(world[:, 1]) - 0.5, world[:, 0] - 1.5)
            depth = np.where(world[:, 0] >= -1.0, corridor, np.abs(world[:, 1]) - 3.0)
            worst = max(worst, float(depth[out].max()))
        poses.append(pose.copy())
    return np.array(poses), worst


def test_with_escape_m_a_dead_end_too_narrow_to_turn_in_is_left_backwards():
    # Without it the spent back-offs fall back to turning into floor never seen: the
    # corners sweep into the corridor's walls. With it the robot reverses along its
    # trail into the room (where, at the trail's start, it turns in place only where
    # it knows the floor).
    poses, worst = _dead_end_drive(FreeSpaceConfig())
    assert worst > 0.02
    poses, worst = _dead_end_drive(FreeSpaceConfig(escape_m=3.0))
    assert worst == 0.0
    deepest = int(np.argmax(poses[:, 0]))
    assert poses[deepest, 0] > 0.5  # it did go in
    out = deepest + int(np.argmax(poses[deepest:, 0] < -1.0))
    assert out > deepest  # and came out backwards into the room,
    assert np.abs(np.sin(poses[deepest:out, 2])).max() < 0.2  # straight, along its trail


def test_escape_m_is_checked():
    with pytest.raises(ConfigError, match=r"ours\.escape_m"):
        FreeSpaceConfig(escape_m=-1.0)
