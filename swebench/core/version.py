"""The version of swebench (the distribution ``shallowbench``): part of every run's key."""

__version__ = "0.1.0"
