"""Gymnasium's spaces when gymnasium can be imported, else duck-typed stand-ins with the same
attributes and methods that learners read (shape, dtype, n, low/high, sample, contains, seed)."""

from __future__ import annotations

import enum
from typing import Optional, Sequence

import numpy as np

try:  # gymnasium is not in Debian's archive: optional
    import gymnasium
    from gymnasium.spaces import Box, Discrete, MultiDiscrete
except ImportError:
    gymnasium = None

if gymnasium is not None and hasattr(gymnasium, "vector") and hasattr(gymnasium.vector,
                                                                       "AutoresetMode"):
    AutoresetMode = gymnasium.vector.AutoresetMode
else:

    class AutoresetMode(enum.Enum):
        """When a vectorized environment resets an ended episode (Gymnasium 1.0's names)."""
        NEXT_STEP = "NextStep"
        SAME_STEP = "SameStep"
        DISABLED = "Disabled"


if gymnasium is None:

    class _Space:
        def __init__(self, shape, dtype, seed=None):
            self.shape = tuple(shape)
            self.dtype = np.dtype(dtype)
            self._rng = np.random.default_rng(seed)

        def seed(self, seed: Optional[int] = None):
            self._rng = np.random.default_rng(seed)
            return [seed]

        @property
        def np_random(self):
            return self._rng

    class Box(_Space):
        """A box [low, high]^shape of `dtype` (gymnasium.spaces.Box's interface)."""

        def __init__(self, low, high, shape: Optional[Sequence[int]] = None, dtype=np.float32,
                     seed=None):
            if shape is None:
                shape = np.shape(low)
            super().__init__(shape, dtype, seed)
            self.low = np.full(self.shape, low, dtype=self.dtype)
            self.high = np.full(self.shape, high, dtype=self.dtype)

        def sample(self, mask=None):
            return self._rng.uniform(self.low, self.high).astype(self.dtype)

        def contains(self, x) -> bool:
            x = np.asarray(x)
            return (x.shape == self.shape and bool(np.all(x >= self.low)) and
                    bool(np.all(x <= self.high)))

        def __contains__(self, x):
            return self.contains(x)

        def __repr__(self):
            return f"Box({self.low.min()}, {self.high.max()}, {self.shape}, {self.dtype})"

    class Discrete(_Space):
        """The integers 0 .. n - 1 (gymnasium.spaces.Discrete's interface; sample(mask) draws
        among the actions where mask is 1)."""

        def __init__(self, n: int, seed=None, start: int = 0):
            super().__init__((), np.int64, seed)
            self.n = int(n)
            self.start = int(start)

        def sample(self, mask=None):
            if mask is None:
                return int(self.start + self._rng.integers(self.n))
            valid = np.flatnonzero(np.asarray(mask))
            if valid.size == 0:
                return self.start
            return int(self.start + self._rng.choice(valid))

        def contains(self, x) -> bool:
            try:
                v = int(x)
            except (TypeError, ValueError):
                return False
            return self.start <= v < self.start + self.n

        def __contains__(self, x):
            return self.contains(x)

        def __repr__(self):
            return f"Discrete({self.n})"

    class MultiDiscrete(_Space):
        """One Discrete(nvec[i]) per entry (gymnasium.spaces.MultiDiscrete's interface)."""

        def __init__(self, nvec, dtype=np.int64, seed=None):
            self.nvec = np.asarray(nvec, dtype=dtype)
            super().__init__(self.nvec.shape, dtype, seed)

        def sample(self, mask=None):
            return (self._rng.random(self.nvec.shape) * self.nvec).astype(self.dtype)

        def contains(self, x) -> bool:
            x = np.asarray(x)
            return x.shape == self.shape and bool(np.all((x >= 0) & (x < self.nvec)))

        def __contains__(self, x):
            return self.contains(x)

        def __repr__(self):
            return f"MultiDiscrete({self.nvec})"
