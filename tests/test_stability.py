"""Stability maps (swebench.stability): bisection, the stability criterion, the TV measure,
the heat map and the command. All runs are at n = 50 (well under a second each once compiled)."""

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from swebench.analysis import stability
from swebench.core.config import RunConfig
from swebench.runner.run import run
from swebench.runner.study import Study

SPH = dict(scheme="sph-wb", kernel="cubic-spline", h_ratio=1.0)
FV = dict(scheme="hydrostatic-upwind")
PRECISION = (stability.CFL_HI - stability.CFL_LO) / 2 ** stability.BISECTION_STEPS  # 0.0152


@pytest.mark.parametrize("threshold", [0.0731, 0.3, 0.45, 0.7777, 0.99])
def test_bisection_finds_a_synthetic_threshold(threshold):
    calls = []

    def stable(cfl):
        calls.append(cfl)
        return cfl <= threshold

    found = stability.bisect_threshold(stable)
    assert found <= threshold < found + PRECISION
    assert len(calls) == 2 + stability.BISECTION_STEPS


def test_bisection_ends():
    assert stability.bisect_threshold(lambda c: True) == stability.CFL_HI
    assert math.isnan(stability.bisect_threshold(lambda c: False))


@pytest.mark.parametrize("scheme", [SPH, FV], ids=["sph-wb", "hydrostatic-upwind"])
def test_dam_break_hll_is_stable_at_045_and_above(registry, scheme):
    row = stability.stability_of(dict(scene="dam-break", n=50, flux="hll", **scheme), registry)
    assert row["max_stable_cfl"] >= 0.45
    assert row["nonneg_at_045"] is True and row["min_h_045"] >= 0


def test_jittered_dam_break_is_classified_unstable(registry):
    # Measured: SPH with the cubic spline at h = dx on particles jittered by 30 % of the
    # spacing stops on the dam break ("time step vanished") at every CFL, 1.0 included.
    config = RunConfig(scene="dam-break", n=50, flux="hll", layout="jittered", jitter=0.3, cfl=1.0, **SPH)
    scene = registry.get("scene", "dam-break").obj
    result = run(config, registry)
    assert not stability.is_stable(result, scene, 50)
    row = stability.stability_of(config, registry)
    assert math.isnan(row["max_stable_cfl"]) and row["nonneg_at_045"] is False


def test_blow_up_is_unstable(registry):
    # A finite, non-negative, "ok" state with a discharge 20 times the scale is a blow-up.
    scene = registry.get("scene", "dam-break").obj
    result = run(RunConfig(scene="dam-break", n=50, flux="hll", **FV), registry)
    assert stability.is_stable(result, scene, 50)
    result.fields.q = result.fields.q * 0 + 20 * stability.q_scale(scene, 50, 0.05)
    assert not stability.is_stable(result, scene, 50)
    result.fields.q = result.fields.q * 0
    result.fields.h = result.fields.h * 0 - 1e-3
    assert not stability.is_stable(result, scene, 50)


def test_total_variation_on_a_monotone_dam_break(registry):
    # The exact (Stoker) depth is monotone, so TV(h) stays h_l - h_r = 4. Measured at n = 50:
    # Rusanov (monotone) -0.51 % (the end states erode), HLL +0.18 % (a small dip of the
    # middle state behind the shock); both within the 1 % tolerance TV_TOL.
    rusanov = stability.stability_of(dict(scene="dam-break", n=50, flux="rusanov", **FV), registry)
    hll = stability.stability_of(dict(scene="dam-break", n=50, flux="hll", **FV), registry)
    assert -stability.TV_TOL <= rusanov["tv_increase"] <= 1e-6
    assert 0 <= hll["tv_increase"] <= stability.TV_TOL
    assert rusanov["oscillations"] is False and hll["oscillations"] is False
    assert stability.total_variation([2.0, 0.0, 1.0], [1.0, 3.0, 2.0]) == pytest.approx(2.0)  # sorted by x: 3, 2, 1


def test_lake_spurious_currents_are_round_off(registry):
    row = stability.stability_of(dict(scene="lake-emerged", n=50, flux="hll", **SPH), registry)
    assert row["spurious_q"] < 1e-12 and row["oscillations"] == ""
    assert row["max_stable_cfl"] >= 0.45


def _small_study():
    runs = [RunConfig(scene=scene, n=50, flux=flux, **FV) for scene in ("dam-break", "lake-emerged")
            for flux in ("hll", "rusanov")]
    runs.append(RunConfig(scene="dam-break", n=50, flux="hll", layout="jittered", jitter=0.3, **SPH))
    return Study(name="s", description="small stability map", path=Path("s.toml"), plugins=[], runs=runs)


def test_map_and_heat_map(registry, tmp_path):
    df = stability.stability_map(_small_study(), registry)
    assert list(df.columns) == list(stability.COLUMNS) and len(df) == 5
    assert (df["max_stable_cfl"].iloc[:4] >= 0.45).all() and math.isnan(df["max_stable_cfl"].iloc[4])
    paths = stability.stability_figure(df, tmp_path / "figs" / "stability")
    assert [p.suffix for p in paths] == [".png", ".pdf"]
    assert all(p.stat().st_size > 1000 for p in paths)
    assert "| scene" in stability.to_markdown_map(df) and "none" in stability.to_markdown_map(df)


def test_command(tmp_path, capsys):
    import argparse

    study = tmp_path / "st.toml"
    study.write_text('name = "st"\n[defaults]\nn = 50\ncfl = 0.3\n[[sweep]]\nscheme = "hydrostatic-upwind"\n'
                     'flux = ["hll", "roe"]\nscene = "dam-break"\n')
    parser = argparse.ArgumentParser()
    stability.configure_parser(parser)
    args = parser.parse_args([str(study), "-j", "1", "--format", "csv", "--plot", str(tmp_path / "map"),
                              "--results", str(tmp_path / "results")])
    args.plugin = []
    assert args.func(args) == 0
    out, err = capsys.readouterr()
    assert "cfl is set but ignored" in err
    assert (tmp_path / "map.png").is_file() and (tmp_path / "map.pdf").is_file()
    from io import StringIO

    df = pd.read_csv(StringIO(out))
    assert len(df) == 2 and (df["max_stable_cfl"] >= 0.45).all()
    assert np.isfinite(df["tv_increase"]).all()


def test_growth_of_a_small_perturbation_is_instability(registry):
    # Measured at n = 50 (FV, HLL, lake at rest, t = 100 s): a 1e-8 perturbation decays by
    # 0.019 at CFL 0.45 and 0.26 at 1.0, and grows by 6e6 at 1.1, where the run itself still
    # passes the blow-up criterion (spurious q = 0.24 m^2/s, within 10 x q_scale).
    scene = registry.get("scene", "lake-immersed").obj

    def amplification_at(cfl):
        config = RunConfig(scene="lake-immersed", n=50, flux="hll", cfl=cfl, **FV).resolve(registry, "test")
        base = run(config, registry)
        q_ref = stability.q_scale(scene, 50, config.t_end)
        shaken = stability.perturbed_scene(scene, q_ref)
        other = registry.get("scheme", config.scheme).obj.simulate(config, shaken, registry)
        return base, stability.amplification(base, other, scene, shaken, q_ref)

    _, at_045 = amplification_at(0.45)
    _, at_1 = amplification_at(1.0)
    base, at_11 = amplification_at(1.1)
    assert at_045 < 0.1 and at_1 < 1.0
    assert stability.is_stable(base, scene, 50) and at_11 > 1e3 * stability.AMPLIFICATION_TOL
    row = stability.stability_of(dict(scene="lake-immersed", n=50, flux="hll", **FV), registry)
    assert 1.0 - PRECISION <= row["max_stable_cfl"] < 1.1  # the linear limit of first-order upwinding: 1
    assert row["amplification_045"] == pytest.approx(at_045)


def test_perturbation_keeps_dry_points_dry(registry):
    scene = registry.get("scene", "lake-emerged").obj
    x = np.linspace(0.1, 24.9, 200)
    h, q, _ = scene.initial_state(x)
    hp, qp, _ = stability.perturbed_scene(scene, stability.q_scale(scene, 200, 100.0)).initial_state(x)
    dry = h == 0
    assert dry.any() and np.all(hp[dry] == 0) and np.all(qp[dry] == 0)
    assert 0 < np.abs(hp - h)[~dry].max() <= stability.PERTURBATION * h.max()


def test_a_negative_depth_fails_the_run_unless_halvings_are_allowed(registry):
    # Measured: FV HLL on the dam break at CFL 1.5 halves dt 4 times (n = 100) when allowed.
    config = RunConfig(scene="dam-break", n=100, flux="hll", cfl=1.5, max_dt_halvings=None, **FV)
    assert run(config, registry).ok and run(config, registry).diagnostics["dt_reductions"] > 0
    stopped = run(RunConfig(scene="dam-break", n=100, flux="hll", cfl=1.5, **FV), registry)
    assert not stopped.ok and stopped.reason.startswith("negative depth at x = ")
    assert stopped.diagnostics["dt_reductions"] == 0 and stopped.t_reached < 0.05


def test_rows_are_stored_and_not_computed_again(registry, tmp_path, monkeypatch):
    study = _small_study()
    first = stability.stability_map(study, registry, store=tmp_path / "rows")
    assert len(list((tmp_path / "rows").glob("*.json"))) == 5

    def refuse(*args, **kwargs):
        raise AssertionError("a stored row was computed again")

    monkeypatch.setattr(stability, "stability_of", refuse)
    again = stability.stability_map(study, registry, store=tmp_path / "rows")
    pd.testing.assert_frame_equal(first, again)
    # --force recomputes; a combination that crashes gets a row with the error, the others too.
    forced = stability.stability_map(study, registry, store=tmp_path / "rows", force=True)
    assert len(forced) == 5 and forced["reason_045"].str.startswith("error: AssertionError").all()
    assert forced["max_stable_cfl"].isna().all()


def test_the_perturbed_run_takes_the_runs_datum(registry):
    """A datum changes the (H, X) schemes' results by far more than the 1e-8 perturbation:
    a perturbed run without it would make every raised combination look unstable."""
    combination = dict(scene="goutal-tf", n=50, flux="hll", steps=200, datum=0.5, **FV)
    row = stability.stability_of(combination, registry)
    assert row["amplification_045"] < stability.AMPLIFICATION_TOL
    assert row["max_stable_cfl"] >= 0.45
