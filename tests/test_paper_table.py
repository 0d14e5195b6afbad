"""The talk's discharge-error table, reproduced from studies/paper_table.toml."""

from pathlib import Path

import pytest

from swebench.runner.execute import run_study
from swebench.runner.study import load_study
from swebench.analysis.tables import paper_table

STUDY = Path(__file__).parents[1] / "studies" / "paper_table.toml"
ROBUSTNESS = Path(__file__).parents[1] / "studies" / "tfs_robustness.toml"


@pytest.fixture(scope="module")
def runs(registry):
    return run_study(load_study(STUDY), registry)


@pytest.fixture(scope="module")
def table(runs):
    return paper_table(runs).set_index(["case", "scheme"])


# The cells as measured (README, "The talk's table"): (L2, L-inf) of q at t = 600 s. A change
# of the scheme, the flux, the boundaries or the time stepping moves them by more than 1 %.
MEASURED = {
    ("TF", "hydrostatic-upwind"): (5.628e-2, 1.828e-2),
    ("TF", "sph-wb"): (5.595e-2, 1.827e-2),
    ("TFS", "hydrostatic-upwind"): (5.330e-2, 3.564e-2),
    ("TFS", "sph-wb"): (5.438e-2, 4.066e-2),
    ("SF", "hydrostatic-upwind"): (9.635e-2, 2.666e-2),
    ("SF", "sph-wb"): (9.639e-2, 2.677e-2),
}


@pytest.mark.parametrize("cell", sorted(MEASURED), ids=lambda c: "-".join(c))
def test_every_cell_is_the_measured_value(table, cell):
    row = table.loc[cell]
    assert row["status"] == "ok"
    l2, linf = MEASURED[cell]
    assert row["l2"] == pytest.approx(l2, rel=0.01) and row["linf"] == pytest.approx(linf, rel=0.01)


@pytest.mark.parametrize("case", ["TF", "TFS", "SF"])
def test_sph_cells_within_5_percent(table, case):
    row = table.loc[(case, "sph-wb")]
    assert abs(row["dev_l2"]) < 0.05 and abs(row["dev_linf"]) < 0.05


@pytest.mark.parametrize("case", ["TF", "SF"])
def test_hydrostatic_upwind_cells_within_10_percent(table, case):
    row = table.loc[(case, "hydrostatic-upwind")]
    assert abs(row["dev_l2"]) < 0.10 and abs(row["dev_linf"]) < 0.10


def test_hydrostatic_upwind_tfs_is_off_the_published_value_as_reported(table):
    # Not matched (README, Findings): 14 % (L2) and 25 % (L-inf) above the published value.
    row = table.loc[("TFS", "hydrostatic-upwind")]
    assert row["dev_l2"] == pytest.approx(0.139, abs=0.01) and row["dev_linf"] == pytest.approx(0.250, abs=0.01)


def test_no_run_of_the_table_halves_its_time_step(runs):
    # The published numbers come from runs without any hidden step reduction (CFL 0.45).
    assert all(config.max_dt_halvings == 0 for config in load_study(STUDY).runs)
    assert len(runs) == 6 and (runs["diag_dt_reductions"] == 0).all() and (runs["status"] == "ok").all()


def test_mesh_independent_l2_is_reported(table):
    row = table.loc[("SF", "sph-wb")]
    assert row["l2dx"] == pytest.approx(row["l2"] * 0.125 ** 0.5, rel=1e-12)


def test_table_prints_latex(capsys, tmp_path):
    from swebench.cli.main import main

    assert main(["table", str(STUDY), "--format", "latex", "-q", "-j", "1", "--results", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert out.startswith("\\begin{tabular}") and out.rstrip().endswith("\\end{tabular}")
    assert out.count("\\\\") == 7  # the header and six runs


def test_hydrostatic_upwind_tfs_cell_does_not_move_with_time_cfl_layout_or_source(registry):
    # README, Findings: converged by t = 300 s, the same for CFL 0.1-0.9 and both source
    # variants; N = 190-210 gives L2 5.28-5.36E-2 and L-inf 3.40-4.08E-2 (measured).
    df = run_study(load_study(ROBUSTNESS), registry)
    assert (df["status"] == "ok").all() and (df["diag_dt_reductions"] == 0).all()
    n200 = df[(df["n"] == 200) & (df["t_end"] >= 300.0)]
    assert len(n200) == 8 and set(n200["cfl"]) == {0.1, 0.2, 0.45, 0.7, 0.9}
    assert n200["l2_q"].max() / n200["l2_q"].min() - 1 < 1e-4 and n200["linf_q"].max() / n200["linf_q"].min() - 1 < 1e-4
    layouts = df[df["n"] != 200]
    assert sorted(layouts["n"]) == [190, 195, 198, 202, 205, 210]
    assert 5.27e-2 < layouts["l2_q"].min() and layouts["l2_q"].max() < 5.37e-2
    assert 3.39e-2 < layouts["linf_q"].min() and layouts["linf_q"].max() < 4.09e-2
