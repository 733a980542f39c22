"""The exported HTML animation, opened in real headless Chromium."""

from __future__ import annotations

import numpy as np
import pytest

from nnsmc_pin import load_robot, load_scenario
from nnsmc_pin.studies.experiment import run_controller
from nnsmc_pin.visualization.arm_track import CONTROLLER_COLORS, ArmTrack
from nnsmc_pin.visualization.browser import color_fraction, find_chromium, read_png, screenshot
from nnsmc_pin.visualization.meshcat_scene import animation_html

pytest.importorskip("meshcat")
pytestmark = pytest.mark.browser

ANIMATED = ("pd", "smc", "nnsmc")


@pytest.fixture(scope="module")
def short_paper_animation(tmp_path_factory):
    """The paper-sim comparison for its first 3 s, as the `animate` command writes it."""
    scenario = load_scenario("paper-sim")
    results = [run_controller(scenario, name, duration=3.0) for name in ANIMATED]
    tracks = [ArmTrack.from_result(result) for result in results]
    path = tmp_path_factory.mktemp("anim") / "paper.html"
    path.write_text(animation_html(load_robot(), tracks, 10.0, ArmTrack.reference_of(results[0])))
    return path


@pytest.fixture(scope="module")
def chromium():
    path = find_chromium()
    if path is None:
        pytest.skip("Chromium is not installed (CI installs Debian's chromium): browser test skipped")
    return path


def test_animation_renders_robot_and_moves(short_paper_animation, chromium, tmp_path):
    early = read_png(screenshot(short_paper_animation, tmp_path / "early.png", virtual_time_ms=300))
    late = read_png(screenshot(short_paper_animation, tmp_path / "late.png", virtual_time_ms=2500))
    for name in ANIMATED:
        fraction = color_fraction(late, CONTROLLER_COLORS[name][:3])
        # An arm drawn 800x600 covers ~1 % of the picture; 0.05 % rules out stray anti-aliasing.
        assert fraction > 5e-4, f"the {name} arm's color covers only {fraction:.2e} of the frame"
    assert color_fraction(late, (0.0, 0.0, 1.0), hue_tol=0.02) < 0.05, "background must not be blue"
    changed = np.mean(np.any(early != late, axis=2))
    assert changed > 0.003, f"only {changed:.2%} of the pixels changed between t = 0.3 s and 2.5 s"


def test_static_html_of_the_40s_paper_run_fits_the_size_budget():
    """Frames x geometry decide the size; 3 arms, the reference ghost and the payload, 40 s."""
    scenario = load_scenario("paper-sim")
    t = np.arange(0.0, scenario.duration + 1e-9, 1e-3)
    q = scenario.reference.positions(t)
    mass = np.array([scenario.payload.mass_at(x) for x in t])
    tracks = [
        ArmTrack(name, t, q + 0.05 * k, CONTROLLER_COLORS[name], mass) for k, name in enumerate(ANIMATED)
    ]
    html = animation_html(load_robot(), tracks, 10.0, ArmTrack("reference", t, q))
    assert "<html>" in html and "MeshCat" in html
    assert len(html.encode()) < 5e6, f"{len(html.encode()) / 1e6:.2f} MB"
