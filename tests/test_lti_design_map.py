"""k1–k2 design-space maps (pidob_design.lti.design_map).

References: the regions are recomputed here by direct comparison of the engine's metric arrays
with the limits; the paper preset's requirements (pidob_design/design/presets/paper.toml).
"""

from __future__ import annotations

import json

import numpy as np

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
