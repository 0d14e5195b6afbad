"""Exact solutions of the 1D shallow-water equations used by the scenes (spec section 9).

Every function accepts arrays (or scalars) of positions and returns ``(h, q)`` as float
arrays of the same shape, with q = h u the discharge.

- Goutal-Maurel flows over a bump (Goutal & Maurel 1997; Delestre et al. 2013, SWASHES,
  sections 3.1.1-3.1.3): steady states with constant discharge q whose depth solves the
  Bernoulli relation  q^2 / (2 g h^2) + h + Z = C,  i.e. the cubic
  h^3 + (Z - C) h^2 + q^2 / (2 g) = 0.
- Dam breaks: Stoker (1957) on a wet bed, Ritter (1892) on a dry bed.
- Thacker (1981): a planar free surface oscillating in a parabolic bowl (wetting and drying),
  and in 2D the planar surface rotating in a paraboloid (SWASHES 4.2.2).
- The circular dam break in 2D: the radial reference of :mod:`swebench.core.radial` at the
  distance from the centre (2D functions take x, y and return (h, hu, hv)).

References
----------
N. Goutal, F. Maurel (1997). Proceedings of the 2nd Workshop on Dam-Break Wave Simulation.
    EDF-DER report HE-43/97/016/B.
O. Delestre, C. Lucas, P.-A. Ksinant, F. Darboux, C. Laguerre, T. N. T. Vo, F. James,
    S. Cordier (2013). SWASHES: a compilation of shallow water analytic solutions for
    hydraulic and environmental studies. Int. J. Numer. Meth. Fluids 72(3), 269-300.
J. J. Stoker (1957). Water Waves: The Mathematical Theory with Applications. Interscience.
A. Ritter (1892). Die Fortpflanzung der Wasserwellen. Zeitschrift des Vereines Deutscher
    Ingenieure 36(33), 947-954.
W. C. Thacker (1981). Some exact solutions to the nonlinear shallow-water wave equations.
    J. Fluid Mech. 107, 499-508.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

from swebench.core import radial

# -- the Goutal-Maurel bump --------------------------------------------------------------

BUMP_CREST = 10.0   # position of the crest
BUMP_HEIGHT = 0.2   # Z at the crest


def bump_topography(x):
    """Goutal-Maurel bump: Z = 0.2 - 0.05 (x - 10)^2 on 8 < x < 12, else 0 (SWASHES 3.1)."""
    x = np.asarray(x, dtype=float)
    return np.where((x > 8.0) & (x < 12.0), BUMP_HEIGHT - 0.05 * (x - BUMP_CREST) ** 2, 0.0)


def critical_depth(q, g):
    """Critical depth h_c = (q^2 / g)^(1/3), where the Froude number |q| / (h sqrt(g h)) is 1."""
    return (q * q / g) ** (1.0 / 3.0)


def bernoulli_depth(z, q, head, g, regime):
    """Depth h at topography z solving q^2/(2 g h^2) + h + z = head on the given branch.

    ``regime`` is ``"subcritical"`` (the larger positive root, h >= h_c) or
    ``"supercritical"`` (the smaller positive root, h <= h_c) of
    h^3 + (z - head) h^2 + q^2/(2g) = 0. With a = head - z and k = q^2/(2g),
    f(h) = h^2 (h - a) + k satisfies f(0) = f(a) = k > 0 and f(h_c) = h_c^2 (1.5 h_c - a),
    so [h_c, a] brackets the subcritical root and [0, h_c] the supercritical one whenever
    a >= 1.5 h_c (the specific energy of the critical state). Each point is solved by
    vectorised bisection down to adjacent floating-point numbers: slow-ish but exact to
    rounding, also at a double root (the crest of a transcritical flow), where Newton's
    method loses its quadratic convergence. Raises ValueError where no root exists (the
    flow with this head cannot pass that point).
    """
    if regime not in ("subcritical", "supercritical"):
        raise ValueError(f"regime must be 'subcritical' or 'supercritical', got {regime!r}")
    if not q > 0:
        raise ValueError(f"the discharge must be positive, got q = {q}")
    z = np.asarray(z, dtype=float)
    hc = critical_depth(q, g)
    a = head - z
    # a < 1.5 h_c by rounding only (at the crest of a transcritical flow) is the double root.
    short = a < 1.5 * hc * (1.0 - 1e-10)
    if np.any(short):
        raise ValueError(
            f"no steady state with q = {q} and head C = {head}: C - Z = {a[short].min():.6g} is below "
            f"the critical specific energy 1.5 h_c = {1.5 * hc:.6g} at some point"
        )
    k = q * q / (2.0 * g)
    if regime == "subcritical":
        lo, hi = np.full_like(a, hc), np.maximum(a, hc)   # f(lo) <= 0 < f(hi)
    else:
        lo, hi = np.zeros_like(a), np.full_like(a, hc)    # f(lo) > 0 >= f(hi)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if np.all((mid == lo) | (mid == hi)):
            break
        positive = mid * mid * (mid - a) + k > 0.0
        if regime == "subcritical":
            hi, lo = np.where(positive, mid, hi), np.where(positive, lo, mid)
        else:
            lo, hi = np.where(positive, mid, lo), np.where(positive, hi, mid)
    h = 0.5 * (lo + hi)
    return np.where(a <= 1.5 * hc, hc, h)   # exactly critical (or below by rounding): h_c


def _outlet_head(q, h_out, g, z_out=0.0):
    """Bernoulli head C = q^2/(2 g h_out^2) + h_out + Z_out of the outlet state."""
    return q * q / (2.0 * g * h_out * h_out) + h_out + z_out


def _crest_head(q, g):
    """Bernoulli head of the flow that is critical at the crest: C = 1.5 h_c + Z_crest."""
    return 1.5 * critical_depth(q, g) + BUMP_HEIGHT


def subcritical_bump(x, q, h_out, g):
    """Subcritical steady flow over the bump (SWASHES 3.1.1; Goutal & Maurel 1997).

    C is taken from the outlet depth ``h_out`` on the flat bottom downstream of the bump
    (Z = 0 there), and the larger (subcritical) Bernoulli root is used at every point.
    Raises ValueError if that head is too small for a subcritical flow to pass a point.
    Returns (h, q) with q constant.
    """
    x = np.asarray(x, dtype=float)
    h = bernoulli_depth(bump_topography(x), q, _outlet_head(q, h_out, g), g, "subcritical")
    return h, np.full_like(h, q)


def transcritical_bump(x, q, g):
    """Transcritical steady flow without shock (SWASHES 3.1.2; Goutal & Maurel 1997).

    The flow is critical at the crest x = 10: C = 1.5 h_c + 0.2, h_c = (q^2/g)^(1/3);
    subcritical root upstream of the crest (x < 10), supercritical root from the crest on.
    Returns (h, q) with q constant.
    """
    x = np.asarray(x, dtype=float)
    z, head = bump_topography(x), _crest_head(q, g)
    sub = bernoulli_depth(z, q, head, g, "subcritical")
    sup = bernoulli_depth(z, q, head, g, "supercritical")
    h = np.where(x < BUMP_CREST, sub, sup)
    return h, np.full_like(h, q)


def _jump_residual(x, q, h_out, g):
    """Rankine-Hugoniot residual q^2 (1/h1 - 1/h2) + (g/2)(h1^2 - h2^2) of a jump at x.

    h1: supercritical depth with the head of the crest-critical flow; h2: subcritical depth
    with the head of the outlet state.
    """
    z = bump_topography(x)
    h1 = bernoulli_depth(z, q, _crest_head(q, g), g, "supercritical")
    h2 = bernoulli_depth(z, q, _outlet_head(q, h_out, g), g, "subcritical")
    return float(q * q * (1.0 / h1 - 1.0 / h2) + 0.5 * g * (h1 * h1 - h2 * h2))


def tfs_shock_position(q, h_out, g):
    """Position x_s of the stationary hydraulic jump of the transcritical flow with shock.

    (SWASHES 3.1.3; Goutal & Maurel 1997.) The jump joins the supercritical branch h1 of
    the crest-critical flow (C = 1.5 h_c + 0.2) to the subcritical branch h2 of the outlet
    head, where the momentum fluxes agree (Rankine-Hugoniot with zero speed):
    q^2 (1/h1 - 1/h2) + (g/2)(h1^2 - h2^2) = 0. It is sought on the downstream slope of
    the bump, from the first point where the subcritical branch exists (there h2 = h_c,
    so the residual is >= 0) to x = 12; brentq on that bracket. Raises ValueError if the
    jump does not sit on the bump for these data.
    """
    hc = critical_depth(q, g)
    z_max = _outlet_head(q, h_out, g) - 1.5 * hc   # the highest Z the subcritical branch passes
    if z_max <= 0.0:
        raise ValueError(f"h_out = {h_out} is too low for a subcritical outflow with q = {q}")
    x_lo = BUMP_CREST + math.sqrt(max(BUMP_HEIGHT - z_max, 0.0) / 0.05)
    x_hi = 12.0
    r_lo, r_hi = _jump_residual(x_lo, q, h_out, g), _jump_residual(x_hi, q, h_out, g)
    if not (r_lo >= 0.0 > r_hi):
        raise ValueError(f"no stationary jump on the bump for q = {q}, h_out = {h_out} "
                         f"(jump residual {r_lo:.3g} at x = {x_lo:.6g}, {r_hi:.3g} at x = 12)")
    return brentq(_jump_residual, x_lo, x_hi, args=(q, h_out, g), xtol=1e-14, maxiter=200)


def transcritical_shock_bump(x, q, h_out, g):
    """Transcritical steady flow with a hydraulic jump (TFS; SWASHES 3.1.3; Goutal & Maurel 1997).

    As :func:`transcritical_bump` up to the jump at x_s = :func:`tfs_shock_position`, then
    the subcritical branch of the outlet head (x >= x_s), which reaches h_out at the outlet.
    Returns (h, q) with q constant.
    """
    x = np.asarray(x, dtype=float)
    x_s = tfs_shock_position(q, h_out, g)
    h = transcritical_bump(x, q, g)[0]
    after = x >= x_s
    if np.any(after):
        h[after] = bernoulli_depth(bump_topography(x[after]), q, _outlet_head(q, h_out, g), g, "subcritical")
    return h, np.full_like(h, q)


# -- dam breaks ----------------------------------------------------------------------------

def stoker_middle_state(h_l, h_r, g):
    """Middle state (h_m, u_m) and shock speed s of the wet-bed dam break (Stoker 1957).

    The left rarefaction gives u_m = 2 (sqrt(g h_l) - sqrt(g h_m)); the right-moving shock
    into still water gives u_m = (h_m - h_r) sqrt(g (h_m + h_r) / (2 h_m h_r)). Their
    difference is decreasing in h_m, positive at h_r and negative at h_l: brentq on
    [h_r, h_l]. The shock speed follows from mass conservation, s = h_m u_m / (h_m - h_r).
    Requires h_l > h_r > 0.
    """
    if not h_l > h_r > 0.0:
        raise ValueError(f"Stoker's solution needs h_l > h_r > 0, got h_l = {h_l}, h_r = {h_r}")
    c_l = math.sqrt(g * h_l)

    def mismatch(h_m):
        return 2.0 * (c_l - math.sqrt(g * h_m)) - (h_m - h_r) * math.sqrt(0.5 * g * (h_m + h_r) / (h_m * h_r))

    h_m = brentq(mismatch, h_r, h_l, xtol=1e-15, maxiter=200)
    u_m = 2.0 * (c_l - math.sqrt(g * h_m))
    return h_m, u_m, h_m * u_m / (h_m - h_r)


def _rarefaction(xi, c_l, g):
    """Left-facing centred rarefaction at xi = (x - x0)/t: h = (2 c_l - xi)^2/(9g), u = 2(c_l + xi)/3."""
    return (2.0 * c_l - xi) ** 2 / (9.0 * g), 2.0 * (c_l + xi) / 3.0


def stoker_dam_break(x, t, h_l, h_r, x0, g):
    """Exact wet-bed dam break (Stoker 1957; SWASHES 4.1.1), still water on both sides.

    Left state h_l, right state h_r, dam at x0, u = 0 initially. For h_l > h_r: a
    rarefaction from x0 - c_l t to x0 + (u_m - c_m) t, the middle state (h_m, u_m) of
    :func:`stoker_middle_state`, and a shock at x0 + s t. h_l < h_r is the mirror image;
    h_r = 0 is Ritter's solution. Returns (h, q).
    """
    x = np.asarray(x, dtype=float)
    if h_l == h_r:
        return np.full_like(x, h_l), np.zeros_like(x)
    if h_l < h_r:   # mirror: x -> 2 x0 - x, q -> -q
        h, q = stoker_dam_break(2.0 * x0 - x, t, h_r, h_l, x0, g)
        return h, -q
    if h_r == 0.0:
        return ritter_dam_break(x, t, h_l, x0, g)
    if t <= 0.0:
        return np.where(x < x0, h_l, h_r).astype(float), np.zeros_like(x)
    h_m, u_m, s = stoker_middle_state(h_l, h_r, g)
    c_l, c_m = math.sqrt(g * h_l), math.sqrt(g * h_m)
    xi = (x - x0) / t
    h_fan, u_fan = _rarefaction(xi, c_l, g)
    h = np.select([xi < -c_l, xi < u_m - c_m, xi < s], [h_l, h_fan, h_m], h_r)
    u = np.select([xi < -c_l, xi < u_m - c_m, xi < s], [0.0, u_fan, u_m], 0.0)
    return h, h * u


def ritter_dam_break(x, t, h_l, x0, g):
    """Exact dry-bed dam break (Ritter 1892; SWASHES 4.1.2): depth h_l for x < x0, dry beyond.

    h = h_l for x - x0 < -c_l t, h = 4/(9g) (c_l - (x - x0)/(2t))^2 and
    u = 2/3 ((x - x0)/t + c_l) in the fan up to the front x0 + 2 c_l t, h = 0 beyond,
    with c_l = sqrt(g h_l). Returns (h, q).
    """
    x = np.asarray(x, dtype=float)
    if not h_l > 0.0:
        raise ValueError(f"Ritter's solution needs h_l > 0, got {h_l}")
    if t <= 0.0:
        return np.where(x < x0, h_l, 0.0).astype(float), np.zeros_like(x)
    c_l = math.sqrt(g * h_l)
    xi = (x - x0) / t
    h_fan, u_fan = _rarefaction(xi, c_l, g)
    h = np.select([xi < -c_l, xi < 2.0 * c_l], [h_l, h_fan], 0.0)
    u = np.select([xi < -c_l, xi < 2.0 * c_l], [0.0, u_fan], 0.0)
    return h, h * u


# -- Thacker's planar surface in a parabolic bowl ------------------------------------------

def thacker_frequency(a, h0, g):
    """Angular frequency omega = sqrt(2 g h0) / a of Thacker's planar oscillation (period 2 pi / omega)."""
    return math.sqrt(2.0 * g * h0) / a


def thacker_topography(x, a, h0, x_c, shift=0.0):
    """Thacker's parabolic bowl Z = h0 ((x - x_c)^2 / a^2 - 1) + shift (SWASHES 4.2.1).

    Unshifted, Z = -h0 < 0 at the bottom x = x_c: the (H, X) schemes need Z > 0 wherever h
    can vanish, so the scenes pass ``shift`` = h0 + delta (Z <- Z - min Z + delta).
    """
    x = np.asarray(x, dtype=float)
    return h0 * ((x - x_c) ** 2 / (a * a) - 1.0) + shift


def thacker_planar(x, t, a, h0, amplitude, x_c, g):
    """Thacker's oscillating planar surface in the bowl Z = h0 ((x - x_c)^2/a^2 - 1) (exact).

    (Thacker 1981; SWASHES 4.2.1, "planar surface in a parabola without friction".) With
    omega = sqrt(2 g h0)/a the water body is a rigid parabola sliding in the bowl: its centre
    is at c(t) = x_c - amplitude cos(omega t), the velocity is u = amplitude omega
    sin(omega t) (the same at every wet point), the free surface h + Z is the plane
    h0 (2 (x - x_c) (c - x_c) - (c - x_c)^2) / a^2, and
    h = h0 (1 - (x - c(t))^2 / a^2) where this is positive, 0 (dry) elsewhere.
    The wet region |x - c(t)| < a moves with the water: wetting on one side and drying on
    the other. Periodic with period 2 pi / omega; the mass 4 a h0 / 3 is constant. It does
    not depend on a constant added to Z (the shift of the (H, X) schemes). Returns (h, q).
    """
    x = np.asarray(x, dtype=float)
    omega = thacker_frequency(a, h0, g)
    c = x_c - amplitude * math.cos(omega * t)
    h = np.maximum(h0 * (1.0 - ((x - c) / a) ** 2), 0.0)
    u = amplitude * omega * math.sin(omega * t)
    return h, np.where(h > 0.0, h * u, 0.0)


# -- Thacker's planar surface in a paraboloid (2D) -------------------------------------------

def thacker_paraboloid(x, y, a, h0, centre, shift=0.0):
    """The paraboloid of revolution Z = h0 (r^2 / a^2 - 1) + shift, r = |(x, y) - centre|
    (SWASHES 4.2.2); ``shift`` as in :func:`thacker_topography`."""
    dx = np.asarray(x, dtype=float) - centre[0]
    dy = np.asarray(y, dtype=float) - centre[1]
    return h0 * ((dx * dx + dy * dy) / (a * a) - 1.0) + shift


def thacker_planar_2d(x, y, t, a, h0, eta, centre, g):
    """Thacker's planar surface rotating in the paraboloid Z = h0 (r^2/a^2 - 1) (exact).

    (Thacker 1981; SWASHES 4.2.2, "planar surface in a paraboloid".) With
    omega = sqrt(2 g h0)/a and (X, Y) = (x, y) - centre, the free surface is the plane
    h + Z = eta h0 / a^2 (2 X cos(omega t) + 2 Y sin(omega t) - eta), the velocity
    (u, v) = eta omega (-sin(omega t), cos(omega t)) is the same at every wet point, and
    h = h0 (1 - |(X, Y) - eta (cos(omega t), sin(omega t))|^2 / a^2) where this is positive,
    0 (dry) elsewhere: a paraboloid of water of radius a whose centre circles the bowl's at
    the distance eta, wetting ahead and drying behind. Period 2 pi / omega; the volume
    pi a^2 h0 / 2 is constant; a constant added to Z (the shift) changes nothing. Returns
    (h, hu, hv).
    """
    omega = thacker_frequency(a, h0, g)
    cos, sin = math.cos(omega * t), math.sin(omega * t)
    dx = np.asarray(x, dtype=float) - centre[0] - eta * cos
    dy = np.asarray(y, dtype=float) - centre[1] - eta * sin
    h = np.maximum(h0 * (1.0 - (dx * dx + dy * dy) / (a * a)), 0.0)
    wet = h > 0.0
    return h, np.where(wet, -eta * omega * sin * h, 0.0), np.where(wet, eta * omega * cos * h, 0.0)


# -- the circular dam break (2D) --------------------------------------------------------------

def circular_column(x, y, h_in, h_out, r0, centre):
    """A cylinder of water: h = h_in where |(x, y) - centre| < r0, h_out elsewhere, at rest."""
    dx = np.asarray(x, dtype=float) - centre[0]
    dy = np.asarray(y, dtype=float) - centre[1]
    h = np.where(dx * dx + dy * dy < r0 * r0, h_in, h_out).astype(float)
    return h, np.zeros_like(h), np.zeros_like(h)


def circular_dam_break(x, y, t, h_in, h_out, r0, centre, radius, g, cells=radial.REFERENCE_CELLS):
    """The circular dam break's reference at time t: the radial solution of
    :func:`swebench.core.radial.radial_dam_break` (``cells`` annuli on [0, radius], computed
    once per parameters) interpolated at r = |(x, y) - centre|, its radial discharge split
    along (x, y) - centre. Valid while the waves have not reached ``radius`` (beyond it, the
    water is at rest). Returns (h, hu, hv)."""
    dx = np.asarray(x, dtype=float) - centre[0]
    dy = np.asarray(y, dtype=float) - centre[1]
    if t <= 0.0:
        return circular_column(x, y, h_in, h_out, r0, centre)
    r = np.hypot(dx, dy)
    h, q = radial.radial_dam_break(h_in, h_out, r0, radius, t, g, cells).at(r)
    with np.errstate(invalid="ignore", divide="ignore"):
        along = np.where(r > 0.0, q / r, 0.0)
    return h, along * dx, along * dy


# -- a simple wave on a flat bottom (smooth until it breaks) ---------------------------------

def simple_wave_initial(x, h0, amplitude, length):
    """The simple wave's initial depth h_init(x) = h0 + amplitude sin(2 pi x / length) (periodic)."""
    return h0 + amplitude * np.sin(2.0 * np.pi * np.asarray(x, dtype=float) / length)


def simple_wave_speed(h, h0, g):
    """The speed lambda(h) = u + sqrt(g h) = 3 sqrt(g h) - 2 sqrt(g h0) at which a depth h travels
    in the simple wave with the Riemann invariant u - 2 sqrt(g h) = -2 sqrt(g h0) everywhere."""
    return 3.0 * np.sqrt(g * h) - 2.0 * math.sqrt(g * h0)


def simple_wave_break_time(h0, amplitude, length, g, samples=100001):
    """The time t_break = -1 / min_xi d lambda(h_init(xi)) / d xi at which the simple wave's
    characteristics first cross (a shock forms).

    d lambda / d xi = (3/2) sqrt(g / h) h_init'(xi); its minimum is found on a fine grid of one
    period and refined by a parabola through the smallest sample and its neighbours (the function
    is smooth), accurate to ~1e-12 relative.
    """
    if not 0.0 < amplitude < h0:
        raise ValueError(f"the simple wave needs 0 < amplitude < h0, got amplitude = {amplitude}, h0 = {h0}")
    k = 2.0 * np.pi / length
    xi = np.linspace(0.0, length, samples)
    d = 1.5 * np.sqrt(g / simple_wave_initial(xi, h0, amplitude, length)) * amplitude * k * np.cos(k * xi)
    j = int(np.argmin(d))
    lo, mid, hi = d[(j - 1) % (samples - 1)], d[j], d[(j + 1) % (samples - 1)]
    curvature = lo - 2.0 * mid + hi
    d_min = mid - 0.125 * (hi - lo) ** 2 / curvature if curvature > 0.0 else mid
    return -1.0 / d_min


def simple_wave(x, t, h0, amplitude, length, g):
    """Exact simple wave on a flat bottom, periodic of period ``length``, for t < t_break.

    The Riemann invariant J- = u - 2 sqrt(g h) is -2 sqrt(g h0) everywhere, so
    u = 2 (sqrt(g h) - sqrt(g h0)), and J+ carries each depth along a straight characteristic
    at lambda(h) = u + sqrt(g h) = 3 sqrt(g h) - 2 sqrt(g h0):
    h(x, t) = h_init(xi) with x = xi + lambda(h_init(xi)) t (LeVeque 2002, section 13.8;
    Whitham 1974, section 13.2). The foot xi of the characteristic through (x, t) is the root
    of F(xi) = xi + t lambda(h_init(xi)) - x, increasing for t < t_break
    (F' = 1 + t lambda' >= 1 - t / t_break > 0): Newton's method, safeguarded by bisection on
    the bracket [x - t lambda_max, x - t lambda_min], vectorised, iterated until the step is a
    few ulps. From t_break on the wave has broken and this is no longer the solution: (h, q)
    are then NaN (a run beyond t_break has no exact errors, rather than wrong ones). Returns (h, q).
    """
    x = np.asarray(x, dtype=float)
    if not t < simple_wave_break_time(h0, amplitude, length, g):
        return np.full_like(x, np.nan), np.full_like(x, np.nan)
    k = 2.0 * np.pi / length
    lam_lo = simple_wave_speed(h0 - amplitude, h0, g)
    lam_hi = simple_wave_speed(h0 + amplitude, h0, g)
    lo, hi = x - t * lam_hi, x - t * lam_lo    # F(lo) <= 0 <= F(hi)
    xi = x - t * simple_wave_speed(h0, h0, g)
    for _ in range(100):
        h = simple_wave_initial(xi, h0, amplitude, length)
        f = xi + t * simple_wave_speed(h, h0, g) - x
        lo, hi = np.where(f <= 0.0, xi, lo), np.where(f >= 0.0, xi, hi)
        slope = 1.0 + t * 1.5 * np.sqrt(g / h) * amplitude * k * np.cos(k * xi)
        step = f / slope
        new = xi - step
        outside = ~((new > lo) & (new < hi))
        new = np.where(outside, 0.5 * (lo + hi), new)
        converged = np.abs(new - xi) <= 4.0 * np.finfo(float).eps * np.maximum(np.abs(xi), length)
        xi = new
        if np.all(converged | (f == 0.0)):
            break
    h = simple_wave_initial(xi, h0, amplitude, length)
    u = 2.0 * (np.sqrt(g * h) - math.sqrt(g * h0))
    return h, h * u
