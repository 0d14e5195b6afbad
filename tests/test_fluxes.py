"""Contract tests of every registered numerical flux (spec section 7).

Every flux found in the registry is checked, so a new flux plugin is tested automatically:
consistency, mirror symmetry, dry states, positivity (for the fluxes declared positive), the
sonic points, a short dam break against Stoker's exact solution, and agreement of the
compiled function with the Python one. The checks themselves live in :mod:`swebench.kit.checks`
(the battery of ``swebench check flux NAME``); each test here asserts one of them.
"""

import math

import numpy as np
import pytest

from swebench.kit import checks
from swebench.core.registry import load_registry

REG = load_registry()
FLUXES = REG.entries("flux")
POSITIVE = [e for e in FLUXES if e.properties["positive"]]


def by_name(entries):
    return pytest.mark.parametrize("entry", entries, ids=[e.name for e in entries])


def assert_holds(measure):
    """The battery's measurement is within its tolerance."""
    assert measure.ok, f"measured {measure.value}, tolerance {measure.tolerance}: {measure.detail}"


def test_flux_plugin_registers_the_builtin_fluxes():
    assert not [b for b in REG.broken if b[0] == "fluxes"], REG.broken
    assert {"hll", "hlle", "rusanov", "roe", "suliciu", "kinetic"} <= set(REG.names("flux"))
    assert REG.get("flux", "roe").properties["positive"] is False


@by_name(FLUXES)
def test_consistency(entry):
    """F(U, U) = F(U) on wet states (relative tolerance 1e-13)."""
    assert_holds(checks.flux_consistency(entry.obj))


@by_name(FLUXES)
def test_mirror_symmetry(entry):
    """F_h(h_r, -q_r, h_l, -q_l) = -F_h(...) and F_q(...) = F_q(...) (relative tol 1e-12)."""
    assert_holds(checks.flux_mirror_symmetry(entry.obj))


@by_name(FLUXES)
def test_dry_states(entry):
    """h = 0 (or near 0) on one side gives finite fluxes; both sides dry give exactly (0, 0);
    still water next to a dry cell flows into it with at most its own pressure (1e-14)."""
    assert_holds(checks.flux_dry_states(entry.obj))


@by_name(POSITIVE)
def test_positivity_dam_break_onto_dry_bed(entry):
    """Dam break h = 1 | 0: min h >= 0 (tol -1e-14) at every step; the front advances."""
    assert_holds(checks.flux_positivity_dry_dam_break(entry.obj))


@by_name(POSITIVE)
def test_positivity_double_rarefaction_into_vacuum(entry):
    """u = -3 | +3, h = 1, g = 1: a vacuum opens; min h >= 0 (tol -1e-14), middle h < 0.1."""
    assert_holds(checks.flux_positivity_vacuum(entry.obj))


@by_name(POSITIVE)
@pytest.mark.parametrize("near_dry", [False, True], ids=["random", "near-dry"])
def test_positivity_one_step_random(entry, near_dry):
    """h_i - λ (F_h(i, i+1) - F_h(i-1, i)) >= 0 for random triples under λ max(|u| + c) = 1/2.

    Tolerance: -1e-14 times the largest depth of the triple.
    """
    assert_holds(checks.flux_positivity_one_step(entry.obj, near_dry=near_dry))


def test_roe_is_measured_not_positive():
    """The one-step check does catch a flux that is not positive (Roe's, near dry states)."""
    assert not checks.flux_positivity_one_step(REG.get("flux", "roe").obj).ok


@by_name(FLUXES)
def test_wet_dam_break_runs(entry):
    """Every flux, positive or not, runs a wet dam break (finite, h > 0)."""
    assert_holds(checks.flux_wet_dam_break(entry.obj))


@by_name(FLUXES)
def test_sonic_points(entry):
    """Consistent at u = +-c (1e-13) and continuous across it (Lipschitz number <= 10)."""
    assert_holds(checks.flux_sonic_consistency(entry.obj))
    assert_holds(checks.flux_sonic_continuity(entry.obj))


def test_sonic_continuity_catches_a_jump():
    """A flux that jumps by 1 % where the left state turns supersonic fails the check."""
    hll = REG.get("flux", "hll").obj

    def jumping(h_l, q_l, h_r, q_r, g):
        f_h, f_q = hll(h_l, q_l, h_r, q_r, g)
        return (f_h * 1.01, f_q) if q_l > h_l * (g * h_l) ** 0.5 else (f_h, f_q)

    assert not checks.flux_sonic_continuity(jumping).ok


def test_stoker_reference_solution():
    """The exact solution conserves mass: ∫h over [0, 1] stays 3 (quadrature tol 1e-4)."""
    x = (np.arange(200000) + 0.5) / 200000
    assert abs(checks.stoker_depth(x, 0.05).mean() - 3.0) < 1e-4


@by_name(FLUXES)
@pytest.mark.parametrize("h_r", [1.0, 0.1], ids=["talk", "transonic"])
def test_short_dam_break_converges(entry, h_r):
    """Dam break h = 5 | h_r against Stoker: L1(100) < 0.15 and L1(400) < L1(100)/2.

    h_r = 0.1 makes the rarefaction transonic (see checks.flux_dam_break_convergence).
    """
    assert_holds(checks.flux_dam_break_convergence(entry.obj, h_r=h_r))


@by_name(FLUXES)
def test_compiled_matches_python(entry):
    """The flux compiled as the engine does gives the Python values (relative tol 1e-14)."""
    assert_holds(checks.flux_compiled_matches_python(entry.obj))


def left_upwind(h_l, q_l, h_r, q_r, g):
    """The physical flux of the left state alone: (0, 0) when that side is dry."""
    return (q_l, q_l * q_l / h_l + 0.5 * g * h_l * h_l) if h_l > 1e-12 else (0.0, 0.0)


def test_flux_errors_are_relative_to_the_flux_scale_of_the_states():
    """A flux that is (0, 0) on one side of the mirror is O(1) wrong, not 1e+300 times."""
    mirror = checks.flux_mirror_symmetry(left_upwind)
    assert not mirror.ok and 0.1 < mirror.value <= 2.0, (mirror.value, mirror.detail)
    # S: the largest of |q|, |q u + g h^2 / 2| and (|u| + c) h over the wet sides; 0 for two dry states.
    assert checks.flux_scale(1.0, 0.0, 0.0, 0.0, g=4.0) == 2.0  # c h = 2 > g h^2 / 2 = 2: a tie
    assert checks.flux_scale(1e-4, 0.0, 0.0, 0.0, g=1.0) == pytest.approx(1e-6)  # c h dominates
    assert checks.flux_scale(2.0, 6.0, 0.0, 7.0, g=1.0) == 20.0  # q u + g h^2 / 2; a dry side counts 0
    assert checks.flux_scale(0.0, 0.0, 1e-13, 0.0) == 0.0
    assert checks.flux_error(3e-3, 0.0) == 3e-3 and checks.flux_error(3e-3, 1e-2) == pytest.approx(0.3)


def test_the_flux_battery_checks_every_flux_in_2d_by_rotation():
    """Every built-in flux is the 1D flux along (1, 0) to the bit, turns with the states and
    the normal, and is conservative across a face in 2D (1e-12 of the flux scale); a flux that
    is not mirror-symmetric is not conservative in 2D and fails."""
    from swebench.kit.checks.flux import flux_rotational_invariance

    for entry in REG.entries("flux"):
        measure = flux_rotational_invariance(entry.obj)
        assert measure.ok and measure.value <= 1e-13, (entry.name, measure)

    def left_speed_rusanov(h_l, q_l, h_r, q_r, g):
        a = abs(q_l / h_l) + math.sqrt(g * h_l) if h_l > 1e-12 else 0.0
        f_l = (q_l, q_l * q_l / h_l + 0.5 * g * h_l * h_l) if h_l > 1e-12 else (0.0, 0.0)
        f_r = (q_r, q_r * q_r / h_r + 0.5 * g * h_r * h_r) if h_r > 1e-12 else (0.0, 0.0)
        return 0.5 * (f_l[0] + f_r[0]) - 0.5 * a * (h_r - h_l), 0.5 * (f_l[1] + f_r[1]) - 0.5 * a * (q_r - q_l)

    measure = flux_rotational_invariance(left_speed_rusanov)
    assert not measure.ok and measure.value > 1e-3
