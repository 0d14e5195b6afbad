"""The package's layers: imports run one way, no circles, no private names across layers.

Read statically from the source (every ``import`` and ``from ... import``, including those
inside functions), so the test sees what a reader sees. The layers, bottom to top, are
described in docs/architecture.md.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "swebench"
PLUGINS = ROOT / "plugins"

# Layer rank; a module may import its own layer and the ones below. analysis and kit stand
# side by side and do not import each other.
LAYERS = {"core": 0, "engine": 1, "runner": 2, "analysis": 3, "kit": 3, "api": 4, "cli": 5}
# What the built-in plugins may import: the package's face and the core's data types, and
# (for scheme plugins, whose job is to name a simulator) the engine's entry points.
PLUGIN_MAY_IMPORT = ("swebench", "swebench.core", "swebench.engine", "swebench.plugins")


def _modules() -> dict[str, Path]:
    mods = {}
    for path in PACKAGE.rglob("*.py"):
        parts = path.relative_to(ROOT).with_suffix("").parts
        name = ".".join(parts).removesuffix(".__init__")
        mods[name] = path
    for path in PLUGINS.glob("*.py"):
        name = "swebench.plugins" + ("" if path.stem == "__init__" else f".{path.stem}")
        mods[name] = path
    return mods


MODULES = _modules()


def _imports(name: str, path: Path):
    """(imported module, imported names, line, at module level) for every swebench import."""
    tree = ast.parse(path.read_text())
    is_pkg = path.name == "__init__.py"
    top_level = set(map(id, tree.body))
    out = []
    for node in ast.walk(tree):
        level = id(node) in top_level
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] == "swebench":
                    out.append((alias.name, (), node.lineno, level))
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = name.split(".") if is_pkg else name.split(".")[:-1]
                base = base[: len(base) - (node.level - 1)]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            if module.split(".")[0] != "swebench":
                continue
            names = tuple(a.name for a in node.names)
            # "from swebench.analysis import tables" imports the module swebench.analysis.tables
            submodules = [f"{module}.{n}" for n in names if f"{module}.{n}" in MODULES]
            if submodules and len(submodules) == len(names):
                out += [(m, (), node.lineno, level) for m in submodules]
            else:
                out.append((module, names, node.lineno, level))
    return out


def _layer(module: str) -> str | None:
    parts = module.split(".")
    if module == "swebench":
        return "face"
    if parts[1] in ("plugins",):
        return "plugins"
    if parts[1] in ("__main__",):
        return "cli"
    return parts[1] if parts[1] in LAYERS else None


EDGES = {name: _imports(name, path) for name, path in MODULES.items()}


def test_every_module_is_in_a_layer():
    loose = sorted(m for m in MODULES if _layer(m) is None)
    assert not loose, f"modules outside every layer: {loose} (layers: {sorted(LAYERS)})"


def layer_violations(edges) -> list[str]:
    wrong = []
    for name, imports in edges.items():
        here = _layer(name)
        for module, _, line, at_top in imports:
            there = _layer(module)
            if here == "plugins":
                ok = module.startswith(PLUGIN_MAY_IMPORT) and there in ("face", "core", "engine", "plugins")
            elif here == "face":
                # `import swebench` must stay light: the core at module level, the API lazily.
                ok = there == "core" or (there == "api" and not at_top)
            elif there in ("plugins", "face") or there is None:
                ok = False  # the package never depends on a particular plugin or on its face
            else:
                ok = LAYERS[there] < LAYERS[here] or there == here
            if not ok:
                wrong.append(f"{name}:{line} ({here}) imports {module} ({there})")
    return wrong


def private_crossings(edges) -> list[str]:
    wrong = []
    for name, imports in edges.items():
        for module, names, line, _ in imports:
            if _layer(module) == _layer(name):
                continue
            private = [n for n in names if n.startswith("_") and not n.startswith("__")]
            private += [p for p in module.split(".")[1:] if p.startswith("_") and not p.startswith("__")]
            if private:
                wrong.append(f"{name}:{line} imports {private} from {module}")
    return wrong


def test_imports_run_down_the_layers():
    wrong = layer_violations(EDGES)
    assert not wrong, "imports against the layers:\n" + "\n".join(wrong)


def test_no_private_name_crosses_a_layer():
    wrong = private_crossings(EDGES)
    assert not wrong, "private names across layers:\n" + "\n".join(wrong)


def _circles() -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    graph = {m: sorted({mod for mod, *_ in EDGES[m] if mod in MODULES and mod != m}) for m in MODULES}
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    for v in graph:
        if v not in index:
            visit(v)
    return out


def test_no_import_circles():
    assert _circles() == []


def test_the_layer_checks_catch_wrong_imports(tmp_path):
    # The checks must be able to fail: a core module importing the CLI and a private name of
    # the runner, and a two-module circle.
    fake = tmp_path / "fake.py"
    fake.write_text("from swebench.cli.main import main\nfrom swebench.runner.worker import _private\n")
    edges = {"swebench.core.fake": _imports("swebench.core.fake", fake)}
    assert len(layer_violations(edges)) == 2  # both go up
    assert private_crossings(edges) == ["swebench.core.fake:2 imports ['_private'] from swebench.runner.worker"]
