"""Tests of pidob_design.sim.paper: the data behind the paper's Fig. 3 and Fig. 4."""

from __future__ import annotations

import numpy as np
import pytest

from pidob_design.design import load_design
from pidob_design.sim import mismatch_epsilon, paper_figures

pytestmark = pytest.mark.slow  # four 10 s runs of the paper scenario


@pytest.fixture(scope="module")
def figures():
    return paper_figures(record_every=10)


def test_fig3_estimation_error_is_d_minus_estimate(figures) -> None:
    np.testing.assert_allclose(
        figures.estimation_error_mismatch,
        figures.disturbance_mismatch - figures.disturbance_estimate_mismatch,
        rtol=0,
        atol=1e-14,
    )
    late = figures.time >= 5.0
    # nominal observer: |e| after 5 s below the ramp-type error k1/k2·|ḋ| ≈ 0.1·0.4 rad/s³
    assert np.abs(figures.estimation_error_nominal[late]).max() < 0.05
    # the mismatched observer estimates a lumped disturbance: a larger late error (Fig. 3)
    assert (
        np.abs(figures.estimation_error_mismatch[late]).max()
        > np.abs(figures.estimation_error_nominal[late]).max()
    )


def test_fig4_ordering_of_late_errors(figures) -> None:
    # docs/theory.md §13: no compensation ≈ 5e-2 rad, composite 1–3e-3 rad; the ideal law (e = 0 in
    # ż2 = −(α2 − α1) z2 − e) decays as e^{−3t}, ≈ 3e-7 rad at t = 5 s.
    late = figures.late_error
    assert np.all(late["no_compensation"][:2] > 3e-2)
    assert np.all(late["nominal"][:2] < 3e-3)
    assert np.all(late["ideal"] < 1e-5)
    assert np.all(late["mismatch"] > late["nominal"])
    np.testing.assert_array_equal(figures.epsilon, mismatch_epsilon(load_design("paper")))
    assert figures.attitude_no_compensation.shape == figures.attitude_nominal.shape
    assert set(figures.to_dict()["late_error"]) == {
        "mismatch",
        "nominal",
        "no_compensation",
        "ideal",
    }
