"""Exact (round-off) conservation of mass on closed domains and of momentum over flat bottoms."""

import numpy as np
import pytest

from swebench.core.config import RunConfig
from swebench.runner.run import run

TOL = 1e-12  # relative to the initial total; the loops add up O(n) terms per step for 100 steps

LAYOUTS = [dict(), dict(layout="jittered", jitter=0.3, seed=1)]
SCHEMES = [dict(scheme="sph-wb", **layout) for layout in LAYOUTS] + [dict(scheme="hydrostatic-upwind")]


def totals(registry, **config):
    scene = registry.get("scene", config["scene"]).obj
    result = run(RunConfig(n=100, steps=100, **config), registry)
    assert result.ok, result.reason
    f = result.fields
    h0, q0, _ = scene.initial_state(f.x)
    return (np.sum(f.volume * h0), np.sum(f.volume * f.h)), (np.sum(f.volume * q0), np.sum(f.volume * f.q))


@pytest.mark.parametrize("config", SCHEMES, ids=["sph-uniform", "sph-jittered", "fv"])
@pytest.mark.parametrize("scene", ["flat-closed", "closed-bump", "flat-periodic", "raised-periodic", "lake-emerged"])
def test_mass_is_conserved_on_closed_domains(registry, scene, config):
    (m0, m1), _ = totals(registry, scene=scene, **config)
    assert abs(m1 - m0) <= TOL * m0


@pytest.mark.parametrize("config", SCHEMES, ids=["sph-uniform", "sph-jittered", "fv"])
@pytest.mark.parametrize("scene", ["flat-periodic", "raised-periodic"])
def test_momentum_is_conserved_over_flat_bottoms(registry, scene, config):
    # raised-periodic has Z = 0.5: X varies with h, so the source terms do not vanish
    # pointwise; the conservative fix makes their sum vanish exactly.
    _, (p0, p1) = totals(registry, scene=scene, **config)
    assert abs(p1 - p0) <= TOL * abs(p0)


def test_naive_source_does_not_conserve_momentum_on_irregular_particles(registry):
    _, (p0, p1) = totals(registry, scene="raised-periodic", scheme="sph-wb", source="naive-sph",
                         layout="jittered", jitter=0.3, seed=1)
    assert abs(p1 - p0) > 1e-3 * abs(p0)
