"""Neural-network sliding mode control, Sections 3.2-3.3: SMC whose slopes and gains adapt online.

Per joint ``i`` the network (Figure 4) has inputs ``(e_i, e_i')`` (eq. 18), first-layer weights
``lambda_i1, lambda_i2`` giving ``s_i`` (eq. 19-20), a hidden layer ``(s_i, tanh s_i, K_o)``
(eq. 21) and output weights ``k_i1, k_i2, k_i3`` giving ``u_i`` (eq. 22-23). The applied torque is

    tau = C^(q, q') q_s' + G^(q) + M^(q) q_s'' + u,
    q_s' = q_d' - lambda_eqv e,  q_s'' = q_d'' - lambda_eqv e',  lambda_eqv = lambda1 / lambda2,

i.e. eq. (14) with the current equivalent slope (eq. 41) and the network output in place of the
robust term. The controller is a composition: the network (a :func:`sliding_surface`, the hidden
layer with its bias input ``K_o`` and the output weights), an :class:`AdaptationLaw`
(:class:`GradientAdaptation` by default), a :class:`PlantSensitivity`, and the weights as explicit
state (:class:`NNSMCWeights`). ``K_o`` is part of the network's structure (eq. 21), so it is the
controller's: the law is given it at every step, as it is given the network's inputs ``e, e'``.

There is one NNSMC class. Its variants are registered configurations
(:mod:`nnsmc_pin.controllers.registry`) that compose it with another sensitivity or law:
``nnsmc_fd`` (:func:`~.finite_difference_nnsmc.FiniteDifferenceNNSMC`) and ``nnsmc_auto``
(:func:`~.learning_rate.AutoLearningRateNNSMC`).

Our reading of Table 2's "Ko = diag(0.001, ...)": ``K_o`` is a unit bias input (``K_o = 1``) and 0.001
is the initial offset gain ``k_i3`` (Figure 9c plots "offset gains"). Both are parameters.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nnsmc_pin.boundary import kernel_spec_of
from nnsmc_pin.controllers.adaptation import (
    GAIN_DEAD_ZONE,
    SLOPE_DEAD_ZONE,
    AdaptationLaw,
    AdaptationSpec,
    GradientAdaptation,
    default_learning_rates,
)
from nnsmc_pin.controllers.base import Controller, libm_tanh, scalar_parameter
from nnsmc_pin.controllers.computed_torque import ComputedTorque, require_vector_space
from nnsmc_pin.controllers.gradient import DEFAULT_GRADIENT_PATH
from nnsmc_pin.controllers.sensitivity import (
    FiniteDifferenceSensitivity,
    ModelSensitivity,
    PlantSensitivity,
    SensitivitySpec,
)
from nnsmc_pin.controllers.sliding_surface import sliding_surface, slope_surface
from nnsmc_pin.controllers.table2 import (
    TABLE2_OFFSET_INPUT,
)
from nnsmc_pin.controllers.weights import NNSMCWeights, WeightBox, initial_weights
from nnsmc_pin.exceptions import ConfigurationError, KernelUnsupported
from nnsmc_pin.model.robot import RobotModel
from nnsmc_pin.trajectory import ReferenceSample

Vector = NDArray[np.float64]


@dataclass(frozen=True)
class NNSMCSpec:
    """The kernel record of the NNSMC (``nnsmc.hpp``).

    The weights at the start of the run, shape (5, nv), the network's bias input K_o of eq. (21), and the
    records of the law and the sensitivity it is composed with.
    """

    weights: Vector
    offset_input: float
    adaptation: AdaptationSpec
    sensitivity: SensitivitySpec


@dataclass(frozen=True)
class NNSMCState:
    """The adapted state after a kernel run.

    The weights (5, nv), the normalized law's mean square (5, nv; empty for the gradient law) and the
    finite-difference sensitivity's estimate and history (the fields of the same names of
    :class:`~.sensitivity.FiniteDifferenceSensitivitySpec`).
    """

    weights: Vector
    mean_square: Vector
    estimate: Vector
    q_previous: Vector
    tau_previous: Vector
    tau_before: Vector
    observed: int


class NeuralSlidingModeController(Controller):
    """NNSMC: sliding mode control with online gradient adaptation of slopes and gains.

    :meth:`torque` reads the weights; :meth:`update` performs one step of the adaptation law,
    by default eq. (35)-(39). Defaults are Table 2's initial values; the learning rates, dead zones
    and box are our choice (see :mod:`nnsmc_pin.controllers.adaptation`).

    Args:
        robot: Nominal model, eq. (2).
        dt: Control period [s].
        lambda1: Initial surface weight of ``e`` [1/s], > 0. Shape () or (nv,). Table 2.
        lambda2: Initial surface weight of ``e'`` [-], > 0. Shape () or (nv,). Table 2.
        k1: Initial linear gain (SMC's K) [N m s/rad], >= 0. Table 2.
        k2: Initial tanh gain (SMC's alpha) [N m], >= 0. Table 2.
        k3: Initial offset gain [N m], >= 0. Table 2 "Ko" (our reading).
        offset_input: The network's bias input K_o of eq. (21) [-], finite. Default 1 (our reading
            of Table 2). The adaptation law differentiates the network with it, eq. (37).
        learning_rates: Per-step eta for (lambda1, lambda2, k1, k2, k3), >= 0. Shape (5,) or
            (5, nv). Default :func:`default_learning_rates` (our choice, scaled by 1/dt).
        gain_dead_zone: epsilon_s [rad^2]: gains adapt only where ``e_i^2/2 > epsilon_s``. Default
            one encoder count of error.
        slope_dead_zone: epsilon_e [rad^2]: slopes adapt only where ``e_i^2/2 > epsilon_e``.
            Default two encoder counts of error.
        box: Admissible weights. Default :meth:`WeightBox.around` the initial weights.
        gradient_path: Path of the slope gradients, ``"network"`` (eq. 38-39, the default) or
            ``"full"`` (also through the feed-forward's ``lambda_eqv``); see
            :mod:`nnsmc_pin.controllers.adaptation`.
        sensitivity: Estimator of ``dq_i/dtau_i``. Default :class:`ModelSensitivity`. The default
            learning rates assume its scale, ``dt^2 / (2 M_ii)``; the finite-difference ratio is
            orders of magnitude larger, so scale the rates down if you use it.
        adaptation: The adaptation law, e.g. a
            :class:`~nnsmc_pin.controllers.learning_rate.NormalizedGradientAdaptation`. Default a
            :class:`GradientAdaptation` built from learning_rates, the dead zones, box and
            gradient_path; a given law carries them itself, so they must then be left out.

    Attributes:
        name: ``nnsmc``, or the name of the registered configuration that built the controller
            (``nnsmc_fd``, ``nnsmc_auto``); results carry it.
        offset_input: K_o [-], eq. (21).
    """

    name = "nnsmc"
    torque_jumps = True  # the weights step at each control instant
    gain_bounds = {"lambda1": "> 0", "lambda2": "> 0", "k1": ">= 0", "k2": ">= 0", "k3": ">= 0"}

    def __init__(
        self,
        robot: RobotModel,
        dt: float,
        lambda1: ArrayLike | None = None,
        lambda2: ArrayLike | None = None,
        k1: ArrayLike | None = None,
        k2: ArrayLike | None = None,
        k3: ArrayLike | None = None,
        offset_input: float | None = None,
        learning_rates: ArrayLike | None = None,
        gain_dead_zone: float | None = None,
        slope_dead_zone: float | None = None,
        box: WeightBox | None = None,
        sensitivity: PlantSensitivity | None = None,
        adaptation: AdaptationLaw | None = None,
        gradient_path: str | None = None,
    ):
        super().__init__(robot, dt)
        require_vector_space(robot)
        n = robot.nv
        initial = initial_weights(n, lambda1, lambda2, k1, k2, k3)
        self.offset_input = scalar_parameter(
            TABLE2_OFFSET_INPUT if offset_input is None else offset_input,
            "offset_input",
            "the network's bias input K_o of eq. (21) [-]",
        )
        law_arguments = {
            "learning_rates": learning_rates,
            "gain_dead_zone": gain_dead_zone,
            "slope_dead_zone": slope_dead_zone,
            "box": box,
            "gradient_path": gradient_path,
        }
        if adaptation is None:
            adaptation = GradientAdaptation(
                default_learning_rates(self.dt, n) if learning_rates is None else learning_rates,
                GAIN_DEAD_ZONE if gain_dead_zone is None else gain_dead_zone,
                SLOPE_DEAD_ZONE if slope_dead_zone is None else slope_dead_zone,
                box or WeightBox.around(initial),
                DEFAULT_GRADIENT_PATH if gradient_path is None else gradient_path,
            )
        elif not isinstance(adaptation, AdaptationLaw):
            raise ConfigurationError(
                f"adaptation must be an AdaptationLaw such as GradientAdaptation, got {adaptation!r}."
            )
        else:
            given = [name for name, value in law_arguments.items() if value is not None]
            if given:
                raise ConfigurationError(
                    f"Pass {', '.join(given)} to the adaptation law, not to the controller: "
                    f"{adaptation!r} already has its own."
                )
        box = adaptation.box
        if box.lower.shape != (5, n):
            raise ConfigurationError(f"box must have shape (5, {n}), got {box.lower.shape}.")
        if not box.contains(initial):
            raise ConfigurationError(
                f"Initial weights {initial.values.tolist()} lie outside the box [{box.lower.tolist()}, "
                f"{box.upper.tolist()}]. Widen the box or change the initial weights."
            )
        self.adaptation = adaptation
        self.sensitivity = sensitivity or ModelSensitivity(robot, self.dt)
        self.initial_weights = initial
        self._dynamics = ComputedTorque(robot)
        self.weights = initial.copy()
        """The current weights: the controller's state. :meth:`torque` reads them at every call,
        so they may be edited in place or replaced."""

    def __repr__(self) -> str:
        w = self.weights
        return (
            f"{type(self).__name__}(name={self.name!r}, lambda1={w.lambda1.tolist()}, "
            f"lambda2={w.lambda2.tolist()}, k1={w.k1.tolist()}, k2={w.k2.tolist()}, "
            f"k3={w.k3.tolist()}, offset_input={self.offset_input}, dt={self.dt}, "
            f"sensitivity={self.sensitivity!r}, adaptation={self.adaptation!r})"
        )

    def reset(self) -> None:
        """Restore the initial weights, clear the sensitivity estimator and the law's history."""
        self.weights = self.initial_weights.copy()
        self.sensitivity.reset()
        self.adaptation.reset()

    def network_output(self, weights: NNSMCWeights, e: Vector, edot: Vector) -> Vector:
        """``u = -k1 s - k2 tanh(s) - k3 K_o`` [N m], eq. (19)-(23), for given weights. Shape (nv,)."""
        s = sliding_surface(weights.lambda1, weights.lambda2, e, edot)
        u = weights.k1 * s
        u += weights.k2 * libm_tanh(s)
        u += weights.k3 * self.offset_input  # Eq. (21): the hidden layer's bias input
        return -u

    def model_torque(self, q: Vector, v: Vector, ref: ReferenceSample, lambda_eqv: Vector) -> Vector:
        """``C^ q_s' + G^ + M^ q_s''`` [N m] with slope ``lambda_eqv`` [1/s]. Shape (nv,)."""
        difference, edot = slope_surface(lambda_eqv, q, v, ref)  # v - q_s'
        return self._dynamics.with_difference(q, v, difference, ref.a - lambda_eqv * edot)

    def torque(self, t: float, q: Vector, v: Vector, ref: ReferenceSample) -> Vector:
        """NNSMC torque [N m] with the current weights. Shape (nv,)."""
        weights = self.weights
        w = weights.values
        lambda_eqv = weights.lambda_eqv  # Eq. (41), from the same weights as the gains below
        # v - q_s' = e' + lambda_eqv e, and s = lambda2 (e' + lambda_eqv e), eq. (19), (41).
        difference, edot = slope_surface(lambda_eqv, q, v, ref)
        s = w[1] * difference
        tau = self._dynamics.with_difference(q, v, difference, ref.a - lambda_eqv * edot)
        tau -= w[2] * s  # Eq. (22)-(23)
        tau -= w[3] * libm_tanh(s)
        tau -= w[4] * self.offset_input
        return tau

    def update(self, t: float, q: Vector, v: Vector, ref: ReferenceSample, tau: Vector) -> None:
        """One adaptation step, eq. (35)-(39); then the sensitivity estimator sees the sample."""
        sensitivity = self.sensitivity.sensitivity(q)
        e, edot = q - ref.q, v - ref.v
        law = self.adaptation
        feedforward = self._dynamics.slope_feedforward(q, v, e, edot) if law.full_gradient else None
        law.step_in_place(self.weights.values, e, edot, sensitivity, feedforward, self.offset_input)
        self.sensitivity.observe(q, tau)

    def slope_feedforward(self, q: Vector, v: Vector, ref: ReferenceSample) -> Vector:
        """``dtau_ff_i/dlambda_eqv_i`` [N m s] of the model part, the full gradient's second path.

        Shape (nv,). See :meth:`ComputedTorque.slope_feedforward`.
        """
        return self._dynamics.slope_feedforward(q, v, q - ref.q, v - ref.v)

    def adapted_gains(self) -> dict[str, Vector]:
        """``lambda1``, ``lambda2``, ``k1``, ``k2``, ``k3`` and ``lambda_eqv``, each shape (nv,)."""
        return self.weights.as_dict()

    def kernel_spec(self) -> NNSMCSpec:
        """What the kernel's ``nnsmc.hpp`` runs.

        The network and its composition, each part's own record (:mod:`nnsmc_pin.boundary`).  Raises:
        KernelUnsupported: The law or the sensitivity is not built in, or the model sensitivity is built
        on another model than the controller's.
        """
        sensitivity = self.sensitivity
        if isinstance(sensitivity, ModelSensitivity) and sensitivity.robot is not self.robot:
            raise KernelUnsupported(
                "the ModelSensitivity is built on another model than the controller's"
            )
        return NNSMCSpec(
            weights=self.weights.values,
            offset_input=self.offset_input,
            adaptation=kernel_spec_of(self.adaptation, "adaptation law", builtin="built in"),
            sensitivity=kernel_spec_of(sensitivity, "sensitivity", builtin="built in"),
        )

    def restore_state(self, state: NNSMCState) -> None:
        """Take the adapted state a kernel run ended with, as after a Python run."""
        self.weights.values[...] = state.weights
        mean_square = getattr(self.adaptation, "mean_square", None)  # the normalized law's
        if mean_square is not None:
            mean_square[...] = state.mean_square
        if isinstance(self.sensitivity, FiniteDifferenceSensitivity):
            observed = state.observed
            self.sensitivity.restore(
                state.estimate,
                (
                    state.q_previous if observed >= 1 else None,
                    state.tau_previous if observed >= 1 else None,
                    state.tau_before if observed >= 2 else None,
                ),
            )
