"""The talk's discharge-error table, reproduced from studies/paper_table.toml."""

from pathlib import Path

import pytest

from swebench.runner.execute import run_study
from swebench.runner.study import load_study
from swebench.analysis.tables import paper_table

STUDY = Path(__file__).parents[1] / "studies" / "paper_table.toml"


@pytest.fixture(scope="module")
def table(registry):
    return paper_table(run_study(load_study(STUDY), registry)).set_index(["case", "scheme"])


@pytest.mark.parametrize("case", ["TF", "TFS", "SF"])
def test_sph_cells_within_5_percent(table, case):
    row = table.loc[(case, "sph-wb")]
    assert row["status"] == "ok"
    assert abs(row["dev_l2"]) < 0.05 and abs(row["dev_linf"]) < 0.05


@pytest.mark.parametrize("case", ["TF", "SF"])
def test_hydrostatic_upwind_cells_within_10_percent(table, case):
    row = table.loc[(case, "hydrostatic-upwind")]
    assert row["status"] == "ok"
    assert abs(row["dev_l2"]) < 0.10 and abs(row["dev_linf"]) < 0.10


def test_hydrostatic_upwind_tfs_is_reported_as_measured(table):
    # Not matched (see the README): the value is reported, and it must be a converged,
    # finite first-order error of the same size as the published one.
    row = table.loc[("TFS", "hydrostatic-upwind")]
    assert row["status"] == "ok"
    assert 0.5 < row["l2"] / row["paper_l2"] < 2.0


def test_mesh_independent_l2_is_reported(table):
    row = table.loc[("SF", "sph-wb")]
    assert row["l2dx"] == pytest.approx(row["l2"] * 0.125 ** 0.5, rel=1e-12)


def test_table_prints_latex(capsys, tmp_path):
    from swebench.cli.main import main

    assert main(["table", str(STUDY), "--format", "latex", "-q", "-j", "1", "--results", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert out.startswith("\\begin{tabular}") and out.rstrip().endswith("\\end{tabular}")
    assert out.count("\\\\") == 7  # the header and six runs
