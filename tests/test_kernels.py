"""Contract tests for every registered SPH kernel (spec section 2).

Parametrized over the registry, so a kernel added by any plugin is checked the same way.
W(r, h) = C_d / h^d theta(|r|/h);  W'(r) = dW/dr = C_1 / h^2 dtheta(|r|/h) sign(r).
The battery's checks (normalisation, derivative, support, compiled code) live in
:mod:`swebench.kit.checks`; the lattice sums and the spec's constants are checked here.
"""

import math

import numpy as np
import pytest

from swebench.kit import checks
from swebench.kit.checks import kernel_dw as dW
from swebench.kit.checks import kernel_w as W
from swebench.core.registry import load_registry

reg = load_registry()
KERNELS = reg.entries("kernel")
BY_NAME = {e.name: e for e in KERNELS}


def kernel_ids(entries):
    return [e.name for e in entries]


def assert_holds(measure):
    """The battery's measurement is within its tolerance."""
    assert measure.ok, f"measured {measure.value}, tolerance {measure.tolerance}: {measure.detail}"


def test_kernels_plugin_loaded():
    assert not [b for b in reg.broken if b[0] == "kernels"]
    assert {"cubic-spline", "wendland-talk", "wendland-c2-1d", "quintic-spline", "gaussian"} <= set(BY_NAME)


def test_talk_constants():
    # The spec's 1D constants, exactly.
    assert BY_NAME["cubic-spline"].obj.normalisation[1] == 1.0 / 6.0
    assert BY_NAME["wendland-talk"].obj.normalisation[1] == 3.0 / 64.0


@pytest.mark.parametrize("entry", KERNELS, ids=kernel_ids(KERNELS))
def test_documented(entry):
    assert entry.obj.theta.__doc__ and entry.obj.dtheta.__doc__
    assert entry.reference and "\n" not in entry.summary


@pytest.mark.parametrize(
    "entry, d",
    [(e, d) for e in KERNELS for d in sorted(e.obj.normalisation)],
    ids=[f"{e.name}-{d}D" for e in KERNELS for d in sorted(e.obj.normalisation)],
)
def test_normalisation(entry, d):
    """int W dV = 1 (tolerance 1e-10) in every dimension the kernel declares."""
    assert_holds(checks.kernel_normalisation(entry.obj, d))


@pytest.mark.parametrize("entry", KERNELS, ids=kernel_ids(KERNELS))
def test_derivative_moments(entry):
    """int W' dr = 0, int_0^inf W' dr = -W(0) and int r W' dr = -1 (1D; tolerance 1e-10)."""
    assert_holds(checks.kernel_derivative_zero_mean(entry.obj))
    assert_holds(checks.kernel_derivative_integral(entry.obj))
    assert_holds(checks.kernel_first_moment(entry.obj))


@pytest.mark.parametrize("entry", KERNELS, ids=kernel_ids(KERNELS))
def test_dtheta_matches_finite_differences(entry):
    """dtheta against central differences, tolerance 1e-6 relative to max|dtheta|."""
    assert_holds(checks.kernel_derivative_vs_fd(entry.obj))


@pytest.mark.parametrize("entry", KERNELS, ids=kernel_ids(KERNELS))
def test_compact_support_and_monotone(entry):
    """theta = 0 (exactly) at and beyond the support; theta strictly decreasing inside it."""
    assert_holds(checks.kernel_support(entry.obj))
    assert_holds(checks.kernel_monotone(entry.obj))


@pytest.mark.parametrize("entry", KERNELS, ids=kernel_ids(KERNELS))
def test_numba_compiled_agree(entry):
    """theta, dtheta compiled as the engine does equal the Python functions (1e-15 relative)."""
    assert_holds(checks.kernel_compiled_matches_python(entry.obj))


# Lattice consistency errors |sum w W - 1| and |B - 1| allowed per h/dx. They are not
# small at h = dx: the Wendland profiles give sum w W = 1.031 and B = 15/16 there (the
# spec's time rescaling); the cubic and quintic splines are exact at integer h/dx.
LATTICE_TOL = {1.0: (5e-2, 1e-1), 1.5: (1e-2, 2e-2), 2.0: (5e-3, 1e-2)}


@pytest.mark.parametrize("ratio", sorted(LATTICE_TOL))
@pytest.mark.parametrize("entry", KERNELS, ids=kernel_ids(KERNELS))
def test_lattice_sums(entry, ratio):
    """Discrete SPH sums at an interior particle of a uniform 1D lattice, h = ratio dx."""
    k = entry.obj
    dx = 0.1
    h = ratio * dx
    n = math.ceil(k.support * ratio) + 1
    offsets = np.arange(-n, n + 1) * dx  # x_j - x_i
    w_ij = np.array([W(k, -o, h) for o in offsets])
    dw_ij = np.array([dW(k, -o, h) for o in offsets])  # W'_ij = W'(x_i - x_j)
    tol_w, tol_b = LATTICE_TOL[ratio]
    assert abs(dx * w_ij.sum() - 1.0) < tol_w
    assert abs(dx * dw_ij.sum()) < 1e-12 * dx * np.abs(dw_ij).sum()  # symmetry: exact
    assert abs(dx * np.sum(offsets * dw_ij) - 1.0) < tol_b  # B_i


@pytest.mark.parametrize("name, factor", [("cubic-spline", 1.0), ("wendland-talk", 15.0 / 16.0)])
def test_nearest_neighbour_limit(name, factor):
    """Spec section 3: with h = dx, 2 dx |W'(dx)| = factor / dx (1e-14 relative)."""
    k = BY_NAME[name].obj
    for dx in (1.0, 0.125, 0.01):
        assert W(k, 2 * dx, dx) == 0.0  # only the nearest neighbours are reached
        value = 2 * dx * abs(dW(k, dx, dx))
        assert abs(value * dx / factor - 1.0) < 1e-14


# -- the first moment on a lattice and what it does to a moving wave --------------------------------

@pytest.mark.parametrize("name, m1", [("cubic-spline", 1.0), ("quintic-spline", 1.0),
                                      ("wendland-talk", 15.0 / 16.0), ("wendland-c2-1d", 15.0 / 16.0)])
def test_lattice_first_moment_at_h_equal_dx(name, m1):
    """M1 = Σ_j ω_j (x_j - x_i) W'_ij at h = Δx: 1 for the splines, 15/16 for the Wendland profiles."""
    measure = checks.kernel_lattice_first_moment(BY_NAME[name].obj)
    assert abs(measure.value - abs(m1 - 1.0)) < 1e-14
    assert measure.ok == (m1 == 1.0)
    assert f"M1 = {m1:.6g}" in measure.detail and "renormalise = true" in measure.detail


def test_a_first_moment_defect_stalls_the_dam_break_and_renormalisation_cures_it():
    """sph-wb, dam-break, h = Δx, N = 100 ... 800: the cubic spline converges (EOC ~0.8), the
    talk's Wendland profile stalls at L1 ~0.067 (EOC < 0.1); renormalised, it converges like the
    cubic spline (with only the nearest neighbours in reach, the two are then the same scheme)."""
    cubic = checks.kernel_dam_break_errors(reg, "cubic-spline")
    wendland = checks.kernel_dam_break_errors(reg, "wendland-talk")
    renormalised = checks.kernel_dam_break_errors(reg, "wendland-talk", renormalise=True)
    assert checks.kernel_dam_break_eoc(cubic).ok and float(checks.kernel_dam_break_eoc(cubic).value) > 0.75
    eoc = checks.kernel_dam_break_eoc(wendland)
    assert not eoc.ok and float(eoc.value) < 0.1 and 0.06 < wendland[-1] < 0.07, wendland
    assert "the error stalls" in eoc.detail
    assert float(checks.kernel_dam_break_eoc(renormalised).value) > 0.75
    assert renormalised == pytest.approx(cubic, rel=1e-10)
    assert checks.kernel_dam_break(wendland).ok and not checks.kernel_dam_break([0.2, 0.1, 0.05, 0.03]).ok


def test_the_battery_reports_the_defect_as_a_measurement(registry):
    report = checks.check(registry, "kernel", "wendland-talk")
    assert report.ok, report.format()
    moment, eoc = report["lattice-first-moment"], report["dam-break-eoc[sph-wb, h = dx]"]
    assert moment.outcome == eoc.outcome == checks.NOT_DECLARED
    assert abs(moment.measured - 1.0 / 16.0) < 1e-14 and float(eoc.measured) < 0.1
    assert report["dam-break[sph-wb, h = dx]"].outcome == checks.PASSED
    text = report.format()
    assert "lattice-first-moment: M1 != 1" in text and "renormalise = true" in text
