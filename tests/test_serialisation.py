"""The one serialisation of every result (pidob_design.serialisation)."""

from __future__ import annotations

import enum
import json
import math
import sys
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
import pytest

from pidob_design.serialisation import Serialisable, data_frame, finite_or_none, to_jsonable


class _Law(enum.Enum):
    CONSTANT = "constant"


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
        pytest.param(complex(math.inf, 1.0), [None, 1.0], id="complex-non-finite-part"),
        pytest.param(np.array([[1.0, np.nan]]), [[1.0, None]], id="array"),
        pytest.param(np.array([1 + 2j, 3 - 4j]), [[1.0, 2.0], [3.0, -4.0]], id="complex-array"),
        pytest.param((1, "a"), [1, "a"], id="tuple"),
        pytest.param(frozenset({"b", "a"}), ["a", "b"], id="set-sorted"),
        pytest.param({2: 1.0}, {"2": 1.0}, id="keys-to-str"),
        pytest.param(_Law.CONSTANT, "constant", id="enum-value"),
        pytest.param(_WithExport(2.0), {"exported": 4.0}, id="to-dict"),
        pytest.param(
            _Plain(1.0, (complex(-1, 2), complex(-1, -2))),
            {"gain": 1.0, "poles": [[-1.0, 2.0], [-1.0, -2.0]]},
            id="dataclass",
        ),
    ],
)
def test_to_jsonable(value: object, expected: object) -> None:
    assert to_jsonable(value) == expected


def test_unknown_objects_are_refused_unless_a_fallback_is_given() -> None:
    with pytest.raises(TypeError, match="object"):
        to_jsonable(object())
    marker = object()
    assert to_jsonable([marker], fallback=lambda value: "marker") == ["marker"]


def test_finite_or_none() -> None:
    assert finite_or_none(np.float32(0.5)) == 0.5
    assert finite_or_none(np.array(-math.inf)) is None
    assert finite_or_none(None) is None


@dataclass(frozen=True)
class _Bound(Serialisable):
    """A result with every shaping option of the mixin."""

    json_keys: ClassVar[dict[str, str]] = {"gain": "per_unit"}
    json_omitted = frozenset({"scratch"})
    json_optional = frozenset({"discrete"})
    json_properties = ("scaled",)

    name: str
    gain: float
    rate: float
    eigenvalues: tuple[complex, ...]
    law: _Law
    scratch: np.ndarray = field(default_factory=lambda: np.zeros(1000))
    discrete: float | None = None

    @property
    def scaled(self) -> float:
        return self.gain * self.rate


def test_mixin_renames_omits_and_appends_properties() -> None:
    bound = _Bound(
        "<script>", 0.1713, math.inf, (complex(-5, 8.66), complex(-5, -8.66)), _Law.CONSTANT
    )
    assert bound.to_dict() == {
        "name": "<script>",
        "per_unit": 0.1713,
        "rate": None,
        "eigenvalues": [[-5.0, 8.66], [-5.0, -8.66]],
        "law": "constant",
        "scaled": None,  # 0.1713 × ∞
    }
    with_discrete = _Bound("x", 2.0, 3.0, (), _Law.CONSTANT, discrete=0.25).to_dict()
    assert with_discrete["discrete"] == 0.25 and with_discrete["scaled"] == 6.0


def test_mixin_output_round_trips_through_strict_json() -> None:
    rng = np.random.default_rng(3)
    values = rng.normal(size=4)
    bound = _Bound(
        "roll", float(values[0]), float(values[1]), tuple(values[2:] + 1j), _Law.CONSTANT
    )
    text = json.dumps(bound.to_dict(), allow_nan=False)
    data = json.loads(text)
    assert data["per_unit"] == float(values[0])  # repr round trip is exact
    assert data["scaled"] == float(values[0]) * float(values[1])
    assert [complex(*pair) for pair in data["eigenvalues"]] == list(values[2:] + 1j)


def test_nested_results_use_their_own_to_dict() -> None:
    @dataclass(frozen=True)
    class _Outer(Serialisable):
        inner: _WithExport
        items: tuple[_Plain, ...]

    outer = _Outer(_WithExport(1.5), (_Plain(math.nan, (1j, -1j)),))
    assert outer.to_dict() == {
        "inner": {"exported": 3.0},
        "items": [{"gain": None, "poles": [[0.0, 1.0], [0.0, -1.0]]}],
    }


def test_data_frame_columns_and_index() -> None:
    frame = data_frame([("rho", [1.0, 10.0, 100.0]), ("gain", np.array([3.0, 2.0, 1.0]))], "rho")
    assert frame.shape == (3, 1)
    assert list(frame.index) == [1.0, 10.0, 100.0]
    assert frame.loc[10.0, "gain"] == 2.0


def test_data_frame_without_pandas_names_the_missing_package(monkeypatch) -> None:
    monkeypatch.setitem(sys.modules, "pandas", None)  # makes ``import pandas`` fail
    with pytest.raises(ImportError, match="pip install pandas"):
        data_frame([("a", [1.0])])


def test_mixin_publishes_per_axis_items_keyed_by_name() -> None:
    @dataclass(frozen=True)
    class _Axis(Serialisable):
        axis: str
        value: float

    @dataclass(frozen=True)
    class _Report(Serialisable):
        json_keyed: ClassVar[dict[str, str]] = {"axes": "axis"}
        axes: tuple[_Axis, ...]

    report = _Report((_Axis("roll", 1.0), _Axis("<yaw>", math.nan)))
    assert report.to_dict() == {
        "axes": {"roll": {"axis": "roll", "value": 1.0}, "<yaw>": {"axis": "<yaw>", "value": None}}
    }
