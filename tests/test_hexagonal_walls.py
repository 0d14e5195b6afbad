"""The hexagonal lattice with mirrored edges through its particles (particles2d.hexagonal_wall_lattice;
docs/numerics.md, section 19, "The hexagonal lattice with the raw SPH operator"): the ghosts
continue the lattice, so the raw SPH sums close at every real particle and the lakes stay at
rest with ``operator = "sph"``; the particles on the edges weigh V in the sums and own V/2
(V/4 at a corner) of the box, and mass in those shares is conserved.

The default runs share one compiled 2D loop (HLL, upwind, Euler, no dry areas, 12 neighbours
per particle: NB_WIDTH = 12) with tests/test_sph2d.py's hexagonal test; every other
combination (dry areas, the other kernels and fluxes) is ``slow``."""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest

from swebench.core.config import RunConfig
from swebench.core.geometry import Domain
from swebench.core.registry import load_registry
from swebench.core.scene import Boundary
from swebench.engine import particles2d as p2
from swebench.engine.particles import operator_defects
from swebench.engine.particles2d_run import simulate_particles_2d
from swebench.runner.run import run

REG = load_registry()
KERNELS_2D = sorted(e.name for e in REG.entries("kernel") if 2 in e.obj.normalisation)
BOX = Domain((0.0, 0.0), (1.0, 0.6))
WALLS = dict(left="wall", right="wall", bottom="wall", top="wall")
EDGE_SETS = {"walls": WALLS, "periodic-x": dict(left="periodic", right="periodic", bottom="wall", top="inflow"),
             "periodic-y": dict(left="wall", right="outflow", bottom="periodic", top="periodic")}
ROUND_OFF = 1e-12


def real_mask(ghosted):
    mask = np.zeros(ghosted.positions.shape[0], dtype=bool)
    mask[ghosted.real] = True
    return mask


def at_rest(result, level=0.5):
    """max |hu|, |hv| and |h - max(level - Z, 0)| of a run's final fields."""
    f = result.fields
    return max(np.abs(f.q).max(), np.abs(f.hv).max()), np.abs(f.h - np.maximum(level - f.z, 0.0)).max()


# -- the set-up (no loop) ----------------------------------------------------------------------

@pytest.mark.parametrize("edges", list(EDGE_SETS.values()), ids=list(EDGE_SETS))
def test_the_raw_sph_sums_close_at_every_real_particle(edges):
    """Closure max_i |Σ_j ω_j ∇W_ij| / Σ_j |ω_j ∇W_ij| at round-off (measured <= 1.1e-15) for
    every 2D kernel at h = Δx and 1.5Δx, and every real particle has the interior's number of
    neighbours; the previous set (rows a quarter spacing in from the edges) does not close
    (measured 0.14 with four walls, 4.2e-3 and 6.9e-2 with the mixed edges at h = Δx)."""
    for kernel, h_ratio in itertools.product(KERNELS_2D, (1.0, 1.5)):
        ghosted, pairs, _ = p2.setup(BOX, edges, 12, REG.get("kernel", kernel).obj, h_ratio, "hexagonal", name=kernel)
        closure, _ = operator_defects(ghosted.volume, pairs.geometry, pairs.c_left, pairs.c_right, real_mask(ghosted))
        counts = np.bincount(np.concatenate((pairs.left, pairs.right)), minlength=ghosted.volume.size)[ghosted.real]
        assert closure <= 1e-14 and counts.min() == counts.max(), (kernel, h_ratio, closure)
    kernel = REG.get("kernel", "cubic-spline").obj
    old = p2.lattice(BOX, 12, "hexagonal", periodic=p2.periodic_axes(edges))
    ghosted = p2.with_ghosts(old, BOX, edges, kernel.support * old.spacing)
    pairs = p2.build_pairs(ghosted, p2.kernel_derivative(kernel, old.spacing), kernel.support * old.spacing)
    assert operator_defects(ghosted.volume, pairs.geometry, pairs.c_left, pairs.c_right, real_mask(ghosted))[0] > 1e-3


@pytest.mark.parametrize("edges", list(EDGE_SETS.values()), ids=list(EDGE_SETS))
def test_edge_particles_own_half_their_cell_and_weigh_all_of_it(edges):
    """Shares V, V/2 on a mirrored edge, V/4 at a corner, adding up to the area to round-off;
    weights V; the ghosts are the images of the particles strictly inside (none on a real one)."""
    particles = p2.run_lattice(BOX, 12, "hexagonal", 0.0, 0, edges)
    assert isinstance(particles, p2.WallLattice)
    periodic = p2.periodic_axes(edges)
    cell = particles.weight[0]
    row_spacing = np.diff(np.unique(particles.positions[:, 1])).min()  # the rows run along x, the long side
    assert np.all(particles.weight == cell) and cell == pytest.approx(particles.spacing * row_spacing, rel=1e-12)
    assert abs(particles.volume.sum() - 0.6) <= 1e-15
    on_edge = [np.zeros(particles.volume.size, dtype=bool) if periodic[k] else
               (particles.positions[:, k] == BOX.lower[k]) | (particles.positions[:, k] == BOX.upper[k])
               for k in range(2)]
    halves = on_edge[0].astype(int) + on_edge[1]
    assert np.array_equal(particles.volume, cell * 0.5**halves) and halves.max() == (1 if any(periodic) else 2)
    assert np.all((particles.positions >= BOX.lower) & (particles.positions <= BOX.upper))
    ghosted = p2.with_ghosts(particles, BOX, edges, 2.0 * particles.spacing)
    real, ghosts = ghosted.positions[ghosted.real], ghosted.positions[ghosted.ghost]
    nearest = np.min(np.linalg.norm(ghosts[:, None, :] - real[None, :, :], axis=2))
    assert nearest >= 0.99 * particles.spacing and np.all(ghosted.volume == cell)


def test_the_other_sets_are_those_of_lattice():
    """Jittered, fully periodic and square sets are :func:`lattice`'s, to the bit."""
    periodic = dict(left="periodic", right="periodic", bottom="periodic", top="periodic")
    for layout, jitter, edges in (("hexagonal", 0.2, WALLS), ("hexagonal", 0.0, periodic), ("square", 0.0, WALLS),
                                  ("square", 0.3, EDGE_SETS["periodic-y"])):
        ours = p2.run_lattice(BOX, 12, layout, jitter, 1, edges)
        theirs = p2.lattice(BOX, 12, layout, jitter, 1, p2.periodic_axes(edges))
        assert not isinstance(ours, p2.WallLattice)
        assert np.array_equal(ours.positions, theirs.positions) and np.array_equal(ours.volume, theirs.volume)


# -- runs --------------------------------------------------------------------------------------

def test_the_immersed_lake_stays_at_rest_with_the_raw_sph_operator():
    """16 x 16, h = Δx, cubic spline, HLL, 1000 steps: round-off (measured |(hu, hv)| 5.7e-16;
    3e-6 - 1.7e-2 on the previous set), X-bar within 1 of its neighbours' range (previously ~1e7)."""
    result = run(RunConfig(scene="lake-immersed-2d", scheme="sph-wb", n=16, steps=1000, layout="hexagonal"), REG)
    speed, level = at_rest(result)
    assert result.status == "ok" and speed <= ROUND_OFF and level <= ROUND_OFF
    assert result.diagnostics["closure_defect"] <= 1e-14 and result.diagnostics["xbar_max_excursion"] <= 1.0
    assert abs(result.metrics["mass_balance"]) <= 1e-14
    assert abs(result.fields.volume.sum() - 1.0) <= 1e-15  # the fields' volumes are the shares


def closed_oblique_dam_break(edges):
    scene = REG.get("scene", "oblique-riemann-2d").obj
    boundaries = {name: Boundary(kind) for name, kind in edges.items()}
    return dataclasses.replace(scene, name="oblique-riemann-closed-2d", exact=None, **boundaries)


@pytest.mark.parametrize("edges", [WALLS, dict(left="periodic", right="periodic", bottom="wall", top="wall")],
                         ids=["closed", "periodic-x"])
def test_mass_in_the_shares_is_conserved_and_wall_particles_keep_no_normal_momentum(edges):
    """The oblique dam break in a box with walls (and with periodic x): Σ q_i h_i to round-off
    (measured 1e-16 relative), what the pair sums count as crossing the edges is round-off,
    and the particles on a wall keep (hu, hv)·n at round-off of max |(hu, hv)|."""
    scene = closed_oblique_dam_break(edges)
    config = RunConfig(scene="oblique-riemann-2d", scheme="sph-wb", n=16, layout="hexagonal").resolve(REG)
    result = simulate_particles_2d(config, scene, REG)
    f = result.fields
    mass0 = np.sum(f.volume * scene.initial_state(*f.positions.T)[0])
    assert result.status == "ok" and result.t_reached == pytest.approx(0.02)
    assert abs(np.sum(f.volume * f.h) - mass0) <= 1e-14 * mass0 and abs(result.metrics["mass_balance"]) <= 1e-14
    scale = np.hypot(f.q, f.hv).max()
    assert scale > 0.1  # the waves have reached the walls
    for k, momentum in enumerate((f.q, f.hv)):
        if edges[("left", "bottom")[k]] == "wall":
            wall = (f.positions[:, k] == 0.0) | (f.positions[:, k] == 1.0)
            assert wall.any() and np.abs(momentum[wall]).max() <= 1e-13 * scale


@pytest.mark.slow
@pytest.mark.parametrize("flux", sorted(REG.names("flux")))
def test_both_lakes_stay_at_rest_with_the_raw_sph_operator_for_every_kernel(flux):
    """16 x 16, h = Δx, 1000 steps (measured |(hu, hv)| <= 1.2e-15, |h + Z - H| <= 5.6e-16). The
    island needs the upwind average's tie rule (the drier side at a round-off mass flux; with the
    sign alone it left rest on this set: 8.2e-5, HLL, cubic spline; section 19)."""
    for kernel, scene in itertools.product(KERNELS_2D, ("lake-immersed-2d", "lake-island-2d")):
        result = run(RunConfig(scene=scene, scheme="sph-wb", n=16, steps=1000, layout="hexagonal", kernel=kernel,
                               flux=flux), REG)
        speed, level = at_rest(result)
        print(flux, scene, kernel, f"{speed:.2g} {level:.2g}")
        assert result.status == "ok" and speed <= ROUND_OFF and level <= ROUND_OFF, (scene, kernel, speed, level)
        assert abs(result.metrics["mass_balance"]) <= ROUND_OFF


@pytest.mark.slow
@pytest.mark.parametrize("scene", ["lake-immersed-2d", "lake-island-2d"])
def test_both_lakes_stay_at_rest_with_the_consistent_operator(scene):
    """16 x 16, h = 1.5Δx, HLL, cubic spline, 1000 steps (measured |(hu, hv)| 7.2e-16 and 6.2e-16).
    The island needs the upwind average's tie rule (with the sign alone: 4.6e-2)."""
    result = run(RunConfig(scene=scene, scheme="sph-wb", n=16, steps=1000, layout="hexagonal", operator="consistent",
                           h_ratio=1.5), REG)
    speed, level = at_rest(result)
    print(scene, f"{speed:.2g} {level:.2g}")
    assert result.status == "ok" and result.diagnostics["closure_defect"] <= 1e-12
    assert speed <= ROUND_OFF and level <= ROUND_OFF and abs(result.metrics["mass_balance"]) <= ROUND_OFF
