"""swebench: compare well-balanced SPH and finite-volume schemes for shallow water.

Plugins implement the hook of :mod:`swebench.core.hookspecs` and mark it with
:data:`hookimpl`::

    import swebench

    @swebench.hookimpl
    def swebench_register(registry):
        registry.add_flux("my-flux", my_flux, reference="...")

The data types a plugin builds (:class:`Scene`, :class:`Boundary`, :class:`Scheme`) are
re-exported here from the core layer. :func:`simulate` (one run) and :func:`run_study` (a
study, as a DataFrame) come from :mod:`swebench.api`, imported at first use so that
``import swebench`` stays light (no Numba, no pandas).
"""

from swebench.core.hookspecs import hookimpl
from swebench.core.scene import Boundary, Scene
from swebench.core.scheme import Scheme
from swebench.core.version import __version__

__all__ = ["Boundary", "Scene", "Scheme", "hookimpl", "run_study", "simulate", "__version__"]
_API = ("run_study", "simulate")


def __getattr__(name: str):
    if name in _API:
        from swebench import api

        return getattr(api, name)
    raise AttributeError(f"module 'swebench' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *_API})
