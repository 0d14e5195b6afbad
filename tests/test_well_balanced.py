"""Lake at rest: the well-balanced combinations keep it to round-off, the others visibly not."""

import numpy as np
import pytest

from swebench.core.config import RunConfig
from swebench.core.registry import load_registry
from swebench.runner.run import run

BUILTIN = load_registry()
KERNELS = BUILTIN.names("kernel")
FLUXES = BUILTIN.names("flux")
LAKES = ["lake-immersed", "lake-emerged"]
ROUND_OFF = 1e-12


def lake_deviation(registry, steps=1000, **config):
    """max |hu| and max |h + Z - H| over the wet particles after ``steps`` steps."""
    result = run(RunConfig(steps=steps, **config), registry)
    assert result.ok, result.reason
    f = result.fields
    level = registry.get("scene", config["scene"]).obj
    h_exact, _ = level.exact(f.x, 0.0)
    wet = h_exact > 0
    surface_error = np.abs((f.h + f.z) - (h_exact + f.z))[wet].max()
    dry_error = np.abs(f.h[~wet]).max(initial=0.0)
    return np.abs(f.q).max(), max(surface_error, dry_error)


def on_the_cross(*params, first=None):
    """A product of parameter lists in which only the "cross" runs by default: the cases that
    differ from ``first`` (the first value of each list) in one parameter at most; the rest of
    the product with -m slow (each case compiles its own loop: the 5-minute budget)."""
    import itertools

    first = first or [values[0] for values in params]
    cases = []
    for combo in itertools.product(*params):
        off = sum(value != base for value, base in zip(combo, first))
        cases.append(pytest.param(*combo, marks=[pytest.mark.slow] if off > 1 else []))
    return cases


@pytest.mark.parametrize("kernel, flux, scene", on_the_cross(KERNELS, FLUXES, LAKES,
                                                              first=["cubic-spline", "hll", "lake-emerged"]))
def test_conservative_sph_keeps_lake_at_rest(registry, scene, flux, kernel):
    q_max, surface = lake_deviation(registry, scene=scene, scheme="sph-wb", n=80, flux=flux, kernel=kernel,
                                    h_ratio=1.3)
    assert q_max < ROUND_OFF and surface < ROUND_OFF


@pytest.mark.parametrize("scene", LAKES + ["lake-wavy"])
@pytest.mark.parametrize("h_ratio", [1.0, 2.0])
def test_conservative_sph_keeps_lake_at_rest_at_other_h(registry, scene, h_ratio):
    q_max, surface = lake_deviation(registry, scene=scene, scheme="sph-wb", n=80, h_ratio=h_ratio)
    assert q_max < ROUND_OFF and surface < ROUND_OFF


@pytest.mark.parametrize("flux, source, scene", on_the_cross(FLUXES, ["berthon-foucher", "berthon-foucher-faces"],
                                                              LAKES + ["lake-wavy"],
                                                              first=["hll", "berthon-foucher", "lake-emerged"]))
def test_hydrostatic_upwind_keeps_lake_at_rest(registry, scene, source, flux):
    q_max, surface = lake_deviation(registry, scene=scene, scheme="hydrostatic-upwind", n=80, flux=flux,
                                    source=source)
    assert q_max < ROUND_OFF and surface < ROUND_OFF


def test_naive_sph_source_balances_only_where_kernel_sums_vanish(registry):
    # Naive and fixed sources differ by 2 g H^2 X-bar (1 - X~) s_i: on a uniform lattice with
    # mirrored ghosts s_i = sum_j w_j W'_ij = 0 and the naive source is balanced too ...
    q_max, surface = lake_deviation(registry, scene="lake-immersed", scheme="sph-wb", n=80, source="naive-sph")
    assert q_max < ROUND_OFF and surface < ROUND_OFF
    # ... on irregular particles it is not, at the very first step.
    q_naive, _ = lake_deviation(registry, steps=1, source="naive-sph", **JITTERED)
    assert q_naive > 1e-2


@pytest.mark.parametrize("scene", LAKES)
@pytest.mark.parametrize("scheme, source", [("sph-wb", "pointwise-sph"), ("hydrostatic-upwind", "pointwise-fv")])
def test_pointwise_source_does_not_keep_lake_at_rest(registry, scene, scheme, source):
    q_max, _ = lake_deviation(registry, scene=scene, scheme=scheme, n=80, source=source)
    assert q_max > 1e-3  # spurious currents of the textbook scheme: O(dx), far above round-off


def test_pointwise_xbar_does_not_keep_lake_at_rest(registry):
    q_max, _ = lake_deviation(registry, scene="lake-immersed", scheme="sph-wb", n=80, xbar_average="pointwise")
    assert q_max > 1e-4


# On jittered particles the sums s_i = sum_j w_j W'_ij do not vanish, and only the derived sign
# of X-bar's denominator balances the source. Topography must vary at every particle: where X
# is locally constant the guard takes over and the flux's own consistency defect shows (h = 1.5 dx
# so that no particle sees only its own mirror ghost beyond a wall).
JITTERED = dict(scene="lake-wavy", scheme="sph-wb", n=100, h_ratio=1.5, layout="jittered", jitter=0.3, seed=3)


def drier_than_its_neighbours(result, kernel):
    """The particles whose X = h / H is the smallest within their support: there every pair
    takes their own X (the upwind average's tie rule at rest), so D_i = 0 and, where the
    kernel sums do not close (s_i != 0), the lake at rest cannot balance (docs/numerics.md,
    section 4, "What the tie rule costs"). On this set: the wall particle at x = 9.93."""
    f = result.fields
    x_ratio = f.h / (f.h + f.z)
    radius = BUILTIN.get("kernel", kernel).obj.support * JITTERED["h_ratio"] * 10.0 / JITTERED["n"]
    near = np.abs(f.x[:, None] - f.x[None, :]) < radius
    return np.array([x_ratio[i] <= x_ratio[near[i]].min() for i in range(f.x.size)])


@pytest.mark.parametrize("kernel", KERNELS)
def test_jittered_lake_at_rest_first_step_pins_the_sign(registry, kernel):
    # Every particle but those drier than all their neighbours (measured 1.8e-2 to 3.7e-2 at
    # the wall particle, the consistency defect), where no sign of D can help.
    derived = run(RunConfig(steps=1, kernel=kernel, **JITTERED), registry)
    slide = run(RunConfig(steps=1, kernel=kernel, xbar_average="slide-sign", **JITTERED), registry)
    others = ~drier_than_its_neighbours(derived, kernel)
    assert 1 <= np.count_nonzero(~others) <= 2
    q_derived = np.abs(derived.fields.q)[others].max()
    surface = np.abs(derived.fields.h + derived.fields.z - 1.0)  # the wavy lake's level
    assert q_derived < ROUND_OFF and surface[others].max() < ROUND_OFF
    assert np.abs(slide.fields.q)[others].max() > 1e-4


def test_jittered_lake_at_rest_is_unstable(registry):
    # A measured property of the talk's scheme, not a wish: on irregular particles X-bar is far
    # outside the neighbour range (s_i = O(1/dx) enters N_i), and explicit Euler amplifies
    # round-off. Balanced at the first step (but at the wall particle, drier than all its
    # neighbours: 1.8e-2); the README's claim "after 100 steps the spurious currents are O(1)"
    # is checked as stated (measured: X-bar 61 outside the range at the first step, max|hu|
    # 2.5E-15 after 1 step elsewhere, 0.78 after 100).
    first = run(RunConfig(steps=1, **JITTERED), registry)
    assert 30.0 < first.diagnostics["xbar_max_excursion"] < 100.0
    assert np.abs(first.fields.q)[~drier_than_its_neighbours(first, "cubic-spline")].max() < ROUND_OFF
    q_max, _ = lake_deviation(registry, steps=100, **JITTERED)
    assert 0.5 < q_max < 5.0
