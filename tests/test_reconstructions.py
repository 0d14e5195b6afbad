"""Reconstructions as a plugin kind: registration, the battery (it passes the built-ins and
fails limiters that break a property), and the run key."""

import pytest

from swebench.core.config import LIMITERS, RunConfig
from swebench.core.errors import ConfigError, PluginError
from swebench.core.registry import Registry, load_registry
from swebench.engine.simulate import reconstruction_plugins
from swebench.kit.checks import check
from swebench.kit.checks.reconstruction import (no_new_extrema, scale_invariance, second_order, symmetry,
                                                tvd_region)

BUILT_IN = ("none", "minmod", "vanleer", "mc", "superbee")


@pytest.fixture(scope="module")
def registry():
    return load_registry()


def test_built_ins_are_listed_and_pass_their_battery(registry):
    assert set(BUILT_IN) <= set(registry.names("reconstruction"))
    for name in BUILT_IN:
        report = check(registry, "reconstruction", name)
        assert report.ok, report.format()


def test_the_peers_limiters_are_reconstructions(registry):
    """A study can sweep one limiter name over our schemes and PyClaw's."""
    assert set(LIMITERS) <= set(registry.names("reconstruction"))


def lax_wendroff(a, b):
    return b


def central(a, b):
    return 0.5 * (a + b)


def half_minmod(a, b):
    return 0.0 if a * b <= 0 else 0.5 * (a if abs(a) < abs(b) else b)


def triple(a, b):
    return 0.0 if a * b <= 0 else 3.0 * min(a, b) if a > 0 else 3.0 * max(a, b)


def squared(a, b):
    return 0.0 if a * b <= 0 else a * b / (a + b) * 2.0 * (1.0 + 1e-3 * abs(a))


def upwind_biased(a, b):
    return 0.0 if a * b <= 0 else (a if a > 0 else max(a, b))


@pytest.mark.parametrize("slope, failing", [
    (lax_wendroff, no_new_extrema), (central, no_new_extrema), (half_minmod, second_order),
    (triple, tvd_region), (squared, scale_invariance), (upwind_biased, symmetry)])
def test_the_battery_catches_each_broken_property(slope, failing):
    assert not failing(slope).ok


def test_a_limiter_broken_in_one_property_passes_the_others():
    """Half of minmod is TVD, symmetric and scale invariant: only second order fails."""
    assert all(check(half_minmod).ok for check in (no_new_extrema, tvd_region, scale_invariance, symmetry))


def test_registration_rejects_a_bad_order_or_signature():
    registry = Registry()
    with pytest.raises(PluginError, match="order must be 1"):
        registry.add_reconstruction("x", central, order=3, tvd=False, reference="r")
    with pytest.raises(PluginError, match="takes 3 arguments"):
        registry.add_reconstruction("y", lambda a, b, c: a, order=2, tvd=False, reference="r")


def test_first_order_compiles_no_slope(registry):
    """`none` binds nothing and compiles the loop as before reconstructions existed."""
    assert reconstruction_plugins(RunConfig("dam-break", "hydrostatic-upwind", 10), registry) == ({},
                                                                                               {"RECONSTRUCT": False})
    plugins, flags = reconstruction_plugins(RunConfig("dam-break", "hydrostatic-upwind", 10,
                                                      reconstruction="mc"), registry)
    assert flags == {"RECONSTRUCT": True} and plugins["limited_slope"] is registry.get("reconstruction", "mc").obj


def test_the_run_key_is_checked(registry):
    takes_none = [name for name in registry.names("scheme")
                  if "reconstruction" not in registry.get("scheme", name).obj.defaults]
    with pytest.raises(ConfigError, match="takes no reconstruction"):
        RunConfig("dam-break", takes_none[0], 10, reconstruction="mc").resolve(registry)
    with pytest.raises(ConfigError, match=r"reconstruction = 3 is invalid|a plugin name"):
        RunConfig.from_dict({"scene": "dam-break", "scheme": "sph-wb", "n": 10, "reconstruction": 3})
