"""Our controller: free-space steering on the same per-column estimates (``ours``).

Section 2.3's navigation (:mod:`evorob.vision.drive.navigate`, ``martin``) reads
each frame on its own and halts, slows or turns by cases; the paper says it
"is still far from optimal" and that "the next revision of the system will
include state". This controller keeps the paper's input (twelve column
estimates, the flat-floor model, the minimum filter over consecutive frames)
and adds four things:

1. **Free-space steering over all columns.** Every estimate becomes a floor
   point (an obstacle's foot); adjacent points closer than ``join_m`` are
   joined by points in between (a wall or a box side is continuous between
   two columns that both see it). Candidate arcs, curvature ``-max_curvature
   .. max_curvature``, are scored by how far the robot's footprint (plus
   ``margin_m`` each side) can follow them before meeting a point, less a
   cost for turning and for changing the turn. The best arc gives the turn.
2. **A short memory of what left the view.** Points are kept in the world
   frame (from odometry) for ``memory_s`` while they are outside the camera's
   view (beside the robot, or below the bottom row); a point back in view is
   replaced by what the camera sees now. The camera sees "entirely in front
   of the robot's base" (section 2.4), so without it the robot clips what it
   passed when it turns. With ``clear_frames`` set, a point in view is kept
   until the camera has seen floor at it in that many consecutive frames (a
   detector that misses an obstacle in one frame does not erase it).
3. **A velocity limit from the nearest obstacle and a committed recovery.**
   Speed falls with the free length along the chosen arc and with the
   clearance between the footprint and the nearest point. When no arc is
   free for ``blocked_s`` (or after a bump) the robot backs off (if nothing
   remembered is behind it) and turns in place towards the side with the
   most free space, keeping that side until an arc with ``resume_m`` of free
   length opens: it does not oscillate between left and right.
4. **Known-free floor.** The cells the body covered and the floor the camera
   saw between adjacent columns are remembered for ``free_memory_s``; the
   robot backs off only over known-free floor behind it and turns in place
   only the way whose swept corners stay on it (the camera never sees
   behind the robot). A reading standing where floor was seen before is
   something that moved in (a person) and is kept ``person_margin_m``
   farther off.

The decisions (each a :class:`FreeSpaceConfig` field) are ours, not the
paper's. The controller needs the robot's pose from odometry (a
differential-drive base integrates its wheels; the simulation passes the
base's pose, the live loop integrates its own commands).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from evorob.errors import ConfigError
from evorob.vision.data.dataset import even_columns
from evorob.vision.drive.navigate import Decision, floor_readings
from evorob.vision.world.camera import Camera

__all__ = ["OURS_CASES", "FreeSpaceConfig", "FreeSpaceNavigator", "arc_free_lengths"]

#: The trail a dead end is reversed out along: a point per this many metres
#: driven, the last this many points, steered at a point this far behind.
_TRAIL_STEP_M = 0.05
_TRAIL_POINTS = 200
_TRAIL_LOOKAHEAD_M = 0.4

#: Our controller's cases: halted (no free arc), slowed by the nearest obstacle,
#: cruising, backing off, turning in place.
OURS_CASES = ("halt", "slow", "cruise", "backoff", "turn")


@dataclass(frozen=True)
class FreeSpaceConfig:
    """Our controller's settings (not in the paper).

    Attributes:
        columns: image columns the perception runs on (the paper's twelve).
        filter_frames: consecutive estimates whose minimum row is used (as the paper's).
        length: robot footprint length along the heading, metres.
        width: robot footprint width, metres.
        camera_forward: camera position ahead of the axle centre, metres.
        margin_m: clearance kept on each side of the footprint, metres (an arc
            whose band of this half width meets a point is blocked there).
        clear_m: a wider clearance each side, metres: arcs are also scored by
            how far this wider band stays free (the robot keeps off obstacles
            where there is room, and still passes gaps only ``margin_m`` wider).
        clear_weight: weight of the wider band's extra free length in the score.
        turn_margin_m: clearance a turn in place keeps between the square's
            corners and any point, metres.
        join_m: adjacent readings closer than this are one surface, metres.
        arcs: candidate arcs (odd: includes straight ahead).
        max_curvature: sharpest candidate arc, 1/m.
        horizon_m: free length counted along an arc, metres.
        max_speed: speed with nothing near, m/s.
        min_speed: slowest forward speed while a free arc exists, m/s.
        slow_m: free length below which the speed falls, metres.
        stop_m: free length below which the arc counts as blocked, metres.
        near_m: footprint clearance below which the speed falls, metres.
        touch_m: footprint clearance at which the robot stops rather than creep, metres.
        max_turn_rate: largest turn rate, rad/s.
        turn_cost: score (metres) lost per 1/m of curvature.
        change_cost: score (metres) lost per 1/m of change from the last arc.
        memory_s: how long points that left the view are remembered, seconds.
        memory_range_m: remembered points farther than this from the robot are dropped.
        memory_cell_m: remembered points are kept one per cell of this size.
        clear_frames: 0: a remembered point back in the camera's view is dropped
            (what the camera sees now replaces it). ``k >= 1``: it is kept, and
            dropped only once this frame's own readings saw floor at its cell in
            ``k`` consecutive frames (or ``memory_s`` after it was last read): one
            missed reading of an obstacle no longer erases it; a false reading is
            cleared by ``k`` frames that see the floor there.
        bump_memory_s: how long a contact point the bumper reported is remembered, seconds.
        blocked_s: seconds with no free arc before recovering.
        backoff_s: seconds of reversing in a recovery.
        backoff_speed: reversing speed, m/s.
        turn_rate: turn rate in place, rad/s.
        resume_m: free length an arc needs to end the turn in place, metres.
        max_turn_s: longest turn in place before backing off again, seconds.
        escape_m: 0: when a turn in place is known free neither way and its three
            short back-offs are spent, the robot turns the way clear of the points
            it has (into floor it never saw). ``> 0``: it reverses instead along
            its own trail (the floor its body covered, steered onto it as a pure
            pursuit), until a quarter turn either way is known free, for at most
            this many metres before that fallback: a dead end too narrow to turn
            in is left the way the robot came. The turn that follows then ends
            only a quarter turn or more from the heading it reversed along (not
            back into the dead end). Reversing out stops too where the strip
            behind the rear is neither known free nor on the trail (the body's
            own path, remembered while the trail lasts, longer than
            ``free_memory_s``), metres.
        creep_after_s: after this many seconds of one turn in place, an arc with
            only ``creep_m`` of free length also ends the turn (the robot then
            drives it slowly, at the speed its free length allows, no less than
            ``min_speed``; the nearest-obstacle limit still stops it), seconds;
            0 turns this off.
        creep_m: free length that ends a turn longer than ``creep_after_s``, metres.
        known_free: back off and turn in place only into known-free floor (what
            the body covered or the camera saw as floor, see ``free_memory_s``),
            not into what the robot never saw; when no move is known free it
            falls back to the remembered points alone.
        free_cell_m: cell side of the known-free floor, metres.
        known_near_m: swept floor within this distance of a seen or remembered
            point counts as known, metres (the floor just short of a reading is
            never marked free, and the point itself is what the turn is checked
            against).
        free_memory_s: how long known-free floor is remembered, seconds.
        free_range_m: the camera's floor counts as seen up to this distance, metres.
        person_margin_m: extra clearance each side around a **moving** obstacle,
            metres: a point that stands where the camera saw floor before (a
            person walked in) blocks arcs with a band this much wider.
        moving_memory_s: how long a moving point keeps its wider clearance, seconds.
        moving_frames: a point found moved in gets the wider clearance only once
            readings stood within ``moving_match_m`` of it in each of the next
            ``moving_frames - 1`` frames: a person stays, a reading that flickers
            onto seen floor for one frame does not (1: at once).
        moving_match_m: how far a later reading may lie from the moved-in point
            and still confirm it, metres.
    """

    columns: int = 12
    filter_frames: int = 2
    length: float = 0.75
    width: float = 0.75
    camera_forward: float = 0.3
    margin_m: float = 0.1
    clear_m: float = 0.3
    clear_weight: float = 0.5
    turn_margin_m: float = 0.08
    join_m: float = 0.6
    arcs: int = 31
    max_curvature: float = 1.5
    horizon_m: float = 3.0
    max_speed: float = 0.4
    min_speed: float = 0.08
    slow_m: float = 1.5
    stop_m: float = 0.2
    near_m: float = 0.35
    touch_m: float = 0.08
    max_turn_rate: float = 0.9
    turn_cost: float = 0.35
    change_cost: float = 0.25
    memory_s: float = 6.0
    memory_range_m: float = 2.0
    memory_cell_m: float = 0.04
    clear_frames: int = 0
    bump_memory_s: float = 30.0
    blocked_s: float = 1.0
    backoff_s: float = 1.0
    backoff_speed: float = 0.15
    turn_rate: float = 0.6
    resume_m: float = 1.0
    max_turn_s: float = 12.0
    escape_m: float = 0.0
    creep_after_s: float = 0.0
    creep_m: float = 0.4
    known_free: bool = True
    free_cell_m: float = 0.05
    known_near_m: float = 0.2
    free_memory_s: float = 20.0
    free_range_m: float = 2.0
    person_margin_m: float = 0.15
    moving_memory_s: float = 1.0
    moving_frames: int = 1
    moving_match_m: float = 0.15

    def __post_init__(self) -> None:
        if self.columns < 2:
            raise ConfigError(f"ours.columns: need at least 2, got {self.columns}")
        if self.moving_frames < 1:
            raise ConfigError(f"ours.moving_frames: need at least 1, got {self.moving_frames}")
        if self.clear_frames < 0:
            raise ConfigError(f"ours.clear_frames: must be >= 0, got {self.clear_frames}")
        if self.filter_frames < 1:
            raise ConfigError(f"ours.filter_frames: need at least 1, got {self.filter_frames}")
        if self.arcs < 1 or self.arcs % 2 == 0:
            raise ConfigError(f"ours.arcs: need an odd count, got {self.arcs}")
        for name in (
            "length",
            "width",
            "horizon_m",
            "max_speed",
            "slow_m",
            "max_turn_rate",
            "turn_rate",
            "memory_cell_m",
            "free_cell_m",
            "free_range_m",
        ):
            if getattr(self, name) <= 0:
                raise ConfigError(f"ours.{name}: must be positive, got {getattr(self, name)}")
        if self.max_curvature < 0 or self.max_curvature * (self.width / 2 + self.margin_m) >= 1:
            raise ConfigError(
                "ours.max_curvature: the sharpest arc's radius must exceed half the "
                f"swept width, got {self.max_curvature}"
            )
        if not 0 <= self.min_speed <= self.max_speed:
            raise ConfigError(f"ours.min_speed: must lie in [0, max_speed], got {self.min_speed}")
        for name in (
            "margin_m",
            "clear_m",
            "clear_weight",
            "turn_margin_m",
            "touch_m",
            "person_margin_m",
            "known_near_m",
            "free_memory_s",
            "moving_memory_s",
            "creep_after_s",
            "moving_match_m",
            "escape_m",
        ):
            if getattr(self, name) < 0:
                raise ConfigError(f"ours.{name}: must be >= 0, got {getattr(self, name)}")
        if not 0 <= self.stop_m < self.slow_m:
            raise ConfigError(f"ours.stop_m: must lie in [0, slow_m), got {self.stop_m}")
        if self.creep_after_s > 0 and not self.stop_m < self.creep_m <= self.resume_m:
            raise ConfigError(f"ours.creep_m: must lie in (stop_m, resume_m], got {self.creep_m}")


def arc_free_lengths(
    points: np.ndarray,
    curvatures: np.ndarray,
    half_width: float,
    length: float,
    horizon: float,
    body_half_width: float | None = None,
) -> np.ndarray:
    """How far the footprint's front can travel along each arc before meeting a point.

    The footprint sweeps a band of ``half_width`` about the arc through the
    axle centre; a point blocks an arc when it lies in the band ahead of the
    footprint's rear. A point beside the body (between its rear and front)
    leaves no free length at all.

    Args:
        points: ``(m, 2)`` obstacle points ``(x forward, y left)`` in the robot
            frame (origin at the axle centre), metres.
        curvatures: ``(k,)`` arc curvatures, 1/m, positive to the left.
        half_width: half the swept band's width, metres.
        length: footprint length (the front is ``length / 2`` ahead), metres.
        horizon: longest free length counted, metres.
        body_half_width: half the body's own width: points beside the body (between
            its rear and front) block only within it (default ``half_width``).

    Returns:
        ``(k,)`` float64 free lengths in ``[0, horizon]``.
    """
    curvatures = np.asarray(curvatures, dtype=np.float64).reshape(-1)
    out = np.full(len(curvatures), float(horizon))
    if len(points) == 0:
        return out
    px, py = points[:, 0][None, :], points[:, 1][None, :]
    k = curvatures[:, None]
    straight = np.abs(k) < 1e-6
    ks = np.where(straight, 1.0, k)
    radius = np.abs(1.0 / ks)
    sign = np.sign(ks)
    dist = np.hypot(px, py - 1.0 / ks)
    lat = np.where(straight, py, sign * (radius - dist))
    phi = np.arctan2(px, radius - sign * py)
    along = np.where(straight, px, phi * radius)
    # An arc is followed for at most a half turn (or the horizon).
    limit = np.where(straight[:, 0], horizon, np.minimum(horizon, math.pi * radius[:, 0]))
    out = np.minimum(out, limit)
    front = length / 2
    # Ahead of the front the band (with its margin) counts; beside the body only the
    # body itself: a wall running alongside a few centimetres off does not stop the
    # robot driving along it.
    body = body_half_width if body_half_width is not None else half_width
    block = ((np.abs(lat) < half_width) & (along > front)) | (
        (np.abs(lat) < body) & (along > -front)
    )
    free = np.where(block, np.maximum(along - front, 0.0), np.inf)
    return np.minimum(out, free.min(axis=1))


def _in_sorted(sorted_keys: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Whether each of ``q`` is one of ``sorted_keys`` (ascending, unique int64 cell keys)."""
    if len(sorted_keys) == 0 or len(q) == 0:
        return np.zeros(len(q), bool)
    i = np.clip(np.searchsorted(sorted_keys, q), 0, len(sorted_keys) - 1)
    return sorted_keys[i] == q


def _rotation_clear(
    points: np.ndarray, angle: float, length: float, width: float, margin: float = 0.02
) -> bool:
    """Whether turning in place by ``angle`` (radians, left positive) keeps points out of the body."""
    if len(points) == 0:
        return True
    for a in np.linspace(angle / 4, angle, 4):
        # The points as the turned robot sees them.
        c, s = math.cos(-a), math.sin(-a)
        p = points @ np.array([[c, s], [-s, c]])
        inside = (np.abs(p[:, 0]) < length / 2 + margin) & (np.abs(p[:, 1]) < width / 2 + margin)
        if inside.any():
            return False
    return True


def _rectangle_clearance(points: np.ndarray, length: float, width: float) -> float:
    """Distance from the footprint rectangle (robot frame) to the nearest point (inf: none)."""
    if len(points) == 0:
        return math.inf
    dx = np.maximum(np.abs(points[:, 0]) - length / 2, 0.0)
    dy = np.maximum(np.abs(points[:, 1]) - width / 2, 0.0)
    return float(np.hypot(dx, dy).min())


@dataclass
class FreeSpaceNavigator:
    """Our controller, with its filter, memory and recovery state.

    Args:
        camera: the camera model (pitch and height matter).
        config: the settings.
        columns: ``(n,)`` columns the perception runs on; by default
            ``config.columns`` evenly spaced columns.

    Raises:
        ValueError: ``columns`` has the wrong count or lies outside the image.
    """

    camera: Camera
    config: FreeSpaceConfig = field(default_factory=FreeSpaceConfig)
    columns: np.ndarray | None = None
    cases: tuple[str, ...] = OURS_CASES
    _history: deque = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if self.columns is None:
            self.columns = even_columns(self.camera.width, self.config.columns)
        self.columns = np.asarray(self.columns, dtype=np.int64)
        if len(self.columns) != self.config.columns:
            raise ValueError(f"{len(self.columns)} columns, config says {self.config.columns}")
        if self.columns.min() < 0 or self.columns.max() >= self.camera.width:
            raise ValueError(f"columns must lie in 0..{self.camera.width - 1}")
        c = self.config
        self.curvatures = np.linspace(-c.max_curvature, c.max_curvature, c.arcs)
        # The camera's view: half the horizontal field of view, and the bottom row's reach.
        self._half_fov = math.radians(self.camera.hfov_deg) / 2
        self._near_view = float(self.camera.row_to_distance(self.camera.height - 1))
        # An image row sees the floor at one distance ahead; a column sees a floor line
        # (through the point below the camera only for the centre column): y = a + b x.
        near_row, far_row = self.camera.height - 1.0, float(self.camera.distance_to_row(3.0))
        lo = floor_readings(np.full(len(self.columns), near_row - 0.5), self.columns, self.camera)
        hi = floor_readings(np.full(len(self.columns), far_row - 0.5), self.columns, self.camera)
        self._col_slope = (hi[:, 1] - lo[:, 1]) / (hi[:, 0] - lo[:, 0])
        self._col_y0 = lo[:, 1] - self._col_slope * lo[:, 0]
        self._near_x = float(lo[:, 0].max())
        # The body's own floor, sampled (what the trail marks as known free).
        step = c.free_cell_m / 2
        gx, gy = np.meshgrid(
            np.arange(-c.length / 2, c.length / 2 + 1e-9, step),
            np.arange(-c.width / 2, c.width / 2 + 1e-9, step),
        )
        self._body = np.column_stack([gx.ravel(), gy.ravel()])
        # The outline of the footprint with its turn clearance (a turn in place sweeps it).
        hx, hy = c.length / 2 + c.turn_margin_m, c.width / 2 + c.turn_margin_m
        u = np.arange(-1.0, 1.0, c.free_cell_m / max(hx, hy))
        self._outline = np.concatenate(
            [
                np.column_stack([hx * u, np.full(len(u), hy)]),
                np.column_stack([hx * u, np.full(len(u), -hy)]),
                np.column_stack([np.full(len(u), hx), hy * u]),
                np.column_stack([np.full(len(u), -hx), hy * u]),
            ]
        )
        self._history = deque(maxlen=c.filter_frames)
        self.reset()

    def reset(self) -> None:
        """Forget earlier frames, the memory and any recovery."""
        self._history.clear()
        self._memory = np.zeros((0, 2))
        self._memory_t = np.zeros(0)
        self._memory_miss = np.zeros(0, np.int64)
        self._free_now = np.zeros(0, np.int64)
        self._t = 0.0
        self._kappa = 0.0
        self._mode = "drive"
        self._mode_s = 0.0
        self._blocked_s = 0.0
        self._turn_side = 1.0
        self._side_fixed = False
        self._turn_backoffs = 0
        self._escape_from: np.ndarray | None = None  # reversing out: where, last step
        self._escaped_m = 0.0  # reversed out since the robot last drove
        self._trail: deque = deque(maxlen=_TRAIL_POINTS)  # forward path, world frame
        self._escape_yaw: float | None = None  # heading reversed along: not to resume on
        self._last_points = np.zeros((0, 2))
        self._pose = np.zeros(3)
        self._bumps = np.zeros((0, 2))
        self._bumps_t = np.zeros(0)
        self._stuck = 0
        self._free_keys = np.zeros(0, np.int64)
        self._free_t = np.zeros(0)
        self._moving = np.zeros((0, 2))
        self._moved = np.zeros((0, 2))
        self._moved_t = np.zeros(0)
        self._pending: list[np.ndarray] = []

    def bump(self, touch: np.ndarray | None = None) -> None:
        """A bumper fired: back off, then turn away (``touch``: robot-frame contact point).

        The contact point is remembered as an obstacle for ``bump_memory_s``,
        in view or not: what the camera missed (a chair's legs under its seat)
        the bumper found.
        """
        self._mode, self._mode_s = "backoff", 0.0
        self._blocked_s = 0.0
        self._end_escape()
        if touch is not None:
            x, y, yaw = self._pose
            c, s_ = math.cos(yaw), math.sin(yaw)
            ring = np.array([[0.0, 0.0], [0.04, 0.0], [-0.04, 0.0], [0.0, 0.04], [0.0, -0.04]])
            local = np.asarray(touch, dtype=np.float64)[:2] + ring
            world = local @ np.array([[c, s_], [-s_, c]]) + (x, y)
            self._bumps = np.concatenate([self._bumps, world])
            self._bumps_t = np.concatenate([self._bumps_t, np.full(len(world), self._t)])
        if touch is not None:
            # Turn away from the touched side when it is clear which one that is.
            if abs(float(touch[1])) > 0.05:
                self._turn_side = -math.copysign(1.0, float(touch[1]))
                self._side_fixed = True
                return
        self._side_fixed = False

    def after_move(self, touch: np.ndarray | None, moved: float) -> None:
        """What the base's last move did: a contact starts the back-off.

        Args:
            touch: robot-frame contact point, or ``None`` without contact.
            moved: metres driven in the move.
        """
        if touch is None:
            self._stuck = 0
            return
        if self._mode == "backoff" and moved == 0.0:
            # Backing off is blocked too: turn in place instead, the other way if that
            # stays blocked.
            self._stuck += 1
            self._mode_s = self.config.backoff_s
            if self._escape_from is not None:
                # Reversing out met something: no more of it until the robot drives.
                self._escape_from, self._escaped_m = None, self.config.escape_m
            if self._stuck > 3:
                self._turn_side, self._stuck = -self._turn_side, 0
            return
        self.bump(touch)

    def filtered(self, rows: np.ndarray) -> np.ndarray:
        """The minimum row over the last ``filter_frames`` frames (as the paper's filter)."""
        rows = np.asarray(rows, dtype=np.float64).reshape(-1)
        if len(rows) != len(self.columns):
            raise ValueError(f"{len(rows)} estimates for {len(self.columns)} columns")
        rows = np.where(np.isfinite(rows), rows, -1.0)
        self._history.append(rows)
        return np.min(np.stack(self._history), axis=0)

    def _points(self, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Robot-frame obstacle points of the readings, joined along surfaces."""
        c = self.config
        cam = floor_readings(rows, self.columns, self.camera)
        seen = np.isfinite(cam[:, 0])
        pts = cam.copy()
        pts[:, 0] += c.camera_forward
        out = [pts[seen]]
        for i in range(len(pts) - 1):
            if seen[i] and seen[i + 1]:
                gap = float(np.hypot(*(pts[i + 1] - pts[i])))
                if gap < c.join_m:
                    n = max(int(gap / 0.05), 1)
                    s = np.linspace(0.0, 1.0, n + 1)[1:-1, None]
                    out.append(pts[i] + s * (pts[i + 1] - pts[i]))
        return np.concatenate(out) if out else np.zeros((0, 2)), cam

    def _in_view(self, robot_pts: np.ndarray) -> np.ndarray:
        """Whether robot-frame points lie where the camera sees the floor now."""
        x = robot_pts[:, 0] - self.config.camera_forward
        y = robot_pts[:, 1]
        bearing = np.abs(np.arctan2(y, x))
        return (x > 0) & (bearing < self._half_fov - 0.03) & (np.hypot(x, y) > self._near_view)

    def _remember(self, pose: np.ndarray, current: np.ndarray, dt: float) -> np.ndarray:
        """Update the memory and return all points (current + remembered) in the robot frame."""
        c = self.config
        x, y, yaw = (float(v) for v in pose)
        cy, sy = math.cos(yaw), math.sin(yaw)
        rot = np.array([[cy, -sy], [sy, cy]])
        keep = self._t - self._memory_t <= c.memory_s
        mem_world, mem_t = self._memory[keep], self._memory_t[keep]
        mem_miss = self._memory_miss[keep]
        mem_robot = (mem_world - (x, y)) @ rot
        in_view = self._in_view(mem_robot)
        if c.clear_frames > 0:
            # In view, a point stays until the floor was seen at it in clear_frames
            # consecutive frames (the count restarts when a frame does not see floor there).
            seen_free = in_view & self._is_free_now(mem_world)
            mem_miss = np.where(seen_free, mem_miss + 1, 0)
            gone = mem_miss >= c.clear_frames
        else:
            gone = in_view
        stay = ~gone & (np.hypot(*mem_robot.T) <= c.memory_range_m + c.length)
        mem_world, mem_t, mem_robot = mem_world[stay], mem_t[stay], mem_robot[stay]
        mem_miss = mem_miss[stay]
        # Current points near the robot join the memory (one per cell; newest time wins).
        near = (
            current[np.hypot(*current.T) <= c.memory_range_m + c.length]
            if len(current)
            else current
        )
        new_world = near @ rot.T + (x, y)
        allw = np.concatenate([mem_world, new_world])
        allt = np.concatenate([mem_t, np.full(len(new_world), self._t)])
        allm = np.concatenate([mem_miss, np.zeros(len(new_world), np.int64)])
        if len(allw):
            cells = np.floor(allw / c.memory_cell_m).astype(np.int64)
            order = np.argsort(-allt, kind="stable")
            _, first = np.unique(cells[order], axis=0, return_index=True)
            pick = order[first]
            allw, allt, allm = allw[pick], allt[pick], allm[pick]
        self._memory, self._memory_t, self._memory_miss = allw, allt, allm
        return np.concatenate([current, mem_robot]) if len(mem_robot) else current

    def _is_free_now(self, world_pts: np.ndarray) -> np.ndarray:
        """Whether world points lie on floor this frame's own readings saw (or the body covers)."""
        return _in_sorted(self._free_now, self._keys(world_pts))

    def _to_robot(self, world_pts: np.ndarray) -> np.ndarray:
        """World-frame points in the robot frame at the current pose (``_to_world``'s inverse)."""
        cy, sy = math.cos(self._pose[2]), math.sin(self._pose[2])
        return (world_pts - self._pose[:2]) @ np.array([[cy, -sy], [sy, cy]])

    def _to_world(self, robot_pts: np.ndarray) -> np.ndarray:
        x, y, yaw = (float(v) for v in self._pose)
        cy, sy = math.cos(yaw), math.sin(yaw)
        return robot_pts @ np.array([[cy, sy], [-sy, cy]]) + (x, y)

    def _keys(self, world_pts: np.ndarray) -> np.ndarray:
        """One int64 key per known-free cell of world points."""
        cells = np.floor(world_pts / self.config.free_cell_m).astype(np.int64) + (1 << 20)
        return cells[:, 0] * (1 << 21) + cells[:, 1]

    def _known(self, robot_pts: np.ndarray) -> np.ndarray:
        """Whether robot-frame points lie on known-free floor."""
        if len(self._free_keys) == 0 or len(robot_pts) == 0:
            return np.zeros(len(robot_pts), bool)
        return _in_sorted(self._free_keys, self._keys(self._to_world(robot_pts)))

    def _update_free(self, current: np.ndarray, cam: np.ndarray) -> None:
        """Known-free floor: the body's own cells, and what the camera sees as floor.

        The floor between two adjacent columns counts as seen from the bottom
        row up to a little short of the nearer of their readings (an image row
        sees the floor at one distance ahead; ``free_range_m`` for no reading);
        cells where a point stands now are no longer free.
        """
        c = self.config
        ahead = np.where(np.isfinite(cam[:, 0]), cam[:, 0], np.inf)
        ahead = np.minimum(ahead, c.free_range_m)
        parts = [self._body]
        step = c.free_cell_m / 2
        for i in range(len(ahead) - 1):
            reach = min(ahead[i], ahead[i + 1])
            reach = reach - 0.1 - 0.05 * reach
            if reach <= self._near_x:
                continue
            xs = np.arange(self._near_x, reach, step)
            ya = self._col_y0[i] + self._col_slope[i] * xs
            yb = self._col_y0[i + 1] + self._col_slope[i + 1] * xs
            n = max(2, int(np.max(np.abs(ya - yb)) / step) + 2)
            u = np.linspace(0.0, 1.0, n)[:, None]
            ys = ya[None, :] + u * (yb - ya)[None, :]
            parts.append(
                np.column_stack(
                    [np.broadcast_to(xs, ys.shape).ravel() + c.camera_forward, ys.ravel()]
                )
            )
        keys = self._keys(self._to_world(np.concatenate(parts)))
        occupied = self._keys(self._to_world(current)) if len(current) else None
        if c.clear_frames > 0:
            # This frame's own free floor (what clears a remembered point, see clear_frames).
            now_keys = np.unique(keys)
            if occupied is not None:
                now_keys = now_keys[~np.isin(now_keys, occupied)]
            self._free_now = now_keys
        keep = self._t - self._free_t <= c.free_memory_s
        allk = np.concatenate([self._free_keys[keep], keys])
        allt = np.concatenate([self._free_t[keep], np.full(len(keys), self._t)])
        order = np.argsort(-allt, kind="stable")
        allk, first = np.unique(allk[order], return_index=True)
        allt = allt[order][first]
        if occupied is not None:
            gone = np.isin(allk, occupied)
            allk, allt = allk[~gone], allt[~gone]
        # Cells far from the robot are dropped.
        cx = ((allk >> 21) - (1 << 20) + 0.5) * c.free_cell_m - self._pose[0]
        cy = ((allk & ((1 << 21) - 1)) - (1 << 20) + 0.5) * c.free_cell_m - self._pose[1]
        near = np.hypot(cx, cy) <= c.free_range_m + c.length
        self._free_keys, self._free_t = allk[near], allt[near]

    def _rear_known(self, depth: float = 0.1, on_trail: bool = False) -> bool:
        """Whether the strip ``depth`` metres behind the rear is known-free floor.

        With ``on_trail``, floor within half the body's width of the trail (where
        the body's centre went) counts as known too.
        """
        c = self.config
        if not c.known_free:
            return True
        step = c.free_cell_m / 2
        gx, gy = np.meshgrid(
            np.arange(-c.length / 2 - depth, -c.length / 2, step),
            np.arange(-c.width / 2 + 0.02, c.width / 2 - 0.02 + 1e-9, step),
        )
        strip = np.column_stack([gx.ravel(), gy.ravel()])
        known = self._known(strip)
        if on_trail and self._trail and not known.all():
            trail = np.asarray(self._trail)
            rest = self._to_world(strip[~known])
            d2 = ((rest[:, None, :] - trail[None, :, :]) ** 2).sum(axis=2).min(axis=1)
            known[~known] = d2 <= (c.width / 2) ** 2
        return bool(known.mean() >= 0.95) if len(known) else True

    def _turn_known(self, angle: float, points: np.ndarray | None = None) -> float:
        """Share of the floor a turn in place by ``angle`` sweeps that is known.

        Known: free floor, or within ``known_near_m`` of one of ``points``.
        """
        pts = []
        for a in np.linspace(angle / 4, angle, 4):
            c_, s_ = math.cos(a), math.sin(a)
            pts.append(self._outline @ np.array([[c_, s_], [-s_, c_]]))
        p = np.concatenate(pts)
        c = self.config
        swept = (np.abs(p[:, 0]) > c.length / 2) | (np.abs(p[:, 1]) > c.width / 2)
        p = p[swept]
        known = self._known(p)
        if points is not None and len(points) and c.known_near_m > 0 and not known.all():
            rest = p[~known]
            d2 = ((rest[:, None, :] - points[None, :, :]) ** 2).sum(axis=2).min(axis=1)
            known[~known] = d2 <= c.known_near_m**2
        return float(known.mean()) if len(known) else 1.0

    def _turn_ok(self, points: np.ndarray, side: float, angle: float = 0.25) -> bool:
        """A turn in place by ``angle`` towards ``side``: clear of points, over known-free floor."""
        c = self.config
        if not _rotation_clear(points, side * angle, c.length, c.width, c.turn_margin_m):
            return False
        return not c.known_free or self._turn_known(side * angle, points) >= 0.95

    def step(self, rows: np.ndarray, pose: np.ndarray, dt: float) -> Decision:
        """Filter one frame's estimates and decide.

        Args:
            rows: ``(n,)`` estimated rows for :attr:`columns`.
            pose: ``(3,)`` the robot's odometry pose ``(x, y, yaw)``, metres and radians.
            dt: seconds since the last step.

        Returns:
            The decision (case one of :data:`OURS_CASES`).
        """
        c = self.config
        self._t += dt
        raw = np.where(np.isfinite(np.asarray(rows, dtype=np.float64)), rows, -1.0)
        rows = self.filtered(rows)
        current, cam_points = self._points(rows)
        self._pose = np.asarray(pose, dtype=np.float64).copy()
        if c.escape_m > 0 and self._mode == "drive":
            if not self._trail or np.hypot(*(self._pose[:2] - self._trail[-1])) >= _TRAIL_STEP_M:
                self._trail.append(self._pose[:2].copy())
        # This frame's own readings (the filter mixes in the last frame's, seen from
        # another pose) decide what is floor and what moved.
        now, cam_now = self._points(raw)
        # A point where the camera saw floor before, on both sides of the point's cell
        # along the ray (a wall's foot shares a cell with the floor before it; the cell
        # behind it is wall): something moved in (a person).
        moving = np.zeros(len(now), bool)
        if len(now):
            ray = now - (c.camera_forward, 0.0)
            ray /= np.maximum(np.hypot(*ray.T), 1e-9)[:, None]
            moving = self._known(now) & self._known(now + 1.5 * c.free_cell_m * ray)
        found = self._to_world(now[moving])
        if c.moving_frames > 1:
            # A point found moved in counts once readings stood within moving_match_m
            # of it in each of the next moving_frames - 1 frames (a person stays; a
            # reading that flickers onto seen floor for a frame does not).
            seen_now = self._to_world(now)
            kept = []
            for cand in self._pending:
                if len(cand) and len(seen_now):
                    d2 = ((cand[:, None, :] - seen_now[None, :, :]) ** 2).sum(axis=2)
                    cand = cand[d2.min(axis=1) <= c.moving_match_m**2]
                else:
                    cand = cand[:0]
                kept.append(cand)
            kept.append(found)
            found = kept.pop(0) if len(kept) == c.moving_frames else np.zeros((0, 2))
            self._pending = kept
        keep = self._t - self._moved_t <= c.moving_memory_s
        self._moved = np.concatenate([self._moved[keep], found])
        self._moved_t = np.concatenate([self._moved_t[keep], np.full(len(found), self._t)])
        self._moving = self._to_robot(self._moved)
        self._update_free(now, cam_now)
        points = self._remember(self._pose, current, dt)
        keep = self._t - self._bumps_t <= c.bump_memory_s
        self._bumps, self._bumps_t = self._bumps[keep], self._bumps_t[keep]
        if len(self._bumps):
            points = np.concatenate([points, self._to_robot(self._bumps)])
        self._last_points = points
        half = c.width / 2 + c.margin_m
        free = arc_free_lengths(
            points, self.curvatures, half, c.length, c.horizon_m, c.width / 2 + 0.01
        )
        wider = c.person_margin_m > 0 and len(self._moving) > 0
        if wider:
            free = np.minimum(
                free,
                arc_free_lengths(
                    self._moving,
                    self.curvatures,
                    half + c.person_margin_m,
                    c.length,
                    c.horizon_m,
                    c.width / 2 + 0.01,
                ),
            )
        score = (
            free
            - c.turn_cost * np.abs(self.curvatures)
            - c.change_cost * np.abs(self.curvatures - self._kappa)
        )
        if c.clear_m > c.margin_m:
            wide = arc_free_lengths(
                points,
                self.curvatures,
                c.width / 2 + c.clear_m,
                c.length,
                c.horizon_m,
                c.width / 2 + 0.01,
            )
            if wider:
                wide = np.minimum(
                    wide,
                    arc_free_lengths(
                        self._moving,
                        self.curvatures,
                        c.width / 2 + c.clear_m + c.person_margin_m,
                        c.length,
                        c.horizon_m,
                        c.width / 2 + 0.01,
                    ),
                )
            score = score + c.clear_weight * (wide - free)
        best = int(np.argmax(score))
        best_free = float(free[best])

        def decision(case: str, v: float, w: float) -> Decision:
            return Decision(case, float(v), float(w), rows, cam_points)

        if self._mode == "backoff":
            self._mode_s += dt
            if self._escape_from is not None:
                # Reversing out along the trail until a quarter turn is known free
                # (what the turn after it needs to leave the dead end).
                self._count_escape()
                ok = [
                    sd
                    for sd in (self._turn_side, -self._turn_side)
                    if self._turn_ok(points, sd, math.pi / 2)
                ]
                w = self._trail_turn_rate()
                if (
                    w is not None
                    and not ok
                    and self._escaped_m < c.escape_m
                    and self._rear_free(points, half) > 0.1
                    and self._rear_known(on_trail=True)
                ):
                    return decision("backoff", -c.backoff_speed, w)
                self._escape_from = None
                self._escape_yaw = float(self._pose[2])
                if ok:
                    self._turn_side, self._side_fixed = ok[0], True
            elif (
                self._mode_s < c.backoff_s
                and self._rear_free(points, half) > 0.1
                and self._rear_known()
            ):
                return decision("backoff", -c.backoff_speed, 0.0)
            self._start_turn(free)
        if self._mode == "turn":
            self._mode_s += dt
            ahead = points[points[:, 0] > c.length / 2 - 0.02]
            clear_ahead = _rectangle_clearance(ahead, c.length, c.width) >= 2 * c.touch_m
            # A turn that found no arc with resume_m free for creep_after_s settles
            # for a shorter one (crept along at min_speed) rather than turning on.
            creep = 0 < c.creep_after_s <= self._mode_s
            resume = c.creep_m if creep else c.resume_m
            if self._escape_yaw is not None:
                # Out of a dead end backwards: not back into it.
                turned = abs(math.remainder(float(self._pose[2]) - self._escape_yaw, math.tau))
                clear_ahead = clear_ahead and turned >= math.pi / 2
            if best_free >= resume and clear_ahead:
                self._mode, self._blocked_s, self._turn_backoffs = "drive", 0.0, 0
                self._escaped_m, self._escape_yaw = 0.0, None
            elif self._mode_s > c.max_turn_s:
                self._mode, self._mode_s = "backoff", 0.0
                return decision("backoff", -c.backoff_speed, 0.0)
            else:
                # The square's corners sweep a circle: turn only the way that is clear,
                # and back off first when neither is (and the rear is free).
                # Neither the points nor unseen floor may lie in the swept circle.
                side = self._turn_side
                m = c.turn_margin_m
                if not self._turn_ok(points, side):
                    if self._turn_ok(points, -side):
                        self._turn_side = -side
                    elif (
                        self._turn_backoffs < 3
                        and self._rear_free(points, half) > 0.1
                        and self._rear_known()
                    ):
                        self._turn_backoffs += 1
                        self._mode, self._mode_s = "backoff", c.backoff_s / 2
                        self._side_fixed = True
                        return decision("backoff", -c.backoff_speed, 0.0)
                    elif (
                        self._escaped_m < c.escape_m
                        and self._rear_free(points, half) > 0.1
                        and self._rear_known(on_trail=True)
                        and (w := self._trail_turn_rate()) is not None
                    ):
                        # The short back-offs did not make room: reverse out the way
                        # it came (its own trail) rather than turn into unseen floor.
                        self._mode, self._mode_s = "backoff", 0.0
                        self._escape_from = self._pose[:2].copy()
                        return decision("backoff", -c.backoff_speed, w)
                    else:
                        # Nothing is known free: the way clear of points, the better known.
                        clear = [
                            sd
                            for sd in (side, -side)
                            if _rotation_clear(points, sd * 0.25, c.length, c.width, m)
                        ]
                        if clear:
                            self._turn_side = max(
                                clear, key=lambda sd: self._turn_known(sd * 0.25, points)
                            )
                return decision("turn", 0.0, self._turn_side * c.turn_rate)

        if best_free <= c.stop_m:
            self._blocked_s += dt
            self._kappa = 0.0
            if self._blocked_s >= c.blocked_s:
                self._side_fixed = False
                self._start_turn(free)
                return decision("turn", 0.0, self._turn_side * c.turn_rate)
            return decision("halt", 0.0, 0.0)
        kappa = float(self.curvatures[best])
        self._kappa = kappa
        v_free = c.max_speed * min(1.0, (best_free - c.stop_m) / (c.slow_m - c.stop_m))
        # The clearance that limits the speed is to what lies ahead of the body's front
        # (what is beside it is the arcs' business: a wall alongside does not slow it).
        ahead = points[points[:, 0] > c.length / 2 - 0.02]
        clearance = _rectangle_clearance(ahead, c.length, c.width)
        v_near = c.max_speed * min(1.0, max(clearance, 0.0) / c.near_m)
        v = min(v_free, v_near)
        if v < c.min_speed:
            if clearance < c.touch_m:
                # Touching distance: creeping on would only press into the obstacle.
                self._blocked_s += dt
                if self._blocked_s >= c.blocked_s:
                    self._start_turn(free)
                    return decision("turn", 0.0, self._turn_side * c.turn_rate)
                return decision("halt", 0.0, 0.0)
            v = c.min_speed
        self._blocked_s = 0.0
        w = float(np.clip(v * kappa, -c.max_turn_rate, c.max_turn_rate))
        case = "cruise" if v >= c.max_speed - 1e-9 else "slow"
        return decision(case, v, w)

    def _count_escape(self) -> None:
        """Add the distance reversed out since the last step to ``_escaped_m``."""
        self._escaped_m += float(np.hypot(*(self._pose[:2] - self._escape_from)))
        self._escape_from = self._pose[:2].copy()

    def _end_escape(self) -> None:
        if self._escape_from is not None:
            self._count_escape()
            self._escape_from = None

    def _trail_turn_rate(self) -> float | None:
        """The turn rate that reverses the robot onto its trail (``None``: no trail left).

        Trail points nearer than the look-ahead are passed (dropped); the arc
        through the next one is driven backwards (pure pursuit: curvature
        ``2 y / d**2`` to a point at ``(x, y)`` in the robot frame, ``d`` away).
        """
        c = self.config
        while self._trail:
            x, y = self._to_robot(self._trail[-1])
            d2 = x * x + y * y
            if d2 >= _TRAIL_LOOKAHEAD_M**2 and x < 0:
                kappa = float(np.clip(2 * y / d2, -c.max_curvature, c.max_curvature))
                return float(np.clip(-c.backoff_speed * kappa, -c.max_turn_rate, c.max_turn_rate))
            self._trail.pop()
        return None

    def _rear_free(self, points: np.ndarray, half: float) -> float:
        """How far the robot can back off before its rear meets a remembered point, metres."""
        behind = points[(points[:, 0] < 0) & (np.abs(points[:, 1]) < half)]
        if len(behind) == 0:
            return math.inf
        return float(np.min(-behind[:, 0])) - self.config.length / 2

    def _start_turn(self, free: np.ndarray) -> None:
        """Enter the turn in place, towards the side with the most free space (held until free)."""
        if not self._side_fixed:
            n = len(free) // 2
            # Curvatures run right (negative) to left (positive).
            right, left = float(free[:n].sum()), float(free[n + 1 :].sum())
            if abs(left - right) < 1e-6:
                # No arc tells the sides apart: turn away from the nearer remembered points.
                near = self._last_points[np.hypot(*self._last_points.T) < 1.5]
                left, right = -float(np.sum(near[:, 1] > 0)), -float(np.sum(near[:, 1] < 0))
            self._turn_side = 1.0 if left >= right else -1.0
        self._side_fixed = False
        self._mode, self._mode_s = "turn", 0.0

    @property
    def last_points(self) -> np.ndarray:
        """``(m, 2)`` the robot-frame points the last step steered by (seen, remembered, bumped)."""
        return self._last_points.copy()

    @property
    def memory(self) -> np.ndarray:
        """``(m, 2)`` remembered obstacle points, world frame, metres."""
        return self._memory.copy()
