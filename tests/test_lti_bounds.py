"""The bounds chain of a design and its verdicts (docs/theory.md §7–9).

References: docs/theory.md §7 (‖h‖₁ ≈ 0.1713, ellipsoid 0.183, textbook 9.3–10.3 per unit bζ for
k1 = 10, k2 = 100); §8 (‖e → z1‖₁ = 1/15 for roll); §9 (z2(0) = −3 for roll
from the paper's initial state; outside the region of attraction for β1 = 1); the hand
derived bζ = 2ε_r + 0.2 = 2.2 rad/s³ for roll over the default envelope ε_r = 1 rad/s.
"""

from __future__ import annotations

import json
import math

import pytest

from pidob_design.design import load_design
from pidob_design.design.requirements import Verdict
from pidob_design.lti.bounds import BoundsReport, compute_bounds


@pytest.fixture(scope="module")
def paper_report() -> BoundsReport:
    return compute_bounds(load_design("paper"))


def test_paper_chain_per_axis(paper_report: BoundsReport) -> None:
    roll = paper_report.axis("roll")
    assert roll.observer.rate.value == pytest.approx(2.2, rel=1e-15)
    assert roll.observer.exact.error_gain == pytest.approx(0.1713, rel=0, abs=5e-5)
    assert roll.observer.ellipsoid.error_gain == pytest.approx(0.183, rel=0, abs=5e-4)
    assert 9.3 <= roll.observer.lyapunov.error_gain <= 10.3
    assert roll.observer.exact.error == pytest.approx(2.2 * 0.171313743527, rel=1e-10)
    assert roll.attitude_bound == pytest.approx(roll.observer.exact.error / 15.0, rel=1e-13)
    assert roll.switching.z2_initial == pytest.approx(-3.0, rel=0, abs=1e-15)
    assert not roll.switching.initial_state_inside
    assert roll.switching.diverges
    yaw = paper_report.axis("yaw")
    assert yaw.observer.exact.error == 0.0 and yaw.attitude_bound == 0.0
    assert yaw.switching.initial_state_inside


def test_json_layout_is_finite_and_complete(paper_report: BoundsReport) -> None:
    data = paper_report.to_dict()
    text = json.dumps(data, allow_nan=False)
    assert "NaN" not in text and "Infinity" not in text
    assert set(data["axes"]) == {"roll", "pitch", "yaw"}
    for axis in data["axes"].values():
        for key in ("exact", "ellipsoid", "lyapunov", "conservativeness", "t_e", "attitude_bound"):
            assert key in axis
        assert {"beta_margin", "roa_z2", "initial_state_inside"} <= set(axis["switching"])
    assert data["axes"]["yaw"]["t_e"] is None  # bζ = 0: no finite time for a relative bound
    assert data["empirical"] is None
    assert "<table>" in paper_report._repr_html_()


def test_verdicts_have_numbers_and_margins(paper_report: BoundsReport) -> None:
    names = {item.name: item for item in paper_report.verdicts}
    ordered = names["roll: bounds ordered Lyapunov ≥ ellipsoid ≥ exact"]
    assert ordered.passed and ordered.margin == pytest.approx(0.068, rel=0, abs=1e-3)
    # the proof's switching law is not in use: informational, its outcome kept in the reason
    roa = names["roll: proof's switching law (not in use): z2(0) inside region of attraction"]
    assert roa.verdict is Verdict.NOT_APPLICABLE and roa.passed is None
    assert "would fail" in roa.reason and roa.value == pytest.approx(3.0, rel=1e-15)
    assert roa.margin == pytest.approx(roa.limit - 3.0, rel=1e-14)
    gain = names["roll: proof's switching law (not in use): gain β > b_e"]
    assert gain.verdict is Verdict.NOT_APPLICABLE and "would pass" in gain.reason
    assert gain.margin == pytest.approx(1.0 - 2.2 * 0.171313743527, rel=1e-9)
    assert paper_report.verdict is Verdict.PASS  # checks not applicable do not fail it
    assert names["yaw: backstepping error dynamics stable (α1 > 0, α2 > α1)"].margin == 2.0


def test_requirements_become_verdicts() -> None:
    design = load_design(
        "paper",
        [
            "requirements.max_estimation_error_bound=0.3",
            "requirements.max_attitude_error_bound=0.02",
            "controller.law=switching",
        ],
    )
    report = compute_bounds(design)
    names = {item.name: item for item in report.verdicts}
    roll_error = names["roll: |e| bound ≤ max_estimation_error_bound"]
    assert not roll_error.passed and roll_error.limit == 0.3
    assert names["pitch: |e| bound ≤ max_estimation_error_bound"].passed
    # the switching law from z2(0) = −3 guarantees nothing: no attitude bound to compare
    attitude = names["roll: attitude bound ≤ max_attitude_error_bound"]
    assert attitude.verdict is Verdict.NOT_EVALUATED and "region of attraction" in attitude.reason
    assert math.isnan(report.axis("roll").attitude_bound)
    assert names["roll: switching law: gain β > b_e"].passed
    assert report.verdict is Verdict.FAIL and not report.passed


@pytest.mark.parametrize(
    "overrides",
    [
        ["observer.k1=-1", "observer.k2=0"],
        ["controller.alpha=[5, 4, 5, 5, 4, 6]"],
        ["controller.alpha=[-1, 4, 5, 8, 4, 6]"],
        ["controller.law=switching", "controller.beta=[0.1, 0.1, 0.1]"],
    ],
    ids=["unstable-observer", "alpha2-below-alpha1", "negative-alpha1", "beta-too-small"],
)
def test_bad_designs_are_flagged_with_finite_json(overrides: list[str]) -> None:
    report = compute_bounds(load_design("paper", overrides))
    json.dumps(report.to_dict(), allow_nan=False)
    failed = [item.name for item in report.verdicts if item.verdict is Verdict.FAIL]
    assert any(name.startswith("roll:") for name in failed)
    assert not report.passed


def test_empirical_rate_is_a_separate_labelled_set() -> None:
    report = compute_bounds(
        load_design("paper"), empirical_rate=[3.0, 2.0, 0.5], empirical_method="test rates"
    )
    assert report.empirical is not None
    roll = report.empirical[0]
    assert roll.observer.rate.source == "empirical"
    assert roll.observer.exact.error == pytest.approx(3.0 * 0.171313743527, rel=1e-10)
    data = report.to_dict()
    assert data["empirical"]["label"].startswith("empirical")
    assert report.axis("roll").observer.rate.source == "model"  # the guaranteed set is unchanged


def test_switching_law_inside_its_region_gives_the_layer_bound() -> None:
    design = load_design(
        "paper",
        [
            "controller.law=switching",
            "controller.beta=[20, 20, 20]",
            "controller.switching=saturation",
            "controller.boundary_layer=0.5",
        ],
    )
    roll = compute_bounds(design).axis("roll")
    switching = roll.switching
    assert switching.active and switching.initial_state_inside_transient
    b_e = roll.observer.exact.error
    # saturated law inside the layer: |z2| ≤ b_e w/(β − α1 w), |z1| ≤ that/α1
    expected = b_e * 0.5 / (20.0 - 5.0 * 0.5) / 5.0
    assert roll.attitude_bound == pytest.approx(expected, rel=1e-12)
    assert "region of attraction" in roll.attitude_bound_method


def test_envelope_reaching_gimbal_lock_has_no_bound() -> None:
    design = load_design(
        "paper", ["simulation.kinematics=full", "disturbance.envelope_attitude=1.6"]
    )
    report = compute_bounds(design)
    assert report.axis("roll").observer.rate.source == "unavailable"
    assert report.to_dict()["axes"]["roll"]["exact"] is None
    prior = next(v for v in report.verdicts if v.name == "roll: a-priori bound on ζ = ḋ")
    assert prior.verdict is Verdict.NOT_EVALUATED and "no a-priori bound" in prior.reason
    assert report.verdict is not Verdict.PASS  # nothing to compare is never a pass


SMALL_QUADROTOR = (
    "vehicle.inertia=[0.0123, 0.0123, 0.0224]",
    "vehicle.rotor.motor_time_constant=0.03",
    "simulation.sample_rate=250",
    "simulation.noise.gyro=0.002",
)


def _guarantee_words(data: object) -> list[str]:
    """Every string of a JSON document that calls a figure guaranteed, without a negation."""
    found = []
    if isinstance(data, dict):
        for value in data.values():
            found += _guarantee_words(value)
    elif isinstance(data, list):
        for value in data:
            found += _guarantee_words(value)
    elif isinstance(data, str) and "guarantee" in data.lower():
        lowered = data.lower()
        negated = any(word in lowered for word in ("not guarantee", "no guarantee", "not a"))
        found += [] if negated else [data]
    return found


def test_paper_bounds_are_guaranteed(paper_report: BoundsReport) -> None:
    assert paper_report.guaranteed
    for item in paper_report.axes:
        assert item.guaranteed and item.observer.guaranteed and item.switching.guaranteed
        assert item.broken_assumptions == () == item.observer.broken_assumptions


def test_no_guaranteed_figure_under_a_broken_assumption(paper_report: BoundsReport) -> None:
    quad = compute_bounds(load_design("paper", SMALL_QUADROTOR))
    broken = ("unmodelled actuator lag", "sampling", "sensor noise")
    assert not quad.guaranteed and quad.broken_assumptions.cascade == broken
    data = json.loads(json.dumps(quad.to_dict()))
    for name, item in zip(("roll", "pitch", "yaw"), quad.axes, strict=True):
        assert not (item.guaranteed or item.observer.guaranteed or item.switching.guaranteed)
        assert not item.controller.guaranteed
        axis = data["axes"][name]
        assert axis["guaranteed"] == {"estimation": False, "attitude": False, "switching": False}
        assert axis["broken_assumptions"]["attitude"] == list(broken)
        assert axis["observer"]["guaranteed"] is False and axis["controller"]["guaranteed"] is False
    assert data["guaranteed"] is False
    # the numbers stay (estimates): the inertia does not enter the LTI bounds
    assert quad.error_bounds == paper_report.error_bounds
    assert [key for key in _guarantee_words(data) if "estimates" not in key.lower()] == []


def test_error_bounds_are_the_one_source_of_b_e(paper_report: BoundsReport) -> None:
    # b_e = bζ‖h‖₁ per axis: 2.2·0.171314, 1.4·0.171314, 0 (‖h‖₁ closed form, docs/theory.md §7)
    gain = paper_report.axis("roll").observer.exact.error_gain
    assert paper_report.error_bounds == pytest.approx((2.2 * gain, 1.4 * gain, 0.0), rel=1e-12)
    for item, bound in zip(paper_report.axes, paper_report.error_bounds, strict=True):
        assert item.switching.error_bound == bound == item.controller.error_bound
        # region of attraction (β − b_e)/α1 with the same b_e
        assert item.switching.roa_z2 == pytest.approx((1.0 - bound) / item.switching.alpha_odd)


def test_observed_assumptions_and_explicit_epsilon() -> None:
    design = load_design("paper")
    saturated = compute_bounds(design, observed=("saturation",))
    roll = saturated.axis("roll")
    # saturation breaks the cascade (the torque is not the law's) but not the observer,
    # which is fed the delivered torque
    assert roll.observer.guaranteed and not roll.guaranteed and not roll.switching.guaranteed
    mismatched = compute_bounds(design, epsilon=(0.1, 0.0, 0.0))
    assert mismatched.broken_assumptions.observer == ("inertia mismatch",)
