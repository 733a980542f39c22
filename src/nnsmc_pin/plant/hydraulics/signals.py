"""The bench's signals for a run's log, and what a logged sample says of its state and energy."""

from __future__ import annotations

from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.plant.hydraulics import supply
from nnsmc_pin.plant.hydraulics.balances import ENERGIES, OIL_FLOWS, ledger_signals
from nnsmc_pin.plant.hydraulics.parts import BenchParts, kinematics, split, volumes
from nnsmc_pin.plant.hydraulics.rates import terms

Vector = NDArray[np.float64]


class SimulationLog(Protocol):
    """What :func:`logged_state` reads of a run's result."""

    q: Vector
    v: Vector
    signals: dict[str, Vector]


SIGNALS = (
    "p_a",
    "p_b",
    "spool",
    "valve_command",
    "stop_torque",
    "valve_saturated",
    "content_a",
    "content_b",
    *(f"oil_{name}" for name in OIL_FLOWS),
    *(f"energy_{name}" for name in ENERGIES),
    "supply",
)
"""The names of :func:`signals`, the extra signals of a run's log; ``supply`` has the columns of
:data:`~nnsmc_pin.plant.hydraulics.balances.SUPPLY_SIGNAL`, the others one per joint."""


def signals(parts: BenchParts) -> dict[str, Vector]:
    """The hydraulic signals of the current state, for the run's log (:data:`SIGNALS`).

    Each shape (n,): ``p_a, p_b`` [Pa], ``spool`` [-] (``x_v``), ``valve_command`` [-] (``u``,
    unsaturated), ``stop_torque`` [N m], ``valve_saturated`` (1 where ``|u| >= 1``), the
    contents ``content_a, content_b`` [m^3] and the ledger's ``oil_*`` [m^3] and ``energy_*``
    [J] (:mod:`.balances`); ``supply`` shape (5,).
    """
    x, n = parts.state, parts.nv
    _, _, c_a, c_b, x_v, _, p_supply = split(n, x)
    now = terms(parts, x, parts.tau_ref)
    values = (
        now.p_a,
        now.p_b,
        x_v.copy(),
        now.command,
        now.stop_torque,
        (np.abs(now.command) >= 1.0).astype(float),
        c_a.copy(),
        c_b.copy(),
    )
    logged = dict(zip(SIGNALS[:8], values, strict=True))
    logged.update(ledger_signals(parts.ledger, n))
    logged["supply"] = np.concatenate((p_supply, parts.ledger[-4:]))
    return logged


def logged_state(n: int, result: SimulationLog, row: int) -> Vector:
    """The state of n joints at a run's logged sample ``row``, as far as its log holds it.

    The spools' velocities, which nothing logged needs, are zero.
    """
    logged = result.signals
    return np.concatenate(
        (
            result.q[row],
            result.v[row],
            logged["content_a"][row],
            logged["content_b"][row],
            logged["spool"][row],
            np.zeros(n),
            logged["supply"][row, :1],
        )
    )


def stored_energy(parts: BenchParts, x: Vector) -> float:
    """Energy [J] stored in the oil and the accumulator's gas at state ``x``.

    The chambers', the supply's oil and the gas, gauge and relative to the tank (:mod:`.chamber`).
    """
    n, oil, pt = parts.nv, parts.oil, parts.parameters.fluid.tank_pressure
    y, _ = kinematics(parts, x[:n])
    volume_a, volume_b = volumes(parts.arrays, y)
    chambers = oil.stored_energy(x[2 * n : 3 * n], volume_a, pt).sum()
    chambers += oil.stored_energy(x[3 * n : 4 * n], volume_b, pt).sum()
    p_s, spec = float(x[6 * n]), parts.supply
    if not spec.pump:
        return float(chambers)
    node = supply.content(spec, oil, p_s) * (
        float(oil.energy(np.array(p_s))) - float(oil.enthalpy(np.array(pt)))
    )
    return float(chambers + node + supply.gas_energy(spec, p_s))
