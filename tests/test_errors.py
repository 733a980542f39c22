"""Bad input gets the library's own exception, with the offending value and a hint."""

from __future__ import annotations

import numpy as np
import pytest

from nnsmc_pin import (
    ConfigurationError,
    ManipulatorParams,
    ModelLoadError,
    ModelStructureError,
    NnsmcError,
    StateError,
    UrdfNotFoundError,
    load_robot,
    load_scenario,
)
from nnsmc_pin.model.consistency import appendix_deviations


def test_missing_urdf(tmp_path):
    missing = tmp_path / "nope.urdf"
    with pytest.raises(UrdfNotFoundError, match="nope.urdf") as info:
        load_robot(missing)
    assert isinstance(info.value, FileNotFoundError)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("<robot name='x'><link name='a'", "not well-formed XML"),
        ("<model/>", "not <robot>"),
        ("<robot name='x'/>", "no <link>"),
        (
            "<robot name='x'><link name='a'/><link name='b'/><joint name='j' type='revolute'>"
            "<parent link='a'/><child link='b'/></joint></robot>",
            "not a valid URDF model",
        ),
    ],
)
def test_malformed_urdf(tmp_path, text, message, capfd):
    path = tmp_path / "bad.urdf"
    path.write_text(text)
    with pytest.raises(ModelLoadError, match=message):
        load_robot(path)
    assert "urdfdom" not in capfd.readouterr().err, "the C++ parser's noise must not leak"


def test_unknown_robot_name():
    with pytest.raises(ModelLoadError, match="Unknown robot 'no_such_robot'"):
        load_robot("no_such_robot")


def test_continuous_joint_is_rejected(tmp_path):
    path = tmp_path / "continuous.urdf"
    path.write_text(
        "<robot name='c'><link name='a'/><link name='b'><inertial><mass value='1'/>"
        "<inertia ixx='1' ixy='0' ixz='0' iyy='1' iyz='0' izz='1'/></inertial></link>"
        "<joint name='j' type='continuous'><parent link='a'/><child link='b'/>"
        "<axis xyz='0 0 1'/></joint></robot>"
    )
    with pytest.raises(ModelStructureError, match="'j'"):
        load_robot(path)


def test_wrong_joint_count_for_3dof_helpers(tmp_path, params):
    path = tmp_path / "one.urdf"
    path.write_text(
        "<robot name='one'><link name='a'/><link name='b'><inertial><mass value='1'/>"
        "<inertia ixx='1' ixy='0' ixz='0' iyy='1' iyz='0' izz='1'/></inertial></link>"
        "<joint name='j' type='revolute'><parent link='a'/><child link='b'/><axis xyz='0 0 1'/>"
        "<limit lower='-1' upper='1' effort='1' velocity='1'/></joint></robot>"
    )
    one = load_robot(path)
    assert one.nv == 1
    with pytest.raises(ModelStructureError, match="1 joints"):
        appendix_deviations(one, params, count=1)


@pytest.mark.parametrize(
    ("q", "message"),
    [
        ([0.0, 0.0], r"shape \(3,\)"),
        ([0.0, np.nan, 0.0], "finite"),
        ([0, np.inf, 0], "finite"),
        ("abc", "numbers"),
    ],
)
def test_bad_configuration(robot, q, message):
    with pytest.raises(StateError, match=message):
        robot.mass_matrix(q)


def test_bad_velocity(robot):
    with pytest.raises(StateError, match="v must have shape"):
        robot.coriolis_matrix(np.zeros(3), np.zeros(4))
    with pytest.raises(StateError, match="finite"):
        robot.nonlinear_effects(np.zeros(3), [0, np.nan, 0])


def test_bad_payload_and_perturbation(robot):
    with pytest.raises(ConfigurationError, match="-1"):
        robot.with_payload(-1.0)
    with pytest.raises(ModelStructureError, match="nowhere"):
        robot.with_payload(1.0, frame="nowhere")
    with pytest.raises(ConfigurationError, match="mass_scale"):
        robot.perturbed(mass_scale=0.0)
    with pytest.raises(StateError, match="length_scale"):
        robot.perturbed(length_scale=[1.0, np.nan, 1.0])


def test_bad_end_effector_frame():
    with pytest.raises(ModelStructureError, match="Choose one of"):
        load_robot(ee_frame="hand")


@pytest.mark.parametrize(
    ("field", "value"), [("m2", -5.0), ("l2", 0.0), ("d0", float("nan")), ("d1", 0.6)]
)
def test_bad_parameters(field, value):
    with pytest.raises(ConfigurationError, match=field):
        ManipulatorParams(**{field: value})


def test_unknown_scenario():
    with pytest.raises(ConfigurationError, match="paper-sim"):
        load_scenario("no-such-scenario")


def test_every_error_is_an_nnsmc_error():
    for cls in (
        UrdfNotFoundError,
        ModelLoadError,
        ModelStructureError,
        StateError,
        ConfigurationError,
    ):
        assert issubclass(cls, NnsmcError)
        assert issubclass(cls, ValueError)


@pytest.mark.parametrize(
    ("d0", "d1", "d2"), [(0.5, 0.2471, 0.036), (0.2453, 0.0, 0.036), (0.2453, True, 0.036)]
)
def test_cylinder_without_stroke_or_with_bad_lengths(d0, d1, d2):
    from nnsmc_pin import HydraulicCylinder

    with pytest.raises(ConfigurationError, match="d0|d1"):
        HydraulicCylinder(d0, d1, d2)


@pytest.mark.parametrize("mass", ["2", True, float("nan"), -0.1])
def test_payload_mass_must_be_a_number(robot, mass):
    with pytest.raises(ConfigurationError, match="Payload mass"):
        robot.with_payload(mass)


def test_bool_is_not_a_mass():
    with pytest.raises(ConfigurationError, match="m1"):
        ManipulatorParams(m1=True)


def test_weight_box_table_needs_both_bounds(tmp_path):
    from nnsmc_pin.resources import scenario_dir
    from nnsmc_pin.studies import controller_options

    text = (scenario_dir() / "paper-sim.toml").read_text()
    text += "\n[controllers.nnsmc.box]\nlower = [[0.5, 0.5, 1.0]]\n"
    path = tmp_path / "box.toml"
    path.write_text(text)
    with pytest.raises(ConfigurationError, match=r"controllers\.nnsmc\.box.*'upper'"):
        controller_options(load_scenario(path), "nnsmc")


@pytest.mark.parametrize("field", ["position", "velocity", "torque"])
@pytest.mark.parametrize("value", [True, 0.0, -1.0, float("nan"), "100"])
def test_divergence_limits_refuse_booleans_and_non_positive_bounds(field, value):
    from nnsmc_pin.simulation import DivergenceLimits

    with pytest.raises(ConfigurationError, match=rf"DivergenceLimits\.{field} must be"):
        DivergenceLimits(**{field: value})


def test_divergence_limits_take_infinity_as_no_bound():
    from nnsmc_pin.simulation import DivergenceLimits

    assert DivergenceLimits(torque=float("inf")).torque == float("inf")


def test_a_file_that_is_not_a_result_fails_in_one_line(tmp_path):
    """load_npz: a missing file, a folder, random bytes, a cut-short archive, an npz of other arrays
    and a zip without .npy members each give one ResultFileError naming the file."""
    import zipfile

    from nnsmc_pin import ResultFileError, SimulationResult, load_scenario, simulate
    from nnsmc_pin.controllers.registry import make_controller
    from nnsmc_pin.model.robot import load_robot

    scenario = load_scenario("paper-exp")
    result = simulate(scenario, make_controller("smc", load_robot(), scenario.dt), duration=0.02)
    good = result.save_npz(tmp_path / "good.npz")
    whole = good.read_bytes()
    (tmp_path / "bytes.npz").write_bytes(np.random.default_rng(0).bytes(4096))
    (tmp_path / "short.npz").write_bytes(whole[: len(whole) // 2])
    np.savez(tmp_path / "other.npz", x=np.ones(3))
    with zipfile.ZipFile(tmp_path / "text.npz", "w") as archive:
        archive.writestr("notes.txt", "not an array")
    cases = {
        "missing.npz": "does not exist",
        ".": "is a folder",
        "bytes.npz": "not a readable npz archive",
        "short.npz": "not a readable npz archive",
        "other.npz": "not a simulation result: it has no 'gain_names' array",
        "text.npz": "not a simulation result",
    }
    for name, reason in cases.items():
        with pytest.raises(ResultFileError) as info:
            SimulationResult.load_npz(tmp_path / name)
        message = str(info.value)
        assert reason in message and str(tmp_path) in message and "\n" not in message, message
        assert "allow_pickle" not in message, f"numpy's advice to load pickles: {message}"
    assert SimulationResult.load_npz(good).controller == result.controller


# Errors of the figures, the tuner and the integrators (issue 24): the library's own, never a bare
# RuntimeError or ValueError, and one line from the command line. ---------------------------------


def _fake_chromium(folder, script: str):
    """An executable that stands in for Chromium: ``script`` is its shell body."""
    path = folder / "chromium"
    path.write_text(f"#!/bin/sh\n{script}\n", encoding="utf-8")
    path.chmod(0o755)
    return str(path)


def test_animate_screenshot_that_chromium_fails_is_one_line(tmp_path, monkeypatch, capsys):
    """The animation is written; the failing screenshot ends in one line and exit code 2."""
    pytest.importorskip("meshcat")
    import nnsmc_pin.visualization.browser as browser
    from nnsmc_pin.cli import main

    chromium = _fake_chromium(tmp_path, "echo 'GPU process exited' >&2\necho 'giving up' >&2\nexit 3")
    monkeypatch.setattr(browser, "find_chromium", lambda: chromium)
    html, png = tmp_path / "a.html", tmp_path / "a.png"
    args = ["animate", "--controllers", "pd", "--duration", "0.2", "--out", str(html)]
    code = main([*args, "--screenshot", str(png), "--screenshot-time", "0"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1, err
    assert err[0].startswith("nnsmc-pin: error: Chromium") and "exit code 3" in err[0], err
    assert "GPU process exited | giving up" in err[0] and "Traceback" not in err[0], err
    assert html.is_file() and not png.exists()


def test_chromium_that_writes_no_picture_or_hangs_is_a_figure_error(tmp_path, monkeypatch):
    from nnsmc_pin.exceptions import FigureError
    from nnsmc_pin.visualization import browser

    page = tmp_path / "page.html"
    page.write_text("<html></html>", encoding="utf-8")
    monkeypatch.setattr(browser, "find_chromium", lambda: _fake_chromium(tmp_path, "exit 0"))
    with pytest.raises(FigureError, match=r"wrote no picture of .*page\.html to .*shot\.png") as info:
        browser.screenshot(page, tmp_path / "shot.png")
    assert isinstance(info.value, RuntimeError) and isinstance(info.value, NnsmcError)
    monkeypatch.setattr(browser, "find_chromium", lambda: _fake_chromium(tmp_path, "sleep 5"))
    with pytest.raises(FigureError, match=r"did not render .*page\.html within 0\.5 s"):
        browser.screenshot(page, tmp_path / "shot.png", timeout=0.5)


def test_no_chromium_is_a_figure_error_and_a_file_not_found_error(tmp_path, monkeypatch):
    from nnsmc_pin.exceptions import ChromiumNotFoundError, FigureError
    from nnsmc_pin.visualization import browser

    monkeypatch.setattr(browser, "find_chromium", lambda: None)
    with pytest.raises(ChromiumNotFoundError, match="apt-get install chromium") as info:
        browser.render_page(tmp_path / "page.html", tmp_path / "shot.png")
    assert isinstance(info.value, FigureError) and isinstance(info.value, FileNotFoundError)


def test_the_tuner_refuses_no_candidate_and_two_controllers():
    from nnsmc_pin.sweep.tuner import gain_grid, tune_gains

    scenario = load_scenario("paper-exp")
    with pytest.raises(ConfigurationError, match=r"at least one candidate, got \[\].*gain_grid"):
        tune_gains(scenario, scenario, [])
    mixed = gain_grid("smc", slope=(5.0,)) + gain_grid("pd", kp=(100.0,))
    with pytest.raises(ConfigurationError, match=r"one controller at a time.*\['pd', 'smc'\]"):
        tune_gains(scenario, scenario, mixed)


def test_the_worst_case_figure_refuses_an_unknown_axis_with_the_closest():
    pytest.importorskip("matplotlib")
    from nnsmc_pin.sweep.figures import worst_case_figure

    with pytest.raises(ConfigurationError, match=r"got 'payload_mas'; did you mean 'payload_mass'\?"):
        worst_case_figure([], axis="payload_mas")


def test_an_integrator_restarted_without_the_acceleration_says_to_pass_it():
    from nnsmc_pin.plant.dormand_prince import DormandPrince45
    from nnsmc_pin.plant.rosenbrock import Rosenbrock2

    def accel(t, q, v):
        return -q

    for integrator in (DormandPrince45(), Rosenbrock2()):
        with pytest.raises(StateError, match=r"pass a = accel\(t, q, v\)"):
            integrator.advance(accel, 0.0, 1e-3, np.ones(1), np.zeros(1), None, restart=True)
