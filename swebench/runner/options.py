"""Command-line argument types and option groups shared by every subcommand.

They live below every command (analyses, the kit and the CLI import them; they import
nothing above the runner), so that each subcommand can register its own arguments.
"""

from __future__ import annotations

import argparse
import os

from swebench.core.registry import load_registry

# The registry of the current command, so that the CLI can mention plugins that failed to
# load when a name is unknown (the usual reason a built-in name is missing).
last_registry = None


def positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text!r}")
    return value


def sizes(text: str) -> tuple[int, ...]:
    try:
        values = tuple(int(part) for part in text.split(","))
    except ValueError:
        values = ()
    if not values or min(values) < 1:
        raise argparse.ArgumentTypeError(f"expected positive integers separated by commas, got {text!r}")
    return values


def default_jobs() -> int:
    return os.cpu_count() or 1


def add_jobs_option(p, default: int | None = None, help: str = "parallel runs (default: the number of cores)") -> None:
    p.add_argument("-j", "--jobs", type=positive_int, default=default or default_jobs(), help=help)


def add_quiet_option(p) -> None:
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar, no status lines")


def add_store_options(p, stored: str = "runs are stored in <results>/<study>/runs/<key>/") -> None:
    """--results, --force and --no-store of a command that stores what it computes."""
    p.add_argument("--results", default="results", help=f"results folder (default results/): {stored}")
    p.add_argument("--force", action="store_true", help="recompute what is already stored")
    p.add_argument("--no-store", action="store_true", help="neither read nor write stored results")


def add_run_options(p, stored: str = "runs are stored in <results>/<study>/runs/<key>/",
                    jobs: int | None = None, jobs_help: str = "parallel runs (default: the number of cores)") -> None:
    """The options of every command that runs a study file through the store."""
    p.add_argument("study", metavar="STUDY.toml")
    add_jobs_option(p, jobs, jobs_help)
    add_store_options(p, stored)
    p.add_argument("--save-fields", action="store_true",
                   help="also store each run's final fields (x, h, q, z, volume) as fields.npz, "
                        "with fields.nc (netCDF: cells, 1D) or fields.vtu (VTK: 2D particles) beside it")
    add_quiet_option(p)
    p.add_argument("--executor", choices=("processes", "serial", "dask"), default="processes",
                   help="where runs go: local processes (default), this process, or a Dask cluster")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="Dask scheduler address, e.g. tcp://host:8786 (only with --executor dask, else an "
                        "error; default: a local cluster of -j workers)")


def registry_for(args, study=None):
    """The registry of a command: the installed plugins, the study's and ``--plugin``'s."""
    global last_registry
    plugins = [*(study.plugins if study else []), *getattr(args, "plugin", [])]
    last_registry = load_registry(plugins=plugins)
    return last_registry, plugins
