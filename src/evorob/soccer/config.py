"""Settings of the soccer experiment: field, robot, cameras, modules, GA, fitness.

The ``paper`` preset holds the values of Uchibe, Yanase and Asada where the
paper gives them (population 50, 30 trials per individual, tournament of 10,
p = 0.4 / 0.8 and t_p = 150 steps for the modules, one step = 33 ms, the
RoboCup middle-size field of 1997-98). Where the paper is silent the value is
ours and the field's docstring says so; ``docs/soccer.md`` lists them all.

Coordinates: metres, origin at the centre of the field, x along the field
towards the opponent goal (at ``x = +length / 2``), y to the left, headings in
radians counter-clockwise from +x.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Literal

from evorob.errors import ConfigError
from evorob.evolve.config import Config, preset

__all__ = [
    "CONDITIONS",
    "BallConfig",
    "CameraConfig",
    "EvolutionConfig",
    "FieldConfig",
    "FitnessConfig",
    "GenomeConfig",
    "KeeperConfig",
    "ModuleConfig",
    "RobotConfig",
    "ShowcaseConfig",
    "SoccerConfig",
    "TrialConfig",
]

Condition = Literal["none", "termination", "activation", "proposed"]

#: The four experiments of section 5, in the paper's order.
CONDITIONS: tuple[str, ...] = ("none", "termination", "activation", "proposed")


def _positive(name: str, *values: float) -> None:
    for value in values:
        if not value > 0:
            raise ConfigError(f"{name}: must be > 0, got {value!r}")


@dataclass(frozen=True)
class FieldConfig:
    """The field: RoboCup middle-size league 1997-98 (DESIGN.md, section 4.1).

    Attributes:
        length: goal line to goal line, metres.
        width: side wall to side wall, metres.
        goal_width: opening between the posts, metres.
        goal_height: height of the goal (where the cameras see its centre), metres.
        wall_restitution: ball speed kept normal to a wall or post after a rebound (ours).
        wall_friction: Coulomb friction between ball and wall or post (ours).
    """

    length: float = 8.22
    width: float = 4.575
    goal_width: float = 1.5
    goal_height: float = 0.5
    wall_restitution: float = 0.6
    wall_friction: float = 0.3

    def __post_init__(self) -> None:
        _positive("field", self.length, self.width, self.goal_width, self.goal_height)
        if self.wall_friction < 0:
            raise ConfigError("field.wall_friction: must be >= 0")
        if self.goal_width >= self.width:
            raise ConfigError("field.goal_width: must be narrower than field.width")
        if not 0 <= self.wall_restitution <= 1:
            raise ConfigError("field.wall_restitution: must lie in [0, 1]")


@dataclass(frozen=True)
class RobotConfig:
    """The differential-drive robot with a kicker (section 4.1; sizes are ours).

    Attributes:
        radius: the robot is a disc of this radius, metres.
        track: distance between the wheels, metres.
        mass: kilograms (a middle-size robot of 1997-98 with batteries, ours).
        max_wheel_speed: wheel speed for a command of 1, m/s.
        motor_time_constant: first-order lag of the wheels, seconds.
        max_wheel_accel: the motors' torque limit as a wheel acceleration, m/s^2.
        wheel_friction: Coulomb friction of a wheel on the carpet; a wheel that
            would need more force slips.
        kick_speed: ball speed after a kick, relative to the robot, m/s.
        kick_reach: largest gap between robot and ball surfaces for a kick, metres.
        kick_half_angle_deg: the ball must lie within this angle of the heading.
        kick_reload_steps: steps before the kicker can fire again.
        ball_restitution: normal speed kept when the robot bumps the ball.
        ball_friction: Coulomb friction between the robot's bumper and the ball.
        wall_restitution: normal speed kept when the robot hits a wall.
        wall_friction: Coulomb friction between the robot's bumper and a wall.
        near_wall: the proximity sensor reports a wall closer than this
            (gap between robot and wall), metres (activation of m7).
    """

    radius: float = 0.25
    track: float = 0.4
    mass: float = 20.0
    max_wheel_speed: float = 0.6
    motor_time_constant: float = 0.1
    max_wheel_accel: float = 2.0
    wheel_friction: float = 0.6
    kick_speed: float = 2.5
    kick_reach: float = 0.08
    kick_half_angle_deg: float = 25.0
    kick_reload_steps: int = 10
    ball_restitution: float = 0.3
    ball_friction: float = 0.3
    wall_restitution: float = 0.1
    wall_friction: float = 0.3
    near_wall: float = 0.3

    def __post_init__(self) -> None:
        _positive("robot", self.radius, self.track, self.max_wheel_speed, self.kick_reach)
        _positive("robot", self.mass, self.max_wheel_accel, self.wheel_friction)
        if min(self.ball_friction, self.wall_friction) < 0:
            raise ConfigError("robot.ball_friction and robot.wall_friction must be >= 0")
        if not 0 <= self.wall_restitution <= 1:
            raise ConfigError("robot.wall_restitution: must lie in [0, 1]")
        _positive("robot", self.near_wall, self.motor_time_constant + 1.0)
        if self.kick_speed < 0 or self.kick_reload_steps < 0:
            raise ConfigError("robot.kick_speed and robot.kick_reload_steps must be >= 0")
        if not 0 <= self.ball_restitution <= 1:
            raise ConfigError("robot.ball_restitution: must lie in [0, 1]")


@dataclass(frozen=True)
class BallConfig:
    """The ball: FIFA size 4 as in the middle-size league of 1997-98.

    Attributes:
        radius: metres.
        mass: kilograms (FIFA size 4: 350-390 g).
        rolling_deceleration: constant deceleration while rolling, m/s^2 (ours).
        sliding_friction: Coulomb friction of the ball sliding on the carpet (ours).
        max_speed: speeds are capped here, m/s (keeps one step shorter than the radius).
    """

    radius: float = 0.104
    mass: float = 0.37
    rolling_deceleration: float = 0.4
    sliding_friction: float = 0.3
    max_speed: float = 3.0

    def __post_init__(self) -> None:
        _positive("ball", self.radius, self.max_speed, self.mass)
        if self.rolling_deceleration < 0 or self.sliding_friction < 0:
            raise ConfigError("ball.rolling_deceleration and ball.sliding_friction: must be >= 0")


@dataclass(frozen=True)
class CameraConfig:
    """The forward and the omnidirectional camera (section 4.1; optics are ours).

    Image coordinates lie in [-1, 1]; an object out of view reads
    ``invisible_value`` in both of its coordinates.

    Detection follows one rule for both cameras: the colour tracker finds an
    object when its image is at least ``min_blob_px`` pixels across (in the
    omni image, radially, where its resolution is poorest). With the omni
    image's ``omni_radius_px`` this limits the omni camera to the ball within
    about 3.5 m (the paper: "the robot sometimes failed to detect the objects
    at a long distance"); the goals, 1.5 m wide, are large enough everywhere.

    Attributes:
        forward_hfov_deg: horizontal field of view of the forward camera.
        forward_vfov_deg: vertical field of view of the forward camera.
        forward_height: camera height above the floor, metres.
        forward_pitch_deg: downward tilt of the forward camera (with the vertical
            field of view, chosen so that a ball at the kicker is in view).
        forward_width_px: width of the forward image, pixels.
        forward_range: a hard cap on detection by the forward camera, metres
            (beyond the field diagonal: the pixel rule is what limits).
        forward_noise: standard deviation of the noise on forward image coordinates.
        omni_scale: image radius r = d / (d + omni_scale) for distance d, metres:
            good bearing resolution, poor distance resolution far away.
        omni_radius_px: radius of the omni image, pixels.
        omni_range: a hard cap on detection by the omni camera, metres.
        omni_bearing_noise_deg: standard deviation of the bearing noise.
        omni_radius_noise: standard deviation of the image-radius noise.
        omni_radius_levels: the image radius is quantised to this many rings.
        min_blob_px: smallest image size, pixels, of a detected object.
        occlusion: the ball hides the part of a goal behind it in the image
            (the goal's coordinates are those of its largest visible piece).
        invisible_value: value of both coordinates of an unseen object.
    """

    forward_hfov_deg: float = 60.0
    forward_vfov_deg: float = 50.0
    forward_height: float = 0.45
    forward_pitch_deg: float = 20.0
    forward_width_px: int = 256
    forward_range: float = 10.0
    forward_noise: float = 0.01
    omni_scale: float = 0.8
    omni_radius_px: int = 110
    omni_range: float = 10.0
    omni_bearing_noise_deg: float = 1.0
    omni_radius_noise: float = 0.02
    omni_radius_levels: int = 24
    min_blob_px: float = 1.0
    occlusion: bool = True
    invisible_value: float = 1.5

    def __post_init__(self) -> None:
        _positive("camera", self.forward_hfov_deg, self.forward_vfov_deg, self.forward_height)
        _positive("camera", self.forward_range, self.omni_scale, self.omni_range)
        _positive("camera", self.forward_width_px, self.omni_radius_px)
        if not (self.forward_hfov_deg < 179 and self.forward_vfov_deg < 179):
            raise ConfigError("camera: fields of view must be below 179 degrees")
        if min(self.forward_noise, self.omni_bearing_noise_deg, self.omni_radius_noise) < 0:
            raise ConfigError("camera: noise levels must be >= 0")
        if self.omni_radius_levels < 0:
            raise ConfigError("camera.omni_radius_levels: must be >= 0 (0: no quantisation)")
        if self.min_blob_px < 0:
            raise ConfigError("camera.min_blob_px: must be >= 0")


@dataclass(frozen=True)
class ModuleConfig:
    """Parameters of the 11 modules (section 4.2).

    Attributes:
        basic_p: sustain probability of m1..m5 (section 4.2.1: 0.4).
        reactive_p: sustain probability of m6..m9 (section 4.2.2: 0.8).
        complex_p: sustain probability of m10, m11 (section 4.2.3: 0.8).
        max_steps: t_p of Eq. 2 for every module (150 steps = 5 s).
        defensive_a: a of m10, x_d = (1 - a) x_b + a x_own (ours: 0.5, the midpoint
            in the image, "the place between the ball and the own goal").
        offensive_b: b of m11, x_d = (b + 1) x_b - b x_opp, 0 <= b <= 1 (ours).
            Rule: m11's purpose is a *position* behind the ball from which to
            shoot, so the offensive position must lie clear of the ball for every
            ball of the start region; with the omni radius d / (d + 0.8) that
            needs b > 0.57 at the centre spot (below it the position is inside
            the ball and m11 becomes a dribbler). We take the paper's largest
            b = 1, which puts it furthest behind the ball (0.6 m from the
            ball's centre at the centre spot).
        epsilon: m10/m11 are executable while ||x_d|| > epsilon (omni image units).
        gain: K of Eq. 5 (a scalar times the identity). Rule: the paper calls m11
            "a local linear feedback controller", so K is the largest gain that
            keeps Eq. 5 linear (no wheel command saturates) for every x_d in
            the omni image's unit disc: |K (x_d + y_d)| <= 1 there gives
            K = 1 / sqrt(2).
        search_turn: wheel command magnitude of m6's turn.
    """

    basic_p: float = 0.4
    reactive_p: float = 0.8
    complex_p: float = 0.8
    max_steps: int = 150
    defensive_a: float = 0.5
    offensive_b: float = 1.0
    epsilon: float = 0.1
    gain: float = math.sqrt(0.5)
    search_turn: float = 0.6

    def __post_init__(self) -> None:
        for name in ("basic_p", "reactive_p", "complex_p"):
            if not 0 <= getattr(self, name) <= 1:
                raise ConfigError(f"modules.{name}: must lie in [0, 1]")
        if self.max_steps < 1:
            raise ConfigError("modules.max_steps: must be >= 1")
        if not 0 <= self.offensive_b <= 1:
            raise ConfigError("modules.offensive_b: must lie in [0, 1] (section 4.2.3)")
        _positive("modules", self.epsilon, self.gain, self.search_turn)


@dataclass(frozen=True)
class TrialConfig:
    """One trial (section 4.3): start regions, length, number per individual.

    Regions are ``(x_min, x_max, y_min, y_max)`` in metres; the paper's
    Figure 6 (a) is not legible in our copy, so the regions are ours: the
    robot in its own half, the ball around the centre spot.

    Attributes:
        trials: trials per individual (section 4.3: 30).
        steps: the pre-specified time interval of a trial, steps (ours: 600 = 19.8 s).
        dt: one control step, seconds (section 4.1: 33 ms).
        robot_region: where the robot starts (heading uniform in [-pi, pi)).
        ball_region: where the ball starts (at rest).
    """

    trials: int = 30
    steps: int = 600
    dt: float = 0.033
    robot_region: tuple[float, float, float, float] = (-3.0, -1.0, -1.5, 1.5)
    ball_region: tuple[float, float, float, float] = (-0.5, 0.5, -1.0, 1.0)

    def __post_init__(self) -> None:
        if self.trials < 1 or self.steps < 1:
            raise ConfigError("trial.trials and trial.steps must be >= 1")
        _positive("trial.dt", self.dt)
        for name in ("robot_region", "ball_region"):
            x0, x1, y0, y1 = getattr(self, name)
            if x0 > x1 or y0 > y1:
                raise ConfigError(f"trial.{name}: expected (x_min, x_max, y_min, y_max)")


@dataclass(frozen=True)
class GenomeConfig:
    """The chromosome (p_i, c_ij, W_ij) and its operators (section 3).

    Attributes:
        centres: N, Gaussian centres per module (ours; the paper does not say).
        centre_range: initial and mutated centre coordinates are uniform in
            [-centre_range, centre_range].
        diagonal_range: initial and mutated diagonal elements of W are uniform here.
        off_diagonal_range: off-diagonal elements of W are uniform in [-r, r].
        crossover_rate: probability that a pair of parents is crossed.
        local_fraction: share of crossovers that are local (the rest are global).
        blx_alpha: alpha of BLX-alpha in the local crossover.
        mutation_rate: probability that a child has one element replaced.
    """

    centres: int = 3
    centre_range: float = 1.5
    diagonal_range: tuple[float, float] = (0.5, 6.0)
    off_diagonal_range: float = 1.0
    crossover_rate: float = 0.9
    local_fraction: float = 0.5
    blx_alpha: float = 0.5
    mutation_rate: float = 0.5

    def __post_init__(self) -> None:
        if self.centres < 1:
            raise ConfigError("genome.centres: must be >= 1")
        _positive("genome.centre_range", self.centre_range)
        lo, hi = self.diagonal_range
        if lo > hi:
            raise ConfigError("genome.diagonal_range: expected (low, high)")
        for name in ("crossover_rate", "local_fraction", "mutation_rate"):
            if not 0 <= getattr(self, name) <= 1:
                raise ConfigError(f"genome.{name}: must lie in [0, 1]")
        if self.blx_alpha < 0 or self.off_diagonal_range < 0:
            raise ConfigError("genome.blx_alpha and genome.off_diagonal_range must be >= 0")


@dataclass(frozen=True)
class FitnessConfig:
    """How f1..f4 become one fitness (Eq. 6); the adaptive rule is ours (see fitness.py).

    Attributes:
        adaptive: use the adaptive weighting; False gives the fixed-weight alternative.
        weights: the fixed weights, and the adaptive rule's starting point, of
            the normalised measures (goal rate, own-goal rate, time left, kick rate).
        rate: eta of the adaptive update.
        min_goal_share: the weight of the goal rate never drops below this share.
        kick_cap: kicks counted per trial at most (a bound on the shaping reward).
    """

    adaptive: bool = True
    weights: tuple[float, float, float, float] = (0.55, 0.15, 0.15, 0.15)
    rate: float = 0.5
    min_goal_share: float = 0.4
    kick_cap: int = 5

    def __post_init__(self) -> None:
        if min(self.weights) < 0 or sum(self.weights) <= 0:
            raise ConfigError("fitness.weights: must be >= 0 and not all zero")
        if self.rate < 0 or not 0 <= self.min_goal_share <= 1 or self.kick_cap < 1:
            raise ConfigError("fitness: rate >= 0, min_goal_share in [0, 1], kick_cap >= 1")


@dataclass(frozen=True)
class EvolutionConfig:
    """The generational GA (section 4.3).

    Attributes:
        population: individuals per generation (section 4.3: 50).
        generations: generations per run (Figure 9: 100).
        tournament: tournament size (section 4.3: 10).
        elitism: best individuals copied unchanged (ours).
    """

    population: int = 50
    generations: int = 100
    tournament: int = 10
    elitism: int = 1

    def __post_init__(self) -> None:
        if self.population < 2 or self.generations < 1 or self.tournament < 1:
            raise ConfigError("evolution: population >= 2, generations >= 1, tournament >= 1")
        if not 0 <= self.elitism < self.population:
            raise ConfigError("evolution.elitism: must lie in [0, population)")


@dataclass(frozen=True)
class KeeperConfig:
    """A scripted opponent goalkeeper: our extension, not in the paper (off by default).

    Attributes:
        enabled: put a keeper in front of the opponent goal.
        radius: it is a disc of this radius, metres.
        line_gap: gap between the keeper and the goal line, metres.
        max_speed: its speed along its line towards the ball's y, m/s.
    """

    enabled: bool = False
    radius: float = 0.25
    line_gap: float = 0.05
    max_speed: float = 0.4

    def __post_init__(self) -> None:
        _positive("keeper", self.radius, self.max_speed)
        if self.line_gap < 0:
            raise ConfigError("keeper.line_gap: must be >= 0")


@dataclass(frozen=True)
class ShowcaseConfig:
    """What a finished run replays of its best individual (figures and animation).

    Attributes:
        trials: trials replayed (trajectories, module sequences, animation).
        seed: seed of the replayed start positions (the same for every run,
            so that runs can be compared trial by trial).
        figures: write the run's figures (``fitness.png``, ``scores.png``,
            ``modules.png``, ``trajectories.png``); ``showcase.json`` is
            written either way, and a study draws its own figures.
        animation: write ``figures/best.gif``.
        frame_stride: steps per animation frame.
    """

    trials: int = 4
    seed: int = 2024
    figures: bool = True
    animation: bool = True
    frame_stride: int = 3

    def __post_init__(self) -> None:
        if self.trials < 1 or self.frame_stride < 1:
            raise ConfigError("showcase.trials and showcase.frame_stride must be >= 1")


@dataclass(frozen=True)
class SoccerConfig(Config):
    """Everything one soccer run needs.

    Attributes:
        condition: which experiment of section 5 (``none``, ``termination``,
            ``activation`` or ``proposed``).
        threads: numba threads for the batched simulator (0: numba's default).
    """

    condition: Condition = "proposed"
    threads: int = 0
    field: FieldConfig = dataclasses.field(default_factory=FieldConfig)
    robot: RobotConfig = dataclasses.field(default_factory=RobotConfig)
    ball: BallConfig = dataclasses.field(default_factory=BallConfig)
    camera: CameraConfig = dataclasses.field(default_factory=CameraConfig)
    modules: ModuleConfig = dataclasses.field(default_factory=ModuleConfig)
    trial: TrialConfig = dataclasses.field(default_factory=TrialConfig)
    genome: GenomeConfig = dataclasses.field(default_factory=GenomeConfig)
    fitness: FitnessConfig = dataclasses.field(default_factory=FitnessConfig)
    evolution: EvolutionConfig = dataclasses.field(default_factory=EvolutionConfig)
    showcase: ShowcaseConfig = dataclasses.field(default_factory=ShowcaseConfig)
    keeper: KeeperConfig = dataclasses.field(default_factory=KeeperConfig)

    def __post_init__(self) -> None:
        if self.condition not in CONDITIONS:
            raise ConfigError(f"condition: {self.condition!r} is not one of {CONDITIONS}")
        if self.threads < 0:
            raise ConfigError("threads: must be >= 0")
        if self.evolution.tournament > self.evolution.population:
            raise ConfigError("evolution.tournament: larger than the population")

    @preset
    def paper(cls) -> SoccerConfig:
        """Section 4.3: population 50, 30 trials, tournament 10, 100 generations."""
        return cls()

    @preset
    def quick(cls) -> SoccerConfig:
        """About a minute on two cores: the paper's settings for 30 generations."""
        return cls(evolution=EvolutionConfig(generations=30))

    @preset
    def smoke(cls) -> SoccerConfig:
        """Seconds, for tests."""
        return cls(
            trial=TrialConfig(trials=3, steps=150),
            evolution=EvolutionConfig(population=8, generations=3, tournament=3),
            showcase=ShowcaseConfig(trials=2, frame_stride=10),
        )
