from __future__ import annotations

import itertools
import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from evorob.soccer.config import SoccerConfig
from evorob.soccer.physics import (
    BSX,
    BVX,
    BVY,
    BX,
    BY,
    EV_GOAL,
    EV_KICK,
    EV_OWN_GOAL,
    EV_TOUCH,
    RTH,
    RVX,
    RVY,
    RX,
    RY,
    VL,
    initial_state,
    nearest_wall,
    physics_params,
    step,
    step_batch,
)


def _speed(s):
    return math.hypot(s[BVX], s[BVY])


def test_ball_stops_under_rolling_friction(config, pp, make_state):
    s = make_state(robot=(-3.5, -1.8, 0.0), ball=(-2.0, 0.0), ball_v=(1.2, 0.3))
    speeds = []
    for _ in range(200):
        step(s, pp, 0.0, 0.0, False)
        speeds.append(_speed(s))
    assert all(b <= a + 1e-12 for a, b in itertools.pairwise(speeds))
    # v / a = 1.24 / 0.4 = 3.1 s, i.e. 94 steps; then at rest for good.
    stop = next(i for i, v in enumerate(speeds) if v == 0.0)
    expected = math.hypot(1.2, 0.3) / config.ball.rolling_deceleration / config.trial.dt
    assert abs(stop - expected) <= 2
    rest = s[BX], s[BY]
    for _ in range(50):
        step(s, pp, 0.0, 0.0, False)
    assert (s[BX], s[BY]) == rest


def test_a_struck_ball_slides_then_rolls_at_three_fifths(config, pp, make_state):
    # No spin at first (a kick or a bump acts through the centre): the floor's
    # sliding friction slows it and spins it up until it rolls; a hollow sphere
    # keeps 3/5 of its speed (angular momentum about the contact point).
    s = make_state(robot=(-3.5, -1.8, 0.0), ball=(-2.0, 0.0), ball_v=(2.0, 0.0), rolling=False)
    mu_g = config.ball.sliding_friction * 9.81
    slide_steps = 2.0 / (2.5 * mu_g) / config.trial.dt
    for _ in range(int(slide_steps) + 2):
        step(s, pp, 0.0, 0.0, False)
    assert s[BSX] == s[BVX]  # rolling
    rolled_for = (int(slide_steps) + 2 - slide_steps) * config.trial.dt
    expected = 0.6 * 2.0 - config.ball.rolling_deceleration * rolled_for
    assert abs(s[BVX] - expected) < 0.03


def test_rebound_from_side_wall_keeps_restitution(config, pp, make_state):
    hw = config.field.width / 2
    s = make_state(
        robot=(-3.5, 0.0, 0.0), ball=(0.0, hw - config.ball.radius - 0.01), ball_v=(0.0, 1.0)
    )
    for _ in range(3):
        step(s, pp, 0.0, 0.0, False)
        if s[BVY] < 0:
            break  # the step of the rebound
    assert s[BVY] < 0
    # Friction removes a little speed each step; the wall keeps wall_restitution of the
    # rest, and the rebounding ball slides (its spin still points into the wall).
    assert abs(s[BVY]) < config.field.wall_restitution * 1.0 + 1e-9
    assert abs(s[BVY]) > config.field.wall_restitution * 0.85


@given(
    st.floats(-3.8, 3.8),
    st.floats(-2.0, 2.0),
    st.floats(-math.pi, math.pi),
    st.floats(-3.0, 3.0),
    st.floats(-3.0, 3.0),
    st.integers(0, 2**32 - 1),
)
def test_ball_never_leaves_the_field_except_through_a_goal(x, y, vx, vy, th, seed):
    config = SoccerConfig()
    pp = physics_params(config)
    hl, hw, gh = config.field.length / 2, config.field.width / 2, config.field.goal_width / 2
    r = config.ball.radius
    rng = np.random.default_rng(seed)
    s = initial_state(np.array([[-3.0, 0.0, th, x * 0.95, y * 0.9]]))[0]
    s[BVX], s[BVY] = vx, vy
    for _ in range(300):
        ul, ur = rng.uniform(-1, 1, 2)
        ev = step(s, pp, ul, ur, rng.random() < 0.2)
        assert abs(s[BY]) <= hw - r + 1e-9
        if ev & (EV_GOAL | EV_OWN_GOAL):
            assert abs(s[BY]) < gh and abs(s[BX]) > hl
            break
        # Outside the goal mouths the ball stays in front of the end walls.
        if abs(s[BY]) >= gh:
            assert abs(s[BX]) <= hl - r + 1e-9
        else:
            assert abs(s[BX]) <= hl


def test_robot_cannot_pass_through_walls(config, pp):
    hl, hw, R = config.field.length / 2, config.field.width / 2, config.robot.radius
    rng = np.random.default_rng(3)
    states = initial_state(
        np.column_stack(
            [
                rng.uniform(-3, 3, 64),
                rng.uniform(-1.5, 1.5, 64),
                rng.uniform(-math.pi, math.pi, 64),
                np.full(64, 0.0),
                np.full(64, -2.0),
            ]
        )
    )
    actions = np.tile([1.0, 1.0, 0.0], (64, 1))
    for t in range(400):
        if t % 100 == 50:
            actions[:, :2] = rng.uniform(-1, 1, (64, 2))
        step_batch(states, pp, actions)
        assert np.all(np.abs(states[:, RX]) <= hl - R + 1e-12)
        assert np.all(np.abs(states[:, RY]) <= hw - R + 1e-12)


def test_goal_and_own_goal_are_detected(pp, make_state):
    s = make_state(robot=(0.0, 1.5, 0.0), ball=(3.5, 0.2), ball_v=(2.0, 0.0))
    events = [step(s, pp, 0.0, 0.0, False) for _ in range(30)]
    assert any(e & EV_GOAL for e in events)
    s = make_state(robot=(0.0, 1.5, 0.0), ball=(-3.5, -0.3), ball_v=(-2.0, 0.0))
    events = [step(s, pp, 0.0, 0.0, False) for _ in range(30)]
    assert any(e & EV_OWN_GOAL for e in events)
    # Beside the goal mouth the end wall sends the ball back.
    s = make_state(robot=(0.0, 1.5, 0.0), ball=(3.5, 1.2), ball_v=(2.0, 0.0))
    events, vx = [], []
    for _ in range(30):
        events.append(step(s, pp, 0.0, 0.0, False))
        vx.append(s[BVX])
    assert not any(e & (EV_GOAL | EV_OWN_GOAL) for e in events)
    assert min(vx) < -0.5  # rebounds (then its forward spin brings it back towards the wall)


def test_kick_hits_a_ball_in_front_and_reloads(config, pp, make_state):
    gap = config.robot.radius + config.ball.radius + 0.03
    s = make_state(robot=(0.0, 0.0, 0.0), ball=(gap, 0.0))
    ev = step(s, pp, 0.0, 0.0, True)
    assert ev & EV_KICK and not ev & EV_TOUCH  # a kick is not a touch
    # An impulse: the ball leaves at kick_speed relative to the robot (less one
    # step of sliding friction), the robot recoils by the mass ratio.
    rel = s[BVX] - s[RVX]
    assert abs(rel - config.robot.kick_speed) < 0.15 and abs(s[BVY]) < 1e-9
    recoil = -s[RVX] / (s[BVX] + 0.3 * 9.81 * config.trial.dt)
    assert abs(recoil - config.ball.mass / config.robot.mass) < 0.002
    # The kicker must reload before it fires again.
    s2 = make_state(robot=(0.0, 0.0, 0.0), ball=(gap, 0.0))
    from evorob.soccer.physics import KICK_TIMER

    s2[KICK_TIMER] = s[KICK_TIMER]
    assert not step(s2, pp, 0.0, 0.0, True) & EV_KICK
    # A ball behind the robot is not kicked.
    s3 = make_state(robot=(0.0, 0.0, math.pi), ball=(gap, 0.0))
    assert not step(s3, pp, 0.0, 0.0, True) & EV_KICK


def test_robot_pushes_the_ball_and_touch_is_counted_once(config, pp, make_state):
    s = make_state(robot=(0.0, 0.0, 0.0), ball=(config.robot.radius + config.ball.radius + 0.05, 0))
    touches = kicks = 0
    for _ in range(40):
        ev = step(s, pp, 1.0, 1.0, False)
        touches += bool(ev & EV_TOUCH)
        kicks += bool(ev & EV_KICK)
    assert s[BX] > 0.6  # pushed along
    assert 1 <= touches <= 10 and kicks == 0


def test_bump_exchanges_momentum_with_restitution(config, pp, make_state):
    # The robot at full speed meets a ball at rest head on.
    s = make_state(robot=(0.0, 0.0, 0.0), ball=(1.5, 0.0))
    while True:
        before = s.copy()
        ev = step(s, pp, 1.0, 1.0, False)
        if ev & EV_TOUCH:
            break
    v = config.robot.max_wheel_speed
    assert abs(before[RVX] - v) < 1e-6  # at full speed, so the motors add nothing this step
    m, mb, e = config.robot.mass, config.ball.mass, config.robot.ball_restitution
    # The impulse the robot loses is the one the ball gains (floor friction acts
    # on the ball before the contact in a step, on a ball at rest: nothing).
    gained = mb * s[BVX]
    lost = m * (v - s[RVX])
    assert abs(gained - lost) < 1e-6 * m
    # A heavy robot sends the light ball off at (1 + e) v m / (m + mb).
    assert abs(s[BVX] - (1 + e) * v * m / (m + mb)) < 1e-6


def test_motor_limits_and_wheel_slip_against_a_wall(config, pp, make_state):
    s = make_state(robot=(0.0, 0.0, 0.0), ball=(0.0, -2.0))
    step(s, pp, 1.0, 1.0, False)
    assert s[VL] <= config.robot.max_wheel_accel * config.trial.dt + 1e-12  # torque limit
    # Driving straight into the end wall: the body stops, the wheels keep turning (slip).
    hl, R = config.field.length / 2, config.robot.radius
    s = make_state(robot=(hl - R - 0.3, 0.0, 0.0), ball=(0.0, -2.0))
    for _ in range(120):
        step(s, pp, 1.0, 1.0, False)
    assert abs(s[RX] - (hl - R)) < 1e-9
    assert abs(s[RVX]) < 1e-6 and abs(s[RVY]) < 1e-6
    assert abs(s[VL] - config.robot.max_wheel_speed) < 1e-6


def test_wall_friction_slows_a_robot_sliding_along_it(pp, make_state):
    from evorob.soccer.config import SoccerConfig

    def slide(wall_friction):
        cfg = SoccerConfig().replace({"robot": {"wall_friction": wall_friction}})
        p = physics_params(cfg)
        s = make_state(robot=(0.0, 1.5, math.radians(60)), ball=(0.0, -2.0))
        for _ in range(150):
            step(s, p, 1.0, 1.0, False)
        return s[RX]

    assert slide(0.8) < slide(0.0) - 0.05


def test_step_batch_equals_stepping_each_trial(config, pp):
    rng = np.random.default_rng(0)
    starts = np.column_stack(
        [
            rng.uniform(-3, -1, 16),
            rng.uniform(-1.5, 1.5, 16),
            rng.uniform(-3, 3, 16),
            rng.uniform(-0.5, 0.5, 16),
            rng.uniform(-1, 1, 16),
        ]
    )
    batch = initial_state(starts)
    single = batch.copy()
    for _ in range(200):
        actions = np.column_stack([rng.uniform(-1, 1, (16, 2)), rng.random(16)])
        ev = step_batch(batch, pp, actions)
        for i in range(16):
            assert step(single[i], pp, actions[i, 0], actions[i, 1], actions[i, 2] > 0.5) == ev[i]
    np.testing.assert_array_equal(batch, single)


def test_nearest_wall_reports_gap_and_bearing(config, pp, make_state):
    hw, R = config.field.width / 2, config.robot.radius
    s = make_state(robot=(0.0, hw - R - 0.1, 0.0))
    gap, bearing = nearest_wall(s, pp)
    assert abs(gap - 0.1) < 1e-12
    assert abs(bearing - math.pi / 2) < 1e-12  # wall on the left
    s[RTH] = math.pi / 2
    assert abs(nearest_wall(s, pp)[1]) < 1e-12  # wall ahead
    assert s[RY] > 0


def test_keeper_extension_blocks_the_scripted_shots():
    # Our extension: a scripted goalkeeper. The drive-and-shoot policy on the true
    # state scores from nearly every start without it, and rarely with it.
    from evorob.soccer.rollout import draw_trials
    from evorob.soccer.scripted import shoot_policy

    rates = {}
    for keeper in (False, True):
        cfg = SoccerConfig().replace({"keeper": {"enabled": keeper}})
        p = physics_params(cfg)
        starts, _ = draw_trials(np.random.default_rng(0), 20, cfg.trial)
        goals = 0
        for s in initial_state(starts):
            for _ in range(cfg.trial.steps):
                ev = step(s, p, *shoot_policy(s, p))
                if ev & (EV_GOAL | EV_OWN_GOAL):
                    goals += bool(ev & EV_GOAL)
                    break
        rates[keeper] = goals / 20
    assert rates[False] >= 0.8 and rates[True] <= 0.3
