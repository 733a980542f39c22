"""The torque loop as a digital controller: sampled at ``[inner_loop] rate``, its command held.

Each sample reads the chamber pressures (with the seeded sensor noise of :mod:`.sensor_noise`),
computes the valve command of :mod:`.inner_loop` (with its PI's integral) and holds it until the
next sample; the valves' play memory moves at each sample. The first sample of a control period is
the plant's ``hold``; :mod:`.stepping` takes the others between its steps. The kernel's twin is
``HydraulicPlant::sample_loop`` in ``src/cpp/plants.cpp``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.exceptions import ConfigurationError
from nnsmc_pin.plant.hydraulics.parts import BenchParts, kinematics, pressures_in, volumes
from nnsmc_pin.plant.hydraulics.sensor_noise import pressure_noise

Vector = NDArray[np.float64]


def loop_samples(rate: float, dt: float) -> int:
    """The sampled torque loop's samples per control period ``dt`` [s] (1 when continuous).

    Args:
        rate: The loop's sampling rate [Hz]; 0 for a continuous loop.
        dt: The control period [s].

    Raises:
        ConfigurationError: Its rate is not a whole multiple of the control rate.
    """
    if rate == 0.0:
        return 1
    samples = round(rate * dt)
    if samples < 1 or abs(samples - rate * dt) > 1e-9 * samples:
        raise ConfigurationError(
            f"[inner_loop] rate = {rate:g} Hz must be a whole multiple of the control rate "
            f"{1.0 / dt:g} Hz (dt = {dt:g} s); use e.g. rate = {max(1, samples) / dt:g}."
        )
    return samples


def sample_loop(parts: BenchParts, x: Vector) -> None:
    """One sample of the digital torque loop at state ``x`` (:mod:`.inner_loop`).

    Noisy pressures in, a held command out; the PI's integral and the valves' play memory move.
    """
    n, loop = parts.nv, parts.inner_loop
    q, v = x[:n], x[n : 2 * n]
    if parts.safe:  # the safe command holds (HydraulicPlant.hold_safe): centred, the integral frozen
        parts._sample += 1
        return
    y, jacobian = kinematics(parts, q)
    volume_a, volume_b = volumes(parts.arrays, y)
    p_a, p_b = pressures_in(parts.oil, n, x, volume_a, volume_b)
    if loop.pressure_noise > 0.0:
        noise_a, noise_b = pressure_noise(loop.noise_seed, parts._sample, n, loop.pressure_noise)
        p_a, p_b = p_a + noise_a, p_b + noise_b
    tau = parts.tau_ref
    ydot = jacobian * v
    parts.loop_command = loop.command(
        tau, jacobian, ydot, p_a, p_b, volume_a, volume_b, parts.loop_integral
    )
    if loop.integral_time > 0.0:
        period = 1.0 / loop.rate
        error = loop.force_error(tau, jacobian, p_a, p_b)
        parts.loop_integral = parts.loop_integral + (period / loop.integral_time) * error
    parts.spool_memory = parts.valve.played(parts.loop_command, parts.spool_memory)
    parts._sample += 1
