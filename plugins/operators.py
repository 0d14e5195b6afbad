"""Built-in pair operators: the coefficients c_ij of the hybrid scheme's pair sums.

Writing the scheme with pair coefficients, w_i dU_i/dt = -sum_j 2 c_ij F_ij with
c_ij = w_i w_j grad_i W_ij . n_ij n_ij. A pair p = (L, R) has the face c_p = w_L c_left[p];
antisymmetry (c_RL = -c_LR, w_R c_right = w_L c_left) makes the scheme conservative.

- ``sph``: the talk's raw kernel gradients (conservative; neither closed nor consistent on
  irregular particles).
- ``renormalised``: each particle's coefficients divided by B_i = sum_j c_ij r_ij (linearly
  consistent, not conservative).
- ``consistent``: the least-norm correction of the SPH faces under closure and linear
  consistency at every real particle, faces kept positive (conservative, closed, consistent).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

import swebench
from swebench.core.errors import ConfigError
from swebench.core.geometry import coordinates, point_label
from swebench.engine.particles import renormalised_coefficients

#: Smallest corrected face, as a fraction of the SPH face: a face <= 0 would be anti-diffusive.
FACE_FLOOR = 0.05
#: Tikhonov shift of the normal equations, relative to their largest diagonal entry; iterative
#: refinement removes its bias, it only makes redundant constraints (a lattice) harmless.
SHIFT = 1e-14
#: Faces weigh at least as much as this fraction of the largest one in the least-norm objective.
WEIGHT_FLOOR = 1e-3
#: The second, smaller shift, for the systems whose refinement stalls under SHIFT.
RETRY_SHIFT = 1e-18
#: Refinement steps without a new best residual the RETRY_SHIFT solve waits.
PATIENCE = 20
#: Largest half-bandwidth of the normal matrix solved by banded Cholesky (cost n band^2);
#: 1D sets have 5-15 (h/dx = 1 ... 2, supports 2h and 3h), periodic ones ~n (sparse LU).
MAX_BAND = 40
#: Refinement stops at ROUND_OFF (the constraints' right-hand side is 1), when the residual
#: stops falling by 10 % per step, or after REFINEMENTS steps.
REFINEMENTS = 200
ROUND_OFF = 5e-14
#: Rounds of clipping faces below the floor and solving again (measured: 1 or 2).
MAX_CLIPS = 50
#: Constraint residual (the right-hand side is 1) the correction must reach. Nearly redundant
#: constraints (jittered sets) converge slowly under the shift: 1e-13 on most sets at N = 100,
#: 8e-10 at N = 2e5 with ±30 % jitter.
TOLERANCE = 1e-9


def sph_operator(positions, volume, geometry, c_left, c_right, constrained, face):
    """The raw SPH coefficients w_j grad_i W_ij . n_ij, unchanged (the talk's scheme)."""
    return c_left, c_right


def renormalised_operator(positions, volume, geometry, c_left, c_right, constrained, face):
    """Each constrained particle's coefficients divided by B_i = sum_j c_ij r_ij (linear functions exact)."""
    return renormalised_coefficients(positions, geometry, c_left, c_right, constrained)


def consistent_operator(positions, volume, geometry, c_left, c_right, constrained, face):
    """The SPH faces corrected to closure and linear consistency, least-norm and positive.

    Faces c_p = w_L c_left minimise sum ((c_p - c0_p) / s_p)^2, s_p = max(c0_p, WEIGHT_FLOOR
    max c0) (relative changes, but faces at the support's edge are free), subject to, at every
    constrained particle i, sum_j c_ij n_ij = 0 and sum_j c_ij r_ij n_ij n_ij^T = w_i I, and
    c_p >= FACE_FLOOR c0_p (faces that would fall below are fixed there and the rest solved
    again). Pairs with a ghost are corrected like the others: ghosts copy real particles, so
    those faces are part of the real particles' supports; the ghosts' own sums are not
    constrained (they are never used, and their supports are cut off)."""
    first = np.unique(face, return_index=True)[1]
    c0 = volume[geometry.left[first]] * c_left[first]
    # 1D: rows in particle order (a banded normal matrix); 2D: in nested-dissection order.
    order, tree = _dissection_order(positions, geometry, face, constrained) if geometry.dimension > 1 else (None, None)
    matrix, rhs = _constraints(volume, geometry, face, first.size, constrained, order)
    c = _positive_least_norm(matrix, rhs, c0, positions, geometry, first, tree)
    faces = c[face]
    return faces / volume[geometry.left], faces / volume[geometry.right]


def _constraints(volume, geometry, face, n_faces, constrained, order=None):
    """The linear constraints A c = b on the faces: closure (d rows) and consistency
    (d(d+1)/2 rows, divided by w_i) per constrained particle, a particle's rows together,
    the particles in index order or, given ``order`` (the constrained particles' ranks in
    ``_dissection_order``), in that order.

    A is assembled once, in CSC (a face per column, so the free faces are a cheap column
    slice), from one COO triple converted once: every pair writes its d + d(d+1)/2 entries at
    each constrained end (32-bit indices while they fit: half the memory traffic of the
    conversion). Rows ordered by particle make A A^T banded in 1D (non-periodic)."""
    d = geometry.dimension
    upper = [(k, m) for k in range(d) for m in range(k, d)]
    per = d + len(upper)
    n_rows = int(constrained.sum()) * per
    index = np.int32 if max(n_rows, n_faces) < 2 ** 31 else np.int64
    row_of = np.full(volume.size, -1, dtype=index)
    if order is None:
        row_of[constrained] = np.arange(0, n_rows, per, dtype=index)
    else:
        row_of[np.nonzero(constrained)[0][order]] = np.arange(0, n_rows, per, dtype=index)
    normal = geometry.normal
    rows, cols, vals = [], [], []
    for end, sign in ((geometry.left, 1.0), (geometry.right, -1.0)):
        use = np.nonzero(row_of[end] >= 0)[0]
        base = row_of[end[use]]
        entry = np.empty((use.size, per))
        entry[:, :d] = sign * normal[use]  # closure: the normal seen from this end (n_RL = -n_LR)
        r_over_w = geometry.distance[use] / volume[end[use]]
        for j, (k, m) in enumerate(upper):  # consistency: r n n^T is the same from both ends
            entry[:, d + j] = r_over_w * normal[use, k] * normal[use, m]
        rows.append((base[:, None] + np.arange(per, dtype=index)).ravel())
        cols.append(np.repeat(face[use].astype(index), per))
        vals.append(entry.ravel())
    matrix = sp.csc_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                           shape=(n_rows, n_faces))
    rhs = np.zeros(n_rows)
    for j, (k, m) in enumerate(upper):
        if k == m:
            rhs[d + j::per] = 1.0
    return matrix, rhs


def _positive_least_norm(matrix, rhs, c0, positions, geometry, first, tree=None):
    """min ||(c - c0) / s|| subject to A c = b and c >= FACE_FLOOR c0 (clip and solve again).

    s = max(c0, WEIGHT_FLOOR max c0): a face at the support's edge (c0 -> 0) would otherwise
    make the system as ill-conditioned as 1/c0^2. If the faces held at the floor leave the
    constraints unmet (at h = dx on a jittered set the only closed and consistent faces are
    the nearest neighbours': the others must vanish), they are dropped (c = 0) instead."""
    scale = np.maximum(c0, WEIGHT_FLOOR * c0.max())
    fixed = np.zeros(c0.size, dtype=bool)
    for _ in range(MAX_CLIPS):
        c, residual = _solve_with_fixed(matrix, rhs, c0, scale, fixed, tree)
        low = ~fixed & (c < FACE_FLOOR * c0)
        if not low.any():
            if residual > TOLERANCE:
                raise ConfigError(f"operator consistent: closure and consistency cannot be met with positive faces "
                                  f"(residual {residual:.2e}); the particle set has too few neighbours, "
                                  "increase h_ratio")
            return c
        # A solve short of TOLERANCE with faces below the floor is clipped all the same: the
        # clipped faces (support's edge: c0 ~ 1e-12 max c0, c ~ -1e8 c0) are what make the
        # constraints nearly redundant (quintic spline at h = dx, ±30 %).
        fixed |= low
    p = int(np.nonzero(low)[0][0])
    raise ConfigError(f"operator consistent: no correction keeps every face positive after {MAX_CLIPS} clips "
                      f"(face of {_where(positions, geometry, first[p])}); increase h_ratio")


def _solve_with_fixed(matrix, rhs, c0, scale, fixed, tree=None):
    """The least-norm faces with the fixed ones at the floor, else dropped (0), and the residual.

    Each attempt runs only if the previous ones missed TOLERANCE; the RETRY_SHIFT ones serve the
    nearly redundant constraints (Gaussian at h = dx, ±30 %: eigenvalues of M M^T down to 1e-18
    of the largest) whose refinement under SHIFT converges too slowly. A system that is exactly
    singular without the shift (redundant constraints) skips them. The two floors share the
    matrix, so each shift's factorisation is made once (2D: a minute at 10^5 particles)."""
    floors = (FACE_FLOOR, 0.0) if fixed.any() else (FACE_FLOOR,)
    best = (None, np.inf)
    solvers = {}
    for shift in (SHIFT, RETRY_SHIFT):
        for floor in floors:
            try:
                c, residual = _least_norm(matrix, rhs, c0, scale, fixed, floor, shift, tree, solvers)
            except RuntimeError:  # SuperLU: "Factor is exactly singular"
                continue
            if residual <= TOLERANCE:
                return c, residual
            if residual < best[1]:
                best = (c, residual)
    return best


def _least_norm(matrix, rhs, c0, scale, fixed, floor, shift, tree=None, solvers=None):
    """The least-norm solution in y = (c - c0) / scale of the free faces, the fixed ones at
    floor * c0, and the largest constraint residual.

    Normal equations (M M^T + shift) lambda = r with M = A diag(scale) on the free faces,
    refined until the residual is round-off or stalls: the shift keeps a rank-deficient system
    (a lattice with nearest neighbours is exactly consistent, with redundant equations)
    factorisable. M M^T has eigenvalues down to 1e-16 of the largest on jittered sets (near-redundancy: the
    discrete divergence theorem, sum_i (2 x_i closure_i + w_i consistency_i) involves only
    boundary faces), so the faces are the least-norm ones only to what refinement reaches.
    ``solvers`` keeps the factorisation of each shift for the next call on the same faces."""
    free_index, fixed_index = np.nonzero(~fixed)[0], np.nonzero(fixed)[0]
    scaled = _scale_columns(matrix, scale)
    free = scaled[:, free_index]
    y_fixed = (floor - 1.0) * c0[fixed_index] / scale[fixed_index]
    start = rhs - matrix @ c0 - scaled[:, fixed_index] @ y_fixed
    solvers = {} if solvers is None else solvers
    if shift not in solvers:
        solvers[shift] = _normal_solver(free @ free.T, shift, banded=shift == SHIFT, tree=tree)
    solve = solvers[shift]
    if tree is not None:
        y, size = _refine_by_gradients(free, start, solve, np.zeros(free_index.size))
        if size > ROUND_OFF:
            # Redundant constraints (the square lattice at h = dx, whose nearest faces are
            # exactly consistent) make N singular: conjugate gradients then diverge after their
            # first step (the round-off left in N's null space, magnified by 1/shift; residual
            # 1.3e-2 -> 1e-15 -> 14 on 16 x 16) and the correction is refused (y = 0). Again,
            # keeping each correction's best iterate, then stationary steps y += M^T solve(r),
            # which never move y along that null space.
            again, again_size = _refine_by_gradients(free, start, solve, np.zeros(free_index.size), best_iterate=True)
            if again_size > ROUND_OFF:
                again, again_size = _refine(free, start, solve, again)
            if again_size < size:
                y, size = again, again_size
    else:
        y, size = _refine(free, start, solve, np.zeros(free_index.size), patience=0 if shift == SHIFT else PATIENCE)
    c = c0.copy()
    c[fixed_index] = floor * c0[fixed_index]
    c[free_index] += scale[free_index] * y
    return c, size


def _scale_columns(matrix, scale):
    """A diag(scale) for a CSC matrix A, without a sparse product."""
    scaled = matrix.copy()
    scaled.data *= np.repeat(scale, np.diff(scaled.indptr))
    return scaled


def _refine(free, start, solve, y, patience=0):
    """Iterative refinement of M y = start from y: until the residual is round-off, stops
    falling by 10 % per step, or REFINEMENTS steps. Returns y and its largest residual.

    Round-off, not only TOLERANCE: the lake at rest needs closure to round-off (a closure
    defect e leaves a current of order e g H^2 dt per step). With ``patience`` > 0 (the nearly
    unshifted retry, whose residual falls by a factor 100 over 30 steps, but not monotonically)
    it goes on for that many steps without a new best and returns the best y."""
    best, best_y, waited = np.inf, y, 0
    for _ in range(REFINEMENTS):
        residual = start - free @ y
        size = float(np.abs(residual).max())
        if size <= ROUND_OFF:
            return y, size
        if size > 0.9 * best:
            if waited >= patience:
                return (y, size) if not patience else (best_y, best)
            waited += 1
        else:
            best, best_y, waited = size, y, 0
        y = y + free.T @ solve(residual)
    size = float(np.abs(start - free @ y).max())
    return (y, size) if not patience or size < best else (best_y, best)


#: Conjugate-gradient steps of one correction (2D), and corrections (each from the residual
#: recomputed from y). Measured, ±30 % jitter, cubic spline, h = 1.5 dx: the residual reaches
#: 5e-13 in 17 steps at 10^4 particles (where stationary refinement stalls at 1e-9).
CG_STEPS = 100
CORRECTIONS = 5


def _refine_by_gradients(free, start, solve, y, best_iterate=False):
    """M y = start from y by conjugate gradients on M M^T preconditioned by ``solve`` (the
    shifted factorisation), corrected from the residual recomputed from y until it is
    round-off (ROUND_OFF), stops falling by 10 %, or CORRECTIONS corrections. Returns y and
    its largest residual.

    Stationary refinement y <- y + M^T (N + delta)^-1 (r - M y) reduces the component of an
    eigenvalue lambda of N = M M^T only by delta / (lambda + delta) per step: in 2D many
    eigenvalues lie below delta (the near-redundancy of section 16 of docs/numerics.md grows
    with the set) and it stalls at 1e-9. The preconditioned matrix (N + delta)^-1 N has its
    eigenvalues lambda / (lambda + delta) in (0, 1], all near 1 but those few, and conjugate
    gradients remove one outlier per step or so. y is accumulated directly (y = M^T lambda),
    so the recomputed residual is the round-off of M y, not of M M^T lambda with a large lambda."""
    best, best_y = np.inf, y
    for _ in range(CORRECTIONS):
        residual = start - free @ y
        size = float(np.abs(residual).max())
        if size <= ROUND_OFF or size > 0.9 * best:
            return (y, size) if size <= best else (best_y, best)
        best, best_y = size, y
        y = y + _conjugate_gradients(free, residual, solve, best_iterate)
    size = float(np.abs(start - free @ y).max())
    return (y, size) if size <= best else (best_y, best)


def _conjugate_gradients(free, residual, solve, best_iterate=False):
    """dy = M^T lambda with M M^T lambda = residual, by preconditioned conjugate gradients:
    CG_STEPS steps at most, or until the recursive residual is a tenth of ROUND_OFF; with
    ``best_iterate`` the dy of the smallest recursive residual instead of the last."""
    dy = np.zeros(free.shape[1])
    best_size, best_dy = float(np.abs(residual).max()), dy
    z = solve(residual)
    direction, rz = z, float(residual @ z)
    for _ in range(CG_STEPS):
        step = free.T @ direction
        image = free @ step
        curvature = float(direction @ image)
        if not curvature > 0.0:  # converged to round-off: nothing left to descend
            break
        alpha = rz / curvature
        dy = dy + alpha * step
        residual = residual - alpha * image
        size = float(np.abs(residual).max())
        if size < best_size:
            best_size, best_dy = size, dy
        if size <= 0.1 * ROUND_OFF:
            break
        z = solve(residual)
        rz, previous = float(residual @ z), rz
        direction = z + (rz / previous) * direction
    return best_dy if best_iterate else dy


def _normal_solver(normal, shift, banded=True, tree=None):
    """solve(r) = (N + shift max diag(N) I)^-1 r for the symmetric normal matrix N.

    With rows ordered by particle, N is banded in 1D (a particle's rows meet only those of the
    particles within two supports): a banded Cholesky factorisation (LAPACK pbtrf) is then
    several times faster than a general sparse LU. Wide bands (periodic sets, whose faces
    across the ends couple the first and last particles) and factorisations that are not
    positive to round-off take the sparse LU (SuperLU, COLAMD ordering), and so does a nearly
    unshifted system (``banded=False``): with eigenvalues near 1e-18 of the largest, refinement
    with the sparse LU converged in 5 steps where the banded Cholesky took 28.

    ``tree``: the rows are in the nested-dissection order of that tree (2D,
    ``_dissection_order``), which no band suits. The shifted N is symmetric positive definite:
    from MULTIFRONTAL_ROWS rows on it is factorised by the multifrontal Cholesky on the tree;
    below, or if round-off makes a pivot non-positive (a nearly singular N), by SuperLU in the
    same order with diagonal pivots, or with COLAMD and partial pivoting if a pivot is exactly
    zero. A set whose factor does not fit in memory is one ConfigError."""
    n = normal.shape[0]
    shift = shift * max(float(normal.diagonal().max(initial=0.0)), 1e-300)
    if tree is not None:
        try:
            if n >= MULTIFRONTAL_ROWS:
                try:
                    return _MultifrontalCholesky(normal, tree, shift).solve
                except sla.LinAlgError:  # "not positive definite"
                    pass
            shifted = (normal + shift * sp.identity(n, format="csr")).tocsc()
            try:
                return spla.splu(shifted, permc_spec="NATURAL", diag_pivot_thresh=0.0,
                                 options=dict(SymmetricMode=True)).solve
            except RuntimeError:  # "Factor is exactly singular"
                return spla.splu(shifted, permc_spec="COLAMD").solve
        except (MemoryError, SystemError) as exc:  # SuperLU: "Can't expand MemType", then SystemError
            raise ConfigError(f"operator consistent: the sparse factorisation of the 2D constraints ({n} rows) ran "
                              f"out of memory ({type(exc).__name__}); use fewer particles, or operator = 'sph' "
                              "or 'renormalised'") from None
    # N is symmetric: its CSC arrays are its CSR arrays, whichever format the product returned.
    column = normal.indices
    if (2 * MAX_BAND + 1) * n >= 2 ** 31:
        column = column.astype(np.int64)
    row = np.repeat(np.arange(n, dtype=column.dtype), np.diff(normal.indptr))
    offset = column - row  # >= 0 in the upper triangle
    band = int(offset.max(initial=0))
    if banded and band <= MAX_BAND:
        # Every entry at full[band - offset, column]: the upper triangle fills rows 0 ... band,
        # LAPACK's upper band storage (storage[band + i - j, j] = N_ij), with no masking.
        full = np.zeros((2 * band + 1, n))
        full.ravel()[(band - offset) * n + column] = normal.data
        storage = full[:band + 1]
        storage[band] += shift
        try:
            factor = sla.cholesky_banded(storage, check_finite=False)
        except sla.LinAlgError:
            pass
        else:
            return lambda r: sla.cho_solve_banded((factor, False), r, check_finite=False)
    shifted = (normal + shift * sp.identity(n, format="csr")).tocsc()
    return spla.splu(shifted, permc_spec="COLAMD").solve


#: Rows (5 per 2D particle) from which the multifrontal Cholesky factorises the 2D normal
#: matrix, SuperLU below. Measured (one BLAS thread, ±30 %): 0.6 s against 0.85 s at 2500
#: particles, 3.5-4.8 s against 8-9 s at 10^4, and SuperLU ran out of memory at 10^5; below,
#: the many small LAPACK calls of the fronts cost more than SuperLU when BLAS threads wait
#: on a busy machine (2-10x slower there with 2 threads).
MULTIFRONTAL_ROWS = 25_000
#: Particles of a nested-dissection leaf (ordered as they come): 64 particles' 320 rows make
#: a front large enough for dense BLAS-3 and small enough to waste little on the leaf's zeros.
DISSECTION_LEAF = 64


def _dissection_order(positions, geometry, face, constrained):
    """The constrained particles (their ranks among them) in nested-dissection order, and the
    dissection tree: (order, tree), tree a list of (particles, children) in post-order, whose
    particles are consecutive in ``order`` in that sequence.

    Rows of two particles meet in the normal matrix M M^T when a face has both as constrained
    ends (a pair, or the two mirror pairs of one face at a wall), so its graph is the particle
    graph G = B B^T, B the particle-face incidence. Recursive coordinate bisection: split a
    part at the median of its longer side; the particles of the first half with a neighbour
    in the second are the separator, numbered after both halves (George 1973, "Nested
    dissection of a regular finite element mesh"). Eliminating the halves first confines
    their fill to themselves and the separator: O(n log n) fill and O(n^1.5) work on a 2D
    graph, against the band's O(n^2). Periodic sets have longer separators (the faces across
    the ends), never a wrong order: any order factorises the same matrix."""
    real = np.nonzero(constrained)[0]
    rank = np.full(constrained.size, -1, dtype=np.int64)
    rank[real] = np.arange(real.size)
    ends = [], []
    for end in (geometry.left, geometry.right):
        use = rank[end] >= 0
        ends[0].append(rank[end[use]])
        ends[1].append(face[use])
    particle, column = np.concatenate(ends[0]), np.concatenate(ends[1])
    incidence = sp.csr_matrix((np.ones(particle.size), (particle, column)),
                              shape=(real.size, int(face.max(initial=-1)) + 1))
    graph = (incidence @ incidence.T).tocsr()
    points = np.asarray(positions).reshape(constrained.size, -1)[real]
    order, tree = [], []
    _dissect(np.arange(real.size), points, graph, order, tree)
    return np.concatenate(order), tree


def _dissect(part, points, graph, order, tree) -> int:
    """Dissect ``part``: its particles appended to ``order`` (halves, then separator), its
    nodes to ``tree`` in post-order; returns the index of its node."""
    if part.size <= DISSECTION_LEAF:
        order.append(part)
        tree.append((part.size, ()))
        return len(tree) - 1
    axis = int(np.argmax(np.ptp(points[part], axis=0)))
    sorted_part = part[np.argsort(points[part, axis], kind="stable")]
    first, second = sorted_part[:part.size // 2], sorted_part[part.size // 2:]
    in_second = np.zeros(points.shape[0], dtype=bool)
    in_second[second] = True
    rows = graph[first]
    touches = np.zeros(first.size, dtype=bool)
    np.logical_or.at(touches, np.repeat(np.arange(first.size), np.diff(rows.indptr)), in_second[rows.indices])
    children = (_dissect(first[~touches], points, graph, order, tree), _dissect(second, points, graph, order, tree))
    order.append(first[touches])
    tree.append((int(touches.sum()), children))
    return len(tree) - 1


class _MultifrontalCholesky:
    """N + shift I = L L^T for a symmetric positive definite N whose rows are in the order of
    ``tree`` (``_dissection_order``: its nodes in post-order, each with its number of
    particles, the same number of rows per particle, and its children): a multifrontal
    Cholesky factorisation with dense fronts (LAPACK), and its solve (Duff & Reid 1983).

    Each node, after its children, assembles a dense front on its own rows and its border
    (the later rows that its own rows or its children's updates reach): N's entries in its own
    rows, plus its children's update matrices. Its own rows are eliminated (L11 L11^T = F11,
    L21 = F21 L11^-T) and the Schur complement F22 - L21 L21^T goes to its parent. The order
    must be an elimination order of N's graph: a node's rows meet only its descendants' and
    ancestors' (a separator parts the two halves). The work is dense BLAS-3 on the fronts (the
    largest is the first separator's, ~5 x 3 sqrt(N) rows) and only L is stored."""

    def __init__(self, normal, tree, shift=0.0):
        n = normal.shape[0]
        per = n // sum(size for size, _ in tree)
        # N is symmetric: its CSC arrays are its CSR arrays.
        normal = sp.csr_matrix((normal.data, normal.indices, normal.indptr), shape=normal.shape)
        local = np.full(n, -1, dtype=np.int64)
        self.nodes, updates, start = [], {}, 0
        for size, children in tree:
            lo, hi = start * per, (start + size) * per
            start += size
            cells = slice(normal.indptr[lo], normal.indptr[hi])
            columns, values = normal.indices[cells], normal.data[cells]
            rows = np.repeat(np.arange(hi - lo), np.diff(normal.indptr[lo:hi + 1]))
            keep = columns >= lo  # the entries of earlier columns came with the descendants' fronts
            rows, columns, values = rows[keep], columns[keep], values[keep]
            border = np.unique(np.concatenate([columns[columns >= hi]] + [updates[c][0] for c in children]))
            border = border[border >= hi]
            index = np.concatenate((np.arange(lo, hi), border))
            local[index] = np.arange(index.size)
            front = np.zeros((index.size, index.size))
            front[rows, local[columns]] = values
            front[local[columns], rows] = values
            for c in children:
                child_index, child_update = updates.pop(c)
                at = local[child_index]
                front[np.ix_(at, at)] += child_update
            m = hi - lo
            front[np.arange(m), np.arange(m)] += shift
            l11 = sla.cholesky(front[:m, :m], lower=True, check_finite=False)
            l21 = sla.solve_triangular(l11, front[m:, :m].T, lower=True, check_finite=False).T
            updates[len(self.nodes)] = (border, front[m:, m:] - l21 @ l21.T)
            self.nodes.append((lo, hi, border, l11, l21))
            local[index] = -1

    def solve(self, r):
        x = np.array(r, dtype=float)
        for lo, hi, border, l11, l21 in self.nodes:
            if hi > lo:
                x[lo:hi] = sla.solve_triangular(l11, x[lo:hi], lower=True, check_finite=False)
                x[border] -= l21 @ x[lo:hi]
        for lo, hi, border, l11, l21 in reversed(self.nodes):
            if hi > lo:
                x[lo:hi] = sla.solve_triangular(l11, x[lo:hi] - l21.T @ x[border], lower=True, trans="T",
                                                check_finite=False)
        return x


def _where(positions, geometry, p) -> str:
    coords = coordinates(positions)
    return (f"the pair of {point_label(coords, int(geometry.left[p]))} and "
            f"{point_label(coords, int(geometry.right[p]))}")


@swebench.hookimpl
def swebench_register(registry):
    registry.add_operator("sph", sph_operator, conservative=True, closed=False, consistent=False, positive=True,
                          reference="the talk; Vila (1999) M3AS 9(2) 161-209")
    registry.add_operator("renormalised", renormalised_operator, conservative=False, closed=False, consistent=True,
                          positive=True,
                          reference="Bonet & Lok (1999) Comput. Methods Appl. Mech. Engrg. 180; Vila (1999)")
    registry.add_operator("consistent", consistent_operator, conservative=True, closed=True, consistent=True,
                          positive=True,
                          reference=("Chiu, Wang, Hu & Jameson (2012) SIAM J. Sci. Comput. 34(6) A2896 (reciprocity "
                                     "and polynomial consistency by minimal correction); Lanson & Vila (2008) SIAM J. "
                                     "Numer. Anal. 46"))
