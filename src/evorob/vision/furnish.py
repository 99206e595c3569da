"""Furnishing a floor plan: walls, baseboards, doors, lamps, carpets, obstacles.

What goes into a hallway follows Martin's description of his: "glossy,
textureless grey walls" (section 2), carpet (section 1: "carpets with broad
patterns, boundaries between patterns"), and the obstacles the paper names:
"chairs or people" (section 2.4) and "small, shiny objects on the floor that
produce high gradients" (section 2.4).

Ground truth decision (the paper is silent): a part is *ground* when the robot
may drive over it: the floor, carpets and mats lying on it, and small objects
lower than ``traversable_height`` (2 cm by default). The small shiny objects
are ground, which is why a detector that fires on their gradients is wrong
about them, as the paper reports of its evolved program.

The randomised scenes add a :class:`HallwayStyle` (tile, linoleum or
patterned floors with gloss and reflections, painted walls, skirting of
several heights, lamp colours, handrails) and *roaming* obstacles: people,
chairs, boxes and bins built at the origin that the scene writer moves in
front of the camera frame by frame, so that obstacles stand on the route and
close to the robot (the paper's hard case: no ground at the bottom of a
column). The layout's draws come from their own generator, so a style never
moves a wall or a door.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from evorob.vision.layout import FloorPlan, WallFace
from evorob.vision.textures import carpet_texture, floor_texture, wall_texture

__all__ = ["HallwayStyle", "Lamp", "Material", "Obstacle", "Part", "draw_style", "furnish"]

ROLES = (
    "floor",
    "carpet",
    "wall",
    "baseboard",
    "door",
    "rail",
    "sign",
    "ceiling",
    "lamp",
    "obstacle",
    "clutter",
)


@dataclass(frozen=True)
class Material:
    """A MuJoCo material: colour, gloss and an optional texture name."""

    rgba: tuple[float, float, float, float]
    specular: float = 0.1
    shininess: float = 0.1
    emission: float = 0.0
    texture: str | None = None
    texrepeat: float = 1.0
    reflectance: float = 0.0


@dataclass(frozen=True)
class Part:
    """One geom.

    Attributes:
        kind: MuJoCo geom type: ``"box"``, ``"cylinder"``, ``"capsule"``, ``"sphere"``.
        pos: centre ``(x, y, z)``, metres.
        size: MuJoCo size (half-extents for a box; radius, half-length otherwise).
        yaw: rotation about ``z``, radians.
        material: name of a :class:`Material`.
        role: one of ``floor, carpet, wall, baseboard, door, ceiling, lamp, obstacle, clutter``.
        ground: True when the robot may drive over it (see module docstring).
        tilt: rotation about the part's own ``x`` axis after yaw, radians
            (a capsule lying down, a chair leg splayed).
    """

    kind: str
    pos: tuple[float, float, float]
    size: tuple[float, ...]
    yaw: float
    material: str
    role: str
    ground: bool = False
    tilt: float = 0.0


@dataclass(frozen=True)
class Obstacle:
    """A free-standing object on the floor.

    Attributes:
        kind: ``"box"``, ``"chair"``, ``"person"``, ``"bin"`` or ``"clutter"``.
        x, y: footprint centre, metres.
        radius: footprint radius, metres (for placement and collisions).
        height: top above the floor, metres.
        parts: its geoms.
    """

    kind: str
    x: float
    y: float
    radius: float
    height: float
    parts: tuple[Part, ...]


@dataclass(frozen=True)
class Lamp:
    """A ceiling light: an emissive panel with a spot light below it (``colour`` tints it)."""

    pos: tuple[float, float, float]
    intensity: float
    colour: tuple[float, float, float] = (1.0, 1.0, 1.0)


@dataclass(frozen=True)
class Furnished:
    """Everything placed in a floor plan (see :func:`furnish`).

    Attributes:
        parts: the static geoms (obstacles' parts included).
        obstacles: the static obstacles.
        lamps: the ceiling lights.
        materials: by name.
        textures: ``(n, n, 3)`` uint8 textures by name.
        roaming: obstacles built around the origin, moved per frame (MuJoCo
            mocap bodies; parked out of sight when unused).
        ambient: the headlight's ambient level (indirect light).
        floor: the floor covering (``carpet`` in the plain hallway).
    """

    parts: tuple[Part, ...]
    obstacles: tuple[Obstacle, ...]
    lamps: tuple[Lamp, ...]
    materials: dict[str, Material]
    textures: dict[str, np.ndarray] = field(default_factory=dict)
    roaming: tuple[Obstacle, ...] = ()
    ambient: float = 0.18
    floor: str = "carpet"


def _grey(g: float, a: float = 1.0) -> tuple[float, float, float, float]:
    return (g, g, g, a)


def _tinted(
    rng: np.random.Generator, g: float, spread: float = 0.08
) -> tuple[float, float, float, float]:
    c = np.clip(g + rng.uniform(-spread, spread, 3), 0.02, 0.98)
    return (float(c[0]), float(c[1]), float(c[2]), 1.0)


def _along(face_start, face_end, normal, t: float, out: float) -> tuple[float, float]:
    sx, sy = face_start
    ex, ey = face_end
    length = math.hypot(ex - sx, ey - sy)
    ux, uy = (ex - sx) / length, (ey - sy) / length
    return sx + ux * t + normal[0] * out, sy + uy * t + normal[1] * out


def _face_yaw(face) -> float:
    return math.atan2(face.end[1] - face.start[1], face.end[0] - face.start[0])


def _chair(rng: np.random.Generator, x: float, y: float, yaw: float, mat: str) -> list[Part]:
    seat_h = rng.uniform(0.42, 0.48)
    s = rng.uniform(0.2, 0.24)
    c, si = math.cos(yaw), math.sin(yaw)
    parts = [Part("box", (x, y, seat_h), (s, s, 0.025), yaw, mat, "obstacle")]
    back = (x - c * s, y - si * s, seat_h + 0.25)
    parts.append(Part("box", back, (0.02, s, 0.22), yaw, mat, "obstacle"))
    if rng.random() < 0.5:
        for dx, dy in ((1, 1), (1, -1), (-1, 1), (-1, -1)):
            lx = x + c * dx * (s - 0.03) - si * dy * (s - 0.03)
            ly = y + si * dx * (s - 0.03) + c * dy * (s - 0.03)
            parts.append(
                Part(
                    "cylinder", (lx, ly, seat_h / 2), (0.015, seat_h / 2), 0.0, "metal", "obstacle"
                )
            )
    else:
        # Office chair: pedestal and five spokes on the floor.
        parts.append(
            Part("cylinder", (x, y, seat_h / 2), (0.03, seat_h / 2), 0.0, "metal", "obstacle")
        )
        for k in range(5):
            a = yaw + 2 * math.pi * k / 5
            parts.append(
                Part(
                    "capsule",
                    (x + 0.15 * math.cos(a), y + 0.15 * math.sin(a), 0.04),
                    (0.02, 0.14),
                    a + math.pi / 2,
                    "baseboard",
                    "obstacle",
                    tilt=math.pi / 2,
                )
            )
    return parts


def _person(
    rng: np.random.Generator, x: float, y: float, yaw: float, trousers: str, shirt: str
) -> list[Part]:
    h = rng.uniform(1.55, 1.9)
    leg = 0.47 * h
    c, s = math.cos(yaw), math.sin(yaw)
    parts = []
    for side in (-1, 1):
        lx, ly = x - s * side * 0.1, y + c * side * 0.1
        parts.append(
            Part(
                "capsule",
                (lx, ly, leg / 2 + 0.04),
                (0.075, leg / 2 - 0.04),
                0.0,
                trousers,
                "obstacle",
            )
        )
        parts.append(
            Part(
                "box",
                (lx + c * 0.05, ly + s * 0.05, 0.04),
                (0.13, 0.05, 0.04),
                yaw,
                "baseboard",
                "obstacle",
            )
        )
    torso = 0.3 * h
    parts.append(
        Part("capsule", (x, y, leg + torso / 2), (0.17, torso / 2 - 0.1), 0.0, shirt, "obstacle")
    )
    for side in (-1, 1):
        ax, ay = x - s * side * 0.24, y + c * side * 0.24
        parts.append(
            Part("capsule", (ax, ay, leg + torso * 0.45), (0.05, 0.26), 0.0, shirt, "obstacle")
        )
    parts.append(Part("sphere", (x, y, h - 0.11), (0.105,), 0.0, "skin", "obstacle"))
    return parts


@dataclass(frozen=True)
class HallwayStyle:
    """The look of a randomised hallway (domain randomisation; see :func:`draw_style`).

    Attributes:
        floor: floor covering, one of :data:`~evorob.vision.textures.FLOOR_KINDS`.
        floor_texture: ``(n, n, 3)`` uint8 texture of the floor.
        floor_repeat: metres one texture tile covers on the floor.
        floor_specular, floor_shininess: MuJoCo material gloss of the floor.
        floor_reflectance: mirror reflection of the floor (glossy linoleum), 0..1.
        wall_grey: wall paint level, 0..1.
        wall_texture: ``(n, n, 3)`` uint8 faint mottle of the paint, or None (textureless).
        wall_specular: gloss of the walls.
        skirting_height: baseboard height, metres.
        skirting_grey: baseboard level, 0..1.
        lamp_colour: RGB tint of the lamps (warm to cool white).
        lamp_gain: factor on the lamps' intensities.
        ambient: headlight ambient level (the corridor's indirect light).
        handrail: a handrail along the walls (hospital corridors).
        door_grey: range of door levels, 0..1.
        signs_per_metre: expected notice boards, posters and signs per metre of wall.
    """

    floor: str
    floor_texture: np.ndarray
    floor_repeat: float
    floor_specular: float
    floor_shininess: float
    floor_reflectance: float
    wall_grey: float
    wall_texture: np.ndarray | None
    wall_specular: float
    skirting_height: float
    skirting_grey: float
    lamp_colour: tuple[float, float, float]
    lamp_gain: float
    ambient: float
    handrail: bool
    door_grey: tuple[float, float]
    signs_per_metre: float


#: Floor kinds and how often each is drawn: corridors of offices and hospitals
#: (corridor60 is mostly linoleum and tiles; Martin's hallway is carpet).
FLOOR_WEIGHTS = {"carpet": 0.3, "tile": 0.25, "linoleum": 0.3, "patterned": 0.15}

#: Per floor kind: (specular, shininess, reflectance, texture metres) ranges.
_FLOOR_FINISH = {
    "carpet": ((0.0, 0.05), (0.02, 0.1), (0.0, 0.0), (0.5, 1.2)),
    "tile": ((0.3, 0.7), (0.5, 0.9), (0.0, 0.12), (0.8, 2.0)),
    "linoleum": ((0.4, 1.0), (0.6, 0.95), (0.05, 0.3), (1.0, 3.0)),
    "patterned": ((0.1, 0.5), (0.3, 0.7), (0.0, 0.1), (0.5, 2.0)),
}


def draw_style(rng: np.random.Generator, floor: str | None = None) -> HallwayStyle:
    """Draw the look of a hallway.

    The ranges are set so that the rendered images span the brightness,
    contrast and edge density of real corridor photographs (docs/vision.md,
    "Rendered scenes", gives the rule and the comparison).

    Args:
        rng: random source of the style (kept apart from the layout's, so that
            a plain hallway of the same seed has the same layout).
        floor: the floor kind; drawn with :data:`FLOOR_WEIGHTS` when None.

    Returns:
        The style.
    """
    kinds = list(FLOOR_WEIGHTS)
    drawn = str(rng.choice(kinds, p=list(FLOOR_WEIGHTS.values())))
    floor = drawn if floor is None else floor
    if floor not in _FLOOR_FINISH:
        raise ValueError(f"unknown floor kind {floor!r} (known: {', '.join(kinds)})")
    spec, shine, refl, metres = _FLOOR_FINISH[floor]
    wall_grey = float(rng.uniform(0.5, 0.95))
    warmth = float(rng.uniform(-1.0, 1.0))
    # Warm (tungsten-like) to cool (fluorescent) white, normalised to green = 1.
    lamp_colour = (1.0 + 0.12 * warmth, 1.0, 1.0 - 0.15 * warmth)
    return HallwayStyle(
        floor=floor,
        floor_texture=floor_texture(rng, floor),
        floor_repeat=float(rng.uniform(*metres)),
        floor_specular=float(rng.uniform(*spec)),
        floor_shininess=float(rng.uniform(*shine)),
        floor_reflectance=float(rng.uniform(*refl)) if rng.random() < 0.7 else 0.0,
        wall_grey=wall_grey,
        wall_texture=wall_texture(rng, wall_grey) if rng.random() < 0.6 else None,
        wall_specular=float(rng.uniform(0.1, 0.7)),
        skirting_height=float(rng.uniform(0.06, 0.16)),
        skirting_grey=float(rng.uniform(0.05, 0.7)),
        lamp_colour=lamp_colour,
        lamp_gain=float(rng.uniform(0.6, 1.2)),
        ambient=float(rng.uniform(0.1, 0.28)),
        handrail=bool(rng.random() < 0.35),
        door_grey=(0.15, 0.9),
        signs_per_metre=float(rng.uniform(0.1, 0.6)),
    )


def furnish(
    plan: FloorPlan,
    rng: np.random.Generator,
    *,
    wall_height: float = 2.5,
    wall_thickness: float = 0.1,
    doors_per_metre: float = 0.18,
    lamp_spacing: float = 2.4,
    carpets: tuple[int, int] = (0, 3),
    obstacles: tuple[int, int] = (4, 9),
    clutter: tuple[int, int] = (3, 8),
    kinds: tuple[str, ...] = ("box", "chair", "person", "bin"),
    route_clearance: float = 0.2,
    traversable_height: float = 0.02,
    style: HallwayStyle | None = None,
    roaming: int = 0,
    style_rng: np.random.Generator | None = None,
) -> Furnished:
    """Place walls, baseboards, doors, lamps, carpets and obstacles in a floor plan.

    Args:
        plan: the floor plan.
        rng: random source of the layout.
        wall_height: metres.
        wall_thickness: metres.
        doors_per_metre: expected doors per metre of wall face.
        lamp_spacing: ceiling lamps every so many metres along each leg.
        carpets: range (inclusive) of patterned carpets laid on the floor.
        obstacles: range (inclusive) of obstacles (kinds from ``kinds``).
        clutter: range (inclusive) of small shiny objects on the floor.
        kinds: obstacle kinds to draw from.
        route_clearance: obstacles keep this far (plus their radius) from the route, metres.
        traversable_height: parts lower than this are ground, metres.
        style: the randomised look (floor, walls, skirting, lamps, signs and
            posters on the walls); None for the plain hallway of the paper
            (carpet, textureless grey walls).
        roaming: obstacles built at the origin for placing per frame (see
            :attr:`Furnished.roaming`).
        style_rng: random source of the wall signs and the roaming obstacles
            (required with ``style`` or ``roaming > 0``).

    Returns:
        The furnished hallway's parts, obstacles, lamps, materials and textures.

    Raises:
        ValueError: an unknown obstacle kind, or ``style`` or ``roaming`` without ``style_rng``.
    """
    # The order of the draws below is the plain hallway's: a style changes
    # materials and sizes, never what the layout generator draws next.
    tex, mats = _base_materials(rng)
    if style is not None:
        _apply_style(style, tex, mats)
    skirting = 0.1 if style is None else style.skirting_height
    if (style is not None or roaming > 0) and style_rng is None:
        raise ValueError("a style and roaming obstacles need style_rng")
    parts = _shell(plan, wall_height, wall_thickness)
    doors: list[tuple[WallFace, list[tuple[float, float]]]] = []
    for face in plan.faces():
        face_parts, spans = _face_fittings(face, rng, doors_per_metre, skirting)
        parts += face_parts
        doors.append((face, spans))
    lamps, lamp_parts = _lamps(plan, rng, wall_height, lamp_spacing, style)
    parts += lamp_parts
    parts += _rugs(plan, rng, carpets, tex, mats)
    placed = _place_obstacles(
        plan, rng, mats, obstacles, clutter, kinds, route_clearance, traversable_height
    )
    if style is not None:
        if style.handrail:
            parts += _handrails(plan)
        parts += _wall_signs(doors, style_rng, style.signs_per_metre, mats)
    roam: tuple[Obstacle, ...] = ()
    if roaming > 0:
        roam = _roaming(style_rng, roaming, kinds, mats, traversable_height)
    if style is not None:
        _texture_obstacles([*placed, *roam], style_rng, mats, tex)
    all_parts = tuple(parts) + tuple(p for o in placed for p in o.parts)
    ambient = 0.18 if style is None else style.ambient
    floor = "carpet" if style is None else style.floor
    return Furnished(all_parts, tuple(placed), tuple(lamps), mats, tex, roam, ambient, floor)


def _base_materials(rng: np.random.Generator) -> tuple[dict[str, np.ndarray], dict[str, Material]]:
    """The plain hallway's carpet texture and materials (section 2: grey glossy walls)."""
    # The hallway's own carpet: mostly fine texture with a quiet pattern; the
    # bold patterns come from the rugs and mats laid on it.
    floor_kind = str(
        rng.choice(
            ["plain", "blotches", "tiles", "stripes", "checker", "diamonds"],
            p=[0.3, 0.25, 0.15, 0.1, 0.1, 0.1],
        )
    )
    floor_tex, _ = carpet_texture(rng, floor_kind, contrast=rng.uniform(4.0, 20.0))
    tex = {"carpet0": floor_tex}
    wall_grey = rng.uniform(0.55, 0.75)
    mats: dict[str, Material] = {
        "carpet0": Material(
            _grey(1.0), 0.02, 0.05, texture="carpet0", texrepeat=1.0 / rng.uniform(0.5, 1.2)
        ),
        # Section 2: "glossy, textureless grey walls".
        "wall": Material(_tinted(rng, wall_grey, 0.02), specular=0.6, shininess=0.7),
        "baseboard": Material(_grey(rng.uniform(0.05, 0.25)), specular=0.3, shininess=0.4),
        "door": Material(_tinted(rng, rng.uniform(0.25, 0.55), 0.05), specular=0.25, shininess=0.3),
        "frame": Material(_tinted(rng, rng.uniform(0.4, 0.85), 0.03), specular=0.4, shininess=0.5),
        "ceiling": Material(_grey(0.85), specular=0.0),
        "lamp": Material(_grey(1.0), emission=1.0),
        "metal": Material(_grey(0.75), specular=1.0, shininess=1.0),
        "skin": Material(_tinted(rng, 0.6, 0.1), specular=0.1),
    }
    return tex, mats


def _apply_style(
    style: HallwayStyle, tex: dict[str, np.ndarray], mats: dict[str, Material]
) -> None:
    """Swap the plain floor, walls, skirting and doors for the style's (in place)."""
    tex["carpet0"] = style.floor_texture
    mats["carpet0"] = Material(
        _grey(1.0),
        style.floor_specular,
        style.floor_shininess,
        texture="carpet0",
        texrepeat=1.0 / style.floor_repeat,
        reflectance=style.floor_reflectance,
    )
    g = style.wall_grey
    if style.wall_texture is not None:
        tex["wallpaint"] = style.wall_texture
        mats["wall"] = Material(
            _grey(1.0), style.wall_specular, 0.5, texture="wallpaint", texrepeat=1.0 / 1.5
        )
    else:
        mats["wall"] = Material((g, g, g, 1.0), specular=style.wall_specular, shininess=0.6)
    s = style.skirting_grey
    mats["baseboard"] = Material((s, s, s, 1.0), specular=0.3, shininess=0.4)
    # Doors differ from the walls in level (a door is an edge to learn, not ground).
    d = float(np.clip(g + (0.35 if g < 0.6 else -0.35), *style.door_grey))
    mats["door"] = Material((d, d * 0.97, d * 0.92, 1.0), specular=0.3, shininess=0.4)


def _shell(plan: FloorPlan, wall_height: float, wall_thickness: float) -> list[Part]:
    """The floor plane, the wall solids and the ceiling."""
    parts: list[Part] = [
        Part("plane", (0.0, 0.0, 0.0), (0.0, 0.0, 0.05), 0.0, "carpet0", "floor", True)
    ]
    for x0, y0, x1, y1 in plan.wall_boxes(wall_thickness):
        centre = ((x0 + x1) / 2, (y0 + y1) / 2, wall_height / 2)
        half = ((x1 - x0) / 2, (y1 - y0) / 2, wall_height / 2)
        parts.append(Part("box", centre, half, 0.0, "wall", "wall"))
    lo = np.array(plan.origin)
    hi = lo + plan.cell * np.array(plan.floor.shape[::-1])
    parts.append(
        Part(
            "box",
            (*((lo + hi) / 2), wall_height + 0.05),
            (*((hi - lo) / 2), 0.05),
            0.0,
            "ceiling",
            "ceiling",
        )
    )
    return parts


def _door(face: WallFace, t: float, w: float, h: float) -> list[Part]:
    """A door ``w`` wide and ``h`` high centred ``t`` metres along a wall face, with its frame."""
    yaw = _face_yaw(face)
    cx, cy = _along(face.start, face.end, face.normal, t, 0.0)
    parts = [Part("box", (cx, cy, h / 2), (w / 2, 0.015, h / 2), yaw, "door", "door")]
    for side in (-1, 1):
        jx, jy = _along(face.start, face.end, face.normal, t + side * (w / 2 + 0.03), 0.0)
        parts.append(
            Part("box", (jx, jy, h / 2 + 0.02), (0.03, 0.025, h / 2 + 0.02), yaw, "frame", "door")
        )
    parts.append(Part("box", (cx, cy, h + 0.05), (w / 2 + 0.06, 0.025, 0.03), yaw, "frame", "door"))
    hx, hy = _along(face.start, face.end, face.normal, t + 0.4 * w, 0.05)
    parts.append(Part("sphere", (hx, hy, 0.95), (0.03,), 0.0, "metal", "door"))
    return parts


def _face_fittings(
    face: WallFace, rng: np.random.Generator, doors_per_metre: float, skirting: float
) -> tuple[list[Part], list[tuple[float, float]]]:
    """Doors (kept apart) along one wall face, and baseboards ``skirting`` high between them.

    Returns:
        The parts and the doors' spans ``(start, end)`` along the face, metres.
    """
    spans: list[tuple[float, float]] = []
    parts: list[Part] = []
    n_doors = rng.poisson(doors_per_metre * face.length) if face.length > 1.6 else 0
    for _ in range(n_doors):
        w = rng.uniform(0.8, 1.0)
        t = rng.uniform(0.35 + w / 2, face.length - 0.35 - w / 2) if face.length > w + 0.7 else None
        if t is None or any(abs(t - (a + b) / 2) < (b - a) / 2 + w / 2 + 0.3 for a, b in spans):
            continue
        spans.append((t - w / 2, t + w / 2))
        parts += _door(face, t, w, rng.uniform(2.0, 2.15))
    yaw = _face_yaw(face)
    edges = sorted([0.0] + [v for s in spans for v in s] + [face.length])
    for a, b in zip(edges[::2], edges[1::2], strict=True):
        if b - a < 0.02:
            continue
        bx, by = _along(face.start, face.end, face.normal, (a + b) / 2, 0.0075)
        half = ((b - a) / 2, 0.0075, skirting / 2)
        parts.append(Part("box", (bx, by, skirting / 2), half, yaw, "baseboard", "baseboard"))
    return parts, spans


def _wall_signs(
    doors: list[tuple[WallFace, list[tuple[float, float]]]],
    rng: np.random.Generator,
    per_metre: float,
    mats: dict[str, Material],
) -> list[Part]:
    """Notice boards, posters, signs and switches on the walls, clear of the doors."""
    parts: list[Part] = []
    for face, spans in doors:
        if face.length < 0.8:
            continue
        yaw = _face_yaw(face)
        taken = list(spans)
        for _ in range(rng.poisson(per_metre * face.length)):
            w, h = rng.uniform(0.08, 1.0), rng.uniform(0.08, 0.9)
            if face.length < w + 0.2:
                continue
            t = rng.uniform(0.1 + w / 2, face.length - 0.1 - w / 2)
            if any(a - w / 2 - 0.05 < t < b + w / 2 + 0.05 for a, b in taken):
                continue
            taken.append((t - w / 2, t + w / 2))
            name = f"sign{len(parts)}"
            mats[name] = Material(_tinted(rng, rng.uniform(0.05, 0.95), 0.05), specular=0.3)
            z = rng.uniform(max(0.3, h / 2 + 0.2), 1.9 - h / 2)
            x, y = _along(face.start, face.end, face.normal, t, 0.01)
            parts.append(Part("box", (x, y, z), (w / 2, 0.01, h / 2), yaw, name, "sign"))
    return parts


def _lamps(
    plan: FloorPlan,
    rng: np.random.Generator,
    wall_height: float,
    lamp_spacing: float,
    style: HallwayStyle | None,
) -> tuple[list[Lamp], list[Part]]:
    """Ceiling lamps along each leg's centreline: the lights and their emissive panels."""
    colour = (1.0, 1.0, 1.0) if style is None else style.lamp_colour
    gain = 1.0 if style is None else style.lamp_gain
    lamps: list[Lamp] = []
    parts: list[Part] = []
    for x0, y0, x1, y1, _w in plan.legs:
        length = math.hypot(x1 - x0, y1 - y0)
        offset = rng.uniform(0.3, lamp_spacing)
        for t in np.arange(offset, length, lamp_spacing):
            px, py = x0 + (x1 - x0) * t / length, y0 + (y1 - y0) * t / length
            intensity = rng.uniform(0.6, 0.9) * gain
            lamps.append(Lamp((px, py, wall_height - 0.02), intensity, colour))
            parts.append(
                Part("box", (px, py, wall_height - 0.005), (0.3, 0.3, 0.005), 0.0, "lamp", "lamp")
            )
    return lamps, parts


def _rugs(
    plan: FloorPlan,
    rng: np.random.Generator,
    carpets: tuple[int, int],
    tex: dict[str, np.ndarray],
    mats: dict[str, Material],
) -> list[Part]:
    """Patterned carpets and mats: ground, with pattern boundaries (section 1)."""
    parts: list[Part] = []
    for k in range(int(rng.integers(carpets[0], carpets[1] + 1))):
        name = f"carpet{k + 1}"
        tex[name], _ = carpet_texture(rng)
        mats[name] = Material(
            _grey(1.0), 0.02, 0.05, texture=name, texrepeat=1.0 / rng.uniform(0.3, 1.0)
        )
        x0, y0, x1, y1, w = plan.legs[int(rng.integers(len(plan.legs)))]
        t = rng.uniform(0.1, 0.9)
        cx, cy = x0 + (x1 - x0) * t, y0 + (y1 - y0) * t
        yaw = math.atan2(y1 - y0, x1 - x0)
        half = (rng.uniform(0.4, 1.5), rng.uniform(0.3, max(0.35, w / 2 - 0.1)))
        # Each carpet a millimetre above the last, so that overlaps never z-fight.
        z = 0.001 * (k + 1)
        parts.append(Part("box", (cx, cy, z), (*half, z), yaw, name, "carpet", True))
    return parts


def _place_obstacles(
    plan: FloorPlan,
    rng: np.random.Generator,
    mats: dict[str, Material],
    obstacles: tuple[int, int],
    clutter: tuple[int, int],
    kinds: tuple[str, ...],
    route_clearance: float,
    traversable_height: float,
) -> list[Obstacle]:
    """Obstacles off the route, clear of walls and of each other, and clutter anywhere."""
    dist = plan.wall_distance()
    placed: list[Obstacle] = []
    shade = {
        "shirt": _tinted(rng, rng.uniform(0.2, 0.8), 0.2),
        "trousers": _tinted(rng, rng.uniform(0.1, 0.5), 0.1),
    }
    mats["shirt"] = Material(shade["shirt"], specular=0.05)
    mats["trousers"] = Material(shade["trousers"], specular=0.05)
    floor_cells = np.argwhere(plan.floor)
    n_obst = int(rng.integers(obstacles[0], obstacles[1] + 1))
    n_clut = int(rng.integers(clutter[0], clutter[1] + 1))
    wanted = [str(rng.choice(kinds)) for _ in range(n_obst)] + ["clutter"] * n_clut
    for i, kind in enumerate(wanted):
        for _attempt in range(60):
            iy, ix = floor_cells[int(rng.integers(len(floor_cells)))]
            x = plan.origin[0] + (ix + rng.random()) * plan.cell
            y = plan.origin[1] + (iy + rng.random()) * plan.cell
            obst = _make_obstacle(kind, x, y, rng, mats, f"obj{i}", traversable_height)
            if dist[iy, ix] < obst.radius + 0.02:
                continue
            if (
                kind != "clutter"
                and plan.route.distance(np.array([[x, y]]))[0] < obst.radius + route_clearance
            ):
                continue
            if any(math.hypot(x - o.x, y - o.y) < obst.radius + o.radius + 0.05 for o in placed):
                continue
            placed.append(obst)
            break
    return placed


def _handrails(plan: FloorPlan) -> list[Part]:
    """A round rail 0.9 m up along every wall face longer than a metre."""
    parts = []
    for face in plan.faces():
        if face.length < 1.0:
            continue
        x, y = _along(face.start, face.end, face.normal, face.length / 2, 0.06)
        yaw = _face_yaw(face)
        parts.append(
            Part("box", (x, y, 0.9), (face.length / 2 - 0.05, 0.02, 0.03), yaw, "frame", "rail")
        )
    return parts


#: Materials shared by many parts that keep their plain finish.
_UNTEXTURED = ("metal", "baseboard", "skin", "frame")


def _texture_obstacles(
    obstacles: list[Obstacle],
    rng: np.random.Generator,
    mats: dict[str, Material],
    tex: dict[str, np.ndarray],
    share: float = 0.7,
) -> None:
    """Give most obstacle materials a pattern (printed boxes, clothes, upholstery).

    Without it the obstacles of a render are flat colour and the floors
    textured: a detector could learn "texture means floor", which real
    corridors (patterned clothes, printed cartons) do not bear out.
    """
    names = sorted({p.material for o in obstacles for p in o.parts} - set(_UNTEXTURED))
    for name in names:
        if rng.random() >= share:
            continue
        m = mats[name]
        grey = 255.0 * float(np.mean(m.rgba[:3]))
        kind = str(rng.choice(["stripes", "checker", "blotches", "dots", "plain"]))
        texture, _ = carpet_texture(
            rng, kind, size=64, base=grey, contrast=rng.uniform(15.0, 60.0), fibre=rng.uniform(1, 6)
        )
        tex[f"{name}tex"] = texture
        mats[name] = Material(
            (1.0, 1.0, 1.0, 1.0),
            m.specular,
            m.shininess,
            texture=f"{name}tex",
            texrepeat=1.0 / rng.uniform(0.1, 0.5),
        )


def _roaming(
    rng: np.random.Generator,
    n: int,
    kinds: tuple[str, ...],
    mats: dict[str, Material],
    traversable_height: float,
) -> tuple[Obstacle, ...]:
    """``n`` obstacles at the origin, one of each kind in turn, with their own materials."""
    out = []
    for k in range(n):
        kind = kinds[k % len(kinds)]
        name = f"roam{k}"
        if kind == "person":
            mats[f"{name}shirt"] = Material(_tinted(rng, rng.uniform(0.1, 0.9), 0.2), specular=0.05)
            mats[f"{name}trousers"] = Material(
                _tinted(rng, rng.uniform(0.05, 0.6), 0.1), specular=0.05
            )
        out.append(_make_obstacle(kind, 0.0, 0.0, rng, mats, name, traversable_height))
    return tuple(out)


def _make_obstacle(
    kind: str,
    x: float,
    y: float,
    rng: np.random.Generator,
    mats: dict[str, Material],
    name: str,
    traversable_height: float,
) -> Obstacle:
    """One obstacle of ``kind`` at ``(x, y)``; adds its material to ``mats``."""
    yaw = rng.uniform(0, 2 * math.pi)
    if kind == "box":
        mats[name] = Material(_tinted(rng, rng.uniform(0.35, 0.8), 0.06), specular=0.05)
        hx, hy, hz = rng.uniform(0.1, 0.3), rng.uniform(0.1, 0.3), rng.uniform(0.08, 0.35)
        parts = [Part("box", (x, y, hz), (hx, hy, hz), yaw, name, "obstacle")]
        return Obstacle(kind, x, y, math.hypot(hx, hy), 2 * hz, tuple(parts))
    if kind == "chair":
        mats[name] = Material(_tinted(rng, rng.uniform(0.1, 0.7), 0.1), specular=0.2)
        return Obstacle(kind, x, y, 0.33, 0.95, tuple(_chair(rng, x, y, yaw, name)))
    if kind == "person":
        # A roaming person has its own clothes; the static ones share theirs.
        own = f"{name}shirt" in mats
        trousers, shirt = (f"{name}trousers", f"{name}shirt") if own else ("trousers", "shirt")
        parts = _person(rng, x, y, yaw, trousers, shirt)
        return Obstacle(kind, x, y, 0.3, max(p.pos[2] + p.size[0] for p in parts), tuple(parts))
    if kind == "bin":
        mats[name] = Material(
            _tinted(rng, rng.uniform(0.1, 0.8), 0.05), specular=0.5, shininess=0.6
        )
        r, h = rng.uniform(0.12, 0.22), rng.uniform(0.3, 0.7)
        return Obstacle(
            kind, x, y, r, h, (Part("cylinder", (x, y, h / 2), (r, h / 2), 0.0, name, "obstacle"),)
        )
    if kind == "clutter":
        # Section 2.4: "centimeter long pieces of metal or other small, shiny objects".
        length = rng.uniform(0.01, 0.05)
        h = rng.uniform(0.002, 0.012)
        if rng.random() < 0.5:
            part = Part(
                "box",
                (x, y, h / 2),
                (length / 2, rng.uniform(0.003, 0.01), h / 2),
                yaw,
                "metal",
                "clutter",
            )
        else:
            part = Part(
                "capsule",
                (x, y, h / 2),
                (h / 2, length / 2),
                yaw,
                "metal",
                "clutter",
                tilt=math.pi / 2,
            )
        part = Part(**{**part.__dict__, "ground": h < traversable_height})
        return Obstacle(kind, x, y, length / 2, h, (part,))
    raise ValueError(f"unknown obstacle kind {kind!r}")
