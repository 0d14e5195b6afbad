"""Built-in scenes (spec section 9): the Goutal-Maurel bumps, lakes at rest, the talk's dam
break, and closed or periodic boxes for conservation checks.

Every callable of a scene is a module-level function or a ``functools.partial`` of one, so
scenes can be pickled (e.g. sent to worker processes).
"""

from __future__ import annotations

from functools import partial

import numpy as np

import swebench
from swebench.core import exact
from swebench.core.scene import Boundary, Scene

G = 9.81

REF_GOUTAL = ("N. Goutal, F. Maurel (1997), Proceedings of the 2nd Workshop on Dam-Break Wave "
              "Simulation, EDF-DER report HE-43/97/016/B; O. Delestre et al. (2013), SWASHES: a "
              "compilation of shallow water analytic solutions, Int. J. Numer. Meth. Fluids 72, "
              "269-300, section 3.1")
REF_LAKE = ("O. Delestre et al. (2013), SWASHES, Int. J. Numer. Meth. Fluids 72, 269-300 (lake at "
            "rest, section 3.1, on the Goutal-Maurel bump); E. Audusse, F. Bouchut, M.-O. Bristeau, "
            "R. Klein, B. Perthame (2004), SIAM J. Sci. Comput. 25, 2050-2065")
REF_STOKER = ("J. J. Stoker (1957), Water Waves, Interscience; O. Delestre et al. (2013), SWASHES, "
              "Int. J. Numer. Meth. Fluids 72, 269-300, section 4.1.1")
REF_CONSERVATION = ("conservation check (no exact solution): the discrete mass and, without "
                    "topography or walls, momentum are conserved by any conservative scheme; "
                    "R. J. LeVeque (2002), Finite Volume Methods for Hyperbolic Problems, CUP")
REF_SIMPLE_WAVE = ("R. J. LeVeque (2002), Finite Volume Methods for Hyperbolic Problems, CUP, section 13.8 "
                   "(simple waves of the shallow-water equations); G. B. Whitham (1974), Linear and Nonlinear "
                   "Waves, Wiley, section 13.2")

#: The simple wave: depth h0 + amplitude sin(2 pi x / length), at rest where h = h0.
SIMPLE_WAVE = dict(h0=1.0, amplitude=0.1, length=1.0, g=G)


# -- building blocks (module level so that scenes pickle) ---------------------------------

def flat_bottom(x):
    """Z = 0."""
    return np.zeros_like(np.asarray(x, dtype=float))


def still_water(x, level, topography):
    """Water at rest with free surface ``level``: h = max(level - Z, 0), q = 0."""
    h = np.maximum(level - topography(x), 0.0)
    return h, np.zeros_like(h)


def still_water_exact(x, t, level, topography):
    """The lake at rest is its own exact solution at every time."""
    return still_water(x, level, topography)


def steady_exact(x, t, solution, **data):
    """A steady exact solution as (x, t) -> (h, q): ``solution(x, **data)``, t ignored."""
    return solution(x, **data)


def dam_break_initial(x, h_l, h_r, x0):
    """h = h_l left of x0, h_r right of it, still water."""
    x = np.asarray(x, dtype=float)
    return np.where(x < x0, h_l, h_r).astype(float), np.zeros_like(x)


def simple_wave_start(x, **wave):
    """The simple wave at t = 0: h = h_init(x), u = 2 (sqrt(g h) - sqrt(g h0)) (J- constant)."""
    return exact.simple_wave(x, 0.0, **wave)


def periodic_wave(x):
    """h = 1 + 0.2 sin(2 pi x), q = 0.3 + 0.1 sin(2 pi x): smooth and 1-periodic."""
    x = np.asarray(x, dtype=float)
    return 1.0 + 0.2 * np.sin(2 * np.pi * x), 0.3 + 0.1 * np.sin(2 * np.pi * x)


def water_hump(x):
    """h = 1 + 0.3 exp(-100 (x - 0.4)^2), q = 0 (off-centre, so the reflections differ)."""
    x = np.asarray(x, dtype=float)
    return 1.0 + 0.3 * np.exp(-100.0 * (x - 0.4) ** 2), np.zeros_like(x)


def bump_surface_hump(x):
    """Free surface 0.5 + 0.05 exp(-(x - 5)^2) over the bump, q = 0."""
    x = np.asarray(x, dtype=float)
    h = 0.5 + 0.05 * np.exp(-((x - 5.0) ** 2)) - exact.bump_topography(x)
    return h, np.zeros_like(h)


def wavy_topography(x):
    """Z = 0.1 + 0.05 x + 0.005 sin(7 x): rises at every point (dZ/dx >= 0.015), never flat."""
    x = np.asarray(x, dtype=float)
    return 0.1 + 0.05 * x + 0.005 * np.sin(7.0 * x)


def raised_bottom(x):
    """Z = 0.5: flat, but above zero, so that X = h / (h + Z) varies with the depth."""
    return np.full_like(np.asarray(x, dtype=float), 0.5)


# -- the scenes ------------------------------------------------------------------------------

def _goutal(name, description, q, h_out, solution):
    return Scene(
        name=name, description=description, domain=(0.0, 25.0),
        topography=exact.bump_topography,
        initial=partial(still_water, level=h_out, topography=exact.bump_topography),
        left=Boundary("inflow", discharge=q), right=Boundary("outflow", depth=h_out),
        t_end=600.0, g=G, exact=solution, steady=True, tags=("bump", "paper"),
    )


def _lake(name, description, level, dry):
    return Scene(
        name=name, description=description, domain=(0.0, 25.0),
        topography=exact.bump_topography,
        initial=partial(still_water, level=level, topography=exact.bump_topography),
        left=Boundary("wall"), right=Boundary("wall"), t_end=100.0, g=G,
        exact=partial(still_water_exact, level=level, topography=exact.bump_topography),
        steady=True, dry=dry, tags=("lake",),
    )


def build_scenes() -> list[Scene]:
    """All built-in scenes."""
    dam = dict(h_l=5.0, h_r=1.0, x0=0.5)
    return [
        _goutal("goutal-tf", "Goutal-Maurel transcritical flow without shock over a bump (q = 1.53)",
                1.53, 0.66, partial(steady_exact, solution=exact.transcritical_bump, q=1.53, g=G)),
        _goutal("goutal-tfs", "Goutal-Maurel transcritical flow with a hydraulic jump over a bump (q = 0.18)",
                0.18, 0.33, partial(steady_exact, solution=exact.transcritical_shock_bump,
                                    q=0.18, h_out=0.33, g=G)),
        _goutal("goutal-sf", "Goutal-Maurel subcritical flow over a bump (q = 4.42)",
                4.42, 2.0, partial(steady_exact, solution=exact.subcritical_bump, q=4.42, h_out=2.0, g=G)),
        _lake("lake-immersed", "Lake at rest over an immersed bump (h + Z = 0.5)", 0.5, dry=False),
        _lake("lake-emerged", "Lake at rest with an emerged bump, dry crest (h + Z = 0.1)", 0.1, dry=True),
        Scene(
            name="lake-wavy", description="Lake at rest (h + Z = 1) over a topography that varies at every point",
            domain=(0.0, 10.0), topography=wavy_topography,
            initial=partial(still_water, level=1.0, topography=wavy_topography),
            left=Boundary("wall"), right=Boundary("wall"), t_end=10.0, g=G,
            exact=partial(still_water_exact, level=1.0, topography=wavy_topography),
            steady=True, tags=("lake",),
        ),
        Scene(
            # Shock speed 6.64, rarefaction head speed -7.00 (g = 9.81): at t = 0.05 the waves
            # span [0.15, 0.83], inside [0, 1]; the first reaches a boundary at t = 0.071.
            name="dam-break", description="The talk's wet-bed dam break (h = 5 | 1) on a flat bottom, exact Stoker solution",
            domain=(0.0, 1.0), topography=flat_bottom, initial=partial(dam_break_initial, **dam),
            left=Boundary("transmissive"), right=Boundary("transmissive"), t_end=0.05, g=G,
            exact=partial(exact.stoker_dam_break, g=G, **dam), flat=True, tags=("dam-break",),
        ),
        Scene(
            name="flat-periodic", description="Smooth periodic wave with a mean current on a flat bottom (mass and momentum conservation)",
            domain=(0.0, 1.0), topography=flat_bottom, initial=periodic_wave,
            left=Boundary("periodic"), right=Boundary("periodic"), t_end=0.1, g=G,
            flat=True, tags=("conservation",),
        ),
        Scene(
            # t_break = 0.3383 for these data: at t_end = t_break / 2 the wave has steepened but is smooth.
            name="simple-wave", description="Smooth simple wave (J- constant) steepening on a flat periodic bottom, exact before it breaks",
            domain=(0.0, SIMPLE_WAVE["length"]), topography=flat_bottom, initial=partial(simple_wave_start, **SIMPLE_WAVE),
            left=Boundary("periodic"), right=Boundary("periodic"),
            t_end=0.5 * exact.simple_wave_break_time(**SIMPLE_WAVE), g=G,
            exact=partial(exact.simple_wave, **SIMPLE_WAVE), flat=True, tags=("smooth",),
        ),
        Scene(
            name="raised-periodic", description="Periodic wave over a flat bottom raised to Z = 0.5 (momentum conservation with X < 1)",
            domain=(0.0, 1.0), topography=raised_bottom, initial=periodic_wave,
            left=Boundary("periodic"), right=Boundary("periodic"), t_end=0.1, g=G,
            tags=("conservation",),
        ),
        Scene(
            name="flat-closed", description="Hump of water between two walls on a flat bottom (mass conservation)",
            domain=(0.0, 1.0), topography=flat_bottom, initial=water_hump,
            left=Boundary("wall"), right=Boundary("wall"), t_end=0.1, g=G,
            flat=True, tags=("conservation",),
        ),
        Scene(
            name="closed-bump", description="Surface hump over the Goutal-Maurel bump in a closed box (mass conservation with topography)",
            domain=(0.0, 25.0), topography=exact.bump_topography, initial=bump_surface_hump,
            left=Boundary("wall"), right=Boundary("wall"), t_end=20.0, g=G,
            tags=("conservation",),
        ),
    ]


REFERENCES = {
    "goutal-tf": REF_GOUTAL, "goutal-tfs": REF_GOUTAL, "goutal-sf": REF_GOUTAL,
    "lake-immersed": REF_LAKE, "lake-emerged": REF_LAKE, "lake-wavy": REF_LAKE,
    "raised-periodic": REF_CONSERVATION,
    "dam-break": REF_STOKER, "simple-wave": REF_SIMPLE_WAVE,
    "flat-periodic": REF_CONSERVATION, "flat-closed": REF_CONSERVATION, "closed-bump": REF_CONSERVATION,
}


@swebench.hookimpl
def swebench_register(registry):
    for scene in build_scenes():
        registry.add_scene(scene, reference=REFERENCES[scene.name])
