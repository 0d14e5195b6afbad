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
#: Refinement stops at ROUND_OFF (the constraints' right-hand side is 1), when the residual
#: stops falling by 10 % per step, or after REFINEMENTS steps.
REFINEMENTS = 200
ROUND_OFF = 5e-14
#: Rounds of clipping faces below the floor and solving again (measured: 1 or 2).
MAX_CLIPS = 50
#: Constraint residual (the right-hand side is 1) the correction must reach. Nearly redundant
#: constraints (jittered sets) converge slowly under the shift: 1e-13 on most sets, 1e-10 at worst.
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
    matrix, rhs = _constraints(volume, geometry, face, first.size, constrained)
    c = _positive_least_norm(matrix, rhs, c0, positions, geometry, first)
    faces = c[face]
    return faces / volume[geometry.left], faces / volume[geometry.right]


def _constraints(volume, geometry, face, n_faces, constrained):
    """The linear constraints A c = b on the faces: closure (d rows) and consistency
    (d(d+1)/2 rows, divided by w_i) per constrained particle, a particle's rows together."""
    d = geometry.dimension
    upper = [(k, m) for k in range(d) for m in range(k, d)]
    per = d + len(upper)
    row_of = np.full(volume.size, -1, dtype=np.int64)
    row_of[constrained] = np.arange(int(constrained.sum())) * per
    rows, cols, vals = [], [], []
    for end, sign in ((geometry.left, 1.0), (geometry.right, -1.0)):
        use = row_of[end] >= 0
        base, f, normal = row_of[end][use], face[use], geometry.normal[use]
        for k in range(d):  # closure: the normal seen from this end (n_RL = -n_LR)
            rows.append(base + k), cols.append(f), vals.append(sign * normal[:, k])
        r_over_w = geometry.distance[use] / volume[end][use]
        for j, (k, m) in enumerate(upper):  # consistency: r n n^T is the same from both ends
            rows.append(base + d + j), cols.append(f), vals.append(r_over_w * normal[:, k] * normal[:, m])
    n_rows = int(constrained.sum()) * per
    matrix = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                           shape=(n_rows, n_faces))
    rhs = np.zeros(n_rows)
    for j, (k, m) in enumerate(upper):
        if k == m:
            rhs[d + j::per] = 1.0
    return matrix, rhs


def _positive_least_norm(matrix, rhs, c0, positions, geometry, first):
    """min ||(c - c0) / s|| subject to A c = b and c >= FACE_FLOOR c0 (clip and solve again).

    s = max(c0, WEIGHT_FLOOR max c0): a face at the support's edge (c0 -> 0) would otherwise
    make the system as ill-conditioned as 1/c0^2. If the faces held at the floor leave the
    constraints unmet (at h = dx on a jittered set the only closed and consistent faces are
    the nearest neighbours': the others must vanish), they are dropped (c = 0) instead."""
    scale = np.maximum(c0, WEIGHT_FLOOR * c0.max())
    fixed = np.zeros(c0.size, dtype=bool)
    for _ in range(MAX_CLIPS):
        c, residual = _least_norm(matrix, rhs, c0, scale, fixed, FACE_FLOOR)
        if residual > TOLERANCE and fixed.any():
            c, residual = _least_norm(matrix, rhs, c0, scale, fixed, 0.0)
        if residual > TOLERANCE:
            raise ConfigError(f"operator consistent: closure and consistency cannot be met with positive faces "
                              f"(residual {residual:.2e}); the particle set has too few neighbours, increase h_ratio")
        low = ~fixed & (c < FACE_FLOOR * c0)
        if not low.any():
            return c
        fixed |= low
    p = int(np.nonzero(low)[0][0])
    raise ConfigError(f"operator consistent: no correction keeps every face positive after {MAX_CLIPS} clips "
                      f"(face of {_where(positions, geometry, first[p])}); increase h_ratio")


def _least_norm(matrix, rhs, c0, scale, fixed, floor):
    """The least-norm solution in y = (c - c0) / scale of the free faces, the fixed ones at
    floor * c0, and the largest constraint residual.

    Normal equations (M M^T + shift) lambda = r with M = A diag(scale) on the free faces,
    refined until the residual is round-off: the shift keeps a rank-deficient system (a lattice
    with nearest neighbours is exactly consistent, with redundant equations) factorisable."""
    y = np.where(fixed, (floor - 1.0) * c0 / scale, 0.0)
    base = matrix @ c0
    scaled = matrix @ sp.diags(scale)
    free = scaled[:, np.nonzero(~fixed)[0]]
    normal = (free @ free.T).tocsc()
    shift = SHIFT * max(float(normal.diagonal().max()), 1e-300)
    solve = spla.splu((normal + shift * sp.identity(normal.shape[0], format="csc")).tocsc(),
                      permc_spec="COLAMD").solve
    # Refine to round-off: the lake at rest needs closure to round-off (a closure defect e
    # leaves a current of order e g H^2 dt per step), not only to TOLERANCE.
    best = np.inf
    for _ in range(REFINEMENTS):
        residual = rhs - base - scaled @ y
        size = float(np.abs(residual).max())
        if size <= ROUND_OFF or size > 0.9 * best:
            break
        best = size
        y[~fixed] += free.T @ solve(residual)
    residual = rhs - base - scaled @ y
    return np.where(fixed, floor * c0, c0 + scale * y), float(np.abs(residual).max())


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
