"""Datum dependence: the run key ``datum`` adds a constant to the topography (the same
physical problem); the (H, X) schemes change with it, the hydrostatic reconstruction does not."""

from pathlib import Path

import numpy as np
import pytest

from swebench.core.config import RunConfig
from swebench.core.errors import ConfigError
from swebench.kit.checks import check
from swebench.runner.run import run
from swebench.runner.study import load_study

STUDY = Path(__file__).parents[1] / "studies" / "datum.toml"
SPH = dict(scheme="sph-wb", kernel="cubic-spline", h_ratio=1.0)
FV = dict(scheme="hydrostatic-upwind")


def _tf_l2(registry, datum, **scheme):
    return run(RunConfig(scene="goutal-tf", n=200, flux="hll", datum=datum, **scheme), registry).metrics["l2_q"]


def test_datum_raises_the_topography_and_keeps_the_depth(registry):
    # On the lake at rest the depth stays the initial one, so it shows what the run started from.
    plain = run(RunConfig(scene="lake-immersed", n=50, steps=10, **FV), registry)
    raised = run(RunConfig(scene="lake-immersed", n=50, steps=10, datum=0.5, **FV), registry)
    np.testing.assert_allclose(raised.fields.z, plain.fields.z + 0.5, rtol=0, atol=1e-15)
    h0, _, _ = registry.get("scene", "lake-immersed").obj.initial_state(plain.fields.x)
    assert raised.ok and np.abs(raised.fields.h - h0).max() < 1e-13
    assert raised.record()["datum"] == 0.5


@pytest.mark.parametrize("value", ["high", float("nan"), True])
def test_a_bad_datum_is_refused_with_one_message(value):
    with pytest.raises(ConfigError, match="datum"):
        RunConfig.from_dict({"scene": "goutal-tf", "scheme": "sph-wb", "n": 10, "datum": value})


def test_a_datum_that_makes_a_dry_bed_non_positive_is_refused(registry):
    # Ritter's dry bed sits at Z = 0.01 (z_shift): a datum of -0.01 puts it at Z = 0.
    with pytest.raises(ConfigError, match=r"datum = -0\.01"):
        RunConfig(scene="ritter", n=20, datum=-0.01, **FV).resolve(registry)


def test_hydrostatic_reconstruction_is_datum_invariant(registry):
    base = run(RunConfig(scene="goutal-tfs", scheme="hydrostatic-reconstruction", n=200), registry)
    for datum in (0.1, 2.0):
        raised = run(RunConfig(scene="goutal-tfs", scheme="hydrostatic-reconstruction", n=200, datum=datum), registry)
        assert np.abs(raised.fields.q - base.fields.q).max() <= 1e-12 * np.abs(base.fields.q).max()
        assert raised.metrics["l2_q"] == pytest.approx(base.metrics["l2_q"], rel=1e-12)


@pytest.mark.parametrize("scheme, increases", [(SPH, (0.066, 0.278, 0.678)), (FV, (0.065, 0.274, 0.670))],
                         ids=["sph-wb", "hydrostatic-upwind"])
def test_hx_schemes_depend_on_the_datum_as_the_readme_says(registry, scheme, increases):
    # README Findings: the TF L2 error of q grows by these fractions at s = 0.1, 0.5, 2 (measured).
    base = _tf_l2(registry, 0.0, **scheme)
    for datum, increase in zip((0.1, 0.5, 2.0), increases):
        assert _tf_l2(registry, datum, **scheme) / base - 1 == pytest.approx(increase, abs=0.003)


def test_datum_does_not_explain_the_hydrostatic_upwind_tfs_cell(registry):
    # Published 4.68E-2 / 2.85E-2: L-inf is met near s = 0.4 but L2 only near s = 1.2, and
    # at s = 2 the cell moves to 4.41E-2 / 1.85E-2.
    def cell(datum):
        m = run(RunConfig(scene="goutal-tfs", n=200, datum=datum, **FV), registry).metrics
        return m["l2_q"], m["linf_q"]

    l2, linf = cell(0.4)
    assert linf == pytest.approx(2.85e-2, rel=0.01) and l2 == pytest.approx(5.06e-2, rel=0.01)
    l2, linf = cell(1.2)
    assert l2 == pytest.approx(4.68e-2, rel=0.01) and linf == pytest.approx(2.18e-2, rel=0.01)
    l2, linf = cell(2.0)
    assert l2 == pytest.approx(4.41e-2, rel=0.01) and linf == pytest.approx(1.85e-2, rel=0.01)


def test_battery_reports_datum_invariance_as_a_measurement(registry):
    name = "datum[goutal-tf, s = 0.5]"
    invariant = check(registry, "scheme", "hydrostatic-reconstruction")
    assert invariant[name].measured == "invariant" and invariant.ok
    for scheme in ("sph-wb", "hydrostatic-upwind"):
        report = check(registry, "scheme", scheme)
        measured = report[name]
        assert report.ok and measured.outcome == "not declared"
        assert 0.04 < measured.measured < 0.05  # relative change of the fields, measured 4.3E-2 / 4.5E-2


def test_the_datum_study_is_valid():
    study = load_study(STUDY)
    assert len(study.runs) == 38
    assert {run.datum for run in study.runs} == {0.0, 0.1, 0.4, 0.5, 1.2, 2.0}


# -- two dimensions ------------------------------------------------------------------------------
# On the 2D hydrostatic upwind loop the default tests of tests/test_cells2d.py compile (HLL, no
# dry cells): nothing new to compile.

def test_datum_in_2d_raises_the_topography_and_keeps_the_depth(registry):
    # Z(x, y) + s at every cell, the initial depth and discharges the scene's own; the lake
    # stays at rest (its surface is h + Z + s everywhere) and the record keeps the datum.
    plain = run(RunConfig(scene="lake-immersed-2d", n=8, steps=10, **FV), registry)
    raised = run(RunConfig(scene="lake-immersed-2d", n=8, steps=10, datum=0.5, **FV), registry)
    np.testing.assert_allclose(raised.fields.z, plain.fields.z + 0.5, rtol=0, atol=1e-15)
    h0, hu0, hv0, _ = registry.get("scene", "lake-immersed-2d").obj.initial_state(*raised.fields.positions.T)
    assert raised.ok and np.abs(raised.fields.h - h0).max() < 1e-13
    assert max(np.abs(raised.fields.q).max(), np.abs(raised.fields.hv).max()) < 1e-13
    assert raised.record()["datum"] == 0.5 and raised.record()["dimension"] == 2


def test_each_row_of_an_extruded_bump_with_a_datum_is_the_1d_run_with_that_datum(registry):
    # The (H, X) scheme depends on the datum (H = h + Z + s): the 2D rows follow the 1D run with
    # the same s (1e-12 relative), which differs from the run without it.
    config = dict(n=50, t_end=10.0, datum=0.5, **FV)
    one = run(RunConfig(scene="goutal-tf", **config), registry)
    two = run(RunConfig(scene="goutal-tf-2d", **config), registry)
    ny = np.unique(two.fields.positions[:, 1]).size
    for field_2d, field_1d in ((two.fields.h, one.fields.h), (two.fields.q, one.fields.q)):
        rows = field_2d.reshape(-1, ny)
        np.testing.assert_allclose(rows, np.repeat(field_1d[:, None], ny, axis=1), rtol=1e-12, atol=0)
    without = run(RunConfig(scene="goutal-tf", **dict(config, datum=0.0)), registry)
    assert np.abs(without.fields.q - one.fields.q).max() > 1e-6 * np.abs(one.fields.q).max()


@pytest.mark.slow  # the 2D hydrostatic reconstruction loop: a combination of its own to compile
def test_hydrostatic_reconstruction_is_datum_invariant_in_2d(registry):
    config = dict(scene="goutal-tfs-2d", scheme="hydrostatic-reconstruction", n=60, t_end=10.0)
    base = run(RunConfig(**config), registry)
    for datum in (0.1, 2.0):
        raised = run(RunConfig(datum=datum, **config), registry)
        for field in ("q", "hv", "h"):
            a, b = getattr(raised.fields, field), getattr(base.fields, field)
            assert np.abs(a - b).max() <= 1e-12 * max(np.abs(b).max(), 1e-300), (datum, field)
        assert raised.metrics["l2_q"] == pytest.approx(base.metrics["l2_q"], rel=1e-12)
