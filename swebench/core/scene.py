"""Scenes: the test cases. A scene declares what it needs and a run assembles only that.

A scene is data: domain (a :class:`~swebench.core.geometry.Domain`: an interval in 1D, a
box in 2D), topography, initial state, one boundary per edge (``left``/``right`` on the x
axis, and ``bottom``/``top`` on the y axis in 2D), duration, gravity, and optionally the
exact solution. The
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
    """One edge's boundary condition (spec section 8).

    inflow: prescribed ``discharge``, depth extrapolated. outflow: prescribed ``depth``
    while the outflow is subcritical (Fr < 1), otherwise everything extrapolated.
    wall: reflective. transmissive: zero gradient. periodic: both edges of an axis together.
    In 2D the discharge of an inflow is the normal one, signed along the edge's axis as in
    1D (hu on the x edges, hv on the y edges), and the normal Froude number decides an
    outflow (docs/numerics.md, "Two dimensions on cells").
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


ExactSolution = Callable[..., tuple[np.ndarray, ...]]
#: The edges of each axis, as the scene's attributes: x (left, right), y (bottom, top).
EDGES = (("left", "right"), ("bottom", "top"))
DIMENSIONS = (1, 2)


@dataclass(frozen=True)
class Scene:
    """A test case on a :class:`~swebench.core.geometry.Domain` (``domain`` may be given as
    an interval ``(a, b)`` and is stored as a Domain). Its ``dimension`` is the domain's: 1,
    or 2 on a box ((x0, x1), (y0, y1)), whose scenes also have ``bottom`` and ``top``
    boundaries (the y edges; 1D scenes have none) and are named ``...-2d``.

    ``topography(x)`` and ``initial(x) -> (h, q)`` are vectorised over numpy arrays, one
    coordinate array per axis: ``topography(x, y)`` and ``initial(x, y) -> (h, hu, hv)`` in
    2D; ``exact(x, t) -> (h, q)`` (2D: ``exact(x, y, t) -> (h, hu, hv)``) likewise, when an
    exact solution exists. ``z_shift`` is the constant already added to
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
    bottom: Boundary | None = None
    top: Boundary | None = None

    def __post_init__(self):
        try:
            domain = Domain.of(self.domain)
        except ConfigError as exc:
            raise ConfigError(f"scene {self.name!r}: {exc}") from None
        object.__setattr__(self, "domain", domain)
        if self.dimension not in DIMENSIONS:
            raise ConfigError(f"scene {self.name!r}: dimension {self.dimension} is not implemented (domain "
                              f"{domain}); allowed: {', '.join(map(str, DIMENSIONS))}")
        self._check_edges()
        if not (self.t_end > 0):
            raise ConfigError(f"scene {self.name!r}: t_end must be positive, got {self.t_end}")

    def _check_edges(self):
        """One Boundary per edge of the scene's axes, none for the others; periodic per axis."""
        for axis, names in enumerate(EDGES):
            sides = [getattr(self, name) for name in names]
            if axis >= self.dimension:
                given = [name for name, side in zip(names, sides) if side is not None]
                if given:
                    raise ConfigError(f"scene {self.name!r}: a {self.dimension}D scene has no {given[0]} boundary "
                                      f"(the y edges bottom/top are for 2D scenes); remove it")
                continue
            for name, side in zip(names, sides):
                if not isinstance(side, Boundary):
                    raise ConfigError(f"scene {self.name!r}: the {name} boundary must be a Boundary, got "
                                      f"{side!r}; a {self.dimension}D scene needs {', '.join(self.edge_names)}")
            if (sides[0].kind == "periodic") != (sides[1].kind == "periodic"):
                where = "on both sides" if axis == 0 else f"on both {names[0]} and {names[1]}"
                raise ConfigError(f"scene {self.name!r}: a periodic boundary must be periodic {where}")

    @property
    def dimension(self) -> int:
        return self.domain.dimension

    @property
    def edge_names(self) -> tuple[str, ...]:
        """The scene's edges, axis by axis: left, right (and bottom, top in 2D)."""
        return tuple(name for names in EDGES[: self.dimension] for name in names)

    @property
    def boundaries(self) -> tuple[Boundary, ...]:
        """The Boundary of each edge, in the order of :attr:`edge_names`."""
        return tuple(getattr(self, name) for name in self.edge_names)

    @property
    def length(self) -> float:
        return self.domain.extent[0]

    def topography_at(self, *coords: np.ndarray) -> np.ndarray:
        """Z at the points of the coordinate arrays (x in 1D), as floats of their shape."""
        return np.asarray(self.topography(*coords), dtype=float) * np.ones_like(coords[0])

    def initial_state(self, *coords: np.ndarray) -> tuple[np.ndarray, ...]:
        """(h, q, Z) at the points of the coordinate arrays (x in 1D; in 2D (h, hu, hv, Z) at
        (x, y)), checked: finite, h >= 0. (Z > 0 where h = 0 is checked when a run is
        resolved, since only the (H, X) schemes need it.)"""
        z = self.topography_at(*coords)
        values = tuple(np.asarray(v, dtype=float) * np.ones_like(coords[0]) for v in self.initial(*coords))
        if len(values) != 1 + self.dimension:
            wanted = "(h, q)" if self.dimension == 1 else "(h, hu, hv)"
            raise ConfigError(f"scene {self.name!r}: initial returned {len(values)} arrays; a "
                              f"{self.dimension}D scene's initial state is {wanted}")
        h, discharges = values[0], values[1:]
        labels = ("discharge",) if self.dimension == 1 else ("discharge hu", "discharge hv")
        for label, array in (("depth", h), *zip(labels, discharges), ("topography", z)):
            bad = ~np.isfinite(array)
            if bad.any():
                where = point_label(coords, int(np.argmax(bad)))
                raise ConfigError(f"scene {self.name!r}: initial {label} is not finite at {where}")
        if (h < 0).any():
            i = int(np.argmin(h))
            raise ConfigError(f"scene {self.name!r}: initial depth is negative (h = {h[i]:.6g} at "
                              f"{point_label(coords, i)}); depths must be >= 0")
        return (h, *discharges, z)


def cell_grid(domain: Domain, n: int) -> tuple[tuple[int, ...], tuple[float, ...], tuple[np.ndarray, ...]]:
    """The cells of a run with n cells along the domain's longest side: the number of cells
    and the cell size on each axis, and the centres on each axis. The other axes get
    round(n * extent / longest) cells (at least one), so the cells are square whenever that
    is a whole number (docs/numerics.md, "Two dimensions on cells"). In 1D: n cells."""
    longest = max(domain.extent)
    counts = tuple(max(1, int(round(n * extent / longest))) for extent in domain.extent)
    sizes = tuple(extent / count for extent, count in zip(domain.extent, counts))
    centres = tuple(a + (np.arange(count) + 0.5) * size for a, count, size in zip(domain.lower, counts, sizes))
    return counts, sizes, centres
