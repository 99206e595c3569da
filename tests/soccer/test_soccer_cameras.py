from __future__ import annotations

import math

import numpy as np

from evorob.soccer.cameras import (
    F_BALL,
    F_OPP,
    O_BALL,
    O_OPP,
    O_OWN,
    V_F_BALL,
    V_F_OPP,
    V_F_OWN,
    V_O_BALL,
    camera_params,
    observe,
)
from evorob.soccer.prng import normal, uniform


def _look(state, pp, cp, seed=1):
    x = np.empty(12)
    vis = np.zeros(6, dtype=np.bool_)
    observe(state, pp, cp, np.array([seed], dtype=np.uint64), x, vis)
    return x, vis


def test_ball_ahead_is_centred_in_the_forward_camera(pp, cp_clean, make_state):
    x, vis = _look(make_state(robot=(0, 0, 0), ball=(1.5, 0.0)), pp, cp_clean)
    assert vis[V_F_BALL] and vis[V_O_BALL]
    assert abs(x[F_BALL]) < 1e-12
    # Omni: straight up the image, radius d / (d + scale).
    assert abs(x[O_BALL]) < 1e-12 and x[O_BALL + 1] > 0


def test_left_and_right_in_both_cameras(pp, cp_clean, make_state):
    x, _ = _look(make_state(robot=(0, 0, 0), ball=(1.5, 0.3)), pp, cp_clean)
    assert x[F_BALL] < 0 and x[O_BALL] < 0  # ball to the left: left half of both images
    x, _ = _look(make_state(robot=(0, 0, 0), ball=(1.5, -0.3)), pp, cp_clean)
    assert x[F_BALL] > 0 and x[O_BALL] > 0


def test_ball_behind_is_seen_only_by_the_omni_camera(config, pp, cp_clean, make_state):
    x, vis = _look(make_state(robot=(0, 0, 0), ball=(-1.0, 0.0)), pp, cp_clean)
    assert not vis[V_F_BALL] and vis[V_O_BALL]
    inv = config.camera.invisible_value
    assert x[F_BALL] == inv and x[F_BALL + 1] == inv
    assert x[O_BALL + 1] < 0  # down the omni image


def test_forward_camera_field_of_view_and_range(config, pp, cp_clean, make_state):
    half = math.radians(config.camera.forward_hfov_deg) / 2
    inside = make_state(robot=(0, 0, 0), ball=(2.0, 2.0 * math.tan(half * 0.9)))
    outside = make_state(robot=(0, 0, 0), ball=(2.0, 2.0 * math.tan(half * 1.2)))
    assert _look(inside, pp, cp_clean)[1][V_F_BALL]
    assert not _look(outside, pp, cp_clean)[1][V_F_BALL]
    far = make_state(robot=(-3.9, 0, 0), ball=(config.camera.forward_range - 3.7, 0.0))
    assert not _look(far, pp, cp_clean)[1][V_F_BALL]


def test_detection_needs_a_blob_of_min_pixels(config, pp, cp_clean, make_state):
    from evorob.soccer.cameras import C_MIN_PX, V_O_OPP, V_O_OWN

    c = config.camera
    # Omni: the ball's radial image size 2 r s / (d + s)^2 (in omni radii) times the radius in px.
    size = 2 * config.ball.radius * c.omni_scale * c.omni_radius_px
    limit = math.sqrt(size / c.min_blob_px) - c.omni_scale  # about 3.5 m
    assert 3.0 < limit < 4.0
    near = make_state(robot=(-3.0, 0, math.pi), ball=(-3.0 + 0.95 * limit, 0.3))
    far = make_state(robot=(-3.0, 0, math.pi), ball=(-3.0 + 1.05 * limit, 0.3))
    assert _look(near, pp, cp_clean)[1][V_O_BALL]
    _, vis = _look(far, pp, cp_clean)
    assert not vis[V_O_BALL] and vis[V_O_OWN] and vis[V_O_OPP]  # goals are big enough
    # Forward: the same ball, in view, is lost once it is smaller than the blob size.
    ahead = make_state(robot=(-3.0, 0, 0), ball=(-1.0, 0.0))
    assert _look(ahead, pp, cp_clean)[1][V_F_BALL]
    # 2 m ahead the ball is about 25 px across in a 256 px wide image.
    strict = cp_clean.copy()
    strict[C_MIN_PX] = 20.0
    assert _look(ahead, pp, strict)[1][V_F_BALL]
    strict[C_MIN_PX] = 30.0
    assert not _look(ahead, pp, strict)[1][V_F_BALL]


def test_ball_hides_the_goal_behind_it(config, pp, cp_clean, make_state):
    from evorob.soccer.cameras import C_OCCLUDE

    # A ball far ahead, in front of the goal's centre, hides the middle of the mouth:
    # the goal is reported at the centre of its larger visible piece, off centre.
    state = make_state(robot=(0.0, 0.0, 0.0), ball=(3.2, 0.1))
    x, vis = _look(state, pp, cp_clean)
    assert vis[V_F_OPP] and vis[V_F_BALL]
    plain = cp_clean.copy()
    plain[C_OCCLUDE] = 0.0
    x0, _ = _look(state, pp, plain)
    assert abs(x0[F_OPP]) < 1e-9
    assert x[F_OPP] > 0.02  # ball on the left of the image: the right piece is larger
    # A ball near the robot appears below the goal in the image: nothing is hidden.
    near = make_state(robot=(0.0, 0.0, 0.0), ball=(0.6, 0.0))
    assert abs(_look(near, pp, cp_clean)[0][F_OPP]) < 1e-9


def test_goals_in_view_when_facing_them(pp, cp_clean, make_state):
    x, vis = _look(make_state(robot=(1.0, 0.0, 0.0), ball=(-1, 1)), pp, cp_clean)
    assert vis[V_F_OPP] and not vis[V_F_OWN]
    assert abs(x[F_OPP]) < 1e-9  # the goal's visible part is centred
    x, vis = _look(make_state(robot=(1.0, 0.0, math.pi), ball=(-1, 1)), pp, cp_clean)
    assert vis[V_F_OWN] and not vis[V_F_OPP]
    assert x[O_OPP + 1] < 0 and x[O_OWN + 1] > 0  # omni: opponent goal behind, own goal ahead
    # Close to the goal and turned away from its centre, part of the mouth is still in view.
    x, vis = _look(make_state(robot=(3.2, 0.0, 0.45), ball=(-1, 1)), pp, cp_clean)
    assert vis[V_F_OPP] and x[F_OPP] > 0  # the visible part lies to the right of the image


def test_omni_radius_compresses_distance(config, pp, cp_clean, make_state):
    cp = cp_clean.copy()
    from evorob.soccer.cameras import C_OMNI_LEVELS

    cp[C_OMNI_LEVELS] = 0  # no quantisation
    radii = []
    for d in (0.5, 1.0, 2.5, 3.0):
        x, _ = _look(make_state(robot=(-2, 0, 0), ball=(-2 + d, 0.0)), pp, cp)
        radii.append(x[O_BALL + 1])
    assert radii == sorted(radii)
    assert radii[3] - radii[2] < 0.25 * (radii[1] - radii[0])  # poor resolution far away
    assert radii[3] < 1.0  # still seen at 3 m
    assert abs(radii[0] - 0.5 / (0.5 + config.camera.omni_scale)) < 1e-12


def test_noise_has_the_configured_spread(config, pp, make_state):
    noisy = camera_params(config, noise=True)
    clean = camera_params(config, noise=False)
    state = make_state(robot=(0, 0, 0), ball=(2.0, 0.2))
    truth, _ = _look(state, pp, clean)
    us = np.array([_look(state, pp, noisy, seed)[0][F_BALL] for seed in range(1, 3001)])
    sigma = config.camera.forward_noise
    assert abs(us.mean() - truth[F_BALL]) < 4 * sigma / np.sqrt(len(us))
    assert abs(us.std() / sigma - 1) < 0.1


def test_prng_uniform_and_normal_moments():
    state = np.array([12345], dtype=np.uint64)
    u = np.array([uniform(state) for _ in range(20000)])
    z = np.array([normal(state) for _ in range(20000)])
    assert u.min() >= 0 and u.max() < 1 and abs(u.mean() - 0.5) < 0.01
    assert abs(z.mean()) < 0.03 and abs(z.var() - 1) < 0.04
    assert np.abs(z).max() <= 2 * math.sqrt(3) + 1e-9
