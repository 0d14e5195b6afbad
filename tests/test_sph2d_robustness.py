"""Robustness of sph-wb on irregular 2D particle sets: the causes of the two departures from the
lake at rest in docs/numerics.md, section 19 ("What breaks the lake at rest on irregular sets").

(a) The +-30 % jittered island with the consistent operator: at rest f_h = +-round-off, so a pair
    average that follows f_h's sign takes either side's X; where it takes the wetter side of a
    shoreline pair, the near-dry particle's momentum is coupled X_ij / X_i times more strongly
    than the time step allows for, and round-off grows exponentially until it saturates. The
    built-in ``upwind`` average takes the drier side at such a tie (plugins/averages.py) and
    keeps every set at rest; two averages of this file that differ from it only at ties (the
    sign alone, the rule before; the wetter side) show the cause, and that no CFL number cures it.
(b) The hexagonal lattice with the raw SPH operator at h = dx, its rows a quarter spacing in
    from the walls (the set runs used before their walls passed through particles), immersed
    lake: X-bar reaches ~1e5 outside its neighbours' range where the kernel sums do not close
    (near mirrored walls) and X is nearly flat, but the lake stays at rest with the tie rule;
    following f_h's sign it leaves rest at any time step tried.

Every test compiles a loop combination of its own (dry areas, experimental averages): ``slow``."""

from __future__ import annotations

import inspect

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
# The built-in average's tie band (f_h^2 <= TIE_SQUARED_G max(H_L, H_R)^3), for the comparisons.
TIE_SQUARED_G = inspect.getmodule(load_registry().get("average", "upwind").obj).TIE_SQUARED_G


def upwind_by_sign(f_h, x_l, H_l, x_r, H_r):
    """The upwind average without its tie rule (the rule before): left if f_h > 0, else right."""
    if f_h > 0.0:
        return x_l, (H_l if x_l > 0.0 else H_r)
    return x_r, (H_r if x_r > 0.0 else H_l)


def upwind_wetter_at_ties(f_h, x_l, H_l, x_r, H_r):
    """``upwind``, except that a tie takes the wetter side instead of the drier one."""
    H_max = max(H_l, H_r)
    if f_h * f_h <= TIE_SQUARED_G * H_max * H_max * H_max:
        left = x_l >= x_r
    else:
        left = f_h > 0.0
    if left:
        return x_l, (H_l if x_l > 0.0 else H_r)
    return x_r, (H_r if x_r > 0.0 else H_l)


def with_comparisons():
    """The installed plugins and the two comparison averages."""
    registry = load_registry()
    for name, func in (("upwind-by-sign", upwind_by_sign), ("upwind-wetter-at-ties", upwind_wetter_at_ties)):
        registry.add_average(name, func, role="pair", reference="a comparison of this test", upwind=True)
    return registry


def at_rest(result, level=0.5):
    """max |(hu, hv)| and max |h - max(level - Z, 0)| of a run's final fields."""
    f = result.fields
    return np.hypot(f.q, f.hv).max(), np.abs(f.h - np.maximum(level - f.z, 0.0)).max()


def jittered_island_at_rest(registry, seed, pair_average="upwind", cfl=0.45):
    result = run(RunConfig(pair_average=pair_average, cfl=cfl, seed=seed, **JITTERED_ISLAND), registry)
    assert result.status == "ok" and abs(result.metrics["mass_balance"]) <= ROUND_OFF
    return at_rest(result)


@pytest.mark.slow
def test_the_upwind_average_keeps_every_jittered_island_at_rest():
    """The issue's target: seeds 0-3, 1000 steps, <= 1e-12 in |(hu, hv)| and |h - max(H - Z, 0)|
    (measured <= 7.3e-16 and <= 1.7e-16). Following f_h's sign alone, two of the four leave
    rest (measured 5.8e-2 and 6.0e-6 in |(hu, hv)|), and so does taking the wetter side at ties
    (seed 0)."""
    registry = with_comparisons()
    upwind = [jittered_island_at_rest(registry, seed) for seed in range(4)]
    by_sign = [jittered_island_at_rest(registry, seed, "upwind-by-sign") for seed in range(4)]
    wetter = jittered_island_at_rest(registry, 0, "upwind-wetter-at-ties")
    assert all(max(m) <= ROUND_OFF for m in upwind), upwind
    assert by_sign[0][0] >= 1e-3 and by_sign[2][0] >= 1e-6 and wetter[0] >= 1e-3, (by_sign, wetter)


@pytest.mark.slow
def test_a_smaller_time_step_does_not_keep_every_jittered_island_at_rest_without_the_tie_rule():
    """The growth is a time-step instability of a near-dry particle coupled to a wetter one, but
    no CFL number is safe for every set: following f_h's sign alone, CFL 0.4 keeps seed 0 at
    rest (0.45 does not), while seed 2 leaves rest at 0.3 too (at rest only at 0.2)."""
    registry = with_comparisons()
    assert max(jittered_island_at_rest(registry, 0, "upwind-by-sign", cfl=0.4)) <= ROUND_OFF  # measured 6.5e-16
    assert jittered_island_at_rest(registry, 0, "upwind-by-sign", cfl=0.45)[0] >= 1e-3  # measured 5.8e-2
    assert jittered_island_at_rest(registry, 2, "upwind-by-sign", cfl=0.3)[0] >= 1e-6  # measured 4.2e-5


@pytest.mark.slow
def test_the_hexagonal_immersed_lake_with_the_sph_operator_is_kept_at_rest_by_the_tie_rule():
    """h = dx, no correction, on the hexagonal lattice whose rows are a quarter spacing in from
    the walls (``particles2d.lattice``; runs now put particles on the walls instead, whose ghosts
    continue the lattice: tests/test_hexagonal_walls.py): the closure defect is 0.14 near the
    mirrored walls and X-bar leaves its neighbours' range by ~1e5, yet the upwind average keeps
    the lake at rest (measured 1.2e-15 at CFL 0.45 and 0.2). Following f_h's sign alone it leaves
    rest, at either time step over the same time (t ~ 9.7; measured 2.9e-4 at CFL 0.45, 2.6e-5 at
    0.2): the ties, not the time step, let round-off grow (X-bar's excursion then reaches ~1e7)."""
    registry = with_comparisons()
    scene = registry.get("scene", "lake-immersed-2d").obj
    quarter_in = particles2d.lattice(scene.domain, 16, "hexagonal")

    def on_the_old_set(average, cfl, steps):
        config = RunConfig(scene="lake-immersed-2d", scheme="sph-wb", n=16, layout="hexagonal", cfl=cfl,
                           steps=steps, pair_average=average).resolve(registry)
        return simulate_particles_2d(config, scene, registry, particles=quarter_in)

    for cfl, steps in ((0.45, 1000), (0.2, 2250)):
        tie, by_sign = (on_the_old_set(average, cfl, steps) for average in ("upwind", "upwind-by-sign"))
        for result in (tie, by_sign):
            assert result.status == "ok" and result.t_reached == pytest.approx(9.65, abs=0.1)
        assert tie.diagnostics["closure_defect"] >= 0.1 and tie.diagnostics["xbar_max_excursion"] >= 1e4
        assert max(at_rest(tie)) <= ROUND_OFF, (cfl, at_rest(tie))
        assert at_rest(by_sign)[0] >= 1e-6, (cfl, at_rest(by_sign))
        assert by_sign.diagnostics["xbar_max_excursion"] >= 1e6
