"""The plugin kit: the conformance battery (``swebench check``, by plugin kind) and the
pytest plugin for plugin packages. It stands beside the analyses: it imports the runner,
the engine and the core."""
