"""One closed-loop run's result (pidob_design.sim.results): tables and notebook view.

Run on a small quadrotor of a user's own (analysis/small-quad.toml), not the paper's vehicle.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from pidob_design.design import load_design
from pidob_design.design.schema import AXES
from pidob_design.display import format_number
from pidob_design.sim import simulate


@pytest.fixture(scope="module")
def run(repository):
    design = load_design(
        str(repository / "analysis" / "small-quad.toml"),
        ("simulation.duration=1.5", "simulation.transient=1.0"),
    )
    return simulate(design)


def test_to_pandas_holds_every_trace_indexed_by_time(run) -> None:
    frame = run.to_pandas()
    names, _ = run.trace_table()
    assert frame.index.name == "time" and frame.shape == (run.time.size, len(names) - 1)
    np.testing.assert_array_equal(frame.index.to_numpy(), run.time)
    for index, axis in enumerate(AXES):
        np.testing.assert_array_equal(frame[f"attitude_{axis}"], run.attitude[:, index])
        np.testing.assert_array_equal(
            frame[f"estimation_error_{axis}"], run.estimation_error[:, index]
        )
    # The small quadrotor has a rotor model: its four speeds are traced too.
    assert [f"rotor_speed_{index}" for index in range(1, 5)] == [
        name for name in frame.columns if name.startswith("rotor_speed")
    ]


def test_html_escapes_names_and_shows_the_metrics(run) -> None:
    hostile = dataclasses.replace(run, design_name="<img src=x onerror=alert(1)>")
    page = hostile._repr_html_()
    assert "<img" not in page and "&lt;img src=x onerror=alert(1)&gt;" in page
    settling = run.metrics.to_dict()["axes"]["pitch"]["settling_time"]
    assert f"<td>{format_number(settling)}</td>" in page
    assert page.count("<tr>") == 7  # header and six metrics
