"""Convergence studies (swebench.convergence): the EOC arithmetic, the tables and their
formats, the command, and the measured orders of the first-order schemes."""

import argparse
import io
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from swebench.analysis import convergence as cv
from swebench.core.registry import load_registry
from swebench.runner.formats import latex_escape
from swebench.runner.execute import run_study
from swebench.runner.study import load_study

REG = load_registry()
ROOT = Path(__file__).resolve().parents[1]
SCHEMES = ("sph-wb", "hydrostatic-upwind")


def write_study(tmp_path, body, name="conv_test"):
    path = tmp_path / f"{name}.toml"
    path.write_text(f'name = "{name}"\n[defaults]\nflux = "hll"\ncfl = 0.45\n' + body)
    return path


def sweeps(scenes, ns, steady=False):
    """Both schemes (SPH: cubic spline, h = dx) on ``scenes`` at every N of ``ns``."""
    scenes = ", ".join(f'"{s}"' for s in scenes)
    ns = ", ".join(str(n) for n in ns)
    tol = "steady_tol = 1e-8\n" if steady else ""
    return (f'[[sweep]]\nscheme = "sph-wb"\nkernel = "cubic-spline"\nh_ratio = 1.0\nscene = [{scenes}]\n'
            f'n = [{ns}]\n{tol}'
            f'[[sweep]]\nscheme = "hydrostatic-upwind"\nscene = [{scenes}]\nn = [{ns}]\n{tol}')


def tidy_of(path, jobs=2):
    df = run_study(load_study(path), REG, run_fn=cv.run_with_regions, jobs=jobs)
    assert (df["status"] == "ok").all(), df[df["status"] != "ok"][["scene", "scheme", "n", "reason"]]
    return cv.convergence_table(df)


def block(tidy, case, scheme, variable, norm):
    rows = tidy[(tidy["case"] == case) & (tidy["scheme"] == scheme) & (tidy["variable"] == variable)
                & (tidy["norm"] == norm)].sort_values("n")
    assert len(rows) > 1, (case, scheme, variable, norm)
    return rows


# -- the EOC itself ------------------------------------------------------------------------

def test_eoc_of_synthetic_errors():
    rates = cv.eoc([10, 20, 40], [1.0, 0.5, 0.25])
    assert math.isnan(rates[0])
    np.testing.assert_allclose(rates[1:], [1.0, 1.0], rtol=1e-14)
    np.testing.assert_allclose(cv.eoc([10, 20, 40], [1.0, 0.25, 0.0625])[1:], [2.0, 2.0], rtol=1e-14)
    np.testing.assert_allclose(cv.eoc([10, 30], [1.0, 1 / 3])[1:], [1.0], rtol=1e-14)   # any ratio of N
    np.testing.assert_allclose(cv.eoc([50, 100], [1.0, 2 ** -0.5])[1:], [0.5], rtol=1e-14)
    # A missing, zero or non-finite error gives NaN rates next to it, never an exception.
    rates = cv.eoc([10, 20, 40, 80], [1.0, np.nan, 0.25, 0.0])
    assert np.isnan(rates).all()


def synthetic_runs():
    """Run rows as run_study returns them: two schemes on SF with errors C/N (q) and
    C/sqrt(N) (h), and a scene without exact solution (left out of the table)."""
    rows = []
    for scheme, c in (("sph-wb", 1.0), ("hydrostatic-upwind", 2.0)):
        for n in (50, 100, 200, 400):
            row = {"scene": "goutal-sf", "scheme": scheme, "n": n, "flux": "hll", "status": "ok",
                   "kernel": "cubic-spline" if scheme == "sph-wb" else None,
                   "h_ratio": 1.0 if scheme == "sph-wb" else None, "label": None}
            for norm in cv.NORMS:
                row[f"{norm}_q"] = c / n
                row[f"{norm}_h"] = c / math.sqrt(n)
            rows.append(row)
    rows.append({"scene": "leveque-small", "scheme": "sph-wb", "n": 100, "flux": "hll", "status": "ok",
                 "kernel": "cubic-spline", "h_ratio": 1.0, "label": None})
    return pd.DataFrame(rows)


def test_tidy_table_columns_and_eocs():
    tidy = cv.convergence_table(synthetic_runs())
    assert list(tidy.columns[:2]) == ["case", "scheme"]
    assert {"case", "scheme", "variable", "norm", "n", "error", "eoc"} <= set(tidy.columns)
    assert set(tidy["case"]) == {"SF"} and set(tidy["variable"]) == {"h", "q"}
    assert set(tidy["norm"]) == set(cv.NORMS)
    assert len(tidy) == 2 * 2 * 3 * 4
    for (scheme, var, norm), rows in tidy.groupby(["scheme", "variable", "norm"]):
        rows = rows.sort_values("n")
        assert list(rows["n"]) == [50, 100, 200, 400]
        assert math.isnan(rows["eoc"].iloc[0])
        np.testing.assert_allclose(rows["eoc"].iloc[1:], 1.0 if var == "q" else 0.5, rtol=1e-12)
    assert set(tidy["combination"]) == {"sph-wb hll cubic-spline h/dx=1", "hydrostatic-upwind hll"}


def test_failed_runs_leave_gaps_not_errors():
    df = synthetic_runs()
    df.loc[(df["scheme"] == "sph-wb") & (df["n"] == 200), "status"] = "failed"
    tidy = cv.convergence_table(df)
    rows = block(tidy, "SF", "sph-wb", "q", "l1")
    assert rows["error"].isna().tolist() == [False, False, True, False]
    assert rows["eoc"].isna().tolist() == [True, False, True, True]
    assert (rows["status"] == "failed").sum() == 1


def test_wide_table_is_laid_out_like_trixi():
    wide = cv.wide_table(cv.convergence_table(synthetic_runs()))
    assert list(wide.columns) == ["case", "combination", "variable", "n", "l1 error", "l1 EOC",
                                  "l2dx error", "l2dx EOC", "linf error", "linf EOC"]
    assert len(wide) == 2 * 2 * 5                       # 4 levels and a mean row per block
    means = wide[wide["n"] == "mean"]
    assert len(means) == 4 and means["l1 error"].isna().all()
    for _, row in means.iterrows():
        expected = 1.0 if row["variable"] == "q" else 0.5
        assert row["l1 EOC"] == pytest.approx(expected) and row["linf EOC"] == pytest.approx(expected)


def test_formats():
    tidy = cv.convergence_table(synthetic_runs())
    csv = pd.read_csv(io.StringIO(cv.to_csv_table(tidy)))
    assert {"case", "scheme", "variable", "norm", "n", "error", "eoc"} <= set(csv.columns)
    assert len(csv) == len(tidy) and csv["eoc"].isna().sum() == 12
    wide = cv.wide_table(tidy)
    markdown = cv.to_markdown_table(wide)
    lines = markdown.splitlines()
    assert lines[0].startswith("| case") and "l1 EOC" in lines[0] and len(lines) == 2 + len(wide)
    assert "| mean " in markdown and "1.00" in markdown and "2.00E-02" in markdown
    latex = cv.to_latex_table(wide)
    assert latex.startswith("\\begin{tabular}{") and latex.rstrip().endswith("\\end{tabular}")
    assert "h/dx=1" in latex and "l1 EOC" in latex and "\\hline" in latex
    assert latex.count("\\\\") == len(wide) + 1
    assert latex_escape("a_b & 5 %") == "a\\_b \\& 5 \\%"


def test_figure(tmp_path):
    tidy = cv.convergence_table(synthetic_runs())
    paths = cv.convergence_figure(tidy, tmp_path / "figs" / "conv")
    assert [p.suffix for p in paths] == [".png", ".pdf"]
    assert all(p.is_file() and p.stat().st_size > 1000 for p in paths)


# -- the command ---------------------------------------------------------------------------

def test_command_prints_csv_markdown_latex_and_draws(tmp_path, capsys):
    path = write_study(tmp_path, sweeps(["dam-break", "ritter"], [50, 100]))
    parser = argparse.ArgumentParser()
    cv.configure_parser(parser)
    args = parser.parse_args([str(path), "--format", "csv", "-j", "1", "--results", str(tmp_path / "results")])
    assert args.func is cv.cmd_converge and args.plot is None
    assert cv.cmd_converge(args) == 0
    csv = pd.read_csv(io.StringIO(capsys.readouterr().out))
    assert {"case", "scheme", "variable", "norm", "n", "error", "eoc"} <= set(csv.columns)
    assert set(csv["case"]) == {"Stoker", "Ritter"} and set(csv["scheme"]) == set(SCHEMES)
    assert len(csv) == 2 * 2 * 2 * 3 * 2

    assert cv.cmd_converge(argparse.Namespace(study=str(path), format="markdown", jobs=1,
                                              plot=str(tmp_path / "conv.png"))) == 0
    captured = capsys.readouterr()
    assert captured.out.startswith("| case") and "| mean" in captured.out
    for norm in cv.NORMS:
        assert (tmp_path / f"conv-{norm}.png").is_file() and (tmp_path / f"conv-{norm}.pdf").is_file()
    assert cv.cmd_converge(argparse.Namespace(study=str(path), format="latex", jobs=1, plot=None)) == 0
    assert capsys.readouterr().out.startswith("\\begin{tabular}")


def test_the_shipped_study_is_valid():
    study = load_study(ROOT / "studies" / "convergence.toml")
    for config in study.runs:
        config.resolve(REG)
    levels = sorted({c.n for c in study.runs})
    assert len(levels) >= 6 and all(b == 2 * a for a, b in zip(levels, levels[1:]))
    scenes = {c.scene for c in study.runs}
    assert {"goutal-sf", "goutal-tf", "goutal-tfs", "dam-break", "ritter", "thacker"} <= scenes
    assert {c.scheme for c in study.runs} == set(SCHEMES) and {c.flux for c in study.runs} == {"hll"}
    kernels = {(c.kernel, c.h_ratio) for c in study.runs if c.scene == "goutal-sf" and c.scheme == "sph-wb"}
    assert len(kernels) == 12
    assert all(c.steady_tol == 1e-8 for c in study.runs if c.scene.startswith("goutal"))


# -- measured orders -----------------------------------------------------------------------

@pytest.fixture(scope="module")
def bumps(tmp_path_factory):
    """SF and TF (N = 100, 200, 400) and TFS (N = 200, 400), both schemes, steady stop."""
    path = write_study(tmp_path_factory.mktemp("conv"),
                       sweeps(["goutal-sf", "goutal-tf"], [100, 200, 400], steady=True)
                       + sweeps(["goutal-tfs"], [200, 400], steady=True))
    return tidy_of(path)


@pytest.mark.parametrize("case", ["SF", "TF"])
@pytest.mark.parametrize("scheme", SCHEMES)
@pytest.mark.parametrize("variable", ["h", "q"])
def test_first_order_on_the_bumps(bumps, case, scheme, variable):
    """EOC in [0.8, 1.2] from N = 200 to 400 in every norm (measured 0.96-1.08)."""
    for norm in cv.NORMS:
        rate = block(bumps, case, scheme, variable, norm)["eoc"].iloc[-1]
        assert 0.8 <= rate <= 1.2, (norm, rate)


def test_tfs_split_adds_up_and_is_first_order_away_from_the_jump(bumps):
    for scheme in SCHEMES:
        for variable in ("h", "q"):
            errors = {case: block(bumps, case, scheme, variable, "l1")["error"].to_numpy()
                      for case in ("TFS", "TFS-smooth", "TFS-jump")}
            # l1 is a sum over the cells: the two regions add up to the whole domain.
            np.testing.assert_allclose(errors["TFS-smooth"] + errors["TFS-jump"], errors["TFS"], rtol=1e-12)
            l2 = {case: block(bumps, case, scheme, variable, "l2dx")["error"].to_numpy()
                  for case in ("TFS", "TFS-smooth", "TFS-jump")}
            np.testing.assert_allclose(l2["TFS-smooth"] ** 2 + l2["TFS-jump"] ** 2, l2["TFS"] ** 2, rtol=1e-12)
            linf = {case: block(bumps, case, scheme, variable, "linf")["error"].to_numpy()
                    for case in ("TFS", "TFS-smooth", "TFS-jump")}
            np.testing.assert_array_equal(np.maximum(linf["TFS-smooth"], linf["TFS-jump"]), linf["TFS"])
            rate = block(bumps, "TFS-smooth", scheme, variable, "l1")["eoc"].iloc[-1]
            assert 0.8 <= rate <= 1.2, (scheme, variable, rate)


def test_eoc_at_moderate_n_is_the_readme_band(bumps):
    """README: from N = 200 to 400 the EOC is 0.94-1.09 on SF, TF and TFS-smooth, both
    schemes, h and q, L1, L2 and L-inf (measured 0.942-1.089; about 8 s of runs)."""
    rates = []
    for case in ("SF", "TF", "TFS-smooth"):
        for scheme in SCHEMES:
            for variable in ("h", "q"):
                for norm in cv.NORMS:
                    rates.append(block(bumps, case, scheme, variable, norm)["eoc"].iloc[-1])
    assert len(rates) == 36 and 0.935 <= min(rates) and max(rates) <= 1.095, (min(rates), max(rates))


@pytest.fixture(scope="module")
def dam_breaks(tmp_path_factory):
    path = write_study(tmp_path_factory.mktemp("conv"),
                       sweeps(["dam-break", "ritter", "dam-break-strong", "thacker"], [50, 100, 200, 400, 800]))
    return tidy_of(path)


@pytest.mark.parametrize("case", ["Stoker", "Ritter", "Stoker-1e3", "Thacker"])
@pytest.mark.parametrize("scheme", SCHEMES)
def test_unsteady_l1_errors_decrease_monotonically(dam_breaks, case, scheme):
    for variable in ("h", "q"):
        errors = block(dam_breaks, case, scheme, variable, "l1")["error"].to_numpy()
        assert np.all(np.diff(errors) < 0), (variable, errors)


@pytest.mark.slow
@pytest.mark.parametrize("scheme", SCHEMES)
def test_first_order_on_the_bumps_fine_levels(tmp_path, scheme):
    """The shipped study's levels up to N = 1600 on SF and TF: the README's EOC 0.99-1.02
    from N = 800 to 1600 (every norm and variable), and [0.8, 1.2] from 400 to 800."""
    study = load_study(ROOT / "studies" / "convergence.toml")
    study.runs = [c for c in study.runs if c.scene in ("goutal-sf", "goutal-tf") and c.scheme == scheme
                  and c.kernel in (None, "cubic-spline") and c.h_ratio in (None, 1.0)]
    study.where = []
    df = run_study(study, REG, jobs=2)
    tidy = cv.convergence_table(df)
    for case in ("SF", "TF"):
        for variable in ("h", "q"):
            for norm in cv.NORMS:
                coarse, fine = block(tidy, case, scheme, variable, norm)["eoc"].iloc[-2:]
                assert 0.8 <= coarse <= 1.2 and 0.985 <= fine <= 1.025, (case, variable, norm, coarse, fine)


def test_command_stores_runs_and_skips_them_next_time(tmp_path, capsys, monkeypatch):
    path = write_study(tmp_path, sweeps(["goutal-tfs"], [50, 100]))
    parser = argparse.ArgumentParser()
    cv.configure_parser(parser)
    args = parser.parse_args([str(path), "--format", "csv", "-j", "1", "--results", str(tmp_path / "res")])
    assert cv.cmd_converge(args) == 0
    first = capsys.readouterr().out
    stored = list((tmp_path / "res").glob(f"*/{cv.STORE_FOLDER}/*/result.json"))
    assert len(stored) == 4
    assert "TFS-jump" in first  # the stored rows keep the jump-region errors

    calls = []
    real = cv.run_with_regions
    monkeypatch.setattr(cv, "run_with_regions", lambda config, registry: calls.append(config) or real(config, registry))
    assert cv.cmd_converge(args) == 0
    assert capsys.readouterr().out == first and calls == []
    args.force = True
    assert cv.cmd_converge(args) == 0
    assert capsys.readouterr().out == first and len(calls) == 4
