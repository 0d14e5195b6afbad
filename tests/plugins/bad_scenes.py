"""Scenes that must be refused before a run starts: for the bad-input tests."""

import numpy as np

import swebench
from swebench.core.scene import Boundary, Scene


def flat(x):
    """Z = 0."""
    return np.zeros_like(x)


def negative_depth(x):
    """h = 1 - 2x: negative on the right half."""
    return 1.0 - 2.0 * x, np.zeros_like(x)


def dry_on_the_right(x):
    """h = 1 on the left half, dry on the right, over Z = 0."""
    return np.where(x < 0.5, 1.0, 0.0), np.zeros_like(x)


@swebench.hookimpl
def swebench_register(registry):
    walls = dict(domain=(0.0, 1.0), topography=flat, left=Boundary("wall"), right=Boundary("wall"), t_end=0.1)
    registry.add_scene(Scene(name="test-negative-depth", description="negative initial depth",
                             initial=negative_depth, **walls), reference="test fixture")
    registry.add_scene(Scene(name="test-dry-flat", description="dry bed over Z = 0", initial=dry_on_the_right,
                             dry=True, **walls), reference="test fixture")
