"""results.json serialisation (pidob_design.report.results)."""

from __future__ import annotations

import json

import numpy as np

from pidob_design.report.results import dumps, loads


def test_dumps_round_trips_and_refuses_nan() -> None:
    data = {"a": [1.0, 2.5e-12], "b": {"c": None}, "text": "α < β"}
    text = dumps({**data, "nan": np.nan})
    assert loads(text) == {**data, "nan": None}
    assert "α < β" in text  # UTF-8, not escaped
    json.loads(text)  # strict JSON (no NaN tokens)
