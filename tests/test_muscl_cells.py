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


# Three compiled combinations in the default suite (mc with ssp-rk2: the hydrostatic
# reconstruction with and without dry states, hydrostatic upwind with them); the other
# limiters and hydrostatic upwind without dry states are in the slow tests.
@pytest.mark.parametrize("scheme, scene", [(HR, "lake-immersed"), pytest.param(HR, "lake-wavy", marks=pytest.mark.slow),
                                           pytest.param(HR, "lake-emerged", marks=pytest.mark.slow),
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


@pytest.mark.slow  # default-suite budget: the 2-core CI machine, cold cache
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


@pytest.mark.slow  # default-suite budget: the 2-core CI machine, cold cache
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


def smooth_bump(x):
    """A bump with no kink (the Goutal-Maurel bump's Z' jumps at x = 8 and 12)."""
    return 0.2 * np.exp(-0.5 * (np.asarray(x, dtype=float) - 10.0) ** 2)


def subcritical_over_smooth_bump(x, t=0.0, q=4.42, h_out=2.0):
    head = q * q / (2 * G * h_out * h_out) + h_out
    h = exact.bernoulli_depth(smooth_bump(x), q, head, G, "subcritical")
    return h, np.full_like(h, q)


def one_step_residual(registry, scheme, reconstruction, n):
    """L1 norm of (U^1 - U^0) / dt after one step from the exact steady flow over the smooth
    bump: the scheme's truncation error on a flow over topography."""
    from dataclasses import replace

    from swebench.core.config import RunConfig

    # dry = True: the loop compiled for the dry lakes (a wet flow never takes its dry branch).
    scene = replace(registry.get("scene", "goutal-sf").obj, topography=smooth_bump, dry=True,
                    initial=subcritical_over_smooth_bump, exact=subcritical_over_smooth_bump)
    config = RunConfig(scene="goutal-sf", scheme=scheme, n=n, reconstruction=reconstruction,
                       integrator="ssp-rk2", steps=1).resolve(registry)
    result = registry.get("scheme", scheme).obj.simulate(config, scene, registry)
    h0, q0 = subcritical_over_smooth_bump(result.fields.x)
    change = np.abs(result.fields.h - h0) + np.abs(result.fields.q - q0)
    return float(np.sum(result.fields.volume * change)) / result.diagnostics["dt_max"]


@pytest.mark.slow  # default-suite budget: the 2-core CI machine, cold cache
@pytest.mark.parametrize("scheme", [HR, HU])
def test_muscl_source_is_second_order_consistent_over_topography(registry, scheme):
    # The residual of the exact steady flow falls by 4 when N doubles (by 2 at first order);
    # without the centred source term of Audusse et al. (or with the first-order source of
    # Berthon & Foucher on reconstructed faces) it would not fall at all.
    residuals = [one_step_residual(registry, scheme, "mc", n) for n in (100, 200, 400)]
    orders = np.log2(np.array(residuals[:-1]) / np.array(residuals[1:]))
    assert orders.min() >= 1.8, (residuals, orders)


CENTRED_SLOPE = '''
import swebench


def centred(a, b):
    """The unlimited centred slope (a + b) / 2 (Fromm): not TVD, for this experiment only."""
    return 0.5 * (a + b)


@swebench.hookimpl
def swebench_register(registry):
    registry.add_reconstruction("centred-unlimited", centred, order=2, tvd=False,
                                reference="Fromm (1968) J. Comput. Phys. 3(2) 176-189")
'''


@pytest.mark.slow
@pytest.mark.parametrize("scheme", [HR, HU])
def test_goutal_sf_misses_order_2_by_limiter_clipping(tmp_path, scheme):
    # With mc the runs never settle on the bump (the slopes are clipped at the crest, an
    # extremum of h, u and the level, and at the bump's kinks x = 8, 12): max |dU|/dt stays
    # ~1e-2 at t = 600 s. The unlimited centred slope settles and is second order.
    from swebench.core.registry import load_registry

    plugin = tmp_path / "centred_slope.py"
    plugin.write_text(CENTRED_SLOPE)
    registry = load_registry([str(plugin)])
    limited = muscl(registry, "goutal-sf", scheme, 400, "mc")
    assert limited.metrics["residual"] > 1e-4
    centred = [muscl(registry, "goutal-sf", scheme, n, "centred-unlimited") for n in (200, 400, 800)]
    assert max(r.metrics["residual"] for r in centred) < 1e-10
    errors = [r.metrics["l1_h"] for r in centred]
    assert min(np.log2(errors[0] / errors[1]), np.log2(errors[1] / errors[2])) >= 1.9


def test_the_second_order_study_resolves_and_its_table_tells_the_reconstructions_apart(registry):
    import pandas as pd
    from pathlib import Path

    from swebench.analysis import convergence as cv
    from swebench.runner.study import load_study

    study = load_study(Path(__file__).resolve().parents[1] / "studies" / "second_order.toml")
    for config in study.runs:
        config.resolve(registry)
    assert {c.reconstruction for c in study.runs} == {"none", "minmod", "vanleer", "mc"}
    assert {c.integrator for c in study.runs} == {"ssp-rk2"} and {c.scene for c in study.runs} == {"simple-wave", "goutal-sf"}
    rows = [{"scene": "simple-wave", "scheme": HR, "n": n, "flux": "hll", "status": "ok", "label": None,
             "reconstruction": rec, "integrator": "ssp-rk2", **{f"{norm}_{v}": 1.0 / n for norm in cv.NORMS for v in "hq"}}
            for rec in ("none", "mc") for n in (200, 400)]
    combinations = set(cv.convergence_table(pd.DataFrame(rows))["combination"])
    assert len(combinations) == 2 and any("mc" in c for c in combinations), combinations
