"""Stored runs cannot lie: a damaged or edited run is computed again (one warning), saves
are all-or-nothing, requested fields are produced, reruns compare every column, and an
unwritable store loses no row."""

from __future__ import annotations

import builtins
import dataclasses
import errno
import hashlib
import io
import json
import logging
import os
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from swebench.cli.main import main
from swebench.core.result import Fields, RunResult
from swebench.runner.execute import run_study, write_csv
from swebench.runner.store import SCHEMA, ResultStore, column_order
from swebench.runner.study import load_study

STUDY = """
name = "trust"
[[sweep]]
scheme = "hydrostatic-upwind"
scene = "goutal-sf"
n = [10, 20, 30]
"""


def fake_fields(n: int) -> Fields:
    x = np.linspace(0.0, 25.0, n)
    return Fields(x=x, h=1.0 + x / n, q=np.full(n, 0.18), z=np.zeros(n), volume=np.full(n, 25.0 / n))


class FakeRun:
    """A run function that counts its calls and 'computes' l2_q = 1/n (no engine)."""

    def __init__(self):
        self.calls = 0

    def __call__(self, config, registry):
        self.calls += 1
        return RunResult(config=config.resolve(registry).as_dict(), status="ok",
                         metrics={"l2_q": 1.0 / config.n}, cost={"steps": config.n, "wall_loop": 0.1},
                         diagnostics={"dt_min": 0.5}, fields=fake_fields(config.n))


@pytest.fixture
def study(tmp_path):
    path = tmp_path / "trust.toml"
    path.write_text(STUDY)
    return load_study(path)


def with_fields(study):
    return dataclasses.replace(study, runs=[dataclasses.replace(c, save_fields=True) for c in study.runs])


def store_warnings(caplog) -> list[str]:
    return [r.getMessage() for r in caplog.records if r.name == "swebench.store" and r.levelno == logging.WARNING]


def resign(folder: Path) -> None:
    """Rewrite the manifest's checksums for the files as they are now (a consistent forgery)."""
    manifest = json.loads((folder / "manifest.json").read_text())
    manifest["sha256"] = {name: hashlib.sha256((folder / name).read_bytes()).hexdigest()
                          for name in manifest["sha256"]}
    (folder / "manifest.json").write_text(json.dumps(manifest))


def edit_row(folder: Path, change) -> None:
    row = json.loads((folder / "result.json").read_text())
    change(row)
    (folder / "result.json").write_text(json.dumps(row))


def _replace_by_folder(path: Path) -> None:
    path.unlink()
    path.mkdir()
    (path / "inside").write_text("x")


def _replace_run_folder_by_file(folder: Path) -> None:
    shutil.rmtree(folder)
    folder.write_text("not a run")


def _other_runs_config(folder: Path) -> None:
    sibling = next(p for p in folder.parent.iterdir() if p != folder)
    shutil.copy(sibling / "config.json", folder / "config.json")
    resign(folder)


DAMAGES = {
    "empty object": lambda f: (f / "result.json").write_text("{}"),
    "a list": lambda f: (f / "result.json").write_text("[1, 2]"),
    "an edited number": lambda f: edit_row(f, lambda row: row.update(l2_q=99.0)),
    "columns missing, re-signed": lambda f: (edit_row(f, lambda row: row.pop("status")), resign(f)),
    "another schema, re-signed": lambda f: (f / "manifest.json").write_text(
        json.dumps({**json.loads((f / "manifest.json").read_text()), "schema": SCHEMA - 1})),
    "no manifest": lambda f: (f / "manifest.json").unlink(),
    "binary result": lambda f: (f / "result.json").write_bytes(b"\x00\xff\xfe garbage \x80"),
    "binary manifest": lambda f: (f / "manifest.json").write_bytes(b"\x89PNG\r\n\x1a\n\x00"),
    "truncated fields": lambda f: (f / "fields.npz").write_bytes((f / "fields.npz").read_bytes()[:40]),
    "folder for result.json": lambda f: _replace_by_folder(f / "result.json"),
    "folder for manifest.json": lambda f: _replace_by_folder(f / "manifest.json"),
    "file for the run folder": _replace_run_folder_by_file,
    "another run's config, re-signed": _other_runs_config,
}


@pytest.mark.parametrize("damage", DAMAGES.values(), ids=DAMAGES.keys())
def test_a_damaged_stored_run_is_computed_again_with_one_warning(study, registry, tmp_path, caplog, damage):
    store = ResultStore(tmp_path / "runs")
    study = with_fields(study)
    first = run_study(study, registry, run_fn=FakeRun(), store=store)
    folder = store.folder(first.run_key.iloc[1])
    damage(folder)

    again = FakeRun()
    df = run_study(study, registry, run_fn=again, store=store)
    assert again.calls == 1  # only the damaged run
    (warning,) = store_warnings(caplog)
    assert str(folder) in warning
    pd.testing.assert_frame_equal(df, first)  # the true row, not the damaged one
    assert store.problem(folder.name) is None  # replaced by a sound entry
    caplog.clear()
    third = FakeRun()
    run_study(study, registry, run_fn=third, store=store)
    assert third.calls == 0 and store_warnings(caplog) == []
    assert sorted(p.name for p in store.root.iterdir()) == sorted(first.run_key)  # no temporary left


def test_a_save_that_dies_halfway_leaves_the_stored_run_as_it_was(study, registry, tmp_path, monkeypatch, caplog):
    store = ResultStore(tmp_path / "runs")
    study = with_fields(study)
    first = run_study(study, registry, run_fn=FakeRun(), store=store)
    folder = store.folder(first.run_key.iloc[0])
    before = {p.name: p.read_bytes() for p in folder.iterdir()}

    def dies_halfway(file, **arrays):
        target = open(file, "wb") if isinstance(file, (str, os.PathLike)) else file
        target.write(b"PK\x03\x04 half a zip")
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(np, "savez_compressed", dies_halfway)
    run_study(study, registry, run_fn=FakeRun(), store=store, force=True)
    assert {p.name: p.read_bytes() for p in folder.iterdir()} == before
    assert store.load(folder.name, fields=True) is not None
    assert len(store_warnings(caplog)) == 1 and "No space left on device" in store_warnings(caplog)[0]
    assert sorted(p.name for p in store.root.iterdir()) == sorted(first.run_key)


def test_fields_asked_for_are_computed_for_runs_stored_without_them(study, registry, tmp_path, caplog):
    store = ResultStore(tmp_path / "runs")
    df = run_study(study, registry, run_fn=FakeRun(), store=store)
    assert not any((store.folder(k) / "fields.npz").exists() for k in df.run_key)
    asked = FakeRun()
    df = run_study(with_fields(study), registry, run_fn=asked, store=store)
    assert asked.calls == 3 and store_warnings(caplog) == []  # not damaged: just not stored
    for key, n in zip(df.run_key, df.n):
        assert np.array_equal(np.load(store.folder(key) / "fields.npz")["h"], fake_fields(n).h)
    for runs in (with_fields(study), study):  # stored with fields: enough either way
        counting = FakeRun()
        run_study(runs, registry, run_fn=counting, store=store)
        assert counting.calls == 0


def test_a_computed_and_a_loaded_table_have_the_same_csv(registry, tmp_path):
    path = tmp_path / "two.toml"
    path.write_text('name = "two"\n[defaults]\nsteps = 5\n[[sweep]]\nscene = "goutal-sf"\n'
                    'scheme = ["hydrostatic-upwind", "sph-wb"]\nn = 20\n')
    study, store = load_study(path), ResultStore(tmp_path / "runs")
    computed = write_csv(run_study(study, registry, store=store), tmp_path / "computed.csv").read_text()
    loaded = write_csv(run_study(study, registry, store=store, run_fn=FakeRun()), tmp_path / "loaded.csv")
    assert loaded.read_text() == computed
    header = computed.splitlines()[0].split(",")
    assert header[:3] == ["scene", "scheme", "n"] and header[-1] == "run_key"
    assert header.index("fail_x") < header.index("wall_loop") < header.index("l2_q") < header.index("diag_dt_min")


def test_column_order_puts_diagnostics_after_every_metric():
    rows = [{"status": "ok", "scene": "a", "l2_q": 1.0, "diag_dt_min": 0.1, "run_key": "k"},
            {"scene": "b", "status": "ok", "l2_h": 2.0, "run_key": "j"}]
    assert column_order(rows) == ["scene", "status", "l2_q", "l2_h", "diag_dt_min", "run_key"]


# -- an unwritable store -------------------------------------------------------------------

def full_disk_under(root: Path, monkeypatch) -> None:
    """Every file opened for writing under ``root`` fails as on a full disk."""
    real_open = builtins.open

    def opener(file, mode="r", *args, **kwargs):
        if any(m in mode for m in "wax+") and Path(os.fspath(file)).resolve().is_relative_to(root.resolve()):
            raise OSError(errno.ENOSPC, "No space left on device", os.fspath(file))
        return real_open(file, mode, *args, **kwargs)

    monkeypatch.setattr(builtins, "open", opener)
    monkeypatch.setattr(io, "open", opener)


def refused_folders_under(root: Path, monkeypatch) -> None:
    """Making a folder under ``root`` is refused as in a read-only folder."""
    real_mkdir = Path.mkdir

    def mkdir(self, *args, **kwargs):
        if self.resolve().is_relative_to(root.resolve()):
            raise PermissionError(errno.EACCES, "Permission denied", str(self))
        return real_mkdir(self, *args, **kwargs)

    monkeypatch.setattr(Path, "mkdir", mkdir)


@pytest.mark.parametrize("fault", [full_disk_under, refused_folders_under])
def test_an_unwritable_store_is_said_once_and_every_row_is_kept(study, registry, tmp_path, monkeypatch, caplog, fault):
    store = ResultStore(tmp_path / "runs")
    fault(store.root, monkeypatch)
    counting = FakeRun()
    df = run_study(study, registry, run_fn=counting, store=store)
    assert counting.calls == 3 and list(df.l2_q) == [1 / 10, 1 / 20, 1 / 30]
    (warning,) = store_warnings(caplog)
    assert str(store.root) in warning and "without storing" in warning
    assert not store.root.exists() or not any(store.root.iterdir())


def test_a_read_only_results_folder_keeps_every_row(study, registry, tmp_path, caplog):
    results = tmp_path / "results"
    results.mkdir()
    results.chmod(0o500)
    try:
        try:
            (results / "probe").write_text("")
            pytest.skip("this user writes into read-only folders (root)")
        except PermissionError:
            pass
        df = run_study(study, registry, run_fn=FakeRun(), store=ResultStore(results / "trust" / "runs"))
    finally:
        results.chmod(0o700)
    assert len(df) == 3 and (df.status == "ok").all()
    (warning,) = store_warnings(caplog)
    assert str(results / "trust" / "runs") in warning


def test_swebench_run_with_an_unwritable_store_still_writes_the_csv(tmp_path, monkeypatch, capsys, caplog):
    study = tmp_path / "tiny.toml"
    study.write_text('name = "tiny"\n[[sweep]]\nscene = "goutal-sf"\nscheme = "hydrostatic-upwind"\n'
                     'n = [10, 20]\nsteps = 3\n')
    full_disk_under(tmp_path / "results", monkeypatch)
    code = main(["run", str(study), "--results", str(tmp_path / "results"), "-o", str(tmp_path / "out.csv"),
                 "-q", "--executor", "serial"])
    assert code == 0
    assert len(pd.read_csv(tmp_path / "out.csv")) == 2
    assert "Traceback" not in capsys.readouterr().err
    (warning,) = store_warnings(caplog)
    assert warning.startswith(f"cannot store runs in {tmp_path / 'results' / 'tiny' / 'runs'}")


# -- rerun ---------------------------------------------------------------------------------

@pytest.fixture
def stored_run(registry, tmp_path):
    path = tmp_path / "one.toml"
    path.write_text('name = "one"\n[[sweep]]\nscene = "goutal-sf"\nscheme = "hydrostatic-upwind"\nn = 20\nsteps = 5\n')
    store = ResultStore(tmp_path / "runs")
    df = run_study(load_study(path), registry, store=store)
    return store.folder(df.run_key.iloc[0])


def rerun(capsys, *args):
    code = main(["rerun", *map(str, args)])
    return code, capsys.readouterr()


def test_rerun_shows_an_edited_number_with_every_digit(stored_run, capsys, caplog):
    true_l2_h = json.loads((stored_run / "result.json").read_text())["l2_h"]
    edit_row(stored_run, lambda row: row.update(l2_h=99))
    code, out = rerun(capsys, stored_run)
    assert code == 1
    lines = out.out.splitlines()
    assert lines[0].split() == ["column", "stored", "rerun"]
    assert lines[1].split() == ["l2_h", "99", f"{true_l2_h:.17g}"] and len(lines[1:lines.index("")]) == 1
    assert "DIFFERS" in out.out
    (warning,) = store_warnings(caplog)  # the edit is also caught by the checksum
    assert "fails its check" in warning and str(stored_run) in warning


def test_rerun_counts_a_missing_column_as_a_difference(stored_run, capsys):
    edit_row(stored_run, lambda row: (row.pop("diag_dt_min"), row.update(wall_loop=-1.0, max_rss_mb=0.0)))
    code, out = rerun(capsys, stored_run)
    assert code == 1
    differing = [line.split()[0] for line in out.out.splitlines()[1:] if line and not line.startswith("DIFF")]
    assert differing == ["diag_dt_min"]  # timings and memory are not compared
    assert "(missing)" in out.out


def test_rerun_rtol_applies_to_numbers_only(stored_run, capsys):
    edit_row(stored_run, lambda row: row.update(l2_q=row["l2_q"] * (1 + 1e-10)))
    assert rerun(capsys, stored_run)[0] == 1
    code, out = rerun(capsys, stored_run, "--rtol", "1e-9")
    assert code == 0 and "identical to the stored run" in out.out
    edit_row(stored_run, lambda row: row.update(status="failed"))
    code, out = rerun(capsys, stored_run, "--rtol", "1")
    assert code == 1 and out.out.splitlines()[1].split()[:1] == ["status"]


@pytest.mark.parametrize("garbage", [b"\x00\xff\x80 binary", b"[1, 2]", b"{}"])
def test_rerun_of_a_garbage_configuration_is_one_message(stored_run, capsys, garbage):
    (stored_run / "config.json").write_bytes(garbage)
    code, out = rerun(capsys, stored_run)
    assert code == 2 and "not a run configuration" in out.err and "Traceback" not in out.err


def test_rerun_rejects_a_negative_tolerance(stored_run, capsys):
    with pytest.raises(SystemExit) as info:
        main(["rerun", str(stored_run), "--rtol", "-1"])
    assert info.value.code == 2 and "must be a finite number >= 0" in capsys.readouterr().err
