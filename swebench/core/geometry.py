"""What depends on the number of space dimensions d, in one place (docs/architecture.md, "Dimensions").

Positions are (n, d) arrays; a scene's functions take one coordinate array per axis (Z(x) in
1D, Z(x, y) in 2D); a pair of particles has a distance and a unit normal from its left to its
right particle; the kernel gradient is dW/dr along that normal; a domain is a box with lower
and upper ends per axis. Everything here is vectorised over d, so a second axis adds a
column, not a code path. The 1D engine is the only user today.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from swebench.core.errors import ConfigError

AXES = ("x", "y", "z")


def _as_ends(values, label: str) -> tuple[float, ...]:
    try:
        ends = tuple(float(v) for v in values)
    except (TypeError, ValueError):
        raise ConfigError(f"domain: {label} must be numbers, one per axis, got {values!r}") from None
    if not 1 <= len(ends) <= len(AXES):
        raise ConfigError(f"domain: {label} needs 1 to {len(AXES)} axes, got {len(ends)}")
    return ends


@dataclass(frozen=True)
class Domain:
    """A box: ``lower[k] < upper[k]`` on every axis k. In 1D the interval (a, b)."""

    lower: tuple[float, ...]
    upper: tuple[float, ...]

    def __post_init__(self):
        lower, upper = _as_ends(self.lower, "lower"), _as_ends(self.upper, "upper")
        object.__setattr__(self, "lower", lower)
        object.__setattr__(self, "upper", upper)
        if len(lower) != len(upper):
            raise ConfigError(f"domain: lower has {len(lower)} axes and upper {len(upper)}; they must match")
        for axis, a, b in zip(AXES, lower, upper):
            if not (math.isfinite(a) and math.isfinite(b) and a < b):
                shape = "an interval a < b" if len(lower) == 1 else f"a box with lower < upper on axis {axis}"
                raise ConfigError(f"domain must be {shape}, got {self}")

    @classmethod
    def of(cls, value) -> Domain:
        """A Domain as given, or the interval of a pair of numbers (a, b)."""
        if isinstance(value, Domain):
            return value
        try:
            a, b = value
        except (TypeError, ValueError):
            raise ConfigError(f"domain must be an interval (a, b) or a Domain, got {value!r}") from None
        return cls((a,), (b,))

    @property
    def dimension(self) -> int:
        return len(self.lower)

    @property
    def extent(self) -> tuple[float, ...]:
        """upper - lower on each axis."""
        return tuple(b - a for a, b in zip(self.lower, self.upper))

    @property
    def interval(self) -> tuple[float, float]:
        """(a, b): the 1D domain's ends."""
        if self.dimension != 1:
            raise ConfigError(f"the domain {self} has {self.dimension} axes; an interval (a, b) has one")
        return self.lower[0], self.upper[0]

    def __iter__(self):
        # A 1D domain unpacks as its interval: ``a, b = scene.domain`` as before Domain existed.
        return iter(self.interval)

    def __str__(self) -> str:
        return " x ".join(f"[{a:g}, {b:g}]" for a, b in zip(self.lower, self.upper))


def coordinates(positions: np.ndarray) -> tuple[np.ndarray, ...]:
    """The coordinate arrays (x, y, ...) of (n, d) positions: a scene's functions take them
    as arguments, ``topography(*coordinates(positions))``."""
    return tuple(positions[:, k] for k in range(positions.shape[1]))


def point_label(coords: tuple[np.ndarray, ...], i: int) -> str:
    """Where point i is, for messages: ``x = 0.5`` in 1D, ``(x, y) = (0.5, 0.25)`` in 2D."""
    if len(coords) == 1:
        return f"x = {coords[0][i]:.6g}"
    names = ", ".join(AXES[: len(coords)])
    return f"({names}) = ({', '.join(f'{c[i]:.6g}' for c in coords)})"


@dataclass
class PairGeometry:
    """Pairs (left[p], right[p]) of points: their distance and the unit normal from left to right."""

    left: np.ndarray
    right: np.ndarray
    distance: np.ndarray  # (n_pairs,)
    normal: np.ndarray  # (n_pairs, d): (x_right - x_left) / distance

    @classmethod
    def between(cls, positions: np.ndarray, left: np.ndarray, right: np.ndarray) -> PairGeometry:
        delta = positions[right] - positions[left]
        distance = np.sqrt(np.einsum("pk,pk->p", delta, delta))  # exactly |x_R - x_L| in 1D
        # Coincident points have no direction: normal 0 (their kernel gradient vanishes too).
        # Without them the plain division (the same numbers) spares a masked pass and an array.
        if distance.size and distance.min() > 0:
            normal = delta / distance[:, None]
        else:
            normal = np.divide(delta, distance[:, None], out=np.zeros_like(delta), where=distance[:, None] > 0)
        return cls(left, right, distance, normal)

    @property
    def dimension(self) -> int:
        return self.normal.shape[1]

    def select(self, keep: np.ndarray) -> PairGeometry:
        """The pairs where ``keep`` is true."""
        return PairGeometry(self.left[keep], self.right[keep], self.distance[keep], self.normal[keep])


def kernel_gradient(dw_dr: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """grad_L W(x_L - x_R) = dW/dr (x_L - x_R) / r = -dW/dr n_LR of every pair (n_pairs, d),
    from dW/dr at the pair's distance. A decreasing kernel's gradient at L points towards R;
    at R it is the opposite (grad_R W_RL = -grad_L W_LR)."""
    return -dw_dr[:, None] * normal


def along_normal(vectors: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """The component of each pair's vector along the pair's normal (n_pairs,)."""
    return np.einsum("pk,pk->p", vectors, normal)
