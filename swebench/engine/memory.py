"""How much memory a run's time loop will need, before anything is allocated.

The estimate counts the arrays the simulators hand to the compiled loop (the run's recorded
``memory_mb``, the sum of their nbytes), from n and the scene's box alone:

- 1D particles: per particle (real or ghost) the state, the pair moments and the scratch;
  per pair the two indices, the neighbour entries (two per pair) and the pair scratch; a
  multi-stage integrator's copy of U^n; MUSCL-SPH's pair distances, gradients and ghost
  slope signs;
- 1D cells: the state and the face and cell scratch, U^n, MUSCL's slopes;
- 2D cells: the stacks U, P, FX, FY, NEW (and START) of ``_fv2d_loop.py`` on the ghosted grid;
- 2D particles: the lattice's ghosts and pairs counted from the lattice vectors closer than
  the support radius (docs/numerics.md, "Speed and memory in two dimensions"), times the
  words per particle, ghost, pair and neighbour entry of the 2D particle loop.

Set-up needs more for a moment (the scene at n points, the candidate pairs): measured peak
resident memory above the process's start, 1.65 (SPH) and 1.77 (FV) times the loop's arrays
at n = 3·10⁶, hence :data:`PEAK_FACTOR`.
"""

from __future__ import annotations

import math

import numpy as np

WORD = 8  # bytes: float64 and int64 alike
# Loop arrays per particle (h, q, z, 3 pair moments, 6 scratch, the neighbour pointer) and
# per pair (left, right, 3 neighbour arrays of two entries, 4 scratch).
WORDS_PER_PARTICLE = 13
WORDS_PER_PAIR = 12
# Per cell: h, q, z and 10 scratch arrays (4 per face, of which there are n + 1).
WORDS_PER_CELL = 13
#: A multi-stage integrator's copy of U^n: (h, q) in 1D, (h, hu, hv) in 2D.
WORDS_STAGE_1D, WORDS_STAGE_2D = 2, 3
#: MUSCL-SPH (1D particles): each particle's gradients (H, u, X and u), each ghost's three
#: slope signs, each pair's x_R - x_L. MUSCL on cells: 4 slopes per cell.
WORDS_MUSCL_PARTICLE, WORDS_MUSCL_GHOST, WORDS_MUSCL_PAIR, WORDS_MUSCL_CELL = 4, 3, 1, 4
#: 2D cells: U, NEW (3 each), P (6), FX, FY (5 each) and z per cell of the ghosted grid.
WORDS_PER_CELL_2D = 23
#: 2D particles, the arrays of the 2D particle loop: per particle (real or ghost) U (3), z,
#: the fixed sums S (7), the primitives P (6) and NEW (3); per ghost its index, mirror, edge
#: kinds (2) and edges (2); per pair left, right, the normal (2) and the pair values M (5);
#: per neighbour entry of a real particle its weight and one index (2 p + side); per real
#: particle its neighbour pointer; per pair of a real particle and a ghost its index and
#: mass-rate weight. Entry indices and pointers are 32-bit (``particles2d_run.index_dtype``;
#: 64-bit past 2^31 entries, far beyond any memory this estimate lets through).
WORDS_PER_PARTICLE_2D, WORDS_PER_GHOST_2D, WORDS_PER_PAIR_2D, WORDS_PER_ENTRY_2D = 20, 6, 9, 1
INDEX_2D = 4  # bytes of a 32-bit index
WORDS_PER_GHOST_PAIR_2D = 2
PEAK_FACTOR = 2.0  # a run's peak memory over its loop's arrays (measured 1.65-1.77, see above)
#: Pairs closer than the radius to 1e-9 relative are left out (particles2d.neighbour_pairs).
RADIUS_MARGIN = 1e-9


def pairs_per_particle(support: float, h_ratio: float, jitter: float = 0.0) -> float:
    """Pairs a particle has with those to its right: on a lattice the neighbours strictly
    closer than the support radius (support × h_ratio spacings); on jittered particles
    about the radius less half a spacing, on average."""
    radius = support * h_ratio
    lattice = max(math.ceil(radius - 1e-9) - 1, 1)
    return max(lattice, radius - 0.5) if jitter > 0 else lattice


def loop_bytes(discretisation: str, n: int, support: float = 0.0, h_ratio: float = 1.0,
               jitter: float = 0.0, stages: int = 1, reconstruct: bool = False, extent=None,
               layout: str = "square") -> int | None:
    """The bytes of the arrays the time loop works on for ``n`` particles or cells (along the
    longest side of a 2D box of the given ``extent`` (L_x, L_y); 1D without), with a
    ``stages``-stage integrator and second order (``reconstruct``); None for a discretisation
    this module does not know (a third-party scheme). The f-wave cells' second order keeps 2
    speed arrays where MUSCL keeps 4 slopes: for them an upper bound."""
    if extent is not None and len(extent) == 2:
        if discretisation == "cells":
            return cell_bytes_2d(*cell_counts_2d(extent, n), stages)
        if discretisation == "particles":
            return particle_bytes_2d(ParticleCounts2D.estimate(extent, n, support * h_ratio, layout, jitter), stages)
        return None
    if discretisation == "cells":
        words = WORDS_PER_CELL + (WORDS_STAGE_1D if stages > 1 else 0) + (WORDS_MUSCL_CELL if reconstruct else 0)
        return WORD * words * (n + 2)
    if discretisation == "particles":
        ghosts = 2 * (math.ceil(support * h_ratio) + 1)
        particles = n + ghosts
        pairs = particles * pairs_per_particle(support, h_ratio, jitter)
        per_particle = WORDS_PER_PARTICLE + (WORDS_STAGE_1D if stages > 1 else 0)
        words = per_particle * particles + WORDS_PER_PAIR * pairs
        if reconstruct:
            words += WORDS_MUSCL_PARTICLE * particles + WORDS_MUSCL_GHOST * ghosts + WORDS_MUSCL_PAIR * pairs
        return int(WORD * words)
    return None


# -- two dimensions -----------------------------------------------------------------------------

def cell_counts_2d(extent, n: int) -> tuple[int, int]:
    """(n_x, n_y) of a 2D run with n cells along the longest side (``scene.cell_grid``)."""
    longest = max(extent)
    nx, ny = (max(1, int(round(n * e / longest))) for e in extent)
    return nx, ny


def cell_bytes_2d(nx: int, ny: int, stages: int = 1) -> int:
    """The 2D cell loop's arrays on the (n_x + 2) x (n_y + 2) cells (and the 8 words of the edges)."""
    words = WORDS_PER_CELL_2D + (WORDS_STAGE_2D if stages > 1 else 0)
    return WORD * (words * (nx + 2) * (ny + 2) + 8)


def lattice_vectors(layout: str, dx: float, dy: float, radius: float) -> np.ndarray:
    """The vectors (k, 2) from a lattice point to the others closer than ``radius``: (a dx,
    b dy) on the square lattice, ((a + b/2) dx, b dy) on the hexagonal one (odd rows are
    shifted by half a spacing)."""
    a_max, b_max = int(radius / dx) + 2, int(radius / dy) + 2
    a, b = np.meshgrid(np.arange(-a_max, a_max + 1), np.arange(-b_max, b_max + 1), indexing="ij")
    u = (a + (0.5 * (b % 2) if layout == "hexagonal" else 0.0)) * dx
    v = b * dy
    vectors = np.stack((u.ravel(), v.ravel()), axis=1)
    length = np.hypot(vectors[:, 0], vectors[:, 1])
    return vectors[(length > 0) & (length < radius * (1.0 - RADIUS_MARGIN))]


def expected_neighbours(vectors: np.ndarray, radius: float, spread: float, points: int = 24) -> float:
    """The mean number of neighbours closer than ``radius`` when both ends of every lattice
    vector move by independent uniform ±``spread`` per coordinate: the vector moves by the
    difference, triangular on ±2 spread (midpoint quadrature, ``points`` per coordinate)."""
    if spread == 0.0:
        return float(len(vectors))
    t = (np.arange(points) + 0.5) / points * 4.0 - 2.0  # the difference in units of spread
    weight = (2.0 - np.abs(t)) / 4.0 * (4.0 / points)
    shift = spread * t
    dx, dy = np.meshgrid(shift, shift, indexing="ij")
    w = np.outer(weight, weight)
    inside = np.hypot(vectors[:, 0, None, None] + dx, vectors[:, 1, None, None] + dy) < radius
    return float(np.sum(inside * w))


class ParticleCounts2D:
    """How many real particles, ghosts, pairs, neighbour entries of real particles and
    real-ghost pairs a 2D particle run has."""

    def __init__(self, real: int, ghosts: int, pairs: int, entries: int, ghost_pairs: int):
        self.real, self.ghosts, self.pairs, self.entries, self.ghost_pairs = real, ghosts, pairs, entries, ghost_pairs

    @classmethod
    def estimate(cls, extent, n: int, radius_in_spacings: float, layout: str = "square",
                 jitter: float = 0.0) -> "ParticleCounts2D":
        """From the lattice (``particles2d.square_lattice`` / ``hexagonal_positions``: n along the
        longest side at spacing 1, rows stretched to fit) and the support radius in spacings:
        every real particle has the K lattice neighbours of an interior one (ghosts continue
        the set), the pairs crossing an edge are, per particle along it, the sum of the
        lattice vectors' components across it (in rows), and the ghosts are the rows within
        a radius of each edge and the corners' products."""
        along = 0 if extent[0] >= extent[1] else 1
        other_length = extent[1 - along] / extent[along] * n
        if layout == "hexagonal":
            rows = max(2, 2 * round(other_length / math.sqrt(3.0)))
            offsets = (0.25, 0.75)  # a row's first particle from the side edges, by parity
        else:
            rows = max(1, round(other_length))
            offsets = (0.5, 0.5)
        dy = other_length / rows
        r = radius_in_spacings

        def within(offset, spacing):  # rows k with (k + offset) spacing < r
            return max(0, math.ceil(r / spacing - offset))

        columns = 0.5 * sum(within(o, 1.0) for o in offsets)  # per side edge, averaged over rows
        lines = within(0.5, dy)  # rows within r of the bottom or top edge
        ghosts = 2 * rows * columns + 2 * n * lines + 4 * columns * lines
        vectors = lattice_vectors(layout, 1.0, dy, r)
        # Jittered: vectors out to r + 2 sqrt(2) jitter can end up closer than r.
        neighbours = expected_neighbours(lattice_vectors(layout, 1.0, dy, r + 3.0 * jitter), r, jitter)
        across_side = np.sum(vectors[:, 0][vectors[:, 0] > 0])  # in spacings: columns crossed
        across_row = np.sum(vectors[:, 1][vectors[:, 1] > 0]) / dy
        real = n * rows
        ghost_pairs = 2 * rows * across_side + 2 * n * across_row
        entries = real * neighbours
        return cls(real, int(round(ghosts)), int(round((entries + ghost_pairs) / 2)), int(round(entries)),
                   int(round(ghost_pairs)))

    @classmethod
    def measured(cls, n_real: int, n_total: int, left: np.ndarray, right: np.ndarray) -> "ParticleCounts2D":
        """The counts of a set-up's pairs (real particles first, then the ghosts)."""
        real_ends = (left < n_real).astype(np.int64) + (right < n_real)
        return cls(n_real, n_total - n_real, left.size, int(real_ends.sum()), int(np.count_nonzero(real_ends == 1)))


def particle_bytes_2d(counts: ParticleCounts2D, stages: int = 1) -> int:
    """The 2D particle loop's arrays for these counts (see WORDS_PER_*_2D)."""
    particles = counts.real + counts.ghosts
    words = ((WORDS_PER_PARTICLE_2D + (WORDS_STAGE_2D if stages > 1 else 0)) * particles
             + WORDS_PER_GHOST_2D * counts.ghosts + WORDS_PER_PAIR_2D * counts.pairs
             + WORDS_PER_ENTRY_2D * counts.entries + WORDS_PER_GHOST_PAIR_2D * counts.ghost_pairs)
    indices = (counts.real + 1) + counts.entries  # the neighbour pointers and entries
    return int(WORD * words + INDEX_2D * indices)


def available_bytes() -> int | None:
    """The memory the system can give without swapping (``MemAvailable`` of /proc/meminfo),
    or None where that is not known."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        return None
    return None
