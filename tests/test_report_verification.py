"""The report's Monte Carlo tables and envelope figure on a design whose samples diverge."""

from __future__ import annotations

import copy
import re
from pathlib import Path

import numpy as np
import pytest

from pidob_design.design import load_design
from pidob_design.report import results as results_io
from pidob_design.report.context import RenderContext
from pidob_design.report.render import Document, render_html
from pidob_design.report.sections import SectionInputs, verification
from pidob_design.report.verification_figures import _survivor_limits, verification_figures

SMALL_QUADROTOR = Path(__file__).resolve().parent / "fixtures" / "small_quadrotor.toml"
# the stiff observer on the negative half of the mismatch interval: few samples, some diverge
DIVERGING = [
    "observer.k1=128",
    "observer.k2=6400",
    "montecarlo.samples=10",
    "mismatch.interval=[-0.2, -0.1]",
]


def _rendered(results, artifacts):
    figures = {figure.key: figure for figure in verification_figures(results, artifacts)}
    rendered = verification.render(results, RenderContext(figures))
    return figures, render_html(Document("t", "t", "", [rendered])).replace("\u00a0", " ")


@pytest.fixture(scope="module")
def computed():
    design = load_design(SMALL_QUADROTOR, DIVERGING)
    outcome = verification.compute(SectionInputs(design))
    document = {"design": {"parameters": design.to_dict()}, "verification": outcome.results}
    return results_io.loads(results_io.dumps(document)), outcome.artifacts


@pytest.fixture(scope="module")
def section(computed):
    results, artifacts = computed
    figures, html = _rendered(results, artifacts)
    return results["verification"], artifacts, figures, html


@pytest.mark.slow
def test_divergence_in_the_design_interval_is_a_failing_check(section):
    data, artifacts, _, _ = section
    montecarlo = data["montecarlo"]
    assert montecarlo["diverged_count"] > 0
    check = next(item for item in data["checks"] if item["id"] == "montecarlo_no_divergence")
    assert check["verdict"] == "fail"
    for entry in montecarlo["divergence"]:
        assert f"sample {entry['sample']} {entry['cause']}" in check["reason"]
    # the 95th-percentile requirement is judged over the survivors only
    late = np.asarray(artifacts.montecarlo.metrics.max_error_after_transient)
    survivors = late[~artifacts.montecarlo.diverged]
    np.testing.assert_allclose(
        max(
            montecarlo["axes"][axis]["max_error_after_transient"]["p95"]
            for axis in ("roll", "pitch")
        ),
        np.percentile(survivors, 95, axis=0)[:2].max(),
        rtol=1e-15,
    )


@pytest.mark.slow
def test_the_table_and_the_text_put_the_divergence_beside_the_statistics(section):
    data, _, _, html = section
    design, wide = data["montecarlo"], data["montecarlo_envelope"]
    assert re.search(r"<th[^>]*>Diverged</th>", html)
    cells = re.findall(r"<td[^>]*>(\d+) of 10</td>", html)
    assert cells == [str(design["diverged_count"])] * 3 + [str(wide["diverged_count"])] * 3
    assert "over the samples that did not diverge" in html
    for entry in design["divergence"]:
        assert f"sample {entry['sample']} at t = " in html


@pytest.mark.slow
def test_the_envelope_figure_counts_diverged_runs_and_is_scaled_by_the_survivors(section):
    data, artifacts, figures, _ = section
    caption = figures["verification-montecarlo"].caption
    count = data["montecarlo"]["diverged_count"]
    assert f"design interval: {count} of 10 diverged" in caption
    envelopes = (artifacts.montecarlo.attitude_envelope, artifacts.envelope.attitude_envelope)
    low, high = _survivor_limits(*envelopes)
    finite = np.concatenate([item[np.isfinite(item)] for item in envelopes])
    # 5 % margins around the survivors' extremes, inside the ±90° envelope the rest left
    np.testing.assert_allclose(
        (low, high),
        (finite.min() - 0.05 * np.ptp(finite), finite.max() + 0.05 * np.ptp(finite)),
        rtol=1e-12,
    )
    assert -np.pi / 2 < finite.min() and finite.max() < np.pi / 2


@pytest.mark.slow
def test_a_design_of_ones_own_does_not_name_the_paper_figures(computed, section):
    # the small quadrotor asks for no paper section ([report] sections = [])
    results, _ = computed
    assert results["design"]["parameters"]["report"]["sections"] == []
    _, _, figures, html = section
    for key in ("verification-fig3", "verification-fig4"):
        assert "paper" not in figures[key].caption, key
        assert "Fig." not in figures[key].caption, key
    assert "Fig. 3" not in html and "Fig. 4" not in html
    assert "This design&#39;s scenario" in html and "section IV.C" not in html


@pytest.mark.slow
@pytest.mark.parametrize("sections", [["audit", "typos", "scaling"], ["typos"]], ids=str)
def test_a_design_with_the_paper_sections_names_the_paper_figures(computed, sections):
    results, artifacts = computed
    paper_facing = copy.deepcopy(results)
    paper_facing["design"]["parameters"]["report"]["sections"] = sections
    figures, html = _rendered(paper_facing, artifacts)
    assert figures["verification-fig3"].caption.count("(as the paper's Fig. 3)") == 1
    assert figures["verification-fig4"].caption.count("(as the paper's Fig. 4)") == 1
    assert "Disturbance estimation (the paper&#39;s Fig. 3)" in html
    assert "The paper&#39;s section IV.C scenario" in html


def test_survivor_limits_of_no_survivor_are_none():
    assert _survivor_limits(np.full((5, 4, 3), np.nan)) is None
    assert _survivor_limits(np.array([[1.0, np.nan]])) == (0.95, 1.05)


@pytest.mark.slow
def test_the_envelope_caption_names_the_worst_sample(section):
    """Reference: the Monte Carlo result's own worst case (largest late error of a survivor)."""
    _, artifacts, figures, html = section
    worst = artifacts.montecarlo.worst
    late = np.asarray(artifacts.montecarlo.metrics.max_error_after_transient)
    survivors = ~np.asarray(artifacts.montecarlo.diverged)
    assert worst.max_error_after_transient == late[survivors].max()
    caption = figures["verification-montecarlo"].caption.replace("\u00a0", " ")
    assert f"worst sample (sample {worst.sample}, late |error| " in caption
    assert f"is on the {worst.axis} axis" in caption
    assert f"worst sample (sample {worst.sample}, late |error| " in html
