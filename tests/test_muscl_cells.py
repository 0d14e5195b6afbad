"""Second order on cells: the smooth simple-wave scene with its exact solution, and MUSCL in
the two finite-volume schemes (docs/numerics.md, "Second order on cells (MUSCL)")."""

import numpy as np
import pytest

from swebench.core import exact
from swebench.kit.checks import PASSED, check

G = 9.81
WAVE = dict(h0=1.0, amplitude=0.1, length=1.0, g=G)


# -- the simple wave -------------------------------------------------------------------------

def _pde_residual(t, delta):
    """Centred differences (step delta in x and t) of the two conservation laws on the exact wave."""
    x = np.linspace(0.0, 1.0, 201)

    def state(xx, tt):
        return exact.simple_wave(xx, tt, **WAVE)

    (h_e, q_e), (h_w, q_w) = state(x + delta, t), state(x - delta, t)
    (h_n, q_n), (h_p, q_p) = state(x, t + delta), state(x, t - delta)

    def momentum_flux(h, q):
        return q * q / h + 0.5 * G * h * h

    mass = (h_n - h_p) / (2 * delta) + (q_e - q_w) / (2 * delta)
    momentum = (q_n - q_p) / (2 * delta) + (momentum_flux(h_e, q_e) - momentum_flux(h_w, q_w)) / (2 * delta)
    return max(np.max(np.abs(mass)), np.max(np.abs(momentum)))


def test_simple_wave_solves_the_shallow_water_equations():
    # Centred differences have an O(delta^2) error: the residual falls by 4 when delta halves.
    t = 0.5 * exact.simple_wave_break_time(**WAVE)
    coarse, fine = _pde_residual(t, 4e-4), _pde_residual(t, 2e-4)
    assert fine < 5e-4 and 3.8 < coarse / fine < 4.2, (coarse, fine)


def test_simple_wave_keeps_the_riemann_invariant_and_is_periodic():
    t = 0.3
    x = np.linspace(-1.0, 2.0, 3001)
    h, q = exact.simple_wave(x, t, **WAVE)
    j_minus = q / h - 2 * np.sqrt(G * h)
    np.testing.assert_allclose(j_minus, -2 * np.sqrt(G), rtol=0, atol=1e-13)
    np.testing.assert_allclose(exact.simple_wave(x + 1.0, t, **WAVE)[0], h, rtol=0, atol=1e-14)


def test_simple_wave_agrees_with_a_scalar_root_finder_to_round_off():
    # The foot xi of the characteristic through (x, t) solves x = xi + lambda(h_init(xi)) t;
    # brentq on the same equation, point by point, is an independent solver.
    from scipy.optimize import brentq

    t = 0.33  # close to t_break = 0.338, where the front is steep
    x = np.linspace(0.0, 1.0, 101)
    h, _ = exact.simple_wave(x, t, **WAVE)

    def foot_residual(xi, x_i):
        return xi + t * exact.simple_wave_speed(exact.simple_wave_initial(xi, 1.0, 0.1, 1.0), 1.0, G) - x_i

    feet = [brentq(foot_residual, x_i - 2 * t * 3.5, x_i, args=(x_i,), xtol=1e-15, rtol=1e-15) for x_i in x]
    np.testing.assert_allclose(h, exact.simple_wave_initial(np.array(feet), 1.0, 0.1, 1.0), rtol=0, atol=1e-13)


def test_simple_wave_break_time_and_refusal_after_it():
    t_break = exact.simple_wave_break_time(**WAVE)
    # Small amplitude: d lambda / d xi = 3 pi a sqrt(g / h0) cos(...) to first order in a.
    assert t_break == pytest.approx(1.0 / (3 * np.pi * 0.1 * np.sqrt(G)), rel=0.02)
    # Just before t_break the depth has a near-vertical front; after it, no smooth solution.
    h, _ = exact.simple_wave(np.linspace(0, 1, 20001), 0.999 * t_break, **WAVE)
    assert np.max(np.abs(np.diff(h))) * 20000 > 20.0
    with pytest.raises(ValueError, match="t_break"):
        exact.simple_wave(np.zeros(3), 1.01 * t_break, **WAVE)


def test_simple_wave_scene_passes_the_scene_battery(registry):
    scene = registry.get("scene", "simple-wave").obj
    assert scene.t_end == pytest.approx(0.5 * exact.simple_wave_break_time(**WAVE), rel=1e-15)
    report = check(registry, "scene", "simple-wave")
    assert not report.failed, report.format()
    for name in ("exact-matches-initial", "boundary-data"):
        assert report[name].outcome == PASSED and report[name].measured <= 1e-13, report.format()
