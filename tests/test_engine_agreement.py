"""Native vs Python over the whole 40 s of paper-sim (``nnsmc_pin.studies.engine_agreement``).

With Dormand-Prince's default ``restart = "at_jumps"`` the steps of PD, PD+G and SMC run across the
control instants, so each step size follows from every one before it: two runs whose arithmetic
differs by an ulp part by up to 1e-5 rad after the near-vertical passes (the study's docstring;
``docs/guides/engines.md``, "Over the whole 40 s of paper-sim"). With the same arithmetic in both
engines (Pinocchio's calls) every law takes the same steps and the runs agree to rounding over all
40 s; that is what is held here, for every registered law but ``super_twisting``, whose Python run
alone takes minutes (its ``|s|^(1/2)`` at ``s = 0`` needs tiny steps; the benchmark
``benchmarks/bench_engine_agreement.py`` measures it, ``tests/test_native.py`` compares it over
0.2 s). The generated dynamics' gap is the run's own sensitivity to rounding and is measured by the
benchmark, not asserted.

Cost: one Python run and one native run per law; this file took 109 s of CPU on this 2-core
machine at a load of 13 (pd, pdg and smc together about 12 s, each adapting law about 19 s).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from nnsmc_pin import load_robot, load_scenario
from nnsmc_pin.controllers.base import libm_tanh
from nnsmc_pin.controllers.registry import CONTROLLERS, make_controller
from nnsmc_pin.studies.engine_agreement import engine_agreement

CROSSING = ("pd", "pdg", "smc")
"""The laws whose Dormand-Prince steps run across the instants on paper-sim (no ``torque_jumps``)."""


def test_the_laws_whose_steps_cross_the_instants_are_pd_pdg_and_smc():
    robot = load_robot()
    crossing = [name for name in CONTROLLERS if not make_controller(name, robot, 1e-3).torque_jumps]
    assert tuple(crossing) == CROSSING


WHOLE_RUN = tuple(name for name in CONTROLLERS if name != "super_twisting")
"""The laws compared over the whole run (module docstring)."""


@pytest.mark.slow
@pytest.mark.parametrize("name", WHOLE_RUN)
def test_native_equals_python_over_the_whole_paper_sim_run(name):
    row = engine_agreement(load_scenario("paper-sim"), name, dynamics=("pinocchio",))
    (gap,) = row.gaps
    print(f"{name}: {row.steps}, native - Python {gap.position:.2e} rad, {gap.velocity:.2e} rad/s")
    assert row.duration == 40.0
    assert row.steps["rejected"] > 100, row.steps  # the near-vertical passes exercise the control
    assert gap.same_steps, f"{name}: the engines' Dormand-Prince steps parted ({row.steps})"
    assert gap.position <= 1e-9 and gap.velocity <= 1e-9, gap


def test_libm_tanh_is_the_c_librarys():
    # numpy's own tanh differs from the C library's in the last bit for about a quarter of these
    x = np.random.default_rng(0).uniform(-3.0, 3.0, size=(40, 3))
    expected = np.array([[math.tanh(value) for value in row] for row in x.tolist()])
    np.testing.assert_array_equal(libm_tanh(x), expected, err_msg="libm_tanh vs math.tanh")
    assert libm_tanh(x).shape == x.shape and libm_tanh(np.float64(0.5)).shape == ()
