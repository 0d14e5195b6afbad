# Template of the finite-volume time loop on cells (spec sections 5 and 6); see codegen.py.
# Cells 1..n are real, 0 and n+1 are ghosts; face f lies between cells f and f+1.
# HYDROSTATIC_RECONSTRUCTION (compile-time): Audusse et al. (2004) on U = (h, hu) instead of
# the hydrostatic upwind scheme; the flux is then the only plugin (pair_average and source
# are unbound and their branches are compiled out).

D_STEPS = 0
D_TIME = 1
D_STATUS = 2
D_FAIL_INDEX = 3
D_DT_REDUCTIONS = 4
D_BOUNDARY_MASS = 7
D_CLAMPED = 8
D_DT_MIN = 9
D_DT_MAX = 10
D_RESIDUAL = 11
MAX_DT_HALVINGS = 30


@njit(cache=True)
def face_fluxes(H, X, Wq, C, z, g, dry_tol, FH, FQ, XF, HF):
    """Fluxes at every face, and the face values the source needs: upwind (X, H) for the
    hydrostatic upwind scheme, the squared reconstructed depths (h_{f-}^2, h_{f+}^2) for the
    hydrostatic reconstruction. Returns the largest wave speed."""
    amax = 0.0
    for f in range(FH.size):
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


@njit(cache=True)
def fv_run(h, q, z, dx, ghost, mirror, side, kinds, values, edge,
           g, cfl, t_end, max_steps, stop_step, dry_tol, depth_tol, steady_tol, max_dt_halvings,
           H, X, Wq, C, FH, FQ, XF, HF, h_new, q_new, diag):
    """Explicit Euler steps of the finite-volume scheme until t_end (or failure, or steady state)."""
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
        apply_boundaries(h, q, ghost, mirror, side, kinds, values, edge, g, dry_tol)
        primitives(h, q, z, H, X, Wq, C, g, dry_tol)
        amax = face_fluxes(H, X, Wq, C, z, g, dry_tol, FH, FQ, XF, HF)
        dt = cfl * dx / amax if amax > 0.0 else t_end - t
        if t + dt > t_end:
            dt = t_end - t
        for halving in range(MAX_DT_HALVINGS + 1):
            lam = dt / dx
            bad = -1
            clamped = 0
            for i in range(1, n + 1):
                if HYDROSTATIC_RECONSTRUCTION:
                    # (g/2)(h_{i+1/2-}^2 - h_{i-1/2+}^2): the pressure of the reconstructed states.
                    s = 0.5 * g * (XF[i] - HF[i - 1])
                else:
                    s = source(XF[i - 1], HF[i - 1], XF[i], HF[i], X[i], H[i], h[i], z[i - 1], z[i + 1], g)
                hn = h[i] - lam * (FH[i] - FH[i - 1])
                qn = q[i] - lam * (FQ[i] - FQ[i - 1]) + lam * s
                if not (math.isfinite(hn) and math.isfinite(qn)):
                    bad = i
                    status = NOT_FINITE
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
        diag[D_BOUNDARY_MASS] += dt * (FH[0] - FH[n])
        diag[D_DT_MIN] = min(diag[D_DT_MIN], dt)
        diag[D_DT_MAX] = max(diag[D_DT_MAX], dt)
        diag[D_RESIDUAL] = residual / dt
        if steady_tol > 0.0 and residual / dt < steady_tol:
            status = FINISHED
    diag[D_STEPS] = step
    diag[D_TIME] = t
    diag[D_STATUS] = status
