import pytest

from swebench.core.registry import load_registry

PLUGIN_DIR = __import__("pathlib").Path(__file__).parent / "plugins"


@pytest.fixture(scope="session")
def registry():
    """The installed plugins plus the test plugins in tests/plugins."""
    return load_registry([str(p) for p in sorted(PLUGIN_DIR.glob("*.py"))])
