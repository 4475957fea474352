"""ObserverAnalysis (pidob_design.lti.observer_analysis) of designs and bare gains.

References: docs/theory.md §3–5 and §8 (paper gains, backstepping e → z1 = −1/((s+α1)(s+α2−α1))),
python-control 0.10 (``poles``, ``damp``, ``bandwidth``, ``ss2tf``/``tf`` frequency response,
``lyap``) (the Lyapunov residual is checked).
"""

from __future__ import annotations

import dataclasses
import json

import control
import numpy as np
import pytest

from pidob_design.design import load_design
from pidob_design.errors import UsageError
from pidob_design.lti.observer_analysis import analyze_observer, controller_bandwidth


@pytest.fixture(scope="module")
def paper_analysis(paper_design):
    return analyze_observer(paper_design)


def test_paper_design_per_axis_values(paper_analysis):
    assert paper_analysis.design_name == "paper"
    assert paper_analysis.stable
    roll = paper_analysis.axis("roll")
    # docs/theory.md §3 and §4 for k1 = 10, k2 = 100.
    np.testing.assert_allclose(
        sorted(roll.poles, key=lambda pole: pole.imag),
        [-5 - 8.660254037844386j, -5 + 8.660254037844386j],
        rtol=1e-15,
    )
    assert roll.natural_frequency == pytest.approx(10.0, rel=1e-15)
    assert roll.damping_ratio == pytest.approx(0.5, rel=1e-15)
    assert roll.bandwidth == pytest.approx(12.7119, abs=5e-5)
    assert roll.ramp_error == pytest.approx(0.1, rel=1e-15)
    assert roll.noise_peak_gain == pytest.approx(10.0, rel=1e-15)
    assert roll.peak_gain_zeta_to_e == pytest.approx(0.1713, abs=5e-5)
    # The paper preset has no sample rate and no gyro noise.
    assert paper_analysis.sample_period is None and roll.discrete is None
    assert paper_analysis.noise_intensity == 1.0


def test_analysis_matches_python_control_objects(paper_analysis):
    for axis in paper_analysis.axes:
        system = axis.to_statespace()
        np.testing.assert_allclose(
            np.sort_complex(control.poles(system)), np.sort_complex(axis.poles), rtol=1e-13
        )
        omega, zeta, _ = control.damp(system, doprint=False)
        np.testing.assert_allclose(omega, axis.natural_frequency, rtol=1e-13)
        np.testing.assert_allclose(zeta, axis.damping_ratio, rtol=1e-13)
        functions = axis.transfer_functions()
        assert set(functions) == {"d_to_dhat", "d_to_e", "zeta_to_e", "noise_to_dhat"}
        assert control.bandwidth(functions["d_to_dhat"]) == pytest.approx(axis.bandwidth, rel=1e-9)
        # ζ → e from the state space (output e) equals the bridge's transfer function.
        from_states = control.ss2tf(system[1, 0])
        frequencies = np.array([0.1, 3.0, 10.0, 70.0])
        np.testing.assert_allclose(
            from_states(1j * frequencies), functions["zeta_to_e"](1j * frequencies), rtol=1e-12
        )


def test_six_state_model_has_the_union_of_axis_poles():
    design = load_design("paper", ["observer.k1=[10, 20, 3]", "observer.k2=[100, 50, 9]"])
    analysis = analyze_observer(design)
    system = analysis.to_statespace()
    assert system.nstates == 6 and system.ninputs == 3
    expected = np.concatenate([axis.poles for axis in analysis.axes])
    np.testing.assert_allclose(
        np.sort_complex(control.poles(system)), np.sort_complex(expected), rtol=1e-12
    )


def test_noise_variance_from_lyapunov_matches_closed_form_and_control_lyap():
    analysis = analyze_observer(10.0, 100.0, noise_intensity=2.5e-4)
    roll = analysis.axis("roll")
    # Closed form: Var d̂ = W ‖k2 s/(s² + k1 s + k2)‖₂² = W k2²/(2 k1).
    assert roll.noise_variance == pytest.approx(2.5e-4 * 100.0**2 / 20.0, rel=1e-12)
    system = control.ss(roll.transfer_functions()["noise_to_dhat"])
    covariance = control.lyap(system.A, 2.5e-4 * system.B @ system.B.T)
    residual = system.A @ covariance + covariance @ system.A.T + 2.5e-4 * system.B @ system.B.T
    assert np.max(np.abs(residual)) <= 1e-10 * np.max(np.abs(covariance))
    assert (system.C @ covariance @ system.C.T)[0, 0] == pytest.approx(
        roll.noise_variance, rel=1e-10
    )


def test_design_noise_and_sample_rate_set_the_defaults():
    design = load_design("paper", ["simulation.noise.gyro=0.01", "simulation.sample_rate=200"])
    analysis = analyze_observer(design)
    # W = σ² h with h = 1/200 s.
    assert analysis.noise_intensity == pytest.approx(0.01**2 / 200.0, rel=1e-15)
    assert analysis.sample_period == pytest.approx(0.005, rel=1e-15)
    roll = analysis.axis("roll")
    assert roll.discrete is not None and roll.discrete.euler_stable
    assert roll.discrete.euler_largest_stable_period == pytest.approx(0.1, rel=1e-14)


def test_separation_ratio_uses_the_backstepping_loop_bandwidth(paper_analysis):
    for index, axis in enumerate(paper_analysis.axes):
        alpha_odd, alpha_even = (5.0, 8.0) if index < 2 else (4.0, 6.0)  # docs/theory.md §13
        # e → z1 = −1/((s + α1)(s + α2 − α1)); normalised to unit DC gain for control.bandwidth
        # (which compares signed magnitudes and so needs a positive DC gain).
        loop = control.tf(
            [alpha_odd * (alpha_even - alpha_odd)],
            np.polymul([1, alpha_odd], [1, alpha_even - alpha_odd]),
        )
        assert axis.controller_bandwidth == pytest.approx(control.bandwidth(loop), rel=1e-9)
        assert axis.separation_ratio == pytest.approx(
            axis.bandwidth / axis.controller_bandwidth, rel=1e-15
        )


def test_unstable_controller_has_no_bandwidth():
    assert controller_bandwidth(5.0, 5.0) is None
    assert controller_bandwidth(-1.0, 3.0) is None


@pytest.mark.parametrize(
    ("k1", "k2", "stability"),
    [
        (-1.0, 4.0, "unstable"),
        (0.0, 4.0, "marginal"),
        (2.0, 0.0, "marginal"),
        (3.0, -2.0, "unstable"),
    ],
)
def test_unstable_gains_are_flagged_and_json_safe(k1, k2, stability):
    analysis = analyze_observer(k1, k2, sample_period=0.01)
    roll = analysis.axis("roll")
    assert roll.stability == stability and not roll.stable and not analysis.stable
    assert roll.bandwidth is None and roll.settling_time is None and roll.noise_variance is None
    data = analysis.to_dict()
    text = json.dumps(data, allow_nan=False)
    assert "NaN" not in text and "Infinity" not in text
    assert data["axes"]["roll"]["stable"] is False
    assert data["axes"]["roll"]["discrete"]["euler"]["largest_stable_ts"] == 0.0


def test_to_dict_layout(paper_analysis):
    data = paper_analysis.to_dict()
    assert list(data["axes"]) == ["roll", "pitch", "yaw"]
    required = {
        "poles", "wn", "zeta", "bandwidth", "rejection_bandwidth", "ramp_error",
        "noise_peak_gain", "noise_peak_frequency", "peak_gain_zeta_to_e", "settling_time", "stable",
    }  # fmt: skip
    assert required <= set(data["axes"]["roll"])
    assert data["axes"]["roll"]["poles"][0] == pytest.approx([-5.0, -8.660254037844386], rel=1e-15)
    json.dumps(data, allow_nan=False)


def test_html_escapes_the_design_name(paper_design):
    design = dataclasses.replace(paper_design, name="<script>x</script>")
    text = analyze_observer(design)._repr_html_()
    assert "<script>" not in text and "&lt;script&gt;" in text


def test_gain_vectors_per_axis():
    analysis = analyze_observer([10.0, 20.0, 30.0], [100.0, 100.0, 100.0])
    assert [axis.k1 for axis in analysis.axes] == [10.0, 20.0, 30.0]
    assert analysis.axis("pitch").damping_ratio == pytest.approx(1.0, rel=1e-15)


@pytest.mark.parametrize(
    ("arguments", "keywords", "match"),
    [
        ((10.0,), {}, "k2"),
        ((10.0, 100.0), {"sample_period": 0.0}, "sample_period"),
        ((10.0, 100.0), {"noise_intensity": -1.0}, "noise_intensity"),
        (([1.0, 2.0], 100.0), {}, "k1"),
        ((10.0, float("nan")), {}, "k2"),
    ],
    ids=["missing-k2", "zero-period", "negative-intensity", "two-gains", "nan-gain"],
)
def test_bad_arguments_raise_usage_errors(arguments, keywords, match):
    with pytest.raises(UsageError, match=match):
        analyze_observer(*arguments, **keywords)


def test_design_and_gains_together_is_an_error(paper_design):
    with pytest.raises(UsageError, match="k2"):
        analyze_observer(paper_design, 100.0)
