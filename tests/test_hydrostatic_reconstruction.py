"""The hydrostatic reconstruction (Audusse et al. 2004), the further well-balanced FV
baseline of spec section 6: lake at rest (dry crest included) with every flux, mass
conservation, first order on the bumps, and the configuration it accepts."""

import numpy as np
import pytest

from swebench.core.config import RunConfig
from swebench.core.errors import ConfigError
from swebench.runner.run import run

from test_well_balanced import FLUXES, ROUND_OFF, lake_deviation

HR = "hydrostatic-reconstruction"


@pytest.mark.parametrize("scene", ["lake-immersed", "lake-emerged", "lake-wavy"])
@pytest.mark.parametrize("flux", FLUXES)
def test_keeps_the_lake_at_rest(registry, scene, flux):
    q_max, surface = lake_deviation(registry, scene=scene, scheme=HR, n=80, flux=flux)
    assert q_max < ROUND_OFF and surface < ROUND_OFF


@pytest.mark.parametrize("scene", ["lake-wavy", "dam-break-strong", "ritter"])
def test_mass_is_conserved(registry, scene):
    result = run(RunConfig(scene=scene, scheme=HR, n=100), registry)
    assert result.ok and abs(result.metrics["mass_balance"]) < 1e-12


@pytest.mark.parametrize("scene", ["goutal-sf", "goutal-tf"])
def test_first_order_on_the_bumps(registry, scene):
    errors = [run(RunConfig(scene=scene, scheme=HR, n=n, steady_tol=1e-8), registry).metrics["l2dx_q"]
              for n in (100, 200, 400)]
    rates = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all((0.8 <= rates) & (rates <= 1.2)), rates


def test_takes_a_flux_and_nothing_else(registry):
    RunConfig(scene="goutal-tf", scheme=HR, n=50, flux="rusanov").resolve(registry)
    for key, value in (("source", "berthon-foucher"), ("pair_average", "upwind"), ("kernel", "cubic-spline")):
        with pytest.raises(ConfigError, match=f"{key} is set"):
            RunConfig(scene="goutal-tf", scheme=HR, n=50, **{key: value}).resolve(registry)
