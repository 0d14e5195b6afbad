"""The speed tools: the benchmark command and the work-precision study (numbers, not timings)."""

import io
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from swebench.engine.fused import fused_hydrostatic_upwind, fused_sph_nearest
from swebench.core.config import RunConfig
from swebench.engine import simulate
from swebench.runner.run import run

ROOT = Path(__file__).parents[1]


def _lake_over_the_bump(n):
    """dx, Z and the TF scene's initial (h, q) at n cell centres, for the fused loops."""
    dx = 25.0 / n
    x = (np.arange(n) + 0.5) * dx
    z = np.where((x > 8) & (x < 12), 0.2 - 0.05 * (x - 10) ** 2, 0.0)
    return dx, z, np.maximum(0.66 - z, 0.0), np.zeros(n)


def test_fused_reference_loop_computes_what_the_engine_computes(registry):
    # The benchmark's speed floor must be the same scheme, or the ratio means nothing.
    n = 200
    dx, z, h, q = _lake_over_the_bump(n)
    fused_hydrostatic_upwind(h, q, z, dx, 2000, 9.81, 0.45, 1.53, 0.66)
    engine = run(RunConfig(scene="goutal-tf", scheme="hydrostatic-upwind", n=n, steps=2000), registry)
    assert np.abs(engine.fields.h - h).max() < 1e-13
    assert np.abs(engine.fields.q - q).max() < 1e-13


def test_bench_prints_comparable_csv():
    out = subprocess.run([sys.executable, "-m", "swebench", "bench", "--sizes", "50", "--budget", "2e4",
                          "--no-cold", "-j", "1"], cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    df = pd.read_csv(io.StringIO(out.stdout))
    assert set(df.benchmark) == {"fused_reference", "step_cost", "table_warm"}
    costs = df[df.benchmark == "step_cost"]
    assert set(costs.scheme) == {"hydrostatic-upwind", "sph-wb", "hydrostatic-reconstruction"}
    plain = costs[costs.h_ratio.isna()]
    assert (plain.ratio_to_fused_fv.astype(float) > 0).all()
    assert plain.set_index("scheme").ratio_to_fused.isna()["hydrostatic-reconstruction"]
    assert (costs.ns_per_particle_step.astype(float) > 0).all()
    # h/dx = 1, 1.5, 2, 3 reach 1, 2, 3, 5 neighbours on each side
    ratios = costs[costs.h_ratio.notna()].sort_values("h_ratio")
    assert list(np.round(ratios.pairs_per_particle.astype(float))) == [1, 2, 3, 5]
    assert float(df[df.benchmark == "table_warm"].wall_s.iloc[0]) > 0
    # Progress on stderr, one line per measurement, the CSV alone on stdout.
    progress = [line for line in out.stderr.splitlines() if line.startswith("bench: ")]
    assert len(progress) == len(df)
    assert progress[0].startswith("bench: fused_reference hand-fused hydrostatic-upwind n=50 ")


def test_speed_study_writes_table_and_figures(tmp_path):
    study = tmp_path / "wp.toml"
    study.write_text('name = "wp"\n[defaults]\nscene = "goutal-sf"\nsteady_tol = 1e-6\n'
                     '[[sweep]]\nscheme = ["hydrostatic-upwind", "sph-wb"]\nn = [25, 50]\n')
    out = subprocess.run([sys.executable, "-m", "swebench", "speed", str(study), "-j", "1",
                          "--results", str(tmp_path / "results"), "--figures", str(tmp_path / "figures")],
                         cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    table = pd.read_csv(tmp_path / "results" / "wp" / "work_precision.csv")
    assert len(table) == 4 and set(table.combination) == {"hydrostatic-upwind", "sph-wb"}
    assert (table.jobs == 1).all() and (table.cpu_loop > 0).all()
    for _, group in table.groupby("combination"):
        errors = group.sort_values("n").l2dx_q.to_numpy()
        assert errors[1] < errors[0]  # more particles, smaller error
    for ext in ("png", "pdf"):
        assert (tmp_path / "figures" / "wp" / f"work_precision.{ext}").stat().st_size > 1000


def test_fused_sph_loop_computes_what_the_engine_computes(registry):
    n = 200
    dx, z, h, q = _lake_over_the_bump(n)
    w = 0.5 / dx  # dx W'(-dx), cubic spline with h = dx
    fused_sph_nearest(h, q, z, -w, w, 2000, 9.81, 0.45, 1.53, 0.66)
    engine = run(RunConfig(scene="goutal-tf", scheme="sph-wb", n=n, steps=2000), registry)
    assert np.abs(engine.fields.h - h).max() < 1e-13
    assert np.abs(engine.fields.q - q).max() < 1e-13


@pytest.mark.parametrize("h_ratio", [1.0, 1.5])
def test_lattice_shortcuts_compute_what_the_general_neighbour_loop_computes(registry, monkeypatch, h_ratio):
    # NB_WIDTH (unrolled loop) and NEAREST_LATTICE (no pair lookup) against the CSR path.
    config = RunConfig(scene="goutal-tfs", scheme="sph-wb", n=120, steps=3000, h_ratio=h_ratio)
    measured = simulate.neighbour_layout
    seen = []
    monkeypatch.setattr(simulate, "neighbour_layout", lambda nb: seen.append(measured(nb)) or seen[-1])
    fast = run(config, registry)
    assert seen == [{"NB_WIDTH": 2 if h_ratio == 1.0 else 4, "NEAREST_LATTICE": h_ratio == 1.0}]
    monkeypatch.setattr(simulate, "neighbour_layout", lambda nb: {"NB_WIDTH": 0, "NEAREST_LATTICE": False})
    general = run(config, registry)
    assert np.abs(fast.fields.h - general.fields.h).max() < 1e-13
    assert np.abs(fast.fields.q - general.fields.q).max() < 1e-13
    assert fast.diagnostics == general.diagnostics


def test_jittered_particles_take_the_general_neighbour_loop(registry, monkeypatch):
    measured = simulate.neighbour_layout
    seen = []
    monkeypatch.setattr(simulate, "neighbour_layout", lambda nb: seen.append(measured(nb)) or seen[-1])
    run(RunConfig(scene="goutal-tf", scheme="sph-wb", n=100, steps=10, layout="jittered", jitter=0.3,
                  h_ratio=1.5), registry)
    assert seen == [{"NB_WIDTH": 0, "NEAREST_LATTICE": False}]


# -- timings a figure can compare ----------------------------------------------------------

def test_every_run_records_the_process_cpu_time_of_its_time_loop(registry):
    cost = run(RunConfig(scene="goutal-sf", scheme="hydrostatic-upwind", n=200, steps=3000), registry).cost
    # One process, one thread: its CPU time cannot exceed the wall time (timer resolution aside).
    assert 0 < cost["cpu_loop"] <= cost["wall_loop"] + 1e-3


def _synthetic_table():
    """Two combinations with the same errors and costs (FV and SPH with nearest neighbours
    coincide) and a third one: the case where labels of N overprinted."""
    rows = []
    for combination, factor in (("hydrostatic-upwind", 1.0), ("sph-wb", 1.0), ("sph-wb h_ratio=2.0", 3.0)):
        for n in (50, 100, 200, 400):
            rows.append({"combination": combination, "n": n, "cpu_loop": factor * 1e-4 * n, "wall_loop": 1e-4 * n,
                         "l2dx_q": factor / n, "l2dx_h": 0.1 * factor / n, "jobs": 1})
    return pd.DataFrame(rows)


def test_work_precision_figure_labels_each_point_once_and_keeps_the_legend_off_the_data(tmp_path, monkeypatch):
    from swebench.analysis import speed

    figures = []
    monkeypatch.setattr(speed, "save_figure", lambda fig, stem: figures.append(fig) or [])
    speed.work_precision_figure(_synthetic_table(), tmp_path / "wp", "test")
    fig = figures[0]
    fig.canvas.draw()
    axes = fig.axes[:2]
    for ax in axes:
        assert ax.get_xlabel() == speed.COST_LABEL
        texts = [(t.get_text(), t.xy) for t in ax.texts]
        assert all(text.count("N") == 1 for text, _ in texts)
        # The first and last N of the two coinciding lines are labelled once, the third line's twice.
        assert sorted(text for text, _ in texts) == ["N=400", "N=400", "N=50", "N=50"]
        assert len(set(texts)) == len(texts)
    legend = fig.legends[0]
    box = legend.get_window_extent()
    assert not any(box.overlaps(ax.get_window_extent()) for ax in axes)
    assert "jobs = 1" in fig._suptitle.get_text()


def test_timing_note_says_when_runs_were_timed_together():
    from swebench.analysis.speed import timing_note

    assert timing_note(pd.DataFrame({"jobs": [1, 1]})) == "timed one run at a time (jobs = 1)"
    assert "contended" in timing_note(pd.DataFrame({"jobs": [1, 2]}))
    assert "unknown" in timing_note(pd.DataFrame({"n": [1]}))


def test_speed_times_one_run_at_a_time_unless_told(tmp_path):
    import argparse

    from swebench.analysis import speed

    parser = argparse.ArgumentParser()
    speed.configure_parser(parser)
    assert parser.parse_args(["s.toml"]).jobs == 1 and parser.parse_args(["s.toml", "-j", "2"]).jobs == 2


# -- cost at equal error -------------------------------------------------------------------

def test_cost_at_error_interpolates_log_log_and_never_extrapolates():
    from swebench.analysis.speed import cost_at_error

    # error = 1 / cost^2: the cost at error e is e^(-1/2) exactly on a log-log line.
    costs = [1.0, 10.0, 100.0]
    errors = [1.0, 1e-2, 1e-4]
    assert cost_at_error(costs, errors, 1e-3)[0] == pytest.approx(10 ** 1.5, rel=1e-12)
    assert cost_at_error(costs, errors, 1e-2) == (pytest.approx(10.0, rel=1e-12), False)
    assert np.isnan(cost_at_error(costs, errors, 1e-5)[0])  # below the finest run: not reached
    # Above the coarsest run's error: its cost is an upper bound (a coarser run would be cheaper).
    assert cost_at_error(costs, errors, 2.0) == (1.0, True)


def test_equal_error_table_gives_each_combination_its_cost_relative_to_the_reference():
    from swebench.analysis.speed import equal_error_table
    from swebench.core.errors import ConfigError

    rows = []
    for scene in ("goutal-sf", "goutal-tf"):
        for n in (100, 200, 400, 800):
            # The reference costs n, error 1/n; "fast" costs n/10 for the same errors, "slow"
            # reaches error 1/n at cost 4n.
            rows.append({"scene": scene, "combination": "pyclaw-fwave order=2", "n": n, "cpu_loop": float(n),
                         "l1_h": 1.0 / n})
            rows.append({"scene": scene, "combination": "fast", "n": n, "cpu_loop": n / 10.0, "l1_h": 1.0 / n})
            rows.append({"scene": scene, "combination": "slow", "n": n, "cpu_loop": 4.0 * n, "l1_h": 1.0 / n})
    table = pd.DataFrame(rows)
    equal = equal_error_table(table, "pyclaw")
    assert list(equal.columns) == ["scene", "reference_n", "l1_h", "reference_cost", "fast", "slow"]
    assert len(equal) == 8 and set(equal.scene) == {"goutal-sf", "goutal-tf"}
    assert np.allclose(equal["fast"], 0.1, rtol=1e-12) and np.allclose(equal["slow"], 4.0, rtol=1e-12)
    # A combination more accurate than the reference at its coarsest run is bounded, not interpolated.
    exact = pd.DataFrame([{"scene": "goutal-sf", "combination": "exact", "n": n, "cpu_loop": n / 100.0, "l1_h": 1e-13}
                          for n in (100, 200)])
    bounded = equal_error_table(pd.concat([table, exact]), "pyclaw")
    assert list(bounded[bounded.scene == "goutal-sf"]["exact"]) == ["<= 0.01", "<= 0.005", "<= 0.0025", "<= 0.00125"]
    with pytest.raises(ConfigError, match="matches 0 combinations"):
        equal_error_table(table, "clawpack")
    with pytest.raises(ConfigError, match="matches 2 combinations"):
        equal_error_table(table, "s")


@pytest.mark.slow
def test_bench_orders_times_each_scheme_at_both_orders():
    out = subprocess.run([sys.executable, "-m", "swebench", "bench", "--sizes", "50", "--budget", "2e4", "--no-cold",
                          "-j", "1", "--orders"], cwd=ROOT, capture_output=True, text=True, timeout=900)
    assert out.returncode == 0, out.stderr
    df = pd.read_csv(io.StringIO(out.stdout))
    orders = df[df.benchmark == "order_cost"]
    second = orders[orders.order == 2]
    assert set(second.scheme) == {"hydrostatic-upwind", "hydrostatic-reconstruction", "sph-wb", "fwave",
                                  "fwave-bernoulli"}
    assert (second.ratio_to_first_order.astype(float) > 1.0).all()
    assert set(orders[orders.order == 1].scheme) >= {"sph-fwave", "sph-fwave-bernoulli"}


# -- two dimensions ------------------------------------------------------------------------

def test_fused_2d_loop_computes_what_the_generated_2d_loop_computes(registry):
    # 120 steps: the pulse has reached the hump, so both axes' fluxes and sources are at work.
    from swebench.analysis.bench import SCENE_2D, fused_2d_state
    from swebench.engine.fused import fused_hydrostatic_upwind_2d

    h, qx, qy, z, dx, dy, g = fused_2d_state(registry, 40)
    fused_hydrostatic_upwind_2d(h, qx, qy, z, dx, dy, 120, g, 0.45)
    engine = run(RunConfig(scene=SCENE_2D, scheme="hydrostatic-upwind", n=40, steps=120), registry)
    shape = (h.shape[0] - 2, h.shape[1] - 2)
    assert np.abs(qy).max() > 1e-4  # the y-momentum is not trivially zero
    for generated, fused in ((engine.fields.h, h), (engine.fields.q, qx), (engine.fields.hv, qy)):
        assert np.abs(generated.reshape(shape) - fused[1:-1, 1:-1]).max() < 1e-13


def test_bench_2d_rows_give_cell_and_pair_costs_against_the_fused_2d_loop_and_1d(registry):
    from swebench.analysis.bench import bench_2d

    rows = pd.DataFrame(bench_2d(registry, sizes=(20,), schemes=("hydrostatic-upwind",), budget=2e3, repeat=1))
    assert list(rows.benchmark) == ["fused_reference_2d", "step_cost_2d", "step_cost_1d"]
    fused, two, one = (rows.iloc[k] for k in range(3))
    assert fused.cells == two.cells == one.n == 20 * 10 and list(rows.dimension) == [2, 2, 1]
    # Faces per cell: (21 * 10 + 20 * 11) / 200 in 2D, (n + 1) / n in 1D.
    assert fused.pairs_per_particle == two.pairs_per_particle == 2.15 and one.pairs_per_particle == 1.005
    assert two.ns_per_pair_step == pytest.approx(two.ns_per_particle_step / 2.15, rel=1e-12)
    assert two.ratio_to_fused == pytest.approx(two.ns_per_particle_step / fused.ns_per_particle_step, rel=1e-12)
    assert two.ratio_2d_to_1d_per_pair == pytest.approx(two.ns_per_pair_step / one.ns_per_pair_step, rel=1e-12)


def test_bench_2d_names_a_scheme_it_cannot_run(registry):
    from swebench.analysis.bench import step_cost_2d
    from swebench.core.errors import SwebenchError

    with pytest.raises(SwebenchError, match=r"--schemes-2d no-such-scheme: scheme 'no-such-scheme' cannot run"):
        step_cost_2d(registry, "no-such-scheme", 20)
