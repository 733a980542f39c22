"""The boundary between the engines: every part's kernel record against the kernel's structs.

Each built-in part declares what the kernel needs as a record whose class and field names are a
C++ struct's and its ``NNSMC_FIELDS`` list (``nnsmc_pin.boundary``). These tests walk every
registered controller and every kind of plant, reference, integrator and measurement through the
record of a whole run and fail where one side lacks a field; then they give a part an extra field
and a missing one and check that the kernel refuses it by the field's name while ``auto`` falls
back to Python.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, replace
from typing import get_type_hints

import numpy as np
import pytest

from nnsmc_pin import load_robot, load_scenario
from nnsmc_pin.boundary import (
    from_kernel,
    is_record,
    kernel_spec_of,
    record_fields,
    to_kernel,
)
from nnsmc_pin.controllers.registry import CONTROLLERS, make_controller
from nnsmc_pin.controllers.smc import SlidingModeController, SMCSpec
from nnsmc_pin.exceptions import ConfigurationError, KernelUnsupported
from nnsmc_pin.plant.dormand_prince import DormandPrince45
from nnsmc_pin.plant.hydraulics import HydraulicPlant
from nnsmc_pin.plant.integrators import FixedStepRK4, IntegrationStats
from nnsmc_pin.plant.measurement import MeasurementModel
from nnsmc_pin.plant.rosenbrock import Rosenbrock2
from nnsmc_pin.realtime import StepCounters, scenario_step, step_spec
from nnsmc_pin.simulation import native
from nnsmc_pin.simulation.simulator import choose_engine, execute
from nnsmc_pin.studies.experiment import controller_run

pytestmark = pytest.mark.skipif(not native.available(), reason="the compiled kernel is not built")

core = native._core


def walk(record, path, seen):
    """Compare ``record`` and its nested records with the kernel's structs of their names."""
    name = type(record).__name__
    struct = getattr(core, name, None)
    assert struct is not None, f"{path}: no kernel struct {name}"
    assert record_fields(record) == tuple(struct.fields), (
        f"{path}: {name} has {record_fields(record)}, the kernel's {tuple(struct.fields)}"
    )
    seen.add(name)
    for field in record_fields(record):
        value = getattr(record, field)
        if is_record(value):
            walk(value, f"{path}.{field}", seen)


def runs():
    """(label, SimulationSpec) over every registered controller and every kind of part."""
    robot = load_robot()
    for scenario_name in ("paper-exp", "paper-sim", "paper-bench"):
        scenario = load_scenario(scenario_name)
        for name in CONTROLLERS:
            yield f"{scenario_name}/{name}", controller_run(scenario, name, robot, duration=0.05)
    scenario = load_scenario("paper-sim")
    for integrator in (FixedStepRK4(1e-3), Rosenbrock2(), DormandPrince45()):
        spec = controller_run(scenario, "smc", robot, duration=0.05)
        yield f"integrator {integrator.name}", replace(spec, integrator=integrator)
    spec = controller_run(load_scenario("paper-exp"), "smc", robot, duration=0.05)
    encoder = MeasurementModel(position_noise=1e-4, velocity_noise=1e-3, velocity_cutoff=50.0)
    yield "measurement", replace(spec, measurement=encoder)
    waypoints = load_scenario("ramp-waypoints")
    yield "spline reference", controller_run(waypoints, "smc", robot, duration=0.05)


def test_every_part_and_field_has_its_twin_in_the_kernel():
    seen: set[str] = set()
    for label, spec in runs():
        assert native.unsupported(spec) is None, label
        walk(native.kernel_run(spec), label, seen)
    # the adapted states come back by the record the controller's restore_state takes
    robot = load_robot()
    for name, config in CONTROLLERS.items():
        restore = getattr(type(config(robot, 1e-3)), "restore_state", None)
        if restore is not None:
            state = get_type_hints(restore)["state"]
            struct = getattr(core, state.__name__)
            assert tuple(f.name for f in dataclasses.fields(state)) == tuple(struct.fields), name
            seen.add(state.__name__)
    # and the bench's final state by the record its restore_state takes
    record = get_type_hints(HydraulicPlant.restore_state)["state"]
    fields = tuple(f.name for f in dataclasses.fields(record))
    assert fields == tuple(getattr(core, record.__name__).fields), record.__name__
    seen.add(record.__name__)
    stats = tuple(f.name for f in dataclasses.fields(IntegrationStats))
    assert stats == tuple(core.IntegrationStats.fields)
    # the real-time controller step's record, and the counters it reports
    parts = scenario_step("paper-exp", "nnsmc", robot)
    walk(step_spec(parts.controller, parts.reference, parts.limits, dynamics="pinocchio"), "step", seen)
    counters = tuple(f.name for f in dataclasses.fields(StepCounters))
    assert counters == tuple(core.StepCounters.fields)
    seen.add("StepCounters")
    # and every struct the kernel binds for a part has a record on the Python side
    kernel_parts = {
        name
        for name in dir(core)
        if hasattr(getattr(core, name), "fields")
        and name not in ("RunOutput", "StepFailure", "IntegrationStats", "HydraulicLog")
    }
    assert kernel_parts <= seen, f"kernel structs no record fills: {sorted(kernel_parts - seen)}"


@dataclass(frozen=True)
class DitheredSMCSpec(SMCSpec):
    """SMC's record with a field the kernel does not have."""

    dither: float = 0.1


class DitheredSMC(SlidingModeController):
    """A user's SMC that declares a kernel record with an extra field."""

    def kernel_spec(self):
        base = super().kernel_spec()
        return DitheredSMCSpec(base.slope, base.robust_gain, base.switching_gain, dither=0.1)


def test_a_field_the_kernel_lacks_is_refused_by_name_and_auto_falls_back():
    scenario = load_scenario("paper-exp")
    robot = load_robot()
    spec = controller_run(scenario, "smc", robot, duration=0.1)
    dithered = replace(spec, controller=DitheredSMC(robot, scenario.dt))
    reason = native.unsupported(dithered)
    assert reason is not None and "field dither of DitheredSMCSpec" in reason, reason
    assert choose_engine(dithered, "auto") == "python"
    refusal = "field dither of DitheredSMCSpec is not in the kernel's SMCSpec"
    with pytest.raises(ConfigurationError, match=refusal):
        execute(dithered, "native")
    python = execute(dithered, "auto")
    expected = execute(spec, "python")
    np.testing.assert_array_equal(python.q, expected.q, err_msg="the Python loop ran it")


def test_a_field_the_record_lacks_is_refused_by_the_kernels_name():
    @dataclass(frozen=True)
    class SMCSpec:  # the kernel's struct by name, one field short
        slope: np.ndarray
        robust_gain: np.ndarray

    with pytest.raises(KernelUnsupported, match="the kernel's field switching_gain of SMCSpec"):
        to_kernel(SMCSpec(np.ones(3), np.ones(3)), core)


def test_a_part_that_inherits_its_kernel_record_is_not_built_in():
    class Quiet(SlidingModeController):
        def torque(self, t, q, v, ref):
            return 0.5 * super().torque(t, q, v, ref)

    with pytest.raises(KernelUnsupported, match="Quiet is not a built-in controller: it subclasses"):
        kernel_spec_of(Quiet(load_robot(), 1e-3), "controller", builtin="a built-in controller")


def test_records_cross_and_come_back_unchanged():
    robot = load_robot()
    controller = make_controller("nnsmc_auto", robot, 1e-3)
    record = controller.kernel_spec()
    struct = to_kernel(record, core)
    np.testing.assert_array_equal(
        struct.weights, record.weights, err_msg="NNSMC weights after the crossing"
    )
    np.testing.assert_array_equal(
        struct.adaptation.step.mean_square,
        record.adaptation.step.mean_square,
        err_msg="adaptation mean_square after the crossing",
    )
    assert isinstance(struct.adaptation.step, core.NormalizedStepSpec)
    assert struct.offset_input == record.offset_input
    stats = from_kernel(core.IntegrationStats(), IntegrationStats)
    assert stats == IntegrationStats()


def test_a_missing_value_is_refused_unless_the_record_declares_it_optional():
    record = make_controller("smc", load_robot(), 1e-3).kernel_spec()
    with pytest.raises(KernelUnsupported, match="SMCSpec.robust_gain is None"):
        to_kernel(dataclasses.replace(record, robust_gain=None), core)
    rk4 = FixedStepRK4(1e-3).kernel_spec()  # a record of its own: nothing RK4 does not read
    assert record_fields(rk4) == ("step",) and isinstance(to_kernel(rk4, core), core.RK4Spec)


def test_from_kernel_refuses_a_record_of_other_fields():
    @dataclass(frozen=True)
    class IntegrationStats:
        accepted: int

    with pytest.raises(KernelUnsupported, match="rebuild the kernel"):
        from_kernel(core.IntegrationStats(), IntegrationStats)
    arrays = from_kernel(
        core.ActuatorArrays(), type(native.kernel_run(_bench_spec()).drive.bench.arrays)
    )
    assert arrays.cylinders == []


def _bench_spec():
    return controller_run(load_scenario("paper-bench"), "pd", load_robot(), duration=0.01)


def _padded(kind, **extra):
    """A record class named as ``kind`` with ``kind``'s fields and the fields ``extra``."""
    return dataclasses.make_dataclass(
        kind.__name__,
        [(f.name, f.type) for f in dataclasses.fields(kind)] + [(name, float) for name in extra],
        frozen=True,
    )


def test_each_closed_set_crosses_as_the_alternative_it_holds():
    robot = load_robot()
    for integrator, struct in (
        (FixedStepRK4(1e-3), core.RK4Spec),
        (DormandPrince45(), core.DormandPrinceSpec),
        (Rosenbrock2(), core.Rosenbrock2Spec),
    ):
        record = native.ContinuousDrive(integrator=integrator.kernel_spec())
        assert isinstance(to_kernel(record, core).integrator, struct), integrator.name
    nnsmc_fd = make_controller("nnsmc_fd", robot, 1e-3).kernel_spec()
    nnsmc = make_controller("nnsmc", robot, 1e-3).kernel_spec()
    assert isinstance(to_kernel(nnsmc_fd, core).sensitivity, core.FiniteDifferenceSensitivitySpec)
    assert isinstance(to_kernel(nnsmc, core).sensitivity, core.ModelSensitivitySpec)
    assert isinstance(to_kernel(nnsmc, core).adaptation.step, core.GradientStepSpec)
    bench = native.kernel_run(_bench_spec())
    assert isinstance(bench.drive, native.HydraulicDrive)
    loop = to_kernel(bench.drive.bench.inner_loop, core)
    assert loop.mode == core.InnerLoopMode.TORQUE
    sampled = native.kernel_run(controller_run(load_scenario("paper-exp"), "pd", robot, duration=0.01))
    assert isinstance(sampled.drive, native.SampledTorqueDrive)
    run = controller_run(load_scenario("paper-exp"), "pd", robot, duration=0.01)
    struct = native.prepare(run).native
    assert struct.dynamics.name == sampled.dynamics.name, "the run's dynamics, a field of its record"


def test_a_padded_field_of_an_alternative_is_refused_by_name():
    """The old flag-plus-padding shape: an RK4 record that still carries the DP45's fields."""
    from nnsmc_pin.plant.integrators import RK4Spec

    padded = _padded(RK4Spec, rtol=None, max_step=None)(step=1e-3, rtol=1e-7, max_step=1.0)
    with pytest.raises(
        KernelUnsupported, match="field rtol, max_step of RK4Spec is not in the kernel's RK4Spec"
    ):
        to_kernel(padded, core)
    from nnsmc_pin.controllers.sensitivity import ModelSensitivitySpec

    flagged = _padded(ModelSensitivitySpec, finite_difference=None)(scale=1.0, finite_difference=0.0)
    with pytest.raises(KernelUnsupported, match="field finite_difference of ModelSensitivitySpec"):
        to_kernel(flagged, core)


def test_an_unknown_member_of_a_closed_set_of_names_is_refused_by_name():
    import enum

    from nnsmc_pin.plant.hydraulics.inner_loop import InnerLoopSpec

    class InnerLoopMode(enum.Enum):  # the kernel's enum by name, with a mode it does not have
        SLIDING = "sliding"

    record = native.kernel_run(_bench_spec()).drive.bench.inner_loop
    assert isinstance(record, InnerLoopSpec)
    with pytest.raises(KernelUnsupported, match="InnerLoopSpec.mode is InnerLoopMode.SLIDING"):
        to_kernel(replace(record, mode=InnerLoopMode.SLIDING), core)
