"""Study files: expansion into runs, checks before any run, and failures that lose nothing.

The engine is not needed: runs go through a fake ``run_fn`` and names are resolved against
a small hand-made registry.
"""

from __future__ import annotations

import math
import textwrap
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from swebench.core.config import RunConfig
from swebench.core.errors import ConfigError, PluginError
from swebench.core.registry import Entry, Registry
from swebench.core.result import RunResult
from swebench.core.scene import Boundary, Scene
from swebench.runner.execute import run_study, write_csv
from swebench.runner.study import load_study
from swebench.analysis.tables import PAPER_TABLE, case_of, paper_table
from swebench.runner.formats import to_markdown

SCENES = ("goutal-tf", "goutal-tfs", "goutal-sf")


def write(tmp_path, text, name="study.toml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def fake_registry() -> Registry:
    """The names the paper-table study uses, with no engine behind them."""
    registry = Registry()
    for name in SCENES:
        registry.add_scene(Scene(name=name, description=f"test scene {name}", domain=(0.0, 25.0),
                                 topography=np.zeros_like,
                                 initial=lambda x: (np.ones_like(x), np.zeros_like(x)),
                                 left=Boundary("wall"), right=Boundary("wall"), t_end=600.0),
                           reference="test")
    # Schemes need the engine's Scheme class; resolve() only reads these attributes.
    for name, discretisation, defaults in (("sph-wb", "particles", {"kernel": "cubic-spline"}),
                                           ("hydrostatic-upwind", "cells", {})):
        scheme = SimpleNamespace(name=name, discretisation=discretisation, defaults=defaults)
        registry._entries["scheme"][name] = Entry("scheme", name, scheme, "test", "test")
    registry._entries["kernel"]["cubic-spline"] = Entry("kernel", "cubic-spline", None, "test", "test")
    registry.add_integrator("euler", alpha=(0.0,), beta=(1.0,), order=1, reference="test", summary="test")
    return registry


def fake_run(config: RunConfig, registry) -> RunResult:
    """A run that 'computes' errors from n, and blows up on the supercritical case."""
    if config.scene == "goutal-sf":
        raise RuntimeError("boom")
    return RunResult(config=config.as_dict(), status="ok",
                     metrics={"l2_q": 10.0 / config.n, "linf_q": 1.0 / config.n, "l2dx_q": 0.1},
                     cost={"steps": 3 * config.n, "wall_s": 0.01})


PAPER_STUDY = """
    name = "paper_table"
    description = "the talk's table"
    [defaults]
    n = 200
    cfl = 0.45
    [[sweep]]
    scene = ["goutal-tf", "goutal-tfs", "goutal-sf"]
    scheme = "sph-wb"
    kernel = "cubic-spline"
    label = "sph-wb"
    [[sweep]]
    scene = ["goutal-tf", "goutal-tfs", "goutal-sf"]
    scheme = "hydrostatic-upwind"
"""


# -- expansion -----------------------------------------------------------------------------

def test_two_sweeps_expand_to_the_product_with_defaults(tmp_path):
    study = load_study(write(tmp_path, """
        name = "grid"
        [defaults]
        cfl = 0.4
        n = 100
        [[sweep]]
        scene = ["goutal-tf", "goutal-tfs", "goutal-sf"]
        scheme = "sph-wb"
        n = [100, 200]
        [[sweep]]
        scene = ["goutal-tf", "goutal-sf"]
        scheme = "hydrostatic-upwind"
    """))
    assert study.name == "grid"
    assert len(study.runs) == 3 * 2 + 2
    assert all(run.cfl == 0.4 for run in study.runs)
    assert [(r.scene, r.n) for r in study.runs[:2]] == [("goutal-tf", 100), ("goutal-tf", 200)]
    assert {r.n for r in study.runs if r.scheme == "hydrostatic-upwind"} == {100}  # the default
    assert study.where[0].endswith("[[sweep]] #1") and study.where[-1].endswith("[[sweep]] #2")


def test_runs_are_the_union_of_the_sweeps(tmp_path):
    study = load_study(write(tmp_path, """
        name = "twice"
        [[sweep]]
        scene = ["goutal-tf", "goutal-sf"]
        scheme = "sph-wb"
        n = 50
        [[sweep]]
        scene = "goutal-tf"
        scheme = "sph-wb"
        n = 50
    """))
    assert [r.scene for r in study.runs] == ["goutal-tf", "goutal-sf"]


def test_plugin_paths_are_relative_to_the_study_file(tmp_path):
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "myflux.py").write_text("")
    study = load_study(write(tmp_path, """
        name = "p"
        plugins = ["myflux.py", "some.module"]
        [[sweep]]
        scene = "goutal-tf"
        scheme = "sph-wb"
        n = 10
    """, name="sub/study.toml"))
    assert study.plugins == [str((tmp_path / "sub" / "myflux.py").resolve()), "some.module"]


# -- bad files -----------------------------------------------------------------------------

@pytest.mark.parametrize("text, expected", [
    ('name = "x"\nsweeps = []\n', ["(top level)", "'sweeps'", "allowed top-level keys", "sweep"]),
    ('name = "x"\n[defaults]\nnn = 3\n', ["[defaults]", "'nn'", "allowed keys", "Did you mean 'n'?"]),
    ('name = "x"\n[[sweep]]\nscene = "a"\nscheme = "b"\nn = 1\nfoo = 1\n',
     ["[[sweep]] #1", "'foo'", "allowed keys: scene, scheme, n"]),
    ('name = "x"\n[[sweep]]\nscene = "a"\nscheme = "b"\nn = "200"\n',
     ["[[sweep]] #1", "n = '200'", "an integer"]),
    ('name = "x"\n[[sweep]]\nscene = "a"\nscheme = "b"\nn = [100, 2.5]\n', ["n = 2.5", "an integer"]),
    ('name = "x"\n[defaults]\nn = 0\n', ["[defaults]", "n = 0", "positive integer"]),
    ('name = "x"\n[defaults]\nn = [1, 2]\n', ["[defaults]", "belong in a [[sweep]]"]),
    ('name = "x"\n[[sweep]]\nscene = "a"\nscheme = "b"\nn = 10\ncfl = 0\n', ["[[sweep]] #1", "cfl = 0"]),
    ('name = "x"\n[[sweep]]\nscene = []\nscheme = "b"\nn = 10\n', ["scene = [] is empty"]),
    ('name = "x"\n[[sweep]]\nscheme = "b"\nn = 10\n', ["[[sweep]] #1", "missing key 'scene'"]),
    ('name = "x"\n', ["no runs"]),
    ('name = "x"\nsweep = []\n', ["sweep = [] is empty", "at least one [[sweep]]"]),
    ('[[sweep]]\nscene = "a"\nscheme = "b"\nn = 1\n', ["'name' is required"]),
    ('name = "x"\n[[sweep]\n', ["invalid TOML", "line 2"]),
    ('name = "x"\nplugins = ["nothere.py"]\n[[sweep]]\nscene = "a"\nscheme = "b"\nn = 1\n',
     ["plugins", "'nothere.py' does not exist"]),
])
def test_a_bad_study_file_says_where_and_what(tmp_path, text, expected):
    path = write(tmp_path, text)
    with pytest.raises(ConfigError) as info:
        load_study(path)
    message = str(info.value)
    assert str(path) in message
    for part in expected:
        assert part in message


SWEEP = '[[sweep]]\nscene = "goutal-tf"\nscheme = "sph-wb"\nn = 10\n'


@pytest.mark.parametrize("name", [".", "..", "a/b", "../up", "a\\\\b", "a\\u0000b", "two\\nlines", "tab\\there",
                                  "x" * 101])
def test_a_study_name_must_be_a_plain_file_name(tmp_path, name):
    path = write(tmp_path, f'name = "{name}"\n' + SWEEP)
    with pytest.raises(ConfigError) as info:
        load_study(path)
    message = str(info.value)
    assert message.startswith(f"{path} (top level): name = ")
    assert "plain file name: 1 to 100 characters, no path separator (/ or \\), no control character" in message


def test_a_name_of_100_characters_is_allowed(tmp_path):
    assert load_study(write(tmp_path, f'name = "{"x" * 100}"\n' + SWEEP)).name == "x" * 100


def test_swebench_run_writes_nothing_for_a_name_outside_the_results(tmp_path, capsys):
    from swebench.cli.main import main

    (tmp_path / "studies").mkdir()
    path = write(tmp_path / "studies", 'name = ".."\n' + SWEEP)
    code = main(["run", str(path), "--results", str(tmp_path / "results"), "-q", "--executor", "serial"])
    assert code == 2 and "plain file name" in capsys.readouterr().err
    assert sorted(p.relative_to(tmp_path).as_posix() for p in tmp_path.rglob("*")) == ["studies", "studies/study.toml"]


def test_every_problem_of_a_study_file_is_reported_at_once(tmp_path):
    path = write(tmp_path, """
        name = "x"
        colour = "blue"
        [defaults]
        cfl = "fast"
        nn = 3
        [[sweep]]
        scene = "goutal-tf"
        scheme = "sph-wb"
        n = [10, 0, 2.5]
        [[sweep]]
        scene = "goutal-tf"
        n = 10
        jitter = 0.7
    """)
    with pytest.raises(ConfigError) as info:
        load_study(path)
    lines = str(info.value).splitlines()
    assert all(line.startswith(str(path)) for line in lines)
    expected = ["(top level): unknown key 'colour'", "[defaults]: cfl = 'fast' has the wrong type",
                "[defaults]: unknown key 'nn'", "[[sweep]] #1: n = 0 is invalid", "[[sweep]] #1: n = 2.5 has the wrong type",
                "[[sweep]] #2: jitter = 0.7 is invalid", "[[sweep]] #2: missing key 'scheme'"]
    assert len(lines) == len(expected)
    for part in expected:
        assert sum(part in line for line in lines) == 1, part


def test_runs_that_resolve_alike_are_one_run(tmp_path):
    study = load_study(write(tmp_path, """
        name = "spelled"
        [[sweep]]
        scene = "goutal-tf"
        scheme = "sph-wb"
        n = 200
        [[sweep]]
        scene = ["goutal-tf", "goutal-tfs"]
        scheme = "sph-wb"
        n = 200
        kernel = "cubic-spline"   # the scheme's default, written out
    """))
    assert len(study.runs) == 3  # different spellings
    calls = []
    df = run_study(study, fake_registry(), run_fn=lambda c, r: calls.append(c) or fake_run(c, r))
    assert list(df["scene"]) == ["goutal-tf", "goutal-tfs"] and len(calls) == 2


def test_a_missing_study_file(tmp_path):
    with pytest.raises(ConfigError, match="does not exist"):
        load_study(tmp_path / "nope.toml")


# -- running -------------------------------------------------------------------------------

def test_every_config_is_resolved_before_any_run(tmp_path):
    study = load_study(write(tmp_path, PAPER_STUDY.replace('"hydrostatic-upwind"', '"hydrostatic-upwnd"')))
    calls = []
    with pytest.raises(PluginError) as info:
        run_study(study, fake_registry(), run_fn=lambda c, r: calls.append(c))
    assert calls == []
    assert "[[sweep]] #2" in str(info.value)
    assert "Did you mean 'hydrostatic-upwind'?" in str(info.value)


def test_a_kernel_on_a_cells_scheme_is_a_config_error(tmp_path):
    study = load_study(write(tmp_path, PAPER_STUDY.replace(
        'scheme = "hydrostatic-upwind"', 'scheme = "hydrostatic-upwind"\nkernel = "cubic-spline"')))
    with pytest.raises(ConfigError, match=r"\[\[sweep\]\] #2: kernel is set.*cells"):
        run_study(study, fake_registry(), run_fn=fake_run)


@pytest.mark.parametrize("jobs", [1, 2])
def test_a_raising_run_becomes_an_error_row_and_the_rest_is_kept(tmp_path, jobs):
    study = load_study(write(tmp_path, PAPER_STUDY))
    df = run_study(study, fake_registry(), run_fn=fake_run, jobs=jobs)
    assert len(df) == 6
    assert list(df["scene"]) == list(SCENES) * 2  # row order = run order
    failed = df[df["status"] == "error"]
    assert list(failed["scene"]) == ["goutal-sf", "goutal-sf"]
    assert set(failed["reason"]) == {"error: RuntimeError: boom"}
    assert (df.loc[df["status"] == "ok", "l2_q"] == 10.0 / 200).all()
    # The failed row carries the resolved configuration (the scheme's default kernel).
    assert failed["kernel"].iloc[0] == "cubic-spline"
    # Every row has its scene's dimension, the error rows and the rows of a run_fn that gives
    # its result no scene.
    assert list(df["dimension"]) == [1] * 6


def test_error_rows_of_2d_and_1d_scenes_have_their_dimension(tmp_path, registry):
    study = load_study(write(tmp_path, """
        name = "dimensions"
        [[sweep]]
        scene = ["lake-immersed-2d", "lake-immersed"]
        scheme = "hydrostatic-upwind"
        n = 8
    """))

    def raising_run(config, registry):
        raise RuntimeError("boom")

    df = run_study(study, registry, run_fn=raising_run)
    assert list(df["status"]) == ["error", "error"] and list(df["dimension"]) == [2, 1]


def test_a_config_error_raised_by_a_run_stops_the_study_and_names_the_sweep(tmp_path):
    study = load_study(write(tmp_path, PAPER_STUDY))

    def strict_run(config, registry):
        raise ConfigError("run: something resolve() did not see")

    with pytest.raises(ConfigError, match=r"\[\[sweep\]\] #1: run: something"):
        run_study(study, fake_registry(), run_fn=strict_run)


def test_progress_goes_to_stderr(tmp_path, capsys):
    study = load_study(write(tmp_path, PAPER_STUDY))
    run_study(study, fake_registry(), run_fn=fake_run, progress=True)
    err = capsys.readouterr().err
    assert "6/6" in err and "failed=1" in err  # the tqdm bar counts runs and failures


def test_write_csv_round_trips(tmp_path):
    study = load_study(write(tmp_path, PAPER_STUDY))
    df = run_study(study, fake_registry(), run_fn=fake_run)
    path = write_csv(df, tmp_path / "results" / "paper_table.csv")
    back = pd.read_csv(path)
    assert list(back["status"]) == list(df["status"])
    assert back["l2_q"].iloc[0] == pytest.approx(df["l2_q"].iloc[0])


# -- the talk's table ----------------------------------------------------------------------

def test_paper_table_orders_cases_and_schemes_and_measures_deviations(tmp_path):
    study = load_study(write(tmp_path, PAPER_STUDY))
    table = paper_table(run_study(study, fake_registry(), run_fn=fake_run))
    assert list(table.columns) == ["case", "scheme", "flux", "kernel", "h_ratio", "n", "l2", "linf", "l2dx", "paper_l2",
                                   "paper_linf", "dev_l2", "dev_linf", "status"]
    assert list(zip(table["case"], table["scheme"])) == [
        ("TF", "hydrostatic-upwind"), ("TF", "sph-wb"), ("TFS", "hydrostatic-upwind"),
        ("TFS", "sph-wb"), ("SF", "hydrostatic-upwind"), ("SF", "sph-wb")]
    first = table.iloc[0]
    assert first["paper_l2"] == 5.98e-2 and first["paper_linf"] == 1.87e-2
    assert first["dev_l2"] == pytest.approx((0.05 - 5.98e-2) / 5.98e-2)
    assert math.isnan(table.iloc[-1]["l2"]) and table.iloc[-1]["status"] == "error"  # fake_run raised


def test_paper_values_are_those_of_section_10():
    assert PAPER_TABLE[("TFS", "sph-wb")] == (5.50e-2, 4.02e-2)
    assert PAPER_TABLE[("SF", "hydrostatic-upwind")] == (9.78e-2, 2.70e-2)
    assert [case_of(s) for s in SCENES] == ["TF", "TFS", "SF"]
    assert case_of("dam-break") is None


def test_markdown_uses_three_digits_and_signed_percentages():
    df = pd.DataFrame({"case": ["TF"], "n": [200], "l2": [0.0598], "dev_l2": [0.0123],
                       "linf": [float("nan")]})
    lines = to_markdown(df).splitlines()
    assert lines[0].split("|")[1:-1] == [" case ", "   n ", "       l2 ", " dev_l2 ", " linf "]
    assert "5.98E-02" in lines[2] and "+1.2 %" in lines[2] and "200" in lines[2]
    assert set(lines[1]) <= set("|-:")


# -- the run summary -----------------------------------------------------------------------

def _row(diagnostics=None, **choices) -> dict:
    config = RunConfig(**{"scene": "goutal-tf", "scheme": "sph-wb", "n": 200, "flux": "hll",
                          "kernel": "cubic-spline", "h_ratio": 1.0, **choices})
    return RunResult(config=config.as_dict(), status="ok", metrics={"l2_q": 0.05, "linf_q": 0.02},
                     cost={"steps": 600, "wall_total": 0.5}, diagnostics=diagnostics or {}).record()


def test_the_summary_shows_every_choice_that_varies():
    from swebench.runner.commands import summary

    rows = pd.DataFrame([_row(flux="hll"), _row(flux="rusanov"), _row(h_ratio=1.5),
                         _row(layout="jittered", jitter=0.1), _row(cfl=0.9)])
    table = summary(rows)
    for key in ("flux", "h_ratio", "layout", "jitter", "cfl"):
        assert key in table.columns, key
    assert "kernel" not in table.columns  # the same for every run
    assert list(table["flux"][:2]) == ["hll", "rusanov"] and table["h_ratio"][2] == "1.5"
    body = to_markdown(table).splitlines()[2:]
    assert len(set(body)) == len(body)  # no two runs print alike


def test_the_summary_shows_time_step_halvings_only_when_a_run_needed_them():
    from swebench.runner.commands import summary

    calm = pd.DataFrame([_row({"dt_reductions": 0}), _row({"dt_reductions": 0}, flux="rusanov")])
    assert "dt_halvings" not in summary(calm).columns
    halved = pd.DataFrame([_row({"dt_reductions": 0}), _row({"dt_reductions": 3}, flux="rusanov")])
    assert list(summary(halved)["dt_halvings"]) == [0, 3]


def test_markdown_ends_with_a_newline():
    assert to_markdown(pd.DataFrame({"case": ["TF"], "n": [200]})).endswith(" |\n")


# -- runs the talk's table cannot place ----------------------------------------------------

def test_the_table_names_the_runs_it_cannot_place(monkeypatch, capsys):
    from swebench.analysis import tables
    from swebench.runner import commands

    df = pd.DataFrame([_row(), _row(scene="dam-break"), _row(scheme="hydrostatic-reconstruction", kernel=None,
                                                             h_ratio=None)])
    notes = tables.unplaced_runs(df)
    assert len(notes) == 2
    assert notes[0].startswith("sph-wb on dam-break (n = 200): scene not in the table")
    assert notes[1].startswith("hydrostatic-reconstruction on goutal-tf (n = 200): no published value")
    monkeypatch.setattr(commands, "run_from_args", lambda args: (None, df))
    assert tables.cmd_table(SimpleNamespace(format="markdown")) == 0
    out, err = capsys.readouterr()
    assert "2 run(s) not placed in the talk's table" in err and "sph-wb on dam-break" in err
    assert "dam-break" not in out and out.count("| TF ") == 2
    assert out.endswith(" |\n")  # the Markdown table ends with a newline


def test_the_table_prints_each_run_once_and_shows_a_choice_that_varies():
    df = pd.DataFrame([_row(), _row(), _row(cfl=0.9)])
    table = paper_table(df)
    assert len(table) == 2 and list(table["cfl"]) == ["0.45", "0.9"]
    assert list(table.columns).index("cfl") == list(table.columns).index("n") - 1
    assert "cfl" not in paper_table(df.iloc[:2]).columns


def test_the_comparison_studies_resolve():
    """The work-precision study with the peer and the talk's table with every scheme name
    existing schemes and keys (PyClaw's rows resolve without Clawpack; they fail only when run)."""
    from swebench.core.registry import load_registry
    from swebench.runner.study import load_study, resolve_runs

    registry = load_registry()
    from pathlib import Path

    root = Path(__file__).parents[1] / "studies"
    for name, count in (("work_precision.toml", 144), ("paper_table_schemes.toml", 39)):
        runs, _, _ = resolve_runs(load_study(root / name), registry)
        assert len(runs) == count
