import os
from pathlib import Path

import pytest

from swebench.core.registry import load_registry

PLUGIN_DIR = Path(__file__).parent / "plugins"
ROOT = Path(__file__).resolve().parents[1]
# Not the project's files: the environment, git's own, caches Python writes on import, and
# the compiled-code cache (CI keeps it in .cache/ inside the checkout: SWEBENCH_CACHE_DIR).
NOT_THE_TREE = {".git", ".venv", "__pycache__", ".pytest_cache", ".cache"}


@pytest.fixture(scope="session")
def registry():
    """The installed plugins plus the test plugins in tests/plugins."""
    return load_registry([str(p) for p in sorted(PLUGIN_DIR.glob("*.py"))])


def tree_snapshot(root: Path = ROOT) -> set[str]:
    """Every file of the repository tree (results/ and figures/ included, ignored or not)."""
    files = set()
    cache = Path(os.environ.get("SWEBENCH_CACHE_DIR", root / ".cache")).resolve()
    for folder, dirs, names in os.walk(root):
        dirs[:] = [d for d in dirs if d not in NOT_THE_TREE and not d.endswith(".egg-info")
                   and Path(folder, d).resolve() != cache]
        for name in names:
            files.add(os.path.relpath(os.path.join(folder, name), root))
    return files


def tree_writes(before: set[str], after: set[str]) -> list[str]:
    """The files created between two snapshots. (Changed files are not compared: someone
    editing the sources while the tests run would fail the test that happens to be running.)"""
    return sorted(after - before)


@pytest.fixture(autouse=True)
def _writes_nothing_into_the_repository(request):
    """Tests write only to temporary folders: fail the test that wrote into the tree."""
    before = tree_snapshot()
    yield
    written = tree_writes(before, tree_snapshot())
    if written:
        shown = ", ".join(written[:5]) + (f" and {len(written) - 5} more" if len(written) > 5 else "")
        pytest.fail(f"{request.node.nodeid} wrote into the repository tree {ROOT}: {shown} "
                    "(write to tmp_path; pass --results/--out/--figures a temporary folder)", pytrace=False)


#: The default suite's longest tests (20-30 s each from an empty cache: whole conformance
#: batteries of a new plugin, the Dask scheduler's processes). pytest-xdist hands tests out in
#: collection order, so one of these collected last would leave the other process idle while
#: it runs: they go first (longest first is the classic rule for balancing two workers).
LONGEST_FIRST = (
    "tests/test_check.py::test_an_installed_package_registers_checks_and_runs",
    "tests/test_readme.py::test_readme_flux_example_passes_the_battery",
    "tests/test_check.py::test_every_builtin_passes_the_battery[scene-lake-island-2d]",
    "tests/test_dask.py::test_a_lost_scheduler_stops_the_study_in_one_line_and_keeps_finished_runs",
    "tests/test_integrators.py::test_an_integrator_plugin_file_is_used_by_the_loops",
)


def pytest_collection_modifyitems(items):
    rank = {nodeid: k for k, nodeid in enumerate(LONGEST_FIRST)}
    items.sort(key=lambda item: rank.get(item.nodeid, len(rank)))  # stable: the rest keep their order
