"""Renormalised kernel weights (run key ``renormalise``): exact for linear functions, the
lake at rest kept, conservation lost on irregular particles, and no cure for SPH's
consistency defect on jittered particles (spec sections 2 and 4)."""

import numpy as np
import pytest

from swebench.core.config import RunConfig
from swebench.engine import simulate
from swebench.engine.particles import build_pairs, lattice, renormalised, with_ghosts
from swebench.core.errors import ConfigError
from swebench.runner.run import run

from test_well_balanced import JITTERED, ROUND_OFF, drier_than_its_neighbours, lake_deviation


def _dam_break_pairs(registry, kernel, h_ratio, layout, jitter):
    scene = registry.get("scene", "dam-break").obj
    k = registry.get("kernel", kernel).obj
    particles = lattice(scene, 100, layout, jitter, 1)
    h = h_ratio * particles.spacing
    ghosted = with_ghosts(particles, scene, k.support * h)
    return ghosted, build_pairs(ghosted, simulate.kernel_derivative(k, h, 1, True), k.support * h)


def _b(ghosted, pairs):
    """B_i = sum_j w_j (x_j - x_i) W'_ij at every particle, from the 1D weights and positions."""
    x = ghosted.x
    gap = x[pairs.right] - x[pairs.left]
    b = np.zeros(x.size)
    np.add.at(b, pairs.left, pairs.w_left * gap)
    np.add.at(b, pairs.right, -pairs.w_right * gap)
    return b


def _moment(registry, kernel, h_ratio, layout, jitter, renormalise):
    """B_i - 1 at every real particle of the dam break."""
    ghosted, pairs = _dam_break_pairs(registry, kernel, h_ratio, layout, jitter)
    if renormalise:
        pairs = renormalised(pairs, ghosted)
    return _b(ghosted, pairs)[ghosted.real] - 1.0


def test_renormalised_1d_weights_are_the_weights_divided_by_b(registry):
    # B_i is computed from the pair coefficients and distances (sum_j c_ij r_ij); in 1D that is
    # the old sum of w_j (x_j - x_i) W'_ij to the bit, and the pairs keep their geometry.
    ghosted, pairs = _dam_break_pairs(registry, "cubic-spline", 1.5, "jittered", 0.3)
    scaled = renormalised(pairs, ghosted)
    factor = np.ones(ghosted.x.size)
    factor[ghosted.real] = _b(ghosted, pairs)[ghosted.real]
    assert np.array_equal(scaled.w_left, pairs.w_left / factor[pairs.left])
    assert np.array_equal(scaled.w_right, pairs.w_right / factor[pairs.right])
    assert scaled.geometry is pairs.geometry


@pytest.mark.parametrize("kernel, h_ratio", [("cubic-spline", 1.5), ("wendland-talk", 2.0), ("gaussian", 1.5)])
@pytest.mark.parametrize("layout, jitter", [("uniform", 0.0), ("jittered", 0.3)])
def test_renormalised_weights_differentiate_linear_functions_exactly(registry, kernel, h_ratio, layout, jitter):
    assert np.abs(_moment(registry, kernel, h_ratio, layout, jitter, True)).max() < 1e-13
    # Measured without: 1.2 % (cubic, h = 1.5 dx) ... 0.02 % (Gaussian) on the lattice, 18 % jittered.
    assert np.abs(_moment(registry, kernel, h_ratio, layout, jitter, False)).max() > 1e-4


def test_renormalised_scheme_keeps_the_lake_at_rest(registry):
    q_max, surface = lake_deviation(registry, scene="lake-emerged", scheme="sph-wb", n=80, h_ratio=1.5,
                                    renormalise=True)
    assert q_max < ROUND_OFF and surface < ROUND_OFF
    # On the jittered lake, every particle after one step but the wall particle, drier than all
    # its neighbours (test_well_balanced.py: the upwind tie rule's D_i = 0 where s_i != 0).
    first = run(RunConfig(steps=1, renormalise=True, **JITTERED), registry)
    others = ~drier_than_its_neighbours(first, "cubic-spline")
    assert np.abs(first.fields.q)[others].max() < ROUND_OFF
    assert np.abs(first.fields.h + first.fields.z - 1.0)[others].max() < ROUND_OFF


def test_renormalisation_loses_conservation_on_jittered_particles(registry):
    config = dict(scene="dam-break", scheme="sph-wb", n=200, h_ratio=1.5, layout="jittered", jitter=0.1)
    assert abs(run(RunConfig(**config), registry).metrics["mass_balance"]) < 1e-12
    assert abs(run(RunConfig(renormalise=True, **config), registry).metrics["mass_balance"]) > 1e-8


def test_uniform_weights_change_no_steady_state(registry):
    # On a lattice B_i is the same at every particle (1.012 for the cubic spline at h = 1.5 dx),
    # which only rescales time: the steady state is the same.
    config = dict(scene="goutal-sf", scheme="sph-wb", n=100, h_ratio=1.5, steady_tol=1e-9)
    plain = run(RunConfig(**config), registry)
    scaled = run(RunConfig(renormalise=True, **config), registry)
    assert np.abs(plain.fields.q - scaled.fields.q).max() < 1e-7
    assert plain.metrics["l2dx_q"] == pytest.approx(scaled.metrics["l2dx_q"], rel=1e-5)


def test_jittered_dam_break_does_not_converge_with_or_without_renormalisation(registry):
    # The strong-form flux sum of a constant is 2 F sum_j w_j W'_ij = O(jitter / dx) on irregular
    # particles, so refining does not help. Measured L1(h) at N = 100 / 800, jitter 10 %, cubic
    # h = 1.5 dx: 0.204 / 0.428 plain, 0.209 / 0.438 renormalised.
    for renormalise in (False, True):
        errors = [run(RunConfig(scene="dam-break", scheme="sph-wb", n=n, h_ratio=1.5, layout="jittered", jitter=0.1,
                                renormalise=renormalise), registry).metrics["l1_h"] for n in (100, 800)]
        assert errors[1] > 1.5 * errors[0]


def test_renormalise_is_checked(registry):
    with pytest.raises(ConfigError, match="works on cells"):
        RunConfig(scene="dam-break", scheme="hydrostatic-upwind", n=50, renormalise=True).resolve(registry)
    with pytest.raises(ConfigError, match="renormalise"):
        RunConfig.from_dict(dict(scene="dam-break", scheme="sph-wb", n=50, renormalise="yes"))
