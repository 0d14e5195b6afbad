"""The engine: compiled and uncompiled loops agree; failures are caught where they happen."""

import numpy as np
import pytest

from swebench.core.config import RunConfig
from swebench.runner.run import run

CASES = [
    dict(scene="goutal-tf", scheme="sph-wb"),
    dict(scene="goutal-tfs", scheme="sph-wb", kernel="wendland-talk", h_ratio=1.5, layout="jittered", jitter=0.1),
    dict(scene="lake-emerged", scheme="sph-wb", flux="suliciu"),
    dict(scene="dam-break", scheme="sph-wb", source="pointwise-sph", flux="rusanov"),
    dict(scene="goutal-sf", scheme="hydrostatic-upwind"),
    dict(scene="goutal-tf", scheme="hydrostatic-upwind", source="berthon-foucher-faces", flux="hlle"),
    dict(scene="dam-break", scheme="hydrostatic-upwind", source="pointwise-fv", flux="roe"),
    dict(scene="goutal-tfs", scheme="hydrostatic-reconstruction", flux="suliciu"),
    dict(scene="ritter", scheme="hydrostatic-reconstruction"),
]


@pytest.mark.parametrize("case", CASES, ids=lambda c: "-".join(str(v) for v in c.values()))
def test_compiled_and_python_loops_agree(registry, case):
    compiled = run(RunConfig(n=40, steps=30, **case), registry)
    python = run(RunConfig(n=40, steps=30, compiled=False, **case), registry)
    assert compiled.ok and python.ok
    scale = np.abs(python.fields.h).max() + np.abs(python.fields.q).max()
    assert np.abs(compiled.fields.h - python.fields.h).max() <= 1e-13 * scale
    assert np.abs(compiled.fields.q - python.fields.q).max() <= 1e-13 * scale


def test_a_blow_up_is_recorded_with_reason_time_and_place(registry):
    result = run(RunConfig(scene="dam-break", scheme="hydrostatic-upwind", flux="exploding", n=50), registry)
    assert result.status == "failed"
    assert "non-finite" in result.reason
    assert 0 < result.fail_time < 0.05
    assert 0.3 < result.fail_x < 0.8  # near the dam, where the discharge grows fastest
    record = result.record()
    assert record["status"] == "failed" and record["fail_time"] == result.fail_time


@pytest.mark.parametrize("scheme", ["sph-wb", "hydrostatic-upwind", "hydrostatic-reconstruction"])
def test_a_negative_depth_fails_the_run_by_default_with_its_place_and_time(registry, scheme):
    config = RunConfig(scene="dam-break", scheme=scheme, n=200, cfl=1.5)
    assert config.max_dt_halvings == 0
    result = run(config, registry)
    assert result.status == "failed" and result.diagnostics["dt_reductions"] == 0
    assert result.reason.startswith("negative depth")
    assert f"x = {result.fail_x:.6g}" in result.reason and f"t = {result.fail_time:.6g}" in result.reason
    assert abs(result.fail_x - 0.5) < 0.05 and 0 < result.fail_time < 0.01  # at the dam, at once


@pytest.mark.parametrize("scheme", ["sph-wb", "hydrostatic-upwind", "hydrostatic-reconstruction"])
def test_halving_the_time_step_is_opt_in_and_changes_the_result(registry, scheme):
    # Measured (n = 200, CFL 1.5): 9-10 halvings let the run finish "ok" with an L1 depth
    # error 2.9-3.1 times the one at CFL 0.45: the halvings hide an unstable CFL.
    hidden = run(RunConfig(scene="dam-break", scheme=scheme, n=200, cfl=1.5, max_dt_halvings=None), registry)
    careful = run(RunConfig(scene="dam-break", scheme=scheme, n=200), registry)
    assert hidden.ok and 9 <= hidden.diagnostics["dt_reductions"] <= 10
    assert careful.ok and careful.diagnostics["dt_reductions"] == 0
    assert 2.8 < hidden.metrics["l1_h"] / careful.metrics["l1_h"] < 3.2
    budget = run(RunConfig(scene="dam-break", scheme=scheme, n=200, cfl=1.5, max_dt_halvings=3), registry)
    assert budget.status == "failed" and budget.diagnostics["dt_reductions"] == 3
    assert "after 3 time-step halvings" in budget.reason


def test_steady_stop_reaches_the_same_state_sooner(registry):
    full = run(RunConfig(scene="goutal-sf", scheme="hydrostatic-upwind", n=100), registry)
    early = run(RunConfig(scene="goutal-sf", scheme="hydrostatic-upwind", n=100, steady_tol=1e-9), registry)
    assert early.ok and early.t_reached < full.t_reached
    assert early.metrics["l2_q"] == pytest.approx(full.metrics["l2_q"], rel=1e-6)


def test_mass_balance_accounts_for_boundary_fluxes(registry):
    for scheme in ("sph-wb", "hydrostatic-upwind"):
        result = run(RunConfig(scene="goutal-tf", scheme=scheme, n=100, t_end=50.0), registry)
        assert abs(result.metrics["mass_balance"]) < 1e-12


def test_long_runs_report_status_lines_between_chunks(registry, monkeypatch, caplog):
    import swebench.engine.simulate as simulate

    monkeypatch.setattr(simulate, "CHUNK_WORK", 2000.0)  # a chunk of ~10 steps
    monkeypatch.setattr(simulate, "STATUS_EVERY", 0.0)
    chunked = None
    with caplog.at_level("INFO", logger="swebench.run"):
        chunked = run(RunConfig(scene="goutal-sf", scheme="sph-wb", n=100, steps=200), registry)
    assert any("ns per particle-step" in r.getMessage() and "dt =" in r.getMessage() for r in caplog.records)
    monkeypatch.setattr(simulate, "CHUNK_WORK", 5e7)
    whole = run(RunConfig(scene="goutal-sf", scheme="sph-wb", n=100, steps=200), registry)
    assert chunked.cost["steps"] == whole.cost["steps"] == 200
    assert np.array_equal(chunked.fields.q, whole.fields.q)  # chunks change nothing


def test_every_run_records_what_it_cost(registry):
    result = run(RunConfig(scene="goutal-tf", scheme="sph-wb", n=100, steps=50), registry)
    cost = result.cost
    assert cost["steps"] == 50 and cost["wall_loop"] > 0 and cost["ns_per_particle_step"] > 0
    assert cost["wall_total"] >= cost["wall_setup"] + cost["wall_compile"] + cost["wall_loop"] - 1e-9
    # 100 particles + ghosts: a few kB of loop arrays, inside a process of at least tens of MB.
    assert 0 < cost["memory_mb"] < 1 < cost["max_rss_mb"]
    assert set(cost) <= set(result.record())
