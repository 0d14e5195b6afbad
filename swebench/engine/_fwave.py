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
    lm_h, lm_q = left_going(beta1, beta2, s1, s2)
    rp_h, rp_q = right_going(beta1, beta2, s1, s2)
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


# ---- The cell loop's passes (finite volumes, _fv_loop.py under FWAVE) ----
# Compile-time flags: PSI_BERNOULLI (Bernoulli psi, else trapezoidal), DRY (the scene has dry
# areas: faces with a dry side, or a negative depth between the waves, take
# hydrostatic_fluctuations), RECONSTRUCT (LeVeque's second-order correction with the limiter
# bound as limited_slope).
# The loop's arrays: H = h and Wq = hu (primitives on (h, hu)); XF marks the fallback faces;
# the correction keeps the waves in X, C, h_n, q_n (free in a one-stage f-wave step).
# The loop's update is written as fluxes, h_i -= lam (FH[i] - FH[i-1]) and q_i -= lam (FQ[i] -
# FQ[i-1]) - lam HF[i-1], with at face f the fluxes seen from its left cell,
#     FH[f] = f_h(U_l) + A-delta_h,   FQ[f] = f_q(U_l) + A-delta_q   (+ the correction),
# and HF[f] = F+_q - F-_q = f_q(U_r) - A+delta_q - f_q(U_l) - A-delta_q, which is psi for
# the f-waves: this is U_i -= lam (A+delta_{i-1/2} + A-delta_{i+1/2}) with FH the numerical
# mass flux, exactly conservative (docs/numerics.md).


@njit(cache=True, inline="always")
def middle_depths_positive(h_l, h_r, beta1, beta2, s1, s2):
    """Whether the depths between the waves are >= 0: walking from h_l across the left-going
    waves (a wave Z_k = beta_k (1, s_k) is the state jump beta_k / s_k in h), and back from
    h_r across the right-going ones. With them the cell update is a convex combination of
    h_i and those depths under lam (|s1| + |s2|) <= 1, so the f-wave face keeps h >= 0."""
    if s1 < 0.0 and s2 > 0.0:
        return h_l + beta1 / s1 >= 0.0 and h_r - beta2 / s2 >= 0.0
    if s1 > 0.0:
        h_mid = h_r - beta2 / s2
        return h_mid >= 0.0 and h_mid - beta1 / s1 >= 0.0
    if s2 < 0.0:
        h_mid = h_l + beta1 / s1
        return h_mid >= 0.0 and h_mid + beta2 / s2 >= 0.0
    return False  # a wave of speed 0: only at a dry side


@njit(cache=True, inline="always")
def dry_face(h_l, h_r, beta1, beta2, s1, s2, dry_tol):
    """Whether a face takes the positive hydrostatic fallback instead of the f-waves: in a
    scene with dry areas (DRY), where a side is dry or a depth between the waves would be
    negative."""
    if not DRY:
        return False
    if h_l <= dry_tol or h_r <= dry_tol:
        return True
    return not middle_depths_positive(h_l, h_r, beta1, beta2, s1, s2)


@njit(cache=True, inline="always")
def bernoulli_reaches(h_l, q, z_l, z_r, g, dry_tol):
    """Whether the left state's Bernoulli curve has a depth at z_r: its head is at least the
    critical head there (always true for a still or dry left side, whose fallback is the
    hydrostatic depth)."""
    q2 = q * q
    h_crit = (q2 / g) ** (1.0 / 3.0)
    if h_l <= dry_tol or h_crit <= dry_tol or z_r == z_l:
        return True
    return 0.5 * q2 / (h_l * h_l) + g * (h_l + z_l - z_r) > 1.5 * g * h_crit


@njit(cache=True, inline="always")
def psi_bernoulli_or_trapezoidal(h_l, q_l, h_r, z_l, z_r, g, dry_tol):
    """psi_bernoulli where the left state's Bernoulli curve reaches z_r, else the
    trapezoidal psi: the critical-depth fallback puts O(1) momentum, not O(dz), into a face
    whose flow cannot pass the step steadily (a moving shore), while the trapezoidal rule
    stays consistent there."""
    if bernoulli_reaches(h_l, q_l, z_l, z_r, g, dry_tol):
        return psi_bernoulli(h_l, q_l, z_l, z_r, g, dry_tol)
    return psi_trapezoidal(h_l, h_r, z_l, z_r, g)


@njit(cache=True, inline="always")
def face_psi(h_l, q_l, h_r, z_l, z_r, g, dry_tol):
    """The pair's topography momentum psi_q of the compiled-in kind."""
    if PSI_BERNOULLI:
        return psi_bernoulli_or_trapezoidal(h_l, q_l, h_r, z_l, z_r, g, dry_tol)
    return psi_trapezoidal(h_l, h_r, z_l, z_r, g)


@njit(cache=True)
def fwave_faces(h, q, z, g, dry_tol, FH, FQ, HF, FALLBACK):
    """First-order f-wave fluxes (FH, FQ) and psi (HF) at every face of the state (h, q) with
    its ghosts set, and FALLBACK[f] = 1 where the face took the hydrostatic fallback (else 0);
    returns the largest wave speed (the time step's)."""
    amax = 0.0
    for f in range(FH.size):
        h_l = h[f]
        h_r = h[f + 1]
        q_l = q[f] if h_l > dry_tol else 0.0
        q_r = q[f + 1] if h_r > dry_tol else 0.0
        fq_l = momentum_flux(h_l, q_l, g, dry_tol)
        psi = face_psi(h_l, q_l, h_r, z[f], z[f + 1], g, dry_tol)
        beta1, beta2, s1, s2 = fwave_strengths(h_l, q_l, h_r, q_r, psi, g, dry_tol)
        if dry_face(h_l, h_r, beta1, beta2, s1, s2, dry_tol):
            lm_h, lm_q, rp_h, rp_q, speed = hydrostatic_fluctuations(h_l, q_l, h_r, q_r, z[f], z[f + 1], g, dry_tol)
            psi = (momentum_flux(h_r, q_r, g, dry_tol) - rp_q) - (fq_l + lm_q)
            FALLBACK[f] = 1.0
        else:
            FALLBACK[f] = 0.0
            lm_h, lm_q = left_going(beta1, beta2, s1, s2)
            speed = max(abs(s1), abs(s2))
        FH[f] = q_l + lm_h
        FQ[f] = fq_l + lm_q
        HF[f] = psi
        amax = max(amax, speed)
    return amax


@njit(cache=True, inline="always")
def face_waves(f, h, q, HF, FALLBACK, g, dry_tol, periodic):
    """(beta1, beta2, s1, s2) of face f from its psi (HF[f], from fwave_faces), the same as
    fwave_faces computed; no waves at a fallback face. Beyond the faces (f = -1 or n + 1, the
    upwind faces of the boundary faces): the periodic image (faces 0 and n are the same face),
    else no wave, as Clawpack's zero-order extrapolation of two ghost cells gives (the boundary
    face's wave from outside is then not corrected)."""
    if periodic and f < 0:
        f += HF.size - 1
    elif periodic and f >= HF.size:
        f -= HF.size - 1
    if f < 0 or f >= HF.size or FALLBACK[f] != 0.0:
        return 0.0, 0.0, 0.0, 0.0
    return fwave_strengths(h[f], q[f], h[f + 1], q[f + 1], HF[f], g, dry_tol)


@njit(cache=True, inline="always")
def limited_strength(beta, s, beta_up, s_up):
    """The wave beta (1, s) limited by the same family's wave at the upwind face, as Clawpack's
    limiter: theta = (Z_up . Z) / (Z . Z), the upwind wave projected on this one, and
    phi(theta) beta = limited_slope(theta beta, beta)."""
    if beta == 0.0:
        return 0.0
    projected = beta_up * (1.0 + s_up * s) / (1.0 + s * s)
    return limited_slope(projected, beta)


@njit(cache=True, inline="always")
def correction_part(beta, s, lam):
    """The wave's share 1/2 sign(s) (1 - lam |s|) beta of the correction flux (h part; the q
    part is s times it). sign(0) = +1, as Fortran's dsign in Clawpack's step1."""
    sign = -1.0 if s < 0.0 else 1.0
    return 0.5 * sign * (1.0 - lam * abs(s)) * beta


@njit(cache=True)
def fwave_corrections(lam, h, q, g, dry_tol, FH, FQ, HF, FALLBACK, periodic, B1, B2, S1, S2):
    """LeVeque's second-order correction added to the first-order fluxes of fwave_faces, for
    this step's lam = dt/dx: F~ = 1/2 sum_k sign(s_k)(1 - lam |s_k|) Z~_k with the limited
    f-waves Z~_k. The first-order fluxes are rebuilt from the waves, so that a retry with a
    smaller dt starts afresh; fallback faces keep their flux and get no correction. A face's
    correction is scaled down where its mass flux would take more than half of the first-order
    depth of the real cell it leaves (positivity: Lax-Wendroff-type corrections are not positive
    near dry or nearly dry cells; on smooth wet flows the scaling is inactive).
    B1, B2, S1, S2 (n + 2 each) receive the waves of faces -1..n at indices 0..n + 1.
    """
    n_faces = FH.size
    # Two plain sweeps (waves, then corrections) run faster than one carrying the neighbours,
    # and the faces beyond the ends are kept out of the first (no index can be negative there).
    for f in range(n_faces):
        if FALLBACK[f] == 0.0:
            beta1, beta2, s1, s2 = fwave_strengths(h[f], q[f], h[f + 1], q[f + 1], HF[f], g, dry_tol)
            # The first-order fluxes, rebuilt (FH, FQ of fwave_faces).
            q_l = q[f] if h[f] > dry_tol else 0.0
            lm_h, lm_q = left_going(beta1, beta2, s1, s2)
            FH[f] = q_l + lm_h
            FQ[f] = momentum_flux(h[f], q_l, g, dry_tol) + lm_q
        else:
            beta1 = beta2 = s1 = s2 = 0.0
        B1[f + 1] = beta1
        B2[f + 1] = beta2
        S1[f + 1] = s1
        S2[f + 1] = s2
    for f in (-1, n_faces):
        beta1, beta2, s1, s2 = face_waves(f, h, q, HF, FALLBACK, g, dry_tol, periodic)
        B1[f + 1] = beta1
        B2[f + 1] = beta2
        S1[f + 1] = s1
        S2[f + 1] = s2
    # The first-order mass fluxes of faces f - 1, f, f + 1 (FH[f] is corrected at face f).
    mass_prev = 0.0
    mass_after = FH[0]
    for f in range(n_faces):
        mass_here = mass_after
        mass_after = FH[f + 1] if f + 1 < n_faces else 0.0
        if FALLBACK[f] == 0.0:
            # Family 1 and 2 at this face (index f + 1), each limited by its upwind face's wave.
            w = f + 1
            s1 = S1[w]
            s2 = S2[w]
            up1 = w - 1 if s1 > 0.0 else w + 1
            up2 = w - 1 if s2 > 0.0 else w + 1
            c1 = correction_part(limited_strength(B1[w], s1, B1[up1], S1[up1]), s1, lam)
            c2 = correction_part(limited_strength(B2[w], s2, B2[up2], S2[up2]), s2, lam)
            c_h = c1 + c2
            # The real cell the correction's mass leaves (f if c_h > 0, else f + 1) may lose at
            # most half its first-order depth: lam |c_h| <= h1 / 2.
            if c_h > 0.0 and f >= 1:
                h1 = h[f] - lam * (mass_here - mass_prev)
            elif c_h < 0.0 and f + 1 < n_faces:
                h1 = h[f + 1] - lam * (mass_after - mass_here)
            else:
                h1 = math.inf
            if 2.0 * lam * abs(c_h) > h1:
                scale = max(h1, 0.0) / (2.0 * lam * abs(c_h))
                c1 *= scale
                c2 *= scale
                c_h = c1 + c2
            FH[f] = mass_here + c_h
            FQ[f] = FQ[f] + c1 * s1 + c2 * s2
        mass_prev = mass_here


@njit(cache=True, inline="always")
def left_going(beta1, beta2, s1, s2):
    """A-delta = the waves with s_k < 0 (half of one with s_k = 0), as fwave_fluctuations."""
    lm_h = 0.0
    lm_q = 0.0
    if s1 < 0.0:
        lm_h += beta1
        lm_q += beta1 * s1
    elif s1 == 0.0:
        lm_h += 0.5 * beta1
    if s2 < 0.0:
        lm_h += beta2
        lm_q += beta2 * s2
    elif s2 == 0.0:
        lm_h += 0.5 * beta2
    return lm_h, lm_q


@njit(cache=True, inline="always")
def right_going(beta1, beta2, s1, s2):
    """A+delta = the waves with s_k > 0 (half of one with s_k = 0): left_going's complement."""
    rp_h = 0.0
    rp_q = 0.0
    if s1 > 0.0:
        rp_h += beta1
        rp_q += beta1 * s1
    elif s1 == 0.0:
        rp_h += 0.5 * beta1
    if s2 > 0.0:
        rp_h += beta2
        rp_q += beta2 * s2
    elif s2 == 0.0:
        rp_h += 0.5 * beta2
    return rp_h, rp_q
