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
        if f1 > 0.0:
            x, H = hl / Hl, Hl
        else:
            x, H = hr / Hr, Hr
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
