"""The command line behaves: --version, help, suggestions, common options, output that
fits a terminal, progress and status lines that say what they are about."""

from __future__ import annotations

import logging
import textwrap

import pytest

from swebench.cli.main import COMMANDS, build_parser, main
from swebench.core.config import RunConfig
from swebench.core.registry import load_registry
from swebench.core.version import __version__

STUDY_COMMANDS = ("run", "table", "speed", "converge", "stability")


def test_version(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["--version"])
    assert stop.value.code == 0
    assert capsys.readouterr().out.startswith(f"swebench {__version__} (shallowbench; Python ")


def test_bare_swebench_prints_the_commands_and_exits_0(capsys):
    assert main([]) == 0
    out = capsys.readouterr().out
    assert out.startswith("usage: swebench")
    assert all(name in out for name, *_ in COMMANDS)


@pytest.mark.parametrize("argv, usage, suggestion", [
    (["run", "s.toml", "--resluts", "r"], "usage: swebench run", "did you mean --results?"),
    (["converge", "s.toml", "--frmat", "csv"], "usage: swebench converge", "did you mean --format?"),
    (["plugins", "--knd", "flux"], "usage: swebench plugins", "did you mean --kind?"),
    (["plugns"], "usage: swebench ", "did you mean plugins?"),
])
def test_an_unknown_option_or_command_suggests_the_close_one(capsys, argv, usage, suggestion):
    with pytest.raises(SystemExit) as stop:
        main(argv)
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith(usage) and suggestion in err.splitlines()[-1]


def test_no_suggestion_for_an_option_like_nothing_known(capsys):
    with pytest.raises(SystemExit):
        main(["run", "s.toml", "--zzzzzzzz"])
    assert "did you mean" not in capsys.readouterr().err


@pytest.mark.parametrize("command", STUDY_COMMANDS)
def test_every_study_command_takes_the_common_options(command):
    args = build_parser().parse_args([command, "s.toml", "-q", "-j", "1", "--results", "r", "--force",
                                      "--no-store"])
    assert args.quiet and args.jobs == 1 and args.results == "r" and args.force and args.no_store


@pytest.mark.parametrize("command", [name for name, *_ in COMMANDS])
def test_every_command_takes_q(command):
    positional = {"show": ["flux", "hll"], "check": ["flux", "hll"], "rerun": ["results/x/runs/k"]}
    argv = [command, *positional.get(command, ["s.toml"] if command in STUDY_COMMANDS else []), "-q"]
    assert build_parser().parse_args(argv).quiet


def test_plugins_fit_a_100_column_terminal_with_names_and_kinds_whole(monkeypatch, capsys):
    monkeypatch.setenv("COLUMNS", "100")
    assert main(["plugins"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert max(len(line) for line in lines) <= 100
    registry = load_registry()
    listed = {tuple(line.split()[:2]) for line in lines[1:] if line.strip()}
    assert {(e.kind, e.name) for e in registry.entries()} <= listed
    assert not any("entry point" in line for line in lines)  # origins only with --long

    assert main(["plugins", "--long"]) == 0
    assert "entry point" in capsys.readouterr().out


# -- status lines and progress ---------------------------------------------------------------

def _log_a_status_line(config, registry):
    logging.getLogger("swebench.run").info("t = %.6g (%s)", 45.3, "7.6 %")
    raise RuntimeError("stop here")  # an error row: the run itself does not matter


def test_status_lines_of_a_study_run_name_the_run(caplog):
    from swebench.runner.worker import run_one

    config = RunConfig(scene="goutal-tf", scheme="sph-wb", n=200, flux="hll", kernel="cubic-spline", h_ratio=1.0)
    with caplog.at_level(logging.INFO, logger="swebench.run"):
        row = run_one(_log_a_status_line, config, config, "test", None)
    assert row["status"] == "error"
    assert caplog.records[-1].getMessage() == "[sph-wb hll cubic-spline h/dx=1 goutal-tf n=200] t = 45.3 (7.6 %)"
    labelled = RunConfig(scene="goutal-sf", scheme="sph-wb", n=50, label="mine")
    with caplog.at_level(logging.INFO, logger="swebench.run"):
        run_one(_log_a_status_line, labelled, labelled, "test", None)
    assert caplog.records[-1].getMessage().startswith("[mine goutal-sf n=50] t = 45.3")


def test_stability_shows_progress_over_combinations_and_q_silences_it(tmp_path, capsys):
    study = tmp_path / "st.toml"
    study.write_text(textwrap.dedent("""
        name = "st"
        [defaults]
        n = 50
        [[sweep]]
        scheme = "hydrostatic-upwind"
        flux = "hll"
        scene = "dam-break"
    """))
    assert main(["stability", str(study), "-j", "1", "--results", str(tmp_path / "results")]) == 0
    err = capsys.readouterr().err
    assert "stability" in err and "1/1" in err
    assert main(["stability", str(study), "-j", "1", "-q", "--results", str(tmp_path / "results")]) == 0
    assert capsys.readouterr().err == ""


# -- tests write only to temporary folders -------------------------------------------------

def test_the_tree_check_sees_a_file_written_into_the_repository():
    from conftest import ROOT, tree_snapshot, tree_writes

    before = tree_snapshot()
    probe = ROOT / "tree-check-probe.json"
    try:
        probe.write_text("{}")
        assert tree_writes(before, tree_snapshot()) == ["tree-check-probe.json"]
    finally:
        probe.unlink()
    assert tree_writes(before, tree_snapshot()) == []


def test_a_mistyped_option_is_named_even_when_another_error_comes_first(capsys):
    with pytest.raises(SystemExit):
        main(["run", "--resluts"])  # the study is missing too
    err = capsys.readouterr().err.splitlines()[-1]
    assert "required: STUDY.toml" in err and "did you mean --results?" in err
    with pytest.raises(SystemExit):
        main(["run", "--res", "r"])  # an accepted abbreviation is no typo
    assert "did you mean" not in capsys.readouterr().err


def test_status_lines_are_written_around_the_progress_bar(monkeypatch):
    import tqdm

    from swebench.cli.main import StatusHandler

    written = []
    monkeypatch.setattr(tqdm.tqdm, "write", classmethod(lambda cls, text, file=None, **kw: written.append(text)))
    handler = StatusHandler()
    handler.setFormatter(logging.Formatter("swebench: %(message)s"))
    handler.handle(logging.LogRecord("swebench.run", logging.INFO, __file__, 1, "t = %.6g", (45.3,), None))
    assert written == ["swebench: t = 45.3"]


def test_a_worker_process_writes_status_lines_plainly(monkeypatch, capsys):
    import tqdm

    from swebench.cli.main import StatusHandler

    monkeypatch.setattr(tqdm.tqdm, "write", classmethod(lambda cls, *a, **kw: pytest.fail("redrew a stale bar")))
    handler = StatusHandler()
    handler.pid = -1  # as in a process forked after the handler was made
    handler.handle(logging.LogRecord("swebench.run", logging.INFO, __file__, 1, "t = 1", (), None))
    assert capsys.readouterr().err == "t = 1\n"
