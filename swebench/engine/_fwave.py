# Template of the fluctuation (f-wave) schemes' pointwise functions (docs/numerics.md section
# "Fluctuation (f-wave) schemes"); included by codegen only for the f-wave schemes, so every
# other combination keeps its generated source. Names bound by the generated header: njit, math.
#
# The pair residual of U = (h, q) between a left and a right state is
#     delta = f(U_r) - f(U_l) - (0, psi_q),   f(U) = (q, q^2/h + g h^2/2),
# with psi_q the momentum the topography puts between the two (psi_trapezoidal or
# psi_bernoulli). It is split into two f-waves Z_k = beta_k (1, s_k) (Bale, LeVeque, Mitran &
# Rossmanith 2002; Clawpack's rp1_shallow_bathymetry_fwave): A-delta is the sum of the waves
# with s_k < 0, A+delta of those with s_k > 0 (half each for s_k = 0).
# Dry sides (h <= dry_tol) have u = q = 0, as the engine's fluxes (spec section 7).


@njit(cache=True, inline="always")
def momentum_flux(h, q, g, dry_tol):
    """f_q(h, q) = q^2/h + g h^2/2, with q = 0 on a dry side."""
    if h <= dry_tol:
        return 0.5 * g * h * h
    return q * q / h + 0.5 * g * h * h


@njit(cache=True, inline="always")
def fwave_speeds(h_l, u_l, h_r, u_r, g):
    """Clawpack's f-wave speeds: Roe's, bounded by Einfeldt's (s1 = min(u_l - c_l, u_hat -
    c_hat), s2 = max(u_r + c_r, u_hat + c_hat), u_hat the Roe average, c_hat = sqrt(g h_bar))."""
    root_l = math.sqrt(h_l)
    root_r = math.sqrt(h_r)
    u_hat = (root_l * u_l + root_r * u_r) / (root_l + root_r)
    c_hat = math.sqrt(0.5 * g * (h_l + h_r))
    s1 = min(u_l - math.sqrt(g * h_l), u_hat - c_hat)
    s2 = max(u_r + math.sqrt(g * h_r), u_hat + c_hat)
    return s1, s2


@njit(cache=True, inline="always")
def fwave_strengths(h_l, q_l, h_r, q_r, psi_q, g, dry_tol):
    """(beta1, beta2, s1, s2): delta = beta1 (1, s1) + beta2 (1, s2). Both sides dry: no
    waves (all zero)."""
    wet_l = h_l > dry_tol
    wet_r = h_r > dry_tol
    if not wet_l and not wet_r:
        return 0.0, 0.0, 0.0, 0.0
    q_l = q_l if wet_l else 0.0
    q_r = q_r if wet_r else 0.0
    u_l = q_l / h_l if wet_l else 0.0
    u_r = q_r / h_r if wet_r else 0.0
    s1, s2 = fwave_speeds(h_l, u_l, h_r, u_r, g)
    d_h = q_r - q_l
    d_q = momentum_flux(h_r, q_r, g, dry_tol) - momentum_flux(h_l, q_l, g, dry_tol) - psi_q
    inv = 1.0 / (s2 - s1)  # s2 - s1 >= 2 c_hat > 0 when a side is wet
    beta1 = (s2 * d_h - d_q) * inv
    beta2 = (d_q - s1 * d_h) * inv
    return beta1, beta2, s1, s2


@njit(cache=True, inline="always")
def fwave_fluctuations(h_l, q_l, h_r, q_r, psi_q, g, dry_tol):
    """(A-delta_h, A-delta_q, A+delta_h, A+delta_q, max |s_k|) of delta = f(U_r) - f(U_l) -
    (0, psi_q): the left-going waves' sum, the right-going waves' sum, the largest speed."""
    beta1, beta2, s1, s2 = fwave_strengths(h_l, q_l, h_r, q_r, psi_q, g, dry_tol)
    lm_h = 0.0
    lm_q = 0.0
    rp_h = 0.0
    rp_q = 0.0
    # s1 <= s2, so wave 1 is the only one that can go left alone.
    if s1 < 0.0:
        lm_h += beta1
        lm_q += beta1 * s1
    elif s1 > 0.0:
        rp_h += beta1
        rp_q += beta1 * s1
    else:
        lm_h += 0.5 * beta1
        rp_h += 0.5 * beta1
    if s2 < 0.0:
        lm_h += beta2
        lm_q += beta2 * s2
    elif s2 > 0.0:
        rp_h += beta2
        rp_q += beta2 * s2
    else:
        lm_h += 0.5 * beta2
        rp_h += 0.5 * beta2
    return lm_h, lm_q, rp_h, rp_q, max(abs(s1), abs(s2))


@njit(cache=True, inline="always")
def psi_trapezoidal(h_l, h_r, z_l, z_r, g):
    """Clawpack's source term of the pair: -g (h_l + h_r)/2 (z_r - z_l), the trapezoidal rule
    for the integral of -g h dZ between the two; exact for the lake at rest."""
    return -0.5 * g * (h_l + h_r) * (z_r - z_l)


@njit(cache=True, inline="always")
def bernoulli_depth(h_l, q, z_l, z_r, g, dry_tol):
    """The depth h* at z_r on the left state's Bernoulli curve: the same discharge q and head
    E = q^2/(2 h^2) + g (h + z) as (h_l, q) at z_l, on the same branch (subcritical if
    q^2 <= g h_l^3, else supercritical).

    Fallbacks: a (nearly) still or dry left side (critical depth (q^2/g)^(1/3) <= dry_tol)
    gives the hydrostatic depth max(0, h_l + z_l - z_r), which keeps a lake at rest, emerged
    or not; a head below the critical one at z_r (a crest the flow cannot pass while steady)
    gives the critical depth, where the two branches meet.
    """
    if h_l <= dry_tol:
        return max(0.0, h_l + z_l - z_r)
    q2 = q * q
    h_crit = (q2 / g) ** (1.0 / 3.0)
    if h_crit <= dry_tol:
        return max(0.0, h_l + z_l - z_r)
    if z_r == z_l:
        return h_l
    # phi(h) = q^2/(2 h^2) + g h = K on the branch; phi is convex with its minimum at h_crit.
    k = 0.5 * q2 / (h_l * h_l) + g * (h_l + z_l - z_r)
    if k <= 1.5 * g * h_crit:
        return h_crit
    if q2 <= g * h_l * h_l * h_l:
        # Subcritical: phi increases on h > h_crit; Newton from K/g (above the root, since
        # phi(h) > g h) decreases monotonically to it.
        h = k / g
        for _ in range(200):
            step = (0.5 * q2 / (h * h) + g * h - k) / (g - q2 / (h * h * h))
            h_new = h - step
            if not h_new < h:
                break
            h = h_new
        return max(h, h_crit)
    # Supercritical: phi decreases on h < h_crit; Newton from |q|/sqrt(2K) (below the root,
    # since phi(h) > q^2/(2 h^2)) increases monotonically to it.
    h = abs(q) / math.sqrt(2.0 * k)
    for _ in range(200):
        step = (0.5 * q2 / (h * h) + g * h - k) / (g - q2 / (h * h * h))
        h_new = h - step
        if not h_new > h:
            break
        h = h_new
    return min(h, h_crit)


@njit(cache=True, inline="always")
def psi_bernoulli(h_l, q_l, z_l, z_r, g, dry_tol):
    """f_q(h*, q_l) - f_q(h_l, q_l), h* = bernoulli_depth: the residual then vanishes exactly
    on any pair of states on one Bernoulli curve with one discharge (a moving steady state)."""
    h_star = bernoulli_depth(h_l, q_l, z_l, z_r, g, dry_tol)
    return momentum_flux(h_star, q_l, g, dry_tol) - momentum_flux(h_l, q_l, g, dry_tol)


@njit(cache=True, inline="always")
def hydrostatic_fluctuations(h_l, q_l, h_r, q_r, z_l, z_r, g, dry_tol):
    """The dry-face fallback: the hydrostatic reconstruction (Audusse et al. 2004) with the
    HLL flux F* (Davis speeds) written as fluctuations, A-delta = F* - f(U_l) - S_l and
    A+delta = f(U_r) - F* - S_r with S_l = (0, g/2 (h_l*^2 - h_l^2)), S_r = (0, g/2 (h_r^2 -
    h_r*^2)): positive, and at rest at an emerged shore. Same return as fwave_fluctuations,
    the speed being HLL's max(|S_L|, |S_R|)."""
    u_l = q_l / h_l if h_l > dry_tol else 0.0
    u_r = q_r / h_r if h_r > dry_tol else 0.0
    z_star = max(z_l, z_r)
    hs_l = max(0.0, h_l + z_l - z_star)
    hs_r = max(0.0, h_r + z_r - z_star)
    wet_l = hs_l > dry_tol
    wet_r = hs_r > dry_tol
    qs_l = hs_l * u_l if wet_l else 0.0
    qs_r = hs_r * u_r if wet_r else 0.0
    c_l = math.sqrt(g * hs_l) if wet_l else 0.0
    c_r = math.sqrt(g * hs_r) if wet_r else 0.0
    us_l = u_l if wet_l else 0.0
    us_r = u_r if wet_r else 0.0
    fq_l = qs_l * us_l + 0.5 * g * hs_l * hs_l
    fq_r = qs_r * us_r + 0.5 * g * hs_r * hs_r
    s_l = min(us_l - c_l, us_r - c_r)
    s_r = max(us_l + c_l, us_r + c_r)
    if not wet_l and not wet_r:
        f_h = 0.0
        f_q = fq_l  # both reconstructed depths are dry: pressure g hs^2/2 ~ 0 on both sides
        speed = 0.0
    elif s_l >= 0.0:
        f_h = qs_l
        f_q = fq_l
        speed = max(abs(s_l), abs(s_r))
    elif s_r <= 0.0:
        f_h = qs_r
        f_q = fq_r
        speed = max(abs(s_l), abs(s_r))
    else:
        inv = 1.0 / (s_r - s_l)
        f_h = (s_r * qs_l - s_l * qs_r + s_l * s_r * (hs_r - hs_l)) * inv
        f_q = (s_r * fq_l - s_l * fq_r + s_l * s_r * (qs_r - qs_l)) * inv
        speed = max(abs(s_l), abs(s_r))
    q_l = q_l if h_l > dry_tol else 0.0
    q_r = q_r if h_r > dry_tol else 0.0
    # A-delta_q = F*_q - f_q(U_l) - g/2 (h_l*^2 - h_l^2) = F*_q - q_l u_l - g/2 h_l*^2.
    lm_h = f_h - q_l
    lm_q = f_q - q_l * u_l - 0.5 * g * hs_l * hs_l
    rp_h = q_r - f_h
    rp_q = q_r * u_r + 0.5 * g * hs_r * hs_r - f_q
    return lm_h, lm_q, rp_h, rp_q, speed
