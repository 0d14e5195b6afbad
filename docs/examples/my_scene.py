"""A scene plugin: a lake at rest over a Gaussian bump, with its exact solution.

Use it with ``--plugin docs/examples/my_scene.py`` (or ``plugins = [...]`` in a study file,
or ``swebench.simulate(..., plugins=[...])``). The water is still with a flat free surface
h + Z = 1 between two walls; a well-balanced scheme keeps it so to round-off, which the exact
solution (the initial state, at every time) measures.
"""

import numpy as np

import swebench

LEVEL = 1.0  # free surface h + Z


def gaussian_bump(x):
    """Z = 0.4 exp(-(x - 5)^2): a smooth bump, immersed (its crest is 0.6 below the surface)."""
    x = np.asarray(x, dtype=float)
    return 0.4 * np.exp(-((x - 5.0) ** 2))


def still_water(x):
    """h = LEVEL - Z, q = 0: the lake at rest."""
    h = np.maximum(LEVEL - gaussian_bump(x), 0.0)
    return h, np.zeros_like(h)


def still_water_exact(x, t):
    """The lake at rest is its own exact solution at every time t."""
    return still_water(x)


@swebench.hookimpl
def swebench_register(registry):
    registry.add_scene(
        swebench.Scene(
            name="gaussian-lake",
            description="Lake at rest (h + Z = 1) over a Gaussian bump between two walls",
            domain=(0.0, 10.0),
            topography=gaussian_bump,
            initial=still_water,
            left=swebench.Boundary("wall"),
            right=swebench.Boundary("wall"),
            t_end=5.0,
            exact=still_water_exact,
            steady=True,
            tags=("lake",),
        ),
        reference="A. Bermudez, M. E. Vazquez (1994), Upwind methods for hyperbolic conservation "
                  "laws with source terms, Computers & Fluids 23, 1049-1071 (the lake at rest)",
    )
