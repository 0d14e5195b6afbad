"""The two schemes the talk compares (hybrid SPH-FV on particles, hydrostatic upwind FV on
cells), the hydrostatic reconstruction, a further well-balanced FV baseline (spec section 6),
and the fluctuation (f-wave) schemes on cells (docs/numerics.md, "Fluctuation (f-wave)
schemes"). The hydrostatic finite-volume schemes run on 1D and 2D scenes alike
(docs/numerics.md, "Two dimensions on cells")."""

from functools import partial

import swebench
from swebench.core.scheme import Scheme
from swebench.engine.cells2d import simulate_cells_2d
from swebench.engine.particles2d_run import simulate_particles_2d
from swebench.engine.simulate import simulate_cells, simulate_particles


def simulate_finite_volumes(config, scene, registry, reconstruction=False):
    """The cell simulator of the scene's dimension."""
    simulate = simulate_cells_2d if scene.dimension == 2 else simulate_cells
    return simulate(config, scene, registry, reconstruction=reconstruction)


def simulate_hybrid(config, scene, registry):
    """The hybrid SPH-FV simulator of the scene's dimension (docs/numerics.md, "The hybrid
    scheme in two dimensions")."""
    simulate = simulate_particles_2d if scene.dimension == 2 else simulate_particles
    return simulate(config, scene, registry)


SPH_WB = Scheme(
    name="sph-wb",
    summary="well-balanced hybrid SPH-FV scheme on particles (any kernel, h/dx, flux, averages, source)",
    discretisation="particles",
    simulate=simulate_hybrid,
    defaults={"flux": "hll", "kernel": "cubic-spline", "h_ratio": 1.0, "pair_average": "upwind",
              "xbar_average": "well-balancing", "source": "conservative-sph", "layout": "uniform", "jitter": 0.0,
              "renormalise": False, "operator": "sph",
              "reconstruction": "none"},
)

HYDROSTATIC_UPWIND = Scheme(
    name="hydrostatic-upwind",
    summary="hydrostatic upwind finite volumes of Berthon & Foucher on cells",
    discretisation="cells",
    simulate=simulate_finite_volumes,
    defaults={"flux": "hll", "pair_average": "upwind", "source": "berthon-foucher", "reconstruction": "none"},
)


HYDROSTATIC_RECONSTRUCTION = Scheme(
    name="hydrostatic-reconstruction",
    summary="hydrostatic reconstruction of Audusse et al. on cells, on (h, hu) (any flux)",
    discretisation="cells",
    simulate=partial(simulate_finite_volumes, reconstruction=True),
    defaults={"flux": "hll", "reconstruction": "none"},
)

# The fluctuation (f-wave) schemes on particles: the pair term is the f-wave solver, so they
# take no flux, averages or source; the particle set and the pair operator are theirs.
SPH_FWAVE_DEFAULTS = {"kernel": "cubic-spline", "h_ratio": 1.0, "layout": "uniform", "jitter": 0.0,
                      "operator": "sph"}
SPH_FWAVE_REFERENCE = ("Bale, LeVeque, Mitran & Rossmanith (2002) SIAM J. Sci. Comput. 24(3) 955-978 (f-waves); "
                       "LeVeque (2002) Finite Volume Methods for Hyperbolic Problems; on particle pairs: "
                       "docs/numerics.md, 'Fluctuation schemes on particles'")

SPH_FWAVE = Scheme(
    name="sph-fwave",
    summary="f-wave fluctuations on particle pairs, trapezoidal bathymetry term (Bale et al. 2002)",
    discretisation="particles",
    simulate=partial(simulate_particles, fwave="trapezoidal"),
    defaults=SPH_FWAVE_DEFAULTS,
)

SPH_FWAVE_BERNOULLI = Scheme(
    name="sph-fwave-bernoulli",
    summary="f-wave fluctuations on particle pairs, Bernoulli bathymetry term: every moving steady state exact",
    discretisation="particles",
    simulate=partial(simulate_particles, fwave="bernoulli"),
    defaults=SPH_FWAVE_DEFAULTS,
)


FWAVE = Scheme(
    name="fwave",
    summary=("f-wave finite volumes on cells (Clawpack's solver: Roe-Einfeldt waves of the residual, trapezoidal "
             "topography term); second order with a wave limiter (reconstruction)"),
    discretisation="cells",
    simulate=partial(simulate_cells, fwave="trapezoidal"),
    defaults={"reconstruction": "none"},
)

FWAVE_BERNOULLI = Scheme(
    name="fwave-bernoulli",
    summary=("f-wave finite volumes on cells with the Bernoulli topography term: exact on every moving steady "
             "state (same discharge and head); second order with a wave limiter (reconstruction)"),
    discretisation="cells",
    simulate=partial(simulate_cells, fwave="bernoulli"),
    defaults={"reconstruction": "none"},
)

FWAVE_REFERENCE = ("Bale, LeVeque, Mitran & Rossmanith (2002) SIAM J. Sci. Comput. 24(3) 955-978; LeVeque (2002) "
                   "Finite Volume Methods for Hyperbolic Problems, Cambridge University Press; George (2008) "
                   "J. Comput. Phys. 227(6) 3089-3113")


@swebench.hookimpl
def swebench_register(registry):
    registry.add_scheme(SPH_WB, reference=("the talk 'A conservative well-balanced hybrid SPH scheme for the "
                                           "shallow-water model'; Vila (1999) M3AS 9(2) 161-209"),
                        positive_with="positive flux and upwind pair average", order=1, dimensions=(1, 2),
                        threads=True)
    registry.add_scheme(HYDROSTATIC_UPWIND, reference=("Berthon & Foucher (2012) J. Comput. Phys. 231(15) "
                                                       "4993-5015"), positive_with="positive flux", order=1,
                        dimensions=(1, 2), threads=True)
    registry.add_scheme(HYDROSTATIC_RECONSTRUCTION,
                        reference=("Audusse, Bouchut, Bristeau, Klein & Perthame (2004) SIAM J. Sci. Comput. "
                                   "25(6) 2050-2065"), positive_with="positive flux", order=1,
                        well_balanced=True, dimensions=(1, 2), threads=True)
    registry.add_scheme(FWAVE, reference=FWAVE_REFERENCE, positive_with="hydrostatic fallback at dry faces", order=1,
                        well_balanced=True)
    registry.add_scheme(FWAVE_BERNOULLI, reference=(FWAVE_REFERENCE + "; Noelle, Xing & Shu (2007) J. Comput. Phys. "
                                                    "226(1) 29-58 (the equilibrium variables)"),
                        positive_with="hydrostatic fallback at dry faces", order=1, well_balanced=True)
    registry.add_scheme(SPH_FWAVE, reference=SPH_FWAVE_REFERENCE, order=1,
                        positive_with="hydrostatic fallback at pairs that could empty a side", well_balanced=True,
                        threads=True)
    registry.add_scheme(SPH_FWAVE_BERNOULLI, reference=SPH_FWAVE_REFERENCE, order=1,
                        positive_with="hydrostatic fallback at pairs that could empty a side", well_balanced=True,
                        threads=True)
