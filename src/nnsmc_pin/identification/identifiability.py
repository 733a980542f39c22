"""Which base parameters the data determine: estimates, standard errors, and what is not identified.

A base parameter counts as identified when its relative standard error ``se / |estimate|`` is
below :data:`RELATIVE_STD_THRESHOLD` (10 %). One that is not is reported as "not identified at
this noise" with its standard error, never as a bare number: a friction coefficient of
0.002 N m under 2 % torque noise (joint 1 of the paper's arm) comes out with a standard error
larger than itself. The test is relative: a parameter whose true value is zero (a product of
inertia of a symmetric link) reads as not identified even with a small absolute standard error,
which the report prints beside it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.identification.estimators import Estimate

RELATIVE_STD_THRESHOLD = 0.1
"""A base parameter is identified when its standard error is below this fraction of its value."""


@dataclass(frozen=True)
class ParameterIdentifiability:
    """One base parameter.

    Attributes:
        name: Its combination of full parameters (:attr:`BaseParameters.names`).
        estimate: The estimate (SI units).
        standard_error: Its standard error.
        relative_std: ``standard_error / |estimate|`` (inf for a zero estimate).
        identifiable: ``relative_std`` below the threshold.
        members: The full parameters that enter it.
        friction: Whether it is a friction coefficient.
    """

    name: str
    estimate: float
    standard_error: float
    relative_std: float
    identifiable: bool
    members: tuple[str, ...]
    friction: bool


@dataclass(frozen=True)
class IdentifiabilityReport:
    """The identifiability of every base parameter of an estimate.

    Attributes:
        method: The estimator.
        parameters: One entry per base parameter.
        threshold: The relative standard error bound used.
        residual_rms: The fit's residual RMS per joint [N m].
        joint_names: The joints.
    """

    method: str
    parameters: tuple[ParameterIdentifiability, ...]
    threshold: float
    residual_rms: tuple[float, ...]
    joint_names: tuple[str, ...]

    @classmethod
    def of(cls, estimate: Estimate, threshold: float = RELATIVE_STD_THRESHOLD) -> IdentifiabilityReport:
        """The report of ``estimate``, which must carry its base parameters.

        Raises:
            ConfigurationError: The estimate has no base parameters, or a threshold <= 0.
        """
        base = estimate.base
        if base is None:
            raise ConfigurationError(
                "The identifiability report needs an estimate with its base parameters."
            )
        if not threshold > 0.0:
            raise ConfigurationError(f"The threshold must be > 0, got {threshold!r}.")
        entries = []
        for index, (name, value, error) in enumerate(
            zip(base.names, estimate.beta, estimate.standard_errors, strict=True)
        ):
            relative = float(error / abs(value)) if value != 0.0 else float("inf")
            entries.append(
                ParameterIdentifiability(
                    name,
                    float(value),
                    float(error),
                    relative,
                    relative < threshold,
                    tuple(base.members(index)),
                    base.is_friction(index),
                )
            )
        return cls(
            estimate.method,
            tuple(entries),
            threshold,
            tuple(float(x) for x in estimate.residual_rms),
            base.joint_names,
        )

    @property
    def unidentified(self) -> list[ParameterIdentifiability]:
        """The base parameters the data do not determine."""
        return [p for p in self.parameters if not p.identifiable]

    def lines(self) -> list[str]:
        """The report as text lines, for the command line."""
        identified = sum(p.identifiable for p in self.parameters)
        lines = [
            f"{self.method}: {identified} of {len(self.parameters)} base parameters identified "
            f"(relative standard error < {self.threshold:g})",
            "residual RMS [N m]: "
            + ", ".join(
                f"{j} {r:.4g}" for j, r in zip(self.joint_names, self.residual_rms, strict=True)
            ),
        ]
        for p in self.parameters:
            if p.identifiable:
                lines.append(
                    f"  {p.estimate:+.6g} +- {p.standard_error:.2g} "
                    f"({100 * p.relative_std:.2g} %)  {p.name}"
                )
            else:
                lines.append(
                    f"  not identified at this noise (std {p.standard_error:.2g}, "
                    f"{'>1000' if p.relative_std > 10 else f'{100 * p.relative_std:.3g}'} % of the "
                    f"estimate)  {p.name}"
                )
        return lines

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready fields; a parameter not identified has ``estimate`` None (its value kept apart)."""
        return {
            "method": self.method,
            "threshold": self.threshold,
            "residual_rms": list(self.residual_rms),
            "joint_names": list(self.joint_names),
            "parameters": [
                {
                    "name": p.name,
                    "identifiable": p.identifiable,
                    "estimate": p.estimate if p.identifiable else None,
                    "unreliable_estimate": None if p.identifiable else p.estimate,
                    "standard_error": p.standard_error,
                    "relative_std": p.relative_std if np.isfinite(p.relative_std) else None,
                    "members": list(p.members),
                    "friction": p.friction,
                }
                for p in self.parameters
            ],
        }
