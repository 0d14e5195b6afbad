"""The consistent operator's solver in two dimensions (plugins/operators.py; docs/numerics.md
section 16, "The solver in two dimensions"): the constraint rows in nested-dissection order,
the shifted normal matrix factorised by a multifrontal Cholesky on the dissection tree, the
residual brought to round-off by conjugate gradients preconditioned by it.

The default tests use sets of 24-32 particles along a side of the unit square (about a
second each, nothing compiled); the 10^4-particle builds are ``slow``."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from swebench.core.errors import ConfigError
from swebench.core.geometry import Domain
from swebench.core.registry import load_registry
from swebench.engine import particles2d as p2
from swebench.engine.particles import apply_operator, faces, operator_defects
from swebench.plugins import operators

REG = load_registry()
KERNEL = REG.get("kernel", "cubic-spline").obj
CONSISTENT = REG.get("operator", "consistent").obj
UNIT = Domain((0.0, 0.0), (1.0, 1.0))
WALLS = dict(left="wall", right="wall", bottom="wall", top="wall")
MIXED = dict(left="wall", right="outflow", bottom="periodic", top="periodic")


def set_up(n, layout="square", jitter=0.0, edges=WALLS, h_ratio=1.5):
    ghosted, raw, _ = p2.setup(UNIT, edges, n, KERNEL, h_ratio, layout, jitter, 1, "cubic-spline")
    real = np.zeros(ghosted.positions.shape[0], dtype=bool)
    real[ghosted.real] = True
    return ghosted, raw, real


def measured(ghosted, raw, real):
    """(closure, consistency, antisymmetry, the smallest face / SPH face, the fraction of faces
    dropped) of the consistent faces."""
    pairs = apply_operator(CONSISTENT, raw, ghosted, periodic=False)
    closure, consistency = operator_defects(ghosted.volume, pairs.geometry, pairs.c_left, pairs.c_right, real)
    at_left = ghosted.volume[pairs.left] * pairs.c_left
    at_right = ghosted.volume[pairs.right] * pairs.c_right
    antisymmetry = float((np.abs(at_left - at_right) / np.maximum(np.abs(at_left), 1e-300)).max())
    sph = ghosted.volume[raw.left] * raw.c_left
    assert at_left.min() >= 0.0  # a face is kept (positive) or dropped (0), never negative
    kept = at_left > 0
    return closure, consistency, antisymmetry, float((at_left[kept] / sph[kept]).min()), float(np.mean(~kept))


@pytest.mark.parametrize("n, layout, jitter, edges", [
    (20, "square", 0.3, WALLS),
    pytest.param(24, "hexagonal", 0.2, MIXED, marks=pytest.mark.slow),  # default-suite budget
], ids=["square-30%-walls", "hexagonal-20%-mixed"])
def test_2d_faces_are_closed_and_consistent_to_round_off(n, layout, jitter, edges):
    """Closure and consistency to round-off (2e-15 relative; measured 2e-16 on the square set,
    where stationary refinement leaves 2.4e-14), one face per pair (1e-15), every face kept at the
    floor (>= 5 % of its SPH face; the SPH faces of a face's two mirror pairs agree to 1e-11,
    hence the 1e-9) or dropped (0, never negative): on the hexagonal set 11 of 12231 pair
    faces are dropped, because the first solve's faces below the floor, which round-off in
    the nearly null directions decides, cannot all be held there (section 16); at most 1 %."""
    closure, consistency, antisymmetry, smallest, dropped = measured(*set_up(n, layout, jitter, edges))
    assert closure <= 2e-15 and consistency <= 5e-15
    assert antisymmetry <= 1e-15
    assert smallest >= operators.FACE_FLOOR * (1 - 1e-9) and dropped <= 1e-2


@pytest.mark.parametrize("n", [16, 24])
def test_the_square_lattice_at_h_dx_has_faces_closed_and_consistent_to_round_off(n):
    """h = dx on the square lattice: the 8 neighbours' constraints are redundant (the lattice's
    nearest faces are exactly consistent), the normal matrix singular. Conjugate gradients then
    diverged after one step (residual 1.3e-2 -> 1e-15 -> 14) and the operator refused the set
    (thacker-2d and circular-dam-break-2d at h = dx, the README's convergence rows): the retry
    with each correction's best iterate, then stationary steps, which never move along the null
    space, gives round-off (measured closure 6.1e-17 / 1.4e-15, consistency 2.2e-16 / 4.4e-16)."""
    ghosted, raw, real = set_up(n, h_ratio=1.0)
    pairs = apply_operator(CONSISTENT, raw, ghosted, periodic=False)
    closure, consistency = operator_defects(ghosted.volume, pairs.geometry, pairs.c_left, pairs.c_right, real)
    assert closure <= 1e-13 and consistency <= 1e-13, (closure, consistency)


def test_the_multifrontal_factor_gives_faces_closed_and_consistent_to_round_off(monkeypatch):
    """The multifrontal Cholesky (used from 5000 particles on) on a small set: the same
    round-off defects, faces at the floor or above."""
    monkeypatch.setattr(operators, "MULTIFRONTAL_ROWS", 0)
    closure, consistency, antisymmetry, smallest, dropped = measured(*set_up(12, "square", 0.3))
    assert closure <= 2e-15 and consistency <= 5e-15 and antisymmetry <= 1e-15
    assert smallest >= operators.FACE_FLOOR * (1 - 1e-9) and dropped == 0.0


def test_the_dissection_order_is_a_permutation_that_reduces_the_fill():
    """The constrained particles, each once; factorising the normal matrix in that order fills
    in less than in the particles' index order (diagonal pivots) and than the pivoting LU
    with COLAMD did (measured, 1024 particles: 3.3e6 against 4.1e6 and 5.1e6 entries; 1.15e7
    against 1.58e7 and 2.21e7 at 2500, factorised in 0.85 s against 2.2 s and 4.5 s)."""
    ghosted, raw, real = set_up(32, "square", 0.3)
    geometry = raw.geometry
    face = faces(ghosted, raw, periodic=False)
    order, _ = operators._dissection_order(ghosted.positions, geometry, face, real)
    assert np.array_equal(np.sort(order), np.arange(real.sum()))
    fill = {}
    for name, rows, pivots in (("index", None, False), ("colamd", None, True), ("dissection", order, False)):
        matrix, _ = operators._constraints(ghosted.volume, geometry, face, int(face.max()) + 1, real, rows)
        normal = (matrix @ matrix.T).tocsc()
        shifted = (normal + 1e-14 * normal.diagonal().max() * sp.identity(normal.shape[0])).tocsc()
        if pivots:
            factor = spla.splu(shifted, permc_spec="COLAMD")
        else:
            factor = spla.splu(shifted, permc_spec="NATURAL", diag_pivot_thresh=0.0, options=dict(SymmetricMode=True))
        fill[name] = factor.L.nnz + factor.U.nnz
    assert fill["dissection"] <= 0.9 * fill["index"] and fill["dissection"] <= 0.7 * fill["colamd"]


def arrowhead(rng, blocks, separator):
    """A random SPD matrix whose diagonal blocks are coupled only through the last rows."""
    n = sum(blocks) + separator
    pattern = np.zeros((n, n), dtype=bool)
    start = 0
    for size in blocks:
        pattern[start:start + size, start:start + size] = True
        pattern[start:start + size, n - separator:] = True
        start += size
    pattern[n - separator:, n - separator:] = True
    pattern |= pattern.T
    a = np.where(pattern, rng.standard_normal((n, n)), 0.0)
    return np.where(pattern, (a + a.T) / 2, 0.0) + n * np.eye(n)  # diagonally dominant: SPD


@pytest.mark.parametrize("blocks, separator, per", [((6, 4), 2, 1), ((6, 4), 0, 1), ((4, 6), 2, 2)],
                         ids=["separated", "disconnected", "two-rows-per-particle"])
def test_the_multifrontal_cholesky_solves_as_a_dense_solve(blocks, separator, per):
    """Two leaves and their separator (empty: two disconnected blocks): solve(r) is N^-1 r to
    1e-13, shift included."""
    rng = np.random.default_rng(1)
    normal = arrowhead(rng, [b * per for b in blocks], separator * per)
    tree = [(blocks[0], ()), (blocks[1], ()), (separator, (0, 1))]
    factor = operators._MultifrontalCholesky(sp.csc_matrix(normal), tree, shift=0.5)
    r = rng.standard_normal(normal.shape[0])
    exact = np.linalg.solve(normal + 0.5 * np.eye(normal.shape[0]), r)
    assert np.abs(factor.solve(r) - exact).max() <= 1e-13 * np.abs(exact).max()


def test_conjugate_gradients_solve_a_system_stationary_refinement_cannot():
    """On a nearly singular system (eigenvalues 1, 1e-15 and 1e-16 against the shift 1e-14)
    stationary refinement gains a factor ~1.1 per step on the small ones; conjugate gradients
    preconditioned by the same shifted solve reach round-off in a few steps."""
    rng = np.random.default_rng(0)
    basis, _ = np.linalg.qr(rng.standard_normal((6, 6)))
    singular = np.array([1.0, 0.5, 0.2, 1e-7, np.sqrt(1e-15), np.sqrt(1e-16)])  # of M (6 x 9)
    m = sp.csc_matrix(basis @ np.hstack([np.diag(singular), np.zeros((6, 3))]))
    start = m @ rng.standard_normal(9)
    solve = operators._normal_solver((m @ m.T).tocsc(), operators.SHIFT, banded=False)
    y, size = operators._refine_by_gradients(m, start, solve, np.zeros(9))
    assert size <= operators.ROUND_OFF and np.abs(start - m @ y).max() == size
    _, stalled = operators._refine(m, start, solve, np.zeros(9))
    assert stalled > 1e3 * operators.ROUND_OFF


def test_each_matrix_is_factorised_once(monkeypatch):
    """The solves with the fixed faces at the floor and dropped share one factorisation per
    shift (2D: a minute each at 10^5 particles). With no residual accepted every attempt runs:
    as many factorisations as distinct (fixed faces, shift), and one clear error."""
    ghosted, raw, _ = set_up(10, "square", 0.3)  # 3 faces fall below the floor
    made, systems = [], set()
    least_norm, normal_solver = operators._least_norm, operators._normal_solver

    def recording_least_norm(matrix, rhs, c0, scale, fixed, floor, shift, *rest):
        systems.add((fixed.tobytes(), shift))
        return least_norm(matrix, rhs, c0, scale, fixed, floor, shift, *rest)

    def counting_normal_solver(*args, **kwargs):
        made.append(1)
        return normal_solver(*args, **kwargs)

    monkeypatch.setattr(operators, "_least_norm", recording_least_norm)
    monkeypatch.setattr(operators, "_normal_solver", counting_normal_solver)
    monkeypatch.setattr(operators, "TOLERANCE", -1.0)
    monkeypatch.setattr(operators, "MAX_CLIPS", 2)  # two rounds: without and with fixed faces
    with pytest.raises(ConfigError, match="operator consistent: "):
        apply_operator(CONSISTENT, raw, ghosted, periodic=False)
    assert len(systems) >= 4 and len(made) == len(systems)


def test_a_factorisation_out_of_memory_is_one_clear_error(monkeypatch):
    def out_of_memory(*args, **kwargs):
        raise MemoryError("Unable to allocate 7.5 GiB for an array")  # a front that does not fit

    ghosted, raw, _ = set_up(8)
    monkeypatch.setattr(operators, "MULTIFRONTAL_ROWS", 0)
    monkeypatch.setattr(operators, "_MultifrontalCholesky", out_of_memory)
    with pytest.raises(ConfigError, match=r"operator consistent: the sparse factorisation of the 2D constraints "
                                          r"\(\d+ rows\) ran out of memory .*use fewer particles"):
        apply_operator(CONSISTENT, raw, ghosted, periodic=False)


# -- at scale (slow) ---------------------------------------------------------------------------

BUILD = """
import sys, time
sys.path.insert(0, {tests!r})
from test_operators2d import measured, set_up
ghosted, raw, real = set_up(100, {layout!r}, {jitter!r})
start = time.process_time()
values = measured(ghosted, raw, real)
print(time.process_time() - start, *values)
"""


@pytest.mark.slow
@pytest.mark.parametrize("layout, jitter", [("square", 0.0), ("square", 0.3)], ids=["lattice", "jittered-30%"])
def test_ten_thousand_2d_particles_build_closed_and_consistent(layout, jitter):
    """10^4 particles (100 x 100, walls, cubic spline, h = 1.5 dx): closure and consistency to
    1e-14 (measured 3e-16 and 2e-15), faces positive. The build's process CPU is printed, not
    asserted (measured on the shared machine: 4.0 s and 11.7 s; 191 s for the jittered set with
    the COLAMD-ordered LU and stationary refinement, which stalled at a closure defect of
    4e-9). In a process with one BLAS thread: the CPU time of a second thread that waits on
    a busy machine is counted too (27 s instead of 4 s for the lattice)."""
    script = BUILD.format(tests=str(Path(__file__).parent), layout=layout, jitter=jitter)
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
    out = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True, check=True).stdout
    seconds, closure, consistency, antisymmetry, smallest, dropped = map(float, out.split())
    print(f"\nconsistent operator, 10^4 2D particles ({layout}, jitter {jitter}): {seconds:.1f} s CPU, "
          f"closure {closure:.1e}, consistency {consistency:.1e}")
    assert closure <= 1e-14 and consistency <= 1e-14 and antisymmetry <= 1e-15 and dropped <= 1e-2
