"""The engine choice: it builds a run's kernel record once and hands it to the run, and ``auto``
says in one line when and why it runs the Python engine."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from nnsmc_pin import load_robot, load_scenario
from nnsmc_pin.controllers.smc import SlidingModeController
from nnsmc_pin.plant.hydraulics.plant import HydraulicPlant
from nnsmc_pin.simulation import native, simulator
from nnsmc_pin.simulation.simulator import execute, execute_many, plan
from nnsmc_pin.studies.experiment import controller_run

pytestmark = pytest.mark.skipif(not native.available(), reason="the compiled kernel is not built")


class _Counted:
    """A function that counts its calls and calls the original."""

    def __init__(self, function):
        self.function, self.calls = function, 0

    def __call__(self, *args, **kwargs):
        self.calls += 1
        return self.function(*args, **kwargs)


@pytest.fixture
def counted(monkeypatch):
    """Counters on the kernel record of a run and on the bench's stiffness probe."""
    records = _Counted(native.kernel_run)
    monkeypatch.setattr(native, "kernel_run", records)
    probes = _Counted(HydraulicPlant.substeps_for)
    monkeypatch.setattr(HydraulicPlant, "substeps_for", lambda self, *a: probes(self, *a))
    return records, probes


@pytest.mark.parametrize("engine", ["auto", "native"])
@pytest.mark.parametrize("scenario_name", ["paper-exp", "paper-sim", "paper-bench"])
def test_a_native_run_builds_its_record_once(counted, engine, scenario_name):
    records, probes = counted
    spec = controller_run(load_scenario(scenario_name), "pd", load_robot(), duration=0.01)
    probes.calls = 0  # loading the scenario probed the bench once, to name a key that was set
    result = execute(spec, engine)
    assert result.engine == "native"
    assert records.calls == 1, f"{scenario_name}: the run's record was built {records.calls} times"
    bench = scenario_name == "paper-bench"
    assert probes.calls == (1 if bench else 0), f"the bench's stiffness probed {probes.calls} times"


def test_a_batch_builds_each_record_once_and_a_plan_is_not_built_again(counted):
    records, _ = counted
    scenario, robot = load_scenario("paper-exp"), load_robot()
    specs = [controller_run(scenario, name, robot, duration=0.01) for name in ("pd", "smc", "nnsmc")]
    outcomes = execute_many(specs, "auto", threads=2)
    assert records.calls == len(specs), records.calls
    choices = [plan(controller_run(scenario, "pd", robot, duration=0.01), "auto")]
    assert records.calls == len(specs) + 1
    (again,) = execute_many(choices, "auto", threads=1)
    assert records.calls == len(specs) + 1, "the plan's record was built again"
    np.testing.assert_array_equal(again.q, outcomes[0].q, err_msg="a planned run: q")


def test_a_python_run_builds_no_record(counted):
    records, _ = counted
    spec = controller_run(load_scenario("paper-exp"), "pd", load_robot(), duration=0.01)
    assert execute(spec, "python").engine == "python"
    assert records.calls == 0


class _UserSMC(SlidingModeController):
    """A user's SMC: Python code the kernel cannot know."""


def test_auto_says_in_one_line_once_per_reason_why_it_runs_python(monkeypatch):
    monkeypatch.setattr(simulator, "_FALLBACKS", set())
    scenario, robot = load_scenario("paper-exp"), load_robot()
    spec = controller_run(scenario, "smc", robot, duration=0.01)

    def user_run():
        from dataclasses import replace

        return replace(spec, controller=_UserSMC(robot, scenario.dt))

    with pytest.warns(RuntimeWarning) as caught:
        assert execute(user_run(), "auto").engine == "python"
    (warning,) = [w for w in caught if "engine='auto'" in str(w.message)]
    message = str(warning.message)
    assert "\n" not in message, message
    assert message.startswith("engine='auto' runs the Python engine: ")
    assert "_UserSMC is not a built-in controller" in message, message
    assert warning.filename == __file__, f"the warning points at {warning.filename}, not the caller"
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the same reason again: no second warning
        assert execute(user_run(), "auto").engine == "python"
        assert execute(spec, "auto").engine == "native"  # and none for a native run
        assert execute(user_run(), "python").engine == "python"  # nor when Python is asked for
