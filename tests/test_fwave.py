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
    """The template's functions as plain Python: the compiled loops inline the same code (the
    scheme tests below run it compiled)."""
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


# -- the schemes on cells -----------------------------------------------------------------------
# Default tests reuse few compiled combinations (Euler, first order, wet scenes: those the scheme
# battery compiles anyway; one with dry areas; one second order); the issue's full measurements
# (N = 200, t = 600 s, every hard scene, convergence, PyClaw) are marked slow.

from swebench.core.config import RunConfig  # noqa: E402
from swebench.core.errors import ConfigError  # noqa: E402
from swebench.runner.run import run  # noqa: E402

from test_well_balanced import lake_deviation  # noqa: E402

SCHEMES = ("fwave", "fwave-bernoulli")
ROUND_OFF = 1e-12


@pytest.mark.parametrize("scheme", SCHEMES)
def test_subcritical_bump_keeps_the_discharge_exactly(registry, scheme):
    # t = 600 s, the scene's end: about 18 000 steps at N = 50 (a steady_tol stop would leave
    # a slow mode of 4e-11 in h).
    result = run(RunConfig(scene="goutal-sf", scheme=scheme, n=50), registry)
    assert result.ok and result.metrics["residual"] < 1e-12
    assert result.metrics["linf_q"] <= 1e-10
    assert abs(result.metrics["mass_balance"]) < 1e-12
    if scheme == "fwave-bernoulli":
        # Its discrete steady state is the exact Bernoulli relation: the depth too.
        assert result.metrics["l1_h"] <= 1e-12
    else:
        # The trapezoidal psi's steady state is the Bernoulli relation to O(dx^2) only.
        assert 1e-5 < result.metrics["l1_h"] < 1e-3


@pytest.mark.parametrize("scheme", SCHEMES)
@pytest.mark.parametrize("scene", ["lake-immersed", "lake-wavy"])
def test_keeps_the_lake_at_rest(registry, scheme, scene):
    q_max, surface = lake_deviation(registry, scene=scene, scheme=scheme, n=80)
    assert q_max < ROUND_OFF and surface < ROUND_OFF


@pytest.mark.slow  # default-suite budget: the 2-core CI machine, cold cache
@pytest.mark.parametrize("scheme", SCHEMES)
def test_conserves_mass_in_a_closed_box(registry, scheme):
    scene = registry.get("scene", "closed-bump").obj
    result = run(RunConfig(scene="closed-bump", scheme=scheme, n=100, steps=300), registry)
    h0 = scene.initial_state(result.fields.x)[0]
    assert abs(np.sum(result.fields.h - h0) / np.sum(h0)) < ROUND_OFF
    assert np.abs(result.fields.q).max() > 1e-4  # the hump moves: not a test at rest


@pytest.mark.slow  # default-suite budget: the 2-core CI machine, cold cache
def test_emerged_lake_and_dry_bed_dam_break_with_the_fallback(registry):
    # One compiled combination with dry areas: the emerged lake stays at rest (the hydrostatic
    # fallback at the shore), and Ritter's dry-bed dam break stays positive, conserving mass.
    q_max, surface = lake_deviation(registry, scene="lake-emerged", scheme="fwave-bernoulli", n=80)
    assert q_max < ROUND_OFF and surface < ROUND_OFF
    result = run(RunConfig(scene="ritter", scheme="fwave-bernoulli", n=100), registry)
    assert result.ok, result.reason
    assert result.fields.h.min() >= 0.0 and abs(result.metrics["mass_balance"]) < ROUND_OFF
    assert result.metrics["l1_h"] < 0.02


def smooth_errors(registry, scheme, reconstruction, ns, fine):
    """L1(h) against the cell averages of a fine run of the same scheme on flat-periodic."""
    reference = run(RunConfig(scene="flat-periodic", scheme=scheme, n=fine, reconstruction=reconstruction),
                    registry).fields.h
    errors = []
    for n in ns:
        h = run(RunConfig(scene="flat-periodic", scheme=scheme, n=n, reconstruction=reconstruction), registry).fields.h
        errors.append(np.abs(h - reference.reshape(n, fine // n).mean(axis=1)).sum() / n)
    return np.array(errors)


@pytest.mark.slow  # default-suite budget: the 2-core CI machine, cold cache
def test_second_order_with_the_wave_limiter(registry):
    # mc: the first-order scheme's EOC is 1.0 here, the corrected one's about 2.
    errors = smooth_errors(registry, "fwave", "mc", (50, 100, 200), 800)
    eocs = np.log2(errors[:-1] / errors[1:])
    assert np.all(eocs >= 1.8), (errors, eocs)
    # A moving steady state: every wave vanishes, so does the correction; still exact.
    result = run(RunConfig(scene="goutal-sf", scheme="fwave", n=50, reconstruction="mc", steady_tol=1e-12), registry)
    assert result.ok and result.metrics["linf_q"] <= 1e-10 and abs(result.metrics["mass_balance"]) < ROUND_OFF


def test_configuration_errors(registry):
    RunConfig(scene="goutal-tf", scheme="fwave", n=50, integrator="ssp-rk2").resolve(registry)
    with pytest.raises(ConfigError, match="flux is set"):
        RunConfig(scene="goutal-tf", scheme="fwave", n=50, flux="hll").resolve(registry)
    with pytest.raises(ConfigError, match="one Euler stage"):
        run(RunConfig(scene="goutal-tf", scheme="fwave-bernoulli", n=50, reconstruction="mc", integrator="ssp-rk2"),
            registry)


# -- the issue's measurements (slow) ---------------------------------------------------------------

HARD_SCENES = ("ritter", "dam-break-strong", "thacker", "lake-emerged")


def jump_free_discharge_error(registry, result, jump_cells):
    """max |q - q_exact| outside the ``jump_cells`` cells of largest error (a captured shock)."""
    scene = registry.get("scene", result.config["scene"]).obj
    error = np.abs(result.fields.q - scene.exact(result.fields.x, result.t_reached)[1])
    return float(np.sort(error)[:-jump_cells].max()) if jump_cells else float(error.max())


@pytest.mark.slow
@pytest.mark.parametrize("scheme", SCHEMES)
def test_the_issue_targets_on_the_bumps(registry, scheme):
    # N = 200, t = 600 s. Measured: SF L_inf(q) 7.6e-14 / 7.9e-14, L1(h) 1.56e-5 (= PyClaw's
    # f-wave) / 9.4e-14; TF 1.9e-8 / 1.7e-8 at t = 600 s: a slow transient at the sonic crest,
    # 1.7e-10 at t = 6000 s.
    sf = run(RunConfig(scene="goutal-sf", scheme=scheme, n=200), registry)
    assert sf.metrics["linf_q"] <= 1e-10
    assert sf.metrics["l1_h"] <= (1e-12 if scheme == "fwave-bernoulli" else 1.6e-5)
    tf = run(RunConfig(scene="goutal-tf", scheme=scheme, n=200), registry)
    assert tf.metrics["linf_q"] <= 2.5e-8
    tf_long = run(RunConfig(scene="goutal-tf", scheme=scheme, n=200, t_end=6000.0, steady_tol=1e-14), registry)
    assert tf_long.metrics["linf_q"] <= 1e-9 < tf.metrics["linf_q"] / 10
    # TFS: the captured jump keeps one cell off q (3.9e-2 / 2.7e-2); elsewhere the same slow
    # transient, at t = 6000 s 1.05e-10 (fwave, still decaying) / 2.6e-12.
    tfs = run(RunConfig(scene="goutal-tfs", scheme=scheme, n=200, t_end=6000.0, steady_tol=1e-14), registry)
    assert jump_free_discharge_error(registry, tfs, 1) <= 2e-10 and tfs.metrics["linf_q"] > 1e-2


@pytest.mark.slow
@pytest.mark.parametrize("scheme", SCHEMES)
def test_second_order_reaches_the_transcritical_steady_state(registry, scheme):
    # Measured (mc, N = 200, t = 600 s): L_inf(q) 3.6e-14 / 5.2e-14, L1(h) 9.9e-4 / 7.1e-5
    # (first order: 7.0e-3 / 6.9e-3).
    result = run(RunConfig(scene="goutal-tf", scheme=scheme, n=200, reconstruction="mc"), registry)
    assert result.metrics["linf_q"] <= 1e-10 and result.metrics["l1_h"] < 1.2e-3
    # TFS, mc, t = 600 s: outside the jump cell 8.2e-11 / 2.1e-10 (first order: 1.2e-8).
    tfs = run(RunConfig(scene="goutal-tfs", scheme=scheme, n=200, reconstruction="mc"), registry)
    assert jump_free_discharge_error(registry, tfs, 1) <= 3e-10


@pytest.mark.slow
@pytest.mark.parametrize("reconstruction", ["none", "mc"])
@pytest.mark.parametrize("scheme", SCHEMES)
@pytest.mark.parametrize("scene", HARD_SCENES)
def test_every_hard_scene_stays_positive(registry, scene, scheme, reconstruction):
    result = run(RunConfig(scene=scene, scheme=scheme, n=200, cfl=0.45, reconstruction=reconstruction), registry)
    assert result.ok, result.reason
    assert result.fields.h.min() >= 0.0 and abs(result.metrics["mass_balance"]) < ROUND_OFF


@pytest.mark.slow
@pytest.mark.parametrize("reconstruction", ["none", "minmod", "mc"])
@pytest.mark.parametrize("scheme", SCHEMES)
@pytest.mark.parametrize("scene", ["lake-immersed", "lake-emerged", "lake-wavy"])
def test_every_lake_stays_at_rest(registry, scene, scheme, reconstruction):
    q_max, surface = lake_deviation(registry, scene=scene, scheme=scheme, n=80, reconstruction=reconstruction)
    assert q_max < ROUND_OFF and surface < ROUND_OFF


@pytest.mark.slow
@pytest.mark.parametrize("integrator", ["ssp-rk2", "ssp-rk3"])
@pytest.mark.parametrize("scheme", SCHEMES)
def test_every_integrator_keeps_the_moving_steady_state(registry, scheme, integrator):
    result = run(RunConfig(scene="goutal-sf", scheme=scheme, n=50, integrator=integrator), registry)
    assert result.ok and result.metrics["linf_q"] <= 1e-10 and abs(result.metrics["mass_balance"]) < ROUND_OFF
    q_max, surface = lake_deviation(registry, scene="lake-emerged", scheme=scheme, n=80, integrator=integrator)
    assert q_max < ROUND_OFF and surface < ROUND_OFF


@pytest.mark.slow
def test_first_order_depth_converges_at_second_order_on_the_subcritical_bump(registry):
    # Measured L1(h), N = 200 .. 1600: 1.56e-5, 4.07e-6, 1.04e-6, 2.62e-7 (EOC 1.94, 1.97, 1.99): the
    # trapezoidal psi's steady state, q exact.
    errors = np.array([run(RunConfig(scene="goutal-sf", scheme="fwave", n=n), registry).metrics["l1_h"]
                       for n in (200, 400, 800, 1600)])
    assert np.all(np.log2(errors[:-1] / errors[1:]) >= 1.8), errors


@pytest.mark.slow
@pytest.mark.parametrize("reconstruction, low, high", [("none", 0.9, 1.2), ("minmod", 1.8, 2.2), ("mc", 1.8, 2.3)])
def test_order_on_a_smooth_unsteady_flow(registry, reconstruction, low, high):
    # Measured (N = 50 .. 800 against N = 6400): none 0.98-1.09, minmod 1.84-2.03, mc 1.89-2.14.
    errors = smooth_errors(registry, "fwave", reconstruction, (100, 200, 400, 800), 6400)
    eocs = np.log2(errors[:-1] / errors[1:])
    assert np.all((low <= eocs) & (eocs <= high)), eocs


# -- against PyClaw (Clawpack): the same method ----------------------------------------------------

def pyclaw_run(registry, **config):
    pytest.importorskip("clawpack", reason="Clawpack is not installed (extra [pyclaw])")
    return run(RunConfig(scheme="pyclaw-fwave", **config), registry)


@pytest.mark.pyclaw
@pytest.mark.slow
@pytest.mark.parametrize("scene, order, dh_max", [("goutal-sf", 1, 1e-12), ("goutal-tf", 1, 1e-10),
                                                  ("goutal-sf", 2, 1e-12), ("goutal-tf", 2, 1e-6)])
def test_equals_pyclaw_fwave(registry, scene, order, dh_max):
    # Measured max |dh|, |dq| at N = 200, t = 600 s: SF 1.8e-13, 2.4e-13; TF 2.2e-11, 3.4e-14;
    # order 2 (mc): SF 1.2e-13, 4.1e-13; TF 4.4e-7 at the crest, 1.2e-13. The time steps
    # differ (PyClaw's from the last step's Courant number), and so do the transients; the
    # first-order fixed point (delta = 0 at every face) does not depend on dt, while near the
    # sonic crest the second-order one does (1 - lam |s| with s ~ 0 there).
    peer = pyclaw_run(registry, scene=scene, n=200, order=order, **({"limiter": "mc"} if order == 2 else {}))
    ours = run(RunConfig(scene=scene, scheme="fwave", n=200, reconstruction="mc" if order == 2 else "none"), registry)
    assert peer.ok and ours.ok
    assert np.abs(peer.fields.h - ours.fields.h).max() <= dh_max
    assert np.abs(peer.fields.q - ours.fields.q).max() <= 1e-12
