"""The Python API: one run, or a whole study, from a script or a notebook.

Both entry points go through the same checks as a study file (key names, types, numbers,
then every plugin name against the registry), so bad input raises the same
:class:`~swebench.core.errors.ConfigError` or :class:`~swebench.core.errors.PluginError`::

    import swebench

    result = swebench.simulate(scene="goutal-sf", scheme="sph-wb", n=200, flux="suliciu")
    result.x, result.h, result.q, result.errors["l2dx_q"], result.cost["steps"]

    df = swebench.run_study("studies/paper_table.toml", jobs=2)

They are lazy attributes of :mod:`swebench`: ``import swebench`` does not load the engine.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

from swebench.core.errors import ConfigError
from swebench.core.registry import Registry, load_registry
from swebench.core.result import RunResult

SIMULATE = "swebench.simulate"
STUDY_DICT = Path("<study dict>")  # names a study given as a dict in messages


def simulate(scene: str, scheme: str, n: int, plugins: Sequence[str] = (), registry: Registry | None = None,
             **choices) -> RunResult:
    """Run one configuration and return its :class:`~swebench.core.result.RunResult`.

    ``choices`` are any other run keys of a study file (flux, kernel, h_ratio, cfl, t_end,
    steps, layout, ...). ``plugins``: plugin files or modules to load besides the installed
    ones; ``registry``: an already loaded registry instead (for many runs). A run that blows
    up returns ``status == "failed"`` with its reason; bad input raises a ConfigError or
    PluginError before anything is computed.
    """
    from swebench.runner.run import run
    from swebench.runner.study import config_from_values

    registry = _registry(plugins, registry)
    values = {"scene": scene, "scheme": scheme, "n": n, **choices}
    config = config_from_values({key: _plain(value) for key, value in values.items()}, SIMULATE)
    return run(config, registry, SIMULATE)


def run_study(study: str | Path | dict, jobs: int = 1, results: str | Path | None = None,
              plugins: Sequence[str] = (), force: bool = False):
    """Run a study and return its tidy table (a pandas DataFrame, one row per run).

    ``study`` is the path of a study file, or a dict of the same structure (``name``,
    ``[defaults]`` as a dict, ``sweep`` as a list of dicts; plugin paths relative to the
    working directory). ``results``: a folder where runs are stored as by ``swebench run
    --results`` (``<results>/<study name>/runs/<key>/``) and stored runs are reused unless
    ``force``; None (the default) stores nothing. ``plugins`` are loaded besides the study's.
    """
    from swebench.runner.execute import run_study as run_runs
    from swebench.runner.store import ResultStore
    from swebench.runner.study import load_study, study_from_dict

    if isinstance(study, dict):
        loaded = study_from_dict(study, STUDY_DICT)
    elif isinstance(study, (str, Path)):
        loaded = load_study(study)
    else:
        raise ConfigError(f"swebench.run_study: study = {study!r} must be the path of a study file "
                          "or a dict of the same structure")
    specs = [*loaded.plugins, *_specs(plugins, "swebench.run_study")]
    registry = load_registry(plugins=specs)
    store = None if results is None else ResultStore(Path(results) / loaded.name / "runs")
    return run_runs(loaded, registry, jobs=jobs, plugins=specs, store=store, force=force)


def _registry(plugins, registry) -> Registry:
    specs = _specs(plugins, SIMULATE)
    if registry is None:
        return load_registry(plugins=specs)
    if specs:
        raise ConfigError(f"{SIMULATE}: give plugins or registry, not both (a registry already holds its plugins)")
    return registry


def _specs(plugins, where: str) -> list[str]:
    if isinstance(plugins, (str, Path)):  # a single file, not a sequence of its characters
        plugins = [plugins]
    if not all(isinstance(p, (str, Path)) for p in plugins):
        raise ConfigError(f"{where}: plugins = {plugins!r} must be a list of plugin files or module names")
    return [str(p) for p in plugins]


def _plain(value):
    """A NumPy scalar (say n from np.arange) as the Python number a study file would hold."""
    return value.item() if hasattr(value, "item") and getattr(value, "shape", None) == () else value
