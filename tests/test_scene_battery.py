"""The scene battery: an exact solution must agree with its scene's own data.

Unsteady scenes: exact(x, 0) is the initial state. Steady scenes: the exact solution is a
steady state (q and Bernoulli's head constant, Rankine-Hugoniot and no energy gain across a
jump). Both: the boundary data. The wrong scenes are in tests/plugins/wrong_scenes.py."""

import pytest

from swebench.kit.checks import PASSED, check


@pytest.mark.parametrize("name, failed, note", [
    ("test-wrong-exact-stoker", ["exact-matches-initial"], "h = 4 at t = 0, initial h = 5"),
    ("test-tilted-lake", ["steady-residual"], "Bernoulli: E = q^2/(2h^2) + g(h + Z) varies"),
    ("test-two-levels", ["steady-residual"], "Rankine-Hugoniot: q^2/h + g h^2/2 = 0.454793 | 0.317698 across the jump at x = 10.3"),
    ("test-reversed-jump", ["steady-residual"], "gains energy in the flow direction"),
    ("test-wrong-boundary-data", ["boundary-data"], "inflow left (x = 0), t = 0: q = 4, the boundary's discharge is 4.42"),
])
def test_a_scene_whose_exact_solution_contradicts_its_data_fails(registry, name, failed, note):
    report = check(registry, "scene", name)
    assert [c.name for c in report.failed] == failed, report.format()
    assert note in report[failed[0]].detail, report[failed[0]].detail
    assert report["smoke[sph-wb]"].outcome == PASSED  # the scene itself runs


def test_a_failed_jump_check_measures_the_momentum_flux_mismatch(registry):
    # At x = 10.3, Z = 0.2 - 0.05 (0.3)^2 = 0.1955: h = 0.3045 | 0.2545; the mismatch
    # g/2 (h_l^2 - h_r^2) is relative to g h_s^2 with h_s = 0.5, the largest depth.
    c = check(registry, "scene", "test-two-levels")["steady-residual"]
    assert c.measured == pytest.approx(0.5 * (0.3045**2 - 0.2545**2) / 0.5**2, rel=1e-9)


@pytest.mark.parametrize("name, checks", [
    ("dam-break", ["exact-matches-initial"]),
    ("thacker", ["exact-matches-initial", "boundary-data"]),
    ("goutal-tfs", ["steady-residual", "boundary-data"]),
    ("lake-emerged", ["steady-residual", "boundary-data"]),
])
def test_builtin_exact_solutions_agree_with_their_scenes(registry, name, checks):
    report = check(registry, "scene", name)
    for c in checks:
        assert report[c].outcome == PASSED and report[c].measured <= 1e-13, report.format()
