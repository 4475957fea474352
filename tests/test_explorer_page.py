"""The explorer page builder, without a browser: data, escaping, the CLI and the notebook view.

The browser behaviour (live readouts against ``pidob analyze --json``, the map click, offline
loading) is in ``test_explorer_browser.py``.
"""

from __future__ import annotations

import base64
import html
import json
import re
import stat
import subprocess
import sys
from pathlib import Path

import markupsafe
import numpy as np
import pytest

import pidob_design
from pidob_design.cli import main
from pidob_design.design import load_design
from pidob_design.design.schema import AXES
from pidob_design.explorer import UPLOT_VERSION, build_explorer_page, explore, explorer_payload
from pidob_design.explorer.cockpit_payload import COCKPIT_SCRIPTS, cockpit_payload
from pidob_design.explorer.payload import MAP_POINTS, map_ranges
from pidob_design.lti.design_map import gain_grid
from pidob_design.lti.observer_analysis import controller_bandwidth
from pidob_design.lti.peak_gain import backstepping_l1_norm
from pidob_design.lti.sweep import rho_sweep

VENDOR = Path(__file__).resolve().parent.parent / "pidob_design" / "explorer" / "vendor"

HOSTILE_NAME = '</script><script>alert("name")</script> & <b>bold</b>'
HOSTILE_DESCRIPTION = "<img src=x onerror=alert(1)> \u2028 ]]> <!-- -->"


def _embedded_payload(document: str) -> dict:
    match = re.search(
        r'<script type="application/json" id="pidob-explorer-data">(.*?)</script>', document, re.S
    )
    assert match is not None
    return json.loads(match.group(1))


def _decode(encoded: str) -> np.ndarray:
    return np.frombuffer(base64.b64decode(encoded), dtype="<f4")


@pytest.fixture(scope="module")
def paper_page():
    return build_explorer_page(load_design("paper"))


@pytest.fixture(scope="module")
def hostile_design():
    return load_design(
        "paper",
        (f"name={json.dumps(HOSTILE_NAME)}", f"description={json.dumps(HOSTILE_DESCRIPTION)}"),
    )


def test_page_is_one_self_contained_document(paper_page):
    document = paper_page.html
    assert document.startswith("<!DOCTYPE html>")
    # nothing is loaded from elsewhere: no src/href attributes at all, no CSS url()
    assert not re.search(r"<(script|link|img|iframe)[^>]*\s(src|href)\s*=", document, re.I)
    assert "url(" not in document
    # data, uPlot, math, chart kit, map, charts, the cockpit's scripts, app
    assert document.count("<script") == 7 + len(COCKPIT_SCRIPTS)


def test_embedded_payload_is_the_builder_output(paper_page):
    payload = _embedded_payload(paper_page.html)
    cockpit = payload.pop("cockpit")
    assert payload == json.loads(json.dumps(explorer_payload(load_design("paper"))))
    assert cockpit == json.loads(json.dumps(cockpit_payload(load_design("paper"))))
    assert payload["gains"]["k1"] == [10.0, 10.0, 10.0]
    assert payload["gains"]["k2"] == [100.0, 100.0, 100.0]
    assert payload["linked"] is True
    keys = [item["key"] for item in payload["requirements"]]
    assert keys == list(load_design("paper").requirements.active())


def test_user_text_is_escaped(hostile_design):
    document = build_explorer_page(hostile_design).html
    assert "<img src=x" not in document
    assert "<b>bold</b>" not in document
    assert 'alert("name")</script>' not in document
    assert document.count("</script>") == 7 + len(COCKPIT_SCRIPTS)
    assert str(markupsafe.escape(HOSTILE_NAME)) in document
    payload = _embedded_payload(document)
    assert payload["design"]["name"] == HOSTILE_NAME
    assert payload["design"]["description"] == HOSTILE_DESCRIPTION
    # the candidates' file template carries the name as data, never in its TOML text
    assert payload["cockpit"]["candidate"]["name"] == HOSTILE_NAME
    assert HOSTILE_NAME not in payload["cockpit"]["candidate"]["body"]


def test_controller_data_come_from_the_lti_layer(paper_page):
    payload = _embedded_payload(paper_page.html)
    design = load_design("paper")
    for index in range(3):
        gains = design.controller.axis_gains(index)
        # reference: pidob_design.lti.observer_analysis.controller_bandwidth (docs/theory.md §8)
        assert payload["controller"]["bandwidth"][index] == pytest.approx(
            controller_bandwidth(*gains), rel=1e-15, abs=0.0
        )
        # 1/(α1(α2 − α1)): 1/15 for roll and pitch, 1/8 for yaw (docs/theory.md §8)
        assert payload["controller"]["attitude_gain"][index] == pytest.approx(
            float(backstepping_l1_norm(*gains)), rel=1e-15, abs=0.0
        )
    assert payload["controller"]["attitude_gain"][0] == pytest.approx(1 / 15, rel=1e-15, abs=0.0)


def test_map_grid_is_the_sweep_engine_grid(paper_page):
    design = load_design("paper")
    payload = _embedded_payload(paper_page.html)
    grid_data = payload["map"]
    (k1_low, k1_high), (k2_low, k2_high) = map_ranges(design)
    assert grid_data["k1_log10"] == [k1_low, k1_high]
    assert grid_data["n1"] == grid_data["n2"] == MAP_POINTS
    k1_values = np.logspace(k1_low, k1_high, MAP_POINTS)
    k2_values = np.logspace(k2_low, k2_high, MAP_POINTS)
    grid = gain_grid(k1_values, k2_values, design.requirements)
    by_metric = {
        "bandwidth": "min_observer_bandwidth",
        "ramp_error": "max_ramp_error",
        "noise_peak_gain": "max_noise_peak_gain",
        "damping_ratio": "min_damping_ratio",
    }
    assert set(grid_data["metrics"]) == set(by_metric)
    for metric, requirement in by_metric.items():
        # the page stores k2-major float32 values: entry j * n1 + i is (k1_i, k2_j)
        page_values = _decode(grid_data["metrics"][metric]).reshape(MAP_POINTS, MAP_POINTS).T
        engine = getattr(grid.metrics, metric)
        np.testing.assert_allclose(page_values, engine, rtol=2**-23, atol=0.0)
        # thresholding the stored values reproduces the engine's region, except where the
        # float32 rounding straddles the limit
        limit = getattr(design.requirements, requirement)
        sense = requirement.split("_", 1)[0]
        page_region = page_values >= limit if sense == "min" else page_values <= limit
        differs = page_region != grid.regions[requirement]
        assert np.all(np.abs(engine[differs] / limit - 1.0) < 1e-6)


@pytest.mark.parametrize("law", ["linear", "high-gain", "bandwidth"])
def test_design_loci_are_rho_sweeps(paper_page, law):
    locus = _embedded_payload(paper_page.html)["loci"][law]["roll"]
    rho = np.array(locus["rho"])
    poles = np.array(locus["poles"])
    reference = rho_sweep(law, rho, 10.0, 100.0).metrics.poles
    np.testing.assert_allclose(poles[..., 0] + 1j * poles[..., 1], reference, rtol=1e-11, atol=0)
    if law == "linear":  # the double pole ρ = 4k2⁰/k1⁰² = 4 is on the grid (docs/theory.md §6)
        assert 4.0 in locus["rho"]
    # pitch and yaw have the paper's base gains too: stored once
    loci = _embedded_payload(paper_page.html)["loci"][law]
    assert loci["pitch"] == loci["yaw"] == {"same_as": "roll"}


def test_design_without_scaling_starts_linear_at_rho_one(paper_page):
    gains = _embedded_payload(paper_page.html)["gains"]
    assert (gains["law"], gains["rho"]) == ("linear", 1.0)
    assert gains["k1_base"] == gains["k1"]


def test_scaled_design_starts_from_its_base_gains():
    design = load_design(
        "paper",
        (
            "observer.scaling.law='high-gain'",
            "observer.scaling.rho=2.0",
            "observer.scaling.k1_base=[5.0, 5.0, 4.0]",
            "observer.scaling.k2_base=[25.0, 25.0, 16.0]",
        ),
    )
    payload = explorer_payload(design)
    assert payload["gains"]["law"] == "high-gain"
    assert payload["gains"]["rho"] == 2.0
    assert payload["gains"]["k1_base"] == [5.0, 5.0, 4.0]
    assert payload["gains"]["k1"] == [10.0, 10.0, 8.0]  # ρ k1⁰
    assert payload["gains"]["k2"] == [100.0, 100.0, 64.0]  # ρ² k2⁰
    assert payload["linked"] is False


def test_notebook_view_embeds_the_escaped_page(paper_page):
    view = paper_page._repr_html_()
    match = re.fullmatch(r'<iframe title="[^"]*" srcdoc="([^"]*)" [^>]*></iframe>', view)
    assert match is not None
    assert "<" not in match.group(1)
    assert html.unescape(match.group(1)) == paper_page.html


def test_explore_accepts_names_and_designs():
    page = explore("paper", ("observer.k1=20",))
    assert _embedded_payload(page.html)["gains"]["k1"] == [20.0, 20.0, 20.0]
    assert explore(load_design("paper")).html == build_explorer_page(load_design("paper")).html


def test_package_root_imports_the_explorer_lazily():
    code = (
        "import sys, pidob_design\n"
        "print('pidob_design.explorer' in sys.modules, 'jinja2' in sys.modules)"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True
    )
    assert result.stdout.split() == ["False", "False"]
    assert pidob_design.explore is explore


def test_cli_writes_the_page(tmp_path, capsys):
    target = tmp_path / "out" / "paper.html"
    assert main(["explore", "paper", "--set", "observer.k2=400", "--out", str(target)]) == 0
    assert capsys.readouterr().out.strip() == f"wrote {target}"
    assert _embedded_payload(target.read_text(encoding="utf-8"))["gains"]["k2"] == [400.0] * 3
    assert stat.S_IMODE(target.stat().st_mode) == 0o644  # a page to share, not a private file


def test_cli_default_file_name(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["explore"]) == 0
    assert (tmp_path / "paper-explorer.html").is_file()
    assert "paper-explorer.html" in capsys.readouterr().out


def test_cli_refuses_a_folder(tmp_path, capsys):
    assert main(["explore", "paper", "--out", str(tmp_path)]) == 2
    error = capsys.readouterr().err
    assert error.startswith("error: --out:") and error.count("\n") == 1


def test_vendored_uplot_is_recorded():
    license_text = (VENDOR / "LICENSE").read_text(encoding="utf-8")
    assert "The MIT License (MIT)" in license_text and "Leon Sorokin" in license_text
    header = (VENDOR / "uPlot.iife.min.js").read_text(encoding="utf-8")[:80]
    assert f"(v{UPLOT_VERSION})" in header
    readme = (VENDOR / "README.md").read_text(encoding="utf-8")
    assert f"uplot@{UPLOT_VERSION}" in readme and "MIT" in readme


def test_every_axis_has_its_inputs_and_readouts(paper_page):
    document = paper_page.html
    for axis in AXES:
        for quantity in ("k1", "k2"):
            for role in ("slider", "number"):
                assert (
                    f'data-quantity="{quantity}" data-axis="{axis}" data-role="{role}"' in document
                )
        for quantity in ("b_zeta",):
            assert f'data-quantity="{quantity}" data-axis="{axis}"' in document
        for readout in (
            "wn",
            "zeta",
            "bandwidth",
            "ramp_error",
            "noise_peak_gain",
            "error_bound",
            "poles",
        ):
            assert f'<td data-quantity="{readout}" data-axis="{axis}">' in document
    for quantity in ("rho", "ts"):
        assert f'data-quantity="{quantity}" data-role="number"' in document
    assert 'data-quantity="law"' in document
