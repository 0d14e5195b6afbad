"""Second order on particles: Vila's MUSCL-SPH pair states in the hybrid scheme ``sph-wb``
(run key ``reconstruction``; docs/numerics.md, "Second order on particles (MUSCL-SPH)").

The default tests share one compiled combination (cubic spline at h = dx, HLL, mc, ssp-rk2,
no dry states) and one with dry states (the emerged lake); every limiter, jittered particles,
the hard scenes and the convergence up to N = 800 are ``slow``."""

import textwrap

import numpy as np
import pytest

import swebench
from swebench.core.config import RunConfig
from swebench.core.errors import ConfigError
from swebench.core.registry import load_registry
from swebench.kit.checks.runs import lake_at_rest, mass_conservation
from swebench.runner.run import run

REG = load_registry()
SECOND_ORDER = ("minmod", "vanleer", "mc", "superbee")
LAKES = ("lake-immersed", "lake-emerged", "lake-wavy")
MUSCL = dict(scheme="sph-wb", reconstruction="mc", integrator="ssp-rk2")


def _simple_wave(n, **choices):
    return swebench.simulate(scene="simple-wave", n=n, registry=REG, **{**MUSCL, **choices})


# -- the run key ------------------------------------------------------------------------------

def test_sph_wb_takes_the_reconstruction_key_and_defaults_to_none():
    assert RunConfig(scene="goutal-sf", scheme="sph-wb", n=10).resolve(REG).reconstruction == "none"
    resolved = RunConfig(scene="goutal-sf", n=10, **MUSCL).resolve(REG)
    assert resolved.reconstruction == "mc" and resolved.integrator == "ssp-rk2"


def test_second_order_with_one_euler_stage_is_refused_naming_the_fix():
    # Measured before refusing it: simple-wave, mc, N = 400, L-inf error of h 6.7 with euler
    # against 8.9e-6 with ssp-rk2 (and 0.57 / 3.7e-5 at N = 200): MUSCL + Euler is unstable.
    with pytest.raises(ConfigError, match=r"reconstruction = 'mc' is second order in space, but integrator = "
                                          r"'euler' is of order 1; set integrator = \"ssp-rk2\""):
        swebench.simulate(scene="simple-wave", scheme="sph-wb", n=50, reconstruction="mc", registry=REG)
    # First order with Euler stays the default.
    assert RunConfig(scene="simple-wave", scheme="sph-wb", n=50, reconstruction="none").resolve(REG).integrator == "euler"


# -- accuracy -----------------------------------------------------------------------------------

def test_mc_is_second_order_on_the_simple_wave_where_first_order_is_not():
    # Measured: L1(h) 1.98e-4 -> 5.09e-5 (EOC 1.96) from N = 100 to 200 with mc; 6.8e-3 ->
    # 3.6e-3 (0.94) with reconstruction = none.
    coarse, fine = (_simple_wave(n).errors["l1_h"] for n in (100, 200))
    assert np.log2(coarse / fine) > 1.9, (coarse, fine)
    first_order = _simple_wave(200, reconstruction="none", integrator="ssp-rk2").errors["l1_h"]
    assert fine < first_order / 50


@pytest.mark.slow  # default-suite budget: the 2-core CI machine, cold cache
def test_nearest_neighbours_on_a_flat_bottom_are_the_finite_volume_muscl():
    # Cubic spline at h = dx: the pair states are the cells' face states (same variables X, u,
    # H, same slope(backward, forward), same ghost rules), so with both sources zero on a flat
    # bottom the particles compute the cells' MUSCL scheme (measured 4e-13 in h, 1.6e-12 in q).
    # Over a bottom the sources differ, as at first order (goutal-sf, t = 50 s: 1.2e-3 in h).
    particles = _simple_wave(100)
    cells = swebench.simulate(scene="simple-wave", n=100, registry=REG, **{**MUSCL, "scheme": "hydrostatic-upwind"})
    assert particles.cost["steps"] == cells.cost["steps"]
    assert np.abs(particles.h - cells.h).max() < 1e-11 and np.abs(particles.q - cells.q).max() < 1e-11


def _wave_scenes_file(tmp_path, shift):
    """Test scenes: the simple wave moved by ``shift`` on its periodic domain, and a wave
    over a bottom on [0, 1/2] between walls, whose even-h / odd-q extension is a periodic
    wave on [0, 1] (h, Z even about both walls, so H and X too; q odd)."""
    path = tmp_path / f"wave_scenes_{round(shift * 1e6)}.py"  # one module per shift
    path.write_text(textwrap.dedent(f"""
        import numpy as np
        import swebench
        from swebench.core import exact

        WAVE = dict(h0=1.0, amplitude=0.1, length=1.0, g=9.81)

        def flat(x):
            return np.zeros_like(np.asarray(x, dtype=float))

        def shifted(x):
            return exact.simple_wave((np.asarray(x, dtype=float) + {shift!r}) % 1.0, 0.0, **WAVE)

        def even_bottom(x):
            return 0.2 + 0.1 * np.cos(2 * np.pi * np.asarray(x, dtype=float))

        def bump(x):
            x = np.asarray(x, dtype=float)
            return 1.0 + 0.1 * np.cos(2 * np.pi * x) + 0.05 * np.cos(4 * np.pi * x)

        def mirrored(x):
            x = np.asarray(x, dtype=float)
            return bump(x), 0.2 * np.sin(2 * np.pi * x)

        def mirrored_state(x):
            return mirrored(x)

        @swebench.hookimpl
        def swebench_register(registry):
            periodic = swebench.Boundary("periodic")
            wall = swebench.Boundary("wall")
            registry.add_scene(swebench.Scene(name="shifted-wave", description="simple wave, shifted",
                domain=(0.0, 1.0), topography=flat, initial=shifted, left=periodic, right=periodic,
                t_end=0.05, g=9.81), reference="test")
            registry.add_scene(swebench.Scene(name="mirror-periodic", description="even h, odd q, periodic",
                domain=(0.0, 1.0), topography=even_bottom, initial=mirrored_state, left=periodic, right=periodic,
                t_end=0.05, g=9.81), reference="test")
            registry.add_scene(swebench.Scene(name="mirror-walls", description="the same between walls",
                domain=(0.0, 0.5), topography=even_bottom, initial=mirrored_state, left=wall, right=wall,
                t_end=0.05, g=9.81), reference="test")
    """))
    return load_registry([str(path)])


@pytest.mark.slow  # default-suite budget: the 2-core CI machine, cold cache
def test_periodic_ghosts_copy_gradients_so_the_seam_is_not_special(tmp_path):
    # Moving the wave by k spacings moves the result by k particles, to round-off: the ghosts
    # across the periodic seam reconstruct like interior particles (with zero slopes on the
    # ghost side instead, the fields differ by 2e-5 here).
    n, k = 60, 17
    registry = _wave_scenes_file(tmp_path, shift=k / n)
    base = swebench.simulate(scene="shifted-wave", n=n, registry=registry, **MUSCL, steps=40).fields
    registry = _wave_scenes_file(tmp_path, shift=0.0)
    moved = swebench.simulate(scene="shifted-wave", n=n, registry=registry, **MUSCL, steps=40).fields
    assert np.abs(np.roll(moved.h, -k) - base.h).max() < 1e-11
    assert np.abs(np.roll(moved.q, -k) - base.q).max() < 1e-11


@pytest.mark.parametrize("h_ratio", [1.0, pytest.param(2.0, marks=pytest.mark.slow)])
def test_wall_ghosts_mirror_gradients_like_the_periodic_extension(tmp_path, h_ratio):
    # Between walls (h, Z even, q odd across each wall) the scheme must compute the periodic
    # problem of twice the length with the mirrored state, restricted to one half: the wall
    # ghosts' gradients follow their mirrors with the sign rules (H, X: -1; u: +1). With
    # nearest neighbours the wall pair's differences of H and X vanish (mirrored values) and
    # only u's rule is tested; at h = 2 dx (three pairs across each wall) every rule is: each
    # other choice of signs, or zero slopes, fails it (measured).
    registry = _wave_scenes_file(tmp_path, shift=0.0)
    wide = dict(MUSCL, h_ratio=h_ratio, steps=60)
    walls = swebench.simulate(scene="mirror-walls", n=40, registry=registry, **wide).fields
    whole = swebench.simulate(scene="mirror-periodic", n=80, registry=registry, **wide).fields
    assert np.abs(whole.q[40:] + whole.q[:40][::-1]).max() < 1e-13  # the periodic run stays mirrored
    assert np.abs(walls.h - whole.h[:40]).max() < 1e-13
    assert np.abs(walls.q - whole.q[:40]).max() < 1e-13
    assert np.abs(walls.q).max() > 0.05  # it moved


# -- exact properties ---------------------------------------------------------------------------

@pytest.mark.parametrize("lake", [pytest.param(lake, marks=[] if lake == "lake-emerged" else pytest.mark.slow)
                                  for lake in LAKES])
def test_the_lake_stays_at_rest_with_mc(lake):
    measure = lake_at_rest(REG, scene=lake, **MUSCL)  # n = 80, 200 steps, tol 1e-12
    assert measure.ok and measure.value < 1e-14, measure


@pytest.mark.slow  # default-suite budget: the 2-core CI machine, cold cache
def test_mass_is_conserved_to_round_off_in_a_closed_box_with_mc():
    measure = mass_conservation(REG, scene="closed-bump", **MUSCL)
    assert measure.ok and measure.value < 1e-14, measure


@pytest.mark.slow
@pytest.mark.parametrize("lake", LAKES)
@pytest.mark.parametrize("limiter", SECOND_ORDER)
def test_the_lake_stays_at_rest_with_every_limiter(lake, limiter):
    # Measured: 1e-17 ... 1.6e-15 after 200 steps.
    measure = lake_at_rest(REG, scene=lake, **{**MUSCL, "reconstruction": limiter})
    assert measure.ok and measure.value < 1e-14, measure


@pytest.mark.slow
@pytest.mark.parametrize("lake", ("lake-immersed", "lake-wavy"))
@pytest.mark.parametrize("limiter", SECOND_ORDER)
def test_the_lake_stays_at_rest_on_jittered_particles_with_the_consistent_operator(lake, limiter):
    # Measured (+-30 %, h = 1.5 dx): 1e-15 on the wavy lake; 2.9e-13 on the immersed one, as
    # with the first-order scheme (3.0e-13): the operator's closure to round-off, where X is
    # locally constant.
    measure = lake_at_rest(REG, scene=lake, **{**MUSCL, "reconstruction": limiter}, layout="jittered", jitter=0.3,
                           operator="consistent", h_ratio=1.5)
    assert measure.ok, measure


@pytest.mark.slow
@pytest.mark.parametrize("limiter", SECOND_ORDER)
def test_mass_is_conserved_with_every_limiter(limiter):
    measure = mass_conservation(REG, scene="closed-bump", **{**MUSCL, "reconstruction": limiter})
    assert measure.ok and measure.value < 1e-14, measure


@pytest.mark.slow
@pytest.mark.parametrize("scene", ("ritter", "dam-break-strong", "thacker", "leveque-small", "leveque-large"))
@pytest.mark.parametrize("limiter", ("minmod", "mc", "superbee"))
def test_depths_stay_nonnegative_on_the_hard_scenes(scene, limiter):
    r = run(RunConfig(scene=scene, n=100, cfl=0.45, **{**MUSCL, "reconstruction": limiter}), REG)
    assert r.status == "ok", (r.reason, r.fail_time, r.fail_x)
    assert r.fields.h.min() >= 0.0 and r.diagnostics["dt_reductions"] == 0
    assert abs(r.metrics["mass_balance"]) < 1e-12


@pytest.mark.slow
@pytest.mark.parametrize("limiter", ("minmod", "vanleer", "mc"))
def test_second_order_on_the_simple_wave_up_to_800_particles(limiter):
    errors = [_simple_wave(n, reconstruction=limiter).errors["l1_h"] for n in (200, 400, 800)]
    assert all(np.log2(a / b) > 1.8 for a, b in zip(errors, errors[1:])), errors


def test_the_convergence_table_tells_limiters_apart():
    # Runs that differ only in their reconstruction are separate lines of `swebench converge`
    # (they were merged into the first one's before).
    import pandas as pd

    from swebench.analysis.convergence import convergence_table

    runs = [dict(scene="simple-wave", scheme="sph-wb", flux="hll", kernel="cubic-spline", h_ratio=1.0, n=n,
                 reconstruction=limiter, integrator="ssp-rk2", status="ok", l1_h=error, l2dx_h=error, linf_h=error,
                 l1_q=error, l2dx_q=error, linf_q=error)
            for limiter, scale in (("mc", 1.0), ("minmod", 3.0)) for n, error in ((100, 4e-4 * scale), (200, 1e-4 * scale))]
    tidy = convergence_table(pd.DataFrame(runs))
    l1 = tidy[(tidy.variable == "h") & (tidy.norm == "l1")]
    assert sorted(l1.combination.unique()) == ["sph-wb hll cubic-spline h/dx=1 reconstruction=mc",
                                               "sph-wb hll cubic-spline h/dx=1 reconstruction=minmod"]
    assert np.allclose(l1.dropna(subset=["eoc"]).eoc, 2.0)
