"""The paper's control laws vectorized over runs, for the batched simulator.

Each batched controller is built from scalar controllers of one class that share one nominal
model (:func:`batch_controllers` groups them), and evaluates exactly the arithmetic of the scalar
``torque`` and ``update`` on joint-major arrays: a state of ``m`` runs is ``q`` of shape (nv, m),
column ``j`` being run ``j`` (Pinocchio's ``*InParallel`` functions take that layout). The model
terms go through ``pin.rneaInParallel`` / ``pin.abaInParallel`` on a :class:`pin.ModelPool` of the
nominal model:

- ``M a + C(q, v) w + G`` by the two RNEA calls of :class:`ComputedTorque`;
- ``G(q) = rnea(q, 0, 0)``, where :class:`PDGravityController` calls
  ``computeGeneralizedGravity``;
- ``diag(M^-1(q))`` of :class:`ModelSensitivity` as ``aba(q, 0, e_j)[j]`` on the zero-gravity
  model, where the scalar path calls ``computeMinverse``.

The last two are the same quantities by other algorithms, so they agree with the scalar path to
rounding (about 1e-16 relative), not bit for bit.

Every method takes ``members``: the positions, among the controller's own runs, of the columns
passed in, or None for all of them in order. The batched simulator uses it for runs that step
alone (the adaptive integrator's masked lockstep).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from typing import ClassVar, cast

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from nnsmc_pin.controllers.adaptation import GradientAdaptation, NNSMCWeights, descent_step
from nnsmc_pin.controllers.base import Controller
from nnsmc_pin.controllers.nnsmc import NeuralSlidingModeController
from nnsmc_pin.controllers.pd import PDController, PDGravityController
from nnsmc_pin.controllers.sensitivity import ModelSensitivity
from nnsmc_pin.controllers.sliding_surface import slope_surface
from nnsmc_pin.controllers.smc import SlidingModeController
from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.trajectory import ReferenceSample

Batch = NDArray[np.float64]
"""Joint-major batch: shape (nv, m), one column per run."""
Members = NDArray[np.intp] | None

PARALLEL_BATCH = 64
"""Smallest batch handed to more than one thread: below it, waking the OpenMP team costs more
than it saves (measured: masked-lockstep iterations with a few runs ran 15x slower on 2 threads)."""


def threads_for(num_threads: int, batch: int) -> int:
    """Threads for a Pinocchio batch call of ``batch`` states."""
    return num_threads if batch >= PARALLEL_BATCH else 1


def _columns(values: Batch, members: Members) -> Batch:
    """The columns (last axis) of ``values`` for ``members``; the array itself for all runs."""
    return values if members is None else values[..., members]


class BatchedComputedTorque:
    """``M^(q) a + C^(q, v) w + G^(q)`` of one nominal model for many states at once.

    Args:
        model: The nominal Pinocchio model.
        num_threads: Threads of ``rneaInParallel`` / ``abaInParallel``.
    """

    def __init__(self, model: pin.Model, num_threads: int):
        self.num_threads = int(num_threads)
        self.nv = model.nv
        self._pool = pin.ModelPool(model, self.num_threads)
        no_gravity = model.copy()
        no_gravity.gravity = pin.Motion.Zero()
        self._pool_no_gravity = pin.ModelPool(no_gravity, self.num_threads)

    def with_difference(self, q: Batch, v: Batch, d: Batch, a: Batch) -> Batch:
        """``M(q) a + C(q, v) (v - d) + G(q)`` [N m], as :meth:`ComputedTorque.with_difference`."""
        half = 0.5 * d
        tau = pin.rneaInParallel(
            threads_for(self.num_threads, q.shape[1]), self._pool, q, v - half, a
        ).reshape(q.shape)
        tau -= pin.rneaInParallel(
            threads_for(self.num_threads, q.shape[1]), self._pool_no_gravity, q, half, np.zeros_like(q)
        ).reshape(q.shape)
        return tau

    def gravity(self, q: Batch) -> Batch:
        """``G^(q)`` [N m] by ``rnea(q, 0, 0)``. Shape (nv, m)."""
        zero = np.zeros_like(q)
        return pin.rneaInParallel(
            threads_for(self.num_threads, q.shape[1]), self._pool, q, zero, zero
        ).reshape(q.shape)

    def inverse_inertia_diagonal(self, q: Batch) -> Batch:
        """``diag(M^-1(q))`` [1/(kg m^2)] by ``aba(q, 0, e_j)[j]`` without gravity. Shape (nv, m)."""
        n, m = q.shape
        tiled = np.repeat(q, n, axis=1)  # column r n + j is run r, unit torque on joint j
        unit = np.tile(np.eye(n), (1, m))
        response = pin.abaInParallel(
            threads_for(self.num_threads, tiled.shape[1]),
            self._pool_no_gravity,
            tiled,
            np.zeros_like(tiled),
            unit,
        ).reshape(n, m * n)  # Pinocchio returns a vector for a batch of one
        return response.reshape(n, m, n).diagonal(axis1=0, axis2=2).T


class BatchedController(ABC):
    """A control law for ``m`` runs of one controller class and one nominal model.

    Attributes:
        runs: The global run indices of the columns, in order. Shape (m,).
        name: The scalar controllers' name (``pd``, ``pdg``, ``smc``, ``nnsmc``).
        dt: Control period [s].
    """

    name: ClassVar[str]
    scalar_type: ClassVar[type[Controller]]

    def __init__(self, controllers: Sequence[Controller], runs: Sequence[int], num_threads: int):
        self.runs = np.asarray(runs, dtype=np.intp)
        self.dt = controllers[0].dt
        self.nv = controllers[0].robot.nv
        self.num_threads = num_threads

    @staticmethod
    def _stack(controllers: Sequence[Controller], attribute: str) -> Batch:
        return np.stack([getattr(c, attribute) for c in controllers], axis=-1)

    def reset(self) -> None:
        """Return every run to its initial state."""

    @abstractmethod
    def torque(self, t: Batch, q: Batch, v: Batch, ref: ReferenceSample, members: Members) -> Batch:
        """Joint torques [N m] of the ``members`` runs. Every array shape (nv, len(members))."""

    def update(
        self, t: float, q: Batch, v: Batch, ref: ReferenceSample, tau: Batch, members: Members
    ) -> None:
        """One adaptation step of the ``members`` runs (a no-op for fixed gains)."""

    def adapted_gains(self) -> dict[str, Batch]:
        """Current adapted weights by name, each shape (nv, m); empty for fixed gains."""
        return {}


class BatchedPD(BatchedController):
    """:class:`PDController`, eq. (7), over runs."""

    name = "pd"
    scalar_type = PDController

    def __init__(self, controllers: Sequence[Controller], runs: Sequence[int], num_threads: int):
        super().__init__(controllers, runs, num_threads)
        self.kp = self._stack(controllers, "kp")
        self.kd = self._stack(controllers, "kd")

    def torque(self, t: Batch, q: Batch, v: Batch, ref: ReferenceSample, members: Members) -> Batch:
        """``Kp (q_d - q) + Kd (q_d' - q')`` [N m]."""
        return _columns(self.kp, members) * (ref.q - q) + _columns(self.kd, members) * (ref.v - v)


class BatchedPDGravity(BatchedPD):
    """:class:`PDGravityController` over runs; ``G^`` by ``rneaInParallel``."""

    name = "pdg"
    scalar_type = PDGravityController

    def __init__(self, controllers: Sequence[Controller], runs: Sequence[int], num_threads: int):
        super().__init__(controllers, runs, num_threads)
        self.dynamics = BatchedComputedTorque(controllers[0].robot.model, num_threads)

    def torque(self, t: Batch, q: Batch, v: Batch, ref: ReferenceSample, members: Members) -> Batch:
        """``G^(q) + Kp (q_d - q) + Kd (q_d' - q')`` [N m]."""
        tau = self.dynamics.gravity(q)
        tau += _columns(self.kp, members) * (ref.q - q)
        tau += _columns(self.kd, members) * (ref.v - v)
        return tau


class BatchedSMC(BatchedController):
    """:class:`SlidingModeController`, eq. (14), over runs."""

    name = "smc"
    scalar_type = SlidingModeController

    def __init__(self, controllers: Sequence[Controller], runs: Sequence[int], num_threads: int):
        super().__init__(controllers, runs, num_threads)
        self.slope = self._stack(controllers, "slope")
        self.robust_gain = self._stack(controllers, "robust_gain")
        self.switching_gain = self._stack(controllers, "switching_gain")
        self.dynamics = BatchedComputedTorque(controllers[0].robot.model, num_threads)

    def torque(self, t: Batch, q: Batch, v: Batch, ref: ReferenceSample, members: Members) -> Batch:
        """SMC torque [N m], eq. (14), in the scalar law's order of operations."""
        slope = _columns(self.slope, members)
        s, edot = slope_surface(slope, q, v, ref)
        tau = self.dynamics.with_difference(q, v, s, ref.a - slope * edot)
        tau -= _columns(self.switching_gain, members) * np.tanh(s)
        tau -= _columns(self.robust_gain, members) * s
        return tau


class BatchedNNSMC(BatchedController):
    """:class:`NeuralSlidingModeController` with :class:`ModelSensitivity`, over runs.

    The weights are a (5, nv, m) block, rows as in :data:`WEIGHT_NAMES`; learning rates, box,
    dead zones and bias input are per run.
    """

    name = "nnsmc"
    scalar_type = NeuralSlidingModeController

    def __init__(self, controllers: Sequence[Controller], runs: Sequence[int], num_threads: int):
        super().__init__(controllers, runs, num_threads)
        for c in controllers:
            assert isinstance(c, NeuralSlidingModeController)
            if type(c.sensitivity) is not ModelSensitivity:
                raise ConfigurationError(
                    f"The batched NNSMC supports only ModelSensitivity, got {c.sensitivity!r}; "
                    "run this controller through simulate()."
                )
            if type(c.adaptation) is not GradientAdaptation:
                raise ConfigurationError(
                    f"The batched NNSMC supports only GradientAdaptation, got {c.adaptation!r}; "
                    "run this controller through simulate()."
                )
        nnsmc = [c for c in controllers if isinstance(c, NeuralSlidingModeController)]
        self.initial = np.stack([c.initial_weights.values for c in nnsmc], axis=-1)
        laws = [c.adaptation for c in nnsmc if isinstance(c.adaptation, GradientAdaptation)]
        self.rates = np.stack([law.learning_rates for law in laws], axis=-1)
        self.lower = np.stack([c.adaptation.box.lower for c in nnsmc], axis=-1)
        self.upper = np.stack([c.adaptation.box.upper for c in nnsmc], axis=-1)
        self.offset_input = np.array([c.adaptation.offset_input for c in nnsmc])
        # Thresholds on e^2 (E = e^2 / 2 > dead zone) and dq/dtau = dt^2/2 diag(M^-1), as the
        # scalar GradientAdaptation and ModelSensitivity compute them.
        self.gain_threshold = np.array([2.0 * c.adaptation.gain_dead_zone for c in nnsmc])
        self.slope_threshold = np.array([2.0 * c.adaptation.slope_dead_zone for c in nnsmc])
        self.sensitivity_scale = np.array(
            [0.5 * cast(ModelSensitivity, c.sensitivity).dt ** 2 for c in nnsmc]
        )
        self.dynamics = BatchedComputedTorque(controllers[0].robot.model, num_threads)
        self.weights = self.initial.copy()
        """The current weights, shape (5, nv, m); :meth:`torque` reads them at every call."""

    def reset(self) -> None:
        """Restore the initial weights."""
        self.weights = self.initial.copy()

    def torque(self, t: Batch, q: Batch, v: Batch, ref: ReferenceSample, members: Members) -> Batch:
        """NNSMC torque [N m] with the current weights, as the scalar ``torque``."""
        weights = NNSMCWeights(_columns(self.weights, members))
        w = weights.values
        lambda_eqv = weights.lambda_eqv
        difference, edot = slope_surface(lambda_eqv, q, v, ref)
        s = w[1] * difference
        tau = self.dynamics.with_difference(q, v, difference, ref.a - lambda_eqv * edot)
        tau -= w[2] * s  # Eq. (22)-(23)
        tau -= w[3] * np.tanh(s)
        tau -= w[4] * _columns(self.offset_input, members)
        return tau

    def update(
        self, t: float, q: Batch, v: Batch, ref: ReferenceSample, tau: Batch, members: Members
    ) -> None:
        """One step of eq. (35)-(39) for the ``members`` runs, as ``GradientAdaptation``.

        The scalar law skips a run whose joints all lie inside both dead zones; here the dead-zone
        gates zero its step instead, which leaves the weights unchanged all the same.
        """
        values = _columns(self.weights, members).copy()
        sensitivity = _columns(self.sensitivity_scale, members) * (
            self.dynamics.inverse_inertia_diagonal(q)
        )
        e, edot = q - ref.q, v - ref.v
        e_squared = e * e
        step = descent_step(
            values,
            e,
            edot,
            sensitivity,
            _columns(self.offset_input, members),
            _columns(self.rates, members),
            slope_active=e_squared > _columns(self.slope_threshold, members),
            gain_active=e_squared > _columns(self.gain_threshold, members),
        )
        values += step
        np.maximum(values, _columns(self.lower, members), out=values)
        np.minimum(values, _columns(self.upper, members), out=values)
        if members is None:
            self.weights = values
        else:
            self.weights[..., members] = values

    def adapted_gains(self) -> dict[str, Batch]:
        """The five weights and ``lambda_eqv``, each shape (nv, m), as the scalar law names them."""
        return NNSMCWeights(self.weights).as_dict()


BATCHED: tuple[type[BatchedController], ...] = (BatchedPD, BatchedPDGravity, BatchedSMC, BatchedNNSMC)
"""Batched laws, matched to scalar controllers by exact class."""


def has_batched_law(controller: Controller) -> bool:
    """Whether :func:`batch_controllers` accepts ``controller``.

    True for the exact classes of :data:`BATCHED`; an NNSMC also needs its default
    :class:`ModelSensitivity` and :class:`GradientAdaptation`.
    """
    if type(controller) not in {cls.scalar_type for cls in BATCHED}:
        return False
    if isinstance(controller, NeuralSlidingModeController):
        return (
            type(controller.sensitivity) is ModelSensitivity
            and type(controller.adaptation) is GradientAdaptation
        )
    return True


def batch_controllers(
    controllers: Sequence[Controller], num_threads: int = 2
) -> list[BatchedController]:
    """Group scalar controllers by class and nominal model into batched laws.

    Runs whose nominal models are equal (``pin.Model ==``) share one pool, so a sweep over model
    errors costs one group per distinct nominal model.

    Args:
        controllers: One controller per run, in run order; each class must be in :data:`BATCHED`
            (subclasses such as ``nnsmc_fd`` are refused, their laws differ).
        num_threads: Threads of the Pinocchio batch calls.

    Returns:
        The batched laws; together their ``runs`` cover ``range(len(controllers))`` once.

    Raises:
        ConfigurationError: A controller has no batched law.
    """
    by_type = {cls.scalar_type: cls for cls in BATCHED}
    groups: list[tuple[type[BatchedController], pin.Model, list[int]]] = []
    for run, controller in enumerate(controllers):
        cls = by_type.get(type(controller))
        if cls is None:
            raise ConfigurationError(
                f"No batched law for {type(controller).__name__} (run {run}); the batched "
                f"simulator supports {[c.scalar_type.__name__ for c in BATCHED]}. Run it with "
                "simulate()."
            )
        model = controller.robot.model
        for group_cls, group_model, members in groups:
            if group_cls is cls and (group_model is model or group_model == model):
                members.append(run)
                break
        else:
            groups.append((cls, model, [run]))
    return [cls([controllers[i] for i in members], members, num_threads) for cls, _, members in groups]
