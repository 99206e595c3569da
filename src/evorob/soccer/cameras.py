"""Cameras -> features: the 12 image coordinates of section 4.1.

The robot sees the ball, its own goal and the opponent goal in two cameras;
the feature vector ``x`` holds the image position of each (Figure 6 (b)):

====  ===================================  =============================
x     object                               camera
====  ===================================  =============================
0, 1  ball (u right, v down)               forward
2, 3  own goal (centre of its visible part) forward
4, 5  opponent goal                        forward
6, 7  ball (x right, y ahead)              omnidirectional
8, 9  own goal (centre of the mouth)       omnidirectional
10-11 opponent goal                        omnidirectional
====  ===================================  =============================

The visibility mask ``vis`` has one flag per row of that table (6 flags).

The forward camera is a pinhole camera on the robot's centre, pitched down,
with a limited field of view and range; coordinates are normalised to [-1, 1]
across the image. The omnidirectional camera sees all round: its image is
polar, the angle is the object's bearing (good resolution, small noise) and
the radius ``d / (d + omni_scale)`` compresses distance ``d``, is quantised to
``omni_radius_levels`` rings and noisy (poor distance resolution, as the paper
says of its omni vision). The robot sits at the centre of the omni image,
looking up the image. An unseen object reads ``invisible_value`` in both of
its coordinates. Noise is added to the coordinates of seen objects only.

Range and occlusion (ours, one rule for both cameras):

- an object is detected when its image is at least ``min_blob_px`` pixels
  across: the ball's diameter in the forward image, its radial extent in the
  omni image (where the resolution is poorest), a goal's visible width. With
  the default optics the omni camera sees the ball within about 3.5 m, the
  forward camera across the whole field; goals are seen everywhere;
- the ball hides the part of a goal that lies behind it in the image: in the
  forward camera when the ball's image overlaps the goal's vertically (only a
  ball more than about half-way to the goal does: a near ball appears below
  the goal), in the omni camera when the ball is within one diameter of the
  goal mouth along the line of sight. A goal's coordinates are then the
  centre of its largest visible piece, and it is lost when that piece is
  smaller than ``min_blob_px``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from evorob.soccer.config import SoccerConfig
from evorob.soccer.physics import BX, BY, P_BALL_R, P_GOAL_HALF, P_HALF_LENGTH, RC, RS, RX, RY
from evorob.soccer.prng import normal

__all__ = [
    "FEATURE_NAMES",
    "N_FEATURES",
    "N_OBJECTS",
    "camera_params",
    "observe",
]

N_FEATURES = 12
N_OBJECTS = 6
# Feature slots (first coordinate of each pair) and visibility flags.
F_BALL, F_OWN, F_OPP, O_BALL, O_OWN, O_OPP = 0, 2, 4, 6, 8, 10
V_F_BALL, V_F_OWN, V_F_OPP, V_O_BALL, V_O_OWN, V_O_OPP = range(6)

FEATURE_NAMES: tuple[str, ...] = (
    "fwd_ball_u",
    "fwd_ball_v",
    "fwd_own_u",
    "fwd_own_v",
    "fwd_opp_u",
    "fwd_opp_v",
    "omni_ball_x",
    "omni_ball_y",
    "omni_own_x",
    "omni_own_y",
    "omni_opp_x",
    "omni_opp_y",
)

(
    C_INV_TAN_H,
    C_INV_TAN_V,
    C_COS_PITCH,
    C_SIN_PITCH,
    C_HEIGHT,
    C_RANGE,
    C_NOISE,
    C_OMNI_SCALE,
    C_OMNI_RANGE,
    C_OMNI_BEARING_NOISE,
    C_OMNI_RADIUS_NOISE,
    C_OMNI_LEVELS,
    C_INVISIBLE,
    C_GOAL_Z,
    C_FWD_PX,
    C_OMNI_PX,
    C_MIN_PX,
    C_OCCLUDE,
    C_GOAL_TOP,
) = range(19)
CAMERA_SIZE = 19


def camera_params(config: SoccerConfig, noise: bool = True) -> np.ndarray:
    """The ``(CAMERA_SIZE,)`` float64 camera vector of ``config``.

    Args:
        config: the soccer config.
        noise: False zeroes every noise level (for tests and plots).
    """
    c = config.camera
    p = np.zeros(CAMERA_SIZE)
    p[C_INV_TAN_H] = 1.0 / math.tan(math.radians(c.forward_hfov_deg) / 2)
    p[C_INV_TAN_V] = 1.0 / math.tan(math.radians(c.forward_vfov_deg) / 2)
    p[C_COS_PITCH] = math.cos(math.radians(c.forward_pitch_deg))
    p[C_SIN_PITCH] = math.sin(math.radians(c.forward_pitch_deg))
    p[C_HEIGHT] = c.forward_height
    p[C_RANGE] = c.forward_range
    p[C_NOISE] = c.forward_noise if noise else 0.0
    p[C_OMNI_SCALE] = c.omni_scale
    p[C_OMNI_RANGE] = c.omni_range
    p[C_OMNI_BEARING_NOISE] = math.radians(c.omni_bearing_noise_deg) if noise else 0.0
    p[C_OMNI_RADIUS_NOISE] = c.omni_radius_noise if noise else 0.0
    p[C_OMNI_LEVELS] = c.omni_radius_levels
    p[C_INVISIBLE] = c.invisible_value
    p[C_GOAL_Z] = config.field.goal_height / 2
    p[C_FWD_PX] = 0.5 * c.forward_width_px  # pixels per unit of u
    p[C_OMNI_PX] = c.omni_radius_px
    p[C_MIN_PX] = c.min_blob_px
    p[C_OCCLUDE] = 1.0 if c.occlusion else 0.0
    p[C_GOAL_TOP] = config.field.goal_height
    return p


@njit(cache=True, inline="always")
def _project(
    fwd: float, left: float, dz: float, cos_p: float, sin_p: float, ku: float, kv: float
) -> tuple[float, float]:
    """Pinhole image coordinates (u right, v down) of a point ``dz`` above the camera;
    ``(+-inf, inf)`` when it is behind the camera."""
    depth = fwd * cos_p - dz * sin_p
    if depth <= 1e-6:
        return (-math.inf if left > 0.0 else math.inf), math.inf
    inv = 1.0 / depth
    return -left * ku * inv, -(fwd * sin_p + dz * cos_p) * kv * inv


@njit(cache=True, inline="always")
def _clip1(value: float) -> float:
    return min(max(value, -1.0), 1.0)


@njit(cache=True, inline="always")
def _omni_radius(d: float, scale: float, levels: float, noise: float) -> float:
    """Image radius ``d / (d + scale)`` plus noise, quantised to ``levels`` rings."""
    radius = d / (d + scale) + noise
    if levels > 0.0:
        radius = math.floor(radius * levels + 0.5) / levels
    return min(max(radius, 0.0), 1.0)


@njit(cache=True, inline="always")
def _unoccluded(lo: float, hi: float, b0: float, b1: float) -> tuple[float, float]:
    """The larger piece of the interval [lo, hi] left outside [b0, b1]."""
    if b1 <= lo or b0 >= hi:
        return lo, hi
    left = b0 - lo
    right = hi - b1
    if left <= 0.0 and right <= 0.0:
        return lo, lo  # wholly hidden
    if left >= right:
        return lo, b0
    return b1, hi


@njit(cache=True, inline="always")
def _rel_angle(ax: float, ay: float, bx: float, by: float) -> float:
    """Counter-clockwise angle from direction a to direction b, radians."""
    return math.atan2(ax * by - ay * bx, ax * bx + ay * by)


@njit(cache=True)
def observe(
    s: np.ndarray,
    pp: np.ndarray,
    cp: np.ndarray,
    rng: np.ndarray,
    x: np.ndarray,
    vis: np.ndarray,
) -> None:
    """Fill the feature vector and the visibility mask of one trial.

    Args:
        s: ``(STATE_SIZE,)`` state.
        pp: physics parameters.
        cp: camera parameters from :func:`camera_params`.
        rng: ``(1,)`` uint64 stream state (see :mod:`evorob.soccer.prng`).
        x: ``(12,)`` float64 output, image coordinates in [-1, 1] or ``invisible_value``.
        vis: ``(6,)`` bool output.
    """
    rx, ry, c, sn, bx, by = s[RX], s[RY], s[RC], s[RS], s[BX], s[BY]
    hl, gh, br = pp[P_HALF_LENGTH], pp[P_GOAL_HALF], pp[P_BALL_R]
    ku, kv = cp[C_INV_TAN_H], cp[C_INV_TAN_V]
    cos_p, sin_p, h = cp[C_COS_PITCH], cp[C_SIN_PITCH], cp[C_HEIGHT]
    reach2 = cp[C_RANGE] * cp[C_RANGE]
    sigma, inv = cp[C_NOISE], cp[C_INVISIBLE]
    scale, levels = cp[C_OMNI_SCALE], cp[C_OMNI_LEVELS]
    bnoise, rnoise, omni2 = cp[C_OMNI_BEARING_NOISE], cp[C_OMNI_RADIUS_NOISE], cp[C_OMNI_RANGE]
    omni2 = omni2 * omni2
    gz = cp[C_GOAL_Z] - h
    fpx, opx, min_px = cp[C_FWD_PX], cp[C_OMNI_PX], cp[C_MIN_PX]
    occlude = cp[C_OCCLUDE] > 0.5
    gtop = cp[C_GOAL_TOP]

    # Forward camera: the ball (its image must be min_px across).
    dx, dy = bx - rx, by - ry
    fwd, left = dx * c + dy * sn, -dx * sn + dy * c
    bu, bv = _project(fwd, left, br - h, cos_p, sin_p, ku, kv)
    depth_b = fwd * cos_p - (br - h) * sin_p
    ball_front = depth_b > 1e-6
    half_u = ku * br / depth_b if ball_front else 0.0  # ball's half-width in u
    ball_seen = (
        abs(bu) <= 1.0
        and abs(bv) <= 1.0
        and dx * dx + dy * dy <= reach2
        and 2.0 * half_u * fpx >= min_px
    )
    # Its vertical extent in the image (v down), for occlusion.
    _, bv_top = _project(fwd, left, 2.0 * br - h, cos_p, sin_p, ku, kv)
    _, bv_bot = _project(fwd, left, -h, cos_p, sin_p, ku, kv)

    # Forward camera: the visible part of each goal mouth (own at -L/2, opponent at +L/2).
    gu0 = gv0 = gu1 = gv1 = 0.0
    goal_seen0 = goal_seen1 = False
    for k in range(2):
        gx = hl if k else -hl
        ex = gx - rx
        ey = gh - ry
        ua, _ = _project(ex * c + ey * sn, -ex * sn + ey * c, gz, cos_p, sin_p, ku, kv)
        ey = -gh - ry
        ub, _ = _project(ex * c + ey * sn, -ex * sn + ey * c, gz, cos_p, sin_p, ku, kv)
        ey = -ry
        gf, gl = ex * c + ey * sn, -ex * sn + ey * c
        _, gv = _project(gf, gl, gz, cos_p, sin_p, ku, kv)
        lo, hi = max(min(ua, ub), -1.0), min(max(ua, ub), 1.0)
        if occlude and ball_front and fwd < gf:
            _, gv_top = _project(gf, gl, gtop - h, cos_p, sin_p, ku, kv)
            _, gv_bot = _project(gf, gl, -h, cos_p, sin_p, ku, kv)
            if bv_top <= gv_bot and bv_bot >= gv_top:
                lo, hi = _unoccluded(lo, hi, bu - half_u, bu + half_u)
        ok = (hi - lo) * fpx >= max(min_px, 1e-9) and abs(gv) <= 1.0 and ex * ex + ey * ey <= reach2
        gu = 0.5 * (lo + hi)
        if k:
            goal_seen1, gu1, gv1 = ok, gu, gv
        else:
            goal_seen0, gu0, gv0 = ok, gu, gv

    vis[V_F_BALL] = ball_seen
    vis[V_F_OWN] = goal_seen0
    vis[V_F_OPP] = goal_seen1
    if ball_seen:
        if sigma > 0.0:
            bu += sigma * normal(rng)
            bv += sigma * normal(rng)
        x[F_BALL], x[F_BALL + 1] = _clip1(bu), _clip1(bv)
    else:
        x[F_BALL] = x[F_BALL + 1] = inv
    if goal_seen0:
        if sigma > 0.0:
            gu0 += sigma * normal(rng)
            gv0 += sigma * normal(rng)
        x[F_OWN], x[F_OWN + 1] = _clip1(gu0), _clip1(gv0)
    else:
        x[F_OWN] = x[F_OWN + 1] = inv
    if goal_seen1:
        if sigma > 0.0:
            gu1 += sigma * normal(rng)
            gv1 += sigma * normal(rng)
        x[F_OPP], x[F_OPP + 1] = _clip1(gu1), _clip1(gv1)
    else:
        x[F_OPP] = x[F_OPP + 1] = inv

    # Omnidirectional camera: ball, own goal centre, opponent goal centre.
    db = math.sqrt(dx * dx + dy * dy)
    for k in range(3):
        slot = O_BALL + 2 * k
        if k == 0:
            d = db
            ux, uy = (dx / d, dy / d) if d > 1e-9 else (c, sn)
            # Radial extent of the ball's image, where the omni resolution is poorest.
            size = opx * 2.0 * br * scale / ((d + scale) * (d + scale))
            seen = d * d <= omni2 and size >= min_px
        else:
            gx = -hl if k == 1 else hl
            ex, ey = gx - rx, -ry
            d = math.sqrt(ex * ex + ey * ey)
            ux, uy = ex / d, ey / d
            # Bearings of the posts relative to the mouth's centre.
            a_lo = _rel_angle(ux, uy, gx - rx, -gh - ry)
            a_hi = _rel_angle(ux, uy, gx - rx, gh - ry)
            lo, hi = min(a_lo, a_hi), max(a_lo, a_hi)
            if occlude and db + 2.0 * br >= d and db > br:
                ab = _rel_angle(ux, uy, dx, dy)
                half = math.asin(min(br / db, 1.0))
                lo, hi = _unoccluded(lo, hi, ab - half, ab + half)
            size = opx * (d / (d + scale)) * (hi - lo)
            seen = d * d <= omni2 and size >= max(min_px, 1e-9)
            if seen and hi - lo > 0.0:
                # Report the centre of the largest visible piece.
                mid = 0.5 * (lo + hi)
                cm, sm = math.cos(mid), math.sin(mid)
                ux, uy = ux * cm - uy * sm, uy * cm + ux * sm
        vis[V_O_BALL + k] = seen
        if not seen:
            x[slot] = x[slot + 1] = inv
            continue
        f = ux * c + uy * sn
        r = ux * sn - uy * c
        radius = _omni_radius(d, scale, levels, rnoise * normal(rng) if rnoise > 0.0 else 0.0)
        if bnoise > 0.0:
            # A small rotation of the bearing (third-order sine, second-order cosine:
            # the noise is bounded by 2 sqrt(3) sigma, a few degrees).
            a = bnoise * normal(rng)
            ca, sa = 1.0 - 0.5 * a * a, a - a * a * a / 6.0
            r, f = r * ca + f * sa, f * ca - r * sa
        x[slot], x[slot + 1] = radius * r, radius * f
