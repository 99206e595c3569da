"""The compiled interpreter: a whole population over a whole batch of cases in one call.

Two kernels share the work (both give exactly what
:class:`~evorob.evolve.gp.reference.ReferenceInterpreter` gives):

- **Vectorised** (:mod:`evorob.evolve.gp.vectorized`), for branches made
  only of pure built-ins: each node is one tight loop over a block of
  fitness cases. Cached by numba; needs no domain. A population made only
  of such branches is decoded once into a tape of row instructions and
  played on every block (:mod:`evorob.evolve.gp.tape`).
- **Per case** (:mod:`evorob.evolve.gp.percase`), for branches with loops,
  register writes, ``break`` or domain hooks: an interpreter over the prefix
  array with an explicit stack of frames that keeps per-case state
  (registers, loop state rows, the break flag, an agent domain's agent row
  and step count) and evaluates only the arms it takes. It is compiled
  around the domain's jitted hooks and cached on disk
  (:mod:`evorob.evolve.gp.kernels`).

Cases are processed in blocks (512 by default): the inputs of a block are
copied once into the workspace, then every program of the population runs
on it, its branches in order; registers a branch leaves are written to
workspace rows that later branches read (``mem0a``...).
"""

from __future__ import annotations

import threading
from collections.abc import Sequence
from typing import Any

import numba as nb
import numpy as np

from evorob.evolve.gp.adf import run_with_calls
from evorob.evolve.gp.architecture import Architecture
from evorob.evolve.gp.kernels import check_hooks, explain, kernel_for
from evorob.evolve.gp.primitives import Kind
from evorob.evolve.gp.program import Program, pack
from evorob.evolve.gp.reference import Outputs, check_inputs
from evorob.evolve.gp.tape import run_pure
from evorob.evolve.gp.vectorized import prepare

__all__ = ["Interpreter"]


_NO_DATA = np.zeros(1)
SHARE_FROM = 256  # cases from which subtrees are shared (see Interpreter)


def _effect_table(arch: Architecture) -> np.ndarray:
    """``(n_codes,)`` bool: the codes marked effectful (the actions of an agent domain)."""
    table = getattr(arch, "_effect_codes", None)
    if table is None:
        table = np.array([p.effectful for p in arch.primitives], dtype=np.bool_)
        arch._effect_codes = table
    return table


def _has_constants(arch: Architecture) -> bool:
    """Whether the architecture has ephemeral constants (the only nodes whose values are read)."""
    has = getattr(arch, "_has_constants", None)
    if has is None:
        has = bool((arch.kind == int(Kind.CONST)).any())
        arch._has_constants = has
    return has


class Interpreter:
    """Compiled evaluation of a population of programs over a batch of cases.

    Args:
        arch: the architecture (its domain supplies the hooks).
        block: fitness cases per block of the vectorised kernel.
        share: on populations of pure branches, the most subtrees computed
            once for the whole population per block (a function node whose
            arguments are variables or shared subtrees, e.g. ``(% x1 x3)``
            in many trees; :func:`~evorob.evolve.gp.tape.record`). The values
            are the same bits either way; 0 evaluates every tree alone. Only
            subtrees that repeat take a row: ``benchmarks/gp_throughput.py``'s
            1000 trees have 240, so every cap from 256 up gives them the same
            tape (``docs/results/gp_share_sweep.csv``); 512 leaves room for
            populations with more repeats while the rows of a 512-case block
            stay within 2 MiB. Below 256 cases nothing is shared: finding the
            repeats costs about 0.4 ms per 28,668 nodes, and on those trees
            sharing lost 0.2-0.3 ms at 100 cases and saved 1.2 ms at 1,000
            (even at about 250).

    Example::

        interp = Interpreter(arch)
        out = interp.run(population, X)           # Outputs
        error = np.abs(out.result - y).sum(axis=1)
    """

    def __init__(self, arch: Architecture, block: int = 512, share: int = 512) -> None:
        if block < 1:
            raise ValueError(f"block must be >= 1, got {block}")
        if share < 0:
            raise ValueError(f"share must be >= 0 (0: every tree alone), got {share}")
        self.arch = arch
        self.block = int(block)
        self.share = int(share)
        self._scratch = threading.local()  # the pure kernel's workspace, per thread

    def __getstate__(self) -> dict:
        # Problems go to worker processes pickled; the buffers stay behind.
        return {k: v for k, v in self.__dict__.items() if k != "_scratch"}

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._scratch = threading.local()

    def run(self, programs: Sequence[Program], X: np.ndarray, data: Any = None) -> Outputs:
        """Evaluate every program on every case, in one compiled call.

        Args:
            programs: the population (a batch of :class:`Program`).
            X: ``(n_cases, n_vars)`` per-case inputs, read by ``VAR`` terminals.
            data: the domain's data for its hooks (e.g. a tuple of arrays).

        Returns:
            :class:`~evorob.evolve.gp.reference.Outputs`.

        Raises:
            ValueError: bad ``X`` shape or a program of the wrong architecture.
        """
        arch = self.arch
        X = check_inputs(arch, X)
        XT = np.ascontiguousarray(X.T)
        n_cases = X.shape[0]
        codes, vals, offsets = pack(programs, arch.n_branches, values=_has_constants(arch))
        if codes.size and (codes.min() < 0 or codes.max() >= len(arch.primitives)):
            raise ValueError("a program has codes outside its architecture")
        out = np.empty((len(programs), arch.n_branches, n_cases))
        bad = np.zeros((len(programs), n_cases), dtype=np.bool_)
        if not len(programs) or not n_cases:
            return Outputs(out, bad)
        if arch.has_adfs:  # calls jump into their function's branch (evolve.gp.adf)
            run_with_calls(arch, codes, vals, offsets, XT, min(self.block, n_cases), out, bad)
            return Outputs(out, bad)
        block = min(self.block, n_cases)
        domain = arch.domain
        tables = (arch.kind, arch.arity, arch.index, arch.source, arch.value, arch.pure)
        share = self.share if n_cases >= SHARE_FROM else 0
        if not domain.is_agent and run_pure(
            codes,
            vals,
            offsets,
            *tables,
            XT,
            arch.n_regs,
            block,
            out,
            bad,
            share,
            self._scratch,
        ):
            return Outputs(out, bad)
        ends, pure, stack, levels, frames = prepare(
            codes, offsets, arch.arity, arch.kind, arch.pure
        )
        common = (
            codes,
            vals,
            offsets,
            arch.kind,
            arch.arity,
            arch.index,
            arch.source,
            arch.value,
            XT,
            arch.n_regs,
            stack,
            block,
            out,
            bad,
        )
        report = domain.report_size if domain.is_agent else 0
        agent_out = np.zeros((len(programs), n_cases, report))
        steps = np.zeros((len(programs), n_cases), dtype=np.int64)
        data = _NO_DATA if data is None else data
        check_hooks(domain, data)
        run_mixed = kernel_for(domain)
        try:
            run_mixed(
                *common,
                ends,
                pure,
                levels,
                frames,
                domain.state_size,
                data,
                _effect_table(arch),
                getattr(domain, "agent_size", 0),
                getattr(domain, "budget", 0),
                getattr(domain, "repeat", False),
                agent_out,
                steps,
            )
        except nb.core.errors.NumbaError as exc:
            raise explain(domain, data, exc) from exc
        if domain.is_agent:
            return Outputs(out, bad, agent_out, steps)
        return Outputs(out, bad)
