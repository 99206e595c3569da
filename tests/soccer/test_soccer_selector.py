from __future__ import annotations

import numpy as np
import pytest

from evorob.soccer.config import SoccerConfig
from evorob.soccer.representation import SelectorRepresentation
from evorob.soccer.selector import (
    PHI_SIZE,
    log_values,
    quadratic_features,
    select_module,
    terminates,
    value_coefficients,
)


def _select(x, centres, matrices, active):
    phi = np.empty(PHI_SIZE)
    quadratic_features(x, phi)
    theta = value_coefficients(centres, matrices)
    return select_module(phi, theta, active, np.empty(centres.shape[:2]))


def test_coefficients_reproduce_the_quadratic_form():
    rng = np.random.default_rng(0)
    c = rng.uniform(-1, 1, (5, 12))
    w = rng.normal(size=(5, 12, 12))
    w = w + w.transpose(0, 2, 1)
    x = rng.uniform(-1.5, 1.5, 12)
    phi = np.empty(PHI_SIZE)
    quadratic_features(x, phi)
    direct = np.einsum("na,nab,nb->n", x - c, w, x - c)
    np.testing.assert_allclose(value_coefficients(c, w) @ phi, direct, rtol=1e-10, atol=1e-10)


@pytest.mark.parametrize("seed", range(5))
def test_selection_is_the_argmax_of_eq3(seed):
    cfg = SoccerConfig()
    rep = SelectorRepresentation(cfg)
    rng = np.random.default_rng(seed)
    for genome in rep.initial(10, rng):
        for _ in range(20):
            x = rng.uniform(-1, 1.5, 12)
            active = rng.random(11) < 0.6
            active[:5] = True  # the basic modules are always executable
            expected = int(np.argmax(log_values(x, genome.centres, genome.matrices(), active)))
            assert _select(x, genome.centres, genome.matrices(), active) == expected


def test_inactive_modules_are_never_chosen():
    rng = np.random.default_rng(1)
    c = rng.uniform(-1, 1, (11, 3, 12))
    w = np.tile(np.eye(12), (11, 3, 1, 1))
    x = c[7, 0].copy()  # right on a centre of m8
    active = np.ones(11, dtype=np.bool_)
    assert _select(x, c, w, active) == 7
    active[7] = False
    assert _select(x, c, w, active) != 7
    assert _select(x, c, w, np.zeros(11, dtype=np.bool_)) == -1


def test_no_overflow_with_indefinite_matrices():
    # exp(-q) would overflow (q ~ -1e4) or underflow (q ~ +1e4) for every module.
    c = np.zeros((11, 2, 12))
    w = np.zeros((11, 2, 12, 12))
    x = np.full(12, 1.0)
    for i in range(11):
        w[i, :] = -np.eye(12) * (100.0 + i)  # module 10 has the largest value
    active = np.ones(11, dtype=np.bool_)
    assert _select(x, c, w, active) == 10
    assert _select(x, c, -w, active) == 0  # all values underflow; the least exponent is m1
    assert np.isfinite(log_values(x, c, w, active)).all()


def test_termination_constraint_eq2():
    rng = np.array([5], dtype=np.uint64)
    assert terminates(True, 1, 150, 1.0, rng)  # goal achieved
    assert terminates(False, 150, 150, 1.0, rng)  # t_p reached
    assert not any(terminates(False, t, 150, 1.0, rng) for t in range(1, 150))
    assert all(terminates(False, 1, 150, 0.0, rng) for _ in range(100))
    # Sustained with probability p: a geometric number of steps with mean 1 / (1 - p).
    lengths = []
    for _ in range(4000):
        t = 1
        while not terminates(False, t, 150, 0.8, rng):
            t += 1
        lengths.append(t)
    assert abs(np.mean(lengths) - 5.0) < 0.25
