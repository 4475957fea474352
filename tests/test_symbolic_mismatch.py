"""The lumped disturbance under inertia mismatch (docs/theory.md §10, paper eq. 16).

References: docs/theory.md (10.1), d_lumped = d + [Ĵ⁻¹(ω × Ĵω) − J⁻¹(ω × Jω)] + (J⁻¹ − Ĵ⁻¹)τ,
assembled here by hand; a central finite difference along the plant's trajectory for its
derivative.
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from pidob_design.symbolic.mismatch import inertia_mismatch
from pidob_design.symbolic.observer import observer_model


@pytest.fixture(scope="module")
def mismatch():
    return inertia_mismatch()


def test_lumped_disturbance_matches_hand_formula(mismatch):
    model = observer_model()
    J, J_hat = sp.Matrix(model.inertia), sp.Matrix(model.inertia_model)
    omega, tau = sp.Matrix(model.omega), sp.Matrix(model.torque)
    expected = (
        sp.Matrix(model.disturbance)
        + J_hat.inv() * omega.cross(J_hat * omega)
        - J.inv() * omega.cross(J * omega)
        + (J.inv() - J_hat.inv()) * tau
    )
    assert (sp.Matrix(mismatch.lumped_disturbance) - expected).applyfunc(sp.cancel).is_zero_matrix
    assert sp.Matrix(mismatch.torque_gain) == (J.inv() - J_hat.inv()).applyfunc(sp.factor)
    assert sp.Matrix(mismatch.nominal_lumped_disturbance) == sp.Matrix(model.disturbance)


def test_lumped_error_keeps_observer_matrices(mismatch):
    assert mismatch.lumped_residual.is_zero_matrix


def test_lumped_rate_contains_torque_rate_and_matches_finite_difference(mismatch):
    model = observer_model()
    assert sp.Matrix(mismatch.torque_rate_gain) == sp.Matrix(mismatch.torque_gain)
    rng = np.random.default_rng(51)
    inertia = dict(zip(np.diag(model.inertia), rng.uniform(0.1, 0.4, 3), strict=True))
    model_inertia = dict(zip(np.diag(model.inertia_model), rng.uniform(0.1, 0.4, 3), strict=True))
    omega, torque = rng.normal(size=3), rng.normal(size=3)
    torque_rate, disturbance, disturbance_rate = (rng.normal(size=3) for _ in range(3))
    parameters = {**inertia, **model_inertia}

    def values(w, t, d):
        return {
            **parameters,
            **dict(zip(model.omega, w, strict=True)),
            **dict(zip(model.torque, t, strict=True)),
            **dict(zip(model.disturbance, d, strict=True)),
        }

    lumped = sp.lambdify(
        [*model.omega, *model.torque, *model.disturbance],
        sp.Matrix(mismatch.lumped_disturbance).subs(parameters),
    )
    plant = sp.lambdify(
        [*model.omega, *model.torque, *model.disturbance],
        sp.Matrix(model.plant_rate).subs(parameters),
    )
    omega_rate = np.ravel(plant(*omega, *torque, *disturbance))
    step = 1e-5

    def along(sign):
        return np.ravel(
            lumped(
                *(omega + sign * step * omega_rate),
                *(torque + sign * step * torque_rate),
                *(disturbance + sign * step * disturbance_rate),
            )
        )

    finite_difference = (along(1) - along(-1)) / (2 * step)
    symbolic = np.array(
        sp.Matrix(mismatch.lumped_disturbance_rate)
        .subs(values(omega, torque, disturbance))
        .subs(dict(zip(mismatch.torque_rate, torque_rate, strict=True)))
        .subs(dict(zip(model.disturbance_rate, disturbance_rate, strict=True))),
        dtype=float,
    ).ravel()
    # Central difference: error O(h²) ≈ 1e-10 relative to O(1) values.
    np.testing.assert_allclose(symbolic, finite_difference, rtol=1e-7, atol=1e-8)


def test_paper_eq16_torque_gain(mismatch):
    model = observer_model()
    for i in range(3):
        epsilon, inertia = mismatch.relative_error[i], model.inertia[i, i]
        # J⁻¹ − Ĵ⁻¹ with Ĵ = J(1 + ε): (1 − 1/(1 + ε))/I = ε/(I(1 + ε)).
        assert (
            sp.simplify(mismatch.paper_torque_gain[i, i] - epsilon / (inertia * (1 + epsilon))) == 0
        )
    assert mismatch.paper_lumped_disturbance.subs(
        {e: 0 for e in mismatch.relative_error}
    ) == sp.Matrix(model.disturbance)
