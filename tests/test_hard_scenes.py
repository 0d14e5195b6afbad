"""The hard scenes (swebench.plugins.hard_scenes): valid initial states, recorded topography
shifts, exact solutions that satisfy what they should, and positivity of every flux declared
positive on every hard scene with both schemes."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from swebench.core import exact
from swebench.core.config import RunConfig
from swebench.plugins import hard_scenes
from swebench.core.registry import load_registry
from swebench.runner.run import run

REG = load_registry()
SCENES = {e.name: e.obj for e in REG.entries("scene")}
NEW = ("ritter", "dam-break-strong", "thacker", "leveque-small", "leveque-large")
# Every hard scene: the new ones and the emerged lake at rest (dry crest) of the built-ins.
HARD = hard_scenes.HARD_SCENES
POSITIVE_FLUXES = sorted(e.name for e in REG.entries("flux") if e.properties["positive"])
G = 9.81


def cells(scene, n=200):
    a, b = scene.domain
    return a + (np.arange(n) + 0.5) * (b - a) / n


def test_hard_scenes_are_registered_with_references():
    assert set(HARD) <= set(SCENES)
    for name in NEW:
        entry = REG.get("scene", name)
        assert entry.reference and entry.summary and entry.properties["hard"]
        assert entry.properties["z_shift"] == SCENES[name].z_shift


@pytest.mark.parametrize("name", NEW)
def test_initial_state_is_valid(name):
    scene = SCENES[name]
    x = cells(scene)
    h, q, z = scene.initial_state(x)
    assert all(np.all(np.isfinite(v)) for v in (h, q, z))
    assert np.all(h >= 0.0) and np.all(q == 0.0)       # every hard scene starts at rest
    assert np.all(h + z > 0.0)                          # H > 0: X = h/H is defined
    assert scene.dry == bool(np.any(h == 0.0))
    if scene.dry:                                       # Z > 0 wherever h can vanish (spec 1)
        assert np.all(z > 0.0)
    if scene.flat:
        assert np.all(z == 0.0)
    for scheme in ("sph-wb", "hydrostatic-upwind"):    # the run's own checks accept it
        RunConfig(scene=name, scheme=scheme, n=100).resolve(REG)


def test_topography_shifts_are_recorded():
    """Z <- Z - min Z + delta where h can vanish, the added constant in Scene.z_shift."""
    ritter, thacker = SCENES["ritter"], SCENES["thacker"]
    delta = hard_scenes.DELTA
    x = np.linspace(*ritter.domain, 101)
    assert ritter.z_shift == delta * 1.0 and np.all(ritter.topography(x) == ritter.z_shift)
    x = np.linspace(*thacker.domain, 4001)
    h0 = hard_scenes.THACKER["h0"]
    assert thacker.z_shift == pytest.approx(h0 * (1.0 + delta))
    unshifted = exact.thacker_topography(x, hard_scenes.THACKER["a"], h0, hard_scenes.THACKER["x_c"])
    np.testing.assert_allclose(thacker.topography(x) - unshifted, thacker.z_shift, rtol=0, atol=1e-15)
    assert thacker.topography(x).min() == pytest.approx(delta * h0, abs=1e-12)  # min Z = delta
    for name in ("dam-break-strong", "leveque-small", "leveque-large"):       # nothing dry
        assert SCENES[name].z_shift == 0.0 and not SCENES[name].dry


def test_strong_dam_break_ratio_and_waves_inside():
    scene = SCENES["dam-break-strong"]
    h, _, _ = scene.initial_state(cells(scene))
    assert h.max() / h.min() == pytest.approx(1e3)
    h_m, u_m, s = exact.stoker_middle_state(1.0, 1e-3, G)
    assert 0.0 < 0.5 - math.sqrt(G) * scene.t_end and 0.5 + s * scene.t_end < 1.0
    mass = quad(lambda x: scene.exact(x, scene.t_end)[0], 0, 1, limit=400,
                points=[0.5 - math.sqrt(G) * scene.t_end, 0.5 + (u_m - math.sqrt(G * h_m)) * scene.t_end,
                        0.5 + s * scene.t_end])[0]
    assert abs(mass - (0.5 + 0.5e-3)) < 1e-10


def test_ritter_exact_conserves_mass_and_front_stays_inside():
    scene = SCENES["ritter"]
    c = math.sqrt(G)
    t = scene.t_end
    front = 0.5 + 2 * c * t
    assert 0.0 < 0.5 - c * t and front < 1.0
    for time in (0.25 * t, t):
        mass = quad(lambda x: scene.exact(x, time)[0], 0, 1, points=[0.5 - c * time, 0.5 + 2 * c * time],
                    limit=200)[0]
        assert abs(mass - 0.5) < 1e-10
    h, q = scene.exact(np.array([front - 1e-9, front + 1e-9]), t)
    assert h[0] < 1e-15 and h[1] == 0.0 and q[1] == 0.0           # h vanishes at the front
    h0, q0, _ = scene.initial_state(cells(scene))
    h, q = scene.exact(cells(scene), 0.0)
    assert np.array_equal(h, h0) and np.array_equal(q, q0)


def thacker_mass(scene, t):
    a, x_c, amp = hard_scenes.THACKER["a"], hard_scenes.THACKER["x_c"], hard_scenes.THACKER["amplitude"]
    omega = exact.thacker_frequency(a, hard_scenes.THACKER["h0"], G)
    centre = x_c - amp * math.cos(omega * t)
    return quad(lambda x: scene.exact(x, t)[0], *scene.domain, points=[centre - a, centre + a], limit=200)[0]


def test_thacker_exact_solution():
    scene = SCENES["thacker"]
    a, h0 = hard_scenes.THACKER["a"], hard_scenes.THACKER["h0"]
    period = 2 * math.pi * a / math.sqrt(2 * G * h0)
    assert scene.t_end == pytest.approx(period) and period == pytest.approx(2.00606, abs=1e-5)
    # The lake at t = 0 is exactly the initial state (at rest, displaced by 0.5).
    x = cells(scene, 400)
    h0_, q0, z = scene.initial_state(x)
    h, q = scene.exact(x, 0.0)
    assert np.array_equal(h, h0_) and np.array_equal(q, q0) and np.all(q == 0.0)
    # Mass 4 a h0 / 3 at every time; periodic in time; wet and dry parts at every time.
    for t in np.linspace(0.0, period, 9):
        assert abs(thacker_mass(scene, t) - 4 * a * h0 / 3) < 1e-10
        h, q = scene.exact(x, t)
        assert np.all(h >= 0.0) and (h == 0.0).any() and (h > 0.0).any()
        assert np.all(q[h == 0.0] == 0.0)
    for a_, b_ in zip(scene.exact(x, period), scene.exact(x, 0.0)):
        np.testing.assert_allclose(a_, b_, atol=1e-12)
    # The water never reaches the walls: it wets [0.5, 3.5] at most.
    for t in np.linspace(0.0, period, 41):
        wet = x[scene.exact(x, t)[0] > 0.0]
        assert wet.min() >= 0.5 and wet.max() <= 3.5
    # The free surface h + Z is a plane where it is wet; u is the same at every wet point.
    t = 0.3 * period
    h, q = scene.exact(x, t)
    wet = h > 1e-3
    eta = h[wet] + scene.topography(x[wet])
    slope, intercept = np.polyfit(x[wet], eta, 1)
    np.testing.assert_allclose(eta, slope * x[wet] + intercept, atol=1e-12)
    u = q[wet] / h[wet]
    np.testing.assert_allclose(u, u[0], rtol=1e-12)


def test_thacker_exact_solves_the_equations():
    """Mass and momentum residuals of the exact solution by centred differences in the wet
    interior (second order: small and shrinking with the step)."""
    scene = SCENES["thacker"]
    z = scene.topography
    t, residuals = 0.7, []
    for d in (1e-3, 5e-4):
        x = np.linspace(1.4, 2.0, 61)   # wet at t = 0.7 (centre near 2.2, half-width 1)
        h, q = scene.exact(x, t)
        assert np.all(h > 0.05)
        dh_dt = (scene.exact(x, t + d)[0] - scene.exact(x, t - d)[0]) / (2 * d)
        dq_dt = (scene.exact(x, t + d)[1] - scene.exact(x, t - d)[1]) / (2 * d)
        hp, qp = scene.exact(x + d, t)
        hm, qm = scene.exact(x - d, t)
        flux = lambda hh, qq: qq * qq / hh + 0.5 * G * hh * hh
        mass = dh_dt + (qp - qm) / (2 * d)
        momentum = dq_dt + (flux(hp, qp) - flux(hm, qm)) / (2 * d) + G * h * (z(x + d) - z(x - d)) / (2 * d)
        residuals.append(max(np.abs(mass).max(), np.abs(momentum).max()))
    assert residuals[0] < 1e-4 and residuals[1] < residuals[0] / 3


def test_leveque_perturbation():
    for name, eps in (("leveque-small", 1e-3), ("leveque-large", 0.2)):
        scene = SCENES[name]
        x = cells(scene, 400)
        h, q, z = scene.initial_state(x)
        eta = h + z
        inside = (x > 1.1) & (x < 1.2)
        np.testing.assert_allclose(eta[inside], 1.0 + eps, rtol=0, atol=1e-15)
        np.testing.assert_allclose(eta[~inside], 1.0, rtol=0, atol=1e-15)
        assert scene.topography(np.array([1.5]))[0] == 0.5 and np.all(z[np.abs(x - 1.5) >= 0.1] == 0.0)
        assert scene.exact is None and scene.t_end == 0.2
        assert scene.left.kind == scene.right.kind == "transmissive"


# -- positivity ----------------------------------------------------------------------------

# Measured: every positive flux keeps h >= 0 on every hard scene with both schemes at N = 100
# (and 400, 1600) and CFL 0.45, with no time-step halving and no clamped depth; none fails.
# Roe (not declared positive) happens to pass too: with Z > 0 where it is dry, the fluxes
# only ever see W = (H, Hu) with H >= delta > 0.
# Each (flux, scheme, scene) compiles its own loop: by default every scheme on every hard
# scene with HLL and every positive flux on Ritter's dry bed; the whole product with -m slow.
POSITIVITY_CASES = [pytest.param(flux, scheme, scene,
                                 marks=[] if flux == "hll" or scene == "ritter" else [pytest.mark.slow])
                    for flux in POSITIVE_FLUXES
                    for scheme in ("sph-wb", "hydrostatic-upwind", "hydrostatic-reconstruction")
                    for scene in HARD]


@pytest.mark.parametrize("flux, scheme, scene", POSITIVITY_CASES)
def test_positive_fluxes_keep_depths_nonnegative(scene, scheme, flux):
    particles = dict(kernel="cubic-spline", h_ratio=1.0) if scheme == "sph-wb" else {}
    r = run(RunConfig(scene=scene, scheme=scheme, n=100, flux=flux, cfl=0.45, **particles), REG)
    assert r.status == "ok", (r.reason, r.fail_time, r.fail_x)
    assert r.t_reached == pytest.approx(SCENES[scene].t_end)
    assert r.fields.h.min() >= 0.0
    assert r.diagnostics["dt_reductions"] == 0
    if SCENES[scene].dry:          # the wet/dry front is resolved, not avoided
        assert (r.fields.h == 0.0).any() or r.fields.h.min() < 1e-6
    assert abs(r.metrics["mass_balance"]) < 1e-12


def test_positivity_on_the_dry_bed_moves_the_front():
    """The Ritter front advances at first order: wet (h > 1e-3) past x = 0.75 at N = 200,
    and the L1 depth error is small (< 1e-2)."""
    for scheme in ("sph-wb", "hydrostatic-upwind"):
        r = run(RunConfig(scene="ritter", scheme=scheme, n=200), REG)
        assert r.ok and r.fields.h[r.fields.x > 0.75].max() > 1e-3
        assert r.metrics["l1_h"] < 1e-2
