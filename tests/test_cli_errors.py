"""Bad input to the real command line: exit code 2, one clear message, never a traceback."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest

from swebench.core.registry import load_registry

REGISTRY = load_registry()
# Name checks run through every plugin kind, so a built-in still being written (hence
# broken) would hide the error these tests look for.
needs_engine = pytest.mark.skipif(
    "hydrostatic-upwind" not in REGISTRY.names("scheme") or bool(REGISTRY.broken),
    reason="the engine's schemes are not (all) registered yet")

GOOD_SWEEP = """
    [[sweep]]
    scene = "goutal-tf"
    scheme = "sph-wb"
    n = 20
"""


def swebench(*args, cwd):
    return subprocess.run([sys.executable, "-m", "swebench", *args], cwd=cwd,
                          capture_output=True, text=True, timeout=120)


def run_study_text(tmp_path, text, command="run"):
    path = tmp_path / "bad.toml"
    path.write_text(textwrap.dedent(text))
    return swebench(command, "bad.toml", cwd=tmp_path)


def assert_clean_error(proc, *expected):
    """Exit 2, a single 'swebench: error:' line naming everything expected, no traceback."""
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("swebench: error: "), proc.stderr
    for part in expected:
        assert part in lines[0]
    return lines[0]


def test_malformed_toml(tmp_path):
    proc = run_study_text(tmp_path, 'name = "x"\n[[sweep]\nscene = "goutal-tf"\n')
    assert_clean_error(proc, "bad.toml", "invalid TOML", "line 2")


def test_unknown_top_level_key(tmp_path):
    proc = run_study_text(tmp_path, 'name = "x"\nauthor = "me"\n' + GOOD_SWEEP)
    assert_clean_error(proc, "bad.toml (top level)", "'author'", "name, description, plugins, defaults, sweep")


def test_run_key_at_top_level_points_to_the_tables(tmp_path):
    proc = run_study_text(tmp_path, 'name = "x"\nn = 200\n' + GOOD_SWEEP)
    assert_clean_error(proc, "'n'", "belong in [defaults] or a [[sweep]]")


def test_unknown_key_in_a_sweep(tmp_path):
    proc = run_study_text(tmp_path, 'name = "x"\n' + GOOD_SWEEP + GOOD_SWEEP + 'shceme = "sph-wb"\n')
    assert_clean_error(proc, "bad.toml [[sweep]] #2", "'shceme'", "allowed keys: scene, scheme, n",
                       "Did you mean 'scheme'?")


def test_wrong_type_for_n(tmp_path):
    proc = run_study_text(tmp_path, 'name = "x"\n[defaults]\nn = "200"\n' + GOOD_SWEEP.replace("n = 20", ""))
    assert_clean_error(proc, "bad.toml [defaults]", "n = '200'", "must be an integer")


@pytest.mark.parametrize("key, value, allowed", [("n", "0", "positive integer"),
                                                 ("n", "-5", "positive integer"),
                                                 ("cfl", "0.0", "(0, 2]"),
                                                 ("cfl", "-0.5", "(0, 2]"),
                                                 ("max_dt_halvings", "-1", "non-negative integer"),
                                                 ("max_steps", "0", "positive integer")])
def test_numbers_out_of_range(tmp_path, key, value, allowed):
    sweep = GOOD_SWEEP.replace("n = 20", f"{key} = {value}" if key == "n" else f"n = 20\n{key} = {value}")
    proc = run_study_text(tmp_path, 'name = "x"\n' + sweep)
    assert_clean_error(proc, "bad.toml [[sweep]] #1", f"{key} = {value}", allowed)


def test_missing_study_file(tmp_path):
    proc = swebench("run", "nope.toml", cwd=tmp_path)
    assert_clean_error(proc, "nope.toml", "does not exist")


def test_missing_study_file_for_table(tmp_path):
    proc = swebench("table", "nope.toml", cwd=tmp_path)
    assert_clean_error(proc, "nope.toml", "does not exist")


def test_missing_plugin_file(tmp_path):
    proc = swebench("plugins", "--plugin", "nothere.py", cwd=tmp_path)
    assert_clean_error(proc, "nothere.py", "does not exist")


def test_argparse_errors_exit_2(tmp_path):
    proc = swebench("run", cwd=tmp_path)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    proc = swebench("run", "x.toml", "-j", "0", cwd=tmp_path)
    assert proc.returncode == 2 and "positive integer" in proc.stderr


def test_plugins_lists_entries_and_broken_plugins(tmp_path):
    plugin = tmp_path / "broken_on_purpose.py"
    plugin.write_text(textwrap.dedent('''
        import swebench

        def upwind(h_l, q_l, h_r, q_r, g):
            """A test flux."""
            return q_l, q_l

        @swebench.hookimpl
        def swebench_register(registry):
            registry.add_flux("test-upwind", upwind, reference="test", positive=False)
    '''))
    proc = swebench("plugins", "--plugin", str(plugin), cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "test-upwind" in proc.stdout and "A test flux." in proc.stdout
    if REGISTRY.broken:
        assert proc.stdout.index("broken plugins") > proc.stdout.index("test-upwind")
    proc = swebench("show", "flux", "test-upwnd", "--plugin", str(plugin), cwd=tmp_path)
    assert_clean_error(proc, "unknown flux 'test-upwnd'", "Did you mean 'test-upwind'?")


# -- these need the engine's schemes and scenes ---------------------------------------------

@needs_engine
def test_unknown_scheme(tmp_path):
    proc = run_study_text(tmp_path, 'name = "x"\n' + GOOD_SWEEP.replace('"sph-wb"', '"sph-wbb"'))
    message = assert_clean_error(proc, "bad.toml [[sweep]] #1", "unknown scheme 'sph-wbb'",
                                 "Did you mean 'sph-wb'?")
    for name in REGISTRY.names("scheme"):
        assert name in message


@needs_engine
def test_unknown_plugin_name_lists_the_available_ones(tmp_path):
    kernel = REGISTRY.names("kernel")[0]
    proc = run_study_text(tmp_path, 'name = "x"\n' + GOOD_SWEEP + f'kernel = "{kernel[:-1]}"\n')
    message = assert_clean_error(proc, "bad.toml [[sweep]] #1", f"unknown kernel {kernel[:-1]!r}",
                                 f"Did you mean {kernel!r}?")
    for name in REGISTRY.names("kernel"):
        assert name in message


@needs_engine
def test_unknown_plugin_name_without_a_close_match(tmp_path):
    proc = run_study_text(tmp_path, 'name = "x"\n' + GOOD_SWEEP + 'flux = "zzzzzz"\n')
    message = assert_clean_error(proc, "unknown flux 'zzzzzz'", "Available: ")
    assert "Did you mean" not in message


@needs_engine
def test_kernel_given_to_a_cells_scheme(tmp_path):
    kernel = REGISTRY.names("kernel")[0]
    sweep = GOOD_SWEEP.replace('"sph-wb"', '"hydrostatic-upwind"') + f'kernel = "{kernel}"\n'
    proc = run_study_text(tmp_path, 'name = "x"\n' + sweep, command="table")
    assert_clean_error(proc, "bad.toml [[sweep]] #1", "kernel", "'hydrostatic-upwind' works on cells")


@needs_engine
def test_a_good_study_runs_and_writes_its_csv(tmp_path):
    sweep = textwrap.dedent(GOOD_SWEEP).replace("sph-wb", "hydrostatic-upwind")
    (tmp_path / "ok.toml").write_text('name = "tiny"\n' + sweep)
    proc = swebench("run", "ok.toml", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "results" / "tiny.csv").is_file()
    assert "| hydrostatic-upwind | goutal-tf |" in proc.stdout
