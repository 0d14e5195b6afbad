"""Study files: a named set of runs, written as data (TOML) and expanded into RunConfigs.

A study file looks like::

    name = "paper_table"                  # required; names the results folder and CSV
    description = "..."                   # optional
    plugins = ["path/to/myflux.py"]       # optional; paths are relative to the study file
    [defaults]                            # optional; RunConfig keys applied to every run
    n = 200
    [[sweep]]                             # one or more; each is a Cartesian product
    scene = ["goutal-tf", "goutal-tfs"]   # a list is a sweep axis
    scheme = "sph-wb"                     # a scalar is broadcast

The runs are the union over the sweeps (first occurrence kept, in file order), each sweep
laid over the defaults; two runs are the same when they resolve alike (:func:`resolve_runs`,
scheme defaults filled in). Nothing in the file is evaluated. Every problem of a file is
reported at once, one line each.
"""

from __future__ import annotations

import itertools
import tomllib
import typing
import unicodedata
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

# A study's name names its results folder and CSV: a plain file name.
NAME_LIMIT = 100
NAME_RULE = (f"it names the results folder and CSV, so it must be a plain file name: 1 to {NAME_LIMIT} "
             "characters, no path separator (/ or \\), no control character, not '.' or '..'")
# The required keys of a run, with stand-in values so that one value can be checked alone.
PLACEHOLDERS = {"scene": "-", "scheme": "-", "n": 1}


def load_study(path: str | Path) -> Study:
    """Read and check a study file; every key and number is checked here, names later.

    Every problem of the file (each bad key, type or value of each table) is reported in
    one ConfigError, one per line.
    """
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
    top = f"{path} (top level)"
    problems = []
    for key in data:
        if key not in TOP_LEVEL_KEYS:
            hint = (" (run keys belong in [defaults] or a [[sweep]])"
                    if key in RunConfig.keys() else _did_you_mean(key, TOP_LEVEL_KEYS))
            problems.append(f"{top}: unknown key {key!r}; allowed top-level keys: "
                            f"{', '.join(TOP_LEVEL_KEYS)}{hint}")
    name = data.get("name")
    if not isinstance(name, str) or not name.strip():
        problems.append(f"{top}: 'name' is required and must be a non-empty string")
    elif bad_name := _name_problem(name):
        problems.append(f"{top}: name = {_shortened(name)!r} {bad_name}; {NAME_RULE}")
    description = data.get("description", "")
    if not isinstance(description, str):
        problems.append(f"{top}: description must be a string")
    plugins = _plugin_specs(data.get("plugins", []), path, problems)

    defaults = data.get("defaults", {})
    if not isinstance(defaults, dict):
        problems.append(f"{path}: 'defaults' must be a table, written [defaults]")
        defaults = {}
    problems += _table_problems(defaults, f"{path} [defaults]", allow_lists=False)

    sweeps = data.get("sweep")
    if sweeps is None:
        problems.append(f"{path}: no runs; add at least one [[sweep]] table")
    elif not isinstance(sweeps, list) or not all(isinstance(s, dict) for s in sweeps):
        problems.append(f"{path}: 'sweep' must be an array of tables, written [[sweep]]")
    elif not sweeps:
        problems.append(f"{path}: sweep = [] is empty; add at least one [[sweep]] table")
    else:
        for number, sweep in enumerate(sweeps, start=1):
            where = f"{path} [[sweep]] #{number}"
            problems += _table_problems(sweep, where, allow_lists=True)
            problems += [f"{where}: missing key {key!r}" for key in PLACEHOLDERS
                         if key not in sweep and key not in defaults]
    if problems:
        raise ConfigError("\n".join(problems))

    runs: dict[RunConfig, str] = {}  # an insertion-ordered set: the union of the sweeps
    for number, sweep in enumerate(sweeps, start=1):
        where = f"{path} [[sweep]] #{number}"
        for values in _expand(sweep):
            runs.setdefault(RunConfig.from_dict({**defaults, **values}, where), where)
    return Study(name=name, description=description, path=path, plugins=plugins,
                 runs=list(runs), where=list(runs.values()))


def config_from_values(values: dict, where: str) -> RunConfig:
    """One run's configuration from single values, checked as a study file's: the key
    names and types, then the numbers."""
    for key, value in values.items():
        if isinstance(value, (list, tuple)):
            raise ConfigError(f"{where}: {key} = {value!r} is a list; one run takes one value per key "
                              "(a list is a sweep axis: run a study for several values)")
    problems = _table_problems(values, where, allow_lists=False)
    if problems:
        raise ConfigError("\n".join(problems))
    return RunConfig.from_dict(values, where)


def resolve_runs(study: Study, registry, resolve=RunConfig.resolve) -> tuple[list[RunConfig], list[RunConfig], list[str]]:
    """The study's runs, their resolved configurations (defaults filled in, names checked,
    by ``resolve(config, registry, where)``) and where each comes from, parallel lists; a
    run that resolves like an earlier one (``flux = "hll"`` written out beside the scheme's
    default) is the same run: dropped."""
    wheres = study.where or [str(study.path)] * len(study.runs)
    first: dict[RunConfig, tuple[RunConfig, str]] = {}
    for config, where in zip(study.runs, wheres):
        first.setdefault(resolve(config, registry, where), (config, where))
    return [config for config, _ in first.values()], list(first), [where for _, where in first.values()]


def _name_problem(name: str) -> str | None:
    if name in (".", ".."):
        return "names a folder"
    if len(name) > NAME_LIMIT:
        return f"is {len(name)} characters long"
    if "/" in name or "\\" in name:
        return "contains a path separator"
    if any(unicodedata.category(c) in ("Cc", "Zl", "Zp") for c in name):
        return "contains a control character"
    return None


def _shortened(text: str, limit: int = 40) -> str:
    return text if len(text) <= limit else text[:limit] + "..."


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


def _plugin_specs(plugins, path: Path, problems: list[str]) -> list[str]:
    if not isinstance(plugins, list) or not all(isinstance(p, str) for p in plugins):
        problems.append(f"{path} (top level): plugins must be a list of plugin files or module names")
        return []
    specs = []
    for spec in plugins:
        if spec.endswith(".py") or "/" in spec or "\\" in spec:
            # Resolved now so that the study runs the same from any working directory.
            file = (path.parent / spec).resolve()
            if not file.is_file():
                problems.append(f"{path} (top level): plugins: file {spec!r} does not exist "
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


def _table_problems(table: dict, where: str, allow_lists: bool) -> list[str]:
    """Every unknown key, wrong type and out-of-range value of one table, one line each."""
    types = _field_types()
    problems = []
    for key, value in table.items():
        if key not in types:
            problems.append(f"{where}: unknown key {key!r}; allowed keys: {', '.join(RunConfig.keys())}"
                            f"{_did_you_mean(key, types)}")
            continue
        if isinstance(value, list):
            if not allow_lists:
                problems.append(f"{where}: {key} = {value!r} is a list; lists (sweep axes) belong "
                                "in a [[sweep]], [defaults] holds single values")
                continue
            if not value:
                problems.append(f"{where}: {key} = [] is empty; give at least one value")
            values = value
        else:
            values = [value]
        for v in values:
            if not _type_ok(v, types[key]):
                problems.append(f"{where}: {key} = {v!r} has the wrong type "
                                f"({type(v).__name__}); {key} must be {_TYPE_NAMES[types[key]]}")
                continue
            try:  # the value's range, alone: RunConfig checks each key independently
                RunConfig(**{**PLACEHOLDERS, key: v}).check_numbers(where)
            except ConfigError as exc:
                problems.append(str(exc))
    return problems


def _did_you_mean(key: str, allowed) -> str:
    close = get_close_matches(key, list(allowed), n=1)
    return f". Did you mean {close[0]!r}?" if close else ""
