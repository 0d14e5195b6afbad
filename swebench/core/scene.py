"""Scenes: the test cases. A scene declares what it needs and a run assembles only that.

A scene is data: domain, topography, initial state, one boundary per side, duration,
gravity, and optionally the exact solution. The engine compiles dry-state handling (zero
velocity below a depth threshold) only into the loops of scenes flagged ``dry``, and builds
ghost layers only for the scene's boundary kinds. ``flat`` and ``steady`` are declarations:
listed by ``swebench plugins`` and checked by the scene tests, not used by the engine.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from swebench.core.errors import ConfigError

BOUNDARY_KINDS = ("inflow", "outflow", "wall", "transmissive", "periodic")


@dataclass(frozen=True)
class Boundary:
    """One side's boundary condition (spec section 8).

    inflow: prescribed ``discharge``, depth extrapolated. outflow: prescribed ``depth``
    while the outflow is subcritical (Fr < 1), otherwise everything extrapolated.
    wall: reflective. transmissive: zero gradient. periodic: both sides together.
    """

    kind: str
    discharge: float | None = None
    depth: float | None = None

    def __post_init__(self):
        if self.kind not in BOUNDARY_KINDS:
            raise ConfigError(f"boundary kind {self.kind!r} is unknown; allowed: {', '.join(BOUNDARY_KINDS)}")
        if self.kind == "inflow" and self.discharge is None:
            raise ConfigError("an inflow boundary needs a discharge")
        if self.kind == "outflow" and (self.depth is None or self.depth <= 0):
            raise ConfigError("an outflow boundary needs a positive depth")


ExactSolution = Callable[[np.ndarray, float], tuple[np.ndarray, np.ndarray]]


@dataclass(frozen=True)
class Scene:
    """A 1D test case.

    ``topography(x)`` and ``initial(x) -> (h, q)`` are vectorised over numpy arrays;
    ``exact(x, t) -> (h, q)`` likewise, when an exact solution exists. ``z_shift`` is the
    constant already added to the topography to keep Z > 0 where h can vanish (spec
    section 1); it is recorded with every run.
    """

    name: str
    description: str
    domain: tuple[float, float]
    topography: Callable[[np.ndarray], np.ndarray]
    initial: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]
    left: Boundary
    right: Boundary
    t_end: float
    g: float = 9.81
    exact: ExactSolution | None = None
    steady: bool = False
    dry: bool = False
    flat: bool = False
    z_shift: float = 0.0
    dimension: int = 1
    tags: tuple[str, ...] = field(default=())

    def __post_init__(self):
        a, b = self.domain
        if not (math.isfinite(a) and math.isfinite(b) and a < b):
            raise ConfigError(f"scene {self.name!r}: domain must be an interval a < b, got {self.domain}")
        if (self.left.kind == "periodic") != (self.right.kind == "periodic"):
            raise ConfigError(f"scene {self.name!r}: a periodic boundary must be periodic on both sides")
        if not (self.t_end > 0):
            raise ConfigError(f"scene {self.name!r}: t_end must be positive, got {self.t_end}")
        if self.dimension != 1:
            raise ConfigError(f"scene {self.name!r}: only dimension 1 is implemented, got {self.dimension}")

    @property
    def length(self) -> float:
        return self.domain[1] - self.domain[0]

    def initial_state(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(h, q, Z) at the points x, checked: finite, h >= 0. (Z > 0 where h = 0 is checked
        when a run is resolved, since only the (H, X) schemes need it.)"""
        z = np.asarray(self.topography(x), dtype=float) * np.ones_like(x)
        h, q = (np.asarray(v, dtype=float) * np.ones_like(x) for v in self.initial(x))
        for label, values in (("depth", h), ("discharge", q), ("topography", z)):
            bad = ~np.isfinite(values)
            if bad.any():
                raise ConfigError(f"scene {self.name!r}: initial {label} is not finite at x = {x[bad][0]:.6g}")
        if (h < 0).any():
            i = int(np.argmin(h))
            raise ConfigError(f"scene {self.name!r}: initial depth is negative (h = {h[i]:.6g} at x = {x[i]:.6g}); "
                              "depths must be >= 0")
        return h, q, z
