"""The requirements catalogue and the one verdict rule (pidob_design.design.requirements).

The rule is checked against plain comparisons written out in each case; the report's verdicts
on simulated behaviour against the runs themselves, recomputed independently
(:func:`pidob_design.sim.engine.simulate` and :func:`pidob_design.sim.paper.paper_figures`, which
integrates the same runs through ``simulate_batch``); the explorer's JavaScript rule against the
Python one under Node.js.
"""

from __future__ import annotations

import json
import math
import shutil
import subprocess
from dataclasses import fields
from pathlib import Path

import numpy as np
import pytest

from pidob_design.cli import main
from pidob_design.design import Design, load_design
from pidob_design.design.requirements import (
    BASES,
    METRIC_UNITS,
    REQUIREMENTS,
    Requirement,
    Verdict,
    combine_verdicts,
    judge,
    judge_condition,
    judge_worst,
    limit_text,
    not_applicable,
    not_evaluated,
    passes,
    requirements_of_basis,
)
from pidob_design.design.schema import Requirements

EXPLORER_MATH = (
    Path(__file__).resolve().parent.parent / "pidob_design/explorer/static/explorer_math.js"
)

SMALL_QUAD = """
name = "small-quad-test"
description = "Small quadrotor, 250 Hz loop, 30 ms motor lag unknown to the observer, gyro noise."

[vehicle]
inertia = [0.0123, 0.0123, 0.0224]
mass = 1.0
arm_length = 0.17
configuration = "x"

[vehicle.rotor]
thrust_coefficient = 0.008
torque_coefficient = 0.0013
radius = 0.12
speed_max = 1100.0
motor_time_constant = 0.03

[observer]
k1 = 40.0
k2 = 900.0

[controller]
alpha = [5.0, 8.0, 5.0, 8.0, 4.0, 6.0]

[disturbance]
model = "paper"

[simulation]
initial_attitude = [0.5, 0.5, 0.0]
initial_rates = [0.5, 0.5, 0.0]
sample_rate = 250.0
seed = 7

[simulation.noise]
gyro = 0.002

[montecarlo]
samples = 4

[requirements]
min_observer_bandwidth = 20.0
min_damping_ratio = 0.5
max_estimation_error_bound = 1.0
max_attitude_error = 5e-3
max_peak_torque = 0.6
"""


@pytest.fixture(scope="module")
def small_quad_path(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("designs") / "small-quad.toml"
    path.write_text(SMALL_QUAD, encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def small_quad(small_quad_path: Path) -> Design:
    return load_design(str(small_quad_path))


# --- the catalogue ---------------------------------------------------------------------------


def test_the_catalogue_has_one_entry_per_design_file_key() -> None:
    assert list(REQUIREMENTS) == [item.name for item in fields(Requirements)]
    for key, requirement in REQUIREMENTS.items():
        assert requirement.key == key
        assert requirement.unit == METRIC_UNITS[requirement.metric]
        # the key says the direction: max_… an upper limit, min_… a lower one
        prefix = key.split("_", 1)[0]
        assert requirement.direction == (prefix if prefix in ("max", "min") else "interval")


def test_bases_partition_the_catalogue() -> None:
    by_basis = {basis: requirements_of_basis(basis) for basis in BASES}
    assert [item.key for item in by_basis["simulation"]] == [
        "max_attitude_error",
        "max_settling_time",
        "max_peak_torque",
    ]
    assert sum(len(items) for items in by_basis.values()) == len(REQUIREMENTS)


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        pytest.param("direction", "above", "direction", id="bad-direction"),
        pytest.param("basis", "guess", "basis", id="bad-basis"),
        pytest.param("metric", "no_such_metric", "no unit", id="metric-without-unit"),
    ],
)
def test_a_malformed_requirement_is_refused(field: str, value: str, message: str) -> None:
    arguments = {
        "key": "max_x",
        "label": "x",
        "short_label": "x",
        "direction": "max",
        "basis": "analysis",
        "metric": "bandwidth",
        field: value,
    }
    with pytest.raises(ValueError, match=message):
        Requirement(**arguments)


def test_limit_text_reads_as_the_report_writes_numbers() -> None:
    assert limit_text(5e-3, "max", "rad") == "≤ 0.005\u00a0rad"
    assert limit_text(10.0, "min", "rad/s") == "≥ 10\u00a0rad/s"
    assert limit_text(0.4, "min") == "≥ 0.4"
    assert REQUIREMENTS["max_peak_torque"].limit_text(0.6) == "≤ 0.6\u00a0N·m"


# --- the rule --------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("value", "limit", "direction", "options", "verdict"),
    [
        pytest.param(4.9e-3, 5e-3, "max", {}, Verdict.PASS, id="max-below"),
        pytest.param(5e-3, 5e-3, "max", {}, Verdict.PASS, id="max-equal"),
        pytest.param(5.077e-3, 5e-3, "max", {}, Verdict.FAIL, id="max-above"),
        pytest.param(10.0, 10.0, "min", {}, Verdict.PASS, id="min-equal"),
        pytest.param(9.99, 10.0, "min", {}, Verdict.FAIL, id="min-below"),
        pytest.param(1.0, 1.0, "min", {"strict": True}, Verdict.FAIL, id="strict-equal"),
        pytest.param(1.0 + 1e-7, 1.0, "max", {"relative_tolerance": 1e-6}, Verdict.PASS, id="rtol"),
        pytest.param(1.0 + 1e-5, 1.0, "max", {"relative_tolerance": 1e-6}, Verdict.FAIL, id="out"),
        pytest.param(math.inf, 1.0, "max", {}, Verdict.FAIL, id="unbounded-fails"),
        pytest.param(math.nan, 1.0, "max", {}, Verdict.NOT_EVALUATED, id="nan"),
        pytest.param(None, 1.0, "min", {}, Verdict.NOT_EVALUATED, id="none"),
        pytest.param(0.1, (-0.2, 0.2), "interval", {}, Verdict.PASS, id="inside-interval"),
        pytest.param(0.3, (-0.2, 0.2), "interval", {}, Verdict.FAIL, id="outside-interval"),
        pytest.param((-0.5, 0.4), (-0.2, 0.2), "interval", {}, Verdict.PASS, id="covers"),
        pytest.param((-0.1, 0.4), (-0.2, 0.2), "interval", {}, Verdict.FAIL, id="short"),
    ],
)
def test_judge(
    value: object, limit: object, direction: str, options: dict, verdict: Verdict
) -> None:
    judgement = judge(value, limit, direction, **options)  # type: ignore[arg-type]
    assert judgement.verdict is verdict
    assert judgement.passed is verdict.passed
    assert judgement.reason  # every verdict says why
    json.dumps(judgement.to_dict(), allow_nan=False)


def test_margin_is_the_slack_over_the_limit() -> None:
    # max: slack = limit − value; min: slack = value − limit; margin = slack/|limit|
    upper = judge(5.077e-3, 5e-3, "max", unit="rad")
    assert upper.slack == pytest.approx(-0.077e-3, rel=1e-12)
    assert upper.margin == pytest.approx(-0.077e-3 / 5e-3, rel=1e-12)
    lower = judge(12.7, 10.0, "min")
    assert lower.slack == pytest.approx(2.7, rel=1e-12) and lower.margin == pytest.approx(0.27)
    assert judge(1.0, 0.0, "min").margin is None  # no relative margin to a zero limit
    assert upper.reason == "0.005077\u00a0rad > 0.005\u00a0rad"


def test_nothing_to_compare_is_never_a_pass() -> None:
    assert judge_worst({}, 1.0, "max").verdict is Verdict.NOT_EVALUATED
    assert combine_verdicts([]) is Verdict.NOT_EVALUATED
    assert judge(1.0, math.nan, "max").verdict is Verdict.NOT_EVALUATED
    with pytest.raises(ValueError, match="reason"):
        not_evaluated("")
    with pytest.raises(ValueError, match="reason"):
        not_applicable("")


def test_judge_worst_names_the_deciding_value() -> None:
    values = {"nominal, roll": 1.3e-3, "mismatch, pitch": 7.4e-3, "mismatch, roll": 5.1e-3}
    failing = judge_worst(values, 5e-3, "max", unit="rad")
    assert failing.verdict is Verdict.FAIL and failing.worst == "mismatch, pitch"
    assert failing.value == 7.4e-3 and failing.reason.startswith("mismatch, pitch: ")
    # a failure outweighs a missing value; a missing value outweighs passes
    assert judge_worst({"a": None, "b": 9.0}, 5.0, "max").worst == "b"
    missing = judge_worst({"a": None, "b": 1.0}, 5.0, "max", reason="diverged")
    assert missing.verdict is Verdict.NOT_EVALUATED and missing.reason == "a: diverged"
    passing = judge_worst({"a": 14.0, "b": 11.0, "c": 20.0}, 10.0, "min")
    assert passing.verdict is Verdict.PASS and passing.worst == "b"


@pytest.mark.parametrize(
    ("verdicts", "expected"),
    [
        pytest.param([Verdict.PASS, Verdict.NOT_APPLICABLE], Verdict.PASS, id="na-ignored"),
        pytest.param([Verdict.PASS, Verdict.NOT_EVALUATED], Verdict.NOT_EVALUATED, id="missing"),
        pytest.param([Verdict.NOT_EVALUATED, Verdict.FAIL], Verdict.FAIL, id="fail-wins"),
        pytest.param([Verdict.NOT_APPLICABLE], Verdict.NOT_APPLICABLE, id="all-na"),
    ],
)
def test_combine_verdicts(verdicts: list[Verdict], expected: Verdict) -> None:
    assert combine_verdicts(verdicts) is expected


def test_conditions_and_the_four_words() -> None:
    assert [item.value for item in Verdict] == [
        "pass",
        "fail",
        "not evaluated",
        "not applicable",
    ]
    assert judge_condition(True, "stable").verdict is Verdict.PASS
    assert judge_condition(False, "unstable").verdict is Verdict.FAIL
    assert judge_condition(None, "undecided").verdict is Verdict.NOT_EVALUATED


@pytest.mark.parametrize("direction", ["max", "min"])
def test_elementwise_rule_agrees_with_the_scalar_rule(direction: str) -> None:
    rng = np.random.default_rng(20240611)
    values = rng.uniform(0.0, 2.0, 200)
    values[::17] = np.nan
    values[5] = 1.0  # equality
    with np.errstate(invalid="ignore"):
        met = passes(values, 1.0, direction)
    expected = [judge(float(value), 1.0, direction).verdict is Verdict.PASS for value in values]
    assert met.tolist() == expected
    # written out: NaN never meets a limit
    reference = values <= 1.0 if direction == "max" else values >= 1.0
    assert met.tolist() == reference.tolist()


@pytest.mark.skipif(shutil.which("node") is None, reason="Node.js not installed")
def test_the_explorer_rule_is_the_same_rule() -> None:
    rng = np.random.default_rng(7)
    cases = [
        (float(value), float(limit), direction)
        for value, limit in rng.uniform(0.0, 2.0, (40, 2))
        for direction in ("max", "min")
    ]
    cases += [(1.0, 1.0, "max"), (1.0, 1.0, "min"), (None, 1.0, "max")]
    script = (
        f"require({json.dumps(str(EXPLORER_MATH))});"
        f"const cases = {json.dumps(cases)};"
        "const judge = globalThis.PidobMath.judge;"
        "console.log(JSON.stringify(cases.map(([v, l, d]) => judge(v, l, d))));"
    )
    output = subprocess.run(
        ["node", "-e", script], capture_output=True, text=True, check=True, timeout=60
    ).stdout
    expected = [judge(value, limit, direction).verdict.value for value, limit, direction in cases]
    assert json.loads(output) == expected


# --- where the verdicts are used -------------------------------------------------------------


def test_explorer_payload_carries_the_catalogue(small_quad: Design) -> None:
    from pidob_design.explorer.payload import explorer_payload
    from pidob_design.explorer.readouts import LOOP_READOUTS, OBSERVER_READOUTS

    payload = explorer_payload(small_quad)
    by_key = {item["key"]: item for item in payload["requirements"]}
    assert list(by_key) == list(small_quad.requirements.active())
    for key, item in by_key.items():
        requirement = REQUIREMENTS[key]
        assert (item["label"], item["unit"], item["direction"], item["basis"]) == (
            requirement.label,
            requirement.unit,
            requirement.direction,
            requirement.basis,
        )
    assert not by_key["max_attitude_error"]["evaluable"]  # simulation: the report decides
    assert by_key["min_damping_ratio"]["quantity"] == "zeta"
    for _, metric, *_ in (*OBSERVER_READOUTS, *LOOP_READOUTS):
        assert metric in METRIC_UNITS


def test_a_requirement_on_a_guarantee_the_design_breaks_is_not_evaluated(
    small_quad_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # The motor lag (unknown to the observer), the sampled loop and the gyro noise break the
    # assumptions of the bounds: their figures are estimates, so a requirement on the
    # guaranteed bound has nothing to be compared with; the estimate's outcome is kept.
    assert main(["bounds", str(small_quad_path), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    verdicts = {item["name"]: item for item in data["verdicts"]}
    requirement = verdicts["roll: |e| bound ≤ max_estimation_error_bound"]
    assert requirement["verdict"] == "not evaluated" and requirement["passed"] is None
    assert "unmodelled actuator lag" in requirement["reason"]
    exact = data["axes"]["roll"]["exact"]
    assert requirement["value"] == exact and exact < 1.0
    assert "the estimate would pass" in requirement["reason"]
    switching = [item for name, item in verdicts.items() if "switching" in name]
    assert switching and {item["verdict"] for item in switching} == {"not applicable"}
    assert data["verdict"] == "not evaluated" and data["passed"] is False
    assert main(["bounds", str(small_quad_path)]) == 0
    text = capsys.readouterr().out
    assert "NOT EVALUATED   roll: |e| bound ≤ max_estimation_error_bound" in text
    assert "overall: NOT EVALUATED" in text and "FAIL" not in text


def _summary_and_verification(design: Design) -> tuple[dict, dict]:
    from tests.report_support import compute_sections

    computed = compute_sections(design, ("summary", "verification"))
    return computed.results["summary"], computed.results["verification"]


def _late_errors(design: Design) -> dict[str, list[float]]:
    """max |z1| after the transient per axis of both runs, simulated here independently."""
    from pidob_design.sim.engine import mismatch_epsilon, simulate

    runs = {
        "nominal": simulate(design, baseline=False),
        "mismatch": simulate(design, epsilon=mismatch_epsilon(design), baseline=False),
    }
    return {
        name: [float(value) for value in run.metrics.max_error_after_transient]
        for name, run in runs.items()
    }


@pytest.mark.slow
def test_paper_attitude_requirement_fails_on_the_mismatch_run() -> None:
    from pidob_design.report.sections.summary import overall_verdict
    from pidob_design.sim.paper import paper_figures

    design = load_design("paper", ["montecarlo.samples=4"])
    summary, verification = _summary_and_verification(design)
    item = next(item for item in summary["requirements"] if item["id"] == "max_attitude_error")
    late = _late_errors(design)
    assert max(late["nominal"]) < 5e-3 < max(late["mismatch"])  # the kindest run passes
    worst_axis = int(np.argmax(late["mismatch"]))
    assert item["verdict"] == "fail" and item["run"].startswith("mismatch run")
    assert item["axis"] == ("roll", "pitch", "yaw")[worst_axis]
    assert item["value"] == pytest.approx(max(late["mismatch"]), rel=1e-12)
    # the same run through simulate_batch (the paper's Fig. 4 path)
    figures = paper_figures(design)
    assert item["value"] == pytest.approx(float(np.max(figures.late_error["mismatch"])), rel=1e-9)
    callout = overall_verdict(summary)
    text = str(callout.html).replace("\u00a0", " ")
    assert "Simulated attitude error after the transient fails: mismatch run" in text
    assert f"{item['value']:.4g} rad > 0.005 rad" in text
    assert callout.title == "Verdict: not acceptable as it stands"
    assert verification["mismatch"]["epsilon"] == pytest.approx(list(figures.epsilon), abs=0)
    # the Monte Carlo percentile check stays separate
    checks = {entry["id"]: entry for entry in summary["other_checks"]}
    assert "montecarlo_attitude_error_p95" in checks
    assert checks["switching_law_simulation"]["verdict"] == "not applicable"


@pytest.mark.slow
def test_small_quad_verdicts_are_honest(small_quad: Design) -> None:
    summary, verification = _summary_and_verification(small_quad)
    checks = {entry["id"]: entry for entry in summary["other_checks"]}
    within = checks["simulation_within_bounds"]
    assert within["verdict"] == "not evaluated" and within["passed"] is None
    assert "nothing to compare" in within["reason"]
    late = _late_errors(small_quad)
    requirement = next(i for i in summary["requirements"] if i["id"] == "max_attitude_error")
    worst = max(max(values) for values in late.values())
    assert requirement["value"] == pytest.approx(worst, rel=1e-12)
    expected = "fail" if worst > 5e-3 else "pass"
    assert requirement["verdict"] == expected
    # every simulation requirement is judged on both runs the design defines
    values = verification["requirement_values"]["max_peak_torque"]
    assert len(values) == 2 and any(label.startswith("mismatch run") for label in values)
    torque = next(i for i in summary["requirements"] if i["id"] == "max_peak_torque")
    peaks = [value for run in values.values() for value in run]
    assert torque["verdict"] == "pass" and torque["value"] == max(peaks)
    bound = next(i for i in summary["requirements"] if i["id"] == "max_estimation_error_bound")
    assert bound["verdict"] == "not evaluated"  # the bounds section did not run here
