"""The registry: built-ins and third-party plugins go through one path; errors are clear."""

import subprocess
import sys
import textwrap

import pytest

from swebench.core.config import RunConfig
from swebench.core.errors import ConfigError, PluginError
from swebench.core.registry import KINDS, load_registry
from swebench.runner.run import run


def test_builtins_register_through_the_entry_point_group():
    # Other installed packages may register plugins too (a user's, or a test's own package
    # installed meanwhile): every built-in, found by its module, comes through the group.
    registry = load_registry()
    assert not registry.broken
    for kind in KINDS:
        builtins = [e for e in registry.entries(kind) if "= swebench.plugins." in e.origin]
        assert builtins, kind
        for entry in builtins:
            assert entry.origin.startswith("shallowbench (entry point")
            assert entry.reference and entry.summary


def test_a_plugin_file_registers_like_a_builtin(registry):
    entry = registry.get("average", "slide-sign")
    assert entry.origin.startswith("file ") and entry.origin.endswith("slide_sign.py")


def test_duplicate_names_are_an_error_naming_both_sources(tmp_path):
    plugin = tmp_path / "dup.py"
    plugin.write_text(textwrap.dedent('''
        import swebench
        def hll(h_l, q_l, h_r, q_r, g):
            """A copy."""
            return q_l, q_r
        @swebench.hookimpl
        def swebench_register(registry):
            registry.add_flux("hll", hll, positive=False, reference="none")
    '''))
    with pytest.raises(PluginError) as info:
        load_registry([str(plugin)])
    message = str(info.value)
    assert "'hll' is registered twice" in message and "shallowbench" in message and "dup.py" in message


def test_unknown_name_lists_the_available_ones_and_a_close_match():
    with pytest.raises(PluginError) as info:
        load_registry().get("flux", "hlll")
    message = str(info.value)
    assert "unknown flux 'hlll'" in message and "rusanov" in message and "Did you mean 'hll'" in message


def test_a_function_with_the_wrong_arity_is_refused(tmp_path):
    plugin = tmp_path / "arity.py"
    plugin.write_text(textwrap.dedent('''
        import swebench
        def flux(h_l, q_l, h_r, q_r):
            """Forgot g."""
            return 0.0, 0.0
        @swebench.hookimpl
        def swebench_register(registry):
            registry.add_flux("no-g", flux, positive=True, reference="none")
    '''))
    with pytest.raises(PluginError, match="takes 4 arguments; a flux function takes 5"):
        load_registry([str(plugin)])


def test_a_plugin_file_that_fails_to_import_is_named(tmp_path):
    plugin = tmp_path / "broken.py"
    plugin.write_text("import not_a_module_anywhere\n")
    with pytest.raises(PluginError, match="broken.py.*failed to import.*ModuleNotFoundError"):
        load_registry([str(plugin)])


def test_importing_the_plugins_folder_as_a_top_level_package_is_refused(tmp_path):
    root = __import__("pathlib").Path(__file__).parents[1]
    out = subprocess.run([sys.executable, "-c", "import plugins"], cwd=root, capture_output=True, text=True)
    assert out.returncode != 0 and "import them as 'swebench.plugins'" in out.stderr


def test_negative_initial_depth_is_refused_before_the_run(registry):
    with pytest.raises(ConfigError, match="initial depth is negative"):
        run(RunConfig(scene="test-negative-depth", scheme="hydrostatic-upwind", n=10), registry)


def test_dry_areas_over_zero_topography_are_refused_for_HX_schemes(registry):
    with pytest.raises(ConfigError, match="Z > 0 wherever h can vanish"):
        run(RunConfig(scene="test-dry-flat", scheme="sph-wb", n=10), registry)


def test_a_kernel_for_the_cell_scheme_is_an_impossible_combination(registry):
    with pytest.raises(ConfigError, match="works on cells"):
        run(RunConfig(scene="goutal-tf", scheme="hydrostatic-upwind", n=10, kernel="gaussian"), registry)


def test_a_cell_source_on_particles_is_an_impossible_combination(registry):
    with pytest.raises(ConfigError, match="written for cells"):
        run(RunConfig(scene="goutal-tf", scheme="sph-wb", n=10, source="berthon-foucher"), registry)


def test_a_broken_installed_plugin_is_reported_and_the_builtins_still_load(monkeypatch):
    import importlib.metadata as md

    real = md.entry_points

    def with_a_broken_one(**kwargs):
        eps = list(real(**kwargs))
        if kwargs.get("group") == "swebench.plugins":
            eps.append(md.EntryPoint(name="broken", value="swebench_no_such_module_xyz", group="swebench.plugins"))
        return eps

    monkeypatch.setattr(md, "entry_points", with_a_broken_one)
    registry = load_registry()
    assert [(name, error.split(":")[0]) for name, _, error in registry.broken] == [("broken", "ModuleNotFoundError")]
    assert "entry point broken = swebench_no_such_module_xyz" in registry.broken[0][1]
    assert "hll" in registry.names("flux") and "goutal-tf" in registry.names("scene")


def test_the_cli_lists_broken_plugins_with_their_origin(monkeypatch, capsys):
    import importlib.metadata as md

    from swebench.cli.main import main

    real = md.entry_points
    monkeypatch.setattr(md, "entry_points", lambda **kw: list(real(**kw)) + (
        [md.EntryPoint(name="broken", value="swebench_no_such_module_xyz", group="swebench.plugins")]
        if kw.get("group") == "swebench.plugins" else []))
    assert main(["plugins", "--kind", "flux"]) == 0
    out = capsys.readouterr().out
    assert "broken plugins (1)" in out and "swebench_no_such_module_xyz" in out and "hll" in out


@pytest.mark.parametrize("scene, message", [("test-negative-depth", "initial depth is negative"),
                                            ("test-dry-flat", "Z > 0 wherever h can vanish")])
def test_bad_scenes_in_a_study_give_one_clear_message(tmp_path, scene, message):
    plugin = __import__("pathlib").Path(__file__).parent / "plugins" / "bad_scenes.py"
    study = tmp_path / "bad.toml"
    study.write_text(f'name = "bad"\nplugins = ["{plugin}"]\n[[sweep]]\nscene = "{scene}"\n'
                     'scheme = "sph-wb"\nn = 10\n')
    out = subprocess.run([sys.executable, "-m", "swebench", "run", str(study), "-q"], capture_output=True,
                         text=True, cwd=tmp_path)
    assert out.returncode == 2 and "Traceback" not in out.stderr
    assert str(study) in out.stderr and "[[sweep]] #1" in out.stderr and message in out.stderr


# -- an installed plugin that fails while registering is isolated -----------------------------------

HALF_BROKEN = '''
import swebench
from swebench.plugins.fluxes import flux_hll


def no_g(h_l, q_l, h_r, q_r):
    """Forgot g."""
    return 0.0, 0.0


@swebench.hookimpl
def swebench_register(registry):
    registry.add_flux("half-good", flux_hll, positive=True, reference="a test fixture")
    {failure}
'''

FAILURES = {
    "wrong-signature": ('registry.add_flux("no-g", no_g, positive=True, reference="a test fixture")',
                        "takes 4 arguments; a flux function takes 5"),
    "raises": ('raise RuntimeError("the data file is missing")', "RuntimeError: the data file is missing"),
}


@pytest.fixture(params=sorted(FAILURES))
def half_broken(request, tmp_path, monkeypatch):
    """An installed plugin (entry point ``halfbroken``) that registers a flux, then fails."""
    import importlib.metadata as md

    code, error = FAILURES[request.param]
    module = f"swebench_test_half_broken_{request.param.replace('-', '_')}"
    (tmp_path / f"{module}.py").write_text(HALF_BROKEN.format(failure=code))
    monkeypatch.syspath_prepend(str(tmp_path))
    real = md.entry_points
    monkeypatch.setattr(md, "entry_points", lambda **kw: list(real(**kw)) + (
        [md.EntryPoint(name="halfbroken", value=module, group="swebench.plugins")]
        if kw.get("group") == "swebench.plugins" else []))
    return module, error


def test_a_plugin_failing_in_its_register_hook_is_isolated_and_rolled_back(half_broken):
    module, error = half_broken
    registry = load_registry()
    assert [(b.name, b.origin.endswith(f"(entry point halfbroken = {module})")) for b in registry.broken] == [
        ("halfbroken", True)]
    assert error in registry.broken[0].error
    assert "half-good" not in registry.names("flux") and "no-g" not in registry.names("flux")
    assert "hll" in registry.names("flux") and "sph-wb" in registry.names("scheme")
    with pytest.raises(PluginError, match=r"flux 'half-good' is unavailable: the plugin 'halfbroken'.*failed to load"):
        registry.get("flux", "half-good")


def test_only_a_study_that_uses_a_broken_plugin_fails(half_broken, tmp_path, capsys):
    from swebench.cli.main import main

    module, error = half_broken
    assert main(["plugins", "--kind", "flux"]) == 0
    out = capsys.readouterr().out
    assert "broken plugins (1)" in out and f"halfbroken = {module}" in out and error in out
    assert main(["show", "flux", "hll"]) == 0
    study = tmp_path / "uses_it.toml"
    study.write_text('name = "uses_it"\n[[sweep]]\nscene = "dam-break"\nscheme = "sph-wb"\nflux = "half-good"\nn = 10\n')
    assert main(["run", str(study), "-q", "--no-store", "-o", str(tmp_path / "out.csv")]) == 2
    message = capsys.readouterr().err
    assert "flux 'half-good' is unavailable" in message and "'halfbroken'" in message and error in message
    assert message.count("\n") == 1 and "Traceback" not in message
