"""Stored runs: keyed by what they depend on, reused, resumed after an interruption, rerun."""

import subprocess
import sys
from pathlib import Path

import pytest

from swebench.runner.run import run
from swebench.runner.store import ResultStore, describe, run_key
from swebench.runner.execute import run_study
from swebench.runner.study import load_study

ROOT = Path(__file__).parents[1]
STUDY = """
name = "tiny"
[defaults]
steps = 20
[[sweep]]
scheme = ["hydrostatic-upwind", "sph-wb"]
scene = "goutal-sf"
n = [20, 40]
"""


@pytest.fixture
def study(tmp_path):
    path = tmp_path / "tiny.toml"
    path.write_text(STUDY)
    return load_study(path)


class Counting:
    """A run function that counts its calls and can be told to stop the study at call k."""

    def __init__(self, interrupt_at=None):
        self.calls = 0
        self.interrupt_at = interrupt_at

    def __call__(self, config, registry):
        self.calls += 1
        if self.calls == self.interrupt_at:
            raise KeyboardInterrupt
        return run(config, registry)


def test_stored_runs_are_not_run_again(study, registry, tmp_path):
    store = ResultStore(tmp_path / "runs")
    first, counting = run_study(study, registry, store=store), Counting()
    again = run_study(study, registry, run_fn=counting, store=store)
    assert counting.calls == 0
    assert list(again.l2_q) == list(first.l2_q) and len(list(store.root.iterdir())) == 4
    forced = Counting()
    run_study(study, registry, run_fn=forced, store=store, force=True)
    assert forced.calls == 4


def test_an_interrupted_study_resumes_with_the_missing_runs(study, registry, tmp_path):
    store = ResultStore(tmp_path / "runs")
    with pytest.raises(KeyboardInterrupt):
        run_study(study, registry, run_fn=Counting(interrupt_at=3), store=store)
    assert len(list(store.root.iterdir())) == 2  # the two finished runs are kept
    resumed = Counting()
    df = run_study(study, registry, run_fn=resumed, store=store)
    assert resumed.calls == 2 and len(df) == 4 and (df.status == "ok").all()


def test_the_key_follows_the_physics_not_the_label(study, registry):
    base = study.runs[0].resolve(registry)
    key = run_key(describe(base, registry))
    assert run_key(describe(base.__class__(**{**base.as_dict(), "label": "other"}), registry)) == key
    assert run_key(describe(base.__class__(**{**base.as_dict(), "n": 21}), registry)) != key


def test_rerun_reproduces_a_stored_run(study, registry, tmp_path):
    store = ResultStore(tmp_path / "runs")
    df = run_study(study, registry, store=store)
    folder = store.folder(df.run_key.iloc[1])
    assert (folder / "config.json").is_file()
    out = subprocess.run([sys.executable, "-m", "swebench", "rerun", str(folder)], cwd=ROOT,
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert "identical to the stored run" in out.stdout


def test_final_fields_are_stored_when_asked(study, registry, tmp_path):
    import dataclasses

    import numpy as np

    store = ResultStore(tmp_path / "runs")
    study.runs = [dataclasses.replace(c, save_fields=True) for c in study.runs]
    df = run_study(study, registry, store=store)
    assert "_fields" not in df.columns
    saved = np.load(store.folder(df.run_key.iloc[0]) / "fields.npz")
    direct = run(study.runs[0], registry)
    assert np.array_equal(saved["q"], direct.fields.q) and set(saved.files) == {"x", "h", "q", "z", "volume"}
