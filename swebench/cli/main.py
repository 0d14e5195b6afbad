"""The ``swebench`` command: list and document plugins, run studies, print the talk's table.

Each subcommand is defined where its work is done (a module with ``configure_parser`` and
``cmd_*``); this module only assembles them and sets the exit code: a user's error is one
line and 2; runs that raised errors (or, with --strict, failed numerically) give 1 after the
output; Ctrl-C 130, SIGTERM 143.
"""

from __future__ import annotations

import argparse
import logging
import signal
import sys
import threading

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


# Commands that run studies: a run that raised an error makes them exit 1 (after writing
# what they have), and --strict does the same for numerical failures.
STUDY_COMMANDS = ("run", "table", "speed", "converge", "stability")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="swebench", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, help, configure, func in _commands():
        p = sub.add_parser(name, help=help, description=help)
        p.add_argument("--plugin", action="append", default=[], metavar="P",
                       help="plugin file (x.py) or module to load; repeatable")
        configure(p)
        if name in STUDY_COMMANDS:
            p.add_argument("--strict", action="store_true",
                           help="also exit 1 when a run failed numerically (blow-up, negative depth, step budget); "
                                "runs that raised errors always make the command exit 1")
        p.set_defaults(func=func)
    return parser


class Terminated(BaseException):
    """SIGTERM, raised in the main thread so that the command unwinds like Ctrl-C: worker
    processes are stopped and finished runs are already stored."""


def _on_sigterm(signum, frame):
    raise Terminated()


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    # Status lines of long runs (swebench.run) go to stderr unless -q.
    logging.basicConfig(level=logging.WARNING if getattr(args, "quiet", False) else logging.INFO,
                        format="swebench: %(message)s", stream=sys.stderr)
    from swebench.runner.execute import OUTCOME

    OUTCOME.reset()  # the tally of this command's runs only
    previous = _handle_sigterm(_on_sigterm)
    try:
        code = args.func(args)
    except SwebenchError as exc:
        print(f"swebench: error: {_with_broken_note(exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("swebench: interrupted", file=sys.stderr)
        return 130
    except Terminated:
        print("swebench: terminated", file=sys.stderr)
        return 128 + signal.SIGTERM
    finally:
        _handle_sigterm(previous)
    return _exit_code(code, OUTCOME, getattr(args, "strict", False))


def _handle_sigterm(handler):
    """Install ``handler`` for SIGTERM (only the main thread may); return the previous one."""
    if threading.current_thread() is not threading.main_thread() or handler is None:
        return None
    return signal.signal(signal.SIGTERM, handler)


def _exit_code(code: int, outcome, strict: bool) -> int:
    """1 with a one-line summary on stderr when runs raised errors (or, with --strict,
    failed numerically); otherwise the command's own code."""
    if outcome.errors:
        print(f"swebench: {outcome.errors} of {outcome.runs} runs raised errors (not results, not stored): "
              f"see the `{outcome.column}` column", file=sys.stderr)
    if strict and outcome.failed:
        print(f"swebench: {outcome.failed} of {outcome.runs} runs failed numerically (--strict): "
              f"see the `{outcome.column}` column", file=sys.stderr)
    return 1 if code == 0 and (outcome.errors or (strict and outcome.failed)) else code


def _with_broken_note(exc: SwebenchError) -> str:
    message = str(exc)
    registry = options.last_registry
    if isinstance(exc, PluginError) and " unknown " in f" {message}" and registry is not None and registry.broken:
        names = ", ".join(name for name, _, _ in registry.broken)
        message += f" (note: {len(registry.broken)} plugin(s) failed to load: {names}; see `swebench plugins`)"
    return message
