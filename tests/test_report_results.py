"""results.json serialisation (pidob_design.report.results)."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

import numpy as np
import pytest

from pidob_design.report.results import dumps, json_ready, loads


@dataclass(frozen=True)
class _Plain:
    gain: float
    poles: tuple[complex, complex]


@dataclass(frozen=True)
class _WithExport:
    hidden: float

    def to_dict(self) -> dict[str, float]:
        return {"exported": self.hidden * 2}


@pytest.mark.parametrize(
    ("value", "expected"),
    [
        pytest.param(np.float64(1.5), 1.5, id="numpy-float"),
        pytest.param(np.int64(3), 3, id="numpy-int"),
        pytest.param(np.bool_(True), True, id="numpy-bool"),
        pytest.param(math.nan, None, id="nan-to-null"),
        pytest.param(-math.inf, None, id="inf-to-null"),
        pytest.param(complex(-5.0, 8.5), [-5.0, 8.5], id="complex-pair"),
        pytest.param(np.array([[1.0, np.nan]]), [[1.0, None]], id="array"),
        pytest.param((1, "a"), [1, "a"], id="tuple"),
        pytest.param({2: 1.0}, {"2": 1.0}, id="keys-to-str"),
        pytest.param(_WithExport(2.0), {"exported": 4.0}, id="to-dict"),
        pytest.param(
            _Plain(1.0, (complex(-1, 2), complex(-1, -2))),
            {"gain": 1.0, "poles": [[-1.0, 2.0], [-1.0, -2.0]]},
            id="dataclass",
        ),
    ],
)
def test_json_ready(value: object, expected: object) -> None:
    assert json_ready(value) == expected


def test_json_ready_refuses_unknown_objects() -> None:
    with pytest.raises(TypeError, match="object"):
        json_ready(object())


def test_dumps_round_trips_and_refuses_nan() -> None:
    data = {"a": [1.0, 2.5e-12], "b": {"c": None}, "text": "α < β"}
    text = dumps(data)
    assert loads(text) == data
    assert "α < β" in text  # UTF-8, not escaped
    json.loads(text)  # strict JSON (no NaN tokens)
