"""How the NNSMC's adaptation behaved along a run: the slope gradient's two paths, and the box.

Two measurements behind the "Which gradient" section of docs/paper/choices.md, both pure functions
of a finished run and the controller that produced it:

- :func:`descent_agreement`: on the samples where a joint's slopes adapt, how often the step of
  ``lambda2`` that the network-only law (eq. 39) takes has the sign of the full gradient's descent
  (both paths, the same model sensitivity; :mod:`nnsmc_pin.controllers.adaptation`). The law the
  run used does not matter: the weights, errors and states are replayed from the log.
- :func:`bound_occupancy`: which weights end the run on a face of their box.

Rerun its tables with ``python benchmarks/gradient_paths.py``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.controllers.gradient import descent_step
from nnsmc_pin.controllers.nnsmc import NeuralSlidingModeController
from nnsmc_pin.controllers.weights import WEIGHT_NAMES
from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.simulation.result import SimulationResult
from nnsmc_pin.trajectory import ReferenceSample

Array = NDArray[np.float64]


class DescentAgreement(NamedTuple):
    """Per joint, over the samples where the slopes adapt (outside epsilon_e).

    Attributes:
        samples: Adapting samples. Shape (nv,).
        lambda1: Fraction where the network-only step of ``lambda1`` has the full descent's sign.
        lambda2: The same for ``lambda2``. Shape (nv,).
    """

    samples: NDArray[np.int64]
    lambda1: Array
    lambda2: Array


def descent_agreement(
    result: SimulationResult, controller: NeuralSlidingModeController
) -> DescentAgreement:
    """Sign agreement of the network-only slope steps with the full gradient's descent.

    At every control sample, with the weights the update saw (the log's previous row in sampled
    mode, where weights are logged after the update; the same row in continuous mode), the
    network-only step of ``lambda2`` is ``g c e'`` and the full descent ``g (c e' + f lambda1 /
    lambda2^2)``, ``g = e S``, ``c = -du/ds``, ``f`` the slope feed-forward (eq. 39 and the
    module docstring of :mod:`nnsmc_pin.controllers.adaptation`); ``lambda1`` likewise. Both are
    the controller's :func:`~nnsmc_pin.controllers.gradient.descent_step`, and the samples
    where the slopes adapt are its law's dead-zone gate.

    Args:
        result: A run logged at every control period, with the controller's gains.
        controller: The controller of the run (its sensitivity, dead zone and nominal model).

    Raises:
        ConfigurationError: The run is logged more sparsely than its control period.
    """
    if not np.isclose(result.log_period, result.dt):
        raise ConfigurationError(
            f"descent_agreement needs every control sample; the run logs every "
            f"{result.log_period} s for a period of {result.dt} s. Run it with log_period=dt."
        )
    weights = np.stack([result.gains[name] for name in WEIGHT_NAMES], axis=1)  # (rows, 5, nv)
    if result.mode == "sampled":
        weights = np.concatenate([controller.initial_weights.values[None], weights[:-1]])
    q = result.q if result.q_measured is None else result.q_measured
    v = result.v if result.v_measured is None else result.v_measured
    e, edot = q - result.q_ref, v - result.v_ref
    law = controller.adaptation
    nv = q.shape[1]
    network = np.zeros((2, len(result.t), nv))
    full = np.zeros_like(network)
    active = np.zeros((len(result.t), nv), dtype=bool)
    for k in range(len(result.t)):
        ref = ReferenceSample(result.q_ref[k], result.v_ref[k], np.zeros(nv))
        f = controller.slope_feedforward(q[k], v[k], ref)
        sensitivity = controller.sensitivity.sensitivity(q[k])
        # The controller's own gradient (descent_step), ungated: both paths, no learning rates.
        arguments = (weights[k], e[k], edot[k], sensitivity, controller.offset_input)
        network[:, k] = descent_step(*arguments)[:2]
        full[:, k] = descent_step(*arguments, slope_feedforward=f)[:2]
        active[k] = law.active(e[k])[0]  # the slopes' dead zone, the law's gate
    samples = active.sum(axis=0)
    agree = np.sign(network) == np.sign(full)
    with np.errstate(invalid="ignore", divide="ignore"):
        fractions = (agree & active).sum(axis=1) / samples
    return DescentAgreement(samples, fractions[0], fractions[1])


class BoundOccupancy(NamedTuple):
    """Which weights end on a face of their box, per row of :data:`WEIGHT_NAMES`.

    Attributes:
        lower: Joints whose final weight equals its lower bound, per weight. Shape (5,).
        upper: The same for the upper bound. Shape (5,).
        joints: Number of joints.
    """

    lower: NDArray[np.int64]
    upper: NDArray[np.int64]
    joints: int

    def cells(self) -> list[str]:
        """One cell per weight: ``"2/3 up, 1/3 low"``, or ``"0/3"`` on no face."""
        cells = []
        for low, up in zip(self.lower.tolist(), self.upper.tolist()):
            parts = [f"{up}/{self.joints} up"] if up else []
            parts += [f"{low}/{self.joints} low"] if low else []
            cells.append(", ".join(parts) or f"0/{self.joints}")
        return cells


def bound_occupancy(controller: NeuralSlidingModeController) -> BoundOccupancy:
    """Which of the controller's current weights sit on their box (the projection clips exactly)."""
    values, box = controller.weights.values, controller.adaptation.box
    return BoundOccupancy(
        (values == box.lower).sum(axis=1), (values == box.upper).sum(axis=1), values.shape[1]
    )
