"""The bench's oil and energy ledger: what every element passes, and the balances it closes.

The plant integrates, beside its state, the cumulative oil (content, :mod:`.chamber`'s unit
[m^3]) and energy [J] that each element passes, with the same stages and weights as the state
(:meth:`~nnsmc_pin.plant.hydraulics.plant.HydraulicPlant.advance`). A run's log carries the
ledger at every logged sample as signals, so its balances can be checked afterwards:

* **Oil, per chamber.** ``c_a(t) - c_a(0) = valve_a - leakage - relief_a + check_a`` and
  ``c_b(t) - c_b(0) = valve_b + leakage - relief_b + check_b``: the contents are states whose
  rates are those sums, so the balance closes to rounding.
* **Oil, supply node** (pump model). ``c_s(t) - c_s(0) = pump - supply_relief - sum of the
  supply draws``, to the integration's accuracy (its state is the pressure).
* **Energy.** The pump's delivery equals the dissipation of every valve edge, leakage, relief
  and check valve, the work on the pistons (``p_a V_a' + p_b V_b'``, which the arm receives), and
  the change of the energy stored in the chambers and the supply (oil and gas), to the
  integration's accuracy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

Vector = NDArray[np.float64]

OIL_FLOWS = (
    "valve_a",
    "valve_b",
    "leakage",
    "relief_a",
    "relief_b",
    "check_a",
    "check_b",
    "supply_draw",
)
"""Per joint, the cumulative oil [m^3] that passes: the servo valve into chamber a and into b,
the cross-port leakage from a to b, the port relief valves out of a and b, the check valves into
a and b, and the servo valve's draw from the supply."""

ENERGIES = ("valve_loss", "leakage_loss", "relief_loss", "check_loss", "work")
"""Per joint, the cumulative energy [J]: dissipated in the servo valve's edges, the leakage, the
relief valves and the check valves, and the work done on the piston."""

SUPPLY_LEDGER = ("pump_oil", "supply_relief_oil", "pump_energy", "supply_relief_energy")
"""The supply's cumulative oil [m^3] delivered by the pump and passed by its relief valve, and
the energy [J] the pump delivers and the relief dissipates."""

SUPPLY_SIGNAL = ("supply_pressure", *SUPPLY_LEDGER)
"""The columns of the ``supply`` signal: the supply pressure [Pa] and :data:`SUPPLY_LEDGER`."""


def ledger_size(n: int) -> int:
    """Entries of the ledger vector of ``n`` joints: the per-joint blocks, then the supply's."""
    return (len(OIL_FLOWS) + len(ENERGIES)) * n + len(SUPPLY_LEDGER)


def ledger_signals(ledger: Vector, n: int) -> dict[str, Vector]:
    """The ledger vector as named per-joint signals, ``oil_<flow>`` and ``energy_<name>``."""
    names = [f"oil_{name}" for name in OIL_FLOWS] + [f"energy_{name}" for name in ENERGIES]
    return {name: ledger[i * n : (i + 1) * n].copy() for i, name in enumerate(names)}


@dataclass(frozen=True)
class OilBalance:
    """The chambers' oil balance of a run: stored change against the ledger's flows.

    Attributes:
        stored: ``c(t_end) - c(0)`` of chambers a and b [m^3], shape (2, n).
        passed: The ledger's net inflow over the run [m^3], shape (2, n).
        through: The oil that passed each chamber's elements, all taken positive [m^3], (2, n).
    """

    stored: Vector
    passed: Vector
    through: Vector

    @property
    def relative_error(self) -> Vector:
        """``|stored - passed| / through`` per chamber, shape (2, n)."""
        return np.abs(self.stored - self.passed) / np.maximum(self.through, 1e-300)


def oil_balance(signals: dict[str, Vector]) -> OilBalance:
    """The oil balance of a run's logged signals (their first and last rows)."""
    first, last = 0, -1

    def total(name: str) -> Vector:
        return signals[f"oil_{name}"][last] - signals[f"oil_{name}"][first]

    into_a = total("valve_a") - total("leakage") - total("relief_a") + total("check_a")
    into_b = total("valve_b") + total("leakage") - total("relief_b") + total("check_b")
    stored = np.array(
        [
            signals["content_a"][last] - signals["content_a"][first],
            signals["content_b"][last] - signals["content_b"][first],
        ]
    )
    through = np.array(
        [
            sum(abs(total(n)) for n in ("valve_a", "leakage", "relief_a", "check_a")),
            sum(abs(total(n)) for n in ("valve_b", "leakage", "relief_b", "check_b")),
        ]
    )
    return OilBalance(stored, np.array([into_a, into_b]), through)


@dataclass(frozen=True)
class EnergyBalance:
    """The bench's energy balance over a run [J].

    Attributes:
        delivered: The pump's (or the ideal supply's) delivery.
        dissipated: Dissipation in every servo-valve edge, leakage, relief and check valve, and
            the supply's relief valve.
        work: The work done on the pistons (what the arm receives).
        stored: The change of the energy stored in the chambers, the supply's oil and the gas.
    """

    delivered: float
    dissipated: float
    work: float
    stored: float

    @property
    def relative_error(self) -> float:
        """``|delivered - dissipated - work - stored| / delivered``."""
        residual = self.delivered - self.dissipated - self.work - self.stored
        return abs(residual) / max(abs(self.delivered), 1e-300)


def energy_balance(signals: dict[str, Vector], stored_start: float, stored_end: float) -> EnergyBalance:
    """The energy balance of a run's logged ledger.

    ``stored_start`` and ``stored_end`` [J] are the stored energy at its first and last logged
    samples (:meth:`~nnsmc_pin.plant.hydraulics.plant.HydraulicPlant.stored_energy`).
    """

    def total(name: str) -> float:
        values = signals[f"energy_{name}"]
        return float(values[-1].sum() - values[0].sum())

    supply = signals["supply"]
    column = {name: i for i, name in enumerate(SUPPLY_SIGNAL)}
    delivered = float(supply[-1, column["pump_energy"]] - supply[0, column["pump_energy"]])
    vented = float(
        supply[-1, column["supply_relief_energy"]] - supply[0, column["supply_relief_energy"]]
    )
    dissipated = sum(total(n) for n in ("valve_loss", "leakage_loss", "relief_loss", "check_loss"))
    return EnergyBalance(delivered, dissipated + vented, total("work"), stored_end - stored_start)
