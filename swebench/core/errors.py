"""User-facing errors: raised for bad input, printed by the CLI without a traceback."""


class SwebenchError(Exception):
    """An error the user can fix: the message says what was wrong, where, and what is allowed."""


class ConfigError(SwebenchError):
    """A study file or run configuration is invalid."""


class PluginError(SwebenchError):
    """A plugin could not be loaded or registered, or a plugin name is unknown."""
