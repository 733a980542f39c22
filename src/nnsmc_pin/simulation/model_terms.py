"""A model's rigid-body terms evaluated by the dynamics a native run would use.

The native engine evaluates ``M``, ``C``, ``G``, ``aba`` and ``M^-1`` either by Pinocchio's generic
algorithms or by the code generated from them for the model
(:mod:`~nnsmc_pin.simulation.generated_dynamics`). :func:`dynamics_terms` gives a user (or a test)
the same numbers, by the same choice, without reaching into the kernel.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nnsmc_pin.exceptions import ConfigurationError, GeneratedDynamicsError
from nnsmc_pin.model.robot import RobotModel
from nnsmc_pin.simulation import compiled_kernel, generated_dynamics
from nnsmc_pin.simulation.kernel_models import native_model
from nnsmc_pin.user_warnings import warn_user

Vector = NDArray[np.float64]
Matrix = NDArray[np.float64]


@dataclass(frozen=True)
class DynamicsTerms:
    """The rigid-body terms of one state.

    Attributes:
        dynamics: What evaluated them: ``"generated"`` or ``"pinocchio"``.
        mass: ``M(q)`` [kg m^2, kg], symmetric. Shape (nv, nv).
        coriolis: ``C(q, v)``, Pinocchio's Christoffel form. Shape (nv, nv).
        gravity: ``G(q)`` [N m, N]. Shape (nv,).
        acceleration: ``aba(q, v, tau) = M^-1 (tau - C v - G)`` [rad/s^2, m/s^2]. Shape (nv,).
        mass_inverse: ``M(q)^-1``, symmetric. Shape (nv, nv).
    """

    dynamics: str
    mass: Matrix
    coriolis: Matrix
    gravity: Vector
    acceleration: Vector
    mass_inverse: Matrix


def dynamics_terms(
    robot: RobotModel,
    q: ArrayLike,
    v: ArrayLike | None = None,
    tau: ArrayLike | None = None,
    dynamics: str | None = None,
) -> DynamicsTerms:
    """``M``, ``C``, ``G``, ``aba`` and ``M^-1`` of ``robot`` at one state, as a native run has them.

    Args:
        robot: The model.
        q: Joint positions [rad, m]. Shape (nq,).
        v: Joint velocities [rad/s, m/s], zero by default. Shape (nv,).
        tau: Joint torques [N m, N] for ``aba``, zero by default. Shape (nv,).
        dynamics: ``"generated"``, ``"pinocchio"``, or None for a run's default: generated where
            the model's library builds, else Pinocchio's algorithms with one warning.

    Returns:
        The terms, with ``dynamics`` saying which evaluation made them.

    Raises:
        ConfigurationError: ``dynamics`` is not one of the two, or the compiled kernel is missing.
        GeneratedDynamicsError: ``dynamics="generated"`` and the library does not build or load.
        StateError: A state of the wrong shape or not finite.
    """
    if dynamics is not None and dynamics not in generated_dynamics.DYNAMICS:
        raise ConfigurationError(
            f"dynamics must be one of {generated_dynamics.DYNAMICS} or None, got {dynamics!r}."
        )
    if not compiled_kernel.available():
        raise ConfigurationError(
            f"The rigid-body terms of a native run need the compiled kernel: "
            f"{compiled_kernel._IMPORT_ERROR}. Reinstall with a C++ compiler present (pip install .), "
            "or evaluate Pinocchio's terms with RobotModel.mass_matrix, gravity, ...."
        )
    q = robot.check_configuration(q)
    v = np.zeros(robot.nv) if v is None else robot.check_velocity(v)
    tau = np.zeros(robot.nv) if tau is None else robot.check_velocity(tau, "tau")
    chosen = dynamics or "generated"
    try:
        model = native_model(robot, chosen)
    except GeneratedDynamicsError as e:
        if dynamics is not None:
            raise
        warn_user(f"{e} The terms are Pinocchio's algorithms instead.")
        chosen, model = "pinocchio", native_model(robot, "pinocchio")
    terms = compiled_kernel._core.Dynamics(model)
    return DynamicsTerms(
        dynamics=chosen,
        mass=_symmetric(terms.mass(q)),
        coriolis=np.array(terms.coriolis(q, v)),
        gravity=np.array(terms.gravity(q)),
        acceleration=np.array(terms.forward(q, v, tau)),
        mass_inverse=_symmetric(terms.minverse(q)),
    )


def _symmetric(upper: Matrix) -> Matrix:
    """The full matrix of one whose upper triangle is filled (Pinocchio's C++ fills only that)."""
    upper = np.array(upper)
    return np.triu(upper) + np.triu(upper, 1).T
