"""What a scheme plugin is: a discretisation, its default plugin choices, and its simulator."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable


@dataclass(frozen=True)
class Scheme:
    """A scheme: ``simulate(config, scene, registry) -> RunResult`` with ``config`` resolved.

    ``discretisation`` is ``"particles"`` or ``"cells"``; ``defaults`` fills the plugin
    choices (flux, kernel, ...) a run does not set.
    """

    name: str
    summary: str
    discretisation: str
    simulate: Callable
    defaults: dict = field(default_factory=dict)
