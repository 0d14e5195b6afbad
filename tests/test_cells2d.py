"""Two dimensions on Cartesian cells (docs/numerics.md, "Two dimensions on cells"): 2D scenes,
the hydrostatic upwind scheme and the hydrostatic reconstruction dimension by dimension,
results and studies in 2D.

The default tests share two compiled 2D loops, hydrostatic upwind + HLL without and with dry
cells (about 5 s of CPU each to compile; the scene battery of tests/test_check.py compiles
the same two); every other combination (the hydrostatic reconstruction, every flux on both
lakes, the integrators, the non-well-balanced source) is in a ``slow`` test."""

from __future__ import annotations

from dataclasses import replace
from functools import partial

import numpy as np
import pytest

from swebench.cli.main import main
from swebench.core.config import RunConfig
from swebench.core.errors import ConfigError
from swebench.core.geometry import Domain
from swebench.core.registry import load_registry
from swebench.core.scene import Boundary, Scene, cell_grid
from swebench.engine.particles import cell_centres
from swebench.kit.checks import PASSED, check
from swebench.runner.run import run

REG = load_registry()
SCENES_2D = ("lake-immersed-2d", "lake-island-2d", "leveque-hump-2d", "goutal-tf-2d", "goutal-tfs-2d",
             "goutal-sf-2d", "oblique-riemann-2d", "thacker-2d", "circular-dam-break-2d")
FV = ("hydrostatic-upwind", "hydrostatic-reconstruction")
FLUXES = sorted(REG.names("flux"))
WALL = Boundary("wall")
ROUND_OFF = 1e-12


def run2d(scene, scheme="hydrostatic-upwind", **config):
    return run(RunConfig(scene=scene, scheme=scheme, **config), REG)


def grid(result):
    """The fields of a 2D run as (nx, ny) arrays: h, hu, hv, Z (the cells are in x-major order)."""
    f = result.fields
    ny = np.unique(f.positions[:, 1]).size
    return tuple(a.reshape(-1, ny) for a in (f.h, f.q, f.hv, f.z))


def wave_2d(x, y):
    """A smooth doubly periodic wave with a mean current along both axes."""
    phase = 2 * np.pi * (x + 2 * y)
    return 1.0 + 0.2 * np.sin(phase), 0.3 + 0.1 * np.cos(phase), -0.2 + 0.1 * np.sin(2 * np.pi * x)


def flat(x, y):
    return np.zeros_like(x + y)


# -- scenes --------------------------------------------------------------------------------

def test_the_2d_scenes_are_registered_with_references():
    for name in SCENES_2D:
        entry = REG.get("scene", name)
        assert entry.obj.dimension == 2 and name.endswith("-2d") and entry.reference
        assert entry.obj.bottom is not None and entry.obj.top is not None
    assert all(e.obj.dimension == 1 and e.obj.bottom is None for e in REG.entries("scene") if e.name not in SCENES_2D)


# The circular dam break's exact solution at t_end solves its radial reference (about 2 s of
# CPU): slow; tests/test_references_2d.py checks it on a coarse reference by default.
@pytest.mark.parametrize("name", [pytest.param(name, marks=pytest.mark.slow) if name == "circular-dam-break-2d"
                                  else name for name in SCENES_2D])
def test_the_2d_initial_states_and_exact_solutions_are_valid(name):
    scene = REG.get("scene", name).obj
    _, _, centres = cell_grid(scene.domain, 50)
    x, y = (c.ravel() for c in np.meshgrid(*centres, indexing="ij"))
    h, hu, hv, z = scene.initial_state(x, y)
    assert np.all(h + z > 0.0) and np.all(z[h == 0.0] > 0.0)  # X = h / H is defined; Z > 0 where dry
    assert scene.dry == bool(np.any(h == 0.0)) and (not scene.flat or np.all(z == 0.0))
    if scene.exact is not None:
        for t in (0.0, scene.t_end):
            values = scene.exact(x, y, t)
            assert len(values) == 3 and all(np.all(np.isfinite(v)) for v in values) and np.all(values[0] >= 0.0)


@pytest.mark.parametrize("edges, message", [
    (dict(bottom=WALL), "needs left, right, bottom, top"),
    (dict(bottom=WALL, top=Boundary("periodic")), "periodic on both bottom and top"),
    (dict(left=Boundary("periodic"), bottom=WALL, top=WALL), "periodic on both sides"),
])
def test_a_2d_scene_needs_one_boundary_per_edge_periodic_per_axis(edges, message):
    sides = {"left": WALL, "right": WALL, **edges}
    with pytest.raises(ConfigError, match=message):
        Scene(name="s", description="", domain=Domain((0, 0), (1, 1)), topography=flat, initial=wave_2d,
              t_end=1.0, **sides)


def test_a_1d_scene_has_no_y_edges_and_3d_is_refused():
    with pytest.raises(ConfigError, match="a 1D scene has no bottom boundary"):
        Scene(name="s", description="", domain=(0, 1), topography=flat, initial=wave_2d, left=WALL, right=WALL,
              bottom=WALL, t_end=1.0)
    with pytest.raises(ConfigError, match="dimension 3 is not implemented"):
        Scene(name="s", description="", domain=Domain((0, 0, 0), (1, 1, 1)), topography=flat, initial=wave_2d,
              left=WALL, right=WALL, t_end=1.0)


def test_cells_are_square_with_n_along_the_longest_side_and_1d_is_unchanged():
    (nx, ny), (dx, dy), (xc, yc) = cell_grid(Domain((0, 0), (2, 1)), 40)
    assert (nx, ny) == (40, 20) and dx == dy == 0.05 and xc[0] == 0.025 and yc[-1] == pytest.approx(0.975, rel=1e-15)
    (n,), (d,), (x,) = cell_grid(Domain((0,), (25,)), 200)
    x1, d1 = cell_centres((0.0, 25.0), 200)
    assert n == 200 and d == d1 and np.array_equal(x, x1)


def test_the_initial_state_has_three_components_in_2d():
    bad = Scene(name="s", description="", domain=Domain((0, 0), (1, 1)), topography=flat,
                initial=lambda x, y: (np.ones_like(x), np.zeros_like(x)), left=WALL, right=WALL, bottom=WALL,
                top=WALL, t_end=1.0)
    with pytest.raises(ConfigError, match=r"initial returned 2 arrays; a 2D scene's initial state is \(h, hu, hv\)"):
        bad.initial_state(np.zeros(3), np.zeros(3))


def test_a_particle_scheme_refuses_a_2d_scene_in_one_message():
    with pytest.raises(ConfigError, match="scheme 'sph-fwave' runs in dimension 1 only, but scene 'lake-immersed-2d' "
                                          "is 2D; schemes for 2D scenes: hydrostatic-reconstruction, hydrostatic-upwind, "
                                          "sph-wb"):
        run2d("lake-immersed-2d", "sph-fwave", n=10)


def test_a_dry_cell_with_z_at_most_0_is_refused_at_its_x_y():
    from swebench.core.config import _check_initial_state

    scene = Scene(name="dry-corner-2d", description="", domain=Domain((0, 0), (1, 1)), topography=flat,
                  initial=_dry_corner, left=WALL, right=WALL, bottom=WALL, top=WALL, t_end=1.0, dry=True)
    with pytest.raises(ConfigError, match=r"dry with Z <= 0 at \(x, y\) = \(0.05, 0.05\); the \(H, X\) schemes"):
        _check_initial_state(scene, 10, True, "run")
    _check_initial_state(scene, 10, False, "run")  # the hydrostatic reconstruction takes it


def _dry_corner(x, y):
    h = np.where((x < 0.1) & (y < 0.1), 0.0, 0.5)
    return h, np.zeros_like(h), np.zeros_like(h)


# -- the lake at rest, conservation, symmetry ------------------------------------------------

@pytest.mark.parametrize("scene, scheme", [("lake-immersed-2d", "hydrostatic-upwind"),
                                           pytest.param("lake-island-2d", "hydrostatic-upwind",
                                                        marks=pytest.mark.slow),
                                           pytest.param("lake-island-2d", "hydrostatic-reconstruction",
                                                        marks=pytest.mark.slow)])
def test_the_lake_stays_at_rest_for_1000_steps(scene, scheme):
    assert_lake_at_rest(run2d(scene, scheme, n=16, steps=1000))


def assert_lake_at_rest(result):
    f = result.fields
    assert result.ok, result.reason
    assert np.max(np.abs(f.q)) <= ROUND_OFF and np.max(np.abs(f.hv)) <= ROUND_OFF
    wet = f.h > 0
    assert np.max(np.abs(f.h + f.z - 0.5)[wet]) <= ROUND_OFF
    assert abs(result.metrics["mass_balance"]) <= ROUND_OFF
    assert result.metrics["linf_h"] <= ROUND_OFF and result.metrics["linf_q"] <= ROUND_OFF


def test_the_island_has_dry_cells():
    scene = REG.get("scene", "lake-island-2d").obj
    _, _, centres = cell_grid(scene.domain, 16)
    h, *_ = scene.initial_state(*(c.ravel() for c in np.meshgrid(*centres, indexing="ij")))
    assert 0 < np.sum(h == 0) < h.size / 4 and scene.dry


@pytest.mark.slow
@pytest.mark.parametrize("flux", FLUXES)
@pytest.mark.parametrize("scheme", FV)
@pytest.mark.parametrize("scene", ["lake-immersed-2d", "lake-island-2d"])
def test_the_lake_stays_at_rest_with_every_flux(scene, scheme, flux):
    assert_lake_at_rest(run2d(scene, scheme, n=16, steps=1000, flux=flux))


def periodic_wave_scene():
    return Scene(name="wave-2d", description="", domain=Domain((0, 0), (1, 1)), topography=flat, initial=wave_2d,
                 left=Boundary("periodic"), right=Boundary("periodic"), bottom=Boundary("periodic"),
                 top=Boundary("periodic"), t_end=0.05, flat=True)


def run_scene(scene, scheme="hydrostatic-upwind", **config):
    """A run of a Scene object that is not registered (resolved against a registered 2D scene)."""
    resolved = RunConfig(scene="oblique-riemann-2d", scheme=scheme, **config).resolve(REG)
    return REG.get("scheme", scheme).obj.simulate(replace(resolved, t_end=scene.t_end), scene, REG)


@pytest.mark.parametrize("scheme", ["hydrostatic-upwind", pytest.param("hydrostatic-reconstruction",
                                                                       marks=pytest.mark.slow)])
def test_mass_and_momentum_are_conserved_over_a_flat_periodic_bottom(scheme):
    scene = periodic_wave_scene()
    result = run_scene(scene, scheme, n=20)
    (nx, ny), (dx, dy), (xc, yc) = cell_grid(scene.domain, 20)
    h0, hu0, hv0 = (v.ravel() for v in wave_2d(*np.meshgrid(xc, yc, indexing="ij")))
    f = result.fields
    assert result.ok and result.cost["steps"] > 5
    assert np.max(np.abs(f.h - h0)) > 1e-2  # the wave has moved
    for now, before in ((f.h, h0), (f.q, hu0), (f.hv, hv0)):
        assert abs(np.sum(now) - np.sum(before)) <= ROUND_OFF * np.sum(np.abs(before))
    assert abs(result.metrics["mass_balance"]) <= ROUND_OFF


@pytest.mark.slow  # default-suite budget: the 2-core CI machine, cold cache
def test_a_closed_box_conserves_mass_with_topography():
    # The LeVeque hump with walls on all four edges: mass to round-off.
    scene = replace(REG.get("scene", "leveque-hump-2d").obj, left=WALL, right=WALL, t_end=0.1)
    result = run_scene(scene, n=40)
    assert result.ok and abs(result.metrics["mass_balance"]) <= ROUND_OFF


def test_the_oblique_dam_break_is_symmetric_in_x_and_y_to_the_bit():
    result = run2d("oblique-riemann-2d", n=32)
    h, hu, hv, _ = grid(result)
    assert result.ok and result.t_reached == pytest.approx(0.02, rel=1e-15)
    assert np.array_equal(h, h.T) and np.array_equal(hu, hv.T)
    assert np.max(np.abs(hu)) > 0.1  # it moves
    assert result.metrics["l1_h"] < 0.08  # Stoker along the normal: 0.068 at n = 32, 0.027 at n = 128


@pytest.mark.slow
def test_the_oblique_dam_break_converges_to_stokers_solution():
    errors = [run2d("oblique-riemann-2d", n=n).metrics["l1_h"] for n in (32, 64, 128)]
    assert errors[0] > errors[1] > errors[2]
    assert errors[0] / errors[2] > 2.0, errors


def shear(x, y):
    """h = 1, u = 0 and a tangential velocity v(x) with a jump and a smooth part: a steady
    solution (a contact), whatever v(x)."""
    h = np.ones_like(x + y)
    return h, np.zeros_like(h), np.where(x < 0.5, 0.3, -0.2) + 0.1 * np.sin(2 * np.pi * x) * np.ones_like(y)


def test_a_steady_shear_is_kept_exactly_the_tangential_velocity_is_not_diffused():
    # u = 0 and h constant: the mass flux through every x-face is 0, so the upwind transport
    # of hv across them is 0; a flux on hv as a third component would diffuse the jump.
    scene = replace(periodic_wave_scene(), name="shear-2d", initial=shear, t_end=0.2)
    result = run_scene(scene, n=20)
    (nx, ny), _, (xc, yc) = cell_grid(scene.domain, 20)
    h0, hu0, hv0 = (v.ravel() for v in shear(*np.meshgrid(xc, yc, indexing="ij")))
    assert result.ok and result.cost["steps"] > 10
    assert np.array_equal(result.fields.h, h0) and np.all(result.fields.q == 0.0)
    assert np.array_equal(result.fields.hv, hv0)


@pytest.mark.slow  # default-suite budget: the 2-core CI machine, cold cache
def test_time_step_halving_rescues_the_thin_layer_in_2d():
    scene = replace(periodic_wave_scene(), name="thin-2d", initial=_thin_wave)
    result = run_scene(scene, n=20, cfl=2.0, max_dt_halvings=None)
    assert result.ok and result.diagnostics["dt_reductions"] > 0 and np.min(result.fields.h) >= 0.0
    assert abs(result.metrics["mass_balance"]) <= ROUND_OFF


def test_a_2d_run_too_big_for_the_memory_is_refused_before_it_allocates(monkeypatch):
    from swebench.engine import memory

    monkeypatch.setattr(memory, "available_bytes", lambda: 100 * 2**20)
    # 2002 x 1002 cells with their ghost layer, 23 words each, twice that while set up.
    with pytest.raises(ConfigError, match=r"n = 2000 needs about 704 MB .* more than the 100 MB of memory available"):
        run2d("leveque-hump-2d", n=2000, steps=1)


# -- extruded Goutal-Maurel bumps: every row is the 1D run ------------------------------------

def assert_rows_are_the_1d_run(scene, scheme, n, t_end):
    r1 = run(RunConfig(scene=scene, scheme=scheme, n=n, t_end=t_end), REG)
    r2 = run(RunConfig(scene=f"{scene}-2d", scheme=scheme, n=n, t_end=t_end), REG)
    h, hu, hv, _ = grid(r2)
    assert r2.ok and h.shape[1] >= 4 and r2.cost["steps"] == r1.cost["steps"]
    for two, one in ((h, r1.fields.h), (hu, r1.fields.q)):
        np.testing.assert_allclose(two, np.repeat(one[:, None], two.shape[1], axis=1), rtol=1e-12, atol=0)
    assert np.max(np.abs(hv)) <= 1e-12 * np.max(np.abs(hu))
    assert r2.metrics["linf_q"] == pytest.approx(r1.metrics["linf_q"], rel=1e-12)
    # What crossed the four edges is accounted for: the 1D run's balance, round-off summed over
    # the steps (1.3e-12 for TF after 600 s, in 1D and 2D alike).
    assert r2.metrics["mass_balance"] == pytest.approx(r1.metrics["mass_balance"], abs=1e-14)


@pytest.mark.parametrize("scene", ["goutal-tf", "goutal-tfs", "goutal-sf"])
def test_each_row_of_an_extruded_bump_is_the_1d_run(scene):
    assert_rows_are_the_1d_run(scene, "hydrostatic-upwind", 100, 10.0)


def transposed(scene):
    """The scene with x and y swapped: the channel along y, its inflow at the bottom."""
    def topography(x, y):
        return scene.topography(y, x)

    def initial(x, y):
        h, hu, hv = scene.initial(y, x)
        return h, hv, hu

    def exact(x, y, t):
        h, hu, hv = scene.exact(y, x, t)
        return h, hv, hu

    domain = Domain(tuple(reversed(scene.domain.lower)), tuple(reversed(scene.domain.upper)))
    return replace(scene, name=f"{scene.name}-along-y", domain=domain, topography=topography,
                   initial=initial, exact=exact, left=scene.bottom, right=scene.top, bottom=scene.left,
                   top=scene.right)


@pytest.mark.slow  # default-suite budget: the 2-core CI machine, cold cache
def test_the_channel_along_y_is_the_transposed_channel_along_x():
    # The inflow, outflow and wall ghosts of the y edges against those of the x edges.
    along_x = run2d("goutal-tfs-2d", n=100, t_end=10.0)
    along_y = run_scene(replace(transposed(REG.get("scene", "goutal-tfs-2d").obj), t_end=10.0), n=100)
    h, hu, hv, _ = grid(along_x)
    ht, hut, hvt, _ = grid(along_y)
    assert along_y.ok and ht.shape == h.T.shape
    assert np.array_equal(ht, h.T) and np.array_equal(hvt, hu.T) and np.array_equal(hut, hv.T)
    assert along_y.metrics["l2_q"] == pytest.approx(along_x.metrics["l2_q"], rel=1e-12)


@pytest.mark.slow
@pytest.mark.parametrize("scheme", FV)
@pytest.mark.parametrize("scene", ["goutal-tf", "goutal-tfs", "goutal-sf"])
def test_each_row_of_an_extruded_bump_is_the_1d_run_at_600_s(scene, scheme):
    assert_rows_are_the_1d_run(scene, scheme, 100, 600.0)


@pytest.mark.slow
@pytest.mark.parametrize("integrator", ["ssp-rk2", "ssp-rk3"])
def test_the_multi_stage_integrators_keep_rows_lakes_and_mass(integrator):
    r1 = run(RunConfig(scene="goutal-tfs", scheme="hydrostatic-upwind", n=50, t_end=20.0, integrator=integrator), REG)
    r2 = run2d("goutal-tfs-2d", n=50, t_end=20.0, integrator=integrator)
    h, hu, hv, _ = grid(r2)
    np.testing.assert_allclose(h, np.repeat(r1.fields.h[:, None], h.shape[1], axis=1), rtol=1e-12, atol=0)
    assert_lake_at_rest(run2d("lake-island-2d", n=16, steps=300, integrator=integrator))
    wave = run_scene(periodic_wave_scene(), n=20, integrator=integrator)
    assert abs(wave.metrics["mass_balance"]) <= ROUND_OFF


# -- LeVeque's pulse over a hump ---------------------------------------------------------------

def leveque_at(t, source=None, n=100, scheme="hydrostatic-upwind"):
    extra = {"source": source} if source else {}
    result = run2d("leveque-hump-2d", scheme, n=n, t_end=t, **extra)
    h, hu, hv, z = grid(result)
    x = result.fields.positions[:, 0].reshape(h.shape)
    return result, h + z - 1.0, hu, hv, x


def test_leveque_the_well_balanced_scheme_leaves_the_lake_ahead_of_the_pulse_at_rest():
    # At t = 0.12 (42 steps at n = 100) nothing beyond x = 0.15 + 42 dx = 0.99 can have moved.
    result, eta, hu, hv, x = leveque_at(0.12)
    ahead = x > 1.1
    assert result.ok and np.max(np.abs(eta[ahead])) <= ROUND_OFF
    assert np.max(np.abs(hu[ahead])) <= ROUND_OFF and np.max(np.abs(hv[ahead])) <= ROUND_OFF
    assert 0.002 < np.max(eta) < 0.011  # the pulse, split in two and spread by the first-order scheme


@pytest.mark.slow
def test_leveque_the_pointwise_source_makes_spurious_waves_at_the_hump():
    _, eta_wb, *_ = leveque_at(0.12)
    result, eta, hu, hv, x = leveque_at(0.12, source="pointwise-fv")
    ahead = x > 1.1
    # 0.021 at n = 100, twice the pulse, where the well-balanced scheme has 4e-16.
    assert result.ok and np.max(np.abs(eta[ahead])) > 1e-3 > 1e8 * np.max(np.abs(eta_wb[ahead]))


@pytest.mark.slow
@pytest.mark.parametrize("scheme", FV)
def test_leveque_runs_to_the_papers_last_time(scheme):
    result, eta, hu, hv, x = leveque_at(0.48, n=200, scheme=scheme)
    assert result.ok and result.t_reached == pytest.approx(0.48)
    assert 0.001 < np.max(eta) < 0.011 and np.min(eta) > -0.011
    # The shallow water over the hump (y = 0.5, the middle row) slows the pulse down: its crest
    # lags behind the crest along the walls (x = 1.455 against 1.625 at n = 200).
    middle, wall = eta.shape[1] // 2, 0
    assert x[np.argmax(eta[:, middle]), middle] + 0.1 < x[np.argmax(eta[:, wall]), wall]


# -- results, rows, studies --------------------------------------------------------------------

def test_every_row_has_its_dimension_and_2d_fields_have_positions():
    row1 = run(RunConfig(scene="lake-immersed", scheme="hydrostatic-upwind", n=10, steps=1), REG).row()
    result = run2d("lake-immersed-2d", n=8, steps=1, save_fields=True)
    row2 = result.record()
    assert row1["dimension"] == 1 and row2["dimension"] == 2
    assert result.fields.positions.shape == (64, 2) and np.array_equal(result.x, result.fields.positions[:, 0])
    assert set(row2["_fields"]) == {"x", "h", "q", "z", "volume", "hv", "positions"}
    assert np.allclose(result.fields.volume, 1 / 64) and result.exact_hv.shape == (64,)


def test_the_2d_discharge_error_is_the_length_of_the_vector_error():
    from swebench.core.metrics import errors_against_exact
    from swebench.core.result import Fields

    scene = REG.get("scene", "lake-immersed-2d").obj
    positions = np.array([[0.25, 0.25], [0.75, 0.75]])
    h, _, _ = scene.exact(positions[:, 0], positions[:, 1], 0.0)
    fields = Fields(positions[:, 0], h, np.array([3.0, 0.0]), scene.topography(*positions.T), np.full(2, 0.25),
                    hv=np.array([4.0, 0.0]), positions=positions)
    errors = errors_against_exact(scene, fields, 0.0)
    assert errors["linf_q"] == 5.0 and errors["l1_q"] == 1.25 and errors["l2_q"] == 5.0
    assert errors["l2dx_q"] == 2.5 and errors["linf_h"] == 0.0


def test_a_negative_depth_names_the_cell_x_y():
    scene = replace(periodic_wave_scene(), name="thin-2d", initial=_thin_wave)
    result = run_scene(scene, n=20, cfl=2.0)
    assert not result.ok and "negative depth at (x, y) = (" in result.reason, result.reason
    assert 0.0 < result.fail_x < 1.0


def _thin_wave(x, y):
    h, hu, hv = wave_2d(x, y)
    return 0.01 + 0.005 * np.sin(2 * np.pi * x), 0.2 * hu, hv * 0.0


def test_swebench_run_and_table_on_a_2d_study(tmp_path, capsys):
    study = tmp_path / "s.toml"
    study.write_text('name = "lake2d"\n[[sweep]]\nscene = ["lake-immersed-2d"]\nscheme = "hydrostatic-upwind"\n'
                     'n = 8\nsteps = 20\n')
    out = tmp_path / "rows.csv"
    assert main(["run", str(study), "-q", "-o", str(out), "--results", str(tmp_path / "store"), "-j", "1"]) == 0
    import pandas as pd

    rows = pd.read_csv(out)
    assert list(rows["dimension"]) == [2] and rows["linf_q"].iloc[0] <= ROUND_OFF
    capsys.readouterr()
    assert main(["table", str(study), "-q", "--results", str(tmp_path / "store"), "-j", "1"]) == 0
    printed = capsys.readouterr()
    assert "| case | scheme |" in printed.out and "lake-immersed-2d (n = 8): scene not in the table" in printed.err


@pytest.mark.slow
def test_the_lake_at_rest_2d_study_runs_both_schemes_and_every_flux(tmp_path):
    from pathlib import Path

    import pandas as pd

    study = Path(__file__).parent.parent / "studies" / "lake_at_rest_2d.toml"
    out = tmp_path / "rows.csv"
    assert main(["run", str(study), "-q", "-o", str(out), "--results", str(tmp_path / "store")]) == 0
    rows = pd.read_csv(out)
    # FV x 2, sph-wb on the square and on the hexagonal lattice: 2 lakes each
    assert len(rows) == 4 * 2 * len(FLUXES) and set(rows["dimension"]) == {2}
    assert (rows["status"] == "ok").all() and rows["linf_q"].max() <= ROUND_OFF and rows["linf_h"].max() <= ROUND_OFF


# -- the scene battery -------------------------------------------------------------------------

@pytest.mark.slow
@pytest.mark.parametrize("name", SCENES_2D)
def test_every_2d_scene_passes_the_scene_battery(name):
    report = check(REG, "scene", name)
    assert not report.failed, report.format()
    assert report["smoke[hydrostatic-upwind]"].outcome == PASSED


def test_the_scene_battery_checks_a_2d_scene_on_its_lines_and_runs_the_2d_schemes():
    report = check(REG, "scene", "goutal-tfs-2d")
    names = [c.name for c in report.checks]
    assert names == ["exact-solution", "steady-residual", "boundary-data", "smoke[sph-wb]", "smoke[hydrostatic-upwind]"]
    assert report.ok and report["steady-residual"].measured <= 1e-13, report.format()
    assert report["boundary-data"].detail.startswith("on ")


def test_the_scene_battery_finds_a_wrong_2d_exact_solution_on_its_lines():
    scene = REG.get("scene", "goutal-sf-2d").obj
    wrong = replace(scene, left=Boundary("inflow", discharge=4.0))  # the exact solution has q = 4.42
    from swebench.kit.checks.scene import _on_lines, boundary_data

    m = _on_lines(boundary_data)(wrong)
    assert not m.ok and "inflow left (x = 0), t = 0: q = 4.42, the boundary's discharge is 4" in m.detail, m.detail
    lake = REG.get("scene", "lake-immersed-2d").obj
    tilted = replace(lake, exact=partial(_tilted_lake, lake=lake))
    from swebench.kit.checks.scene import steady_residual

    m = _on_lines(steady_residual, skip_two_way=True)(tilted)
    assert not m.ok and "Bernoulli" in m.detail and m.detail.startswith("on x = ")


def _tilted_lake(x, y, t, lake):
    h, hu, hv = lake.exact(x, y, t)
    return h + 0.01 * y, hu, hv  # the free surface rises along y: not at rest


def test_second_order_is_refused_in_2d_in_one_message(registry):
    from swebench.core.errors import ConfigError

    config = RunConfig(scene="lake-immersed-2d", scheme="hydrostatic-upwind", n=8, steps=1, reconstruction="mc",
                       integrator="ssp-rk2")
    with pytest.raises(ConfigError, match="implemented on 1D cells only"):
        run(config, registry)
