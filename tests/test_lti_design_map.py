"""k1–k2 design-space maps (pidob_design.lti.design_map).

References: the regions are recomputed here by direct comparison of the engine's metric arrays
with the limits; the paper preset's requirements (pidob_design/design/presets/paper.toml).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from pidob_design.design.schema import Requirements
from pidob_design.lti.design_map import design_space_map, gain_grid


def test_gain_grid_regions_match_direct_comparisons():
    requirements = Requirements(
        min_observer_bandwidth=10.0, max_ramp_error=0.15, max_noise_peak_gain=20.0,
        min_damping_ratio=0.4, min_separation_ratio=4.0, max_attitude_error=5e-3,
    )  # fmt: skip
    k1_values = np.linspace(-2.0, 40.0, 43)
    k2_values = np.linspace(0.0, 400.0, 41)
    grid = gain_grid(k1_values, k2_values, requirements, controller_bandwidth=2.5)
    metrics = grid.metrics
    assert metrics.shape == (43, 41)
    np.testing.assert_array_equal(metrics.k1[:, 0], k1_values)
    with np.errstate(invalid="ignore"):
        expected = {
            "min_observer_bandwidth": metrics.bandwidth >= 10.0,
            "max_ramp_error": metrics.ramp_error <= 0.15,
            "max_noise_peak_gain": metrics.noise_peak_gain <= 20.0,
            "min_damping_ratio": metrics.damping_ratio >= 0.4,
            "min_separation_ratio": metrics.bandwidth / 2.5 >= 4.0,
        }
    for name, mask in expected.items():
        np.testing.assert_array_equal(grid.regions[name], mask & metrics.stable, err_msg=name)
    np.testing.assert_array_equal(
        grid.meets_all, np.logical_and.reduce(list(expected.values())) & metrics.stable
    )
    assert grid.unevaluated == ("max_attitude_error",)
    assert grid.meets_all.any() and not grid.meets_all.all()
    json.dumps(grid.to_dict(), allow_nan=False)


def test_design_space_map_uses_the_design_requirements(paper_design):
    grid = design_space_map(paper_design, [5.0, 10.0, 20.0], [50.0, 100.0])
    # Paper gains (10, 100): bandwidth 12.7 ≥ 10, ramp 0.1 ≤ 0.15, noise 10 ≤ 20, ζ 0.5 ≥ 0.4.
    assert bool(grid.meets_all[1, 1])
    assert "max_attitude_error" in grid.unevaluated
    assert "max_attitude_error" in grid._repr_html_()


def test_gain_grid_table_for_pandas(paper_design):
    grid = design_space_map(paper_design, [5.0, 10.0, 20.0], [50.0, 100.0])
    frame = grid.to_pandas()
    assert frame.shape[0] == 6
    assert {*grid.regions, "meets_all", "k1", "k2", "bandwidth"} <= set(frame.columns)
    row = frame.iloc[1 * 2 + 1]  # entry [i, j] is row i·len(k2) + j
    assert (row["k1"], row["k2"]) == (10.0, 100.0)
    # Poles of s² + k1 s + k2 at (10, 100): −5 ± j√75 (paper eq. 4).
    assert row["pole0_re"] == pytest.approx(-5.0, rel=1e-14)
    assert abs(row["pole0_im"]) == pytest.approx(math.sqrt(75.0), rel=1e-14)
    assert bool(row["meets_all"]) is bool(grid.meets_all[1, 1])
    np.testing.assert_array_equal(frame["ramp_error"], grid.metrics.ramp_error.reshape(-1))


def test_gain_grid_json_leaves_out_an_uncomputed_separation_ratio():
    grid = gain_grid([10.0], [100.0], Requirements(max_ramp_error=0.15))
    assert "separation_ratio" not in grid.to_dict()
    with_controller = gain_grid([10.0], [100.0], Requirements(), controller_bandwidth=2.0)
    assert with_controller.to_dict()["separation_ratio"] == [[pytest.approx(12.71 / 2, rel=1e-3)]]
