"""Compile a combination of plugin functions together with a scheme's time loop.

A scheme's loop is written once, as a template module (``_common.py`` plus ``_sph_loop.py``
or ``_fv_loop.py``) that calls the plugin functions by role (``flux``, ``pair_average``,
``xbar_average``, ``source``). For a given combination this module writes a small module
into the cache directory that binds those names to the chosen plugins, sets the
combination's compile-time flags, and appends the template source. Numba then compiles one
loop with the plugin functions inlined, and caches it on disk next to that file: the file
name is a hash of everything the code depends on, so a changed plugin gets a new file.

Plugin functions are plain Python. Helper functions they call from their own module are
compiled too (see :func:`jit_plugin`), so a plugin author needs to know nothing of Numba.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.util
import inspect
import logging
import os
import sys
import tempfile
import types
from pathlib import Path

import numba
from numba.core.caching import FunctionCache

from swebench.core.version import __version__

TEMPLATE_DIR = Path(__file__).parent
# Division by zero gives inf/nan as in numpy, which the loop detects, instead of a Python
# exception check on every division.
ERROR_MODEL = "numpy"


LOG = logging.getLogger("swebench.cache")
_warned: set[str] = set()  # warnings already given by this process


def cache_dir() -> Path:
    """Where generated modules and Numba's compiled code live (``SWEBENCH_CACHE_DIR``).

    Read from the environment at every call (never memoised). A folder that cannot be
    written is replaced by one in the temporary directory, with a warning, once: Numba
    would otherwise write elsewhere or recompile every run without a word."""
    root = os.environ.get("SWEBENCH_CACHE_DIR")
    base = Path(root) if root else Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "swebench"
    path = base / VERSION_FOLDER
    problem = _unwritable(path)
    if problem is None:
        return path
    fallback = Path(tempfile.gettempdir()) / f"swebench-cache-{_user()}" / VERSION_FOLDER
    _warn_once(f"unwritable:{path}", f"the compiled-code cache folder {str(path)!r} is not writable ({problem}): "
               f"using {str(fallback)!r} instead; set SWEBENCH_CACHE_DIR to a writable folder")
    fallback.mkdir(parents=True, exist_ok=True)
    return fallback


VERSION_FOLDER = f"v{__version__}-numba{numba.__version__}-py{sys.version_info[0]}{sys.version_info[1]}"


def _unwritable(path: Path) -> str | None:
    """Why ``path`` cannot hold the cache (created if need be), or None. A real write, since
    permission bits say nothing for root or read-only file systems."""
    try:
        path.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=path, prefix=".probe-"):
            pass
    except OSError as exc:
        return exc.strerror or type(exc).__name__
    return None


def _user() -> str:
    return str(os.getuid()) if hasattr(os, "getuid") else os.environ.get("USERNAME", "user")


def _warn_once(key: str, message: str) -> None:
    if key not in _warned:
        _warned.add(key)
        LOG.warning(message)


class _RecoveringCache(FunctionCache):
    """Numba's on-disk cache of one function, except that a file that cannot be loaded
    (truncated, garbage, from an incompatible build) does not fail every later run: the
    combination's cache files are discarded, with one warning, and the function is compiled
    again (and cached afresh)."""

    def load_overload(self, sig, target_context):
        try:
            return super().load_overload(sig, target_context)
        except Exception as exc:
            discard_cache(Path(self._cache_path), self._py_func.__module__, exc)
            return None


def discard_cache(folder: Path, module_name: str, reason: BaseException) -> list[Path]:
    """Delete the compiled-code files of one generated module (one plugin combination)."""
    removed = []
    for path in folder.glob(f"{module_name}.*"):
        try:
            path.unlink()
            removed.append(path)
        except FileNotFoundError:  # another process discarded it first
            pass
    _warn_once(f"corrupt:{folder / module_name}",
               f"the compiled code cached for {module_name} in {str(folder)!r} could not be loaded "
               f"({type(reason).__name__}: {reason}): discarded {len(removed)} files, compiling again")
    return removed


def cached_njit(**options):
    """``numba.njit(cache=True, **options)`` with a cache that recovers from corrupt files
    (the decorator of the loop templates in generated modules)."""
    def decorate(func):
        dispatcher = numba.njit(**options)(func)
        # What Dispatcher.enable_caching() does, with the recovering cache class.
        dispatcher._cache = _RecoveringCache(dispatcher.py_func)
        return dispatcher

    return decorate


def _compiled_njit(*args, cache: bool = False, **options):
    """The ``njit`` of generated modules: numba.njit, with :func:`cached_njit` for cache=True."""
    options.setdefault("error_model", ERROR_MODEL)
    decorate = cached_njit(**options) if cache else numba.njit(**options)
    if len(args) == 1 and callable(args[0]):
        return decorate(args[0])
    return decorate


def jit_plugin(func, compiled: bool = True):
    """``func`` ready to be called from the compiled loop.

    Plain Python helpers that ``func`` calls from its module's globals are compiled too,
    recursively, by rebinding ``func`` to a copy of its globals in which they are replaced.
    The plugin's module itself is left untouched.
    """
    return _jit_plugin(func, compiled, {})


def _jit_plugin(func, compiled, seen):
    if isinstance(func, numba.core.registry.CPUDispatcher):
        return func if compiled else func.py_func
    if id(func) in seen:
        return seen[id(func)]
    namespace = dict(func.__globals__)
    rebound = types.FunctionType(func.__code__, namespace, func.__name__, func.__defaults__, func.__closure__)
    rebound.__doc__ = func.__doc__
    result = numba.njit(inline="always", error_model=ERROR_MODEL)(rebound) if compiled else rebound
    seen[id(func)] = result
    for name in func.__code__.co_names:
        value = namespace.get(name)
        if isinstance(value, types.FunctionType) and value.__module__ == func.__module__:
            namespace[name] = _jit_plugin(value, compiled, seen)
        elif isinstance(value, numba.core.registry.CPUDispatcher) and not compiled:
            namespace[name] = value.py_func
    return result


def _module_source(func) -> str:
    module = sys.modules.get(func.__module__)
    try:
        return inspect.getsource(module) if module is not None else inspect.getsource(func)
    except (OSError, TypeError):
        return func.__code__.co_code.hex()


def _plugin_locator(func) -> tuple[str, str, str]:
    """(module name, function name, file) from which the generated module re-imports func."""
    module = sys.modules.get(func.__module__)
    path = getattr(module, "__file__", "") or ""
    return func.__module__, func.__name__, path


def bind(module_name: str, function_name: str, path: str, compiled: bool):
    """Called by generated modules: import a plugin function and prepare it for the loop."""
    module = sys.modules.get(module_name)
    if module is None:
        if importlib.util.find_spec(module_name) is not None:
            module = importlib.import_module(module_name)
        else:
            from swebench.core.registry import import_plugin_file

            module = import_plugin_file(path)
    return jit_plugin(getattr(module, function_name), compiled)


def _identity_decorator(*args, **kwargs):
    if len(args) == 1 and callable(args[0]) and not kwargs:
        return args[0]
    return lambda f: f


@functools.lru_cache(maxsize=None)
def _template(name: str) -> str:
    return (TEMPLATE_DIR / name).read_text()


def build(templates: tuple[str, ...], plugins: dict, flags: dict, compiled: bool = True):
    """The compiled module for this combination: plugins by role, flags as constants.

    The flag PARALLEL (False unless given) compiles the loops that opt in with Numba's
    ``parallel=True`` and binds ``prange`` to ``numba.prange``; without it ``prange`` is
    ``range`` and the loops are the serial ones (docs/architecture.md, "Threads")."""
    flags = {"PARALLEL": False, **flags}
    header = ["# Generated by swebench.engine.codegen for one plugin combination. Do not edit.",
              "import math", "import numpy as np", "import numba",
              "from swebench.engine.codegen import bind, _identity_decorator, _compiled_njit",
              f"COMPILED = {compiled!r}",
              "njit = _compiled_njit if COMPILED else _identity_decorator"]
    digest = hashlib.sha256()
    for role, func in sorted(plugins.items()):
        module_name, function_name, path = _plugin_locator(func)
        header.append(f"{role} = bind({module_name!r}, {function_name!r}, {path!r}, COMPILED)")
        digest.update(_module_source(func).encode())
    for flag, value in sorted(flags.items()):
        # A tuple of floats (an integrator's coefficients) is a constant Numba can index.
        numbers = value if isinstance(value, tuple) else (value,)
        if not numbers or not all(isinstance(v, (bool, int, float)) for v in numbers):
            raise TypeError(f"compile-time flag {flag} must be a number, a bool or a tuple of numbers")
        header.append(f"{flag} = {value!r}")
    header.append("prange = numba.prange if PARALLEL else range")
    body = "\n\n".join(_template(name) for name in templates)
    source = "\n".join(header) + "\n\n" + body
    digest.update(source.encode())
    key = digest.hexdigest()[:20]
    name = f"swebench_generated_{key}"
    if name in sys.modules:
        return sys.modules[name]
    path = cache_dir() / f"{name}.py"
    if not path.exists() or path.read_text() != source:
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(source)
        os.replace(tmp, path)
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module
