# Template of the 2D finite-volume time loop on Cartesian cells (docs/numerics.md, "Two
# dimensions on cells"); see codegen.py. Built after _common.py and _rotated_flux.py.
# The (nx + 2) x (ny + 2) cells, real ones 1..nx by 1..ny inside one ghost layer, are stored
# flat, cell (i, j) at k = i * (ny + 2) + j, so that every array is one row of a stack:
#   U = (h, hu, hv)                       the state, also NEW (the next state; the two swap
#                                         after each step) and START (U^n)
#   P = (H, X, W_x, W_y, C_x, C_y)        primitives on W = (H, H u, H v), speeds |u| + c, |v| + c;
#       with HYDROSTATIC_RECONSTRUCTION W_x / H and W_y / H in the slots of W
#   FX, FY = (f_h, f_qx, f_qy, a, b)      x-faces (k, k + ny + 2) at k and y-faces (k, k + 1) at k:
#       fluxes, and the face values the source needs (a, b) = the upwind (X, H), or the squared
#       reconstructed depths (h_{f-}^2, h_{f+}^2) with HYDROSTATIC_RECONSTRUCTION.
# Compile-time flags as in _fv_loop.py: HX_VARIABLES, DRY, HYDROSTATIC_RECONSTRUCTION, STAGES, BETA;
# PARALLEL: the face and cell passes run row by row on the threads (docs/architecture.md,
# "Threads"), with the serial loop's arithmetic in every face and cell.

# The diagnostics slots D_* and MAX_DT_HALVINGS are in _common.py.


@njit(cache=True)
def fill_ghost(h, qn, qt, ghost, mirror, edge, kind, value, g, dry_tol):
    """One ghost cell from its mirror (spec section 8), with qn the discharge normal to the
    edge and qt the tangential one: a wall reverses qn, an inflow prescribes qn (and no qt),
    an outflow prescribes h while the edge cell's normal flow is subcritical."""
    if kind == WALL:
        h[ghost] = h[mirror]
        qn[ghost] = -qn[mirror]
        qt[ghost] = qt[mirror]
    elif kind == INFLOW:
        h[ghost] = h[mirror]
        qn[ghost] = value
        qt[ghost] = 0.0
    elif kind == OUTFLOW:
        hb = h[edge]
        ub = qn[edge] / hb if hb > dry_tol else 0.0
        h[ghost] = value if ub * ub < g * hb else h[mirror]
        qn[ghost] = qn[mirror]
        qt[ghost] = qt[mirror]
    else:
        h[ghost] = h[mirror]
        qn[ghost] = qn[mirror]
        qt[ghost] = qt[mirror]


@njit(cache=True)
def apply_boundaries_2d(U, nx, ny, kinds, values, g, dry_tol):
    """The ghost layer of every edge (left, right, bottom, top); the corners are never read."""
    ny2 = ny + 2
    h, qx, qy = U[0], U[1], U[2]
    for j in range(1, ny + 1):
        for side in range(2):
            ghost = j if side == 0 else (nx + 1) * ny2 + j
            edge = ny2 + j if side == 0 else nx * ny2 + j
            mirror = edge
            if kinds[side] == PERIODIC:
                mirror = nx * ny2 + j if side == 0 else ny2 + j
            fill_ghost(h, qx, qy, ghost, mirror, edge, kinds[side], values[side], g, dry_tol)
    for i in range(1, nx + 1):
        for side in range(2):
            ghost = i * ny2 if side == 0 else i * ny2 + ny + 1
            edge = i * ny2 + 1 if side == 0 else i * ny2 + ny
            mirror = edge
            if kinds[2 + side] == PERIODIC:
                mirror = i * ny2 + ny if side == 0 else i * ny2 + 1
            fill_ghost(h, qy, qx, ghost, mirror, edge, kinds[2 + side], values[2 + side], g, dry_tol)


# The faces along the axes: rotated_flux (_rotated_flux.py) with n = (1, 0) on the x-faces and
# n = (0, 1) on the y-faces written out, its arithmetic to the bit, compiled per axis. The
# factors 1 are left out (x * 1 = x exactly); the terms times 0 are kept, since they decide
# the sign of a zero (a wall ghost's normal discharge -0 plus 0 * q_t is +0) and the results
# must stay rotated_flux's bit for bit.


@njit(cache=True, inline="always")
def tangential_velocity(qt, h, dry_tol):
    """q_t / h, 0 on a dry side (rotated_flux's v_t)."""
    return qt / h if h > dry_tol else 0.0


@njit(cache=True, inline="always")
def axis_flux(along_x, h_l, qx_l, qy_l, h_r, qx_r, qy_r, g, dry_tol):
    """rotated_flux(h_l, qx_l, qy_l, h_r, qx_r, qy_r, n, g, dry_tol) with n = (1, 0) if
    along_x else (0, 1) (t = (0, 1), (-1, 0)), to the bit: (f_h, f_qx, f_qy).

    Both sides' tangential velocities are computed and the upwind one selected, where
    rotated_flux branches on the sign of f_h and divides once: the same quotient is taken, so
    the bits are the same, and the branch is gone. In water at rest the round-off velocities
    give f_h an irregular sign from face to face, a branch often mispredicted (docs/numerics.md,
    section 20, "The upwind side by selection")."""
    if along_x:
        f_h, f_n = flux(h_l, qx_l + qy_l * 0.0, h_r, qx_r + qy_r * 0.0, g)
        v_l = tangential_velocity(qy_l - qx_l * 0.0, h_l, dry_tol)
        v_r = tangential_velocity(qy_r - qx_r * 0.0, h_r, dry_tol)
        f_t = f_h * (v_l if f_h > 0.0 else v_r)
        return f_h, f_n - f_t * 0.0, f_n * 0.0 + f_t
    f_h, f_n = flux(h_l, qx_l * 0.0 + qy_l, h_r, qx_r * 0.0 + qy_r, g)
    v_l = tangential_velocity(qy_l * 0.0 - qx_l, h_l, dry_tol)
    v_r = tangential_velocity(qy_r * 0.0 - qx_r, h_r, dry_tol)
    f_t = f_h * (v_l if f_h > 0.0 else v_r)
    return f_h, f_n * 0.0 - f_t, f_n + f_t * 0.0


@njit(cache=True, parallel=PARALLEL)
def velocities_of_w(H, Wx, Wy, dry_tol):
    """HYDROSTATIC_RECONSTRUCTION: W_x / H and W_y / H once per cell, in place (the faces used
    to divide at both sides of every face), vectorised."""
    for k in prange(H.size):
        Hk = H[k]
        Wx[k] = Wx[k] / Hk if Hk > dry_tol else 0.0
        Wy[k] = Wy[k] / Hk if Hk > dry_tol else 0.0


@njit(cache=True, inline="always")
def face(F, k, r, along_x, P, z, g, dry_tol):
    """The face between cells k and r (r = k + ny2 on an x-face, k + 1 on a y-face): its
    fluxes and the face values (a, b) the source needs, into F at k."""
    H, X, Wx, Wy = P[0], P[1], P[2], P[3]
    if HYDROSTATIC_RECONSTRUCTION:
        # h_{f-} = max(0, h_L + Z_L - max(Z_L, Z_R)), velocities kept (Audusse et al. 2004);
        # the slots of W hold the velocities here (velocities_of_w).
        z_star = max(z[k], z[r])
        h_l = max(0.0, H[k] + z[k] - z_star)
        h_r = max(0.0, H[r] + z[r] - z_star)
        f_h, f_x, f_y = axis_flux(along_x, h_l, h_l * Wx[k], h_l * Wy[k], h_r, h_r * Wx[r], h_r * Wy[r], g, dry_tol)
        F[0, k] = f_h
        F[1, k] = f_x
        F[2, k] = f_y
        F[3, k] = h_l * h_l
        F[4, k] = h_r * h_r
    else:
        f_h, f_x, f_y = axis_flux(along_x, H[k], Wx[k], Wy[k], H[r], Wx[r], Wy[r], g, dry_tol)
        x_f, H_f = pair_average(f_h, X[k], H[k], X[r], H[r])
        F[0, k] = x_f * f_h
        F[1, k] = x_f * f_x
        F[2, k] = x_f * f_y
        F[3, k] = x_f
        F[4, k] = H_f


@njit(cache=True, inline="always")
def axis_faces_row(along_x, i, amax, P, z, g, dry_tol, F, C, stride, j0, j1, ny2):
    """The faces between cells k = i ny2 + j and k + stride, j0 <= j < j1 (one row of faces);
    returns max(amax, the largest speed C of their cells)."""
    for j in range(j0, j1):
        k = i * ny2 + j
        r = k + stride
        face(F, k, r, along_x, P, z, g, dry_tol)
        amax = max(amax, C[k], C[r])
    return amax


@njit(cache=True, parallel=PARALLEL)
def x_faces(P, z, g, dry_tol, FX, nx, ny):
    """The x-faces (k, k + ny + 2), rows i = 0..nx, j = 1..ny; returns the largest speed C_x of
    their cells. With PARALLEL the rows go to the threads (each face is written by its row
    alone) and their largest speeds are combined after."""
    ny2 = ny + 2
    amax = 0.0
    if PARALLEL:
        row_max = np.empty(nx + 1)
        for i in prange(nx + 1):
            row_max[i] = axis_faces_row(True, i, 0.0, P, z, g, dry_tol, FX, P[4], ny2, 1, ny + 1, ny2)
        return largest(row_max)
    for i in range(nx + 1):
        amax = axis_faces_row(True, i, amax, P, z, g, dry_tol, FX, P[4], ny2, 1, ny + 1, ny2)
    return amax


@njit(cache=True, parallel=PARALLEL)
def y_faces(P, z, g, dry_tol, FY, nx, ny):
    """The y-faces (k, k + 1), rows i = 1..nx, j = 0..ny; returns the largest speed C_y of
    their cells (threads as x_faces)."""
    ny2 = ny + 2
    amax = 0.0
    if PARALLEL:
        row_max = np.empty(nx)
        for i in prange(1, nx + 1):
            row_max[i - 1] = axis_faces_row(False, i, 0.0, P, z, g, dry_tol, FY, P[5], 1, 0, ny + 1, ny2)
        return largest(row_max)
    for i in range(1, nx + 1):
        amax = axis_faces_row(False, i, amax, P, z, g, dry_tol, FY, P[5], 1, 0, ny + 1, ny2)
    return amax


@njit(cache=True)
def state_fluxes_2d(U, z, nx, ny, kinds, values, g, dry_tol, P, FX, FY):
    """Ghosts, primitive variables and the fluxes of every face of the state U; returns the
    largest speeds (a_x, a_y) on the x- and y-faces."""
    apply_boundaries_2d(U, nx, ny, kinds, values, g, dry_tol)
    # The 1D primitives, once per axis (H and X come out the same both times).
    primitives(U[0], U[1], z, P[0], P[1], P[2], P[4], g, dry_tol)
    primitives(U[0], U[2], z, P[0], P[1], P[3], P[5], g, dry_tol)
    if HYDROSTATIC_RECONSTRUCTION:
        velocities_of_w(P[0], P[2], P[3], dry_tol)
    a_x = x_faces(P, z, g, dry_tol, FX, nx, ny)
    a_y = y_faces(P, z, g, dry_tol, FY, nx, ny)
    return a_x, a_y


@njit(cache=True, inline="always")
def cell_row_2d(i, clamped, lam_x, lam_y, ny, U, z, g, dry_tol, depth_tol, P, FX, FY, NEW, START, beta):
    """cell_pass_2d on the cells of row i (a gather of their faces' fluxes: the row writes
    only its own cells); returns (bad, not_finite, clamped + the depths it clamped), at the
    row's first bad cell."""
    ny2 = ny + 2
    h, qx, qy = U[0], U[1], U[2]
    H, X = P[0], P[1]
    for j in range(1, ny + 1):
        k = i * ny2 + j
        w = k - ny2  # the x-face on the left is that of the cell on the left
        s = k - 1  # the y-face below
        if HYDROSTATIC_RECONSTRUCTION:
            src_x = 0.5 * g * (FX[3, k] - FX[4, w])
            src_y = 0.5 * g * (FY[3, k] - FY[4, s])
        else:
            src_x = source(FX[3, w], FX[4, w], FX[3, k], FX[4, k], X[k], H[k], h[k], z[w], z[k + ny2], g)
            src_y = source(FY[3, s], FY[4, s], FY[3, k], FY[4, k], X[k], H[k], h[k], z[s], z[k + 1], g)
        hn = h[k] - (lam_x * (FX[0, k] - FX[0, w]) + lam_y * (FY[0, k] - FY[0, s]))
        qxn = qx[k] - lam_x * (FX[1, k] - FX[1, w]) + lam_x * src_x - lam_y * (FY[1, k] - FY[1, s])
        qyn = qy[k] - lam_y * (FY[2, k] - FY[2, s]) + lam_y * src_y - lam_x * (FX[2, k] - FX[2, w])
        if STAGES > 1 and beta != 1.0:
            hn = START[0, k] + beta * (hn - START[0, k])
            qxn = START[1, k] + beta * (qxn - START[1, k])
            qyn = START[2, k] + beta * (qyn - START[2, k])
        if not (math.isfinite(hn) and math.isfinite(qxn) and math.isfinite(qyn)):
            return k, True, clamped
        if hn < 0.0:
            if hn < -depth_tol:
                return k, False, clamped
            hn = 0.0
            clamped += 1
        if DRY and hn <= dry_tol:
            qxn = 0.0
            qyn = 0.0
        NEW[0, k] = hn
        NEW[1, k] = qxn
        NEW[2, k] = qyn
    return -1, False, clamped


@njit(cache=True, parallel=PARALLEL)
def cell_pass_2d(lam_x, lam_y, nx, ny, U, z, g, dry_tol, depth_tol, P, FX, FY, NEW, START, beta):
    """NEW = an Euler step from U with the face fluxes at hand, dimension by dimension: the
    x-faces and the x source (lam_x = dt/dx) and the y-faces and the y source (lam_y =
    dt/dy); with STAGES > 1 combined with U^n = START as (1 - beta) U^n + beta (Euler step).
    The mass update adds the two axes' terms first, so that it is symmetric in x and y to
    the bit. Returns (bad, not_finite, clamped) as _fv_loop.cell_pass: the first bad cell in
    the order of the cells. With PARALLEL the rows go to the threads, each row's outcome to
    its own slot, read in row order after, so that the result is the serial one."""
    clamped = 0
    if PARALLEL:
        row_bad = np.empty(nx, dtype=np.int64)
        row_not_finite = np.empty(nx, dtype=np.bool_)
        row_clamped = np.empty(nx, dtype=np.int64)
        for i in prange(1, nx + 1):
            b, f, c = cell_row_2d(i, 0, lam_x, lam_y, ny, U, z, g, dry_tol, depth_tol, P, FX, FY, NEW, START, beta)
            row_bad[i - 1] = b
            row_not_finite[i - 1] = f
            row_clamped[i - 1] = c
        for m in range(nx):
            clamped += row_clamped[m]
            if row_bad[m] >= 0:
                return row_bad[m], row_not_finite[m], clamped
        return -1, False, clamped
    for i in range(1, nx + 1):
        bad, not_finite, clamped = cell_row_2d(i, clamped, lam_x, lam_y, ny, U, z, g, dry_tol, depth_tol, P, FX, FY,
                                               NEW, START, beta)
        if bad >= 0:
            return bad, not_finite, clamped
    return -1, False, clamped


@njit(cache=True)
def boundary_inflow(FX, FY, nx, ny, dx, dy):
    """The mass per unit time entering through the four edges (the x edges' faces have length
    dy, the y edges' dx)."""
    ny2 = ny + 2
    total = 0.0
    for j in range(1, ny + 1):
        total += dy * (FX[0, j] - FX[0, nx * ny2 + j])
    for i in range(1, nx + 1):
        total += dx * (FY[0, i * ny2] - FY[0, i * ny2 + ny])
    return total


@njit(cache=True, parallel=PARALLEL)
def copy_real(source_stack, target_stack, nx, ny):
    """The real cells of a stack of fields into another."""
    ny2 = ny + 2
    for m in range(source_stack.shape[0]):
        for i in prange(1, nx + 1):
            for j in range(1, ny + 1):
                target_stack[m, i * ny2 + j] = source_stack[m, i * ny2 + j]


@njit(cache=True, parallel=PARALLEL)
def largest_change_rows(NEW, U, nx, ny):
    """max |NEW - U| over the real cells, row by row on the threads (a maximum: the same in
    any order)."""
    ny2 = ny + 2
    row_max = np.zeros(nx)
    for i in prange(1, nx + 1):
        change = 0.0
        for m in range(3):
            for j in range(1, ny + 1):
                change = max(change, abs(NEW[m, i * ny2 + j] - U[m, i * ny2 + j]))
        row_max[i - 1] = change
    residual = 0.0
    for m in range(nx):
        residual = max(residual, row_max[m])
    return residual


@njit(cache=True)
def step_stages(dt, dx, dy, retry, nx, ny, U, z, kinds, values, g, dry_tol, depth_tol, P, FX, FY, NEW, START):
    """The STAGES stages of one step of length dt from U^n = U (a copy in START when
    STAGES > 1). The first stage's fluxes are at hand unless ``retry``. U^{n+1} is left in
    NEW and U back at U^n. Returns (bad, not_finite, clamped, boundary mass of the step)."""
    clamped = 0
    boundary_mass = 0.0
    bad = -1
    not_finite = False
    for stage in range(STAGES):
        if stage > 0 or retry:
            state_fluxes_2d(U, z, nx, ny, kinds, values, g, dry_tol, P, FX, FY)
        bad, not_finite, c = cell_pass_2d(dt / dx, dt / dy, nx, ny, U, z, g, dry_tol, depth_tol, P, FX, FY,
                                          NEW, START, BETA[stage])
        clamped += c
        if bad >= 0:
            break
        # As in _fv_loop.runge_kutta_step: what entered by this stage is beta (what entered
        # by the previous one + dt * inflow).
        boundary_mass = BETA[stage] * (boundary_mass + dt * boundary_inflow(FX, FY, nx, ny, dx, dy))
        if stage < STAGES - 1:
            copy_real(NEW, U, nx, ny)
    if STAGES > 1:
        copy_real(START, U, nx, ny)
    return bad, not_finite, clamped, boundary_mass


@njit(cache=True)
def fv2d_run(U, z, nx, ny, dx, dy, kinds, values, g, cfl, t_end, max_steps, stop_step, dry_tol, depth_tol,
             steady_tol, max_dt_halvings, P, FX, FY, NEW, START, diag):
    """Steps of the 2D finite-volume scheme with the compiled-in integrator until t_end (or
    failure, or steady state); resumable like _fv_loop.fv_run. The time step is
    dt = cfl min(dx / a_x, dy / a_y) (docs/numerics.md, "Two dimensions on cells").
    The accepted step's NEW becomes the state by swapping the two buffers (no copy); the
    state is copied back into U once at the end if it was left in NEW's buffer."""
    ny2 = ny + 2
    state, spare = U, NEW
    swapped = False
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
            copy_real(state, START, nx, ny)
        a_x, a_y = state_fluxes_2d(state, z, nx, ny, kinds, values, g, dry_tol, P, FX, FY)
        # cfl * dx / a_x exactly as the 1D loop writes it, so that a flow along x has its dt.
        dt = t_end - t
        if a_x > 0.0 or a_y > 0.0:
            dt = min(cfl * dx / a_x if a_x > 0.0 else math.inf, cfl * dy / a_y if a_y > 0.0 else math.inf)
        if t + dt > t_end:
            dt = t_end - t
        bad = -1
        not_finite = False
        clamped = 0
        boundary_mass = 0.0
        for halving in range(MAX_DT_HALVINGS + 1):
            bad, not_finite, clamped, boundary_mass = step_stages(
                dt, dx, dy, halving > 0, nx, ny, state, z, kinds, values, g, dry_tol, depth_tol, P, FX, FY, spare, START)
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
            if PARALLEL:
                residual = largest_change_rows(spare, state, nx, ny)
            else:
                for m in range(3):
                    for i in range(1, nx + 1):
                        for j in range(1, ny + 1):
                            k = i * ny2 + j
                            residual = max(residual, abs(spare[m, k] - state[m, k]))
        state, spare = spare, state
        swapped = not swapped
        t += dt
        step += 1
        diag[D_CLAMPED] += clamped
        diag[D_BOUNDARY_MASS] += boundary_mass
        diag[D_DT_MIN] = min(diag[D_DT_MIN], dt)
        diag[D_DT_MAX] = max(diag[D_DT_MAX], dt)
        diag[D_RESIDUAL] = residual / dt
        if steady_tol > 0.0 and residual / dt < steady_tol:
            status = FINISHED
    if swapped:
        copy_real(state, U, nx, ny)
    diag[D_STEPS] = step
    diag[D_TIME] = t
    diag[D_STATUS] = status
