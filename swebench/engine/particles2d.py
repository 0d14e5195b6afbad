"""Particle sets in 2D: lattices, jittered sets and polygons, exact volumes, ghosts, pairs.

Everything before the 2D time loop, computed once per run (docs/numerics.md, "Particles in
two dimensions"). The results are the 1D data types where they fit: a
:class:`~swebench.engine.particles.ParticleSet` (positions (n, 2), volumes, spacing) and
:class:`~swebench.engine.particles.Pairs` (geometry and the coefficients c_left / c_right
of ``build_pairs``), so ``apply_operator`` and ``operator_defects`` take them unchanged.

- :func:`square_lattice`, :func:`hexagonal_lattice`, :func:`jittered`, :func:`polygon_set`:
  particles and their Voronoi volumes, which add up to the area to round-off;
  :func:`hexagonal_wall_lattice` (what :func:`run_lattice` gives a hexagonal run in a box with
  mirrored edges): its mirror lines on those edges, each particle's share of the box and its
  weight in the operator's sums apart (:class:`WallLattice`);
- :func:`with_ghosts`: mirrored (wall, inflow, outflow, transmissive) or shifted (periodic)
  copies one support radius deep beyond each edge of the box, corners included;
- :func:`build_pairs`: the neighbour search (``scipy.spatial.cKDTree``) and kernel
  coefficients with the kernel's 2D normalisation C_2.
"""

from __future__ import annotations

import functools
import importlib
import math
import threading
from dataclasses import dataclass
from typing import Mapping

import numba
import numpy as np
from scipy.spatial import Delaunay, cKDTree

from swebench.core.errors import ConfigError
from swebench.core.geometry import Domain, PairGeometry
from swebench.core.scene import BOUNDARY_KINDS
from swebench.engine import simulate
from swebench.engine.particles import Pairs, ParticleSet, kernel_pairs

#: The edges of a box, in the order of their codes: x = lower, x = upper, y = lower, y = upper.
EDGES = ("left", "right", "bottom", "top")
#: The outward unit normal of each edge.
EDGE_NORMALS = np.array([[-1.0, 0.0], [1.0, 0.0], [0.0, -1.0], [0.0, 1.0]])
#: Boundary kinds whose ghosts are mirror images (the loop fills their values).
MIRROR_KINDS = ("wall", "inflow", "outflow", "transmissive")
LAYOUTS = ("square", "hexagonal")
#: Mirrors of the box's points within this many spacings of an edge bound every real Voronoi
#: cell in the box; :func:`box_voronoi_volumes` verifies it and widens the band if not.
VORONOI_BAND = 3.0
#: A Voronoi vertex may lie outside the box by this fraction of the box (round-off).
VERTEX_SLACK = 1e-9


# -- memory ----------------------------------------------------------------------------------

@functools.lru_cache(maxsize=1)
def _hugepage_switch():
    """NumPy's switch of its madvise(MADV_HUGEPAGE) on large allocations (Linux), or None.
    (``_set_madvise_hugepage``, the run-time form of NUMPY_MADVISE_HUGEPAGE; private but
    stable since NumPy 1.20, in ``numpy._core.multiarray`` from 2.0.)"""
    for name in ("numpy._core.multiarray", "numpy.core.multiarray"):
        try:
            return getattr(importlib.import_module(name), "_set_madvise_hugepage", None)
        except ImportError:
            continue
    return None


_SMALL_PAGES_LOCK = threading.Lock()
_small_pages_depth = 0
_hugepages_before = None


def small_pages(func):
    """Run ``func`` with NumPy's huge-page advice off (restored after; nested and threaded
    calls share one switch). The set-up's arrays are written once and read in order, so huge
    pages save it nothing, while on a virtual machine a fresh 2 MiB page costs ~17 ms of system
    time against ~2 us per 4 KiB page (docs/numerics.md, section 20, "Where the set-up's time
    goes"). The loop's own arrays, allocated by the caller, keep NumPy's default."""
    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        global _small_pages_depth, _hugepages_before
        switch = _hugepage_switch()
        if switch is None:
            return func(*args, **kwargs)
        with _SMALL_PAGES_LOCK:
            if _small_pages_depth == 0:
                _hugepages_before = switch(False)
            _small_pages_depth += 1
        try:
            return func(*args, **kwargs)
        finally:
            with _SMALL_PAGES_LOCK:
                _small_pages_depth -= 1
                if _small_pages_depth == 0:
                    switch(_hugepages_before)
    return wrapper


# -- domains -----------------------------------------------------------------------------------

def box_of(domain) -> Domain:
    """The domain as a 2D box, or a ConfigError saying what it is."""
    if not isinstance(domain, Domain):
        try:
            lower, upper = domain
            domain = Domain(tuple(lower), tuple(upper))
        except (TypeError, ValueError):
            raise ConfigError(f"2D particles need a box (lower, upper) = ((x0, y0), (x1, y1)) or a Domain, "
                              f"got {domain!r}") from None
    if domain.dimension != 2:
        raise ConfigError(f"2D particles need a 2D domain (a box lower = (x0, y0), upper = (x1, y1)); "
                          f"got {domain}, which has {domain.dimension} axis/axes")
    return domain


def box_vertices(domain: Domain) -> np.ndarray:
    """The box's corners, counter-clockwise from (x0, y0): a polygon (4, 2)."""
    (x0, y0), (x1, y1) = domain.lower, domain.upper
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])


def polygon_area(vertices: np.ndarray) -> float:
    """Signed shoelace area (> 0 counter-clockwise)."""
    x, y = vertices[:, 0], vertices[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def _segments_cross(p, q, r, s) -> bool:
    """Segments pq and rs cross at a point interior to both (shared end points do not count)."""
    def orient(a, b, c):
        return np.sign((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]))
    return orient(p, q, r) * orient(p, q, s) < 0 and orient(r, s, p) * orient(r, s, q) < 0


def as_polygon(vertices) -> np.ndarray:
    """Vertices (k, 2) of a simple polygon, made counter-clockwise, or a ConfigError."""
    try:
        poly = np.array(vertices, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(f"polygon: vertices must be (x, y) number pairs, got {vertices!r}") from None
    if poly.ndim != 2 or poly.shape[1] != 2 or poly.shape[0] < 3 or not np.all(np.isfinite(poly)):
        raise ConfigError(f"polygon: needs at least 3 finite (x, y) vertices, got an array of shape {poly.shape}")
    area = polygon_area(poly)
    if not abs(area) > 0.0:
        raise ConfigError("polygon: its vertices enclose no area (they are collinear or repeated)")
    k = poly.shape[0]
    for a in range(k):
        for b in range(a + 2, k):
            if (b + 1) % k == a:
                continue
            if _segments_cross(poly[a], poly[(a + 1) % k], poly[b], poly[(b + 1) % k]):
                raise ConfigError(f"polygon: edges {a} and {b} cross; the vertices must trace a simple polygon")
    return poly if area > 0 else poly[::-1].copy()


def inside_polygon(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """Which points are inside the polygon (crossing number; points on an edge either way)."""
    x, y = points[:, 0:1], points[:, 1:2]
    a, b = polygon, np.roll(polygon, -1, axis=0)
    straddles = (a[:, 1] > y) != (b[:, 1] > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_cross = a[:, 0] + (y - a[:, 1]) * (b[:, 0] - a[:, 0]) / (b[:, 1] - a[:, 1])
    return np.count_nonzero(straddles & (x < x_cross), axis=1) % 2 == 1


# -- lattices ----------------------------------------------------------------------------------

def _long_axis(extent) -> tuple[int, int]:
    """(longest axis, other axis) of a 2D extent: the n particles are counted along the first."""
    return (0, 1) if extent[0] >= extent[1] else (1, 0)


def _count(n) -> int:
    if not (isinstance(n, (int, np.integer)) and n >= 2):
        raise ConfigError(f"2D particles: n (particles along the longest side) must be an integer >= 2, got {n!r}")
    return int(n)


def _axes_to_xy(u: np.ndarray, v: np.ndarray, along: int) -> np.ndarray:
    """Positions (n, 2) from coordinates along the long axis (u) and the other one (v)."""
    return np.stack((u, v) if along == 0 else (v, u), axis=1)


def square_lattice(domain, n: int) -> ParticleSet:
    """Cell centres of a grid of the box: n along the longest side (spacing Δx = L / n),
    round(L_other / Δx) (at least 1) along the other, whose spacing is stretched to fit.

    Every Voronoi cell is a Δx × Δy rectangle of the grid, so the volumes are exact and add
    up to the area to round-off."""
    box = box_of(domain)
    n = _count(n)
    along, other = _long_axis(box.extent)
    dx = box.extent[along] / n
    m = max(1, round(box.extent[other] / dx))
    dy = box.extent[other] / m
    u = box.lower[along] + (np.arange(n) + 0.5) * dx
    v = box.lower[other] + (np.arange(m) + 0.5) * dy
    uu, vv = np.meshgrid(u, v, indexing="ij")
    positions = _axes_to_xy(uu.ravel(), vv.ravel(), along)
    return ParticleSet(positions, np.full(n * m, dx * dy), dx)


def hexagonal_positions(domain: Domain, n: int) -> tuple[np.ndarray, float]:
    """The hexagonal lattice's points in the box and its spacing Δx (see :func:`hexagonal_lattice`)."""
    along, other = _long_axis(domain.extent)
    dx = domain.extent[along] / n
    # An even number of rows, so that a shift by the box's height maps the lattice to itself.
    m = max(2, 2 * round(domain.extent[other] / (dx * math.sqrt(3.0))))
    dy = domain.extent[other] / m
    i, j = np.meshgrid(np.arange(n), np.arange(m), indexing="ij")
    u = domain.lower[along] + (i + 0.25 + 0.5 * (j % 2)) * dx
    v = domain.lower[other] + (j + 0.5) * dy
    return _axes_to_xy(u.ravel().astype(float), v.ravel().astype(float), along), dx


def hexagonal_lattice(domain, n: int, periodic: tuple[bool, bool] = (False, False)) -> ParticleSet:
    """A hexagonal (triangular) lattice: rows along the longest side, n particles per row at
    spacing Δx = L / n, an even number of rows m ≈ L_other / (Δx √3 / 2) stretched to fit.

    Boundary rows: row j sits at (j + 1/2) Δy and its particles at (i + 1/4 + (j mod 2)/2) Δx,
    so every row has n particles a quarter or three quarters of Δx from the side edges, and a
    shift by the box's width or height maps the lattice to itself (periodic edges continue
    it). No mirror line of a hexagonal lattice lies between two rows or between the two
    columns next to an edge, so mirror ghosts do not continue it: the set is irregular within
    one support of a mirrored edge. Volumes are the Voronoi cells clipped to the box
    (:func:`box_voronoi_volumes`; along a ``periodic`` axis the periodic cells, all equal):
    exact, adding up to the area to round-off."""
    box = box_of(domain)
    positions, dx = hexagonal_positions(box, _count(n))
    return ParticleSet(positions, box_voronoi_volumes(positions, box, dx, periodic), dx)


@dataclass
class WallLattice(ParticleSet):
    """A lattice whose mirrored edges pass through particles (:func:`hexagonal_wall_lattice`).

    ``volume`` is each particle's share of the box, its Voronoi cell clipped to the box (mass,
    area-weighted metrics, fields): V/2 on an edge, V/4 at a corner. ``weight`` is its volume
    in the operator's sums, the whole cell V: the mirrored half of an edge particle's cell is
    the half its own image would have, and it is its own image (docs/numerics.md, section 19)."""

    weight: np.ndarray


def operator_volumes(particles: ParticleSet) -> np.ndarray:
    """The volumes ω_j the operator's sums weight the particles with: a :class:`WallLattice`'s
    ``weight``, every other set's Voronoi ``volume``."""
    return particles.weight if isinstance(particles, WallLattice) else particles.volume


def _wall_axis(lower: float, upper: float, count: int, periodic: bool, offset: float):
    """Coordinates of one row along an axis of ``count`` spacings and whether each lies on an
    edge: periodic, ``count`` points at (i + offset + 1/4) spacing (:func:`hexagonal_lattice`'s);
    mirrored, (i + offset) spacing for every i from 0 that stays in [lower, upper], the last
    one set to ``upper`` exactly when it lands there (a mirror line through it)."""
    spacing = (upper - lower) / count
    if periodic:
        c = lower + (np.arange(count) + offset + 0.25) * spacing
        return c, np.zeros(count, dtype=np.bool_)
    i = np.arange(count + 1) + offset
    i = i[i <= count]
    c = lower + i * spacing
    on_edge = (i == 0) | (i == count)
    c[i == count] = upper
    return c, on_edge


def hexagonal_wall_lattice(domain, n: int, periodic: tuple[bool, bool] = (False, False)) -> WallLattice:
    """The hexagonal lattice of :func:`hexagonal_lattice` moved so that its mirror lines are the
    box's mirrored edges: there its ghosts continue it (real and ghosts are the infinite
    lattice near every edge) and the raw SPH sums close at every real particle.

    Along the rows (spacing Δx = L / n) a mirrored side has particles on it in every other row
    (row j's at (i + (j mod 2)/2) Δx: n + 1 particles in even rows, n in odd ones); across them
    (m = floor(L_other / (Δx √3/2)) spacings Δy, stretched to fit) the rows j = 0 ... m lie at
    j Δy, the first and the last on the edges. A periodic axis keeps :func:`hexagonal_lattice`'s
    coordinates (an even number of rows, offsets 1/4 and 3/4). Every particle's Voronoi cell in
    the infinite lattice has the area V = Δx Δy and is symmetric about every mirror line through
    it, so the cells clipped to the box are V, V/2 on an edge and V/4 at a corner, exactly
    (``volume``); the operator weights every particle with V (``weight``)."""
    box = box_of(domain)
    n = _count(n)
    along, other = _long_axis(box.extent)
    dx = box.extent[along] / n
    rows = box.extent[other] / (dx * math.sqrt(3.0))  # spacings across the rows: about 2 * this
    # Mirrored: rows stretched apart, never squeezed (dy >= dx sqrt(3)/2): squeezed rows bring the
    # lattice vectors (±1, ±2 dy) inside 2 dx, 16 neighbours instead of 12 at h = dx (weights ~0).
    m = max(2, 2 * round(rows)) if periodic[other] else max(1, math.floor(2.0 * rows))
    if periodic[other]:  # the periodic lattice's rows, at (j + 1/2) dy
        v, v_edge = box.lower[other] + (np.arange(m) + 0.5) * (box.extent[other] / m), np.zeros(m, dtype=np.bool_)
    else:
        v, v_edge = _wall_axis(box.lower[other], box.upper[other], m, False, 0.0)
    u_rows = [_wall_axis(box.lower[along], box.upper[along], n, periodic[along], 0.5 * (j % 2)) for j in range(v.size)]
    u = np.concatenate([c for c, _ in u_rows])
    u_edge = np.concatenate([e for _, e in u_rows])
    row = np.repeat(np.arange(v.size), [c.size for c, _ in u_rows])
    order = np.lexsort((row, u))  # by the coordinate along the rows, then by row: as the other lattices
    u, u_edge, row = u[order], u_edge[order], row[order]
    cell = dx * (box.extent[other] / m)
    share = cell * np.where(u_edge, 0.5, 1.0) * np.where(v_edge[row], 0.5, 1.0)
    return WallLattice(_axes_to_xy(u, v[row], along), share, dx, np.full(u.size, cell))


@small_pages
def run_lattice(domain, n: int, layout: str, jitter: float, seed: int, edges: Mapping[str, str]) -> ParticleSet:
    """The particle set of a run on the box with these edges: the hexagonal lattice without
    jitter, when an axis is not periodic, is :func:`hexagonal_wall_lattice` (its ghosts
    continue it); every other set is :func:`lattice`'s."""
    periodic = periodic_axes(edges)
    if layout == "hexagonal" and not jitter and not all(periodic):
        return hexagonal_wall_lattice(domain, n, periodic)
    return lattice(domain, n, layout, jitter, seed, periodic)


@small_pages
def lattice(domain, n: int, layout: str = "square", jitter: float = 0.0, seed: int = 0,
            periodic: tuple[bool, bool] = (False, False)) -> ParticleSet:
    """n particles along the box's longest side on the ``layout`` lattice, optionally jittered;
    volumes periodic along the ``periodic`` axes (:func:`periodic_axes` of the edges)."""
    if layout not in LAYOUTS:
        raise ConfigError(f"2D layout {layout!r} is unknown; allowed: {', '.join(LAYOUTS)}")
    particles = square_lattice(domain, n) if layout == "square" else hexagonal_lattice(domain, n, periodic)
    return jittered(particles, domain, jitter, seed, periodic) if jitter else particles


def jittered(particles: ParticleSet, domain, jitter: float, seed: int = 0,
             periodic: tuple[bool, bool] = (False, False)) -> ParticleSet:
    """Each coordinate moved by a uniform ±jitter·Δx (generator seeded with ``seed``), volumes
    from the Voronoi tessellation clipped to the box (periodic along the ``periodic`` axes).
    The particles must stay inside the box: jitter below 1/2 for the square lattice, 1/4
    along the rows of the hexagonal one."""
    box = box_of(domain)
    if not (isinstance(jitter, (int, float)) and 0.0 <= jitter < 0.5):
        raise ConfigError(f"2D jitter must be a number in [0, 0.5) (a fraction of the spacing), got {jitter!r}")
    rng = np.random.default_rng(seed)
    positions = particles.positions + jitter * particles.spacing * rng.uniform(-1.0, 1.0, particles.positions.shape)
    lower, upper = np.array(box.lower), np.array(box.upper)
    outside = np.nonzero(np.any((positions <= lower) | (positions >= upper), axis=1))[0]
    if outside.size:
        i = int(outside[0])
        raise ConfigError(f"2D jitter {jitter:g} moves particle {i} out of the box {box} (to {positions[i]}); "
                          "use a smaller jitter")
    return ParticleSet(positions, box_voronoi_volumes(positions, box, particles.spacing, periodic), particles.spacing)


# -- Voronoi volumes ---------------------------------------------------------------------------

def _band_images(positions: np.ndarray, domain: Domain, band: float, periodic) -> np.ndarray:
    """The images of the points within ``band`` of each edge, beyond that edge: mirrored
    across it, or along a periodic axis the points near the opposite edge shifted across;
    beyond a corner the composition of the two."""
    lower, upper = np.array(domain.lower), np.array(domain.upper)
    per_axis = []  # per axis: (selection, new coordinate) beyond the lower and the upper edge
    for k in range(2):
        c, length = positions[:, k], upper[k] - lower[k]
        if periodic[k]:
            per_axis.append(((c > upper[k] - band, c - length), (c < lower[k] + band, c + length)))
        else:
            per_axis.append(((c < lower[k] + band, 2 * lower[k] - c), (c > upper[k] - band, 2 * upper[k] - c)))
    images = []
    for k in range(2):  # beyond an edge: one coordinate changed
        for sel, coordinate in per_axis[k]:
            image = positions[sel].copy()
            image[:, k] = coordinate[sel]
            images.append(image)
    for sel_x, x in per_axis[0]:  # beyond a corner: both
        for sel_y, y in per_axis[1]:
            sel = sel_x & sel_y
            images.append(np.stack((x[sel], y[sel]), axis=1))
    return np.concatenate(images)


def _voronoi_cells(points: np.ndarray):
    """The Delaunay triangles and, per triangle and corner, the Voronoi geometry of the corner.

    Returns (corner index (t, 3), circumcentre relative to each corner (t, 3, 2), the signed
    area the triangle gives each corner's Voronoi cell (t, 3)). A triangle (p, q, r) counter-
    clockwise with circumcentre O gives p the quadrilateral p, (p + q)/2, O, (p + r)/2; the
    signed areas add up to the cell's area for obtuse triangles too (O outside)."""
    tri = Delaunay(points).simplices
    a, b, c = (points[tri[:, k]] for k in range(3))
    ab, ac = b - a, c - a
    cross = ab[:, 0] * ac[:, 1] - ab[:, 1] * ac[:, 0]
    orientation = np.sign(cross)
    corners, centres, areas = [], [], []
    with np.errstate(divide="ignore", invalid="ignore"):  # flat triangles: checked by the callers
        for k in range(3):  # corner p = tri[:, k], next q, previous r (in the stored order)
            p, q, r = (points[tri[:, (k + s) % 3]] for s in range(3))
            bq, cr = q - p, r - p
            d = 2.0 * (bq[:, 0] * cr[:, 1] - bq[:, 1] * cr[:, 0])
            nb, nc = np.einsum("ij,ij->i", bq, bq), np.einsum("ij,ij->i", cr, cr)
            u = np.stack(((cr[:, 1] * nb - bq[:, 1] * nc) / d, (bq[:, 0] * nc - cr[:, 0] * nb) / d), axis=1)
            quad = 0.25 * ((bq[:, 0] * u[:, 1] - bq[:, 1] * u[:, 0]) + (u[:, 0] * cr[:, 1] - u[:, 1] * cr[:, 0]))
            corners.append(tri[:, k]), centres.append(u), areas.append(orientation * quad)
    return np.stack(corners, axis=1), np.stack(centres, axis=1), np.stack(areas, axis=1)


def box_voronoi_volumes(positions: np.ndarray, domain: Domain, spacing: float,
                        periodic: tuple[bool, bool] = (False, False)) -> np.ndarray:
    """The areas of the points' Voronoi cells in the box (points strictly inside): clipped to
    the box, or along a periodic axis the cells of the periodic tessellation. Each cell is
    cut out of its nearest neighbours' bisectors (:func:`clipped_voronoi_volumes`, a few
    times faster than the triangulation at 10^6 points); where that cannot prove a cell
    complete, from the Delaunay triangulation (:func:`delaunay_voronoi_volumes`). Both give
    the same areas to round-off."""
    volumes = clipped_voronoi_volumes(positions, domain, spacing, periodic)
    return delaunay_voronoi_volumes(positions, domain, spacing, periodic) if volumes is None else volumes


#: The radii (in spacings) within which a Voronoi cell's neighbours are sought: first, and for
#: the cells that radius does not prove complete (a jittered square lattice's cells reach
#: at most (1/sqrt(2) + sqrt(2) jitter) spacings, 1.13 at jitter 0.3), the second try.
VORONOI_RADII = (2.5, VORONOI_BAND)


def clipped_voronoi_volumes(positions: np.ndarray, domain: Domain, spacing: float,
                            periodic: tuple[bool, bool] = (False, False)) -> np.ndarray | None:
    """The Voronoi areas of :func:`box_voronoi_volumes` as intersections of half-planes: the
    cell of p is a square around p cut by the bisector of p and each neighbour q closer than
    a radius R (among the points and their band images), skipping every q farther than twice
    the reach rho of the cell so far (its farthest vertex from p: such a q cannot cut it).
    The cell is proven complete when 2 rho < R (every point that could cut it was used) and
    2 rho < the band (images not made are farther than the band from any point of the box).
    Unproven cells are redone with the next radius; None if one remains (then triangulate)."""
    n = positions.shape[0]
    band = VORONOI_BAND * spacing
    points = np.concatenate((positions, _band_images(positions, domain, band, periodic)))
    tree = cKDTree(points)
    volumes = np.empty(n)
    todo = np.ones(n, dtype=np.bool_)
    for radius in VORONOI_RADII:
        pairs = tree.query_pairs(radius * spacing, output_type="ndarray")
        area, proven = _clip_cells(points, n, todo, pairs[:, 0].astype(np.int64, copy=False),
                                   pairs[:, 1].astype(np.int64, copy=False), radius * spacing, band,
                                   2.0 * max(domain.extent))
        volumes[todo] = area[todo]
        todo &= ~proven
        if not todo.any():
            return volumes
    return None


@numba.njit(cache=True)
def _clip_cells(points, n, todo, left, right, radius, band, half_width):
    """Area and completeness proof of the Voronoi cell of each point i < n with todo[i], from
    the pairs (left, right) closer than ``radius`` (coordinates relative to the point: the
    bisector of q is the half-plane v . q <= |q|^2 / 2)."""
    count = np.zeros(n + 1, dtype=np.int64)
    for k in range(left.size):
        if left[k] < n:
            count[left[k] + 1] += 1
        if right[k] < n:
            count[right[k] + 1] += 1
    ptr = np.cumsum(count)
    fill = ptr[:-1].copy()
    other = np.empty(ptr[-1], dtype=np.int64)
    for k in range(left.size):
        if left[k] < n:
            other[fill[left[k]]] = right[k]
            fill[left[k]] += 1
        if right[k] < n:
            other[fill[right[k]]] = left[k]
            fill[right[k]] += 1
    width = 4 + int(np.max(ptr[1:] - ptr[:-1])) if n else 4
    area = np.zeros(n)
    proven = np.zeros(n, dtype=np.bool_)
    vx, vy, wx, wy = np.empty(width), np.empty(width), np.empty(width), np.empty(width)
    for p in range(n):
        if not todo[p]:
            continue
        px, py = points[p, 0], points[p, 1]
        m = 4
        vx[0], vy[0], vx[1], vy[1] = -half_width, -half_width, half_width, -half_width
        vx[2], vy[2], vx[3], vy[3] = half_width, half_width, -half_width, half_width
        reach2 = 2.0 * half_width * half_width
        for e in range(ptr[p], ptr[p + 1]):
            q = other[e]
            qx, qy = points[q, 0] - px, points[q, 1] - py
            limit = 0.5 * (qx * qx + qy * qy)
            if 2.0 * limit > 4.0 * reach2:  # |q| > 2 rho: q cannot cut the cell
                continue
            kept = 0
            for a in range(m):
                b = a + 1 if a + 1 < m else 0
                sa = vx[a] * qx + vy[a] * qy - limit
                sb = vx[b] * qx + vy[b] * qy - limit
                if sa <= 0.0:
                    wx[kept], wy[kept] = vx[a], vy[a]
                    kept += 1
                if (sa <= 0.0) != (sb <= 0.0):
                    t = sa / (sa - sb)
                    wx[kept], wy[kept] = vx[a] + t * (vx[b] - vx[a]), vy[a] + t * (vy[b] - vy[a])
                    kept += 1
            m = kept
            reach2 = 0.0
            for a in range(m):
                vx[a], vy[a] = wx[a], wy[a]
                reach2 = max(reach2, wx[a] * wx[a] + wy[a] * wy[a])
        total = 0.0
        for a in range(m):
            b = a + 1 if a + 1 < m else 0
            total += vx[a] * vy[b] - vx[b] * vy[a]
        area[p] = 0.5 * total
        reach = math.sqrt(reach2)
        proven[p] = 2.0 * reach < radius and 2.0 * reach < band
    return area, proven


def delaunay_voronoi_volumes(positions: np.ndarray, domain: Domain, spacing: float,
                             periodic: tuple[bool, bool] = (False, False)) -> np.ndarray:
    """The areas of the points' Voronoi cells in the box from the Delaunay triangulation of
    the points and their band images.

    A mirror image across an edge is never closer than the point itself to a point of the
    (convex) box, so with the images of a boundary band added (:func:`_band_images`) a real
    cell is the clipped cell as soon as it lies in the box; along a periodic axis the images
    beyond the band are at least band / 2 from a cell vertex closer than band / 2 to its
    point, so they cannot cut the cell. Both are checked, and the band widened if they fail.
    The cells then tile the box (or the torus), so the areas add up to its area to round-off."""
    n = positions.shape[0]
    lower, upper = np.array(domain.lower), np.array(domain.upper)
    slack = VERTEX_SLACK * max(domain.extent)
    mirrored = ~np.array(periodic, dtype=bool)
    band = VORONOI_BAND * spacing
    while True:
        points = np.concatenate((positions, _band_images(positions, domain, band, periodic)))
        corner, centre, area = _voronoi_cells(points)
        real = corner < n
        vertices = points[corner[real]] + centre[real]
        in_box = (vertices[:, mirrored] >= lower[mirrored] - slack) & (vertices[:, mirrored] <= upper[mirrored] + slack)
        near = np.linalg.norm(centre[real], axis=1) < 0.5 * band
        # A flat triangle (collinear points) has no circumcentre: it must not touch a real cell.
        if np.all(np.isfinite(vertices)) and np.all(in_box) and (mirrored.all() or np.all(near)):
            return np.bincount(corner[real], weights=area[real], minlength=n)
        if band >= max(domain.extent):
            raise ConfigError(f"2D Voronoi volumes: a cell reaches out of the box {domain} even with every "
                              "point imaged; are the points inside it?")
        band *= 2.0


def clip_convex(subject: np.ndarray, window: np.ndarray) -> np.ndarray:
    """Sutherland–Hodgman: the polygon ``subject`` (any simple one) clipped by the convex,
    counter-clockwise ``window``. For a non-convex subject the result may run back and
    forth along the window's boundary; those degenerate edges enclose no area."""
    out = subject
    for a, b in zip(window, np.roll(window, -1, axis=0)):
        if out.shape[0] == 0:
            break
        edge = b - a
        side = edge[0] * (out[:, 1] - a[1]) - edge[1] * (out[:, 0] - a[0])  # >= 0: inside
        kept = []
        for k in range(out.shape[0]):
            j = (k + 1) % out.shape[0]
            if side[k] >= 0:
                kept.append(out[k])
            if (side[k] >= 0) != (side[j] >= 0):
                t = side[k] / (side[k] - side[j])
                kept.append(out[k] + t * (out[j] - out[k]))
        out = np.array(kept).reshape(-1, 2)
    return out


def _segment_distances(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """The distance of each point to the polygon's boundary."""
    a, b = polygon, np.roll(polygon, -1, axis=0)
    best = np.full(points.shape[0], np.inf)
    for start, stop in zip(a, b):
        edge = stop - start
        t = np.clip((points - start) @ edge / (edge @ edge), 0.0, 1.0)
        best = np.minimum(best, np.linalg.norm(points - (start + t[:, None] * edge), axis=1))
    return best


def polygon_voronoi_volumes(positions: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """The areas of the points' Voronoi cells clipped to the polygon (which may be non-convex).

    A ring of far points bounds every real cell; a cell whose circumscribing disc around its
    point stays inside the polygon keeps its full area, the others are clipped by
    :func:`clip_convex` (one Python loop per boundary cell). The clipped cells tile the
    polygon, so the areas add up to its area to round-off; near a reflex corner a cell may
    include a piece of the polygon across the corner from its point."""
    n = positions.shape[0]
    centre = polygon.mean(axis=0)
    radius = 4.0 * float(np.max(np.linalg.norm(polygon - centre, axis=1)))
    angles = 2.0 * math.pi * np.arange(16) / 16
    ring = centre + radius * np.stack((np.cos(angles), np.sin(angles)), axis=1)
    corner, centres, area = _voronoi_cells(np.concatenate((positions, ring)))
    real = corner < n
    if not np.all(np.isfinite(centres[real])):
        raise ConfigError("polygon: the Voronoi cells of its points are degenerate (collinear points?)")
    volumes = np.bincount(corner[real], weights=area[real], minlength=n)
    reach = np.zeros(n)
    np.maximum.at(reach, corner[real], np.linalg.norm(centres[real], axis=1))
    for i in np.nonzero(reach >= _segment_distances(positions, polygon))[0]:
        vertices = positions[i] + centres[real][corner[real] == i]
        volumes[i] = abs(polygon_area(clip_convex(polygon, _convex_cell(vertices, positions[i]))))
    return volumes


def _convex_cell(vertices: np.ndarray, point: np.ndarray) -> np.ndarray:
    """A Voronoi cell's vertices counter-clockwise around its point, without the repeats
    that cocircular points (a lattice) give: a zero-length edge has no inside to clip by."""
    offset = vertices - point
    cell = vertices[np.argsort(np.arctan2(offset[:, 1], offset[:, 0]))]
    step = np.linalg.norm(cell - np.roll(cell, 1, axis=0), axis=1)
    return cell[step > 1e-12 * np.abs(offset).max()]


def polygon_set(vertices, n: int, layout: str = "square", jitter: float = 0.0, seed: int = 0) -> ParticleSet:
    """The points of a lattice of the polygon's bounding box (n along its longest side,
    optionally jittered) that lie inside the polygon, with their Voronoi volumes clipped to it."""
    polygon = as_polygon(vertices)
    box = Domain(tuple(polygon.min(axis=0)), tuple(polygon.max(axis=0)))
    particles = lattice(box, n, layout, jitter, seed)
    inside = inside_polygon(particles.positions, polygon)
    if inside.sum() < 3:
        raise ConfigError(f"polygon: only {int(inside.sum())} of the {particles.positions.shape[0]} lattice points "
                          f"fall inside it; increase n")
    positions = particles.positions[inside]
    return ParticleSet(positions, polygon_voronoi_volumes(positions, polygon), particles.spacing)


# -- ghosts ------------------------------------------------------------------------------------

@dataclass
class GhostedSet:
    """Real particles (first) and ghosts (after them), with what makes each ghost.

    ``ghost``, ``mirror`` and ``side`` are what ``particles.apply_operator`` reads: ghost k
    copies real particle ``mirror[k]`` through a transformation with code ``side[k]``, the
    same for the transformation and its inverse, so that a pair and its image across the
    boundary are one face (call ``apply_operator(..., periodic=False)``)."""

    positions: np.ndarray  # (n_total, 2)
    volume: np.ndarray  # the operator's weights (operator_volumes): a WallLattice's shares are not here
    real: slice
    ghost: np.ndarray  # indices of the ghosts in the full arrays
    mirror: np.ndarray  # the real particle each ghost copies
    side: np.ndarray  # code of the ghost's transformation: axis code x + 4 axis code y
    edge: np.ndarray  # (n_ghost, 2): index in EDGES of the x edge and the y edge crossed, -1: none
    kind: np.ndarray  # (n_ghost, 2): index in BOUNDARY_KINDS of those edges' kinds, -1: none
    normal: np.ndarray  # (n_ghost, 2, 2): outward unit normal of those edges, 0 where none

    @property
    def x(self) -> np.ndarray:
        return self.positions[:, 0]

    @property
    def is_ghost(self) -> np.ndarray:
        flags = np.zeros(self.positions.shape[0], dtype=np.bool_)
        flags[self.ghost] = True
        return flags


def _edge_kinds(edges: Mapping[str, str]) -> tuple[str, ...]:
    """The kinds of the four edges, checked: all four named, known kinds, periodic in pairs."""
    if not isinstance(edges, Mapping):
        raise ConfigError(f"2D ghosts: edges must map each of {', '.join(EDGES)} to a boundary kind, got {edges!r}")
    unknown = sorted(set(edges) - set(EDGES))
    missing = [e for e in EDGES if e not in edges]
    if unknown or missing:
        raise ConfigError(f"2D ghosts: edges must be exactly {', '.join(EDGES)}"
                          + (f"; unknown: {', '.join(map(str, unknown))}" if unknown else "")
                          + (f"; missing: {', '.join(missing)}" if missing else ""))
    for name in EDGES:
        if edges[name] not in BOUNDARY_KINDS:
            raise ConfigError(f"2D ghosts: edge {name!r} has the kind {edges[name]!r}; "
                              f"allowed: {', '.join(BOUNDARY_KINDS)}")
    for lo, hi in (("left", "right"), ("bottom", "top")):
        if (edges[lo] == "periodic") != (edges[hi] == "periodic"):
            raise ConfigError(f"2D ghosts: {lo} is {edges[lo]!r} and {hi} is {edges[hi]!r}; periodic edges "
                              "come in opposite pairs (both or neither)")
    return tuple(edges[e] for e in EDGES)


def periodic_axes(edges: Mapping[str, str]) -> tuple[bool, bool]:
    """(x periodic, y periodic) of checked edge kinds: where the volumes are periodic too."""
    kinds = _edge_kinds(edges)
    return kinds[0] == "periodic", kinds[2] == "periodic"


def _axis_images(coordinate, lower, upper, depth, kinds, axis):
    """Every copy of each point along one axis: (point, coordinate, axis code, edge, kind).

    The identity (code 0) for every point; beyond the lower edge (index 2 axis) a mirror
    (code 1) of the points within ``depth`` of it, or for a periodic edge the points within
    ``depth`` of the upper edge shifted down (code 3); beyond the upper edge the same (mirror:
    code 2). A shift and its inverse share code 3, each mirror is its own inverse."""
    length = upper - lower
    n = coordinate.size
    parts = [(np.arange(n), coordinate, 0, -1, -1)]
    for end, kind in enumerate(kinds):
        edge = 2 * axis + end
        code = BOUNDARY_KINDS.index(kind)
        if kind == "periodic":
            src = np.nonzero(coordinate > upper - depth)[0] if end == 0 else np.nonzero(coordinate < lower + depth)[0]
            parts.append((src, coordinate[src] + (length if end else -length), 3, edge, code))
        else:
            wall = upper if end else lower
            # A particle on the edge (a WallLattice's) is its own image: no ghost, no pair with itself.
            src = np.nonzero((np.abs(coordinate - wall) < depth) & (coordinate != wall))[0]
            parts.append((src, 2.0 * wall - coordinate[src], 1 + end, edge, code))
    point = np.concatenate([p[0] for p in parts])
    return (point, np.concatenate([p[1] for p in parts]),
            *(np.concatenate([np.full(p[0].size, p[k], dtype=np.int64) for p in parts]) for k in (2, 3, 4)))


@small_pages
def with_ghosts(particles: ParticleSet, domain, edges: Mapping[str, str], depth: float) -> GhostedSet:
    """Ghosts beyond every edge of the box, at least ``depth`` deep (spec: one support radius).

    Per edge kind: wall, inflow, outflow, transmissive mirror the particles within ``depth``
    across the edge; periodic copies the particles within ``depth`` of the opposite edge,
    shifted by the box's width or height. A corner gets the composition of its two edges'
    copies (two mirrors: the point reflection; a mirror and a shift; two shifts). A particle on
    a mirrored edge is its own image and has no ghost there. Each ghost has its real
    particle's operator volume (:func:`operator_volumes`) and records the edges it lies
    beyond, their kinds and outward normals: a wall ghost's momentum is the mirror's with (hu, hv)·n reversed at
    each wall edge (:func:`ghost_momentum`)."""
    box = box_of(domain)
    kinds = _edge_kinds(edges)
    if not depth > 0.0:
        raise ConfigError(f"2D ghosts: the layer depth must be > 0, got {depth!r}")
    for axis, length in enumerate(box.extent):
        if depth >= length:
            raise ConfigError(f"2D ghosts: the layer ({depth:.3g} deep) is as deep as the box is {'xy'[axis]}-long "
                              f"({length:.3g}); increase n or decrease h_ratio")
    positions = particles.positions
    n = positions.shape[0]
    images = [_axis_images(positions[:, k], box.lower[k], box.upper[k], depth, kinds[2 * k:2 * k + 2], k)
              for k in range(2)]
    xi, yi = _combine(images[0][0], images[1][0], n)
    keep = (images[0][2][xi] != 0) | (images[1][2][yi] != 0)
    xi, yi = xi[keep], yi[keep]
    mirror = images[0][0][xi]
    ghost_positions = np.stack((images[0][1][xi], images[1][1][yi]), axis=1)
    edge = np.stack((images[0][3][xi], images[1][3][yi]), axis=1)
    kind = np.stack((images[0][4][xi], images[1][4][yi]), axis=1)
    normal = np.where(edge[:, :, None] >= 0, EDGE_NORMALS[np.maximum(edge, 0)], 0.0)
    side = images[0][2][xi] + 4 * images[1][2][yi]
    weight = operator_volumes(particles)
    return GhostedSet(np.concatenate((positions, ghost_positions)), np.concatenate((weight, weight[mirror])),
                      slice(0, n), np.arange(n, n + mirror.size, dtype=np.int64), mirror.astype(np.int64),
                      side.astype(np.int64), edge, kind, normal)


def _combine(point_x: np.ndarray, point_y: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Every (x copy, y copy) of the same point: indices into the two axes' copy lists."""
    order_y = np.argsort(point_y, kind="stable")
    count_y = np.bincount(point_y, minlength=n)
    start_y = np.cumsum(count_y) - count_y
    repeat = count_y[point_x]
    xi = np.repeat(np.arange(point_x.size), repeat)
    within = np.arange(xi.size) - np.repeat(np.cumsum(repeat) - repeat, repeat)
    return xi, order_y[start_y[point_x[xi]] + within]


def ghost_momentum(ghosted: GhostedSet, momentum: np.ndarray) -> np.ndarray:
    """The ghosts' momentum (n_ghost, 2) from the real particles' (n_real, 2): the mirror's,
    with (hu, hv)·n reversed for each wall edge the ghost lies beyond (both at a wall-wall
    corner); copied across every other kind (inflow and outflow values are the loop's)."""
    out = momentum[ghosted.mirror].astype(float)
    wall = BOUNDARY_KINDS.index("wall")
    for axis in range(2):
        at_wall = ghosted.kind[:, axis] == wall
        n = ghosted.normal[at_wall, axis]
        out[at_wall] -= 2.0 * np.einsum("gk,gk->g", out[at_wall], n)[:, None] * n
    return out


# -- pairs -------------------------------------------------------------------------------------

def kernel_derivative(kernel, h: float, name: str = "kernel"):
    """dW/dr of the kernel in 2D (C_2 / h^3 dtheta(r / h)), vectorised and compiled, or a
    ConfigError if the kernel declares no 2D normalisation."""
    if 2 not in kernel.normalisation:
        raise ConfigError(f"kernel {name!r} declares no 2D normalisation (only for d = "
                          f"{', '.join(map(str, sorted(kernel.normalisation)))}); choose a 2D kernel")
    return simulate.kernel_derivative(kernel, h, 2, True)


@small_pages
def neighbour_pairs(positions: np.ndarray, is_ghost: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """(left, right) of every pair closer than ``radius`` with a real particle, left < right
    by index, sorted by (left, right). Pairs at the support's edge to round-off (r within
    1e-9 of it: W' ~ 1e-20) are left out, as in 1D.

    The search is ``cKDTree.query_pairs``; one sort of one key (left in the high 32 bits,
    n < 2^32) orders them, cheaper than argsort and two gathers."""
    reach = radius * (1.0 - 1e-9)
    positions = np.ascontiguousarray(positions, dtype=np.float64)
    if not (math.isfinite(reach) and reach >= 0.0):
        raise ConfigError(f"2D neighbour search: the radius must be a finite number >= 0, got {radius!r}")
    bad = np.nonzero(~np.isfinite(positions).all(axis=1))[0]
    if bad.size:
        raise ConfigError(f"2D neighbour search: particle {int(bad[0])} is at {positions[bad[0]]}; "
                          "positions must be finite")
    pairs = cKDTree(positions).query_pairs(reach, output_type="ndarray").astype(np.int64, copy=False)
    left, right = pairs[:, 0], pairs[:, 1]
    key = np.sort(((left << 32) | right)[~(is_ghost[left] & is_ghost[right])])
    return key >> 32, key & 0xFFFFFFFF


@small_pages
def build_pairs(ghosted: GhostedSet, dkernel, radius: float) -> Pairs:
    """Every pair closer than ``radius`` with at least one real particle, and its kernel
    coefficients (``particles.kernel_pairs``: c_left = w_R grad_L W_LR . n_LR, the 1D
    definition). ``dkernel(r)``: dW/dr of the 2D kernel (:func:`kernel_derivative`)."""
    left, right = neighbour_pairs(ghosted.positions, ghosted.is_ghost, radius)
    return kernel_pairs_2d(ghosted.positions, ghosted.volume, left, right, dkernel)


@small_pages
def kernel_pairs_2d(positions, volume, left, right, dkernel) -> Pairs:
    """``particles.kernel_pairs`` in 2D, the same numbers to the bit with two compiled passes
    over the pairs instead of a dozen array operations (the largest stage of the 10^6
    set-up): the geometry, then dW/dr, then the coefficients."""
    distance, normal = _pair_geometry_2d(positions, left, right)
    dw_dr = dkernel(distance)
    keep = dw_dr != 0.0
    if not keep.all():
        left, right, distance, normal, dw_dr = left[keep], right[keep], distance[keep], normal[keep], dw_dr[keep]
    c_left, c_right = _pair_coefficients_2d(dw_dr, normal, volume, left, right)
    return Pairs(PairGeometry(left, right, distance, normal), c_left, c_right)


@numba.njit(cache=True)
def _pair_geometry_2d(positions, left, right):
    """|x_R - x_L| and n_LR = (x_R - x_L) / |x_R - x_L| (0 for coincident points), in the
    operations and order of ``PairGeometry.between``."""
    count = left.size
    distance, normal = np.empty(count), np.empty((count, 2))
    for p in range(count):
        dx = positions[right[p], 0] - positions[left[p], 0]
        dy = positions[right[p], 1] - positions[left[p], 1]
        r = math.sqrt(dx * dx + dy * dy)
        distance[p] = r
        normal[p, 0], normal[p, 1] = (dx / r, dy / r) if r > 0.0 else (0.0, 0.0)
    return distance, normal


@numba.njit(cache=True)
def _pair_coefficients_2d(dw_dr, normal, volume, left, right):
    """c_left = w_R (grad_L W_LR . n_LR), c_right = w_L (...), grad_L W_LR = -dW/dr n_LR, in
    the operations and order of ``kernel_gradient`` and ``along_normal``."""
    count = dw_dr.size
    c_left, c_right = np.empty(count), np.empty(count)
    for p in range(count):
        nx, ny = normal[p, 0], normal[p, 1]
        along = (-dw_dr[p] * nx) * nx + (-dw_dr[p] * ny) * ny
        c_left[p] = volume[right[p]] * along
        c_right[p] = volume[left[p]] * along
    return c_left, c_right


def shepard_sums(ghosted: GhostedSet, pairs: Pairs, kernel, h: float) -> np.ndarray:
    """Σ_j w_j W_ij (j = i included) at every particle, W = C_2 / h^2 theta(r / h): 1 where
    the support is complete and the volumes are a good quadrature (pure Python theta: for
    checks on small sets)."""
    c = kernel.normalisation[2] / h**2
    w = c * np.array([kernel.theta(q) for q in pairs.geometry.distance / h])
    total = ghosted.volume * c * kernel.theta(0.0)
    np.add.at(total, pairs.left, ghosted.volume[pairs.right] * w)
    np.add.at(total, pairs.right, ghosted.volume[pairs.left] * w)
    return total


@small_pages
def setup(domain, edges: Mapping[str, str], n: int, kernel, h_ratio: float, layout: str = "square",
          jitter: float = 0.0, seed: int = 0, name: str = "kernel") -> tuple[GhostedSet, Pairs, float]:
    """Particles, ghosts one support radius deep and the SPH pairs: (ghosted set, pairs, h)."""
    particles = run_lattice(domain, n, layout, jitter, seed, edges)
    h = h_ratio * particles.spacing
    dkernel = kernel_derivative(kernel, h, name)
    ghosted = with_ghosts(particles, domain, edges, kernel.support * h)
    return ghosted, build_pairs(ghosted, dkernel, kernel.support * h), h
