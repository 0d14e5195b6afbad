"""Particle sets in 1D: positions, volumes, ghost layers and the pair list with kernel weights.

Particles are fixed, so everything here is computed once per run, before the time loop.
Positions are (n, d) arrays and pairs carry a :class:`~swebench.core.geometry.PairGeometry`
(distance, unit normal); the placing of particles, the ghost layers and the neighbour search
are the 1D algorithms (sorted x), and ``x`` is the 1D view of the positions.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from swebench.core.errors import ConfigError, SwebenchError
from swebench.core.geometry import PairGeometry, along_normal, coordinates, kernel_gradient, point_label
from swebench.core.scene import BOUNDARY_KINDS, Scene


@dataclass
class ParticleSet:
    """Real particles, sorted by position, followed by nothing: ghosts are added by :func:`with_ghosts`."""

    positions: np.ndarray  # (n, d)
    volume: np.ndarray
    spacing: float

    @property
    def x(self) -> np.ndarray:
        """The first coordinate: the positions themselves in 1D."""
        return self.positions[:, 0]


def cell_centres(interval: tuple[float, float], n: int) -> tuple[np.ndarray, float]:
    """The centres of n equal cells of the interval (a, b), and their width."""
    a, b = interval
    dx = (b - a) / n
    return a + (np.arange(n) + 0.5) * dx, dx


def lattice(scene: Scene, n: int, layout: str = "uniform", jitter: float = 0.0, seed: int = 0) -> ParticleSet:
    """n particles on the scene's domain: cell centres, optionally jittered by ±jitter·Δx.

    Volumes are the 1D Voronoi volumes (half-way points between neighbours), so they add
    up to the domain length exactly.
    """
    a, b = scene.domain.interval
    x, dx = cell_centres((a, b), n)
    if layout == "jittered" and jitter > 0:
        rng = np.random.default_rng(seed)
        x = np.sort(x + jitter * dx * rng.uniform(-1.0, 1.0, n))
    elif layout not in ("uniform", "jittered"):
        raise ConfigError(f"layout {layout!r} is unknown; allowed: uniform, jittered")
    if scene.left.kind == "periodic":
        edges = np.concatenate(([0.5 * (x[-1] - (b - a) + x[0])], 0.5 * (x[1:] + x[:-1]), [0.5 * (x[-1] + x[0] + (b - a))]))
    else:
        edges = np.concatenate(([a], 0.5 * (x[1:] + x[:-1]), [b]))
    return ParticleSet(x[:, None], np.diff(edges), dx)


@dataclass
class GhostedSet:
    """All particles (left ghosts, real, right ghosts) and how each ghost is filled."""

    positions: np.ndarray  # (n_total, d)
    volume: np.ndarray
    real: slice
    ghost: np.ndarray  # indices of ghosts in the full arrays
    mirror: np.ndarray  # the real particle each ghost copies
    side: np.ndarray  # 0 left, 1 right
    edge: np.ndarray  # the real particle at each boundary (for the outflow Froude test)

    @property
    def x(self) -> np.ndarray:
        """The first coordinate: the positions themselves in 1D."""
        return self.positions[:, 0]

    @property
    def is_ghost(self) -> np.ndarray:
        flags = np.zeros(self.positions.shape[0], dtype=np.bool_)
        flags[self.ghost] = True
        return flags


def with_ghosts(particles: ParticleSet, scene: Scene, depth: float) -> GhostedSet:
    """Add ghost layers at least ``depth`` deep on each side (spec: one support radius).

    Ghosts mirror the real particles across the boundary (periodic: shifted copies), so a
    ghost layer has the same spacing and volumes as the particles it copies.
    """
    x, vol = particles.x, particles.volume
    a, b = scene.domain.interval
    n = x.size
    periodic = scene.left.kind == "periodic"
    if periodic:
        left_src = np.nonzero(x > b - depth)[0]
        right_src = np.nonzero(x < a + depth)[0]
        left_x = x[left_src] - (b - a)
        right_x = x[right_src] + (b - a)
    else:
        left_src = np.nonzero(x - a < depth)[0]
        right_src = np.nonzero(b - x < depth)[0]
        left_x = 2 * a - x[left_src]
        right_x = 2 * b - x[right_src]
    if max(left_src.size, right_src.size) >= n:
        raise ConfigError(f"the ghost layer ({depth:.3g} deep) needs more particles than the {n} of the domain; "
                          "increase n or decrease h_ratio")
    lo = np.argsort(left_x)
    hi = np.argsort(right_x)
    nl = left_src.size
    xs = np.concatenate((left_x[lo], x, right_x[hi]))
    vols = np.concatenate((vol[left_src][lo], vol, vol[right_src][hi]))
    ghost = np.concatenate((np.arange(nl), nl + n + np.arange(right_src.size)))
    mirror = np.concatenate((left_src[lo], right_src[hi])) + nl
    side = np.concatenate((np.zeros(nl, np.int64), np.ones(right_src.size, np.int64)))
    return GhostedSet(xs[:, None], vols, slice(nl, nl + n), ghost.astype(np.int64), mirror.astype(np.int64), side,
                      np.array([nl, nl + n - 1], dtype=np.int64))


def boundary_codes(scene: Scene) -> tuple[np.ndarray, np.ndarray]:
    """The compiled loop's boundary description: kind codes and prescribed values per side."""
    kinds = np.array([BOUNDARY_KINDS.index(side.kind) for side in (scene.left, scene.right)], dtype=np.int64)
    values = np.array([side.discharge if side.kind == "inflow" else side.depth if side.kind == "outflow" else 0.0
                       for side in (scene.left, scene.right)], dtype=float)
    return kinds, values


@dataclass
class Pairs:
    """Interacting pairs (left < right in position): their geometry and kernel coefficients.

    The coefficient of a pair in sums at i is c_ij = w_j grad_i W_ij . n_ij (w_j |grad W_ij|
    for a decreasing kernel); the 1D loop's weight in sums at i is c_ij n_ij,x = w_j W'_ij.
    """

    geometry: PairGeometry
    c_left: np.ndarray  # w_R grad_L W_LR . n_LR: the pair's coefficient in sums at L
    c_right: np.ndarray  # w_L grad_R W_RL . n_RL: the pair's coefficient in sums at R

    @property
    def left(self) -> np.ndarray:
        return self.geometry.left

    @property
    def right(self) -> np.ndarray:
        return self.geometry.right

    @property
    def w_left(self) -> np.ndarray:
        """w_R W'_LR = c_LR n_LR,x: the 1D weight of the pair in sums at L."""
        return self.c_left * self.geometry.normal[:, 0]

    @property
    def w_right(self) -> np.ndarray:
        """w_L W'_RL = c_RL n_RL,x = -c_RL n_LR,x: the 1D weight of the pair in sums at R."""
        return -self.c_right * self.geometry.normal[:, 0]


def build_pairs(ghosted: GhostedSet, dkernel, radius: float) -> Pairs:
    """Every pair closer than ``radius`` with at least one real particle.

    ``dkernel(r)`` is dW/dr of the kernel at the distances r >= 0, vectorised.
    """
    x = ghosted.x
    ghost = ghosted.is_ghost
    # For each particle, the particles to its right within the support (x is sorted). Pairs
    # at the edge of the support to round-off (W' ~ 1e-20) would only cost time.
    stop = np.searchsorted(x, x + radius * (1.0 - 1e-9), side="left")
    counts = stop - np.arange(x.size) - 1
    left = np.repeat(np.arange(x.size), np.maximum(counts, 0))
    offsets = np.arange(left.size) - np.repeat(np.cumsum(np.maximum(counts, 0)) - np.maximum(counts, 0), np.maximum(counts, 0))
    right = left + 1 + offsets
    keep = ~(ghost[left] & ghost[right])
    return kernel_pairs(ghosted.positions, ghosted.volume, left[keep].astype(np.int64), right[keep].astype(np.int64),
                        dkernel)


def kernel_pairs(positions, volume, left, right, dkernel) -> Pairs:
    """The pairs (left[p], right[p]) where dW/dr != 0, with their geometry and coefficients
    c_left = w_R grad_L W_LR . n_LR, c_right = w_L grad_R W_RL . n_RL (any dimension)."""
    geometry = PairGeometry.between(positions, left, right)
    dw_dr = dkernel(geometry.distance)
    keep = dw_dr != 0.0
    if not keep.all():  # (a copy of every pair array: only when a pair has to go)
        geometry, dw_dr = geometry.select(keep), dw_dr[keep]
    # grad_L W_LR . n_LR, which is also grad_R W_RL . n_RL (both vectors flip).
    along = along_normal(kernel_gradient(dw_dr, geometry.normal), geometry.normal)
    return Pairs(geometry, volume[geometry.right] * along, volume[geometry.left] * along)


def check_flux_direction(pairs: Pairs) -> None:
    """The 1D loop evaluates each pair's flux with L's state on the left, i.e. in the direction
    +x: that must be the pair's normal n_LR. (Two dimensions rotate the states into n_LR.)"""
    normal = pairs.geometry.normal
    plus_x = np.eye(1, normal.shape[1])  # (1, 0, ...)
    wrong = np.nonzero(np.any(normal != plus_x, axis=1))[0]
    if wrong.size:
        p = int(wrong[0])
        raise SwebenchError(f"pair {p} (particles {pairs.left[p]}, {pairs.right[p]}) has the normal {normal[p]}; "
                            "the 1D loop needs every pair's normal to be +x (left particle before right)")


def renormalised(pairs: Pairs, ghosted: GhostedSet) -> Pairs:
    """The pairs with each real particle's weights divided by B_i = sum_j w_j (x_j - x_i) W'_ij.

    Sums at i then differentiate linear functions exactly (spec section 2), on any particle
    set; pairs stop being antisymmetric where B varies, so mass and momentum are no longer
    conserved there. The well-balancing X-bar and the source see the same weights as the
    flux sum, so the lake at rest is kept. Ghosts keep their weights (their sums are unused).
    """
    constrained = np.zeros(ghosted.x.size, dtype=bool)
    constrained[ghosted.real] = True
    c_left, c_right = renormalised_coefficients(ghosted.positions, pairs.geometry, pairs.c_left, pairs.c_right,
                                                constrained)
    return Pairs(pairs.geometry, c_left, c_right)


def renormalised_coefficients(positions, geometry: PairGeometry, c_left, c_right, constrained):
    """c_ij / B_i at the ``constrained`` particles, B_i = sum_j c_ij r_ij (the operator ``renormalised``).

    With the pair's distance r_ij, w_j (x_j - x_i) W'_ij = c_ij r_ij, so B_i = sum_j c_ij r_ij
    (in d dimensions the matrix sum_j c_ij r_ij n_ij n_ij^T, which turns gradients off the normals).
    """
    moment = geometry.distance
    b = np.zeros(positions.shape[0])
    np.add.at(b, geometry.left, c_left * moment)
    np.add.at(b, geometry.right, c_right * moment)
    # B_i is a positive sum (W'_ij has the sign of x_j - x_i); near 0 only without neighbours.
    scale = np.abs(c_left).max() * moment.max() if moment.size else 1.0
    low = constrained & (b <= 1e-12 * scale)
    if low.any():
        i = int(np.nonzero(low)[0][0])
        raise ConfigError(f"renormalise: B_i = {b[i]:.3g} at the particle {point_label(coordinates(positions), i)} "
                          "(it has too few neighbours in the kernel support); increase h_ratio")
    factor = np.where(constrained, b, 1.0)
    return c_left / factor[geometry.left], c_right / factor[geometry.right]


def faces(ghosted: GhostedSet, pairs: Pairs, periodic: bool) -> np.ndarray:
    """The face of each pair: pairs with the same face must keep the same coefficient.

    Across a periodic boundary a real-ghost pair (k's copy, i) is the image of the pair
    (k, i's copy) at the other end. At a mirror boundary (wall, inflow, outflow) the pairs
    (k's mirror, i) and (i's mirror, k) are mirror images of one another: equal faces keep the
    mass through the wall zero, as the kernel's own coefficients do. Real pairs are their own face."""
    n = ghosted.x.size
    identity = np.arange(n, dtype=np.int64)
    identity[ghosted.ghost] = ghosted.mirror
    a, b = identity[pairs.left], identity[pairs.right]
    if periodic:
        key = _face_key(a, b)
    else:
        ghost_side = np.full(n, -1, dtype=np.int64)
        ghost_side[ghosted.ghost] = ghosted.side
        side = np.maximum(ghost_side[pairs.left], ghost_side[pairs.right])  # -1: a real pair
        # The side codes: 0, 1 in 1D; a code per transformation in 2D (particles2d).
        key = _face_key(np.minimum(a, b), np.maximum(a, b), side + 1, int(side.max(initial=-1)) + 2)
    return np.unique(key, return_inverse=True)[1].astype(np.int64).ravel()


def _face_key(a, b, c=None, c_range=1):
    """One int64 per pair ordered as the tuples (a, b, c) are, 0 <= a, b < n, 0 <= c < c_range:
    sorting integers is several times faster than ``np.unique(axis=1)`` on the stacked tuples,
    and gives the same face numbers. (n^2 c_range < 2^63: 1.7e9 particles with c_range 3.)"""
    n = max(int(a.max(initial=0)), int(b.max(initial=0))) + 1
    key = a.astype(np.int64) * n + b
    return key if c is None else key * c_range + c


def apply_operator(operator, pairs: Pairs, ghosted: GhostedSet, periodic: bool) -> Pairs:
    """The pairs with the coefficients of a pair operator (see ``Registry.add_operator``).

    Constrained particles are the real ones: with ghost layers one support radius deep their
    supports are complete; ghosts' own sums are never used."""
    constrained = np.zeros(ghosted.x.size, dtype=bool)
    constrained[ghosted.real] = True
    c_left, c_right = operator(ghosted.positions, ghosted.volume, pairs.geometry, pairs.c_left, pairs.c_right,
                               constrained, faces(ghosted, pairs, periodic))
    if c_left is pairs.c_left and c_right is pairs.c_right:
        return pairs
    c_left, c_right = np.asarray(c_left, dtype=float), np.asarray(c_right, dtype=float)
    if c_left.shape != pairs.c_left.shape or c_right.shape != pairs.c_right.shape:
        raise SwebenchError(f"the pair operator returned coefficients of shapes {c_left.shape}, {c_right.shape}; "
                            f"one per pair ({pairs.c_left.size}) is needed")
    return Pairs(pairs.geometry, c_left, c_right)


def operator_defects(volume, geometry: PairGeometry, c_left, c_right, constrained) -> tuple[float, float]:
    """(closure, consistency) defects of pair coefficients at the ``constrained`` particles.

    With c_ij = w_i (coefficient of the pair in sums at i) n_ij: closure
    max_i |sum_j c_ij| / sum_j |c_ij|, consistency max_i |sum_j c_ij (x_j - x_i) / w_i - I|
    (the matrix sum_j c_ij r_ij n_ij n_ij^T / w_i - I in d dimensions; largest entry)."""
    d = geometry.dimension
    n = volume.size
    total = np.zeros((n, d))
    size = np.zeros(n)
    moment = np.zeros((n, d, d))
    outer = geometry.normal[:, :, None] * geometry.normal[:, None, :]
    for end, coefficient, sign in ((geometry.left, c_left, 1.0), (geometry.right, c_right, -1.0)):
        a = volume[end] * coefficient
        np.add.at(total, end, sign * a[:, None] * geometry.normal)
        np.add.at(size, end, np.abs(a))
        np.add.at(moment, end, (a * geometry.distance)[:, None, None] * outer)
    if not constrained.any():
        return 0.0, 0.0
    closure = np.abs(total[constrained]).max(axis=1) / np.where(size[constrained] > 0, size[constrained], 1.0)
    consistency = np.abs(moment[constrained] / volume[constrained, None, None] - np.eye(d)).max(axis=(1, 2))
    return float(closure.max()), float(consistency.max())


def pair_moments(n_total: int, pairs: Pairs, z: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The fixed sums of the hybrid scheme: S_i = Σ w_j W'_ij, Σ w_j |W'_ij|, Σ w_j (Z_j - Z_i) W'_ij."""
    s1 = np.zeros(n_total)
    sabs = np.zeros(n_total)
    dz = np.zeros(n_total)
    dzp = z[pairs.right] - z[pairs.left]
    for idx, w, sign in ((pairs.left, pairs.w_left, 1.0), (pairs.right, pairs.w_right, -1.0)):
        np.add.at(s1, idx, w)
        np.add.at(sabs, idx, np.abs(w))
        np.add.at(dz, idx, sign * dzp * w)
    return s1, sabs, dz


def ghost_pairs(pairs: Pairs, ghosted: GhostedSet) -> tuple[np.ndarray, np.ndarray]:
    """The pairs with a ghost, and the weight of each in the mass rate into the real set.

    Mass enters real particle i through its ghost pair at the rate -2 V_i w_j W'_ij X_ij F_h,ij
    (the pair's term of dh_i/dt times the volume).
    """
    ghost = ghosted.is_ghost
    left_ghost = ghost[pairs.left]
    right_ghost = ghost[pairs.right]
    vol = ghosted.volume
    index = np.nonzero(left_ghost | right_ghost)[0]
    weight = np.where(left_ghost[index], -2.0 * vol[pairs.right[index]] * pairs.w_right[index],
                      -2.0 * vol[pairs.left[index]] * pairs.w_left[index])
    return index.astype(np.int64), weight


@dataclass
class Neighbours:
    """Each real particle's pairs (CSR): for real particle r, entries ptr[r]:ptr[r + 1]."""

    ptr: np.ndarray
    pair: np.ndarray  # the pair's index
    other: np.ndarray  # the other particle of the pair
    weight: np.ndarray  # the pair's weight in sums at this particle: w_j W'_ij


def neighbours(pairs: Pairs, real: slice) -> Neighbours:
    """Invert the pair list: for each real particle, its pairs in order of position."""
    index = np.arange(pairs.left.size)
    owner = np.concatenate((pairs.left, pairs.right))
    entries = dict(pair=np.concatenate((index, index)), other=np.concatenate((pairs.right, pairs.left)),
                   weight=np.concatenate((pairs.w_left, pairs.w_right)))
    keep = (owner >= real.start) & (owner < real.stop)
    order = np.lexsort((entries["other"][keep], owner[keep]))
    counts = np.bincount(owner[keep] - real.start, minlength=real.stop - real.start)
    ptr = np.concatenate(([0], np.cumsum(counts))).astype(np.int64)
    return Neighbours(ptr, entries["pair"][keep][order].astype(np.int64),
                      entries["other"][keep][order].astype(np.int64), entries["weight"][keep][order])
