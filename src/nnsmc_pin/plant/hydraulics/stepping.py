"""The bench's integration over a control period, through the one stepper of :mod:`nnsmc_pin.plant`.

By default, Dormand-Prince 5(4) steps under error control inside each control period
(:data:`STEP_RTOL`, :data:`STEP_ATOL`): the stages and the error estimate of
:func:`~nnsmc_pin.plant.runge_kutta.dp45_stages`, the error norm and the step-size rule of
:mod:`~nnsmc_pin.plant.step_control`, the arm's own, with its factors :data:`STEP_CONTROL`. So the
step follows the bench's stiffness as it changes along the run: long where the valves are nearly
closed, short where a relief or check valve opens or a chamber's air makes its pressure soft, and a
run is accurate wherever it runs. Where the rates are not smooth (a valve edge opening, a port valve
cracking, a stop's contact, the friction's sign: the switching functions of :mod:`.kinks`) the
embedded estimate misses the true error, so a step over which one changes sign is not accepted:
its zero is bracketed on the step's dense output
(:func:`~nnsmc_pin.plant.kink_location.kink_bracket`) and the step replaced by one to just before
it and one of ``kink_window / 2`` times its length across it
(:func:`~nnsmc_pin.plant.kink_location.kink_plan`). A kink the state slides along (a joint held
by Coulomb friction, :func:`~nnsmc_pin.plant.kink_location.sliding`) and kinks past
:data:`~nnsmc_pin.plant.kink_location.KINK_MOST` in one period are left to the error control. The
explicit method's cost grows with the stiffest mode (its real-axis stability bound is
``h |lambda| <= 3.3``); a run that would need more than :data:`MAX_STEPS` steps in one control period
refuses with :class:`~nnsmc_pin.exceptions.StepTooStiffError`, before it starts where the probe of
:mod:`.linear_analysis` sees it.

``[hydraulics] substeps`` fixes the integration instead to that many steps of the one RK4
(:func:`~nnsmc_pin.plant.runge_kutta.rk4_state_step`) per period, without error control;
:func:`~.linear_analysis.choose_substeps` proposes a count. A sampled torque loop
(:mod:`.sampled_loop`) splits the period at its samples and holds its command over each.

The state integrates with the ledger beside it, ``z = (x, ledger)``; the error norm is over ``x``
alone. The kernel's twin is ``HydraulicPlant::advance`` in ``src/cpp/hydraulic_stepping.cpp``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from nnsmc_pin.exceptions import StepTooStiffError
from nnsmc_pin.plant.hydraulics.kinks import switching_values
from nnsmc_pin.plant.hydraulics.parts import BenchParts
from nnsmc_pin.plant.hydraulics.rates import HydraulicTerms, rates_and_terms, terms
from nnsmc_pin.plant.hydraulics.sampled_loop import loop_samples, sample_loop
from nnsmc_pin.plant.kink_location import (
    KINK_MOST,
    KINK_RETRIES,
    kink_bracket,
    kink_plan,
    planned_fit,
    sliding,
)
from nnsmc_pin.plant.runge_kutta import (
    DP45_EXPONENT,
    dp45_dense_output,
    dp45_error,
    dp45_interpolate,
    dp45_stages,
    rk4_state_step,
)
from nnsmc_pin.plant.step_control import StepControl, StepControlSpec, error_norm

Vector = NDArray[np.float64]

STEP_RTOL = 1e-8
"""Relative tolerance of the bench's error-controlled steps (``HydraulicPlant.step_rtol``'s default).

1e-7 before issue 26. With the kinks located, SMC's 20 s valve-mode run ends within 1e-5 rad of
converged RK4 at 1e-8 (5.2e-6), not at 3e-8 (5.7e-5): the global error grows along the run."""

STEP_ATOL: tuple[float, ...] = (1e-11, 1e-7, 1e-14, 1e-10, 1e-5, 1.0)
"""Absolute tolerances of the error-controlled steps per block of the state
(``HydraulicPlant.step_atol``'s default): positions [rad], velocities [rad/s], oil contents [m^3]
(a pressure error of about 1 Pa in the smallest chamber), spool positions [-] and velocities [1/s],
and the supply pressure [Pa].

Before issue 26 the positions' and the spool positions' were 100 times larger and the velocities'
10 times (:data:`ATOL_BEFORE`). They, not :data:`STEP_RTOL`, then set the steps (the spool's, 1e-8
of full opening, against openings mostly below 0.1): NNSMC's torque-loop run took the same steps
and errors at any rtol from 1e-7 to 1e-10. Its adaptation amplifies the state's errors, and over
20 s it ended 4.6e-5 rad from converged RK4 (the sampled loop's 3.0e-4 with the velocities' 1e-6)."""

ATOL_BEFORE = (1e-9, 1e-6, 1e-14, 1e-8, 1e-5, 1.0)
"""The absolute tolerances before issue 26, part of the rule before (``step_atol``)."""

MAX_STEPS = 4096
"""The most error-controlled steps one control period may take; more refuses the run."""

STEP_CONTROL = StepControlSpec()
"""The factors of the step-size rule, the arm's DP45 defaults:
``h min(10, max(0.2, 0.9 norm^(-1/5)))``."""

STIFFNESS_PARAMETERS = (
    ("bulk_modulus", "Pa"),
    ("valve_frequency", "Hz"),
    ("force_bandwidth", "Hz"),
    ("supply_pressure", "Pa"),
)
"""The ``[hydraulics]`` keys that move the bench's fastest mode, with their units."""

SUBSTEPS_FIX = (
    "Lower the setting that was raised, or set [hydraulics] substeps to a fixed RK4 step count to "
    "run it anyway (slowly, and without error control: the bench's stiffest modes want an "
    "implicit method)."
)
"""How to fix a refusal of the bench's step limit."""


@dataclass(frozen=True)
class StepSpec:
    """The kernel record of the bench's integration (``plant/hydraulics/hydraulic_plant_spec.hpp``).

    Fixed RK4 substeps per period (0: error-controlled Dormand-Prince steps), the relative
    tolerance, the absolute tolerance per state entry, the most steps per period, the factors
    of the step-size rule, and the step across a kink as a fraction of the step that found it,
    times 2 (:data:`~nnsmc_pin.plant.kink_location.KINK_WINDOW`; 1: kinks not located).
    """

    substeps: int
    rtol: float
    atol: Vector
    max_steps: int
    control: StepControlSpec
    kink_window: float


def step_atol(n: int, blocks: tuple[float, ...] = STEP_ATOL) -> Vector:
    """The absolute tolerances per block (:data:`STEP_ATOL`) per state entry, shape (6 n + 1,)."""
    return np.repeat(np.array(blocks), [n, n, 2 * n, n, n, 1])


def step_spec(parts: BenchParts) -> StepSpec:
    """The bench's :class:`StepSpec`, from its parameters' ``substeps``."""
    substeps = parts.parameters.substeps
    return StepSpec(
        substeps=0 if substeps is None else substeps,
        rtol=parts.step_rtol,
        atol=step_atol(parts.nv, parts.step_atol),
        max_steps=MAX_STEPS,
        control=STEP_CONTROL,
        kink_window=parts.kink_window,
    )


def stiffness_settings(parts: BenchParts) -> str:
    """The :data:`STIFFNESS_PARAMETERS` of the bench as ``"name = value unit"``, joined."""
    p = parts.parameters
    values = (
        p.fluid.bulk_modulus,
        p.valve.natural_frequency,
        p.inner_loop.force_bandwidth,
        p.fluid.supply_pressure,
    )
    return ", ".join(
        f"{name} = {value:g} {unit}"
        for (name, unit), value in zip(STIFFNESS_PARAMETERS, values, strict=True)
    )


def too_many_steps(parts: BenchParts, h: float, norm: float, dt: float) -> StepTooStiffError:
    """The refusal of a control period that took more than :data:`MAX_STEPS` steps."""
    return StepTooStiffError(
        f"The hydraulic bench at {stiffness_settings(parts)} took more than {MAX_STEPS} "
        f"steps in one {dt:g} s control period (the last {h:.3g} s long, error norm "
        f"{norm:.3g}). {SUBSTEPS_FIX}",
        MAX_STEPS + 1,
        MAX_STEPS,
        math.nan,
        dt,
    )


def advance_period(
    parts: BenchParts, q: Vector, v: Vector, dt: float, substeps: int, carried: float
) -> tuple[Vector, float]:
    """One control period ``dt`` [s] from the plant's state with joints ``(q, v)``.

    ``substeps`` RK4 steps per loop sample with fixed ``[hydraulics] substeps``, else
    error-controlled steps starting from the ``carried`` step [s]. Returns the new ``(x, ledger)``
    and the step to carry on.

    Raises:
        StepTooStiffError: A period needs more than :data:`MAX_STEPS` steps.
    """
    n, m = parts.nv, parts.state.size
    z = np.concatenate((parts.state, parts.ledger))
    z[:n], z[n : 2 * n] = q, v
    tau_ref = parts.tau_ref

    latest: list[HydraulicTerms] = []  # the terms of the latest evaluation: a step's end, by FSAL

    def rate(t: float, z: Vector) -> Vector:  # the command is held over the period
        rate_x, ledger_rate, terms_x = rates_and_terms(parts, z[:m], tau_ref)
        latest[:] = [terms_x]
        return np.concatenate((rate_x, ledger_rate))

    samples = loop_samples(parts.loop_rate, dt)
    interval = dt / samples
    fixed = parts.parameters.substeps is not None
    control = StepControl(STEP_CONTROL, DP45_EXPONENT)
    atol = step_atol(n, parts.step_atol)
    window, rtol = parts.kink_window, parts.step_rtol
    steps = located = 0  # over the whole period, its loop samples included
    for sample in range(samples):
        if sample > 0:  # the first sample was the hold's
            sample_loop(parts, z[:m])
        if fixed:
            h = interval / substeps
            for _ in range(substeps):
                z = rk4_state_step(rate, 0.0, z, h)
            continue
        t, h = 0.0, control.first(carried, interval)
        stages = np.empty((7, z.size))
        stages[0] = rate(0.0, z)
        locate = window < 1.0  # a window of 1 accepts every kink: no switching values needed
        g0 = g1 = switching_values(parts, z[:m], latest[0]) if locate else z[:0]
        plan: list[tuple[float, bool]] = []  # the steps planned around a kink
        rejections, retries, after_crossing = 0, 0, False
        while t < interval:
            crossing = False
            if plan:
                h, crossing = plan.pop(0)
                h, last = planned_fit(h, interval - t)
            else:
                wanted = h
                h, last = control.fit(h, interval - t)
            new = dp45_stages(rate, t, z, h, stages)
            norm, _ = error_norm(dp45_error(h, stages)[:m], z[:m], new[:m], atol, rtol)
            steps += 1
            if steps > MAX_STEPS:
                raise too_many_steps(parts, h, norm, dt)
            if norm <= 1.0:  # NaN is rejected
                if locate:
                    g1 = switching_values(parts, new[:m], latest[0])
                    if not crossing and retries < KINK_RETRIES and located < KINK_MOST:
                        values_at = _dense_values(parts, z, new, stages, h, m)
                        bracket = kink_bracket(g0, g1, values_at, window)
                        if bracket is not None and not sliding(bracket[0], after_crossing):
                            plan, retries = kink_plan(h, bracket[0], window), retries + 1
                            located += 1
                            continue
                after_crossing = crossing
                carried = control.accepted(h, wanted, norm, rejections)
                t = interval if last else t + h
                z, g0 = new, g1
                stages[0] = stages[6]
                h, rejections = carried, 0
                if not plan:
                    retries = 0
            else:
                plan = []
                h = control.rejected(h, norm)
                rejections += 1
    return z, carried


def _dense_values(
    parts: BenchParts, z: Vector, new: Vector, stages: Vector, h: float, m: int
) -> Callable[[float], Vector]:
    """The switching functions at a fraction of the step from ``z`` to ``new``, by its dense output."""
    dense: list[Vector] = []

    def values_at(theta: float) -> Vector:
        if not dense:
            dense.append(dp45_dense_output(z[:m], new[:m], stages[:, :m], h))
        x = dp45_interpolate(dense[0], theta)
        return switching_values(parts, x, terms(parts, x, parts.tau_ref))

    return values_at
