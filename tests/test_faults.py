"""Faults tell the truth: errors are not results, a lost worker costs one run, SIGTERM ends
the workers, a corrupt cache heals, a run that cannot fit is refused, a raising plugin is
named. The misbehaving plugins are in tests/fault_plugins/faulty.py."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import pandas as pd
import pytest

from swebench.cli.main import main
from swebench.core.config import RunConfig
from swebench.core.errors import ConfigError
from swebench.core.registry import load_registry
from swebench.engine import codegen, memory
from swebench.runner import execute
from swebench.runner.execute import run_study
from swebench.runner.run import run
from swebench.runner.store import ResultStore
from swebench.runner.study import load_study

FAULTY = str(Path(__file__).parent / "fault_plugins" / "faulty.py")


@pytest.fixture(scope="module")
def faulty_registry():
    return load_registry([FAULTY])


def study_file(tmp_path, scheme, ns, scene="goutal-tf", name="faults"):
    path = tmp_path / f"{name}.toml"
    path.write_text(textwrap.dedent(f"""\
        name = "{name}"
        plugins = [{FAULTY!r}]
        [[sweep]]
        scene = "{scene}"
        scheme = "{scheme}"
        n = {list(ns)}
    """))
    return path


# -- 1. an error is not a result -------------------------------------------------------------

def test_an_error_row_is_marked_and_not_stored_a_numerical_failure_is_stored(tmp_path, faulty_registry):
    store = ResultStore(tmp_path / "runs")
    df = run_study(load_study(study_file(tmp_path, "test-flaky", [10, 14, 15])), faulty_registry, store=store)
    assert list(df["status"]) == ["ok", "error", "failed"]
    assert list(df["dimension"]) == [1, 1, 1]  # the error row's from its scene
    assert df["reason"].iloc[1] == ("error: RuntimeError: a bug in the scheme (raised by scheme 'test-flaky' "
                                    f"(file {FAULTY}), in raise_on_14_fail_on_15())")
    stored = sorted(p.name for p in (tmp_path / "runs").iterdir())
    assert stored == sorted(df["run_key"].iloc[[0, 2]])  # the ok and the failed run, not the error


def test_cli_exits_1_with_a_summary_when_a_run_raised_and_writes_its_csv(tmp_path, capsys):
    path = study_file(tmp_path, "test-flaky", [10, 14, 15])
    out = tmp_path / "out.csv"
    assert main(["run", str(path), "-q", "--no-store", "-j", "1", "-o", str(out)]) == 1
    printed = capsys.readouterr()
    assert printed.err.strip().splitlines() == [
        "swebench: 1 of 3 runs raised errors (not results, not stored): see the `reason` column"]
    assert "3 runs: 1 ok, 1 failed, 1 error; results written to" in printed.out
    assert list(pd.read_csv(out)["status"]) == ["ok", "error", "failed"]


def test_numerical_failures_exit_0_but_1_with_strict(tmp_path, capsys):
    path = study_file(tmp_path, "test-flaky", [10, 15])
    common = ["run", str(path), "-q", "--no-store", "-j", "1", "-o", str(tmp_path / "out.csv")]
    assert main(common) == 0
    assert main([*common, "--strict"]) == 1
    assert "1 of 2 runs failed numerically (--strict)" in capsys.readouterr().err


def test_a_study_where_every_run_raises_exits_1(tmp_path, capsys):
    path = study_file(tmp_path, "test-flaky", [14])
    assert main(["run", str(path), "-q", "--no-store", "-o", str(tmp_path / "out.csv")]) == 1
    assert "1 of 1 runs raised errors" in capsys.readouterr().err


# -- 2. a killed worker costs one run --------------------------------------------------------

def test_a_killed_worker_costs_only_its_own_run(tmp_path, faulty_registry):
    study = load_study(study_file(tmp_path, "test-killer", range(10, 17)))
    df = run_study(study, faulty_registry, jobs=2, plugins=[FAULTY])
    assert list(df["n"]) == list(range(10, 17))
    assert list(df.loc[df["n"] != 13, "status"]) == ["ok"] * 6
    lost = df[df["n"] == 13].iloc[0]
    assert lost["status"] == "error" and "worker process died twice" in lost["reason"]


def test_workers_that_die_before_any_run_give_error_rows_not_a_loop(tmp_path):
    dies = str(Path(FAULTY).with_name("dies_in_workers.py"))
    study = load_study(study_file(tmp_path, "hydrostatic-upwind", [20, 40, 80]))
    df = run_study(study, load_registry([FAULTY, dies]), jobs=2, plugins=[FAULTY, dies])
    assert list(df["status"]) == ["error"] * 3
    assert set(df["reason"]) == {f"error: {execute.DEAD_POOL}"}
    assert list(df["dimension"]) == [1] * 3  # made by the parent, from the scene


# -- 3. SIGTERM ends the workers -------------------------------------------------------------

def test_sigterm_ends_the_worker_processes_and_keeps_stored_runs(tmp_path):
    psutil = pytest.importorskip("psutil")
    path = study_file(tmp_path, "test-sleepy", [1, 600, 601, 602])  # n / 10 seconds each
    env = dict(os.environ)
    proc = subprocess.Popen([sys.executable, "-m", "swebench", "run", str(path), "-j", "2", "-q",
                             "--results", str(tmp_path / "results")], cwd=tmp_path, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    runs = tmp_path / "results" / "faults" / "runs"
    deadline = time.monotonic() + 60
    while not (runs.is_dir() and any(runs.iterdir())) and time.monotonic() < deadline:
        time.sleep(0.2)  # until the short run is stored and two slow ones are running
    time.sleep(0.5)
    children = psutil.Process(proc.pid).children(recursive=True)
    assert children, "the study started no worker processes"
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 128 + signal.SIGTERM, err
    assert err.strip().splitlines()[-1] == "swebench: terminated"
    _, alive = psutil.wait_procs(children, timeout=5)
    assert alive == []
    assert len(list(runs.iterdir())) == 1  # the finished run is kept


# -- 4. the compiled-code cache --------------------------------------------------------------

FV_RUN = RunConfig(scene="goutal-sf", scheme="hydrostatic-upwind", n=20, steps=5)


@pytest.fixture
def fresh_cache(tmp_path, monkeypatch):
    """An empty cache folder, and no generated module in memory (they are named by their
    source only, so one loaded from the shared cache would be reused)."""
    monkeypatch.setenv("SWEBENCH_CACHE_DIR", str(tmp_path / "cache"))
    forget_generated_modules(monkeypatch)
    return tmp_path / "cache"


def forget_generated_modules(monkeypatch):
    for name in [n for n in sys.modules if n.startswith("swebench_generated_")]:
        monkeypatch.delitem(sys.modules, name)


def loop_cache_file(cache, suffix):
    (path,) = (cache / codegen.VERSION_FOLDER / "__pycache__").glob(f"*.fv_run-*{suffix}")
    return path


# The index (.nbi) by default; the compiled data (.nbc) with -m slow (each compiles a loop twice).
@pytest.mark.parametrize("suffix", [pytest.param(".nbc", marks=pytest.mark.slow), ".nbi"])
def test_a_truncated_cache_file_is_discarded_and_compiled_again_once(fresh_cache, monkeypatch, caplog, suffix):
    registry = load_registry()
    assert run(FV_RUN, registry).ok
    path = loop_cache_file(fresh_cache, suffix)
    path.write_bytes(path.read_bytes()[:40])
    forget_generated_modules(monkeypatch)
    with caplog.at_level("WARNING", logger="swebench.cache"):
        assert run(FV_RUN, registry).ok
    warnings = [r.getMessage() for r in caplog.records if r.name == "swebench.cache"]
    assert len(warnings) == 1 and "could not be loaded" in warnings[0] and "compiling again" in warnings[0]
    assert loop_cache_file(fresh_cache, suffix).stat().st_size > 40  # cached afresh
    caplog.clear()
    forget_generated_modules(monkeypatch)
    result = run(FV_RUN, registry)  # a later run loads the new files, silently
    assert result.ok and not [r for r in caplog.records if r.name == "swebench.cache"]


def test_a_garbage_generated_module_is_rewritten(fresh_cache, monkeypatch):
    registry = load_registry()
    reference = run(FV_RUN, registry)
    (module,) = (fresh_cache / codegen.VERSION_FOLDER).glob("swebench_generated_*.py")
    module.write_text("this is not python (\n")
    forget_generated_modules(monkeypatch)
    again = run(FV_RUN, registry)
    assert again.ok and again.metrics["l2_q"] == reference.metrics["l2_q"]


def test_an_unusable_cache_folder_is_reported_once_and_replaced(tmp_path, monkeypatch, caplog):
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    monkeypatch.setenv("SWEBENCH_CACHE_DIR", str(blocker / "cache"))  # below a file: cannot exist
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "tmp"))  # where the fallback goes
    (tmp_path / "tmp").mkdir()
    with caplog.at_level("WARNING", logger="swebench.cache"):
        first, second = codegen.cache_dir(), codegen.cache_dir()
    warnings = [r.getMessage() for r in caplog.records if r.name == "swebench.cache"]
    assert len(warnings) == 1 and "is not writable" in warnings[0] and "SWEBENCH_CACHE_DIR" in warnings[0]
    assert first == second and first.is_dir() and first.is_relative_to(tmp_path / "tmp")


# -- 5. memory -------------------------------------------------------------------------------

@pytest.mark.parametrize("choices", [
    dict(scheme="sph-wb"),
    dict(scheme="sph-wb", h_ratio=1.5),
    dict(scheme="sph-wb", layout="jittered", jitter=0.1),
    dict(scheme="hydrostatic-upwind"),
])
def test_the_memory_estimate_is_within_5_percent_of_the_loops_arrays(choices):
    registry = load_registry()
    config = RunConfig(scene="goutal-tf", n=400, steps=2, **choices)
    result = run(config, registry)
    full = config.resolve(registry)
    scheme = registry.get("scheme", full.scheme).obj
    support = registry.get("kernel", full.kernel).obj.support if full.kernel else 0.0
    estimate = memory.loop_bytes(scheme.discretisation, full.n, support, full.h_ratio or 1.0,
                                 full.jitter if full.layout == "jittered" else 0.0)
    assert estimate / 2**20 == pytest.approx(result.cost["memory_mb"], rel=0.05)


def test_a_run_that_cannot_fit_is_refused_before_allocating(monkeypatch):
    monkeypatch.setattr(memory, "available_bytes", lambda: 2**20)  # 1 MB
    with pytest.raises(ConfigError, match=r"n = 100000 needs about \d+ MB .* more than the 1 MB of memory available"):
        run(RunConfig(scene="goutal-tf", scheme="sph-wb", n=100_000, steps=1), load_registry())


def test_the_cli_refuses_n_1e9_in_one_line(tmp_path, capsys):
    path = tmp_path / "huge.toml"
    path.write_text('name = "huge"\n[[sweep]]\nscene = "goutal-tf"\nscheme = "sph-wb"\nn = 1000000000\n')
    assert memory.loop_bytes("particles", 10**9, 2.0) * memory.PEAK_FACTOR > (memory.available_bytes() or 0)
    assert main(["run", str(path), "-q", "--no-store", "-j", "1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "n = 1000000000 needs about" in err[0] and "MemAvailable" in err[0]


# -- 6. a plugin that raises at set-up ---------------------------------------------------------

@pytest.mark.parametrize("jobs", ["1", "2"])
def test_a_scene_whose_initial_raises_is_named_with_its_origin(tmp_path, capsys, jobs):
    path = study_file(tmp_path, "hydrostatic-upwind", [20, 40], scene="test-broken-initial")
    assert main(["run", str(path), "-q", "--no-store", "-j", jobs]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    for part in ("swebench: error: ", "scene 'test-broken-initial'", f"(file {FAULTY})",
                 "ZeroDivisionError: initial depth divided by zero", "broken_initial()"):
        assert part in err[0]


def test_the_outcome_tally_counts_statuses():
    outcome = execute.Outcome()
    outcome.add_rows(pd.DataFrame({"status": ["ok", "failed", "error", "error"]}))
    assert (outcome.runs, outcome.failed, outcome.errors) == (4, 1, 2)


def test_a_crashed_stability_combination_makes_the_command_exit_1(tmp_path, capsys, monkeypatch):
    from swebench.analysis import stability

    def crash(*args, **kwargs):
        raise RuntimeError("a bug in the bisection")

    monkeypatch.setattr(stability, "stability_of", crash)
    path = tmp_path / "st.toml"
    path.write_text('name = "st"\n[[sweep]]\nscheme = "hydrostatic-upwind"\nscene = "dam-break"\nn = 50\n')
    assert main(["stability", str(path), "-j", "1", "--no-store", "--format", "csv"]) == 1
    assert "1 of 1 runs raised errors (not results, not stored): see the `reason_045` column" in capsys.readouterr().err
