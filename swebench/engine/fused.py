"""Hand-fused loops of fixed combinations, as speed floors for the benchmarks.

Both use the HLL flux (Davis speeds) on W = (H, Hu), upwind (X, H), inflow discharge on the
left and outflow height (while subcritical) on the right, and are the same arithmetic as
the plugin-composed engine with its defaults, written as one function with everything
inlined by hand and every index known:

- ``fused_hydrostatic_upwind``: the finite-volume scheme with the Berthon-Foucher source;
- ``fused_sph_nearest``: the hybrid SPH scheme with the conservative source and the X-bar
  average on a uniform lattice with nearest-neighbour support (each particle has its two
  neighbours, weights ``w_minus`` and ``w_plus``), i.e. the talk's table configuration.
"""

import math

import numba
import numpy as np

# The upwind pair average's tie band, to the bit (plugins/averages.py, ``upwind_pair``): a
# mass flux with f_h^2 <= 1e-24 * 9.81 * max(H_L, H_R)^3 is round-off and takes the drier side.
TIE_SQUARED_G = 1e-12 * 1e-12 * 9.81


@numba.njit(cache=True, error_model="numpy", inline="always")
def upwind_takes_left(f_h, Xl, Hl, Xr, Hr):
    """Whether the upwind pair average takes the left side: the side the mass flux leaves, or
    the drier side (smaller X, then smaller H) where f_h is a tie."""
    H_max = max(Hl, Hr)
    if f_h * f_h <= TIE_SQUARED_G * H_max * H_max * H_max:
        return Xl < Xr or (Xl == Xr and Hl <= Hr)
    return f_h > 0.0


@numba.njit(cache=True, error_model="numpy")
def _scratch(z):
    """Ghosted h, q, Z (ghost Z copied) and the four face arrays."""
    n = z.size
    zg = np.empty(n + 2)
    zg[1:-1] = z
    zg[0] = z[0]
    zg[-1] = z[-1]
    return np.empty(n + 2), np.empty(n + 2), zg, np.empty(n + 1), np.empty(n + 1), np.empty(n + 1), np.empty(n + 1)


@numba.njit(cache=True, error_model="numpy")
def _ghosts(h, q, hg, qg, g, q_in, h_out):
    hg[1:-1] = h
    qg[1:-1] = q
    hg[0] = h[0]
    qg[0] = q_in
    ub = q[-1] / h[-1] if h[-1] > 0.0 else 0.0
    hg[-1] = h_out if ub * ub < g * h[-1] else h[-1]
    qg[-1] = q[-1]


@numba.njit(cache=True, error_model="numpy")
def _faces(hg, qg, zg, g, fh, fq, xf, Hf):
    """HLL on W = (H, Hu) and upwind (X, H) at every face; returns the largest wave speed."""
    amax = 0.0
    for f in range(fh.size):
        hl, hr = hg[f], hg[f + 1]
        Hl, Hr = hl + zg[f], hr + zg[f + 1]
        ul = qg[f] / hl if hl > 0.0 else 0.0
        ur = qg[f + 1] / hr if hr > 0.0 else 0.0
        cl, cr = math.sqrt(g * Hl), math.sqrt(g * Hr)
        amax = max(amax, abs(ul) + cl, abs(ur) + cr)
        sl = min(ul - cl, ur - cr)
        sr = max(ul + cl, ur + cr)
        wl, wr = Hl * ul, Hr * ur
        f1l, f2l = wl, wl * ul + 0.5 * g * Hl * Hl
        f1r, f2r = wr, wr * ur + 0.5 * g * Hr * Hr
        if sl >= 0.0:
            f1, f2 = f1l, f2l
        elif sr <= 0.0:
            f1, f2 = f1r, f2r
        else:
            f1 = (sr * f1l - sl * f1r + sl * sr * (Hr - Hl)) / (sr - sl)
            f2 = (sr * f2l - sl * f2r + sl * sr * (wr - wl)) / (sr - sl)
        xl, xr = hl / Hl, hr / Hr
        if upwind_takes_left(f1, xl, Hl, xr, Hr):
            x, H = xl, Hl
        else:
            x, H = xr, Hr
        fh[f] = x * f1
        fq[f] = x * f2
        xf[f] = x
        Hf[f] = H
    return amax


@numba.njit(cache=True, error_model="numpy")
def fused_hydrostatic_upwind(h, q, z, dx, steps, g, cfl, q_in, h_out):
    n = h.size
    hg, qg, zg, fh, fq, xf, Hf = _scratch(z)
    for _ in range(steps):
        _ghosts(h, q, hg, qg, g, q_in, h_out)
        amax = _faces(hg, qg, zg, g, fh, fq, xf, Hf)
        lam = cfl / amax
        for i in range(n):
            Hi = h[i] + z[i]
            xi = h[i] / Hi
            s = 0.5 * g * Hi * (Hf[i + 1] * (xf[i + 1] - xi) - Hf[i] * (xf[i] - xi))
            h[i] -= lam * (fh[i + 1] - fh[i])
            q[i] += -lam * (fq[i + 1] - fq[i]) + lam * s


@numba.njit(cache=True, error_model="numpy")
def fused_sph_nearest(h, q, z, w_minus, w_plus, steps, g, cfl, q_in, h_out):
    n = h.size
    hg, qg, zg, fh, fq, xf, Hf = _scratch(z)
    s1 = w_minus + w_plus
    sabs = abs(w_minus) + abs(w_plus)
    for _ in range(steps):
        _ghosts(h, q, hg, qg, g, q_in, h_out)
        amax = _faces(hg, qg, zg, g, fh, fq, xf, Hf)
        dt = cfl / (sabs * amax)
        for i in range(n):
            Hi = h[i] + z[i]
            xt = h[i] / Hi
            xm, xp = xf[i], xf[i + 1]
            zm, zp = Hf[i] * (1.0 - xm), Hf[i + 1] * (1.0 - xp)
            mass = w_minus * fh[i] + w_plus * fh[i + 1]
            mom = w_minus * fq[i] + w_plus * fq[i + 1]
            mn = w_minus * xm * xm + w_plus * xp * xp
            md = w_minus * (xm - xt) + w_plus * (xp - xt)
            ma = w_minus * xm * Hf[i] * zm + w_plus * xp * Hf[i + 1] * zp
            mb = w_minus * zm + w_plus * zp
            xbar = xt if abs(md) <= 1e-12 * sabs else 0.5 * mn / md
            s = g * (ma - 2.0 * xbar * Hi * mb) + 2.0 * g * Hi * Hi * xbar * (1.0 - xt) * s1
            h[i] -= 2.0 * dt * mass
            q[i] += -2.0 * dt * mom + dt * s


# -- two dimensions --------------------------------------------------------------------------
# The hydrostatic upwind scheme on Cartesian cells (docs/numerics.md, "Two dimensions on
# cells") with the generated loop's defaults (HLL, upwind pair, Berthon-Foucher source, the
# Euler step), on a wet box with transmissive left and right edges and walls at the bottom and
# top (the scene leveque-hump-2d). Fields are (nx + 2, ny + 2) arrays with one ghost layer.
# The generated loop rotates each face's state into its normal (``_rotated_flux.py``); along
# the axes the rotation is exact, so here the x-faces take HLL on (H, H u) and the y-faces on
# (H, H v), the tangential velocity carried upwind by the mass flux, written out.


@numba.njit(cache=True, error_model="numpy", inline="always")
def _hll_upwind_face(Hl, Hr, Xl, Xr, ul, ur, vl, vr, cl, cr, g):
    """HLL (Davis speeds) on W = (H, H u_n) from the normal velocities u and the sound speeds c,
    the tangential velocity v upwind: (X f_h, X f_n, X f_t, X, H) with (X, H) of the upwind
    pair average (the side the mass flux leaves, the drier one at a tie) and v of the side the
    mass flux leaves (the flux's own choice, ``_rotated_flux.py``)."""
    sl = min(ul - cl, ur - cr)
    sr = max(ul + cl, ur + cr)
    wl, wr = Hl * ul, Hr * ur
    if sl >= 0.0:
        f1, f2 = wl, wl * ul + 0.5 * g * Hl * Hl
    elif sr <= 0.0:
        f1, f2 = wr, wr * ur + 0.5 * g * Hr * Hr
    else:
        inv = 1.0 / (sr - sl)
        f1 = (sr * wl - sl * wr + sl * sr * (Hr - Hl)) * inv
        f2 = (sr * (wl * ul + 0.5 * g * Hl * Hl) - sl * (wr * ur + 0.5 * g * Hr * Hr) + sl * sr * (wr - wl)) * inv
    f_t = f1 * vl if f1 > 0.0 else f1 * vr
    if upwind_takes_left(f1, Xl, Hl, Xr, Hr):
        return Xl * f1, Xl * f2, Xl * f_t, Xl, Hl
    return Xr * f1, Xr * f2, Xr * f_t, Xr, Hr


@numba.njit(cache=True, error_model="numpy")
def _ghosts_2d(h, qx, qy):
    """Transmissive left and right (copies), walls at the bottom and top (v reversed)."""
    nx, ny = h.shape[0] - 2, h.shape[1] - 2
    for j in range(1, ny + 1):
        for ghost, edge in ((0, 1), (nx + 1, nx)):
            h[ghost, j], qx[ghost, j], qy[ghost, j] = h[edge, j], qx[edge, j], qy[edge, j]
    for i in range(1, nx + 1):
        for ghost, edge in ((0, 1), (ny + 1, ny)):
            h[i, ghost], qx[i, ghost], qy[i, ghost] = h[i, edge], qx[i, edge], -qy[i, edge]


@numba.njit(cache=True, error_model="numpy")
def fused_hydrostatic_upwind_2d(h, qx, qy, z, dx, dy, steps, g, cfl):
    """``steps`` steps of dt = cfl min(dx / a_x, dy / a_y) on the (nx + 2, ny + 2) fields
    (ghosts of z set by the caller), in place: per step the ghosts, each cell's (H, X, u, v,
    sqrt(gH)) once, the fluxes of the x-faces and of the y-faces, and the cell update with the
    source of each axis."""
    nx, ny = h.shape[0] - 2, h.shape[1] - 2
    prim = np.zeros((5, nx + 2, ny + 2))
    H, X, U, V, C = prim[0], prim[1], prim[2], prim[3], prim[4]
    fx = np.zeros((5, nx + 1, ny + 2))  # x-face (i, j) between cells (i, j) and (i + 1, j)
    fy = np.zeros((5, nx + 2, ny + 1))  # y-face (i, j) between cells (i, j) and (i, j + 1)
    for _ in range(steps):
        _ghosts_2d(h, qx, qy)
        for i in range(nx + 2):
            for j in range(ny + 2):
                Hi = h[i, j] + z[i, j]
                H[i, j] = Hi
                X[i, j] = h[i, j] / Hi
                U[i, j] = qx[i, j] / h[i, j]
                V[i, j] = qy[i, j] / h[i, j]
                C[i, j] = math.sqrt(g * Hi)
        ax = 0.0
        for i in range(nx + 1):
            for j in range(1, ny + 1):
                ax = max(ax, abs(U[i, j]) + C[i, j], abs(U[i + 1, j]) + C[i + 1, j])
                fx[0, i, j], fx[1, i, j], fx[2, i, j], fx[3, i, j], fx[4, i, j] = _hll_upwind_face(
                    H[i, j], H[i + 1, j], X[i, j], X[i + 1, j], U[i, j], U[i + 1, j], V[i, j], V[i + 1, j],
                    C[i, j], C[i + 1, j], g)
        ay = 0.0
        for i in range(1, nx + 1):
            for j in range(ny + 1):
                ay = max(ay, abs(V[i, j]) + C[i, j], abs(V[i, j + 1]) + C[i, j + 1])
                # Normal (0, 1), tangent (-1, 0): the tangential velocity is -u, f_qx = -f_t.
                f_h, f_n, f_t, x_f, H_f = _hll_upwind_face(
                    H[i, j], H[i, j + 1], X[i, j], X[i, j + 1], V[i, j], V[i, j + 1], -U[i, j], -U[i, j + 1],
                    C[i, j], C[i, j + 1], g)
                fy[0, i, j], fy[1, i, j], fy[2, i, j], fy[3, i, j], fy[4, i, j] = f_h, -f_t, f_n, x_f, H_f
        dt = min(cfl * dx / ax, cfl * dy / ay)
        lx, ly = dt / dx, dt / dy
        for i in range(1, nx + 1):
            for j in range(1, ny + 1):
                Hi, Xi = H[i, j], X[i, j]
                sx = 0.5 * g * Hi * (fx[4, i, j] * (fx[3, i, j] - Xi) - fx[4, i - 1, j] * (fx[3, i - 1, j] - Xi))
                sy = 0.5 * g * Hi * (fy[4, i, j] * (fy[3, i, j] - Xi) - fy[4, i, j - 1] * (fy[3, i, j - 1] - Xi))
                h[i, j] = h[i, j] - (lx * (fx[0, i, j] - fx[0, i - 1, j]) + ly * (fy[0, i, j] - fy[0, i, j - 1]))
                qx[i, j] = qx[i, j] - lx * (fx[1, i, j] - fx[1, i - 1, j]) + lx * sx - ly * (fy[1, i, j] - fy[1, i, j - 1])
                qy[i, j] = qy[i, j] - ly * (fy[2, i, j] - fy[2, i, j - 1]) + ly * sy - lx * (fx[2, i, j] - fx[2, i - 1, j])
