"""Driving worlds: a MuJoCo hallway plus the occupancy map the robot collides with.

A world is one of the vision package's procedural hallways
(:func:`evorob.vision.world.hallway.make_hallway`), drawn for driving: a longer run
than a training set's, with obstacles allowed right next to the run (the
training hallways keep them ``route_clearance`` off it, so that the camera's
run stays clear; a driving robot must avoid them).

Collisions are decided in the plane, on an occupancy grid at half the floor
plan's cell (2.5 cm): everything that is not floor (walls and what lies behind
them), plus the footprint of every non-ground part whose height range meets
the robot's body (``0 .. body_height``). A part's footprint is the convex hull
of its outline projected onto the floor (exact for upright boxes, cylinders
and spheres; a hull for tilted ones). Ground parts (carpets, the small shiny
clutter the paper mentions) are driven over.

Worlds are reachable end to end **by construction** (:func:`make_world`): the
free space, shrunk by the robot's half width, must connect the start to every
point of the run; an obstacle that cuts the run is taken out (the one nearest
the first unreachable point of the run, again until the run is open). No
**dead end** (:func:`dead_ends`: a pocket the robot can drive into but not
turn round in, one mouth only, deeper than ``dead_end_depth``) is made by the
walls, baseboards and doors anywhere the robot can reach (such a hallway is
drawn again), nor by obstacles within ``dead_end_start_m`` of the start (the
obstacle nearest it is taken out): the robot starts blind to what lies beside
and behind it. Some
people walk (:class:`Mover`): back and forth along the run at their own
offset from it, turning round (or standing, when both ways are too close)
when their next step would bring them within ``Mover.keep_m`` of the robot
(people keep out of a robot's way; they do not walk into it). Movers are not in the static occupancy grid; the base tests them
as discs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
from matplotlib.path import Path as PolyPath
from scipy import ndimage
from scipy.spatial import ConvexHull

from evorob.errors import ConfigError
from evorob.vision.world.camera import Camera
from evorob.vision.world.furnish import Furnished, Material, Obstacle, Part
from evorob.vision.world.hallway import Hallway, HallwayConfig, make_hallway
from evorob.vision.world.mjcf import hallway_mjcf

__all__ = [
    "Mover",
    "Occupancy",
    "World",
    "WorldConfig",
    "add_box",
    "dead_ends",
    "fixed_blocked",
    "make_world",
    "part_footprint",
    "reachable",
    "start_dead_ends",
    "straight_world",
]

#: Roles that never block the robot (they are ground or above it).
_PASSABLE_ROLES = ("floor", "carpet", "ceiling", "lamp")


@dataclass(frozen=True)
class WorldConfig:
    """How driving worlds are drawn.

    Attributes:
        hallway: the hallway generator's settings (a 16 m run with two turns,
            obstacles allowed next to the run).
        body_height: the robot body's height, metres: parts lower than the
            floor plus this block it (door handles at 0.95 m do not).
        shadow_size: shadow map side in texels.
        shadow_lights: lamps casting shadows per frame (each costs a render pass).
        active_lights: lamps switched on per frame.
        start_clear: side of the square around the start pose, metres, that
            must be free (the robot's 0.75 m footprint and a margin): a hallway
            whose obstacles fall there is drawn again (see :func:`make_world`).
        max_draws: hallways drawn before giving up on a free start.
        movers: range of people that walk (drawn from the hallway's people).
        mover_speed: range of walking speeds, m/s.
        mover_amplitude: how far a walker goes either way along the run, metres.
        reach_radius: half the narrowest gap the robot passes, metres
            (its half width plus a margin): the reachability test's erosion.
        max_removals: obstacles taken out to open the run before giving up.
        turn_radius: radius of the circle the robot needs to turn round in place,
            metres: the 0.75 m square's corners sweep 0.53 m, plus ``ours``'s
            8 cm corner clearance in turns, rounded up to 0.62.
        dead_end_depth: how far (metres) the robot's centre may go into space
            where it cannot turn round before that space counts as a dead end
            (see :func:`dead_ends`).
        dead_end_start_m: obstacles that make a dead end within this distance
            of the start, metres, are taken out (the robot starts blind to what
            lies beside and behind it); elsewhere a pocket between obstacles is
            the controller's business.
        dead_end_draws: whether a hallway whose fixed parts (walls, baseboards,
            doors) make a dead end anywhere the robot can reach is drawn again.
    """

    hallway: HallwayConfig = field(
        default_factory=lambda: HallwayConfig(
            route_length=16.0, obstacles=(5, 10), route_clearance=0.0, width=(2.0, 2.8)
        )
    )
    body_height: float = 0.8
    shadow_size: int = 1024
    shadow_lights: int = 0
    active_lights: int = 6
    start_clear: float = 1.2
    max_draws: int = 20
    movers: tuple[int, int] = (1, 2)
    mover_speed: tuple[float, float] = (0.3, 0.6)
    mover_amplitude: float = 2.0
    reach_radius: float = 0.42
    max_removals: int = 10
    turn_radius: float = 0.62
    dead_end_depth: float = 0.3
    dead_end_start_m: float = 3.0
    dead_end_draws: bool = True

    def __post_init__(self) -> None:
        if self.start_clear < 0:
            raise ConfigError(f"world.start_clear: must be >= 0, got {self.start_clear}")
        if self.max_draws < 1:
            raise ConfigError(f"world.max_draws: need at least 1, got {self.max_draws}")
        if self.body_height <= 0:
            raise ConfigError(f"world.body_height: must be positive, got {self.body_height}")
        if self.movers[0] < 0 or self.movers[1] < self.movers[0]:
            raise ConfigError(f"world.movers: need 0 <= low <= high, got {self.movers}")
        if self.reach_radius < 0:
            raise ConfigError(f"world.reach_radius: must be >= 0, got {self.reach_radius}")
        if self.turn_radius < self.reach_radius:
            raise ConfigError(
                f"world.turn_radius: must be >= world.reach_radius ({self.reach_radius}), "
                f"got {self.turn_radius}"
            )
        if self.dead_end_start_m < 0:
            raise ConfigError(f"world.dead_end_start_m: must be >= 0, got {self.dead_end_start_m}")
        if self.dead_end_depth <= 0:
            raise ConfigError(f"world.dead_end_depth: must be positive, got {self.dead_end_depth}")
        if self.shadow_size < 16:
            raise ConfigError(f"world.shadow_size: need at least 16 texels, got {self.shadow_size}")


@dataclass(frozen=True)
class Occupancy:
    """A boolean grid of where the robot may not be.

    Attributes:
        origin: ``(x, y)`` of cell ``[0, 0]``'s lower-left corner, metres.
        cell: cell side, metres.
        blocked: ``(ny, nx)`` bool, True where the cell is blocked (row = y index).
    """

    origin: tuple[float, float]
    cell: float
    blocked: np.ndarray

    def hits(self, xy: np.ndarray) -> np.ndarray:
        """Whether points fall in blocked cells (outside the grid counts as blocked).

        Args:
            xy: ``(m, 2)`` points, metres.

        Returns:
            ``(m,)`` bool.
        """
        ix = np.floor((xy[:, 0] - self.origin[0]) / self.cell).astype(np.intp)
        iy = np.floor((xy[:, 1] - self.origin[1]) / self.cell).astype(np.intp)
        ny, nx = self.blocked.shape
        inside = (ix >= 0) & (ix < nx) & (iy >= 0) & (iy < ny)
        out = np.ones(len(xy), bool)
        out[inside] = self.blocked[iy[inside], ix[inside]]
        return out

    def extent(self) -> tuple[float, float, float, float]:
        """``(x0, x1, y0, y1)`` of the grid, metres (for plotting)."""
        ny, nx = self.blocked.shape
        x0, y0 = self.origin
        return (x0, x0 + nx * self.cell, y0, y0 + ny * self.cell)


@dataclass(frozen=True)
class World:
    """A hallway to drive in.

    Attributes:
        hallway: the rendered hallway (MJCF, parts, floor plan, route).
        occupancy: where the robot collides.
        footprints: ``(k, m_i, 2)`` polygons of the blocking parts, for plots.
        start: ``(x, y, yaw)`` the robot's starting pose (the run's start).
        seed: the world seed (``None`` for hand-built worlds).
        kinds: the obstacle kind of each footprint (``box``, ``chair``, ...).
        movers: the people that walk (not in ``occupancy``).
        removed: obstacles taken out to make the run reachable.
    """

    hallway: Hallway
    occupancy: Occupancy
    footprints: tuple[np.ndarray, ...]
    start: tuple[float, float, float]
    seed: int | None = None
    kinds: tuple[str, ...] = ()
    movers: tuple[Mover, ...] = ()
    removed: int = 0

    def kind_at(self, xy: np.ndarray, tolerance: float = 0.1) -> str:
        """What a contact at world point ``xy`` touched: an obstacle kind or ``wall``."""
        p = np.asarray(xy, dtype=np.float64)[:2]
        best, kind = tolerance, "wall"
        for poly, k in zip(self.footprints, self.kinds, strict=False):
            d = _polygon_distance(poly, p)
            if d < best:
                best, kind = d, k
        return kind


def _polygon_distance(poly: np.ndarray, p: np.ndarray) -> float:
    """Distance from point ``p`` to a convex polygon (0 inside)."""
    if PolyPath(poly).contains_point(p):
        return 0.0
    a, b = poly, np.roll(poly, -1, axis=0)
    ab = b - a
    t = np.clip(
        np.einsum("kj,kj->k", p - a, ab) / np.maximum(np.einsum("kj,kj->k", ab, ab), 1e-12), 0, 1
    )
    return float(np.min(np.linalg.norm(a + t[:, None] * ab - p, axis=1)))


@dataclass(frozen=True)
class Mover:
    """A person walking back and forth along the run.

    Attributes:
        parts: indices of the person's parts in ``hallway.furnished.parts``
            (the model's geom order).
        home: ``(k, 3)`` the parts' positions where the person was placed.
        s0: arc length of the run nearest the person's spot, metres.
        offset: the person's signed distance to the left of the run, metres.
        amplitude: how far it walks either way along the run, metres.
        speed: walking speed, m/s.
        radius: footprint radius for collisions, metres.
        centre: the footprint centre where the person was placed, metres.
        keep_m: the walker turns round when its next step comes this close to the robot.
    """

    parts: tuple[int, ...]
    home: np.ndarray
    s0: float
    offset: float
    amplitude: float
    speed: float
    radius: float
    centre: tuple[float, float] = (0.0, 0.0)
    keep_m: float = 0.3

    def place(self, walked: float, route) -> tuple[float, float, np.ndarray]:
        """Where the person is after walking ``walked`` metres.

        Returns:
            ``(x, y, positions)``: the footprint centre and the ``(k, 3)`` part positions.
        """
        a = self.amplitude
        # A triangle wave: out to +a, back to -a, and out again.
        u = (walked / a + 1.0) % 4.0 if a > 0 else 0.0
        along = a * (u - 1.0 if u < 2.0 else 3.0 - u)
        (x0, y0, yaw0), (x1, y1, yaw1) = route.poses(np.array([self.s0, self.s0 + along]))
        hx = x0 - self.offset * math.sin(yaw0)
        hy = y0 + self.offset * math.cos(yaw0)
        nx = x1 - self.offset * math.sin(yaw1)
        ny = y1 + self.offset * math.cos(yaw1)
        rot = yaw1 - yaw0
        c, s_ = math.cos(rot), math.sin(rot)
        rot2 = np.array([[c, s_], [-s_, c]])
        xy = (self.home[:, :2] - (hx, hy)) @ rot2 + (nx, ny)
        # The footprint centre is the person's own, carried along like its parts.
        centre = (np.asarray(self.centre) - (hx, hy)) @ rot2 + (nx, ny)
        return float(centre[0]), float(centre[1]), np.column_stack([xy, self.home[:, 2]])


def _rotation(yaw: float, tilt: float) -> np.ndarray:
    """Yaw about world z, then tilt about the part's own x axis (as the MJCF writer does)."""
    cy, sy, ct, st = math.cos(yaw), math.sin(yaw), math.cos(tilt), math.sin(tilt)
    rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, ct, -st], [0.0, st, ct]])
    return rz @ rx


def part_footprint(part: Part) -> tuple[np.ndarray, float, float] | None:
    """The floor outline and height range of a geom.

    Args:
        part: a hallway geom.

    Returns:
        ``(polygon, z_min, z_max)``: the ``(m, 2)`` convex outline in metres and
        the part's vertical extent, or ``None`` for planes.
    """
    pos = np.asarray(part.pos, dtype=np.float64)
    rot = _rotation(part.yaw, part.tilt)
    ring = np.linspace(0.0, 2 * math.pi, 24, endpoint=False)
    circle = np.stack([np.cos(ring), np.sin(ring)], axis=1)
    if part.kind == "box":
        sx, sy, sz = part.size[:3]
        corners = np.array(
            [[a * sx, b * sy, c * sz] for a in (-1, 1) for b in (-1, 1) for c in (-1, 1)]
        )
        pts = corners @ rot.T + pos
        xy, z0, z1 = pts[:, :2], pts[:, 2].min(), pts[:, 2].max()
    elif part.kind == "cylinder":
        r, hl = part.size[:2]
        local = np.concatenate(
            [np.column_stack([r * circle, np.full(len(ring), s * hl)]) for s in (-1, 1)]
        )
        pts = local @ rot.T + pos
        xy, z0, z1 = pts[:, :2], pts[:, 2].min(), pts[:, 2].max()
    elif part.kind == "capsule":
        r, hl = part.size[:2]
        ends = np.array([[0.0, 0.0, -hl], [0.0, 0.0, hl]]) @ rot.T + pos
        xy = np.concatenate([e[:2] + r * circle for e in ends])
        z0, z1 = ends[:, 2].min() - r, ends[:, 2].max() + r
    elif part.kind == "sphere":
        r = part.size[0]
        xy, z0, z1 = pos[:2] + r * circle, pos[2] - r, pos[2] + r
    else:
        return None
    hull = ConvexHull(xy)
    return xy[hull.vertices], float(z0), float(z1)


def _part_kinds(hallway: Hallway) -> dict[int, str]:
    """Obstacle kind of each part index that belongs to an obstacle."""
    index = {id(p): i for i, p in enumerate(hallway.furnished.parts)}
    eq = {p: i for i, p in enumerate(hallway.furnished.parts)}
    out: dict[int, str] = {}
    for ob in hallway.furnished.obstacles:
        for part in ob.parts:
            i = index.get(id(part), eq.get(part))
            if i is not None:
                out[i] = ob.kind
    return out


def _occupancy(
    hallway: Hallway, body_height: float, skip: frozenset[int] = frozenset()
) -> tuple[Occupancy, tuple[np.ndarray, ...], tuple[str, ...]]:
    plan = hallway.plan
    # Half the plan's cell: walls come straight from the floor grid.
    cell = plan.cell / 2
    blocked = ~np.repeat(np.repeat(plan.floor, 2, axis=0), 2, axis=1)
    ny, nx = blocked.shape
    x0, y0 = plan.origin
    polys, kinds = [], []
    part_kind = _part_kinds(hallway)
    for i, part in enumerate(hallway.furnished.parts):
        if i in skip or part.ground or part.role in _PASSABLE_ROLES or part.role == "wall":
            continue
        fp = part_footprint(part)
        if fp is None:
            continue
        poly, z0, z1 = fp
        if z1 < 0.0 or z0 > body_height:
            continue
        polys.append(poly)
        kinds.append(part_kind.get(i, part.role))
        lo = np.floor((poly.min(axis=0) - (x0, y0)) / cell).astype(int)
        hi = np.ceil((poly.max(axis=0) - (x0, y0)) / cell).astype(int)
        lo = np.clip(lo, 0, (nx, ny))
        hi = np.clip(hi, 0, (nx, ny))
        if np.any(hi <= lo):
            continue
        ii, jj = np.meshgrid(np.arange(lo[0], hi[0]), np.arange(lo[1], hi[1]))
        centres = np.column_stack([x0 + (ii.ravel() + 0.5) * cell, y0 + (jj.ravel() + 0.5) * cell])
        # A cell is blocked when its centre is inside or within half a cell of the outline.
        inside = PolyPath(poly).contains_points(centres, radius=cell * 0.5) | PolyPath(
            poly
        ).contains_points(centres, radius=-cell * 0.5)
        blocked[jj.ravel()[inside], ii.ravel()[inside]] = True
    return Occupancy((x0, y0), cell, blocked), tuple(polys), tuple(kinds)


def _world(
    hallway: Hallway,
    body_height: float,
    seed: int | None,
    movers: tuple[Mover, ...] = (),
    removed: int = 0,
) -> World:
    skip = frozenset(i for m in movers for i in m.parts)
    occupancy, polys, kinds = _occupancy(hallway, body_height, skip)
    x, y, yaw = hallway.plan.route.poses(np.array([0.0]))[0]
    return World(
        hallway, occupancy, polys, (float(x), float(y), float(yaw)), seed, kinds, movers, removed
    )


def reachable(world: World, radius: float, spacing: float = 0.25, slack: float = 0.5) -> np.ndarray:
    """Which points of the run a disc of ``radius`` can reach from the start.

    The free cells, shrunk by ``radius`` (a disc), are split into connected
    regions; a run point is reachable when the start's region comes within
    ``slack`` of it (the run cuts corners and wanders near walls; the robot
    need not follow it exactly).

    Args:
        world: the world (its static occupancy; movers step aside).
        radius: the disc's radius, metres (half the narrowest gap passed).
        spacing: run points every so many metres.
        slack: how near the reachable region must come to a run point, metres.

    Returns:
        ``(m,)`` bool, one per run point from the start to the end.
    """
    occ = world.occupancy
    r = max(int(math.ceil(radius / occ.cell)), 0)
    yy, xx = np.mgrid[-r : r + 1, -r : r + 1]
    disc = (xx**2 + yy**2) * occ.cell**2 <= radius**2
    free = ~ndimage.binary_dilation(occ.blocked, structure=disc) if r else ~occ.blocked
    labels, _ = ndimage.label(free)
    route = world.hallway.plan.route
    s = np.arange(0.0, route.length + 1e-9, spacing)
    pts = route.poses(s)[:, :2]
    ix = np.floor((pts[:, 0] - occ.origin[0]) / occ.cell).astype(int)
    iy = np.floor((pts[:, 1] - occ.origin[1]) / occ.cell).astype(int)
    ny, nx = occ.blocked.shape
    ok = (ix >= 0) & (ix < nx) & (iy >= 0) & (iy < ny)
    x, y, _ = world.start
    sx = int(np.floor((x - occ.origin[0]) / occ.cell))
    sy = int(np.floor((y - occ.origin[1]) / occ.cell))
    start = labels[sy, sx] if 0 <= sx < nx and 0 <= sy < ny else 0
    if start == 0:
        # The start itself is too tight for the disc: nothing is reachable.
        return np.zeros(len(pts), bool)
    near = ndimage.distance_transform_edt(labels != start) * occ.cell
    out = np.zeros(len(pts), bool)
    out[ok] = near[iy[ok], ix[ok]] <= slack
    return out


def dead_ends(
    world: World,
    pass_radius: float,
    turn_radius: float,
    depth: float,
    blocked: np.ndarray | None = None,
) -> list[tuple[np.ndarray, float]]:
    """Dead ends the robot can drive into from the start but not turn round in.

    The rule, on the occupancy grid (cells of 2.5 cm): the robot's centre can
    be where a disc of ``pass_radius`` fits (the free space shrunk by it, the
    part connected to the start: what :func:`reachable` tests), and can turn
    round in place where a disc of ``turn_radius`` fits (the circle the
    square's corners sweep, with a margin). Reachable space farther than
    ``depth`` from any turning place is *deep*; each connected piece of deep
    space is a narrow passage when it opens onto turning space at two or more
    separate mouths (the robot drives through), and a **dead end** when it
    opens at one mouth only (or nowhere: then the robot can turn round
    nowhere): an alcove or a pocket between obstacles narrower than the
    turning circle, which the robot can enter forwards and can leave only by
    reversing more than ``depth`` into what it cannot see.

    Args:
        world: the world (its static occupancy).
        pass_radius: half the narrowest gap the robot passes, metres.
        turn_radius: radius of the circle it needs to turn round, metres.
        depth: how far into non-turning space counts as no dead end, metres.
        blocked: ``(ny, nx)`` bool grid to judge instead of the world's occupancy
            (on the same cells; :func:`fixed_blocked` gives the walls alone).

    Returns:
        One ``(points, reach)`` per dead end: the ``(m, 2)`` world points (cell
        centres, metres) of its deep part and how far its deepest point lies
        from turning space, metres (``inf`` when there is none); empty when
        there is no dead end.
    """
    occ = world.occupancy
    blocked = occ.blocked if blocked is None else blocked
    cell = occ.cell
    # Distance from each cell centre to the nearest blocked one (a disc dilation, faster).
    clear = ndimage.distance_transform_edt(~blocked) * cell
    passable = clear > pass_radius
    labels, _ = ndimage.label(passable)
    x, y, _ = world.start
    sx = int(np.floor((x - occ.origin[0]) / cell))
    sy = int(np.floor((y - occ.origin[1]) / cell))
    ny, nx = blocked.shape
    if not (0 <= sx < nx and 0 <= sy < ny) or labels[sy, sx] == 0:
        return []
    region = labels == labels[sy, sx]
    turn = region & (clear > turn_radius)
    to_turn = (
        ndimage.distance_transform_edt(~turn) * cell if turn.any() else np.full(turn.shape, np.inf)
    )
    near_turn = to_turn <= depth
    deep = region & ~near_turn
    eight = np.ones((3, 3), bool)
    pieces, n = ndimage.label(deep, structure=eight)
    out = []
    for k in range(1, n + 1):
        piece = pieces == k
        mouths = ndimage.binary_dilation(piece, structure=eight) & near_turn
        _, n_mouths = ndimage.label(mouths, structure=eight)
        if n_mouths <= 1:
            iy, ix = np.nonzero(piece)
            pts = np.column_stack(
                [occ.origin[0] + (ix + 0.5) * cell, occ.origin[1] + (iy + 0.5) * cell]
            )
            out.append((pts, float(to_turn[piece].max())))
    return out


def fixed_blocked(world: World, body_height: float = 0.8) -> np.ndarray:
    """The world's occupancy without its obstacles: walls, baseboards, doors.

    Args:
        world: the world.
        body_height: the robot body's height, metres.

    Returns:
        ``(ny, nx)`` bool, on the cells of ``world.occupancy``.
    """
    index = {p: i for i, p in enumerate(world.hallway.furnished.parts)}
    skip = frozenset(
        index[p] for o in world.hallway.furnished.obstacles for p in o.parts if p in index
    )
    return _occupancy(world.hallway, body_height, skip)[0].blocked


def _start_blocked(world: World, side: float, spacing: float = 0.02) -> bool:
    """Whether the square of ``side`` metres centred on the start pose meets a blocked cell."""
    if side <= 0:
        return False
    ticks = np.linspace(-side / 2, side / 2, max(2, math.ceil(side / spacing) + 1))
    gx, gy = np.meshgrid(ticks, ticks)
    x, y, yaw = world.start
    c, s = math.cos(yaw), math.sin(yaw)
    pts = np.column_stack(
        [x + c * gx.ravel() - s * gy.ravel(), y + s * gx.ravel() + c * gy.ravel()]
    )
    return bool(world.occupancy.hits(pts).any())


def _without(hallway: Hallway, drop: set[int]) -> Hallway:
    """The hallway without the obstacles numbered in ``drop`` (its MJCF rebuilt)."""
    obstacles = hallway.furnished.obstacles
    gone = {p for k in drop for p in obstacles[k].parts}
    furnished = replace(
        hallway.furnished,
        parts=tuple(p for p in hallway.furnished.parts if p not in gone),
        obstacles=tuple(o for k, o in enumerate(obstacles) if k not in drop),
    )
    xml, assets, names, ground = hallway_mjcf(furnished, hallway.camera)
    return replace(
        hallway,
        furnished=furnished,
        xml=xml,
        assets=assets,
        geom_names=tuple(names),
        ground=np.array(ground, bool),
    )


def _open_run(hallway: Hallway, config: WorldConfig, seed: int) -> tuple[Hallway, int]:
    """Take out obstacles until the run is reachable end to end (see :func:`reachable`)."""
    removed = 0
    route = hallway.plan.route
    for _ in range(config.max_removals + 1):
        world = _world(hallway, config.body_height, seed)
        ok = reachable(world, config.reach_radius)
        if ok.all():
            return hallway, removed
        if removed == config.max_removals:
            break
        s = np.arange(0.0, route.length + 1e-9, 0.25)
        first = route.poses(s[[int(np.argmin(ok))]])[0, :2]
        obstacles = hallway.furnished.obstacles
        standing = [k for k, o in enumerate(obstacles) if o.kind != "clutter"]
        if not standing:
            break
        dist = [math.hypot(obstacles[k].x - first[0], obstacles[k].y - first[1]) for k in standing]
        hallway = _without(hallway, {standing[int(np.argmin(dist))]})
        removed += 1
    raise ConfigError(
        f"world {seed}: the run stays unreachable after taking out {removed} obstacles"
    )


def _fixed_dead_ends(world: World, config: WorldConfig) -> list[tuple[np.ndarray, float]]:
    """Dead ends made by the walls, baseboards and doors alone (no obstacles)."""
    return dead_ends(
        world,
        config.reach_radius,
        config.turn_radius,
        config.dead_end_depth,
        fixed_blocked(world, config.body_height),
    )


def start_dead_ends(world: World, config: WorldConfig) -> list[tuple[np.ndarray, float]]:
    """The dead ends (:func:`dead_ends`) that come within ``dead_end_start_m`` of the start."""
    x, y, _ = world.start
    return [
        (pts, reach)
        for pts, reach in dead_ends(
            world, config.reach_radius, config.turn_radius, config.dead_end_depth
        )
        if np.hypot(pts[:, 0] - x, pts[:, 1] - y).min() <= config.dead_end_start_m
    ]


def _open_start(
    hallway: Hallway, config: WorldConfig, seed: int, removed: int
) -> tuple[Hallway, int]:
    """Take out obstacles until no dead end lies at or beside the start (the run kept open)."""
    while True:
        world = _world(hallway, config.body_height, seed)
        found = start_dead_ends(world, config)
        if not found:
            return hallway, removed
        if removed >= config.max_removals:
            break
        pts = found[0][0]
        obstacles = hallway.furnished.obstacles
        standing = [k for k, o in enumerate(obstacles) if o.kind != "clutter"]
        if not standing:
            break
        # The obstacle nearest the dead end's deep part (its centre less its radius).
        dist = [
            float(np.hypot(pts[:, 0] - obstacles[k].x, pts[:, 1] - obstacles[k].y).min())
            - obstacles[k].radius
            for k in standing
        ]
        hallway = _without(hallway, {standing[int(np.argmin(dist))]})
        removed += 1
        if not reachable(_world(hallway, config.body_height, seed), config.reach_radius).all():
            break
    raise ConfigError(
        f"world {seed}: a dead end stays beside the start after taking out {removed} obstacles"
    )


def _movers(hallway: Hallway, config: WorldConfig, rng: np.random.Generator) -> tuple[Mover, ...]:
    """Some of the hallway's people, made to walk along the run."""
    people = [o for o in hallway.furnished.obstacles if o.kind == "person"]
    n = min(len(people), int(rng.integers(config.movers[0], config.movers[1] + 1)))
    if n == 0:
        return ()
    index = {p: i for i, p in enumerate(hallway.furnished.parts)}
    route = hallway.plan.route
    arc = route.arclength
    out = []
    for k in rng.choice(len(people), size=n, replace=False):
        person = people[int(k)]
        i = int(np.argmin(np.linalg.norm(route.points - (person.x, person.y), axis=1)))
        x, y, yaw = route.poses(np.array([arc[i]]))[0]
        offset = -(person.x - x) * math.sin(yaw) + (person.y - y) * math.cos(yaw)
        parts = tuple(index[p] for p in person.parts if p in index)
        home = np.array([hallway.furnished.parts[j].pos for j in parts], dtype=np.float64)
        # The collision disc reaches as far as the parts the body can meet (legs, feet,
        # hands below body_height), not the person's placement radius.
        reach = 0.0
        for j in parts:
            fp = part_footprint(hallway.furnished.parts[j])
            if fp is not None and fp[1] <= config.body_height:
                reach = max(reach, float(np.max(np.hypot(*(fp[0] - (person.x, person.y)).T))))
        out.append(
            Mover(
                parts,
                home,
                float(arc[i]),
                float(offset),
                config.mover_amplitude,
                float(rng.uniform(*config.mover_speed)),
                reach or float(person.radius),
                (float(person.x), float(person.y)),
            )
        )
    return tuple(out)


def make_world(seed: int, config: WorldConfig, camera: Camera) -> World:
    """Draw a driving world whose start is free and whose run is reachable.

    Obstacles may stand right next to the run (``route_clearance`` 0), so one
    may fall on the start pose; such a hallway is drawn again from the next
    seed of the world's own sequence, up to ``config.max_draws`` times. An
    obstacle that closes the run is taken out (:func:`reachable`), and some
    people are made to walk (:class:`Mover`).

    Args:
        seed: the world seed (the same seed gives the same hallway).
        config: how to draw it.
        camera: the robot's camera (the model's image size and field of view).

    Returns:
        The world.

    Raises:
        ConfigError: the hallway config is impossible, no draw leaves the
            start free, or the run cannot be opened.
    """
    for draw in range(config.max_draws):
        # Draw 0 keeps the original seed sequence, so worlds with a free start stay as they were.
        entropy = [seed, 5] if draw == 0 else [seed, 5, draw]
        try:
            hallway = make_hallway(
                np.random.default_rng(np.random.SeedSequence(entropy)),
                config.hallway,
                camera,
                shadow_size=config.shadow_size,
            )
        except ValueError as exc:
            raise ConfigError(f"world.hallway: {exc}") from exc
        world = _world(hallway, config.body_height, seed)
        if _start_blocked(world, config.start_clear):
            continue
        if config.dead_end_draws and _fixed_dead_ends(world, config):
            continue
        hallway, removed = _open_run(hallway, config, seed)
        hallway, removed = _open_start(hallway, config, seed, removed)
        movers = _movers(hallway, config, np.random.default_rng(np.random.SeedSequence([seed, 7])))
        return _world(hallway, config.body_height, seed, movers, removed)
    raise ConfigError(
        f"world {seed}: the start was blocked in all {config.max_draws} draws "
        f"(world.start_clear = {config.start_clear} m)"
    )


def add_box(
    world: World,
    x: float,
    y: float,
    size: tuple[float, float, float] = (0.2, 0.2, 0.25),
    yaw: float = 0.0,
    grey: float = 0.45,
    body_height: float = 0.8,
    lift: float = 0.0,
) -> World:
    """A copy of ``world`` with one more box standing on the floor.

    Args:
        world: the world.
        x, y: the box centre on the floor, metres.
        size: half-extents ``(x, y, z)``, metres.
        yaw: rotation about ``z``, radians.
        grey: the box's grey level, 0..1.
        body_height: the robot body's height for the occupancy map, metres.
        lift: the box's bottom above the floor, metres (an overhang, like a
            chair's seat without its legs).

    Returns:
        The new world (its MJCF rebuilt from the hallway's parts plus the box).
    """
    hallway = world.hallway
    name = f"added{len(hallway.furnished.obstacles)}"
    part = Part("box", (x, y, size[2] + lift), tuple(size), yaw, name, "obstacle")
    radius = math.hypot(size[0], size[1])
    furnished = Furnished(
        (*hallway.furnished.parts, part),
        (
            *hallway.furnished.obstacles,
            Obstacle("box", x, y, radius, 2 * size[2] + lift, (part,)),
        ),
        hallway.furnished.lamps,
        {**hallway.furnished.materials, name: Material((grey, grey, grey, 1.0), specular=0.05)},
        hallway.furnished.textures,
    )
    xml, assets, names, ground = hallway_mjcf(furnished, hallway.camera)
    new = replace(
        hallway,
        furnished=furnished,
        xml=xml,
        assets=assets,
        geom_names=tuple(names),
        ground=np.array(ground, bool),
    )
    return _world(new, body_height, world.seed, world.movers, world.removed)


def straight_world(
    camera: Camera, length: float = 8.0, width: float = 2.2, seed: int = 0, body_height: float = 0.8
) -> World:
    """An empty straight hallway (no turns, obstacles, clutter, alcoves or wander).

    Args:
        camera: the robot's camera.
        length: the run's length, metres.
        width: the corridor width, metres.
        seed: draws doors, lamps and textures.
        body_height: the robot body's height, metres.

    Returns:
        The world; the robot starts at the run's start facing along it.
    """
    config = HallwayConfig(
        route_length=length,
        turns=0,
        width=(width, width),
        ahead=(3.0, 3.0),
        alcoves=(0, 0),
        wander=0.0,
        carpets=(0, 0),
        obstacles=(0, 0),
        clutter=(0, 0),
    )
    hallway = make_hallway(np.random.default_rng(seed), config, camera)
    return _world(hallway, body_height, None)
