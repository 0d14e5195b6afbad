"""The upwind pair average's tie rule (plugins/averages.py, ``upwind_pair``; docs/numerics.md,
sections 4 and 19): where the mass flux is round-off relative to sqrt(g) max(H_L, H_R)^(3/2),
(X, H) come from the drier side, not from the side f_h's sign happens to pick."""

from __future__ import annotations

import inspect
import itertools
import math

import numpy as np

from swebench.core.config import RunConfig
from swebench.core.registry import load_registry
from swebench.engine.fused import TIE_SQUARED_G, upwind_takes_left
from swebench.runner.run import run

REG = load_registry()
UPWIND = REG.get("average", "upwind").obj
AVERAGES = inspect.getmodule(UPWIND)
ROUND_OFF = 1e-12


def band(H_l, H_r):
    """The largest |f_h| the rule counts as a tie."""
    return math.sqrt(AVERAGES.TIE_SQUARED_G * max(H_l, H_r) ** 3)


def side(x, H, H_other):
    """(X, H) of one side with the wet-dry rule (a dry side takes the other side's H)."""
    return x, (H if x > 0.0 else H_other)


def states(rng, count):
    """Pairs of (X, H): wet, near-dry and dry sides, equal X, and H from 1e-3 to 1e3."""
    X = rng.uniform(0.0, 1.0, (count, 2))
    X[::7, 0] = 0.0
    X[::11, 1] = 0.0
    X[::5, 1] = X[::5, 0]
    H = 10.0 ** rng.uniform(-3.0, 3.0, (count, 2))
    H[::13, 1] = H[::13, 0]
    return X, H


def test_the_band_is_a_froude_number_of_1e_12_with_earth_s_gravity():
    assert AVERAGES.TIE == 1e-12 and AVERAGES.G_TIE == 9.81
    assert band(2.0, 0.5) == math.sqrt(1e-24 * 9.81 * 8.0)


def test_a_tie_takes_the_drier_side_whichever_sign_the_round_off_has():
    rng = np.random.default_rng(1)
    X, H = states(rng, 200)
    for (x_l, x_r), (H_l, H_r) in zip(X, H):
        drier = side(x_l, H_l, H_r) if (x_l, H_l) <= (x_r, H_r) else side(x_r, H_r, H_l)
        for f_h in (0.0, -0.0, 0.999 * band(H_l, H_r), -0.999 * band(H_l, H_r)):
            assert UPWIND(f_h, x_l, H_l, x_r, H_r) == drier, (f_h, x_l, H_l, x_r, H_r)


def test_outside_the_band_the_side_the_mass_flux_leaves():
    rng = np.random.default_rng(2)
    X, H = states(rng, 200)
    for (x_l, x_r), (H_l, H_r) in zip(X, H):
        for f_h in (1.001 * band(H_l, H_r), 1e-6, 3.0):
            assert UPWIND(f_h, x_l, H_l, x_r, H_r) == side(x_l, H_l, H_r)
            assert UPWIND(-f_h, x_l, H_l, x_r, H_r) == side(x_r, H_r, H_l)


def test_the_rule_is_symmetric_and_never_takes_more_than_the_upwind_x():
    # Swapping the sides reverses the mass flux: the same (X, H), at a tie too (the old rule
    # took the right side at f_h = 0 both ways). X_ij <= the X of the side the flux leaves:
    # the positivity argument of the upwind choice holds at ties as well.
    rng = np.random.default_rng(3)
    X, H = states(rng, 200)
    for ((x_l, x_r), (H_l, H_r)), scale in itertools.product(zip(X, H), (0.0, 0.5, 2.0, 1e6)):
        f_h = scale * band(H_l, H_r) * (1.0 if rng.random() < 0.5 else -1.0)
        chosen = UPWIND(f_h, x_l, H_l, x_r, H_r)
        assert UPWIND(-f_h, x_r, H_r, x_l, H_l) == chosen
        assert chosen[0] <= (x_l if f_h > 0.0 else x_r)
        if abs(f_h) <= band(H_l, H_r):
            assert chosen[0] == min(x_l, x_r)


def test_the_fused_loops_take_the_plugin_s_side_to_the_bit():
    # fused.py copies the rule by hand (wet sides: no wet-dry rule); it must be the plugin's.
    assert TIE_SQUARED_G == AVERAGES.TIE_SQUARED_G
    rng = np.random.default_rng(4)
    X, H = states(rng, 100)
    X = np.maximum(X, 1e-3)
    for (x_l, x_r), (H_l, H_r) in zip(X, H):
        for f_h in (0.0, 0.999 * band(H_l, H_r), -0.999 * band(H_l, H_r), 1.001 * band(H_l, H_r), -1e-3):
            left = upwind_takes_left(f_h, x_l, H_l, x_r, H_r)
            assert UPWIND(f_h, x_l, H_l, x_r, H_r) == ((x_l, H_l) if left else (x_r, H_r))


def test_the_jittered_island_stays_at_rest_past_the_steps_where_the_sign_rule_left_it():
    """Seed 0 of the 16 x 16 +-30 % jittered island with the consistent operator: with the
    sign of f_h alone the lake left rest by step 20-30 (1.1e-9 at 20, 4.1e-5 at 30, 1.3e-2 at
    50); with the tie rule it is at round-off (7e-16). The four seeds over 1000 steps:
    tests/test_sph2d_robustness.py (slow)."""
    result = run(RunConfig(scene="lake-island-2d", scheme="sph-wb", n=16, steps=40, layout="jittered", jitter=0.3,
                           operator="consistent", h_ratio=1.5, seed=0), REG)
    f = result.fields
    assert result.status == "ok" and abs(result.metrics["mass_balance"]) <= ROUND_OFF
    assert np.hypot(f.q, f.hv).max() <= ROUND_OFF
    assert np.abs(f.h - np.maximum(0.5 - f.z, 0.0)).max() <= ROUND_OFF
