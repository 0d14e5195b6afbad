"""2D scenes with references (issue #13, item 5): Thacker's planar surface in a paraboloid
(exact) and the circular dam break against the radial reference (swebench.core.radial);
docs/numerics.md, "The radial reference" and "Thacker's bowl in 2D".

The default tests run the 2D loops that other default tests compile (hydrostatic upwind +
HLL, with and without dry cells; sph-wb's default 2D particle loop, flat and wet) on small
grids, and the radial solver on a few hundred annuli; the convergence studies' targets (EOCs,
the 4000-annulus reference, sph-wb on both scenes) are ``slow``."""

from __future__ import annotations

import io
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from swebench.analysis.convergence import eoc
from swebench.cli.main import main
from swebench.core import exact, radial
from swebench.core.config import RunConfig
from swebench.core.registry import load_registry
from swebench.core.scene import cell_grid
from swebench.runner.run import run
from swebench.runner.study import load_study
from swebench.plugins import scenes2d

REG = load_registry()
G = 9.81
ROUND_OFF = 1e-12
THACKER = scenes2d.THACKER_2D
CIRCULAR = scenes2d.CIRCULAR


def scene(name):
    return REG.get("scene", name).obj


def centres(scene_, n):
    _, _, axes = cell_grid(scene_.domain, n)
    return tuple(c.ravel() for c in np.meshgrid(*axes, indexing="ij"))


def as_grid(result):
    """h, hu, hv of a run on square cells as (n, n) arrays (x-major)."""
    f = result.fields
    n = int(round(math.sqrt(f.h.size)))
    return tuple(a.reshape(n, n) for a in (f.h, f.q, f.hv))


def run_scene(scene_, scheme="hydrostatic-upwind", **config):
    """A run of a Scene object changed from a registered one (resolved against the registered one)."""
    resolved = RunConfig(scene=scene_.name, scheme=scheme, **config).resolve(REG)
    return REG.get("scheme", scheme).obj.simulate(replace(resolved, t_end=config.get("t_end", scene_.t_end)),
                                                  scene_, REG)


# -- Thacker's planar surface in a paraboloid -------------------------------------------------

def test_thacker_2d_is_swashes_planar_surface_in_a_paraboloid():
    s = scene("thacker-2d")
    a, h0, eta = THACKER["a"], THACKER["h0"], THACKER["eta"]
    omega = math.sqrt(2 * G * h0) / a
    assert s.t_end == pytest.approx(2 * math.pi / omega) and s.t_end == pytest.approx(4.48570, abs=1e-5)
    assert s.domain.lower == (0.0, 0.0) and s.domain.upper == (4.0, 4.0) and s.dry
    assert {side.kind for side in s.boundaries} == {"wall"}
    x, y = centres(s, 400)
    # The bowl is shifted so that Z > 0 under the dry cells; the shift is recorded.
    assert s.z_shift == pytest.approx(1.01 * h0) and REG.get("scene", "thacker-2d").properties["z_shift"] == s.z_shift
    np.testing.assert_allclose(s.topography(x, y) - s.z_shift,
                               h0 * (((x - 2) ** 2 + (y - 2) ** 2) / a**2 - 1), rtol=0, atol=1e-15)
    area = (4.0 / 400) ** 2
    for t in np.linspace(0.0, s.t_end, 7):
        h, hu, hv = s.exact(x, y, t)
        wet = h > 0
        # The wet disc of radius a around centre + eta (cos wt, sin wt), inside the walls.
        cx, cy = 2 + eta * math.cos(omega * t), 2 + eta * math.sin(omega * t)
        assert np.all(np.hypot(x[wet] - cx, y[wet] - cy) < a) and np.all(np.hypot(x[~wet] - cx, y[~wet] - cy) >= a)
        assert wet.any() and (~wet).any() and np.all(hu[~wet] == 0) and np.all(hv[~wet] == 0)
        # Volume pi a^2 h0 / 2 (midpoint rule on 400^2 cells: 1e-5 relative).
        assert np.sum(h) * area == pytest.approx(math.pi * a * a * h0 / 2, rel=1e-4)
        # The free surface is a plane, the velocity the same at every wet point.
        eta_s = (h + s.topography(x, y))[wet]
        plane = np.column_stack([x[wet], y[wet], np.ones(wet.sum())])
        coefficients = np.linalg.lstsq(plane, eta_s, rcond=None)[0]
        np.testing.assert_allclose(plane @ coefficients, eta_s, rtol=0, atol=1e-13)
        np.testing.assert_allclose(hu[wet] / h[wet], -eta * omega * math.sin(omega * t), rtol=0, atol=1e-13)
        np.testing.assert_allclose(hv[wet] / h[wet], eta * omega * math.cos(omega * t), rtol=0, atol=1e-13)
    for now, start in zip(s.exact(x, y, s.t_end), s.exact(x, y, 0.0)):
        np.testing.assert_allclose(now, start, rtol=0, atol=1e-13)  # periodic
    for now, start in zip(s.initial_state(x, y), s.exact(x, y, 0.0)):
        assert np.array_equal(now, start)


def test_thacker_2d_exact_solves_the_equations():
    """The mass and momentum residuals of the exact solution by centred differences of step d
    in t, x and y, in the wet interior at t = 1.3: second order, so they fall by 4 when d
    halves, and are below 1e-6 at d = 1e-3 (the solution's scale: h ~ 0.1, u ~ 0.7)."""
    s = scene("thacker-2d")
    t = 1.3
    omega = math.sqrt(2 * G * THACKER["h0"]) / THACKER["a"]
    cx, cy = 2 + 0.5 * math.cos(omega * t), 2 + 0.5 * math.sin(omega * t)
    angle, radius = np.meshgrid(np.linspace(0, 2 * np.pi, 24), np.linspace(0.0, 0.8, 9))
    x, y = (cx + radius * np.cos(angle)).ravel(), (cy + radius * np.sin(angle)).ravel()
    z = s.topography
    residuals = []
    for d in (1e-3, 5e-4):
        def diff(f, dx=0.0, dy=0.0, dt=0.0):
            return (np.array(f(x + dx, y + dy, t + dt)) - np.array(f(x - dx, y - dy, t - dt))) / (2 * d)

        h, hu, hv = s.exact(x, y, t)
        assert np.all(h > 0.03)

        def fluxes(x_, y_, t_):
            h_, hu_, hv_ = s.exact(x_, y_, t_)
            return (hu_, hu_ * hu_ / h_ + 0.5 * G * h_ * h_, hu_ * hv_ / h_,
                    hv_, hu_ * hv_ / h_, hv_ * hv_ / h_ + 0.5 * G * h_ * h_)

        dt, fx, fy = diff(s.exact, dt=d), diff(fluxes, dx=d), diff(fluxes, dy=d)
        dzx = (z(x + d, y) - z(x - d, y)) / (2 * d)
        dzy = (z(x, y + d) - z(x, y - d)) / (2 * d)
        mass = dt[0] + fx[0] + fy[3]
        momentum_x = dt[1] + fx[1] + fy[4] + G * h * dzx
        momentum_y = dt[2] + fx[2] + fy[5] + G * h * dzy
        residuals.append(max(np.abs(r).max() for r in (mass, momentum_x, momentum_y)))
    assert residuals[0] < 1e-6 and residuals[1] < residuals[0] / 3, residuals


def test_thacker_2d_stays_positive_and_conserves_mass():
    # A quarter period on 20 x 20 cells: the shoreline has moved by eta sqrt(2) ~ 3.5 cells.
    result = run(RunConfig(scene="thacker-2d", scheme="hydrostatic-upwind", n=20,
                           t_end=scene("thacker-2d").t_end / 4), REG)
    assert result.ok, result.reason
    assert np.min(result.fields.h) >= 0.0 and result.diagnostics["clamped_depths"] == 0
    assert abs(result.metrics["mass_balance"]) <= ROUND_OFF
    assert result.metrics["l1_h"] < 0.05  # 0.030 at n = 20 (the volume is 0.157)


# -- the radial reference ---------------------------------------------------------------------

def radial_at(cells, t=0.1):
    return radial.solve_radial_dam_break(CIRCULAR["h_in"], CIRCULAR["h_out"], CIRCULAR["r0"],
                                         scenes2d.CIRCULAR_RADIUS, t, G, cells=cells)


def test_the_column_averages_are_exact_area_averages():
    edges = np.linspace(0.0, 1.0, 11)
    h = radial.column_averages(edges, 2.0, 1.0, 0.35)
    assert np.array_equal(h[:3], [2.0, 2.0, 2.0]) and np.all(h[4:] == 1.0)
    assert h[3] == pytest.approx((2.0 * (0.35**2 - 0.09) + (0.16 - 0.35**2)) / (0.16 - 0.09), rel=1e-14)
    r = 0.5 * (edges[1:] + edges[:-1])
    assert np.sum(h * r) * 0.1 == pytest.approx(0.5 * (2.0 * 0.35**2 + (1 - 0.35**2)), rel=1e-14)


def test_the_radial_solver_conserves_the_mass_of_the_radial_problem():
    start, end = radial_at(200, t=0.0), radial_at(200)
    assert end.steps > 100 and np.max(np.abs(end.h - start.h)) > 0.3  # it moved, and the rarefaction reflected
    assert abs(end.mass() - start.mass()) <= 1e-14 * start.mass()
    assert start.mass() == pytest.approx(0.5 * (2.0 * 0.3**2 + (1.0 - 0.3**2)), rel=1e-14)


def test_the_radial_solver_keeps_still_water_still():
    still = radial.solve_radial_dam_break(1.0, 1.0, 0.3, 1.0, 0.05, G, cells=100)
    assert np.max(np.abs(still.h - 1.0)) <= 1e-13 and np.max(np.abs(still.hu)) <= 1e-13


def coarse_averages(fine):
    """Area averages of the fine solution over the annuli of half as many cells."""
    r, h = fine.r, fine.h
    return (h[0::2] * r[0::2] + h[1::2] * r[1::2]) / (r[0::2] + r[1::2])


def self_convergence(levels, t=0.1):
    """L1 (r dr) differences of each level from the next finer one, and their EOCs."""
    solutions = [radial_at(n, t) for n in (*levels, 2 * levels[-1])]
    differences = [np.sum(np.abs(c.h - coarse_averages(f)) * c.r) * c.dr for c, f in zip(solutions, solutions[1:])]
    return differences, eoc(levels, differences)


def test_the_radial_reference_converges_under_refinement():
    # Shock-dominated: first order in L1 (1.01, 0.92 from 125 to 500 annuli; the slow test
    # below goes on to 4000).
    differences, rates = self_convergence([125, 250, 500])
    assert differences[-1] < 4e-4 and np.all(rates[1:] > 0.85), (differences, rates)


@pytest.mark.slow
def test_the_reference_at_4000_annuli_is_converged_and_untouched_near_its_wall():
    # 1.7e-4, 8.6e-5, 4.5e-5 (EOC 1.02, 0.93): the 4000-annulus reference is ~5e-5 from the
    # limit, 2 pi 5e-5 = 3e-4 in the 2D L1 norm, 1/70 of the 2D scheme's error at n = 400.
    differences, rates = self_convergence([1000, 2000, 4000])
    assert np.all(rates[1:] > 0.85) and differences[-1] < 6e-5, (differences, rates)
    # The shock is at r = 0.69 at t = 0.1: beyond r = 0.75 the water is still at rest (so the
    # wall at r = 1 changed nothing, and neither do the 2D box's walls, 0.7 from the centre).
    reference = radial.radial_dam_break(CIRCULAR["h_in"], CIRCULAR["h_out"], CIRCULAR["r0"],
                                        scenes2d.CIRCULAR_RADIUS, 0.1, G)
    beyond = reference.r > 0.75
    assert np.max(np.abs(reference.h[beyond] - 1.0)) <= 1e-12 and np.max(np.abs(reference.hu[beyond])) <= 1e-12
    front = reference.r[np.nonzero(reference.h > 1.0 + 1e-6)[0].max()]
    assert 0.66 < front < 0.72 and reference.h[reference.r < 0.05].max() < 0.65  # the focused rarefaction


def test_the_reference_is_solved_once_per_parameters():
    radial.radial_dam_break.cache_clear()
    first = radial.radial_dam_break(2.0, 1.0, 0.3, 1.0, 0.02, G, 200)
    assert radial.radial_dam_break(2.0, 1.0, 0.3, 1.0, 0.02, G, 200) is first
    assert radial.radial_dam_break.cache_info().hits == 1
    assert not first.h.flags.writeable  # shared between the runs: read-only


# -- the circular dam break -------------------------------------------------------------------

def test_the_circular_dam_break_scene_interpolates_the_reference_radially():
    s = scene("circular-dam-break-2d")
    assert s.flat and not s.dry and {side.kind for side in s.boundaries} == {"wall"} and s.t_end == 0.1
    x, y = centres(s, 40)
    h, hu, hv = s.initial(x, y)
    assert np.array_equal(np.unique(h), [1.0, 2.0]) and np.all(hu == 0) and np.all(hv == 0)
    inside = np.hypot(x - 1, y - 1) < 0.3
    assert np.all(h[inside] == 2.0) and np.all(h[~inside] == 1.0)
    t, cells = 0.02, 200
    reference = radial.radial_dam_break(2.0, 1.0, 0.3, 1.0, t, G, cells)
    h, hu, hv = exact.circular_dam_break(x, y, t, radius=1.0, g=G, cells=cells, **CIRCULAR)
    r = np.hypot(x - 1, y - 1)
    np.testing.assert_allclose(h, np.interp(r, reference.r, reference.h), rtol=0, atol=0)
    np.testing.assert_allclose(np.hypot(hu, hv), np.abs(np.interp(r, reference.r, reference.hu)), rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(hu * (y - 1), hv * (x - 1), rtol=0, atol=1e-14)  # radial
    assert np.array_equal(h.reshape(40, 40), h.reshape(40, 40).T)
    assert np.all(hu * (x - 1) + hv * (y - 1) >= -1e-15)  # outwards (round-off ahead of the shock)


def test_the_circular_dam_break_is_symmetric_under_x_y_and_conserves_mass():
    # The reference is not needed here (exact=None saves solving it).
    s = replace(scene("circular-dam-break-2d"), exact=None)
    result = run_scene(s, n=32)
    h, hu, hv = as_grid(result)
    assert result.ok and result.t_reached == pytest.approx(0.1, rel=1e-15) and result.cost["steps"] > 10
    assert np.array_equal(h, h.T) and np.array_equal(hu, hv.T)
    assert np.array_equal(h, h[::-1, ::-1]) or np.max(np.abs(h - h[::-1, ::-1])) <= ROUND_OFF  # and the mirrors
    assert np.max(np.abs(hu)) > 0.2  # it moves
    assert abs(result.metrics["mass_balance"]) <= ROUND_OFF
    f = result.fields
    # Momentum: zero in total by symmetry (to round-off), not conserved (the walls push back).
    assert abs(np.sum(f.q)) <= ROUND_OFF * np.sum(np.abs(f.q))


@pytest.mark.slow
@pytest.mark.parametrize("scheme", ["hydrostatic-upwind", "hydrostatic-reconstruction"])
def test_the_circular_dam_break_converges_to_the_radial_reference(scheme):
    errors = []
    for n in (100, 200, 400):
        result = run(RunConfig(scene="circular-dam-break-2d", scheme=scheme, n=n), REG)
        assert result.ok and abs(result.metrics["mass_balance"]) <= ROUND_OFF
        h, hu, hv = as_grid(result)
        assert np.max(np.abs(h - h.T)) <= ROUND_OFF and np.max(np.abs(hu - hv.T)) <= ROUND_OFF
        errors.append(result.metrics["l1_h"])
    rates = eoc([100, 200, 400], errors)
    # Measured 6.56e-2, 3.89e-2, 2.19e-2 (EOC 0.75, 0.83).
    assert np.all(rates[1:] >= 0.7), (errors, rates)


@pytest.mark.slow
@pytest.mark.parametrize("scheme", ["hydrostatic-upwind", "hydrostatic-reconstruction"])
def test_thacker_2d_converges_at_first_order_and_stays_positive(scheme):
    errors = []
    levels = (50, 100, 200)
    for n in levels:
        result = run(RunConfig(scene="thacker-2d", scheme=scheme, n=n), REG)
        assert result.ok, result.reason
        assert np.min(result.fields.h) >= 0.0 and result.diagnostics["clamped_depths"] == 0
        assert abs(result.metrics["mass_balance"]) <= ROUND_OFF
        errors.append(result.metrics["l1_h"])
    rates = eoc(levels, errors)
    # Measured: hydrostatic upwind 1.62e-2, 7.23e-3, 3.33e-3 (EOC 1.16, 1.12); the hydrostatic
    # reconstruction 6.42e-2, 3.58e-2, 1.90e-2 (0.84, 0.92; 0.65 from n = 25 to 50).
    assert np.all(rates[1:] >= 0.8), (errors, rates)


# -- the hybrid scheme sph-wb on the 2D references (docs/numerics.md, section 19) --------------

def run_sph(scene_name, n, operator="sph", scene_=None, **config):
    """sph-wb on the n x n square lattice (cubic spline, h = dx); scene_ replaces the registered
    scene (e.g. without its reference)."""
    config = dict(n=n, operator=operator, **config)
    if scene_ is None:
        return run(RunConfig(scene=scene_name, scheme="sph-wb", **config), REG)
    return run_scene(scene_, scheme="sph-wb", **config)


def xy_swap(n):
    """The permutation of the x-major lattice (particle i n + j at (x_i, y_j)) under x <-> y."""
    i, j = np.divmod(np.arange(n * n), n)
    return j * n + i


def xy_asymmetry(result, n):
    """max |h - h(swap)| / max h and max |hu - hv(swap)| / max |hu| of a run on the square lattice."""
    f = result.fields
    swap = xy_swap(n)
    assert np.array_equal(f.positions[swap], f.positions[:, ::-1])
    return (np.abs(f.h - f.h[swap]).max() / f.h.max(), np.abs(f.q - f.hv[swap]).max() / np.abs(f.q).max())


def test_sph_wb_on_the_circular_dam_break_is_symmetric_under_x_y_and_conserves_mass():
    # The default 2D particle loop (flat, wet, walls); the reference is not needed (exact=None).
    n = 24
    result = run_sph("circular-dam-break-2d", n, scene_=replace(scene("circular-dam-break-2d"), exact=None))
    assert result.ok and result.t_reached == pytest.approx(0.1, rel=1e-15) and result.cost["steps"] > 10
    h_asym, q_asym = xy_asymmetry(result, n)
    assert h_asym <= 1e-14 and q_asym <= 1e-14, (h_asym, q_asym)  # measured 1.8e-16, 9.1e-16 at n = 50
    assert np.max(np.abs(result.fields.q)) > 0.1  # it moves
    assert abs(result.metrics["mass_balance"]) <= ROUND_OFF


@pytest.mark.slow
def test_sph_wb_converges_to_the_radial_reference_with_the_consistent_operator():
    """EOC >= 0.7 in L1(h) with the consistent operator; the raw SPH operator's gradient is 1.3 %
    off on the lattice at h = dx (its consistency defect), which holds its EOC below 0.7."""
    errors = {}
    for operator, levels in (("consistent", (50, 100, 200)), ("sph", (100, 200))):
        for n in levels:
            result = run_sph("circular-dam-break-2d", n, operator)
            assert result.ok and abs(result.metrics["mass_balance"]) <= ROUND_OFF
            asymmetry = xy_asymmetry(result, n)
            # Measured at n = 50: sph 1.8e-16, 9.1e-16; consistent (its least-norm solve is not
            # symmetric to the bit) 5.9e-15, 4.6e-14.
            assert max(asymmetry) <= (1e-14 if operator == "sph" else 1e-12), (operator, n, asymmetry)
            errors[operator, n] = result.metrics["l1_h"]
            defect = result.diagnostics["consistency_defect"]
            assert (defect <= 1e-12) if operator == "consistent" else (0.01 <= defect <= 0.02), defect
    rates = eoc([50, 100, 200], [errors["consistent", n] for n in (50, 100, 200)])
    # Measured: consistent 0.1199, 0.0758, 0.0456 (EOC 0.66, 0.73); sph 0.1246, 0.0808, 0.0506,
    # 0.0315 at n = 50 ... 400 (EOC 0.62, 0.67, 0.68).
    assert rates[2] >= 0.7, (errors, rates)
    assert errors["consistent", 200] < errors["sph", 200]
    assert eoc([100, 200], [errors["sph", 100], errors["sph", 200]])[1] < 0.7


@pytest.mark.slow
def test_sph_wb_on_thacker_2d_converges_at_first_order_with_the_consistent_operator_and_stays_positive():
    """EOC >= 0.8 in L1(h), h >= 0 throughout (a depth below -1e-13 scale fails a run; none was
    clamped), mass to round-off; with the raw SPH operator the EOC falls to 0.46 from 100 to 200
    (its 1.3 % consistency defect: the error stalls near 1e-2)."""
    errors = {}
    for operator, levels in (("consistent", (50, 100, 200)), ("sph", (100, 200))):
        for n in levels:
            result = run_sph("thacker-2d", n, operator)
            assert result.ok, result.reason
            assert np.min(result.fields.h) >= 0.0 and result.diagnostics["clamped_depths"] == 0
            assert abs(result.metrics["mass_balance"]) <= ROUND_OFF
            errors[operator, n] = result.metrics["l1_h"]
    rates = eoc([50, 100, 200], [errors["consistent", n] for n in (50, 100, 200)])
    # Measured: consistent 5.68e-2, 2.42e-2, 1.08e-2, 4.65e-3 at n = 25 ... 200 (EOC 1.23, 1.16,
    # 1.22); sph 5.90e-2, 2.86e-2, 1.63e-2, 1.19e-2 (EOC 1.05, 0.81, 0.46).
    assert np.all(rates[1:] >= 0.8), (errors, rates)
    assert eoc([100, 200], [errors["sph", 100], errors["sph", 200]])[1] < 0.6


# -- the studies -------------------------------------------------------------------------------

ROOT = Path(__file__).resolve().parents[1]


SPH_LEVELS = {"thacker_2d.toml": {"sph": [25, 50, 100, 200], "consistent": [25, 50, 100, 200]},
              "circular_dam_break_2d.toml": {"sph": [50, 100, 200, 400], "consistent": [50, 100, 200]}}


@pytest.mark.parametrize("study, scene_name, levels", [("thacker_2d.toml", "thacker-2d", [25, 50, 100, 200]),
                                                        ("circular_dam_break_2d.toml", "circular-dam-break-2d",
                                                         [50, 100, 200, 400, 800])])
def test_the_2d_reference_studies_sweep_n_for_both_fv_schemes_and_sph_wb(study, scene_name, levels):
    loaded = load_study(ROOT / "studies" / study)
    fv = {(c.scheme, c.n) for c in loaded.runs if c.scheme != "sph-wb"}
    sph = {(c.operator, c.n) for c in loaded.runs if c.scheme == "sph-wb"}
    assert {c.scene for c in loaded.runs} == {scene_name} and {c.flux for c in loaded.runs} == {"hll"}
    assert fv == {(s, n) for s in ("hydrostatic-upwind", "hydrostatic-reconstruction") for n in levels}
    assert sph == {(op, n) for op, ns in SPH_LEVELS[study].items() for n in ns}
    assert all((c.kernel, c.h_ratio, c.layout) == ("cubic-spline", 1.0, "uniform")
               for c in loaded.runs if c.scheme == "sph-wb")
    for config in loaded.runs:
        if config.n == min(levels[0], *SPH_LEVELS[study]["sph"]):
            config.resolve(REG)  # every name is valid (resolving checks the initial state on the n grid)


def test_the_converge_command_tabulates_a_2d_scene(tmp_path, capsys):
    # Thacker's bowl for a fifth of a period on 10 and 20 cells: the table has the 2D case.
    study = tmp_path / "small.toml"
    study.write_text('name = "small"\n[defaults]\nscene = "thacker-2d"\nscheme = "hydrostatic-upwind"\n'
                     't_end = 0.9\n[[sweep]]\nn = [10, 20]\n')
    assert main(["converge", str(study), "-j", "1", "-q", "--no-store", "--format", "csv"]) == 0
    table = pd.read_csv(io.StringIO(capsys.readouterr().out))
    l1_h = table[(table["variable"] == "h") & (table["norm"] == "l1")]
    assert set(table["case"]) == {"thacker-2d"} and list(l1_h["n"]) == [10, 20]
    assert l1_h["error"].iloc[1] < l1_h["error"].iloc[0] and np.isfinite(l1_h["eoc"].iloc[1])
