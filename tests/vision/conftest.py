"""Tiny labelled folders on disk for the vision tests (made in ``tmp_path``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image


def write_square_folder(
    path: Path, n: int = 6, size: tuple[int, int] = (80, 60), seed: int = 0, prefix: str = "im"
) -> Path:
    """``n`` images of a bright box on a noisy dark floor; the box's bottom edge is the label.

    Columns outside the box are ground to the top (``-1``). The box's bottom
    row, brightness and left edge vary per image (seeded).
    """
    rng = np.random.default_rng(seed)
    w, h = size
    path.mkdir(parents=True, exist_ok=True)
    lines = ["image," + ",".join(f"c{i}" for i in range(w))]
    for i in range(n):
        img = rng.normal(60, 6, (h, w)).clip(0, 255)
        bottom = int(rng.integers(h // 4, h - 4))
        x0 = int(rng.integers(0, w // 4))
        img[max(bottom - h // 3, 0) : bottom + 1, x0 : w - w // 8] = rng.integers(150, 230)
        Image.fromarray(img.astype(np.uint8)).save(path / f"{prefix}{i}.png")
        labels = np.full(w, -1)
        labels[x0 : w - w // 8] = bottom
        lines.append(f"{prefix}{i}.png," + ",".join(str(v) for v in labels))
    (path / "labels.csv").write_text("\n".join(lines) + "\n")
    return path


@pytest.fixture
def square_folder(tmp_path):
    """``square_folder(name, n=6, size=(80, 60), seed=0)`` -> a labelled folder in tmp_path."""

    def make(name: str = "squares", **kwargs) -> Path:
        return write_square_folder(tmp_path / name, **kwargs)

    return make
