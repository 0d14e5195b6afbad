# Template of the hybrid SPH-FV time loop on 2D particles (docs/numerics.md, "The hybrid
# scheme in two dimensions"); see codegen.py. Built after _common.py and _rotated_flux.py.
# Pairs (pl[p], pr[p]) have the unit normal (nx[p], ny[p]) from L to R and the pair values
# M[p] = (X f_h, X f_x, X f_y, X_ij, H_ij) (a pair's five numbers side by side: the particle
# pass gathers them by pair). Each real particle's neighbour entries k (CSR by nb_ptr, ordered
# by the other particle) are an index nb[k] = 2 p + side (side 0: the particle is the pair's
# L, 1: its R; 32-bit where it fits) and the signed coefficient nb_w[k] = +c_left at L,
# -c_right at R (the weight of the pair's normal fluxes in sums at the particle); the vector
# weight w n_LR = c_ij n_ij = w_j grad W_ij (in the sums of the X-bar moments and the source,
# one per component) and the other particle (pr[p] or pl[p]) follow from them.
# Per-particle fixed sums: S = (s_x, s_y, |.|_x, |.|_y, dz_x, dz_y, |.|): sum_j w_j grad W_ij, the
# sums of its components' absolute values, sum_j w_j (Z_j - Z_i) grad W_ij, sum_j |w_j grad W_ij|.
# The state U = (h, hu, hv), primitives P = (H, X, W_x, W_y, C_x, C_y) on W = (H, Hu, Hv) with
# the speeds |u| + c and |v| + c. (Rows of a particle's six numbers, P of shape (n, 6), and
# rows holding a pair's values with its normal measured slower in the pair pass: docs/numerics.md,
# section 19.)
# Compile-time flags: HX_VARIABLES, DRY, STAGES, BETA (as in _sph_loop.py), XBAR_FRAME_GRADIENT
# (the X-bar components along D's +-45 degree directions instead of the axes), NB_WIDTH (the
# entries of every real particle when it is the same for all, e.g. on a lattice, so that the
# neighbour loop unrolls; 0 otherwise), PARALLEL (docs/architecture.md, "Threads": the pair
# and particle passes in chunks of CHUNK on the threads).
# Only the pair pass writes per pair and only the particle pass per particle (a gather over
# the particle's own neighbour list): each loop's iterations are independent.

# The particle loop's own slots of the diagnostics array (those of _sph_loop.py).
D_XBAR_OUTSIDE_2D = 5
D_XBAR_EXCURSION_2D = 6
SQRT_HALF = math.sqrt(0.5)


@njit(cache=True)
def fill_ghosts_2d(U, ghost, mirror, gkind, gedge, values, g, dry_tol):
    """Each ghost from its real particle, axis by axis for the edges it lies beyond (a corner
    ghost gets both): a wall reverses the edge's normal discharge and keeps the tangential
    one, an inflow prescribes the normal discharge (no tangential), an outflow the depth
    while the real particle's normal flow is subcritical; transmissive and periodic copy."""
    h, qx, qy = U[0], U[1], U[2]
    for k in range(ghost.size):
        i = ghost[k]
        m = mirror[k]
        h_i = h[m]
        qx_i = qx[m]
        qy_i = qy[m]
        for axis in range(2):
            kind = gkind[k, axis]
            if kind < 0:
                continue
            qn = qx_i if axis == 0 else qy_i
            qt = qy_i if axis == 0 else qx_i
            if kind == WALL:
                qn = -qn
            elif kind == INFLOW:
                qn = values[gedge[k, axis]]
                qt = 0.0
            elif kind == OUTFLOW:
                hb = h[m]
                ub = (qx[m] if axis == 0 else qy[m]) / hb if hb > dry_tol else 0.0
                if ub * ub < g * hb:
                    h_i = values[gedge[k, axis]]
            if axis == 0:
                qx_i = qn
                qy_i = qt
            else:
                qy_i = qn
                qx_i = qt
        h[i] = h_i
        qx[i] = qx_i
        qy[i] = qy_i


@njit(cache=True, inline="always")
def pair_range_2d(p0, p1, pl, pr, nx, ny, M, P, g, dry_tol):
    """pair_pass_2d on the pairs p0 <= p < p1; returns the largest speeds (a_x, a_y) of their particles."""
    H, X, Wx, Wy, Cx, Cy = P[0], P[1], P[2], P[3], P[4], P[5]
    a_x = 0.0
    a_y = 0.0
    for p in range(p0, p1):
        L = pl[p]
        R = pr[p]
        f_h, f_x, f_y = rotated_flux(H[L], Wx[L], Wy[L], H[R], Wx[R], Wy[R], nx[p], ny[p], g, dry_tol)
        x_p, H_p = pair_average(f_h, X[L], H[L], X[R], H[R])
        M[p, 0] = x_p * f_h
        M[p, 1] = x_p * f_x
        M[p, 2] = x_p * f_y
        M[p, 3] = x_p
        M[p, 4] = H_p
        a_x = max(a_x, Cx[L], Cx[R])
        a_y = max(a_y, Cy[L], Cy[R])
    return a_x, a_y


@njit(cache=True, parallel=PARALLEL)
def pair_pass_2d(pl, pr, nx, ny, M, P, g, dry_tol):
    """The rotated flux G_p of every pair in its normal direction on the W states, and the
    pair average on its normal mass flux; returns the largest speeds (a_x, a_y) of the
    particles in pairs. Independent per pair: with PARALLEL the chunks of pairs go to the
    threads, each chunk's largest speeds to its own slot (a maximum is exact: the result is
    the serial pass's)."""
    if PARALLEL:
        n = chunks(pl.size)
        partials = np.empty((n, 2))
        for c in prange(n):
            partials[c, 0], partials[c, 1] = pair_range_2d(c * CHUNK, min(pl.size, (c + 1) * CHUNK), pl, pr, nx, ny,
                                                           M, P, g, dry_tol)
        a_x = 0.0
        a_y = 0.0
        for c in range(n):
            a_x = max(a_x, partials[c, 0])
            a_y = max(a_y, partials[c, 1])
        return a_x, a_y
    return pair_range_2d(0, pl.size, pl, pr, nx, ny, M, P, g, dry_tol)


@njit(cache=True, parallel=PARALLEL)
def primitives_2d(h, qx, qy, z, H, X, Wx, Wy, Cx, Cy, g, dry_tol):
    """P = (H, X, Hu, Hv, |u| + c, |v| + c): _common.primitives's arithmetic on both axes in
    one pass (H, X and c = sqrt(g H) once). The rows come as arguments: views of U and P taken
    inside a parallel function left P unwritten on the threads (Numba 0.68 parfors, seen)."""
    for i in prange(h.size):
        hi = h[i]
        u = qx[i] / hi if hi > dry_tol else 0.0
        v = qy[i] / hi if hi > dry_tol else 0.0
        if HX_VARIABLES:
            Hi = hi + z[i]
            Xi = hi / Hi if Hi > 0.0 else 1.0
        else:
            Hi = hi
            Xi = 1.0
        c = math.sqrt(g * Hi)
        H[i] = Hi
        X[i] = Xi
        Wx[i] = Hi * u
        Wy[i] = Hi * v
        Cx[i] = abs(u) + c
        Cy[i] = abs(v) + c


@njit(cache=True)
def state_fluxes_2d(U, z, pl, pr, nx, ny, M, ghost, mirror, gkind, gedge, values, ghost_pair, ghost_weight,
                    g, dry_tol, P):
    """Ghosts, primitives and pair values of the state U; returns (a_x, a_y) and the rate
    sum ghost_weight * X_ij F_h,ij at which mass enters the real particles."""
    fill_ghosts_2d(U, ghost, mirror, gkind, gedge, values, g, dry_tol)
    primitives_2d(U[0], U[1], U[2], z, P[0], P[1], P[2], P[3], P[4], P[5], g, dry_tol)
    a_x, a_y = pair_pass_2d(pl, pr, nx, ny, M, P, g, dry_tol)
    inflow = 0.0
    for k in range(ghost_pair.size):
        inflow += ghost_weight[k] * M[ghost_pair[k], 0]
    return a_x, a_y, inflow


@njit(cache=True, inline="always")
def gradient_frame(d_x, d_y):
    """(e1, e2): the unit vector of D turned by +45 and -45 degrees (the axes where D = 0)."""
    norm = math.sqrt(d_x * d_x + d_y * d_y)
    if not norm > 0.0:
        return 1.0, 0.0, 0.0, 1.0
    c = d_x / norm * SQRT_HALF
    s = d_y / norm * SQRT_HALF
    return c - s, c + s, c + s, s - c


@njit(cache=True, inline="always")
def particle_range_2d(lo, hi, dt, U, nb_ptr, nb, nb_w, pl, pr, nx, ny, M, S, P, NEW, START, g, dry_tol, depth_tol,
                      beta):
    """NEW = an Euler step of length dt from U with the pair values at hand (with STAGES > 1
    combined with U^n = START as (1 - beta) U^n + beta (Euler step)): for each real particle
    the flux sums 2 sum_j c_ij sigma_ij (X G)_p and the vector moments of the X-bar average and
    the source with the vector weights w_j grad W_ij; then per component e of the frame
    (e1, e2), X-bar_e = xbar_average(N.e, D.e, s.e, scale, X~) and the momentum source
    source(a.e, b.e, s.e, dz.e, X-bar_e, ...) along e.

    Over the real particles lo <= i < hi (a gather: each writes only its own values). Returns
    (bad, not_finite, clamped, outside, excursion) as _sph_loop.particle_range: the X-bar
    range check counts a particle once if either component falls outside."""
    h, qx, qy = U[0], U[1], U[2]
    H, X = P[0], P[1]
    bad = -1
    not_finite = False
    clamped = 0
    outside = 0
    excursion = 0.0
    for i in range(lo, hi):
        x_t = X[i]
        mass = 0.0
        mom_x = 0.0
        mom_y = 0.0
        n_x = 0.0
        n_y = 0.0
        d_x = 0.0
        d_y = 0.0
        a_x = 0.0
        a_y = 0.0
        b_x = 0.0
        b_y = 0.0
        xlo = x_t
        xhi = x_t
        if NB_WIDTH > 0:
            k0 = i * NB_WIDTH
            k1 = k0 + NB_WIDTH
        else:
            k0 = nb_ptr[i]
            k1 = nb_ptr[i + 1]
        for k in range(k0, k1):
            p = nb[k] >> 1
            w = nb_w[k]
            # w n_LR: the product the vector weight was stored as (bit for bit).
            wx = nx[p] * w
            wy = ny[p] * w
            x_p = M[p, 3]
            H_p = M[p, 4]
            z_p = H_p * (1.0 - x_p)
            mass += w * M[p, 0]
            mom_x += w * M[p, 1]
            mom_y += w * M[p, 2]
            xx = x_p * x_p
            dx_p = x_p - x_t
            xhz = x_p * H_p * z_p
            n_x += wx * xx
            n_y += wy * xx
            d_x += wx * dx_p
            d_y += wy * dx_p
            a_x += wx * xhz
            a_y += wy * xhz
            b_x += wx * z_p
            b_y += wy * z_p
            xlo = min(xlo, x_p)
            xhi = max(xhi, x_p)
        # The frame (e1, e2) of the X-bar components: the axes, or (XBAR_FRAME_GRADIENT) the
        # directions at +-45 degrees to D = sum_j (X_ij - X~_i) w_ij, where both components of D
        # are |D| / sqrt(2): X-bar_e = N.e / (2 D.e) is then bounded wherever D is not small.
        e1x, e1y, e2x, e2y = 1.0, 0.0, 0.0, 1.0
        scale_1, scale_2 = S[2, i], S[3, i]
        if HX_VARIABLES and XBAR_FRAME_GRADIENT:
            e1x, e1y, e2x, e2y = gradient_frame(d_x, d_y)
            scale_1 = S[6, i]
            scale_2 = S[6, i]
        s1 = S[0, i] * e1x + S[1, i] * e1y
        s2 = S[0, i] * e2x + S[1, i] * e2y
        if HX_VARIABLES:
            xbar_1 = xbar_average(n_x * e1x + n_y * e1y, d_x * e1x + d_y * e1y, s1, scale_1, x_t)
            xbar_2 = xbar_average(n_x * e2x + n_y * e2y, d_x * e2x + d_y * e2y, s2, scale_2, x_t)
            lo = min(xbar_1, xbar_2)
            hi = max(xbar_1, xbar_2)
            if lo < xlo - 1e-12 or hi > xhi + 1e-12:
                xlo = x_t
                xhi = x_t
                for k in range(k0, k1):
                    e = nb[k]
                    x_j = X[pl[e >> 1] if e & 1 else pr[e >> 1]]
                    xlo = min(xlo, x_j)
                    xhi = max(xhi, x_j)
                gap = max(xlo - lo, hi - xhi)
                if gap > 1e-12:
                    outside += 1
                    excursion = max(excursion, gap)
        else:
            xbar_1 = x_t
            xbar_2 = x_t
        src_1 = source(a_x * e1x + a_y * e1y, b_x * e1x + b_y * e1y, s1, S[4, i] * e1x + S[5, i] * e1y, xbar_1,
                       H[i], x_t, h[i], g)
        src_2 = source(a_x * e2x + a_y * e2y, b_x * e2x + b_y * e2y, s2, S[4, i] * e2x + S[5, i] * e2y, xbar_2,
                       H[i], x_t, h[i], g)
        s_x = src_1 * e1x + src_2 * e2x
        s_y = src_1 * e1y + src_2 * e2y
        hn = h[i] - 2.0 * dt * mass
        qxn = qx[i] - 2.0 * dt * mom_x + dt * s_x
        qyn = qy[i] - 2.0 * dt * mom_y + dt * s_y
        if STAGES > 1 and beta != 1.0:
            hn = START[0, i] + beta * (hn - START[0, i])
            qxn = START[1, i] + beta * (qxn - START[1, i])
            qyn = START[2, i] + beta * (qyn - START[2, i])
        if not (math.isfinite(hn) and math.isfinite(qxn) and math.isfinite(qyn)):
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
            qxn = 0.0
            qyn = 0.0
        NEW[0, i] = hn
        NEW[1, i] = qxn
        NEW[2, i] = qyn
    return bad, not_finite, clamped, outside, excursion


@njit(cache=True)
def particle_pass_2d(dt, n_real, U, nb_ptr, nb, nb_w, pl, pr, nx, ny, M, S, P, NEW, START, g, dry_tol, depth_tol,
                     beta):
    """particle_range_2d on every real particle (on the threads with PARALLEL)."""
    if PARALLEL:
        return threaded_particle_pass_2d(dt, n_real, U, nb_ptr, nb, nb_w, pl, pr, nx, ny, M, S, P, NEW, START, g,
                                         dry_tol, depth_tol, beta)
    return particle_range_2d(0, n_real, dt, U, nb_ptr, nb, nb_w, pl, pr, nx, ny, M, S, P, NEW, START, g, dry_tol,
                             depth_tol, beta)


@njit(cache=True, parallel=PARALLEL)
def threaded_particle_pass_2d(dt, n_real, U, nb_ptr, nb, nb_w, pl, pr, nx, ny, M, S, P, NEW, START, g, dry_tol,
                              depth_tol, beta):
    """particle_range_2d on chunks of CHUNK particles on the threads; each chunk's outcome goes
    to its own slot, read in particle order, so that the first bad particle, the counts
    before it and the largest excursion are the serial pass's (as _sph_loop.threaded_particle_pass)."""
    n = chunks(n_real)
    chunk_bad, chunk_not_finite, chunk_clamped, chunk_outside, chunk_excursion = chunk_slots(n)
    for c in prange(n):
        lo = c * CHUNK
        b, f, cl, o, e = particle_range_2d(lo, min(n_real, lo + CHUNK), dt, U, nb_ptr, nb, nb_w, pl, pr, nx, ny, M,
                                           S, P, NEW, START, g, dry_tol, depth_tol, beta)
        chunk_bad[c] = b
        chunk_not_finite[c] = f
        chunk_clamped[c] = cl
        chunk_outside[c] = o
        chunk_excursion[c] = e
    return first_bad_chunk(chunk_bad, chunk_not_finite, chunk_clamped, chunk_outside, chunk_excursion)


@njit(cache=True)
def copy_particles(source_stack, target_stack, n_real):
    """The real particles (the first n_real) of a stack of fields into another."""
    for m in range(source_stack.shape[0]):
        for i in range(n_real):
            target_stack[m, i] = source_stack[m, i]


@njit(cache=True)
def step_stages_2d(dt, retry, inflow, n_real, U, z, pl, pr, nx, ny, M, ghost, mirror, gkind, gedge, values,
                   ghost_pair, ghost_weight, nb_ptr, nb, nb_w, S, g, dry_tol, depth_tol, P, NEW, START):
    """The STAGES stages of one step of length dt from U^n = U (a copy in START when
    STAGES > 1). The first stage's pair values are at hand (mass inflow rate ``inflow``)
    unless ``retry``. U^{n+1} is left in NEW and U back at U^n. Returns (bad, not_finite,
    clamped, outside, excursion, the mass that entered during the step)."""
    clamped = 0
    outside = 0
    excursion = 0.0
    boundary_mass = 0.0
    bad = -1
    not_finite = False
    for stage in range(STAGES):
        if stage > 0 or retry:
            _, _, inflow = state_fluxes_2d(U, z, pl, pr, nx, ny, M, ghost, mirror, gkind, gedge, values, ghost_pair,
                                           ghost_weight, g, dry_tol, P)
        bad, not_finite, c, o, e = particle_pass_2d(dt, n_real, U, nb_ptr, nb, nb_w, pl, pr, nx, ny, M, S, P, NEW,
                                                    START, g, dry_tol, depth_tol, BETA[stage])
        clamped += c
        outside += o
        excursion = max(excursion, e)
        if bad >= 0:
            break
        # As in _sph_loop.runge_kutta_step: what entered by this stage is beta (what entered
        # by the previous one + dt * inflow).
        boundary_mass = BETA[stage] * (boundary_mass + dt * inflow)
        if stage < STAGES - 1:
            copy_particles(NEW, U, n_real)
    if STAGES > 1:
        copy_particles(START, U, n_real)
    return bad, not_finite, clamped, outside, excursion, boundary_mass


@njit(cache=True)
def sph2d_run(U, z, n_real, pl, pr, nx, ny, M, ghost, mirror, gkind, gedge, values, ghost_pair, ghost_weight,
              nb_ptr, nb, nb_w, S, g, cfl, t_end, max_steps, stop_step, dry_tol, depth_tol, steady_tol,
              max_dt_halvings, P, NEW, START, diag):
    """Steps of the 2D hybrid scheme with the compiled-in integrator until t_end (or failure,
    or steady state); resumable like _sph_loop.sph_run. The time step is
    dt = cfl / max(s_x a_x, s_y a_y) with s_k = max_i sum_j |w_j dW_ij/dx_k| and a_x, a_y
    the largest |u| + c, |v| + c: on a square lattice with nearest neighbours the cells'
    dt = cfl min(dx / a_x, dy / a_y), and along x the 1D particle loop's dt.

    The accepted step's NEW becomes the state by swapping the two buffers instead of a serial
    O(N) copy (as _fv2d_loop.fv2d_run); the state is copied back into U once at the end if
    it was left in NEW's buffer. The ghosts of the new state are filled at the next step's
    start, as before."""
    state, spare = U, NEW
    swapped = False
    t = diag[D_TIME]
    step = int(diag[D_STEPS])
    status = RUNNING
    if step == 0:
        diag[D_DT_MIN] = math.inf
    s_x = 0.0
    s_y = 0.0
    for i in range(n_real):
        s_x = max(s_x, S[2, i])
        s_y = max(s_y, S[3, i])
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
            copy_particles(state, START, n_real)
        a_x, a_y, inflow = state_fluxes_2d(state, z, pl, pr, nx, ny, M, ghost, mirror, gkind, gedge, values, ghost_pair,
                                           ghost_weight, g, dry_tol, P)
        rate = max(s_x * a_x, s_y * a_y)
        dt = cfl / rate if rate > 0.0 else t_end - t
        if t + dt > t_end:
            dt = t_end - t
        bad = -1
        not_finite = False
        clamped = 0
        outside = 0
        excursion = 0.0
        boundary_mass = 0.0
        for halving in range(MAX_DT_HALVINGS + 1):
            bad, not_finite, clamped, outside, excursion, boundary_mass = step_stages_2d(
                dt, halving > 0, inflow, n_real, state, z, pl, pr, nx, ny, M, ghost, mirror, gkind, gedge, values,
                ghost_pair, ghost_weight, nb_ptr, nb, nb_w, S, g, dry_tol, depth_tol, P, spare, START)
            if not_finite:
                status = NOT_FINITE
            if bad < 0 or status == NOT_FINITE:
                break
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
        if steady_tol > 0.0 or t + dt >= t_end or step + 1 >= max_steps or step + 1 >= stop_step:
            for m in range(3):
                for i in range(n_real):
                    residual = max(residual, abs(spare[m, i] - state[m, i]))
        state, spare = spare, state
        swapped = not swapped
        t += dt
        step += 1
        diag[D_XBAR_OUTSIDE_2D] += outside
        diag[D_XBAR_EXCURSION_2D] = max(diag[D_XBAR_EXCURSION_2D], excursion)
        diag[D_CLAMPED] += clamped
        diag[D_BOUNDARY_MASS] += boundary_mass
        diag[D_DT_MIN] = min(diag[D_DT_MIN], dt)
        diag[D_DT_MAX] = max(diag[D_DT_MAX], dt)
        diag[D_RESIDUAL] = residual / dt
        if steady_tol > 0.0 and residual / dt < steady_tol:
            status = FINISHED
    if swapped:
        copy_particles(state, U, n_real)
    diag[D_STEPS] = step
    diag[D_TIME] = t
    diag[D_STATUS] = status
