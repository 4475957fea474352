"""The explorer's closed-loop cockpit in headless Chromium, against the Python engine.

- the live simulation's late attitude error against :func:`pidob_design.sim.simulate` at seeded
  gains, continuous and sampled, with and without motor lag (the same fixed step);
- the loop readouts against ``pidob loop --json`` (started in the background before the
  browser), the d̂ noise RMS against scipy's discrete Lyapunov solver and a noisy run, and the
  map's stability region against :class:`pidob_design.lti.loop_model.AxisLoop`;
- the verdicts of the simulation and loop requirements by the catalogue's rule;
- candidates downloaded as design files that ``pidob validate`` accepts.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import playwright.sync_api as playwright_api
import pytest
import scipy.linalg

from pidob_design.design import load_design
from pidob_design.design.requirements import judge, judge_worst
from pidob_design.explorer import build_explorer_page
from pidob_design.lti.loop_model import AxisLoop
from pidob_design.sim import simulate
from pidob_design.sim.step_selection import resolve_step

pytestmark = [pytest.mark.browser, pytest.mark.slow]

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--no-first-run",
    "--disable-background-networking",
]
AXES = ("roll", "pitch", "yaw")
SMALL_QUAD = str(Path(__file__).resolve().parent.parent / "analysis" / "small-quad.toml")
LATE_ERROR_ATOL = 1e-6  # rad: the page and the engine run the same steps in float64
MARGIN_RTOL = 1e-6  # both locate crossings to ~1e-13; grids differ only in their extent
TORQUE_LIMIT = ("vehicle.max_torque=[1.0, 1.0, 0.5]",)  # N·m: the paper's first second saturates
LOOP_GAINS = {"k1": [55.0, 35.0, 40.0], "k2": [1600.0, 700.0, 900.0]}
LOOP_REQUIREMENTS = (
    "requirements.min_phase_margin=18.0",
    "requirements.min_gain_margin=2.0",
    "requirements.max_sensitivity_peak=3.5",
    "requirements.epsilon_interval_stable=[-0.3, 0.5]",
    "requirements.max_settling_time=1.6",
)


def _seeded_gains(k1_centre: float, count: int, seed: int) -> list[tuple[float, float]]:
    """Gain pairs around a design's k1: log-uniform k1 within ±0.2 decade, ζ in [0.5, 0.9]."""
    rng = np.random.default_rng(seed)
    pairs = []
    for _ in range(count):
        k1 = float(k1_centre * 10.0 ** rng.uniform(-0.2, 0.2))
        zeta = float(rng.uniform(0.5, 0.9))
        pairs.append((k1, (k1 / (2.0 * zeta)) ** 2))
    return pairs


def _loop_command(design: str, overrides: tuple[str, ...]) -> list[str]:
    command = [sys.executable, "-m", "pidob_design", "loop", design, "--json"]
    for override in overrides:
        command += ["--set", override]
    return command


def _gain_overrides(k1: list[float], k2: list[float]) -> tuple[str, ...]:
    return (f"observer.k1={json.dumps(k1)}", f"observer.k2={json.dumps(k2)}")


@pytest.fixture(scope="module")
def loop_references():
    """`pidob loop --json` of the paper and of the small quadrotor at other gains."""
    jobs = {
        "paper": _loop_command("paper", ()),
        "small-quad": _loop_command(SMALL_QUAD, _gain_overrides(**LOOP_GAINS)),
    }
    processes = {
        name: subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        for name, command in jobs.items()
    }
    cache: dict[str, dict] = {}

    def reference(name: str) -> dict:
        if name not in cache:
            out, err = processes[name].communicate(timeout=600)
            assert processes[name].returncode == 0, err
            cache[name] = json.loads(out)
        return cache[name]

    yield reference
    for process in processes.values():
        if process.poll() is None:
            process.kill()


@pytest.fixture(scope="module")
def pages(tmp_path_factory) -> dict[str, Path]:
    folder = tmp_path_factory.mktemp("cockpit")
    designs = {
        "paper": load_design("paper"),
        "small-quad": load_design(SMALL_QUAD, LOOP_REQUIREMENTS),
        "paper-sampled-lag": load_design(
            "paper", ("simulation.sample_rate=100.0", "vehicle.rotor.motor_time_constant=0.02")
        ),
        "paper-torque-limit": load_design("paper", TORQUE_LIMIT),
    }
    paths = {}
    for name, design in designs.items():
        paths[name] = folder / f"{name}.html"
        build_explorer_page(design).write(paths[name])
    return paths


@pytest.fixture(scope="module")
def browser(loop_references):
    with playwright_api.sync_playwright() as playwright:
        instance = playwright.chromium.launch(
            executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS
        )
        context = instance.new_context(
            viewport={"width": 1600, "height": 1000}, accept_downloads=True
        )
        log: dict[str, list] = {"requests": [], "console": []}

        def route(handle):
            url = handle.request.url
            if url.startswith(("file://", "blob:")):
                handle.continue_()
            else:
                handle.abort()

        context.route("**/*", route)
        page = context.new_page()
        page.set_default_timeout(60000)
        page.on("request", lambda request: log["requests"].append(request.url))
        page.on("console", lambda message: log["console"].append((message.type, message.text)))
        page.on("pageerror", lambda error: log["console"].append(("pageerror", str(error))))
        page.log = log
        yield page
        context.close()
        instance.close()


def _open(page, path: Path) -> None:
    page.goto(path.as_uri())
    page.wait_for_selector("body[data-ready='true']")
    page.wait_for_selector("body[data-cockpit]")


def _set_gains(page, k1: list[float], k2: list[float]) -> None:
    """Type per-axis gains into the number inputs (axes unlinked), then finish the cockpit."""
    page.uncheck("#link-axes")
    for axis, gain1, gain2 in zip(AXES, k1, k2, strict=True):
        page.fill(f'input[data-quantity="k1"][data-role="number"][data-axis="{axis}"]', repr(gain1))
        page.fill(f'input[data-quantity="k2"][data-role="number"][data-axis="{axis}"]', repr(gain2))
    page.evaluate("() => PidobCockpit.computeNow()")


def _set_epsilon(page, epsilon: list[float]) -> None:
    for axis, value in zip(AXES, epsilon, strict=True):
        page.fill(
            f'input[data-quantity="epsilon"][data-role="number"][data-axis="{axis}"]', repr(value)
        )
    page.evaluate("() => PidobCockpit.computeNow()")


def _cells(page, quantity: str) -> list:
    return page.evaluate(
        """(quantity) => ["roll", "pitch", "yaw"].map((axis) => JSON.parse(document.querySelector(
            `td[data-quantity="${quantity}"][data-axis="${axis}"]`).dataset.value))""",
        quantity,
    )


def _assert_same_poles(page_poles: list, reference_poles: list) -> None:
    """Eigenvalues compared order-insensitively: each reference pole matched to the nearest."""
    remaining = [complex(re, im) for re, im in page_poles]
    scale = max(abs(complex(re, im)) for re, im in reference_poles)
    assert len(remaining) == len(reference_poles)
    for re, im in reference_poles:
        pole = complex(re, im)
        nearest = min(remaining, key=lambda item: abs(item - pole))
        assert abs(nearest - pole) <= 1e-9 * scale, (pole, nearest)
        remaining.remove(nearest)


def _number(value):
    return math.inf if value == "inf" else value


PARITY_CASES = [
    ("paper", (), _seeded_gains(10.0, 1, 7)[0], [0.0, 0.0, 0.0]),
    ("paper", (), _seeded_gains(10.0, 2, 8)[1], [0.1, -0.15, 0.05]),
    (
        "paper-sampled-lag",
        ("simulation.sample_rate=100.0", "vehicle.rotor.motor_time_constant=0.02"),
        _seeded_gains(10.0, 1, 9)[0],
        [0.0, 0.0, 0.0],
    ),
    ("small-quad", LOOP_REQUIREMENTS, _seeded_gains(40.0, 1, 10)[0], [-0.1, 0.15, 0.0]),
    ("paper-torque-limit", TORQUE_LIMIT, _seeded_gains(10.0, 1, 11)[0], [0.0, 0.0, 0.0]),
]


@pytest.mark.parametrize(
    ("name", "overrides", "gains", "epsilon"),
    PARITY_CASES,
    ids=[
        "paper-continuous",
        "paper-with-epsilon",
        "sampled-with-lag",
        "small-quad-noise-mixer",
        "paper-torque-limit",
    ],
)
def test_late_error_matches_the_python_engine(browser, pages, name, overrides, gains, epsilon):
    page = browser
    _open(page, pages[name])
    k1, k2 = [gains[0]] * 3, [gains[1]] * 3
    _set_epsilon(page, epsilon)
    _set_gains(page, k1, k2)
    base = SMALL_QUAD if name == "small-quad" else "paper"
    # the page keeps the step chosen for its own design's gains (a note on the page says so)
    page_step = resolve_step(load_design(base, overrides)).step
    step = (f"simulation.step={page_step!r}",)
    design = load_design(base, (*overrides, *_gain_overrides(k1, k2), *step))
    runs = {"nominal": [0.0, 0.0, 0.0], "mismatch": epsilon}
    for label, value in runs.items():
        if label == "mismatch" and not any(value):
            assert _cells(page, "late_error_mismatch") == [None, None, None]
            continue
        reference = simulate(design, epsilon=value, baseline=False)
        assert not reference.diverged
        page_values = np.array(_cells(page, f"late_error_{label}"), dtype=float)
        np.testing.assert_allclose(
            page_values,
            reference.metrics.max_error_after_transient,
            rtol=0.0,
            atol=LATE_ERROR_ATOL,
        )
        if label == "nominal":
            np.testing.assert_allclose(
                _cells(page, "peak_torque_nominal"), reference.metrics.peak_torque, rtol=1e-9
            )


@pytest.mark.parametrize("name", ["paper", "small-quad"])
def test_loop_readouts_match_pidob_loop(browser, pages, loop_references, name):
    page = browser
    _open(page, pages[name])
    if name == "small-quad":
        _set_gains(page, LOOP_GAINS["k1"], LOOP_GAINS["k2"])
    reference = loop_references(name)["axes"]
    for quantity in (
        "gain_margin",
        "phase_margin",
        "crossover_frequency",
        "delay_margin",
        "sensitivity_peak",
        "complementary_peak",
    ):
        values = _cells(page, f"loop_{quantity}")
        for axis, value in zip(AXES, values, strict=True):
            assert _number(value) == pytest.approx(
                reference[axis][quantity], rel=MARGIN_RTOL, abs=0.0
            ), (axis, quantity)
    for axis, value in zip(AXES, _cells(page, "loop_epsilon_stable"), strict=True):
        low, high = reference[axis]["epsilon_stable"]
        assert value[0] == pytest.approx(low, rel=MARGIN_RTOL, abs=0.0)
        assert _number(value[1]) == (math.inf if high is None else pytest.approx(high, rel=1e-6))
    assert _cells(page, "loop_stable") == [reference[axis]["stable"] for axis in AXES]
    poles = page.evaluate("() => PidobCockpit.latest().loops[0].poles")
    _assert_same_poles(poles, reference["roll"]["poles"])


def test_simulation_and_loop_requirements_are_judged_live(browser, pages, loop_references):
    page = browser
    _open(page, pages["small-quad"])
    _set_epsilon(page, [-0.1, 0.15, 0.0])
    _set_gains(page, LOOP_GAINS["k1"], LOOP_GAINS["k2"])
    design = load_design(SMALL_QUAD, (*LOOP_REQUIREMENTS, *_gain_overrides(**LOOP_GAINS)))
    verdicts = page.evaluate(
        """() => Object.fromEntries(Array.from(document.querySelectorAll(
            'td[data-quantity="requirement"]')).map((cell) =>
            [cell.dataset.requirement + "/" + cell.dataset.axis, cell.dataset.pass]))"""
    )
    axes = loop_references("small-quad")["axes"]
    limits = design.requirements.active()
    for axis in AXES:
        loop = axes[axis]
        factor = max(loop["gain_margin"], 1.0 / loop["gain_margin"])
        expected = {
            "min_phase_margin": judge(loop["phase_margin"], limits["min_phase_margin"], "min"),
            "min_gain_margin": judge(factor, limits["min_gain_margin"], "min"),
            "max_sensitivity_peak": judge(
                loop["sensitivity_peak"], limits["max_sensitivity_peak"], "max"
            ),
            "epsilon_interval_stable": judge(
                tuple(math.inf if v is None else v for v in loop["epsilon_stable"]),
                limits["epsilon_interval_stable"],
                "interval",
            ),
        }
        for key, judgement in expected.items():
            assert verdicts[f"{key}/{axis}"] == judgement.verdict.value, (key, axis)
    runs = [
        simulate(design, baseline=False),
        simulate(design, epsilon=[-0.1, 0.15, 0.0], baseline=False),
    ]
    for index, axis in enumerate(AXES):
        for key, metric, direction in (
            ("max_attitude_error", "max_error_after_transient", "max"),
            ("max_settling_time", "settling_time", "max"),
            ("max_peak_torque", "peak_torque", "max"),
        ):
            values = {
                label: float(getattr(run.metrics, metric)[index])
                for label, run in zip(("nominal", "mismatch"), runs, strict=True)
            }
            expected = judge_worst(values, limits[key], direction).verdict.value
            assert verdicts[f"{key}/{axis}"] == expected, (key, axis)


def test_noise_rms_matches_the_discrete_lyapunov_solution_and_a_noisy_run(browser, pages):
    page = browser
    _open(page, pages["small-quad"])
    design = load_design(SMALL_QUAD)
    rms = _cells(page, "estimate_noise_rms")
    sigma = design.simulation.noise.gyro
    for index, axis in enumerate(AXES):
        alpha_odd, alpha_even = design.controller.axis_gains(index)
        loop = AxisLoop(
            inertia=design.vehicle.inertia[index],
            alpha_odd=alpha_odd,
            alpha_even=alpha_even,
            k1=design.observer.k1[index],
            k2=design.observer.k2[index],
            motor_time_constant=design.vehicle.rotor.motor_time_constant,
            sample_period=1.0 / design.simulation.sample_rate,
        )
        matrices = loop.matrices()
        # gyro noise n_k held over tick k adds to the measured rate: the law's rate term (C[1])
        # reaches the plant through B and the observer through its told torque; the observer's
        # innovation takes it through Γ(k1, k2) (docs/theory.md §3, the ZOH observer)
        observer = scipy.linalg.expm(
            np.block([[np.array([[-loop.k1, 1.0], [-loop.k2, 0.0]]), np.eye(2)],
                      [np.zeros((2, 4))]]) * loop.sample_period
        )[:2, 2:]  # fmt: skip
        rate_term = matrices.C[0, 1]
        noise = matrices.B[:, 0] * rate_term
        gain = 1.0 / loop.inertia
        noise[-2:] += observer @ np.array([loop.k1, loop.k2]) + observer[:, 0] * gain * rate_term
        covariance = scipy.linalg.solve_discrete_lyapunov(
            matrices.closed_loop_matrix, sigma**2 * np.outer(noise, noise)
        )
        assert rms[index] == pytest.approx(math.sqrt(covariance[-1, -1]), rel=1e-9), axis
    # and the engine's own noisy run without disturbance: the late d̂ has that RMS (statistical)
    quiet = load_design(
        SMALL_QUAD,
        ("disturbance.model='none'", "simulation.initial_attitude=[0.0, 0.0, 0.0]",
         "simulation.initial_rates=[0.0, 0.0, 0.0]", "simulation.duration=30.0"),
    )  # fmt: skip
    run = simulate(quiet, baseline=False)
    late = np.asarray(run.disturbance_estimate)[np.asarray(run.time) >= 5.0]
    measured = np.sqrt(np.mean((late - late.mean(axis=0)) ** 2, axis=0))
    np.testing.assert_allclose(measured, rms, rtol=0.15)


def test_map_stability_region_is_the_loop_models(browser, pages):
    page = browser
    _open(page, pages["small-quad"])
    page.wait_for_selector("body[data-regions]")
    region = page.evaluate(
        """() => { const layer = PidobRegions.layers()[0];
        return {k1: layer.grid.k1, k2: layer.grid.k2, stable: Array.from(layer.stable)}; }"""
    )
    design = load_design(SMALL_QUAD)
    alpha_odd, alpha_even = design.controller.axis_gains(0)
    points = len(region["k1"])
    rng = np.random.default_rng(5)
    for flat in rng.choice(points * points, size=150, replace=False):
        i2, i1 = divmod(int(flat), points)
        loop = AxisLoop(
            inertia=design.vehicle.inertia[0],
            alpha_odd=alpha_odd,
            alpha_even=alpha_even,
            k1=region["k1"][i1],
            k2=region["k2"][i2],
            motor_time_constant=0.03,
            sample_period=0.004,
        )
        assert (region["stable"][flat] > 0) == loop.is_stable(), (loop.k1, loop.k2)
        # the shaded value is the negated stability measure, max |z| − 1 of the z-plane poles
        assert region["stable"][flat] == pytest.approx(
            -loop.stability_measure(), rel=1e-5, abs=1e-7
        )
    legend = page.text_content("#map-regions-legend")
    assert "Tₛ = 0.004 s" in legend and "[-0.3, 0.5]" in legend


def test_map_autoscales_to_keep_the_current_point(browser, pages):
    page = browser
    _open(page, pages["paper"])
    _set_gains(page, [3000.0] * 3, [9e6] * 3)
    page.wait_for_timeout(100)
    x_max, y_max = page.evaluate(
        "() => [PidobCharts.charts().map.scales.x.max, PidobCharts.charts().map.scales.y.max]"
    )
    assert x_max > 3000.0 and y_max > 9e6


def test_zero_or_negative_gain_is_unstable_with_its_reason(browser, pages):
    page = browser
    _open(page, pages["paper"])
    page.uncheck("#link-axes")
    page.fill('input[data-quantity="k1"][data-role="number"][data-axis="pitch"]', "-4")
    page.fill('input[data-quantity="k2"][data-role="number"][data-axis="yaw"]', "0")
    page.evaluate("() => PidobCockpit.computeNow()")
    state = page.evaluate("() => PidobExplorer.state")
    assert state["k1Base"][1] == -4.0 and state["k2Base"][2] == 0.0  # taken, not reverted
    assert _cells(page, "loop_stable") == [True, False, False]
    reason = page.text_content('[data-quantity="loop_reason"][data-axis="pitch"]')
    assert "k1 > 0" in reason and "-4" in reason
    assert page.text_content('[data-quantity="loop_reason"][data-axis="roll"]') == ""
    assert (
        page.get_attribute('td[data-quantity="poles"][data-axis="pitch"]', "class") == "flag-fail"
    )
    number = page.get_attribute(
        'input[data-quantity="k1"][data-axis="pitch"][data-role="number"]', "class"
    )
    assert "invalid" not in number
    # a simulated run of an unstable observer diverges and its requirement is not evaluated
    late = page.text_content('td[data-quantity="late_error_nominal"][data-axis="pitch"]')
    assert late == "diverged"


def test_design_block_rounds_to_four_significant_digits(browser, pages):
    page = browser
    _open(page, pages["paper"])
    page.eval_on_selector(
        'input[data-quantity="k2"][data-role="slider"][data-axis="roll"]',
        "(el) => { el.value = String(Math.log10(126.79145539688801));"
        " el.dispatchEvent(new Event('input', {bubbles: 1})) }",
    )
    block = page.text_content('pre[data-quantity="toml_block"]')
    assert tomllib.loads(block)["observer"]["k2"] == 126.8
    assert "126.79" not in block


def test_pinned_candidates_download_as_valid_design_files(browser, pages, tmp_path):
    page = browser
    _open(page, pages["small-quad"])
    page.click("#pin-candidate")
    _set_gains(page, [52.37777, 41.0, 33.33333], [1234.5678, 900.0, 612.3456])
    page.click("#pin-candidate")
    page.evaluate("() => PidobCockpit.computeNow()")
    rows = page.eval_on_selector_all(
        "#candidates-body tr", "(rows) => rows.map((r) => r.dataset.candidate)"
    )
    assert rows == ["A", "B"]
    pinned = page.evaluate("() => PidobCharts.charts().map.data.slice(-2)[0]")
    assert len(pinned[0]) == 2  # both candidates on the map
    shown = page.evaluate(
        """() => PidobCockpitCharts.charts().attitude.series.filter(
            (s) => String(s.label).startsWith("candidate") && s.show).length"""
    )
    assert shown == 2
    with page.expect_download() as info:
        page.click('button[data-action="candidate-download"][data-candidate="B"]')
    path = tmp_path / info.value.suggested_filename
    info.value.save_as(path)
    assert path.name == "small-quad-candidate-B.toml"
    result = subprocess.run(
        [sys.executable, "-m", "pidob_design", "validate", str(path)],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    design = load_design(path)
    assert design.observer.k1 == (52.38, 41.0, 33.33)
    assert design.observer.k2 == (1235.0, 900.0, 612.3)
    original = load_design(SMALL_QUAD, LOOP_REQUIREMENTS)
    assert design.vehicle == original.vehicle and design.simulation == original.simulation
    assert design.requirements == original.requirements
    # the table's late error for B is the engine's for B's rounded gains
    late = page.evaluate(
        '() => JSON.parse(document.querySelector(\'tr[data-candidate="B"] '
        'td[data-quantity="candidate_late_error"]\').dataset.value)'
    )
    reference = simulate(design, baseline=False).metrics.max_error_after_transient
    assert late == pytest.approx(float(np.max(reference)), rel=0.0, abs=LATE_ERROR_ATOL)


OVERLAY_RTOL = 1e-12  # the same float64 functions on the same abscissae
OVERLAY_CHARTS = {"splane": 1, "bode": 2, "step": 1, "ramp": 1, "sampling": 1}  # per candidate

_READ_OVERLAYS = """() => {
    const charts = PidobCharts.charts();
    const out = {};
    for (const name of ["splane", "bode", "step", "ramp", "sampling"]) {
        const u = charts[name];
        out[name] = u.series.map((s, i) => ({label: String(s.label), show: s.show,
            stroke: typeof s.stroke === "function" ? s.stroke(u, i) : s.stroke,
            x: u.mode === 2 ? (i ? u.data[i][0] : null) : u.data[0],
            y: u.mode === 2 ? (i ? u.data[i][1] : null) : u.data[i]}));
    }
    return out;
}"""

# what the page draws for its current gains, evaluated on the overlay's abscissae
_CURRENT_ON = """(x) => {
    const M = PidobMath;
    const state = PidobExplorer.state;
    const a = state.analysis[state.plotAxis];
    const db = (value) => 20 * Math.log10(value);
    PidobCharts.update(state);
    const splane = PidobCharts.charts().splane.data[5 + state.plotAxis];
    const ramp = M.rampResponse(a.k1, a.k2, x.ramp);
    return {
        splane: [splane[0], splane[1]],
        bode: [x.bode.map((w) => db(M.disturbanceToEstimateMagnitude(a.k1, a.k2, w))),
               x.bode.map((w) => db(M.noiseToEstimateMagnitude(a.k1, a.k2, w)))],
        step: [M.stepResponse(a.k1, a.k2, x.step)],
        ramp: [x.ramp.map((t, i) => t - ramp[i])],
        sampling: [x.sampling.map((ts) => M.eulerSpectralRadius(a.k1, a.k2, ts))],
    };
}"""


def test_candidates_are_overlaid_on_the_observer_charts(browser, pages):
    page = browser
    _open(page, pages["small-quad"])
    page.click("#pin-candidate")  # A: the design's gains
    _set_gains(page, [52.37777, 41.0, 33.33333], [1234.5678, 900.0, 612.3456])
    page.click("#pin-candidate")  # B
    _set_gains(page, [20.0, 18.0, 15.0], [150.0, 120.0, 90.0])  # the current gains differ
    page.click('button[data-quantity="plot_axis"][data-axis="pitch"]')
    page.evaluate("() => PidobCharts.update(PidobExplorer.state)")
    pinned = page.evaluate(
        "() => PidobCandidates.list().map((c) => ({letter: c.letter, color: c.color}))"
    )
    assert [item["letter"] for item in pinned] == ["A", "B"]
    overlays = page.evaluate(_READ_OVERLAYS)
    drawn = {}
    for name, per_candidate in OVERLAY_CHARTS.items():
        series = [item for item in overlays[name] if item["label"].startswith("candidate")]
        assert len(series) == 4 * per_candidate  # one slot per possible candidate
        shown = [item for item in series if item["show"]]
        assert len(shown) == 2 * per_candidate, name
        for candidate in pinned:
            mine = [
                item
                for item in shown
                if item["label"].startswith(f"candidate {candidate['letter']}")
            ]
            assert len(mine) == per_candidate, (name, candidate["letter"])
            assert all(item["stroke"] == candidate["color"] for item in mine)
            drawn[name, candidate["letter"]] = mine
    current_pitch = overlays["step"][2]["y"]
    assert not np.allclose(drawn["step", "A"][0]["y"], current_pitch)  # a candidate, not a copy
    for candidate in pinned:
        letter = candidate["letter"]
        page.click(f'button[data-action="candidate-use"][data-candidate="{letter}"]')
        abscissae = {name: drawn[name, letter][0]["x"] for name in OVERLAY_CHARTS}
        reference = page.evaluate(_CURRENT_ON, abscissae)
        for name in OVERLAY_CHARTS:
            if name == "splane":
                values = [drawn[name, letter][0]["x"], drawn[name, letter][0]["y"]]
            else:
                values = [item["y"] for item in drawn[name, letter]]
            assert len(values) == len(reference[name])
            for got, expected in zip(values, reference[name], strict=True):
                np.testing.assert_allclose(got, expected, rtol=OVERLAY_RTOL, atol=0.0, err_msg=name)


def test_no_console_error_and_no_network(browser):
    problems = [item for item in browser.log["console"] if item[0] in ("error", "pageerror")]
    assert problems == []
    assert browser.log["requests"]
    assert all(url.startswith(("file://", "blob:")) for url in browser.log["requests"])
