"""The hybrid scheme sph-wb on 2D particles (docs/numerics.md, "The hybrid scheme in two
dimensions"): the lake at rest, conservation, rotational symmetry, the extruded bumps against
the 1D rows, LeVeque's pulse with and without the well-balanced source.

The default tests share one compiled 2D particle loop (HLL, upwind, well-balancing X-bar,
conservative source, Euler, no dry areas: about 5 s of CPU to compile cold); every other
combination (dry areas, the other fluxes and kernels, the pointwise source, the 1D loops of
the extruded bumps) is in a ``slow`` test."""

from __future__ import annotations

import itertools
import re
import math

import numpy as np
import pytest

from swebench.core.config import RunConfig
from swebench.core.errors import ConfigError
from swebench.core.registry import load_registry
from swebench.engine import particles2d
from swebench.engine.particles import ParticleSet
from swebench.engine.particles2d_run import simulate_particles_2d
from swebench.runner.run import run

REG = load_registry()
ROUND_OFF = 1e-12
KERNELS_2D = sorted(e.name for e in REG.entries("kernel") if 2 in e.obj.normalisation)
FLUXES = sorted(REG.names("flux"))


def run2d(scene, **config):
    return run(RunConfig(scene=scene, scheme="sph-wb", **config), REG)


def at_rest(result, level=0.5):
    """max |hu|, |hv| and |h - max(level - Z, 0)| (|h + Z - level| where wet) of a run's final fields."""
    f = result.fields
    return max(np.abs(f.q).max(), np.abs(f.hv).max()), np.abs(f.h - np.maximum(level - f.z, 0.0)).max()


def momentum(fields):
    return np.array([np.sum(fields.volume * fields.q), np.sum(fields.volume * fields.hv)])


# -- default tests: one compiled loop ------------------------------------------------------------

def test_the_immersed_2d_lake_stays_at_rest_on_a_square_lattice_and_mass_is_exact():
    result = run2d("lake-immersed-2d", n=12, steps=200)
    speed, level = at_rest(result)
    assert result.status == "ok" and result.fields.positions.shape == (144, 2)
    assert speed <= ROUND_OFF and level <= ROUND_OFF
    assert abs(result.metrics["mass_balance"]) <= 1e-14 and result.dimension == 2


def test_on_a_hexagonal_lattice_the_lake_stays_at_rest_and_x_bar_stays_near_its_neighbours():
    """The X-bar components along D's +-45 degree directions: at most 1.2 outside the range of
    the neighbours' X (measured 1.19; 591 with the axes' components, whose D_k can vanish). At
    h = dx: the loop of tests/test_hexagonal_walls.py (12 neighbours per particle)."""
    result = run2d("lake-immersed-2d", n=12, steps=300, layout="hexagonal", operator="consistent", h_ratio=1.0)
    speed, level = at_rest(result)
    assert result.status == "ok" and speed <= ROUND_OFF and level <= ROUND_OFF
    assert result.diagnostics["xbar_max_excursion"] <= 2.0


def test_the_oblique_dam_break_is_symmetric_in_x_and_y_and_conserves_mass_and_momentum():
    """The periodic square over a flat bottom: mass and momentum to round-off; the lattice and
    the initial state are symmetric under x <-> y, so are the fields (hu <-> hv)."""
    n = 16
    result = run2d("oblique-riemann-2d", n=n)
    f = result.fields
    assert result.status == "ok" and result.t_reached == pytest.approx(0.02)
    i, j = np.divmod(np.arange(n * n), n)  # particle i n + j sits at (x_i, y_j): x-major
    swap = j * n + i
    assert np.allclose(f.positions[swap], f.positions[:, ::-1], rtol=0, atol=0)
    scale = np.abs(f.q).max()
    assert np.abs(f.h - f.h[swap]).max() <= 1e-13 * f.h.max()
    assert np.abs(f.q - f.hv[swap]).max() <= 1e-13 * scale
    assert abs(result.metrics["mass_balance"]) <= 1e-14
    _, hu0, hv0, _ = REG.get("scene", "oblique-riemann-2d").obj.initial_state(*f.coordinates)
    initial = np.array([np.sum(f.volume * hu0), np.sum(f.volume * hv0)])
    total = np.sum(f.volume * np.hypot(f.q, f.hv))
    assert np.abs(momentum(f) - initial).max() <= 1e-14 * total
    assert scale > 0.5  # the dam breaks moved water: not a trivially conserved state


def test_a_second_order_reconstruction_on_2d_particles_is_refused_in_one_message():
    with pytest.raises(ConfigError, match=r"reconstruction = 'minmod': second order \(MUSCL-SPH\) is implemented "
                                          r"on 1D particles only; scene 'lake-immersed-2d' is 2D"):
        run2d("lake-immersed-2d", n=8, reconstruction="minmod", integrator="ssp-rk2")


def test_an_unknown_2d_layout_and_a_1d_kernel_are_refused_in_one_message():
    with pytest.raises(ConfigError, match="kernel 'wendland-c2-1d' declares no 2D normalisation"):
        run2d("lake-immersed-2d", n=8, kernel="wendland-c2-1d")
    with pytest.raises(ConfigError, match=r"layout 'triangular' on 2D particles \(scene 'lake-immersed-2d'\) is "
                                          "unknown; allowed: uniform, jittered, hexagonal"):
        run2d("lake-immersed-2d", n=8, layout="triangular")


# -- slow: every kernel, flux and layout, dry areas, irregular sets -----------------------------------

@pytest.mark.slow
@pytest.mark.parametrize("flux", FLUXES)
def test_both_2d_lakes_stay_at_rest_for_1000_steps_with_every_kernel(flux):
    """Square lattice, 16 x 16: at h = dx (diagonal neighbours) and with the axis neighbours
    only (support 1.4 dx)."""
    for kernel in KERNELS_2D:
        support = REG.get("kernel", kernel).obj.support
        for scene, h_ratio in itertools.product(("lake-immersed-2d", "lake-island-2d"), (1.0, 1.4 / support)):
            result = run2d(scene, n=16, steps=1000, flux=flux, kernel=kernel, h_ratio=h_ratio)
            speed, level = at_rest(result)
            assert result.status == "ok" and speed <= ROUND_OFF and level <= ROUND_OFF, (scene, kernel, speed, level)
            assert abs(result.metrics["mass_balance"]) <= ROUND_OFF


@pytest.mark.slow
def test_the_x_bar_components_along_the_axes_let_round_off_grow_on_the_island():
    """The axes' frame: D_x nearly vanishes on the island's centre line x = 1/2 (between two
    columns at n = 16). With X_ij from the sign of f_h alone (the upwind average before its tie
    rule), X-bar_x is far outside its neighbours' range (1.1e3) and round-off grows to 3.9e-2 in
    1000 steps, while D's +-45 degree frame keeps the lake at rest. With the tie rule both frames
    keep it (measured 4.3e-16 along the axes, X-bar in its neighbours' range)."""
    from test_sph2d_robustness import with_comparisons

    registry = with_comparisons()
    scene = registry.get("scene", "lake-island-2d").obj
    by_sign = RunConfig(scene="lake-island-2d", scheme="sph-wb", n=16, steps=1000,
                        pair_average="upwind-by-sign").resolve(registry)
    axes = simulate_particles_2d(by_sign, scene, registry, xbar_frame="axes")
    gradient = simulate_particles_2d(by_sign, scene, registry)
    assert max(at_rest(axes)) >= 1e-3 and axes.diagnostics["xbar_max_excursion"] >= 100.0
    assert max(at_rest(gradient)) <= ROUND_OFF and gradient.diagnostics["xbar_max_excursion"] <= 0.1
    config = RunConfig(scene="lake-island-2d", scheme="sph-wb", n=16, steps=1000).resolve(REG)
    tie_axes = simulate_particles_2d(config, scene, REG, xbar_frame="axes")
    assert max(at_rest(tie_axes)) <= ROUND_OFF and tie_axes.diagnostics["xbar_max_excursion"] <= 0.1
    with pytest.raises(ConfigError, match="xbar_frame 'polar' is unknown; allowed: gradient, axes"):
        simulate_particles_2d(config, scene, REG, xbar_frame="polar")


@pytest.mark.slow
@pytest.mark.parametrize("scene, layout", [("lake-immersed-2d", "jittered"), ("lake-island-2d", "jittered"),
                                           ("lake-immersed-2d", "hexagonal")])
def test_the_lakes_stay_at_rest_on_irregular_sets_with_the_consistent_operator(scene, layout):
    # The hexagonal island: tests/test_hexagonal_walls.py (it needs the drier side at a tie there too).
    result = run2d(scene, n=16, steps=1000, layout=layout, jitter=0.3 if layout == "jittered" else 0.0,
                   operator="consistent", h_ratio=1.5)
    speed, level = at_rest(result)
    assert result.status == "ok" and result.diagnostics["closure_defect"] <= 1e-12
    # The jittered island too, since the upwind average takes the drier side at a tie
    # (docs/numerics.md, section 19; seeds 0-3 in tests/test_sph2d_robustness.py).
    assert speed <= ROUND_OFF and level <= ROUND_OFF


def rotated_lattice(n: int, degrees: float) -> ParticleSet:
    """A square lattice of spacing 1/n rotated by ``degrees`` about the unit square's centre,
    its points inside the square, with their Voronoi volumes clipped to it."""
    a = math.radians(degrees)
    k = np.arange(-n, n + 1)
    u, v = (c.ravel() / n for c in np.meshgrid(k, k, indexing="ij"))
    points = 0.5 + np.stack((math.cos(a) * u - math.sin(a) * v, math.sin(a) * u + math.cos(a) * v), axis=1)
    margin = 0.1 / n
    points = points[np.all((points > margin) & (points < 1 - margin), axis=1)]
    box = particles2d.box_of(((0.0, 0.0), (1.0, 1.0)))
    return ParticleSet(points, particles2d.box_voronoi_volumes(points, box, 1.0 / n), 1.0 / n)


@pytest.mark.slow
def test_the_lake_at_rest_on_a_lattice_rotated_by_30_degrees():
    """Pairs whose normals are off the axes: exact after one step with either operator, and over
    1000 steps with either (measured 5.7e-16 consistent, 7.5e-16 sph). With the SPH operator,
    whose closure defect s_i is not 0 at the walls, it grew before the upwind average's tie
    rule (1.8e-7 at h = 1.5 dx, 5.2e-5 at h = dx; docs/numerics.md, section 19)."""
    particles = rotated_lattice(16, 30.0)
    measured = {}
    for operator, steps in (("sph", 1), ("consistent", 1), ("consistent", 1000), ("sph", 1000)):
        config = RunConfig(scene="lake-immersed-2d", scheme="sph-wb", n=16, steps=steps, operator=operator,
                           h_ratio=1.5).resolve(REG)
        scene = REG.get("scene", "lake-immersed-2d").obj
        result = simulate_particles_2d(config, scene, REG, particles=particles)
        measured[operator, steps] = at_rest(result)
        assert abs(result.metrics["mass_balance"]) <= ROUND_OFF
    assert all(max(v) <= ROUND_OFF for v in measured.values()), measured


@pytest.mark.slow
@pytest.mark.parametrize("name", ["goutal-tf", "goutal-tfs", "goutal-sf"])
def test_every_row_of_an_extruded_bump_is_the_1d_run(name):
    """Square lattice, n = 100 (4 rows), h = 0.7 dx: the cubic spline's support 1.4 dx holds the
    axis neighbours only, and the consistent operator gives them the 1D weights 1/(2 dx)."""
    one = run(RunConfig(scene=name, scheme="sph-wb", n=100), REG)
    two = run2d(name + "-2d", n=100, h_ratio=0.7, operator="consistent")
    assert one.status == two.status == "ok" and one.cost["steps"] == two.cost["steps"]
    f = two.fields
    rows = np.unique(f.positions[:, 1]).size
    assert rows == 4
    for mine, theirs in ((f.h, one.fields.h), (f.q, one.fields.q)):
        assert np.abs(mine.reshape(-1, rows) - theirs[:, None]).max() <= 1e-12 * np.abs(theirs).max()
    assert np.abs(f.hv).max() <= 1e-12 * np.abs(f.q).max()


@pytest.mark.slow
def test_leveque_pulse_nothing_moves_ahead_of_it_with_the_well_balanced_source():
    """LeVeque (1998)'s 0.01 pulse at t = 0.12 s (its front near x = 0.53; 17-18 steps, each
    reaching one dx further, so nothing of the pulse is beyond x = 0.15 + 18 dx = 1.05): beyond
    x = 1.1, over the hump's flank, the free surface stays at 1 to round-off with the
    well-balanced source (measured 4.4e-16), while the pointwise source -g h grad Z has moved
    the water there by 0.058 (and |(hu, hv)| 0.30)."""
    ahead = {}
    for source in ("conservative-sph", "pointwise-sph"):
        result = run2d("leveque-hump-2d", n=40, t_end=0.12, source=source)
        f = result.fields
        assert result.status == "ok" and result.cost["steps"] <= 18
        far = f.positions[:, 0] > 1.1
        ahead[source] = max(np.abs(f.h + f.z - 1.0)[far].max(), np.hypot(f.q, f.hv)[far].max())
    assert ahead["conservative-sph"] <= ROUND_OFF
    assert ahead["pointwise-sph"] >= 1e-2


@pytest.mark.slow
def test_the_two_stage_integrator_keeps_the_lake_at_rest_and_the_dam_break_conservative():
    lake = run2d("lake-immersed-2d", n=16, steps=300, integrator="ssp-rk2")
    assert max(at_rest(lake)) <= ROUND_OFF and abs(lake.metrics["mass_balance"]) <= ROUND_OFF
    dam = run2d("oblique-riemann-2d", n=16, integrator="ssp-rk2")
    f = dam.fields
    _, hu0, hv0, _ = REG.get("scene", "oblique-riemann-2d").obj.initial_state(*f.coordinates)
    change = momentum(f) - np.array([np.sum(f.volume * hu0), np.sum(f.volume * hv0)])
    assert abs(dam.metrics["mass_balance"]) <= 1e-14 and np.abs(change).max() <= 1e-14 * np.sum(f.volume * np.abs(f.q))


@pytest.mark.slow
def test_the_mass_through_inflow_and_outflow_edges_is_accounted_for():
    """goutal-sf-2d for 50 s (not yet steady: mass enters and leaves): the mass balance less
    what crossed the edges is round-off."""
    result = run2d("goutal-sf-2d", n=100, t_end=50.0)
    assert result.status == "ok" and abs(result.metrics["mass_balance"]) <= 1e-13


def _dry_half(x, y):
    h = np.where(x < 0.5, 1.0, 0.0)
    return h, np.zeros_like(h), np.zeros_like(h)


@pytest.mark.slow
def test_a_negative_depth_fails_the_run_at_its_particle_s_x_y():
    from swebench.core.geometry import Domain
    from swebench.core.scene import Boundary, Scene

    wall = Boundary("wall")
    scene = Scene(name="dry-half-2d", description="", domain=Domain((0.0, 0.0), (1.0, 1.0)),
                  topography=lambda x, y: np.full_like(x, 0.1), initial=_dry_half, left=wall, right=wall,
                  bottom=wall, top=wall, t_end=1.0, dry=True)
    config = RunConfig(scene="lake-immersed-2d", scheme="sph-wb", n=10, cfl=2.0).resolve(REG)
    result = simulate_particles_2d(config, scene, REG)
    assert result.status == "failed"
    assert re.match(r"negative depth at \(x, y\) = \(0\.\d+, 0\.\d+\), t = [\d.e-]+ after 0 time-step halvings",
                    result.reason), result.reason
