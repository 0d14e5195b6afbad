"""Results kept per run on disk, keyed by a hash of everything the run depends on.

One folder per run, ``<root>/<key>/``, holding ``config.json`` (the resolved
configuration, the plugins' origins and the versions: enough to rerun it) and
``result.json`` (the study row). A study reruns only the runs whose folder is missing, so
an interrupted study resumes where it stopped; ``force`` redoes them.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import sys
import functools
from functools import lru_cache
from pathlib import Path

import numba
import numpy as np

from swebench.core.version import __version__
from swebench.core.config import PLUGIN_KEYS
from swebench.core.errors import ConfigError

PACKAGE = Path(__file__).parents[1]  # the swebench package: every layer
# Keys that name a run without changing what it computes.
NOT_HASHED = ("label", "save_fields")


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


class ResultStore:
    """Finished runs under ``root``, one folder per run key."""

    def __init__(self, root: str | Path):
        self.root = Path(root)

    def folder(self, key: str) -> Path:
        return self.root / key

    def load(self, key: str) -> dict | None:
        path = self.folder(key) / "result.json"
        if not path.is_file():
            return None
        try:
            return json.loads(path.read_text())
        except (OSError, json.JSONDecodeError):
            return None  # a damaged record is redone, not trusted

    def save(self, key: str, description: dict, row: dict, fields: dict | None = None) -> Path:
        folder = self.folder(key)
        folder.mkdir(parents=True, exist_ok=True)
        _write_json(folder / "config.json", description)
        if fields is not None:
            np.savez_compressed(folder / "fields.npz", **fields)
        _write_json(folder / "result.json", row)  # written last: its presence means done
        return folder


def load_description(path: str | Path) -> dict:
    """The saved description of a run (its ``config.json``, or the folder holding it)."""
    path = Path(path)
    if path.is_dir():
        path = path / "config.json"
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such run configuration (give a run folder or its config.json)") from None
    except json.JSONDecodeError as exc:
        raise ConfigError(f"{path}: not a run configuration: {exc}") from None


def _write_json(path: Path, data) -> None:
    tmp = path.with_suffix(f".{os.getpid()}.tmp")
    tmp.write_text(json.dumps(data, indent=2, sort_keys=True, default=_jsonable))
    os.replace(tmp, path)


def _jsonable(value):
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (np.floating,)):
        return None if math.isnan(value) else float(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return str(value)
