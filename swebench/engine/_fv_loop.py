# Template of the finite-volume time loop on cells (spec sections 5 and 6); see codegen.py.
# Cells 1..n are real, 0 and n+1 are ghosts; face f lies between cells f and f+1.
# HYDROSTATIC_RECONSTRUCTION (compile-time): Audusse et al. (2004) on U = (h, hu) instead of
# the hydrostatic upwind scheme; the flux is then the only plugin (pair_average and source
# are unbound and their branches are compiled out).
# STAGES, BETA (compile-time): the integrator's stages and Shu-Osher weights beta_k of the Euler
# step in stage k (alpha_k = 1 - beta_k); with one stage the loop is the plain Euler loop.
# FWAVE (compile-time): a fluctuation (f-wave) scheme on U = (h, hu), from _fwave.py (included
# only then): its face pass writes fluxes seen from the left cell, HF = psi and XF = 1 at the
# faces that took the dry fallback, so the update below is U_i -= lam (A+delta_{i-1/2} +
# A-delta_{i+1/2}); with RECONSTRUCT, LeVeque's second-order correction is added to the fluxes
# once dt is known (Euler only).
# RECONSTRUCT (compile-time): MUSCL (docs/numerics.md, "Second order on cells") with the bound
# ``limited_slope``: the face states come from limited slopes, kept in R (4 x cells; empty
# without it): R[0] the cell velocity, R[1..3] the slopes of (depth variable, velocity, level),
# i.e. of (h, u, eta = h + Z) for the hydrostatic reconstruction, of (h, u, H) for the
# hydrostatic upwind scheme (X = h / H at the faces); the sources take the face values.
# (With FWAVE, RECONSTRUCT means the f-wave scheme's second-order wave correction instead.)
# PARALLEL (compile-time; docs/architecture.md, "Threads"): the slopes, face and cell passes
# run in chunks of CHUNK on the threads (the f-wave face pass and its correction stay serial).

# The diagnostics slots D_* and MAX_DT_HALVINGS are in _common.py.


@njit(cache=True, inline="always")
def muscl_variables(i, H, X, z, R):
    """The reconstructed variables of cell i (docs/numerics.md, "Second order on cells"): (h, u, eta = h + Z)
    for the hydrostatic reconstruction, (h = X H, u, H) for the hydrostatic upwind scheme, the
    velocity being R[0, i]. At the lake at rest u and the level (eta, H) are constant; the
    depth is reconstructed itself so that a cell's two face depths average to h_i (positivity)."""
    if HYDROSTATIC_RECONSTRUCTION:
        return H[i], R[0, i], H[i] + z[i]
    return X[i] * H[i], R[0, i], H[i]


@njit(cache=True, parallel=PARALLEL)
def limited_slopes(H, X, Wq, z, ghost, mirror, side, kinds, dry_tol, R):
    """The velocity and the limited slopes of the reconstructed variables of every cell (docs/numerics.md,
    "Second order on cells"). Real cells take limited_slope(backward, forward difference); a
    ghost takes its mirror's slopes across a periodic side, mirrored across a wall (the depth
    and level slopes change sign, the velocity's does not), and none on the other sides."""
    m = H.size
    for i in prange(m):
        R[0, i] = Wq[i] / H[i] if H[i] > dry_tol else 0.0
    for i in prange(1, m - 1):
        d_m, u_m, l_m = muscl_variables(i - 1, H, X, z, R)
        d_i, u_i, l_i = muscl_variables(i, H, X, z, R)
        d_p, u_p, l_p = muscl_variables(i + 1, H, X, z, R)
        R[1, i] = limited_slope(d_i - d_m, d_p - d_i)
        R[2, i] = limited_slope(u_i - u_m, u_p - u_i)
        R[3, i] = limited_slope(l_i - l_m, l_p - l_i)
        if DRY and min(H[i - 1] * X[i - 1], H[i] * X[i], H[i + 1] * X[i + 1]) <= dry_tol:
            # At a shoreline the cells keep their own states (first order): a dry cell's level
            # is its topography, which a slope would carry into the wet neighbour's face.
            R[1, i] = 0.0
            R[2, i] = 0.0
            R[3, i] = 0.0
    for k in range(ghost.size):
        i = ghost[k]
        j = mirror[k]
        kind = kinds[side[k]]
        if kind == PERIODIC:
            sign_level = 1.0
            sign_u = 1.0
        elif kind == WALL:
            sign_level = -1.0
            sign_u = 1.0
        else:
            sign_level = 0.0
            sign_u = 0.0
        R[1, i] = sign_level * R[1, j]
        R[2, i] = sign_u * R[2, j]
        R[3, i] = sign_level * R[3, j]


@njit(cache=True, inline="always")
def muscl_face(f, H, X, z, g, R, FH, FQ, XF, HF):
    """Flux at face f from the reconstructed states of cells f and f + 1 (docs/numerics.md, "Second order
    on cells"), and the face values the source needs, as face_fluxes does from cell states."""
    d_l, u_l, l_l = muscl_variables(f, H, X, z, R)
    d_r, u_r, l_r = muscl_variables(f + 1, H, X, z, R)
    d_l += 0.5 * R[1, f]
    u_l += 0.5 * R[2, f]
    l_l += 0.5 * R[3, f]
    d_r -= 0.5 * R[1, f + 1]
    u_r -= 0.5 * R[2, f + 1]
    l_r -= 0.5 * R[3, f + 1]
    if HYDROSTATIC_RECONSTRUCTION:
        # Audusse et al. (2004) on the reconstructed states, Z_{f-+} = eta_{f-+} - h_{f-+}:
        # h*_{f-+} = max(0, eta_{f-+} - max(Z_{f-}, Z_{f+})), equal wherever eta is.
        z_star = max(l_l - d_l, l_r - d_r)
        h_l = max(0.0, l_l - z_star)
        h_r = max(0.0, l_r - z_star)
        f_h, f_q = flux(h_l, h_l * u_l, h_r, h_r * u_r, g)
        FH[f] = f_h
        FQ[f] = f_q
        XF[f] = h_l * h_l
        HF[f] = h_r * h_r
    else:
        # X = h / H as in primitives (1 where H = 0); 1 exactly on (h, hu), where h is H.
        x_l = d_l / l_l if l_l > 0.0 else 1.0
        x_r = d_r / l_r if l_r > 0.0 else 1.0
        f_h, f_q = flux(l_l, l_l * u_l, l_r, l_r * u_r, g)
        x_f, H_f = pair_average(f_h, x_l, l_l, x_r, l_r)
        FH[f] = x_f * f_h
        FQ[f] = x_f * f_q
        XF[f] = x_f
        HF[f] = H_f


@njit(cache=True, inline="always")
def face_range(f0, f1, amax, H, X, Wq, C, z, g, dry_tol, FH, FQ, XF, HF, R):
    """face_fluxes (not FWAVE) at the faces f0 <= f < f1; returns max(amax, the largest
    wave speed of their cells)."""
    for f in range(f0, f1):
        if RECONSTRUCT:
            muscl_face(f, H, X, z, g, R, FH, FQ, XF, HF)
            amax = max(amax, C[f], C[f + 1])
            continue
        if HYDROSTATIC_RECONSTRUCTION:
            # h_{f-} = max(0, h_L + Z_L - max(Z_L, Z_R)), velocities kept (Audusse et al. 2004).
            z_star = max(z[f], z[f + 1])
            h_l = max(0.0, H[f] + z[f] - z_star)
            h_r = max(0.0, H[f + 1] + z[f + 1] - z_star)
            u_l = Wq[f] / H[f] if H[f] > dry_tol else 0.0
            u_r = Wq[f + 1] / H[f + 1] if H[f + 1] > dry_tol else 0.0
            f_h, f_q = flux(h_l, h_l * u_l, h_r, h_r * u_r, g)
            FH[f] = f_h
            FQ[f] = f_q
            XF[f] = h_l * h_l
            HF[f] = h_r * h_r
        else:
            f_h, f_q = flux(H[f], Wq[f], H[f + 1], Wq[f + 1], g)
            x_f, H_f = pair_average(f_h, X[f], H[f], X[f + 1], H[f + 1])
            FH[f] = x_f * f_h
            FQ[f] = x_f * f_q
            XF[f] = x_f
            HF[f] = H_f
        amax = max(amax, C[f], C[f + 1])
    return amax


@njit(cache=True, parallel=PARALLEL)
def face_fluxes(H, X, Wq, C, z, g, dry_tol, FH, FQ, XF, HF, R):
    """Fluxes at every face, and the face values the source needs: upwind (X, H) for the
    hydrostatic upwind scheme, the squared reconstructed depths (h_{f-}^2, h_{f+}^2) for the
    hydrostatic reconstruction. Returns the largest wave speed. With PARALLEL the chunks of
    faces go to the threads (the f-wave face pass stays serial)."""
    if FWAVE:
        return fwave_faces(H, Wq, z, g, dry_tol, FH, FQ, HF, XF)  # H = h, Wq = hu on (h, hu)
    if PARALLEL:
        partials = np.empty(chunks(FH.size))
        for c in prange(partials.size):
            partials[c] = face_range(c * CHUNK, min(FH.size, (c + 1) * CHUNK), 0.0, H, X, Wq, C, z, g, dry_tol,
                                     FH, FQ, XF, HF, R)
        return largest(partials)
    return face_range(0, FH.size, 0.0, H, X, Wq, C, z, g, dry_tol, FH, FQ, XF, HF, R)


@njit(cache=True, inline="always")
def state_fluxes(h, q, z, ghost, mirror, side, kinds, values, edge, g, dry_tol, H, X, Wq, C, FH, FQ, XF, HF, R):
    """Ghosts, primitive variables and face fluxes of the state (h, q); returns the largest
    wave speed."""
    apply_boundaries(h, q, ghost, mirror, side, kinds, values, edge, g, dry_tol)
    primitives(h, q, z, H, X, Wq, C, g, dry_tol)
    if RECONSTRUCT and not FWAVE:
        limited_slopes(H, X, Wq, z, ghost, mirror, side, kinds, dry_tol, R)
    return face_fluxes(H, X, Wq, C, z, g, dry_tol, FH, FQ, XF, HF, R)


@njit(cache=True, inline="always")
def cell_range(lo, hi, lam, h, q, z, g, dry_tol, depth_tol, H, X, FH, FQ, XF, HF, h_new, q_new, h_n, q_n, beta, R):
    """(h_new, q_new) = an Euler step with lam = dt/dx from (h, q) with the face fluxes at
    hand; with STAGES > 1 it is combined with the step's start U^n = (h_n, q_n) as
    (1 - beta) U^n + beta (Euler step) before the depth is checked.

    Over the cells lo <= i < hi (a gather of their faces: each writes only its own values).
    Returns (bad, not_finite, clamped): the first cell whose depth is negative or non-finite
    (-1: none), whether it is non-finite, and the depths clamped to 0 before it.
    """
    bad = -1
    not_finite = False
    clamped = 0
    for i in range(lo, hi):
        if FWAVE:
            s = HF[i - 1]  # psi of face i - 1/2: the fluxes seen from cell i differ by it there
        elif HYDROSTATIC_RECONSTRUCTION:
            # (g/2)(h_{i+1/2-}^2 - h_{i-1/2+}^2): the pressure of the reconstructed states.
            s = 0.5 * g * (XF[i] - HF[i - 1])
        else:
            s = source(XF[i - 1], HF[i - 1], XF[i], HF[i], X[i], H[i], h[i], z[i - 1], z[i + 1], g)
        if RECONSTRUCT and HYDROSTATIC_RECONSTRUCTION:
            s -= g * h[i] * R[3, i]  # Audusse et al.'s centred term (docs/numerics.md, "Second order on cells")
        hn = h[i] - lam * (FH[i] - FH[i - 1])
        qn = q[i] - lam * (FQ[i] - FQ[i - 1]) + lam * s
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
    return bad, not_finite, clamped


@njit(cache=True, inline="always")
def cell_pass(lam, n, h, q, z, g, dry_tol, depth_tol, H, X, FH, FQ, XF, HF, h_new, q_new, h_n, q_n, beta, R):
    """(h_new, q_new) = an Euler step with lam = dt/dx from (h, q) with the face fluxes at
    hand, combined with U^n = (h_n, q_n) when STAGES > 1 (cell_range on the real cells 1..n;
    on the threads with PARALLEL)."""
    if PARALLEL:
        return threaded_cell_pass(lam, n, h, q, z, g, dry_tol, depth_tol, H, X, FH, FQ, XF, HF, h_new, q_new,
                                  h_n, q_n, beta, R)
    return cell_range(1, n + 1, lam, h, q, z, g, dry_tol, depth_tol, H, X, FH, FQ, XF, HF, h_new, q_new, h_n, q_n,
                      beta, R)


@njit(cache=True, parallel=PARALLEL)
def threaded_cell_pass(lam, n, h, q, z, g, dry_tol, depth_tol, H, X, FH, FQ, XF, HF, h_new, q_new, h_n, q_n, beta, R):
    """cell_range on chunks of CHUNK cells on the threads; each chunk's outcome goes to its
    own slot, read in cell order after, so that the first bad cell and the count of
    clamped depths before it are the serial pass's."""
    m = chunks(n)
    chunk_bad = np.empty(m, dtype=np.int64)
    chunk_not_finite = np.empty(m, dtype=np.bool_)
    chunk_clamped = np.empty(m, dtype=np.int64)
    for c in prange(m):
        lo = 1 + c * CHUNK
        b, f, cl = cell_range(lo, min(n + 1, lo + CHUNK), lam, h, q, z, g, dry_tol, depth_tol, H, X, FH, FQ, XF, HF,
                              h_new, q_new, h_n, q_n, beta, R)
        chunk_bad[c] = b
        chunk_not_finite[c] = f
        chunk_clamped[c] = cl
    clamped = 0
    for c in range(m):
        clamped += chunk_clamped[c]
        if chunk_bad[c] >= 0:
            return chunk_bad[c], chunk_not_finite[c], clamped
    return -1, False, clamped


@njit(cache=True)
def runge_kutta_step(dt, dx, retry, h, q, z, ghost, mirror, side, kinds, values, edge, g, dry_tol, depth_tol,
                     H, X, Wq, C, FH, FQ, XF, HF, h_new, q_new, h_n, q_n, R):
    """The STAGES stages of one step of length dt from U^n = (h, q), a copy of which is in
    (h_n, q_n). The first stage's face fluxes are at hand unless ``retry`` (a retry with a
    halved dt). Ghosts are set before, and the depth checked after, every stage; U^{n+1} is
    left in (h_new, q_new) and (h, q) back at U^n, as after an Euler step.

    Returns cell_pass's (bad, not_finite, clamped) over all the stages, and the mass that
    entered through the boundaries during the step.
    """
    n = h.size - 2
    lam = dt / dx
    clamped = 0
    boundary_mass = 0.0
    bad = -1
    not_finite = False
    for stage in range(STAGES):
        if stage > 0 or retry:
            state_fluxes(h, q, z, ghost, mirror, side, kinds, values, edge, g, dry_tol, H, X, Wq, C, FH, FQ, XF, HF, R)
        bad, not_finite, c = cell_pass(lam, n, h, q, z, g, dry_tol, depth_tol, H, X, FH, FQ, XF, HF,
                                       h_new, q_new, h_n, q_n, BETA[stage], R)
        clamped += c
        if bad >= 0:
            break
        # Stage mass = (1 - beta) M^n + beta (previous stage's + dt * inflow): what entered by
        # this stage is beta (what entered by the previous one + dt * inflow).
        boundary_mass = BETA[stage] * (boundary_mass + dt * (FH[0] - FH[n]))
        if stage < STAGES - 1:
            for i in range(1, n + 1):
                h[i] = h_new[i]
                q[i] = q_new[i]
    for i in range(1, n + 1):
        h[i] = h_n[i]
        q[i] = q_n[i]
    return bad, not_finite, clamped, boundary_mass


@njit(cache=True)
def fv_run(h, q, z, dx, ghost, mirror, side, kinds, values, edge,
           g, cfl, t_end, max_steps, stop_step, dry_tol, depth_tol, steady_tol, max_dt_halvings,
           H, X, Wq, C, FH, FQ, XF, HF, h_new, q_new, h_n, q_n, R, diag):
    """Steps of the finite-volume scheme with the compiled-in integrator until t_end (or
    failure, or steady state). h_n, q_n keep U^n during a multi-stage step (empty for Euler);
    R the reconstruction's velocities and slopes (empty without RECONSTRUCT)."""
    n = h.size - 2
    # Resumes where the last call stopped: the driver calls again until the status changes.
    t = diag[D_TIME]
    step = int(diag[D_STEPS])
    status = RUNNING
    if step == 0:
        diag[D_DT_MIN] = math.inf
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
            for i in range(1, n + 1):
                h_n[i] = h[i]
                q_n[i] = q[i]
        # The time step is chosen once, from the state at the start of the step.
        apply_boundaries(h, q, ghost, mirror, side, kinds, values, edge, g, dry_tol)
        primitives(h, q, z, H, X, Wq, C, g, dry_tol)
        if RECONSTRUCT and not FWAVE:
            limited_slopes(H, X, Wq, z, ghost, mirror, side, kinds, dry_tol, R)
        amax = face_fluxes(H, X, Wq, C, z, g, dry_tol, FH, FQ, XF, HF, R)  # state_fluxes, written out
        dt = cfl * dx / amax if amax > 0.0 else t_end - t
        if t + dt > t_end:
            dt = t_end - t
        for halving in range(MAX_DT_HALVINGS + 1):
            if FWAVE:
                if RECONSTRUCT:
                    # The correction depends on dt: added (afresh on a retry) once dt is known.
                    # X, C (free after the f-wave face pass) and h_n, q_n (one Euler stage) hold the waves.
                    fwave_corrections(dt / dx, H, Wq, g, dry_tol, FH, FQ, HF, XF, kinds[0] == PERIODIC, X, C, h_n, q_n)
            if STAGES == 1 and PARALLEL:
                bad, not_finite, clamped = threaded_cell_pass(dt / dx, n, h, q, z, g, dry_tol, depth_tol, H, X, FH, FQ,
                                                              XF, HF, h_new, q_new, h_n, q_n, 1.0, R)
                boundary_mass = dt * (FH[0] - FH[n])
            elif STAGES == 1:
                # cell_pass written out: called, its many arrays cost about 100 ns a step
                # (10 % at N = 100), even with inline="always".
                lam = dt / dx
                bad = -1
                not_finite = False
                clamped = 0
                for i in range(1, n + 1):
                    if FWAVE:
                        s = HF[i - 1]  # psi of face i - 1/2 (see cell_pass)
                    elif HYDROSTATIC_RECONSTRUCTION:
                        # (g/2)(h_{i+1/2-}^2 - h_{i-1/2+}^2): the pressure of the reconstructed states.
                        s = 0.5 * g * (XF[i] - HF[i - 1])
                    else:
                        s = source(XF[i - 1], HF[i - 1], XF[i], HF[i], X[i], H[i], h[i], z[i - 1], z[i + 1], g)
                    if RECONSTRUCT and HYDROSTATIC_RECONSTRUCTION:
                        s -= g * h[i] * R[3, i]  # Audusse et al.'s centred term (docs/numerics.md, "Second order on cells")
                    hn = h[i] - lam * (FH[i] - FH[i - 1])
                    qn = q[i] - lam * (FQ[i] - FQ[i - 1]) + lam * s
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
                boundary_mass = dt * (FH[0] - FH[n])
            else:
                bad, not_finite, clamped, boundary_mass = runge_kutta_step(
                    dt, dx, halving > 0, h, q, z, ghost, mirror, side, kinds, values, edge, g, dry_tol, depth_tol,
                    H, X, Wq, C, FH, FQ, XF, HF, h_new, q_new, h_n, q_n, R)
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
            for i in range(1, n + 1):
                residual = max(residual, abs(h_new[i] - h[i]), abs(q_new[i] - q[i]))
        for i in range(1, n + 1):
            h[i] = h_new[i]
            q[i] = q_new[i]
        t += dt
        step += 1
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
