"""The 2D particle set-up (swebench/engine/particles2d.py; docs/numerics.md, "Particles in
two dimensions"): exact volumes, complete supports with ghosts, pair symmetry, the kernel
gradient's 2D form, rotation invariance, wall and periodic ghosts, the kernels' 2D constants
and the consistent operator's defects on 2D sets.

The sets are small (a 1 x 0.6 box with 12-16 particles along x): the whole default file runs
in a few seconds and compiles nothing new (the kernel derivative's loop is the 1D one)."""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np
import pytest

from swebench.core.errors import ConfigError
from swebench.core.geometry import Domain
from swebench.core.registry import load_registry
from swebench.engine import particles2d as p2
from swebench.engine.particles import apply_operator, faces, kernel_pairs, operator_defects
from swebench.engine.simulate import max_rss_mb
from swebench.kit import checks
from swebench.kit.checks.operator import operator_battery_2d

REG = load_registry()
KERNEL = REG.get("kernel", "cubic-spline").obj
CONSISTENT = REG.get("operator", "consistent").obj
BOX = Domain((0.0, 0.0), (1.0, 0.6))
AREA = 0.6
WALLS = dict(left="wall", right="wall", bottom="wall", top="wall")
PERIODIC = dict(left="periodic", right="periodic", bottom="periodic", top="periodic")
MIXED = dict(left="wall", right="outflow", bottom="periodic", top="periodic")
H_RATIO = 1.5
#: The sets of the tests: (layout, jitter).
SETS = [("square", 0.0), ("hexagonal", 0.0), ("square", 0.3), ("hexagonal", 0.2)]
#: A non-convex polygon (a notch from the top, a reflex corner at (0.5, 0.4)), area 0.7.
NOTCHED = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.5, 0.4), (0.0, 1.0)]


def real_mask(ghosted):
    mask = np.zeros(ghosted.positions.shape[0], dtype=bool)
    mask[ghosted.real] = True
    return mask


def set_up(edges, layout="square", jitter=0.0, n=12, seed=1):
    return p2.setup(BOX, edges, n, KERNEL, H_RATIO, layout, jitter, seed, "cubic-spline")


# -- volumes -----------------------------------------------------------------------------------

@pytest.mark.parametrize("periodic", [(False, False), (True, True), (False, True)],
                         ids=["clipped", "periodic", "mixed"])
@pytest.mark.parametrize("layout, jitter", SETS, ids=[f"{l}-{j}" for l, j in SETS])
def test_volumes_add_up_to_the_area(layout, jitter, periodic):
    """Σ ω_i = area to 1e-12 (relative), every volume positive, every particle inside."""
    particles = p2.lattice(BOX, 16, layout, jitter, seed=3, periodic=periodic)
    assert abs(particles.volume.sum() - AREA) <= 1e-12 * AREA
    assert particles.volume.min() > 0.0
    assert np.all((particles.positions > 0.0) & (particles.positions < np.array([1.0, 0.6])))


def test_lattice_volumes_are_the_cells_of_the_lattice():
    """Square: every cell Δx × Δy. Hexagonal, periodic: every cell the lattice's Δx Δy; clipped
    to the box, the cells next to an edge differ and still add up."""
    square = p2.square_lattice(BOX, 16)
    dx, dy = 1.0 / 16, 0.6 / 10
    assert square.positions.shape == (160, 2) and np.all(square.volume == dx * dy)
    hexagonal = p2.hexagonal_lattice(BOX, 16, periodic=(True, True))
    rows = hexagonal.positions.shape[0] // 16
    assert rows % 2 == 0 and np.allclose(hexagonal.volume, 0.6 / 16 / rows, rtol=1e-12, atol=0.0)
    clipped = p2.hexagonal_lattice(BOX, 16)
    assert np.ptp(clipped.volume) > 0.1 * clipped.volume.mean()


@pytest.mark.parametrize("layout", ["square", "hexagonal"])
def test_n_counts_along_the_longest_side(layout):
    """A tall box gets the wide box's lattice with x and y swapped (volumes to round-off: the
    Delaunay triangulation of the swapped points is computed anew)."""
    wide = p2.lattice(BOX, 12, layout)
    tall = p2.lattice(Domain((0.0, 0.0), (0.6, 1.0)), 12, layout)
    assert np.array_equal(tall.positions, wide.positions[:, ::-1])
    assert np.allclose(tall.volume, wide.volume, rtol=1e-12, atol=0.0)


def test_jitter_is_reproducible_and_bounded():
    """The same seed gives the same set; each coordinate moves by at most jitter * Δx."""
    lattice = p2.square_lattice(((0.0, 0.0), (1.0, 0.6)), 16)
    first, again, other = (p2.lattice(BOX, 16, "square", 0.3, seed=s) for s in (4, 4, 5))
    assert np.array_equal(first.positions, again.positions) and not np.array_equal(first.positions, other.positions)
    assert np.abs(first.positions - lattice.positions).max() <= 0.3 * lattice.spacing


def test_box_volumes_agree_with_clipping_each_cell():
    """Two algorithms: mirror images in a band (vectorised) and each cell clipped to the box
    (Sutherland-Hodgman) give the same areas to 1e-12 on a ±30 % jittered set."""
    particles = p2.lattice(BOX, 16, "square", 0.3, seed=5)
    clipped = p2.polygon_voronoi_volumes(particles.positions, p2.box_vertices(BOX))
    assert np.max(np.abs(clipped - particles.volume)) <= 1e-12 * particles.volume.max()


@pytest.mark.parametrize("layout, jitter", [("square", 0.0), ("hexagonal", 0.2)])
def test_a_non_convex_polygon_is_filled_and_its_volumes_add_up(layout, jitter):
    polygon = p2.as_polygon(NOTCHED)
    particles = p2.polygon_set(NOTCHED, 20, layout, jitter, seed=2)
    assert np.all(p2.inside_polygon(particles.positions, polygon))
    assert abs(particles.volume.sum() - 0.7) <= 1e-12 * 0.7
    assert particles.volume.min() > 0.0


# -- ghosts ------------------------------------------------------------------------------------

def reflect(point, edge, domain=BOX):
    """The mirror image of a point across one edge of the box."""
    out = np.array(point, dtype=float)
    axis, end = divmod(edge, 2)
    wall = (domain.upper if end else domain.lower)[axis]
    out[axis] = 2.0 * wall - out[axis]
    return out


def test_wall_ghosts_mirror_positions_and_reverse_the_normal_momentum():
    ghosted, _, h = set_up(WALLS)
    depth = KERNEL.support * h
    n = ghosted.real.stop
    real = ghosted.positions[:n]
    momentum = np.tile([1.0, 2.0], (n, 1))
    moved = p2.ghost_momentum(ghosted, momentum)
    for g, index in enumerate(ghosted.ghost):
        expected = real[ghosted.mirror[g]]
        flip = np.ones(2)
        for axis in range(2):
            edge = ghosted.edge[g, axis]
            if edge >= 0:
                expected = reflect(expected, edge)
                assert np.array_equal(ghosted.normal[g, axis], p2.EDGE_NORMALS[edge])
                flip[axis] = -1.0
        assert np.allclose(ghosted.positions[index], expected, rtol=0, atol=1e-15)
        assert np.array_equal(moved[g], flip * [1.0, 2.0])
        assert ghosted.volume[index] == ghosted.volume[ghosted.mirror[g]]
    # One ghost per real particle within depth of an edge, per edge, and per corner.
    near = [real[:, 0] < depth, real[:, 0] > 1.0 - depth, real[:, 1] < depth, real[:, 1] > 0.6 - depth]
    expected = sum(int(m.sum()) for m in near) + sum(int((near[a] & near[b]).sum()) for a in (0, 1) for b in (2, 3))
    assert ghosted.ghost.size == expected
    corner = np.all(ghosted.edge >= 0, axis=1)
    assert corner.any() and np.all(moved[corner] == [-1.0, -2.0])


def test_periodic_ghosts_are_shifted_copies_at_edges_and_corners():
    ghosted, _, h = set_up(PERIODIC)
    depth = KERNEL.support * h
    real = ghosted.positions[ghosted.real]
    # The real particle nearest the top-right corner has exactly three copies: left, below, and
    # beyond the bottom-left corner.
    i = int(np.argmax(real[:, 0] + real[:, 1]))
    assert 1.0 - real[i, 0] < depth and 0.6 - real[i, 1] < depth
    copies = ghosted.positions[ghosted.ghost[ghosted.mirror == i]] - real[i]
    shifts = {tuple(np.round(c, 12)) for c in copies}
    assert shifts == {(-1.0, 0.0), (0.0, -0.6), (-1.0, -0.6)}
    assert np.all(p2.ghost_momentum(ghosted, np.ones((real.shape[0], 2))) == 1.0)
    # Every particle sees the same neighbourhood: the Shepard sums of a periodic lattice are equal.
    _, pairs, _ = set_up(PERIODIC)
    sums = p2.shepard_sums(ghosted, pairs, KERNEL, h)[ghosted.real]
    assert np.ptp(sums) <= 1e-14


def test_a_wall_and_a_periodic_edge_compose_at_their_corner():
    ghosted, _, h = set_up(MIXED)
    real = ghosted.positions[ghosted.real]
    corner = np.nonzero((ghosted.edge[:, 0] == 0) & (ghosted.edge[:, 1] == 2))[0]  # beyond left and bottom
    assert corner.size
    for g in corner:
        source = real[ghosted.mirror[g]]
        assert np.allclose(ghosted.positions[ghosted.ghost[g]], [-source[0], source[1] - 0.6], rtol=0, atol=1e-15)
    moved = p2.ghost_momentum(ghosted, np.tile([1.0, 2.0], (real.shape[0], 1)))
    assert np.all(moved[corner] == [-1.0, 2.0])  # the wall reverses hu; the periodic copy keeps hv
    outflow = ghosted.edge[:, 0] == 1
    assert np.all(moved[outflow] == [1.0, 2.0])  # mirrored, values left to the loop


@pytest.mark.parametrize("edges", [WALLS, PERIODIC, MIXED], ids=["walls", "periodic", "mixed"])
@pytest.mark.parametrize("layout, jitter", [("square", 0.0), ("square", 0.3), ("hexagonal", 0.0)])
def test_every_real_support_is_complete_with_ghosts(edges, layout, jitter):
    """Shepard sums Σ_j ω_j W_ij (j = i included) at every real particle, h = 1.5 Δx: within
    5e-3 of 1 on the square lattice (measured 3.3e-3), 2e-2 on the hexagonal one (irregular
    next to a mirrored edge: 1.9e-2 with walls, 2.4e-3 periodic), 0.1 at ±30 % (0.05-0.07)."""
    ghosted, pairs, h = set_up(edges, layout, jitter)
    sums = p2.shepard_sums(ghosted, pairs, KERNEL, h)[ghosted.real]
    tolerance = {("square", 0.0): 5e-3, ("hexagonal", 0.0): 2e-2}.get((layout, jitter), 0.1)
    assert np.abs(sums - 1.0).max() <= tolerance


def test_without_ghosts_the_boundary_supports_are_cut():
    """The same sums without the ghost layer: the corner particle (Δx/2 from both edges) keeps
    about half its support (measured 0.53), an edge particle about 0.73."""
    particles = p2.square_lattice(BOX, 12)
    h = H_RATIO * particles.spacing
    bare = p2.GhostedSet(particles.positions, particles.volume, slice(0, particles.volume.size),
                         *(np.zeros(0, dtype=np.int64),) * 3, np.zeros((0, 2), np.int64), np.zeros((0, 2), np.int64),
                         np.zeros((0, 2, 2)))
    pairs = p2.build_pairs(bare, p2.kernel_derivative(KERNEL, h), KERNEL.support * h)
    sums = p2.shepard_sums(bare, pairs, KERNEL, h)
    assert sums.min() < 0.6 and np.sort(sums)[4] < 0.8


@pytest.mark.parametrize("edges", [WALLS, PERIODIC, MIXED], ids=["walls", "periodic", "mixed"])
def test_a_pair_and_its_image_across_the_boundary_are_one_face(edges):
    """faces() groups each real-ghost pair (i, T k) with its image (T^-1 i, k): same real
    particles, same distance, two pairs per face; one pair where a particle meets its own
    image through a mirror or a point reflection (T = T^-1, a shift has no such pair)."""
    ghosted, pairs, _ = set_up(edges, "square", 0.3)
    face = faces(ghosted, pairs, periodic=False)
    identity = np.arange(ghosted.positions.shape[0])
    identity[ghosted.ghost] = ghosted.mirror
    code = np.full(ghosted.positions.shape[0], -1)
    code[ghosted.ghost] = ghosted.side
    involution = np.all(np.stack((code % 4, code // 4)) < 3, axis=0)  # no axis shifted (code 3)
    crossing = np.nonzero(ghosted.is_ghost[pairs.left] | ghosted.is_ghost[pairs.right])[0]
    for f in np.unique(face[crossing]):
        members = np.nonzero(face == f)[0]
        ends = {frozenset((identity[pairs.left[p]], identity[pairs.right[p]])) for p in members}
        assert len(ends) == 1
        assert np.ptp(pairs.geometry.distance[members]) <= 1e-14
        ghost = np.maximum(pairs.left[members[0]], pairs.right[members[0]])  # ghosts come after real ones
        self_image = len(next(iter(ends))) == 1 and involution[ghost]
        assert members.size == (1 if self_image else 2)


# -- pairs -------------------------------------------------------------------------------------

def test_pairs_are_every_neighbour_once_and_antisymmetric():
    ghosted, pairs, h = set_up(MIXED, "square", 0.3)
    radius = KERNEL.support * h
    left, right = pairs.left, pairs.right
    assert np.all(left < right) and not np.any(ghosted.is_ghost[left] & ghosted.is_ghost[right])
    assert np.unique(left * ghosted.positions.shape[0] + right).size == left.size
    delta = ghosted.positions[:, None, :] - ghosted.positions[None, :, :]
    close = np.sqrt((delta**2).sum(axis=2)) < radius * (1 - 1e-9)
    close &= ~(ghosted.is_ghost[:, None] & ghosted.is_ghost[None, :])
    expected = np.argwhere(np.triu(close, 1))
    assert np.array_equal(np.stack((left, right), axis=1), expected)  # sorted by (left, right) too
    vol = ghosted.volume
    assert np.allclose(vol[left] * pairs.c_left, vol[right] * pairs.c_right, rtol=1e-15, atol=0.0)
    assert pairs.c_left.min() > 0.0


def test_the_kernel_gradient_is_the_2d_one():
    """c_left / ω_R n_LR = ∇_L W(x_L - x_R) with W = C_2 / h^2 θ(r / h): against central
    differences of W (step 1e-6 h, tolerance 1e-6 relative to the largest gradient)."""
    ghosted, pairs, h = set_up(WALLS, "square", 0.3)
    c2 = KERNEL.normalisation[2]

    def w(point, other):
        return c2 / h**2 * KERNEL.theta(float(np.linalg.norm(point - other)) / h)

    step = 1e-6 * h
    gradient = (pairs.c_left / ghosted.volume[pairs.right])[:, None] * pairs.geometry.normal
    worst = 0.0
    for p in range(0, pairs.left.size, 7):
        xl, xr = ghosted.positions[pairs.left[p]], ghosted.positions[pairs.right[p]]
        fd = [(w(xl + step * e, xr) - w(xl - step * e, xr)) / (2 * step) for e in np.eye(2)]
        worst = max(worst, float(np.abs(fd - gradient[p]).max()))
    assert worst <= 1e-6 * np.abs(gradient).max()


def rotation(angle):
    return np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])


def test_the_coefficients_of_a_rotated_set_are_the_rotated_ones():
    """Rotating every particle (real and ghost) by 0.7 rad: the same pairs, the same SPH and
    consistent coefficients (1e-12 relative), the normals rotated (1e-14)."""
    ghosted, pairs, h = set_up(MIXED, "square", 0.3)
    turn = rotation(0.7)
    rotated = dataclasses.replace(ghosted, positions=(ghosted.positions - 0.5) @ turn.T)
    left, right = p2.neighbour_pairs(rotated.positions, rotated.is_ghost, KERNEL.support * h)
    assert np.array_equal(left, pairs.left) and np.array_equal(right, pairs.right)
    turned = kernel_pairs(rotated.positions, rotated.volume, left, right, p2.kernel_derivative(KERNEL, h))
    assert np.allclose(turned.geometry.normal, pairs.geometry.normal @ turn.T, rtol=0, atol=1e-14)
    assert np.allclose(turned.c_left, pairs.c_left, rtol=1e-12, atol=0)
    assert np.allclose(turned.c_right, pairs.c_right, rtol=1e-12, atol=0)
    before = apply_operator(CONSISTENT, pairs, ghosted, periodic=False)
    after = apply_operator(CONSISTENT, turned, rotated, periodic=False)
    assert np.allclose(after.c_left, before.c_left, rtol=1e-9, atol=1e-12 * np.abs(before.c_left).max())


# -- kernels in 2D -----------------------------------------------------------------------------

POLYNOMIAL = ["cubic-spline", "wendland-talk", "quintic-spline"]


@pytest.mark.parametrize("name", POLYNOMIAL)
def test_the_2d_constants_integrate_the_polynomial_profiles_exactly(name):
    """2π C_2 ∫ θ(q) q dq = 1 by Gauss-Legendre on each polynomial piece (exact for these
    degrees, so the tolerance is round-off: 1e-14), independently of the battery's quad."""
    k = REG.get("kernel", name).obj
    nodes, weights = np.polynomial.legendre.leggauss(8)  # exact to degree 15; θ q has degree <= 6
    total = 0.0
    for a in np.arange(0.0, k.support, 1.0):  # the pieces are unit intervals of q
        q = a + 0.5 * (nodes + 1.0)
        total += 0.5 * sum(wt * k.theta(x) * x for wt, x in zip(weights, q))
    assert abs(2.0 * math.pi * k.normalisation[2] * total - 1.0) <= 1e-14


def test_every_built_in_2d_kernel_passes_the_2d_battery_checks():
    """Normalisation and the first moment -(1/2) 2π ∫ r^2 W' dr = 1 in 2D (radial quadrature,
    1e-10), for every kernel that declares d = 2; the 1D-only Wendland C2 declares none."""
    declared = [e for e in REG.entries("kernel") if 2 in e.obj.normalisation]
    assert {e.name for e in declared} == {"cubic-spline", "wendland-talk", "quintic-spline", "gaussian"}
    for entry in declared:
        for measure in (checks.kernel_normalisation(entry.obj, 2), checks.kernel_first_moment_nd(entry.obj, 2)):
            assert measure.ok, (entry.name, measure.value)
    wrong = dataclasses.replace(REG.get("kernel", "cubic-spline").obj, normalisation={1: 1 / 6, 2: 10 / (7 * math.pi)})
    assert not checks.kernel_normalisation(wrong, 2).ok and not checks.kernel_first_moment_nd(wrong, 2).ok


def test_a_kernel_without_a_2d_constant_is_one_clear_error():
    k = REG.get("kernel", "wendland-c2-1d").obj
    with pytest.raises(ConfigError, match="wendland-c2-1d.*no 2D normalisation"):
        p2.setup(BOX, WALLS, 12, k, H_RATIO, name="wendland-c2-1d")


# -- the consistent operator in 2D -------------------------------------------------------------

@pytest.mark.parametrize("edges", [WALLS, PERIODIC], ids=["walls", "periodic"])
@pytest.mark.parametrize("layout, jitter", [("square", 0.0), ("hexagonal", 0.0), ("square", 0.3)])
def test_consistent_operator_in_2d(edges, layout, jitter):
    """Closure Σ_j c_ij = 0 and consistency Σ_j c_ij r_ij n n^T = ω_i I to 1e-12 at every real
    particle, antisymmetric faces (1e-15) kept positive; the raw SPH pairs are neither closed
    nor consistent on the jittered set (defects > 1e-2)."""
    ghosted, raw, _ = set_up(edges, layout, jitter)
    real = real_mask(ghosted)
    pairs = apply_operator(CONSISTENT, raw, ghosted, periodic=False)
    closure, consistency = operator_defects(ghosted.volume, pairs.geometry, pairs.c_left, pairs.c_right, real)
    assert closure <= 1e-12 and consistency <= 1e-12
    at_left, at_right = ghosted.volume[pairs.left] * pairs.c_left, ghosted.volume[pairs.right] * pairs.c_right
    assert np.all(np.abs(at_left - at_right) <= 1e-15 * np.abs(at_left))
    assert np.all(at_left >= 0.0) and np.count_nonzero(at_left) > 0.9 * at_left.size
    if jitter:
        assert min(operator_defects(ghosted.volume, raw.geometry, raw.c_left, raw.c_right, real)) > 1e-2


def test_the_operator_battery_measures_a_2d_set():
    entry = REG.get("operator", "consistent")
    items = {item.name: item for item in operator_battery_2d(entry, REG)}
    assert set(items) == {f"{what}[2D jittered 30 %]" for what in ("antisymmetry", "closure", "consistency",
                                                                  "positive faces")}
    for item in items.values():
        measure = item.measure()
        assert measure.ok, (item.name, measure.value)


# -- bad input ---------------------------------------------------------------------------------

@pytest.mark.parametrize("call, message", [
    (lambda: p2.square_lattice(Domain((0.0,), (1.0,)), 8), "2D domain"),
    (lambda: p2.square_lattice(((0.0, 0.0), (1.0, -1.0)), 8), "lower < upper on axis y"),
    (lambda: p2.square_lattice(3.0, 8), r"a box \(lower, upper\)"),
    (lambda: p2.square_lattice(BOX, 1), "integer >= 2"),
    (lambda: p2.lattice(BOX, 8, "triangular"), "allowed: square, hexagonal"),
    (lambda: p2.lattice(BOX, 8, "square", 0.6), r"\[0, 0.5\)"),
    (lambda: p2.lattice(BOX, 8, "hexagonal", 0.4), "out of the box"),
    (lambda: p2.with_ghosts(p2.square_lattice(BOX, 8), BOX, dict(WALLS, left="mirror"), 0.1), "allowed: inflow"),
    (lambda: p2.with_ghosts(p2.square_lattice(BOX, 8), BOX, {"left": "wall"}, 0.1), "missing: right, bottom, top"),
    (lambda: p2.with_ghosts(p2.square_lattice(BOX, 8), BOX, dict(WALLS, north="wall"), 0.1), "unknown: north"),
    (lambda: p2.with_ghosts(p2.square_lattice(BOX, 8), BOX, dict(WALLS, left="periodic"), 0.1), "opposite pairs"),
    (lambda: p2.with_ghosts(p2.square_lattice(BOX, 8), BOX, WALLS, 0.7), "as deep as the box is y-long"),
    (lambda: p2.polygon_set([(0, 0), (2, 2), (2, 0), (0, 1)], 8), "edges 0 and 2 cross"),
    (lambda: p2.polygon_set([(0, 0), (1, 1), (2, 2)], 8), "no area"),
])
def test_bad_input_is_one_clear_error(call, message):
    with pytest.raises(ConfigError, match=message):
        call()


# -- cost (slow) -------------------------------------------------------------------------------

@pytest.mark.slow
def test_the_set_up_of_a_million_particles_has_the_lattice_pairs():
    """Square lattice, 1000 x 1000 in the unit square, walls, cubic spline at h = 1.5 Δx:
    set + ghosts + tree + pairs at full size, 12 pairs per particle (24 lattice neighbours
    closer than 3 Δx) and a few more with the ghosts. Time and memory are printed, not
    asserted (measured by `swebench bench --setup-2d`: 1.8 s on the quiet machine)."""
    unit = Domain((0.0, 0.0), (1.0, 1.0))
    start = time.process_time()
    ghosted, pairs, h = p2.setup(unit, WALLS, 1000, KERNEL, H_RATIO, name="cubic-spline")
    seconds = time.process_time() - start
    memory = sum(a.nbytes for a in (ghosted.positions, ghosted.volume, pairs.left, pairs.right, pairs.c_left,
                                    pairs.c_right, pairs.geometry.distance, pairs.geometry.normal))
    print(f"\n2D set-up, 10^6 particles: {seconds:.2f} s CPU, {pairs.left.size} pairs, {memory / 2**20:.0f} MiB "
          f"of arrays, peak RSS {max_rss_mb():.0f} MiB")
    assert ghosted.real.stop == 10**6 and abs(pairs.left.size / 1e6 - 12.0) < 0.1
