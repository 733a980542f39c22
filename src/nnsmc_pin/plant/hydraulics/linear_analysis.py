"""The bench's linear analysis: its natural frequencies, its stiffness probe and its linearization.

``[hydraulics] substeps`` fixes the integration instead to that many RK4 steps per period (the
former method, without error control); :func:`choose_substeps` proposes a count. The pressure and
spool dynamics are stiff next to the arm's: the hydraulic natural frequencies
(:func:`natural_frequencies`, ``omega_h^2 = beta (A_a^2 / V_a + A_b^2 / V_b) J^2 / m_eff``) are a few
to a few tens of Hz, the spool's 80 Hz, and the fastest eigenvalue of the linearized right-hand
side (:func:`fastest_eigenvalue`) comes from the inner force loop closing through the spool.
RK4's stability region reaches ``|h lambda| = 2.78`` on the real axis and 2.83 on the imaginary
axis; :func:`choose_substeps` takes ``h |lambda|_max <= 0.5`` over a set of states, where RK4's
relative error per step is below ``(0.5)^5 / 120 = 2.6e-4`` for every mode: well inside the
stability region, so the step is set by accuracy, not stability.

The probe's states are the start and the start with every spool fully open either way
(:func:`probe_states`): at the start the spools are centred, so the valves' flow-pressure slope
``k_v x_e dg/dp`` is zero there and the pressure modes it makes (``beta / V`` times it, the fastest
mode once a spool opens, and proportional to ``beta``) would be missed; a choice from the start
alone let a run with ``beta`` x1000 go unstable as soon as its spools opened (issue 17). The probe
does not cover a chamber pressure within the laminar region of a rail (``|p_s - p| < 10 dp_tr``)
or an open relief or check valve, where the slopes are larger: the error-controlled steps meet
those as they come. Where the probe's stability-bound count exceeds :data:`MAX_STEPS`,
:func:`substeps_for` refuses the run before it starts.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from nnsmc_pin.exceptions import StepTooStiffError
from nnsmc_pin.plant.hydraulics import stepping
from nnsmc_pin.plant.hydraulics.parts import BenchParts, holding_pressures, kinematics, volumes
from nnsmc_pin.plant.hydraulics.rates import rates, terms
from nnsmc_pin.plant.hydraulics.sampled_loop import loop_samples
from nnsmc_pin.plant.runge_kutta import DP5_STABILITY_LIMIT

Vector = NDArray[np.float64]

STEP_ACCURACY = 0.5
"""Largest ``h |lambda|`` of the RK4 substeps, see the module docstring."""


def natural_frequencies(parts: BenchParts, q: Vector) -> Vector:
    """Hydraulic natural frequency of each actuator at ``q`` [rad/s], the others held.

    ``omega_h = sqrt((beta_a A_a^2 / V_a + beta_b A_b^2 / V_b) J^2 / M_ii(q))`` (Merritt 1967:
    the chambers' oil springs on the joint's own inertia; ``4 beta A^2 / V_t`` for a symmetric
    actuator at mid stroke), with the chambers holding ``G(q)`` (:func:`chamber_stiffness`).
    Shape (n,).
    """
    q = np.asarray(q, dtype=float)
    stiffness = chamber_stiffness(parts, q)
    inertia = np.diag(pin.crba(parts.model, parts._data, q)).copy()
    return np.sqrt(stiffness / inertia)


def chamber_stiffness(parts: BenchParts, q: Vector) -> Vector:
    """Joint stiffness of the closed chambers [N m/rad], ``(b_a A_a^2/V_a + b_b A_b^2/V_b) J^2``.

    ``b_a, b_b`` are the effective bulk moduli (:mod:`.chamber`) at the pressures that
    hold the gravity torque ``G(q)`` (:func:`~.parts.holding_pressures`).
    """
    q = np.asarray(q, dtype=float)
    y, jacobian = kinematics(parts, q)
    volume_a, volume_b = volumes(parts.arrays, y)
    gravity = pin.computeGeneralizedGravity(parts.model, parts._data, q).copy()
    p_a, p_b = holding_pressures(parts, q, gravity)
    a_a, a_b, oil = parts.arrays.area_a, parts.arrays.area_b, parts.oil
    linear = oil.bulk_modulus_at(p_a) * a_a**2 / volume_a + oil.bulk_modulus_at(p_b) * a_b**2 / volume_b
    return linear * jacobian**2


def jacobian_matrix(parts: BenchParts, x: Vector, tau_ref: Vector) -> Vector:
    """``d rhs / d x`` by central differences, scaled per state. Shape (6 n + 1, 6 n + 1).

    The Coulomb friction's sign is held at ``sign(v)``: its jump at ``v = 0`` has no slope.
    """
    n, nv = x.size, parts.nv
    sign = np.sign(x[nv : 2 * nv])
    scale = np.concatenate((np.full(2 * nv, 1e-6), np.full(2 * nv, 1e-13), np.full(2 * nv, 1e-6), [1e2]))
    matrix = np.empty((n, n))
    for i in range(n):
        step = np.zeros(n)
        step[i] = scale[i]
        forward = rates(parts, x + step, tau_ref, sign)[0]
        backward = rates(parts, x - step, tau_ref, sign)[0]
        matrix[:, i] = (forward - backward) / (2 * scale[i])
    return matrix


def fastest_eigenvalue(parts: BenchParts, x: Vector, tau_ref: Vector) -> complex:
    """The eigenvalue of largest modulus of the linearized right-hand side [1/s]."""
    values = np.linalg.eigvals(jacobian_matrix(parts, x, tau_ref))
    return complex(values[np.argmax(np.abs(values))])


def probe_states(parts: BenchParts, x: Vector) -> list[Vector]:
    """``x`` and ``x`` with every spool at full opening, +1 and -1; see the module docstring."""
    n = parts.nv
    states = [x]
    for opening in (1.0, -1.0):
        opened = x.copy()
        opened[4 * n : 5 * n] = opening
        states.append(opened)
    return states


def fastest_mode(parts: BenchParts, states: list[Vector]) -> float:
    """``|lambda|_max`` [1/s] over ``states`` and their :func:`probe_states`.

    Each state is linearized with the command that holds it (its own delivered torque), so the
    inner loop's poles are included.
    """
    fastest = 0.0
    for state in states:
        for x in probe_states(parts, state):
            torque = terms(parts, x, np.zeros(parts.nv)).torque
            fastest = max(fastest, abs(fastest_eigenvalue(parts, x, torque)))
    return fastest


def substeps_reason(fastest: float) -> str:
    """Why a refusal's count: the fastest mode and the stability bound, in words."""
    return (
        f"its fastest mode, |lambda| = {fastest:.3g} 1/s, at the Dormand-Prince stability bound "
        f"h |lambda| <= {DP5_STABILITY_LIMIT}"
    )


def choose_substeps(parts: BenchParts, states: list[Vector], dt: float) -> int:
    """Fixed RK4 substeps per period ``dt`` [s] with ``h |lambda|_max <= 0.5`` (:func:`fastest_mode`).

    A count for ``[hydraulics] substeps``, from the probe's modes only (the module docstring).
    """
    return max(1, math.ceil(dt * fastest_mode(parts, states) / STEP_ACCURACY))


def substeps_for(parts: BenchParts, dt: float) -> int:
    """The parameters' fixed RK4 ``substeps``, else 1 (the error-controlled steps choose).

    Without fixed substeps, the bench is probed at the current state (the run's start) and its
    :func:`probe_states`: a fastest mode that needs more than :data:`~.stepping.MAX_STEPS` steps
    per period for the explicit method's stability alone refuses the run before it starts.

    Raises:
        StepTooStiffError: That refusal; the message names the bench's stiffness parameters,
            their values and the steps they need.
    """
    loop_samples(parts.loop_rate, dt)
    if parts.parameters.substeps is not None:
        return parts.parameters.substeps
    fastest = fastest_mode(parts, [parts.state])
    steps = math.ceil(dt * fastest / DP5_STABILITY_LIMIT)
    limit = stepping.MAX_STEPS
    if steps > limit:
        raise StepTooStiffError(
            f"The hydraulic bench at {stepping.stiffness_settings(parts)} needs {steps} steps per "
            f"{dt:g} s control period ({substeps_reason(fastest)}), more than the "
            f"{limit} it may take. {stepping.SUBSTEPS_FIX}",
            steps,
            limit,
            fastest,
            dt,
        )
    return 1
