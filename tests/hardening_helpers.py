"""What the hardening tests (tests/test_hardening_*.py) share: seeded random actions, a
bit-identical comparison of results, and an env's random-number state."""

from __future__ import annotations

import math
from typing import Any, Optional

import numpy as np
from numpy.typing import NDArray


def actions(steps: int, n: Optional[int] = None, seed: int = 0) -> NDArray[np.float32]:
    shape = (steps, 2) if n is None else (steps, n, 2)
    return np.random.default_rng(seed).uniform(-1.0, 1.0, shape).astype(np.float32)


def same(a: Any, b: Any) -> bool:
    """Bit-identical results: arrays by dtype, shape and bytes; tuples, lists and dicts item by
    item (NaN == NaN); everything else by == and type."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        if a.dtype == object or b.dtype == object:
            return a.shape == b.shape and all(same(x, y) for x, y in zip(a.ravel(), b.ravel()))
        return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()
    if isinstance(a, (tuple, list)):
        return type(a) is type(b) and len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return bool(a == b) and type(a) is type(b)


def rng_state(env: Any) -> Any:
    return None if env._np_random is None else (env._np_random.bit_generator.state, env._np_random_seed)
