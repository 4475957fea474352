"""ρ sweeps and the bandwidth–noise frontier (pidob_design.lti.sweep).

References: docs/theory.md §6 (linear law saturates at −k2⁰/k1⁰; high-gain scales poles by ρ; the
bandwidth law is ζ = 1), the design layer's plain-numpy twin of the scaling laws, and a
numerical minimisation (scipy.optimize) for the frontier.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import math

import numpy as np
import pytest
import scipy.optimize

from pidob_design.design import load_design, scaled_gains
from pidob_design.errors import UsageError
from pidob_design.lti.observer_metrics import evaluate_gains
from pidob_design.lti.sweep import (
    FRONTIER_DAMPING_RATIO,
    FRONTIER_NOISE_RATIO,
    bandwidth_noise_frontier,
    rho_sweep,
    rho_values,
    scaling_asymptotes,
    sweep_design,
)

RHO = np.geomspace(0.1, 100.0, 61)


@pytest.mark.parametrize("law", ["linear", "high-gain", "bandwidth"])
def test_sweep_gains_agree_with_the_design_layer_twin(law):
    sweep = rho_sweep(law, RHO, 10.0, 100.0)
    k1, k2 = scaled_gains(law, RHO, 10.0, 100.0)
    np.testing.assert_allclose(sweep.metrics.k1, k1, rtol=1e-15)
    np.testing.assert_allclose(sweep.metrics.k2, k2, rtol=1e-15)


def test_linear_law_saturates():
    # docs/theory.md (6.4): one pole → −∞, the other → −k2⁰/k1⁰ = −10; k1/k2 fixed.
    sweep = rho_sweep("linear", [1e8], 10.0, 100.0)
    limits = sweep.asymptotes
    slow = sweep.metrics.poles[0, np.argmin(np.abs(sweep.metrics.poles[0]))]
    np.testing.assert_allclose(slow.real, limits.slow_pole, rtol=1e-6)
    assert limits.slow_pole == pytest.approx(-10.0, rel=1e-15)
    np.testing.assert_allclose(sweep.metrics.bandwidth, limits.bandwidth, rtol=1e-6)
    # First-order limit k2⁰/(k1⁰ s + k2⁰): −3 dB at (k2⁰/k1⁰)·√(10^0.3 − 1) ≈ 9.976 rad/s.
    assert limits.bandwidth == pytest.approx(10.0 * math.sqrt(10**0.3 - 1), rel=1e-15)
    np.testing.assert_allclose(sweep.metrics.ramp_error, 0.1, rtol=1e-14)
    np.testing.assert_allclose(
        sweep.metrics.peak_gain_zeta_to_e, limits.peak_gain_zeta_to_e, rtol=1e-12
    )
    np.testing.assert_allclose(sweep.metrics.settling_time, limits.settling_time, rtol=1e-6)


def test_high_gain_law_scales_both_poles_by_rho():
    base = rho_sweep("high-gain", [1.0], 10.0, 100.0).metrics
    sweep = rho_sweep("high-gain", RHO, 10.0, 100.0)
    np.testing.assert_allclose(sweep.metrics.poles, RHO[:, None] * base.poles, rtol=1e-14)
    np.testing.assert_allclose(sweep.metrics.damping_ratio, 0.5, rtol=1e-14)
    np.testing.assert_allclose(sweep.metrics.bandwidth, RHO * base.bandwidth, rtol=1e-13)
    np.testing.assert_allclose(sweep.metrics.ramp_error, 0.1 / RHO, rtol=1e-14)
    np.testing.assert_allclose(
        sweep.metrics.peak_gain_zeta_to_e, base.peak_gain_zeta_to_e / RHO, rtol=1e-12
    )
    assert math.isinf(sweep.asymptotes.bandwidth) and sweep.asymptotes.ramp_error == 0.0


def test_bandwidth_law_is_critically_damped():
    sweep = rho_sweep("bandwidth", RHO, 10.0, 100.0)
    np.testing.assert_allclose(sweep.metrics.damping_ratio, 1.0, rtol=1e-15)
    # k1 = 2ω_o and k2 = ω_o² are rounded separately, so k1² − 4k2 is O(eps·k2) and the double
    # pole −ω_o splits by O(√eps) relative: the conditioning of a double root, not an error.
    np.testing.assert_allclose(sweep.metrics.poles, -(RHO * 10.0)[:, None] * np.ones(2), rtol=5e-8)


def test_frontier_closed_form_matches_numerical_minimisation():
    # Minimise (noise peak)/(bandwidth) over ζ at ωn = 1 with the vectorised engine.
    def ratio(zeta):
        metrics = evaluate_gains(2.0 * zeta, 1.0)
        return float(metrics.noise_peak_gain / metrics.bandwidth)

    result = scipy.optimize.minimize_scalar(
        ratio, bounds=(0.2, 3.0), method="bounded", options={"xatol": 1e-10}
    )
    assert result.x == pytest.approx(FRONTIER_DAMPING_RATIO, rel=1e-6)
    assert result.fun == pytest.approx(FRONTIER_NOISE_RATIO, rel=1e-12)
    np.testing.assert_allclose(FRONTIER_NOISE_RATIO, 10 ** (-3 / 20), rtol=1e-15)
    frontier = bandwidth_noise_frontier([1.0, 12.0])
    metrics = evaluate_gains(frontier.k1, frontier.k2)
    np.testing.assert_allclose(metrics.bandwidth, [1.0, 12.0], rtol=1e-13)
    np.testing.assert_allclose(metrics.noise_peak_gain, frontier.noise_peak_gain, rtol=1e-13)


def test_no_stable_gain_beats_the_frontier():
    rng = np.random.default_rng(21)
    metrics = evaluate_gains(10 ** rng.uniform(-3, 3, 10_000), 10 ** rng.uniform(-3, 3, 10_000))
    assert np.all(metrics.noise_peak_gain >= FRONTIER_NOISE_RATIO * metrics.bandwidth * (1 - 1e-12))
    for law in ("linear", "high-gain", "bandwidth"):
        assert np.all(rho_sweep(law, RHO, 10.0, 100.0).noise_excess >= 1 - 1e-12)


def test_design_sweep_layout_csv_and_json(tmp_path, paper_design):
    result = sweep_design(paper_design, "linear", RHO[:5], axes=("roll", "yaw"))
    data = result.to_dict()
    assert data["design"] == "paper" and data["law"] == "linear" and len(data["rho"]) == 5
    assert list(data["axes"]) == ["roll", "yaw"]
    assert len(data["axes"]["roll"]["poles"]) == 5 and len(data["axes"]["roll"]["poles"][0]) == 2
    json.dumps(data, allow_nan=False)
    path = tmp_path / "out" / "sweep.csv"
    text = result.to_csv(path)
    assert path.read_text() == text
    rows = list(csv.DictReader(io.StringIO(text)))
    assert len(rows) == 10 and rows[0]["axis"] == "roll" and rows[-1]["axis"] == "yaw"
    assert float(rows[0]["rho"]) == RHO[0]
    assert float(rows[0]["bandwidth"]) == result.axes[0].metrics.bandwidth[0]
    assert "ρ → ∞" in result._repr_html_()


def test_sweep_of_10_to_the_5_points_has_every_quantity():
    rho = np.geomspace(1e-3, 1e3, 100_000)
    sweep = rho_sweep("high-gain", rho, 10.0, 100.0)
    for name in sweep.metrics.scalar_names():
        values = getattr(sweep.metrics, name)
        assert values.shape == (100_000,) and np.all(np.isfinite(values)), name
        assert not values.flags.writeable


def test_rho_sweep_rejects_bad_input():
    with pytest.raises(UsageError, match="law"):
        rho_sweep("quadratic", RHO, 10.0, 100.0)
    with pytest.raises(UsageError, match="rho"):
        rho_sweep("linear", [-1.0, 2.0], 10.0, 100.0)
    with pytest.raises(UsageError, match="k1_base"):
        scaling_asymptotes("linear", 0.0, 100.0)


@pytest.mark.parametrize(
    ("minimum", "maximum", "points", "match"),
    [
        (0.0, 1.0, 5, "rho"),
        (2.0, 1.0, 5, "rho"),
        (1.0, math.inf, 5, "rho"),
        (0.1, 1.0, 1, "points"),
    ],
)
def test_rho_values_validation(minimum, maximum, points, match):
    with pytest.raises(UsageError, match=match):
        rho_values(minimum, maximum, points)


def test_rho_values_spacing():
    np.testing.assert_allclose(rho_values(0.1, 10.0, 3), [0.1, 1.0, 10.0], rtol=1e-15)
    np.testing.assert_allclose(
        rho_values(1.0, 3.0, 3, spacing="linear"), [1.0, 2.0, 3.0], rtol=1e-15
    )


def test_sweep_uses_scaling_base_gains():
    design = load_design(
        "paper",
        ["observer.scaling.law=linear", "observer.scaling.rho=2",
         "observer.scaling.k1_base=10", "observer.scaling.k2_base=100"],
    )  # fmt: skip
    result = sweep_design(design, "linear", [2.0], axes=("roll",))
    assert result.axes[0].k1_base == 10.0
    np.testing.assert_allclose(result.axes[0].metrics.k1, design.observer.k1[0], rtol=1e-15)


def test_sweep_tables_for_pandas(paper_design):
    sweep = sweep_design(paper_design, "linear", rho_values(1.0, 100.0, 5))
    roll = sweep.axes[0]
    frame = roll.to_pandas()
    assert frame.shape == (5, len(roll.columns()))
    # Linear law (paper eq. 5): k1 = ρ k1⁰, k2 = ρ k2⁰ from the paper gains (10, 100).
    np.testing.assert_allclose(frame["k1"], 10.0 * sweep.rho, rtol=1e-15)
    np.testing.assert_allclose(frame["k2"], 100.0 * sweep.rho, rtol=1e-15)
    np.testing.assert_array_equal(frame["bandwidth"], roll.metrics.bandwidth)
    # The CSV writes exact float reprs: reading it back gives the same table.
    rows = list(csv.DictReader(io.StringIO(roll.to_csv())))
    assert [float(row["noise_excess"]) for row in rows] == frame["noise_excess"].tolist()
    long = sweep.to_pandas()
    assert long.shape == (15, len(roll.columns()) + 1)
    assert long["axis"].tolist() == ["roll"] * 5 + ["pitch"] * 5 + ["yaw"] * 5
    np.testing.assert_array_equal(long["settling_time"][10:], sweep.axes[2].metrics.settling_time)


def test_frontier_table_for_pandas():
    frontier = bandwidth_noise_frontier([2.0, 20.0])
    frame = frontier.to_pandas()
    assert frame.shape == (2, 4)
    # The frontier's gains in closed form: k2 = ω², k1 = 2ζω at ζ = FRONTIER_DAMPING_RATIO.
    np.testing.assert_allclose(frame["k2"], [4.0, 400.0], rtol=1e-15)
    np.testing.assert_allclose(
        frame["k1"], [4.0 * frontier.damping_ratio, 40.0 * frontier.damping_ratio], rtol=1e-15
    )


def test_sweep_html_escapes_names(paper_design):
    sweep = sweep_design(paper_design, "linear", rho_values(1.0, 100.0, 3))
    page = dataclasses.replace(sweep, design_name="<script>x</script>")._repr_html_()
    assert "<script>" not in page and "&lt;script&gt;x&lt;/script&gt;: linear law" in page
    assert page.count("<table>") == 3 and "unbounded" not in page  # linear limits are finite
