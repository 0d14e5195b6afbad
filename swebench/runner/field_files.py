"""A run's final fields in the files other tools read: netCDF for cells, VTK for particles.

The store keeps every run's fields as ``fields.npz`` (NumPy's own format). Beside it, so that
a run opens in ParaView, VisIt or xarray without swebench:

- ``fields.nc`` (netCDF 3 through xarray and scipy) when the points are cells of a Cartesian
  grid (:func:`grid_axes`) and for every 1D run: an ``xarray.Dataset`` with coordinates
  ``x`` (and ``y``), variables ``h``, ``hu`` (and ``hv``), ``z`` and ``volume`` (cell length
  or area), 2D variables laid out ``(y, x)`` as CF readers expect, and the run's ``scene``,
  ``scheme``, ``t`` (the time reached), ``label`` and ``run_key`` as attributes;
- ``fields.vtu`` (VTK unstructured grid through meshio) for a 2D set of scattered points
  (particles): the points (z = 0) as vertex cells, the point data ``h``, ``hu``, ``hv``,
  ``z``, ``volume`` and ``free_surface`` (h + z), the time as the field ``TimeValue``
  (what ParaView reads as the data set's time) and the attributes in an XML comment.

:func:`field_files` gives the files' bytes (the store writes and checksums them);
:func:`read_netcdf`, :func:`read_vtu` and :func:`read_npz` give :class:`Fields` back.
xarray and meshio are imported only when a file is written or read.
"""

from __future__ import annotations

import io
import json
import re
import tempfile
from pathlib import Path

import numpy as np

from swebench.core.errors import ConfigError
from swebench.core.result import Fields

NETCDF = "fields.nc"
VTU = "fields.vtu"
#: The run's attributes written into the files, in this order (missing ones as "").
ATTRIBUTES = ("scene", "scheme", "t", "label", "run_key")
UNITS = {"x": "m", "y": "m", "h": "m", "hu": "m2 s-1", "hv": "m2 s-1", "z": "m"}
LONG_NAMES = {"h": "water depth", "hu": "discharge along x", "hv": "discharge along y", "z": "topography",
              "free_surface": "free surface h + z"}


def grid_axes(positions: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """The axes (xs, ys) of a Cartesian grid when the (n, 2) ``positions`` are its points in
    x-major order (point i * len(ys) + j at (xs[i], ys[j]), the layout of the 2D cells);
    None for any other set of points (particles)."""
    positions = np.asarray(positions, dtype=float)
    if positions.ndim != 2 or positions.shape[1] != 2 or len(positions) == 0:
        return None
    xs, ys = np.unique(positions[:, 0]), np.unique(positions[:, 1])
    if xs.size * ys.size != len(positions):
        return None
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    if np.array_equal(gx.ravel(), positions[:, 0]) and np.array_equal(gy.ravel(), positions[:, 1]):
        return xs, ys
    return None


def fields_of(arrays: dict) -> Fields:
    """:class:`Fields` from the arrays a run stores (``Fields.saved()``, fields.npz)."""
    names = ("x", "h", "q", "z", "volume")
    missing = [k for k in names if k not in arrays]
    if missing:
        raise ConfigError(f"fields: no {', '.join(missing)} (the stored fields hold {', '.join(sorted(arrays))})")
    extra = {k: np.asarray(arrays[k]) for k in ("hv", "positions") if k in arrays}
    return Fields(*(np.asarray(arrays[k]) for k in names), **extra)


def field_files(arrays: dict, attributes: dict) -> dict[str, bytes]:
    """The files beside fields.npz of a run's stored ``arrays`` (``Fields.saved()``):
    {``fields.nc``: bytes} for cells on a grid and 1D runs, {``fields.vtu``: bytes} for
    scattered 2D points."""
    fields = fields_of(arrays)
    attributes = {k: _attribute(attributes.get(k)) for k in ATTRIBUTES}
    if fields.dimension == 2 and grid_axes(fields.positions) is None:
        return {VTU: vtu_bytes(fields, attributes)}
    return {NETCDF: netcdf_bytes(fields, attributes)}


def _attribute(value):
    """A netCDF 3 attribute: a number as it is, anything else (None, a bool) as text."""
    if isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_)):
        return value
    return "" if value is None else str(value)


# -- netCDF ----------------------------------------------------------------------------------

def dataset(fields: Fields, attributes: dict | None = None):
    """An ``xarray.Dataset`` of 1D fields or of 2D fields on a grid (``ConfigError`` for
    scattered 2D points, which have no grid to lay out: use :func:`vtu_bytes`)."""
    import xarray as xr

    values = {"h": fields.h, "hu": fields.q, "z": fields.z, "volume": fields.volume}
    if fields.dimension == 1:
        coords, dims = {"x": np.asarray(fields.x)}, ("x",)
    else:
        axes = grid_axes(fields.positions)
        if axes is None:
            raise ConfigError("netCDF: the 2D points are not the cells of a Cartesian grid in x-major order "
                              "(particles are written as VTK point data, fields.vtu)")
        coords, dims = {"x": axes[0], "y": axes[1]}, ("y", "x")
        values["hv"] = fields.hv
        shape = (axes[0].size, axes[1].size)
        values = {k: np.asarray(v).reshape(shape).T for k, v in values.items()}
    data = {k: (dims, v, _variable_attributes(k, fields.dimension)) for k, v in values.items()}
    ds = xr.Dataset(data, coords={k: (k, v, {"units": "m"}) for k, v in coords.items()},
                    attrs=dict(attributes or {}))
    ds.attrs["dimension"] = fields.dimension
    return ds


def _variable_attributes(name: str, dimension: int) -> dict:
    if name == "volume":
        return {"long_name": "cell length" if dimension == 1 else "cell area", "units": "m" if dimension == 1 else "m2"}
    return {"long_name": LONG_NAMES[name], "units": UNITS[name]}


def netcdf_bytes(fields: Fields, attributes: dict | None = None) -> bytes:
    """The netCDF 3 file of :func:`dataset` (written by scipy: no netCDF4 library needed)."""
    return bytes(dataset(fields, attributes).to_netcdf(engine="scipy"))


def read_netcdf(path: str | Path) -> tuple[Fields, dict]:
    """The fields (cells in x-major order, as a 2D run holds them) and attributes of a
    ``fields.nc``."""
    import xarray as xr

    with xr.open_dataset(path, engine="scipy") as ds:
        ds = ds.load()
    x = ds["x"].values
    if "y" not in ds.dims:
        return Fields(x, *(ds[k].values for k in ("h", "hu", "z", "volume"))), dict(ds.attrs)
    gx, gy = np.meshgrid(x, ds["y"].values, indexing="ij")
    flat = {k: ds[k].transpose("x", "y").values.ravel() for k in ("h", "hu", "hv", "z", "volume")}
    positions = np.column_stack([gx.ravel(), gy.ravel()])
    fields = Fields(positions[:, 0].copy(), flat["h"], flat["hu"], flat["z"], flat["volume"], hv=flat["hv"],
                    positions=positions)
    return fields, dict(ds.attrs)


# -- VTK -------------------------------------------------------------------------------------

def vtu_bytes(fields: Fields, attributes: dict | None = None) -> bytes:
    """A VTK XML unstructured grid of the points (z = 0) as vertex cells with their point
    data; the time reached as the field ``TimeValue``, the attributes as a comment."""
    import meshio

    n = len(fields.h)
    points = np.zeros((n, 3))
    points[:, :fields.dimension] = fields.positions if fields.positions is not None else fields.x[:, None]
    point_data = {"h": fields.h, "hu": fields.q, "hv": fields.hv if fields.hv is not None else np.zeros(n),
                  "z": fields.z, "volume": fields.volume, "free_surface": fields.h + fields.z}
    mesh = meshio.Mesh(points, [("vertex", np.arange(n).reshape(-1, 1))],
                       point_data={k: np.asarray(v, dtype=float) for k, v in point_data.items()})
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / VTU
        mesh.write(path, file_format="vtu")
        text = path.read_text()
    return _with_metadata(text, dict(attributes or {})).encode()


def _with_metadata(text: str, attributes: dict) -> str:
    """The VTU text with a FieldData block (TimeValue) and a comment holding the attributes
    (meshio writes neither)."""
    t = attributes.get("t")
    head = "<UnstructuredGrid>"
    comment = "<!--swebench " + json.dumps(attributes, default=str).replace("--", "- -") + "-->"
    block = ""
    if isinstance(t, (int, float, np.integer, np.floating)):
        block = ('<FieldData><DataArray type="Float64" Name="TimeValue" NumberOfTuples="1" format="ascii">'
                 f"{float(t)!r}</DataArray></FieldData>")
    return text.replace(head, f"{comment}\n{head}\n{block}", 1)


def read_vtu(path: str | Path) -> tuple[Fields, dict]:
    """The fields of a ``fields.vtu`` and the attributes written with them (the time from
    its ``TimeValue``)."""
    import meshio

    mesh = meshio.read(path)
    data = mesh.point_data
    positions = np.ascontiguousarray(mesh.points[:, :2])
    fields = Fields(positions[:, 0].copy(), data["h"], data["hu"], data["z"], data["volume"], hv=data["hv"],
                    positions=positions)
    comment = re.search(r"<!--swebench (.*?)-->", Path(path).read_text())
    attributes = json.loads(comment.group(1)) if comment else {}
    time = mesh.field_data.get("TimeValue")
    if time is not None:
        attributes["t"] = float(np.ravel(time)[0])
    return fields, attributes


def read_npz(path: str | Path) -> Fields:
    """The fields of a stored ``fields.npz``."""
    with np.load(Path(path)) as saved:
        return fields_of(dict(saved))

