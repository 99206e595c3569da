"""The closed loop: render, perceive, navigate, drive, at 10 Hz.

Each control period (section 2.3 gives the robot's rate as 10 Hz) the camera
frame is rendered from the robot's pose and turned into a camera image by the
sensor model, the perception estimates the twelve columns, the controller
(:mod:`evorob.vision.drive.controllers`: ``martin``, section 2.3 with a
recovery, or ``ours``) decides a speed and a turn rate, and the base drives
for one period: ``kinematic`` (:func:`evorob.vision.drive.robot.advance`, a
footprint test against the occupancy grid) or ``dynamic``
(:class:`evorob.vision.drive.dynamic.DynamicBase`, MuJoCo contacts). Ground
truth needs no image: by default its rows come from ray casts
(:class:`evorob.vision.drive.rays.RayTruth`), so a ground-truth drive renders
nothing.

A drive ends when the robot comes within ``goal_m`` of the end of the run
(time to goal recorded) or at the time limit. Walking people
(:class:`evorob.vision.drive.world.Mover`) move every period.

Metrics (:class:`DriveMetrics`): distance driven, collisions (contact
episodes) and what they touched, collisions per 100 m, mean distance between
collisions (the paper quotes Ratler's "mean distance between failures"),
halts, time, time halted (commanded to stand still), time recovering, how far
along the run the robot got, and whether and when it reached the end.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field

import numpy as np

from evorob.errors import ConfigError
from evorob.evolve.config import Config, preset
from evorob.vision.drive.controllers import (
    ALL_CASES,
    CONTROLLERS,
    MODES,
    RecoveryConfig,
    make_controller,
)
from evorob.vision.drive.dynamic import DynamicBase, DynamicConfig
from evorob.vision.drive.freespace import FreeSpaceConfig
from evorob.vision.drive.navigate import Decision, NavigationConfig
from evorob.vision.drive.perception import Perception
from evorob.vision.drive.robot import (
    RobotConfig,
    advance,
    camera_pose,
    collides,
    footprint_points,
)
from evorob.vision.drive.world import World, WorldConfig
from evorob.vision.world.render import HallwayRenderer
from evorob.vision.world.sensor import SensorModel
from evorob.vision.world.truth import column_truth

__all__ = [
    "BASES",
    "UNSEEN_M",
    "DriveConfig",
    "DriveMetrics",
    "DriveResult",
    "Frame",
    "RecoveryConfig",
    "drive",
]

#: Bases, as ``--base`` takes them.
BASES = ("kinematic", "dynamic")

#: A collision is "unseen" when no point the controller decided by lay this close
#: to the contact (metres): the estimates said floor where the robot touched.
UNSEEN_M = 0.15


@dataclass(frozen=True)
class DriveConfig(Config):
    """A closed-loop drive.

    Attributes:
        minutes: simulated time, minutes.
        control_hz: perception and navigation rate (section 2.4: 10 Hz).
        substeps: integration steps per control period.
        robot: the base and its camera (pitched 39.5 degrees down).
        navigation: the navigation's thresholds (paper values).
        world: how driving worlds are drawn.
        sensor: how a rendered frame becomes a camera image.
        recovery: ``martin``'s backing off after collisions, turning after long halts.
        controller: ``martin`` (section 2.3) or ``ours`` (free-space steering).
        ours: our controller's settings.
        base: ``dynamic`` (MuJoCo rigid body, a collision is a contact; the
            default) or ``kinematic`` (exact arcs and a footprint test: the fast
            option, kept for the ``smoke`` preset and for comparison). The two
            cost about the same per drive (the physics is a small part of a step).
        dynamic: the dynamic base's physics.
        truth: ground truth from ``rays`` (ray casts, no rendering) or
            ``render`` (the segmentation rendering).
        goal_m: the drive ends when the robot comes this close to the run's end, metres.
        start_jitter: the drive seed shifts the start pose by up to this much
            along and across the run (metres) and 0.15 rad in heading.
    """

    minutes: float = 2.0
    control_hz: float = 10.0
    substeps: int = 10
    robot: RobotConfig = field(default_factory=RobotConfig)
    navigation: NavigationConfig = field(default_factory=NavigationConfig)
    world: WorldConfig = field(default_factory=WorldConfig)
    sensor: SensorModel = field(default_factory=SensorModel)
    recovery: RecoveryConfig = field(default_factory=RecoveryConfig)
    controller: str = "ours"
    ours: FreeSpaceConfig = field(default_factory=FreeSpaceConfig)
    base: str = "dynamic"
    dynamic: DynamicConfig = field(default_factory=DynamicConfig)
    truth: str = "rays"
    goal_m: float = 0.5
    start_jitter: float = 0.1

    def __post_init__(self) -> None:
        if self.controller not in CONTROLLERS:
            raise ConfigError(
                f"controller: use one of {', '.join(CONTROLLERS)}, got {self.controller!r}"
            )
        if self.base not in BASES:
            raise ConfigError(f"base: use one of {', '.join(BASES)}, got {self.base!r}")
        if self.truth not in ("rays", "render"):
            raise ConfigError(f"truth: use rays or render, got {self.truth!r}")
        if self.goal_m < 0:
            raise ConfigError(f"goal_m: must be >= 0, got {self.goal_m}")
        if self.minutes <= 0:
            raise ConfigError(f"minutes: must be positive, got {self.minutes}")
        if self.control_hz <= 0:
            raise ConfigError(f"control_hz: must be positive, got {self.control_hz}")
        if self.substeps < 1:
            raise ConfigError(f"substeps: need at least 1, got {self.substeps}")

    @preset
    def paper(cls) -> DriveConfig:
        """Section 2.3's robot and navigation, five minutes a drive."""
        return cls(minutes=5.0)

    @preset
    def quick(cls) -> DriveConfig:
        """Two minutes a drive."""
        return cls(minutes=2.0)

    @preset
    def smoke(cls) -> DriveConfig:
        """A few seconds on the kinematic base, for tests."""
        return cls(minutes=0.15, base="kinematic")


@dataclass(frozen=True)
class Frame:
    """One control period, as handed to a frame hook (for the video).

    Attributes:
        t: time, seconds.
        image: ``(H, W)`` uint8 camera image (zeros when nothing asked for it).
        columns: ``(n,)`` columns.
        estimates: ``(n,)`` the perception's raw estimates.
        truth: ``(n,)`` true rows, or ``None`` when no ground mask was rendered.
        decision: the navigation's decision.
        mode: one of :data:`~evorob.vision.drive.controllers.MODES`.
        collided: a move was stopped by contact in this period.
    """

    t: float
    image: np.ndarray
    columns: np.ndarray
    estimates: np.ndarray
    truth: np.ndarray | None
    decision: Decision
    mode: str
    collided: bool


@dataclass(frozen=True)
class DriveMetrics:
    """How a drive went.

    Attributes:
        distance_m: path length driven (axle centre, reversing included).
        collisions: moves stopped by contact (one per contact episode).
        mean_distance_between_collisions_m: ``distance_m / collisions`` (inf without).
        halts: entries into the near case while driving.
        time_s: simulated time.
        halted_s: time spent in the near case.
        stuck_s: time in contact without moving at all (wedged).
        progress_m: farthest point reached along the hallway's run.
        case_share: share of control periods in each navigation case.
        perception_ms: mean time of one perception call.
        wall_s: wall-clock time of the whole drive.
        collisions_per_100m: ``100 * collisions / distance_m`` (0 without distance).
        recovering_s: time backing off or turning in place after a collision or a block.
        route_m: the run's length, metres.
        reached: whether the robot came within ``goal_m`` of the run's end.
        time_to_goal_s: when it did (``None`` if not).
        touched: collisions by what they touched (``wall``, ``box``, ``chair``, ...).
        controller: the controller's name.
        base: the base's name.
        unseen_collisions: collisions where no obstacle point the controller
            decided by (its estimates' floor points, for ``ours`` with what it
            remembers) lay within :data:`UNSEEN_M` of the contact.
    """

    distance_m: float
    collisions: int
    mean_distance_between_collisions_m: float
    halts: int
    time_s: float
    halted_s: float
    stuck_s: float
    progress_m: float
    case_share: dict[str, float]
    perception_ms: float
    wall_s: float
    collisions_per_100m: float = 0.0
    recovering_s: float = 0.0
    route_m: float = 0.0
    reached: bool = False
    time_to_goal_s: float | None = None
    touched: dict[str, int] = field(default_factory=dict)
    controller: str = "martin"
    base: str = "kinematic"
    unseen_collisions: int = 0

    def to_json(self) -> dict:
        """The metrics as JSON-ready numbers (inf as ``None``)."""
        out = asdict(self)
        for k, v in out.items():
            if isinstance(v, float):
                out[k] = round(v, 4) if math.isfinite(v) else None
        return out


@dataclass(frozen=True)
class DriveResult:
    """A drive's metrics and trace.

    Attributes:
        world: the world driven in.
        perception: the perception's name.
        metrics: the metrics.
        poses: ``(T + 1, 3)`` robot poses ``(x, y, yaw)`` at each period's start and the end.
        cases: ``(T,)`` the navigation case of each period (index into
            :data:`~evorob.vision.drive.controllers.ALL_CASES`).
        modes: ``(T,)`` index into :data:`~evorob.vision.drive.controllers.MODES`.
        collisions: ``(c, 3)`` poses where moves were stopped by contact.
        halts: ``(h, 3)`` poses where the robot entered the near case.
        events: one dict per collision: ``t`` (s), ``x``, ``y`` (the contact, world
            frame), ``kind`` (what it touched), ``mode`` (the controller's mode),
            ``seen_m`` (distance from the contact to the nearest obstacle point
            the controller decided by; ``inf`` without any).
    """

    world: World
    perception: str
    metrics: DriveMetrics
    poses: np.ndarray
    cases: np.ndarray
    modes: np.ndarray
    collisions: np.ndarray
    halts: np.ndarray
    events: tuple[dict, ...] = ()


def drive(
    world: World,
    perception: Perception,
    config: DriveConfig,
    rng: np.random.Generator,
    *,
    frame_hook: Callable[[Frame], None] | None = None,
    progress: Callable[[float, float], None] | None = None,
) -> DriveResult:
    """Drive a robot through a world with a perception and a controller.

    Args:
        world: where to drive (its hallway's camera must be ``config.robot.camera``).
        perception: column estimates from frames; one with ``needs_ground``
            gets each frame's ground mask first (:class:`GroundTruth`), or,
            with ``config.truth == "rays"``, its rows directly
            (``see_rows``).
        config: the drive (controller, base, limits).
        rng: random source of the sensor noise.
        frame_hook: called with every :class:`Frame` (colour and truth are
            rendered for it even when the perception does not need them).
        progress: called as ``progress(simulated_s, total_s)`` each second.

    Returns:
        The drive's metrics and trace.

    Raises:
        ConfigError: the world's camera is not the robot's.
    """
    camera = config.robot.camera
    if world.hallway.camera != camera:
        raise ConfigError("robot.camera: the world was built for another camera")
    started = time.perf_counter()
    controller = make_controller(
        config.controller, camera, config.navigation, config.recovery, config.ours
    )
    columns = controller.columns
    needs_ground = bool(getattr(perception, "needs_ground", False))
    by_rays = needs_ground and config.truth == "rays" and hasattr(perception, "see_rows")
    needs_image = not needs_ground or frame_hook is not None
    needs_render = needs_image or (needs_ground and not by_rays)
    period = 1.0 / config.control_hz
    steps = round(config.minutes * 60.0 * config.control_hz)
    # Moves of a substep are millimetres: the outline is enough to catch a contact.
    body = footprint_points(config.robot, border=True)
    blank = np.zeros((camera.height, camera.width), np.uint8)
    route = world.hallway.plan.route
    arc = route.arclength
    route_m = float(arc[-1])

    pose = np.array(world.start, dtype=np.float64)
    if config.start_jitter > 0:
        # The drive seed moves the start a little (a person puts the robot down), so that
        # drive seeds differ even where the perception is noiseless (ground truth).
        jitter = rng.uniform(-1.0, 1.0, 3) * (config.start_jitter, config.start_jitter, 0.15)
        c, s_ = math.cos(pose[2]), math.sin(pose[2])
        moved_start = pose + np.array(
            [c * jitter[0] - s_ * jitter[1], s_ * jitter[0] + c * jitter[1], jitter[2]]
        )
        if not collides(moved_start, body, world.occupancy):
            pose = moved_start
    wheels = (0.0, 0.0)
    poses, cases, modes = [pose.copy()], [], []
    collision_poses, halt_poses = [], []
    distance = halted = recovering = 0.0
    n_collisions = n_halts = 0
    perception_s = 0.0
    progress_m = 0.0
    stuck = 0.0
    was_near = was_blocked = False
    touched: dict[str, int] = {}
    events: list[dict] = []
    time_to_goal = None
    # Walkers start at a random point of their beat, each way equally likely.
    walked = np.array([rng.uniform(0.0, 4.0 * m.amplitude) for m in world.movers])
    heading = rng.choice([-1.0, 1.0], size=len(world.movers))
    circum = math.hypot(config.robot.length, config.robot.width) / 2
    renderer = rays = base = None
    mover_ids: list[np.ndarray] = []
    try:
        if needs_render:
            renderer = HallwayRenderer(
                world.hallway,
                active_lights=config.world.active_lights,
                shadow_lights=config.world.shadow_lights,
            )
        if by_rays or world.movers:
            from evorob.vision.drive.rays import RayTruth

            rays = RayTruth(world) if by_rays else None
        if config.base == "dynamic":
            base = DynamicBase(
                world, config.robot, config.dynamic, config.world.body_height, tuple(pose)
            )
            pose = base.pose()
            poses = [pose.copy()]
        mover_ids = [np.array(m.parts, dtype=np.intp) for m in world.movers]
        k = 0
        for k in range(steps):
            discs = None
            if world.movers:
                # People walk on unless their next step comes too close to the robot.
                placed, offsets = [], []
                for j, m in enumerate(world.movers):
                    # A walker about to come too close to the robot turns round (or stands).
                    for sign in (heading[j], -heading[j]):
                        x1, y1, _ = m.place(walked[j] + sign * m.speed * period, route)
                        if math.hypot(x1 - pose[0], y1 - pose[1]) > m.radius + circum + m.keep_m:
                            walked[j] += sign * m.speed * period
                            heading[j] = sign
                            break
                    x, y, parts_at = m.place(walked[j], route)
                    x0, y0, _ = m.place(0.0, route)
                    placed.append((x, y, m.radius))
                    offsets.append((x - x0, y - y0))
                    if renderer is not None:
                        renderer.model.geom_pos[mover_ids[j]] = parts_at
                    if rays is not None:
                        rays.move_geoms(mover_ids[j], parts_at)
                discs = np.array(placed)
                if base is not None:
                    base.move_movers(offsets)
            cx, cy, cyaw = camera_pose(pose, config.robot)
            image = blank
            if needs_image:
                image = config.sensor(renderer.render(cx, cy, cyaw), rng)
            truth = None
            if by_rays:
                truth = rays.rows(cx, cy, cyaw, columns)
                perception.see_rows(truth, camera.width, columns)  # type: ignore[attr-defined]
            elif needs_ground or frame_hook is not None:
                ground = renderer.ground_mask(cx, cy, cyaw)
                truth = column_truth(ground)[columns].astype(np.float64)
                if needs_ground:
                    perception.see_ground(ground)  # type: ignore[attr-defined]
            t0 = time.perf_counter()
            estimates = np.asarray(perception(image, columns), dtype=np.float64)
            perception_s += time.perf_counter() - t0
            step = controller.step(estimates, pose, period)
            decision, command, mode = step.decision, step.command, step.mode
            near = decision.case in ("near", "halt")
            if near and not was_near and mode == "drive":
                n_halts += 1
                halt_poses.append(pose.copy())
            if abs(command[0]) < 1e-6 and abs(command[1]) < 1e-6:
                halted += period
            if mode != "drive":
                recovering += period
            was_near = near

            if base is None:
                pose, wheels, moved, touch = advance(
                    pose,
                    wheels,
                    command,
                    period,
                    config.substeps,
                    config.robot,
                    body,
                    world.occupancy,
                    discs,
                )
            else:
                pose, moved, touch = base.advance(command, period)
            distance += moved
            blocked = touch is not None
            if blocked and not was_blocked:
                n_collisions += 1
                collision_poses.append(pose.copy())
                c, s_ = math.cos(pose[2]), math.sin(pose[2])
                at = pose[:2] + np.array(
                    [c * touch[0] - s_ * touch[1], s_ * touch[0] + c * touch[1]]
                )
                kind = "person" if _near_disc(at, discs) else world.kind_at(at)
                touched[kind] = touched.get(kind, 0) + 1
                pts = controller.obstacle_points()
                seen = (
                    float(np.min(np.hypot(*(pts - np.asarray(touch)[:2]).T)))
                    if len(pts)
                    else math.inf
                )
                events.append(
                    {"t": round(k * period, 2), "x": float(at[0]), "y": float(at[1]),
                     "kind": kind, "mode": mode, "seen_m": seen}
                )  # fmt: skip
            if blocked and moved < 1e-4:
                stuck += period
            controller.after_move(touch, moved, period)
            was_blocked = blocked

            i = int(np.argmin(np.linalg.norm(route.points - pose[:2], axis=1)))
            progress_m = max(progress_m, float(arc[i]))
            if frame_hook is not None:
                frame_hook(
                    Frame(k * period, image, columns, estimates, truth, decision, mode, blocked)
                )
            poses.append(pose.copy())
            cases.append(ALL_CASES.index(decision.case))
            modes.append(MODES.index(mode))
            if progress is not None and (k + 1) % round(config.control_hz) == 0:
                progress((k + 1) * period, steps * period)
            if progress_m >= route_m - config.goal_m:
                time_to_goal = (k + 1) * period
                break
    finally:
        if renderer is not None:
            renderer.close()
    n = len(cases)
    case_arr = np.array(cases, np.int8)
    share = {c: float(np.mean(case_arr == i)) if n else 0.0 for i, c in enumerate(ALL_CASES)}
    share = {c: v for c, v in share.items() if c in controller.cases}
    metrics = DriveMetrics(
        distance_m=distance,
        collisions=n_collisions,
        mean_distance_between_collisions_m=distance / n_collisions if n_collisions else math.inf,
        halts=n_halts,
        time_s=n * period,
        halted_s=halted,
        stuck_s=stuck,
        progress_m=progress_m,
        case_share=share,
        perception_ms=1e3 * perception_s / max(n, 1),
        wall_s=time.perf_counter() - started,
        collisions_per_100m=100.0 * n_collisions / distance if distance > 0 else 0.0,
        recovering_s=recovering,
        route_m=route_m,
        reached=time_to_goal is not None,
        time_to_goal_s=time_to_goal,
        touched=touched,
        controller=controller.name,
        base=config.base,
        unseen_collisions=sum(1 for e in events if e["seen_m"] > UNSEEN_M),
    )
    return DriveResult(
        world,
        str(getattr(perception, "name", type(perception).__name__)),
        metrics,
        np.array(poses),
        case_arr,
        np.array(modes, np.int8),
        np.array(collision_poses).reshape(-1, 3),
        np.array(halt_poses).reshape(-1, 3),
        tuple(events),
    )


def _near_disc(xy: np.ndarray, discs: np.ndarray | None, tolerance: float = 0.1) -> bool:
    """Whether a contact point lies at a walking person's disc."""
    if discs is None or not len(discs):
        return False
    d = np.hypot(discs[:, 0] - xy[0], discs[:, 1] - xy[1]) - discs[:, 2]
    return bool(np.min(d) < tolerance)
