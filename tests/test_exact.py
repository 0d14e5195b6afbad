"""Checks of the exact solutions in swebench.exact (spec section 9)."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from swebench.core import exact

G = 9.81
X = np.union1d(np.linspace(0.0, 25.0, 2001), [10.0, exact.tfs_shock_position(0.18, 0.33, G)])


def froude(h, q):
    return np.abs(q) / (h * np.sqrt(G * h))


def head(x, h, q):
    """Bernoulli head q^2/(2 g h^2) + h + Z."""
    return q * q / (2 * G * h * h) + h + exact.bump_topography(x)


def crest_head(q):
    return 1.5 * (q * q / G) ** (1 / 3) + 0.2


def outlet_head(q, h_out):
    return q * q / (2 * G * h_out**2) + h_out


def test_bump_topography():
    z = exact.bump_topography(np.array([0.0, 8.0, 9.0, 10.0, 11.0, 12.0, 25.0]))
    np.testing.assert_allclose(z, [0, 0, 0.15, 0.2, 0.15, 0, 0], rtol=0, atol=1e-15)


@pytest.mark.parametrize("case", ["tf", "tfs", "sf"])
def test_bernoulli_residual_and_constant_discharge(case):
    if case == "tf":
        q0 = 1.53
        h, q = exact.transcritical_bump(X, q0, G)
        c = np.full_like(X, crest_head(q0))
    elif case == "sf":
        q0 = 4.42
        h, q = exact.subcritical_bump(X, q0, 2.0, G)
        c = np.full_like(X, outlet_head(q0, 2.0))
    else:
        q0 = 0.18
        h, q = exact.transcritical_shock_bump(X, q0, 0.33, G)
        x_s = exact.tfs_shock_position(q0, 0.33, G)
        c = np.where(X < x_s, crest_head(q0), outlet_head(q0, 0.33))
    assert np.all(q == q0)  # exact: q is constant
    residual = np.abs(head(X, h, q) - c) / c
    assert residual.max() < 1e-10  # relative Bernoulli residual


def test_tf_critical_at_crest_and_transcritical():
    q0 = 1.53
    h_c = (q0 * q0 / G) ** (1 / 3)
    h, q = exact.transcritical_bump(X, q0, G)
    h10, q10 = exact.transcritical_bump(np.array([10.0]), q0, G)
    assert abs(froude(h10, q10)[0] - 1.0) < 1e-8  # critical at the crest
    assert abs(h10[0] - h_c) < 1e-12 * h_c
    assert np.all(froude(h, q)[X < 10.0] < 1.0)   # subcritical upstream
    assert np.all(froude(h, q)[X > 10.0] > 1.0)   # supercritical downstream


def test_sf_subcritical_everywhere():
    h, q = exact.subcritical_bump(X, 4.42, 2.0, G)
    assert np.all(froude(h, q) < 1.0)
    assert abs(h[-1] - 2.0) < 1e-12  # outlet depth


def test_tfs_jump():
    q0, h_out = 0.18, 0.33
    x_s = exact.tfs_shock_position(q0, h_out, G)
    assert abs(x_s - 11.6656) < 1e-3  # spec value
    # the two branches at x_s satisfy the stationary Rankine-Hugoniot condition
    h1 = exact.transcritical_bump(np.array([x_s]), q0, G)[0][0]        # supercritical (x_s > 10)
    h2 = exact.subcritical_bump(np.array([x_s]), q0, h_out, G)[0][0]
    assert h1 < h2
    rh = q0**2 * (1 / h1 - 1 / h2) + 0.5 * G * (h1**2 - h2**2)
    assert abs(rh) < 1e-10
    h, q = exact.transcritical_shock_bump(X, q0, h_out, G)
    fr = froude(h, q)
    assert np.all(fr[X < 10.0] < 1.0)
    assert np.all(fr[(X > 10.0) & (X < x_s)] > 1.0)
    assert np.all(fr[X >= x_s] < 1.0)               # subcritical after the jump
    assert abs(h[X == x_s][0] - h2) < 1e-14         # the jump belongs to the downstream side
    assert abs(h[-1] - h_out) < 1e-12               # outlet depth


def test_subcritical_raises_when_choked():
    # the TFS outlet head is too small for a subcritical flow over the crest
    with pytest.raises(ValueError):
        exact.subcritical_bump(np.array([10.0]), 0.18, 0.33, G)


# -- dam breaks ---------------------------------------------------------------------

H_L, H_R, X0, T = 5.0, 1.0, 0.5, 0.05


def stoker_breaks(t):
    h_m, u_m, s = exact.stoker_middle_state(H_L, H_R, G)
    return [X0 - math.sqrt(G * H_L) * t, X0 + (u_m - math.sqrt(G * h_m)) * t, X0 + s * t]


def test_stoker_conserves_mass_and_momentum_balance():
    points = stoker_breaks(T)
    assert 0.0 < points[0] and points[-1] < 1.0  # no wave has left [0, 1]
    mass = quad(lambda x: exact.stoker_dam_break(x, T, H_L, H_R, X0, G)[0], 0, 1, points=points, limit=200)[0]
    assert abs(mass - (X0 * H_L + (1 - X0) * H_R)) < 1e-10
    # d/dt of the total discharge is the momentum-flux difference g/2 (h_l^2 - h_r^2)
    momentum = quad(lambda x: exact.stoker_dam_break(x, T, H_L, H_R, X0, G)[1], 0, 1, points=points, limit=200)[0]
    assert abs(momentum - T * 0.5 * G * (H_L**2 - H_R**2)) < 1e-10


def test_stoker_shock_rankine_hugoniot():
    x_shock = stoker_breaks(T)[2]
    s = (x_shock - X0) / T
    h, q = exact.stoker_dam_break(np.array([x_shock - 1e-9, x_shock + 1e-9]), T, H_L, H_R, X0, G)
    (h_m, h_r), (q_m, q_r) = h, q
    assert h_r == H_R and q_r == 0.0
    assert abs(s * (h_m - h_r) - (q_m - q_r)) < 1e-10 * q_m                       # mass
    flux = lambda hh, qq: qq * qq / hh + 0.5 * G * hh * hh
    assert abs(s * (q_m - q_r) - (flux(h_m, q_m) - flux(h_r, q_r))) < 1e-10 * flux(h_m, q_m)  # momentum


def test_stoker_small_time_limit_and_self_similarity():
    x = np.linspace(0, 1, 1001)
    x = x[np.abs(x - X0) > 1e-6]
    h, q = exact.stoker_dam_break(x, 1e-9, H_L, H_R, X0, G)
    assert np.array_equal(h, np.where(x < X0, H_L, H_R)) and np.all(q == 0.0)  # exactly the initial step
    xi = np.linspace(-8.0, 8.0, 321)
    h1, q1 = exact.stoker_dam_break(X0 + xi * 0.01, 0.01, H_L, H_R, X0, G)
    h2, q2 = exact.stoker_dam_break(X0 + xi * 0.04, 0.04, H_L, H_R, X0, G)
    np.testing.assert_allclose(h1, h2, rtol=1e-12)   # depends on (x - x0)/t only
    np.testing.assert_allclose(q1, q2, rtol=1e-12, atol=1e-12)


def test_stoker_mirror():
    x = np.linspace(0, 1, 101)
    h, q = exact.stoker_dam_break(x, T, H_L, H_R, X0, G)
    hm, qm = exact.stoker_dam_break(2 * X0 - x, T, H_R, H_L, X0, G)
    np.testing.assert_allclose(hm, h, rtol=1e-14)
    np.testing.assert_allclose(qm, -q, rtol=1e-14)


def test_ritter_fan_and_mass():
    t = 0.02
    c = math.sqrt(G * H_L)
    x = np.linspace(X0 - c * t, X0 + 2 * c * t, 201)[1:-1]
    h, q = exact.ritter_dam_break(x, t, H_L, X0, G)
    expected = 4 / (9 * G) * (c - (x - X0) / (2 * t)) ** 2
    np.testing.assert_allclose(h, expected, rtol=1e-12)
    np.testing.assert_allclose(q, h * 2 / 3 * ((x - X0) / t + c), rtol=1e-12)
    h_out, q_out = exact.ritter_dam_break(np.array([0.0, X0 + 2 * c * t + 1e-9, 1.0]), t, H_L, X0, G)
    assert np.array_equal(h_out, [H_L, 0.0, 0.0]) and np.all(q_out == 0.0)
    assert X0 + 2 * c * t < 1.0  # the front is still inside [0, 1]
    mass = quad(lambda s: exact.ritter_dam_break(s, t, H_L, X0, G)[0], 0, 1,
                points=[X0 - c * t, X0 + 2 * c * t], limit=200)[0]
    assert abs(mass - X0 * H_L) < 1e-10
