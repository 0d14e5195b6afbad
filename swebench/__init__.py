"""swebench: compare well-balanced SPH and finite-volume schemes for shallow water.

Plugins implement the hook of :mod:`swebench.core.hookspecs` and mark it with
:data:`hookimpl`::

    import swebench

    @swebench.hookimpl
    def swebench_register(registry):
        registry.add_flux("my-flux", my_flux, reference="...")

The data types a plugin builds (:class:`Scene`, :class:`Boundary`, :class:`Scheme`) are
re-exported here from the core layer.
"""

from swebench.core.hookspecs import hookimpl
from swebench.core.scene import Boundary, Scene
from swebench.core.scheme import Scheme
from swebench.core.version import __version__

__all__ = ["Boundary", "Scene", "Scheme", "hookimpl", "__version__"]
