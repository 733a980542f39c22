"""The controller's model error relative to the plant: what the controller believes, eq. (2)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.model.nominal_file import NominalFile
from nnsmc_pin.model.robot import RobotModel
from nnsmc_pin.validation import check_scalar, finite_array


@dataclass(frozen=True)
class NominalModel:
    """How the controller's nominal model differs from the true robot.

    Attributes:
        mass_scale: Factor on each body's mass and rotational inertia, one or per joint
            (:meth:`RobotModel.perturbed`). Shape () or (nv,).
        length_scale: Factor on each link length, one or per joint. Shape () or (nv,).
        payload: Payload mass the controller knows about [kg], >= 0, carried where the plant's
            payload sits.
        model: Identified parameters (a ``[nominal] model`` file) whose inertias replace the
            robot's before the scales apply; None: the robot's own.
    """

    mass_scale: NDArray[np.float64] = field(default_factory=lambda: np.ones(()))
    length_scale: NDArray[np.float64] = field(default_factory=lambda: np.ones(()))
    payload: float = 0.0
    model: NominalFile | None = None

    def __post_init__(self) -> None:
        for name in ("mass_scale", "length_scale"):
            scale = finite_array(getattr(self, name), name)
            if scale.ndim > 1 or np.any(scale <= 0.0):
                raise ConfigurationError(
                    f"{name} must be a factor > 0, one or one per joint, got {scale.tolist()}."
                )
            object.__setattr__(self, name, scale)
        payload = check_scalar(
            self.payload, "The known payload", minimum=0.0, unit="kg", what="a mass >= 0"
        )
        object.__setattr__(self, "payload", payload)

    @property
    def exact(self) -> bool:
        """Whether the controller's model is the true robot without payload."""
        return bool(np.all(self.mass_scale == 1.0) and np.all(self.length_scale == 1.0)) and (
            self.payload == 0.0 and self.model is None
        )

    def of(
        self,
        robot: RobotModel,
        offset: ArrayLike = (0.0, 0.0, 0.0),
        frame: str | None = None,
        inertia_per_kg: ArrayLike | None = None,
    ) -> RobotModel:
        """The nominal model of ``robot``: identified inertias, scaled, then carrying the payload.

        Args:
            robot: The true robot, without payload.
            offset: The payload's centre of mass in ``frame`` [m]. Shape (3,).
            frame: Frame carrying the payload; the end effector when None.
            inertia_per_kg: Rotational inertia per kg of payload [m^2]; a point mass when None.
        """
        if self.exact:
            return robot
        if self.model is not None:
            robot = self.model.parameters.apply(robot)
        model = robot.perturbed(self.mass_scale, self.length_scale)
        if self.payload == 0.0:
            return model
        return model.with_payload(self.payload, offset, frame, inertia_per_kg)

    def metadata(self) -> dict[str, object]:
        """The model error as JSON-ready values, for a result's metadata."""
        fields: dict[str, object] = {
            "mass_scale": self.mass_scale.tolist(),
            "length_scale": self.length_scale.tolist(),
            "payload": self.payload,
        }
        if self.model is not None:  # only then, so that the runs of other scenarios keep their identity
            fields["model"] = str(self.model.path or "")
            fields["model_method"] = self.model.method
        return fields
