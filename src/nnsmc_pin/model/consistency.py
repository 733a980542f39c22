"""Numerical checks of the model: Pinocchio against the corrected Appendix A, and physics properties.

Used by ``nnsmc-pin check-model`` and by the test suite. The symbolic (sympy) derivation that backs
the errata lives in the tests, so that the library does not depend on sympy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.model import appendix_a
from nnsmc_pin.model.params import ManipulatorParams
from nnsmc_pin.model.robot import RobotModel, require_paper_structure
from nnsmc_pin.trajectory import SinusoidalReference, SplineReference

APPENDIX_TOLERANCE = 1e-9
"""Largest deviation allowed between Pinocchio and the corrected Appendix A (absolute, SI units)."""

SKEW_TOLERANCE = 1e-6
"""Largest entry allowed in N + N^T, N = Mdot - 2C; Mdot by central differences."""


@dataclass(frozen=True)
class Check:
    """One numerical check.

    Attributes:
        name: What was checked.
        value: The measured figure.
        tolerance: Bound the figure must stay below, or above when ``at_least`` is set.
        at_least: Whether the figure must exceed the tolerance instead.
    """

    name: str
    value: float
    tolerance: float
    at_least: bool = False

    @property
    def passed(self) -> bool:
        """Whether the figure is on the right side of the tolerance."""
        if not np.isfinite(self.value):
            return False
        return self.value > self.tolerance if self.at_least else self.value <= self.tolerance


def random_states(count: int, seed: int = 0) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Seeded random states: q uniform in [-pi, pi), v normal with 2 rad/s deviation.

    Returns:
        ``(q, v)``, each of shape (count, 3).
    """
    rng = np.random.default_rng(seed)
    return rng.uniform(-np.pi, np.pi, (count, 3)), rng.normal(0.0, 2.0, (count, 3))


def mass_matrix_rate(
    robot: RobotModel, q: NDArray[np.float64], v: NDArray[np.float64], step: float = 1e-6
) -> NDArray[np.float64]:
    """dM/dt along velocity ``v`` by central differences. Shape (nv, nv)."""
    return (robot.mass_matrix(q + step * v) - robot.mass_matrix(q - step * v)) / (2.0 * step)


def skew_defect(robot: RobotModel, q: NDArray[np.float64], v: NDArray[np.float64]) -> float:
    """Largest entry of ``N + N^T``, ``N = Mdot - 2C``: zero for a Christoffel C."""
    n = mass_matrix_rate(robot, q, v) - 2.0 * robot.coriolis_matrix(q, v)
    return float(np.abs(n + n.T).max())


def appendix_deviations(
    robot: RobotModel, params: ManipulatorParams, count: int = 500, seed: int = 0
) -> dict[str, float]:
    """Largest absolute deviation, Pinocchio vs corrected Appendix A, over seeded random states.

    Returns:
        Deviations of ``"M"`` [kg m^2], ``"C"`` [kg m^2/s], ``"G"`` [N m] and ``"C v"`` [N m].
    """
    require_paper_structure(robot)
    worst = dict.fromkeys(("M", "C", "G", "C v"), 0.0)
    for q, v in zip(*random_states(count, seed), strict=True):
        c_ref = appendix_a.coriolis_matrix(params, q, v)
        c_pin = robot.coriolis_matrix(q, v)
        pairs = {
            "M": (robot.mass_matrix(q), appendix_a.mass_matrix(params, q)),
            "C": (c_pin, c_ref),
            "G": (robot.gravity(q), appendix_a.gravity(params, q)),
            "C v": (c_pin @ v, c_ref @ v),
        }
        for key, (ours, theirs) in pairs.items():
            worst[key] = max(worst[key], float(np.abs(ours - theirs).max()))
    return worst


def printed_coriolis_defects(
    robot: RobotModel, params: ManipulatorParams, count: int = 500, seed: int = 0
) -> tuple[float, float]:
    """How far Appendix A's C as printed (the omitted C22 read as zero) is from a valid one.

    Returns:
        ``(max |C_printed v - C v| [N m], max |N + N^T|, N = Mdot - 2 C_printed)`` over seeded
        random states; both are zero for a valid Christoffel factorization.
    """
    require_paper_structure(robot)
    product = skew = 0.0
    for q, v in zip(*random_states(count, seed), strict=True):
        printed = appendix_a.printed_coriolis_matrix(params, q, v)
        product = max(product, float(np.abs((printed - robot.coriolis_matrix(q, v)) @ v).max()))
        n = mass_matrix_rate(robot, q, v) - 2.0 * printed
        skew = max(skew, float(np.abs(n + n.T).max()))
    return product, skew


def is_inertia_singular(q: NDArray[np.float64], tolerance: float = 1e-12) -> bool:
    """Whether M(q) of the paper's model is singular.

    ``det M = m11 * m3 l2^2 l3^2 (m2 + m3 sin^2 q3)``; the second factor is positive whenever
    ``m2 > 0``, and ``m11 = m2 (l2 s2)^2 + m3 (l2 s2 + l3 s23)^2`` vanishes exactly when both point
    masses lie on the joint-1 axis: ``sin q2 = 0`` and ``sin q3 = 0`` (both links vertical, in any
    ``q1``). Nowhere else is M singular.
    """
    return bool(abs(np.sin(q[1])) < tolerance and abs(np.sin(q[2])) < tolerance)


def condition_numbers(
    robot: RobotModel, reference: SinusoidalReference | SplineReference, times: NDArray[np.float64]
) -> NDArray[np.float64]:
    """2-norm condition number of M(q_d(t)) at each time. Shape (len(times),)."""
    return np.array([np.linalg.cond(robot.mass_matrix(q)) for q in reference.positions(times)])


def model_checks(
    robot: RobotModel, params: ManipulatorParams, count: int = 500, seed: int = 0
) -> list[Check]:
    """All checks of ``nnsmc-pin check-model``, each with its measured figure and tolerance."""
    checks = [
        Check(f"max |{key}_pinocchio - {key}_appendix| over {count} states", value, APPENDIX_TOLERANCE)
        for key, value in appendix_deviations(robot, params, count, seed).items()
    ]
    q_all, v_all = random_states(count, seed + 1)
    symmetry = skew = 0.0
    min_eig = np.inf
    for q, v in zip(q_all, v_all, strict=True):
        m = robot.mass_matrix(q)
        symmetry = max(symmetry, float(np.abs(m - m.T).max()))
        min_eig = min(min_eig, float(np.linalg.eigvalsh(m).min()))
        skew = max(skew, skew_defect(robot, q, v))
    checks.append(Check("max |M - M^T|", symmetry, 1e-14))
    checks.append(
        Check(
            "min eigenvalue of M [kg m^2] (random states miss the singular set)",
            min_eig,
            0.0,
            at_least=True,
        )
    )
    checks.append(
        Check("max |N + N^T|, N = Mdot - 2C, Mdot by central differences", skew, SKEW_TOLERANCE)
    )
    return checks
