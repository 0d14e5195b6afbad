"""Study files: a named set of runs, written as data (TOML) and expanded into RunConfigs.

A study file looks like::

    name = "paper_table"                  # required; also names the results CSV
    description = "..."                   # optional
    plugins = ["path/to/myflux.py"]       # optional; paths are relative to the study file
    [defaults]                            # optional; RunConfig keys applied to every run
    n = 200
    [[sweep]]                             # one or more; each is a Cartesian product
    scene = ["goutal-tf", "goutal-tfs"]   # a list is a sweep axis
    scheme = "sph-wb"                     # a scalar is broadcast

The runs are the union over the sweeps (first occurrence kept, in file order), each sweep
laid over the defaults. Nothing in the file is evaluated.
"""

from __future__ import annotations

import itertools
import tomllib
import typing
from dataclasses import dataclass, field
from difflib import get_close_matches
from pathlib import Path

from swebench.core.config import RunConfig
from swebench.core.errors import ConfigError

TOP_LEVEL_KEYS = ("name", "description", "plugins", "defaults", "sweep")


@dataclass
class Study:
    name: str
    description: str
    path: Path
    plugins: list[str]
    runs: list[RunConfig]
    # Parallel to ``runs``: which table of the file each run came from, for error messages.
    where: list[str] = field(default_factory=list)


# -- loading -------------------------------------------------------------------------------

def load_study(path: str | Path) -> Study:
    """Read and check a study file; every key and number is checked here, names later."""
    path = Path(path)
    return study_from_dict(_read_toml(path), path)


def study_from_dict(data: dict, path: Path) -> Study:
    """Check the content of a study file (tables as dicts, arrays as lists) and expand it.

    ``path`` names the study in messages and anchors relative plugin paths: the file it was
    read from, or a stand-in such as ``Path("<study dict>")`` (plugins relative to the
    working directory).
    """
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: a study is a table of keys (a dict), got {type(data).__name__}")
    for key in data:
        if key not in TOP_LEVEL_KEYS:
            hint = (" (run keys belong in [defaults] or a [[sweep]])"
                    if key in RunConfig.keys() else _did_you_mean(key, TOP_LEVEL_KEYS))
            raise ConfigError(f"{path} (top level): unknown key {key!r}; allowed top-level keys: "
                              f"{', '.join(TOP_LEVEL_KEYS)}{hint}")

    name = data.get("name")
    if not isinstance(name, str) or not name.strip():
        raise ConfigError(f"{path} (top level): 'name' is required and must be a non-empty string")
    if "/" in name or "\\" in name:
        raise ConfigError(f"{path} (top level): name = {name!r} must not contain a path separator "
                          "(it names the results file)")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise ConfigError(f"{path} (top level): description must be a string")

    defaults = data.get("defaults", {})
    if not isinstance(defaults, dict):
        raise ConfigError(f"{path}: 'defaults' must be a table, written [defaults]")
    _check_table(defaults, f"{path} [defaults]", allow_lists=False)
    # Placeholders for the required keys, so that a bad default is reported against [defaults].
    RunConfig.from_dict({"scene": "-", "scheme": "-", "n": 1, **defaults}, f"{path} [defaults]")

    sweeps = data.get("sweep")
    if sweeps is None:
        raise ConfigError(f"{path}: no runs; add at least one [[sweep]] table")
    if not isinstance(sweeps, list) or not all(isinstance(s, dict) for s in sweeps):
        raise ConfigError(f"{path}: 'sweep' must be an array of tables, written [[sweep]]")

    runs: dict[RunConfig, str] = {}  # an insertion-ordered set: the union of the sweeps
    for number, sweep in enumerate(sweeps, start=1):
        where = f"{path} [[sweep]] #{number}"
        _check_table(sweep, where, allow_lists=True)
        for values in _expand(sweep):
            config = RunConfig.from_dict({**defaults, **values}, where)
            runs.setdefault(config, where)

    return Study(name=name, description=description, path=path,
                 plugins=_plugin_specs(data.get("plugins", []), path),
                 runs=list(runs), where=list(runs.values()))


def config_from_values(values: dict, where: str) -> RunConfig:
    """One run's configuration from single values, checked as a study file's: the key
    names and types, then the numbers."""
    for key, value in values.items():
        if isinstance(value, (list, tuple)):
            raise ConfigError(f"{where}: {key} = {value!r} is a list; one run takes one value per key "
                              "(a list is a sweep axis: run a study for several values)")
    _check_table(values, where, allow_lists=False)
    return RunConfig.from_dict(values, where)


def _read_toml(path: Path) -> dict:
    try:
        with open(path, "rb") as f:
            return tomllib.load(f)
    except FileNotFoundError:
        raise ConfigError(f"study file {str(path)!r} does not exist") from None
    except IsADirectoryError:
        raise ConfigError(f"study file {str(path)!r} is a directory, not a file") from None
    except OSError as exc:
        raise ConfigError(f"cannot read study file {str(path)!r}: {exc.strerror}") from None
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{path}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    except tomllib.TOMLDecodeError as exc:
        # tomllib's message ends with "(at line L, column C)".
        raise ConfigError(f"{path}: invalid TOML: {exc}") from None


def _expand(sweep: dict) -> list[dict]:
    """The Cartesian product of the list-valued keys, scalars broadcast, in key order."""
    keys = list(sweep)
    axes = [v if isinstance(v, list) else [v] for v in sweep.values()]
    return [dict(zip(keys, combo)) for combo in itertools.product(*axes)]


def _plugin_specs(plugins, path: Path) -> list[str]:
    if not isinstance(plugins, list) or not all(isinstance(p, str) for p in plugins):
        raise ConfigError(f"{path} (top level): plugins must be a list of plugin files or module names")
    specs = []
    for spec in plugins:
        if spec.endswith(".py") or "/" in spec or "\\" in spec:
            # Resolved now so that the study runs the same from any working directory.
            file = (path.parent / spec).resolve()
            if not file.is_file():
                raise ConfigError(f"{path} (top level): plugins: file {spec!r} does not exist "
                                  f"(looked for {str(file)!r}; paths are relative to the study file)")
            spec = str(file)
        specs.append(spec)
    return specs


# -- key and type checks -------------------------------------------------------------------

def _field_types() -> dict[str, type]:
    """The value type of every RunConfig key (``float | None`` -> float)."""
    types = {}
    for key, hint in typing.get_type_hints(RunConfig).items():
        args = [a for a in typing.get_args(hint) if a is not type(None)]
        types[key] = args[0] if args else hint
    return types


_TYPE_NAMES = {str: "a string", int: "an integer", float: "a number", bool: "true or false"}


def _type_ok(value, expected: type) -> bool:
    if expected is bool:
        return isinstance(value, bool)
    if isinstance(value, bool):  # TOML true is not the number 1
        return False
    if expected is float:
        return isinstance(value, (int, float))
    return isinstance(value, expected)


def _check_table(table: dict, where: str, allow_lists: bool) -> None:
    types = _field_types()
    for key, value in table.items():
        if key not in types:
            raise ConfigError(f"{where}: unknown key {key!r}; allowed keys: {', '.join(RunConfig.keys())}"
                              f"{_did_you_mean(key, types)}")
        if isinstance(value, list):
            if not allow_lists:
                raise ConfigError(f"{where}: {key} = {value!r} is a list; lists (sweep axes) belong "
                                  "in a [[sweep]], [defaults] holds single values")
            if not value:
                raise ConfigError(f"{where}: {key} = [] is empty; give at least one value")
            values = value
        else:
            values = [value]
        for v in values:
            if not _type_ok(v, types[key]):
                raise ConfigError(f"{where}: {key} = {v!r} has the wrong type "
                                  f"({type(v).__name__}); {key} must be {_TYPE_NAMES[types[key]]}")


def _did_you_mean(key: str, allowed) -> str:
    close = get_close_matches(key, list(allowed), n=1)
    return f". Did you mean {close[0]!r}?" if close else ""
