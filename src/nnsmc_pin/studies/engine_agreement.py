"""How far the native engine's run lies from the Python loop's over a whole scenario, per law.

Both engines do the same floating-point operations in the same order (``docs/guides/engines.md``)
but for the rigid-body terms, which the native engine takes by default from the generated dynamics
(equal to Pinocchio's calls to about 1e-16 relative, rounded differently). With Dormand-Prince's
``restart = "at_jumps"`` (the default) the steps of a law whose torque does not jump at the control
instants run across them, so each step size follows from every one before it, and a 1e-16
difference does not stay 1e-16 on paper-sim: near the vertical pose, where joint 1's inertia falls
to 5.5e-4 kg m^2, the error estimate ``h sum_j e_j k_j`` is a small difference of large stage
derivatives, which changes by up to 4e-10 relative and the next step size by 1e-9; the integration
error (up to the tolerance) follows the step grid, and over 40 s the runs part by up to 1.1e-5 rad.
A 1e-15 rad change of the start moves a Python run by the same order
(:attr:`EngineAgreement.sensitivity`): the gap is the run's own sensitivity to rounding. With the
same arithmetic in both engines (``dynamics = "pinocchio"``) every decision of the step control is
the same, and the runs agree to rounding over the whole run.

:func:`engine_agreement` measures one law; ``benchmarks/bench_engine_agreement.py`` prints every
registered law.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from nnsmc_pin.controllers.registry import make_controller
from nnsmc_pin.model.robot import load_robot
from nnsmc_pin.plant.integrator_table import integrator_from_table
from nnsmc_pin.plant.integrators import IntegrationStats
from nnsmc_pin.scenario import Scenario
from nnsmc_pin.simulation.resolved_run import build_plant
from nnsmc_pin.simulation.result import SimulationResult
from nnsmc_pin.simulation.simulator import simulate
from nnsmc_pin.studies.experiment import controller_options

STEP_COUNTS = ("accepted", "rejected", "evaluations", "restarts")
"""The integrator's counts that two runs of identical step sequences share."""

START_SHIFT = 1e-15
"""The change of joint 1's start [rad] by which :attr:`EngineAgreement.sensitivity` is measured."""


@dataclass(frozen=True)
class EngineGap:
    """The native run with one kind of rigid-body dynamics against the Python loop's run.

    Attributes:
        dynamics: The native engine's rigid-body terms, ``"pinocchio"`` or ``"generated"``.
        position: Largest ``|q_native - q_python|`` over the log [rad].
        velocity: Largest ``|v_native - v_python|`` over the log [rad/s].
        same_steps: Whether both integrators accepted, rejected and restarted as often and
            evaluated the closed loop as often.
        first_parting: The first logged time [s] where the positions differ by more than 1e-12
            rad, or None.
    """

    dynamics: str
    position: float
    velocity: float
    same_steps: bool
    first_parting: float | None


@dataclass(frozen=True)
class EngineAgreement:
    """Native vs Python over one run of one law (module docstring).

    Attributes:
        controller: The registered law.
        duration: The run's length [s].
        steps: The Python run's integrator counts (:data:`STEP_COUNTS`), by name.
        gaps: One :class:`EngineGap` per native dynamics.
        sensitivity: Largest ``|q|`` change [rad] of the Python run when joint 1 starts
            :data:`START_SHIFT` rad away, or None when not measured.
    """

    controller: str
    duration: float
    steps: dict[str, int]
    gaps: tuple[EngineGap, ...]
    sensitivity: float | None


def engine_agreement(
    scenario: Scenario,
    name: str,
    *,
    duration: float | None = None,
    dynamics: tuple[str, ...] = ("pinocchio", "generated"),
    sensitivity: bool = False,
) -> EngineAgreement:
    """Run law ``name`` on ``scenario`` in both engines and measure how far the runs lie apart.

    Args:
        scenario: A continuous-mode scenario (its ``[integrator]`` table is used as given).
        name: A registered controller.
        duration: The run's length [s]; the scenario's when None.
        dynamics: The native engine's dynamics to compare, each against the one Python run.
        sensitivity: Also run the Python loop from a start changed by :data:`START_SHIFT`.

    Returns:
        The gaps, with the Python run's step counts.
    """
    robot = load_robot(scenario.robot)
    if duration is not None:
        scenario = replace(scenario, duration=duration)

    def run(
        engine: str, native_dynamics: str | None = None, shift: float = 0.0
    ) -> tuple[SimulationResult, IntegrationStats]:
        controller = make_controller(name, robot, scenario.dt, **controller_options(scenario, name))
        integrator = integrator_from_table(scenario.integrator or {})
        q0 = None
        if shift:
            q0 = scenario.reference(0.0).q.copy()
            q0[0] += shift
        result = simulate(
            scenario,
            controller,
            plant=build_plant(scenario, robot),
            engine=engine,
            integrator=integrator,
            q0=q0,
            dynamics=native_dynamics,
        )
        return result, integrator.stats

    python_run, python_stats = run("python")
    gaps = []
    for kind in dynamics:
        native_run, native_stats = run("native", kind)
        position = np.max(np.abs(native_run.q - python_run.q), axis=1)
        parted = np.flatnonzero(position > 1e-12)
        gaps.append(
            EngineGap(
                dynamics=kind,
                position=float(position.max()),
                velocity=float(np.max(np.abs(native_run.v - python_run.v))),
                same_steps=all(
                    getattr(native_stats, c) == getattr(python_stats, c) for c in STEP_COUNTS
                ),
                first_parting=float(python_run.t[parted[0]]) if parted.size else None,
            )
        )
    change = None
    if sensitivity:
        shifted, _ = run("python", shift=START_SHIFT)
        change = float(np.max(np.abs(shifted.q - python_run.q)))
    return EngineAgreement(
        controller=name,
        duration=scenario.duration,
        steps={c: int(getattr(python_stats, c)) for c in STEP_COUNTS},
        gaps=tuple(gaps),
        sensitivity=change,
    )
