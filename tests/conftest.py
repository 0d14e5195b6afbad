import os
from pathlib import Path

import pytest

from swebench.core.registry import load_registry

PLUGIN_DIR = Path(__file__).parent / "plugins"
ROOT = Path(__file__).resolve().parents[1]
# Not the project's files: the environment, git's own, caches Python writes on import.
NOT_THE_TREE = {".git", ".venv", "__pycache__", ".pytest_cache"}


@pytest.fixture(scope="session")
def registry():
    """The installed plugins plus the test plugins in tests/plugins."""
    return load_registry([str(p) for p in sorted(PLUGIN_DIR.glob("*.py"))])


def tree_snapshot(root: Path = ROOT) -> dict[str, int]:
    """Every file of the repository tree (results/ and figures/ included, ignored or not)
    with its modification time."""
    files = {}
    for folder, dirs, names in os.walk(root):
        dirs[:] = [d for d in dirs if d not in NOT_THE_TREE and not d.endswith(".egg-info")]
        for name in names:
            path = os.path.join(folder, name)
            try:
                files[os.path.relpath(path, root)] = os.stat(path).st_mtime_ns
            except FileNotFoundError:  # removed while we looked
                pass
    return files


def tree_writes(before: dict[str, int], after: dict[str, int]) -> list[str]:
    """The files created or changed between two snapshots."""
    return sorted(path for path, mtime in after.items() if before.get(path) != mtime)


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
