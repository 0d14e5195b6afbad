"""The battery of SPH kernels: normalisation per dimension, the derivative's moments (the
first moment in every declared dimension) and finite differences, support, monotonicity,
compiled against Python; then the first moment on a lattice and a dam-break convergence run
with the hybrid scheme at h = Δx."""

from __future__ import annotations

import math
from typing import Iterator

import numpy as np

from swebench.kit.checks.report import (REFERENCE_SCHEMES, CheckFailed, Item, Measure)
from swebench.kit.checks.runs import _run


SPHERE = {1: 2.0, 2: 2.0 * math.pi, 3: 4.0 * math.pi}  # measure of the unit (d-1)-sphere
H = 0.7  # not 1, so that the h-scaling of W is exercised too


def kernel_w(k, r, h, d=1):
    """W(r, h) = C_d / h^d theta(|r| / h)."""
    return k.normalisation[d] / h**d * k.theta(abs(r) / h)


def kernel_dw(k, r, h):
    """W'(r) = dW/dr = C_1 / h^2 dtheta(|r| / h) sign(r), in 1D."""
    return k.normalisation[1] / h**2 * k.dtheta(abs(r) / h) * math.copysign(1.0, r)


def breakpoints(k, h):
    """Half-integer q inside the support: where the built-in piecewise profiles change form."""
    return [h * q for q in np.arange(0.5, k.support, 0.5)]


def radial_quad(f, k, h):
    """int_0^{support h} f(r) dr, split at the breakpoints so quad meets smooth pieces."""
    from scipy.integrate import quad

    value, error = quad(f, 0.0, k.support * h, points=breakpoints(k, h), limit=200,
                        epsabs=1e-13, epsrel=1e-13)
    if not error < 1e-11:
        raise CheckFailed(f"quadrature error {error:.2e} >= 1e-11: is the profile smooth between "
                          "half-integer q?")
    return value


def kernel_normalisation(k, d) -> Measure:
    """|int W dV - 1| (tol 1e-10) in dimension d."""
    total = radial_quad(lambda r: SPHERE[d] * r ** (d - 1) * kernel_w(k, r, H, d), k, H)
    return Measure(abs(total - 1.0), abs(total - 1.0) < 1e-10, "< 1e-10")


def kernel_derivative_zero_mean(k) -> Measure:
    """|int W' dr| over the line (tol 1e-10): W' is odd."""
    half = radial_quad(lambda r: kernel_dw(k, r, H), k, H)
    other = radial_quad(lambda r: kernel_dw(k, -r, H), k, H)  # the negative half-line
    return Measure(abs(half + other), abs(half + other) < 1e-10, "< 1e-10")


def kernel_derivative_integral(k) -> Measure:
    """int_0^inf W' dr = -W(0): dtheta integrates to theta (tol 1e-10 relative)."""
    half = radial_quad(lambda r: kernel_dw(k, r, H), k, H)
    w0 = kernel_w(k, 0.0, H)
    return Measure(abs(half + w0) / w0, abs(half + w0) < 1e-10 * w0, "< 1e-10 (relative to W(0))")


def kernel_first_moment(k) -> Measure:
    """int r W' dr = -1 in 1D (tol 1e-10): the SPH gradient of x is 1."""
    first_moment = 2.0 * radial_quad(lambda r: r * kernel_dw(k, r, H), k, H)  # r W'(r) is even
    return Measure(abs(first_moment + 1.0), abs(first_moment + 1.0) < 1e-10, "< 1e-10")


def kernel_first_moment_nd(k, d) -> Measure:
    """int x_k dW/dx_k dV = -1 in dimension d >= 2 (tol 1e-10): the SPH gradient of x_k is e_k.

    With W_d(r) = C_d / h^d theta(r / h), dW/dr = C_d / h^(d+1) dtheta and the radial
    integral (S_d / d) int r^d dW/dr dr (integration by parts: -int W dV = -1), so it checks
    C_d against dtheta, independently of the normalisation check on theta."""
    c = k.normalisation[d] / H ** (d + 1)
    moment = SPHERE[d] / d * radial_quad(lambda r: r**d * c * k.dtheta(r / H), k, H)
    return Measure(abs(moment + 1.0), abs(moment + 1.0) < 1e-10, "< 1e-10")


def kernel_derivative_vs_fd(k) -> Measure:
    """dtheta against central differences, tolerance 1e-6 relative to max|dtheta|.

    The step's O(eps^2) error is ~1e-9; points within 1e-3 of a breakpoint are skipped.
    """
    eps = 1e-5
    qs = np.linspace(0.0, k.support, 401)[1:-1]
    qs = [q for q in qs if min(abs(q - b) for b in [0.0, *breakpoints(k, 1.0), k.support]) > 1e-3]
    exact = np.array([k.dtheta(q) for q in qs])
    fd = np.array([(k.theta(q + eps) - k.theta(q - eps)) / (2 * eps) for q in qs])
    error = float(np.max(np.abs(fd - exact)) / np.max(np.abs(exact)))
    return Measure(error, error < 1e-6, "< 1e-6 (relative to max|dtheta|)")


def kernel_support(k) -> Measure:
    """theta = dtheta = 0 exactly at and beyond the declared support."""
    s = k.support
    outside = [q for q in (s, s + 1e-12, s + 0.5, 2 * s, 1e6) if k.theta(q) != 0.0 or k.dtheta(q) != 0.0]
    return Measure(f"{len(outside)} nonzero", not outside, "0 nonzero (q >= support)",
                   f"nonzero at q = {outside}" if outside else "")


def kernel_monotone(k) -> Measure:
    """theta strictly decreasing on [0, support], theta(0) > 0."""
    theta = np.array([k.theta(q) for q in np.linspace(0.0, k.support, 2001)])
    steps = np.diff(theta)
    ok = bool(np.all(steps < 0.0) and theta[0] > 0.0)
    return Measure(float(steps.max()), ok, "max step < 0, theta(0) > 0")


def kernel_compiled_matches_python(k) -> Measure:
    """theta and dtheta compiled as the engine compiles them equal the Python ones (1e-15 relative)."""
    from swebench.engine.codegen import jit_plugin

    qs = [0.0, *np.linspace(0.0, k.support + 1.0, 997)[1:], *breakpoints(k, 1.0), k.support]
    worst = 0.0
    for f in (k.theta, k.dtheta):
        compiled = jit_plugin(f)
        py = np.array([f(float(q)) for q in qs])
        nb = np.array([compiled(float(q)) for q in qs])
        # assert_allclose(rtol=1e-15, atol=0): |nb - py| <= 1e-15 |py|, exact where py = 0.
        excess = np.abs(nb - py) - 1e-15 * np.abs(py)
        if np.any(excess > 0.0) or not np.all(np.isfinite(nb)):
            return Measure(float(np.max(np.abs(nb - py))), False, "<= 1e-15 |value|",
                           f"{f.__name__} differs at q = {qs[int(np.argmax(excess))]:g}")
        worst = max(worst, float(np.max(np.abs(nb - py) / np.maximum(np.abs(py), 1e-300))))
    return Measure(worst, True, "<= 1e-15 |value|")


#: h / Δx of the lattice checks: the hybrid scheme's default, where the defect is largest.
LATTICE_H_RATIO = 1.0
#: The dam-break sizes of the convergence check (a few seconds with the compiled loop).
DAM_BREAK_SIZES = (100, 200, 400, 800)
MOMENT_NOTE = ("M1 != 1: on a uniform lattice the SPH derivative of x is M1, not 1, and the error of "
               "moving waves levels off instead of converging (see dam-break-eoc); the run option "
               "renormalise = true divides each particle's kernel weights by B_i = M1 and cures it on lattices")


def kernel_lattice_first_moment(k, ratio=LATTICE_H_RATIO) -> Measure:
    """|M1 - 1| at a particle of a uniform 1D lattice with h = ratio Δx (tol 1e-12), where
    M1 = Σ_j ω_j (x_j - x_i) W'_ij and W'_ij = ∂W(x_i - x_j)/∂x_i (> 0 for x_j > x_i).

    The continuous moment (derivative-first-moment) is exactly -1 for every normalised
    kernel; the lattice sum is 1 for the cubic and quintic splines at integer h / Δx, and
    15/16 for the Wendland profiles at h = Δx."""
    dx = 1.0
    h = ratio * dx
    reach = math.ceil(k.support * ratio) + 1
    offsets = np.arange(-reach, reach + 1) * dx  # x_j - x_i
    m1 = dx * math.fsum(o * kernel_dw(k, -o, h) for o in offsets)
    defect = abs(m1 - 1.0)
    return Measure(defect, defect <= 1e-12, f"<= 1e-12 (h = {ratio:g} dx)", f"{MOMENT_NOTE} (M1 = {m1:.6g})")


def kernel_dam_break_errors(registry, kernel, sizes=DAM_BREAK_SIZES, **config) -> list[float]:
    """L1 depth errors of the dam-break scene (Stoker) with sph-wb, the kernel and h = Δx."""
    return [_run(registry, scene="dam-break", scheme=REFERENCE_SCHEMES["particles"], n=n, kernel=kernel,
                 h_ratio=LATTICE_H_RATIO, **config).metrics["l1_h"] for n in sizes]


def _eoc(errors, sizes=DAM_BREAK_SIZES) -> float:
    """The order of the last refinement, log(e_{n-1} / e_n) / log(N_n / N_{n-1})."""
    return math.log(errors[-2] / errors[-1]) / math.log(sizes[-1] / sizes[-2])


def kernel_dam_break(errors) -> Measure:
    """The dam-break runs finish with L1(N = 100) < 0.15 (0.068-0.089 for the built-ins)."""
    return Measure(f"{errors[0]:.3g} -> {errors[-1]:.3g}", errors[0] < 0.15,
                   f"L1(N = {DAM_BREAK_SIZES[0]}) < 0.15")


def kernel_dam_break_eoc(errors) -> Measure:
    """The L1 order from N = 400 to 800 (first-order upwinding: ~0.8); below 0.5 the error stalls."""
    eoc = _eoc(errors)
    table = ", ".join(f"{e:.3g}" for e in errors)
    return Measure(f"{eoc:.2f}", eoc >= 0.5, f">= 0.5 (N = {DAM_BREAK_SIZES[-2]} -> {DAM_BREAK_SIZES[-1]})",
                   f"L1 = {table} for N = {', '.join(map(str, DAM_BREAK_SIZES))}: the error stalls "
                   "(a first-moment defect on the lattice does this: see lattice-first-moment)")


def _once(func):
    """func() computed at the first call and remembered (two checks share the same runs)."""
    done = []

    def cached():
        if not done:
            done.append(func())
        return done[0]
    return cached


def kernel_battery(entry, registry) -> Iterator[Item]:
    k = entry.obj
    for d in sorted(k.normalisation):
        yield Item(f"normalisation-{d}D", True, lambda d=d: kernel_normalisation(k, d))
    yield Item("derivative-zero-mean", True, lambda: kernel_derivative_zero_mean(k))
    yield Item("derivative-integral", True, lambda: kernel_derivative_integral(k))
    yield Item("derivative-first-moment", True, lambda: kernel_first_moment(k))
    for d in sorted(k.normalisation):
        if d > 1:  # the 1D check above is kept as it was
            yield Item(f"derivative-first-moment-{d}D", True, lambda d=d: kernel_first_moment_nd(k, d))
    yield Item("derivative-vs-fd", True, lambda: kernel_derivative_vs_fd(k))
    yield Item("support", True, lambda: kernel_support(k))
    yield Item("monotone", True, lambda: kernel_monotone(k))
    yield Item("compiled-matches-python", True, lambda: kernel_compiled_matches_python(k))
    # Measurements, not contracts: the talk's Wendland profile has the defect (M1 = 15/16).
    yield Item("lattice-first-moment", False, lambda: kernel_lattice_first_moment(k))
    errors = _once(lambda: kernel_dam_break_errors(registry, entry.name))
    yield Item("dam-break[sph-wb, h = dx]", True, lambda: kernel_dam_break(errors()), engine=True)
    yield Item("dam-break-eoc[sph-wb, h = dx]", False, lambda: kernel_dam_break_eoc(errors()), engine=True)


