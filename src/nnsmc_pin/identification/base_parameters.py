"""Base parameters: the combinations of the full parameters that joint torques determine.

The columns of the stacked regressor ``W`` (N nv, p) are linearly dependent (a body's parameters
that no motion excites, and the ones that only enter in fixed combinations with its neighbours').
QR with column pivoting, ``W P = Q [R1 R2]``, on the regressor of a seeded random sample of states
gives the rank ``r`` and the independent columns ``W1 = W P[:, :r]``; the others are
``W2 = W1 R1^-1 R2``, so ``W pi = W1 beta`` with

    beta = K pi,    K = [I, R1^-1 R2] P^T      (shape (r, p))

(Gautier 1990's numerical base parameters). The structure of ``K`` comes from the kinematics
alone (no inertia enters the regressor), so one random sample holds for every trajectory of the
robot; entries below ``1e-10`` of the largest are rounded to zero, as round-off.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.identification.regressor import COULOMB_SMOOTHING, regressor
from nnsmc_pin.model.inertial_parameters import FrictionParameters, InertialParameters
from nnsmc_pin.model.robot import RobotModel

Vector = NDArray[np.float64]
Matrix = NDArray[np.float64]

RANK_TOLERANCE = 1e-8
"""A pivot ``|R_ii|`` below this fraction of ``|R_00|`` ends the rank (columns normalized first)."""

ROUND_OFF = 1e-10
"""Entries of ``R1^-1 R2`` below this (absolute) are zero."""


@dataclass(frozen=True)
class BaseParameters:
    """The base parameters of a robot: which full parameters they combine, and how.

    Attributes:
        full_names: The full parameters, as :meth:`InertialParameters.names`. Length p.
        independent: Indices of the independent columns, in pivot order. Shape (r,).
        dependent: Indices of the other columns. Shape (p - r,).
        combination: ``R1^-1 R2``: how each dependent column is made of the independent ones.
            Shape (r, p - r).
        joint_names: The robot's joints.
        friction: Whether the friction columns are part of the parameters.
        coulomb_smoothing: ``v_s`` [rad/s] of the Coulomb columns.
    """

    full_names: tuple[str, ...]
    independent: NDArray[np.intp]
    dependent: NDArray[np.intp]
    combination: Matrix
    joint_names: tuple[str, ...]
    friction: bool = True
    coulomb_smoothing: float = COULOMB_SMOOTHING

    @classmethod
    def of_robot(
        cls,
        robot: RobotModel,
        friction: bool = True,
        samples: int = 200,
        seed: int = 0,
        coulomb_smoothing: float = COULOMB_SMOOTHING,
    ) -> BaseParameters:
        """The base parameters of ``robot`` from ``samples`` seeded random states.

        Positions are uniform within the joint limits (within [-pi, pi] where a limit is
        infinite), velocities and accelerations standard normal.
        """
        if samples < 1:
            raise ConfigurationError(f"samples must be >= 1, got {samples}.")
        rng = np.random.default_rng(seed)
        lower = np.maximum(robot.model.lowerPositionLimit, -np.pi)
        upper = np.minimum(robot.model.upperPositionLimit, np.pi)
        q = rng.uniform(lower, upper, (samples, robot.nv))
        v = rng.normal(size=(samples, robot.nv))
        a = rng.normal(size=(samples, robot.nv))
        w = regressor(robot, q, v, a, friction, coulomb_smoothing)
        names = InertialParameters.from_robot(
            robot, FrictionParameters(np.zeros(robot.nv), np.zeros(robot.nv)) if friction else None
        ).names()
        return cls.from_regressor(w, names, tuple(robot.joint_names), friction, coulomb_smoothing)

    @classmethod
    def from_regressor(
        cls,
        w: Matrix,
        full_names: list[str] | tuple[str, ...],
        joint_names: tuple[str, ...],
        friction: bool = True,
        coulomb_smoothing: float = COULOMB_SMOOTHING,
    ) -> BaseParameters:
        """The base parameters that the columns of ``w`` (N nv, p) show."""
        import scipy.linalg  # here, not at the top: the CLI's start imports no scipy

        norms = np.linalg.norm(w, axis=0)
        # A column of round-off (a parameter no motion excites, ~1e-15) is zero, not normalized to 1.
        absent = norms <= ROUND_OFF * max(float(norms.max()), 1e-300)
        scale = np.where(absent, 1.0, norms)
        normalized = np.where(absent, 0.0, w / scale)
        _, r_matrix, pivots = scipy.linalg.qr(normalized, mode="economic", pivoting=True)
        diagonal = np.abs(np.diag(r_matrix))
        rank = int(np.sum(diagonal > RANK_TOLERANCE * diagonal[0])) if diagonal.size else 0
        if rank == 0:
            raise ConfigurationError("The regressor is zero: no parameter enters the torques.")
        r1, r2 = r_matrix[:rank, :rank], r_matrix[:rank, rank:]
        # Undo the column normalization: W2 = W1 R1^-1 R2 in the original columns.
        combination = scipy.linalg.solve_triangular(r1, r2)
        combination = combination * scale[pivots[rank:]][None, :] / scale[pivots[:rank]][:, None]
        biggest = np.abs(combination).max() if combination.size else 0.0
        combination[np.abs(combination) < ROUND_OFF * max(biggest, 1.0)] = 0.0
        return cls(
            tuple(full_names),
            pivots[:rank].copy(),
            pivots[rank:].copy(),
            combination,
            tuple(joint_names),
            friction,
            coulomb_smoothing,
        )

    @property
    def rank(self) -> int:
        """Number of base parameters."""
        return int(self.independent.size)

    @property
    def size(self) -> int:
        """Number of full parameters."""
        return len(self.full_names)

    @property
    def mapping(self) -> Matrix:
        """``K``, with ``beta = K pi``. Shape (r, p)."""
        k = np.zeros((self.rank, self.size))
        k[:, self.independent] = np.eye(self.rank)
        k[:, self.dependent] = self.combination
        return k

    @property
    def names(self) -> list[str]:
        """Each base parameter as its combination, e.g. ``joint2.mcz + 0.5 joint3.m``."""
        k = self.mapping
        names = []
        for row in k:
            terms = []
            for index in np.flatnonzero(row):
                coefficient = row[index]
                if abs(coefficient - round(coefficient)) < 1e-9:
                    coefficient = float(round(coefficient))
                name = self.full_names[index]
                if coefficient == 1.0:
                    terms.append(f"+ {name}")
                elif coefficient == -1.0:
                    terms.append(f"- {name}")
                else:
                    sign = "-" if coefficient < 0 else "+"
                    terms.append(f"{sign} {abs(coefficient):.6g} {name}")
            text = " ".join(terms)
            names.append(text[2:] if text.startswith("+ ") else text)
        return names

    def members(self, index: int) -> list[str]:
        """The full parameters that enter base parameter ``index``."""
        return [self.full_names[i] for i in np.flatnonzero(self.mapping[index])]

    def is_friction(self, index: int) -> bool:
        """Whether base parameter ``index`` is a friction coefficient alone."""
        members = self.members(index)
        return len(members) == 1 and members[0].rsplit(".", 1)[1] in ("viscous", "coulomb")

    def reduce(self, w: Matrix) -> Matrix:
        """The base regressor ``W1``, the independent columns of a full regressor. Shape (N nv, r)."""
        w = np.asarray(w, dtype=float)
        if w.ndim != 2 or w.shape[1] != self.size:
            raise ConfigurationError(
                f"The regressor needs {self.size} columns (the full parameters"
                f"{', with friction' if self.friction else ', no friction'}), got shape {w.shape}."
            )
        return w[:, self.independent]

    def of(self, full: ArrayLike) -> Vector:
        """``beta = K pi`` of full parameters ``pi`` (a vector, or :class:`InertialParameters`)."""
        vector = full.vector() if isinstance(full, InertialParameters) else np.asarray(full, float)
        if vector.shape != (self.size,):
            raise ConfigurationError(
                f"Full parameters need {self.size} entries ({self.full_names[0]} ...), got shape "
                f"{vector.shape}."
            )
        return self.mapping @ vector

    def full(self, beta: ArrayLike, prior: ArrayLike | None = None) -> Vector:
        """Full parameters with ``K pi = beta``: the nearest to ``prior`` (zero when None).

        ``pi = prior + K^+ (beta - K prior)``, the least change of the prior.
        """
        beta = np.asarray(beta, dtype=float)
        start = np.zeros(self.size) if prior is None else np.asarray(prior, dtype=float)
        k = self.mapping
        return start + np.linalg.lstsq(k, beta - k @ start, rcond=None)[0]

    def null_space_projector(self) -> Matrix:
        """``I - K^+ K``: the part of a full parameter change that no torque sees. Shape (p, p)."""
        k = self.mapping
        return np.eye(self.size) - np.linalg.pinv(k) @ k
