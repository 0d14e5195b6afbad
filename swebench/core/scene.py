"""Scenes: the test cases. A scene declares what it needs and a run assembles only that.

A scene is data: domain (a :class:`~swebench.core.geometry.Domain`), topography, initial
state, one boundary per side, duration, gravity, and optionally the exact solution. The
engine compiles dry-state handling (zero velocity below a depth threshold) only into the
loops of scenes flagged ``dry``, and builds ghost layers only for the scene's boundary kinds.
``flat`` and ``steady`` are declarations: listed by ``swebench plugins`` and checked by the
scene tests, not used by the engine.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from swebench.core.errors import ConfigError
from swebench.core.geometry import Domain, point_label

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
    """A test case on a :class:`~swebench.core.geometry.Domain` (``domain`` may be given as
    an interval ``(a, b)`` and is stored as a Domain; only 1D is implemented). Its
    ``dimension`` is the domain's.

    ``topography(x)`` and ``initial(x) -> (h, q)`` are vectorised over numpy arrays, one
    coordinate array per axis (``topography(x, y)`` in 2D); ``exact(x, t) -> (h, q)``
    likewise, when an exact solution exists. ``z_shift`` is the constant already added to
    the topography to keep Z > 0 where h can vanish (spec section 1); it is recorded with
    every run.
    """

    name: str
    description: str
    domain: Domain | tuple[float, float]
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
    tags: tuple[str, ...] = field(default=())

    def __post_init__(self):
        try:
            domain = Domain.of(self.domain)
        except ConfigError as exc:
            raise ConfigError(f"scene {self.name!r}: {exc}") from None
        object.__setattr__(self, "domain", domain)
        if (self.left.kind == "periodic") != (self.right.kind == "periodic"):
            raise ConfigError(f"scene {self.name!r}: a periodic boundary must be periodic on both sides")
        if not (self.t_end > 0):
            raise ConfigError(f"scene {self.name!r}: t_end must be positive, got {self.t_end}")
        if self.dimension != 1:
            raise ConfigError(f"scene {self.name!r}: only dimension 1 is implemented, got {self.dimension} "
                              f"(domain {domain})")

    @property
    def dimension(self) -> int:
        return self.domain.dimension

    @property
    def length(self) -> float:
        return self.domain.extent[0]

    def topography_at(self, *coords: np.ndarray) -> np.ndarray:
        """Z at the points of the coordinate arrays (x in 1D), as floats of their shape."""
        return np.asarray(self.topography(*coords), dtype=float) * np.ones_like(coords[0])

    def initial_state(self, *coords: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(h, q, Z) at the points of the coordinate arrays (x in 1D), checked: finite, h >= 0.
        (Z > 0 where h = 0 is checked when a run is resolved, since only the (H, X) schemes
        need it.)"""
        z = self.topography_at(*coords)
        h, q = (np.asarray(v, dtype=float) * np.ones_like(coords[0]) for v in self.initial(*coords))
        for label, values in (("depth", h), ("discharge", q), ("topography", z)):
            bad = ~np.isfinite(values)
            if bad.any():
                where = point_label(coords, int(np.argmax(bad)))
                raise ConfigError(f"scene {self.name!r}: initial {label} is not finite at {where}")
        if (h < 0).any():
            i = int(np.argmin(h))
            raise ConfigError(f"scene {self.name!r}: initial depth is negative (h = {h[i]:.6g} at "
                              f"{point_label(coords, i)}); depths must be >= 0")
        return h, q, z
