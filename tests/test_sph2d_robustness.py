"""Robustness of sph-wb on irregular 2D particle sets: the causes of the two departures from the
lake at rest in docs/numerics.md, section 19 ("What breaks the lake at rest on irregular sets").

(a) The ±30 % jittered island with the consistent operator: at rest f_h = ±round-off, so the
    upwind pair average takes either side's X; where it takes the wetter side of a shoreline
    pair, the near-dry particle's momentum is coupled X_ij / X_i times more strongly than the
    time step allows for, and round-off grows exponentially (a factor ~2.8 per step) until it
    saturates. Shown with two pair averages that differ from ``upwind`` only at rest (the drier
    side keeps every set at rest; no CFL number does).
(b) The hexagonal lattice with the raw SPH operator at h = dx, its rows a quarter spacing in
    from the walls (the set runs used before their walls passed through particles): not a
    time-step instability (smaller steps do not remove it) but round-off amplified by X-bar ~ 1e7
    where the kernel sums do not close (near mirrored walls) and X is nearly flat.

Every test compiles a loop combination of its own (dry areas, experimental averages): ``slow``."""

from __future__ import annotations

import numpy as np
import pytest

from swebench.core.config import RunConfig
from swebench.core.registry import load_registry
from swebench.engine import particles2d
from swebench.engine.particles2d_run import simulate_particles_2d
from swebench.runner.run import run

ROUND_OFF = 1e-12
JITTERED_ISLAND = dict(scene="lake-island-2d", scheme="sph-wb", n=16, steps=1000, layout="jittered", jitter=0.3,
                       operator="consistent", h_ratio=1.5)


def upwind_drier_at_rest(f_h, x_l, H_l, x_r, H_r):
    """``upwind``, except that a mass flux at round-off (|f_h| <= 1e-13) takes the drier side."""
    if abs(f_h) <= 1e-13:
        if x_l <= x_r:
            return x_l, (H_l if x_l > 0.0 else H_r)
        return x_r, (H_r if x_r > 0.0 else H_l)
    if f_h > 0.0:
        return x_l, (H_l if x_l > 0.0 else H_r)
    return x_r, (H_r if x_r > 0.0 else H_l)


def upwind_wetter_at_rest(f_h, x_l, H_l, x_r, H_r):
    """``upwind``, except that a mass flux at round-off (|f_h| <= 1e-13) takes the wetter side."""
    if abs(f_h) <= 1e-13:
        if x_l >= x_r:
            return x_l, (H_l if x_l > 0.0 else H_r)
        return x_r, (H_r if x_r > 0.0 else H_l)
    if f_h > 0.0:
        return x_l, (H_l if x_l > 0.0 else H_r)
    return x_r, (H_r if x_r > 0.0 else H_l)


def at_rest(result, level=0.5):
    """max |(hu, hv)| and max |h - max(level - Z, 0)| of a run's final fields."""
    f = result.fields
    return np.hypot(f.q, f.hv).max(), np.abs(f.h - np.maximum(level - f.z, 0.0)).max()


def jittered_island_at_rest(registry, seed, pair_average="upwind", cfl=0.45):
    result = run(RunConfig(pair_average=pair_average, cfl=cfl, seed=seed, **JITTERED_ISLAND), registry)
    assert result.status == "ok" and abs(result.metrics["mass_balance"]) <= ROUND_OFF
    return at_rest(result)


@pytest.mark.slow
def test_the_jittered_island_breaks_rest_where_the_upwind_average_takes_the_wetter_side_at_rest():
    """Four jittered sets (seeds 0-3): the upwind average leaves rest on two of them; taking the
    drier side of a pair whose mass flux is round-off keeps all four at rest, taking the wetter
    side breaks rest as the upwind average does."""
    registry = load_registry()
    for name, func in (("upwind-drier-at-rest", upwind_drier_at_rest), ("upwind-wetter-at-rest", upwind_wetter_at_rest)):
        registry.add_average(name, func, role="pair", reference="an experiment of this test", upwind=True)
    upwind = [jittered_island_at_rest(registry, seed) for seed in range(4)]
    drier = [jittered_island_at_rest(registry, seed, "upwind-drier-at-rest") for seed in range(4)]
    wetter = jittered_island_at_rest(registry, 0, "upwind-wetter-at-rest")
    # Measured max |(hu, hv)|: upwind 5.4e-2, 4.2e-16, 8.1e-6, 5.8e-16; drier side <= 1.0e-15;
    # wetter side (seed 0) 6.3e-2.
    assert all(max(m) <= ROUND_OFF for m in drier), drier
    assert upwind[0][0] >= 1e-3 and upwind[2][0] >= 1e-6 and wetter[0] >= 1e-3, (upwind, wetter)


@pytest.mark.slow
def test_a_smaller_time_step_does_not_keep_every_jittered_island_at_rest():
    """The growth is a time-step instability of a near-dry particle coupled to a wetter one, but
    no CFL number is safe for every set: CFL 0.35 keeps seed 0 at rest (0.4 does not), while
    seed 2 leaves rest at 0.35 too."""
    registry = load_registry()
    assert max(jittered_island_at_rest(registry, 0, cfl=0.35)) <= ROUND_OFF  # measured 6.5e-16
    assert jittered_island_at_rest(registry, 0, cfl=0.4)[0] >= 1e-3  # measured 5.5e-2
    assert jittered_island_at_rest(registry, 2, cfl=0.35)[0] >= 1e-6  # measured 2.3e-5


@pytest.mark.slow
def test_the_hexagonal_lattice_with_the_sph_operator_is_not_a_time_step_instability():
    """h = dx, no correction, on the hexagonal lattice whose rows are a quarter spacing in from
    the walls (``particles2d.lattice``; runs now put particles on the walls instead, whose ghosts
    continue the lattice: tests/test_hexagonal_walls.py): the closure defect is 0.14 near the
    mirrored walls, X-bar leaves its neighbours' range by ~1e7, and over the same time (t ~ 9.6)
    a step 2.25 times smaller leaves |(hu, hv)| far above round-off (measured 2.9e-4 at CFL 0.45,
    2.6e-5 at CFL 0.2)."""
    registry = load_registry()
    scene = registry.get("scene", "lake-immersed-2d").obj
    quarter_in = particles2d.lattice(scene.domain, 16, "hexagonal")
    for cfl, steps in ((0.45, 1000), (0.2, 2250)):
        config = RunConfig(scene="lake-immersed-2d", scheme="sph-wb", n=16, layout="hexagonal", cfl=cfl,
                           steps=steps).resolve(registry)
        result = simulate_particles_2d(config, scene, registry, particles=quarter_in)
        assert result.status == "ok" and result.t_reached == pytest.approx(9.65, abs=0.1)
        assert result.diagnostics["closure_defect"] >= 0.1 and result.diagnostics["xbar_max_excursion"] >= 1e6
        assert at_rest(result)[0] >= 1e-6, (cfl, at_rest(result))
