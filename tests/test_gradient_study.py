"""The adaptation study of the README's "Which gradient": bound occupancy and sign agreement."""

from __future__ import annotations

import numpy as np
import pytest

from nnsmc_pin import load_robot, load_scenario
from nnsmc_pin.controllers.registry import make_controller
from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.simulation import simulate
from nnsmc_pin.studies import controller_options
from nnsmc_pin.studies.gradient_study import bound_occupancy, descent_agreement


def paper_exp_controller(**options):
    scenario = load_scenario("paper-exp")
    gains = controller_options(scenario, "nnsmc") | options
    return scenario, make_controller("nnsmc", load_robot(), scenario.dt, **gains)


def test_bound_occupancy_counts_the_faces():
    _, controller = paper_exp_controller()
    box = controller.adaptation.box
    controller.weights.values[3] = box.upper[3]  # every k2 on its cap
    controller.weights.values[4, 1] = box.lower[4, 1]  # k3 of joint 2 at zero
    occupancy = bound_occupancy(controller)
    np.testing.assert_array_equal(occupancy.upper, [0, 0, 0, 3, 0], err_msg="upper")
    assert occupancy.lower[4] >= 1 and occupancy.lower[3] == 0, occupancy
    assert occupancy.cells()[3] == "3/3 up"


def test_descent_agreement_replays_the_network_steps_of_a_run():
    """On a network-path run the replayed steps are the law's: where lambda2 moved inside the
    box, its change has the sign of the replayed network step, so sign agreement with the full
    descent is what the column reports, not an artefact of the replay's weights."""
    scenario, controller = paper_exp_controller(gradient_path="network")
    q0 = scenario.reference(0.0).q + 0.02
    result = simulate(scenario, controller, duration=0.5, q0=q0, engine="native")
    agreement = descent_agreement(result, controller)
    assert np.all(agreement.samples > 0), agreement
    for fractions in (agreement.lambda1, agreement.lambda2):
        assert np.all((fractions >= 0.0) & (fractions <= 1.0)), agreement
    # Eq. (38): the network step of lambda1 is eta S c e^2 > 0, so lambda1 never decreases.
    assert np.all(np.diff(result.gains["lambda1"], axis=0) >= 0.0)
    full = simulate(
        scenario,
        paper_exp_controller(gradient_path="full")[1],
        duration=0.5,
        q0=q0,
        engine="native",
    )
    assert np.any(np.diff(full.gains["lambda1"], axis=0) < 0.0), "full path never lowers lambda1"


def test_descent_agreement_needs_every_sample():
    scenario, controller = paper_exp_controller()
    result = simulate(scenario, controller, duration=0.1, log_period=0.01, engine="native")
    with pytest.raises(ConfigurationError, match="every control sample"):
        descent_agreement(result, controller)
