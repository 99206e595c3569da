"""Individuals as prefix arrays: :class:`Tree` (one branch) and :class:`Program`.

A tree is stored as two parallel arrays in prefix (Polish) order: ``codes``
(``int32`` global primitive codes of the architecture) and ``values``
(``float64``: the constant of an ephemeral-constant node, 0.0 elsewhere).
The subtree rooted at position ``i`` is the slice ``[i, end[i])``, where
``end`` comes from :func:`subtree_ends`; the interpreters, the generator and
the variation operators all work on these arrays.

Trees and programs are immutable (their arrays are read-only), so variation
always makes new ones and populations can share them safely.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numba as nb
import numpy as np

__all__ = [
    "Program",
    "Tree",
    "pack",
    "subtree_ends",
    "tree_depths",
]


@nb.njit(cache=True)
def subtree_ends(codes: np.ndarray, arity: np.ndarray) -> np.ndarray:
    """``(L,)`` int64: one past the last node of the subtree at each position.

    Args:
        codes: ``(L,)`` prefix codes of a complete tree.
        arity: ``(n_codes,)`` arity table of the architecture.
    """
    n = codes.shape[0]
    ends = np.empty(n, dtype=np.int64)
    for i in range(n - 1, -1, -1):
        pos = i + 1
        for _ in range(arity[codes[i]]):
            pos = ends[pos]
        ends[i] = pos
    return ends


@nb.njit(cache=True)
def tree_depths(codes: np.ndarray, arity: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Depth of each node below the root, and height of the subtree at each node.

    Returns:
        ``(depth, height)``: two ``(L,)`` int64 arrays; the tree's depth is
        ``height[0]`` (0 for a lone terminal).
    """
    n = codes.shape[0]
    ends = subtree_ends(codes, arity)
    depth = np.zeros(n, dtype=np.int64)
    height = np.zeros(n, dtype=np.int64)
    for i in range(n):
        pos = i + 1
        for _ in range(arity[codes[i]]):
            depth[pos] = depth[i] + 1
            pos = ends[pos]
    for i in range(n - 1, -1, -1):
        h = 0
        pos = i + 1
        for _ in range(arity[codes[i]]):
            if height[pos] + 1 > h:
                h = height[pos] + 1
            pos = ends[pos]
        height[i] = h
    return depth, height


@nb.njit(cache=True)
def _is_complete(codes: np.ndarray, arity: np.ndarray) -> bool:
    need = 1
    for i in range(codes.shape[0]):
        if need == 0:
            return False
        need += arity[codes[i]] - 1
    return need == 0


@dataclass(frozen=True, eq=False)
class Tree:
    """One branch in prefix order.

    Attributes:
        codes: ``(L,)`` int32 global primitive codes.
        values: ``(L,)`` float64 constants of ephemeral-constant nodes (0 elsewhere).
    """

    codes: np.ndarray
    values: np.ndarray

    def __post_init__(self) -> None:
        codes = np.array(self.codes, dtype=np.int32, copy=True).reshape(-1)
        values = np.array(self.values, dtype=np.float64, copy=True).reshape(-1)
        if codes.shape != values.shape:
            raise ValueError(f"codes {codes.shape} and values {values.shape} differ in length")
        if codes.size == 0:
            raise ValueError("a tree has at least one node")
        codes.flags.writeable = False
        values.flags.writeable = False
        object.__setattr__(self, "codes", codes)
        object.__setattr__(self, "values", values)

    @classmethod
    def adopt(cls, codes: np.ndarray, values: np.ndarray) -> Tree:
        """A tree that takes over ``codes`` (int32) and ``values`` (float64) without copying.

        For the compiled operators' output: 1-D arrays of the same, non-zero
        length that nothing else refers to (they are made read-only).
        """
        tree = object.__new__(cls)
        codes.flags.writeable = False
        values.flags.writeable = False
        object.__setattr__(tree, "codes", codes)
        object.__setattr__(tree, "values", values)
        return tree

    def __len__(self) -> int:
        return int(self.codes.size)

    def __reduce__(self):
        # Rebuild through __init__ so unpickled arrays are read-only again.
        return (Tree, (self.codes, self.values))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Tree):
            return NotImplemented
        return np.array_equal(self.codes, other.codes) and np.array_equal(self.values, other.values)

    def __hash__(self) -> int:
        # Kept once computed: caches and duplicate checks hash a tree many times.
        h = self.__dict__.get("_hash")
        if h is None:
            h = hash((self.codes.tobytes(), self.values.tobytes()))
            object.__setattr__(self, "_hash", h)
        return h

    def ends(self, arity: np.ndarray) -> np.ndarray:
        return subtree_ends(self.codes, arity)

    def depth(self, arity: np.ndarray) -> int:
        return int(tree_depths(self.codes, arity)[1][0])

    def is_complete(self, arity: np.ndarray) -> bool:
        """True when the codes form exactly one complete prefix tree."""
        return bool(_is_complete(self.codes, arity))


@dataclass(frozen=True, eq=False)
class Program:
    """An individual: one :class:`Tree` per branch of its architecture."""

    branches: tuple[Tree, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "branches", tuple(self.branches))

    def __len__(self) -> int:
        """Total number of nodes over all branches."""
        # Kept once counted (the engine and the problems ask often); programs
        # unpickled from older checkpoints count on first use.
        size = self.__dict__.get("_size")
        if size is None:
            size = sum(len(t) for t in self.branches)
            object.__setattr__(self, "_size", size)
        return size

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Program):
            return NotImplemented
        return len(self.branches) == len(other.branches) and all(
            a == b for a, b in zip(self.branches, other.branches)
        )

    def __hash__(self) -> int:
        return hash(self.branches)

    def replace(self, branch: int, tree: Tree) -> Program:
        """A copy with branch ``branch`` replaced by ``tree``."""
        trees = list(self.branches)
        trees[branch] = tree
        return Program(tuple(trees))


def pack(
    programs: Sequence[Program], n_branches: int, values: bool = True
) -> tuple[np.ndarray, ...]:
    """Concatenate a population into flat arrays for the compiled kernels.

    Args:
        programs: the population.
        n_branches: branches per program.
        values: False gives zeros for the constants (for an architecture
            without ephemeral constants, whose values are all 0 anyway).

    Returns:
        ``(codes, values, offsets)``: ``(T,)`` int32, ``(T,)`` float64 and
        ``(n, n_branches + 1)`` int64, where branch ``b`` of program ``p``
        spans ``codes[offsets[p, b]:offsets[p, b + 1]]``.

    Raises:
        ValueError: a program has the wrong number of branches.
    """
    trees = []
    for i, prog in enumerate(programs):
        if len(prog.branches) != n_branches:
            raise ValueError(
                f"program {i} has {len(prog.branches)} branches, the architecture {n_branches}"
            )
        trees.extend(prog.branches)
    # ``codes.size``, not ``len(t)``: a method call per tree is a third of the packing.
    lengths = np.fromiter((t.codes.size for t in trees), dtype=np.int64, count=len(trees))
    starts = np.zeros(len(trees) + 1, dtype=np.int64)
    np.cumsum(lengths, out=starts[1:])
    offsets = np.empty((len(programs), n_branches + 1), dtype=np.int64)
    if programs:
        offsets[:, :n_branches] = starts[:-1].reshape(len(programs), n_branches)
        offsets[:, n_branches] = starts[n_branches::n_branches]
    if trees:
        codes = np.concatenate([t.codes for t in trees])
        if values:
            consts = np.concatenate([t.values for t in trees])
        else:
            consts = np.zeros(codes.size)
    else:
        codes, consts = np.empty(0, np.int32), np.empty(0, np.float64)
    return codes, consts, offsets
