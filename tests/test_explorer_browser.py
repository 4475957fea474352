"""The explorer page in headless Chromium: live readouts against ``pidob analyze --json``.

One browser for the whole module. The reference numbers come from the command line
(``python -m pidob_design analyze --set observer.k1=[...] --json``), started in the background
before the browser so that both overlap; clicks whose gains are only known afterwards are
checked against the same engine in-process (:func:`pidob_design.lti.analyze_observer`, which
the command wraps).
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import control
import numpy as np
import playwright.sync_api as playwright_api
import pytest
import scipy.signal

from pidob_design.design import load_design, scaled_gains
from pidob_design.design.requirements import REQUIREMENTS, Verdict, judge
from pidob_design.explorer import build_explorer_page
from pidob_design.lti.observer_analysis import analyze_observer
from pidob_design.lti.observer_metrics import evaluate_gains
from pidob_design.lti.peak_gain import backstepping_l1_norm

pytestmark = pytest.mark.browser

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
RTOL = 1e-9  # the page promises 1e-6 relative; the closed forms agree far closer
# Poles are compared at 1e-6 relative to |λ|: near the double root at ζ = 1 two
# correct implementations differ by about √ε·|λ| ≈ 1e-8·|λ| (a coefficient change δ moves a
# double root by √δ), and a slider position 10^x differs from the gain by an ulp.
POLE_RTOL = 1e-6
TS = 0.004  # s, the sample period set on the page and passed to `pidob analyze --ts`
B_ZETA = 2.5  # rad/s³, set on the page for the error bound


def _gain_pairs() -> list[tuple[str, float, float]]:
    """Seeded gain pairs: ζ = 1 exactly, a lightly damped one, and four log-uniform draws."""
    rng = np.random.default_rng(20240608)
    pairs = [("critically-damped", 20.0, 100.0), ("lightly-damped", 1.0, 100.0)]
    for index in range(4):
        k1 = float(10.0 ** rng.uniform(0.0, 2.0))
        zeta = float(10.0 ** rng.uniform(-1.0, 0.3))
        pairs.append((f"random-{index}", k1, (k1 / (2.0 * zeta)) ** 2))
    return pairs


GAIN_PAIRS = _gain_pairs()


def _analyze_command(pairs: list[tuple[str, float, float]]) -> list[str]:
    k1 = ", ".join(repr(k1) for _, k1, _ in pairs)
    k2 = ", ".join(repr(k2) for _, _, k2 in pairs)
    return [
        sys.executable,
        "-m",
        "pidob_design",
        "analyze",
        "paper",
        "--set",
        f"observer.k1=[{k1}]",
        "--set",
        f"observer.k2=[{k2}]",
        "--ts",
        repr(TS),
        "--json",
    ]


@pytest.fixture(scope="module")
def cli_references():
    """Start `pidob analyze --json` for the six pairs (three axes per run) in the background."""
    batches = [GAIN_PAIRS[:3], GAIN_PAIRS[3:]]
    processes = [
        subprocess.Popen(
            _analyze_command(batch), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
        )
        for batch in batches
    ]
    cache: dict[str, tuple[str, dict]] = {}

    def reference(name: str) -> tuple[str, dict]:
        """(axis the pair was analysed on, that axis of the JSON)."""
        if not cache:
            for batch, process in zip(batches, processes, strict=True):
                out, err = process.communicate(timeout=300)
                assert process.returncode == 0, err
                axes = json.loads(out)["axes"]
                for (label, _, _), axis in zip(batch, ("roll", "pitch", "yaw"), strict=True):
                    cache[label] = (axis, axes[axis])
        return cache[name]

    yield reference
    for process in processes:
        if process.poll() is None:
            process.kill()


@dataclass
class Session:
    page: object
    requests: list[str] = field(default_factory=list)
    failed: list[str] = field(default_factory=list)
    console: list[tuple[str, str]] = field(default_factory=list)
    console_at_load: list[tuple[str, str]] = field(default_factory=list)


@pytest.fixture(scope="module")
def page_file(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("explorer") / "paper-explorer.html"
    build_explorer_page(load_design("paper")).write(path)
    return path


@pytest.fixture(scope="module")
def session(cli_references, page_file):
    with playwright_api.sync_playwright() as playwright:
        browser = playwright.chromium.launch(
            executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS
        )
        context = browser.new_context(viewport={"width": 1600, "height": 1000})
        result = Session(page=None)

        def route(handle):
            url = handle.request.url
            if url.startswith("file://"):
                handle.continue_()
            else:
                handle.abort()

        context.route("**/*", route)
        page = context.new_page()
        page.set_default_timeout(10000)
        result.page = page
        page.on("request", lambda request: result.requests.append(request.url))
        page.on("requestfailed", lambda request: result.failed.append(request.url))
        page.on("console", lambda message: result.console.append((message.type, message.text)))
        page.on("pageerror", lambda error: result.console.append(("pageerror", str(error))))
        page.goto(page_file.as_uri())
        page.wait_for_selector("body[data-ready='true']", timeout=15000)
        page.wait_for_timeout(200)
        result.console_at_load = list(result.console)
        yield result
        context.close()
        browser.close()


def _reload(page) -> None:
    page.reload()
    page.wait_for_selector("body[data-ready='true']", timeout=15000)


def _set_slider(page, quantity: str, value: float, axis: str | None = None) -> None:
    """Move a log slider as a drag does: set its value (log10) and fire ``input``."""
    selector = f'input[data-quantity="{quantity}"][data-role="slider"]'
    if axis is not None:
        selector += f'[data-axis="{axis}"]'
    page.eval_on_selector(
        selector,
        "(el, v) => { el.value = String(v); el.dispatchEvent(new Event('input', {bubbles: 1})) }",
        math.log10(value),
    )


def _fill_number(page, quantity: str, value: float, axis: str | None = None) -> None:
    selector = f'input[data-quantity="{quantity}"][data-role="number"]'
    if axis is not None:
        selector += f'[data-axis="{axis}"]'
    page.fill(selector, repr(value))


def _readouts(page, axis: str) -> dict:
    """Every readout cell of ``axis`` as {quantity: full-precision value}."""
    return page.evaluate(
        """(axis) => {
            const result = {};
            const cells = document.querySelectorAll(`td[data-quantity][data-axis="${axis}"]`);
            for (const cell of cells) {
                if (cell.dataset.quantity !== "requirement") {
                    result[cell.dataset.quantity] = JSON.parse(cell.dataset.value);
                }
            }
            const euler = document.querySelector(
                `td[data-quantity="discrete_stable"][data-axis="${axis}"]`);
            result.euler_spectral_radius = JSON.parse(euler.dataset.spectralRadius);
            return result;
        }""",
        axis,
    )


def _verdicts(page, axis: str) -> dict[str, str]:
    return page.evaluate(
        """(axis) => Object.fromEntries(Array.from(document.querySelectorAll(
            `td[data-quantity="requirement"][data-axis="${axis}"]`)).map(
            (cell) => [cell.dataset.requirement, cell.dataset.pass]))""",
        axis,
    )


def _assert_poles_equal(page_poles, reference_poles) -> None:
    page_values = np.sort_complex(np.array([complex(re, im) for re, im in page_poles]))
    reference = np.sort_complex(np.array([complex(re, im) for re, im in reference_poles]))
    scale = np.max(np.abs(reference))
    np.testing.assert_allclose(page_values, reference, rtol=0.0, atol=POLE_RTOL * scale)


SCALAR_READOUTS = (
    "wn",
    "zeta",
    "bandwidth",
    "rejection_bandwidth",
    "ramp_error",
    "noise_peak_gain",
    "noise_peak_frequency",
    "peak_gain_zeta_to_e",
    "settling_time",
    "separation_ratio",
)


def _assert_matches_analysis(readouts: dict, reference: dict, b_zeta: float, axis: int) -> None:
    """Compare one axis's readouts with one axis of `pidob analyze --json` (or its to_dict)."""
    _assert_poles_equal(readouts["poles"], reference["poles"])
    for quantity in SCALAR_READOUTS:
        assert readouts[quantity] == pytest.approx(reference[quantity], rel=RTOL, abs=0.0), quantity
    # exact bound bζ‖h‖₁ (docs/theory.md §7) and the cascade bound through ‖e → z1‖₁ (§8)
    bound = b_zeta * reference["peak_gain_zeta_to_e"]
    assert readouts["error_bound"] == pytest.approx(bound, rel=RTOL, abs=0.0)
    gains = load_design("paper").controller.axis_gains(axis)
    attitude = bound * float(backstepping_l1_norm(*gains))
    assert readouts["attitude_bound"] == pytest.approx(attitude, rel=RTOL, abs=0.0)
    euler = reference["discrete"]["euler"]
    assert readouts["euler_spectral_radius"] == pytest.approx(
        euler["spectral_radius"], rel=RTOL, abs=0.0
    )
    assert readouts["euler_max_period"] == pytest.approx(
        euler["largest_stable_ts"], rel=RTOL, abs=0.0
    )
    assert readouts["discrete_stable"] is euler["stable"]


def _assert_verdicts(page, axis_name: str, reference: dict) -> None:
    """Each requirement's verdict follows the catalogue's rule applied to the reference."""
    requirements = load_design("paper").requirements
    quantities = {
        "min_observer_bandwidth": "bandwidth",
        "max_ramp_error": "ramp_error",
        "max_noise_peak_gain": "noise_peak_gain",
        "min_damping_ratio": "zeta",
    }
    verdicts = _verdicts(page, axis_name)
    for name, quantity in quantities.items():
        limit = getattr(requirements, name)
        expected = judge(reference[quantity], limit, REQUIREMENTS[name].direction).verdict
        assert verdicts[name] == expected.value, name
    # the simulation requirement is judged by the page's closed-loop runs, against the engine
    # in tests/test_explorer_cockpit_browser.py; here it has one of the catalogue's verdicts
    assert verdicts["max_attitude_error"] in {item.value for item in Verdict}


def test_clean_load(session):
    problems = [
        item for item in session.console_at_load if item[0] in ("error", "warning", "pageerror")
    ]
    assert problems == []
    assert session.page.title() == "k1/k2 explorer · paper"


def test_offline_no_request_beyond_file(session):
    assert session.requests, "the page load was not observed"
    assert all(url.startswith("file://") for url in session.requests), session.requests
    assert session.failed == []


def test_initial_readouts_are_the_paper_values(session):
    readouts = _readouts(session.page, "roll")
    # docs/theory.md §3, §4, §7: −5 ± 8.660j, ωn = 10, ζ = 0.5, bandwidth 12.7119, ‖h‖₁ ≈ 0.1713
    _assert_poles_equal(readouts["poles"], [[-5.0, 75.0**0.5], [-5.0, -(75.0**0.5)]])
    assert readouts["wn"] == pytest.approx(10.0, rel=1e-15, abs=0.0)
    assert readouts["zeta"] == pytest.approx(0.5, rel=1e-15, abs=0.0)
    assert readouts["bandwidth"] == pytest.approx(12.7119, rel=0.0, abs=5e-5)
    assert readouts["peak_gain_zeta_to_e"] == pytest.approx(0.1713, rel=0.0, abs=5e-5)
    assert readouts["ramp_error"] == pytest.approx(0.1, rel=1e-15, abs=0.0)
    assert readouts["noise_peak_gain"] == pytest.approx(10.0, rel=1e-15, abs=0.0)


@pytest.mark.parametrize(("label", "k1", "k2"), GAIN_PAIRS, ids=[pair[0] for pair in GAIN_PAIRS])
def test_slider_readouts_match_pidob_analyze(session, cli_references, label, k1, k2):
    page = session.page
    _fill_number(page, "ts", TS)
    for axis in ("roll", "pitch", "yaw"):
        _fill_number(page, "b_zeta", B_ZETA, axis)
    assert page.is_checked("#link-axes")
    _set_slider(page, "k1", k1, "roll")
    _set_slider(page, "k2", k2, "roll")
    # the reference ran on one axis (its controller sets the separation ratio): check that one
    reference_axis, reference = cli_references(label)
    for index, axis in enumerate(("roll", "pitch", "yaw")):  # linked: every axis follows roll
        readouts = _readouts(page, axis)
        assert readouts["gain_k1"] == pytest.approx(k1, rel=1e-13, abs=0.0)
        assert readouts["gain_k2"] == pytest.approx(k2, rel=1e-13, abs=0.0)
        if axis == reference_axis:
            _assert_matches_analysis(readouts, reference, B_ZETA, index)
            _assert_verdicts(page, axis, reference)


def test_per_axis_number_inputs_match_pidob_analyze(session, cli_references):
    page = session.page
    _reload(page)
    page.uncheck("#link-axes")
    _fill_number(page, "ts", TS)
    for (_, k1, k2), axis in zip(GAIN_PAIRS[:3], ("roll", "pitch", "yaw"), strict=True):
        _fill_number(page, "b_zeta", B_ZETA, axis)
        _fill_number(page, "k1", k1, axis)
        _fill_number(page, "k2", k2, axis)
    for index, ((label, k1, k2), axis) in enumerate(
        zip(GAIN_PAIRS[:3], ("roll", "pitch", "yaw"), strict=True)
    ):
        readouts = _readouts(page, axis)
        assert (readouts["gain_k1"], readouts["gain_k2"]) == (k1, k2)
        reference_axis, reference = cli_references(label)
        assert reference_axis == axis
        _assert_matches_analysis(readouts, reference, B_ZETA, index)


def test_a_real_slider_drag_updates_the_readouts(session):
    page = session.page
    _reload(page)
    slider = page.locator('input[data-quantity="k2"][data-role="slider"][data-axis="roll"]')
    box = slider.bounding_box()
    page.mouse.click(box["x"] + 0.8 * box["width"], box["y"] + box["height"] / 2)
    position = float(slider.input_value())
    readouts = _readouts(page, "roll")
    assert readouts["gain_k2"] == pytest.approx(10.0**position, rel=1e-12, abs=0.0)
    assert readouts["gain_k2"] > 1000.0  # moved right from k2 = 100
    reference = analyze_observer(10.0, readouts["gain_k2"]).to_dict()["axes"]["roll"]
    for quantity in SCALAR_READOUTS[:-1]:
        assert readouts[quantity] == pytest.approx(reference[quantity], rel=RTOL, abs=0.0)


@pytest.mark.parametrize(
    ("law", "rho"), [("linear", 3.0), ("high-gain", 2.0), ("bandwidth", 0.5)], ids=str
)
def test_scaling_law_gives_the_laws_module_gains(session, law, rho):
    page = session.page
    _reload(page)
    page.select_option('select[data-quantity="law"]', law)
    _fill_number(page, "rho", rho)
    readouts = _readouts(page, "yaw")
    # reference: pidob_design.design.laws.scaled_gains (paper eq. 5 and docs/theory.md §6)
    k1, k2 = scaled_gains(law, rho, 10.0, 100.0)
    assert readouts["gain_k1"] == pytest.approx(float(k1), rel=1e-15, abs=0.0)
    assert readouts["gain_k2"] == pytest.approx(float(k2), rel=1e-15, abs=0.0)
    reference = analyze_observer(float(k1), float(k2)).to_dict()["axes"]["yaw"]
    for quantity in SCALAR_READOUTS[:-1]:
        assert readouts[quantity] == pytest.approx(reference[quantity], rel=RTOL, abs=0.0)


def test_javascript_locus_matches_the_engine_locus(session):
    """The live ρ-locus (JS laws + JS poles) against the embedded rho_sweep poles."""
    worst = session.page.evaluate(
        """() => {
            const M = window.PidobMath;
            const data = window.PidobExplorer.data;
            const order = (a, b) => a[0] - b[0] || a[1] - b[1];
            let worst = 0;
            for (const [law, axes] of Object.entries(data.loci)) {
                for (const [axis, entry] of Object.entries(axes)) {
                    const index = data.axes.indexOf(axis);
                    const locus = entry.same_as ? axes[entry.same_as] : entry;
                    locus.rho.forEach((rho, i) => {
                        const [k1, k2] = M.scaledGains(
                            law, rho, data.gains.k1_base[index], data.gains.k2_base[index]);
                        const js = M.observerPoles(k1, k2).sort(order);
                        const engine = locus.poles[i].slice().sort(order);
                        const scale = Math.max(...engine.map(([re, im]) => Math.hypot(re, im)));
                        js.forEach(([re, im], j) => {
                            const gap = Math.hypot(re - engine[j][0], im - engine[j][1]);
                            worst = Math.max(worst, gap / scale);
                        });
                    });
                }
            }
            return worst;
        }"""
    )
    # the bandwidth law keeps a double pole and the linear locus passes one (see POLE_RTOL)
    assert worst < POLE_RTOL


def _wide_gain_set() -> tuple[np.ndarray, np.ndarray]:
    """Seeded gains over 1e-6…1e6 with ζ from 1e-3 to 1e2, plus ζ = 1 exactly."""
    rng = np.random.default_rng(7)
    wn = 10.0 ** rng.uniform(-3.0, 3.0, 200)
    zeta = 10.0 ** rng.uniform(-3.0, 2.0, 200)
    k1 = np.concatenate([2.0 * zeta * wn, [2.0, 20.0, 2e-3, 2e3]])
    k2 = np.concatenate([wn * wn, [1.0, 100.0, 1e-6, 1e6]])  # the last four: ζ = 1 exactly
    return k1, k2


def test_javascript_closed_forms_match_the_engine_over_a_wide_range(session):
    """PidobMath.analyseAxis against the vectorised engine (what `pidob analyze` evaluates)."""
    k1, k2 = _wide_gain_set()
    page_results = session.page.evaluate(
        """([k1, k2]) => k1.map((value, i) => window.PidobMath.analyseAxis(
            value, k2[i], {ts: 1e-3, bZeta: 1, controllerBandwidth: 2.0}))""",
        [k1.tolist(), k2.tolist()],
    )
    engine = evaluate_gains(k1, k2)
    names = {
        "wn": "natural_frequency",
        "zeta": "damping_ratio",
        "bandwidth": "bandwidth",
        "rejection_bandwidth": "rejection_bandwidth",
        "ramp_error": "ramp_error",
        "noise_peak_gain": "noise_peak_gain",
        "noise_peak_frequency": "noise_peak_frequency",
        "peak_gain_zeta_to_e": "peak_gain_zeta_to_e",
        "settling_time": "settling_time",
        "euler_max_period": "euler_stability_limit",
    }
    for page_name, engine_name in names.items():
        values = np.array([result[page_name] for result in page_results], dtype=float)
        np.testing.assert_allclose(
            values, getattr(engine, engine_name), rtol=RTOL, atol=0.0, err_msg=page_name
        )
    for result, reference in zip(page_results, engine.poles, strict=True):
        _assert_poles_equal(result["poles"], [[pole.real, pole.imag] for pole in reference])


def test_javascript_responses_match_python_control(session):
    """Bode magnitudes and the step and ramp responses drawn by the page, for ζ < 1, = 1, > 1."""
    times = np.linspace(0.0, 3.0, 3001)
    omega = np.logspace(-2, 3, 41)
    for k1, k2 in ((4.0, 100.0), (20.0, 100.0), (60.0, 100.0)):
        page = session.page.evaluate(
            """([k1, k2, t, w]) => { const M = window.PidobMath; return {
                step: M.stepResponse(k1, k2, t), ramp: M.rampResponse(k1, k2, t),
                d: w.map((x) => M.disturbanceToEstimateMagnitude(k1, k2, x)),
                n: w.map((x) => M.noiseToEstimateMagnitude(k1, k2, x)) }; }""",
            [k1, k2, times.tolist(), omega.tolist()],
        )
        d_to_dhat = control.tf([k2], [1.0, k1, k2])
        noise_to_dhat = control.tf([k2, 0.0], [1.0, k1, k2])
        # python-control: exact (ZOH) for the step input, exact (FOH) for the ramp input
        step = control.forced_response(d_to_dhat, times, np.ones_like(times)).outputs
        ramp = scipy.signal.lsim((d_to_dhat.num[0][0], d_to_dhat.den[0][0]), times, times)[1]
        np.testing.assert_allclose(page["step"], step, rtol=0.0, atol=1e-9)
        np.testing.assert_allclose(page["ramp"], ramp, rtol=0.0, atol=1e-9)
        magnitude_d = np.abs(d_to_dhat(1j * omega))
        magnitude_n = np.abs(noise_to_dhat(1j * omega))
        np.testing.assert_allclose(page["d"], magnitude_d, rtol=1e-12, atol=0.0)
        np.testing.assert_allclose(page["n"], magnitude_n, rtol=1e-12, atol=0.0)


def _map_over(page):
    return page.locator('[data-chart="map"] .u-over')


def _click_map(page, fx: float, fy: float) -> tuple[float, float]:
    """Click the map at a fraction of its plot area; return the (k1, k2) the click chose.

    The page records the gains it read off the real click event; they must lie within two
    pixels of the requested point.
    """
    over = _map_over(page)
    box = over.bounding_box()
    x, y = fx * box["width"], fy * box["height"]
    near = page.evaluate(
        """([x, y]) => { const u = PidobCharts.charts().map;
            return [[u.posToVal(x - 2, 'x'), u.posToVal(x + 2, 'x')],
                    [u.posToVal(y + 2, 'y'), u.posToVal(y - 2, 'y')]]; }""",
        [x, y],
    )
    over.click(position={"x": x, "y": y})
    root = page.locator('[data-chart="map"] .uplot')
    k1 = float(root.get_attribute("data-click-k1"))
    k2 = float(root.get_attribute("data-click-k2"))
    assert near[0][0] < k1 < near[0][1] and near[1][0] < k2 < near[1][1]
    return k1, k2


def test_clicking_the_map_sets_the_gains(session):
    page = session.page
    _reload(page)
    before = _readouts(page, "roll")
    k1, k2 = _click_map(page, 0.3, 0.35)
    for axis in ("roll", "pitch", "yaw"):  # linked
        readouts = _readouts(page, axis)
        assert readouts["gain_k1"] == pytest.approx(k1, rel=1e-12, abs=0.0)
        assert readouts["gain_k2"] == pytest.approx(k2, rel=1e-12, abs=0.0)
    readouts = _readouts(page, "roll")
    assert not math.isclose(readouts["gain_k1"], before["gain_k1"], rel_tol=1e-3)
    assert not math.isclose(readouts["gain_k2"], before["gain_k2"], rel_tol=1e-3)
    reference = analyze_observer(k1, k2, controller=load_design("paper").controller)
    _assert_poles_equal(readouts["poles"], reference.to_dict()["axes"]["roll"]["poles"])
    for quantity in SCALAR_READOUTS:
        assert readouts[quantity] == pytest.approx(
            reference.to_dict()["axes"]["roll"][quantity], rel=RTOL, abs=0.0
        )
    marker = page.locator('[data-chart="map"] .uplot')
    assert float(marker.get_attribute("data-current-k1")) == pytest.approx(k1, rel=1e-12, abs=0)
    sliders = float(
        page.input_value('input[data-quantity="k2"][data-role="slider"][data-axis="yaw"]')
    )
    assert 10.0**sliders == pytest.approx(k2, rel=1e-9, abs=0.0)


def test_clicking_the_map_under_a_scaling_law_keeps_rho(session):
    page = session.page
    _reload(page)
    page.select_option('select[data-quantity="law"]', "high-gain")
    _fill_number(page, "rho", 2.0)
    page.uncheck("#link-axes")
    page.click('button[data-quantity="plot_axis"][data-axis="pitch"]')
    k1, k2 = _click_map(page, 0.6, 0.5)
    pitch = _readouts(page, "pitch")
    assert pitch["gain_k1"] == pytest.approx(k1, rel=1e-12, abs=0.0)
    assert pitch["gain_k2"] == pytest.approx(k2, rel=1e-12, abs=0.0)
    roll = _readouts(page, "roll")  # unlinked: roll keeps ρ·k1⁰ = 20, ρ²·k2⁰ = 400
    assert (roll["gain_k1"], roll["gain_k2"]) == (20.0, 400.0)
    assert page.input_value('input[data-quantity="rho"][data-role="number"]') == "2"
    base_k2 = float(
        page.input_value('input[data-quantity="k2"][data-role="number"][data-axis="pitch"]')
    )
    assert base_k2 == pytest.approx(k2 / 4.0, rel=1e-5, abs=0.0)  # the field shows 6 digits


def _load_block(tmp_path: Path, block: str):
    path = tmp_path / "from-explorer.toml"
    path.write_text(f'preset = "paper"\nname = "from explorer"\n\n{block}', encoding="utf-8")
    return load_design(path)


def test_design_block_round_trips_through_the_loader(session, tmp_path):
    page = session.page
    _reload(page)
    page.uncheck("#link-axes")
    gains = {"roll": (7.25, 60.5), "pitch": (12.0, 150.0), "yaw": (3.5, 9.0)}
    for axis, (k1, k2) in gains.items():
        _fill_number(page, "k1", k1, axis)
        _fill_number(page, "k2", k2, axis)
    page.click('button[data-action="copy-toml"]')
    page.wait_for_selector("#copy-status[data-copied='true']")
    block = page.text_content('pre[data-quantity="toml_block"]')
    assert "[observer.scaling]" not in block
    tomllib.loads(block)
    design = _load_block(tmp_path, block)
    assert design.observer.k1 == tuple(k1 for k1, _ in gains.values())
    assert design.observer.k2 == tuple(k2 for _, k2 in gains.values())


def test_design_block_carries_the_scaling_law(session, tmp_path):
    page = session.page
    _reload(page)
    page.select_option('select[data-quantity="law"]', "high-gain")
    _fill_number(page, "rho", 1.7)
    _fill_number(page, "k2", 90.0, "roll")
    block = page.text_content('pre[data-quantity="toml_block"]')
    design = _load_block(tmp_path, block)
    assert design.observer.scaling is not None
    assert (design.observer.scaling.law, design.observer.scaling.rho) == ("high-gain", 1.7)
    k1, k2 = scaled_gains("high-gain", 1.7, 10.0, 90.0)
    assert design.observer.k1 == pytest.approx((float(k1),) * 3, rel=1e-15, abs=0.0)
    assert design.observer.k2 == pytest.approx((float(k2),) * 3, rel=1e-15, abs=0.0)
    assert _readouts(page, "pitch")["gain_k2"] == pytest.approx(float(k2), rel=1e-15, abs=0.0)


def test_a_design_with_a_scaling_law_and_distinct_axes(session, tmp_path):
    overrides = ("observer.scaling.law='high-gain'", "observer.scaling.rho=2.0",
                 "observer.scaling.k1_base=[5.0, 5.0, 4.0]",
                 "observer.scaling.k2_base=[25.0, 25.0, 16.0]")  # fmt: skip
    design = load_design("paper", overrides)
    path = tmp_path / "scaled.html"
    build_explorer_page(design).write(path)
    page = session.page
    page.goto(path.as_uri())
    page.wait_for_selector("body[data-ready='true']")
    assert not page.is_checked("#link-axes")
    assert page.input_value('select[data-quantity="law"]') == "high-gain"
    reference = analyze_observer(design).to_dict()["axes"]
    for index, axis in enumerate(("roll", "pitch", "yaw")):
        readouts = _readouts(page, axis)
        assert (readouts["gain_k1"], readouts["gain_k2"]) == (
            design.observer.k1[index],
            design.observer.k2[index],
        )
        for quantity in SCALAR_READOUTS:
            assert readouts[quantity] == pytest.approx(
                reference[axis][quantity], rel=RTOL, abs=0.0
            ), quantity
    # pitch's design locus is stored as "same as roll" and still drawn
    page.click('button[data-quantity="plot_axis"][data-axis="pitch"]')
    page.wait_for_timeout(50)
    drawn = page.evaluate("() => PidobCharts.charts().splane.data[2][0].length")
    assert drawn > 100


def test_no_console_errors_after_interaction(session):
    problems = [item for item in session.console if item[0] in ("error", "pageerror")]
    assert problems == []
    assert all(url.startswith("file://") for url in session.requests)
