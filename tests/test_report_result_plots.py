"""The results' plot() methods (pidob_design.report.result_plots), on a design not the paper's.

The lines drawn are compared with the result's own arrays: a plot shows the computed numbers,
not a resampled or smoothed copy of them.
"""

from __future__ import annotations

import subprocess
import sys

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest
from matplotlib import pyplot
from matplotlib.collections import PolyCollection

from pidob_design.design import load_design
from pidob_design.lti.sweep import rho_sweep, rho_values, sweep_design
from pidob_design.sim import run_montecarlo, simulate

SHORT = ("simulation.duration=1.5", "simulation.transient=1.0")


@pytest.fixture(scope="module")
def small_quad(repository):
    return load_design(str(repository / "analysis" / "small-quad.toml"), SHORT)


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    pyplot.close("all")


def _labels(axes) -> list[str]:
    return [line.get_label() for line in axes.get_lines()]


def test_simulation_plot_draws_both_errors_per_axis(small_quad) -> None:
    result = simulate(small_quad)
    panels = result.plot()
    assert panels.shape == (2,)
    for panel, values in zip(panels, (result.attitude_error, result.estimation_error), strict=True):
        assert _labels(panel) == ["roll", "pitch", "yaw"]
        for index, line in enumerate(panel.get_lines()):
            np.testing.assert_array_equal(line.get_xdata(), result.time)
            np.testing.assert_array_equal(line.get_ydata(), values[:, index])
    assert panels[1].get_xlabel() == "time (s)"


def test_plot_into_given_axes_and_refuse_a_wrong_count(small_quad) -> None:
    result = simulate(small_quad, "none")
    _, given = pyplot.subplots(2, 1)
    returned = result.plot(axes=given)
    assert list(returned) == list(given) and len(given[0].get_lines()) == 3
    _, single = pyplot.subplots(1, 1)
    with pytest.raises(ValueError, match="axes: expected 2 axes, got 1"):
        result.plot(axes=single)


def test_montecarlo_plot_draws_median_and_band(small_quad) -> None:
    result = run_montecarlo(small_quad, 6, 11)
    panels = result.plot()
    assert panels.shape == (3,)
    middle = result.percentiles.index(50.0)
    for index, panel in enumerate(panels):
        (line,) = panel.get_lines()
        assert line.get_label() == "p50"
        np.testing.assert_array_equal(line.get_ydata(), result.attitude_envelope[middle, :, index])
        bands = [item for item in panel.collections if isinstance(item, PolyCollection)]
        assert len(bands) == 1


def test_rho_sweep_plot_draws_metric_and_finite_limit() -> None:
    sweep = rho_sweep("linear", rho_values(1.0, 1e4, 30), 40.0, 900.0, axis="roll")
    panels = sweep.plot()
    assert panels.shape == (4,)
    bandwidth, limit = panels[0].get_lines()
    np.testing.assert_array_equal(bandwidth.get_ydata(), sweep.metrics.bandwidth)
    assert limit.get_ydata()[0] == sweep.asymptotes.bandwidth and limit.get_label() == "ρ → ∞"
    assert panels[0].get_xscale() == "log"


def test_design_sweep_plot_overlays_every_axis(small_quad) -> None:
    sweep = sweep_design(small_quad, "high-gain", rho_values(0.5, 4.0, 8, spacing="linear"))
    panels = sweep.plot()
    assert panels.shape == (4,)
    for panel in panels:
        assert _labels(panel) == ["roll", "pitch", "yaw"]
    np.testing.assert_array_equal(
        panels[3].get_lines()[2].get_ydata(), sweep.axes[2].metrics.settling_time
    )
    assert panels[0].get_xscale() == "linear"


def test_results_do_not_load_matplotlib_until_plot_is_called() -> None:
    code = (
        "import sys, pidob_design.sim, pidob_design.lti.sweep; print('matplotlib' in sys.modules)"
    )
    output = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert output.returncode == 0 and output.stdout.strip() == "False"
