"""The interface every controller shares.

A controller maps a measured state and a reference sample to a joint torque [N m]. Computing the
torque and adapting the weights are separate steps: :meth:`Controller.torque` never changes the
controller, and :meth:`Controller.update` performs one adaptation step (a no-op for fixed-gain
controllers). The simulator calls, at every sample ``k``::

    tau_k = controller.torque(t_k, q_k, v_k, ref_k)
    controller.update(t_k, q_k, v_k, ref_k, tau_k)   # skipped when the weights are frozen

so it can log :meth:`Controller.adapted_gains` at each step and tests can freeze the adaptation.

Every subclass's ``torque`` and ``update`` check the shapes of their arguments in one place, here
(:meth:`Controller.__init_subclass__`): a ``q`` of the wrong shape raises
:class:`~nnsmc_pin.exceptions.StateError` naming the expected and the actual shape, for every
controller, instead of a broadcasting error deep in its law or in Pinocchio.
"""

from __future__ import annotations

import functools
import math
from abc import ABC, abstractmethod
from collections.abc import Callable
from typing import Any, ClassVar, TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nnsmc_pin.exceptions import ConfigurationError, StateError
from nnsmc_pin.model.robot import RobotModel
from nnsmc_pin.trajectory import ReferenceSample
from nnsmc_pin.validation import check_scalar, finite_array, positive_time

Method = TypeVar("Method", bound=Callable[..., Any])


def _joint_vector(value: Any, name: str, nv: int, scalar: bool = False) -> Any:
    """``value`` itself when it is a float array of shape (nv,), else checked and converted.

    With ``scalar``, a number stands for every joint (a reference's ``v`` or ``a`` of 0).
    """
    if isinstance(value, np.ndarray) and value.shape == (nv,) and value.dtype == np.float64:
        return value  # the simulator's case, at every step: no copy, no finiteness scan
    array = np.asarray(value)
    if scalar and array.ndim == 0 and array.dtype.kind in "biuf":
        return np.full(nv, float(array))
    if array.dtype.kind in "biuf" and array.shape != (nv,):
        raise StateError(
            f"{name} must have shape ({nv},), one value per joint of the controller's model, got "
            f"shape {array.shape}: {array}."
        )
    return finite_array(value, name, (nv,)) if array.dtype.kind not in "biuf" else array.astype(float)


def _checked_state(method: Method) -> Method:
    """Wrap ``torque`` or ``update`` so that ``q``, ``v``, the reference (and ``tau``) are checked."""

    @functools.wraps(method)
    def checked(self: Controller, t: float, q: Any, v: Any, ref: Any, *rest: Any, **named: Any) -> Any:
        nv = self.robot.nv
        q, v = _joint_vector(q, "q", nv), _joint_vector(v, "v", nv)
        if not isinstance(ref, tuple) or len(ref) != 3:
            raise StateError(
                f"ref must be a ReferenceSample(q, v, a), each of shape ({nv},) or a number for "
                f"every joint, got {type(ref).__name__}."
            )
        fields = tuple(_joint_vector(x, f"ref.{n}", nv, scalar=True) for x, n in zip(ref, "qva"))
        if any(checked is not given for checked, given in zip(fields, ref)):
            ref = ReferenceSample(*fields)
        rest = tuple(_joint_vector(x, "tau", nv) for x in rest)
        if "tau" in named:
            named["tau"] = _joint_vector(named["tau"], "tau", nv)
        return method(self, t, q, v, ref, *rest, **named)

    checked.__wrapped_checked__ = True  # type: ignore[attr-defined]
    return checked  # type: ignore[return-value]


class Controller(ABC):
    """Base class of the joint-space tracking controllers.

    Attributes:
        robot: The controller's *nominal* (estimated) model, eq. (2). It knows neither the payload
            nor the friction of the true plant.
        dt: Control period [s].
    """

    name: str
    """Short name used on the command line, in scenario tables, file names and results: ``pd``,
    ``pdg``, ``smc``, ``nnsmc``. A class attribute; a registered configuration of a class (e.g.
    ``nnsmc_fd``, :mod:`nnsmc_pin.controllers.registry`) gives its instances its own name."""

    torque_jumps: bool = True
    """Whether :meth:`update` can change the torque law at a control instant (adapted weights, or
    an internal state stepped once per period), so that in continuous mode the closed loop's right
    side jumps there and the integrator must restart. A fixed-gain law declares False: its torque is
    continuous in time between and across the instants. A class attribute; a controller that does
    not declare it is taken to jump."""

    gain_bounds: ClassVar[dict[str, str]] = {}
    """The per-joint gains the constructor validates with :func:`gain_vector`, by keyword, each with
    its bound: ``"> 0"``, or ``">= 0"`` where zero is allowed. A class attribute, declared beside the
    constructor that checks it; the registry hands it on
    (:attr:`~nnsmc_pin.controllers.registry.ControllerConfig.gain_bounds`), and the tests of every
    registered controller read it from there: each gain is refused when not finite, of the wrong
    shape, negative or, for ``"> 0"``, zero, and ``__repr__`` shows it."""

    def __init_subclass__(cls, **kwargs: Any) -> None:
        """Check the shapes of the state given to the subclass's own ``torque`` and ``update``."""
        super().__init_subclass__(**kwargs)
        for name in ("torque", "update"):
            method = cls.__dict__.get(name)
            if callable(method) and not getattr(method, "__wrapped_checked__", False):
                setattr(cls, name, _checked_state(method))

    def __init__(self, robot: RobotModel, dt: float):
        self.robot = robot
        self.dt = positive_time(dt, "dt")

    def reset(self) -> None:
        """Return the controller to its initial state (initial gains, empty memory)."""

    @abstractmethod
    def torque(
        self, t: float, q: NDArray[np.float64], v: NDArray[np.float64], ref: ReferenceSample
    ) -> NDArray[np.float64]:
        """Joint torque [N m] for measured state ``(q, v)`` at time ``t`` [s]. Shape (nv,)."""

    def update(
        self,
        t: float,
        q: NDArray[np.float64],
        v: NDArray[np.float64],
        ref: ReferenceSample,
        tau: NDArray[np.float64],
    ) -> None:
        """One adaptation step, given the torque ``tau`` [N m] applied from ``t`` on."""

    def adapted_gains(self) -> dict[str, NDArray[np.float64]]:
        """Current online-adapted weights, by name, each of shape (nv,); empty if none."""
        return {}


# The base's no-op update too: a fixed-gain law's update is called with the same arguments.
Controller.update = _checked_state(Controller.update)  # type: ignore[method-assign]


def libm_tanh(x: ArrayLike) -> NDArray[np.float64]:
    """``tanh`` of each entry by the C library's ``tanh``, as the kernel's ``tanh_into``; ``x``'s shape.

    numpy's vectorized ``tanh`` (its own SIMD code in numpy 2) differs from the C library's by an
    ulp for about a quarter of the arguments. On paper-sim such ulps in the SMC's torque parted the
    two engines' Dormand-Prince step sizes near the vertical pose and the runs by 3.8e-6 rad over
    40 s, even with Pinocchio's calls in both (``docs/guides/engines.md``), so the laws call this one.
    """
    array = np.asarray(x, dtype=float)
    return np.array([math.tanh(value) for value in array.ravel().tolist()]).reshape(array.shape)


def gain_vector(value: ArrayLike, name: str, n: int, allow_zero: bool = False) -> NDArray[np.float64]:
    """Validate a diagonal gain: a number or one entry per joint, finite and positive.

    Args:
        value: The gain; a scalar is used for every joint.
        name: Gain name for the error message, e.g. ``"kp"``.
        n: Number of joints.
        allow_zero: Whether zero entries are allowed.

    Returns:
        The gain as a float array. Shape (n,).

    Raises:
        ConfigurationError: Wrong length, non-finite, negative, or zero when not allowed.
    """
    try:
        array = np.asarray(value, dtype=float)
        array = np.broadcast_to(array, (n,)).copy() if array.ndim == 0 else array
    except (TypeError, ValueError) as e:
        raise ConfigurationError(f"Gain {name} must be numeric, got {value!r}.") from e
    if array.shape != (n,):
        raise ConfigurationError(
            f"Gain {name} must be a number or a list of {n} numbers (one per joint), got shape "
            f"{array.shape}: {array}."
        )
    if not np.all(np.isfinite(array)):
        raise ConfigurationError(f"Gain {name} must be finite, got {array}.")
    if np.any(array < 0.0) or (not allow_zero and np.any(array == 0.0)):
        bound = ">= 0" if allow_zero else "> 0"
        raise ConfigurationError(f"Gain {name} must be {bound} for every joint, got {array}.")
    return array


def scalar_parameter(
    value: object, name: str, meaning: str, minimum: float | None = None, strict: bool = False
) -> float:
    """Validate a scalar parameter: a real number (not a bool or a string), finite, bounded below.

    A controller's wording of :func:`~nnsmc_pin.validation.check_scalar`, the one scalar check.

    Args:
        value: The parameter as passed by the caller.
        name: Parameter name for the error message, e.g. ``"gain_dead_zone"``.
        meaning: What it is, with its unit, for the error message, e.g. ``"a threshold [rad^2]"``.
        minimum: Lower bound, or None for any finite number.
        strict: Whether ``value`` must exceed ``minimum`` rather than reach it.

    Returns:
        The value as a float.

    Raises:
        ConfigurationError: Not a real number, not finite, or below ``minimum``.
    """
    return check_scalar(
        value,
        name,
        minimum=None if strict else minimum,
        above=minimum if strict else None,
        what=f"{meaning}: a finite number"
        + ("" if minimum is None else f" {'>' if strict else '>='} {minimum:g}"),
    )
