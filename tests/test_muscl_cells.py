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


def test_simple_wave_break_time_and_no_exact_solution_after_it():
    t_break = exact.simple_wave_break_time(**WAVE)
    # Small amplitude: d lambda / d xi = 3 pi a sqrt(g / h0) cos(...) to first order in a.
    assert t_break == pytest.approx(1.0 / (3 * np.pi * 0.1 * np.sqrt(G)), rel=0.02)
    # Just before t_break the depth has a near-vertical front; from t_break on, no exact solution.
    h, _ = exact.simple_wave(np.linspace(0, 1, 20001), 0.999 * t_break, **WAVE)
    assert np.max(np.abs(np.diff(h))) * 20000 > 20.0
    h, q = exact.simple_wave(np.zeros(3), t_break, **WAVE)
    assert np.isnan(h).all() and np.isnan(q).all()


def test_simple_wave_scene_passes_the_scene_battery(registry):
    scene = registry.get("scene", "simple-wave").obj
    assert scene.t_end == pytest.approx(0.5 * exact.simple_wave_break_time(**WAVE), rel=1e-15)
    report = check(registry, "scene", "simple-wave")
    assert not report.failed, report.format()
    for name in ("exact-matches-initial", "boundary-data"):
        assert report[name].outcome == PASSED and report[name].measured <= 1e-13, report.format()


# -- MUSCL in the two finite-volume schemes -------------------------------------------------

HR = "hydrostatic-reconstruction"
HU = "hydrostatic-upwind"
LIMITERS = ("minmod", "vanleer", "mc", "superbee")


def muscl(registry, scene, scheme, n, reconstruction="mc", **keys):
    from swebench.core.config import RunConfig
    from swebench.runner.run import run

    keys.setdefault("integrator", "ssp-rk2")
    return run(RunConfig(scene=scene, scheme=scheme, n=n, reconstruction=reconstruction, **keys), registry)


def rest_error(registry, scene, result):
    """max |h - h_rest| and max |q| after the run, relative to the lake's largest depth."""
    h_rest, _ = registry.get("scene", scene).obj.exact(result.fields.x, 0.0)
    return max(np.max(np.abs(result.fields.h - h_rest)), np.max(np.abs(result.fields.q))) / np.max(h_rest)


def total_mass(result):
    return float(np.sum(result.fields.volume * result.fields.h))


# Three compiled combinations in the default suite (the hydrostatic reconstruction with and
# without dry states, hydrostatic upwind with them); every limiter and the fourth is slow.
@pytest.mark.parametrize("scheme, scene", [(HR, "lake-immersed"), (HR, "lake-wavy"), (HR, "lake-emerged"),
                                           (HU, "lake-emerged")])
def test_muscl_keeps_the_lake_at_rest(registry, scheme, scene):
    result = muscl(registry, scene, scheme, 50, steps=200)
    assert result.status == "ok" and rest_error(registry, scene, result) <= 1e-12


@pytest.mark.slow
@pytest.mark.parametrize("reconstruction", LIMITERS)
@pytest.mark.parametrize("scene", ["lake-immersed", "lake-wavy", "lake-emerged"])
@pytest.mark.parametrize("scheme", [HR, HU])
def test_muscl_keeps_the_lake_at_rest_with_every_limiter(registry, scheme, scene, reconstruction):
    result = muscl(registry, scene, scheme, 100, reconstruction, steps=1000)
    assert result.status == "ok" and rest_error(registry, scene, result) <= 1e-12


def test_muscl_conserves_mass_between_walls_and_on_a_periodic_domain(registry):
    # Walls: the ghost's velocity slope is its mirror's, so the wall's mass flux vanishes;
    # periodic: the ghosts' slopes are their mirrors', so the two ends see the same face.
    for scene in ("closed-bump", "simple-wave"):
        start = muscl(registry, scene, HR, 50, steps=1)
        end = muscl(registry, scene, HR, 50, steps=300)
        assert abs(total_mass(end) - total_mass(start)) <= 1e-14 * total_mass(start), scene


@pytest.mark.slow
@pytest.mark.parametrize("scheme", [HR, HU])
def test_muscl_conserves_mass_with_every_limiter(registry, scheme):
    for reconstruction in LIMITERS:
        for scene in ("closed-bump", "simple-wave"):
            start = muscl(registry, scene, scheme, 100, reconstruction, steps=1)
            end = muscl(registry, scene, scheme, 100, reconstruction, steps=2000)
            assert abs(total_mass(end) - total_mass(start)) <= 1e-14 * total_mass(start), (scene, reconstruction)


@pytest.mark.parametrize("scheme", [HR, HU])
def test_muscl_keeps_depths_non_negative_on_a_dry_bed(registry, scheme):
    result = muscl(registry, "ritter", scheme, 50)
    assert result.status == "ok" and result.fields.h.min() >= 0.0
    assert result.diagnostics["clamped_depths"] == 0


@pytest.mark.slow
@pytest.mark.parametrize("reconstruction", LIMITERS)
@pytest.mark.parametrize("scene", ["ritter", "dam-break-strong", "thacker"])
@pytest.mark.parametrize("scheme", [HR, HU])
def test_muscl_keeps_depths_non_negative_on_the_hard_scenes(registry, scheme, scene, reconstruction):
    result = muscl(registry, scene, scheme, 200, reconstruction, cfl=0.45)
    assert result.status == "ok", result.reason
    assert result.fields.h.min() >= 0.0 and result.diagnostics["clamped_depths"] == 0


def eocs(registry, scene, scheme, reconstruction, ns):
    errors = [muscl(registry, scene, scheme, n, reconstruction).metrics["l1_h"] for n in ns]
    return [np.log2(a / b) for a, b in zip(errors[:-1], errors[1:])]


def test_muscl_is_second_order_on_the_simple_wave(registry):
    # Measured 1.96 from N = 100 to 200 (first order: 0.94).
    assert eocs(registry, "simple-wave", HR, "mc", [100, 200])[0] >= 1.8


@pytest.mark.slow
@pytest.mark.parametrize("reconstruction", ["mc", "vanleer", "minmod"])
@pytest.mark.parametrize("scheme", [HR, HU])
def test_muscl_eoc_on_the_simple_wave_from_200_to_1600(registry, scheme, reconstruction):
    # Measured (both schemes coincide on a flat bottom at Z = 0): mc 1.96-1.97, vanleer
    # 2.01-2.02, minmod 1.87-1.92.
    assert min(eocs(registry, "simple-wave", scheme, reconstruction, [200, 400, 800, 1600])) >= 1.8


def test_a_reconstruction_with_the_one_stage_euler_step_is_refused(registry):
    from swebench.core.errors import ConfigError

    for scheme in (HR, HU):
        with pytest.raises(ConfigError, match='integrator = "ssp-rk2"'):
            muscl(registry, "simple-wave", scheme, 50, integrator="euler")


@pytest.mark.slow
def test_muscl_with_the_euler_step_is_unstable(registry, monkeypatch):
    # Why it is refused: with one Euler stage the smooth wave grows oscillations as N grows
    # (total variation of h 1.02, 6.7, 30, 96 at N = 200 ... 1600 against 0.40 exact).
    from swebench.engine import simulate

    monkeypatch.setattr(simulate, "_refuse_one_stage_muscl", lambda *args: None)
    exact_h, _ = exact.simple_wave(np.linspace(0, 1, 1601)[:-1], 0.5 * exact.simple_wave_break_time(**WAVE), **WAVE)
    exact_tv = np.sum(np.abs(np.diff(exact_h)))
    tv = {}
    for n in (200, 800):
        euler = muscl(registry, "simple-wave", HR, n, integrator="euler")
        tv[n] = np.sum(np.abs(np.diff(euler.fields.h)))
    assert tv[800] > 10 * exact_tv and tv[800] > 5 * tv[200]
    rk2 = muscl(registry, "simple-wave", HR, 800)
    assert np.sum(np.abs(np.diff(rk2.fields.h))) <= 1.01 * exact_tv
