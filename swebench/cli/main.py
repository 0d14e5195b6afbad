"""The ``swebench`` command: list and document plugins, run studies, print the talk's table.

Each subcommand is defined where its work is done (a module with ``configure_parser`` and
``cmd_*``); this module only assembles them and turns a user's error into one line and
exit code 2.
"""

from __future__ import annotations

import argparse
import logging
import sys

from swebench.core.errors import PluginError, SwebenchError
from swebench.core.registry import KINDS
from swebench.runner import options
from swebench.runner.formats import columns


def cmd_plugins(args) -> int:
    registry, _ = options.registry_for(args)
    rows = [(e.kind, e.name, e.summary, e.origin) for e in registry.entries(args.kind)]
    print(columns(("kind", "name", "summary", "origin"), rows) if rows else "no plugins registered")
    if registry.broken:
        print(f"\nbroken plugins ({len(registry.broken)}):")
        print(columns(("name", "origin", "error"), registry.broken))
    return 0


def cmd_show(args) -> int:
    registry, _ = options.registry_for(args)
    print(registry.get(args.kind, args.name).describe())
    return 0


def _configure_plugins(p) -> None:
    p.add_argument("--kind", choices=KINDS)


def _configure_show(p) -> None:
    p.add_argument("kind", choices=KINDS, metavar="KIND", help=f"one of {', '.join(KINDS)}")
    p.add_argument("name", metavar="NAME")


def _commands():
    """(name, help, configure_parser, command) of every subcommand, in the order of --help."""
    from swebench.analysis import bench, convergence, speed, stability, tables, talk_figures
    from swebench.kit import checks
    from swebench.runner import commands

    return (
        ("plugins", "list the registered plugins and the broken ones", _configure_plugins, cmd_plugins),
        ("show", "print the documentation of one plugin", _configure_show, cmd_show),
        ("run", "run a study and write its results CSV", commands.configure_run, commands.cmd_run),
        ("table", "run a study and print the talk's table", tables.configure_parser, tables.cmd_table),
        ("stability", "bisect the largest stable CFL of every combination of a study and print the map",
         stability.configure_parser, stability.cmd_stability),
        ("figures", "draw the talk's figures (PNG and PDF)", talk_figures.configure_parser, talk_figures.cmd_figures),
        ("check", "run the conformance battery on one plugin and print its report",
         checks.configure_parser, checks.cmd_check),
        ("converge", "run a convergence study and print its table (error and EOC per norm, a mean row)",
         convergence.configure_parser, convergence.cmd_converge),
        ("rerun", "rerun one stored run from its saved configuration and compare",
         commands.configure_rerun, commands.cmd_rerun),
        ("speed", "run a study and draw its work-precision plot (error against wall time)",
         speed.configure_parser, speed.cmd_speed),
        ("bench", "benchmark the engine: cost per particle-step, scaling, table wall time (CSV)",
         bench.configure_parser, bench.cmd_bench),
    )


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="swebench", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, help, configure, func in _commands():
        p = sub.add_parser(name, help=help, description=help)
        p.add_argument("--plugin", action="append", default=[], metavar="P",
                       help="plugin file (x.py) or module to load; repeatable")
        configure(p)
        p.set_defaults(func=func)
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    # Status lines of long runs (swebench.run) go to stderr unless -q.
    logging.basicConfig(level=logging.WARNING if getattr(args, "quiet", False) else logging.INFO,
                        format="swebench: %(message)s", stream=sys.stderr)
    try:
        return args.func(args)
    except SwebenchError as exc:
        print(f"swebench: error: {_with_broken_note(exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("swebench: interrupted", file=sys.stderr)
        return 130


def _with_broken_note(exc: SwebenchError) -> str:
    message = str(exc)
    registry = options.last_registry
    if isinstance(exc, PluginError) and " unknown " in f" {message}" and registry is not None and registry.broken:
        names = ", ".join(name for name, _, _ in registry.broken)
        message += f" (note: {len(registry.broken)} plugin(s) failed to load: {names}; see `swebench plugins`)"
    return message
