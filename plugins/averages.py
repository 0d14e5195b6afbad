"""Averages of the well-balanced hybrid scheme (spec section 4).

Pair averages give (X_ij, H_ij) at a pair's interface from the left and right particles and
the pair's mass flux; X-bar averages give the point value X-bar_i of the source term from
the moments N_i = sum_j w_j X_ij^2 W'_ij and D_i = sum_j w_j (X_ij - X~_i) W'_ij.
"""

import swebench

TALK = ("Vila (1999) Math. Models Methods Appl. Sci. 9(2) 161-209; the talk 'A conservative "
        "well-balanced hybrid SPH scheme for the shallow-water model'")

# |D_i| below this fraction of sum_j w_j |W'_ij| counts as zero: D_i vanishes exactly where X is
# locally constant, and there X-bar's coefficient in the source vanishes too.
GUARD = 1e-12


# The tie band of the upwind average: a mass flux with |f_h| <= TIE * sqrt(G_TIE) * max(H_L, H_R)^(3/2)
# has no sign the data determine (docs/numerics.md, section 4). sqrt(g H) H is the pair's
# natural flux scale (the W-flux's round-off at rest is a few epsilon of it: 4 epsilon already
# keeps the jittered island at rest, 1 epsilon does not); 1e-12 leaves a margin of ~2000 above
# it and is a Froude number no flow has. The plugin's arguments carry no g, so the band is
# stated with Earth's gravity, the value of every built-in scene; another g moves the band by
# sqrt(g / 9.81), which its margin absorbs. Compared squared: no square root per pair.
TIE = 1e-12
G_TIE = 9.81
TIE_SQUARED_G = TIE * TIE * G_TIE


def upwind_pair(f_h, x_l, H_l, x_r, H_r):
    """(X, H) of the particle the mass flux leaves: left if f_h > 0, right if f_h < 0, and the
    drier one (the smaller X) when f_h is a tie, |f_h| <= 1e-12 sqrt(9.81) max(H_L, H_R)^(3/2).

    Berthon & Foucher (2012) J. Comput. Phys. 231(15) 4993-5015, the hydrostatic upwind
    choice; used by the talk for the hybrid scheme. Symmetric in (i, j) because the pair
    is ordered by position: swapping the sides and the sign of f_h gives the same (X, H).

    Tie rule: at rest f_h is round-off, so its sign picks either side at random; where it picks
    the wetter neighbour of a near-dry particle, that particle's momentum is coupled X_ij / X_i
    > 1 times more strongly than the time step allows for, and round-off grows until the lake
    leaves rest (docs/numerics.md, section 19: the jittered island). The drier side has
    X_ij = min(X_L, X_R) <= X at both ends, and never more than the upwind X, so positivity is
    kept; equal X are split by the smaller H, so the rule stays symmetric.

    Wet-dry rule: when the chosen side is dry (X = 0) the pair carries no flux at all
    (every flux is multiplied by X_ij = 0) and H_ij enters only the source term; it is then
    taken from the other side. This keeps an emerged lake at rest exactly (the wet
    neighbour of a dry crest sees H_ij = its own H), and changes nothing where both are wet.
    """
    H_max = max(H_l, H_r)
    if f_h * f_h <= TIE_SQUARED_G * H_max * H_max * H_max:
        left = x_l < x_r or (x_l == x_r and H_l <= H_r)
    else:
        left = f_h > 0.0
    if left:
        return x_l, (H_l if x_l > 0.0 else H_r)
    return x_r, (H_r if x_r > 0.0 else H_l)


def centred_pair(f_h, x_l, H_l, x_r, H_r):
    """Arithmetic means of X and H; ignores the flux direction (not positivity-preserving)."""
    return 0.5 * (x_l + x_r), 0.5 * (H_l + H_r)


def well_balancing_xbar(n_i, d_i, s_i, scale_i, x_tilde_i):
    """X-bar_i = N_i / (2 D_i), the average that makes the source balance the flux at rest.

    Derived from the lake-at-rest condition with D_i = sum_j w_j (X_ij - X~_i) W'_ij (the
    slide prints the X~ term with the opposite sign; spec section 4). Where |D_i| is zero to
    round-off (X locally constant) the coefficient of X-bar vanishes and X-bar_i = X~_i.
    """
    if abs(d_i) <= GUARD * scale_i:
        return x_tilde_i
    return 0.5 * n_i / d_i


def pointwise_xbar(n_i, d_i, s_i, scale_i, x_tilde_i):
    """X-bar_i = X~_i = X_i: the natural point value, which does not keep the lake at rest."""
    return x_tilde_i


@swebench.hookimpl
def swebench_register(registry):
    registry.add_average("upwind", upwind_pair, role="pair", reference=TALK, upwind=True,
                         summary="upwind (X, H) from the particle the mass flux leaves (the talk's choice); "
                                 "the drier one where the flux is round-off")
    registry.add_average("centred", centred_pair, role="pair", reference=TALK, upwind=False,
                         summary="centred (X, H): arithmetic means of both particles")
    registry.add_average("well-balancing", well_balancing_xbar, role="xbar", reference=TALK, well_balanced=True,
                         summary="X-bar = N/(2D) with the derived sign of D and a guard where D vanishes")
    registry.add_average("pointwise", pointwise_xbar, role="xbar", reference=TALK, well_balanced=False,
                         summary="X-bar = X_i (not well-balanced; for comparison)")
