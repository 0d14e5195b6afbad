"""The hooks a swebench plugin may implement, and the marker a plugin uses for them.

There is one registration hook for every kind of plugin: it receives the
:class:`swebench.core.registry.Registry` and calls its ``add_*`` methods. A new kind of
plugin therefore means a new registry method, never a new hook.
"""

import pluggy

hookspec = pluggy.HookspecMarker("swebench")
# What a plugin marks its hook with (re-exported as ``swebench.hookimpl``).
hookimpl = pluggy.HookimplMarker("swebench")


@hookspec
def swebench_register(registry):
    """Register kernels, fluxes, averages, sources, scenes or schemes on ``registry``."""
