"""Results kept per run on disk, keyed by a hash of everything the run depends on.

One folder per run, ``<root>/<key>/``:

- ``config.json``: the run's description (resolved configuration, the plugins' origins and
  sources, the versions): enough to rerun it; ``<key>`` is its hash;
- ``result.json``: the study row, its columns in table order;
- ``fields.npz``: the final fields (x, h, q, z, volume), when they were asked for, and
  beside it the same fields for other tools (:mod:`swebench.runner.field_files`):
  ``fields.nc`` (netCDF, for cells and 1D runs) or ``fields.vtu`` (VTK, for 2D particles);
- ``manifest.json``: the store schema the run was written with (:data:`SCHEMA`) and the
  sha256 of every other file of the folder.

A run counts as stored only if its folder passes :meth:`ResultStore.problem`: a manifest of
this schema, every file it lists present with that checksum (``fields.npz`` with its
``fields.nc`` or ``fields.vtu``), a ``config.json`` that hashes
to the folder's key and a ``result.json`` that is a complete row (every configuration and
outcome column). Anything else (an edited number, a truncated or garbage file, a folder in
place of a file, a file in place of the folder) is computed again, with one warning on the
``swebench.store`` logger naming the folder, and replaced when the new run is stored. A run
stored without fields counts as not stored when fields are asked for.

A run is written into a fresh folder beside its place (``.<key>.<pid>.tmp``) and renamed
into place once complete, so that no reader ever sees part of a run (``fields.npz``
included) and a save that fails leaves the previous entry as it was. A store that cannot be
written (a read-only folder, a full disk) says so once, with the path, and stores nothing
more: the study goes on and its rows still reach the returned table and the CSV.
"""

from __future__ import annotations

import functools
import hashlib
import io
import json
import logging
import math
import os
import shutil
import sys
from functools import lru_cache
from pathlib import Path

import numba
import numpy as np

from swebench.core.version import __version__
from swebench.core.config import PLUGIN_KEYS, RunConfig
from swebench.core.errors import ConfigError
from swebench.core.result import RunResult
from swebench.runner.field_files import NETCDF, VTU, field_files

PACKAGE = Path(__file__).parents[1]  # the swebench package: every layer
# Keys that name a run without changing what it computes.
NOT_HASHED = ("label", "save_fields")
# 1: config.json and result.json only (nothing to check them against); 2: with manifest.json.
SCHEMA = 2
MANIFEST = "manifest.json"
FILES = ("config.json", "fields.npz", NETCDF, VTU, "result.json")
# The columns every row has, in table order: the configuration, then the outcome.
ROW_KEYS = tuple(RunResult(config=dict.fromkeys(RunConfig.keys()), status="ok").record())
LOG = logging.getLogger("swebench.store")


@lru_cache(maxsize=None)
def code_digest() -> str:
    """A hash of swebench's own source: a changed engine invalidates every stored run."""
    digest = hashlib.sha256()
    for path in sorted(PACKAGE.rglob("*.py")):
        digest.update(path.relative_to(PACKAGE).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def _module_digest(obj) -> str:
    while isinstance(obj, functools.partial):  # a scheme's simulate may be a partial
        obj = obj.func
    module = sys.modules.get(getattr(obj, "__module__", "") or "")
    path = getattr(module, "__file__", None)
    if not path or not os.path.exists(path):
        return "unknown"
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]


def describe(resolved, registry) -> dict:
    """What a run depends on: its resolved configuration, its plugins, the versions."""
    plugins = {}
    for key, kind in (("scene", "scene"), ("scheme", "scheme"), *PLUGIN_KEYS.items()):
        name = getattr(resolved, key)
        if name is None:
            continue
        entry = registry.get(kind, name)
        target = entry.obj.theta if kind == "kernel" else getattr(entry.obj, "simulate", entry.obj)
        if kind == "scene":
            target = entry.obj.initial
        plugins[key] = {"name": name, "origin": entry.origin, "source": _module_digest(target)}
    return {"config": resolved.as_dict(), "plugins": plugins,
            "versions": {"swebench": __version__, "code": code_digest(), "numba": numba.__version__,
                         "numpy": np.__version__, "python": sys.version.split()[0]}}


def run_key(description: dict) -> str:
    hashed = dict(description, config={k: v for k, v in description["config"].items() if k not in NOT_HASHED})
    return hashlib.sha256(json.dumps(hashed, sort_keys=True, default=str).encode()).hexdigest()[:16]


def column_order(rows: list[dict]) -> list[str]:
    """The columns of a run table, in one order whether its rows were computed or loaded:
    configuration and outcome, then cost and metrics as first met, then the scheme's
    diagnostics, then the run key."""
    seen = list(dict.fromkeys(key for row in rows for key in row))
    rest = [key for key in seen if key not in ROW_KEYS and key != "run_key"]
    return ([key for key in ROW_KEYS if key in seen]
            + [key for key in rest if not key.startswith("diag_")]
            + [key for key in rest if key.startswith("diag_")]
            + (["run_key"] if "run_key" in seen else []))


def as_stored(row: dict) -> dict:
    """``row`` as ``result.json`` gives it back (NumPy scalars as Python numbers)."""
    return json.loads(_json_bytes(row))


class _Untrusted(Exception):
    """A stored run that fails its check; the message says why."""


class ResultStore:
    """Finished runs under ``root``, one folder per run key."""

    def __init__(self, root: str | Path):
        self.root = Path(root)
        self.unwritable = False  # set once a save failed: later runs are not stored

    def folder(self, key: str) -> Path:
        return self.root / key

    def load(self, key: str, fields: bool = False) -> dict | None:
        """The stored row of run ``key``, or None when the run must be computed: never
        stored, stored without the ``fields`` asked for, or failing its check (warned)."""
        if not os.path.lexists(self.folder(key)):
            return None
        try:
            listed, row = self._verified(key)
        except _Untrusted as exc:
            LOG.warning("stored run %s is not used: %s; computing it again", self.folder(key), exc)
            return None
        return row if "fields.npz" in listed or not fields else None

    def problem(self, key: str) -> str | None:
        """Why the stored run ``key`` cannot be trusted, or None if it passes its check."""
        try:
            self._verified(key)
        except _Untrusted as exc:
            return str(exc)
        return None

    def save(self, key: str, description: dict, row: dict, fields: dict | None = None) -> Path | None:
        """Store a finished run, replacing the entry of ``key``; None (and one warning, the
        first time) when the store cannot be written."""
        if self.unwritable:
            return None
        try:
            return self._write(key, description, row, fields)
        except OSError as exc:
            self.unwritable = True
            where = exc.filename or self.root
            LOG.warning("cannot store runs in %s (%s: %s); the study goes on without storing them",
                        self.root, where, exc.strerror or exc)
            return None

    def _write(self, key, description, row, fields) -> Path:
        self.root.mkdir(parents=True, exist_ok=True)
        new = self.root / f".{key}.{os.getpid()}.tmp"
        _remove(new)  # left by a process of the same id that was killed while saving
        new.mkdir()
        try:
            sums = {"config.json": _write_file(new / "config.json", _json_bytes(description, sort_keys=True))}
            if fields is not None:
                sums["fields.npz"] = _write_file(new / "fields.npz", _npz_bytes(fields))
                for name, data in field_files(fields, _file_attributes(row, key)).items():
                    sums[name] = _write_file(new / name, data)
            sums["result.json"] = _write_file(new / "result.json", _json_bytes(row))
            _write_file(new / MANIFEST, _json_bytes({"schema": SCHEMA, "sha256": sums}, sort_keys=True))
            _put_in_place(new, self.folder(key))
        except BaseException:
            _remove(new)
            raise
        return self.folder(key)

    def _verified(self, key: str) -> tuple[dict, dict]:
        """The files listed by the manifest of run ``key`` and its row, once all are checked."""
        folder = self.folder(key)
        if not folder.is_dir():
            raise _Untrusted("it is not a folder")
        manifest = _read_json(folder / MANIFEST)
        schema = manifest.get("schema") if isinstance(manifest, dict) else None
        if schema != SCHEMA:
            raise _Untrusted(f"it was written by store schema {schema!r}, this is schema {SCHEMA}")
        listed = manifest.get("sha256")
        if (not isinstance(listed, dict) or not {"config.json", "result.json"} <= set(listed)
                or not set(listed) <= set(FILES)):
            raise _Untrusted(f"{MANIFEST} does not list config.json and result.json (and only {', '.join(FILES)})")
        if "fields.npz" in listed and len({NETCDF, VTU} & set(listed)) != 1:
            raise _Untrusted(f"fields.npz is stored without exactly one of {NETCDF}, {VTU} beside it")
        for name, digest in listed.items():
            if hashlib.sha256(_read_bytes(folder / name)).hexdigest() != digest:
                raise _Untrusted(f"{name} does not match its checksum (it changed after it was stored)")
        description = _read_json(folder / "config.json")
        try:
            own_key = run_key(description)
        except (TypeError, KeyError, AttributeError):
            own_key = None
        if own_key != key:
            raise _Untrusted("config.json does not describe this run (its hash is not the folder's name)")
        row = _read_json(folder / "result.json")
        if not isinstance(row, dict):
            raise _Untrusted("result.json is not a row")
        missing = [k for k in ROW_KEYS if k not in row]
        if missing:
            raise _Untrusted(f"result.json is not a complete row (no {', '.join(missing)})")
        if row.get("run_key", key) != key:
            raise _Untrusted(f"result.json is the row of run {row['run_key']!r}")
        return listed, row


def run_folder(path: str | Path) -> Path:
    """The run folder named by ``path``: the folder itself or a file in it (its config.json)."""
    path = Path(path)
    return path.parent if path.is_file() else path


def load_description(path: str | Path) -> dict:
    """The saved description of a run (its ``config.json``, or the folder holding it)."""
    path = Path(path)
    if path.is_dir():
        path = path / "config.json"
    if not path.exists():
        raise ConfigError(f"{path}: no such run configuration (give a run folder or its config.json)")
    try:
        description = _read_json(path)
    except _Untrusted as exc:
        raise ConfigError(f"{path}: not a run configuration: {exc}") from None
    config = description.get("config") if isinstance(description, dict) else None
    plugins = description.get("plugins") if isinstance(description, dict) else None
    if not isinstance(config, dict) or not isinstance(plugins, dict):
        raise ConfigError(f"{path}: not a run configuration (a table with 'config' and 'plugins' is expected)")
    return description


def read_row(folder: str | Path) -> dict | None:
    """The row stored in ``folder``'s result.json as it is (unchecked), or None."""
    try:
        row = _read_json(Path(folder) / "result.json")
    except _Untrusted:
        return None
    return row if isinstance(row, dict) else None


# -- files ---------------------------------------------------------------------------------

def _read_bytes(path: Path) -> bytes:
    try:
        return path.read_bytes()
    except FileNotFoundError:
        raise _Untrusted(f"{path.name} is missing") from None
    except IsADirectoryError:
        raise _Untrusted(f"{path.name} is a folder, not a file") from None
    except OSError as exc:
        raise _Untrusted(f"{path.name} cannot be read ({exc.strerror or exc})") from None


def _read_json(path: Path):
    data = _read_bytes(path)
    try:
        return json.loads(data)
    except (ValueError, RecursionError):  # not UTF-8, not JSON, or nested beyond reason
        raise _Untrusted(f"{path.name} is not JSON") from None


def _write_file(path: Path, data: bytes) -> str:
    """Write ``data`` to ``path``; its sha256."""
    with open(path, "wb") as f:
        f.write(data)
    return hashlib.sha256(data).hexdigest()


def _json_bytes(data, sort_keys: bool = False) -> bytes:
    return json.dumps(data, indent=2, sort_keys=sort_keys, default=_jsonable).encode()


def _file_attributes(row: dict, key: str) -> dict:
    """What the netCDF and VTK files say about their run: scene, scheme, time, label, key."""
    return {"scene": row.get("scene"), "scheme": row.get("scheme"), "t": row.get("t_reached"),
            "label": row.get("label"), "run_key": key}


def _npz_bytes(arrays: dict) -> bytes:
    buffer = io.BytesIO()
    np.savez_compressed(buffer, **arrays)
    return buffer.getvalue()


def _put_in_place(new: Path, place: Path) -> None:
    """Rename the folder ``new`` to ``place``, first moving aside what is there (a rename
    cannot replace a folder that has files in it)."""
    old = None
    if os.path.lexists(place):
        old = place.with_name(f".{place.name}.{os.getpid()}.old")
        _remove(old)
        os.rename(place, old)
    try:
        os.rename(new, place)
    except BaseException:
        if old is not None:
            os.rename(old, place)
        raise
    if old is not None:
        _remove(old)


def _remove(path: Path) -> None:
    """Remove a file or folder if it is there, as far as possible (what stays is harmless:
    a dot-name the store never reads, or an entry that then fails to be replaced)."""
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path, ignore_errors=True)
    else:
        try:
            path.unlink(missing_ok=True)
        except OSError:
            pass


def _jsonable(value):
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (np.floating,)):
        return None if math.isnan(value) else float(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return str(value)
