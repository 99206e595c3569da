"""The upper layer (section 2.2): pick the module of highest value, run it until it ends.

Eq. 3 picks ``i* = argmax_i V_i(x) I_i(x)`` with Eq. 4's value
``V_i(x) = sum_j exp(-q_ij(x))``, ``q_ij(x) = (x - c_ij)^T W_ij (x - c_ij)``.

Fast form. Expanding the quadratic,
``q_ij(x) = x^T W x - 2 (W c)^T x + c^T W c = theta_ij . phi(x)`` where
``phi(x)`` holds the 78 products ``x_a x_b`` (a <= b), the 12 features and a
1, and ``theta_ij`` the matching coefficients (:func:`value_coefficients`,
computed once per genome). One selection is then a ``(L N) x 96`` matrix
times vector product, contiguous and vectorised, instead of ``L N`` separate
12 x 12 quadratic forms.

Overflow. The GA may make W_ij indefinite, so an exponent can overflow, or
every term can underflow to 0 and the argmax would fall on module 1 by
accident. Every term is therefore scaled by ``exp(-M)``, M the largest
exponent over the executable modules; the argmax is the same in exact
arithmetic. A module whose largest exponent is more than ``log N`` below M
cannot win (its scaled value is below 1, the leader's at least 1) and is
skipped without computing its exponentials. Ties go to the lowest index.
Modules with ``I_i(x) = 0`` have value 0 and are never chosen; the basic
modules are always executable, so a choice exists.

Termination (Eq. 2): after each step the running module ends when its goal
is achieved or it has run ``t_p`` steps, and otherwise goes on with
probability p_i (one uniform draw from the trial's stream).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from evorob.soccer.prng import uniform

__all__ = [
    "PHI_SIZE",
    "log_values",
    "quadratic_features",
    "select_module",
    "terminates",
    "value_coefficients",
]

# No fastmath here. "reassoc" let LLVM sum each dot product in the order the
# host's vector width suggests (4 lanes with AVX2, 8 with AVX-512) and
# "contract" fused multiply-adds where the CPU has FMA, so one genome could
# pick another module on another CPU. Summed in order, a selection is the same
# on every x86-64 CPU; it costs about 4x per selection (0.13 -> 0.56 us for
# 11 modules x 3 centres) and about 30% of a whole rollout. What remains CPU-
# and build-dependent is libm's exp (glibc picks an FMA variant at run time),
# which enters only after the argmax candidates are fixed.

N_X = 12
_ROWS, _COLS = np.triu_indices(N_X)
N_PAIRS = len(_ROWS)  # 78
PHI_SIZE = 96  # 78 products + 12 features + 1, padded to a multiple of 8 lanes


def value_coefficients(centres: np.ndarray, matrices: np.ndarray) -> np.ndarray:
    """theta such that ``theta_ij . phi(x) = (x - c_ij)^T W_ij (x - c_ij)``.

    Args:
        centres: ``(..., 12)`` c_ij.
        matrices: ``(..., 12, 12)`` symmetric W_ij.

    Returns:
        ``(..., PHI_SIZE)`` float64.
    """
    centres = np.asarray(centres, dtype=np.float64)
    matrices = np.asarray(matrices, dtype=np.float64)
    theta = np.zeros((*centres.shape[:-1], PHI_SIZE))
    off = np.where(_ROWS == _COLS, 1.0, 2.0)
    theta[..., :N_PAIRS] = matrices[..., _ROWS, _COLS] * off
    wc = np.einsum("...ab,...b->...a", matrices, centres)
    theta[..., N_PAIRS : N_PAIRS + N_X] = -2.0 * wc
    theta[..., N_PAIRS + N_X] = np.einsum("...a,...a->...", centres, wc)
    return theta


@njit(cache=True)
def quadratic_features(x: np.ndarray, phi: np.ndarray) -> None:
    """Fill ``phi`` (``(PHI_SIZE,)``) with ``[x_a x_b (a <= b), x, 1, 0...]``."""
    k = 0
    for a in range(N_X):
        xa = x[a]
        for b in range(a, N_X):
            phi[k] = xa * x[b]
            k += 1
    for a in range(N_X):
        phi[N_PAIRS + a] = x[a]
    phi[N_PAIRS + N_X] = 1.0
    for k in range(N_PAIRS + N_X + 1, PHI_SIZE):
        phi[k] = 0.0


@njit(cache=True)
def select_module(phi: np.ndarray, theta: np.ndarray, active: np.ndarray, q: np.ndarray) -> int:
    """Eq. 3: the executable module of highest value.

    Each ``q_ij`` is summed over k in order, one term at a time: the same bits
    on every x86-64 CPU (see the note on fastmath above).

    Args:
        phi: ``(PHI_SIZE,)`` from :func:`quadratic_features`.
        theta: ``(L, N, PHI_SIZE)`` from :func:`value_coefficients`.
        active: ``(L,)`` bool, I_i(x).
        q: ``(L, N)`` float64 scratch space (left holding the exponents -q_ij).

    Returns:
        The module index, or -1 when no module is executable.
    """
    n_modules, n_centres, size = theta.shape
    top = -math.inf
    for i in range(n_modules):
        if not active[i]:
            continue
        for j in range(n_centres):
            acc = 0.0
            for k in range(size):
                acc += theta[i, j, k] * phi[k]
            q[i, j] = -acc
            top = max(top, -acc)
    cutoff = top - math.log(n_centres)
    best = -1
    best_value = -1.0
    for i in range(n_modules):
        if not active[i]:
            continue
        lead = q[i, 0]
        for j in range(1, n_centres):
            lead = max(lead, q[i, j])
        if lead < cutoff:
            continue  # cannot reach the leader's value
        total = 0.0
        for j in range(n_centres):
            total += math.exp(q[i, j] - top)
        if total > best_value:
            best_value = total
            best = i
    return best


def log_values(
    x: np.ndarray, centres: np.ndarray, matrices: np.ndarray, active: np.ndarray
) -> np.ndarray:
    """Reference log V_i(x) of Eq. 4, straight from c and W (numpy).

    Args:
        x: ``(12,)`` features.
        centres: ``(L, N, 12)``; matrices: ``(L, N, 12, 12)``.
        active: ``(L,)`` bool; inactive modules get ``-inf``.

    Returns:
        ``(L,)`` float64.
    """
    d = np.asarray(x, dtype=np.float64) - centres
    q = np.einsum("lna,lnab,lnb->ln", d, matrices, d)
    top = (-q).max(axis=1, keepdims=True)
    out = top[:, 0] + np.log(np.exp(-q - top).sum(axis=1))
    return np.where(active, out, -np.inf)


@njit(cache=True, inline="always")
def terminates(goal: bool, elapsed: int, max_steps: int, sustain: float, rng: np.ndarray) -> bool:
    """Eq. 2: does the running module end after this step?

    Args:
        goal: the module's goal is achieved.
        elapsed: steps the module has run.
        max_steps: t_p.
        sustain: p_i, the probability to go on.
        rng: the trial's ``(1,)`` uint64 stream.
    """
    if goal or elapsed >= max_steps:
        return True
    return uniform(rng) >= sustain
