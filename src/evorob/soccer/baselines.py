"""Selectors without evolution: each module alone, and fixed-priority hand selectors.

DESIGN.md asks that module gains the paper does not give be chosen so that no
single module solves the task alone (the paper, section 5.1: m11 "can not
succeed in moving to the offensive position" by itself). This module measures
it. A fixed-priority selector is an ordered list of modules; it is written as
a selector of the paper's own form (Eq. 3 and 4) with constant values: module
``order[k]`` gets ``V = exp(-k)`` (one centre with ``W = 0``, the constant
term of :func:`~evorob.soccer.selector.value_coefficients` set to ``k``), and
the modules not listed ``exp(-1000)``. Eq. 3 then runs the first executable
module of the list; without activation constraints every module is
executable, so the first one always runs.

"Module i alone" is the list ``(m_i, m3 stop)``: m_i whenever it is
executable, otherwise the robot stands still, so nothing but m_i moves it.

Every selector is scored under the conditions ``none``, ``termination`` and
``activation`` (the ``proposed`` condition differs only in learned p_i, which
a hand selector does not have) on the same ``trials`` start positions.
"""

from __future__ import annotations

import csv
import io
import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from evorob.errors import ConfigError
from evorob.io import atomic_write_text
from evorob.soccer.cameras import camera_params
from evorob.soccer.config import SoccerConfig
from evorob.soccer.modules import (
    FORWARD,
    KICK,
    MODULE_NAMES,
    N_MODULES,
    OFFENSIVE,
    SEARCH,
    SHOOT,
    STOP,
    default_sustain,
    module_params,
)
from evorob.soccer.physics import physics_params
from evorob.soccer.problem import CONSTRAINTS
from evorob.soccer.rollout import draw_trials, run_theta
from evorob.soccer.selector import N_PAIRS, N_X, PHI_SIZE

__all__ = [
    "BASELINE_CONDITIONS",
    "HAND_SELECTORS",
    "BaselineRow",
    "priority_theta",
    "score_selectors",
    "single_and_hand_selectors",
    "write_rows",
]

#: Conditions a hand selector can be run under (p_i are the paper's fixed ones).
BASELINE_CONDITIONS: tuple[str, ...] = ("none", "termination", "activation")

#: Hand selectors: name -> priority list (first executable module runs).
HAND_SELECTORS: dict[str, tuple[int, ...]] = {
    "m11, else search, else forward": (OFFENSIVE, SEARCH, FORWARD),
    "shoot, else m11, else search, else forward": (SHOOT, OFFENSIVE, SEARCH, FORWARD),
    "kick, else m11, else search, else forward": (KICK, OFFENSIVE, SEARCH, FORWARD),
}

_UNLISTED = 1000.0


def priority_theta(order: tuple[int, ...]) -> np.ndarray:
    """Value coefficients of a fixed-priority selector.

    Args:
        order: module indices (0..10), highest priority first, no repeats.

    Returns:
        ``(11, 1, PHI_SIZE)`` float64: ``q_i(x) = k`` for ``order[k]``, 1000 otherwise.

    Raises:
        ConfigError: an index out of range or repeated.
    """
    if len(set(order)) != len(order) or not all(0 <= i < N_MODULES for i in order):
        raise ConfigError(f"priority list {order}: indices must be distinct, in 0..10")
    theta = np.zeros((N_MODULES, 1, PHI_SIZE))
    theta[:, 0, N_PAIRS + N_X] = _UNLISTED  # the constant term of phi
    for k, i in enumerate(order):
        theta[i, 0, N_PAIRS + N_X] = float(k)
    return theta


@dataclass(frozen=True)
class BaselineRow:
    """The outcome of one selector under one condition.

    Attributes:
        selector: its name; condition: ``none``, ``termination`` or ``activation``.
        trials: trials played; goals, own_goals, kicks, touches: totals.
        goal_rate: goals / trials; mean_steps: mean trial length, steps.
    """

    selector: str
    condition: str
    trials: int
    goals: int
    own_goals: int
    kicks: int
    touches: int
    goal_rate: float
    mean_steps: float


def score_selectors(
    config: SoccerConfig,
    selectors: dict[str, tuple[int, ...]],
    *,
    trials: int = 300,
    seed: int = 0,
    conditions: tuple[str, ...] = BASELINE_CONDITIONS,
) -> list[BaselineRow]:
    """Play ``trials`` trials of every selector under every condition.

    All selectors and conditions meet the same start positions and random
    streams (drawn from ``seed``), so differences are the selectors' own.

    Raises:
        ConfigError: ``trials < 1`` or an unknown condition.
    """
    if trials < 1:
        raise ConfigError(f"trials: must be >= 1, got {trials}")
    for condition in conditions:
        if condition not in BASELINE_CONDITIONS:
            raise ConfigError(f"condition {condition!r} is not one of {BASELINE_CONDITIONS}")
    names = list(selectors)
    theta = np.stack([priority_theta(selectors[k]) for k in names])
    sustain = np.tile(default_sustain(config), (len(names), 1))
    starts, streams = draw_trials(np.random.default_rng(seed), trials, config.trial)
    starts = np.tile(starts, (len(names), 1))
    streams = np.tile(streams, len(names))
    owner = np.repeat(np.arange(len(names)), trials)
    pp, cp, mp = physics_params(config), camera_params(config), module_params(config)
    rows = []
    for condition in conditions:
        use_activation, use_termination, _ = CONSTRAINTS[condition]
        res = run_theta(
            config,
            pp,
            cp,
            mp,
            sustain,
            theta,
            starts,
            streams,
            owner,
            use_activation=use_activation,
            use_termination=use_termination,
        )
        for g, name in enumerate(names):
            rows_g = slice(g * trials, (g + 1) * trials)
            goals = int(res.goals[rows_g].sum())
            rows.append(
                BaselineRow(
                    selector=name,
                    condition=condition,
                    trials=trials,
                    goals=goals,
                    own_goals=int(res.own_goals[rows_g].sum()),
                    kicks=int(res.kicks[rows_g].sum()),
                    touches=int(res.touches[rows_g].sum()),
                    goal_rate=goals / trials,
                    mean_steps=float(res.steps[rows_g].mean()),
                )
            )
    return rows


def single_and_hand_selectors() -> dict[str, tuple[int, ...]]:
    """Each of the 11 modules alone (``(m_i, stop)``), then :data:`HAND_SELECTORS`."""
    out = {f"{MODULE_NAMES[i]} alone": (i,) if i == STOP else (i, STOP) for i in range(11)}
    out.update(HAND_SELECTORS)
    return out


def write_rows(
    rows: list[BaselineRow], stem: str | Path, meta: dict[str, Any] | None = None
) -> tuple[Path, Path]:
    """Write ``<stem>.csv`` and ``<stem>.json`` (rows plus ``meta``), atomically."""
    stem = Path(stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    fields = list(BaselineRow.__dataclass_fields__)
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=fields, lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: getattr(row, k) for k in fields})
    csv_path = stem.parent / f"{stem.name}.csv"  # not with_suffix: a stem may hold dots
    json_path = stem.parent / f"{stem.name}.json"
    atomic_write_text(csv_path, buf.getvalue())
    payload = {
        "meta": {"written_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()), **(meta or {})},
        "rows": [{k: getattr(row, k) for k in fields} for row in rows],
    }
    atomic_write_text(json_path, json.dumps(payload, indent=1) + "\n")
    return csv_path, json_path
