"""The battery of topography sources: the lake at rest and conservation with the reference
scheme of their discretisation."""

from __future__ import annotations

from typing import Iterator

from swebench.kit.checks.report import REFERENCE_SCHEMES, Item
from swebench.kit.checks.runs import _well_balanced_and_conservative


def source_battery(entry, registry) -> Iterator[Item]:
    scheme = REFERENCE_SCHEMES[entry.properties["discretisation"]]
    yield from _well_balanced_and_conservative(entry, registry, [scheme], "source")


