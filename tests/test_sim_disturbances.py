"""Tests of pidob_design.sim.disturbances: eq. 15, additive terms and safe expressions."""

from __future__ import annotations

import numpy as np
import pytest

from pidob_design.design import load_design
from pidob_design.design.schema import Disturbance, DisturbanceTerm
from pidob_design.sim.disturbances import (
    DisturbanceModel,
    DisturbanceParameters,
    paper_disturbance,
    term_value,
)


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(3)


def test_paper_eq_15(rng: np.random.Generator) -> None:
    attitude = rng.uniform(-1, 1, size=(6, 3))
    t = 1.7
    phi, theta = attitude[:, 0], attitude[:, 1]
    expected = np.stack(  # paper eq. 15, typed as printed
        (
            0.5 + np.sin(phi + theta) + 0.2 * np.sin(t),
            0.5 + np.sin((phi + theta) / 2) + 0.2 * np.sin(2 * t),
            np.full(6, 0.25),
        ),
        axis=-1,
    )
    np.testing.assert_allclose(paper_disturbance(t, attitude), expected, rtol=1e-14)
    times = np.linspace(0, 3, 6)
    vectorised = paper_disturbance(times, attitude)
    looped = [paper_disturbance(time, row) for time, row in zip(times, attitude, strict=True)]
    np.testing.assert_allclose(vectorised, looped, rtol=1e-14)


@pytest.mark.parametrize(
    ("term", "t", "expected"),
    [
        (DisturbanceTerm("constant", (1.0, 2.0, 3.0)), 5.0, [1.0, 2.0, 3.0]),
        (DisturbanceTerm("step", (1.0, 0.0, -1.0), start=2.0), 1.999, [0.0, 0.0, 0.0]),
        (DisturbanceTerm("step", (1.0, 0.0, -1.0), start=2.0), 2.0, [1.0, 0.0, -1.0]),
        (DisturbanceTerm("ramp", (0.5, 1.0, 0.0), start=1.0), 3.0, [1.0, 2.0, 0.0]),
        (DisturbanceTerm("ramp", (0.5, 1.0, 0.0), start=1.0), 0.5, [0.0, 0.0, 0.0]),
        (
            DisturbanceTerm(
                "sinusoid", (2.0, 1.0, 1.0), frequency=(1.0, 2.0, 0.0), phase=(0.0, 0.0, np.pi / 2)
            ),
            np.pi / 4,
            [2 * np.sin(np.pi / 4), 1.0, 1.0],
        ),
    ],
    ids=["constant", "step-before", "step-at", "ramp-after", "ramp-before", "sinusoid"],
)
def test_terms(term: DisturbanceTerm, t: float, expected: list[float]) -> None:
    np.testing.assert_allclose(term_value(term, t), expected, rtol=1e-14, atol=1e-15)


def test_sum_of_model_terms_and_expressions(rng: np.random.Generator) -> None:
    design = load_design(
        "paper",
        [
            'disturbance.terms=[{kind="step", value=[0.1, 0.2, 0.3], start=1.0}, '
            '{kind="constant", value=0.05}]',
            'disturbance.expression={roll="0.3*sin(t) + p*q", pitch="max(theta, 0.1)", yaw="2"}',
        ],
    )
    model = DisturbanceModel(design.disturbance)
    attitude, rates = rng.normal(size=(2, 5, 3))
    t = 1.5
    theta = attitude[:, 1]
    p, q = rates[:, 0], rates[:, 1]
    expected = paper_disturbance(t, attitude) + 0.05 + np.array([0.1, 0.2, 0.3])
    expected[:, 0] += 0.3 * np.sin(t) + p * q
    expected[:, 1] += np.maximum(theta, 0.1)
    expected[:, 2] += 2.0
    np.testing.assert_allclose(model(t, attitude, rates), expected, rtol=1e-13)
    assert model.depends_on_state


def test_dispersion_scales_and_biases(rng: np.random.Generator) -> None:
    scale = rng.uniform(0.5, 1.5, size=(4, 3))
    bias = rng.normal(size=(4, 3))
    disturbance = Disturbance(model="paper")
    nominal = DisturbanceModel(disturbance)
    dispersed = DisturbanceModel(disturbance, DisturbanceParameters(scale, bias))
    attitude, rates = rng.normal(size=(2, 4, 3))
    np.testing.assert_allclose(
        dispersed(0.3, attitude, rates),
        scale * nominal(0.3, attitude, rates) + bias,
        rtol=1e-14,
    )
    assert DisturbanceParameters.nominal(4).is_nominal()
    assert not DisturbanceModel(Disturbance(model="none")).depends_on_state
