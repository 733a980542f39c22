"""Table 2 of the paper: the initial gains of the PD, SMC and NNSMC laws, and their defaults.

Each value is a per-joint tuple for the paper's 3-joint robot. Every law takes ``None`` for a gain
to mean "Table 2's", through :func:`table2_gain`. Table 2's "Disturbance" row (the friction
``f_1, f_2``) describes the plant, not a controller, and lives in the scenario files
(``scenarios/paper-sim.toml``, ``[friction]``).
"""

from __future__ import annotations

from numpy.typing import ArrayLike

from nnsmc_pin.exceptions import ConfigurationError

TABLE2_KP = (100.0, 50.0, 50.0)
"""PD proportional gain K_p [N m/rad]."""
TABLE2_KD = (10.0, 10.0, 10.0)
"""PD derivative gain K_d [N m s/rad]."""
TABLE2_SLOPE = (10.0, 10.0, 20.0)
"""Slope lambda of the SMC's sliding surface, and the NNSMC's initial lambda_1 [1/s]."""
TABLE2_ROBUST_GAIN = (12.5, 15.0, 12.5)
"""Linear reaching gain K of the SMC, and the NNSMC's initial K [N m s/rad]."""
TABLE2_SWITCHING_GAIN = (0.005, 0.005, 0.005)
"""Gain alpha of the smoothed switching term alpha tanh(s), SMC and initial NNSMC [N m]."""
TABLE2_LAMBDA2 = (1.0, 1.0, 1.0)
"""Initial NNSMC weight lambda_2 of the error rate [-]."""
TABLE2_OFFSET_GAIN = (0.001, 0.001, 0.001)
"""Initial NNSMC offset gain k_i3, Table 2's "Ko" in our reading [N m]."""
TABLE2_OFFSET_INPUT = 1.0
"""The NNSMC network's bias input K_o of eq. (21) [-]: a unit input, in our reading of Table 2's
"Ko" (whose 0.001 is the initial gain on it, :data:`TABLE2_OFFSET_GAIN`)."""


def table2_gain(value: ArrayLike | None, table: tuple[float, ...], name: str, n: int) -> ArrayLike:
    """Return ``value``, or its Table 2 default when it is None.

    A default that is the same for every joint (e.g. Kd = diag(10, 10, 10)) applies to any number
    of joints; one that differs per joint only to the paper's 3-joint robot.

    Args:
        value: The caller's gain, or None for Table 2's. Shape () or (n,).
        table: The Table 2 value, one entry per joint of the paper's robot.
        name: The gain's argument name, for the error message.
        n: Number of joints of the robot.

    Raises:
        ConfigurationError: ``value`` is None and the per-joint default does not fit ``n`` joints.
    """
    if value is not None:
        return value
    if len(set(table)) == 1:
        return table[0]
    if n != len(table):
        raise ConfigurationError(
            f"The Table 2 default of gain {name} is for the paper's {len(table)}-joint robot; this "
            f"robot has {n} joints. Pass {name} explicitly (a number or {n} numbers)."
        )
    return table
