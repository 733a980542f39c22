"""One controller of a sweep: a registry controller, its label and its gain overrides."""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any

import numpy as np

from nnsmc_pin.controllers.adaptation import default_learning_rates
from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.scenario.gain_tables import constructor_options
from nnsmc_pin.sweep.axes import RATE_SCALES
from nnsmc_pin.sweep.run_identity import jsonable


@dataclass(frozen=True)
class ControllerEntry:
    """One controller of a sweep: a registry controller with its gain overrides.

    Attributes:
        label: Name in the results, e.g. ``"nnsmc"`` or a variant such as ``"nnsmc-fast"``.
        controller: Registry name (:data:`~nnsmc_pin.controllers.registry.CONTROLLERS`).
        gains: Constructor keyword arguments as canonical JSON (hashable); NNSMC also takes the
            :data:`RATE_SCALES` factors.
    """

    label: str
    controller: str
    gains: str = "{}"

    @classmethod
    def make(cls, label: str, controller: str, gains: dict[str, Any] | None = None) -> ControllerEntry:
        """Build an entry from a gain dictionary (numbers, lists or arrays)."""
        return cls(label, controller, json.dumps(gains or {}, sort_keys=True, default=jsonable))

    @property
    def gain_table(self) -> dict[str, Any]:
        """The gain overrides as a dictionary."""
        return json.loads(self.gains)

    def constructor_gains(self, dt: float, nv: int) -> dict[str, Any]:
        """Keyword arguments for :func:`make_controller`, learning-rate scales resolved.

        Args:
            dt: Control period [s].
            nv: Number of joints.
        """
        gains = constructor_options(self.gain_table)  # a box table becomes a WeightBox
        scales = {key: gains.pop(key) for key in RATE_SCALES if key in gains}
        if scales:
            if self.controller != "nnsmc":
                raise ConfigurationError(
                    f"Controller {self.label!r} ({self.controller}) has {sorted(scales)}, which only "
                    "the nnsmc controller takes."
                )
            rates = np.array(gains.get("learning_rates", default_learning_rates(dt, nv)), dtype=float)
            rates = np.broadcast_to(rates, (5, nv)).copy()
            rates *= scales.get("learning_rate_scale", 1.0)
            rates[:2] *= scales.get("slope_rate_scale", 1.0)
            rates[2:] *= scales.get("gain_rate_scale", 1.0)
            gains["learning_rates"] = rates
        return gains
