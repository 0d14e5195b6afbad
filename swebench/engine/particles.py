"""Particle sets in 1D: positions, volumes, ghost layers and the pair list with kernel weights.

Particles are fixed, so everything here is computed once per run, before the time loop.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from swebench.core.errors import ConfigError
from swebench.core.scene import BOUNDARY_KINDS, Scene


@dataclass
class ParticleSet:
    """Real particles, sorted by position, followed by nothing: ghosts are added by :func:`with_ghosts`."""

    x: np.ndarray
    volume: np.ndarray
    spacing: float


def lattice(scene: Scene, n: int, layout: str = "uniform", jitter: float = 0.0, seed: int = 0) -> ParticleSet:
    """n particles on the scene's domain: cell centres, optionally jittered by ±jitter·Δx.

    Volumes are the 1D Voronoi volumes (half-way points between neighbours), so they add
    up to the domain length exactly.
    """
    a, b = scene.domain
    dx = (b - a) / n
    x = a + (np.arange(n) + 0.5) * dx
    if layout == "jittered" and jitter > 0:
        rng = np.random.default_rng(seed)
        x = np.sort(x + jitter * dx * rng.uniform(-1.0, 1.0, n))
    elif layout not in ("uniform", "jittered"):
        raise ConfigError(f"layout {layout!r} is unknown; allowed: uniform, jittered")
    if scene.left.kind == "periodic":
        edges = np.concatenate(([0.5 * (x[-1] - (b - a) + x[0])], 0.5 * (x[1:] + x[:-1]), [0.5 * (x[-1] + x[0] + (b - a))]))
    else:
        edges = np.concatenate(([a], 0.5 * (x[1:] + x[:-1]), [b]))
    return ParticleSet(x, np.diff(edges), dx)


@dataclass
class GhostedSet:
    """All particles (left ghosts, real, right ghosts) and how each ghost is filled."""

    x: np.ndarray
    volume: np.ndarray
    real: slice
    ghost: np.ndarray  # indices of ghosts in the full arrays
    mirror: np.ndarray  # the real particle each ghost copies
    side: np.ndarray  # 0 left, 1 right
    edge: np.ndarray  # the real particle at each boundary (for the outflow Froude test)

    @property
    def is_ghost(self) -> np.ndarray:
        flags = np.zeros(self.x.size, dtype=np.bool_)
        flags[self.ghost] = True
        return flags


def with_ghosts(particles: ParticleSet, scene: Scene, depth: float) -> GhostedSet:
    """Add ghost layers at least ``depth`` deep on each side (spec: one support radius).

    Ghosts mirror the real particles across the boundary (periodic: shifted copies), so a
    ghost layer has the same spacing and volumes as the particles it copies.
    """
    x, vol = particles.x, particles.volume
    a, b = scene.domain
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
    return GhostedSet(xs, vols, slice(nl, nl + n), ghost.astype(np.int64), mirror.astype(np.int64), side,
                      np.array([nl, nl + n - 1], dtype=np.int64))


def boundary_codes(scene: Scene) -> tuple[np.ndarray, np.ndarray]:
    """The compiled loop's boundary description: kind codes and prescribed values per side."""
    kinds = np.array([BOUNDARY_KINDS.index(side.kind) for side in (scene.left, scene.right)], dtype=np.int64)
    values = np.array([side.discharge if side.kind == "inflow" else side.depth if side.kind == "outflow" else 0.0
                       for side in (scene.left, scene.right)], dtype=float)
    return kinds, values


@dataclass
class Pairs:
    """Interacting pairs (left < right in position) with their kernel weights."""

    left: np.ndarray
    right: np.ndarray
    w_left: np.ndarray  # w_R W'_LR: the weight of the pair in sums at L
    w_right: np.ndarray  # w_L W'_RL: the weight of the pair in sums at R


def build_pairs(ghosted: GhostedSet, dkernel, radius: float) -> Pairs:
    """Every pair closer than ``radius`` with at least one real particle.

    ``dkernel(r)`` is dW/dr of the kernel (odd in r), vectorised.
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
    left, right = left[keep], right[keep]
    r = x[left] - x[right]  # negative: W'_LR = dW/dr(r) > 0
    dw = dkernel(r)
    keep = dw != 0.0
    left, right, dw = left[keep], right[keep], dw[keep]
    vol = ghosted.volume
    return Pairs(left.astype(np.int64), right.astype(np.int64), vol[right] * dw, -vol[left] * dw)


def renormalised(pairs: Pairs, ghosted: GhostedSet) -> Pairs:
    """The pairs with each real particle's weights divided by B_i = sum_j w_j (x_j - x_i) W'_ij.

    Sums at i then differentiate linear functions exactly (spec section 2), on any particle
    set; pairs stop being antisymmetric where B varies, so mass and momentum are no longer
    conserved there. The well-balancing X-bar and the source see the same weights as the
    flux sum, so the lake at rest is kept. Ghosts keep their weights (their sums are unused).
    """
    x = ghosted.x
    gap = x[pairs.right] - x[pairs.left]
    b = np.zeros(x.size)
    np.add.at(b, pairs.left, pairs.w_left * gap)
    np.add.at(b, pairs.right, -pairs.w_right * gap)
    real = np.zeros(x.size, dtype=bool)
    real[ghosted.real] = True
    # B_i is a positive sum (W'_ij has the sign of x_j - x_i); near 0 only without neighbours.
    scale = np.abs(pairs.w_left).max() * np.abs(gap).max() if gap.size else 1.0
    low = real & (b <= 1e-12 * scale)
    if low.any():
        i = int(np.nonzero(low)[0][0])
        raise ConfigError(f"renormalise: B_i = {b[i]:.3g} at the particle x = {x[i]:.6g} (it has too few "
                          "neighbours in the kernel support); increase h_ratio")
    factor = np.where(real, b, 1.0)
    return Pairs(pairs.left, pairs.right, pairs.w_left / factor[pairs.left], pairs.w_right / factor[pairs.right])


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
