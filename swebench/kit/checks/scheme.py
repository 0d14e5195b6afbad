"""The battery of schemes: short runs on a dam break, a lake at rest and a closed box."""

from __future__ import annotations

from typing import Iterator

from swebench.kit.checks.report import CheckSkipped, Item
from swebench.kit.checks.runs import _bind, smoke_run


def scheme_battery(entry, registry) -> Iterator[Item]:
    for scene in ("dam-break", "lake-immersed", "flat-closed"):
        measure = _bind(smoke_run, registry, scene=scene, scheme=entry.name)
        yield Item(f"smoke[{scene}]", True, measure if entry.properties.get("available", True) else _unavailable(entry))


def _unavailable(entry):
    def skip():
        raise CheckSkipped(f"scheme {entry.name!r} needs the optional package {entry.properties.get('peer')!r}, "
                           "which is not installed")
    return skip


