"""The fitness curve of a run, drawn from its ``generations.csv`` (``figures/fitness.png``)."""

from __future__ import annotations

from pathlib import Path

from evorob.evolve.runlog import RunDir
from evorob.plotting import plt, save_figure

__all__ = ["plot_fitness"]


def plot_fitness(
    run_dir: RunDir | str | Path,
    *,
    csv_name: str = "generations.csv",
    out_name: str = "fitness.png",
    title: str | None = None,
) -> Path:
    """Best, mean (with +-1 std band) and best-so-far fitness per generation.

    Returns:
        The path of the PNG, ``figures/<out_name>``.
    """
    run = run_dir if isinstance(run_dir, RunDir) else RunDir(run_dir)
    rows = run.generations(csv_name)
    gens = [r["generation"] for r in rows]
    best = [r["best"] for r in rows]
    mean = [r["mean"] for r in rows]
    std = [r["std"] for r in rows]
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    ax.fill_between(
        gens,
        [m - s for m, s in zip(mean, std)],
        [m + s for m, s in zip(mean, std)],
        color="tab:blue",
        alpha=0.15,
        label="mean ± 1 sd",
    )
    ax.plot(gens, mean, color="tab:blue", label="mean")
    ax.plot(gens, best, color="tab:red", label="best of generation")
    if rows and "best_so_far" in rows[0]:
        ax.plot(gens, [r["best_so_far"] for r in rows], "k--", lw=1, label="best so far")
    ax.set_xlabel("generation")
    ax.set_ylabel("fitness")
    ax.set_title(title or "fitness per generation")
    ax.grid(alpha=0.3)
    ax.legend()
    return save_figure(fig, run.figures / out_name)
