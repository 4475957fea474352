"""Where bζ comes from: the disturbance-rate bounds over the envelope (docs/theory.md §7.4).

References: the paper's eq. 15 typed out again here and differentiated along seeded random
states of the envelope by central finite differences (paper kinematics: Euler rates = body
rates; full: the ZYX kinematics written out below); hand-derived suprema 2ε_r + 0.2 and
ε_r + 0.4 (ḋx = cos(φ+θ)(φ̇+θ̇) + 0.2 cos t, ḋy = 0.5 cos((φ+θ)/2)(φ̇+θ̇) + 0.4 cos 2t);
ramp slope and sinusoid amplitude·frequency.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pidob_design.design import load_design
from pidob_design.lti.rate_bound import (
    body_rates,
    disturbance_rate_bound,
    empirical_rate_bound,
    initial_disturbance,
)


def _eq15(t, phi, theta):
    return np.stack(
        [
            0.5 + np.sin(phi + theta) + 0.2 * np.sin(t),
            0.5 + np.sin((phi + theta) / 2) + 0.2 * np.sin(2 * t),
            0.25 + 0 * t,
        ]
    )


def _euler_rates_full(phi, theta, p, q, r):
    return (
        p + np.tan(theta) * (q * np.sin(phi) + r * np.cos(phi)),
        q * np.cos(phi) - r * np.sin(phi),
        (q * np.sin(phi) + r * np.cos(phi)) / np.cos(theta),
    )


def _sampled_rates(kinematics: str, attitude: float, rate: float, count: int = 200_000):
    rng = np.random.default_rng(7)
    t = rng.uniform(0, 20, count)
    phi, theta = rng.uniform(-attitude, attitude, (2, count))
    p, q, r = rng.choice([-rate, rate], (3, count)) * rng.uniform(0.9, 1.0, (3, count))
    if kinematics == "full":
        dphi, dtheta, _ = _euler_rates_full(phi, theta, p, q, r)
    else:
        dphi, dtheta = p, q
    step = 1e-6
    forward = _eq15(t + step, phi + step * dphi, theta + step * dtheta)
    backward = _eq15(t - step, phi - step * dphi, theta - step * dtheta)
    return np.max(np.abs((forward - backward) / (2 * step)), axis=1)


@pytest.mark.parametrize("kinematics", ["paper", "full"])
def test_paper_model_bound_holds_and_is_tight(kinematics: str) -> None:
    design = load_design("paper", [f"simulation.kinematics={kinematics}"])
    bound = disturbance_rate_bound(design)
    values = np.array(bound.values, dtype=float)
    sampled = _sampled_rates(kinematics, design.disturbance.envelope_attitude, 1.0)
    assert np.all(sampled <= values + 1e-6)
    if kinematics == "paper":
        np.testing.assert_allclose(values, [2.2, 1.4, 0.0], rtol=1e-15, atol=0)
        assert np.all(sampled[:2] >= 0.97 * values[:2])  # the supremum is attained
        assert bound.axes[0].components[0].kind == "exact"
    else:
        # √2 bound on |a_q| + |a_r| with |(a_q, a_r)| = 1/cos θ
        assert values[0] == pytest.approx(1 + np.sqrt(2) / np.cos(0.6) + 0.2, rel=1e-14)
        assert bound.axes[0].components[0].kind == "bound"
    assert [item.source for item in bound.axes] == ["model"] * 3


def _design(tmp_path: Path, text: str):
    path = tmp_path / "design.toml"
    path.write_text('preset = "paper"\n' + text)
    return load_design(path)


def test_terms_are_bounded_exactly_and_steps_flagged(tmp_path: Path) -> None:
    design = _design(
        tmp_path,
        '[disturbance]\nmodel = "none"\n'
        '[[disturbance.terms]]\nkind = "ramp"\nvalue = [0.3, 0.0, -0.1]\n'
        '[[disturbance.terms]]\nkind = "sinusoid"\nvalue = [0.2, 0.2, 0.0]\n'
        "frequency = [3.0, 0.5, 1.0]\n"
        '[[disturbance.terms]]\nkind = "step"\nvalue = [0.0, 0.4, 0.0]\nstart = 2.0\n'
        '[[disturbance.terms]]\nkind = "constant"\nvalue = [1.0, 1.0, 1.0]\n',
    )
    bound = disturbance_rate_bound(design)
    np.testing.assert_allclose(bound.values, [0.3 + 0.6, 0.1, 0.1], rtol=1e-15, atol=0)
    pitch = bound.axes[1]
    assert any(item.kind == "unbounded" for item in pitch.components)
    assert "Dirac" in pitch.notes[0]
    assert bound.axes[0].notes == ()
    np.testing.assert_allclose(initial_disturbance(design), [1.0, 1.0, 1.0], rtol=0, atol=1e-15)


def test_expression_is_estimated_and_labelled(tmp_path: Path) -> None:
    design = _design(
        tmp_path,
        '[disturbance]\nmodel = "none"\n'
        '[disturbance.expression]\nroll = "0.3*sin(2*t) + sin(phi)"\npitch = "0.7"\n'
        'yaw = "0.1*p"\n',
    )
    bound = disturbance_rate_bound(design)
    roll, pitch, yaw = bound.axes
    # sup |0.6 cos 2t + cos(φ) φ̇| = 0.6 + ε_r at t = 0, φ = 0 (both on the sampling grid)
    assert roll.value == pytest.approx(0.6 + 1.0, rel=1e-8)
    assert roll.source == "estimate"
    assert "estimate" in roll.components[0].method
    assert pitch.value == 0.0 and pitch.source == "model"
    assert yaw.value is None and yaw.source == "unavailable"
    assert "angular acceleration" in yaw.components[0].method
    assert yaw.to_dict()["value"] is None


def test_given_and_empirical_rates_are_labelled() -> None:
    design = load_design("paper", ["disturbance.rate_bound=[0.2, 0.4, 0.0]"])
    bound = disturbance_rate_bound(design)
    assert bound.values == (0.2, 0.4, 0.0)
    assert {item.source for item in bound.axes} == {"given"}
    measured = empirical_rate_bound([1.0, 2.0, 3.0], "max |ḋ| over 200 Monte Carlo runs")
    assert {item.source for item in measured.axes} == {"empirical"}
    assert measured.axes[2].components[0].method == "max |ḋ| over 200 Monte Carlo runs"


def test_initial_disturbance_of_the_paper_and_body_rates() -> None:
    design = load_design("paper")
    np.testing.assert_allclose(
        initial_disturbance(design), [0.5 + np.sin(1.0), 0.5 + np.sin(0.5), 0.25], rtol=1e-15
    )
    attitude, rates = (0.3, -0.2, 0.1), (0.5, 0.4, -0.3)
    p, q, r = body_rates("full", attitude, rates)
    # inverse map: the ZYX Euler rates of these body rates are the rates we started from
    np.testing.assert_allclose(
        _euler_rates_full(attitude[0], attitude[1], p, q, r), rates, rtol=1e-14, atol=1e-15
    )
    np.testing.assert_array_equal(body_rates("paper", attitude, rates), rates)
