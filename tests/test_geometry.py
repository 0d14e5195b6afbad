"""The dimension-dependent interface (swebench.core.geometry): domains, coordinates, pair
geometry and the kernel gradient, in 1D (what the engine uses) and on 2D points (so that the
shapes and conventions hold when a second axis comes)."""

import dataclasses
import math
import warnings

import numpy as np
import pytest

from swebench.core.errors import ConfigError
from swebench.core.geometry import (Domain, PairGeometry, along_normal, coordinates, kernel_gradient,
                                    point_label)
from swebench.core.scene import Boundary, Scene


def _scene(**changes):
    base = dict(name="s", description="a test scene", domain=(0.0, 2.0), topography=lambda x: 0.0 * x + 0.5,
                initial=lambda x: (1.0 - 0.5 * x, 0.0 * x), left=Boundary("wall"), right=Boundary("wall"),
                t_end=1.0)
    return Scene(**{**base, **changes})


# Domain

def test_an_interval_is_a_one_axis_box_and_unpacks_as_before():
    domain = Domain.of((0.0, 25.0))
    assert (domain.lower, domain.upper, domain.dimension) == ((0.0,), (25.0,), 1)
    assert domain.extent == (25.0,) and domain.interval == (0.0, 25.0)
    a, b = domain
    assert (a, b) == (0.0, 25.0) and list(np.linspace(*domain, 3)) == [0.0, 12.5, 25.0]
    assert Domain.of(domain) is domain and str(domain) == "[0, 25]"


def test_a_box_has_ends_per_axis_and_no_interval():
    box = Domain(lower=(0.0, -1.0), upper=(2.0, 1.0))
    assert box.dimension == 2 and box.extent == (2.0, 2.0) and str(box) == "[0, 2] x [-1, 1]"
    with pytest.raises(ConfigError, match="has 2 axes; an interval"):
        box.interval
    with pytest.raises(ConfigError, match="has 2 axes"):
        a, b = box


@pytest.mark.parametrize("value", [(1.0, 0.0), (0.0, 0.0), (0.0, math.inf), (math.nan, 1.0)])
def test_bad_intervals_are_refused(value):
    with pytest.raises(ConfigError, match=r"domain must be an interval a < b, got \["):
        Domain.of(value)


@pytest.mark.parametrize("value, message", [((0.0, "one"), "upper must be numbers"), ((0.0, 1.0, 2.0), "an interval"),
                                            (5.0, "an interval"), (None, "an interval")])
def test_what_is_not_an_interval_is_refused(value, message):
    with pytest.raises(ConfigError, match=message):
        Domain.of(value)


def test_bad_boxes_are_refused_naming_the_axis():
    with pytest.raises(ConfigError, match="lower < upper on axis y"):
        Domain((0.0, 1.0), (1.0, 1.0))
    with pytest.raises(ConfigError, match="lower has 2 axes and upper 1"):
        Domain((0.0, 0.0), (1.0,))
    with pytest.raises(ConfigError, match="1 to 3 axes"):
        Domain((), ())
    with pytest.raises(ConfigError, match="lower must be numbers"):
        Domain(0.0, 1.0)


def test_a_scene_takes_an_interval_and_reads_its_dimension_from_it():
    scene = _scene(domain=(0.0, 2.0))
    assert scene.domain == Domain((0.0,), (2.0,)) and scene.dimension == 1 and scene.length == 2.0
    moved = dataclasses.replace(scene, t_end=2.0)  # a Domain is accepted as well
    assert moved.domain == scene.domain
    with pytest.raises(ConfigError, match=r"scene 's': domain must be an interval a < b, got \[2, 0\]"):
        _scene(domain=(2.0, 0.0))
    # A box is a 2D scene, which needs the y edges too (tests/test_cells2d.py).
    with pytest.raises(ConfigError, match="scene 's': the bottom boundary must be a Boundary, got None; "
                                          "a 2D scene needs left, right, bottom, top"):
        _scene(domain=Domain((0.0, 0.0), (1.0, 1.0)))


# Coordinates and scene functions

def test_coordinates_are_the_columns_of_the_positions():
    positions = np.array([[0.0, 1.0], [2.0, 3.0], [4.0, 5.0]])
    x, y = coordinates(positions)
    assert np.array_equal(x, [0.0, 2.0, 4.0]) and np.array_equal(y, [1.0, 3.0, 5.0])
    (x1,) = coordinates(positions[:, :1])
    assert np.shares_memory(x1, positions)  # a view, not a copy
    assert point_label((x, y), 1) == "(x, y) = (2, 3)" and point_label((x,), 2) == "x = 4"


def test_scene_functions_take_one_array_per_axis():
    scene = _scene()
    x = np.array([0.0, 1.0, 2.0])
    assert np.array_equal(scene.topography_at(x), [0.5, 0.5, 0.5])
    assert np.array_equal(scene.topography_at(x), scene.topography_at(*coordinates(x[:, None])))
    h, q, z = scene.initial_state(x)
    assert np.array_equal(h, [1.0, 0.5, 0.0]) and np.array_equal(q, 0.0 * x) and np.array_equal(z, 0.5 + 0 * x)
    constant = _scene(topography=lambda x: 0.0)  # a scalar topography is spread to the points
    assert np.array_equal(constant.topography_at(x), np.zeros(3))
    with pytest.raises(ConfigError, match=r"initial depth is negative \(h = -0.5 at x = 3\)"):
        scene.initial_state(np.array([1.0, 3.0]))


# Pair geometry

def test_pairs_of_1d_points_have_distances_and_normals_plus_x():
    positions = np.array([[0.0], [0.5], [2.0]])
    pairs = PairGeometry.between(positions, np.array([0, 0, 1]), np.array([1, 2, 2]))
    assert pairs.normal.shape == (3, 1) and pairs.distance.shape == (3,) and pairs.dimension == 1
    assert np.array_equal(pairs.distance, [0.5, 2.0, 1.5])
    assert np.array_equal(pairs.normal[:, 0], [1.0, 1.0, 1.0])  # exactly: left before right


def test_normals_point_from_left_to_right_with_unit_length():
    rng = np.random.default_rng(3)
    positions = rng.uniform(-1.0, 1.0, (50, 2))
    left, right = np.arange(0, 49), np.arange(1, 50)
    pairs = PairGeometry.between(positions, left, right)
    assert pairs.normal.shape == (49, 2) and pairs.dimension == 2
    np.testing.assert_allclose(np.linalg.norm(pairs.normal, axis=1), 1.0, rtol=0, atol=1e-15)
    np.testing.assert_allclose(positions[left] + pairs.distance[:, None] * pairs.normal, positions[right],
                               rtol=0, atol=1e-15)
    flipped = PairGeometry.between(positions, right, left)
    assert np.array_equal(flipped.normal, -pairs.normal) and np.array_equal(flipped.distance, pairs.distance)
    one = PairGeometry.between(np.array([[0.0, 0.0], [3.0, 4.0]]), np.array([0]), np.array([1]))
    assert one.distance[0] == 5.0 and np.allclose(one.normal, [[0.6, 0.8]], rtol=0, atol=1e-16)


def test_coincident_points_have_no_normal_and_no_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        pairs = PairGeometry.between(np.array([[1.0, 2.0], [1.0, 2.0]]), np.array([0]), np.array([1]))
    assert pairs.distance[0] == 0.0 and np.array_equal(pairs.normal, [[0.0, 0.0]])


def test_selecting_pairs_keeps_their_rows_together():
    pairs = PairGeometry.between(np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 2.0]]), np.array([0, 0, 1]),
                                 np.array([1, 2, 2]))
    kept = pairs.select(np.array([False, True, True]))
    assert np.array_equal(kept.left, [0, 1]) and np.array_equal(kept.right, [2, 2])
    assert np.array_equal(kept.distance, pairs.distance[1:]) and np.array_equal(kept.normal, pairs.normal[1:])


# Kernel gradient

def _gaussian(r):
    return np.exp(-r * r)


def _gaussian_dr(r):
    return -2.0 * r * np.exp(-r * r)


def test_the_kernel_gradient_is_the_gradient_of_w_at_the_left_point():
    # Central differences of W(|x_L - x_R|) in x_L, step 1e-6: agreement to 1e-9.
    rng = np.random.default_rng(7)
    positions = rng.uniform(-1.0, 1.0, (20, 2))
    left, right = np.arange(10), np.arange(10, 20)
    pairs = PairGeometry.between(positions, left, right)
    gradient = kernel_gradient(_gaussian_dr(pairs.distance), pairs.normal)
    assert gradient.shape == (10, 2)
    step = 1e-6
    for axis in range(2):
        shift = np.zeros(2)
        shift[axis] = step
        w_plus = _gaussian(np.linalg.norm(positions[left] + shift - positions[right], axis=1))
        w_minus = _gaussian(np.linalg.norm(positions[left] - shift - positions[right], axis=1))
        np.testing.assert_allclose(gradient[:, axis], (w_plus - w_minus) / (2 * step), rtol=0, atol=1e-9)
    # A decreasing kernel's gradient at L points towards R: its component along n_LR is -dW/dr > 0.
    along = along_normal(gradient, pairs.normal)
    np.testing.assert_allclose(along, -_gaussian_dr(pairs.distance), rtol=1e-15)
    assert np.all(along > 0)


def test_in_1d_the_kernel_gradient_is_the_old_signed_derivative():
    # Before pair geometry the engine used W'_LR = dW/dr(x_L - x_R) with dW/dr odd in r.
    x = np.array([0.0, 0.3, 0.7, 1.2])
    left, right = np.array([0, 0, 1, 2]), np.array([1, 2, 3, 3])
    pairs = PairGeometry.between(x[:, None], left, right)
    r = x[left] - x[right]
    old = np.sign(r) * _gaussian_dr(np.abs(r))
    gradient = kernel_gradient(_gaussian_dr(pairs.distance), pairs.normal)
    assert np.array_equal(gradient[:, 0], old)
    assert np.array_equal(along_normal(gradient, pairs.normal), old)
