"""The README's plugin example is a working plugin that passes the conformance battery, its
Python API example runs as printed, and every figure it shows is in the repository and drawn
by docs/make_figures.py."""

import re
from pathlib import Path

from swebench.kit.checks import check
from swebench.core.registry import load_registry

README = Path(__file__).parents[1] / "README.md"


def test_readme_flux_example_passes_the_battery(tmp_path):
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)
    example = next(b for b in blocks if "swebench_register" in b)
    plugin = tmp_path / "myflux.py"
    plugin.write_text(example)
    registry = load_registry([str(plugin)])
    name = re.search(r'add_flux\("([^"]+)"', example).group(1)
    report = check(registry, "flux", name)
    assert report.ok, report.format()


def test_readme_python_api_example_runs_as_printed():
    section = README.read_text().split("\n## Python API\n", 1)[1].split("\n## ", 1)[0]
    example = re.search(r"```python\n(.*?)```", section, flags=re.S).group(1)
    namespace = {}
    exec(compile(example, "README.md, Python API", "exec"), namespace)  # its asserts check the numbers
    result, df = namespace["result"], namespace["df"]
    assert (result.config["scene"], result.config["n"], result.x.shape) == ("goutal-sf", 200, (200,))
    assert list(df["flux"]) == ["hll", "rusanov"] and (df["status"] == "ok").all()


def test_readme_figures_are_committed_and_have_a_maker():
    import importlib.util

    images = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", README.read_text())
    assert len(images) >= 5
    spec = importlib.util.spec_from_file_location("make_figures", README.parent / "docs" / "make_figures.py")
    maker = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(maker)
    drawn = {Path(p).name for _, paths in maker.JOBS.values() for p in paths}
    for image in images:
        path = README.parent / image
        assert path.is_file() and path.stat().st_size < 300_000, image
        assert path.name in drawn, f"{image} is not drawn by docs/make_figures.py"
