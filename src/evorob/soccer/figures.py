"""Figures 9, 10 and 11 of the paper, drawn from arrays (PNG, written atomically).

- :func:`plot_scores` (Figure 9): the average score per generation of each
  condition, mean over seeds with a 95 % confidence band (Student t, from
  :mod:`evorob.stats`: none below 3 seeds).
- :func:`plot_module_sequences` (Figure 10): which module ran at each moment
  of one trial, one panel per condition.
- :func:`plot_trajectories` (Figure 11): robot and ball paths on the field,
  with the elapsed time marked in seconds.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from matplotlib.patches import Circle, Rectangle

from evorob.plotting import plt, save_figure
from evorob.soccer.config import FieldConfig
from evorob.soccer.modules import MODULE_NAMES, N_MODULES
from evorob.stats import per_generation_band

__all__ = [
    "draw_field",
    "plot_module_sequences",
    "plot_scores",
    "plot_trajectories",
]

CONDITION_LABELS = {
    "none": "(1) no constraints",
    "termination": "(2) termination constraints",
    "activation": "(3) activation + termination",
    "proposed": "(4) proposed (learned p)",
}
CONDITION_COLOURS = {
    "none": "tab:gray",
    "termination": "tab:orange",
    "activation": "tab:blue",
    "proposed": "tab:red",
}


def plot_scores(
    curves: Mapping[str, np.ndarray],
    path: str | Path,
    *,
    maximum: float | None = None,
    ylabel: str = "average score (goals in the trials of one individual)",
    title: str = "Figure 9: average of scores",
) -> Path:
    """Figure 9: score per generation, mean over seeds with a 95 % band.

    Args:
        curves: condition -> ``(seeds, generations)`` scores.
        path: the PNG to write.
        maximum: draw the largest possible score (the number of trials).
    """
    fig, ax = plt.subplots(figsize=(7.0, 4.4))
    spare = iter(["tab:purple", "tab:green", "tab:brown", "tab:pink", "tab:olive", "tab:cyan"])
    for name, values in curves.items():
        values = np.asarray(values, dtype=np.float64)
        mean, lo, hi = per_generation_band(values)
        gens = np.arange(len(mean))
        colour = CONDITION_COLOURS.get(name) or next(spare, None)
        label = f"{CONDITION_LABELS.get(name, name)} (n = {len(values)})"
        ax.plot(gens, mean, color=colour, label=label)
        ax.fill_between(gens, lo, hi, color=colour, alpha=0.2, lw=0)
    if maximum is not None:
        ax.axhline(maximum, color="k", lw=0.8, ls=":")
        ax.set_ylim(0, maximum * 1.05)
    ax.set_xlabel("generation")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    return save_figure(fig, path)


def plot_module_sequences(
    sequences: Mapping[str, np.ndarray],
    path: str | Path,
    *,
    dt: float,
    outcomes: Mapping[str, str] | None = None,
    title: str = "Figure 10: sequences of the selected modules",
) -> Path:
    """Figure 10: the running module over time, one panel per entry.

    Args:
        sequences: label -> ``(steps,)`` module indices (NaN after the trial ended).
        path: the PNG to write.
        dt: seconds per step.
        outcomes: label -> a note for the panel title (e.g. "goal at 7.3 s").
    """
    n = len(sequences)
    fig, axes = plt.subplots(n, 1, figsize=(7.0, 1.9 * n + 0.6), squeeze=False, sharex=True)
    for ax, (label, seq) in zip(axes[:, 0], sequences.items()):
        seq = np.asarray(seq, dtype=np.float64)
        t = np.arange(len(seq)) * dt
        ok = np.isfinite(seq)
        ax.step(t[ok], seq[ok] + 1, where="post", color="k", lw=0.9)
        ax.set_yticks(range(1, N_MODULES + 1))
        ax.set_yticklabels([f"m{i + 1}" for i in range(N_MODULES)], fontsize=6)
        ax.set_ylim(0.5, N_MODULES + 0.5)
        note = f": {outcomes[label]}" if outcomes and label in outcomes else ""
        ax.set_title(f"{CONDITION_LABELS.get(label, label)}{note}", fontsize=9)
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle(title, fontsize=10)
    return save_figure(fig, path)


def draw_field(ax, field: FieldConfig) -> None:
    """Field outline, goals (own goal blue at -x, opponent goal yellow at +x)."""
    hl, hw, gh = field.length / 2, field.width / 2, field.goal_width / 2
    ax.add_patch(Rectangle((-hl, -hw), 2 * hl, 2 * hw, fill=True, color="#3a7d44", alpha=0.25))
    ax.plot([-hl, hl, hl, -hl, -hl], [-hw, -hw, hw, hw, -hw], color="k", lw=1.2)
    ax.plot([0, 0], [-hw, hw], color="w", lw=0.8)
    ax.add_patch(Rectangle((-hl - 0.3, -gh), 0.3, 2 * gh, color="tab:blue", alpha=0.8))
    ax.add_patch(Rectangle((hl, -gh), 0.3, 2 * gh, color="gold", alpha=0.9))
    ax.set_aspect("equal")
    ax.set_xlim(-hl - 0.4, hl + 0.4)
    ax.set_ylim(-hw - 0.2, hw + 0.2)
    ax.set_xticks([])
    ax.set_yticks([])


def plot_trajectories(
    trajectories: np.ndarray,
    path: str | Path,
    *,
    field: FieldConfig,
    dt: float,
    robot_radius: float,
    ball_radius: float,
    labels: Sequence[str] | None = None,
    mark_every_s: float = 2.0,
    title: str = "Figure 11: behaviour sequences of the best individual",
) -> Path:
    """Figure 11: robot (line) and ball (dashed) paths of recorded trials.

    Args:
        trajectories: ``(R, steps, 6)`` records (:data:`~evorob.soccer.rollout.RECORD_FIELDS`).
        path: the PNG to write.
        field: the field's dimensions.
        dt: seconds per step.
        robot_radius, ball_radius: metres, for the start markers.
        labels: a title per trial.
        mark_every_s: label the robot's position every this many seconds.
    """
    trajectories = np.asarray(trajectories, dtype=np.float64)
    n = len(trajectories)
    cols = min(n, 2)
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(6.2 * cols, 3.8 * rows), squeeze=False)
    every = max(1, round(mark_every_s / dt))
    for k, ax in enumerate(axes.flat):
        if k >= n:
            ax.axis("off")
            continue
        tr = trajectories[k]
        ok = np.isfinite(tr[:, 0])
        tr = tr[ok]
        draw_field(ax, field)
        ax.plot(tr[:, 0], tr[:, 1], color="tab:red", lw=1.2, label="robot")
        ax.plot(tr[:, 3], tr[:, 4], color="tab:orange", lw=1.0, ls="--", label="ball")
        if len(tr):
            ax.add_patch(Circle((tr[0, 0], tr[0, 1]), robot_radius, fill=False, color="tab:red"))
            ax.add_patch(Circle((tr[0, 3], tr[0, 4]), ball_radius, color="tab:orange"))
            for i in range(every, len(tr), every):
                ax.annotate(f"{i * dt:.0f}", (tr[i, 0], tr[i, 1]), fontsize=6, color="darkred")
        ax.set_title(labels[k] if labels else f"trial {k + 1}", fontsize=9)
        if k == 0:
            ax.legend(loc="lower left", fontsize=7)
    fig.suptitle(title, fontsize=10)
    return save_figure(fig, path)


def module_legend() -> str:
    """``"m1 forward, m2 backward, ..."`` for captions."""
    return ", ".join(MODULE_NAMES)
