"""A run's fields in the files other tools read (swebench.runner.field_files): netCDF through
xarray for cells and 1D runs, VTK point data through meshio for 2D particles, each a round
trip to the same Fields, written by the store beside fields.npz and covered by its checks."""

from __future__ import annotations

import hashlib
import json
import logging

import meshio
import numpy as np
import pytest
import xarray as xr

from swebench.core.geometry import Domain
from swebench.core.result import Fields, RunResult
from swebench.core.scene import cell_grid
from swebench.runner.execute import run_study
from swebench.runner.field_files import (NETCDF, VTU, field_files, grid_axes, read_netcdf, read_npz, read_vtu)
from swebench.runner.store import ResultStore
from swebench.runner.study import load_study

ATTRIBUTES = {"scene": "lake-immersed-2d", "scheme": "hydrostatic-upwind", "t": 0.125, "label": "a run",
              "run_key": "0123456789abcdef"}


def cell_fields(n: int = 8) -> Fields:
    """Fields on the cells of [0, 2] x [0, 1] in the 2D finite volumes' (x-major) order."""
    (nx, ny), (dx, dy), (xc, yc) = cell_grid(Domain((0.0, 0.0), (2.0, 1.0)), n)
    x, y = (a.ravel() for a in np.meshgrid(xc, yc, indexing="ij"))
    return Fields(x.copy(), 1.0 + 0.1 * np.sin(x) * y, 0.3 * x - y, 0.2 * np.cos(y), np.full(nx * ny, dx * dy),
                  hv=x * y - 0.5, positions=np.column_stack([x, y]))


def particle_fields(n: int = 60, seed: int = 3) -> Fields:
    """Fields on jittered points of the unit square (not a grid)."""
    rng = np.random.default_rng(seed)
    positions = rng.uniform(0.0, 1.0, (n, 2))
    x, y = positions.T
    return Fields(x.copy(), 1.0 + x * y, np.sin(x), 0.1 * y, rng.uniform(0.01, 0.02, n), hv=np.cos(y) - 1.0,
                  positions=positions)


def line_fields(n: int = 12) -> Fields:
    x = np.sort(np.random.default_rng(1).uniform(0.0, 25.0, n))
    return Fields(x, 2.0 - x / 25, np.full(n, 4.42), 0.2 * np.exp(-(x - 10) ** 2), np.full(n, 25.0 / n))


def assert_same_fields(a: Fields, b: Fields) -> None:
    for name in ("x", "h", "q", "z", "volume", "hv", "positions"):
        left, right = getattr(a, name), getattr(b, name)
        assert (left is None) == (right is None), name
        if left is not None:
            assert np.array_equal(left, right), name


# -- the formats -------------------------------------------------------------------------------

def test_grid_axes_are_found_for_cells_in_x_major_order_only():
    cells = cell_fields()
    xs, ys = grid_axes(cells.positions)
    assert (xs.size, ys.size) == (8, 4) and np.all(np.diff(xs) > 0) and np.all(np.diff(ys) > 0)
    assert grid_axes(cells.positions[::-1]) is None  # the same points in another order
    assert grid_axes(cells.positions[1:]) is None
    assert grid_axes(particle_fields().positions) is None


def test_cell_fields_round_trip_through_netcdf(tmp_path):
    cells = cell_fields()
    files = field_files(cells.saved(), ATTRIBUTES)
    assert list(files) == [NETCDF]
    path = tmp_path / NETCDF
    path.write_bytes(files[NETCDF])
    with xr.open_dataset(path) as ds:  # what a user of xarray sees
        assert dict(ds.sizes) == {"y": 4, "x": 8} and ds["h"].dims == ("y", "x")
        assert {"h", "hu", "hv", "z", "volume"} <= set(ds.data_vars)
        assert {k: ds.attrs[k] for k in ATTRIBUTES} == ATTRIBUTES and ds.attrs["dimension"] == 2
        # The cell at (x_i, y_j) is row j, column i.
        i, j = 5, 2
        at = np.flatnonzero((cells.positions[:, 0] == ds.x.values[i]) & (cells.positions[:, 1] == ds.y.values[j]))
        assert float(ds["hv"][j, i]) == cells.hv[at[0]]
    back, attributes = read_netcdf(path)
    assert_same_fields(back, cells)
    assert attributes["scene"] == "lake-immersed-2d" and attributes["t"] == 0.125


def test_1d_fields_round_trip_through_netcdf(tmp_path):
    line = line_fields()
    path = tmp_path / NETCDF
    path.write_bytes(field_files(line.saved(), {"scene": "goutal-sf", "t": 3.0, "label": None})[NETCDF])
    with xr.open_dataset(path) as ds:
        assert ds["h"].dims == ("x",) and ds.attrs["label"] == "" and ds.attrs["dimension"] == 1
    back, _ = read_netcdf(path)
    assert_same_fields(back, line)


def test_particle_fields_round_trip_through_vtk(tmp_path):
    cloud = particle_fields()
    files = field_files(cloud.saved(), ATTRIBUTES)
    assert list(files) == [VTU]
    path = tmp_path / VTU
    path.write_bytes(files[VTU])
    mesh = meshio.read(path)  # what ParaView reads: points, vertex cells, point data, TimeValue
    assert mesh.points.shape == (60, 3) and np.all(mesh.points[:, 2] == 0)
    assert mesh.cells[0].type == "vertex" and len(mesh.cells[0].data) == 60
    assert np.array_equal(mesh.point_data["free_surface"], cloud.h + cloud.z)
    assert mesh.field_data["TimeValue"][0] == 0.125
    back, attributes = read_vtu(path)
    assert_same_fields(back, cloud)
    assert attributes == ATTRIBUTES


# -- in the store ------------------------------------------------------------------------------

STUDY = """
name = "files"
[[sweep]]
scheme = "hydrostatic-upwind"
scene = "{scene}"
n = [8, 9]
save_fields = true
"""


class FakeRun:
    """A run function that 'computes' the given fields (no engine)."""

    def __init__(self, fields):
        self.fields, self.calls = fields, 0

    def __call__(self, config, registry):
        self.calls += 1
        return RunResult(config=config.resolve(registry).as_dict(), status="ok", t_reached=0.5,
                         metrics={"l2_q": 1.0 / config.n}, cost={"steps": 3}, fields=self.fields)


def stored(tmp_path, registry, fields, scene="lake-immersed-2d"):
    path = tmp_path / "files.toml"
    path.write_text(STUDY.format(scene=scene))
    study = load_study(path)
    store = ResultStore(tmp_path / "runs")
    df = run_study(study, registry, run_fn=FakeRun(fields), store=store)
    return study, store, df


@pytest.mark.parametrize("kind", ["cells", "particles"])
def test_the_store_writes_and_checksums_the_file_beside_fields_npz(tmp_path, registry, kind):
    fields, name, read = ((cell_fields(), NETCDF, read_netcdf) if kind == "cells"
                          else (particle_fields(), VTU, read_vtu))
    _, store, df = stored(tmp_path, registry, fields)
    folder = store.folder(df.run_key.iloc[0])
    listed = json.loads((folder / "manifest.json").read_text())["sha256"]
    assert set(listed) == {"config.json", "result.json", "fields.npz", name}
    assert listed[name] == hashlib.sha256((folder / name).read_bytes()).hexdigest()
    back, attributes = read(folder / name)
    assert_same_fields(back, read_npz(folder / "fields.npz"))
    assert_same_fields(back, fields)
    assert attributes["run_key"] == folder.name and attributes["t"] == 0.5
    assert attributes["scene"] == "lake-immersed-2d" and attributes["scheme"] == "hydrostatic-upwind"


def test_a_1d_run_gets_its_netcdf_file(tmp_path, registry):
    _, store, df = stored(tmp_path, registry, line_fields(), scene="goutal-sf")
    folder = store.folder(df.run_key.iloc[0])
    assert_same_fields(read_netcdf(folder / NETCDF)[0], line_fields())


def _edit_netcdf(folder):
    data = bytearray((folder / NETCDF).read_bytes())
    data[-8:] = b"\x00" * 8  # the last value of the last variable
    (folder / NETCDF).write_bytes(bytes(data))


def _unlist_netcdf(folder):
    (folder / NETCDF).unlink()
    manifest = json.loads((folder / "manifest.json").read_text())
    del manifest["sha256"][NETCDF]
    (folder / "manifest.json").write_text(json.dumps(manifest))


@pytest.mark.parametrize("damage", [_edit_netcdf, lambda f: (f / NETCDF).unlink(), _unlist_netcdf],
                         ids=["an edited value", "file removed", "file removed and unlisted"])
def test_a_damaged_netcdf_file_makes_the_run_computed_again(tmp_path, registry, caplog, damage):
    study, store, df = stored(tmp_path, registry, cell_fields())
    folder = store.folder(df.run_key.iloc[1])
    before = (folder / NETCDF).read_bytes()
    damage(folder)
    assert store.problem(folder.name) is not None
    again = FakeRun(cell_fields())
    with caplog.at_level(logging.WARNING, logger="swebench.store"):
        run_study(study, registry, run_fn=again, store=store)
    assert again.calls == 1 and str(folder) in caplog.text
    assert store.problem(folder.name) is None and (folder / NETCDF).read_bytes() == before


def test_a_save_that_fails_writing_the_netcdf_file_keeps_the_stored_run(tmp_path, registry, monkeypatch):
    study, store, df = stored(tmp_path, registry, cell_fields())
    folder = store.folder(df.run_key.iloc[0])
    before = {p.name: p.read_bytes() for p in folder.iterdir()}
    from swebench.runner import store as store_module

    def full_disk(arrays, attributes):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(store_module, "field_files", full_disk)
    run_study(study, registry, run_fn=FakeRun(cell_fields()), store=store, force=True)
    assert {p.name: p.read_bytes() for p in folder.iterdir()} == before
    assert store.problem(folder.name) is None
