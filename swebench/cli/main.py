"""The ``swebench`` command: list and document plugins, run studies, print the talk's table.

Each subcommand is defined where its work is done (a module with ``configure_parser`` and
``cmd_*``); this module only assembles them and sets the exit code: a user's error is one
line and 2; runs that raised errors (or, with --strict, failed numerically) give 1 after the
output; Ctrl-C 130, SIGTERM 143.
"""

from __future__ import annotations

import argparse
import difflib
import logging
import os
import re
import shutil
import signal
import sys
import threading

from swebench.core.errors import PluginError, SwebenchError
from swebench.core.registry import KINDS
from swebench.runner import options
from swebench.runner.formats import columns


def cmd_plugins(args) -> int:
    registry, _ = options.registry_for(args)
    entries = registry.entries(args.kind)
    if args.long:
        rows = [(e.kind, e.name, e.summary, e.origin) for e in entries]
        print(columns(("kind", "name", "summary", "origin"), rows) if rows else "no plugins registered")
    else:
        rows = [(e.kind, e.name, e.summary) for e in entries]
        print(_fitted(("kind", "name", "summary"), rows) if rows else "no plugins registered")
    if registry.broken:
        print(f"\nbroken plugins ({len(registry.broken)}):")
        if args.long:
            print(columns(("name", "origin", "error"), registry.broken))
        else:  # the error and the origin (package, entry point) say what to fix: whole, on their own lines
            for name, origin, error in registry.broken:
                print(f"{name}\n    error: {error}\n    from {origin}")
    return 0


def _fitted(header, rows) -> str:
    """Columns that fit the terminal (100 columns when it is not one): every column whole
    but the last, which is cut with "..." where it would overflow."""
    width = shutil.get_terminal_size((100, 24)).columns
    rows = [tuple(str(c) for c in row) for row in rows]
    lead = sum(max(len(h), *(len(r[i]) for r in rows)) + 2 for i, h in enumerate(header[:-1]))
    room = max(width - lead, 20)
    return columns(header, [(*r[:-1], _cut(r[-1], room)) for r in rows])


def _cut(text: str, width: int) -> str:
    text = " ".join(text.split())
    return text if len(text) <= width else text[:width - 3].rstrip() + "..."


def cmd_show(args) -> int:
    registry, _ = options.registry_for(args)
    print(registry.get(args.kind, args.name).describe())
    return 0


def _configure_plugins(p) -> None:
    p.add_argument("--kind", choices=KINDS)
    p.add_argument("--long", action="store_true", help="whole summaries and each plugin's origin")


def _configure_show(p) -> None:
    p.add_argument("kind", choices=KINDS, metavar="KIND", help=f"one of {', '.join(KINDS)}")
    p.add_argument("name", metavar="NAME")


# (name, help, module) of every subcommand, in the order of --help. The module defines
# configure_parser(parser) and the command function; it is imported only when its command is
# the one run (or for the whole --help), so that a command does not pay for the others'
# imports (matplotlib, scipy, numba).
COMMANDS = (
    ("plugins", "list the registered plugins and the broken ones", None),
    ("show", "print the documentation of one plugin", None),
    ("run", "run a study and write its results CSV", "swebench.runner.commands:run"),
    ("table", "run a study and print the talk's table", "swebench.analysis.tables"),
    ("stability", "bisect the largest stable CFL of every combination of a study and print the map",
     "swebench.analysis.stability"),
    ("figures", "draw the talk's figures (PNG and PDF)", "swebench.analysis.talk_figures"),
    ("plot", "draw a 2D run (stored, or run now): free surface, speed, a 1D cut against the exact solution",
     "swebench.analysis.fields2d"),
    ("check", "run the conformance battery on one plugin and print its report", "swebench.kit.checks"),
    ("converge", "run a convergence study and print its table (error and EOC per norm, a mean row)",
     "swebench.analysis.convergence"),
    ("rerun", "rerun one stored run from its saved configuration and compare", "swebench.runner.commands:rerun"),
    ("speed", "time a study's runs one at a time and draw its work-precision plot (error against CPU time)",
     "swebench.analysis.speed"),
    ("bench", "benchmark the engine: cost per particle-step, scaling, table wall time (CSV)",
     "swebench.analysis.bench"),
)


def _command(name: str, module: str | None):
    """(configure_parser, command function) of a subcommand: ``cmd_<name>`` of its module."""
    if module is None:
        return {"plugins": (_configure_plugins, cmd_plugins), "show": (_configure_show, cmd_show)}[name]
    import importlib

    path, _, suffix = module.partition(":")
    mod = importlib.import_module(path)
    if suffix:  # one module with several commands: configure_<x>, cmd_<x>
        return getattr(mod, f"configure_{suffix}"), getattr(mod, f"cmd_{suffix}")
    return mod.configure_parser, getattr(mod, f"cmd_{name}")


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors suggest the close option or command (argparse does
    not before Python 3.14) and come with the subcommand's usage."""

    def parse_known_args(self, args=None, namespace=None):
        self._argv = list(sys.argv[1:] if args is None else args)
        return super().parse_known_args(args, namespace)

    def error(self, message):
        commands = self._subcommands()
        unknown = re.match(r"unrecognized arguments: (.*)", message)
        if unknown and commands:
            # The top parser reports the subcommand's unknown options: say it in its name.
            command = next((a for a in getattr(self, "_argv", []) if a in commands), None)
            if command is not None:
                commands[command].error(message)
        super().error(message + self._suggestion(message, commands))

    def _suggestion(self, message: str, commands) -> str:
        choice = re.search(r"invalid choice: '([^']*)'", message)
        if choice and commands:
            known, words = list(commands), [choice.group(1)]
        else:
            # Any error (a missing argument, say) may come with a mistyped option: name it.
            known = [s for action in self._actions for s in action.option_strings]
            words = [w.split("=")[0] for w in getattr(self, "_argv", []) if re.match(r"-[^\d.]", w)]
            words = [w for w in words if not any(k.startswith(w) for k in known)]  # abbreviations are fine
        for word in words:
            close = difflib.get_close_matches(word, known, n=1, cutoff=0.6)
            if close:
                return f" (did you mean {close[0]}?)"
        return ""

    def _subcommands(self) -> dict:
        for action in self._actions:
            if isinstance(action, argparse._SubParsersAction):
                return dict(action.choices)
        return {}


class StatusHandler(logging.Handler):
    """Log lines on stderr through tqdm, which lifts the command's progress bar above them
    instead of breaking it in two. A forked worker process writes them plainly: its copy of
    the bar is stale and must not be redrawn."""

    def __init__(self):
        super().__init__()
        self.pid = os.getpid()

    def emit(self, record: logging.LogRecord) -> None:
        from tqdm import tqdm

        try:
            if os.getpid() == self.pid:
                tqdm.write(self.format(record), file=sys.stderr)
            else:
                print(self.format(record), file=sys.stderr, flush=True)
        except Exception:
            self.handleError(record)


def _version() -> str:
    from importlib import metadata

    from swebench.core.version import __version__

    def version_of(name):
        try:
            return metadata.version(name)
        except metadata.PackageNotFoundError:
            return "not installed"

    # Short enough for argparse not to wrap it.
    return (f"swebench {__version__} (shallowbench; Python {sys.version.split()[0]}, "
            f"NumPy {version_of('numpy')}, Numba {version_of('numba')})")


# Commands that run studies: a run that raised an error makes them exit 1 (after writing
# what they have), and --strict does the same for numerical failures.
STUDY_COMMANDS = ("run", "table", "speed", "converge", "stability")


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The parser of every command, or with ``only`` of that command alone (the others are
    listed, unconfigured: enough for the help's list and for suggestions)."""
    parser = Parser(prog="swebench", description="Compare numerical schemes for the 1D shallow-water equations: "
                                                 "list and document plugins, run studies, print the talk's table.",
                    epilog="`swebench` alone prints this help (exit 0); `swebench COMMAND -h` a command's.")
    parser.add_argument("--version", action="version", version=_version())
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, help, module in COMMANDS:
        p = sub.add_parser(name, help=help, description=help)
        if only is not None and name != only:
            continue
        configure, func = _command(name, module)
        p.add_argument("--plugin", action="append", default=[], metavar="P",
                       help="plugin file (x.py) or module to load; repeatable")
        configure(p)
        if "-q" not in p._option_string_actions:
            options.add_quiet_option(p)  # -q is common to every command: no status lines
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
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(only=_command_named(argv))
    args = parser.parse_args(argv)
    if args.command is None:  # bare `swebench`: what it can do
        parser.print_help()
        return 0
    # Status lines of long runs (swebench.run) go to stderr unless -q.
    logging.basicConfig(level=logging.WARNING if getattr(args, "quiet", False) else logging.INFO,
                        format="swebench: %(message)s", handlers=[StatusHandler()])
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
    except BrokenPipeError:  # output piped into `head`: the reader has all it wants
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # no error at exit's flush
        return 0
    except Terminated:
        print("swebench: terminated", file=sys.stderr)
        return 128 + signal.SIGTERM
    finally:
        _handle_sigterm(previous)
    return _exit_code(code, OUTCOME, getattr(args, "strict", False))


def _command_named(argv) -> str | None:
    """The subcommand of ``argv`` when it is the first word and a known one; None otherwise
    (no command, --help, --version, a typo: then every command is configured)."""
    first = argv[0] if argv else None
    return first if first in {name for name, _, _ in COMMANDS} else None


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
