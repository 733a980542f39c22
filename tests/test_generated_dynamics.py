"""The generated dynamics against Pinocchio's algorithms, and their cache.

Each generated function is Pinocchio's algorithm unrolled for one model (src/cpp/codegen.cpp), so
it must agree with the library's call to rounding: 1e-12 relative to the size of the result, at
1,000 random states and inertial parameter sets per robot. The bodies' parameters are inputs of
the generated code, so the random sets also check that a payload or a mass scale reuses one
library. The exactness of whole runs (native against Python, 1e-9) is tests/test_native.py's, which
runs with the generated dynamics by default.
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from nnsmc_pin import load_robot, load_scenario
from nnsmc_pin.controllers.registry import make_controller
from nnsmc_pin.exceptions import ConfigurationError, GeneratedDynamicsError
from nnsmc_pin.model.robot_model import RobotModel
from nnsmc_pin.simulation import dynamics_terms, generated_dynamics, kernel_models, native
from nnsmc_pin.simulation.simulator import simulate
from nnsmc_pin.studies.experiment import controller_options

pytestmark = pytest.mark.skipif(not native.available(), reason="the compiled kernel is missing")

_core = native._core
STATES = 1000
RTOL = 1e-12


def robots():
    yield "paper arm", load_robot()
    try:
        from nnsmc_pin.model.example_robots import load_example_robot
    except ImportError:  # pragma: no cover
        return
    for name in ("ur5", "panda"):
        try:
            yield name, load_example_robot(name)
        except Exception as e:  # pragma: no cover - the robots extra is missing
            pytest.skip(f"example-robot-data is not installed ({e})")


@pytest.fixture
def fresh_cache(tmp_path, monkeypatch):
    """An empty cache folder, and no library loaded in this process yet."""
    monkeypatch.setenv("NNSMC_PIN_CACHE", str(tmp_path))
    monkeypatch.setattr(generated_dynamics, "_LOADED", {})
    monkeypatch.setattr(generated_dynamics, "_WARNED", set())
    return tmp_path


def randomized(model: pin.Model, rng: np.random.Generator) -> pin.Model:
    """``model`` with random, physically consistent inertias for every body."""
    other = pin.Model(model)
    for joint in range(1, other.njoints):
        mass = rng.uniform(0.1, 5.0)
        lever = rng.uniform(-0.2, 0.2, 3)
        a = rng.normal(size=(3, 3))
        rotational = a @ a.T * 0.01 + np.eye(3) * 1e-3
        other.inertias[joint] = pin.Inertia(mass, lever, rotational)
    return other


def pair(model: pin.Model):
    """The kernel's model evaluated by Pinocchio and by the generated library, and their terms."""
    reference = _core.Model(model.saveToString())
    generated = _core.Model(model.saveToString())
    generated_dynamics.load(generated, model)
    assert generated.generated and not reference.generated
    return _core.Dynamics(reference), _core.Dynamics(generated)


def close(actual, expected, label):
    scale = max(1.0, float(np.max(np.abs(expected))))
    error = float(np.max(np.abs(actual - expected))) / scale
    assert error <= RTOL, f"{label}: {error:.2e} relative"


def every_kind_model(rng: np.random.Generator, extra: pin.JointModel | None = None) -> pin.Model:
    """A branching tree with one joint of every type the generator covers, at random placements.

    The unaligned axes are not unit vectors of the frame, the armature is not zero, and the
    gravity points off the axes; ``extra``, if given, is appended last.
    """
    kinds = [
        pin.JointModelRX(),
        pin.JointModelRY(),
        pin.JointModelRZ(),
        pin.JointModelRevoluteUnaligned(0.0, 0.6, 0.8),
        pin.JointModelPX(),
        pin.JointModelPY(),
        pin.JointModelPZ(),
        pin.JointModelPrismaticUnaligned(0.48, 0.6, 0.64),
    ] + ([extra] if extra is not None else [])
    model = pin.Model()
    model.name = "every kind"
    for index, joint in enumerate(kinds):
        parent = 0 if index in (0, 4) else index  # two branches from the base
        placement = pin.SE3(pin.exp3(rng.normal(size=3)), rng.uniform(-0.3, 0.3, 3))
        added = model.addJoint(parent, joint, placement, f"joint{index + 1}")
        model.appendBodyToJoint(added, pin.Inertia.Random(), pin.SE3.Identity())
    model.armature[:] = rng.uniform(0.0, 0.1, model.nv)
    model.gravity = pin.Motion(np.array([1.0, -2.0, -9.0]), np.zeros(3))
    return model


def test_the_generator_covers_the_revolute_and_prismatic_joints():
    assert generated_dynamics.joint_kinds() == (
        "JointModelRX",
        "JointModelRY",
        "JointModelRZ",
        "JointModelRevoluteUnaligned",
        "JointModelPX",
        "JointModelPY",
        "JointModelPZ",
        "JointModelPrismaticUnaligned",
    )


def test_a_joint_the_generator_does_not_cover_is_refused_by_name(fresh_cache, rng):
    model = every_kind_model(rng, extra=pin.JointModelHelicalUnaligned(np.array([0.0, 0.6, 0.8]), 0.01))
    native_model = _core.Model(model.saveToString())
    with pytest.raises(GeneratedDynamicsError, match="'joint9' is of type JointModelHelicalUnaligned"):
        generated_dynamics.load(native_model, model)
    assert not native_model.generated and not list(fresh_cache.iterdir()), "nothing generated"


def robots_and_every_kind():
    yield from robots()
    yield "every joint kind", every_kind_model(np.random.default_rng(7))


@pytest.mark.parametrize(
    "name, robot",
    list(robots_and_every_kind()),
    ids=lambda value: value if isinstance(value, str) else "",
)
def test_every_function_equals_pinocchio(name, robot, rng):
    sets = 20
    base = robot if isinstance(robot, pin.Model) else robot.model
    for _ in range(sets):  # parameter sets, each with STATES / sets states
        model = randomized(base, rng)
        pinocchio_terms, generated_terms = pair(model)
        for _ in range(STATES // sets):
            q = pin.randomConfiguration(model, -np.pi * np.ones(model.nq), np.pi * np.ones(model.nq))
            v, a, h, tau = (rng.uniform(-2.0, 2.0, model.nv) for _ in range(4))
            for label, call, upper in (
                ("forward", lambda d: d.forward(q, v, tau), False),
                ("computed_torque", lambda d: d.computed_torque(q, v, a, h), False),
                ("mass", lambda d: d.mass(q), True),
                ("coriolis", lambda d: d.coriolis(q, v), False),
                ("gravity", lambda d: d.gravity(q), False),
                ("minverse", lambda d: d.minverse(q), True),
                ("regressor", lambda d: d.regressor(q, v, a, h), False),
            ):
                expected, actual = call(pinocchio_terms), call(generated_terms)
                if upper:  # Pinocchio fills the upper triangle, the generated code both
                    np.testing.assert_array_equal(
                        actual, actual.T, err_msg=f"{name} {label}: the generated matrix is symmetric"
                    )
                    expected, actual = np.triu(expected), np.triu(actual)
                close(actual, expected, f"{name} {label}")


def test_pinocchio_terms_are_pinocchios_own(robot, rng):
    """The kernel's Pinocchio path is the library's call (so the comparison above is to Pinocchio)."""
    q, v, tau = (rng.uniform(-1.0, 1.0, robot.nv) for _ in range(3))
    terms = dynamics_terms(robot, q, v, tau, dynamics="pinocchio")
    data = robot.model.createData()
    assert terms.dynamics == "pinocchio"
    for label, actual, expected in (
        ("acceleration", terms.acceleration, pin.aba(robot.model, data, q, v, tau)),
        ("gravity", terms.gravity, pin.computeGeneralizedGravity(robot.model, data, q)),
        ("mass", terms.mass, pin.crba(robot.model, data, q)),
        ("coriolis", terms.coriolis, pin.computeCoriolisMatrix(robot.model, data, q, v)),
        ("mass_inverse", terms.mass_inverse, pin.computeMinverse(robot.model, data, q)),
    ):
        np.testing.assert_allclose(
            actual, expected, rtol=0, atol=1e-12, err_msg=f"dynamics_terms {label} against Pinocchio"
        )


@pytest.mark.parametrize("dynamics", [None, "generated", "pinocchio"])
def test_the_public_terms_are_a_runs(robot, rng, dynamics):
    # the default is a run's: generated where it builds; both evaluations give full symmetric
    # matrices (the kernel's Pinocchio path fills the upper triangle only) and M M^-1 = I
    q, v, tau = (rng.uniform(-1.0, 1.0, robot.nv) for _ in range(3))
    terms = dynamics_terms(robot, q, v, tau, dynamics=dynamics)
    assert terms.dynamics == (dynamics or "generated")
    np.testing.assert_array_equal(terms.mass, terms.mass.T, err_msg="M is symmetric")
    np.testing.assert_array_equal(terms.mass_inverse, terms.mass_inverse.T, err_msg="M^-1 symmetric")
    np.testing.assert_allclose(
        terms.mass @ terms.mass_inverse, np.eye(robot.nv), atol=1e-10, err_msg="M M^-1 = I"
    )
    np.testing.assert_allclose(
        terms.mass @ terms.acceleration + terms.coriolis @ v + terms.gravity,
        tau,
        atol=1e-10,
        err_msg="M aba + C v + G = tau",
    )


def test_the_public_terms_refuse_an_unknown_dynamics(robot):
    with pytest.raises(ConfigurationError, match="'casadi'"):
        dynamics_terms(robot, np.zeros(robot.nv), dynamics="casadi")


def test_one_library_serves_every_parameter_set(robot, fresh_cache, monkeypatch, rng):
    tmp_path = fresh_cache
    for _ in range(3):
        monkeypatch.setattr(generated_dynamics, "_LOADED", {})  # each as in a new process
        generated_dynamics.load(_core.Model(robot.model.saveToString()), randomized(robot.model, rng))
    assert len(list(tmp_path.glob("*.so"))) == 1
    scaled = pin.Model(robot.model)
    scaled.jointPlacements[2] = pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.3]))  # another structure
    generated_dynamics.load(_core.Model(scaled.saveToString()), scaled)
    assert len(list(tmp_path.glob("*.so"))) == 2
    assert not list(tmp_path.glob(".build-*")), "a build folder was left behind"


def test_a_corrupt_library_is_rebuilt(robot, fresh_cache, rng):
    # built as another process would build it; this one never loaded it (a loaded library's file
    # is never written in place: a rebuild renames a new file over it)
    key = generated_dynamics.structure_key(robot.model)
    library = generated_dynamics._build(robot.model, key, fresh_cache)
    library.write_bytes(b"not a library")
    model = _core.Model(robot.model.saveToString())
    with pytest.warns(RuntimeWarning, match="Rebuilding"):
        generated_dynamics.load(model, robot.model)
    assert model.generated
    q, v, tau = (rng.uniform(-1.0, 1.0, robot.nv) for _ in range(3))
    fresh = RobotModel(robot.model.copy(), robot.ee_frame)  # no kernel model cached beside it yet
    close(
        dynamics_terms(fresh, q, v, tau, dynamics="generated").acceleration,
        pin.aba(robot.model, robot.model.createData(), q, v, tau),
        "forward",
    )


def test_a_damaged_library_is_rebuilt_with_one_warning_never_loaded(robot, fresh_cache, monkeypatch):
    # A truncated library was loaded: every later run died with "Bus error" (exit 135) at its
    # first call, until the file was deleted. Now it is checked against its record first.
    key = generated_dynamics.structure_key(robot.model)
    library = generated_dynamics._build(robot.model, key, fresh_cache)  # the one real build
    record = library.with_suffix(".json")
    whole = {library: library.read_bytes(), record: record.read_bytes()}
    generated_dynamics.check_library(library, key)  # a whole one passes
    damages = {  # the truncation first, while no process has loaded the file
        "truncated": lambda: library.write_bytes(whole[library][: len(whole[library]) // 2]),
        "record missing": record.unlink,
        "record of another file": lambda: record.write_bytes(
            whole[record].replace(b'"sha256": "', b'"sha256": "0')
        ),
    }
    rebuilt, opened = [], []

    def rebuild(model, key, folder):  # _build's effect (files renamed into place), without compiling
        rebuilt.append(key)
        for path, content in whole.items():
            path.with_suffix(".new").write_bytes(content)
            os.replace(path.with_suffix(".new"), path)
        return library

    def counted_open(path, key, original=generated_dynamics._open):
        opened.append(path.stat().st_size)
        return original(path, key)

    monkeypatch.setattr(generated_dynamics, "_build", rebuild)
    monkeypatch.setattr(generated_dynamics, "_open", counted_open)
    for name, damage in damages.items():
        damage()
        with pytest.raises(GeneratedDynamicsError):
            generated_dynamics.check_library(library, key)
        monkeypatch.setattr(generated_dynamics, "_LOADED", {})  # as in a new process
        monkeypatch.setattr(generated_dynamics, "_WARNED", set())
        rebuilt.clear()
        opened.clear()
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            model = _core.Model(robot.model.saveToString())
            generated_dynamics.load(model, robot.model)
        said = [str(w.message).split(": ")[0] for w in caught]
        assert said == [f"Rebuilding the generated dynamics {library}"], (name, said)
        assert rebuilt == [key] and opened == [len(whole[library])], f"{name}: a damaged file opened"
        assert model.generated, name
        generated_dynamics.check_library(library, key)  # the rebuilt one matches its record


def test_a_library_of_another_structure_is_refused(robot, fresh_cache):
    generated_dynamics.load(_core.Model(robot.model.saveToString()), robot.model)
    (library,) = fresh_cache.glob("*.so")
    with pytest.raises(RuntimeError, match="generated for the structure"):
        _core.GeneratedLibrary(str(library), "0" * 32)


def test_an_unwritable_cache_is_bypassed_with_one_warning(robot, fresh_cache, monkeypatch):
    blocker = fresh_cache / "file"
    blocker.write_text("")
    monkeypatch.setenv("NNSMC_PIN_CACHE", str(blocker / "cache"))  # below a file: mkdir fails
    model = _core.Model(robot.model.saveToString())
    with pytest.warns(RuntimeWarning, match="not writable"):
        generated_dynamics.load(model, robot.model)
    assert model.generated
    monkeypatch.setattr(generated_dynamics, "_LOADED", {})  # built again, without a second warning
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        generated_dynamics.load(_core.Model(robot.model.saveToString()), robot.model)


def test_runs_record_their_dynamics_and_agree():
    scenario = load_scenario("paper-sim")
    robot = load_robot(scenario.robot)
    results = {}
    for dynamics in ("generated", "pinocchio"):
        controller = make_controller(
            "nnsmc", robot, scenario.dt, **controller_options(scenario, "nnsmc")
        )
        results[dynamics] = simulate(
            scenario, controller, duration=2.0, engine="native", dynamics=dynamics
        )
        assert results[dynamics].build["dynamics"] == dynamics
    np.testing.assert_allclose(
        results["generated"].q,
        results["pinocchio"].q,
        rtol=0,
        atol=1e-9,
        err_msg="q of the generated-dynamics run against the Pinocchio run",
    )
    python = simulate(
        scenario,
        make_controller("smc", robot, scenario.dt, **controller_options(scenario, "smc")),
        duration=0.1,
        engine="python",
    )
    assert python.build["dynamics"] == "pinocchio"


def test_generated_dynamics_need_the_native_engine():
    scenario = load_scenario("paper-sim")
    robot = load_robot(scenario.robot)
    controller = make_controller("smc", robot, scenario.dt, **controller_options(scenario, "smc"))
    with pytest.raises(ConfigurationError, match='dynamics "generated" run on the native engine only'):
        simulate(scenario, controller, duration=0.1, engine="python", dynamics="generated")
    with pytest.raises(ConfigurationError, match="dynamics must be one of"):
        simulate(scenario, controller, duration=0.1, dynamics="casadi")


def test_without_a_compiler_the_default_falls_back_and_generated_refuses(monkeypatch, fresh_cache):
    tmp_path = fresh_cache
    monkeypatch.setattr(generated_dynamics._codegen, "c_compiler", lambda: str(tmp_path / "no-cc"))
    monkeypatch.setenv("PATH", str(tmp_path))
    robot = load_robot()  # a fresh RobotModel: no kernel model cached for it
    scenario = load_scenario("paper-sim")
    controller = make_controller("smc", robot, scenario.dt, **controller_options(scenario, "smc"))
    with pytest.raises(GeneratedDynamicsError, match="No C compiler"):
        simulate(scenario, controller, duration=0.1, engine="native", dynamics="generated")
    monkeypatch.setattr(kernel_models, "_WARNED_DYNAMICS", False)
    from nnsmc_pin.simulation.resolved_run import build_plant

    with pytest.warns(RuntimeWarning, match="No C compiler"):
        result = simulate(
            scenario, controller, plant=build_plant(scenario, robot), duration=0.1, engine="native"
        )
    assert result.build["dynamics"] == "pinocchio"


def test_the_scenario_key_is_validated(tmp_path: Path):
    from nnsmc_pin.exceptions import SchemaError

    text = Path(load_scenario("paper-sim").source).read_text() + '\ndynamics = "casadi"\n'
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(SchemaError, match="dynamics"):
        load_scenario(str(path))
