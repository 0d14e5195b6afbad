"""The battery of schemes: short runs on a dam break, a lake at rest and a closed box."""

from __future__ import annotations

from typing import Iterator

from swebench.kit.checks.report import Item
from swebench.kit.checks.runs import _bind, smoke_run


def scheme_battery(entry, registry) -> Iterator[Item]:
    for scene in ("dam-break", "lake-immersed", "flat-closed"):
        yield Item(f"smoke[{scene}]", True, _bind(smoke_run, registry, scene=scene, scheme=entry.name))


