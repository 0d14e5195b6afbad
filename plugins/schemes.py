"""The two schemes the talk compares (hybrid SPH-FV on particles, hydrostatic upwind FV on
cells) and the hydrostatic reconstruction, a further well-balanced FV baseline (spec section 6)."""

from functools import partial

import swebench
from swebench.core.scheme import Scheme
from swebench.engine.simulate import simulate_cells, simulate_particles

SPH_WB = Scheme(
    name="sph-wb",
    summary="well-balanced hybrid SPH-FV scheme on particles (any kernel, h/dx, flux, averages, source)",
    discretisation="particles",
    simulate=simulate_particles,
    defaults={"flux": "hll", "kernel": "cubic-spline", "h_ratio": 1.0, "pair_average": "upwind",
              "xbar_average": "well-balancing", "source": "conservative-sph", "layout": "uniform", "jitter": 0.0,
              "renormalise": False, "operator": "sph",
              "reconstruction": "none"},
)

HYDROSTATIC_UPWIND = Scheme(
    name="hydrostatic-upwind",
    summary="hydrostatic upwind finite volumes of Berthon & Foucher on cells",
    discretisation="cells",
    simulate=simulate_cells,
    defaults={"flux": "hll", "pair_average": "upwind", "source": "berthon-foucher", "reconstruction": "none"},
)


HYDROSTATIC_RECONSTRUCTION = Scheme(
    name="hydrostatic-reconstruction",
    summary="hydrostatic reconstruction of Audusse et al. on cells, on (h, hu) (any flux)",
    discretisation="cells",
    simulate=partial(simulate_cells, reconstruction=True),
    defaults={"flux": "hll", "reconstruction": "none"},
)


@swebench.hookimpl
def swebench_register(registry):
    registry.add_scheme(SPH_WB, reference=("the talk 'A conservative well-balanced hybrid SPH scheme for the "
                                           "shallow-water model'; Vila (1999) M3AS 9(2) 161-209"),
                        positive_with="positive flux and upwind pair average", order=1)
    registry.add_scheme(HYDROSTATIC_UPWIND, reference=("Berthon & Foucher (2012) J. Comput. Phys. 231(15) "
                                                       "4993-5015"), positive_with="positive flux", order=1)
    registry.add_scheme(HYDROSTATIC_RECONSTRUCTION,
                        reference=("Audusse, Bouchut, Bristeau, Klein & Perthame (2004) SIAM J. Sci. Comput. "
                                   "25(6) 2050-2065"), positive_with="positive flux", order=1,
                        well_balanced=True)
