"""The fluctuation (f-wave) schemes (docs/numerics.md, "Fluctuation (f-wave) schemes"):
the pointwise functions of swebench/engine/_fwave.py, then the cell schemes `fwave` and
`fwave-bernoulli` built on them."""

import math

import numpy as np
import pytest

from swebench.engine import codegen

G = 9.81
DRY_TOL = 1e-10


@pytest.fixture(scope="module")
def fw():
    """The template's functions as plain Python (the compiled loop inlines the same code)."""
    return codegen.build(("_fwave.py",), {}, {}, compiled=False)


def flux(h, q):
    return np.array([q, q * q / h + 0.5 * G * h * h]) if h > DRY_TOL else np.array([0.0, 0.5 * G * h * h])


def head(h, q, z):
    return q * q / (2 * h * h) + G * (h + z)


def random_states(seed=1, count=200):
    """Wet pairs, sub- and supercritical, either direction, and pairs with one dry side."""
    rng = np.random.default_rng(seed)
    states = []
    for k in range(count):
        h_l, h_r = rng.uniform(0.01, 3.0, 2)
        q_l, q_r = rng.uniform(-15.0, 15.0, 2)
        if k % 10 == 0:
            h_l, q_l = 0.0, 0.0
        elif k % 10 == 1:
            h_r, q_r = 0.0, 0.0
        states.append((h_l, q_l, h_r, q_r, rng.uniform(-5.0, 5.0)))
    return states


def test_fluctuations_add_up_to_the_residual(fw):
    for h_l, q_l, h_r, q_r, psi in random_states():
        lm_h, lm_q, rp_h, rp_q, _ = fw.fwave_fluctuations(h_l, q_l, h_r, q_r, psi, G, DRY_TOL)
        delta = flux(h_r, q_r) - flux(h_l, q_l) - np.array([0.0, psi])
        scale = np.abs(flux(h_r, q_r)).max() + np.abs(flux(h_l, q_l)).max() + abs(psi)
        assert np.abs(np.array([lm_h + rp_h, lm_q + rp_q]) - delta).max() <= 1e-14 * scale


def test_waves_go_where_their_speeds_say(fw):
    for h_l, q_l, h_r, q_r, psi in random_states(seed=2):
        beta1, beta2, s1, s2 = fw.fwave_strengths(h_l, q_l, h_r, q_r, psi, G, DRY_TOL)
        lm_h, lm_q, rp_h, rp_q, speed = fw.fwave_fluctuations(h_l, q_l, h_r, q_r, psi, G, DRY_TOL)
        # A wave of speed 0 (a dry side's s_k = u - c = 0) goes half each way, as in Clawpack.
        share = {-1: (1.0, 0.0), 0: (0.5, 0.5), 1: (0.0, 1.0)}
        waves = [(share[int(np.sign(s))], b * np.array([1.0, s])) for b, s in ((beta1, s1), (beta2, s2))]
        left = sum(w[0] * z for w, z in waves)
        right = sum(w[1] * z for w, z in waves)
        assert np.array_equal([lm_h, lm_q], left) and np.array_equal([rp_h, rp_q], right)
        assert speed == max(abs(s1), abs(s2))


def test_speeds_are_roe_speeds_bounded_by_einfeldt(fw):
    h_l, u_l, h_r, u_r = 2.0, 1.0, 0.5, 3.0
    s1, s2 = fw.fwave_speeds(h_l, u_l, h_r, u_r, G)
    u_hat = (math.sqrt(h_l) * u_l + math.sqrt(h_r) * u_r) / (math.sqrt(h_l) + math.sqrt(h_r))
    c_hat = math.sqrt(G * (h_l + h_r) / 2)
    assert s1 == min(u_l - math.sqrt(G * h_l), u_hat - c_hat)
    assert s2 == max(u_r + math.sqrt(G * h_r), u_hat + c_hat)
    # Supercritical to the right: both waves go right and nothing reaches the left cell.
    lm_h, lm_q, rp_h, rp_q, _ = fw.fwave_fluctuations(0.5, 5.0, 0.6, 5.5, 0.3, G, DRY_TOL)
    assert (lm_h, lm_q) == (0.0, 0.0) and (rp_h, rp_q) != (0.0, 0.0)


def test_both_sides_dry_make_no_waves(fw):
    assert fw.fwave_fluctuations(0.0, 0.0, 1e-12, 3.0, 0.0, G, DRY_TOL) == (0.0, 0.0, 0.0, 0.0, 0.0)


def test_trapezoidal_source_keeps_the_lake_at_rest(fw):
    surface = 2.0
    for z_l, z_r in ((0.0, 0.7), (0.3, -1.2), (1.1, 1.1)):
        h_l, h_r = surface - z_l, surface - z_r
        psi = fw.psi_trapezoidal(h_l, h_r, z_l, z_r, G)
        lm_h, lm_q, rp_h, rp_q, _ = fw.fwave_fluctuations(h_l, 0.0, h_r, 0.0, psi, G, DRY_TOL)
        assert max(abs(lm_q), abs(rp_q), abs(lm_h), abs(rp_h)) <= 1e-14 * G * surface ** 2


@pytest.mark.parametrize("h_l, q, z_l, z_r", [
    (2.0, 4.42, 0.0, 0.2),      # subcritical over a bump (Goutal SF)
    (1.5, 4.42, 0.2, 0.05),     # subcritical down the bump
    (0.4, 1.53, 0.2, 0.0),      # supercritical downstream of the crest (Goutal TF)
    (0.3, 4.42, 0.0, 0.15),     # supercritical up the bump
    (2.0, -4.42, 0.1, 0.0),     # the other direction
])
def test_bernoulli_depth_keeps_head_discharge_and_branch(fw, h_l, q, z_l, z_r):
    h_star = fw.bernoulli_depth(h_l, q, z_l, z_r, G, DRY_TOL)
    energy = head(h_l, q, z_l)
    assert abs(head(h_star, q, z_r) - energy) <= 4e-16 * energy
    h_crit = (q * q / G) ** (1 / 3)
    assert (h_star > h_crit) == (h_l > h_crit)
    # The residual of the two states on one Bernoulli curve is round-off.
    psi = fw.psi_bernoulli(h_l, q, z_l, z_r, G, DRY_TOL)
    lm_h, lm_q, rp_h, rp_q, _ = fw.fwave_fluctuations(h_l, q, h_star, q, psi, G, DRY_TOL)
    assert max(abs(lm_q), abs(rp_q), abs(lm_h), abs(rp_h)) <= 1e-14 * G * h_l ** 2


def test_bernoulli_depth_fallbacks(fw):
    # Flat: the same depth, bit for bit.
    assert fw.bernoulli_depth(1.3, 2.0, 0.4, 0.4, G, DRY_TOL) == 1.3
    # At rest: the hydrostatic depth, zero on emerged topography; a dry side likewise.
    assert fw.bernoulli_depth(1.0, 0.0, 0.0, 0.4, G, DRY_TOL) == 1.0 + 0.0 - 0.4
    assert fw.bernoulli_depth(0.3, 0.0, 0.0, 0.5, G, DRY_TOL) == 0.0
    assert fw.bernoulli_depth(0.0, 0.0, 0.5, 0.0, G, DRY_TOL) == 0.5
    # A head below the critical one at z_r: the critical depth.
    q = 1.53
    h_crit = (q * q / G) ** (1 / 3)
    assert fw.bernoulli_depth(0.5, q, 0.0, 0.2, G, DRY_TOL) == h_crit


def test_hydrostatic_fallback_is_the_reconstruction_as_fluctuations(fw):
    # At rest at an emerged shore, either side dry: no fluctuation at all.
    assert fw.hydrostatic_fluctuations(0.0, 0.0, 0.3, 0.0, 0.5, 0.2, G, DRY_TOL)[:4] == (0.0, 0.0, 0.0, 0.0)
    assert fw.hydrostatic_fluctuations(0.3, 0.0, 0.0, 0.0, 0.2, 0.5, G, DRY_TOL)[:4] == (0.0, 0.0, 0.0, 0.0)
    # A-delta + A+delta = f(U_r) - f(U_l) - S_l - S_r; the mass flux f_h(U_l) + A-delta_h is
    # that of HLL on the reconstructed states.
    h_l, q_l, h_r, q_r, z_l, z_r = 0.8, 0.5, 1e-3, 0.0, 0.1, 0.3
    lm_h, lm_q, rp_h, rp_q, _ = fw.hydrostatic_fluctuations(h_l, q_l, h_r, q_r, z_l, z_r, G, DRY_TOL)
    hs_l, hs_r = h_l + z_l - z_r, h_r  # z* = z_r
    sources = 0.5 * G * (hs_l ** 2 - h_l ** 2) + 0.5 * G * (h_r ** 2 - hs_r ** 2)
    delta = flux(h_r, q_r) - flux(h_l, q_l)
    assert np.allclose([lm_h + rp_h, lm_q + rp_q], delta - np.array([0.0, sources]), rtol=0, atol=1e-15)
    u_l, c_l, c_r = q_l / h_l, math.sqrt(G * hs_l), math.sqrt(G * hs_r)
    s_l, s_r = min(u_l - c_l, -c_r), max(u_l + c_l, c_r)
    hll_h = (s_r * hs_l * u_l + s_l * s_r * (hs_r - hs_l)) / (s_r - s_l)
    assert lm_h + q_l == pytest.approx(hll_h, abs=1e-15)


def test_compiled_functions_match_the_python_ones(fw):
    compiled = codegen.build(("_fwave.py",), {}, {}, compiled=True)
    for h_l, q_l, h_r, q_r, psi in random_states(seed=3, count=20):
        assert compiled.fwave_fluctuations(h_l, q_l, h_r, q_r, psi, G, DRY_TOL) == \
            fw.fwave_fluctuations(h_l, q_l, h_r, q_r, psi, G, DRY_TOL)
    assert compiled.bernoulli_depth(0.4, 1.53, 0.2, 0.0, G, DRY_TOL) == fw.bernoulli_depth(0.4, 1.53, 0.2, 0.0, G, DRY_TOL)
