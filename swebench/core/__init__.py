"""The core layer: plugin registry and hooks, run configuration, scenes, schemes, results,
exact solutions and error norms. It imports no other layer of swebench."""
