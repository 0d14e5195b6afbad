"""Scenes whose exact solutions contradict their own data: for the scene battery's tests.

Each registers and runs; only its exact solution is wrong, in one way per scene."""

from functools import partial

import numpy as np

import swebench
from swebench.core import exact
from swebench.core.scene import Boundary, Scene

G = 9.81


def flat(x):
    """Z = 0."""
    return np.zeros_like(np.asarray(x, dtype=float))


def dam(x, h_l=5.0):
    """h = h_l | 1 at x = 0.5, still water."""
    x = np.asarray(x, dtype=float)
    return np.where(x < 0.5, h_l, 1.0), np.zeros_like(x)


def stoker_from_four(x, t):
    """Stoker's solution of the dam break 4 | 1: not the scene's 5 | 1."""
    return exact.stoker_dam_break(x, t, h_l=4.0, h_r=1.0, x0=0.5, g=G)


def still(x, level=0.5):
    """Still water at the given level over the bump."""
    h = np.maximum(level - exact.bump_topography(x), 0.0)
    return h, np.zeros_like(h)


def tilted_lake(x, t):
    """A tilted free surface at rest: not a steady state (E varies)."""
    return still(x, level=0.5 + 0.01 * (np.asarray(x, dtype=float) - 12.5))


def two_levels(x, t):
    """Still water 0.5 left of x = 10.3, 0.45 right of it: a jump without Rankine-Hugoniot."""
    x = np.asarray(x, dtype=float)
    return still(x, level=np.where(x < 10.3, 0.5, 0.45))


def reversed_jump(x, t):
    """The TFS flow with q = -0.18: the jump now raises the head in the flow direction."""
    h, q = exact.transcritical_shock_bump(x, q=0.18, h_out=0.33, g=G)
    return h, -q


def subcritical_q4(x, t):
    """The subcritical bump flow for q = 4, h_out = 1.9: not the scene's 4.42 and 2."""
    return exact.subcritical_bump(x, q=4.0, h_out=1.9, g=G)


@swebench.hookimpl
def swebench_register(registry):
    bump = dict(domain=(0.0, 25.0), topography=exact.bump_topography, g=G)
    walls = dict(left=Boundary("wall"), right=Boundary("wall"), t_end=10.0, steady=True, initial=still)
    scenes = [
        Scene(name="test-wrong-exact-stoker", description="dam break 5 | 1 with the exact solution of 4 | 1",
              domain=(0.0, 1.0), topography=flat, initial=dam, exact=stoker_from_four, left=Boundary("transmissive"),
              right=Boundary("transmissive"), t_end=0.05, g=G, flat=True),
        Scene(name="test-tilted-lake", description="a 'steady' exact solution that is not steady",
              exact=tilted_lake, **walls, **bump),
        Scene(name="test-two-levels", description="a steady jump that violates Rankine-Hugoniot",
              exact=two_levels, **walls, **bump),
        Scene(name="test-reversed-jump", description="a steady jump that gains energy in the flow direction",
              initial=partial(reversed_jump, t=0.0), exact=reversed_jump, left=Boundary("transmissive"),
              right=Boundary("transmissive"), t_end=10.0, steady=True, **bump),
        Scene(name="test-wrong-boundary-data", description="the subcritical bump, exact solution for other data",
              initial=partial(still, level=2.0), exact=subcritical_q4, left=Boundary("inflow", discharge=4.42),
              right=Boundary("outflow", depth=2.0), t_end=10.0, steady=True, **bump),
    ]
    for scene in scenes:
        registry.add_scene(scene, reference="a test fixture")
