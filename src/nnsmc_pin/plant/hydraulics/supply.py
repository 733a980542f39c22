"""The supply: a fixed-displacement pump, its relief valve, the pressure line and an accumulator.

One node at the supply pressure ``p_s`` feeds every servo valve's pressure edge (Jelali and Kroll
2003, sec. 3.6, the constant-flow supply with a relief valve). Its oil content (the unit of
:mod:`.chamber`) is that of the rigid line volume ``V_l`` and of the accumulator's oil::

    c_s(p_s) = (V_l + V_o(p_s)) / sigma(p_s),    V_o = V_0 - V_g,   V_g = V_0 (P_0 / P_s)^(1/n)

with the gas at pre-charge ``P_0`` (absolute) filling ``V_0`` below it (``V_o = 0``: the poppet
closes) and compressed polytropically with exponent ``n`` above. The node's pressure is its state::

    p_s' = (Q_p - Q_r(p_s) - sum of the valves' supply-edge flows) / (dc_s / dp_s)

with the pump's constant delivery ``Q_p`` and the relief flow ``Q_r = Q_p max(p_s - p_r, 0) /
dp_o`` (the relief passes the pump's full flow at ``p_r + dp_o``; ``p_r`` is the fluid's supply
pressure). The gas stores ``E_g = (P_s V_g - P_0 V_0)/(n - 1) - p_atm V_o`` (``P_0 V_0 ln(V_0 / V_g)
- p_atm V_o`` for ``n = 1``), gauge like :mod:`.chamber`'s energies. ``model = "ideal"`` keeps
``p_s`` constant: an unlimited source.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from nnsmc_pin.plant.hydraulics.chamber import Oil
from nnsmc_pin.plant.hydraulics.parameters import (
    ATMOSPHERIC_PRESSURE,
    FluidParameters,
    SupplyParameters,
)


@dataclass(frozen=True)
class SupplySpec:
    """The kernel record of the supply (``supply.hpp``).

    Whether the pump model runs (else an ideal supply), the pump's flow [m^3/s], the relief's
    cracking pressure [Pa] and slope [m^3/(s Pa)], the line volume [m^3], the accumulator's gas
    volume [m^3], pre-charge [Pa] absolute and polytropic exponent [-].
    """

    pump: bool
    pump_flow: float
    relief_pressure: float
    relief_slope: float
    line_volume: float
    accumulator_volume: float
    accumulator_precharge: float
    accumulator_exponent: float


def supply_spec(supply: SupplyParameters, fluid: FluidParameters) -> SupplySpec:
    """The record of a bench's supply; the relief cracks at the fluid's supply pressure."""
    return SupplySpec(
        pump=supply.model == "pump",
        pump_flow=supply.pump_flow,
        relief_pressure=fluid.supply_pressure,
        relief_slope=supply.pump_flow / supply.relief_override,
        line_volume=supply.line_volume,
        accumulator_volume=supply.accumulator_volume,
        accumulator_precharge=supply.accumulator_precharge + ATMOSPHERIC_PRESSURE,
        accumulator_exponent=supply.accumulator_exponent,
    )


def start_pressure(spec: SupplySpec) -> float:
    """``p_s`` [Pa] with the valves closed: the relief passing the pump's flow (or ``p_r``)."""
    if not spec.pump:
        return spec.relief_pressure
    return spec.relief_pressure + spec.pump_flow / spec.relief_slope


def gas_volume(spec: SupplySpec, p: float) -> float:
    """``V_g`` [m^3] of the accumulator's gas at gauge supply pressure ``p`` [Pa]."""
    absolute = p + ATMOSPHERIC_PRESSURE
    if spec.accumulator_volume == 0.0 or absolute <= spec.accumulator_precharge:
        return spec.accumulator_volume
    return spec.accumulator_volume * (spec.accumulator_precharge / absolute) ** (
        1.0 / spec.accumulator_exponent
    )


def content(spec: SupplySpec, oil: Oil, p: float) -> float:
    """``c_s(p)`` [m^3]: the oil content of the line and the accumulator."""
    stored = spec.line_volume + spec.accumulator_volume - gas_volume(spec, p)
    return stored / float(oil.specific_volume(np.array(p)))


def capacitance(spec: SupplySpec, oil: Oil, p: float) -> float:
    """``dc_s / dp_s`` [m^3/Pa] of the supply node at gauge ``p`` [Pa]."""
    sigma = float(oil.specific_volume(np.array(p)))
    gas = gas_volume(spec, p)
    absolute = p + ATMOSPHERIC_PRESSURE
    filling = 0.0  # dV_o/dp: the gas yields above its pre-charge
    if spec.accumulator_volume > 0.0 and absolute > spec.accumulator_precharge:
        filling = gas / (spec.accumulator_exponent * absolute)
    stored = spec.line_volume + spec.accumulator_volume - gas
    return filling / sigma + stored * float(oil.compressibility(np.array(p))) / (sigma * sigma)


def relief_flow(spec: SupplySpec, p: float) -> float:
    """``Q_r`` [m^3/s] of the supply relief valve at gauge ``p`` [Pa]."""
    return spec.relief_slope * max(p - spec.relief_pressure, 0.0)


def gas_energy(spec: SupplySpec, p: float) -> float:
    """``E_g`` [J] stored in the accumulator's gas at gauge ``p`` [Pa], gauge-referenced."""
    gas = gas_volume(spec, p)
    if spec.accumulator_volume == 0.0 or gas == spec.accumulator_volume:
        return 0.0
    absolute, n = p + ATMOSPHERIC_PRESSURE, spec.accumulator_exponent
    charge = spec.accumulator_precharge * spec.accumulator_volume
    if n == 1.0:
        work = charge * math.log(spec.accumulator_volume / gas)
    else:
        work = (absolute * gas - charge) / (n - 1.0)
    return work - ATMOSPHERIC_PRESSURE * (spec.accumulator_volume - gas)
