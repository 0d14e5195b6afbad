# Template of the hybrid SPH-FV time loop (spec sections 3-4); see codegen.py.
# Pairs (pl[p], pr[p]) have x[pl] < x[pr]; wl[p] = w_R W'_LR (weight into L) and
# wr[p] = w_L W'_RL (weight into R), with W'_ij = dW(x_i - x_j)/dx_i.
# STAGES, BETA (compile-time): the integrator's stages and Shu-Osher weights beta_k of the Euler
# step in stage k (alpha_k = 1 - beta_k); with one stage the loop is the plain Euler loop.
# RECONSTRUCT (compile-time): MUSCL-SPH pair states (Vila 1999), limited by the role
# limited_slope; False compiles the first-order loop unchanged (its branches are pruned).
# FWAVE, PSI_BERNOULLI (compile-time): the fluctuation (f-wave) pair term of _fwave.py instead of
# flux, averages and source (docs/numerics.md, "Fluctuation schemes on particles").
# PARALLEL (compile-time; docs/architecture.md, "Threads"): the pair passes (per pair), the
# gradient and particle passes (a gather per particle) run in chunks of CHUNK on the threads.

# The particle loop's own slots of the diagnostics array (the others are in _common.py).
D_XBAR_OUTSIDE = 5
D_XBAR_EXCURSION = 6


@njit(cache=True, inline="always")
def pair_range(p0, p1, amax, pl, pr, H, X, Wq, C, g, m_h, m_q, m_x, m_H):
    """pair_pass on the pairs p0 <= p < p1; returns max(amax, their particles' largest speed)."""
    for p in range(p0, p1):
        L = pl[p]
        R = pr[p]
        f_h, f_q = flux(H[L], Wq[L], H[R], Wq[R], g)
        x_p, H_p = pair_average(f_h, X[L], H[L], X[R], H[R])
        m_h[p] = x_p * f_h
        m_q[p] = x_p * f_q
        m_x[p] = x_p
        m_H[p] = H_p
        amax = max(amax, C[L], C[R])
    return amax


@njit(cache=True, parallel=PARALLEL)
def pair_pass(pl, pr, H, X, Wq, C, g, m_h, m_q, m_x, m_H):
    """Fluxes and pair averages of every pair, stored per pair for the particle pass;
    returns the largest wave speed of the particles in pairs. With PARALLEL the chunks of
    pairs go to the threads (docs/architecture.md, "Threads")."""
    if PARALLEL:
        partials = np.empty(chunks(pl.size))
        for c in prange(partials.size):
            partials[c] = pair_range(c * CHUNK, min(pl.size, (c + 1) * CHUNK), 0.0, pl, pr, H, X, Wq, C, g,
                                     m_h, m_q, m_x, m_H)
        return largest(partials)
    return pair_range(0, pl.size, 0.0, pl, pr, H, X, Wq, C, g, m_h, m_q, m_x, m_H)


@njit(cache=True, inline="always")
def fwave_pair_range(p0, p1, amax, pl, pr, h, q, z, g, dry_tol, m_h, m_q, m_x, m_H):
    """fwave_pair_pass on the pairs p0 <= p < p1; returns max(amax, their largest wave speed)."""
    for p in range(p0, p1):
        L = pl[p]
        R = pr[p]
        h_l = h[L]
        h_r = h[R]
        q_l = q[L] if h_l > dry_tol else 0.0
        q_r = q[R] if h_r > dry_tol else 0.0
        psi_q = face_psi(h_l, q_l, h_r, z[L], z[R], g, dry_tol)
        beta1, beta2, s1, s2 = fwave_strengths(h_l, q_l, h_r, q_r, psi_q, g, dry_tol)
        if dry_face(h_l, h_r, beta1, beta2, s1, s2, dry_tol):
            lm_h, lm_q, rp_h, rp_q, speed = hydrostatic_fluctuations(h_l, q_l, h_r, q_r, z[L], z[R], g, dry_tol)
        else:
            lm_h, lm_q = left_going(beta1, beta2, s1, s2)
            rp_h, rp_q = right_going(beta1, beta2, s1, s2)
            speed = max(abs(s1), abs(s2))
        m_h[p] = lm_h
        m_q[p] = lm_q
        m_x[p] = rp_h
        m_H[p] = rp_q
        amax = max(amax, speed)
    return amax


@njit(cache=True, parallel=PARALLEL)
def fwave_pair_pass(pl, pr, h, q, z, g, dry_tol, m_h, m_q, m_x, m_H):
    """The fluctuations A-delta_p (into L) and A+delta_p (into R) of every pair's residual
    delta_p = f(U_R) - f(U_L) - (0, Psi_p), stored per pair; returns the largest wave speed.
    In scenes with dry areas a pair takes the positive hydrostatic fallback where a side is
    dry or a depth between its waves would be negative (_fwave.py's dry_face, as the cells).
    With PARALLEL the chunks of pairs go to the threads."""
    if PARALLEL:
        partials = np.empty(chunks(pl.size))
        for c in prange(partials.size):
            partials[c] = fwave_pair_range(c * CHUNK, min(pl.size, (c + 1) * CHUNK), 0.0, pl, pr, h, q, z, g,
                                           dry_tol, m_h, m_q, m_x, m_H)
        return largest(partials)
    return fwave_pair_range(0, pl.size, 0.0, pl, pr, h, q, z, g, dry_tol, m_h, m_q, m_x, m_H)


@njit(cache=True, inline="always")
def fwave_mass_flux(p, pl, h, q, m_h, dry_tol):
    """The pair's numerical mass flux F_h = f_h(U_L) + A-delta_h (what crosses a ghost pair)."""
    L = pl[p]
    return (q[L] if h[L] > dry_tol else 0.0) + m_h[p]


@njit(cache=True, parallel=PARALLEL)
def gradient_pass(H, Wq, X, real_lo, real_hi, nb_ptr, nb_other, nb_w, ghost, mirror, ghost_sign, grad):
    """grad[i, :3] = G_i = sum_j w_j (U_j - U_i) W'_ij of U = (H, u, X) at every real particle
    (exact for linear U with a consistent operator; docs/numerics.md, "Second order on particles"), and
    grad[i, 3] = u_i itself (a particle's four numbers side by side, as the pair pass reads
    them). A ghost's own sum is cut off at the layer's edge: it takes its mirror's gradient
    times ghost_sign (+1 periodic copy, -1 mirrored value, 0 boundary data: no slope)."""
    for i in prange(H.size):
        grad[i, 3] = Wq[i] / H[i] if H[i] > 0.0 else 0.0  # H = h on (h, hu): dry
    for i in prange(real_lo, real_hi):  # a gather: each particle writes its own row
        if NB_WIDTH > 0:
            k0 = (i - real_lo) * NB_WIDTH
            k1 = k0 + NB_WIDTH
        else:
            k0 = nb_ptr[i - real_lo]
            k1 = nb_ptr[i - real_lo + 1]
        g_h = 0.0
        g_u = 0.0
        g_x = 0.0
        H_i = H[i]
        u_i = grad[i, 3]
        X_i = X[i]
        for k in range(k0, k1):
            j = nb_other[k]
            w = nb_w[k]
            g_h += w * (H[j] - H_i)
            g_u += w * (grad[j, 3] - u_i)
            g_x += w * (X[j] - X_i)
        grad[i, 0] = g_h
        grad[i, 1] = g_u
        grad[i, 2] = g_x
    for k in range(ghost.size):
        for v in range(3):
            grad[ghost[k], v] = ghost_sign[k, v] * grad[mirror[k], v]


@njit(cache=True, inline="always")
def muscl_pair_range(p0, p1, amax, pl, pr, H, X, Wq, C, g, m_h, m_q, m_x, m_H, dist, grad):
    """muscl_pair_pass on the pairs p0 <= p < p1; returns max(amax, their particles' largest speed)."""
    for p in range(p0, p1):
        L = pl[p]
        R = pr[p]
        H_l = H[L]
        H_r = H[R]
        u_l = grad[L, 3]
        u_r = grad[R, 3]
        x_l = X[L]
        x_r = X[R]
        if not DRY or (x_l > 0.0 and x_r > 0.0):
            # The pair's difference d is L's forward and R's backward difference; the other
            # one is extrapolated from the gradient, 2 G r - d (exact on a lattice).
            r2 = 2.0 * dist[p]
            d = H_r - H_l
            H_l += 0.5 * limited_slope(grad[L, 0] * r2 - d, d)
            H_r -= 0.5 * limited_slope(d, grad[R, 0] * r2 - d)
            d = u_r - u_l
            u_l += 0.5 * limited_slope(grad[L, 1] * r2 - d, d)
            u_r -= 0.5 * limited_slope(d, grad[R, 1] * r2 - d)
            d = x_r - x_l
            x_l += 0.5 * limited_slope(grad[L, 2] * r2 - d, d)
            x_r -= 0.5 * limited_slope(d, grad[R, 2] * r2 - d)
        f_h, f_q = flux(H_l, H_l * u_l, H_r, H_r * u_r, g)
        x_p, H_p = pair_average(f_h, x_l, H_l, x_r, H_r)
        m_h[p] = x_p * f_h
        m_q[p] = x_p * f_q
        m_x[p] = x_p
        m_H[p] = H_p
        amax = max(amax, C[L], C[R])
    return amax


@njit(cache=True, parallel=PARALLEL)
def muscl_pair_pass(pl, pr, H, X, Wq, C, g, m_h, m_q, m_x, m_H, dist, grad):
    """pair_pass on the pairs' midpoint states (MUSCL-SPH, Vila 1999; spec "Second order on
    particles"). With r = x_R - x_L and d = U_R - U_L for U = (H, u, X),
        U_L+ = U_L + slope(2 G_L r - d, d) / 2,    U_R- = U_R - slope(d, 2 G_R r - d) / 2,
    slope(backward, forward) as the reconstruction kind defines it, the difference that is
    not the pair's extrapolated from the particle's gradient; Hu = H u. For a TVD slope both
    states lie between U_L and U_R (u too: the wave speeds stay bounded), and on a lattice a
    particle's states at -+r are U_i -+ s_i / 2 with one slope, as in finite volumes. At rest
    the H and u differences vanish, so do their slopes, and the balance of section 4 holds
    for any X_ij. With DRY a pair with a dry end (X = 0) keeps its first-order states, so a
    wet particle next to a dry crest keeps the emerged lake's first-order balance. With
    PARALLEL the chunks of pairs go to the threads."""
    if PARALLEL:
        partials = np.empty(chunks(pl.size))
        for c in prange(partials.size):
            partials[c] = muscl_pair_range(c * CHUNK, min(pl.size, (c + 1) * CHUNK), 0.0, pl, pr, H, X, Wq, C, g,
                                           m_h, m_q, m_x, m_H, dist, grad)
        return largest(partials)
    return muscl_pair_range(0, pl.size, 0.0, pl, pr, H, X, Wq, C, g, m_h, m_q, m_x, m_H, dist, grad)


@njit(cache=True, inline="always")
def state_fluxes(h, q, z, pl, pr, ghost_pair, ghost_weight, ghost, mirror, side, kinds, values, edge,
                 g, dry_tol, H, X, Wq, C, m_h, m_q, m_x, m_H, muscl):
    """Ghosts, primitive variables and pair fluxes of the state (h, q); returns the largest
    wave speed and the rate sum ghost_weight * X_ij F_h,ij at which mass enters. With
    RECONSTRUCT the pair fluxes are taken on the MUSCL states of the pairs, from the tuple
    muscl = (real_lo, real_hi, nb_ptr, nb_other, nb_w, dist, grad, ghost_sign) (one argument:
    a call of more than 30 arguments cannot be inlined)."""
    apply_boundaries(h, q, ghost, mirror, side, kinds, values, edge, g, dry_tol)
    primitives(h, q, z, H, X, Wq, C, g, dry_tol)
    if FWAVE:
        amax = fwave_pair_pass(pl, pr, h, q, z, g, dry_tol, m_h, m_q, m_x, m_H)
        inflow = 0.0
        for k in range(ghost_pair.size):
            inflow += ghost_weight[k] * fwave_mass_flux(ghost_pair[k], pl, h, q, m_h, dry_tol)
        return amax, inflow
    if RECONSTRUCT:
        real_lo, real_hi, nb_ptr, nb_other, nb_w, dist, grad, ghost_sign = muscl
        gradient_pass(H, Wq, X, real_lo, real_hi, nb_ptr, nb_other, nb_w, ghost, mirror, ghost_sign, grad)
        amax = muscl_pair_pass(pl, pr, H, X, Wq, C, g, m_h, m_q, m_x, m_H, dist, grad)
    else:
        amax = pair_pass(pl, pr, H, X, Wq, C, g, m_h, m_q, m_x, m_H)
    inflow = 0.0
    for k in range(ghost_pair.size):
        inflow += ghost_weight[k] * m_h[ghost_pair[k]]
    return amax, inflow


@njit(cache=True, inline="always")
def particle_range(lo, hi, dt, h, q, real_lo, real_hi, s1, sabs, dz, nb_ptr, nb_pair, nb_other, nb_w,
                   g, dry_tol, depth_tol, H, X, m_h, m_q, m_x, m_H, h_new, q_new, h_n, q_n, beta):
    """(h_new, q_new) = an Euler step of length dt from (h, q) with the pair fluxes at hand;
    with STAGES > 1 it is combined with the step's start U^n = (h_n, q_n) as
    (1 - beta) U^n + beta (Euler step) before the depth is checked.

    Over the real particles lo <= i < hi (a gather: each writes only its own values).
    Returns (bad, not_finite, clamped, outside, excursion): the first particle whose depth is
    negative or non-finite (-1: none), whether it is non-finite, the depths clamped to 0,
    and the X-bar range diagnostics, of the particles before it.
    """
    bad = -1
    not_finite = False
    clamped = 0
    outside = 0
    excursion = 0.0
    for i in range(lo, hi):
        x_t = X[i]
        mass = 0.0
        mom = 0.0
        mn = 0.0
        md = 0.0
        ma = 0.0
        mb = 0.0
        # X-bar is checked against the range of the pair averages X_ij and X~_i first
        # (values at hand); the neighbours' X_j are read only when it falls outside.
        xlo = x_t
        xhi = x_t
        if NB_WIDTH > 0:
            k0 = (i - real_lo) * NB_WIDTH
            k1 = k0 + NB_WIDTH
        else:
            k0 = nb_ptr[i - real_lo]
            k1 = nb_ptr[i - real_lo + 1]
        for k in range(k0, k1):
            p = i - real_lo + k - k0 if NEAREST_LATTICE else nb_pair[k]
            w = nb_w[k]
            if FWAVE:
                # i is the pair's L (its partner to the right) or its R: -2 w A-delta at L,
                # +2 w A+delta at R (w < 0 there), the flux form less 2 f(U_i) sum_j w.
                if nb_other[k] > i:
                    mass += w * m_h[p]
                    mom += w * m_q[p]
                else:
                    mass -= w * m_x[p]
                    mom -= w * m_H[p]
                continue
            x_p = m_x[p]
            z_p = m_H[p] * (1.0 - x_p)
            mass += w * m_h[p]
            mom += w * m_q[p]
            mn += w * x_p * x_p
            md += w * (x_p - x_t)
            ma += w * x_p * m_H[p] * z_p
            mb += w * z_p
            xlo = min(xlo, x_p)
            xhi = max(xhi, x_p)
        if HX_VARIABLES:
            xbar = xbar_average(mn, md, s1[i], sabs[i], x_t)
            if xbar < xlo - 1e-12 or xbar > xhi + 1e-12:
                xlo = x_t
                xhi = x_t
                for k in range(k0, k1):
                    x_j = X[nb_other[k]]
                    xlo = min(xlo, x_j)
                    xhi = max(xhi, x_j)
                gap = max(xlo - xbar, xbar - xhi)
                if gap > 1e-12:
                    outside += 1
                    excursion = max(excursion, gap)
        else:
            xbar = x_t
        s = 0.0 if FWAVE else source(ma, mb, s1[i], dz[i], xbar, H[i], x_t, h[i], g)
        hn = h[i] - 2.0 * dt * mass
        qn = q[i] - 2.0 * dt * mom + dt * s
        if STAGES > 1 and beta != 1.0:
            # (1 - beta) U^n + beta E, written so that no alpha + beta != 1 in floating point
            # biases the mass, and h stays >= 0 when both depths are.
            hn = h_n[i] + beta * (hn - h_n[i])
            qn = q_n[i] + beta * (qn - q_n[i])
        if not (math.isfinite(hn) and math.isfinite(qn)):
            bad = i
            not_finite = True
            break
        if hn < 0.0:
            if hn < -depth_tol:
                bad = i
                break
            hn = 0.0
            clamped += 1
        if DRY and hn <= dry_tol:
            qn = 0.0
        h_new[i] = hn
        q_new[i] = qn
    return bad, not_finite, clamped, outside, excursion


@njit(cache=True, inline="always")
def particle_pass(dt, h, q, real_lo, real_hi, s1, sabs, dz, nb_ptr, nb_pair, nb_other, nb_w,
                  g, dry_tol, depth_tol, H, X, m_h, m_q, m_x, m_H, h_new, q_new, h_n, q_n, beta):
    """(h_new, q_new) = an Euler step of length dt from (h, q) with the pair fluxes at hand;
    with STAGES > 1 it is combined with the step's start U^n = (h_n, q_n) as
    (1 - beta) U^n + beta (Euler step) before the depth is checked (particle_range on every
    real particle; on the threads with PARALLEL)."""
    if PARALLEL:
        return threaded_particle_pass(dt, h, q, real_lo, real_hi, s1, sabs, dz, nb_ptr, nb_pair, nb_other, nb_w,
                                      g, dry_tol, depth_tol, H, X, m_h, m_q, m_x, m_H, h_new, q_new, h_n, q_n, beta)
    return particle_range(real_lo, real_hi, dt, h, q, real_lo, real_hi, s1, sabs, dz, nb_ptr, nb_pair, nb_other, nb_w,
                          g, dry_tol, depth_tol, H, X, m_h, m_q, m_x, m_H, h_new, q_new, h_n, q_n, beta)


@njit(cache=True, parallel=PARALLEL)
def threaded_particle_pass(dt, h, q, real_lo, real_hi, s1, sabs, dz, nb_ptr, nb_pair, nb_other, nb_w,
                           g, dry_tol, depth_tol, H, X, m_h, m_q, m_x, m_H, h_new, q_new, h_n, q_n, beta):
    """particle_range on chunks of CHUNK particles on the threads; each chunk's outcome goes
    to its own slot, and the slots are read in particle order, so that the first bad
    particle and the counts before it are the serial pass's."""
    n = chunks(real_hi - real_lo)
    chunk_bad, chunk_not_finite, chunk_clamped, chunk_outside, chunk_excursion = chunk_slots(n)
    for c in prange(n):
        lo = real_lo + c * CHUNK
        b, f, cl, o, e = particle_range(lo, min(real_hi, lo + CHUNK), dt, h, q, real_lo, real_hi, s1, sabs, dz,
                                        nb_ptr, nb_pair, nb_other, nb_w, g, dry_tol, depth_tol, H, X,
                                        m_h, m_q, m_x, m_H, h_new, q_new, h_n, q_n, beta)
        chunk_bad[c] = b
        chunk_not_finite[c] = f
        chunk_clamped[c] = cl
        chunk_outside[c] = o
        chunk_excursion[c] = e
    return first_bad_chunk(chunk_bad, chunk_not_finite, chunk_clamped, chunk_outside, chunk_excursion)


@njit(cache=True)
def runge_kutta_step(dt, retry, inflow, h, q, z, real_lo, real_hi, pl, pr, s1, sabs, dz,
                     nb_ptr, nb_pair, nb_other, nb_w, ghost_pair, ghost_weight,
                     ghost, mirror, side, kinds, values, edge, g, dry_tol, depth_tol,
                     H, X, Wq, C, m_h, m_q, m_x, m_H, h_new, q_new, h_n, q_n, muscl):
    """The STAGES stages of one step of length dt from U^n = (h, q), a copy of which is in
    (h_n, q_n). The first stage's pair fluxes are at hand (mass inflow rate ``inflow``)
    unless ``retry`` (a retry with a halved dt). Ghosts are set before, and the depth checked
    after, every stage; U^{n+1} is left in (h_new, q_new) and (h, q) back at U^n, as after
    an Euler step.

    Returns particle_pass's (bad, not_finite, clamped, outside, excursion) over all the
    stages, and the mass that entered through the boundaries during the step.
    """
    clamped = 0
    outside = 0
    excursion = 0.0
    boundary_mass = 0.0
    bad = -1
    not_finite = False
    for stage in range(STAGES):
        if stage > 0 or retry:
            _, inflow = state_fluxes(h, q, z, pl, pr, ghost_pair, ghost_weight, ghost, mirror, side, kinds,
                                     values, edge, g, dry_tol, H, X, Wq, C, m_h, m_q, m_x, m_H, muscl)
        bad, not_finite, c, o, e = particle_pass(dt, h, q, real_lo, real_hi, s1, sabs, dz, nb_ptr, nb_pair,
                                                 nb_other, nb_w, g, dry_tol, depth_tol, H, X, m_h, m_q, m_x, m_H,
                                                 h_new, q_new, h_n, q_n, BETA[stage])
        clamped += c
        outside += o
        excursion = max(excursion, e)
        if bad >= 0:
            break
        # Stage mass = (1 - beta) M^n + beta (previous stage's + dt * inflow): what entered by
        # this stage is beta (what entered by the previous one + dt * inflow).
        boundary_mass = BETA[stage] * (boundary_mass + dt * inflow)
        if stage < STAGES - 1:
            for i in range(real_lo, real_hi):
                h[i] = h_new[i]
                q[i] = q_new[i]
    for i in range(real_lo, real_hi):
        h[i] = h_n[i]
        q[i] = q_n[i]
    return bad, not_finite, clamped, outside, excursion, boundary_mass


@njit(cache=True)
def sph_run(h, q, z, real_lo, real_hi, pl, pr, s1, sabs, dz,
            nb_ptr, nb_pair, nb_other, nb_w, ghost_pair, ghost_weight,
            ghost, mirror, side, kinds, values, edge,
            g, cfl, t_end, max_steps, stop_step, dry_tol, depth_tol, steady_tol, max_dt_halvings,
            H, X, Wq, C, m_h, m_q, m_x, m_H, h_new, q_new, h_n, q_n, dist, grad, ghost_sign, diag):
    """Steps of the hybrid scheme with the compiled-in integrator until t_end (or failure,
    or steady state). h_n, q_n keep U^n during a multi-stage step (empty for Euler); dist
    (the pairs' x_R - x_L), grad (particles x 4) and ghost_sign (ghosts x 3) serve the
    MUSCL states (empty without RECONSTRUCT).

    Particle i's pairs are nb_pair[nb_ptr[r]:nb_ptr[r + 1]], r = i - real_lo, with the other
    particle nb_other and the weight nb_w = w_j W'_ij of the pair in sums at i; when every
    particle has NB_WIDTH pairs (a compile-time constant, 0 otherwise) they are the NB_WIDTH
    entries from r * NB_WIDTH, so that the compiler unrolls the neighbour loop. Mass enters
    the real particles through the ghost pairs ghost_pair at the rate
    sum ghost_weight * X_ij F_h,ij (ghost_weight = -2 w W' times the real particle's volume).
    """
    # Resumes where the last call stopped: the driver calls again until the status changes.
    t = diag[D_TIME]
    step = int(diag[D_STEPS])
    status = RUNNING
    if step == 0:
        diag[D_DT_MIN] = math.inf
    # Delta t * max_i sum_j w_j |W'_ij| * max|u + c| <= cfl: in the nearest-neighbour limit
    # on a lattice this is the finite-volume condition dt * max|u + c| / dx <= cfl.
    smax = 0.0
    for i in range(real_lo, real_hi):
        smax = max(smax, sabs[i])
    muscl = (real_lo, real_hi, nb_ptr, nb_other, nb_w, dist, grad, ghost_sign)
    while status == RUNNING:
        if t >= t_end:
            status = FINISHED
            break
        if step >= max_steps:
            status = MAX_STEPS
            break
        if step >= stop_step:
            break
        if STAGES > 1:
            for i in range(real_lo, real_hi):
                h_n[i] = h[i]
                q_n[i] = q[i]
        # The time step is chosen once, from the state at the start of the step.
        amax, inflow = state_fluxes(h, q, z, pl, pr, ghost_pair, ghost_weight, ghost, mirror, side, kinds, values,
                                    edge, g, dry_tol, H, X, Wq, C, m_h, m_q, m_x, m_H, muscl)
        rate = smax * amax
        dt = cfl / rate if rate > 0.0 else t_end - t
        if t + dt > t_end:
            dt = t_end - t
        for halving in range(MAX_DT_HALVINGS + 1):
            if STAGES == 1 and PARALLEL:
                bad, not_finite, clamped, outside, excursion = threaded_particle_pass(
                    dt, h, q, real_lo, real_hi, s1, sabs, dz, nb_ptr, nb_pair, nb_other, nb_w, g, dry_tol,
                    depth_tol, H, X, m_h, m_q, m_x, m_H, h_new, q_new, h_n, q_n, BETA[0])
                boundary_mass = dt * inflow
            elif STAGES == 1:
                # particle_pass written out: called, its many arrays cost about 100 ns a step
                # (10 % at N = 100), even with inline="always".
                bad = -1
                not_finite = False
                clamped = 0
                outside = 0
                excursion = 0.0
                for i in range(real_lo, real_hi):
                    x_t = X[i]
                    mass = 0.0
                    mom = 0.0
                    mn = 0.0
                    md = 0.0
                    ma = 0.0
                    mb = 0.0
                    # X-bar is checked against the range of the pair averages X_ij and X~_i first
                    # (values at hand); the neighbours' X_j are read only when it falls outside.
                    xlo = x_t
                    xhi = x_t
                    if NB_WIDTH > 0:
                        k0 = (i - real_lo) * NB_WIDTH
                        k1 = k0 + NB_WIDTH
                    else:
                        k0 = nb_ptr[i - real_lo]
                        k1 = nb_ptr[i - real_lo + 1]
                    for k in range(k0, k1):
                        p = i - real_lo + k - k0 if NEAREST_LATTICE else nb_pair[k]
                        w = nb_w[k]
                        if FWAVE:
                            # i is the pair's L (its partner to the right) or its R: -2 w A-delta at L,
                            # +2 w A+delta at R (w < 0 there), the flux form less 2 f(U_i) sum_j w.
                            if nb_other[k] > i:
                                mass += w * m_h[p]
                                mom += w * m_q[p]
                            else:
                                mass -= w * m_x[p]
                                mom -= w * m_H[p]
                            continue
                        x_p = m_x[p]
                        z_p = m_H[p] * (1.0 - x_p)
                        mass += w * m_h[p]
                        mom += w * m_q[p]
                        mn += w * x_p * x_p
                        md += w * (x_p - x_t)
                        ma += w * x_p * m_H[p] * z_p
                        mb += w * z_p
                        xlo = min(xlo, x_p)
                        xhi = max(xhi, x_p)
                    if HX_VARIABLES:
                        xbar = xbar_average(mn, md, s1[i], sabs[i], x_t)
                        if xbar < xlo - 1e-12 or xbar > xhi + 1e-12:
                            xlo = x_t
                            xhi = x_t
                            for k in range(k0, k1):
                                x_j = X[nb_other[k]]
                                xlo = min(xlo, x_j)
                                xhi = max(xhi, x_j)
                            gap = max(xlo - xbar, xbar - xhi)
                            if gap > 1e-12:
                                outside += 1
                                excursion = max(excursion, gap)
                    else:
                        xbar = x_t
                    s = 0.0 if FWAVE else source(ma, mb, s1[i], dz[i], xbar, H[i], x_t, h[i], g)
                    hn = h[i] - 2.0 * dt * mass
                    qn = q[i] - 2.0 * dt * mom + dt * s
                    if not (math.isfinite(hn) and math.isfinite(qn)):
                        bad = i
                        not_finite = True
                        break
                    if hn < 0.0:
                        if hn < -depth_tol:
                            bad = i
                            break
                        hn = 0.0
                        clamped += 1
                    if DRY and hn <= dry_tol:
                        qn = 0.0
                    h_new[i] = hn
                    q_new[i] = qn
                boundary_mass = dt * inflow
            else:
                bad, not_finite, clamped, outside, excursion, boundary_mass = runge_kutta_step(
                    dt, halving > 0, inflow, h, q, z, real_lo, real_hi, pl, pr, s1, sabs, dz, nb_ptr, nb_pair,
                    nb_other, nb_w, ghost_pair, ghost_weight, ghost, mirror, side, kinds, values, edge, g,
                    dry_tol, depth_tol, H, X, Wq, C, m_h, m_q, m_x, m_H, h_new, q_new, h_n, q_n, muscl)
            if not_finite:
                status = NOT_FINITE
            if bad < 0 or status == NOT_FINITE:
                break
            # Halving is opt-in (it changes the scheme): past the run's budget the negative
            # depth fails the run at its particle or cell.
            if 0 <= max_dt_halvings <= diag[D_DT_REDUCTIONS]:
                break
            dt *= 0.5
            diag[D_DT_REDUCTIONS] += 1
        if bad >= 0:
            if status == RUNNING:
                status = NEGATIVE_DEPTH
            diag[D_FAIL_INDEX] = bad
            break
        if dt <= 1e-14 * t and t + dt < t_end:
            status = VANISHING_STEP
            break
        residual = 0.0
        # The residual is needed by the steady stop, and reported for the last step.
        if steady_tol > 0.0 or t + dt >= t_end or step + 1 >= max_steps or step + 1 >= stop_step:
            for i in range(real_lo, real_hi):
                residual = max(residual, abs(h_new[i] - h[i]), abs(q_new[i] - q[i]))
        for i in range(real_lo, real_hi):
            h[i] = h_new[i]
            q[i] = q_new[i]
        t += dt
        step += 1
        diag[D_XBAR_OUTSIDE] += outside
        diag[D_XBAR_EXCURSION] = max(diag[D_XBAR_EXCURSION], excursion)
        diag[D_CLAMPED] += clamped
        diag[D_BOUNDARY_MASS] += boundary_mass
        diag[D_DT_MIN] = min(diag[D_DT_MIN], dt)
        diag[D_DT_MAX] = max(diag[D_DT_MAX], dt)
        diag[D_RESIDUAL] = residual / dt
        if steady_tol > 0.0 and residual / dt < steady_tol:
            status = FINISHED
    diag[D_STEPS] = step
    diag[D_TIME] = t
    diag[D_STATUS] = status
