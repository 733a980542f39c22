"""The hydraulic bench of Section 5: servo valves, chambers and actuators under the arm.

One module per concept: :mod:`.parameters` (the bench's parameters), :mod:`.parameter_file` (their
TOML and its schema), :mod:`.servo_valve` (spool and metering edges), :mod:`.chamber` (the oil with
its air, its vapour pressure and its energy), :mod:`.port_valves` (the chambers' relief and check
valves), :mod:`.supply` (pump, relief valve and accumulator), :mod:`.rotary_actuator` (joints 1-2),
:mod:`.cylinder_actuator` (joint 3, eq. 3-6), :mod:`.end_stop`, :mod:`.seal_friction` (the seals'
Stribeck friction), :mod:`.inner_loop` (torque command to valve command), :mod:`.balances` (the
oil and energy ledger) and :mod:`.plant` (the :class:`HydraulicPlant`), whose concepts are
:mod:`.parts`, :mod:`.assembly`, :mod:`.rates`, :mod:`.stepping`, :mod:`.sampled_loop`,
:mod:`.linear_analysis`, :mod:`.signals` and :mod:`.bench_spec`.

These modules are the reference. The compiled kernel has a header for each, in
``src/cpp/nnsmc/plant/hydraulics/``, with the same operations in the same order;
``tests/test_hydraulics.py`` holds the two equal.
"""

from nnsmc_pin.plant.hydraulics.balances import energy_balance, oil_balance
from nnsmc_pin.plant.hydraulics.linear_analysis import choose_substeps
from nnsmc_pin.plant.hydraulics.parameter_file import load_hydraulic_parameters
from nnsmc_pin.plant.hydraulics.parameters import HydraulicParameters
from nnsmc_pin.plant.hydraulics.plant import HydraulicPlant

__all__ = [
    "HydraulicParameters",
    "HydraulicPlant",
    "choose_substeps",
    "energy_balance",
    "load_hydraulic_parameters",
    "oil_balance",
]
