"""The time loop's memory estimate (swebench.engine.memory) against the arrays the loops are
actually given: MUSCL and multi-stage arrays in 1D, 2D cells, 2D particle sets."""

import importlib.util

import pytest

from swebench.core.config import RunConfig
from swebench.core.geometry import Domain
from swebench.engine import memory
from swebench.engine import particles2d as p2
from swebench.runner.run import estimate_loop_bytes, run

WALLS = dict(left="wall", right="wall", bottom="wall", top="wall")


# The 2D cells by default (test_cells2d compiles that loop); MUSCL-SPH, MUSCL cells and the
# other cases with -m slow (the 5-minute budget).
@pytest.mark.parametrize("choices", [
    pytest.param(dict(scene="simple-wave", scheme="sph-wb", reconstruction="mc", integrator="ssp-rk2"),  # MUSCL-SPH
                 marks=pytest.mark.slow),
    pytest.param(dict(scene="lake-immersed", scheme="hydrostatic-reconstruction", reconstruction="mc",
                      integrator="ssp-rk2"), marks=pytest.mark.slow),
    dict(scene="leveque-hump-2d", scheme="hydrostatic-upwind", n=20),
    pytest.param(dict(scene="goutal-tf", scheme="sph-wb", layout="jittered", jitter=0.3, h_ratio=1.5,
                      reconstruction="mc", integrator="ssp-rk2"), marks=pytest.mark.slow),
    pytest.param(dict(scene="leveque-hump-2d", scheme="hydrostatic-reconstruction", n=30, integrator="ssp-rk2"),
                 marks=pytest.mark.slow),
])
def test_the_estimate_is_within_5_percent_of_the_nbytes_of_the_loops_arguments(registry, choices):
    # memory_mb is the sum of the nbytes of every array handed to the compiled loop.
    config = RunConfig(**{"n": 200, "steps": 2, **choices})
    result = run(config, registry)
    assert estimate_loop_bytes(config, registry) / 2**20 == pytest.approx(result.cost["memory_mb"], rel=0.05)


@pytest.mark.parametrize("layout, jitter, extent, h_ratio", [
    ("square", 0.0, (1.0, 1.0), 1.5),
    ("square", 0.3, (2.0, 1.0), 1.0),
    ("hexagonal", 0.0, (2.0, 1.0), 1.5),
])
def test_the_2d_particle_counts_are_those_of_the_set_up(registry, layout, jitter, extent, h_ratio):
    # Pairs and neighbour entries (the bulk of the bytes) within 3 %, the ghosts within 5 %
    # (exact on the square lattice), and the bytes of the 2D particle loop within 5 %.
    kernel = registry.get("kernel", "cubic-spline").obj
    box = Domain((0.0, 0.0), extent)
    ghosted, pairs, _ = p2.setup(box, WALLS, 60, kernel, h_ratio, layout=layout, jitter=jitter, name="cubic-spline")
    real = ghosted.real.stop
    measured = memory.ParticleCounts2D.measured(real, ghosted.positions.shape[0], pairs.left, pairs.right)
    estimate = memory.ParticleCounts2D.estimate(extent, 60, kernel.support * h_ratio, layout, jitter)
    assert estimate.real == measured.real
    assert estimate.pairs == pytest.approx(measured.pairs, rel=0.03)
    assert estimate.entries == pytest.approx(measured.entries, rel=0.03)
    assert estimate.ghosts == pytest.approx(measured.ghosts, rel=0.05)
    if layout == "square" and not jitter:
        assert estimate.ghosts == measured.ghosts and estimate.entries == measured.entries
    assert memory.particle_bytes_2d(estimate) == pytest.approx(memory.particle_bytes_2d(measured), rel=0.05)


@pytest.mark.skipif(importlib.util.find_spec("swebench.engine.particles2d_run") is None,
                    reason="the 2D particle loop (sph-wb on 2D scenes) is not on this branch")
def test_the_2d_particle_estimate_is_within_5_percent_of_the_2d_loops_arguments(registry):
    config = RunConfig(scene="lake-immersed-2d", scheme="sph-wb", n=30, steps=2)
    result = run(config, registry)
    assert estimate_loop_bytes(config, registry) / 2**20 == pytest.approx(result.cost["memory_mb"], rel=0.05)


def test_a_2d_run_is_refused_by_its_2d_estimate_not_the_1d_one(registry, monkeypatch):
    # n = 3000 is 3000 x 1500 cells (the 1D estimate would count 3000): 2 x 23 x 8 bytes each.
    from swebench.core.errors import ConfigError

    monkeypatch.setattr(memory, "available_bytes", lambda: 1000 * 2**20)
    assert memory.loop_bytes("cells", 3000, extent=(25.0,)) < 2**20
    with pytest.raises(ConfigError, match=r"n = 3000 needs about 1,582 MB .* more than the 1,000 MB"):
        run(RunConfig(scene="leveque-hump-2d", scheme="hydrostatic-upwind", n=3000, steps=1), registry)
