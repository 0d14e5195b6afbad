"""Checks of the built-in scenes (swebench.plugins.scenes)."""

import numpy as np
import pytest

from swebench.core.registry import load_registry

REG = load_registry()  # other plugins may be missing: they end up in REG.broken
# The 1D scenes; the 2D ones (names ending in -2d) are checked in tests/test_cells2d.py.
SCENES = {e.name: e.obj for e in REG.entries("scene") if e.obj.dimension == 1}
NAMES = ["goutal-tf", "goutal-tfs", "goutal-sf", "lake-immersed", "lake-emerged",
         "dam-break", "flat-periodic", "flat-closed", "closed-bump"]


def cells(scene, n=200):
    a, b = scene.domain
    dx = (b - a) / n
    return a + (np.arange(n) + 0.5) * dx


def test_builtin_scene_names():
    assert set(NAMES) <= set(SCENES)


@pytest.mark.parametrize("name", sorted(SCENES))
def test_initial_state_valid(name):
    scene = SCENES[name]
    h, q, z = scene.initial_state(cells(scene))
    assert all(np.all(np.isfinite(v)) for v in (h, q, z))
    assert np.all(h >= 0.0)
    assert np.all(h + z > 0.0)            # H > 0: X = h/H is defined
    assert np.all(z[h == 0.0] > 0.0)      # Z > 0 where it is dry (spec section 1)
    assert scene.dry == bool(np.any(h == 0.0))
    if scene.flat:
        assert np.all(z == 0.0)


@pytest.mark.parametrize("name", sorted(n for n, s in SCENES.items() if s.exact is not None))
def test_exact_finite(name):
    scene = SCENES[name]
    x = cells(scene)
    for t in (0.0, scene.t_end):
        h, q = scene.exact(x, t)
        assert np.all(np.isfinite(h)) and np.all(np.isfinite(q)) and np.all(h >= 0.0)
    if scene.steady:  # a steady exact solution does not depend on t (exactly)
        for a, b in zip(scene.exact(x, 0.0), scene.exact(x, scene.t_end)):
            assert np.array_equal(a, b)


@pytest.mark.parametrize("name", ["lake-immersed", "lake-emerged"])
def test_lake_exact_is_initial_state(name):
    scene = SCENES[name]
    x = cells(scene)
    h0, q0, z = scene.initial_state(x)
    h, q = scene.exact(x, scene.t_end)
    assert np.array_equal(h, h0) and np.all(q == 0.0) and np.all(q0 == 0.0)  # exact equality
    assert scene.left.kind == scene.right.kind == "wall" and scene.steady


@pytest.mark.parametrize("name", ["goutal-tf", "goutal-tfs", "goutal-sf"])
def test_goutal_boundaries_match_exact(name):
    scene = SCENES[name]
    x = np.array([0.0, 25.0])
    h, q = scene.exact(x, 0.0)
    assert np.all(q == scene.left.discharge)   # exact: q = inflow discharge
    if name != "goutal-tf":                     # TF leaves supercritically: h_out unused
        assert abs(h[1] - scene.right.depth) < 1e-12
    h0, q0, z0 = scene.initial_state(cells(scene))
    np.testing.assert_allclose(h0 + z0, scene.right.depth, rtol=1e-15)  # still water at h_out
    assert set(scene.tags) >= {"bump", "paper"} and scene.steady


def test_dam_break_waves_stay_inside():
    scene = SCENES["dam-break"]
    x = np.concatenate([np.linspace(0.0, 0.1, 11), np.linspace(0.9, 1.0, 11)])
    h, q = scene.exact(x, scene.t_end)
    h0, q0, _ = scene.initial_state(x)
    assert np.array_equal(h, h0) and np.all(q == 0.0)  # undisturbed near both boundaries


def test_flat_periodic_is_periodic_and_moving():
    scene = SCENES["flat-periodic"]
    h, q = scene.initial(np.array([0.0, 1.0]))
    assert abs(h[0] - h[1]) < 1e-12 and abs(q[0] - q[1]) < 1e-12
    assert np.all(scene.initial(cells(scene))[1] != 0.0)  # non-zero momentum everywhere
