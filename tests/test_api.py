"""The Python API (swebench.simulate, swebench.run_study): lazy attributes of the package,
checked as a study file is, giving the fields, exact solution, errors, cost and row of a run;
and the guide's scene types and example scene plugin."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
from dataclasses import MISSING, fields
from pathlib import Path

import numpy as np
import pytest

import swebench
from swebench.cli.main import main
from swebench.core.errors import ConfigError, PluginError
from swebench.core.metrics import ERROR_KEYS

ROOT = Path(__file__).parents[1]
EXAMPLE = ROOT / "docs" / "examples" / "my_scene.py"
GUIDE = ROOT / "swebench" / "docs" / "plugins.md"


# -- the package's face ----------------------------------------------------------------------

def test_import_swebench_stays_light_and_the_api_loads_at_first_use():
    code = ("import json, sys, swebench; before = sorted(sys.modules); swebench.simulate; swebench.run_study; "
            "print(json.dumps([before, sorted(sys.modules), dir(swebench)]))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    before, after, names = json.loads(out)
    assert not {"numba", "pandas", "swebench.api", "swebench.engine", "swebench.runner"} & set(before)
    # Reaching the two functions imports the API module, still not the engine or pandas.
    assert "swebench.api" in after and not {"numba", "pandas"} & set(after)
    assert {"simulate", "run_study", "Scene", "Boundary", "Scheme"} <= set(names)


def test_an_unknown_attribute_of_the_package_is_an_attribute_error():
    with pytest.raises(AttributeError, match="no attribute 'simulat'"):
        swebench.simulat


# -- swebench.simulate -----------------------------------------------------------------------

def test_simulate_gives_fields_exact_solution_errors_cost_and_row(registry):
    result = swebench.simulate(scene="dam-break", scheme="hydrostatic-upwind", n=100, registry=registry)
    assert result.status == "ok" and result.t_reached == pytest.approx(0.05)
    np.testing.assert_allclose(result.x, (np.arange(100) + 0.5) / 100, rtol=0, atol=1e-14)
    assert all(a.shape == (100,) for a in (result.h, result.q, result.z))
    h_exact, q_exact = registry.get("scene", "dam-break").obj.exact(result.x, result.t_reached)
    np.testing.assert_array_equal(result.exact_h, h_exact)
    np.testing.assert_array_equal(result.exact_q, q_exact)
    # The errors are the row's error columns, measured against exact_h and exact_q.
    assert set(result.errors) == set(ERROR_KEYS)
    assert result.errors["l1_h"] == pytest.approx(np.sum(result.fields.volume * np.abs(result.h - result.exact_h)),
                                                  rel=1e-12)
    assert result.errors["linf_q"] == np.abs(result.q - result.exact_q).max()
    assert result.cost["steps"] > 10 and result.cost["ns_per_particle_step"] > 0
    # The configuration is the resolved one: the scheme's and the scene's defaults filled in.
    assert (result.config["flux"], result.config["source"], result.config["t_end"]) == ("hll", "berthon-foucher", 0.05)
    row = result.row()
    assert (row["scene"], row["status"], row["steps"], row["l2_q"]) == ("dam-break", "ok", result.cost["steps"],
                                                                       result.errors["l2_q"])


def test_simulate_takes_any_run_key_and_numpy_numbers(registry):
    result = swebench.simulate("dam-break", "sph-wb", np.int64(60), registry=registry, steps=7,
                               kernel="wendland-talk", h_ratio=np.float64(1.5), save_fields=True)
    assert result.cost["steps"] == 7 and result.x.shape == (60,)
    assert (result.config["n"], result.config["kernel"], result.config["h_ratio"]) == (60, "wendland-talk", 1.5)
    assert type(result.config["n"]) is int
    assert "_fields" not in result.row()  # the fields travel beside a study row, not in it


def test_simulate_on_a_scene_without_exact_solution(registry):
    result = swebench.simulate("flat-periodic", "sph-wb", 40, registry=registry, steps=5)
    assert result.status == "ok" and result.h.shape == (40,)
    assert result.exact_h is None and result.exact_q is None and result.errors == {}
    assert "l2_q" not in result.row()


def test_simulate_reports_a_blow_up_as_a_failed_result(registry):
    # The test plugin's flux turns NaN once a discharge exceeds 5: a failed result, nothing raises.
    result = swebench.simulate("dam-break", "hydrostatic-upwind", 50, registry=registry, flux="exploding")
    assert result.status == "failed" and result.reason == "non-finite value (NaN or inf)"
    assert 0 < result.fail_time < 0.05 and 0 < result.fail_x < 1 and result.x.shape == (50,)
    assert result.row()["status"] == "failed"


def test_simulate_gives_the_row_of_the_same_run_in_a_study(registry):
    choices = dict(scene="dam-break", scheme="sph-wb", n=80, flux="rusanov", cfl=0.3)
    row = swebench.simulate(registry=registry, **choices).row()
    df = swebench.run_study({"name": "one", "sweep": [choices]})
    for key in ("steps", "t_reached", "l1_h", "l2_q", "linf_q", "mass_balance"):
        assert df.loc[0, key] == row[key], key


BAD_INPUT = [
    ({"cfl": 5}, ConfigError, "cfl = 5 is invalid"),
    ({"compiled": "no"}, ConfigError, "compiled = 'no' has the wrong type"),
    ({"fluxx": "hll"}, ConfigError, "Did you mean 'flux'?"),
    ({"flux": "nope"}, PluginError, "unknown flux 'nope'"),
    ({"scheme": "hydrostatic-upwind", "kernel": "cubic-spline"}, ConfigError, "works on cells"),
]


def _toml(values: dict) -> str:
    # Strings and numbers are written alike in JSON and TOML.
    return "\n".join(f"{key} = {json.dumps(value)}" for key, value in values.items())


def _after_where(exc: BaseException) -> str:
    return str(exc).split(": ", 1)[1]


@pytest.mark.parametrize("bad, error, words", BAD_INPUT, ids=[next(iter(b)) for b, *_ in BAD_INPUT])
def test_bad_input_gives_the_error_a_study_file_gives(tmp_path, bad, error, words):
    values = {"scene": "dam-break", "scheme": "sph-wb", "n": 50, **bad}
    with pytest.raises(error) as from_api:
        swebench.simulate(**values)  # the installed plugins, as the study file has
    study = tmp_path / "bad.toml"
    study.write_text(f'name = "bad"\n[[sweep]]\n{_toml(values)}\n')
    with pytest.raises(error) as from_file:
        swebench.run_study(study)
    assert str(from_api.value).startswith("swebench.simulate: ") and words in str(from_api.value)
    assert _after_where(from_api.value) == _after_where(from_file.value)


def test_simulate_refuses_a_list_and_plugins_beside_a_registry(registry):
    with pytest.raises(ConfigError, match=r"swebench.simulate: flux = \['hll', 'roe'\] is a list; one run"):
        swebench.simulate("dam-break", "sph-wb", 50, registry=registry, flux=["hll", "roe"])
    with pytest.raises(ConfigError, match="give plugins or registry, not both"):
        swebench.simulate("dam-break", "sph-wb", 50, registry=registry, plugins=[str(EXAMPLE)])


# -- swebench.run_study ----------------------------------------------------------------------

STUDY = {"name": "two", "defaults": {"scene": "dam-break", "n": 50},
         "sweep": [{"scheme": ["sph-wb", "hydrostatic-upwind"]}]}


def test_run_study_takes_a_dict_or_a_file_and_stores_only_when_asked(tmp_path):
    df = swebench.run_study(STUDY)
    assert list(df["scheme"]) == ["sph-wb", "hydrostatic-upwind"] and (df["status"] == "ok").all()
    assert "run_key" not in df  # nothing stored
    file = tmp_path / "two.toml"
    file.write_text('name = "two"\n[defaults]\nscene = "dam-break"\nn = 50\n'
                    '[[sweep]]\nscheme = ["sph-wb", "hydrostatic-upwind"]\n')
    results = tmp_path / "results"
    from_file = swebench.run_study(file, results=results)
    assert from_file["l2_q"].tolist() == df["l2_q"].tolist()
    assert len(list((results / "two" / "runs").iterdir())) == 2
    again = swebench.run_study(STUDY, results=results)  # read from the store, not run again
    assert again["wall_loop"].tolist() == from_file["wall_loop"].tolist()
    forced = swebench.run_study(STUDY, results=results, force=True)
    assert forced["wall_loop"].tolist() != from_file["wall_loop"].tolist()


def test_run_study_refuses_what_is_not_a_study(tmp_path):
    with pytest.raises(ConfigError, match="must be the path of a study file or a dict"):
        swebench.run_study(42)
    with pytest.raises(ConfigError, match=r"<study dict> \(top level\): unknown key 'sweeps'"):
        swebench.run_study({"name": "x", "sweeps": []})
    with pytest.raises(ConfigError, match="jobs = 0"):
        swebench.run_study(STUDY, jobs=0)
    with pytest.raises(ConfigError, match="does not exist"):
        swebench.run_study(tmp_path / "missing.toml")


def test_run_study_dict_plugins_are_relative_to_the_working_directory(tmp_path, monkeypatch):
    shutil.copy(EXAMPLE, tmp_path / "my_scene.py")
    monkeypatch.chdir(tmp_path)
    study = {"name": "lake", "plugins": ["my_scene.py"],
             "sweep": [{"scene": "gaussian-lake", "scheme": "hydrostatic-upwind", "n": 40, "steps": 20}]}
    df = swebench.run_study(study)
    assert df.loc[0, "status"] == "ok" and df.loc[0, "linf_q"] < 1e-12
    extra = swebench.run_study({**study, "plugins": []}, plugins=[str(tmp_path / "my_scene.py")])
    assert extra.loc[0, "linf_q"] == df.loc[0, "linf_q"]


# -- the guide: scene types and the example scene plugin --------------------------------------

def _guide_table(type_name: str) -> dict[str, list[str]]:
    section = GUIDE.read_text().split(f"### `swebench.{type_name}`\n", 1)[1].split("\n### ", 1)[0]
    rows = [[cell.strip() for cell in line.strip().strip("|").split("|")]
            for line in section.splitlines() if line.startswith("| `")]
    return {row[0].strip("`"): row for row in rows}


@pytest.mark.parametrize("cls", [swebench.Scene, swebench.Boundary, swebench.Scheme], ids=lambda c: c.__name__)
def test_the_guide_documents_every_field_and_its_default(cls):
    table = _guide_table(cls.__name__)
    assert set(table) == {f.name for f in fields(cls)}
    for f in fields(cls):
        default = f.default if f.default is not MISSING else (
            f.default_factory() if f.default_factory is not MISSING else MISSING)
        expected = "required" if default is MISSING else f"`{default!r}`"
        assert table[f.name][-1] == expected, f"{cls.__name__}.{f.name}"
        assert len(table[f.name]) == 4 and all(table[f.name]), f"{cls.__name__}.{f.name}: field, type, meaning, default"


def test_the_guide_shows_the_example_scene_file_as_it_stands():
    assert f"```python\n{EXAMPLE.read_text()}```" in GUIDE.read_text()


def test_the_example_scene_passes_swebench_check(tmp_path, capsys):
    plugin = shutil.copy(EXAMPLE, tmp_path / "my_scene.py")  # no bytecode written beside the example
    assert main(["check", "scene", "gaussian-lake", "--plugin", str(plugin)]) == 0
    out = capsys.readouterr().out
    assert "exact-solution" in out and "smoke[sph-wb]" in out and "all declared properties hold" in out


def test_the_guide_runs_the_example_scene_through_simulate(tmp_path, monkeypatch):
    # The guide's Python block, run where the example lives at docs/examples/my_scene.py.
    (tmp_path / "docs" / "examples").mkdir(parents=True)
    shutil.copy(EXAMPLE, tmp_path / "docs" / "examples" / "my_scene.py")
    monkeypatch.chdir(tmp_path)
    blocks = re.findall(r"```python\n(.*?)```", GUIDE.read_text(), flags=re.S)
    namespace = {}
    exec(next(b for b in blocks if "balanced = swebench.simulate(" in b), namespace)
    balanced, pointwise = namespace["balanced"], namespace["pointwise"]
    # A lake at rest: the well-balanced source keeps it to round-off, the pointwise one not.
    assert balanced.status == "ok" and balanced.t_reached == pytest.approx(5.0)
    assert max(balanced.errors["linf_q"], balanced.errors["linf_h"]) < 1e-12
    assert pointwise.errors["linf_q"] > 1e-2
    cells = swebench.simulate(scheme="hydrostatic-upwind", **namespace["lake"])
    assert max(cells.errors["linf_q"], cells.errors["linf_h"]) < 1e-12
