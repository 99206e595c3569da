"""Martin's primitive sets (Tables 1 and 2) on the GP package.

An individual has three *window iteration branches* ``wib0..wib2`` and one
*result-producing branch* ``rpb`` (Table 2). A window iteration branch is a
loop over window positions (Table 1, "root"), with one rectangle size and a
body evaluated at every position; its value is discarded, only its five
registers ``a..e`` remain (section 2.2). The result-producing branch reads
those fifteen registers as ``mem0a .. mem2e`` and returns the estimated row.

Semantics where the paper is silent are DESIGN.md's (vision):

- ``(iterate-vertical RECT BODY)``: the window is centred on column
  ``x-obstacle``, starts at the bottom row and moves up one pixel per step to
  the top (``H`` steps). ``(iterate-horizontal RECT BODY)``: the window moves
  along the bottom row from left to right (``W`` steps).
- Rectangle ``rWH`` is ``W`` wide and ``H`` high, centred on the window
  position and clipped to the image (:mod:`evorob.vision.perception.windows`);
  ``area`` is the clipped area in pixels.
- ``first-rect`` is 1 at the first window position of the loop, else 0; ``x``
  and ``y`` are the window position (column, row; row 0 at the top).
- Statistics terminals: ``avg-<op>`` the mean and ``sq-<op>`` the mean of
  squares of an operator image over the window, for the operators raw,
  tmedian (truncated median), mcorner (median corner), sobel and the four
  Moravec directions (``moravec-r``, ``-d``, ``-dr``, ``-dl``).
- Registers start at 0 per branch and per fitness case; ``break`` ends the
  branch's loop at once; ``if-le a b c d`` evaluates ``a`` and ``b`` and
  then only ``c`` (``a <= b``) or ``d``; ``%`` is protected (1 when the
  divisor is near 0); ``sqr`` is ``x * x``; random constants are uniform in
  ``[0, 256)``.

The domain hooks below give the GP interpreters these semantics; they read
the precomputed window statistics of :mod:`evorob.vision.perception.features` (one
array read per terminal).
"""

from __future__ import annotations

from functools import cache

import numba as nb
import numpy as np

from evorob.evolve.gp import Architecture, Branch, Domain, PrimitiveSet
from evorob.vision.perception.features import CaseFeatures
from evorob.vision.perception.windows import RECTANGLE_NAMES, RECTANGLES, STAT_NAMES, rect_bounds

__all__ = [
    "N_BRANCHES",
    "PARAMETER_NAMES",
    "VISION",
    "domain_data",
    "horswill_program_text",
    "seed_program_text",
    "vision_architecture",
]

#: Three window iteration branches and one result-producing branch (Table 2).
N_BRANCHES = 4
VERTICAL, HORIZONTAL = 0, 1
#: Domain terminals after the 16 statistics: Table 1's loop parameters.
PARAMETER_NAMES = ("area", "first-rect", "x", "y")
_AREA, _FIRST, _X, _Y = range(16, 20)
# Loop state row: rect index (the loop's parameter), loop kind, x, y, first, area.
STATE_SIZE = 6


@nb.njit(cache=True)
def vision_terminal(k, case, state, data):
    """Statistics ``k < 16`` of the current window, or a loop parameter."""
    vertical, horizontal, case_image, _column, _rects = data
    if k < 16:
        r = int(state[0])
        if state[1] == 0.0:
            return float(vertical[case, r, int(state[3]), k])
        return float(horizontal[case_image[case], r, int(state[2]), k])
    if k == _AREA:
        return state[5]
    if k == _FIRST:
        return state[4]
    if k == _X:
        return state[2]
    return state[3]


@nb.njit(cache=True)
def vision_loop_begin(k, case, state, data):
    """Start ``iterate-vertical`` (k = 0) or ``iterate-horizontal`` (k = 1): the step count."""
    vertical, horizontal, _image, _column, rects = data
    r = int(state[0])
    state[0] = float(min(max(r, 0), rects.shape[0] - 1))
    state[1] = float(k)
    if k == VERTICAL:
        return vertical.shape[2]
    return horizontal.shape[2]


@nb.njit(cache=True)
def vision_loop_step(k, step, case, state, data):
    """Move the window: up the case's column, or right along the bottom row."""
    vertical, horizontal, _image, column, rects = data
    height = vertical.shape[2]
    width = horizontal.shape[2]
    if k == VERTICAL:
        x = column[case]
        y = height - 1 - step
    else:
        x = step
        y = height - 1
    state[2] = float(x)
    state[3] = float(y)
    state[4] = 1.0 if step == 0 else 0.0
    r = int(state[0])
    x0, x1, y0, y1 = rect_bounds(x, y, rects[r, 0], rects[r, 1], width, height)
    state[5] = float((x1 - x0) * (y1 - y0))


#: The compiled semantics of Table 1's loops, parameters and statistics.
VISION = Domain(
    "vision",
    terminal=vision_terminal,
    loop_begin=vision_loop_begin,
    loop_step=vision_loop_step,
    state_size=STATE_SIZE,
)


def domain_data(features: CaseFeatures) -> tuple[np.ndarray, ...]:
    """The ``data`` tuple the hooks read, for the cases of ``features`` (in order)."""
    return (
        features.vertical,
        features.horizontal,
        np.ascontiguousarray(features.cases.image, dtype=np.int64),
        np.ascontiguousarray(features.cases.column, dtype=np.int64),
        np.ascontiguousarray(RECTANGLES, dtype=np.int64),
    )


def _window_branch(name: str, width: int, height: int) -> Branch:
    """Table 1: functions and terminals of a window iteration branch."""
    ps = PrimitiveSet(name)
    ps.add_loop("iterate-vertical", VERTICAL, params=("rect",), body="float", type="window")
    ps.add_loop("iterate-horizontal", HORIZONTAL, params=("rect",), body="float", type="window")
    for i, rect in enumerate(RECTANGLE_NAMES):
        ps.add_literal(rect, i, type="rect")
    ps.add_builtins("*", "+", "%", "-", "sqr")
    ps.add_ephemeral("R", 0.0, 256.0)
    ps.add_variable("x-obstacle", 0)
    ps.add_literal("image-max-x", width - 1)
    ps.add_literal("image-max-y", height - 1)
    for j, pname in enumerate(PARAMETER_NAMES):
        ps.add_terminal(pname, 16 + j)
    ps.add_builtins("prog2", "prog3", "if-le")
    ps.add_break()
    ps.add_registers("abcde")
    for k, stat in enumerate(STAT_NAMES):
        ps.add_terminal(stat, k)
    return Branch(name, ps, root_type="window")


def _result_branch(width: int, height: int) -> Branch:
    """Table 2: terminals and functions of the result-producing branch."""
    ps = PrimitiveSet("rpb")
    ps.add_builtins("+", "-", "*", "%", "sqr", "if-le")
    ps.add_ephemeral("R", 0.0, 256.0)
    ps.add_variable("x-obstacle", 0)
    ps.add_literal("image-max-x", width - 1)
    ps.add_literal("image-max-y", height - 1)
    for b in range(N_BRANCHES - 1):
        ps.add_memory(b, "abcde", prefix=f"mem{b}")
    return Branch("rpb", ps)


@cache
def vision_architecture(width: int = 320, height: int = 240) -> Architecture:
    """Martin's architecture for images of ``width x height`` pixels (paper: 320 x 240).

    ``image-max-x`` and ``image-max-y`` are ``width - 1`` and ``height - 1``
    (Table 1: 319 and 239).
    """
    branches = [_window_branch(f"wib{b}", width, height) for b in range(N_BRANCHES - 1)]
    return Architecture([*branches, _result_branch(width, height)], VISION)


def seed_program_text(threshold: float) -> str:
    """The seed individual of Figure 1 as S-expressions.

    Figure 1 is a Lorigo-style window iteration branch: at the first (bottom)
    ``r2020`` window remember the mean brightness in register ``a``; at every
    later window compare the mean brightness with it and, when the squared
    difference exceeds ``threshold``, write the row to register ``d`` and
    break. "A result producing branch that simply returns the d register of
    that branch" (section 2.3). The other two window branches are copies
    (their registers are not read).

    Args:
        threshold: the squared brightness difference that ends the climb (the
            paper set it "interactively"; :data:`evorob.vision.perception.baselines.BASELINES`
            holds ours, tuned on the training set).
    """
    wib = (
        "(iterate-vertical r2020 "
        "(if-le first-rect 0.5 "
        f"(if-le (sqr (- avg-raw read-a)) {float(threshold)!r} 0.0 (prog2 (set-d y) break)) "
        "(set-a avg-raw)))"
    )
    return "\n".join([f"wib0: {wib}", f"wib1: {wib}", f"wib2: {wib}", "rpb: mem0d"])


def horswill_program_text(rect: str, threshold: float) -> str:
    """Horswill's window detector (:data:`evorob.vision.perception.baselines.BASELINES`
    ``"horswill"``) written as a program of Martin's architecture.

    Climb the column with the ``rect`` window and, at the first window whose
    mean Sobel magnitude exceeds ``threshold``, write the row to register
    ``d`` and break; the result branch returns ``d`` (row 0, the top, when no
    window exceeds it): the same estimates as the baseline with these
    parameters. Not in the paper: a second seed individual beside Figure 1's
    (``gp.seed_horswill``), so that evolution starts from the stronger
    hand-written detector.

    Args:
        rect: the window's rectangle name (``RECTANGLE_NAMES``).
        threshold: the mean Sobel magnitude that ends the climb.

    Raises:
        ValueError: unknown rectangle name.
    """
    if rect not in RECTANGLE_NAMES:
        raise ValueError(f"unknown rectangle {rect!r} (known: {', '.join(RECTANGLE_NAMES)})")
    wib = f"(iterate-vertical {rect} (if-le avg-sobel {float(threshold)!r} 0.0 (prog2 (set-d y) break)))"
    return "\n".join([f"wib0: {wib}", f"wib1: {wib}", f"wib2: {wib}", "rpb: mem0d"])
