"""Closed-loop simulation: modes, the near-singular inertia, divergence, measurement, results."""

import math

import numpy as np
import pinocchio as pin
import pytest

from nnsmc_pin import (
    ConfigurationError,
    PayloadSchedule,
    SimulationDivergedError,
    __version__,
    load_robot,
    load_scenario,
)
from nnsmc_pin.controllers.base import Controller
from nnsmc_pin.controllers.smc import SlidingModeController
from nnsmc_pin.plant.dormand_prince import DormandPrince45
from nnsmc_pin.plant.integrators import FixedStepRK4
from nnsmc_pin.plant.measurement import PAPER_ENCODER_COUNTS, MeasurementModel
from nnsmc_pin.plant.plant import Plant
from nnsmc_pin.simulation.resolved_run import build_plant
from nnsmc_pin.simulation.result import SimulationResult
from nnsmc_pin.simulation.simulator import simulate

SLOPE = np.array([10.0, 10.0, 20.0])  # Table 2, SMC lambda
ROBUST_GAIN = np.array([12.5, 15.0, 12.5])  # Table 2, SMC K
SWITCHING_GAIN = np.array([0.005, 0.005, 0.005])  # Table 2, SMC alpha


class SlidingComputedTorque(Controller):
    """Eq. (14) on the nominal model: M^ qdd_s + C^ qd_s + G^ - alpha tanh(s) - K s.

    The test's own copy, independent of controllers/smc.py. C^ qd_s comes from two RNEA calls
    (polarization of the symmetric Christoffel form).
    """

    name = "ct-smc"

    def __init__(self, robot, dt):
        super().__init__(robot, dt)
        self._model, self._data = robot.model, robot.model.createData()
        self._model0 = robot.model.copy()
        self._model0.gravity = pin.Motion.Zero()
        self._data0 = self._model0.createData()
        self._zero = np.zeros(robot.nv)

    def torque(self, t, q, v, ref):
        edot = v - ref.v
        s = edot + SLOPE * (q - ref.q)
        half = 0.5 * s  # v - qd_s = s
        tau = pin.rnea(self._model, self._data, q, v - half, ref.a - SLOPE * edot)
        tau -= pin.rnea(self._model0, self._data0, q, half, self._zero)
        return tau - SWITCHING_GAIN * np.tanh(s) - ROBUST_GAIN * s


class CountingController(Controller):
    """Holds the arm with gravity compensation and counts calls; one adapted 'gain'."""

    name = "counting"

    def __init__(self, robot, dt):
        super().__init__(robot, dt)
        self._data = robot.model.createData()
        self.reset()

    def reset(self):
        self.torque_calls = 0
        self.updates = 0
        self.seen = []  # (t, updates so far) at every torque call
        self.update_times = []

    def torque(self, t, q, v, ref):
        self.torque_calls += 1
        self.seen.append((t, self.updates))
        return (
            pin.computeGeneralizedGravity(self.robot.model, self._data, q)
            - 50.0 * (q - ref.q)
            - 5.0 * (v - ref.v)
        )

    def update(self, t, q, v, ref, tau):
        self.updates += 1
        self.update_times.append(t)

    def adapted_gains(self):
        return {"k1": np.full(self.robot.nv, float(self.updates))}


class FailingController(SlidingComputedTorque):
    """Returns NaN torque from t = 0.05 s on."""

    name = "failing"

    def torque(self, t, q, v, ref):
        tau = super().torque(t, q, v, ref)
        return tau * np.nan if t >= 0.05 - 1e-12 else tau


@pytest.fixture(scope="module")
def robot():
    return load_robot()


@pytest.fixture(scope="module")
def paper_sim():
    return load_scenario("paper-sim")


@pytest.fixture(scope="module")
def paper_exp():
    return load_scenario("paper-exp")


def _rmse(result):
    return np.sqrt(np.mean(result.error**2, axis=0))


def test_sampled_1khz_diverges_at_the_vertical_pose(robot, paper_sim):
    """At t = 0 the arm is vertical and M11 = 5.5e-4 kg m^2.

    The sampled -K s loop on joint 1 multiplies s1 by 1 - K1 dt / M11 = 1 - 12.5e-3 / 5.48e-4 =
    -21.8 per sample, so from a 1e-6 seed (Coulomb friction) it passes 100 rad/s within ~8
    samples.
    """
    m11 = robot.mass_matrix(paper_sim.reference(0.0).q)[0, 0]
    np.testing.assert_allclose(m11, 5.478e-4, rtol=1e-3, err_msg="M11 at the vertical pose")
    assert 1.0 - ROBUST_GAIN[0] * 1e-3 / m11 < -20.0
    with pytest.raises(SimulationDivergedError, match=r"in joint 1 \(joint1\)") as info:
        simulate(
            paper_sim,
            SlidingComputedTorque(robot, 1e-3),
            mode="sampled",
            dt=1e-3,
            duration=1.0,
            log_period=1e-3,
        )
    assert info.value.time < 0.02, str(info.value)
    assert info.value.joint == 0
    assert "t = " in str(info.value)


def test_sampled_loop_is_stable_below_the_sampling_limit(robot, paper_sim):
    # Stable when K1 dt / M11 < 2: dt = 50 us gives 1.14 (factor -0.14).
    result = simulate(
        paper_sim,
        SlidingComputedTorque(robot, 5e-5),
        mode="sampled",
        dt=5e-5,
        duration=0.5,
        log_period=1e-3,
    )
    assert np.abs(result.error).max() < 1e-3


def test_paper_sim_scenario_keys(paper_sim):
    assert paper_sim.mode == "continuous" and paper_sim.dt == 1e-3, "dt is the control period"
    assert paper_sim.log_period is None, "logged at the control period"
    assert paper_sim.integrator == {"method": "dp45", "rtol": 1e-7, "atol": [1e-9, 1e-6]}


def test_default_paper_sim_is_converged_in_tolerance(robot, paper_sim):
    """The bundled default (DP45, rtol 1e-7) against half its tolerances, first 12 s of paper-sim.

    The window holds the vertical passes at t = 0 and t = 10 s, where the step is limited by the
    -K s pole. The position error the tolerance admits is about rtol |q| = 1e-7 rad per unit
    time, against a joint-1 RMSE of 1.8e-5 rad, so halving the tolerances can move an RMSE by
    at most about 1e-7 / 1.8e-5 = 0.5 %; measured 1e-6 (relative) on every joint, far inside the
    5 % required.
    """
    rmse = []
    for scale in (1.0, 0.5):
        integrator = DormandPrince45(rtol=1e-7 * scale, atol=(1e-9 * scale, 1e-6 * scale))
        result = simulate(
            paper_sim, SlidingComputedTorque(robot, paper_sim.dt), duration=12.0, integrator=integrator
        )
        assert result.mode == "continuous" and result.log_period == pytest.approx(1e-3)
        rmse.append(_rmse(result))
    np.testing.assert_allclose(
        rmse[1], rmse[0], rtol=0.05, err_msg="RMSE per joint changes by more than 5 % when tol halves"
    )
    np.testing.assert_allclose(
        rmse[1], rmse[0], rtol=5e-3, err_msg="change beyond the tolerance-based bound of 0.5 %"
    )


def test_dp45_agrees_with_fixed_step_rk4(robot, paper_sim):
    """Both integrators converge to the same continuous closed loop.

    Over the first 0.5 s (the vertical pass at t = 0, with joint 1 sticking in Coulomb friction
    for 0.85 ms) RK4 at 50 us and DP45 at its defaults are both accurate to about 1e-7 rad
    (measured difference 2e-8 rad), against tracking errors of 1e-5 rad. DP45 needs a fraction
    of RK4's 20 steps per control period away from the vertical pose.
    """
    runs = {}
    for integrator in (DormandPrince45(), FixedStepRK4(5e-5)):
        runs[integrator.name] = (
            simulate(
                paper_sim,
                SlidingComputedTorque(robot, paper_sim.dt),
                duration=0.5,
                integrator=integrator,
            ),
            integrator.stats,
        )
    (dp45, dp45_stats), (rk4, rk4_stats) = runs["dp45"], runs["rk4"]
    np.testing.assert_allclose(dp45.q, rk4.q, rtol=0, atol=1e-6, err_msg="DP45 vs RK4 50 us")
    assert rk4_stats.accepted == 20 * 500
    assert dp45_stats.accepted < rk4_stats.accepted / 4, dp45_stats


def test_halving_the_control_period_with_frozen_adaptation(robot, paper_sim):
    """With the weights frozen the continuous loop does not depend on dt at all: dt only sets
    where the integrator restarts and the adaptation would run. Both runs log at 1 ms, so the
    RMSE may differ only by the integration tolerance (measured 1e-6 relative)."""
    nnsmc = pytest.importorskip("nnsmc_pin.controllers.nnsmc")
    rmse = []
    for dt in (1e-3, 5e-4):
        controller = nnsmc.NeuralSlidingModeController(robot, dt)
        result = simulate(
            paper_sim, controller, dt=dt, duration=2.0, log_period=1e-3, freeze_adaptation=True
        )
        k1 = result.gains["k1"]
        np.testing.assert_allclose(
            k1, np.broadcast_to(k1[0], k1.shape), rtol=0, err_msg="frozen weights"
        )
        rmse.append(_rmse(result))
    np.testing.assert_allclose(rmse[1], rmse[0], rtol=1e-3, err_msg="RMSE vs control period")


def test_paper_exp_default_is_converged_in_dt(robot, paper_exp):
    """paper-exp runs a 1 kHz digital loop; trajectory (45) keeps M11 >= 0.05 kg m^2.

    Over the whole run (payload step at 10 s) halving dt moves each RMSE by about 1e-4. Before
    the payload the errors are only 1e-4 rad and the zero-order-hold delay is their main source,
    so that window's RMSE depends on the sampling rate (joint 2 by about 25 %): the sampling rate
    is part of the experiment there, not a numerical parameter.
    """
    assert paper_exp.mode == "sampled" and paper_exp.dt == 1e-3
    rmse = [
        _rmse(simulate(paper_exp, SlidingComputedTorque(robot, step), dt=step, log_period=1e-3))
        for step in (1e-3, 5e-4)
    ]
    np.testing.assert_allclose(rmse[1], rmse[0], rtol=0.05, err_msg="paper-exp RMSE vs dt")


def test_nan_torque_raises_with_time_and_joint(robot, paper_exp):
    with pytest.raises(SimulationDivergedError, match=r"t = 0\.05 s in joint 1") as info:
        simulate(paper_exp, FailingController(robot, 1e-3), duration=1.0)
    assert info.value.signal == "tau"
    assert "nan" in str(info.value)


def test_continuous_mode_adapts_once_per_control_period(robot, paper_exp):
    """The control law runs at every integrator stage; update() once per dt, at t_k."""
    controller = CountingController(robot, 1e-3)
    integrator = DormandPrince45()
    result = simulate(paper_exp, controller, mode="continuous", duration=0.1, integrator=integrator)
    assert controller.updates == 100
    np.testing.assert_allclose(
        controller.update_times,
        np.arange(100) * 1e-3,
        rtol=0,
        atol=1e-15,
        err_msg="one update at each control instant",
    )
    # One call per control instant (logged, reused as the first stage) plus the stages.
    assert controller.torque_calls == 100 + integrator.stats.evaluations
    assert integrator.stats.accepted >= 100
    # Weights are held over [t_k, t_k+1]: a stage at time t has seen k = t / dt updates.
    t, seen = np.array(controller.seen).T
    assert np.all((seen <= t / 1e-3 + 1e-9) & (seen >= t / 1e-3 - 1.0 - 1e-9)), "held weights"
    np.testing.assert_allclose(
        result.gains["k1"][:, 0], np.arange(100), err_msg="gains are logged before the period's update"
    )
    np.testing.assert_allclose(result.t, np.arange(100) * 1e-3, err_msg="logged at t_k")


def test_continuous_rk4_calls_per_stage(robot, paper_exp):
    controller = CountingController(robot, 1e-3)
    simulate(paper_exp, controller, mode="continuous", duration=0.1, integrator=FixedStepRK4(2.5e-4))
    # 4 RK4 steps per period, 4 stages each, the first reused from the control instant.
    assert controller.torque_calls == 100 * (1 + 4 * 4 - 1)
    assert controller.updates == 100


def test_continuous_nan_torque_raises_with_time_and_joint(robot, paper_sim):
    with pytest.raises(SimulationDivergedError, match=r"t = 0\.05 s in joint 1") as info:
        simulate(paper_sim, FailingController(robot, 1e-3), duration=1.0)
    # The integrator creeps up to t = 0.05 s, where the final stage of every step meets the NaN.
    np.testing.assert_allclose(info.value.time, 0.05, atol=1e-6, err_msg="time of the NaN")
    assert "not finite at t = 0.05 s" in str(info.value), str(info.value)


def test_sampled_mode_calls_once_per_sample_and_freezes(robot, paper_exp):
    controller = CountingController(robot, 1e-3)
    result = simulate(paper_exp, controller, duration=0.1, substeps=4)
    assert controller.torque_calls == 100 and controller.updates == 100
    frozen = simulate(paper_exp, controller, duration=0.1, freeze_adaptation=True)
    assert controller.updates == 0
    np.testing.assert_allclose(frozen.gains["k1"], 0.0, err_msg="frozen gains do not move")
    np.testing.assert_allclose(
        frozen.q, result.q, atol=1e-9, err_msg="substeps only refine the plant integration"
    )


def test_controller_built_for_another_dt_is_rejected(robot, paper_exp):
    with pytest.raises(ConfigurationError, match="build it with dt=0.0005"):
        simulate(paper_exp, CountingController(robot, 1e-3), dt=5e-4)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"dt": -1e-3}, "dt must be a positive"),
        ({"mode": "hybrid"}, "mode must be one of"),
        ({"duration": 0.0105}, "whole multiple"),
        ({"substeps": 0}, "substeps"),
        ({"mode": "continuous", "integrator": FixedStepRK4(3e-4)}, "whole multiple of the RK4 step"),
    ],
)
def test_bad_arguments(robot, paper_exp, kwargs, message):
    with pytest.raises(ConfigurationError, match=message):
        simulate(paper_exp, CountingController(robot, 1e-3), **kwargs)


def test_payload_is_logged_and_applied_from_the_step(robot, paper_exp):
    schedule = PayloadSchedule(np.array([0.0, 0.05]), np.array([0.0, 2.0]))
    loaded = simulate(
        paper_exp, CountingController(robot, 1e-3), plant=Plant(robot, schedule), duration=0.1
    )
    free = simulate(paper_exp, CountingController(robot, 1e-3), plant=Plant(robot), duration=0.1)
    np.testing.assert_array_equal(
        loaded.payload_mass,
        np.where(loaded.t < 0.05 - 1e-12, 0, 2.0),
        err_msg="logged payload mass: 0 kg before 0.05 s, 2 kg from then on",
    )
    assert loaded.payload_step_time == pytest.approx(0.05)
    # The state at t = 0.05 s is reached before the payload acts; it differs from then on.
    before = loaded.t <= 0.05 + 1e-12
    np.testing.assert_array_equal(
        loaded.q[before],
        free.q[before],
        err_msg="q with and without the payload must agree until the payload acts at 0.05 s",
    )
    assert np.abs(loaded.q[~before] - free.q[~before]).min(axis=0)[1] > 0.0
    assert np.abs(loaded.q[-1] - free.q[-1])[1] > 1e-4, "2 kg at the tip must pull joint 2"


def test_measurement_quantizes_and_differentiates(robot, paper_exp):
    model = MeasurementModel()
    step = 2 * math.pi / PAPER_ENCODER_COUNTS
    assert model.resolution == pytest.approx(step) and PAPER_ENCODER_COUNTS == 20000
    np.testing.assert_allclose(
        model.quantize(np.array([0.49 * step, 0.51 * step, -1.2 * step])),
        [0.0, step, -step],
        atol=1e-18,
        err_msg="nearest count",
    )
    result = simulate(paper_exp, CountingController(robot, 1e-3), duration=0.2, measurement=model)
    counts = result.q_measured / step
    np.testing.assert_allclose(counts, np.round(counts), atol=1e-6, err_msg="whole counts")
    np.testing.assert_array_less(
        np.abs(result.q_measured - result.q),
        0.5 * step + 1e-12,
        err_msg="quantization error |q_measured - q| must stay below half an encoder count",
    )
    np.testing.assert_allclose(
        result.v_measured[1:],
        np.diff(result.q_measured, axis=0) / 1e-3,
        rtol=1e-12,
        atol=1e-9,
        err_msg="backward difference velocity",
    )
    np.testing.assert_allclose(result.v_measured[0], 0.0, err_msg="no predecessor at k = 0")


def test_measurement_noise_is_seeded(robot, paper_exp):
    noisy = MeasurementModel(counts_per_rev=None, position_noise=1e-4, seed=7)
    runs = [
        simulate(paper_exp, CountingController(robot, 1e-3), duration=0.05, measurement=noisy)
        for _ in range(2)
    ]
    np.testing.assert_array_equal(
        runs[0].q_measured,
        runs[1].q_measured,
        err_msg="two runs with the same noise seed must measure the same q",
    )
    spread = np.std(runs[0].q_measured - runs[0].q)
    np.testing.assert_allclose(spread, 1e-4, rtol=0.3, err_msg="noise level (150 samples)")
    with pytest.raises(ConfigurationError, match="mode='sampled'"):
        simulate(
            paper_exp,
            CountingController(robot, 1e-3),
            mode="continuous",
            duration=0.05,
            measurement=noisy,
        )


def test_save_and_load_npz(tmp_path, robot, paper_exp):
    result = simulate(paper_exp, CountingController(robot, 1e-3), duration=0.05)
    path = result.save_npz(tmp_path / "counting.npz")
    with np.load(path) as data:
        assert {"t", "q", "v", "q_ref", "v_ref", "tau", "k1"} <= set(data.files)
    loaded = SimulationResult.load_npz(path)
    for name in ("t", "q", "v", "q_ref", "v_ref", "tau", "payload_mass"):
        np.testing.assert_array_equal(
            getattr(loaded, name), getattr(result, name), err_msg=f"{name} after an npz round trip"
        )
    np.testing.assert_array_equal(
        loaded.gains["k1"], result.gains["k1"], err_msg="k1 after an npz round trip"
    )
    assert (loaded.controller, loaded.scenario, loaded.mode) == ("counting", "paper-exp", "sampled")
    assert loaded.dt == result.dt


@pytest.mark.parametrize("compress", [False, True])
def test_npz_is_plain_by_default_and_compressed_on_request_and_both_load(
    tmp_path, robot, paper_exp, compress
):
    import zipfile

    def kinds(path):
        with zipfile.ZipFile(path) as archive:
            return {info.compress_type for info in archive.infolist()}

    result = simulate(paper_exp, CountingController(robot, 1e-3), duration=0.05)
    assert kinds(result.save_npz(tmp_path / "default.npz")) == {zipfile.ZIP_STORED}
    path = result.save_npz(tmp_path / "run.npz", compress=compress)
    assert kinds(path) == {zipfile.ZIP_DEFLATED if compress else zipfile.ZIP_STORED}
    loaded = SimulationResult.load_npz(path)
    for name in ("t", "q", "v", "q_ref", "v_ref", "tau", "tau_cmd", "payload_mass"):
        np.testing.assert_array_equal(
            getattr(loaded, name), getattr(result, name), err_msg=f"{name}, compress={compress}"
        )
    np.testing.assert_array_equal(loaded.gains["k1"], result.gains["k1"], err_msg="k1")
    assert (loaded.controller, loaded.engine, loaded.build) == (
        result.controller,
        result.engine,
        result.build,
    )


@pytest.mark.parametrize("engine", ["python", "native"])
def test_a_result_records_its_engine_and_build_through_npz(tmp_path, robot, paper_exp, engine):
    """Each engine stamps its result; the npz keeps the stamp; a file without one still loads."""
    result = simulate(paper_exp, SlidingModeController(robot, 1e-3), duration=0.02, engine=engine)
    assert result.engine == engine
    assert result.build["package"] == __version__
    assert result.build["pinocchio"] == pin.__version__, "native checks its build against pin"
    assert set(result.build) == {"package", "pinocchio", "compiler", "dynamics"}
    assert result.build["dynamics"] == ("generated" if engine == "native" else "pinocchio")
    compiler = result.build["compiler"]
    if engine == "native":  # CMAKE_CXX_COMPILER_ID and _VERSION, e.g. "GNU 12.2.0"
        assert isinstance(compiler, str) and compiler.split()[-1][0].isdigit(), compiler
    else:
        assert compiler is None
    path = result.save_npz(tmp_path / "run.npz")
    loaded = SimulationResult.load_npz(path)
    assert (loaded.engine, loaded.build) == (engine, result.build)
    with np.load(path) as data:  # a file written before engines were recorded
        older = {key: data[key] for key in data.files if key not in ("engine", "build")}
    np.savez_compressed(tmp_path / "older.npz", **older)
    old = SimulationResult.load_npz(tmp_path / "older.npz")
    assert (old.engine, old.build) == ("", {})
    np.testing.assert_array_equal(old.q, result.q, err_msg="q of a file without an engine")
    unknown = SimulationResult.load_npz(SimulationResult(**vars(old)).save_npz(tmp_path / "re"))
    assert unknown.engine == "" and unknown.build == {"package": __version__}, "writer's version"


def test_progress_reaches_one(robot, paper_exp):
    fractions = []
    simulate(paper_exp, CountingController(robot, 1e-3), duration=0.5, progress=fractions.append)
    assert fractions[-1] == 1.0 and fractions == sorted(fractions) and len(fractions) > 10


@pytest.mark.parametrize("mode", ["sampled", "continuous"])
def test_reference_table_matches_the_reference(robot, paper_exp, mode):
    result = simulate(paper_exp, CountingController(robot, 1e-3), mode=mode, duration=0.5)
    for k in (0, 123, 499):
        sample = paper_exp.reference(result.t[k])
        np.testing.assert_allclose(
            result.q_ref[k], sample.q, rtol=1e-12, atol=1e-14, err_msg=f"q_ref row {k}"
        )
        np.testing.assert_allclose(
            result.v_ref[k], sample.v, rtol=1e-12, atol=1e-14, err_msg=f"v_ref row {k}"
        )


def test_library_smc_runs_on_paper_exp(robot, paper_exp):
    smc = pytest.importorskip("nnsmc_pin.controllers.smc")
    controller = smc.SlidingModeController(robot, paper_exp.dt)
    mine = simulate(paper_exp, SlidingComputedTorque(robot, paper_exp.dt), duration=2.0)
    theirs = simulate(paper_exp, controller, duration=2.0)
    np.testing.assert_allclose(
        theirs.tau,
        mine.tau,
        rtol=1e-9,
        atol=1e-9,
        err_msg="controllers/smc.py and the test's eq. (14) agree",
    )


def test_build_plant_uses_the_scenario(robot, paper_sim):
    plant = build_plant(paper_sim, robot)
    np.testing.assert_allclose(plant.friction.viscous, [0.002, 0.02, 0.02], err_msg="Table 2 f1")
