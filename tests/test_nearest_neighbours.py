"""With nearest neighbours (cubic spline, h = dx, lattice) the hybrid SPH scheme has the
finite-volume flux term exactly; the two sources agree where the free surface is locally
flat (flat bottoms, raised or not, and lakes at rest) and differ elsewhere (README,
Findings; docs/numerics.md)."""

import numpy as np
import pytest

from swebench.core.config import RunConfig
from swebench.runner.run import run

SPH = dict(scheme="sph-wb", kernel="cubic-spline", h_ratio=1.0)
FV = dict(scheme="hydrostatic-upwind")


def _difference(registry, scene, **config):
    a = run(RunConfig(scene=scene, n=200, **SPH, **config), registry)
    b = run(RunConfig(scene=scene, n=200, **FV, **config), registry)
    assert a.ok and b.ok
    return float(np.abs(a.fields.h - b.fields.h).max()), float(np.abs(a.fields.q - b.fields.q).max())


@pytest.mark.parametrize("scene, config", [
    ("dam-break", {}), ("dam-break", {"datum": 0.5}), ("dam-break-strong", {}),
    ("flat-periodic", {"steps": 500}), ("raised-periodic", {"steps": 500}),
    ("lake-immersed", {"steps": 1000}), ("lake-emerged", {"steps": 1000})])
def test_the_schemes_coincide_to_round_off_where_the_surface_is_locally_flat(registry, scene, config):
    dh, dq = _difference(registry, scene, **config)  # measured: at most 1.1E-13 / 3.5E-13
    assert dh < 1e-12 and dq < 1e-12


@pytest.mark.parametrize("scene, dh_measured, dq_measured", [
    ("goutal-tf", 2.02e-3, 1.14e-4), ("goutal-tfs", 1.52e-2, 7.97e-3), ("goutal-sf", 8.82e-4, 1.06e-4)])
def test_the_sources_differ_over_the_bump(registry, scene, dh_measured, dq_measured):
    # t = 600 s, HLL: max |h_SPH - h_FV| and max |q_SPH - q_FV| over the domain.
    dh, dq = _difference(registry, scene)
    assert dh == pytest.approx(dh_measured, rel=0.02) and dq == pytest.approx(dq_measured, rel=0.02)
