"""Closed-loop check of the bounds (pidob_design.sim.bound_check; docs/theory.md §7.5).

References:
- docs/theory.md §7: exact bound bζ‖h‖₁ with ‖h‖₁ ≈ 0.1713 for k1 = 10, k2 = 100.
- docs/theory.md §8: ‖e → z1‖₁ = 1/(α1(α2 − α1)) = 1/15 for roll and pitch (α = 5, 8), 1/8 for yaw
  (α = 4, 6); "the cascade bound |φ| ≤ b_e/15 matches the simulated steady attitude error
  (about 1.3e-3 rad) closely".
- docs/theory.md §13: the paper scenario (eq. 15 disturbance, late window t > 5 s, attitude error
  1–3e-3 rad with the observer).
- Hand derivation for the paper kinematics (φ̇ = p, θ̇ = q): ζ_roll = cos(φ + θ)(p + q) +
  0.2 cos t, ζ_pitch = 0.5 cos((φ + θ)/2)(p + q) + 0.4 cos 2t (time derivative of eq. 15).

Measured on the paper design (10 s, step 1e-3 s), recorded in the assertions below:
nominal late |e| 0.0206 / 0.0456 rad/s² (roll / pitch, t ≥ t_e) against exact bounds
0.377 / 0.240; late |z1| 1.275e-3 / 2.155e-3 rad against cascade bounds 2.51e-2 / 1.60e-2;
late-time cascade 2.64e-3 / 6.66e-3 rad, ratio 2.07 / 3.09 (restarted from the simulated state
at t = 5 s, whose free response adds 3.06e-4 / 2.07e-3 rad); with the design's mismatch
ε ≈ (0.112, 0.029, 0.088) late |z1| 5.08e-3 / 3.06e-3 / 2.53e-3 rad.
"""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest
import scipy.linalg

from pidob_design.design import load_design
from pidob_design.design.requirements import Verdict
from pidob_design.errors import UsageError
from pidob_design.lti.bounds import compute_bounds
from pidob_design.sim import BoundValidation, mismatch_epsilon, simulate, validate_bounds
from pidob_design.sim.bound_check_results import (
    ABSOLUTE_TOLERANCE,
    RELATIVE_TOLERANCE,
    compare_to_bound,
)

AXIS_IDS = ["roll", "pitch"]
CASCADE_GAIN = {"roll": 1.0 / 15.0, "pitch": 1.0 / 15.0, "yaw": 1.0 / 8.0}  # docs/theory.md §8


MEASURED_MISMATCH = [
    "mismatch.epsilon=[0.11161680437328586, 0.028741611283359447, 0.08810926699833871]"
]
"""The mismatch ε the figures below were measured with: a roll-heavy draw of U(−0.2, 0.2),
pinned so that they do not follow the paper preset's drawn ε (``mismatch_epsilon``)."""


@pytest.fixture(scope="module")
def validation() -> BoundValidation:
    """The paper design, nominal and with the measured mismatch ε (one run each)."""
    # at 1e-3 s, the step the figures below and the finite differences were measured at
    design = load_design("paper", [*MEASURED_MISMATCH, "simulation.step=1e-3"])
    return validate_bounds(design, epsilon="design")


@pytest.fixture(scope="module")
def a_priori():
    return compute_bounds(load_design("paper"))


@pytest.mark.parametrize("axis", AXIS_IDS)
def test_late_estimation_error_within_exact_bound(validation, a_priori, axis) -> None:
    # (a) simulated |e| for t ≥ t_e ≤ the guaranteed exact bound bζ‖h‖₁ (docs/theory.md §7), and so
    # ≤ the ellipsoid and Lyapunov bounds; recomputed from the raw traces.
    nominal = validation.scenario("nominal")
    check, prior = nominal.axis(axis), a_priori.axis(axis).observer
    index = ("roll", "pitch", "yaw").index(axis)
    run = nominal.simulation
    late = run.time >= prior.settling_time
    simulated = np.abs(run.estimation_error[late, index]).max()
    np.testing.assert_allclose(check.simulated_late_error, simulated, rtol=1e-15, atol=0)
    np.testing.assert_allclose(check.exact_error_bound, prior.exact.error, rtol=1e-15, atol=0)
    assert simulated <= prior.exact.error <= prior.ellipsoid.error <= prior.lyapunov.error
    assert check.error_tail < 1e-2 * prior.exact.error  # the tail is negligible here
    bounds = {item.name: item for item in check.comparisons}
    for method in ("exact", "ellipsoid", "Lyapunov"):
        item = bounds[f"{axis}: late |e| ≤ {method} bound"]
        assert item.passed and item.kind == "guaranteed" and item.margin > 0


@pytest.mark.parametrize("axis", AXIS_IDS)
def test_late_attitude_error_within_cascade_bound(validation, a_priori, axis) -> None:
    # (b) late |φ|, |θ| (t ≥ 5 s) ≤ b_e/15, b_e = bζ‖h‖₁ (docs/theory.md (8.6)), checked against the
    # engine's own metric accumulator.
    nominal = validation.scenario("nominal")
    check, index = nominal.axis(axis), ("roll", "pitch", "yaw").index(axis)
    metric = nominal.simulation.metrics.max_error_after_transient[index]
    np.testing.assert_allclose(check.simulated_late_attitude_error, metric, rtol=1e-15, atol=0)
    bound = a_priori.axis(axis).attitude_bound
    expected = a_priori.axis(axis).observer.exact.error * CASCADE_GAIN[axis]
    np.testing.assert_allclose(bound, expected, rtol=1e-12, atol=0)
    np.testing.assert_allclose(check.attitude_bound, bound, rtol=1e-15, atol=0)
    assert metric <= bound
    item = next(
        c for c in check.comparisons if c.name == f"{axis}: late |z1| ≤ cascade attitude bound"
    )
    assert item.passed and item.kind == "guaranteed"
    # measured: 1.2754e-3 ≤ 2.5126e-2 rad (roll), 2.1554e-3 ≤ 1.5989e-2 rad (pitch)
    np.testing.assert_allclose(
        [metric, bound],
        {"roll": [1.2754e-3, 2.5126e-2], "pitch": [2.1554e-3, 1.5989e-2]}[axis],
        rtol=1e-3,
        atol=0,
    )


def test_empirical_rate_matches_analytic_derivative(validation) -> None:
    # ζ by finite differences against the hand-derived ḋ of eq. 15 (paper kinematics), along
    # the simulated trajectory: second-order differences at 1e-3 s are good to ~1e-6.
    nominal = validation.scenario("nominal")
    run = nominal.simulation
    phi, theta = run.attitude[:, 0], run.attitude[:, 1]
    total_rate = run.rates[:, 0] + run.rates[:, 1]
    analytic = np.stack(
        [
            np.cos(phi + theta) * total_rate + 0.2 * np.cos(run.time),
            0.5 * np.cos(0.5 * (phi + theta)) * total_rate + 0.4 * np.cos(2.0 * run.time),
        ],
        axis=-1,
    )
    late = run.time >= nominal.attitude_start
    for index, axis in enumerate(AXIS_IDS):
        check = nominal.axis(axis)
        expected_all = np.abs(analytic[:, index]).max()
        expected_late = np.abs(analytic[late, index]).max()
        # the run's maximum sits at t = 0 (pitch), where the difference is one-sided
        np.testing.assert_allclose(check.empirical_rate, expected_all, rtol=5e-5, atol=0)
        np.testing.assert_allclose(check.empirical_late_rate, expected_late, rtol=1e-5, atol=0)
        assert check.empirical_rate <= check.a_priori_rate  # 1.12 ≤ 2.2, 0.839 ≤ 1.4
    assert nominal.axis("yaw").empirical_rate < 1e-12  # constant 0.25: ζ = 0


@pytest.mark.parametrize("axis", AXIS_IDS)
def test_late_time_cascade_close_to_simulated(validation, axis) -> None:
    # (c) the cascade with the rate measured for t ≥ 5 s, restarted from the simulated state at
    # t = 5 s, bounds the simulated late error and is within 5× of it (measured 2.07 roll, 3.09
    # pitch); docs/theory.md §8's reading with b_e the simulated late |e| is within 1.3×
    # (measured 1.08, 1.29) and ≈ 1.3e-3 rad on roll.
    check = validation.scenario("nominal").axis(axis)
    assert check.simulated_late_attitude_error <= check.late_time_attitude_bound
    assert 1.0 <= check.ratio <= 5.0
    np.testing.assert_allclose(check.ratio, {"roll": 2.07, "pitch": 3.09}[axis], rtol=0.01)
    assert 1.0 <= check.observed_error_ratio <= 1.3
    if axis == "roll":
        np.testing.assert_allclose(check.observed_error_attitude_bound, 1.3e-3, rtol=0.1)


def test_late_time_bound_agrees_with_compute_bounds(validation) -> None:
    # The late-time cascade, formed here from the closed-form norms, equals the attitude
    # bound compute_bounds gives for the same empirical rate (plus the free response of the
    # state at the transient).
    nominal = validation.scenario("nominal")
    rates = [item.empirical_late_rate for item in nominal.axes]
    report = compute_bounds(load_design("paper"), empirical_rate=rates, empirical_method="late")
    for check, reference in zip(nominal.axes, report.empirical, strict=True):
        expected = reference.attitude_bound + check.late_window_tail
        np.testing.assert_allclose(check.late_time_attitude_bound, expected, rtol=1e-12, atol=0)


def _cascade_free_peak(alpha: tuple[float, float], state: np.ndarray, samples: int) -> float:
    """Peak of |z1| of the linear cascade (η, e, z1, z2) (docs/theory.md §2 with k1 = 10,
    k2 = 100, and (8.3)) from ``state``, stepped on the simulation's 1e-3 s grid by scipy's
    expm: the independent reference of the free responses."""
    odd, even = alpha
    matrix = np.array(
        [
            [-10.0, 1.0, 0.0, 0.0],
            [-100.0, 0.0, 0.0, 0.0],
            [0.0, 0.0, -odd, 1.0],
            [0.0, -1.0, 0.0, -(even - odd)],
        ]
    )
    step, peak = scipy.linalg.expm(matrix * 1e-3), 0.0
    for _ in range(samples):
        peak, state = max(peak, abs(state[2])), step @ state
    return peak


@pytest.mark.parametrize(
    ("scenario", "axis"),
    [("nominal", "yaw"), ("nominal", "roll"), ("mismatch", "yaw")],
    ids=["nominal-yaw", "nominal-roll", "mismatch-yaw"],
)
def test_late_window_tail_is_the_free_response_of_the_state_at_the_transient(
    validation, scenario, axis
) -> None:
    # The late-time figure restarts the cascade at t = 5 s: its tail is the free response of the
    # simulated (η, e, z1, z2)(5 s). Reference: the same state stepped by expm over t = 5 … 10 s.
    # On nominal yaw (ζ = 0, m = 0) nothing drives the cascade, so this tail equals the free
    # response of the initial state (the transient tail) and the simulated late |ψ| itself.
    check = validation.scenario(scenario)
    run, index = check.simulation, ("roll", "pitch", "yaw").index(axis)
    start = int(np.flatnonzero(run.time >= 5.0)[0])
    observer_error = (
        run.lumped_disturbance - run.disturbance_estimate
        if scenario == "mismatch"
        else run.estimation_error
    )
    state = np.array(
        [
            run.rates[start, index] - run.rate_estimate[start, index],
            observer_error[start, index],
            run.attitude_error[start, index],
            run.rate_tracking_error[start, index],
        ]
    )
    alpha = load_design("paper").controller.axis_gains(index)
    reference = _cascade_free_peak(alpha, state, run.time.size - start)
    item = check.axis(axis)
    np.testing.assert_allclose(item.late_window_tail, reference, rtol=1e-3, atol=0)
    if scenario == "nominal" and axis == "yaw":
        np.testing.assert_allclose(item.late_window_tail, item.attitude_tail, rtol=1e-6)
        np.testing.assert_allclose(
            item.late_window_tail, item.simulated_late_attitude_error, rtol=1e-6
        )


def test_transient_tail_against_nonlinear_run(validation) -> None:
    # Yaw has ζ = 0: its late |e| and |z1| are the free response alone, so the tail (expm of
    # the linear cascade) must reproduce the nonlinear RK4 run; and an independent expm of
    # the 2×2 observer error matrix from e(0) = 0.25 rad/s², η(0) = 0 gives the same |e|.
    nominal = validation.scenario("nominal")
    yaw = nominal.axis("yaw")
    np.testing.assert_allclose(yaw.simulated_late_attitude_error, yaw.attitude_tail, rtol=1e-6)
    np.testing.assert_allclose(yaw.simulated_late_error, yaw.error_tail, rtol=1e-4)
    matrix = np.array([[-10.0, 1.0], [-100.0, 0.0]])  # docs/theory.md §2, k1 = 10, k2 = 100
    step, state, peak = scipy.linalg.expm(matrix * 1e-3), scipy.linalg.expm(matrix * 5.0), 0.0
    state = state @ [0.0, 0.25]
    for _ in range(5001):  # t = 5 … 10 s on the simulation's 1e-3 s grid
        peak, state = max(peak, abs(state[1])), step @ state
    np.testing.assert_allclose(yaw.error_tail, peak, rtol=1e-3)
    assert yaw.exact_error_bound == 0.0 and yaw.passed


def test_envelope_assumption_holds(validation) -> None:
    # bζ (docs/theory.md §7.4, default envelope 0.6 rad, 1 rad/s) holds only inside its envelope:
    # the simulated state stays inside (measured max 0.513 rad and 0.869 rad/s).
    envelope = validation.scenario("nominal").envelope
    assert [item.kind for item in envelope] == ["assumption", "assumption"]
    assert all(item.passed for item in envelope)
    np.testing.assert_allclose([item.simulated for item in envelope], [0.513, 0.869], atol=1e-3)


def test_mismatch_has_only_empirical_bounds(validation) -> None:
    # (d) with Ĵ ≠ J there is no a-priori rate (docs/theory.md §10): only empirical figures
    mismatch = validation.scenario("mismatch")
    design = load_design("paper", MEASURED_MISMATCH)
    np.testing.assert_allclose(mismatch.epsilon, mismatch_epsilon(design), rtol=0, atol=0)
    assert not mismatch.a_priori_bound
    assert "no a-priori bound" in mismatch.a_priori_statement
    assert mismatch.envelope == ()
    assert {item.kind for item in mismatch.comparisons} == {"empirical"}
    # empirical figures decide nothing: informational, each simulated peak within its figure
    assert {item.verdict for item in mismatch.comparisons} == {Verdict.NOT_APPLICABLE}
    assert all(item.within is True for item in mismatch.comparisons)
    assert mismatch.verdict is Verdict.NOT_APPLICABLE and mismatch.passed is None
    assert validation.verdict is Verdict.PASS  # the nominal run's guaranteed checks decide
    assert {item.observer.rate.source for item in mismatch.bounds.empirical} == {"empirical"}
    data = mismatch.to_dict()
    roll = data["axes"]["roll"]
    assert roll["exact_error_bound"] is None and roll["attitude_bound"] is None
    assert roll["empirical_rate_label"].startswith("empirical")
    assert data["bounds"]["empirical"]["label"].startswith("empirical")
    # the lumped rate carries τ̇ terms: far above the nominal ḋ early on (4.51 vs 1.12 roll)
    nominal_roll = validation.scenario("nominal").axis("roll")
    assert mismatch.axis("roll").empirical_rate > 3.0 * nominal_roll.empirical_rate


def test_mismatch_attitude_needs_the_model_error_term(validation) -> None:
    # The attitude is driven by d − d̂, not by the observer's lumped error: the cascade of the
    # lumped error alone falls below the simulated roll error (2.1e-3 < 5.08e-3 rad), the
    # cascade with m = lumped − d bounds it (6.84e-3 rad).
    roll = validation.scenario("mismatch").axis("roll")
    lumped_only = 0.171313743527 * roll.empirical_late_rate * CASCADE_GAIN["roll"]
    assert lumped_only < 0.5 * roll.simulated_late_attitude_error
    assert roll.late_model_error > 0.05  # measured 0.071 rad/s²
    assert roll.simulated_late_attitude_error <= roll.late_time_attitude_bound
    np.testing.assert_allclose(roll.simulated_late_attitude_error, 5.077e-3, rtol=1e-3)


@pytest.mark.parametrize(
    ("simulated", "bound", "verdict"),
    [
        (1.0, 1.0, Verdict.PASS),
        (1.0 + 0.5 * RELATIVE_TOLERANCE, 1.0, Verdict.PASS),
        (1.0 + 2.0 * RELATIVE_TOLERANCE, 1.0, Verdict.FAIL),
        (0.5 * ABSOLUTE_TOLERANCE, 0.0, Verdict.PASS),
        (0.0, float("nan"), Verdict.NOT_EVALUATED),
        (0.0, float("inf"), Verdict.NOT_EVALUATED),
        (float("nan"), 1.0, Verdict.FAIL),
    ],
    ids=["equal", "within-rtol", "beyond-rtol", "within-atol", "nan-bound", "inf-bound", "nan"],
)
def test_compare_to_bound(simulated: float, bound: float, verdict: Verdict) -> None:
    # no finite bound: nothing to compare, never a pass; a simulated value that is not
    # finite fails
    item = compare_to_bound("x", "roll", simulated, bound, "guaranteed", "rad", "test")
    assert item.verdict is verdict and item.within is verdict.passed
    assert item.as_check().verdict is verdict and item.as_check().reason == item.reason
    data = item.to_dict()
    assert data["verdict"] == verdict.value and data["passed"] is verdict.passed
    assert data["within"] is verdict.passed
    json.dumps(data, allow_nan=False)
    # against an estimate or an empirical figure the same comparison decides nothing: it is
    # informational, and what it found is kept in `within` and the reason
    for kind in ("estimate", "empirical"):
        informational = compare_to_bound("x", "roll", simulated, bound, kind, "rad", "test")
        assert informational.verdict is Verdict.NOT_APPLICABLE and informational.passed is None
        assert informational.within is verdict.passed
        assert informational.reason.startswith(f"informational ({kind} figure")
        assert {True: "within", False: "exceeds", None: "nothing compared"}[
            verdict.passed
        ] in informational.reason


def test_json_html_and_verdicts(validation) -> None:
    data = validation.to_dict()
    text = json.dumps(data, allow_nan=False)
    assert "NaN" not in text and "Infinity" not in text
    assert list(data["scenarios"]) == ["nominal", "mismatch"] and data["passed"] is True
    roll = data["scenarios"]["nominal"]["axes"]["roll"]
    for key in (
        "simulated_late_error",
        "simulated_late_attitude_error",
        "empirical_rate",
        "late_time_attitude_bound",
        "ratio",
        "passed",
    ):
        assert key in roll
    assert "bounds" not in validation.to_dict(include_bounds=False)["scenarios"]["nominal"]
    verdicts = validation.verdicts
    assert len(verdicts) == len(validation.comparisons) == 26 + 9
    assert verdicts[0].name.startswith("closed loop, nominal: ")
    page = replace(validation, design_name="<b>x</b>")._repr_html_()
    assert "&lt;b&gt;x&lt;/b&gt;" in page and "<b>x</b>" not in page


def test_bad_epsilon_is_a_usage_error() -> None:
    with pytest.raises(UsageError, match="epsilon"):
        validate_bounds(load_design("paper"), epsilon="nominal")


def test_a_supplied_nominal_run_gives_the_same_validation(validation) -> None:
    # The report passes its nominal run (simulated with the no-compensation baseline) instead
    # of a second simulation; the comparisons must not change by a single bit.
    design = load_design("paper", [*MEASURED_MISMATCH, "simulation.step=1e-3"])
    reused = validate_bounds(design, epsilon="design", nominal=simulate(design))
    assert json.dumps(reused.to_dict(), sort_keys=True) == json.dumps(
        validation.to_dict(), sort_keys=True
    )


def test_a_supplied_run_must_be_the_nominal_composite_one() -> None:
    design = load_design("paper")
    with pytest.raises(UsageError, match="nominal"):
        validate_bounds(design, nominal=simulate(design, controller="none", baseline=False))
