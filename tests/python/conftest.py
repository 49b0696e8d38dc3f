"""Shared draws for rotkit's Python tests: seeded, so a failure repeats."""

import numpy as np
import pytest


def unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def near_half_turn_quaternions(rng, n):
    """Quaternions (w, x, y, z) of angles pi - d, d log-uniform in [1e-7, 1e-1]."""
    d = 10.0 ** rng.uniform(-7, -1, n)
    angle = np.pi - d
    axis = unit(rng.normal(size=(n, 3)))
    return np.column_stack([np.cos(angle / 2), axis * np.sin(angle / 2)[:, None]])


def exact_quaternions():
    """Exactly 0 and exactly 180 degrees, about the axes and others."""
    s = np.sqrt(0.5)
    return np.array([
        [1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1],
        [0, s, s, 0], [0, s, 0, -s], [0, 0.6, 0.8, 0], [0, 0.48, 0.6, 0.64],
    ], dtype=float)


@pytest.fixture(scope="session")
def quaternions():
    """10^5 + 8 unit quaternions: 3/4 uniform on SO(3), 1/4 within 1e-7..1e-1
    rad of a half turn, and the exact cases."""
    rng = np.random.default_rng(20261215)
    n = 100_000
    uniform = unit(rng.normal(size=(3 * n // 4, 4)))
    q = np.vstack([uniform, near_half_turn_quaternions(rng, n // 4), exact_quaternions()])
    return q * np.where(q[:, :1] < 0, -1.0, 1.0)


def same_up_to_sign(a, b):
    """max over rows of min(|a - b|, |a + b|): quaternions q and -q agree."""
    plus = np.abs(a - b).max(axis=-1)
    minus = np.abs(a + b).max(axis=-1)
    return np.minimum(plus, minus).max()
