"""``results.json``: the single source of every number the report shows.

The builder computes every section, converts the outcome with
:func:`~pidob_design.serialisation.to_jsonable`, writes it
with :func:`dumps` and renders the HTML and PDF from :func:`loads` of that same text, so what a
reader sees and what a program reads cannot disagree.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Any

from pidob_design.serialisation import to_jsonable

__all__ = ["RESULTS_SCHEMA", "dumps", "loads"]

RESULTS_SCHEMA = "pidob-design/report-results/2"
"""Version of the results layout: 2 adds the Monte Carlo divergence records (count, samples,
causes, times), draws the samples with the one sampler of :mod:`pidob_design.sim.sampling`, and
nests the per-axis metrics of every simulated run and Monte Carlo summary under ``axes``, as
``analyze`` and ``bounds`` do."""


def dumps(results: Mapping[str, Any]) -> str:
    """Serialise results as indented UTF-8 JSON (NaN and infinity refused)."""
    return json.dumps(to_jsonable(results), indent=2, ensure_ascii=False, allow_nan=False) + "\n"


def loads(text: str) -> dict[str, Any]:
    """Parse results written by :func:`dumps`."""
    return json.loads(text)
