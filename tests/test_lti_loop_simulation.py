"""The loop analysis' ε stability interval against the nonlinear simulator (pidob_design.sim).

Reference: the simulator's own closed loop (paper eqs. 1, 3, 11 with the motor lag and the ZOH
tick structure), started near the set-point with no disturbance and the mismatch on roll only.
Just inside the interval's lower end the attitude error decays; just outside it grows (the
linear loop has a pole across the stability boundary, and nothing nonlinear saves it).
"""

from __future__ import annotations

import numpy as np
import pytest

from pidob_design.design import load_design
from pidob_design.lti.loop import analyze_loop
from pidob_design.sim.engine import simulate_batch

SMALL_VEHICLE = """
name = "small-vehicle"
[vehicle]
inertia = [0.0123, 0.0123, 0.0224]
[vehicle.rotor]
thrust_coefficient = 0.008
torque_coefficient = 0.0013
radius = 0.12
motor_time_constant = 0.03
[observer]
k1 = 80.0
k2 = 2500.0
[controller]
alpha = [5.0, 8.0, 5.0, 8.0, 4.0, 6.0]
[simulation]
duration = 16.0
transient = 1.0
initial_attitude = [0.01, 0.0, 0.0]
{rate}
"""

QUIET = (
    "disturbance.model=none",
    "simulation.initial_attitude=[0.01, 0, 0]",
    "simulation.initial_rates=[0, 0, 0]",
    "simulation.duration=24",
    "simulation.transient=1",
)


def _growth(design, epsilon_roll: float) -> float:
    """Late over early peak roll error of one run with ε on roll (inf if it diverged)."""
    batch = simulate_batch(design, [[epsilon_roll, 0.0, 0.0]], record=("attitude",))
    if batch.diverged[0]:
        return np.inf
    roll = np.abs(batch.traces["attitude"][0, :, 0])
    count = roll.size
    return float(np.max(roll[3 * count // 4 :]) / np.max(roll[count // 4 : count // 2]))


def _small_vehicle(tmp_path, sample_rate: float | None):
    path = tmp_path / "small.toml"
    rate = "" if sample_rate is None else f"sample_rate = {sample_rate}"
    path.write_text(SMALL_VEHICLE.format(rate=rate), encoding="utf-8")
    return load_design(str(path))


@pytest.mark.slow
@pytest.mark.parametrize("case", ["paper", "small-continuous", "small-250Hz"])
def test_epsilon_interval_lower_end_against_nonlinear_simulation(case, tmp_path):
    if case == "paper":
        design = load_design("paper", QUIET)
    else:
        design = _small_vehicle(tmp_path, None if case == "small-continuous" else 250.0)
    low, high = analyze_loop(design).axis("roll").epsilon_stable
    assert -1.0 < low < 0.0 and high == np.inf
    assert _growth(design, low * 0.96) < 1.0
    assert _growth(design, low * 1.04) > 1.0


@pytest.mark.slow
def test_small_vehicle_250hz_boundary_value(tmp_path):
    # k1 = 80, k2 = 2500, 30 ms motors, 250 Hz: stable at ε = −0.25, unstable at ε = −0.3
    design = _small_vehicle(tmp_path, 250.0)
    low, _ = analyze_loop(design).axis("roll").epsilon_stable
    assert low == pytest.approx(-0.2822, abs=5e-4)
    assert _growth(design, -0.25) < 1.0 < _growth(design, -0.30)


@pytest.mark.slow
def test_overestimated_inertia_stays_stable(tmp_path):
    # the interval is unbounded above: a large ε > 0 still settles in the simulator
    design = _small_vehicle(tmp_path, 250.0)
    assert _growth(design, 3.0) < 1.0
