"""Topography source discretisations (spec sections 4, 5 and 6).

Particle sources are functions of the pair moments the hybrid loop accumulates at particle i
(W'_ij = dW(x_i - x_j)/dx_i, Z_ij = H_ij (1 - X_ij)):

    a_i = sum_j w_j X_ij H_ij Z_ij W'_ij      b_i = sum_j w_j Z_ij W'_ij
    s_i = sum_j w_j W'_ij                     dz_i = sum_j w_j (Z_j - Z_i) W'_ij

with xbar_i the X-bar average, H_i = H-bar_i, x_i = X~_i and h_i the depth. Cell sources
are functions of the upwind interface values at i-1/2 (m) and i+1/2 (p); the scheme
multiplies them by dt/dx.
"""

import swebench

TALK = ("the talk 'A conservative well-balanced hybrid SPH scheme for the shallow-water model'; "
        "Berthon & Foucher (2012) J. Comput. Phys. 231(15) 4993-5015 for the (H, X) formulation")
BERTHON_FOUCHER = ("Berthon & Foucher (2012) 'Efficient well-balanced hydrostatic upwind schemes for "
                   "shallow-water equations', J. Comput. Phys. 231(15) 4993-5015")


def naive_sph(a_i, b_i, s_i, dz_i, xbar_i, H_i, x_i, h_i, g):
    """(g/2) sum_j 2 w_j (X_ij H_ij - 2 X-bar_i H-bar_i) H_ij (1 - X_ij) W'_ij: the talk's first attempt.

    Well-balanced with the X-bar average, but not conservative: momentum is not conserved
    even over a flat bottom shifted to Z > 0.
    """
    return g * (a_i - 2.0 * xbar_i * H_i * b_i)


def conservative_sph(a_i, b_i, s_i, dz_i, xbar_i, H_i, x_i, h_i, g):
    """The naive term plus g sum_j 2 w_j H-bar_i^2 X-bar_i (1 - X~_i) W'_ij (the talk's main result).

    Conservative whatever the averages (a telescoping pair sum plus a term that vanishes
    where Z is locally constant) and well-balanced with the X-bar average.
    """
    return g * (a_i - 2.0 * xbar_i * H_i * b_i) + 2.0 * g * H_i * H_i * xbar_i * (1.0 - x_i) * s_i


def pointwise_sph(a_i, b_i, s_i, dz_i, xbar_i, H_i, x_i, h_i, g):
    """-g h_i D_h(Z)_i with the weak SPH derivative, on the ordinary (h, hu) scheme: not well-balanced."""
    return -g * h_i * dz_i


def berthon_foucher(x_m, H_m, x_p, H_p, x_i, H_i, h_i, z_m, z_p, g):
    """(g/2) H_i [H_{i+1/2} (X_{i+1/2} - X_i) - H_{i-1/2} (X_{i-1/2} - X_i)]: hydrostatic upwind source."""
    return 0.5 * g * H_i * (H_p * (x_p - x_i) - H_m * (x_m - x_i))


def berthon_foucher_faces(x_m, H_m, x_p, H_p, x_i, H_i, h_i, z_m, z_p, g):
    """(g/2) H_{i-1/2} H_{i+1/2} (X_{i+1/2} - X_{i-1/2}): the published variant built on face values only.

    Differs from the cell-centred form only where both faces of a cell are upwinded from
    its neighbours.
    """
    return 0.5 * g * H_m * H_p * (x_p - x_m)


def pointwise_fv(x_m, H_m, x_p, H_p, x_i, H_i, h_i, z_m, z_p, g):
    """-g h_i (Z_{i+1} - Z_{i-1}) / 2 (times dt/dx): the centred textbook source on (h, hu), not well-balanced."""
    return -0.5 * g * h_i * (z_p - z_m)


@swebench.hookimpl
def swebench_register(registry):
    add = registry.add_source
    add("conservative-sph", conservative_sph, discretisation="particles", variables="HX", well_balanced=True,
        conservative=True, reference=TALK, summary="the talk's conservative well-balanced SPH source")
    add("naive-sph", naive_sph, discretisation="particles", variables="HX", well_balanced=True,
        conservative=False, reference=TALK, summary="the talk's naive SPH source (well-balanced, not conservative)")
    add("pointwise-sph", pointwise_sph, discretisation="particles", variables="hq", well_balanced=False,
        conservative=False, reference="Monaghan (1994) J. Comput. Phys. 110; Vila (1999) M3AS 9",
        summary="-g h dZ/dx with the SPH derivative of Z on (h, hu) (not well-balanced)")
    add("berthon-foucher", berthon_foucher, discretisation="cells", variables="HX", well_balanced=True,
        conservative=True, reference=BERTHON_FOUCHER, summary="hydrostatic upwind source, cell-centred H_i")
    add("berthon-foucher-faces", berthon_foucher_faces, discretisation="cells", variables="HX",
        well_balanced=True, conservative=True, reference=BERTHON_FOUCHER,
        summary="hydrostatic upwind source, product of face values H_{i-1/2} H_{i+1/2}")
    add("pointwise-fv", pointwise_fv, discretisation="cells", variables="hq", well_balanced=False,
        conservative=False, reference="LeVeque (2002) Finite Volume Methods for Hyperbolic Problems, sec. 17.2",
        summary="centred -g h dZ/dx on (h, hu) (not well-balanced)")
